//! Closed-loop targets (nominal, push, noise, mismatch) on a dynamically
//! consistent stand-in for a plan (the explicit model driven along a curve and
//! back to rest, 160 steps of 0.05 s on MODEL.md's robot); the planner's task
//! plan is checked the same way in `paper_plan.rs`.

use std::sync::OnceLock;
use wip_model::state::{ALPHA, THETA};
use wip_model::{Model, Params};
use wip_track::lqr::{design_paper_lqr, design_rest_lqr, design_tvlqr, sampled_stability};
use wip_track::reference::synthetic_reference;
use wip_track::{run_seeds, simulate, Controller, ControllerKind, Reference, Scenario, TrackError};
use wip_track::{Design, Plant};

/// A scenario written as in a scenario file (JSON; every other field at its default).
fn scenario(json: &str) -> Scenario {
    Scenario::from_json_str(json).expect("a valid scenario")
}

fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| synthetic_reference(Params::default(), 0.05, 160).unwrap())
}

fn run(kind: ControllerKind, sc: &Scenario) -> wip_track::Run {
    let c = Controller::design(kind, reference(), sc).unwrap();
    simulate(reference(), &c, sc, sc.run.seed).unwrap()
}

#[test]
fn the_reference_moves_and_ends_near_rest() {
    let r = reference();
    let end = r.states.last().unwrap();
    let start = &r.states[0];
    assert!(
        ((end[0] - start[0]).powi(2) + (end[1] - start[1]).powi(2)).sqrt() > 0.5,
        "it must travel"
    );
    assert!((end[THETA] - start[THETA]).abs() > 0.3, "it must turn");
    assert!(
        end[6..].iter().all(|v| v.abs() < 1e-4),
        "it must end close to rest: {end:?}"
    );
    assert!(
        r.max_dynamics_residual().unwrap() == 0.0,
        "a rollout is its own model's trajectory"
    );
}

#[test]
fn nominal_tvlqr_follows_and_open_loop_diverges_from_a_tiny_perturbation() {
    let sc = scenario(r#"{"pushes": [{"t": 0.0, "d_valpha": 1e-6}]}"#);
    let tv = run(ControllerKind::Tvlqr, &sc);
    assert!(!tv.metrics.fell);
    assert!(tv.metrics.max_position_error <= 1e-6, "{:?}", tv.metrics);
    let ol = run(ControllerKind::OpenLoop, &sc);
    assert!(ol.metrics.fell, "open loop must fall: {:?}", ol.metrics);
    let t_fall = ol.metrics.fell_at.unwrap();
    assert!(
        t_fall > 0.3 && t_fall < 3.0,
        "a 1e-6 rad/s seed grows at the pendulum's rate: fell at {t_fall}"
    );
}

#[test]
fn tvlqr_survives_a_push_of_2_rad_s() {
    let sc = scenario(r#"{"pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#);
    let r = run(ControllerKind::Tvlqr, &sc);
    assert!(!r.metrics.fell, "{:?}", r.metrics);
    assert!(r.metrics.final_position_error <= 0.01, "{:?}", r.metrics);
    // The push is really there: the tilt rate jumps by 2 rad/s at t = 1 s.
    let k = r.t.iter().position(|&t| (t - 1.0).abs() < 1e-9).unwrap();
    assert!((r.states[k][6] - r.reference[k][6] - 2.0).abs() < 0.1);
    // And it would have knocked the open loop over.
    assert!(run(ControllerKind::OpenLoop, &sc).metrics.fell);
}

#[test]
fn torque_noise_over_20_seeds_is_reproducible_and_never_falls() {
    let sc = scenario(r#"{"torque_noise": 0.005}"#);
    let c = Controller::design(ControllerKind::Tvlqr, reference(), &sc).unwrap();
    let runs = run_seeds(reference(), &c, &sc, 20).unwrap();
    assert_eq!(runs.summary.n_fell, 0);
    assert!(
        runs.summary.worst.final_position_error <= 0.05,
        "{:?}",
        runs.summary
    );
    // Same seed, same run; another seed, another run.
    let a = simulate(reference(), &c, &sc, 7).unwrap();
    let b = simulate(reference(), &c, &sc, 7).unwrap();
    let d = simulate(reference(), &c, &sc, 8).unwrap();
    assert_eq!(a.states, b.states);
    assert_ne!(a.states, d.states);
    assert_eq!(runs.metrics[7], a.metrics);
}

// Seeds are bounded and streamed; the worst and the median
// runs are kept in full, every other run only by its metrics.
#[test]
fn seed_runs_keep_the_worst_and_the_median_run_and_are_bounded() {
    let sc = scenario(r#"{"torque_noise": 0.005, "seed": 3}"#);
    let c = Controller::design(ControllerKind::Tvlqr, reference(), &sc).unwrap();
    let runs = run_seeds(reference(), &c, &sc, 9).unwrap();
    assert_eq!(runs.worst.seed, runs.summary.worst_seed);
    assert_eq!(
        runs.worst.metrics,
        simulate(reference(), &c, &sc, runs.worst.seed)
            .unwrap()
            .metrics
    );
    let mut finals: Vec<f64> = runs
        .metrics
        .iter()
        .map(|m| m.final_position_error)
        .collect();
    finals.sort_by(f64::total_cmp);
    assert_eq!(runs.median.metrics.final_position_error, finals[4]);
    assert_eq!(
        runs.median.metrics,
        runs.metrics[(runs.median.seed - 3) as usize]
    );
    assert!(!runs.median.states.is_empty());
    for n in [0, wip_track::MAX_SEEDS + 1, usize::MAX] {
        let e = run_seeds(reference(), &c, &sc, n).unwrap_err();
        assert!(e.to_string().contains("between 1 and 100000"), "{e}");
    }
}

#[test]
fn parameter_mismatch_stays_up() {
    let sc = scenario(r#"{"plant_scale": {"mb": 1.2, "b": 1.1}}"#);
    let r = run(ControllerKind::Tvlqr, &sc);
    assert!(
        !r.metrics.fell && r.metrics.final_position_error <= 0.05,
        "{:?}",
        r.metrics
    );
    // The plant really differs: the open loop does not replay the plan.
    let ol = run(ControllerKind::OpenLoop, &sc);
    assert!(ol.metrics.fell || ol.metrics.max_position_error > 1e-3);
}

#[test]
fn mismatch_push_and_noise_over_20_seeds() {
    let sc = scenario(
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 1.0}], "torque_noise": 0.005}"#,
    );
    let c = Controller::design(ControllerKind::Tvlqr, reference(), &sc).unwrap();
    let runs = run_seeds(reference(), &c, &sc, 20).unwrap();
    assert_eq!(runs.summary.n_fell, 0);
    assert!(
        runs.summary.worst.final_position_error <= 0.15,
        "{:?}",
        runs.summary
    );
}

#[test]
fn saturation_bounds_the_commanded_torque() {
    let sc =
        scenario(r#"{"saturate": true, "tau_max": 0.02, "pushes": [{"t": 1.0, "d_valpha": 1.0}]}"#);
    let r = run(ControllerKind::Tvlqr, &sc);
    assert!(r.controls.iter().flatten().all(|u| u.abs() <= 0.02 + 1e-15));
    let unsat = run(
        ControllerKind::Tvlqr,
        &Scenario {
            plant: Plant {
                saturate: false,
                ..sc.clone().plant
            },
            ..sc.clone()
        },
    );
    assert!(
        unsat.controls.iter().flatten().any(|u| u.abs() > 0.02),
        "the limit must bind in this test"
    );
}

/// Saturation is the default (a real actuator clamps), at the plan's bound
/// when the scenario gives none; the unsaturated study is `"saturate":
/// false`. Either way the run counts the plant steps whose command was past
/// the limit and its largest torque, recounted here from the series.
#[test]
fn saturation_is_the_default_and_the_steps_over_the_limit_are_counted() {
    let push = r#""pushes": [{"t": 1.0, "d_valpha": 1.0}], "tau_max": 0.02"#;
    let clamped = run(ControllerKind::Tvlqr, &scenario(&format!("{{{push}}}")));
    assert!(clamped.actuator.saturate && clamped.actuator.tau_max == 0.02);
    let largest = |r: &wip_track::Run| {
        r.controls
            .iter()
            .flatten()
            .fold(0.0f64, |m, u| m.max(u.abs()))
    };
    assert!(largest(&clamped) <= 0.02, "{}", largest(&clamped));
    assert_eq!(clamped.metrics.max_abs_torque, largest(&clamped));
    assert!(clamped.metrics.steps_over_torque_limit > 0);
    let free = run(
        ControllerKind::Tvlqr,
        &scenario(&format!(r#"{{{push}, "saturate": false}}"#)),
    );
    assert!(!free.actuator.saturate);
    let over = free
        .controls
        .iter()
        .filter(|u| u.iter().any(|v| v.abs() > 0.02 * (1.0 + 1e-6)))
        .count();
    assert!(over > 0, "the limit must bind in this test");
    assert_eq!(free.metrics.steps_over_torque_limit, over);
    assert_eq!(free.metrics.max_abs_torque, largest(&free));
    // Without a torque limit anywhere: the default bound, 0.1 N m.
    assert_eq!(
        run(ControllerKind::Tvlqr, &scenario("{}")).actuator.tau_max,
        0.1
    );
}

/// A plant driven out of range (torque noise of 1 kN m on a 0.3 kg robot)
/// ends as a fall with its cause, its series ending at its last finite
/// state: no NaN among the figures (it was shown as 0), no "stays up".
#[test]
fn a_plant_driven_out_of_range_falls_with_its_cause_and_finite_figures() {
    let r = run(
        ControllerKind::Tvlqr,
        &scenario(r#"{"torque_noise": 1000, "alpha_fall": 1.5707963267948966}"#),
    );
    let m = r.metrics;
    assert!(m.fell && m.fell_at.is_some(), "{m:?}");
    assert!(
        matches!(
            m.fall_cause,
            Some(
                wip_format::FallCause::NotFinite
                    | wip_format::FallCause::NoStep
                    | wip_format::FallCause::Tilt
            )
        ),
        "{m:?}"
    );
    assert!(r.states.iter().flatten().all(|v| v.is_finite()));
    for v in [
        m.final_position_error,
        m.max_position_error,
        m.final_heading_error,
        m.max_abs_alpha,
    ] {
        assert!(v.is_finite(), "{m:?}");
    }
    assert_eq!(r.controls.len() + 1, r.states.len());
}

/// More plant steps than a run may hold are refused before anything is
/// allocated, with the figures (a 20000-step plan at 10000 substeps asked
/// for 14 GB and aborted).
#[test]
fn a_run_of_too_many_plant_steps_is_refused_before_it_starts() {
    let long = synthetic_reference(Params::default(), 0.05, 1000).unwrap();
    let sc = scenario(r#"{"substeps": 10000}"#);
    let c = Controller::design(ControllerKind::Tvlqr, &long, &sc).unwrap();
    match simulate(&long, &c, &sc, 0) {
        Err(TrackError::TooManyPlantSteps {
            plan_steps,
            substeps,
            max,
            bytes,
        }) => {
            assert_eq!((plan_steps, substeps), (1000, 10000));
            assert_eq!(max, wip_track::MAX_PLANT_STEPS);
            assert!(bytes > 1e9, "{bytes}");
        }
        other => panic!("{:?}", other.map(|r| r.metrics)),
    }
    assert!(run_seeds(&long, &c, &sc, 2).is_err());
    assert_eq!(
        wip_track::plant_steps(&long, &scenario(r#"{"substeps": 5000}"#)).unwrap(),
        5_000_000
    );
}

#[test]
fn a_finer_plant_needs_the_controller_at_the_plant_rate() {
    let fast = scenario(r#"{"substeps": 10, "controller_rate": "plant"}"#);
    let r = run(ControllerKind::Tvlqr, &fast);
    assert!(!r.metrics.fell, "{:?}", r.metrics);
    assert_eq!(r.t.len(), 1601);
    assert!(r.metrics.final_position_error < 0.01, "{:?}", r.metrics);
}

#[test]
fn tvlqr_gain_at_the_rest_end_converges_to_the_stationary_gain() {
    // Independent route: the backward recursion over the final rest segment
    // must reproduce the DARE gain at the final heading.
    let r = reference();
    let w = wip_track::Weights::default();
    let tv = design_tvlqr(r, &w).unwrap();
    let rest = design_rest_lqr(&Model::new(r.params).unwrap(), r.h, &w).unwrap();
    let k_rest = rest.gain_at(r.states[r.n_steps()][THETA]).0;
    let k_end = tv.gains[r.n_steps() - 1];
    assert!(
        (k_end - k_rest).norm() < 1e-4 * k_rest.norm(),
        "{k_end}\n{k_rest}"
    );
    // Well before the end the gains differ (the reference moves there).
    assert!((tv.gains[40] - rest.gain_at(r.states[40][THETA]).0).norm() > 1e-3 * k_rest.norm());
}

#[test]
fn lqr_rest_holds_a_rest_reference_against_a_push() {
    let p = Params::default();
    let rest_ref = Reference::from_rollout(p, 0.05, [0.0, 0.0, 0.7], vec![[0.0, 0.0]; 80]).unwrap();
    let sc = scenario(r#"{"pushes": [{"t": 0.5, "d_valpha": 2.0}]}"#);
    let c = Controller::design(ControllerKind::LqrRest, &rest_ref, &sc).unwrap();
    let r = simulate(&rest_ref, &c, &sc, 0).unwrap();
    assert!(
        !r.metrics.fell && r.metrics.final_position_error < 1e-3,
        "{:?}",
        r.metrics
    );
    assert!(r.states.last().unwrap()[ALPHA].abs() < 1e-3);
}

#[test]
fn the_papers_gain_cannot_be_run_at_20_hz() {
    // The analysis (ZOH loop unstable at 0.05 s) and the simulation agree.
    let d = design_paper_lqr(&Params::default(), 0.0).unwrap();
    assert!(!sampled_stability(&d.model, &d.k, 0.05).stable);
    let sc = scenario(r#"{"pushes": [{"t": 0.0, "d_valpha": 1e-3}]}"#);
    assert!(run(ControllerKind::PaperLqr, &sc).metrics.fell);
}

#[test]
fn bad_inputs_give_clear_errors() {
    let e = "pid".parse::<ControllerKind>().unwrap_err();
    assert!(e.to_string().contains("unknown controller \"pid\""), "{e}");
    let sc = scenario(r#"{"pushes": [{"t": 100.0, "d_valpha": 1.0}]}"#);
    let c = Controller::design(ControllerKind::Tvlqr, reference(), &sc).unwrap();
    let e = simulate(reference(), &c, &sc, 0).unwrap_err();
    assert!(
        matches!(e, TrackError::Scenario { ref field, .. } if field == "pushes[0].t"),
        "{e}"
    );
    let mut bad = reference().clone();
    bad.controls.pop();
    let e = Controller::design(ControllerKind::Tvlqr, &bad, &Scenario::default()).unwrap_err();
    assert!(e.to_string().contains("expected N + 1"), "{e}");
}

#[test]
fn integral_action_removes_most_of_the_mismatch_lag() {
    let plain = scenario(r#"{"plant_scale": {"mb": 1.2, "b": 1.1}}"#);
    let mut with_i = plain.clone();
    with_i.design.weights.qi = [1e5, 1e3];
    let a = run(ControllerKind::Tvlqr, &plain);
    let b = run(ControllerKind::Tvlqr, &with_i);
    assert!(!a.metrics.fell && !b.metrics.fell);
    assert!(
        b.metrics.max_position_error < 0.5 * a.metrics.max_position_error,
        "with integral {:?}\nwithout {:?}",
        b.metrics,
        a.metrics
    );
    // Nominal plant: the integrators see no error and change nothing.
    let nominal = Scenario {
        design: Design {
            weights: with_i.design.weights,
            ..Default::default()
        },
        ..Scenario::default()
    };
    assert!(
        run(ControllerKind::Tvlqr, &nominal)
            .metrics
            .max_position_error
            < 1e-9
    );
}

#[test]
fn a_final_phase_with_integral_action_keeps_pushes_out_of_the_integrators() {
    use wip_track::lqr::FinalPhase;
    let mut sc = scenario(
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#,
    );
    sc.design.weights.qi = [3e5, 3e3];
    sc.design.weights.final_phase = Some(FinalPhase {
        duration: 1.5,
        position_scale: 3.0,
    });
    let tv = design_tvlqr(
        reference(),
        &sc.design.weights.resolve(&wip_track::RobotScale::paper()),
    )
    .unwrap();
    assert_eq!(tv.integrate_from, 160 - 30);
    let r = run(ControllerKind::Tvlqr, &sc);
    assert!(!r.metrics.fell, "{:?}", r.metrics);
    let plain = run(
        ControllerKind::Tvlqr,
        &Scenario {
            design: Design {
                weights: wip_track::Weights::default().into(),
                ..sc.clone().design
            },
            ..sc.clone()
        },
    );
    assert!(!plain.metrics.fell);
    assert!(
        r.metrics.final_position_error < plain.metrics.final_position_error,
        "{:?} vs {:?}",
        r.metrics,
        plain.metrics
    );
    // Field errors name the field.
    let e = Scenario::from_json_str(
        r#"{"weights":{"final_phase":{"duration":-1,"position_scale":1}}}"#,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("weights.final_phase.duration"),
        "{e}"
    );
}

// The seeds of one scenario in parallel give the serial result, bit for bit.
#[test]
fn seeds_in_parallel_give_the_serial_runs() {
    let sc = scenario(r#"{"torque_noise": 0.01, "sensor_noise": 0.001, "seed": 5}"#);
    let c = Controller::design(ControllerKind::TvlqrDob, reference(), &sc).unwrap();
    let serial = run_seeds(reference(), &c, &sc, 37).unwrap();
    for threads in [2, 3, 64] {
        let parallel = wip_track::run_seeds_parallel(reference(), &c, &sc, 37, threads).unwrap();
        assert_eq!(parallel.metrics, serial.metrics, "{threads} threads");
        assert_eq!(parallel.summary, serial.summary);
        assert_eq!(parallel.worst.states, serial.worst.states);
        assert_eq!(parallel.median.seed, serial.median.seed);
    }
    // The refusals are run_seeds's.
    assert!(wip_track::run_seeds_parallel(reference(), &c, &sc, 0, 2).is_err());
}
