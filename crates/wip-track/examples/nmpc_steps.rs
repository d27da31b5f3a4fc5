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
    Ok(())
}
