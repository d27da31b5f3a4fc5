//! The solver's main use from Rust: a KKT matrix `[H, Jᵀ; J, 0]` by its lower
//! triangle, its inertia (IPOPT needs exactly n positive and m negative
//! eigenvalues) and a solve, then the same matrix made singular.
//!
//! `cargo run --release -p ipopt-kkt --example saddle_point`

use ipopt_kkt::{KktSolver, LowerPattern};

fn main() -> Result<(), ipopt_kkt::KktError> {
    // H = diag(2, 1, 0) (a zero diagonal entry, as for a variable that enters
    // only linearly), one constraint x0 + x1 + x2 = b: order 4, lower triangle
    // column by column.
    let pattern = LowerPattern::new(4, vec![0, 2, 4, 6, 7], vec![0, 3, 1, 3, 2, 3, 3])?;
    let values = [2.0, 1.0, 1.0, 1.0, 0.0, 1.0, 0.0];
    let mut solver = KktSolver::analyse(pattern, &values)?;
    let inertia = solver.factorize(&values)?;
    println!("inertia {inertia:?} (3 variables, 1 constraint: 3 positive, 1 negative expected)");
    // min x0² + x1²/2 subject to x0 + x1 + x2 = 1: the right-hand side (−∇f, b) at 0.
    let mut rhs = [0.0, 0.0, 0.0, 1.0];
    let report = solver.solve_in_place(&mut rhs)?;
    println!(
        "step {rhs:.6?}, backward error {:.1e}",
        report.backward_error.unwrap_or(f64::NAN)
    );
    println!("{:?}", solver.statistics());

    // Remove the constraint's coefficient on x2: the zero-diagonal variable is
    // then decoupled and the matrix singular.
    let singular = [2.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    let inertia = solver.factorize(&singular)?;
    println!("singular: {inertia:?} (IPOPT would regularise)");
    Ok(())
}
