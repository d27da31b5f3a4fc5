//! `wip hs071`: solve IPOPT's HS071 example through the safe layer, print the
//! solution and how far it is from the documented optimum. A smoke test of
//! the solver set-up; exits 0 when solved, 1 when IPOPT did not converge.

use anyhow::Context;
use ipopt::{HessianApproximation, Hs071, IterationInfo, Options};
use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

/// Solve the HS071 test problem.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  wip hs071\n  wip hs071 --lbfgs --progress\n  wip hs071 --json")]
pub struct Args {
    /// Approximate the Hessian with L-BFGS instead of the exact one.
    #[arg(long)]
    lbfgs: bool,
    /// IPOPT's own console output, 0 (none, the default) to 12.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(i32).range(0..=12))]
    print_level: i32,
    /// Print one line per iteration to stderr.
    #[arg(long)]
    progress: bool,
    /// Print the result as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Largest |a_i - b_i|.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:>13.8}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let sol = solve(&args)?;
    let hessian_name = if args.lbfgs { "L-BFGS" } else { "exact" };
    let text = if args.json {
        json_report(&sol, hessian_name)?
    } else {
        text_report(&sol, hessian_name)?
    };
    // A closed pipe (`wip hs071 | head`) is not an error of the solve.
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            return Err(e).context("writing to stdout")
        }
        _ => {}
    }
    Ok(if sol.status.is_success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// HS071 solved with the command line's Hessian, print level and progress lines.
fn solve(args: &Args) -> anyhow::Result<ipopt::Solution> {
    let hessian = if args.lbfgs {
        HessianApproximation::LimitedMemory
    } else {
        HessianApproximation::Exact
    };
    let options = Options::new()
        .tol(1e-10)
        .print_level(args.print_level)
        .hessian_approximation(hessian);
    let mut print_progress = |info: &IterationInfo| {
        eprintln!(
            "iter {:>3}{}  f {:>14.8}  inf_pr {:.2e}  inf_du {:.2e}  mu {:.1e}  alpha_pr {:.2e}",
            info.iter,
            if info.restoration { "r" } else { " " },
            info.objective,
            info.inf_pr,
            info.inf_du,
            info.mu,
            info.alpha_pr
        );
        true
    };
    let progress: Option<&mut dyn FnMut(&IterationInfo) -> bool> = if args.progress {
        Some(&mut print_progress)
    } else {
        None
    };
    ipopt::solve(&mut Hs071, &options, progress).context("solving HS071")
}

/// The solution's distances to HS071's documented optimum: x, objective, λ.
fn errors(sol: &ipopt::Solution) -> (f64, f64, f64) {
    (
        max_abs_diff(&sol.x, &Hs071::X_STAR),
        (sol.objective - Hs071::F_STAR).abs(),
        max_abs_diff(&sol.lambda, &Hs071::LAMBDA_STAR),
    )
}

/// `--json`: the solution, its figures and its errors as one JSON document.
fn json_report(sol: &ipopt::Solution, hessian_name: &str) -> anyhow::Result<String> {
    let (dx, df, dl) = errors(sol);
    let out = serde_json::json!({
        "problem": "hs071",
        "status": sol.status.name(),
        "converged": sol.status.is_success(),
        "message": sol.status.describe(),
        "hessian": hessian_name,
        "objective": sol.objective,
        "x": sol.x,
        "lambda": sol.lambda,
        "z_l": sol.z_l,
        "z_u": sol.z_u,
        "g": sol.g,
        "iterations": sol.iterations,
        "solve_seconds": sol.wall_time.as_secs_f64(),
        "function_seconds": sol.function_time.as_secs_f64(),
        "error_vs_documented": { "x": dx, "objective": df, "lambda": dl },
        "ipopt": ipopt::ipopt_version(),
    });
    Ok(format!("{}\n", serde_json::to_string_pretty(&out)?))
}

/// The solution for a reader: its outcome, values against the documented ones, times.
fn text_report(sol: &ipopt::Solution, hessian_name: &str) -> anyhow::Result<String> {
    let (dx, df, dl) = errors(sol);
    let mut text = String::new();
    writeln!(
        text,
        "HS071 with IPOPT {} ({hessian_name} Hessian): {} after {}",
        ipopt::ipopt_version(),
        sol.status.describe(),
        wip_format::num::count(sol.iterations, "iteration")
    )?;
    writeln!(
        text,
        "  objective {:>13.8}   (documented 17.01401714, |diff| {df:.1e})",
        sol.objective
    )?;
    writeln!(
        text,
        "  x         {}   (max |diff| to documented {dx:.1e})",
        fmt_vec(&sol.x)
    )?;
    writeln!(
        text,
        "  lambda    {}   (max |diff| to documented {dl:.1e})",
        fmt_vec(&sol.lambda)
    )?;
    writeln!(text, "  z_l       {}", fmt_vec(&sol.z_l))?;
    writeln!(text, "  z_u       {}", fmt_vec(&sol.z_u))?;
    writeln!(
        text,
        "  g         {}   (bounds: g0 >= 25, g1 = 40)",
        fmt_vec(&sol.g)
    )?;
    writeln!(
        text,
        "  time      {:.2} ms total, {:.3} ms in callbacks",
        sol.wall_time.as_secs_f64() * 1e3,
        sol.function_time.as_secs_f64() * 1e3
    )?;
    if let Some(f) = &sol.failed_callback {
        writeln!(text, "  note      {f}")?;
    }
    Ok(text)
}
