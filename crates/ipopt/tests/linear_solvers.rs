//! The built-in KKT solver and MUMPS on IPOPT's own example, and the built-in
//! solver from several threads at once (which MUMPS would not survive).

use ipopt::{Hs071, LinearSolver, Options};

fn solve_hs071(linear_solver: LinearSolver) -> (ipopt::Solution, usize) {
    let before = ipopt_kkt::thread_statistics().factorizations;
    let options = Options::new().tol(1e-10).linear_solver(linear_solver);
    let solution = ipopt::solve(&mut Hs071, &options, None).expect("HS071 runs");
    (
        solution,
        ipopt_kkt::thread_statistics().factorizations - before,
    )
}

fn assert_optimal(s: &ipopt::Solution, label: &str) {
    assert!(s.status.is_success(), "{label}: {}", s.status.describe());
    for (x, x_star) in s.x.iter().zip(Hs071::X_STAR) {
        assert!((x - x_star).abs() < 1e-7, "{label}: x = {:?}", s.x);
    }
    assert!(
        (s.objective - Hs071::F_STAR).abs() < 1e-7,
        "{label}: f = {}",
        s.objective
    );
}

#[test]
fn both_linear_solvers_find_the_documented_optimum_and_only_the_builtin_uses_ipopt_kkt() {
    let (builtin, ours) = solve_hs071(LinearSolver::Builtin);
    assert_optimal(&builtin, "builtin");
    assert!(ours > 0, "the built-in solver did the factorisations");
    let (mumps, ours) = solve_hs071(LinearSolver::Mumps);
    assert_optimal(&mumps, "mumps");
    assert_eq!(ours, 0, "MUMPS solved without the built-in solver");
    assert_eq!(
        builtin.iterations, mumps.iterations,
        "same path on a well-conditioned problem"
    );
    assert_eq!(LinearSolver::default(), LinearSolver::Builtin);
}

#[test]
fn builtin_solves_run_in_parallel_threads() {
    let handles: Vec<_> = (0..4)
        .map(|_| {
            std::thread::spawn(|| {
                (0..10)
                    .map(|_| solve_hs071(LinearSolver::Builtin))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    for h in handles {
        for (s, ours) in h.join().expect("no thread panicked") {
            assert_optimal(&s, "parallel builtin");
            assert!(ours > 0);
        }
    }
}

/// An LP with a zero Hessian and a degenerate optimum: at x = (0.5, 0.5) the
/// bound x0 ≤ 0.5, the constraint x0 + x1 ≤ 1 and x0 = x1 are all active, so
/// the active constraints' Jacobian is rank-deficient.
struct DegenerateLp;

impl ipopt::BasicProblem for DegenerateLp {
    fn num_variables(&self) -> usize {
        2
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.copy_from_slice(&[0.0, 0.0]);
        x_u.copy_from_slice(&[0.5, 1.0]);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&[0.1, 0.2]);
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, obj: &mut f64) -> bool {
        *obj = -x[0] - x[1];
        true
    }
    fn objective_grad(&mut self, _: &[f64], _: bool, g: &mut [f64]) -> bool {
        g.copy_from_slice(&[-1.0, -1.0]);
        true
    }
}

impl ipopt::ConstrainedProblem for DegenerateLp {
    fn num_constraints(&self) -> usize {
        2
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        4
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        g_l.copy_from_slice(&[f64::NEG_INFINITY, 0.0]);
        g_u.copy_from_slice(&[1.0, 0.0]);
        true
    }
    fn constraint(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        g[0] = x[0] + x[1];
        g[1] = x[0] - x[1];
        true
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        rows.copy_from_slice(&[0, 0, 1, 1]);
        cols.copy_from_slice(&[0, 1, 0, 1]);
        true
    }
    fn constraint_jacobian_values(&mut self, _: &[f64], _: bool, v: &mut [f64]) -> bool {
        v.copy_from_slice(&[1.0, 1.0, 1.0, -1.0]);
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        0
    }
    fn hessian_indices(&self, _: &mut [i32], _: &mut [i32]) -> bool {
        true
    }
    fn hessian_values(&mut self, _: &[f64], _: bool, _: f64, _: &[f64], _: &mut [f64]) -> bool {
        true
    }
}

#[test]
fn a_degenerate_lp_with_a_zero_hessian_ends_as_with_mumps() {
    let solve = |linear_solver| {
        let options = Options::new().tol(1e-9).linear_solver(linear_solver);
        ipopt::solve(&mut DegenerateLp, &options, None).expect("the LP runs")
    };
    let (builtin, mumps) = (solve(LinearSolver::Builtin), solve(LinearSolver::Mumps));
    assert_eq!(
        builtin.status, mumps.status,
        "{} against {}",
        builtin.status, mumps.status
    );
    assert!(builtin.status.is_success(), "{}", builtin.status.describe());
    for (b, m) in builtin.x.iter().zip(&mumps.x) {
        assert!(
            (b - m).abs() < 1e-7 && (b - 0.5).abs() < 1e-7,
            "x {:?} against {:?}",
            builtin.x,
            mumps.x
        );
    }
    assert!(
        (builtin.objective + 1.0).abs() < 1e-8,
        "objective {}",
        builtin.objective
    );
}

#[test]
fn a_reuse_scope_analyses_each_pattern_once_and_solves_alike() {
    let analyses = || ipopt_kkt::thread_statistics().analyses;
    let options = Options::new().tol(1e-10);
    let before = analyses();
    let fresh = ipopt::solve(&mut Hs071, &options, None).expect("HS071 runs");
    let each = analyses() - before;
    assert!(each >= 1, "a solve outside a scope analyses");
    let (first, second, inside) = ipopt::reusing_analyses(|| {
        let before = analyses();
        let a = ipopt::solve(&mut Hs071, &options, None).expect("HS071 runs");
        let b = ipopt::solve(&mut Hs071, &options, None).expect("HS071 runs");
        (a, b, analyses() - before)
    });
    assert_eq!(
        inside, each,
        "the second solve reused the first one's analysis"
    );
    // The same sequence of matrices, the same ordering: the same answers, bit for bit.
    for s in [&first, &second] {
        assert_optimal(s, "in a scope");
        assert_eq!(s.x, fresh.x);
        assert_eq!(s.iterations, fresh.iterations);
    }
    // Outside the scope again, every solve analyses.
    let before = analyses();
    ipopt::solve(&mut Hs071, &options, None).expect("HS071 runs");
    assert_eq!(analyses() - before, each);
}
