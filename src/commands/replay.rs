//! `wip replay`: replay a plan's controls through the explicit model (the paper's fig. 11).

use crate::io::{outln, write_one};
use std::path::PathBuf;
use std::process::ExitCode;

/// Replay a plan's controls open loop through the explicit model and report the drift.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  wip replay out/plan.json --threshold 0.01 -o out/replay.json")]
pub struct Args {
    /// The plan (JSON, from `wip plan`).
    plan: PathBuf,
    /// Deviation threshold whose first crossing is reported (m).
    #[arg(long, default_value_t = 0.01)]
    threshold: f64,
    /// Write the replay (time series of states and deviations) as JSON.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// Run `wip replay`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        args.threshold > 0.0,
        "--threshold must be positive, got {}",
        args.threshold
    );
    if let Some(out) = &args.output {
        crate::io::check_outputs(&[("the plan", &args.plan)], &[("-o", out)])?;
    }
    // Steps of any length: the replay takes each step with its own.
    let plan = wip_format::read_plan_any_steps(&args.plan)?;
    let r = wip_plan::replay(&plan, args.threshold)?;
    let steps = if plan.segments.is_empty() {
        format!("steps of h = {} s", plan.h)
    } else {
        format!("steps in {} segments timed apart", plan.segments.len())
    };
    outln!(
        "replay of {} ({} {steps}, {} model plan)",
        args.plan.display(),
        plan.n_steps,
        plan.model
    )?;
    outln!(
        "{:>8} {:>14} {:>14}",
        "t (s)",
        "position (m)",
        "max state dev"
    )?;
    let every = (r.t.len() / 10).max(1);
    for k in (0..r.t.len())
        .step_by(every)
        .chain(std::iter::once(r.t.len() - 1))
    {
        outln!(
            "{:>8.2} {:>14.3e} {:>14.3e}",
            r.t[k],
            r.position_deviation[k],
            r.state_deviation[k]
        )?;
    }
    match r.first_exceeds {
        Some(t) => outln!(
            "position deviation first exceeds {} m at t = {t:.2} s",
            r.threshold
        ),
        None => outln!("position deviation stays below {} m", r.threshold),
    }?;
    if let Some(f) = &r.failure {
        outln!("the replay stopped early: {f}")?;
    }
    if let Some(out) = &args.output {
        write_one(out, serde_json::to_string_pretty(&r)?.as_bytes(), false)?;
    }
    Ok(ExitCode::SUCCESS)
}
