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

#[test]
fn examples_match_ipopt() {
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
            let (status, obj, iters, took) = riccati(&spec);
            let plan = solve(&spec, &PlanSettings::default(), None).unwrap();
            eprintln!(
                "{name} {model:?}: riccati {status:?} {obj:.10e} in {iters} its ({:.1} ms); ipopt {:.10e} in {} its ({:.1} ms)",
                took.as_secs_f64() * 1e3,
                plan.objective,
                plan.iterations,
                plan.solve_seconds * 1e3
            );
        }
    }
}

#[test]
#[ignore]
fn mu_init_experiment() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for mu in [0.1, 0.03, 0.01, 1e-3] {
        let mut total = 0;
        for name in [
            "paper-4-waypoints",
            "slalom",
            "straight-run",
            "turn-on-the-spot",
            "obstacles-5",
            "obstacles-10",
            "tolerances",
            "min-time",
        ] {
            for model in [
                wip_plan::Formulation::Explicit,
                wip_plan::Formulation::Implicit,
            ] {
                let mut spec = Spec::from_file(&root.join(format!("{name}.json"))).unwrap();
                spec.model = model;
                let settings = Settings {
                    mu_init: mu,
                    first_perturbation: 1e-2,
                    ..Settings::default()
                };
                let (status, obj, iters, _) = riccati_with(&spec, settings);
                total += iters;
                eprintln!("mu {mu}: {name} {model:?}: {status:?} {obj:.8e} {iters}");
            }
        }
        eprintln!("mu {mu}: total {total}");
    }
}
