//! The interior point's settings, with IPOPT's defaults where it has the
//! same parameter (Wächter and Biegler, 2006: the paper's names in brackets).

/// Settings of [`crate::InteriorPoint`]. `Settings::default()` is what a
/// plan solves with; the fields are public and documented with their units.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Converged when the scaled optimality error is below this (`ε_tol`).
    pub tol: f64,
    /// Iteration limit.
    pub max_iter: usize,
    /// The first barrier parameter (`μ_0`).
    pub mu_init: f64,
    /// The barrier parameter's floor.
    pub mu_min: f64,
    /// Linear decrease factor of `μ` (`κ_μ`).
    pub mu_linear_decrease: f64,
    /// Superlinear decrease power of `μ` (`θ_μ`).
    pub mu_superlinear_power: f64,
    /// A barrier subproblem counts as solved below `κ_ε μ` (`κ_ε`).
    pub barrier_tol_factor: f64,
    /// The least fraction to the boundary (`τ_min`).
    pub tau_min: f64,
    /// Initial points are pushed this far into their bounds, relatively (`κ_1`, `κ_2`).
    pub bound_push: f64,
    /// Bound multipliers stay within `[μ/(κ_Σ d), κ_Σ μ/d]` of their slack `d` (`κ_Σ`).
    pub kappa_sigma: f64,
    /// The first Hessian perturbation tried after a wrong inertia (`δ_w⁰`).
    pub first_perturbation: f64,
    /// The largest Hessian perturbation before giving up (`δ_w^max`).
    pub max_perturbation: f64,
    /// Line search: smallest step before the iteration fails.
    pub min_step: f64,
    /// The largest scaled constraint violation an iterate may reach (`θ_max` factor).
    pub theta_max_factor: f64,
    /// Start from the given multipliers (IPOPT's `warm_start_init_point`):
    /// bound multipliers are kept (floored at `warm_start_mult_bound_push`)
    /// and the primal point is pushed by `warm_start_bound_push` only.
    /// Otherwise bound multipliers start at 1 or more, pushed by `bound_push`.
    pub warm_start: bool,
    /// The relative push into the bounds of a warm start.
    pub warm_start_bound_push: f64,
    /// The least bound multiplier of a warm start.
    pub warm_start_mult_bound_push: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-8,
            max_iter: 500,
            mu_init: 0.1,
            mu_min: 1e-11,
            mu_linear_decrease: 0.2,
            mu_superlinear_power: 1.5,
            barrier_tol_factor: 10.0,
            tau_min: 0.99,
            bound_push: 1e-2,
            kappa_sigma: 1e10,
            first_perturbation: 1e-4,
            max_perturbation: 1e40,
            min_step: 1e-12,
            theta_max_factor: 1e4,
            warm_start: false,
            warm_start_bound_push: 1e-3,
            warm_start_mult_bound_push: 1e-3,
        }
    }
}
