//! Solves that end normally: converged, infeasible, iteration limit, user stop, warm start.

mod common;

use common::*;
use ipopt::{
    BasicProblem, ConstrainedProblem, HessianApproximation, IterationInfo, Options, SolveStatus,
};

#[test]
fn hs071_exact_hessian_reaches_the_documented_optimum() {
    let mut p = Hs071::default();
    let sol = ipopt::solve(&mut p, &Options::new().tol(1e-10), None).unwrap();
    assert_eq!(sol.status, SolveStatus::SolveSucceeded);
    assert!(sol.status.is_success());
    assert!(
        (sol.objective - HS071_F).abs() < 1e-6,
        "f = {}",
        sol.objective
    );
    assert_close("x", &sol.x, &HS071_X, 1e-6);
    assert_close("lambda", &sol.lambda, &HS071_LAMBDA, 1e-6);
    assert!(
        (sol.z_l[0] - 1.087_871).abs() < 1e-5,
        "z_l[0] = {}",
        sol.z_l[0]
    );
    assert_close("g", &sol.g, &[25.0, 40.0], 1e-6);
    assert!(sol.iterations > 0);
    assert!(sol.failed_callback.is_none());
    assert!(p.calls[4] > 0, "the exact Hessian was used");
    assert!(sol.function_time <= sol.wall_time);
}

#[test]
fn hs071_lbfgs_reaches_the_documented_optimum_without_hessian_calls() {
    let mut p = Hs071::default();
    let opts = Options::new()
        .tol(1e-10)
        .hessian_approximation(HessianApproximation::LimitedMemory);
    let sol = ipopt::solve(&mut p, &opts, None).unwrap();
    assert_eq!(sol.status, SolveStatus::SolveSucceeded);
    assert!((sol.objective - HS071_F).abs() < 1e-6);
    assert_close("x", &sol.x, &HS071_X, 1e-6);
    assert_close("lambda", &sol.lambda, &HS071_LAMBDA, 1e-6);
    assert_eq!(p.calls[4], 0, "eval_h must not be called with L-BFGS");
}

/// Rosenbrock's function, unconstrained: min (1 - x0)² + 100 (x1 - x0²)², x* = (1, 1).
struct Rosenbrock;

impl BasicProblem for Rosenbrock {
    fn num_variables(&self) -> usize {
        2
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.fill(f64::NEG_INFINITY);
        x_u.fill(f64::INFINITY);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&[-1.2, 1.0]);
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, obj: &mut f64) -> bool {
        *obj = (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        true
    }
    fn objective_grad(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        g[0] = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]);
        g[1] = 200.0 * (x[1] - x[0] * x[0]);
        true
    }
}

impl ConstrainedProblem for Rosenbrock {
    fn num_constraints(&self) -> usize {
        0
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        0
    }
    fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) -> bool {
        true
    }
    fn constraint(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
        true
    }
    fn constraint_jacobian_indices(&self, _: &mut [i32], _: &mut [i32]) -> bool {
        true
    }
    fn constraint_jacobian_values(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        3
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        rows.copy_from_slice(&[0, 1, 1]);
        cols.copy_from_slice(&[0, 0, 1]);
        true
    }
    fn hessian_values(&mut self, x: &[f64], _: bool, s: f64, _: &[f64], v: &mut [f64]) -> bool {
        v[0] = s * (2.0 - 400.0 * (x[1] - x[0] * x[0]) + 800.0 * x[0] * x[0]);
        v[1] = s * (-400.0 * x[0]);
        v[2] = s * 200.0;
        true
    }
}

#[test]
fn rosenbrock_converges_to_one_one() {
    for hessian in [
        HessianApproximation::Exact,
        HessianApproximation::LimitedMemory,
    ] {
        let opts = Options::new().tol(1e-12).hessian_approximation(hessian);
        let sol = ipopt::solve(&mut Rosenbrock, &opts, None).unwrap();
        assert_eq!(sol.status, SolveStatus::SolveSucceeded, "{hessian:?}");
        assert_close("x", &sol.x, &[1.0, 1.0], 1e-6);
        assert!(sol.objective < 1e-12, "{hessian:?}: f = {}", sol.objective);
        assert!(sol.lambda.is_empty() && sol.g.is_empty());
    }
}

/// x0² + x1² <= 1 and x0 + x1 >= 3 cannot both hold (the disc reaches x0 + x1 = √2 at most).
struct Infeasible;

impl BasicProblem for Infeasible {
    fn num_variables(&self) -> usize {
        2
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.fill(-10.0);
        x_u.fill(10.0);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&[0.5, 0.5]);
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, obj: &mut f64) -> bool {
        *obj = x[0] + 2.0 * x[1];
        true
    }
    fn objective_grad(&mut self, _: &[f64], _: bool, g: &mut [f64]) -> bool {
        g.copy_from_slice(&[1.0, 2.0]);
        true
    }
}

impl ConstrainedProblem for Infeasible {
    fn num_constraints(&self) -> usize {
        2
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        4
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        g_l.copy_from_slice(&[f64::NEG_INFINITY, 3.0]);
        g_u.copy_from_slice(&[1.0, f64::INFINITY]);
        true
    }
    fn constraint(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        g[0] = x[0] * x[0] + x[1] * x[1];
        g[1] = x[0] + x[1];
        true
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        rows.copy_from_slice(&[0, 0, 1, 1]);
        cols.copy_from_slice(&[0, 1, 0, 1]);
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], _: bool, v: &mut [f64]) -> bool {
        v.copy_from_slice(&[2.0 * x[0], 2.0 * x[1], 1.0, 1.0]);
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        2
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        rows.copy_from_slice(&[0, 1]);
        cols.copy_from_slice(&[0, 1]);
        true
    }
    fn hessian_values(&mut self, _: &[f64], _: bool, _: f64, l: &[f64], v: &mut [f64]) -> bool {
        v.copy_from_slice(&[2.0 * l[0], 2.0 * l[0]]);
        true
    }
}

#[test]
fn an_infeasible_problem_is_reported_as_such() {
    let sol = ipopt::solve(&mut Infeasible, &Options::new(), None).unwrap();
    assert_eq!(
        sol.status,
        SolveStatus::InfeasibleProblemDetected,
        "{}",
        sol.status
    );
    assert!(!sol.status.is_success());
    // The least-infeasible point lies on the diagonal, between the disc and the half-plane.
    assert!((sol.x[0] - sol.x[1]).abs() < 1e-4, "x = {:?}", sol.x);
}

#[test]
fn max_iter_reached_is_reported() {
    let sol = ipopt::solve(&mut Hs071::default(), &Options::new().max_iter(3), None).unwrap();
    assert_eq!(sol.status, SolveStatus::MaximumIterationsExceeded);
    assert_eq!(sol.iterations, 3);
    assert_eq!(sol.x.len(), 4);
}

#[test]
fn the_intermediate_callback_sees_every_iteration_and_can_stop() {
    let mut seen: Vec<IterationInfo> = Vec::new();
    let mut stop_at_2 = |info: &IterationInfo| {
        seen.push(*info);
        info.iter < 2
    };
    let sol = ipopt::solve(&mut Hs071::default(), &Options::new(), Some(&mut stop_at_2)).unwrap();
    assert_eq!(sol.status, SolveStatus::UserRequestedStop);
    assert_eq!(sol.iterations, 2);
    let iters: Vec<usize> = seen.iter().map(|i| i.iter).collect();
    assert_eq!(iters, vec![0, 1, 2]);
    // Iteration 0 is the start x0 = (1, 5, 5, 1), f = 1 * 1 * 11 + 5 = 16, as
    // pushed by IPOPT at most 0.05 into the box (bound_push, bound_frac).
    assert!(
        (seen[0].objective - 16.0).abs() < 0.5,
        "f0 = {}",
        seen[0].objective
    );
    assert!(seen.iter().all(|i| i.mu > 0.0 && !i.restoration));
}

#[test]
fn a_warm_start_from_the_solution_converges_in_a_few_iterations() {
    let cold = ipopt::solve(&mut Hs071::default(), &Options::new().tol(1e-10), None).unwrap();
    assert_eq!(cold.status, SolveStatus::SolveSucceeded);

    let x: [f64; 4] = cold.x.clone().try_into().unwrap();
    let z_l: [f64; 4] = cold.z_l.clone().try_into().unwrap();
    let z_u: [f64; 4] = cold.z_u.clone().try_into().unwrap();
    let lambda: [f64; 2] = cold.lambda.clone().try_into().unwrap();
    let mut warm_problem = Hs071 {
        start: Some(x),
        multipliers: Some((z_l, z_u, lambda)),
        ..Default::default()
    };
    let warm = ipopt::solve(
        &mut warm_problem,
        &Options::new().tol(1e-10).warm_start(true),
        None,
    )
    .unwrap();
    assert_eq!(warm.status, SolveStatus::SolveSucceeded);
    assert_close("x", &warm.x, &HS071_X, 1e-6);
    assert_close("lambda", &warm.lambda, &HS071_LAMBDA, 1e-6);
    assert!(
        warm.iterations <= 3,
        "warm start took {} iterations (cold: {})",
        warm.iterations,
        cold.iterations
    );
    assert!(warm.iterations < cold.iterations);
}
