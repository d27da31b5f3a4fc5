//! `wip export`: a plan as a control law a robot's controller runs at its
//! own rate (`wip_track::export`, docs/EXPORT.md), as CSV or JSON.

use crate::io::{check_outputs, write_atomic};
use anyhow::Context;
use clap::ValueEnum;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wip_track::export::{design_control_law, ExportDocument, ExportError, ExportSettings};
use wip_track::{Reference, Scenario};

/// The file format of the law.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// One row per controller step, units in the header.
    Csv,
    /// `wip-export/1`: one array per column, units, robot, kinematics.
    Json,
}

/// Export a plan as a time-varying state-feedback law at a controller's rate.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  \
wip export out/plan.json --rate 100 -o out/law.csv\n  \
wip export out/lab.plan.json --rate 200 -o out/lab-law.json\n  \
wip export out/plan.json --rate 100 -o out/law.json --scenario examples/scenarios/mismatch-push-noise-dob.json   # its weights\n  \
wip export out/plan.json --rate 500 --format json -o -\n\n\
Each row i (t = i / rate): the reference pose, speed and heading rate, tilt and tilt rate, each wheel's\n\
physical angle and angular speed (left, right; forward positive) and motor speed, the feedforward\n\
torques, and the gain K_i: tau = tau_ff - K_i (z - z_ref) with z = (x, y, theta, alpha, phi_left,\n\
phi_right, alpha_dot, wheel_left, wheel_right). The reference and the gains are designed at the\n\
controller's step (docs/EXPORT.md); after the last row its gain holds the final rest.\n\
Exit codes: 0 written, 2 bad input (a rate below the plan's, a scenario with integral action, ...).")]
pub struct Args {
    /// The plan (JSON `wip-plan/1`, from `wip plan`).
    plan: PathBuf,
    /// The controller's rate (Hz), at least the plan's.
    #[arg(long)]
    rate: f64,
    /// Where to write the law: `.csv` or `.json` (or `--format`); `-` is the standard output.
    #[arg(short, long)]
    output: PathBuf,
    /// The file format (default: from the output's extension).
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Take the TVLQR weights from this scenario file (`weights`; default: `wip track`'s).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The actuators' torque limit (N m) the reference's torques keep to (default: the plan's tau_max).
    #[arg(long)]
    tau_max: Option<f64>,
    /// Refuse a reference that strays further than this from the plan (m).
    #[arg(long, default_value_t = wip_track::export::DEFAULT_MAX_DEVIATION)]
    max_deviation: f64,
    /// No summary.
    #[arg(short, long)]
    quiet: bool,
}

/// The format of `--format`, else of the output's extension.
fn format_of(args: &Args) -> anyhow::Result<Format> {
    if let Some(f) = args.format {
        return Ok(f);
    }
    match args.output.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("csv") => Ok(Format::Csv),
        Some(e) if e.eq_ignore_ascii_case("json") => Ok(Format::Json),
        _ => anyhow::bail!(
            "-o {}: name a .csv or .json file, or give --format csv|json",
            args.output.display()
        ),
    }
}

/// The TVLQR weights: the scenario's, the ones it leaves out (or all
/// without a scenario) the defaults scaled to the plan's robot, as tracking does.
fn weights(path: Option<&Path>, reference: &Reference) -> anyhow::Result<wip_track::Weights> {
    let scale = wip_track::RobotScale::of_reference(reference);
    let Some(path) = path else {
        return Ok(wip_track::lqr::WeightSettings::default().resolve(&scale));
    };
    let text = wip_format::read_text(path)
        .with_context(|| format!("reading the scenario {}", path.display()))?;
    let sc = Scenario::from_json_str(&text).with_context(|| format!("{}", path.display()))?;
    Ok(sc.design.weights.resolve(&scale))
}

/// Run `wip export`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let format = format_of(&args)?;
    let mut inputs = vec![("the plan", args.plan.as_path())];
    if let Some(s) = &args.scenario {
        inputs.push(("the scenario", s.as_path()));
    }
    check_outputs(&inputs, &[("-o", &args.output)])?;
    let plan = wip_format::read_plan(&args.plan)?;
    let reference =
        Reference::from_plan(&plan).with_context(|| format!("{}", args.plan.display()))?;
    if let Some(t) = args.tau_max {
        anyhow::ensure!(
            t.is_finite() && t > 0.0,
            "--tau-max {t}: must be a positive number of newton metres"
        );
    }
    anyhow::ensure!(
        args.max_deviation.is_finite() && args.max_deviation > 0.0,
        "--max-deviation {}: must be a positive number of metres",
        args.max_deviation
    );
    let settings = ExportSettings {
        rate: args.rate,
        weights: weights(args.scenario.as_deref(), &reference)?,
        tau_max: args.tau_max,
        max_deviation: args.max_deviation,
    };
    let law = design_control_law(&reference, &settings).map_err(|e| match e {
        ExportError::Rate { .. } => anyhow::anyhow!("--{e}"),
        ExportError::Strays { .. } | ExportError::Step { .. } => {
            anyhow::anyhow!("{}: {e}", args.plan.display())
        }
        e => anyhow::Error::new(e).context(match &args.scenario {
            Some(s) => format!("the weights of {}", s.display()),
            None => "the default weights".to_string(),
        }),
    })?;
    let doc: ExportDocument = law.document();
    let bytes = match format {
        Format::Csv => doc.to_csv(),
        Format::Json => serde_json::to_string(&doc)? + "\n",
    };
    write_atomic(&args.output, bytes.as_bytes())?;
    if !args.quiet {
        let max_tau = doc
            .tau_left
            .iter()
            .chain(&doc.tau_right)
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        crate::io::say_written(
            &[args.output.as_path()],
            &format!(
                ": {} at {} Hz ({} kinematics); the reference stays within {:.2e} m \
                 of the plan; feedforward |τ| ≤ {:.3} N m (limit {} N m)",
                wip_format::num::count(doc.n_rows, "row"),
                doc.rate_hz,
                doc.kinematics,
                doc.plan_deviation,
                max_tau,
                doc.tau_max
            ),
        );
    }
    Ok(ExitCode::SUCCESS)
}
