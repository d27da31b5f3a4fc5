//! The safe layer's main use: solve a problem (IPOPT's own HS071) and read
//! the owned solution, once with the built-in linear solver (the default) and
//! once with MUMPS.
//!
//! `cargo run --release -p ipopt --example hs071`

use ipopt::{Hs071, LinearSolver, Options};

fn main() -> Result<(), ipopt::SolveError> {
    for linear_solver in [LinearSolver::Builtin, LinearSolver::Mumps] {
        let options = Options::new().tol(1e-10).linear_solver(linear_solver);
        let mut iterations = 0;
        let mut progress = |info: &ipopt::IterationInfo| {
            iterations = info.iter;
            true // keep going
        };
        let s = ipopt::solve(&mut Hs071, &options, Some(&mut progress))?;
        println!(
            "{:<8} {}: f = {:.8} at x = {:.6?} after {} iterations ({iterations} seen by the callback), {:.2} ms",
            linear_solver.name(),
            s.status.describe(),
            s.objective,
            s.x,
            s.iterations,
            s.wall_time.as_secs_f64() * 1e3
        );
    }
    Ok(())
}
