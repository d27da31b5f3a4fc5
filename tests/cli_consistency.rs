//! What every command shares: a closed stdout is a normal end, outputs are
//! checked before any work and never overwrite an input, bad input exits 2,
//! `-q` everywhere, `track --fail-on-fall`, `report`'s default output.

mod common;
use common::{root, scratch, stderr, wip};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;

fn paper_plan() -> PathBuf {
    root().join("crates/wip-track/tests/data/paper-plan.json")
}

fn scenario(name: &str) -> PathBuf {
    root().join(format!("examples/scenarios/{name}.json"))
}

#[test]
fn a_closed_stdout_is_a_normal_end_for_every_command() {
    let plan = paper_plan();
    let commands: Vec<Vec<std::ffi::OsString>> = vec![
        vec!["replay".into(), plan.clone().into()],
        vec!["lqr".into(), "--paper".into()],
        vec![
            "track".into(),
            plan.clone().into(),
            "--scenario".into(),
            scenario("nominal").into(),
            "--controller".into(),
            "tvlqr".into(),
        ],
        vec!["hs071".into()],
    ];
    for args in commands {
        // The reading end is closed before the command writes anything.
        for _ in 0..2 {
            let mut child = wip()
                .args(&args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            drop(child.stdout.take());
            let out = child.wait_with_output().unwrap();
            let err = stderr(&out);
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        }
    }
}

#[test]
fn unwritable_outputs_are_refused_before_any_work_and_named() {
    let dir = scratch("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let spec = root().join("examples/paper-4-waypoints.json");
    let plan_out = dir.join("plan.json");
    // --csv under a file: the plan (-o) must not be written either (the solve never ran).
    let bad_csv = file.join("plan.csv");
    let out = wip()
        .args(["plan", "-q"])
        .arg(&spec)
        .arg("-o")
        .arg(&plan_out)
        .arg("--csv")
        .arg(&bad_csv)
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("--csv {}", bad_csv.display())) && err.contains("not a folder"),
        "{err}"
    );
    assert!(!plan_out.exists(), "nothing is solved or written");
    // -o a folder.
    let out = wip()
        .args(["plan", "-q"])
        .arg(&spec)
        .arg("-o")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("is a folder"), "{}", stderr(&out));
    // track --out-dir under a file.
    let out = wip()
        .arg("track")
        .arg(paper_plan())
        .arg("--scenario")
        .arg(scenario("nominal"))
        .arg("--out-dir")
        .arg(file.join("runs"))
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out-dir") && err.contains("a-file is not a folder"),
        "{err}"
    );
    // Two compared scenarios of one name: their --out-dir files would be one.
    let twin = dir.join("twin.json");
    std::fs::copy(scenario("push"), &twin).unwrap();
    let out = wip()
        .args(["track", "--compare", "--controller", "tvlqr"])
        .arg(paper_plan())
        .arg("--scenario")
        .arg(scenario("push"))
        .arg("--scenario")
        .arg(&twin)
        .arg("--out-dir")
        .arg(dir.join("runs"))
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("twin.json") && err.contains("both named \"push\""),
        "{err}"
    );
    assert!(!dir.join("runs").exists(), "nothing is run or written");
    // report -o under a file; replay -o under a file.
    for args in [
        vec!["report".into(), paper_plan().into_os_string()],
        vec!["replay".into(), paper_plan().into_os_string()],
    ] {
        let out = wip()
            .args(&args)
            .arg("-o")
            .arg(file.join("x.out"))
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("-o ") && err.contains("not a folder"), "{err}");
    }
}

#[test]
fn outputs_never_overwrite_inputs_or_each_other() {
    let dir = scratch("inputs");
    let plan = dir.join("plan.json");
    std::fs::copy(paper_plan(), &plan).unwrap();
    let before = std::fs::read(&plan).unwrap();
    let spec = dir.join("spec.json");
    std::fs::copy(root().join("examples/paper-4-waypoints.json"), &spec).unwrap();
    let spec_before = std::fs::read(&spec).unwrap();
    let other_spelling = dir.join(".").join("plan.json");
    let cases: Vec<(Vec<std::ffi::OsString>, &str)> = vec![
        (
            vec![
                "report".into(),
                plan.clone().into(),
                "-o".into(),
                other_spelling.into(),
            ],
            "that is the plan",
        ),
        (
            vec![
                "track".into(),
                plan.clone().into(),
                "--scenario".into(),
                scenario("nominal").into(),
                "-o".into(),
                plan.clone().into(),
            ],
            "that is the plan",
        ),
        (
            vec![
                "plan".into(),
                spec.clone().into(),
                "-o".into(),
                spec.clone().into(),
            ],
            "that is the spec",
        ),
        (
            vec![
                "plan".into(),
                spec.clone().into(),
                "-o".into(),
                dir.join("p.json").into(),
                "--csv".into(),
                dir.join("p.json").into(),
            ],
            "-o and --csv are the same file",
        ),
        (
            vec![
                "plan".into(),
                spec.clone().into(),
                "--init".into(),
                plan.clone().into(),
                "-o".into(),
                plan.clone().into(),
            ],
            "that is the warm-start plan",
        ),
    ];
    for (args, want) in cases {
        let out = wip().args(&args).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(want) && err.contains("refusing") || err.contains(want),
            "{err}"
        );
    }
    assert_eq!(
        std::fs::read(&plan).unwrap(),
        before,
        "the plan is untouched"
    );
    assert_eq!(
        std::fs::read(&spec).unwrap(),
        spec_before,
        "the spec is untouched"
    );
    assert!(!dir.join("p.json").exists());
}

#[test]
fn step_exits_2_on_bad_input_and_1_on_a_step_without_solution() {
    let run = |input: &str| {
        let mut child = wip()
            .arg("step")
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
    };
    let good = r#"{"h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0, 0]}"#;
    assert_eq!(run(&format!("{good}\n")).status.code(), Some(0));
    let out = run(&format!("{good}\nnot json\n"));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let replies = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        replies.lines().nth(1).unwrap().contains("line 2"),
        "{replies}"
    );
    // Partial params over the default robot, an unknown one named.
    let out =
        run(r#"{"params": {"radius": 1}, "h": 0.05, "state": [0,0,0,0,0,0,0,0,0], "tau": [0,0]}"#);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stdout).contains("unknown field `radius`"));
    let no_root = r#"{"h": 0.05, "state": [0,0,0,1,0,0,300,0,0], "tau": [0,0]}"#;
    assert_eq!(run(no_root).status.code(), Some(1));
}

#[test]
fn track_is_quiet_with_q_and_fail_on_fall_exits_3() {
    let dir = scratch("fall");
    let base = |extra: &[&str]| {
        wip()
            .arg("track")
            .arg(paper_plan())
            .arg("--scenario")
            .arg(scenario("nominal"))
            .args(extra)
            .output()
            .unwrap()
    };
    let out = base(
        &["--controller", "open-loop", "-q", "-o"]
            .iter()
            .copied()
            .chain([dir.join("ol.json").to_str().unwrap()])
            .collect::<Vec<_>>(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stdout.is_empty(), "-q prints nothing");
    let doc = wip_format::read_track(&dir.join("ol.json")).unwrap();
    assert!(doc.metrics.fell, "open loop falls on the paper's plan");
    let out = base(&["--controller", "open-loop", "-q", "--fail-on-fall"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let out = base(&["--controller", "tvlqr", "-q", "--fail-on-fall"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn report_has_a_default_output_beside_plans_default() {
    let dir = scratch("report-default");
    let plan = dir.join("paper.plan.json");
    std::fs::copy(paper_plan(), &plan).unwrap();
    let out = wip()
        .current_dir(&dir)
        .args(["report", "-q", "paper.plan.json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let page = std::fs::read_to_string(dir.join("out/paper.report.html")).unwrap();
    assert!(page.contains("id=\"fig-xy\""));
}

#[test]
fn shipped_scenarios_take_the_torque_bound_from_the_plan() {
    // No shipped scenario hard-codes the default robot's bound.
    for entry in std::fs::read_dir(root().join("examples/scenarios")).unwrap() {
        let path = entry.unwrap().path();
        let sc =
            wip_track::Scenario::from_json_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(sc.plant.tau_max, None, "{}", path.display());
    }
    // A plan with a 5 N m bound: saturation clamps at 5 N m, not at 0.1.
    let dir = scratch("saturation");
    let mut plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(paper_plan()).unwrap()).unwrap();
    plan["bounds"]["tau_max"] = 5.0.into();
    let plan_path = dir.join("strong.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let result = dir.join("sat.json");
    let out = wip()
        .arg("track")
        .arg(&plan_path)
        .arg("--scenario")
        .arg(scenario("saturation"))
        .arg("-q")
        .arg("-o")
        .arg(&result)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let doc = wip_format::read_track(&result).unwrap();
    let peak = doc
        .controls
        .iter()
        .flatten()
        .fold(0.0f64, |m, u| m.max(u.abs()));
    assert!(peak > 0.1, "the push needs more than 0.1 N m: {peak}");
    assert!(!doc.metrics.fell);
}

#[test]
fn paths_in_files_are_relative_to_the_file_and_on_the_command_line_to_the_working_directory() {
    let dir = scratch("paths");
    std::fs::create_dir_all(dir.join("specs")).unwrap();
    let spec = std::fs::read_to_string(root().join("examples/paper-4-waypoints.json")).unwrap();
    std::fs::write(dir.join("specs/paper.json"), &spec).unwrap();
    std::fs::write(dir.join("specs/robot.json"), r#"{"mb": 0.277}"#).unwrap();
    let plan = |cwd: &Path, args: &[&str]| {
        let out = wip()
            .current_dir(cwd)
            .args(["plan", "-q"])
            .args(args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let text = std::fs::read_to_string(cwd.join(args[args.len() - 1])).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()
    };
    // The README's workflow: plan into out/, then warm-start from it.
    plan(&dir, &["specs/paper.json", "-o", "out/plan.json"]);
    // On the command line: relative to the working directory.
    let warm = plan(
        &dir,
        &[
            "specs/paper.json",
            "--init",
            "out/plan.json",
            "-o",
            "out/warm.json",
        ],
    );
    assert!(
        warm["iterations"].as_u64().unwrap() <= 2,
        "{}",
        warm["iterations"]
    );
    // In the spec: relative to the spec's folder, like "params".
    let mut v: serde_json::Value = serde_json::from_str(&spec).unwrap();
    v["init"] = serde_json::json!({"plan": "../out/plan.json"});
    v["params"] = "robot.json".into();
    std::fs::write(dir.join("specs/warm.json"), v.to_string()).unwrap();
    let warm = plan(&dir, &["specs/warm.json", "-o", "out/warm2.json"]);
    assert!(
        warm["iterations"].as_u64().unwrap() <= 2,
        "{}",
        warm["iterations"]
    );
}
