//! Memory limits: a plan that cannot fit is refused before its solve with
//! the figures (exit 2), never an abort (SIGABRT, status 134) or a panic;
//! a spec with more discs than the tool accepts is bad input.

mod common;

use common::{assert_bad_input, example, scratch, wip};

/// `wip ARGS` under `ulimit -v KIB`.
fn under_ulimit(kib: u64, args: &[&std::ffi::OsStr]) -> std::process::Output {
    let mut cmd = std::process::Command::new("sh");
    cmd.arg("-c")
        .arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_wip"))
        .args(args);
    cmd.output().unwrap()
}

#[test]
fn a_plan_over_the_address_space_limit_is_refused_with_the_figures_before_its_solve() {
    let dir = scratch("ulimit");
    let plan = dir.join("x.json");
    let spec = example("paper-4-waypoints.json");
    // Without --quiet: the spinner's thread would be the first casualty.
    let out = under_ulimit(
        30000,
        &[
            "plan".as_ref(),
            spec.as_os_str(),
            "-o".as_ref(),
            plan.as_os_str(),
        ],
    );
    assert_bad_input(
        &out,
        &[
            "paper-4-waypoints.json",
            "not enough memory",
            "MiB",
            "ulimit -v",
        ],
    );
    assert!(!plan.exists(), "nothing solved, nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn more_discs_than_the_tool_accepts_are_bad_input() {
    let dir = scratch("discs");
    let obstacles: Vec<serde_json::Value> = (0..wip_plan::MAX_OBSTACLES + 1)
        .map(|i| serde_json::json!({"x": 10.0 + (i % 100) as f64, "y": 10.0 + (i / 100) as f64, "radius": 0.01}))
        .collect();
    let spec = dir.join("discs.json");
    std::fs::write(
        &spec,
        serde_json::json!({
            "h": 0.05, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 2, "x": 1, "y": 0, "theta": 0}, "obstacles": obstacles
        })
        .to_string(),
    )
    .unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-o")
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["discs.json", "obstacles", "1000"]);
    let _ = std::fs::remove_dir_all(&dir);
}
