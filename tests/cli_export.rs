//! `wip export`: the law a robot's controller runs. Replayed through the
//! plant (the explicit model at the exported rate, from the plan's start,
//! state feedback with the exported gains, read back from the file) it stays
//! within 1 cm of the plan, on the paper task and on the lab robot of
//! `examples/lab/`; the CSV holds the JSON's numbers under headers with units.

mod common;

use common::{assert_bad_input, example, scratch, stderr, wip};
use std::path::{Path, PathBuf};
use wip_model::state::*;
use wip_model::Model;
use wip_track::export::ExportDocument;

#[allow(dead_code)] // its main is the example's
#[path = "../crates/wip-track/examples/run_export.rs"]
mod run_export;

fn plan(spec: &Path, out: &Path) -> wip_format::Plan {
    let o = wip()
        .arg("plan")
        .arg(spec)
        .arg("-o")
        .arg(out)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    wip_format::read_plan(out).unwrap()
}

fn export(plan: &Path, rate: f64, out: &Path, extra: &[&str]) -> std::process::Output {
    wip()
        .arg("export")
        .arg(plan)
        .args(["--rate", &rate.to_string(), "-o"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// The plan's position at time `t`, linear between its nodes.
fn plan_position(p: &wip_format::Plan, t: f64) -> (f64, f64) {
    let pos = (t / p.h).clamp(0.0, p.n_steps as f64);
    let k = (pos.floor() as usize).min(p.n_steps - 1);
    let s = pos - k as f64;
    let (a, b) = (&p.states[k], &p.states[k + 1]);
    (a[X] + s * (b[X] - a[X]), a[Y] + s * (b[Y] - a[Y]))
}

/// How far a replay strays: the largest distance from the plan and from the
/// law's reference over the motion, and both at the end (m).
struct Strays {
    plan: f64,
    plan_end: f64,
    reference: f64,
    reference_end: f64,
}

/// Replay the exported law from `x0` through the plant.
fn replay(law: &ExportDocument, p: &wip_format::Plan, x0: State) -> Strays {
    let plant = Model::new(law.params).unwrap();
    let states = run_export::run_law(law, &plant, x0, law.n_rows - 1).unwrap();
    let from_plan = |i: usize, x: &State| {
        let (px, py) = plan_position(p, i as f64 * law.h);
        (x[X] - px).hypot(x[Y] - py)
    };
    let from_reference = |i: usize, x: &State| (x[X] - law.x[i]).hypot(x[Y] - law.y[i]);
    let worst = |f: &dyn Fn(usize, &State) -> f64| {
        states
            .iter()
            .enumerate()
            .map(|(i, x)| f(i, x))
            .fold(0.0, f64::max)
    };
    let last = states.len() - 1;
    Strays {
        plan: worst(&from_plan),
        plan_end: from_plan(last, &states[last]),
        reference: worst(&from_reference),
        reference_end: from_reference(last, &states[last]),
    }
}

fn read_law(path: &Path) -> ExportDocument {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Plan, export at `rate` to JSON and CSV, and check the replays.
fn export_and_replay(spec: &Path, rate: f64, dir: &Path, extra: &[&str]) -> ExportDocument {
    let plan_path = dir.join("plan.json");
    let p = plan(spec, &plan_path);
    let json = dir.join("law.json");
    let o = export(&plan_path, rate, &json, extra);
    assert!(o.status.success(), "{}", stderr(&o));
    let law = read_law(&json);
    assert_eq!(law.format, "wip-export/1");
    assert_eq!((law.rate_hz, law.kinematics), (rate, p.params.kinematics));
    assert_eq!(law.n_rows, (p.duration() * rate).round() as usize + 1);
    // From the plan's start the plant follows the plan within 1 cm.
    let on = replay(&law, &p, p.states[0]);
    eprintln!(
        "{}: {rate} Hz, {} kinematics: the replay stays within {:.3e} m of the plan ({:.3e} m at the end)",
        spec.display(),
        law.kinematics,
        on.plan,
        on.plan_end
    );
    assert!(
        on.plan < 0.01 && on.plan_end < 0.01,
        "{} {}",
        on.plan,
        on.plan_end
    );
    assert!(
        on.reference < 1e-9,
        "the plant is the model the reference is of"
    );
    // The gains are the feedback: started tilted, the robot strays from the
    // reference and comes back onto it.
    let mut tilted = p.states[0];
    tilted[ALPHA] += 0.02;
    let off = replay(&law, &p, tilted);
    eprintln!(
        "  from 0.02 rad off: {:.3e} m from the reference at most, {:.3e} m at the end; {:.3e} m from the plan",
        off.reference, off.reference_end, off.plan
    );
    assert!(off.reference > 1e-3, "{}", off.reference);
    assert!(off.reference_end < 1e-3 * off.reference && off.plan < 0.02);
    // The CSV: units in the header, the JSON's numbers (shortest text, read back exactly).
    let csv = dir.join("law.csv");
    let o = export(&plan_path, rate, &csv, extra);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for name in [
        "t_s",
        "x_m",
        "wheel_left_rad_per_s",
        "tau_right_Nm",
        "K_left_alpha_Nm_per_rad",
    ] {
        assert!(header.contains(&name), "{name} in {header:?}");
    }
    assert_eq!(header.len(), 16 + 18);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), law.n_rows);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // serde_json reads a float to within an ulp (no `float_roundtrip`).
    let same = |a: f64, b: f64| (a - b).abs() <= 4e-16 * b.abs();
    for (i, r) in rows.iter().enumerate().step_by(37) {
        assert!(same(r[col("t_s")], law.t[i]));
        assert!(same(r[col("wheel_right_rad_per_s")], law.wheel_right[i]));
        assert!(same(r[col("tau_left_Nm")], law.tau_left[i]));
        assert!(same(
            r[col("K_right_theta_Nm_per_rad")],
            law.gain[i][1][THETA]
        ));
        assert!(same(
            r[col("K_left_wheel_right_Nms_per_rad")],
            law.gain[i][0][VPHI2]
        ));
    }
    law
}

#[test]
fn the_paper_tasks_law_replayed_at_100_hz_stays_within_a_centimetre() {
    let dir = scratch("export-paper");
    let law = export_and_replay(&example("paper-4-waypoints.json"), 100.0, &dir, &[]);
    // The paper's kinematics: the physical wheel speeds are twice the model's,
    // so they roll the distance the plan moves: v = rw (ωL + ωR)/2.
    let rw = law.params.rw;
    for i in (0..law.n_rows).step_by(50) {
        let v = rw * (law.wheel_left[i] + law.wheel_right[i]) / 2.0;
        assert!((v - law.v[i]).abs() < 1e-12, "{v} {}", law.v[i]);
        let motor = law.wheel_left[i] - law.alpha_dot[i];
        assert!((law.motor_left[i] - motor).abs() <= 1e-14 * motor.abs().max(1.0));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_lab_robots_law_replayed_at_200_hz_stays_within_a_centimetre() {
    let dir = scratch("export-lab");
    let law = export_and_replay(
        &example("lab/lab-route.json"),
        200.0,
        &dir,
        &["--scenario", example("lab/push.json").to_str().unwrap()],
    );
    assert_eq!(law.kinematics, wip_model::Kinematics::Rolling);
    assert_eq!(law.params.rw, 0.08);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_rates_formats_and_weights_are_named() {
    let dir = scratch("export-bad");
    let plan_path = dir.join("plan.json");
    plan(&example("straight-run.json"), &plan_path);
    let out = dir.join("law.csv");
    assert_bad_input(
        &export(&plan_path, 10.0, &out, &[]),
        &["--rate 10 Hz", "20 Hz"],
    );
    assert_bad_input(
        &export(&plan_path, 100.0, &dir.join("law.txt"), &[]),
        &["law.txt", "--format"],
    );
    let scenario = dir.join("integral.json");
    std::fs::write(&scenario, r#"{"weights": {"qi": [1, 0]}}"#).unwrap();
    assert_bad_input(
        &export(
            &plan_path,
            100.0,
            &out,
            &["--scenario", scenario.to_str().unwrap()],
        ),
        &["integral.json", "weights.qi"],
    );
    assert_bad_input(
        &export(&plan_path, 100.0, &plan_path, &[]),
        &["-o", "the plan"],
    );
    assert!(!out.exists(), "nothing written on bad input");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_plan_at_its_torque_bound_is_refused_unless_the_actuators_have_more() {
    // The minimum-time plan holds its torques at tau_max = 0.1 N m nearly
    // throughout; at 100 Hz following it needs up to 1.5 times that.
    let dir = scratch("export-bound");
    let plan_path = dir.join("plan.json");
    let p = plan(&example("min-time.json"), &plan_path);
    let out = dir.join("law.json");
    assert_bad_input(
        &export(&plan_path, 100.0, &out, &[]),
        &["plan.json", "strays", "torque limit 0.1 N m", "--tau-max"],
    );
    assert!(!out.exists());
    let o = export(&plan_path, 100.0, &out, &["--tau-max", "0.15"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let law = read_law(&out);
    assert_eq!(law.tau_max, 0.15);
    let max_tau = law
        .tau_left
        .iter()
        .chain(&law.tau_right)
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    assert!(max_tau <= 0.15 && max_tau > 0.1, "{max_tau}");
    assert!(law.plan_deviation < 0.01, "{}", law.plan_deviation);
    assert!(replay(&law, &p, p.states[0]).plan < 0.01);
    let _ = std::fs::remove_dir_all(&dir);
}

/// docs/EXPORT.md shows the example's loop as it is.
#[test]
fn the_documented_loop_is_the_examples() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/EXPORT.md")).unwrap();
    let code =
        std::fs::read_to_string(root.join("crates/wip-track/examples/run_export.rs")).unwrap();
    let start = code.find("pub fn run_law").unwrap();
    let end = start + code[start..].find("\n}\n").unwrap() + 2;
    assert!(
        doc.contains(&code[start..end]),
        "docs/EXPORT.md must show run_law as in the example"
    );
}
