//! `wip report`: a self-contained HTML report (plots, tables, 3-D animation)
//! of a plan and of closed-loop runs tracked over it.
use crate::io::write_atomic;
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wip_report::plan_report;

/// Arguments.
#[derive(clap::Args)]
#[command(
    after_help = "The page needs no network: the path and histograms are inline SVG, the time charts\n\
                  uPlot (embedded in the page), the animation a canvas script. Drag across a time chart\n\
                  to zoom every chart, tick the runs to show or hide them. Open it with ?autoplay=1 to\n\
                  start the animation, ?t=SECONDS to jump to a time, ?window=T0,T1 to open the charts on\n\
                  a time window, ?runs=0,3 to show only those runs (counted from 0).\n\n\
                  Example:\n  wip report out/plan.json --track out/track-push.json --track out/track-noise.json -o out/report.html"
)]
pub struct Args {
    /// The plan JSON written by `wip plan` (format wip-plan/1).
    #[arg(value_name = "PLAN.json")]
    pub plan: PathBuf,
    /// A closed-loop run written by `wip track` (format wip-track/1); repeat for several runs.
    #[arg(long = "track", value_name = "RESULT.json")]
    pub tracks: Vec<PathBuf>,
    /// Where to write the HTML page. Default: out/<plan name>.report.html
    /// (`out/paper.plan.json` gives `out/paper.report.html`).
    #[arg(short, long, value_name = "report.html")]
    pub output: Option<PathBuf>,
    /// No progress output.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.plan));
    let mut inputs: Vec<(&str, &Path)> = vec![("the plan", &args.plan)];
    inputs.extend(args.tracks.iter().map(|t| ("a --track file", t.as_path())));
    crate::io::check_outputs(&inputs, &[("-o", &output)])?;
    let spinner = crate::progress::spinner(args.quiet, "");
    spinner.set_message(format!("reading {}", args.plan.display()));
    // Steps of any length: the report draws the plan on its own times.
    let plan = wip_format::read_plan_any_steps(&args.plan)?;
    let mut tracks = Vec::with_capacity(args.tracks.len());
    for path in &args.tracks {
        spinner.set_message(format!("reading {}", path.display()));
        let track = wip_format::read_track(path)?;
        tracks.push(track);
    }
    spinner.set_message("drawing the plots");
    let html = plan_report(&plan, &tracks)
        .with_context(|| format!("building the report of {}", args.plan.display()))?;
    write_atomic(&output, html.as_bytes())?;
    spinner.finish_and_clear();
    if args.quiet {
        return Ok(ExitCode::SUCCESS);
    }
    crate::io::say_written(
        &[output.as_path()],
        &format!(
            " ({} KiB): the plan's {}, {}",
            html.len().div_ceil(1024),
            wip_format::num::count(plan.controls.len(), "step"),
            wip_format::num::count(tracks.len(), "tracked run")
        ),
    );
    Ok(ExitCode::SUCCESS)
}

/// `out/<plan name>.report.html`, the plan's name without a `.plan` suffix
/// (`wip plan`'s default output is `out/<spec name>.plan.json`).
fn default_output(plan: &Path) -> PathBuf {
    let stem = plan
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plan".into());
    let name = stem.strip_suffix(".plan").unwrap_or(&stem);
    PathBuf::from("out").join(format!("{name}.report.html"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_report_name_follows_the_plan() {
        assert_eq!(
            default_output(Path::new("out/paper.plan.json")),
            Path::new("out/paper.report.html")
        );
        assert_eq!(
            default_output(Path::new("/tmp/x/plan.json")),
            Path::new("out/plan.report.html")
        );
    }
}
