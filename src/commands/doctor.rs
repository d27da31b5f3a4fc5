//! `wip doctor`: check that IPOPT, its linear solver and the rest of what the
//! project needs are present and working; print versions, and what to install if not.

use crate::io::outln;

use std::process::ExitCode;

/// Check the installation.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  wip doctor")]
pub struct Args {}

/// min (x−1)² + (y−2)² subject to x + y = 1: the optimum is (0, 1).
struct Probe;

impl ipopt::BasicProblem for Probe {
    fn num_variables(&self) -> usize {
        2
    }
    fn bounds(&self, l: &mut [f64], u: &mut [f64]) -> bool {
        l.fill(-1e19);
        u.fill(1e19);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.fill(0.5);
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, f: &mut f64) -> bool {
        *f = (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2);
        true
    }
    fn objective_grad(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        g[0] = 2.0 * (x[0] - 1.0);
        g[1] = 2.0 * (x[1] - 2.0);
        true
    }
}

impl ipopt::ConstrainedProblem for Probe {
    fn num_constraints(&self) -> usize {
        1
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        2
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) -> bool {
        l[0] = 1.0;
        u[0] = 1.0;
        true
    }
    fn constraint(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        g[0] = x[0] + x[1];
        true
    }
    fn constraint_jacobian_indices(&self, r: &mut [i32], c: &mut [i32]) -> bool {
        r.copy_from_slice(&[0, 0]);
        c.copy_from_slice(&[0, 1]);
        true
    }
    fn constraint_jacobian_values(&mut self, _: &[f64], _: bool, v: &mut [f64]) -> bool {
        v.fill(1.0);
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        2
    }
    fn hessian_indices(&self, r: &mut [i32], c: &mut [i32]) -> bool {
        r.copy_from_slice(&[0, 1]);
        c.copy_from_slice(&[0, 1]);
        true
    }
    fn hessian_values(&mut self, _: &[f64], _: bool, of: f64, _: &[f64], v: &mut [f64]) -> bool {
        v.fill(2.0 * of);
        true
    }
}

fn check(name: &str, ok: bool, detail: &str, fix: &str) -> bool {
    if ok {
        // A closed standard output is noticed by the next write of `run`.
        let _ = outln!("ok    {name:<28} {detail}");
    } else {
        let _ = outln!("FAIL  {name:<28} {detail}\n      fix: {fix}");
    }
    ok
}

fn command_version(cmd: &str, arg: &str) -> Option<String> {
    let out = std::process::Command::new(cmd).arg(arg).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    Some(text.lines().next().unwrap_or("").trim().to_string())
}

/// Run `wip doctor`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    outln!("wip {}", env!("CARGO_PKG_VERSION"))?;
    let mut all = check(
        "IPOPT library",
        true,
        &format!("version {} (linked at build time)", ipopt::ipopt_version()),
        "",
    );
    outln!(
        "linear solver: {} by default (ipopt-kkt through IPOPT's Pardiso interface); MUMPS with --linear-solver mumps",
        ipopt::LinearSolver::default().name()
    )?;
    for (solver, name, fix) in [
        (
            ipopt::LinearSolver::Builtin,
            "built-in linear solver",
            "rebuild wip (cargo build --release); the solver is compiled into it",
        ),
        (
            ipopt::LinearSolver::Mumps,
            "MUMPS linear solver",
            "apt-get install -y coinor-libipopt-dev (Debian's IPOPT ships MUMPS)",
        ),
    ] {
        all &= check_linear_solver(solver, name, fix);
    }
    // Neither is needed to solve, only to solve faster: huge pages for the
    // analysis of long horizons, and IPOPT's timing statistics read this
    // clock thousands of times a solve.
    outln!("huge pages: {}", ipopt_kkt::huge_page_advice())?;
    outln!("IPOPT's CPU clock: {}", cpu_clock())?;
    let chromium = command_version("chromium", "--version");
    // The browser is only needed by the report's rendering test.
    check(
        "chromium (report test)",
        chromium.is_some(),
        chromium.as_deref().unwrap_or("not found"),
        "apt-get install -y chromium   (or: make setup)",
    );
    let pkg = command_version("pkg-config", "--version");
    check(
        "pkg-config (build)",
        pkg.is_some(),
        &pkg.map(|v| format!("version {v}"))
            .unwrap_or_else(|| "not found".into()),
        "apt-get install -y pkg-config   (or: make setup)",
    );
    outln!(
        "{}",
        if all {
            "everything needed is present and working"
        } else {
            "some checks failed: see the fixes above"
        }
    )?;
    Ok(if all {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Solves a test QP with `solver` and checks that it answered and that the
/// factorisations came from it; prints the check's line (with `fix` if it failed).
fn check_linear_solver(solver: ipopt::LinearSolver, name: &str, fix: &str) -> bool {
    let options = ipopt::Options::new().tol(1e-10).linear_solver(solver);
    let before = ipopt_kkt::thread_statistics();
    let r = ipopt::solve(&mut Probe, &options, None);
    let used = ipopt_kkt::thread_statistics().factorizations - before.factorizations;
    // The built-in solver must have done the factorisations, MUMPS none of ours.
    let right_solver = (solver == ipopt::LinearSolver::Builtin) == (used > 0);
    let (ok, detail) = match &r {
        Ok(s)
            if s.status.is_success()
                && (s.x[0].abs() < 1e-8)
                && ((s.x[1] - 1.0).abs() < 1e-8)
                && right_solver =>
        {
            (
                true,
                format!(
                    "solved a test QP through IPOPT in {}{}",
                    wip_format::num::count(s.iterations, "iteration"),
                    if used > 0 {
                        format!(" ({used} factorisations)")
                    } else {
                        String::new()
                    }
                ),
            )
        }
        Ok(s) if !right_solver => (
            false,
            format!(
                "test QP: {} but the factorisations did not come from this solver",
                s.status.describe()
            ),
        ),
        Ok(s) => (
            false,
            format!("test QP ended with: {}", s.status.describe()),
        ),
        Err(e) => (false, format!("test QP failed: {e}")),
    };
    check(name, ok, &detail, fix)
}

/// Which CPU clock libipopt's timing calls read, and why.
fn cpu_clock() -> String {
    let process = "the whole process's (libipopt's getrusage is the C library's: \
                   slower, and max_cpu_time counts every thread)";
    match ipopt::thread_cpu_clock_opt_in() {
        Some(Ok(())) if ipopt::cpu_clock_is_per_thread() => {
            "the solving thread's: wip opted in at start (libipopt's getrusage calls only, \
             answered by crates/ipopt/src/cpu_time.rs; the program's getrusage is the C library's)"
                .to_string()
        }
        Some(Err(e)) => format!("{process}: wip's opt-in to the thread clock failed ({e})"),
        _ => format!("{process}: wip did not opt in to the thread clock"),
    }
}
