//! `wip track` with `nmpc`: the `timing` object of the result (the
//! contract of docs/CONTRACTS.md), its line in `--compare`, the report's
//! histogram of step solve times, and bad settings named.

mod common;
use common::{assert_bad_input, root, scratch, wip};

fn plan() -> std::path::PathBuf {
    root().join("crates/wip-track/tests/data/paper-plan.json")
}

#[test]
fn an_nmpc_track_result_has_its_timing_and_the_report_shows_it() {
    let dir = scratch("nmpc-timing");
    let sc = dir.join("push.json");
    std::fs::write(
        &sc,
        r#"{"name": "push", "controller": "nmpc", "pushes": [{"t": 1.0, "d_valpha": 2.0}], "seeds": 2}"#,
    )
    .unwrap();
    let out = dir.join("track.json");
    let run = wip()
        .args(["track".as_ref(), plan().as_os_str(), "--scenario".as_ref()])
        .arg(&sc)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", common::stderr(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("step solve median"), "{stdout}");
    // The raw JSON carries the contract's field names.
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let t = &v["timing"];
    for k in ["median", "p99", "max"] {
        assert!(t["step_solve_seconds"][k].as_f64().unwrap() > 0.0, "{k}");
    }
    let median = t["step_solve_seconds"]["median"].as_f64().unwrap();
    let p99 = t["step_solve_seconds"]["p99"].as_f64().unwrap();
    let max = t["step_solve_seconds"]["max"].as_f64().unwrap();
    assert!(median <= p99 && p99 <= max);
    assert!(t["step_iterations"]["median"].as_u64().unwrap() >= 1);
    let misses = t["deadline_misses"].as_u64().unwrap();
    assert!(t["deadline_misses_waiting"].as_u64().unwrap() <= misses);
    let cpu = &t["step_cpu_seconds"];
    assert!(cpu["median"].as_f64().unwrap() > 0.0);
    // Not more than the wall time but for the two clocks' disagreement.
    assert!(cpu["max"].as_f64().unwrap() <= 1.05 * max + 2e-4, "{cpu}");
    let fallbacks = t["fallback_steps"].as_u64().unwrap();
    assert!(t["approximate_steps"].as_u64().unwrap() <= fallbacks);
    // Over both seeds: 160 steps each.
    assert_eq!(t["steps"].as_u64(), Some(320));
    let doc = wip_format::read_track(&out).unwrap();
    assert!(!doc.metrics.fell);
    let html = dir.join("report.html");
    let rep = wip()
        .args(["report".as_ref(), plan().as_os_str(), "--track".as_ref()])
        .arg(&out)
        .arg("-o")
        .arg(&html)
        .output()
        .unwrap();
    assert!(rep.status.success(), "{}", common::stderr(&rep));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("fig-step-times"), "the histogram figure");
    assert!(page.contains("control period 50.0 ms"));
    // Other controllers have no timing.
    let tv = dir.join("tvlqr.json");
    let run = wip()
        .args(["track".as_ref(), plan().as_os_str(), "--scenario".as_ref()])
        .arg(&sc)
        .args(["--controller", "tvlqr", "-q", "-o"])
        .arg(&tv)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", common::stderr(&run));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&tv).unwrap()).unwrap();
    assert!(v.get("timing").is_none());
}

#[test]
fn compare_shows_the_nmpc_column_and_its_step_solves() {
    let dir = scratch("nmpc-compare");
    let out = dir.join("compare.json");
    let run = wip()
        .args(["track".as_ref(), plan().as_os_str(), "--compare".as_ref()])
        .arg("--scenario")
        .arg(root().join("examples/scenarios/nominal.json"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", common::stderr(&run));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("nmpc"), "{stdout}");
    assert!(stdout.contains("nmpc step solves:"), "{stdout}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let cell = &v["rows"][0]["controllers"]["nmpc"];
    assert!(cell["timing"]["step_solve_seconds"]["p99"]
        .as_f64()
        .is_some());
    assert!(v["rows"][0]["controllers"]["tvlqr"].get("timing").is_none());
}

/// `--compare --controller a,b` compares those controllers only (it was
/// ignored: all six ran); a list without `--compare`, a repeat or an unknown
/// name is bad input.
#[test]
fn compare_runs_the_controllers_listed() {
    let dir = scratch("nmpc-compare-some");
    let out = dir.join("compare.json");
    let runs = dir.join("runs");
    let nominal = root().join("examples/scenarios/nominal.json");
    let run = wip()
        .args(["track".as_ref(), plan().as_os_str(), "--compare".as_ref()])
        .args(["--controller", "tvlqr,nmpc", "--scenario"])
        .arg(&nominal)
        .arg("-o")
        .arg(&out)
        .arg("--out-dir")
        .arg(&runs)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", common::stderr(&run));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let cells = v["rows"][0]["controllers"].as_object().unwrap();
    let mut names: Vec<&str> = cells.keys().map(String::as_str).collect();
    names.sort_unstable();
    assert_eq!(names, ["nmpc", "tvlqr"]);
    let mut files: Vec<String> = std::fs::read_dir(&runs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["nominal-nmpc.json", "nominal-tvlqr.json"]);
    for (args, says) in [
        (vec!["--controller", "tvlqr,nmpc"], "need --compare"),
        (
            vec!["--compare", "--controller", "tvlqr,tvlqr"],
            "named twice",
        ),
        (vec!["--compare", "--controller", "tvlqr,bogus"], "bogus"),
    ] {
        let bad = wip()
            .args(["track".as_ref(), plan().as_os_str(), "--scenario".as_ref()])
            .arg(&nominal)
            .args(&args)
            .output()
            .unwrap();
        assert_bad_input(&bad, &["--controller", says]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_nmpc_settings_are_named() {
    let dir = scratch("nmpc-bad");
    for (json, field) in [
        (
            r#"{"controller": "nmpc", "nmpc": {"delay": "two"}}"#,
            "nmpc.delay",
        ),
        (
            r#"{"controller": "nmpc", "nmpc": {"budget": {"iterations": 0}}}"#,
            "nmpc.budget.iterations",
        ),
        (
            r#"{"controller": "nmpc", "nmpc": {"weights": {"r": [1, -1]}}}"#,
            "nmpc.weights.r[1]",
        ),
    ] {
        let sc = dir.join("bad.json");
        std::fs::write(&sc, json).unwrap();
        let out = wip()
            .args(["track".as_ref(), plan().as_os_str(), "--scenario".as_ref()])
            .arg(&sc)
            .output()
            .unwrap();
        assert_bad_input(&out, &[field]);
    }
}
