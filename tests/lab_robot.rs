//! The lab robot (`examples/lab/`: 4 kg, wheels of 0.08 m, 1.5 N m,
//! 20 rad/s, 0.3 rad, 3 waypoints and 3 discs, N = 400, rolling kinematics)
//! end to end, as a user runs it: it plans; every closed-loop controller
//! tracks it under a push with the torque clamped at the plan's limit
//! without a fall, on the default weights (the paper robot's scaled to this
//! one by Bryson's rule); and the law `wip export` writes, replayed through
//! the plant at the exported rate, stays within 1 cm of the plan.

mod common;

use common::{example, scratch, stderr, wip};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use wip_model::state::{X, Y};
use wip_model::Model;
use wip_track::export::ExportDocument;

#[allow(dead_code)] // its main is the example's
#[path = "../crates/wip-track/examples/run_export.rs"]
mod run_export;

/// The closed-loop controllers that design for the robot at hand
/// (`paper-lqr` is the paper's continuous-time gain, which falls on this
/// robot without any push, as on the paper's).
const CLOSED_LOOP: &str = "lqr-rest,tvlqr,tvlqr-dob,nmpc";

fn lab(name: &str) -> PathBuf {
    example("lab").join(name)
}

/// The lab route planned once for every test of this file.
fn lab_plan() -> &'static Path {
    static PLAN: OnceLock<PathBuf> = OnceLock::new();
    PLAN.get_or_init(|| {
        let plan = scratch("lab-robot-plan").join("lab.plan.json");
        let out = wip()
            .arg("plan")
            .arg(lab("lab-route.json"))
            .args(["-q", "-o"])
            .arg(&plan)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        plan
    })
}

/// The compare table of `controllers` on `scenarios` as JSON.
fn compare(scenarios: &[PathBuf], controllers: &str, out: &Path) -> Value {
    let mut cmd = wip();
    cmd.arg("track")
        .arg(lab_plan())
        .args(["--compare", "-q", "--controller", controllers]);
    for s in scenarios {
        cmd.arg("--scenario").arg(s);
    }
    let run = cmd.arg("-o").arg(out).output().unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// The plan's position at time `t`, linear between its nodes.
fn plan_position(p: &wip_format::Plan, t: f64) -> (f64, f64) {
    let pos = (t / p.h).clamp(0.0, p.n_steps as f64);
    let k = (pos.floor() as usize).min(p.n_steps - 1);
    let s = pos - k as f64;
    let (a, b) = (&p.states[k], &p.states[k + 1]);
    (a[X] + s * (b[X] - a[X]), a[Y] + s * (b[Y] - a[Y]))
}

#[test]
fn the_lab_robot_plans_tracks_a_push_clamped_with_every_controller_and_exports_a_law_within_a_centimetre(
) {
    let dir = scratch("lab-robot");
    let plan = wip_format::read_plan(lab_plan()).unwrap();
    assert!(plan.converged);
    assert_eq!(plan.n_steps, 400);
    assert_eq!(plan.params.mb, 4.0);
    assert_eq!(plan.params.kinematics, wip_model::Kinematics::Rolling);
    assert_eq!(
        (
            plan.bounds.tau_max,
            plan.bounds.v_max,
            plan.bounds.alpha_max
        ),
        (1.5, 20.0, 0.3)
    );

    // Every closed-loop controller, the torque clamped at the plan's limit.
    let scenarios = [lab("push.json"), lab("push-noise-mismatch.json")];
    let table = compare(&scenarios, CLOSED_LOOP, &dir.join("compare.json"));
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let mut clamped = 0;
    for row in rows {
        let cells = row["controllers"].as_object().unwrap();
        assert_eq!(cells.len(), 4);
        for (controller, cell) in cells {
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
            clamped += worst["steps_over_torque_limit"].as_u64().unwrap();
        }
    }
    assert!(clamped > 0, "the push drives the torque to its limit");

    // The exported law, replayed through the plant at its rate.
    let law_path = dir.join("law.json");
    let out = wip()
        .arg("export")
        .arg(lab_plan())
        .args(["--rate", "200", "-q", "-o"])
        .arg(&law_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let law: ExportDocument =
        serde_json::from_str(&std::fs::read_to_string(&law_path).unwrap()).unwrap();
    assert_eq!((law.rate_hz, law.h), (200.0, 0.005));
    assert_eq!(law.params.kinematics, wip_model::Kinematics::Rolling);
    let plant = Model::new(law.params).unwrap();
    let states = run_export::run_law(&law, &plant, plan.states[0], law.n_rows - 1).unwrap();
    assert_eq!(states.len(), law.n_rows);
    let strays = states
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let (px, py) = plan_position(&plan, i as f64 * law.h);
            (x[X] - px).hypot(x[Y] - py)
        })
        .fold(0.0, f64::max);
    eprintln!("the lab robot's law at 200 Hz stays within {strays:.3e} m of the plan");
    assert!(strays < 0.01, "{strays}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_paper_robots_weights_unscaled_let_the_clamped_lqr_designs_fall_where_the_scaled_hold() {
    let dir = scratch("lab-robot-weights");
    // The lab push with the paper robot's weights as they are.
    let push: Value =
        serde_json::from_str(&std::fs::read_to_string(lab("push.json")).unwrap()).unwrap();
    let mut unscaled = push.clone();
    unscaled["name"] = "lab-push-paper-weights".into();
    unscaled["weights"] = serde_json::json!({
        "q": [1e4, 1e4, 1e3, 1e3, 0, 0, 10, 0.01, 0.01], "r": [1, 1]});
    let path = dir.join("unscaled.json");
    std::fs::write(&path, unscaled.to_string()).unwrap();
    let table = compare(
        &[lab("push.json"), path],
        "lqr-rest,tvlqr",
        &dir.join("compare.json"),
    );
    let rows = table["rows"].as_array().unwrap();
    for (controller, cell) in rows[0]["controllers"].as_object().unwrap() {
        assert_eq!(cell["n_fell"], 0, "scaled, {controller}: {cell}");
    }
    for (controller, cell) in rows[1]["controllers"].as_object().unwrap() {
        assert_eq!(cell["n_fell"], 1, "unscaled, {controller}: {cell}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
