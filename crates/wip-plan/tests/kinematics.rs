//! A spec's `"kinematics"` (docs/MODEL.md, "Kinematics"): it selects the
//! model the plan is solved with, the plan records it in its `params`, the
//! wheel rates that pin a pose in motion follow it, and the reachability
//! check caps the speed with it.

use std::path::Path;
use wip_model::state::{VPHI1, VPHI2};
use wip_model::{Kinematics, Model};
use wip_plan::{PlanSettings, RawMotion, Spec, SpecError};

fn straight_run(kinematics: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/straight-run.json");
    let mut raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    raw["kinematics"] = kinematics.into();
    Spec::from_json_str(&raw.to_string(), Path::new("")).unwrap()
}

#[test]
fn the_spec_chooses_the_kinematics_and_an_unknown_one_is_named() {
    assert_eq!(straight_run("paper").params.kinematics, Kinematics::Paper);
    assert_eq!(
        straight_run("rolling").params.kinematics,
        Kinematics::Rolling
    );
    let text = r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0},
                   "goal": {"t": 1, "x": 0.1, "y": 0, "theta": 0}, "kinematics": "rollin"}"#;
    match Spec::from_json_str(text, Path::new("")) {
        Err(SpecError::Json {
            path,
            line,
            message,
            ..
        }) => {
            assert_eq!((path.as_str(), line), ("kinematics", 2));
            assert!(message.contains("`rolling`"), "{message}");
        }
        other => panic!("expected a field error, got {other:?}"),
    }
    // Left out: the paper's (and a params object cannot carry it).
    let text = r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0},
                   "goal": {"t": 1, "x": 0.1, "y": 0, "theta": 0}}"#;
    let spec = Spec::from_json_str(text, Path::new("")).unwrap();
    assert_eq!(spec.params.kinematics, Kinematics::Paper);
    let text = r#"{"h": 0.05, "params": {"kinematics": "rolling"},
                   "start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 1, "x": 0.1, "y": 0, "theta": 0}}"#;
    assert!(Spec::from_json_str(text, Path::new("")).is_err());
}

#[test]
fn a_pose_in_motion_pins_the_wheel_rates_of_the_chosen_kinematics() {
    let (v, omega) = (0.4, 0.5);
    let pinned = |k: &str| {
        let mut raw = straight_run(k).raw;
        raw.goal.v = Some(RawMotion::Speed(v));
        raw.goal.omega = Some(omega);
        let spec = Spec::from_raw(raw, Path::new("")).unwrap();
        let (node, rates) = *spec.pinned_rates.last().unwrap();
        assert_eq!(node, spec.n_steps);
        (spec.params, rates)
    };
    let (paper, paper_rates) = pinned("paper");
    let (rolling, rolling_rates) = pinned("rolling");
    // Rolling wheels of radius rw at (v ∓ ω dw)/rw, written out here.
    let by_hand = [
        (v - omega * rolling.dw) / rolling.rw,
        (v + omega * rolling.dw) / rolling.rw,
    ];
    for j in 0..2 {
        assert!((rolling_rates[j] - by_hand[j]).abs() < 1e-12);
        assert!((rolling_rates[j] - 2.0 * paper_rates[j]).abs() < 1e-12);
    }
    for (p, r) in [(paper, paper_rates), (rolling, rolling_rates)] {
        let (vv, ww) = p.body_velocity(r[0], r[1]);
        assert!((vv - v).abs() < 1e-12 && (ww - omega).abs() < 1e-12);
    }
}

#[test]
fn a_rolling_plan_is_the_rolling_models_and_records_it() {
    let mut raw = straight_run("rolling").raw;
    raw.goal.v = Some(RawMotion::Speed(0.3));
    let spec = Spec::from_raw(raw, Path::new("")).unwrap();
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    assert_eq!(plan.params.kinematics, Kinematics::Rolling);
    let doc = serde_json::to_value(&plan).unwrap();
    assert_eq!(doc["params"]["kinematics"], "rolling");
    assert_eq!(doc["spec"]["kinematics"], "rolling");
    // The plan's steps are the rolling model's, not the paper's.
    let residual = |kinematics| {
        let model = Model::new(wip_model::Params {
            kinematics,
            ..plan.params
        })
        .unwrap();
        (0..plan.n_steps)
            .map(|k| {
                let next = model
                    .explicit_step(plan.h, &plan.states[k], &plan.controls[k])
                    .unwrap();
                next.iter()
                    .zip(&plan.states[k + 1])
                    .fold(0.0_f64, |a, (x, y)| a.max((x - y).abs()))
            })
            .fold(0.0_f64, f64::max)
    };
    assert!(residual(Kinematics::Rolling) < 1e-8);
    assert!(residual(Kinematics::Paper) > 1e-3);
    // It arrives at 0.3 m/s with rolling wheels: ω_j rw = 0.3 m/s.
    let last = plan.states.last().unwrap();
    for j in [VPHI1, VPHI2] {
        assert!((last[j] * plan.params.rw - 0.3).abs() < 1e-9);
    }
    // The replay steps the plan's own model.
    let replay = wip_plan::replay(&plan, 0.01).unwrap();
    assert!(replay.position_deviation[1] < 1e-9);
}

#[test]
fn the_speed_cap_follows_the_kinematics() {
    // 2.2 m in 1 s: within the paper's 2 rw v_max = 3.31 m/s, beyond rolling's 1.655 m/s.
    let text = |k: &str| {
        format!(
            r#"{{"h": 0.05, "start": {{"x": 0, "y": 0, "theta": 0}},
               "goal": {{"t": 1, "x": 2.2, "y": 0, "theta": 0}}, "kinematics": "{k}"}}"#
        )
    };
    assert!(Spec::from_json_str(&text("paper"), Path::new("")).is_ok());
    match Spec::from_json_str(&text("rolling"), Path::new("")) {
        Err(SpecError::Unreachable(message)) => {
            assert!(message.contains("rw·v_max = 1.655 m/s"), "{message}")
        }
        other => panic!("expected the goal to be unreachable, got {other:?}"),
    }
}
