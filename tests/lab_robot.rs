//! A lab robot (`tests/data/lab/`: 4 kg, wheels of 0.08 m,
//! 1.5 N m, 20 rad/s, 0.3 rad, 3 waypoints and 3 discs, N = 400) plans, and
//! tracks with saturation on under a push with every closed-loop controller
//! without a fall, on the default weights: the paper robot's scaled to this
//! one by Bryson's rule. With the paper robot's weights as they are, the
//! same push knocks the LQR designs over once their torque is clamped.

mod common;

use common::{root, scratch, stderr, wip};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn lab(name: &str) -> PathBuf {
    root().join("tests/data/lab").join(name)
}

/// The compare table of `controllers` on `scenarios` as JSON.
fn compare(plan: &Path, scenarios: &[PathBuf], controllers: &str, out: &Path) -> Value {
    let mut cmd = wip();
    cmd.arg("track")
        .arg(plan)
        .args(["--compare", "-q", "--controller", controllers]);
    for s in scenarios {
        cmd.arg("--scenario").arg(s);
    }
    let run = cmd.arg("-o").arg(out).output().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn the_lab_robot_plans_and_every_closed_loop_controller_tracks_it_saturated() {
    let dir = scratch("lab-robot");
    let plan = dir.join("lab.plan.json");
    let out = wip()
        .arg("plan")
        .arg(lab("lab.json"))
        .args(["-q", "-o"])
        .arg(&plan)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(doc["converged"], true);
    assert_eq!(doc["n_steps"], 400);
    assert_eq!(doc["params"]["mb"], 4.0);

    let scenarios = [lab("push.json"), lab("push-noise-mismatch.json")];
    let table = compare(
        &plan,
        &scenarios,
        "lqr-rest,tvlqr,tvlqr-dob,nmpc",
        &dir.join("compare.json"),
    );
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for row in rows {
        for (controller, cell) in row["controllers"].as_object().unwrap() {
            let at = format!("{} / {controller}", row["scenario"]);
            assert_eq!(cell["actuator"]["saturate"], true, "{at}");
            assert_eq!(cell["actuator"]["tau_max"], 1.5, "{at}");
            assert_eq!(cell["n_fell"], 0, "{at}: {cell}");
            let worst = &cell["worst"];
            assert!(worst["max_abs_torque"].as_f64().unwrap() <= 1.5, "{at}");
            assert!(
                worst["final_position_error"].as_f64().unwrap() < 0.02,
                "{at}: {worst}"
            );
        }
    }

    // The paper robot's weights, unscaled: the clamped LQR designs fall.
    let unscaled = dir.join("unscaled.json");
    std::fs::write(
        &unscaled,
        r#"{"name": "lab-push-paper-weights", "pushes": [{"t": 3.0, "d_valpha": 1.0}],
            "weights": {"q": [1e4, 1e4, 1e3, 1e3, 0, 0, 10, 0.01, 0.01], "r": [1, 1]}}"#,
    )
    .unwrap();
    let table = compare(
        &plan,
        &[unscaled],
        "lqr-rest,tvlqr",
        &dir.join("unscaled-compare.json"),
    );
    for (controller, cell) in table["rows"][0]["controllers"].as_object().unwrap() {
        assert_eq!(cell["n_fell"], 1, "{controller}: {cell}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
