//! The closed-loop targets on the paper's task plan (a fixture written by
//! `wip plan examples/paper-4-waypoints.json`, explicit model, h = 0.05 s,
//! N = 160; its tilt reaches 0.30 rad and its wheel rates 43 rad/s).

use wip_track::lqr::FinalPhase;
use wip_track::{run_seeds, simulate, Controller, ControllerKind, Push, Scenario};
use wip_track::{Design, Disturbances, Plant};

mod common;
use common::{plan, scenario};

fn mismatch() -> std::collections::BTreeMap<String, f64> {
    [("mb".to_string(), 1.2), ("b".to_string(), 1.1)]
        .into_iter()
        .collect()
}

fn one(kind: ControllerKind, sc: &Scenario) -> wip_track::Run {
    let c = Controller::design(kind, plan(), sc).unwrap();
    simulate(plan(), &c, sc, sc.run.seed).unwrap()
}

#[test]
fn the_fixture_is_a_solution_of_the_explicit_model() {
    assert!(plan().max_dynamics_residual().unwrap() < 1e-8);
}

#[test]
fn nominal_tvlqr_follows_to_a_micrometre_while_open_loop_falls() {
    let sc = Scenario::default();
    let tv = one(ControllerKind::Tvlqr, &sc);
    assert!(
        !tv.metrics.fell && tv.metrics.max_position_error <= 1e-6,
        "{:?}",
        tv.metrics
    );
    let ol = one(ControllerKind::OpenLoop, &sc);
    assert!(ol.metrics.fell, "{:?}", ol.metrics);
}

#[test]
fn push_of_2_rad_s_at_1_s() {
    let sc = scenario(r#"{"pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#);
    let m = one(ControllerKind::Tvlqr, &sc).metrics;
    assert!(!m.fell && m.final_position_error <= 0.01, "{m:?}");
}

#[test]
fn torque_noise_20_seeds() {
    let sc = scenario(r#"{"torque_noise": 0.005}"#);
    let c = Controller::design(ControllerKind::Tvlqr, plan(), &sc).unwrap();
    let s = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
    assert!(
        s.n_fell == 0 && s.worst.final_position_error <= 0.05,
        "{s:?}"
    );
}

#[test]
fn parameter_mismatch() {
    let sc = scenario(r#"{"plant_scale": {"mb": 1.2, "b": 1.1}}"#);
    let m = one(ControllerKind::Tvlqr, &sc).metrics;
    assert!(!m.fell && m.final_position_error <= 0.05, "{m:?}");
}

#[test]
fn mismatch_push_and_noise_20_seeds() {
    let sc = scenario(
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 1.0}], "torque_noise": 0.005}"#,
    );
    let c = Controller::design(ControllerKind::Tvlqr, plan(), &sc).unwrap();
    let s = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
    assert!(
        s.n_fell == 0 && s.worst.final_position_error <= 0.15,
        "{s:?}"
    );
    // The final-phase design halves the median and also survives a 2 rad/s push.
    let mut fin = Scenario {
        disturbances: Disturbances {
            pushes: vec![Push {
                t: 1.0,
                d_valpha: 2.0,
            }],
            ..sc.clone().disturbances
        },
        ..sc.clone()
    };
    fin.design.weights.q = Some([1e4, 1e4, 1e3, 1e4, 0.0, 0.0, 100.0, 1e-2, 1e-2]);
    fin.design.weights.qi = [3e5, 3e3];
    fin.design.weights.final_phase = Some(FinalPhase {
        duration: 1.5,
        position_scale: 3.0,
    });
    let c = Controller::design(ControllerKind::Tvlqr, plan(), &fin).unwrap();
    let f = run_seeds(plan(), &c, &fin, 20).unwrap().summary;
    assert!(f.n_fell == 0, "{f:?}");
    assert!(
        f.median.final_position_error < 0.5 * s.median.final_position_error,
        "{f:?} vs {s:?}"
    );
}

#[test]
fn a_finer_plant_with_the_controller_at_the_plant_rate() {
    let sc = scenario(r#"{"substeps": 10, "controller_rate": "plant"}"#);
    let m = one(ControllerKind::Tvlqr, &sc).metrics;
    assert!(!m.fell && m.final_position_error <= 0.05, "{m:?}");
}

#[test]
fn the_papers_gain_falls_at_the_plans_rate() {
    assert!(
        one(ControllerKind::PaperLqr, &Scenario::default())
            .metrics
            .fell
    );
}

#[test]
fn a_finer_plant_at_the_plans_rate_needs_gains_designed_for_it() {
    let sc = scenario(r#"{"substeps": 10, "design_substeps": 10}"#);
    let m = one(ControllerKind::Tvlqr, &sc).metrics;
    assert!(!m.fell && m.final_position_error <= 0.05, "{m:?}");
}

/// The go-beyond design: heavier tilt weights, a terminal cost on the final
/// pose and the disturbance observer (examples/scenarios/mismatch-push-noise-dob.json).
fn dob_scenario(push: f64) -> Scenario {
    let mut sc = Scenario {
        plant: Plant {
            plant_scale: mismatch(),
            ..Default::default()
        },
        disturbances: Disturbances {
            pushes: vec![Push {
                t: 1.0,
                d_valpha: push,
            }],
            torque_noise: 0.005,
            ..Default::default()
        },
        design: Design {
            controller: ControllerKind::TvlqrDob,
            ..Default::default()
        },
        ..Scenario::default()
    };
    sc.design.weights.q = Some([1e4, 1e4, 1e3, 1e4, 0.0, 0.0, 100.0, 1e-2, 1e-2]);
    // Torque weights large enough to matter (below ~1e3 the gains are those of
    // cheap control and ring at the Nyquist rate under the mismatch).
    sc.design.weights.r = Some([1e4, 1e4]);
    sc.design.weights.terminal_pose = [3e7, 3e7, 3e6];
    sc.design.observer.time_constant = 0.5;
    sc
}

#[test]
fn the_observer_design_brings_mismatch_push_and_noise_under_2_cm() {
    // Measured (20 seeds): worst 8.8e-3 m, median 4.4e-3 m with either push
    // (the push's effect has died out by the end; the last steps' noise is
    // what is left); plain tvlqr with the default weights: worst 5.2e-2 m.
    // Over 400 more seeds (from 1000, 5000, 9000) it never fell, worst 1.7e-2 m.
    for push in [1.0, 2.0] {
        let sc = dob_scenario(push);
        let c = Controller::design(ControllerKind::TvlqrDob, plan(), &sc).unwrap();
        let s = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
        assert!(
            s.n_fell == 0 && s.worst.final_position_error < 0.02,
            "push {push}: {s:?}"
        );
    }
}

#[test]
fn the_observer_alone_helps_and_the_terminal_cost_alone_helps() {
    // Each half of the design on its own, on push 1 (20 seeds): the observer
    // with the plain weights and tvlqr with the terminal cost both beat tvlqr
    // with the same weights; measured worst 1.29e-1 m (tvlqr without the
    // terminal cost), 8.0e-2 m with the observer, 1.03e-2 m with the terminal cost.
    let sc = dob_scenario(1.0);
    let worst = |kind: ControllerKind, sc: &Scenario| {
        let c = Controller::design(kind, plan(), sc).unwrap();
        let s = run_seeds(plan(), &c, sc, 20).unwrap().summary;
        assert_eq!(s.n_fell, 0, "{kind}: {s:?}");
        s.worst.final_position_error
    };
    let mut plain = sc.clone();
    plain.design.weights.terminal_pose = [0.0; 3];
    let base = worst(ControllerKind::Tvlqr, &plain);
    assert!(worst(ControllerKind::TvlqrDob, &plain) < base);
    assert!(worst(ControllerKind::Tvlqr, &sc) < base);
}

#[test]
fn the_observer_design_still_holds_with_saturation_at_the_plans_bound() {
    // tau_max 0.1 N m (the plan's bound; its torques peak at 0.041): measured
    // worst 8.7e-3 m, as without saturation. At 0.07 N m it starts to fall.
    let mut sc = dob_scenario(2.0);
    sc.plant.saturate = true;
    sc.plant.tau_max = Some(0.1);
    let c = Controller::design(ControllerKind::TvlqrDob, plan(), &sc).unwrap();
    let s = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
    assert!(
        s.n_fell == 0 && s.worst.final_position_error < 0.02,
        "{s:?}"
    );
}

#[test]
fn adapting_mass_and_arm_lowers_the_median_with_the_push_of_1_rad_s() {
    // examples/scenarios/mismatch-push-noise-adaptive.json. Measured (20 seeds):
    // worst 7.8e-3 m, median 2.7e-3 m against the plain observer's 8.7e-3 and
    // 4.4e-3 m. Not the shipped default: with the 2 rad/s push it fell on
    // 1–2 of 100 held-out seeds where the plain observer never did.
    let mut sc = dob_scenario(1.0);
    let c = Controller::design(ControllerKind::TvlqrDob, plan(), &sc).unwrap();
    let plain = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
    sc.design.observer.adapt = true;
    let c = Controller::design(ControllerKind::TvlqrDob, plan(), &sc).unwrap();
    let s = run_seeds(plan(), &c, &sc, 20).unwrap().summary;
    assert!(
        s.n_fell == 0 && s.worst.final_position_error < 0.02,
        "{s:?}"
    );
    assert!(
        s.median.final_position_error < plain.median.final_position_error,
        "{s:?} vs {plain:?}"
    );
}
