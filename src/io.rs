//! Output files are written atomically: to a temporary file beside the
//! target (a random name created with `O_EXCL`, so a planted file or symbolic
//! link is never followed), flushed and synced, then renamed over it. A crash
//! mid-write leaves the previous file intact; a temporary file left by a
//! crashed run is removed by the next write into the same folder.
//!
//! A command's outputs are staged together ([`Outputs`]) and renamed only when
//! every one of them was written: a failed second output leaves the first
//! untouched too. An existing output that is not a regular file (a device such
//! as `/dev/null`, a FIFO, `/dev/stdout`) is written through instead of being
//! replaced, and `-` is the standard output. A symbolic link to a regular file
//! is kept: its target is replaced atomically.

use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Set this variable to make the process abort after writing the temporary
/// file and before renaming it (a crash mid-write, for the tests).
pub const CRASH_BEFORE_RENAME: &str = "WIP_TEST_CRASH_BEFORE_RENAME";

/// Temporary files are `.wip-PID.RANDOM.tmp`: 28 bytes at most, whatever the
/// length of the final name, so any legal file name can be written.
const TEMP_PREFIX: &str = ".wip-";
const TEMP_SUFFIX: &str = ".tmp";

/// Where an output goes.
#[derive(Debug, Clone, PartialEq)]
enum Destination {
    /// Replace this regular file (or create it) by a rename.
    Atomic(PathBuf),
    /// An existing file that is not a regular one: write into it.
    Through(PathBuf),
    /// `-`: the standard output.
    Stdout,
}

/// Where `path` is written, or why it cannot be written atomically.
fn destination(path: &Path) -> anyhow::Result<Destination> {
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    let Ok(link) = std::fs::symlink_metadata(path) else {
        // Nothing there yet (or a folder on the way is missing or a file: the write says so).
        return Ok(Destination::Atomic(path.to_path_buf()));
    };
    let meta = if link.file_type().is_symlink() {
        std::fs::metadata(path).map_err(|e| {
            anyhow::anyhow!(
                "cannot write {}: it is a symbolic link whose target cannot be reached ({e});                  remove the link or give another path",
                path.display()
            )
        })?
    } else {
        link.clone()
    };
    if meta.is_dir() {
        anyhow::bail!("cannot write {}: it is a folder", path.display());
    }
    if !meta.is_file() {
        return Ok(Destination::Through(path.to_path_buf()));
    }
    if link.file_type().is_symlink() {
        // Keep the link: replace what it points to.
        let target = std::fs::canonicalize(path)
            .with_context(|| format!("cannot resolve the symbolic link {}", path.display()))?;
        return Ok(Destination::Atomic(target));
    }
    Ok(Destination::Atomic(path.to_path_buf()))
}

/// One staged output.
enum Staged {
    File {
        tmp: tempfile::NamedTempFile,
        target: PathBuf,
        shown: PathBuf,
    },
    Through {
        path: PathBuf,
        bytes: Vec<u8>,
    },
    Stdout(Vec<u8>),
}

/// A command's outputs, written to temporary files first and renamed together
/// by [`Outputs::commit`]. Dropped without a commit, it removes its temporary files.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Write `bytes` for `path` to a temporary file beside it (nothing visible changes yet).
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
        self.stage_with(path, |w| w.write_all(bytes))
    }

    /// [`Outputs::stage`] for an output that `write` produces piece by
    /// piece: a file's pieces go to its temporary file as they come (a
    /// batch summary of a million jobs is hundreds of megabytes, which no
    /// longer sit in memory at once).
    pub fn stage_with(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        fn in_memory(
            write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
        ) -> std::io::Result<Vec<u8>> {
            let mut bytes = Vec::new();
            write(&mut bytes).map(|_| bytes)
        }
        match destination(path)? {
            Destination::Stdout => self.staged.push(Staged::Stdout(in_memory(write)?)),
            Destination::Through(p) => self.staged.push(Staged::Through {
                path: p,
                bytes: in_memory(write)?,
            }),
            Destination::Atomic(target) => {
                let tmp = write_temporary(&target, write)
                    .with_context(|| format!("writing {}", path.display()))?;
                self.staged.push(Staged::File {
                    tmp,
                    target,
                    shown: path.to_path_buf(),
                });
            }
        }
        Ok(())
    }

    /// Rename every temporary file over its target, and write the outputs that are written through.
    pub fn commit(self) -> anyhow::Result<()> {
        if std::env::var_os(CRASH_BEFORE_RENAME).is_some() && !self.staged.is_empty() {
            // Fault injection for the tests: die the hardest way between write and rename.
            std::process::abort();
        }
        for staged in self.staged {
            match staged {
                Staged::File { tmp, target, shown } => {
                    // On failure the temporary file comes back in the error and is removed with it.
                    tmp.persist(&target)
                        .map_err(|e| e.error)
                        .with_context(|| format!("writing {}", shown.display()))?;
                }
                Staged::Through { path, bytes } => {
                    let mut f = std::fs::OpenOptions::new()
                        .write(true)
                        .open(&path)
                        .with_context(|| format!("opening {}", path.display()))?;
                    f.write_all(&bytes)
                        .and_then(|_| f.flush())
                        .with_context(|| format!("writing {}", path.display()))?;
                }
                Staged::Stdout(bytes) => {
                    let mut out = std::io::stdout().lock();
                    out.write_all(&bytes)
                        .and_then(|_| out.flush())
                        .context("writing the standard output")?;
                }
            }
        }
        Ok(())
    }
}

/// The temporary file of `target`, written by `write` and synced.
fn write_temporary(
    target: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<tempfile::NamedTempFile> {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    anyhow::ensure!(
        target.file_name().is_some(),
        "{} is not a file path",
        target.display()
    );
    std::fs::create_dir_all(&dir).with_context(|| format!("creating folder {}", dir.display()))?;
    remove_stale_temporaries(&dir, target);
    let prefix = format!("{TEMP_PREFIX}{}.", std::process::id());
    let mut tmp = {
        use std::os::unix::fs::PermissionsExt;
        tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(TEMP_SUFFIX)
            .rand_bytes(8)
            // As a newly created file would be (the umask applies).
            .permissions(std::fs::Permissions::from_mode(0o666))
            .tempfile_in(&dir)?
    };
    {
        let mut buffered = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut buffered)?;
        buffered.flush()?;
    }
    tmp.as_file().sync_all()?;
    Ok(tmp)
}

/// An empty temporary file (named as the others) in the folder of `path`,
/// for a writer that needs a file name (IPOPT's log); removed when dropped.
pub fn temporary_beside(path: &Path) -> anyhow::Result<tempfile::NamedTempFile> {
    let target = match destination(path)? {
        Destination::Atomic(t) => t,
        _ => std::env::temp_dir().join("wip-log"),
    };
    write_temporary(&target, |_| Ok(()))
}

/// Whether a process with this id is running (Linux's /proc; elsewhere every process counts as running).
fn process_alive(pid: u32) -> bool {
    !Path::new("/proc/self").exists() || Path::new("/proc").join(pid.to_string()).exists()
}

/// The process id in a temporary file's name: `.wip-PID.RANDOM.tmp`, or the
/// older `.NAME.PID.tmp` of `target`'s name.
fn temporary_owner(name: &str, target_name: &str) -> Option<u32> {
    let body = name.strip_suffix(TEMP_SUFFIX)?;
    if let Some(rest) = body.strip_prefix(TEMP_PREFIX) {
        let (pid, random) = rest.split_once('.')?;
        return (!random.is_empty()).then(|| pid.parse().ok()).flatten();
    }
    let rest = body.strip_prefix('.')?.strip_prefix(target_name)?;
    rest.strip_prefix('.')?.parse().ok()
}

/// Remove the temporary files in `dir` that a crashed run left (their process is gone).
fn remove_stale_temporaries(dir: &Path, target: &Path) {
    let target_name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = temporary_owner(&name, &target_name) else {
            continue;
        };
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && pid != me && !process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let mut outputs = Outputs::new();
    outputs.stage(path, bytes)?;
    outputs.commit()
}

/// Whether `err` is a write to a closed standard output (`wip replay PLAN | head -3`),
/// which every command treats as a normal end.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns the error of a closed standard output instead of
/// panicking: `outln!(...)?;` (main turns a broken pipe into a normal end).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `print!` that returns the error of a closed standard output; see [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use {out, outln};

/// The path made absolute, `.` and `..` taken out, and its existing part
/// resolved (symbolic links), so that two spellings of one file compare equal.
fn resolved(path: &Path) -> std::path::PathBuf {
    use std::path::Component;
    let absolute = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let mut clean = std::path::PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                clean.pop();
            }
            c => clean.push(c),
        }
    }
    let mut rest = Vec::new();
    let mut head = clean.clone();
    loop {
        if let Ok(c) = std::fs::canonicalize(&head) {
            return rest.iter().rev().fold(c, |p, part| p.join(part));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent.to_path_buf();
            }
            _ => return clean,
        }
    }
}

/// Whether two existing paths are one regular file (hard links, bind mounts).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.is_file() && x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// The nearest folder on the way up from `path` that exists (`.` for a bare name).
fn existing_ancestor(path: &Path) -> anyhow::Result<std::path::PathBuf> {
    let mut dir = path.parent();
    while let Some(d) = dir {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        if let Ok(meta) = std::fs::metadata(d) {
            anyhow::ensure!(
                meta.is_dir(),
                "{} is not a folder (it is a file)",
                d.display()
            );
            return Ok(d.to_path_buf());
        }
        dir = d.parent();
    }
    Ok(std::path::PathBuf::from("."))
}

/// Check, before any work, that an output file can be written: it is not a
/// folder, and the folder it goes in exists or can be created (the nearest
/// existing folder on the way up accepts a new file).
fn check_writable(option: &str, path: &Path) -> anyhow::Result<()> {
    let fail = |why: String| anyhow::anyhow!("{option} {}: {why}", path.display());
    match destination(path) {
        // Written through: the file exists already; its permissions decide at the write.
        Ok(Destination::Stdout | Destination::Through(_)) => return Ok(()),
        Ok(Destination::Atomic(_)) => {}
        Err(e) => {
            let text = e.to_string();
            let why = text
                .strip_prefix(&format!("cannot write {}: ", path.display()))
                .unwrap_or(&text);
            return Err(fail(why.to_string()));
        }
    }
    if path.is_dir() {
        return Err(fail("is a folder; give a file name".into()));
    }
    if path.file_name().is_none() {
        return Err(fail("is not a file path".into()));
    }
    let dir = existing_ancestor(path).map_err(|e| fail(format!("cannot be written: {e}")))?;
    // A random name, as the temporaries have: threads of one process (tests,
    // parallel seeds) check the same folder at once without colliding.
    let probe = tempfile::Builder::new()
        .prefix(&format!("{TEMP_PREFIX}{}.", std::process::id()))
        .suffix(TEMP_SUFFIX)
        .rand_bytes(8)
        .tempfile_in(&dir);
    match probe {
        // Dropping the probe removes it.
        Ok(_) => Ok(()),
        Err(e) => Err(fail(format!(
            "cannot be written: the folder {} does not accept new files ({e})",
            dir.display()
        ))),
    }
}

/// Check every output before any work: each can be written, none is one of
/// the inputs, no two are the same file. `inputs` and `outputs` are
/// `(what, path)`: `("the spec", ..)`, `("-o", ..)`.
pub fn check_outputs(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> anyhow::Result<()> {
    for (i, &(option, path)) in outputs.iter().enumerate() {
        check_writable(option, path)?;
        let target = resolved(path);
        for &(what, input) in inputs {
            anyhow::ensure!(
                resolved(input) != target && !same_file(input, path),
                "{option} {}: that is {what}, which this command reads: refusing to overwrite \
                 an input; choose another output path",
                path.display()
            );
        }
        for &(other, other_path) in &outputs[..i] {
            anyhow::ensure!(
                resolved(other_path) != target && !same_file(other_path, path),
                "{other} and {option} are the same file {}: give each output its own path",
                path.display()
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wip-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn temporaries(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn a_planted_symlink_at_the_old_temporary_name_is_not_followed() {
        let dir = scratch("planted");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        let plan = dir.join("plan.json");
        // The name the writer used to choose: `.NAME.PID.tmp`.
        let planted = dir.join(format!(".plan.json.{}.tmp", std::process::id()));
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        write_atomic(&plan, b"new plan").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(std::fs::read_to_string(&plan).unwrap(), "new plan");
        assert!(std::fs::symlink_metadata(&planted)
            .unwrap()
            .file_type()
            .is_symlink());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn outputs_are_all_written_or_none_and_no_temporary_stays() {
        let dir = scratch("all-or-none");
        let plan = dir.join("plan.json");
        std::fs::write(&plan, "old").unwrap();
        std::fs::write(dir.join("file"), "").unwrap();
        let mut outputs = Outputs::new();
        outputs.stage(&plan, b"new").unwrap();
        // The second output cannot be written: its folder is a file.
        let e = outputs.stage(&dir.join("file/x.csv"), b"csv").unwrap_err();
        assert!(format!("{e:#}").contains("x.csv"), "{e:#}");
        drop(outputs);
        assert_eq!(std::fs::read_to_string(&plan).unwrap(), "old");
        assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
        // Both fine: both written, nothing left over.
        let mut outputs = Outputs::new();
        outputs.stage(&plan, b"new").unwrap();
        outputs.stage(&dir.join("plan.csv"), b"csv").unwrap();
        assert_eq!(
            std::fs::read_to_string(&plan).unwrap(),
            "old",
            "not before the commit"
        );
        outputs.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&plan).unwrap(), "new");
        assert_eq!(
            std::fs::read_to_string(dir.join("plan.csv")).unwrap(),
            "csv"
        );
        assert!(temporaries(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_longest_legal_name_can_be_written() {
        let dir = scratch("long");
        let name = format!("{}.json", "a".repeat(250));
        assert_eq!(name.len(), 255);
        write_atomic(&dir.join(&name), b"x").unwrap();
        assert_eq!(std::fs::read_to_string(dir.join(&name)).unwrap(), "x");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn temporaries_of_dead_processes_are_removed_and_live_ones_kept() {
        let dir = scratch("stale");
        // No process has this id (above the kernel's pid_max of 2^22).
        let dead = 4_999_999u32;
        let stale = [
            format!(".wip-{dead}.AbCdEfGh.tmp"),
            format!(".plan.json.{dead}.tmp"),
        ];
        let live = format!(".wip-{}.XyZ12345.tmp", std::process::id());
        let other = ".plan.json.notapid.tmp".to_string();
        for n in stale.iter().chain([&live, &other]) {
            std::fs::write(dir.join(n), "left over").unwrap();
        }
        write_atomic(&dir.join("plan.json"), b"x").unwrap();
        let mut left = temporaries(&dir);
        left.sort();
        let mut want = vec![live, other];
        want.sort();
        assert_eq!(left, want);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn devices_and_stdout_are_written_through_and_dangling_links_refused() {
        assert_eq!(destination(Path::new("-")).unwrap(), Destination::Stdout);
        assert_eq!(
            destination(Path::new("/dev/null")).unwrap(),
            Destination::Through("/dev/null".into())
        );
        write_atomic(Path::new("/dev/null"), b"discarded").unwrap();
        let meta = std::fs::symlink_metadata("/dev/null").unwrap();
        assert!(!meta.is_file(), "/dev/null is still a device");
        let dir = scratch("links");
        let link = dir.join("dangling.json");
        std::os::unix::fs::symlink(dir.join("missing/nowhere"), &link).unwrap();
        let e = write_atomic(&link, b"x").unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        // A link to a regular file stays a link; its target gets the text.
        let target = dir.join("target.json");
        std::fs::write(&target, "old").unwrap();
        let good = dir.join("good.json");
        std::os::unix::fs::symlink(&target, &good).unwrap();
        write_atomic(&good, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&good)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_hard_link_to_an_input_is_the_input() {
        let dir = scratch("hard");
        let spec = dir.join("spec.json");
        std::fs::write(&spec, "{}").unwrap();
        let hard = dir.join("hard.json");
        std::fs::hard_link(&spec, &hard).unwrap();
        let e = check_outputs(&[("the spec", &spec)], &[("-o", &hard)]).unwrap_err();
        assert!(
            e.to_string().contains("the spec, which this command reads"),
            "{e}"
        );
        let e = check_outputs(&[], &[("-o", &spec), ("--csv", &hard)]).unwrap_err();
        assert!(e.to_string().contains("the same file"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn outputs_are_checked_against_inputs_each_other_and_the_file_system() {
        let dir = std::env::temp_dir().join(format!("wip-io-check-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = dir.join("spec.json");
        std::fs::write(&spec, "{}").unwrap();
        let plan = dir.join("out/new/plan.json");
        // Fine: a new file in a folder still to be made.
        check_outputs(&[("the spec", &spec)], &[("-o", &plan)]).unwrap();
        assert!(!dir.join("out").exists(), "the check creates nothing");
        // The input under another spelling.
        let other = dir.join("out/../spec.json");
        let e = check_outputs(&[("the spec", &spec)], &[("-o", &other)]).unwrap_err();
        assert!(
            e.to_string().contains("the spec, which this command reads"),
            "{e}"
        );
        // Two outputs on one file.
        let e = check_outputs(&[], &[("-o", &plan), ("--csv", &plan)]).unwrap_err();
        assert!(
            e.to_string().contains("-o and --csv are the same file"),
            "{e}"
        );
        // A folder where a file should be, and a file where a folder should be.
        let e = check_outputs(&[], &[("-o", &dir)]).unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
        let e = check_outputs(&[], &[("--csv", &spec.join("x.csv"))]).unwrap_err();
        assert!(e.to_string().contains("spec.json is not a folder"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn threads_of_one_process_check_one_folder_at_once() {
        // The check probes the folder with a file of its own; two threads once
        // collided on a name made of the process id alone (seen in CI).
        let dir = scratch("concurrent-check");
        let outputs: Vec<PathBuf> = (0..8)
            .map(|i| dir.join(format!("sub{i}/out.json")))
            .collect();
        std::thread::scope(|s| {
            let checks: Vec<_> = outputs
                .iter()
                .map(|out| {
                    s.spawn(move || {
                        (0..200)
                            .map(|_| check_outputs(&[], &[("-o", out)]).map_err(|e| e.to_string()))
                            .collect::<Result<Vec<()>, String>>()
                    })
                })
                .collect();
            for c in checks {
                c.join().unwrap().unwrap();
            }
        });
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "no probe stays"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
