//! The traits a problem implements to be solved by IPOPT.
//!
//! IPOPT solves
//!
//! ```text
//! min f(x)  subject to  g_l <= g(x) <= g_u,  x_l <= x <= x_u
//! ```
//!
//! Sparse structures (Jacobian of `g`, Hessian of the Lagrangian) are given
//! once, as zero-based (row, column) pairs, apart from their values, which are
//! asked for at every iterate in the same order. `new_x` is `true` when `x`
//! differs from the point of the previous callback, so that a model can cache
//! work shared between callbacks.

/// The objective, its gradient and the variable bounds.
pub trait BasicProblem {
    /// Number of optimisation variables `n` (at least 1).
    fn num_variables(&self) -> usize;
    /// Fills the variable bounds; use `f64::INFINITY` (or `>= 1e19`) for none.
    /// Return `false` when they are not available.
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool;
    /// Fills the starting point. Return `false` when it is not available.
    fn initial_point(&self, x: &mut [f64]) -> bool;
    /// Objective value `f(x)`. Return `false` when it cannot be evaluated at `x`.
    fn objective(&mut self, x: &[f64], new_x: bool, obj: &mut f64) -> bool;
    /// Gradient of the objective, dense, length `n`.
    fn objective_grad(&mut self, x: &[f64], new_x: bool, grad: &mut [f64]) -> bool;
    /// Warm start: initial bound multipliers; return false when none.
    fn initial_bound_multipliers(&self, _z_l: &mut [f64], _z_u: &mut [f64]) -> bool {
        false
    }
}

/// Constraints, their Jacobian and the Hessian of the Lagrangian.
///
/// A problem without constraints returns 0 from [`num_constraints`](Self::num_constraints)
/// and [`num_constraint_jacobian_non_zeros`](Self::num_constraint_jacobian_non_zeros).
pub trait ConstrainedProblem: BasicProblem {
    /// Number of constraints `m` (may be 0).
    fn num_constraints(&self) -> usize;
    /// Number of structurally non-zero entries of the `m x n` constraint Jacobian.
    fn num_constraint_jacobian_non_zeros(&self) -> usize;
    /// Fills the constraint bounds; equal bounds make an equality.
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool;
    /// Constraint values `g(x)`, length `m`.
    fn constraint(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool;
    /// Zero-based (row, column) of each Jacobian non-zero; asked once, before the solve.
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool;
    /// Jacobian values in the order of [`constraint_jacobian_indices`](Self::constraint_jacobian_indices).
    fn constraint_jacobian_values(&mut self, x: &[f64], new_x: bool, vals: &mut [f64]) -> bool;
    /// Number of non-zeros of the Hessian of the Lagrangian, lower triangle only.
    fn num_hessian_non_zeros(&self) -> usize; // lower triangle
    /// Zero-based (row, column) with `row >= col` of each Hessian non-zero; asked once.
    /// Not asked with [`HessianApproximation::LimitedMemory`](crate::HessianApproximation::LimitedMemory).
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool;
    /// Values of `obj_factor * ∇²f(x) + Σ_i lambda_i ∇²g_i(x)` in the order of
    /// [`hessian_indices`](Self::hessian_indices).
    fn hessian_values(
        &mut self,
        x: &[f64],
        new_x: bool,
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> bool;
    /// Warm start: initial constraint multipliers; return false when none.
    fn initial_constraint_multipliers(&self, _lambda: &mut [f64]) -> bool {
        false
    }
}
