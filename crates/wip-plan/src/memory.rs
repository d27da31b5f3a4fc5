//! The memory a plan needs, estimated before its solve, against what the
//! process may still use: a solve that cannot fit is refused with both
//! figures instead of running until an allocation fails.
//!
//! The estimate is linear in the horizon and the distance rows, with
//! coefficients measured as the peak resident memory of `wip plan` above
//! its start (`/usr/bin/time -f %M`, three iterations, straight runs of
//! N = 1000 to 16000 and 0 to 40 discs screened off, on the project's
//! machine): per step 28 KiB (explicit model) or 24 KiB (implicit) with
//! the built-in solver, 19 KiB with MUMPS; per distance row 1.75 KiB
//! (built-in) or 1.5 KiB (MUMPS). The growth of virtual memory, which
//! `ulimit -v` caps, was within 0.8 to 1.3 times that of the resident peak
//! (glibc reserves arenas per thread), so the one estimate is compared with
//! every limit; when it passes and an allocation still fails, the solver's
//! large buffers report it as an error and the `wip` program's allocator
//! ends with a message (never an abort).

use crate::error::PlanError;
use crate::spec::{Formulation, LinearSolverKind, Spec};
use std::fmt;

const KIB: u64 = 1 << 10;
const MIB: u64 = 1 << 20;

/// What a solve adds to the process besides its steps and rows.
const FIXED: u64 = MIB;

/// The memory a plan's solve needs and what it is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes of memory the solve touches at its peak.
    pub bytes: u64,
    /// The horizon.
    pub n_steps: usize,
    /// The distance rows (every obstacle row and tolerance row of the spec).
    pub distance_rows: usize,
    /// The model.
    pub model: Formulation,
    /// The linear solver.
    pub linear_solver: LinearSolverKind,
}

impl MemoryEstimate {
    /// The estimate for `spec` (its model and linear solver as set).
    pub fn of(spec: &Spec) -> MemoryEstimate {
        let (per_step, per_row) = match (spec.solver.linear_solver, spec.model) {
            (LinearSolverKind::Builtin, Formulation::Explicit) => (28 * KIB, 1792),
            (LinearSolverKind::Builtin, Formulation::Implicit) => (24 * KIB, 1792),
            (LinearSolverKind::Mumps, _) => (19 * KIB, 1536),
        };
        let distance_rows = crate::distance::row_count(spec);
        MemoryEstimate {
            bytes: FIXED
                .saturating_add((spec.n_steps as u64).saturating_mul(per_step))
                .saturating_add((distance_rows as u64).saturating_mul(per_row)),
            n_steps: spec.n_steps,
            distance_rows,
            model: spec.model,
            linear_solver: spec.solver.linear_solver,
        }
    }
}

impl fmt::Display for MemoryEstimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "about {} (N = {} steps, {} distance rows, {} model, {} linear solver)",
            bytes_text(self.bytes),
            self.n_steps,
            self.distance_rows,
            self.model,
            self.linear_solver.name()
        )
    }
}

/// A limit on the memory this process may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MemoryLimit {
    /// Its address-space limit (`RLIMIT_AS`, `ulimit -v`), in bytes.
    AddressSpace(u64),
    /// Its data-segment limit (`RLIMIT_DATA`, `ulimit -d`), in bytes.
    Data(u64),
    /// Its control group's limit (`memory.max`, or `memory.limit_in_bytes`
    /// of cgroup v1), in bytes.
    ControlGroup(u64),
    /// The machine's available memory (`MemAvailable` of /proc/meminfo).
    Available,
}

impl fmt::Display for MemoryLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MemoryLimit::AddressSpace(l) => {
                write!(
                    f,
                    "its address-space limit (ulimit -v) of {}",
                    bytes_text(*l)
                )
            }
            MemoryLimit::Data(l) => write!(f, "its data limit (ulimit -d) of {}", bytes_text(*l)),
            MemoryLimit::ControlGroup(l) => {
                write!(f, "its control group's memory limit of {}", bytes_text(*l))
            }
            MemoryLimit::Available => f.write_str("the memory the machine has available"),
        }
    }
}

/// How much more memory the process may use, and which limit says so.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryRoom {
    /// Bytes the process may still use under the limit.
    pub bytes: u64,
    /// The limit.
    pub limit: MemoryLimit,
}

/// Bytes in words: `12.4 MiB`, `3.1 GiB`.
pub fn bytes_text(b: u64) -> String {
    if b >= 1 << 30 {
        format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b as f64 / MIB as f64)
    }
}

/// A `kB` field of a /proc file (`VmSize:   123 kB`), in bytes.
fn proc_kib(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib * KIB)
}

/// The limit and the usage of this process's control group, if it has a limit.
fn control_group() -> Option<(u64, u64)> {
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let read = |p: &str| -> Option<u64> { std::fs::read_to_string(p).ok()?.trim().parse().ok() };
    // cgroup v2: "0::/path"; v1: "N:memory:/path" (in a namespace the
    // group is the mount's root).
    for line in cgroups.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let (base, max, current) = if controllers.is_empty() {
            ("/sys/fs/cgroup", "memory.max", "memory.current")
        } else if controllers.split(',').any(|c| c == "memory") {
            (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            )
        } else {
            continue;
        };
        for dir in [format!("{base}{path}"), base.to_string()] {
            if let (Some(l), Some(u)) = (
                read(&format!("{dir}/{max}")),
                read(&format!("{dir}/{current}")),
            ) {
                // "max" does not parse; v1 says no limit with a huge number.
                return (l < 1 << 60).then_some((l, u));
            }
        }
    }
    None
}

/// The tightest of the limits on this process's memory, as room left
/// (`None`: no limit could be read).
pub fn memory_room() -> Option<MemoryRoom> {
    use rustix::process::{getrlimit, Resource};
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let mut rooms = Vec::new();
    for (resource, key, limit) in [
        (
            Resource::As,
            "VmSize:",
            MemoryLimit::AddressSpace as fn(u64) -> MemoryLimit,
        ),
        (Resource::Data, "VmData:", MemoryLimit::Data),
    ] {
        if let Some(l) = getrlimit(resource).current {
            let used = proc_kib(&status, key).unwrap_or(0);
            rooms.push((l.saturating_sub(used), limit(l)));
        }
    }
    if let Some((l, used)) = control_group() {
        rooms.push((l.saturating_sub(used), MemoryLimit::ControlGroup(l)));
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    if let Some(a) = proc_kib(&meminfo, "MemAvailable:") {
        rooms.push((a, MemoryLimit::Available));
    }
    rooms
        .into_iter()
        .map(|(bytes, limit)| MemoryRoom { bytes, limit })
        .min_by_key(|r| r.bytes)
}

/// The estimate for `spec`, or [`PlanError::NotEnoughMemory`] when it does
/// not fit the room the process has ([`memory_room`]).
pub fn check_memory(spec: &Spec) -> Result<MemoryEstimate, PlanError> {
    let estimate = MemoryEstimate::of(spec);
    if let Some(room) = memory_room() {
        if estimate.bytes > room.bytes {
            return Err(PlanError::NotEnoughMemory { estimate, room });
        }
    }
    Ok(estimate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_grows_with_the_horizon_and_the_rows_and_fits_the_measurements() {
        let spec = |t: f64, discs: usize| {
            let mut b = Spec::builder(0.05)
                .start(0.0, 0.0, 0.0)
                .goal(t, 3.0, 0.0, 0.0);
            for i in 0..discs {
                b = b.obstacle(0.5 + 0.05 * i as f64, 5.0, 0.05);
            }
            b.build().unwrap()
        };
        // Measured peaks above the start (6 MB): N = 16000, 442 MB; 40 discs at N = 800, 139 MB.
        let long = MemoryEstimate::of(&spec(800.0, 0));
        assert!((400 * MIB..500 * MIB).contains(&long.bytes), "{long}");
        let discs = MemoryEstimate::of(&spec(40.0, 40));
        assert_eq!(discs.distance_rows, 40 * 1601);
        assert!((110 * MIB..160 * MIB).contains(&discs.bytes), "{discs}");
    }

    #[test]
    fn proc_fields_are_read_in_bytes() {
        let text = "Name:\twip\nVmSize:\t   20480 kB\nVmData:\t 1024 kB\n";
        assert_eq!(proc_kib(text, "VmSize:"), Some(20480 * KIB));
        assert_eq!(proc_kib(text, "VmRSS:"), None);
        // This process has some room (the test machine sets no tiny limit).
        assert!(memory_room().is_some_and(|r| r.bytes > 0));
    }
}
