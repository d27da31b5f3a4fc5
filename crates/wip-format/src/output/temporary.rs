//! Temporary files beside an output, named so that their owner is known: the
//! machine (a hash of its boot id), the PID namespace and the process. A
//! temporary is removed by another process only when it is provably stale:
//! made on this machine, in this PID namespace, by a process that is gone.
//! Another host's or another container's in-flight temporary in a shared
//! folder is never touched. Each folder is scanned for stale temporaries at
//! most once per process, so the cost of a write does not grow with the
//! number of files in its folder.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Every temporary's name starts with this.
pub(crate) const TEMP_PREFIX: &str = ".wip-";
/// And ends with this.
pub(crate) const TEMP_SUFFIX: &str = ".tmp";

/// Who made a temporary file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Owner {
    /// 16 hex digits of a hash of the kernel's boot id (empty when unknown).
    pub(crate) host: String,
    /// The inode of the PID namespace (0 when unknown).
    pub(crate) namespace: u64,
    /// The process id within that namespace.
    pub(crate) pid: u32,
}

impl Owner {
    /// This process.
    pub(crate) fn me() -> &'static Owner {
        static ME: OnceLock<Owner> = OnceLock::new();
        ME.get_or_init(|| {
            use std::os::unix::fs::MetadataExt;
            let host = std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
                .ok()
                .map(|id| format!("{:016x}", crate::hash::fnv1a(id.trim().as_bytes())))
                .unwrap_or_default();
            let namespace = std::fs::metadata("/proc/self/ns/pid").map_or(0, |m| m.ino());
            Owner {
                host,
                namespace,
                pid: std::process::id(),
            }
        })
    }

    /// The start of this owner's temporaries' names: `.wip-HOST-NS-PID.`
    pub(crate) fn prefix(&self) -> String {
        let host = if self.host.is_empty() {
            "unknown"
        } else {
            &self.host
        };
        format!("{TEMP_PREFIX}{host}-{}-{}.", self.namespace, self.pid)
    }

    /// The owner a temporary's name says, if it is one of ours: `.wip-HOST-NS-PID.RANDOM.tmp`.
    pub(crate) fn of(name: &str) -> Option<Owner> {
        let body = name.strip_prefix(TEMP_PREFIX)?.strip_suffix(TEMP_SUFFIX)?;
        let (who, random) = body.split_once('.')?;
        if random.is_empty() {
            return None;
        }
        let mut parts = who.splitn(3, '-');
        let host = parts.next()?;
        let namespace = parts.next()?.parse().ok()?;
        let pid = parts.next()?.parse().ok()?;
        (host.len() == 16 && host.bytes().all(|b| b.is_ascii_hexdigit())).then(|| Owner {
            host: host.to_string(),
            namespace,
            pid,
        })
    }

    /// Whether a temporary of this owner is provably left by a process that
    /// is gone: same machine, same PID namespace, a /proc of that namespace,
    /// no such process, and not this one.
    pub(crate) fn is_gone(&self) -> bool {
        let me = Owner::me();
        !me.host.is_empty()
            && me.namespace != 0
            && self.host == me.host
            && self.namespace == me.namespace
            && self.pid != me.pid
            && proc_is_this_namespace()
            && !Path::new("/proc").join(self.pid.to_string()).exists()
    }
}

/// Whether /proc lists the processes of this process's PID namespace
/// (`unshare --pid` without a new /proc shows the parent's).
fn proc_is_this_namespace() -> bool {
    static OURS: OnceLock<bool> = OnceLock::new();
    *OURS.get_or_init(|| {
        std::fs::read_link("/proc/self")
            .is_ok_and(|p| p.as_os_str() == std::process::id().to_string().as_str())
    })
}

/// Remove the provably stale temporaries of `dir`, once per folder per process.
pub(crate) fn clean_once(dir: &Path) {
    static SCANNED: OnceLock<Mutex<HashSet<PathBuf>>> = OnceLock::new();
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let first = SCANNED
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key);
    if first {
        remove_stale(dir);
    }
}

/// Remove the temporaries in `dir` whose owner [is gone](Owner::is_gone).
pub(crate) fn remove_stale(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(owner) = name.to_str().and_then(Owner::of) else {
            continue;
        };
        // A regular file only: a link or anything else planted under such a name stays.
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && owner.is_gone() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_say_their_owner_and_other_names_say_none() {
        let me = Owner::me();
        let name = format!("{}AbCdEfGh{TEMP_SUFFIX}", me.prefix());
        if !me.host.is_empty() {
            assert_eq!(Owner::of(&name).as_ref(), Some(me));
        }
        for other in [
            ".wip-123.AbCdEfGh.tmp",
            ".plan.json.123.tmp",
            ".wip-0123456789abcdef-1-2..tmp",
            ".wip-0123456789abcdeg-1-2.x.tmp",
            "plan.json",
        ] {
            assert_eq!(Owner::of(other), None, "{other}");
        }
    }

    #[test]
    fn only_this_machine_s_and_namespace_s_dead_processes_are_gone() {
        let me = Owner::me().clone();
        if me.host.is_empty() || !proc_is_this_namespace() {
            return; // nothing can be proved here: nothing is ever removed
        }
        // No process has this id (above the kernel's pid_max of 2^22).
        let dead = 4_999_999;
        assert!(Owner {
            pid: dead,
            ..me.clone()
        }
        .is_gone());
        assert!(
            !Owner {
                pid: me.pid,
                ..me.clone()
            }
            .is_gone(),
            "this process"
        );
        let other_host = Owner {
            host: "0123456789abcdef".into(),
            pid: dead,
            ..me.clone()
        };
        assert!(!other_host.is_gone(), "another machine's process");
        let other_namespace = Owner {
            namespace: me.namespace + 1,
            pid: dead,
            ..me.clone()
        };
        assert!(
            !other_namespace.is_gone(),
            "another PID namespace's process"
        );
    }
}
