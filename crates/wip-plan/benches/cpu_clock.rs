//! What IPOPT's CPU clock costs on the paper's task: the solve time with the
//! C library's `getrusage` (a program that does not opt in) against the
//! solving thread's clock (`ipopt::use_thread_cpu_clock`, which the `wip`
//! binary opts in to). The opt-in lasts for the process, so each solve set
//! runs in a child process of its own, the two kinds alternated so that a
//! change in the machine's load hits both; printed, and saved as JSON under
//! `out/bench/cpu_clock.json`, with the plans' objectives and iterations
//! (the clock must not change them).
//!
//! Run with `cargo bench -p wip-plan --bench cpu_clock`. `WIP_BENCH_ROUNDS`
//! sets the pairs of children (default 5), `WIP_BENCH_RUNS` the solves each
//! (default 9).

#[allow(dead_code)] // shared with the other solve benchmarks
mod common;

use common::{env_usize, median};
use std::process::Command;
use wip_plan::PlanSettings;

/// Set in a child: `libc` or `thread`, the clock it solves with.
const CHILD: &str = "WIP_BENCH_CPU_CLOCK";

fn main() {
    match std::env::var(CHILD).as_deref() {
        Ok(clock) => child(clock),
        Err(_) => parent(),
    }
}

/// Solves the paper task `WIP_BENCH_RUNS` times with `clock` and prints one
/// JSON line: the solve times (s), the objective's bits and the iterations.
fn child(clock: &str) {
    if clock == "thread" {
        common::clock_as_in_wip();
    }
    assert_eq!(
        ipopt::cpu_clock_is_per_thread(),
        clock == "thread",
        "the clock asked for"
    );
    let spec = common::paper_spec();
    let runs = env_usize("WIP_BENCH_RUNS", 9);
    let settings = PlanSettings::default();
    let mut seconds = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let plan = wip_plan::solve(&spec, &settings, None).expect("the paper task solves");
        seconds.push(plan.solve_seconds);
        last = Some(plan);
    }
    let plan = last.expect("at least one solve");
    let line = serde_json::json!({
        "seconds": seconds,
        "objective_bits": format!("{:016x}", plan.objective.to_bits()),
        "iterations": plan.iterations,
    });
    println!("{line}");
}

/// One child's solve set with `clock`.
fn solve_set(clock: &str) -> serde_json::Value {
    let exe = std::env::current_exe().expect("the bench's own path");
    let out = Command::new(exe)
        .env(CHILD, clock)
        .output()
        .expect("the child runs");
    assert!(
        out.status.success(),
        "the {clock} child failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().rev().find(|l| l.starts_with('{'));
    serde_json::from_str(line.expect("the child's line")).expect("the child's JSON")
}

fn parent() {
    let rounds = env_usize("WIP_BENCH_ROUNDS", 5);
    let (mut libc, mut thread, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let mut outcomes = Vec::new();
    for round in 0..rounds {
        // Which kind goes first alternates too.
        let order = if round % 2 == 0 {
            ["libc", "thread"]
        } else {
            ["thread", "libc"]
        };
        let mut medians = [0.0; 2];
        for clock in order {
            let set = solve_set(clock);
            let seconds: Vec<f64> = serde_json::from_value(set["seconds"].clone()).unwrap();
            let m = median(seconds.clone());
            let k = usize::from(clock == "thread");
            medians[k] = m;
            [&mut libc, &mut thread][k].extend(seconds);
            outcomes.push((set["objective_bits"].clone(), set["iterations"].clone()));
        }
        ratios.push(medians[1] / medians[0]);
        println!(
            "round {round}: libc {:.2} ms, thread clock {:.2} ms per solve (ratio {:.3})",
            1e3 * medians[0],
            1e3 * medians[1],
            medians[1] / medians[0]
        );
    }
    let same = outcomes.windows(2).all(|w| w[0] == w[1]);
    let (ml, mt) = (median(libc), median(thread));
    let ratio = median(ratios.clone());
    println!(
        "paper task, median solve: C library's getrusage {:.2} ms, thread clock {:.2} ms; \
         thread/libc {:.3} (median of the rounds' ratios; {:.3} of the medians); plans {}",
        1e3 * ml,
        1e3 * mt,
        ratio,
        mt / ml,
        if same { "bit-identical" } else { "DIFFER" }
    );
    common::save(
        "cpu_clock",
        &serde_json::json!({
            "libc_median_seconds": ml, "thread_median_seconds": mt,
            "ratio_median_of_rounds": ratio, "round_ratios": ratios,
            "plans_identical": same,
        }),
    );
    assert!(same, "the clock changed the plan: {outcomes:?}");
}
