//! Bad input through the command line: every message says once what is wrong
//! and where (file, field, line and column), exits 2, and never panics.
//! Partial `params` and `bounds` are overrides of the documented defaults.

mod common;
use common::{assert_bad_input, root, scratch, wip};

use std::path::Path;
use std::process::Output;

const START_GOAL: &str =
    r#""start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 3, "x": 1, "y": 0, "theta": 0}"#;

fn plan(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> (Output, String) {
    let spec = dir.join(name);
    std::fs::write(&spec, text).unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("--quiet")
        .arg("-o")
        .arg(dir.join(format!("{name}.plan.json")))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    (out, err)
}

/// The one line of an error: exit 2, "error: FILE: ...", every part once.
fn assert_said_once(out: &Output, err: &str, file: &str, parts: &[&str]) {
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_eq!(err.matches(file).count(), 1, "{file} once: {err}");
    for p in parts {
        assert_eq!(err.matches(p).count(), 1, "{p:?} once: {err}");
    }
    // serde's own " at line L column C" is not appended to our "line L, column C".
    assert!(!err.contains(" at line "), "{err}");
    assert!(
        !err.contains("field `?`") && !err.contains("column 0"),
        "{err}"
    );
}

#[test]
fn every_spec_error_is_said_once() {
    let dir = scratch("once");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "order.json",
            format!(
                r#"{{"h": 0.05, "waypoints": [{{"t": 2, "x": 1, "y": 0}}, {{"t": 1, "x": 2, "y": 0}}], {START_GOAL}}}"#
            ),
            vec!["field `waypoints[1].t`", "must be later", "line 1, column"],
        ),
        (
            "malformed.json",
            "{\"h\": 0.05,\n".into(),
            vec!["line 2, column 1", "EOF while parsing"],
        ),
        ("empty.json", String::new(), vec!["the spec is empty"]),
        (
            "nogoal.json",
            r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0}}"#.into(),
            vec!["missing field `goal`", "line 1, column"],
        ),
        (
            "types.json",
            format!(r#"{{"h": "fast", {START_GOAL}}}"#),
            vec!["field `h`", "invalid type: string \"fast\""],
        ),
        (
            "negative.json",
            format!(r#"{{"h": 0.05, "bounds": {{"tau_max": -1}}, {START_GOAL}}}"#),
            vec![
                "field `bounds.tau_max`",
                "must be a positive number, got -1",
            ],
        ),
        (
            "unknown.json",
            format!(r#"{{"h": 0.05, "speed": 1, {START_GOAL}}}"#),
            vec!["field `speed`, line 1", "unknown field `speed`"],
        ),
    ];
    for (name, text, parts) in cases {
        let (out, err) = plan(&dir, name, &text);
        assert_said_once(&out, &err, name, &parts);
    }
}

#[test]
fn a_horizon_over_the_step_cap_says_how_many_steps_and_the_cap() {
    let dir = scratch("cap");
    for (t, h, steps) in [
        ("300", "0.001", "300000 steps"),
        ("1e9", "0.05", "20000000000 steps"),
    ] {
        let text = format!(
            r#"{{"h": {h}, "start": {{"x": 0, "y": 0, "theta": 0}}, "goal": {{"t": {t}, "x": 1, "y": 0, "theta": 0}}}}"#
        );
        let (out, err) = plan(&dir, "cap.json", &text);
        assert_said_once(
            &out,
            &err,
            "cap.json",
            &["field `goal.t`", steps, "than the 200000 steps"],
        );
        assert!(!err.contains("multiple"), "{err}");
    }
}

#[test]
fn numbers_in_messages_are_short_and_grid_times_exact() {
    let dir = scratch("numbers");
    let text = r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 3, "x": 1e308, "y": 0, "theta": 0}}"#;
    let (out, err) = plan(&dir, "far.json", text);
    assert_eq!(out.status.code(), Some(2));
    // Outside the accepted range (|x| ≤ 1e6 m), said in a short number.
    assert!(err.contains("1e308 m is outside the range"), "{err}");
    assert!(err.len() < 400, "no 300-digit numbers: {err}");
    let text = text.replace("1e308", "9.5e5");
    let (out, err) = plan(&dir, "far.json", &text);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("is 950000 m from the start"), "{err}");
    // 3 · 0.1 is 0.30000000000000004 in binary: the message says 0.3.
    let text = r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
        "waypoints": [{"t": 0.3, "x": 0.1, "y": 0}, {"t": 0.3, "x": 0.2, "y": 0}],
        "goal": {"t": 3, "x": 1, "y": 0, "theta": 0}}"#;
    let (_, err) = plan(&dir, "grid.json", text);
    assert!(err.contains("previous pose's t = 0.3 s"), "{err}");
    assert!(!err.contains("0.30000000000000004"), "{err}");
}

#[test]
fn robot_params_partial_unknown_and_missing_files() {
    let dir = scratch("params");
    // A partial robot: the given fields over the default robot's.
    let text = format!(r#"{{"h": 0.05, "params": {{"rw": 0.03}}, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "partial.json", &text);
    assert!(out.status.success(), "{err}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("partial.json.plan.json")).unwrap())
            .unwrap();
    let default = serde_json::to_value(wip_model::Params::default()).unwrap();
    assert_eq!(written["params"]["rw"], 0.03);
    for k in [
        "dw", "mw", "mb", "b", "g", "IWyy", "IWzz", "IBxx", "IByy", "IBzz",
    ] {
        assert_eq!(written["params"][k], default[k], "{k}");
    }
    // The same robot from a file beside the spec.
    std::fs::write(dir.join("robot.json"), r#"{"rw": 0.03}"#).unwrap();
    let text = format!(r#"{{"h": 0.05, "params": "robot.json", {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "file.json", &text);
    assert!(out.status.success(), "{err}");
    // Unknown fields are named, with the known ones.
    let text = format!(r#"{{"h": 0.05, "params": {{"rw": 0.03, "radius": 1}}, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "unknown.json", &text);
    assert_said_once(
        &out,
        &err,
        "unknown.json",
        &[
            "field `params.radius`, line",
            "unknown field `radius`",
            "`IWyy`",
        ],
    );
    assert!(!err.contains("untagged"), "{err}");
    // An invalid value names the parameter.
    let text = format!(r#"{{"h": 0.05, "params": {{"IWyy": 0}}, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "zero.json", &text);
    assert_said_once(
        &out,
        &err,
        "zero.json",
        &["field `params.IWyy`", "positive"],
    );
    // A missing file: the spec, the field and the resolved path.
    let text = format!(r#"{{"h": 0.05, "params": "nonexistent.json", {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "missing.json", &text);
    let resolved = dir.join("nonexistent.json");
    assert_said_once(
        &out,
        &err,
        "missing.json",
        &[
            "field `params`",
            &resolved.display().to_string(),
            "No such file",
        ],
    );
    // A file that does not parse: its own line and column.
    std::fs::write(dir.join("broken.json"), "{\"rw\": \"big\"}").unwrap();
    let text = format!(r#"{{"h": 0.05, "params": "broken.json", {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "broken-robot.json", &text);
    assert_said_once(
        &out,
        &err,
        "broken-robot.json",
        &["broken.json: field `rw`, line 1, column", "invalid type"],
    );
}

#[test]
fn partial_bounds_take_the_documented_defaults() {
    let dir = scratch("bounds");
    let text = format!(r#"{{"h": 0.05, "bounds": {{"tau_max": 0.2}}, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "bounds.json", &text);
    assert!(out.status.success(), "{err}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bounds.json.plan.json")).unwrap())
            .unwrap();
    assert_eq!(written["bounds"]["tau_max"], 0.2);
    assert_eq!(written["bounds"]["v_max"], 50.0);
    assert_eq!(written["bounds"]["alpha_max"], 0.5);
    let text = format!(r#"{{"h": 0.05, "bounds": {{"tau": 0.2}}, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "typo.json", &text);
    assert_said_once(
        &out,
        &err,
        "typo.json",
        &["field `bounds.tau`, line", "`tau_max`"],
    );
}

/// A spec saved with a UTF-8 byte-order mark plans; one saved as UTF-16, or
/// with a Latin-1 byte, is refused saying so (serde_json alone said "expected
/// value at line 1, column 1" for all three).
#[test]
fn encodings_a_windows_editor_writes() {
    let dir = scratch("encodings");
    let text = format!(r#"{{"h": 0.05, {START_GOAL}}}"#);
    let (out, err) = plan(&dir, "bom.json", format!("\u{feff}{text}"));
    assert!(out.status.success(), "{err}");
    let utf16: Vec<u8> = [0xFF, 0xFE]
        .into_iter()
        .chain(text.encode_utf16().flat_map(|u| u.to_le_bytes()))
        .collect();
    let (out, err) = plan(&dir, "utf16.json", utf16);
    assert_said_once(&out, &err, "utf16.json", &["UTF-16", "save it as UTF-8"]);
    let latin1: Vec<u8> =
        br#"{"h": 0.05, "name": "caf"#.iter().copied().chain([0xE9, b'"', b'}']).collect();
    let (out, err) = plan(&dir, "latin1.json", latin1);
    assert_said_once(
        &out,
        &err,
        "latin1.json",
        &["not UTF-8", "line 1, column 25", "0xE9"],
    );
}

/// Options that a mode would not use are refused, not dropped: `track
/// --compare --csv` wrote no CSV and `plan --check-derivatives -o` no plan,
/// and `lqr --rest --damping` designed without the damping, all with exit
/// code 0.
#[test]
fn options_a_mode_would_ignore_are_refused() {
    let dir = scratch("ignored-outputs");
    let plan = root().join("crates/wip-track/tests/data/paper-plan.json");
    let csv = dir.join("compare.csv");
    let out = wip()
        .arg("track")
        .arg(&plan)
        .args(["--compare", "--controller", "tvlqr", "--scenario"])
        .arg(root().join("examples/scenarios/nominal.json"))
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert_bad_input(&out, &["--compare", "--csv"]);
    assert!(!csv.exists());
    let written = dir.join("plan.json");
    let out = wip()
        .arg("plan")
        .arg(root().join("examples/paper-4-waypoints.json"))
        .arg("--check-derivatives")
        .arg("-o")
        .arg(&written)
        .output()
        .unwrap();
    assert_bad_input(&out, &["--check-derivatives", "--output"]);
    assert!(!written.exists());
    let out = wip()
        .args(["lqr", "--rest", "--damping", "0.5"])
        .output()
        .unwrap();
    assert_bad_input(&out, &["--rest", "--damping"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `wip pendulum`'s numbers are checked before anything runs: a step
/// longer than the duration (it ran one step past `--t` and reported 0
/// steps), a zero step, a zero stride, a negative length.
#[test]
fn pendulum_settings_are_checked_before_the_runs() {
    let dir = scratch("pendulum-bad");
    for (args, says) in [
        (vec!["--h", "5", "--t", "1"], "not one step fits"),
        (vec!["--h", "0"], "--h 0"),
        (vec!["--every", "0"], "--every"),
        (vec!["--l", "-1"], "parameter l"),
    ] {
        let out = wip()
            .arg("pendulum")
            .args(&args)
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        assert_bad_input(&out, &[says]);
    }
    assert!(!dir.join("out").exists(), "nothing is written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A spec with a robot of its own and bounds left out: `wip plan` warns
/// that those bounds are the default robot's (a 0.3 kg toy's), naming each.
#[test]
fn a_robot_of_its_own_without_bounds_is_told_they_are_the_default_robots() {
    let dir = scratch("own-robot-bounds");
    let robot = root().join("examples/lab/robot.json");
    let run = |name: &str, params: &str, bounds: &str| -> String {
        let spec = dir.join(name);
        std::fs::write(
            &spec,
            format!(
                r#"{{"h": 0.05, {params} {bounds} "solver": {{"max_iter": 3}}, {START_GOAL}}}"#
            ),
        )
        .unwrap();
        let out = wip()
            .arg("plan")
            .arg(&spec)
            .arg("-o")
            .arg(dir.join(format!("{name}.plan.json")))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(
            !err.contains("panicked") && out.status.code() != Some(2),
            "{err}"
        );
        err
    };
    let own = format!(r#""params": {:?},"#, robot.display().to_string());
    let warning = |err: &str| {
        err.lines()
            .find(|l| l.starts_with("warning: bounds:"))
            .map(str::to_owned)
    };
    let none = warning(&run("none.json", &own, "")).expect("a warning");
    for part in [
        "bounds.tau_max, bounds.v_max, bounds.alpha_max not given",
        "tau_max = 0.1 N m",
        "0.33 kg",
        "5.00 kg",
    ] {
        assert!(none.contains(part), "{part:?} in {none}");
    }
    let some =
        warning(&run("some.json", &own, r#""bounds": {"tau_max": 1.5},"#)).expect("a warning");
    assert!(
        some.contains("bounds.v_max, bounds.alpha_max not given"),
        "{some}"
    );
    assert!(!some.contains("tau_max"), "{some}");
    let all = r#""bounds": {"tau_max": 1.5, "v_max": 20, "alpha_max": 0.3},"#;
    assert_eq!(warning(&run("all.json", &own, all)), None);
    assert_eq!(
        warning(&run("default-robot.json", "", "")),
        None,
        "the default robot's own bounds"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
