//! Warm starts between the two models through the plan's meaning (states,
//! controls, each step's true length, the multipliers mapped between the
//! formulations), for every timing, and the cross-model polish
//! (`"solver": {"cross_model": true}`): where the other model reaches a
//! better optimum, it seeds the model asked for.

use std::path::Path;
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

const MODELS: [Formulation; 2] = [Formulation::Explicit, Formulation::Implicit];

/// A spec's JSON with its timing replaced (`None`: fixed final time) and the cross-model polish off.
fn with_timing(name: &str, timing: Option<serde_json::Value>) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    match timing {
        Some(t) => o.insert("timing".into(), t),
        None => o.remove("timing"),
    };
    if o.get("objective").is_some_and(|w| w["time"] != 0.0) && o.get("timing").is_none() {
        o.remove("objective");
    }
    o["solver"]["cross_model"] = false.into();
    Spec::from_json_str(&v.to_string(), path.parent().unwrap()).unwrap()
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Every timing (fixed, one free scale, a scale per segment) × the model
/// the plan was solved with × the model warm-started from it: the solve
/// converges at once (one iteration) to the plan's objective. With unequal
/// segment steps the multipliers are mapped at each step's own length
/// (at the plan's mean step the cross-model solves took two iterations).
#[test]
fn a_converged_plan_warm_starts_either_model_in_one_iteration_for_every_timing() {
    let timings = [
        ("fixed", None),
        (
            "free",
            Some(serde_json::json!({"free": true, "min_scale": 0.25, "max_scale": 4})),
        ),
        (
            "per-segment",
            Some(serde_json::json!({"free": "per-segment", "min_scale": 0.25, "max_scale": 4})),
        ),
    ];
    for (timing, t) in timings {
        let spec = with_timing("min-time.json", t);
        for from in MODELS {
            let seed = wip_plan::solve(&spec, &settings(from), None).unwrap();
            assert!(seed.converged, "{timing} {from}: {}", seed.message);
            for to in MODELS {
                let plan = wip_plan::solve_from(&spec, &settings(to), &seed, None).unwrap();
                let case = format!("{timing}: {from} plan -> {to} model");
                assert!(plan.converged, "{case}: {}", plan.message);
                assert_eq!(plan.model, to, "{case}");
                assert!(
                    plan.iterations <= 1,
                    "{case}: {} iterations",
                    plan.iterations
                );
                assert!(
                    relative(plan.objective, seed.objective) <= 1e-8,
                    "{case}: {} against {}",
                    plan.objective,
                    seed.objective
                );
                assert_eq!(
                    plan.time_scale.is_some(),
                    seed.time_scale.is_some(),
                    "{case}"
                );
                if let (Some(a), Some(b)) = (plan.time_scale, seed.time_scale) {
                    assert!((a - b).abs() <= 1e-6, "{case}: scale {a} against {b}");
                }
            }
        }
    }
}

/// A fixed-time plan seeds a free-time solve of either model (its steps are
/// the scale 1): the solve converges, no worse than the fixed-time plan.
#[test]
fn a_fixed_time_plan_seeds_a_free_time_solve_of_either_model() {
    let fixed = with_timing("free-time-slow.json", None);
    let free = with_timing(
        "free-time-slow.json",
        Some(serde_json::json!({"free": true, "min_scale": 0.5, "max_scale": 3})),
    );
    for from in MODELS {
        let seed = wip_plan::solve(&fixed, &settings(from), None).unwrap();
        assert!(seed.converged, "{from}: {}", seed.message);
        for to in MODELS {
            let plan = wip_plan::solve_from(&free, &settings(to), &seed, None).unwrap();
            assert!(plan.converged, "{from} -> {to}: {}", plan.message);
            assert!(plan.objective <= seed.objective, "{from} -> {to}");
        }
    }
}

/// Each model's own cold solve of a shipped free-time example.
fn cold(spec: &Spec, model: Formulation) -> Plan {
    let mut spec = spec.clone();
    spec.solver.cross_model = false;
    wip_plan::solve(&spec, &settings(model), None).unwrap()
}

/// The two free-time examples where the models' own solves stop at
/// different local optima (the implicit model lower on the slow objective,
/// the explicit one with effort alone): with the cross-model polish both
/// models end at the lower of the two, and the seeded plan names its seed.
#[test]
fn the_cross_model_polish_gives_both_models_the_better_of_their_optima() {
    for name in ["free-time-slow.json", "free-time-effort.json"] {
        let spec = example(name);
        assert!(spec.solver.cross_model, "{name} ships with the polish on");
        let own = MODELS.map(|m| cold(&spec, m));
        let best = own
            .iter()
            .filter(|p| p.converged)
            .map(|p| p.objective)
            .fold(f64::INFINITY, f64::min);
        assert!(
            relative(own[0].objective, own[1].objective) > 0.05,
            "{name}: the models' own optima should differ here ({} and {})",
            own[0].objective,
            own[1].objective
        );
        for model in MODELS {
            let plan = wip_plan::solve(&spec, &settings(model), None).unwrap();
            assert!(plan.converged, "{name} {model}: {}", plan.message);
            assert_eq!(plan.model, model);
            assert!(
                relative(plan.objective, best) <= 1e-6,
                "{name} {model}: {} against the best {best}",
                plan.objective
            );
            let own_best = own.iter().find(|p| p.model == model).unwrap();
            if relative(own_best.objective, best) > 1e-6 {
                let seed = MODELS.into_iter().find(|&m| m != model).unwrap();
                assert_eq!(
                    plan.init,
                    Some(wip_plan::InitKind::Plan(format!("({seed} model)").into())),
                    "{name} {model}"
                );
                assert!(
                    plan.iterations > own_best.iterations,
                    "{name} {model}: all solves counted"
                );
            }
        }
    }
}

/// Where both models reach the same optimum (min-time.json: 5.68716801 each,
/// equal to rounding) neither seeds the other: the polish keeps each model's
/// own plan and its iterations.
#[test]
fn the_cross_model_polish_keeps_a_models_own_plan_when_the_other_is_no_better() {
    let mut spec = example("min-time.json");
    let own = MODELS.map(|m| cold(&spec, m));
    assert!(relative(own[0].objective, own[1].objective) <= 1e-6);
    spec.solver.cross_model = true;
    for (model, own) in MODELS.into_iter().zip(&own) {
        let plan = wip_plan::solve(&spec, &settings(model), None).unwrap();
        assert_eq!(plan.init, own.init, "{model}");
        assert_eq!(plan.iterations, own.iterations, "{model}");
        assert_eq!(plan.objective.to_bits(), own.objective.to_bits(), "{model}");
    }
}
