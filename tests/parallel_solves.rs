//! The built-in linear solver is thread-safe: the paper task solved in two
//! threads at once gives both threads the result of a solve on its own.

use std::path::Path;
use std::sync::{Arc, Barrier};
use wip_plan::{Formulation, Plan, PlanSettings, Spec};

fn paper_spec() -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper-4-waypoints.json");
    Spec::from_file(&path).expect("the paper's spec parses")
}

fn solve(model: Formulation) -> Plan {
    let settings = PlanSettings {
        model: Some(model),
        ..Default::default()
    };
    wip_plan::solve(&paper_spec(), &settings, None).expect("the solve runs")
}

#[test]
fn the_paper_task_solves_in_two_threads_at_once() {
    let reference = [solve(Formulation::Explicit), solve(Formulation::Implicit)];
    for r in &reference {
        assert!(r.converged, "serial reference: {}", r.message);
    }
    // Both threads start their solves together, three times over, so their
    // factorisations overlap.
    for round in 0..3 {
        let barrier = Arc::new(Barrier::new(2));
        let handles: Vec<_> = [Formulation::Explicit, Formulation::Implicit]
            .into_iter()
            .map(|model| {
                let barrier = Arc::clone(&barrier);
                std::thread::spawn(move || {
                    barrier.wait();
                    let stats_before = ipopt_kkt::thread_statistics();
                    let plan = solve(model);
                    let stats = ipopt_kkt::thread_statistics();
                    (plan, stats.factorizations - stats_before.factorizations)
                })
            })
            .collect();
        for (handle, reference) in handles.into_iter().zip(&reference) {
            let (plan, factorizations) = handle.join().expect("no thread panicked");
            assert!(plan.converged, "round {round}: {}", plan.message);
            assert!(
                factorizations > 0,
                "round {round}: the built-in solver did the factorisations"
            );
            assert_eq!(
                plan.iterations, reference.iterations,
                "round {round}: iterations"
            );
            assert_eq!(
                plan.objective.to_bits(),
                reference.objective.to_bits(),
                "round {round}: objective {} against {}",
                plan.objective,
                reference.objective
            );
            assert_eq!(
                plan.states, reference.states,
                "round {round}: states bit for bit"
            );
            assert_eq!(
                plan.controls, reference.controls,
                "round {round}: controls bit for bit"
            );
        }
    }
}

#[test]
fn mumps_and_the_builtin_solver_reach_the_same_optimum() {
    let spec = paper_spec();
    let with = |linear_solver| {
        let settings = PlanSettings {
            linear_solver: Some(linear_solver),
            ..Default::default()
        };
        wip_plan::solve(&spec, &settings, None).expect("the solve runs")
    };
    let builtin = with(wip_plan::LinearSolverKind::Builtin);
    let mumps = with(wip_plan::LinearSolverKind::Mumps);
    assert!(builtin.converged && mumps.converged);
    let relative = (builtin.objective - mumps.objective).abs() / mumps.objective;
    assert!(
        relative < 1e-9,
        "objectives {} and {} differ by {relative:.1e}",
        builtin.objective,
        mumps.objective
    );
    assert!(
        builtin.iterations.abs_diff(mumps.iterations) <= 3,
        "iterations {} (builtin) against {} (MUMPS)",
        builtin.iterations,
        mumps.iterations
    );
}
