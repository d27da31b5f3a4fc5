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
