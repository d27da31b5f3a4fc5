//! `wip report`: a self-contained HTML report (plots, tables, 3-D animation)
//! of a plan and of closed-loop runs tracked over it.
use crate::io::write_atomic;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use wip_report::plan_report;

/// Arguments.
#[derive(clap::Args)]
#[command(
    after_help = "The page needs no network: plots are inline SVG, the animation is a canvas script.\n\
                  Open it with ?autoplay=1 to start the animation, ?t=SECONDS to jump to a time.\n\n\
                  Example:\n  wip report out/plan.json --track out/track-push.json --track out/track-noise.json -o out/report.html"
)]
pub struct Args {
    /// The plan JSON written by `wip plan` (format wip-plan/1).
    #[arg(value_name = "PLAN.json")]
    pub plan: PathBuf,
    /// A closed-loop run written by `wip track` (format wip-track/1); repeat for several runs.
    #[arg(long = "track", value_name = "RESULT.json")]
    pub tracks: Vec<PathBuf>,
    /// Where to write the HTML page.
    #[arg(short, long, value_name = "report.html")]
    pub output: PathBuf,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let spinner = indicatif::ProgressBar::new_spinner();
    spinner.enable_steady_tick(Duration::from_millis(120));
    spinner.set_message(format!("reading {}", args.plan.display()));
    let plan = wip_format::read_plan(&args.plan)?;
    let mut tracks = Vec::with_capacity(args.tracks.len());
    for path in &args.tracks {
        spinner.set_message(format!("reading {}", path.display()));
        let track = wip_format::read_track(path)?;
        tracks.push(track);
    }
    spinner.set_message("drawing the plots");
    let html = plan_report(&plan, &tracks)
        .with_context(|| format!("building the report of {}", args.plan.display()))?;
    write_atomic(&args.output, html.as_bytes())?;
    spinner.finish_and_clear();
    eprintln!(
        "wrote {} ({} KiB): plan with {} steps, {} tracked run(s)",
        args.output.display(),
        html.len().div_ceil(1024),
        plan.controls.len(),
        tracks.len()
    );
    Ok(ExitCode::SUCCESS)
}
