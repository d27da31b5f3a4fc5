//! `wip pendulum`: the pendulum study of the paper's section 3.
//!
//! Simulates the R² pendulum with forward Euler (9), RK4 on (8), the
//! variational integrator (10) and the Lie-group variant, and writes into
//! `--out` (default `out/pendulum`):
//!
//! - `<method>.csv`: `t,qx,qy,energy,constraint_error` (SI units), one row per
//!   recorded step (`--every N` keeps every N-th);
//! - `summary.json`: the run's summary object (method, h, t, steps,
//!   max_abs_energy_error, max_constraint_error, diverged, diverged_at, …), or
//!   an array of them for `--method all`;
//! - `<method>_energy.svg` (energy against t), `<method>_xy.svg` (x and y
//!   against t), `<method>_phase.svg` (the x–y phase portrait): the paper's
//!   figs. 3–5;
//! - for `--method all`: `energy_error.svg` and `constraint_error.svg`
//!   comparing the methods on log axes;
//! - with `--sweep`: `sweep_<method>.svg`, the energy error `|E − E_exact|`
//!   over `--t` for h ∈ {1, 0.1, 0.01, 0.001} on a log axis (figs. 6–7), and
//!   `sweep.json` (an array of summaries).
//!
//! With `--report`, also `report.html`: the study's page as laid out by
//! `wip_report::pendulum_report` (this command only hands it the runs; with
//! `--sweep` the sweep runs are included).

use crate::io::{outln, Outputs};
use anyhow::Context;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use wip_format::num::short;
use wip_model::pendulum::{simulate_strided, Method, PendulumParams, PendulumRun, PendulumSummary};
use wip_report::plot::LinePlot;
use wip_report::PendulumRunData;

/// The step sizes of the paper's figs. 6–7.
const SWEEP_H: [f64; 4] = [1.0, 0.1, 0.01, 0.001];

/// Arguments of `wip pendulum`.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wip pendulum --method vi --h 0.01 --t 2000\n  wip pendulum --method all --h 0.001 --t 10 --sweep --out out/pendulum"
)]
pub struct Args {
    /// Integration scheme: fem (forward Euler (9)), rk4 (RK4 on (8)), vi (the
    /// variational integrator (10)), lie (Lie-group VI on SO(2)), or all.
    #[arg(long, default_value = "all")]
    method: String,
    /// Time step h (s).
    #[arg(long = "h", default_value_t = 0.01, allow_negative_numbers = true)]
    h: f64,
    /// Simulated duration T (s).
    #[arg(long = "t", default_value_t = 10.0, allow_negative_numbers = true)]
    t: f64,
    /// Output folder.
    #[arg(long, default_value = "out/pendulum")]
    out: PathBuf,
    /// Initial angle θ0 (rad) from the +x axis, released at rest (0: the paper's horizontal start q0 = (L, 0)).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    theta0: f64,
    /// Bob mass m (kg).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    m: f64,
    /// Rod length L (m).
    #[arg(long = "l", default_value_t = 1.0, allow_negative_numbers = true)]
    l: f64,
    /// Gravitational acceleration g (m/s²).
    #[arg(long, default_value_t = 9.81, allow_negative_numbers = true)]
    g: f64,
    /// Write every N-th step to the CSV files (the summary always covers every step).
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Also run the step-size sweep h ∈ {1, 0.1, 0.01, 0.001} over T (the paper's figs. 6–7).
    #[arg(long)]
    sweep: bool,
    /// Also write report.html (the wip-report page of these runs, and of the sweep with --sweep).
    #[arg(long)]
    report: bool,
}

/// Run `wip pendulum`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (methods, params) = checked_inputs(&args)?;
    let out = &args.out;
    // The folder's files can be written: checked before the runs.
    wip_format::output::check_folder("--out", out)?;

    // Every file or none: all are staged in the folder, then renamed together.
    let mut outputs = Outputs::new();
    let mut runs = Vec::new();
    // Runs handed to the HTML report (main runs, then sweep runs).
    let mut report_runs: Vec<PendulumRunData> = Vec::new();
    let bar = crate::progress::spinner(false, "simulating");
    for &method in &methods {
        bar.set_message(format!(
            "simulating {} over {} s at h = {} s",
            method.name(),
            args.t,
            args.h
        ));
        let run = simulate_strided(method, args.h, args.t, &params, args.every)?;
        write_run_files(&mut outputs, out, &run)?;
        if args.report {
            report_runs.push(report_data(&run));
        }
        runs.push(run);
    }
    bar.finish_and_clear();
    let summaries: Vec<&PendulumSummary> = runs.iter().map(|r| &r.summary).collect();
    let json = if summaries.len() == 1 {
        serde_json::to_string_pretty(summaries[0])?
    } else {
        serde_json::to_string_pretty(&summaries)?
    };
    outputs.stage_owned(&out.join("summary.json"), format!("{json}\n").as_bytes())?;
    if runs.len() > 1 {
        write_comparison(&mut outputs, out, &runs)?;
    }
    outln!(
        "pendulum: m = {} kg, L = {} m, g = {} m/s², θ0 = {} rad, exact energy {} J",
        short(params.m),
        short(params.l),
        short(params.g),
        short(params.theta0),
        short(params.energy_reference())
    )?;
    print_table(&summaries)?;

    if args.sweep {
        write_sweep(&args, &methods, &params, &mut outputs, &mut report_runs)?;
    }
    if args.report {
        let html = wip_report::pendulum_report(&report_runs);
        outputs.stage_owned(&out.join("report.html"), html.as_bytes())?;
    }
    crate::io::commit(outputs, false)?;
    Ok(ExitCode::SUCCESS)
}

/// The methods and the pendulum of the command line, checked.
fn checked_inputs(args: &Args) -> anyhow::Result<(Vec<Method>, PendulumParams)> {
    let methods: Vec<Method> = if args.method.eq_ignore_ascii_case("all") {
        Method::ALL.to_vec()
    } else {
        vec![args.method.parse::<Method>()?]
    };
    if !(args.h.is_finite() && args.h > 0.0) {
        anyhow::bail!(
            "--h {} must be a positive finite time step in seconds",
            args.h
        );
    }
    if !(args.t.is_finite() && args.t > 0.0) {
        anyhow::bail!(
            "--t {} must be a positive finite duration in seconds",
            args.t
        );
    }
    if args.h > args.t {
        // It ran one step past the duration and reported 0 steps.
        anyhow::bail!(
            "--h {} is longer than the duration --t {}: not one step fits",
            short(args.h),
            short(args.t)
        );
    }
    if args.every == 0 {
        anyhow::bail!("--every must be at least 1");
    }
    let params = PendulumParams {
        m: args.m,
        l: args.l,
        g: args.g,
        theta0: args.theta0,
    };
    params.validate()?;
    Ok((methods, params))
}

/// The step-size sweep (figs. 6–7): a plot of each method's energy error
/// for every h of [`SWEEP_H`], `sweep.json`, and its table.
fn write_sweep(
    args: &Args,
    methods: &[Method],
    params: &PendulumParams,
    outputs: &mut Outputs,
    report_runs: &mut Vec<PendulumRunData>,
) -> anyhow::Result<()> {
    let out = &args.out;
    let mut sweep = Vec::new();
    for &method in methods {
        // Log scale: the errors span 1e-14 J (VI) to 1e3 J (diverging runs).
        let mut plot = LinePlot::new(
            &format!(
                "{}: energy error over {} s for several h",
                method.label(),
                args.t
            ),
            "t [s]",
            "|E - E_exact| [J]",
        )
        .log_y();
        for h in SWEEP_H {
            let r = simulate_strided(method, h, args.t, params, 1)?;
            let de: Vec<f64> = r
                .energy
                .iter()
                .map(|e| (e - r.summary.energy_reference).abs())
                .collect();
            plot = plot.series(&format!("h = {h} s"), &r.t, &de);
            // The main run is already in the report when h equals --h.
            if args.report && h != args.h {
                report_runs.push(report_data(&r));
            }
            sweep.push(r.summary);
        }
        write_svg(
            outputs,
            &out.join(format!("sweep_{}.svg", method.name())),
            &plot,
        )?;
    }
    let json = serde_json::to_string_pretty(&sweep)?;
    outputs.stage_owned(&out.join("sweep.json"), format!("{json}\n").as_bytes())?;
    outln!("\nstep-size sweep over {} s:", args.t)?;
    print_table(&sweep.iter().collect::<Vec<_>>())?;
    Ok(())
}

/// The run as the report crate's plain data.
fn report_data(run: &PendulumRun) -> PendulumRunData {
    let name = match run.summary.method {
        Method::Fem => "FEM",
        Method::Rk4 => "RK4",
        Method::Vi => "VI",
        Method::Lie => "Lie",
    };
    PendulumRunData {
        method: name.to_string(),
        h: run.summary.h,
        t: run.t.clone(),
        qx: run.q.iter().map(|q| q[0]).collect(),
        qy: run.q.iter().map(|q| q[1]).collect(),
        energy: run.energy.clone(),
        constraint_error: run.constraint_error.clone(),
    }
}

/// CSV and the three per-method plots.
fn write_run_files(outputs: &mut Outputs, out: &Path, run: &PendulumRun) -> anyhow::Result<()> {
    let s = &run.summary;
    let name = s.method.name();
    let mut csv = String::with_capacity(run.t.len() * 80);
    csv.push_str("t [s],qx [m],qy [m],energy [J],constraint_error [m]\n");
    for k in 0..run.t.len() {
        writeln!(
            csv,
            "{},{},{},{},{}",
            wip_format::num::csv(run.t[k]),
            wip_format::num::csv(run.q[k][0]),
            wip_format::num::csv(run.q[k][1]),
            wip_format::num::csv(run.energy[k]),
            wip_format::num::csv(run.constraint_error[k])
        )?;
    }
    outputs.stage_owned(&out.join(format!("{name}.csv")), csv.as_bytes())?;

    let label = s.method.label();
    let what = format!("{label}, h = {} s, {} s", s.h, s.t);
    let fell = s
        .diverged_at
        .map(|t| format!(" (diverged at {t:.3} s)"))
        .unwrap_or_default();
    let x: Vec<f64> = run.q.iter().map(|q| q[0]).collect();
    let y: Vec<f64> = run.q.iter().map(|q| q[1]).collect();
    let energy = LinePlot::new(&format!("Total energy: {what}{fell}"), "t [s]", "E [J]")
        .series("E", &run.t, &run.energy)
        .hline(s.energy_reference, "exact");
    write_svg(outputs, &out.join(format!("{name}_energy.svg")), &energy)?;
    let xy = LinePlot::new(&format!("Position: {what}{fell}"), "t [s]", "q [m]")
        .series("x", &run.t, &x)
        .series("y", &run.t, &y);
    write_svg(outputs, &out.join(format!("{name}_xy.svg")), &xy)?;
    let phase = LinePlot::new(
        &format!("Phase portrait x-y: {what}{fell}"),
        "x [m]",
        "y [m]",
    )
    .series("q", &x, &y)
    .equal_aspect()
    .size(640, 640);
    write_svg(outputs, &out.join(format!("{name}_phase.svg")), &phase)?;
    Ok(())
}

/// Log-scale comparison of energy and constraint errors across methods.
fn write_comparison(outputs: &mut Outputs, out: &Path, runs: &[PendulumRun]) -> anyhow::Result<()> {
    let s0 = &runs[0].summary;
    let mut energy = LinePlot::new(
        &format!("Energy error |E - E_exact|, h = {} s", s0.h),
        "t [s]",
        "|E - E_exact| [J]",
    )
    .log_y();
    let mut constraint = LinePlot::new(
        &format!("Constraint error ||q| - L|, h = {} s", s0.h),
        "t [s]",
        "||q| - L| [m]",
    )
    .log_y();
    for r in runs {
        let e_ref = r.summary.energy_reference;
        let de: Vec<f64> = r.energy.iter().map(|e| (e - e_ref).abs()).collect();
        energy = energy.series(r.summary.method.label(), &r.t, &de);
        constraint = constraint.series(r.summary.method.label(), &r.t, &r.constraint_error);
    }
    write_svg(outputs, &out.join("energy_error.svg"), &energy)?;
    write_svg(outputs, &out.join("constraint_error.svg"), &constraint)?;
    Ok(())
}

fn write_svg(outputs: &mut Outputs, path: &Path, plot: &LinePlot) -> anyhow::Result<()> {
    let svg = plot
        .to_svg()
        .with_context(|| format!("rendering {}", path.display()))?;
    outputs.stage_owned(path, svg.as_bytes())?;
    Ok(())
}

fn print_table(summaries: &[&PendulumSummary]) -> std::io::Result<()> {
    outln!(
        "{:<6} {:>8} {:>8} {:>9} {:>12} {:>12} {:>12}  diverged",
        "method",
        "h [s]",
        "t [s]",
        "steps",
        "max|dE| [J]",
        "drift [J/s]",
        "max|c| [m]"
    )?;
    for s in summaries {
        let diverged = match (s.diverged_at, &s.divergence_reason) {
            (Some(t), Some(why)) => format!("at {t:.3} s: {why}"),
            (Some(t), None) => format!("at {t:.3} s"),
            _ => "no".to_string(),
        };
        outln!(
            "{:<6} {:>8} {:>8} {:>9} {:>12.3e} {:>12.3e} {:>12.3e}  {}",
            s.method.name(),
            s.h,
            s.t,
            s.steps,
            s.max_abs_energy_error,
            s.energy_drift_rate,
            s.max_constraint_error,
            diverged
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(method: &str, h: f64, t: f64, out: &Path) -> Args {
        Args {
            method: method.to_string(),
            h,
            t,
            out: out.to_path_buf(),
            theta0: 0.0,
            m: 1.0,
            l: 1.0,
            g: 9.81,
            every: 1,
            sweep: false,
            report: false,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("wip-pendulum-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn writes_csv_summary_and_plots() {
        let dir = scratch("one");
        run(args("vi", 0.01, 1.0, &dir)).unwrap();
        let csv = std::fs::read_to_string(dir.join("vi.csv")).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("t [s],qx [m],qy [m],energy [J],constraint_error [m]"),
            "every column with its unit"
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 101);
        assert_eq!(rows[0], vec![0.0, 1.0, 0.0, 0.0, 0.0]);
        // Rows read back are on the circle to (10)'s O(h²) wobble.
        assert!(rows.iter().all(|r| (r[1].hypot(r[2]) - 1.0).abs() < 1e-3));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        for key in [
            "method",
            "h",
            "t",
            "steps",
            "max_abs_energy_error",
            "max_constraint_error",
            "diverged",
            "diverged_at",
        ] {
            assert!(summary.get(key).is_some(), "summary lacks {key}");
        }
        assert_eq!(summary["method"], "vi");
        assert_eq!(summary["steps"], 100);
        for f in ["vi_energy.svg", "vi_xy.svg", "vi_phase.svg"] {
            let svg = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(svg.contains("<svg") && !svg.contains("NaN"), "{f}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn all_methods_give_an_array_and_comparison_plots() {
        let dir = scratch("all");
        let mut a = args("all", 0.1, 3.0, &dir);
        a.sweep = true;
        a.report = true;
        run(a).unwrap();
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let list = summary.as_array().unwrap();
        assert_eq!(list.len(), 4);
        // At h = 0.1 forward Euler leaves the sane range at 1.0 s (see wip-model's tests).
        assert_eq!(list[0]["method"], "fem");
        assert_eq!(list[0]["diverged"], true);
        assert!(list[0]["diverged_at"].as_f64().unwrap() > 0.0);
        for f in [
            "energy_error.svg",
            "constraint_error.svg",
            "sweep_vi.svg",
            "sweep.json",
            "report.html",
        ] {
            assert!(dir.join(f).is_file(), "{f} missing");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_arguments_are_named() {
        let dir = scratch("bad");
        let e = run(args("vi", 0.0, 1.0, &dir)).unwrap_err().to_string();
        assert!(e.contains("--h"), "{e}");
        let e = run(args("vi", 0.1, -1.0, &dir)).unwrap_err().to_string();
        assert!(e.contains("--t"), "{e}");
        let e = run(args("rk5", 0.1, 1.0, &dir)).unwrap_err().to_string();
        assert!(e.contains("rk5"), "{e}");
        let mut a = args("vi", 0.1, 1.0, &dir);
        a.g = f64::NAN;
        let e = run(a).unwrap_err().to_string();
        assert!(e.contains("parameter g"), "{e}");
        assert!(!dir.exists(), "nothing is written on bad input");
    }
}
