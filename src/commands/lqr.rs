//! `wip lqr`: the paper's linearised model (21) and its LQR gain (section 6.2),
//! or the discrete rest gain of the variational model.

use crate::io::outln;

use anyhow::Context;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use wip_format::num::short;
use wip_model::{Model, ParamOverrides, Params};
use wip_track::linear::{finite_difference_model, LINEAR_STATE_NAMES};
use wip_track::lqr::{
    check_damping, design_paper_lqr, design_rest_lqr, largest_stable_period,
    paper_gain_on_variational, sampled_stability, PAPER_Q,
};
use wip_track::nalgebra::DMatrix;
use wip_track::{RobotScale, WeightSettings};

/// Print the paper's LQR design: A, B, K, closed-loop eigenvalues, Riccati residual, sampled stability.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wip lqr --paper --json\n  wip lqr --paper --damping 0.001 --h 0.01\n  wip lqr --rest --h 0.05"
)]
pub struct Args {
    /// The paper's design: CARE on the linear model (21), Q = diag(1500, 350, 0.1, 0, 0, 1), R = I.
    #[arg(long, conflicts_with = "rest")]
    paper: bool,
    /// The stationary discrete LQR of the variational model at upright rest (default weights).
    #[arg(long)]
    rest: bool,
    /// Robot parameters (JSON with any of MODEL.md's names, the others the
    /// default robot's, as in a spec); default: MODEL.md's robot.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Viscous damping d_v between body and wheels in the linear model (N m s/rad, 0 to 1e6; --paper only).
    #[arg(long, default_value_t = 0.0, conflicts_with = "rest")]
    damping: f64,
    /// Control period at which the gain's sampled-data stability is checked (s, 1e-6 to 10).
    #[arg(long, default_value_t = 0.05)]
    h: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The shortest control period `--h` takes (s): the sampled-data check
/// bisects down to 1e-7 s.
const MIN_PERIOD: f64 = 1e-6;
/// The longest control period `--h` takes (s).
const MAX_PERIOD: f64 = 10.0;

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().cloned().collect())
        .collect()
}

fn max_rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax()).max(f64::MIN_POSITIVE);
    (a - b).amax() / scale
}

/// Print JSON to stdout; a closed pipe (`| head`) is not an error.
fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{}", serde_json::to_string_pretty(v)?) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

/// The robot of a `--params` file: any of MODEL.md's names, the others the
/// default robot's, as a spec's `params` and `wip step` take them
/// (`wip_model::ParamOverrides`); a note names the fields taken from the
/// default robot.
fn read_params(path: &std::path::Path) -> anyhow::Result<Params> {
    let text =
        wip_format::read_text(path).with_context(|| format!("reading {}", path.display()))?;
    let overrides = ParamOverrides::from_json_str(&text)
        .with_context(|| format!("parameters in {}", path.display()))?;
    let params = overrides
        .resolve()
        .with_context(|| format!("parameters in {}", path.display()))?;
    let missing = overrides.missing();
    if !missing.is_empty() {
        eprintln!(
            "note: {}: {} not given, the default robot's values are used (docs/MODEL.md)",
            path.display(),
            missing.join(", ")
        );
    }
    Ok(params)
}

/// Run `wip lqr`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(args.paper || args.rest, "say which design: --paper (the paper's continuous LQR) or --rest (discrete, variational model)");
    // A control period, not any positive number: 1e300 s overflowed the
    // sampled-data check, 1e-300 s printed three hundred digits.
    anyhow::ensure!(
        (MIN_PERIOD..=MAX_PERIOD).contains(&args.h),
        "--h {}: the control period must be between {MIN_PERIOD:e} and {MAX_PERIOD} s",
        short(args.h)
    );
    check_damping(args.damping).map_err(|m| anyhow::anyhow!("--damping: {m}"))?;
    let params = match &args.params {
        Some(p) => read_params(p)?,
        None => Params::default(),
    };
    if args.rest {
        return run_rest(&params, &args);
    }
    let d = design_paper_lqr(&params, args.damping)?;
    let fd = finite_difference_model(&params, args.damping);
    let sampled = sampled_stability(&d.model, &d.k, args.h);
    let h_max = largest_stable_period(&d.model, &d.k, 1e-7, args.h);
    let model = Model::new(params)?;
    let rho_var = paper_gain_on_variational(&model, &d.k, args.h)?;
    let eig: Vec<[f64; 2]> = d.eigenvalues.iter().map(|l| [l.re, l.im]).collect();
    let out = json!({
        "design": "paper (CARE on the linear model (21))",
        "state_order": LINEAR_STATE_NAMES,
        "input_order": ["τ1", "τ2"],
        "damping": args.damping,
        "Q_diag": PAPER_Q,
        "R_diag": [1.0, 1.0],
        "A": rows(&d.model.a),
        "B": rows(&d.model.b),
        "K": rows(&d.k),
        "eigenvalues": eig,
        "riccati_residual": d.riccati_residual,
        "linearisation_check": {
            "method": "central finite differences of the section 6.1 equations at rest",
            "max_rel_diff_A": max_rel_diff(&d.model.a, &fd.a),
            "max_rel_diff_B": max_rel_diff(&d.model.b, &fd.b),
        },
        "discrete_stable_at_h": sampled,
        "largest_stable_period": h_max,
        "on_variational_model_at_h": { "h": args.h, "spectral_radius": rho_var, "stable": rho_var < 1.0 },
    });
    if args.json {
        print_json(&out)?;
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "The paper's LQR on the linear model (21), d_v = {}",
        short(args.damping)
    )?;
    outln!("state (d, α, θ, ḋ, α̇, θ̇), input (τ1, τ2) = (left, right), u = −K x")?;
    outln!("A =\n{:.6}B =\n{:.6}K =\n{:.6}", d.model.a, d.model.b, d.k)?;
    outln!("closed-loop eigenvalues:")?;
    for l in &d.eigenvalues {
        outln!("  {:12.4} {:+12.4}i", l.re, l.im)?;
    }
    outln!("CARE relative residual {:.2e}", d.riccati_residual)?;
    outln!(
        "linearisation vs finite differences: max rel. diff A {:.1e}, B {:.1e}",
        max_rel_diff(&d.model.a, &fd.a),
        max_rel_diff(&d.model.b, &fd.b)
    )?;
    outln!(
        "sampled at h = {} s (ZOH): spectral radius {:.4} → {}",
        short(args.h),
        sampled.spectral_radius,
        if sampled.stable { "stable" } else { "UNSTABLE" }
    )?;
    match h_max {
        Some(hm) => outln!(
            "largest stable control period: {hm:.3e} s ({:.0} Hz)",
            1.0 / hm
        ),
        None => outln!("not stable even at 1e-7 s"),
    }?;
    outln!(
        "on the variational model at h = {} s: spectral radius {rho_var:.4} → {}",
        short(args.h),
        if rho_var < 1.0 { "stable" } else { "UNSTABLE" }
    )?;
    Ok(ExitCode::SUCCESS)
}

fn run_rest(params: &Params, args: &Args) -> anyhow::Result<ExitCode> {
    let model = Model::new(*params)?;
    // The tracking defaults for this robot within the default bounds
    // (Bryson's rule, wip_track::scale): the paper robot's own for it.
    let scale = RobotScale::of(params, &wip_format::Bounds::default());
    let w = WeightSettings::default().resolve(&scale);
    let d = design_rest_lqr(&model, args.h, &w)?;
    let out = json!({
        "design": "discrete LQR of the variational model at upright rest (DARE, structured doubling)",
        "h": args.h,
        "state_order": ["d (along heading)", "θ", "α", "vα", "vφ1", "vφ2"],
        "input_order": ["τ1", "τ2"],
        "weights": w,
        "K": rows(&d.k_reduced),
        "riccati_residual": d.riccati_residual,
        "spectral_radius": d.spectral_radius,
    });
    if args.json {
        print_json(&out)?;
    } else {
        outln!(
            "Discrete LQR of the variational model at rest, h = {} s",
            short(args.h)
        )?;
        outln!(
            "state (d, θ, α, vα, vφ1, vφ2), u = −K z\nK =\n{:.6}",
            d.k_reduced
        )?;
        outln!(
            "DARE relative residual {:.2e}, closed-loop spectral radius {:.4}",
            d.riccati_residual,
            d.spectral_radius
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params_file(text: &str) -> anyhow::Result<Params> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("robot.json");
        std::fs::write(&path, text)?;
        read_params(&path)
    }

    /// A params file may give any subset of the fields, as a spec's `params`
    /// may: `{"mb": 0.3}` was refused with "missing field `rw`".
    #[test]
    fn a_partial_params_file_takes_the_other_fields_from_the_default_robot() {
        let p = params_file(r#"{"mb": 0.3}"#).unwrap();
        assert_eq!(p.mb, 0.3);
        let d = Params::default();
        assert_eq!((p.rw, p.dw, p.i_byy), (d.rw, d.dw, d.i_byy));
        assert_eq!(params_file("{}").unwrap(), d);
        // Unknown names and bad values are still refused, naming them.
        let e = format!("{:#}", params_file(r#"{"mass": 0.3}"#).unwrap_err());
        assert!(e.contains("mass"), "{e}");
        let e = format!("{:#}", params_file(r#"{"IWyy": 0}"#).unwrap_err());
        assert!(e.contains("IWyy"), "{e}");
    }
}
