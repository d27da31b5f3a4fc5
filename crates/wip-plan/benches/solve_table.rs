//! The solve-time table of the paper's task: model × Hessian × initial guess ×
//! linear solver (the built-in one and MUMPS), and the Riccati backend
//! (`solver.backend: riccati`, exact Hessian) in the same run, with iterations, the median wall time over repeated solves, the share of
//! time in function evaluations, and the objective reached. Printed, and saved
//! as JSON under `out/bench/solve_table.json`.
//!
//! Run with `cargo bench -p wip-plan --bench solve_table` (or `make bench`).
//! `WIP_BENCH_RUNS` sets the number of solves per configuration (default 5).

mod common;

use common::{env_usize, linear_name, median};
use wip_plan::{Formulation, HessianKind, InitKind, LinearSolverKind, PlanSettings, SolverBackend};

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not used here.
    common::clock_as_in_wip();
    let spec = common::paper_spec();
    let runs = env_usize("WIP_BENCH_RUNS", 5);
    let mut rows = Vec::new();
    println!(
        "{:<9} {:<6} {:<12} {:<8} {:>6} {:>12} {:>10} {:>16} {:<10}",
        "model", "hess", "init", "linear", "iters", "median (s)", "funcs %", "objective", "status"
    );
    for model in [Formulation::Explicit, Formulation::Implicit] {
        for hessian in [HessianKind::Exact, HessianKind::Lbfgs] {
            for init in [InitKind::Interpolate, InitKind::Consistent] {
                for linear in [LinearSolverKind::Builtin, LinearSolverKind::Mumps] {
                    let settings = PlanSettings {
                        model: Some(model),
                        hessian: Some(hessian),
                        init: Some(init.clone()),
                        linear_solver: Some(linear),
                        ..Default::default()
                    };
                    rows.push(row(&spec, &settings, runs, linear_name(linear)));
                }
            }
        }
        // The Riccati backend takes no linear solver and the exact Hessian only.
        for init in [InitKind::Interpolate, InitKind::Consistent] {
            let settings = PlanSettings {
                model: Some(model),
                hessian: Some(HessianKind::Exact),
                init: Some(init.clone()),
                backend: Some(SolverBackend::Riccati),
                ..Default::default()
            };
            rows.push(row(&spec, &settings, runs, "riccati"));
        }
    }
    common::save("solve_table", &rows.into());
}

/// One configuration: median of `runs` solves, printed and as JSON.
fn row(
    spec: &wip_plan::Spec,
    settings: &PlanSettings,
    runs: usize,
    linear: &str,
) -> serde_json::Value {
    let mut times = Vec::new();
    let mut func = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let plan = wip_plan::solve(spec, settings, None).expect("solve runs");
        times.push(plan.solve_seconds);
        func.push(plan.function_seconds / plan.solve_seconds.max(1e-12));
        last = Some(plan);
    }
    let plan = last.expect("at least one run");
    let t = median(times);
    let f = median(func);
    println!(
        "{:<9} {:<6} {:<12} {:<8} {:>6} {:>12.4} {:>10.1} {:>16.8e} {:<10}",
        plan.model,
        settings.hessian.map(|h| h.to_string()).unwrap_or_default(),
        settings
            .init
            .as_ref()
            .map(|i| i.to_string())
            .unwrap_or_default(),
        linear,
        plan.iterations,
        t,
        100.0 * f,
        plan.objective,
        plan.status
    );
    serde_json::json!({
        "model": plan.model, "hessian": plan.hessian, "init": plan.init,
        "linear_solver": linear,
        "backend": settings.backend.unwrap_or_default().name(),
        "iterations": plan.iterations, "median_seconds": t, "function_share": f,
        "objective": plan.objective, "status": plan.status.to_string(), "runs": runs,
    })
}
