//! `wip step --params FILE [--kinematics K]`: the robot of every line from a
//! params file (as a spec names one) and the kinematics; a line's `params`
//! and `kinematics` override them.

mod common;

use common::{assert_bad_input, example, scratch, stderr, wip};
use std::io::Write;
use std::process::Stdio;
use wip_model::{Kinematics, Model, Params};

fn step(args: &[&str], input: &str) -> std::process::Output {
    let mut child = wip()
        .arg("step")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// The states of the output lines.
fn states(out: &std::process::Output) -> Vec<[f64; 9]> {
    assert!(out.status.success(), "{}", stderr(out));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            serde_json::from_value(v["state"].clone()).unwrap()
        })
        .collect()
}

#[test]
fn a_params_file_and_the_kinematics_give_every_lines_robot() {
    let file = example("lab/robot.json");
    let lab = Params::from_json_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let x = [0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.1, 2.0, 3.0];
    let u = [0.2, -0.1];
    let line = r#"{"h": 0.01, "state": [0,0,0,0.01,0,0,0.1,2,3], "tau": [0.2, -0.1]}"#;
    let want = |p: Params| Model::new(p).unwrap().explicit_step(0.01, &x, &u).unwrap();
    let rolling = Params {
        kinematics: Kinematics::Rolling,
        ..lab
    };
    let input = format!(
        "{line}\n{}\n{}\n",
        line.replace("{\"h\"", "{\"kinematics\": \"paper\", \"h\""),
        line.replace("{\"h\"", "{\"params\": {\"mb\": 5}, \"h\""),
    );
    let got = states(&step(
        &[
            "--params",
            file.to_str().unwrap(),
            "--kinematics",
            "rolling",
        ],
        &input,
    ));
    assert_eq!(got[0], want(rolling));
    assert_eq!(got[1], want(lab));
    assert_eq!(got[2], want(Params { mb: 5.0, ..rolling }));
    // Without the flags: the default robot, the paper's kinematics.
    assert_eq!(
        states(&step(&[], &format!("{line}\n")))[0],
        want(Params::default())
    );
}

#[test]
fn a_params_file_that_cannot_be_used_is_named() {
    let dir = scratch("step-params");
    let bad = dir.join("robot.json");
    std::fs::write(&bad, r#"{"rw": 0.08, "IWyy": 0}"#).unwrap();
    let line = "{\"h\": 0.01, \"state\": [0,0,0,0,0,0,0,0,0], \"tau\": [0,0]}\n";
    assert_bad_input(
        &step(&["--params", bad.to_str().unwrap()], line),
        &["--params", "robot.json", "`IWyy`"],
    );
    std::fs::write(&bad, r#"{"rw": 0.08, "radius": 1}"#).unwrap();
    assert_bad_input(
        &step(&["--params", bad.to_str().unwrap()], line),
        &["robot.json", "unknown field `radius`"],
    );
    assert_bad_input(
        &step(
            &["--params", dir.join("missing.json").to_str().unwrap()],
            line,
        ),
        &["--params", "missing.json"],
    );
    let o = step(&["--kinematics", "roll"], line);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("expected one of paper, rolling"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
