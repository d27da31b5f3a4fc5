//! The planner's NLP solved by the Riccati interior point of `wip-ocp`
//! against IPOPT's plan of the same spec: the shipped examples, both models.

use std::path::Path;
use wip_ocp::{FlatOcp, InteriorPoint, Iterate, Ocp, Settings, Status};
use wip_plan::{objective_scale, solve, stage_map, transcribe, PlanSettings, Spec, StagewiseNlp};

fn riccati(spec: &Spec) -> (Status, f64, usize, std::time::Duration) {
    riccati_with(spec, Settings::default())
}

fn riccati_with(spec: &Spec, settings: Settings) -> (Status, f64, usize, std::time::Duration) {
    let t = transcribe(spec).unwrap();
    let x0 = t.x0.clone();
    let scale = objective_scale(t.objective_value(&x0)).unwrap_or(1.0);
    let map = stage_map(&t);
    let mut ocp = FlatOcp::new(
        StagewiseNlp {
            nlp: t,
            objective_scale: scale,
        },
        map,
    )
    .unwrap();
    let shape = ocp.shape().clone();
    let mut ip = InteriorPoint::new(&shape, settings).unwrap();
    let mut it = Iterate::zeros(&shape);
    ocp.unflatten(&x0, &mut it.w);
    let start = std::time::Instant::now();
    let out = ip.solve(&mut ocp, &mut it);
    let took = start.elapsed();
    (out.status, out.objective / scale, out.iterations, took)
}

/// Every shipped example with a fixed final time converges with both
/// models to IPOPT's objective or a lower one (the problems are not convex:
/// from the same guess the two may reach neighbouring local optima; no worse
/// than IPOPT's by more than 1e-6 relative).
#[test]
fn the_riccati_plans_of_the_examples_reach_ipopts_objectives() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for name in [
        "paper-4-waypoints",
        "slalom",
        "straight-run",
        "turn-on-the-spot",
        "obstacles-5",
        "tolerances",
    ] {
        for model in [
            wip_plan::Formulation::Explicit,
            wip_plan::Formulation::Implicit,
        ] {
            let mut spec = Spec::from_file(&root.join(format!("{name}.json"))).unwrap();
            spec.model = model;
            let (status, obj, iters, _) = riccati(&spec);
            // One start: the same guess as the Riccati solve's.
            let one = PlanSettings {
                starts: Some(1),
                ..Default::default()
            };
            let plan = solve(&spec, &one, None).unwrap();
            assert!(plan.converged, "{name} {model:?}: IPOPT did not converge");
            assert_eq!(
                status,
                Status::Solved,
                "{name} {model:?} after {iters} iterations"
            );
            let rel = (obj - plan.objective) / plan.objective.abs().max(1e-12);
            assert!(
                rel < 1e-6,
                "{name} {model:?}: objective {obj:.10e}, IPOPT's {:.10e}",
                plan.objective
            );
        }
    }
}

#[test]
fn each_time_scale_of_a_per_segment_spec_is_a_parameter_of_its_segment_only() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(root.join("min-time.json"))
        .unwrap()
        .replace("\"free\": true", "\"free\": \"per-segment\"");
    let spec = Spec::from_json_str(&text, &root).unwrap();
    let t = transcribe(&spec).unwrap();
    let map = stage_map(&t);
    let scales: Vec<usize> = t.time_scale_indices().collect();
    assert_eq!(scales.len(), 4, "a scale per segment");
    // The segments end at the waypoints (t = 2, 4, 6 s) and the goal (8 s): 40 steps each.
    for (j, &v) in scales.iter().enumerate() {
        assert_eq!(
            map.vars[v],
            wip_ocp::VarRole::Parameter {
                first: 40 * j,
                last: 40 * j + 39
            },
            "scale {j}"
        );
    }
    let (status, obj, iters, _) = riccati(&spec);
    let plan = solve(&spec, &PlanSettings::default(), None).unwrap();
    eprintln!(
        "per-segment min-time: riccati {status:?} {obj:.10e} in {iters} its; ipopt {:.10e} in {} its",
        plan.objective, plan.iterations
    );
    // A non-convex problem: the two may stop at neighbouring local minima.
    assert_eq!(status, Status::Solved);
    assert!(
        (obj - plan.objective).abs() <= 1e-2 * plan.objective,
        "riccati {obj} against ipopt {}",
        plan.objective
    );
}
