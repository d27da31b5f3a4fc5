//! Multi-start over homotopy classes against one solve, on the shipped
//! obstacle layouts, both models: the wall time of the default number of
//! starts (`wip_plan::DEFAULT_STARTS`) on two threads over one solve's
//! (median of `WIP_BENCH_RUNS` (5) pairs, run in alternating order so that
//! the machine's load falls on both alike; target at most 2.5×), and the
//! objectives each reaches, with the best over `WIP_BENCH_MAX_STARTS` (8)
//! starts for reference. `work` is the multi-start's solves' summed wall
//! times over the one solve's: on a machine whose two cores are free the
//! wall-time ratio comes near half of it, and the shared machine's load
//! (printed) shows in the difference.
//!
//! Printed and saved as JSON under `out/bench/multistart.json`.
//! Run with `cargo bench -p wip-plan --bench multistart` (or `make bench`).

#[allow(dead_code)] // shared with the other solve benchmarks
mod common;

use common::{env_usize, median, root, save};
use std::time::Instant;
use wip_plan::{Formulation, Plan, PlanSettings, Spec};

const LAYOUTS: [&str; 5] = [
    "obstacles-3-chords",
    "obstacles-3-b",
    "obstacles-3-c",
    "obstacles-5",
    "obstacles-10",
];

fn solve(spec: &Spec, model: Formulation, starts: usize) -> (Plan, f64) {
    let settings = PlanSettings {
        model: Some(model),
        starts: Some(starts),
        threads: Some(2),
        ..Default::default()
    };
    let t = Instant::now();
    let plan = wip_plan::solve(spec, &settings, None).expect("the solve runs");
    (plan, t.elapsed().as_secs_f64())
}

fn main() {
    common::clock_as_in_wip();
    let runs = env_usize("WIP_BENCH_RUNS", 5);
    let most = env_usize("WIP_BENCH_MAX_STARTS", 8);
    let k = wip_plan::DEFAULT_STARTS;
    println!(
        "\n== Multi-start ({k} starts, 2 threads) against one solve: wall time (median of {runs}) and objectives"
    );
    println!(
        "{:<20} {:<9} {:>9} {:>9} {:>6} {:>6} {:>13} {:>13} {:>7} {:>13} {:>6}",
        "layout",
        "model",
        "one ms",
        "multi ms",
        "ratio",
        "work",
        "one",
        "multi",
        "lower",
        "best of",
        "at"
    );
    let mut rows = Vec::new();
    let mut ratios = Vec::new();
    for name in LAYOUTS {
        let spec = Spec::from_file(&root().join(format!("examples/{name}.json"))).expect(name);
        for model in [Formulation::Explicit, Formulation::Implicit] {
            let (mut one_t, mut multi_t, mut work) = (Vec::new(), Vec::new(), Vec::new());
            let (mut one, mut multi) = (None, None);
            for r in 0..runs {
                let mut pair = |first_multi: bool| {
                    if first_multi {
                        let (p, t) = solve(&spec, model, k);
                        multi_t.push(t);
                        let starts = &p.search.as_ref().expect("a multi-start").starts;
                        work.push(starts.iter().map(|s| s.solve_seconds).sum::<f64>());
                        multi = Some(p);
                    } else {
                        let (p, t) = solve(&spec, model, 1);
                        one_t.push(t);
                        one = Some(p);
                    }
                };
                pair(r % 2 == 0);
                pair(r % 2 == 1);
            }
            let (one, multi) = (one.unwrap(), multi.unwrap());
            let (best, _) = solve(&spec, model, most);
            let search = best.search.as_ref().expect("a multi-start");
            let (one_ms, multi_ms) = (1e3 * median(one_t), 1e3 * median(multi_t));
            let ratio = multi_ms / one_ms;
            let work = 1e3 * median(work) / one_ms;
            ratios.push(ratio);
            let lower = 100.0 * (1.0 - multi.objective / one.objective);
            println!(
                "{:<20} {:<9} {:>9.1} {:>9.1} {:>6.2} {:>6.2} {:>13.6e} {:>13.6e} {:>6.2}% {:>13.6e} {:>3}/{}",
                name,
                model.to_string(),
                one_ms,
                multi_ms,
                ratio,
                work,
                one.objective,
                multi.objective,
                lower,
                best.objective,
                search.winner.map_or("-".into(), |w| w.to_string()),
                search.starts.len()
            );
            rows.push(serde_json::json!({
                "layout": name,
                "model": model.to_string(),
                "one_ms": one_ms,
                "multi_ms": multi_ms,
                "ratio": ratio,
                "work": work,
                "one_objective": one.objective,
                "multi_objective": multi.objective,
                "multi_converged": multi.converged,
                "multi_winner": multi.search.as_ref().and_then(|s| s.winner),
                "best_objective": best.objective,
                "best_winner": search.winner,
                "best_starts": search.starts.len(),
            }));
        }
    }
    let median_ratio = median(ratios.clone());
    let worst = ratios.iter().copied().fold(0.0, f64::max);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "median ratio {median_ratio:.2}, largest {worst:.2} (target ≤ 2.5); load average {}",
        load.split_whitespace().next().unwrap_or("?")
    );
    save(
        "multistart",
        &serde_json::json!({
            "starts": k,
            "threads": 2,
            "runs": runs,
            "rows": rows,
            "median_ratio": median_ratio,
            "largest_ratio": worst,
        }),
    );
}
