//! The `wip plan` / `wip replay` command line: exit codes, clear errors, atomic
//! outputs, failed solves that still save their last iterate.

mod common;
use common::{example, scratch, wip};

use std::path::{Path, PathBuf};
use std::process::Command;

/// A spec with a long horizon (6000 steps) from the paper's guess: a solve that
/// runs for many seconds, for the interruption tests.
fn long_spec(dir: &Path) -> PathBuf {
    let spec = dir.join("long.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.01, "start": {"x": 0, "y": 0, "theta_deg": 0},
            "waypoints": [{"t": 20, "x": 20, "y": 10, "theta_deg": 90}, {"t": 40, "x": 0, "y": 20, "theta_deg": 180}],
            "goal": {"t": 60, "x": 0, "y": 0, "theta_deg": 360}, "init": "interpolate"}"#,
    )
    .unwrap();
    spec
}

/// `wip plan examples/NAME --quiet -o OUT`, to add arguments to.
fn plan_example(name: &str, out: &Path) -> Command {
    let mut cmd = wip();
    cmd.arg("plan")
        .arg(example(name))
        .arg("--quiet")
        .arg("-o")
        .arg(out);
    cmd
}

#[test]
fn a_bad_spec_exits_2_and_names_the_file_and_field() {
    let dir = scratch("bad");
    let spec = dir.join("bad.json");
    std::fs::write(&spec, r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 1.03, "x": 1, "y": 0, "theta": 0}}"#).unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-o")
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.json") && err.contains("goal.t") && err.contains("multiple of h"),
        "{err}"
    );
    assert!(
        !dir.join("p.json").exists(),
        "nothing is written for a rejected spec"
    );
}

#[test]
fn an_unreachable_spec_is_rejected_before_solving() {
    let out = wip()
        .arg("plan")
        .arg(example("unreachable.json"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unreachable") && err.contains("waypoint 1"),
        "{err}"
    );
}

#[test]
fn a_solve_writes_plan_and_csv_and_replay_reports_the_drift() {
    let dir = scratch("ok");
    let plan = dir.join("plan.json");
    let csv = dir.join("plan.csv");
    let out = plan_example("straight-run.json", &plan)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The one plan reader checks the format, the lengths and the grid.
    let p = wip_format::read_plan(&plan).unwrap();
    assert_eq!(p.status, wip_format::Termination::Solved);
    assert!(p.converged && p.multipliers.is_some() && p.spec.is_some());
    let n = p.n_steps;
    assert!(p.versions.ipopt.starts_with("3."), "{}", p.versions.ipopt);
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        n + 2
    );
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());

    let out = wip().arg("replay").arg(&plan).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("position deviation"), "{text}");
}

#[test]
fn a_failed_solve_saves_its_last_iterate_marked_and_keeps_the_previous_plan() {
    let dir = scratch("fail");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, "previous good plan").unwrap();
    let out = plan_example("infeasible-tight-torque.json", &plan)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("torque bound"),
        "the diagnosis names the active bounds: {err}"
    );
    // The previous output is untouched; the failed iterate is beside it.
    assert_eq!(
        std::fs::read_to_string(&plan).unwrap(),
        "previous good plan"
    );
    let failed = dir.join("plan.failed.json");
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&failed).unwrap()).unwrap();
    assert_eq!(p["converged"], false);
    assert_ne!(p["status"], "solved");
    assert!(!p["message"].as_str().unwrap().is_empty());
}

#[test]
fn check_derivatives_reports_agreement() {
    let out = wip()
        .args([
            "plan",
            example("slalom.json").to_str().unwrap(),
            "--check-derivatives",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("derivatives OK"), "{text}");
}

#[test]
fn a_crash_between_write_and_rename_leaves_the_previous_output_intact() {
    let dir = scratch("crash");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, "previous plan").unwrap();
    let out = plan_example("straight-run.json", &plan)
        .arg("--force")
        .env("WIP_TEST_CRASH_BEFORE_RENAME", "1")
        .output()
        .unwrap();
    assert!(!out.status.success(), "the process was killed mid-write");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "previous plan");
    // Without the fault the same command replaces it.
    let out = plan_example("straight-run.json", &plan)
        .arg("--force")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(std::fs::read_to_string(&plan)
        .unwrap()
        .contains("wip-plan/1"));
}

#[test]
fn ctrl_c_stops_the_solve_saves_the_last_iterate_and_exits_130() {
    let dir = scratch("sigint");
    // A long horizon, so that the solve is still running when the signal comes.
    let spec = long_spec(&dir);
    let plan = dir.join("plan.json");
    let mut child = wip()
        .arg("plan")
        .arg(&spec)
        .arg("--quiet")
        .arg("-o")
        .arg(&plan)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let still_running = child.try_wait().unwrap().is_none();
    assert!(
        still_running,
        "the solve finished before the signal: make the test problem longer"
    );
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(p["converged"], false);
    // Plain words, not IPOPT's "stopped on request of the progress callback",
    // in the status and in the diagnosis.
    assert_eq!(p["status"], "interrupted", "{}", p["status"]);
    let message = p["message"].as_str().unwrap_or_default();
    assert!(
        message.starts_with("IPOPT stopped after") && message.contains(": interrupted."),
        "{message}"
    );
    assert!(!message.contains("callback"), "{message}");
}

#[test]
fn an_invalid_ipopt_option_is_named_with_its_spec_field() {
    let dir = scratch("badopt");
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta_deg": 0}, "goal": {"t": 4, "x": 3, "y": 0, "theta_deg": 0},
            "solver": {"options": {"max_itr": 5}}}"#,
    )
    .unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("--quiet")
        .arg("-o")
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("solver.options.max_itr"), "{err}");
}

#[test]
fn a_time_limit_stops_a_long_solve_and_keeps_its_last_iterate() {
    let dir = scratch("timelimit");
    let spec = long_spec(&dir);
    let plan = dir.join("plan.json");
    let started = std::time::Instant::now();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .args(["--quiet", "--time-limit", "0.5", "-o"])
        .arg(&plan)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One iteration of this problem takes well under a few seconds.
    assert!(started.elapsed().as_secs_f64() < 30.0);
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(p["converged"], false);
    assert_eq!(p["status"], "time limit of 0.5 s reached");
}

#[test]
fn a_minimum_time_plan_reports_its_time_scale_and_is_tracked_on_its_true_grid() {
    let dir = scratch("min-time");
    let plan = dir.join("plan.json");
    let out = wip()
        .args(["plan"])
        .arg(example("min-time.json"))
        .arg("-o")
        .arg(&plan)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let p = wip_format::read_plan(&plan).unwrap();
    let s = p.time_scale.expect("time_scale recorded");
    assert!(
        stderr.contains(&format!("time scale {s:.6}")),
        "the summary names the time scale: {stderr}"
    );
    // The plan's grid is the true one: tracking it on a nominal plant stays on it.
    let track = dir.join("track.json");
    let out = wip()
        .arg("track")
        .arg(&plan)
        .arg("--scenario")
        .arg(example("scenarios/nominal.json"))
        .arg("-o")
        .arg(&track)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = wip_format::read_track(&track).unwrap();
    let end = *t.t.last().unwrap();
    assert!((end - p.duration()).abs() < 1e-9, "track ends at {end}");
    assert!(t.metrics.final_position_error < 1e-6, "{:?}", t.metrics);
    let report = dir.join("report.html");
    let out = wip()
        .arg("report")
        .arg(&plan)
        .arg("-q")
        .arg("-o")
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success());
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(
        html.contains("free final time"),
        "the report shows the time scale"
    );
}

#[test]
fn a_warm_start_from_its_own_optimum_says_1_iteration_in_the_singular() {
    let dir = scratch("one-iteration");
    let first = dir.join("plan.json");
    let out = plan_example("paper-4-waypoints.json", &first)
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = wip()
        .arg("plan")
        .arg(example("paper-4-waypoints.json"))
        .arg("--init")
        .arg(&first)
        .arg("-o")
        .arg(dir.join("again.json"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let again = wip_format::read_plan(&dir.join("again.json")).unwrap();
    assert_eq!(again.iterations, 1, "the optimum is its own warm start");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(", 1 iteration, "), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn starts_on_the_command_line_win_over_the_spec_and_bad_ones_exit_2() {
    let dir = scratch("starts");
    let out = dir.join("plan.json");
    let run = plan_example("obstacles-3-chords.json", &out)
        .args(["--starts", "3", "--threads", "1", "--force"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let starts = plan["search"]["starts"]
        .as_array()
        .expect("the starts recorded");
    assert_eq!(starts.len(), 3);
    let w = plan["search"]["winner"].as_u64().expect("a winner") as usize;
    assert_eq!(plan["objective"], starts[w]["objective"]);
    let one = dir.join("one.json");
    let run = plan_example("obstacles-3-chords.json", &one)
        .args(["--starts", "1"])
        .output()
        .unwrap();
    assert!(run.status.success());
    let single: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&one).unwrap()).unwrap();
    assert!(
        single.get("search").is_none(),
        "one start records no search"
    );
    for bad in ["0", "17", "two"] {
        let run = plan_example("obstacles-3-chords.json", &dir.join("bad.json"))
            .args(["--starts", bad])
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "--starts {bad}");
        assert!(
            !dir.join("bad.json").exists(),
            "--starts {bad} wrote a plan"
        );
    }
}
