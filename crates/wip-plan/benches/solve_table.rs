//! The solve-time table of the paper's task: model × Hessian × initial guess,
//! with iterations, the median wall time over repeated solves, the share of
//! time in function evaluations, and the objective reached. Printed, and saved
//! as JSON under `out/bench/solve_table.json`.
//!
//! Run with `cargo bench -p wip-plan --bench solve_table` (or `make bench`).
//! `WIP_BENCH_RUNS` sets the number of solves per configuration (default 5).

use std::path::Path;
use wip_plan::{Formulation, HessianKind, InitKind, PlanSettings, Spec};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not used here.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let spec = Spec::from_file(&root.join("examples/paper-4-waypoints.json")).expect("paper spec");
    let runs: usize = std::env::var("WIP_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let mut rows = Vec::new();
    println!(
        "{:<9} {:<6} {:<12} {:>6} {:>12} {:>10} {:>16} {:<10}",
        "model", "hess", "init", "iters", "median (s)", "funcs %", "objective", "status"
    );
    for model in [Formulation::Explicit, Formulation::Implicit] {
        for hessian in [HessianKind::Exact, HessianKind::Lbfgs] {
            for init in [InitKind::Interpolate, InitKind::Consistent] {
                let settings = PlanSettings {
                    model: Some(model),
                    hessian: Some(hessian),
                    init: Some(init.clone()),
                    ..Default::default()
                };
                let mut times = Vec::new();
                let mut func = Vec::new();
                let mut last = None;
                for _ in 0..runs {
                    let plan = wip_plan::solve(&spec, &settings, None).expect("solve runs");
                    times.push(plan.solve_seconds);
                    func.push(plan.function_seconds / plan.solve_seconds.max(1e-12));
                    last = Some(plan);
                }
                let plan = last.expect("at least one run");
                let t = median(times);
                let f = median(func);
                println!(
                    "{:<9} {:<6} {:<12} {:>6} {:>12.4} {:>10.1} {:>16.8e} {:<10}",
                    model,
                    hessian,
                    init,
                    plan.iterations,
                    t,
                    100.0 * f,
                    plan.objective,
                    plan.status
                );
                rows.push(serde_json::json!({
                    "model": plan.model, "hessian": plan.hessian, "init": plan.init,
                    "iterations": plan.iterations, "median_seconds": t, "function_share": f,
                    "objective": plan.objective, "status": plan.status, "runs": runs,
                }));
            }
        }
    }
    let out = root.join("out/bench");
    if std::fs::create_dir_all(&out).is_ok() {
        let path = out.join("solve_table.json");
        let _ = std::fs::write(
            &path,
            serde_json::to_string_pretty(&rows).unwrap_or_default(),
        );
        println!("saved {}", path.display());
    }
}
