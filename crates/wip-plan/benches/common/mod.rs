//! What the solve benchmarks share: the paper's spec, medians, settings from
//! the environment and saving under `out/bench/`.

use std::path::{Path, PathBuf};
use wip_plan::{LinearSolverKind, Spec};

/// As in the `wip` binary: huge pages for large allocations.
#[global_allocator]
static ALLOCATOR: ipopt_kkt::HugePageAllocator = ipopt_kkt::HugePageAllocator;

/// As in the `wip` binary: IPOPT reads the solving thread's CPU clock
/// (`ipopt::use_thread_cpu_clock`), so the solve times are `wip plan`'s.
pub fn clock_as_in_wip() {
    ipopt::use_thread_cpu_clock().expect("libipopt's getrusage is rebound");
}

/// The workspace root (benchmarks run from the crate's folder).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `examples/paper-4-waypoints.json`.
pub fn paper_spec() -> Spec {
    Spec::from_file(&root().join("examples/paper-4-waypoints.json")).expect("paper spec")
}

/// The median (the mean of the middle two for an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// An integer setting from the environment, or its default.
pub fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The linear solver's name in tables.
pub fn linear_name(l: LinearSolverKind) -> &'static str {
    match l {
        LinearSolverKind::Builtin => "builtin",
        LinearSolverKind::Mumps => "mumps",
    }
}

/// Writes `value` to `out/bench/NAME.json` and says where.
pub fn save(name: &str, value: &serde_json::Value) {
    let out = root().join("out/bench");
    if std::fs::create_dir_all(&out).is_ok() {
        let path = out.join(format!("{name}.json"));
        let _ = std::fs::write(
            &path,
            serde_json::to_string_pretty(value).unwrap_or_default(),
        );
        println!("saved {}", path.display());
    }
}
