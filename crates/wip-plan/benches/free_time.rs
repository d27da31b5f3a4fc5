//! Free final time with either model: each shipped free-time example solved
//! by each model on its own (`solver.cross_model` off) and with the
//! cross-model polish, with the iterations, the objective, its gap to the
//! lowest objective of the table and the time scale reached. Iterations and
//! objectives do not depend on the machine's load, so one solve per row.
//! Printed, and saved as JSON under `out/bench/free_time.json`.
//!
//! Run with `cargo bench -p wip-plan --bench free_time` (or `make bench`).

#[allow(dead_code)] // shared with the other solve benchmarks
mod common;

use wip_plan::{Formulation, PlanSettings, Spec};

const EXAMPLES: [&str; 3] = ["min-time", "free-time-slow", "free-time-effort"];

fn main() {
    common::clock_as_in_wip();
    let mut rows = Vec::new();
    println!(
        "{:<18} {:<9} {:<6} {:>6} {:>16} {:>8} {:>9} {:<10}",
        "example", "model", "cross", "iters", "objective", "gap %", "scale", "status"
    );
    for name in EXAMPLES {
        let path = common::root().join(format!("examples/{name}.json"));
        let spec = Spec::from_file(&path).expect("a shipped example");
        let mut solved = Vec::new();
        for cross in [false, true] {
            for model in [Formulation::Explicit, Formulation::Implicit] {
                let mut spec = spec.clone();
                spec.solver.cross_model = cross;
                let settings = PlanSettings {
                    model: Some(model),
                    ..Default::default()
                };
                let plan = wip_plan::solve(&spec, &settings, None).expect("solve runs");
                solved.push((cross, plan));
            }
        }
        let best = solved
            .iter()
            .filter(|(_, p)| p.converged)
            .map(|(_, p)| p.objective)
            .fold(f64::INFINITY, f64::min);
        for (cross, plan) in solved {
            let gap = 100.0 * (plan.objective - best) / best.abs();
            let scale = plan.time_scale.unwrap_or(1.0);
            println!(
                "{:<18} {:<9} {:<6} {:>6} {:>16.8e} {:>8.3} {:>9.5} {:<10}",
                name, plan.model, cross, plan.iterations, plan.objective, gap, scale, plan.status
            );
            rows.push(serde_json::json!({
                "example": name, "model": plan.model, "cross_model": cross,
                "iterations": plan.iterations, "objective": plan.objective, "gap_percent": gap,
                "time_scale": scale, "status": plan.status.to_string(), "converged": plan.converged,
            }));
        }
    }
    common::save("free_time", &rows.into());
}
