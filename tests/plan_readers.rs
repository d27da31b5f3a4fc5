//! Every command that reads a plan goes through the one reader of
//! `wip-format`: the same broken file gets the same message from `wip
//! replay`, `wip track` and `wip report`, naming the file, the field, the
//! line and the column; and none of them needs what a solve alone records
//! (multipliers, history, the echoed spec).

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wip-readers-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The paper's plan fixture (no multipliers, no history, no spec), pretty-printed.
fn fixture() -> serde_json::Value {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/wip-track/tests/data/paper-plan.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Run the three readers on `plan`; (exit code, stderr) of each.
fn readers(dir: &Path, plan: &Path) -> Vec<(Option<i32>, String)> {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenarios/nominal.json");
    let runs: [Vec<&std::ffi::OsStr>; 3] = [
        vec!["replay".as_ref(), plan.as_os_str()],
        vec![
            "track".as_ref(),
            plan.as_os_str(),
            "--scenario".as_ref(),
            scenario.as_os_str(),
        ],
        vec![
            "report".as_ref(),
            plan.as_os_str(),
            "-o".as_ref(),
            dir.join("r.html").into_os_string().leak(),
        ],
    ];
    runs.iter()
        .map(|args| {
            let out = Command::new(env!("CARGO_BIN_EXE_wip"))
                .args(args)
                .output()
                .unwrap();
            (
                out.status.code(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            )
        })
        .collect()
}

/// A named edit that breaks a plan, and the start of the message it must give.
type Breakage = (&'static str, fn(&mut serde_json::Value), &'static str);

#[test]
fn the_same_broken_plan_gets_the_same_message_from_replay_track_and_report() {
    let dir = scratch("broken");
    let cases: [Breakage; 7] = [
        (
            "short-row",
            |v| v["states"][3] = serde_json::json!([0.0, 1.0]),
            "field `states[3]`, line ",
        ),
        (
            "nan",
            |v| v["controls"][5][1] = serde_json::Value::Null,
            "field `controls[5][1]`, line ",
        ),
        (
            "lengths",
            |v| v["n_steps"] = 150.into(),
            "field `states`, line ",
        ),
        (
            "format",
            |v| v["format"] = "wip-track/1".into(),
            "field `format`, line ",
        ),
        // Bounds no robot has: refused naming the bound, not blamed on a scenario.
        (
            "no-torque",
            |v| v["bounds"]["tau_max"] = 0.into(),
            "field `bounds.tau_max`, line ",
        ),
        (
            "tilt-past-the-ground",
            |v| v["bounds"]["alpha_max"] = 1e300.into(),
            "field `bounds.alpha_max`, line ",
        ),
        (
            "negative-rate",
            |v| v["bounds"]["v_max"] = (-1).into(),
            "field `bounds.v_max`, line ",
        ),
    ];
    for (name, edit, want) in cases {
        let mut v = fixture();
        edit(&mut v);
        let plan = dir.join(format!("{name}.json"));
        std::fs::write(&plan, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let outs = readers(&dir, &plan);
        let first = &outs[0].1;
        assert!(
            first.starts_with(&format!("error: {}: {want}", plan.display())),
            "{name}: {first}"
        );
        for (code, err) in &outs {
            assert_eq!(*code, Some(2), "{name}: {err}");
            // `report` shows a spinner on stderr first; the message is its last line.
            assert_eq!(err.lines().last(), first.lines().last(), "{name}");
        }
    }
}

#[test]
fn a_plan_without_multipliers_is_read_by_every_command() {
    let dir = scratch("trimmed");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, serde_json::to_string_pretty(&fixture()).unwrap()).unwrap();
    for (code, err) in readers(&dir, &plan) {
        assert_eq!(code, Some(0), "{err}");
    }
    assert!(dir.join("r.html").exists());
}
