//! The built-in KKT solver against MUMPS on the paper's task, in one run so
//! the ratios compare like with like on a shared machine:
//!
//! 1. default settings, both models, median of `WIP_BENCH_RUNS` (5) solves:
//!    iterations, objective, ms per solve and per iteration; the same for
//!    examples/obstacles-5.json;
//! 2. the horizon sweep N = 160, 640, 2560, 10240 (h = 0.05 … 0.00078125):
//!    ms per iteration, its growth per 4× N, the built-in solver's analysis
//!    time; MUMPS up to `WIP_BENCH_MUMPS_MAX_N` (2560; its analysis alone takes
//!    seconds beyond);
//! 3. eight solves in two threads against the same eight one after the other,
//!    `WIP_BENCH_RUNS` rounds in alternating order, the median of their ratios.
//!
//! `WIP_BENCH_ONLY` (a comma-separated list of `paper`, `obstacles`, `sweep`,
//! `threads`) runs only those tables. Printed and saved as JSON under
//! `out/bench/linear_solvers.json`.
//! Run with `cargo bench -p wip-plan --bench linear_solvers` (or `make bench`).

mod common;

use common::{env_usize, linear_name as name, median};
use std::path::Path;
use std::time::Instant;
use wip_plan::{Formulation, LinearSolverKind, Plan, PlanSettings, Spec};

fn solve(
    spec: &Spec,
    model: Formulation,
    linear_solver: LinearSolverKind,
) -> (Plan, ipopt_kkt::Statistics) {
    let settings = PlanSettings {
        model: Some(model),
        linear_solver: Some(linear_solver),
        // One solve: the thread statistics see this thread's only.
        starts: Some(1),
        ..Default::default()
    };
    let before = ipopt_kkt::thread_statistics();
    let plan = wip_plan::solve(spec, &settings, None).expect("the solve runs");
    let after = ipopt_kkt::thread_statistics();
    let delta = ipopt_kkt::Statistics {
        analyses: after.analyses - before.analyses,
        factorizations: after.factorizations - before.factorizations,
        solves: after.solves - before.solves,
        singular: after.singular - before.singular,
        refinement_steps: after.refinement_steps - before.refinement_steps,
        analysis_time: after.analysis_time - before.analysis_time,
        factorization_time: after.factorization_time - before.factorization_time,
        solve_time: after.solve_time - before.solve_time,
    };
    (plan, delta)
}

fn with_h(spec: &Spec, h: f64, root: &Path) -> Spec {
    let mut raw = spec.raw.clone();
    raw.h = h;
    Spec::from_raw(raw, root).expect("the paper task at this step")
}

/// Seconds the built-in solver spent in analysis, factorisations and solves.
fn linear_algebra_seconds(stats: &ipopt_kkt::Statistics) -> f64 {
    (stats.analysis_time + stats.factorization_time + stats.solve_time).as_secs_f64()
}

/// `x` in milliseconds with `digits` decimals, or "-" for MUMPS (whose time
/// inside the solve this bench cannot see).
fn ms_or_dash(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{:.digits$}", 1e3 * v))
}

/// Table 1: a task (the paper's, then obstacles-5) with default settings,
/// both models, both solvers.
/// For the built-in solver the time splits into its own (analysis,
/// factorisations, solves) and the rest (IPOPT's own work and the model's
/// evaluations): the rest is what no linear solver can remove.
fn task_table(label: &str, spec: &Spec, runs: usize) -> serde_json::Value {
    println!("\n== {label}, default settings (median of {runs} solves)");
    println!(
        "{:<9} {:<8} {:>6} {:>17} {:>10} {:>12} {:>8} {:>8} {:>11} {:>9}",
        "model",
        "linear",
        "iters",
        "objective",
        "ms/solve",
        "ms/iteration",
        "factors",
        "solves",
        "linear ms",
        "rest ms"
    );
    let mut table = Vec::new();
    for model in [Formulation::Explicit, Formulation::Implicit] {
        for linear in [LinearSolverKind::Builtin, LinearSolverKind::Mumps] {
            let (mut times, mut linear_times) = (Vec::new(), Vec::new());
            let mut last = None;
            for _ in 0..runs {
                let (plan, stats) = solve(spec, model, linear);
                times.push(plan.solve_seconds);
                linear_times.push(linear_algebra_seconds(&stats));
                last = Some((plan, stats));
            }
            let (plan, stats) = last.expect("at least one run");
            let t = median(times);
            let la = (linear == LinearSolverKind::Builtin).then(|| median(linear_times));
            println!(
                "{:<9} {:<8} {:>6} {:>17.10e} {:>10.1} {:>12.2} {:>8} {:>8} {:>11} {:>9}",
                plan.model,
                name(linear),
                plan.iterations,
                plan.objective,
                1e3 * t,
                1e3 * t / plan.iterations.max(1) as f64,
                stats.factorizations,
                stats.solves,
                ms_or_dash(la, 1),
                ms_or_dash(la.map(|la| t - la), 1),
            );
            table.push(serde_json::json!({
                "model": plan.model, "linear_solver": name(linear), "iterations": plan.iterations,
                "objective": plan.objective, "median_seconds": t, "status": plan.status.to_string(),
                "factorizations": stats.factorizations, "solves": stats.solves, "runs": runs,
                "linear_solver_seconds": la, "rest_seconds": la.map(|la| t - la),
            }));
        }
    }
    table.into()
}

/// Table 2: per-iteration time over the horizon sweep, and for the built-in
/// solver the time of one factorisation and of one solve, whose growth is
/// the linear solver's alone (the iterations' mix of factorisations and
/// solves changes with N).
fn horizon_sweep(spec: &Spec, root: &Path, mumps_max_n: usize) -> serde_json::Value {
    println!("\n== Horizon sweep (explicit model; one solve each; growth = this row's ms/iteration over the previous row's)");
    println!(
        "{:<8} {:>7} {:<8} {:>6} {:>12} {:>8} {:>12} {:>10} {:>9} {:>12}",
        "N",
        "h",
        "linear",
        "iters",
        "ms/iteration",
        "growth",
        "rest ms/it",
        "ms/factor",
        "ms/solve",
        "analysis ms"
    );
    let mut sweep = Vec::new();
    for linear in [LinearSolverKind::Builtin, LinearSolverKind::Mumps] {
        let mut previous: Option<f64> = None;
        for (n, h) in [
            (160, 0.05),
            (640, 0.0125),
            (2560, 0.003125),
            (10240, 0.00078125),
        ] {
            if linear == LinearSolverKind::Mumps && n > mumps_max_n {
                continue;
            }
            let spec_n = with_h(spec, h, root);
            let (plan, stats) = solve(&spec_n, Formulation::Explicit, linear);
            let iterations = plan.iterations.max(1) as f64;
            let per_iteration = plan.solve_seconds / iterations;
            let growth = previous.map(|p| per_iteration / p);
            previous = Some(per_iteration);
            let builtin = linear == LinearSolverKind::Builtin;
            let rest =
                builtin.then(|| (plan.solve_seconds - linear_algebra_seconds(&stats)) / iterations);
            let per_factor = (builtin && stats.factorizations > 0)
                .then(|| stats.factorization_time.as_secs_f64() / stats.factorizations as f64);
            let per_solve = (builtin && stats.solves > 0)
                .then(|| stats.solve_time.as_secs_f64() / stats.solves as f64);
            println!(
                "{:<8} {:>7} {:<8} {:>6} {:>12.2} {:>8} {:>12} {:>10} {:>9} {:>12}",
                n,
                h,
                name(linear),
                plan.iterations,
                1e3 * per_iteration,
                growth
                    .map(|g| format!("{g:.2}x"))
                    .unwrap_or_else(|| "-".into()),
                ms_or_dash(rest, 2),
                ms_or_dash(per_factor, 3),
                ms_or_dash(per_solve, 3),
                if stats.analyses > 0 {
                    format!("{:.1}", 1e3 * stats.analysis_time.as_secs_f64())
                } else {
                    "-".into()
                }
            );
            sweep.push(serde_json::json!({
                "n": n, "h": h, "linear_solver": name(linear), "iterations": plan.iterations,
                "seconds_per_iteration": per_iteration, "growth": growth,
                "rest_seconds_per_iteration": rest, "seconds_per_factorization": per_factor,
                "seconds_per_solve": per_solve, "factorizations": stats.factorizations,
                "solves": stats.solves,
                "analysis_seconds": stats.analysis_time.as_secs_f64(), "status": plan.status.to_string(),
            }));
        }
    }
    sweep.into()
}

/// Table 3: eight solves in two threads against the same eight one after
/// the other, `rounds` times, the two orders alternating from round to round
/// (a shared machine's speed drifts over seconds): the median of the rounds'
/// ratios.
fn two_threads(spec: &Spec, rounds: usize) -> serde_json::Value {
    println!(
        "\n== Eight solves (both models, four times): two threads against one after the other, {rounds} rounds"
    );
    let jobs: Vec<Formulation> = (0..8)
        .map(|i| {
            if i % 2 == 0 {
                Formulation::Explicit
            } else {
                Formulation::Implicit
            }
        })
        .collect();
    let serial = || {
        let start = Instant::now();
        for &m in &jobs {
            solve(spec, m, LinearSolverKind::Builtin);
        }
        start.elapsed().as_secs_f64()
    };
    let parallel = || {
        let start = Instant::now();
        std::thread::scope(|scope| {
            for half in jobs.chunks(4) {
                scope.spawn(move || {
                    for &m in half {
                        solve(spec, m, LinearSolverKind::Builtin);
                    }
                });
            }
        });
        start.elapsed().as_secs_f64()
    };
    let (mut serials, mut parallels, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds.max(1) {
        let (s, p) = if round % 2 == 0 {
            let s = serial();
            (s, parallel())
        } else {
            let p = parallel();
            (serial(), p)
        };
        println!(
            "round {round}: serial {:.1} ms, two threads {:.1} ms: ratio {:.2}",
            1e3 * s,
            1e3 * p,
            p / s
        );
        serials.push(s);
        parallels.push(p);
        ratios.push(p / s);
    }
    let ratio = median(ratios.clone());
    println!("median ratio {ratio:.2} (target <= 0.6)");
    serde_json::json!({
        "serial_seconds": median(serials),
        "parallel_seconds": median(parallels),
        "ratio": ratio,
        "round_ratios": ratios,
    })
}

fn main() {
    common::clock_as_in_wip();
    let root = common::root();
    let spec = common::paper_spec();
    let runs = env_usize("WIP_BENCH_RUNS", 5);
    let mumps_max_n = env_usize("WIP_BENCH_MUMPS_MAX_N", 2560);
    // `WIP_BENCH_ONLY=obstacles,threads` runs only those tables (to repeat
    // one on a noisy machine); the saved file then has only them.
    let only = std::env::var("WIP_BENCH_ONLY").unwrap_or_default();
    let wanted = |table: &str| only.is_empty() || only.split(',').any(|t| t.trim() == table);
    let mut json = serde_json::Map::new();
    if wanted("paper") {
        json.insert("paper_task".into(), task_table("Paper task", &spec, runs));
    }
    if wanted("obstacles") {
        let obstacles =
            Spec::from_file(&root.join("examples/obstacles-5.json")).expect("obstacles-5");
        json.insert(
            "obstacles_5".into(),
            task_table("Obstacles-5", &obstacles, runs),
        );
    }
    if wanted("sweep") {
        json.insert(
            "horizon_sweep".into(),
            horizon_sweep(&spec, &root, mumps_max_n),
        );
    }
    if wanted("threads") {
        json.insert("two_threads".into(), two_threads(&spec, runs));
    }
    common::save("linear_solvers", &json.into());
}
