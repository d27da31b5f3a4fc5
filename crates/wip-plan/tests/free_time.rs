//! Free final time: one time scale `s` stretches every step. Checked on the
//! written plan without the NLP's code: the dynamics through the model's own
//! step at the plan's true step `s·h`, the time grid, the bounds; and the
//! meaning of the objective (free timing never costs more than fixed timing,
//! a time weight shortens the motion until a bound holds it).

use std::path::Path;
use wip_model::Model;
use wip_plan::{Formulation, Plan, PlanSettings, Spec};

fn example(name: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Spec::from_file(&path).unwrap()
}

fn settings(model: Formulation) -> PlanSettings {
    PlanSettings {
        model: Some(model),
        ..Default::default()
    }
}

/// The largest dynamics residual of the plan through the model's
/// single-step API at the plan's own step (explicit step or implicit residual).
fn replayed_residual(plan: &Plan) -> f64 {
    let m = Model::new(plan.params).unwrap();
    let mut worst = 0.0_f64;
    for k in 0..plan.n_steps {
        let (x, u, xn) = (&plan.states[k], &plan.controls[k], &plan.states[k + 1]);
        let r: Vec<f64> = match plan.model {
            Formulation::Explicit => {
                let f = m.explicit_step(plan.h, x, u).unwrap();
                (0..9).map(|i| xn[i] - f[i]).collect()
            }
            Formulation::Implicit => m.implicit_residual(plan.h, x, u, xn).to_vec(),
        };
        worst = r.iter().fold(worst, |a, v| a.max(v.abs()));
    }
    worst
}

#[test]
fn minimum_time_on_the_paper_task_holds_a_torque_bound_and_keeps_the_dynamics() {
    let spec = example("min-time.json");
    let (lo, hi) = spec.time_scale.unwrap();
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let plan = wip_plan::solve(&spec, &settings(model), None).unwrap();
        assert!(plan.converged, "{model}: {}", plan.message);
        let s = plan.time_scale.expect("a free-time plan records its scale");
        assert!((lo..=hi).contains(&s), "{model}: scale {s}");
        assert!(
            s < 0.9,
            "{model}: a time weight should shorten the motion, s = {s}"
        );
        // The true grid: steps of s·h, waypoints at their nodes' times.
        assert!((plan.h - s * spec.h).abs() <= 1e-15, "{model}");
        for (k, t) in plan.t.iter().enumerate() {
            assert!((t - k as f64 * plan.h).abs() <= 1e-12 * (1.0 + t));
        }
        for w in &plan.waypoints {
            assert!((w.t - w.node as f64 * plan.h).abs() <= 1e-12 * (1.0 + w.t));
        }
        assert!((plan.duration() - s * 8.0).abs() < 1e-9);
        // The dynamics hold at the true step, to the solver's tolerance.
        let r = replayed_residual(&plan);
        assert!(r < 1e-8, "{model}: dynamics residual {r} at h = {}", plan.h);
        // Bounds hold exactly, and the torque bound is active on part of the horizon.
        let tau_max = plan.bounds.tau_max;
        let at_bound = plan
            .controls
            .iter()
            .filter(|u| u[0].abs().max(u[1].abs()) >= tau_max * (1.0 - 1e-6))
            .count();
        assert!(
            plan.controls.iter().flatten().all(|t| t.abs() <= tau_max),
            "{model}: a torque exceeds its bound"
        );
        assert!(
            at_bound > 0 && at_bound < plan.n_steps,
            "{model}: torque bound active on {at_bound} of {} steps",
            plan.n_steps
        );
        // The objective is what the spec's weights say of the plan.
        let w = spec.objective;
        let effort: f64 = plan.controls.iter().flatten().map(|t| t * t).sum();
        let want = w.effort * 0.5 * plan.h * effort + w.time * plan.duration();
        assert!(
            (plan.objective - want).abs() <= 1e-12 * want,
            "{model}: {} vs {want}",
            plan.objective
        );
        eprintln!(
            "{model}: final time {:.4} s (scale {s:.4}), {} iterations, torque bound on {at_bound} steps",
            plan.duration(),
            plan.iterations
        );
    }
}

#[test]
fn free_timing_never_costs_more_effort_than_fixed_timing() {
    // Effort alone: s = 1 is feasible, so the free optimum is at most the
    // fixed one; slower is cheaper here, so the scale grows. (The explicit
    // model's step is far more sensitive to its length: from this guess
    // IPOPT does not converge with it in 500 iterations.)
    let fixed = example("paper-4-waypoints.json");
    let mut raw = fixed.raw.clone();
    raw.timing = Some(wip_plan::Timing {
        free: wip_plan::FreeTiming::Whole,
        min_scale: 0.5,
        max_scale: 1.5,
    });
    let free = Spec::from_raw(raw, Path::new("")).unwrap();
    let model = Formulation::Implicit;
    let a = wip_plan::solve(&fixed, &settings(model), None).unwrap();
    let b = wip_plan::solve(&free, &settings(model), None).unwrap();
    assert!(a.converged && b.converged, "{}{}", a.message, b.message);
    assert!(a.time_scale.is_none());
    let s = b.time_scale.unwrap();
    assert!(s > 1.0, "scale {s}");
    assert!(
        b.objective < a.objective,
        "{} vs {}",
        b.objective,
        a.objective
    );
    assert!(replayed_residual(&b) < 1e-8);
}

#[test]
fn the_time_scale_derivatives_match_finite_differences() {
    let mut raw = example("min-time.json").raw;
    raw.h = 0.2; // 40 steps keep the dense check quick
    for model in [Formulation::Explicit, Formulation::Implicit] {
        raw.model = model;
        let spec = Spec::from_raw(raw.clone(), Path::new("")).unwrap();
        let mut nlp = wip_plan::transcribe(&spec).unwrap();
        let s = nlp.time_scale_index().unwrap();
        assert_eq!(nlp.n_vars(), s + 1);
        let mut z = nlp.x0.clone();
        for (i, v) in z.iter_mut().enumerate() {
            *v += 1e-3 * ((i as f64 * 0.618).fract() - 0.5);
        }
        z[s] = 0.8;
        let check = wip_plan::check_derivatives(&mut nlp, &z).unwrap();
        assert!(check.jacobian.error < 1e-6, "{model}: {:?}", check.jacobian);
        assert!(check.hessian.error < 1e-5, "{model}: {:?}", check.hessian);
    }
}

#[test]
fn a_free_time_plan_warm_starts_its_spec() {
    let mut raw = example("min-time.json").raw;
    raw.h = 0.1;
    let spec = Spec::from_raw(raw, Path::new("")).unwrap();
    let model = Formulation::Implicit;
    let cold = wip_plan::solve(&spec, &settings(model), None).unwrap();
    assert!(cold.converged, "{}", cold.message);
    let warm = wip_plan::solve_from(&spec, &settings(model), &cold, None).unwrap();
    assert!(warm.converged, "{}", warm.message);
    assert!(
        warm.iterations * 3 < cold.iterations.max(6),
        "warm {} vs cold {} iterations",
        warm.iterations,
        cold.iterations
    );
    let (a, b) = (cold.time_scale.unwrap(), warm.time_scale.unwrap());
    assert!((a - b).abs() < 1e-6, "scale {a} then {b}");
    // A fixed-time spec refuses a plan whose step it cannot have.
    let fixed = example("paper-4-waypoints.json");
    let mut raw = fixed.raw.clone();
    raw.h = 0.1;
    let fixed = Spec::from_raw(raw, Path::new("")).unwrap();
    let e = wip_plan::solve_from(&fixed, &settings(model), &cold, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("steps of h = 0.1 s"), "{e}");
}

#[test]
fn timing_and_objective_errors_name_the_field() {
    let base = example("min-time.json").raw;
    type Edit = fn(&mut wip_plan::RawSpec);
    let cases: [(&str, Edit); 5] = [
        ("timing.min_scale", |r| {
            r.timing.as_mut().unwrap().min_scale = 0.0
        }),
        ("timing.max_scale", |r| {
            r.timing.as_mut().unwrap().max_scale = f64::INFINITY
        }),
        ("timing", |r| r.timing.as_mut().unwrap().min_scale = 5.0),
        ("objective.effort", |r| {
            r.objective.as_mut().unwrap().effort = -1.0
        }),
        ("objective.time", |r| r.timing = None),
    ];
    for (field, edit) in cases {
        let mut raw = base.clone();
        edit(&mut raw);
        let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    let mut raw = base;
    raw.objective = Some(wip_plan::ObjectiveWeights {
        effort: 0.0,
        time: 0.0,
    });
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("no positive weight"), "{e}");
}

// A second Ctrl-C saves the last accepted iterate without waiting for the
// solver: for a free final time that iterate holds the time scale too, and
// its plan is on the scaled grid.
#[test]
fn the_plan_of_an_interrupted_free_time_iterate_has_its_time_scale_and_scaled_step() {
    let spec = example("min-time.json");
    let last = wip_plan::LastIterate::new();
    let settings = PlanSettings {
        last_iterate: Some(last.clone()),
        ..Default::default()
    };
    let mut spec_short = spec.clone();
    spec_short.solver.max_iter = 6;
    let _ = wip_plan::solve(&spec_short, &settings, None).unwrap();
    let (iteration, z) = last.get().expect("an iterate was recorded");
    let plan = wip_plan::iterate_plan(&spec, iteration, &z).unwrap();
    let s = z[spec.layout().n_vars()];
    assert_eq!(plan.time_scale, Some(s));
    assert_eq!(plan.h, spec.h * s);
    assert_eq!(plan.t[spec.n_steps], spec.n_steps as f64 * (spec.h * s));
    assert!(!plan.converged && plan.iterations == iteration);
    let (states, controls) = spec.layout().unpack(&z);
    assert_eq!(
        (plan.states.clone(), plan.controls.clone()),
        (states, controls)
    );
    // A valid plan document, waypoints at their scaled times.
    let text = serde_json::to_string_pretty(&plan).unwrap();
    let back = <wip_format::Plan as wip_format::Document>::from_json_str(&text, "plan").unwrap();
    assert_eq!(back.waypoints[1].t, plan.t[spec.poses[1].node]);
    // An iterate of another problem is refused, not misread.
    match wip_plan::iterate_plan(&spec, iteration, &z[..z.len() - 1]) {
        Err(wip_plan::PlanError::IterateSize { got, want }) => {
            assert_eq!((got, want), (z.len() - 1, z.len()))
        }
        other => panic!("expected a size error, got {other:?}"),
    }
}
