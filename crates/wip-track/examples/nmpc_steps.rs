//! Per-step solve times and iterations of `nmpc` on a plan under a scenario:
//! `cargo run --release -p wip-track --example nmpc_steps -- PLAN SCENARIO [SEED]`.
use wip_track::{simulate, Controller, ControllerKind, Reference, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: nmpc_steps PLAN SCENARIO [SEED]".into());
    }
    let plan = wip_format::read_plan(args[1].as_ref())?;
    let reference = Reference::from_plan(&plan)?;
    let mut scenario = Scenario::from_json_str(&std::fs::read_to_string(&args[2])?)?;
    if scenario.plant.tau_max.is_none() {
        scenario.plant.tau_max = Some(plan.bounds.tau_max);
    }
    let seed = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let c = Controller::design(ControllerKind::Nmpc, &reference, &scenario)?;
    let run = simulate(&reference, &c, &scenario, seed)?;
    let t = run.timing.as_ref().ok_or("no timing")?;
    // Step, wall time, the solving thread's CPU time, iterations.
    for (k, ((s, cpu), i)) in t
        .seconds
        .iter()
        .zip(&t.cpu_seconds)
        .zip(&t.iterations)
        .enumerate()
    {
        println!("{k} {:.3} ms {:.3} ms {i}", 1e3 * s, 1e3 * cpu);
    }
    println!("{:?}", run.metrics);
    // The built-in linear solver's work on this thread (zero with MUMPS, or
    // when the seed ran on another thread).
    let kkt = ipopt_kkt::thread_statistics();
    let steps = t.seconds.len().max(1) as f64;
    println!(
        "per step: {:.2} factorisations ({:.3} ms), {:.2} solves ({:.3} ms), {:.3} analyses",
        kkt.factorizations as f64 / steps,
        kkt.factorization_time.as_secs_f64() * 1e3 / steps,
        kkt.solves as f64 / steps,
        kkt.solve_time.as_secs_f64() * 1e3 / steps,
        kkt.analyses as f64 / steps,
    );
    Ok(())
}
