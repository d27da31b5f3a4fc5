//! The stage-wise optimal control problem as a solver sees it: sizes per
//! stage, bounds, and evaluations into buffers the solver owns.
//!
//! Stage `k` of `K` has variables `w_k = (u_k, x_k)`; `x_0` is given (the
//! initial state: a parameter, not a variable), the last stage has no
//! controls. The problem is
//!
//! ```text
//! min  Σ_k ℓ_k(w_k)
//! s.t. dynamics of stage k (k < K − 1), either
//!        explicit:  x_{k+1} = f_k(w_k)
//!        implicit:  r_k(w_k, x_{k+1}) = 0
//!      e_k(w_k) = 0                          (n_eq rows)
//!      gl_k ≤ g_k(w_k, x_{k+1}) ≤ gu_k       (n_ineq rows)
//!      wl_k ≤ w_k ≤ wu_k                     (bounds; ±∞ for none)
//! ```
//!
//! An implicit `r_k` must be solvable for `x_{k+1}` (`∂r_k/∂x_{k+1}`
//! invertible). Inequality rows may reach into the next stage's state (a
//! row on the chord between two nodes, say): the Newton step substitutes
//! the linearised dynamics `dx_{k+1} = F dw_k + f` into them and into the
//! Hessian's `(w_k, x_{k+1})` block, which is exact because the step
//! satisfies the linearised dynamics, and keeps every block inside its stage.

use nalgebra::{DMatrix, DVector};

/// How the dynamics are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DynamicsForm {
    /// `x_{k+1} = f_k(u_k, x_k)`.
    Explicit,
    /// `r_k(u_k, x_k, x_{k+1}) = 0`.
    Implicit,
}

/// The sizes of one stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageShape {
    /// Controls (0 at the last stage).
    pub nu: usize,
    /// State.
    pub nx: usize,
    /// Equality rows.
    pub n_eq: usize,
    /// Inequality rows.
    pub n_ineq: usize,
}

impl StageShape {
    /// `nu + nx`.
    pub fn n(&self) -> usize {
        self.nu + self.nx
    }
}

/// Every stage's sizes and the dynamics' form.
#[derive(Debug, Clone, PartialEq)]
pub struct OcpShape {
    /// Stage `k`'s sizes.
    pub stages: Vec<StageShape>,
    /// Explicit or implicit dynamics.
    pub dynamics: DynamicsForm,
}

impl OcpShape {
    /// Number of stages `K`.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Whether there are no stages.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// The next stage's state size (0 after the last).
    pub fn nx_next(&self, k: usize) -> usize {
        self.stages.get(k + 1).map_or(0, |s| s.nx)
    }

    /// Whether the shape can be solved: at least two stages, no controls at
    /// the last one, every size within the recursion's limit.
    pub fn check(&self) -> Result<(), String> {
        if self.stages.len() < 2 {
            return Err(format!(
                "{} stages; at least 2 are needed",
                self.stages.len()
            ));
        }
        if self.stages[self.stages.len() - 1].nu != 0 {
            return Err("the last stage has controls".into());
        }
        for (k, s) in self.stages.iter().enumerate() {
            if s.n() + 1 > crate::MAX_STAGE_SIZE || s.nx == 0 {
                return Err(format!(
                    "stage {k} has {} states and {} controls",
                    s.nx, s.nu
                ));
            }
        }
        Ok(())
    }
}

/// What the problem evaluates at one stage. The solver allocates it once
/// per stage with the right sizes; an evaluation overwrites it.
#[derive(Debug, Clone)]
pub struct StageEval {
    /// `ℓ_k(w_k)`.
    pub cost: f64,
    /// `∇ℓ_k` (`n`).
    pub cost_gradient: DVector<f64>,
    /// Explicit: `f_k(w_k)`; implicit: `r_k(w_k, x_{k+1})` (`nx_next`).
    pub dynamics: DVector<f64>,
    /// Explicit: `∂f_k/∂w_k`; implicit: `∂r_k/∂w_k` (`nx_next × n`).
    pub dynamics_jacobian: DMatrix<f64>,
    /// Implicit only: `∂r_k/∂x_{k+1}` (`nx_next × nx_next`).
    pub dynamics_jacobian_next: DMatrix<f64>,
    /// `e_k(w_k)` and its Jacobian (`n_eq × n`).
    pub equality: DVector<f64>,
    /// `∂e_k/∂w_k`.
    pub equality_jacobian: DMatrix<f64>,
    /// `g_k(w_k, x_{k+1})`.
    pub inequality: DVector<f64>,
    /// `∂g_k/∂w_k` (`n_ineq × n`).
    pub inequality_jacobian: DMatrix<f64>,
    /// `∂g_k/∂x_{k+1}` (`n_ineq × nx_next`).
    pub inequality_jacobian_next: DMatrix<f64>,
}

impl StageEval {
    /// Zeros for stage `k` of `shape`.
    pub fn zeros(shape: &OcpShape, k: usize) -> StageEval {
        let s = shape.stages[k];
        let (n, nx1) = (s.n(), shape.nx_next(k));
        let implicit = shape.dynamics == DynamicsForm::Implicit;
        StageEval {
            cost: 0.0,
            cost_gradient: DVector::zeros(n),
            dynamics: DVector::zeros(nx1),
            dynamics_jacobian: DMatrix::zeros(nx1, n),
            dynamics_jacobian_next: DMatrix::zeros(if implicit { nx1 } else { 0 }, nx1),
            equality: DVector::zeros(s.n_eq),
            equality_jacobian: DMatrix::zeros(s.n_eq, n),
            inequality: DVector::zeros(s.n_ineq),
            inequality_jacobian: DMatrix::zeros(s.n_ineq, n),
            inequality_jacobian_next: DMatrix::zeros(s.n_ineq, nx1),
        }
    }
}

/// One stage's part of the Lagrangian's Hessian: the block of `w_k` and
/// the block coupling `w_k` with `x_{k+1}`, each summing every term of the
/// whole Lagrangian (the `x_k` part of `w_k` includes the previous stage's
/// rows' curvature in `x_k`).
#[derive(Debug, Clone)]
pub struct StageHessian {
    /// `∂²L/∂w_k²` (`n × n`, both triangles).
    pub ww: DMatrix<f64>,
    /// `∂²L/∂w_k ∂x_{k+1}` (`n × nx_next`).
    pub wx: DMatrix<f64>,
}

impl StageHessian {
    /// Zeros for stage `k` of `shape`.
    pub fn zeros(shape: &OcpShape, k: usize) -> StageHessian {
        let n = shape.stages[k].n();
        StageHessian {
            ww: DMatrix::zeros(n, n),
            wx: DMatrix::zeros(n, shape.nx_next(k)),
        }
    }
}

/// An evaluation that could not be done at this point (a trial point
/// outside the model's domain, say); the solver backs off.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("stage {stage}: {message}")]
pub struct EvalError {
    /// The stage.
    pub stage: usize,
    /// What went wrong, in the problem's words.
    pub message: String,
}

/// A stage-wise OCP, evaluated a whole trajectory at a time (an
/// implementation may batch, cache or parallelise across stages).
///
/// The Lagrangian whose Hessian is asked for is
/// `σ Σ ℓ_k + Σ λ_kᵀ (dynamics rows of k) + Σ ν_kᵀ e_k + Σ η_kᵀ g_k`, the
/// dynamics rows being `f_k(w_k) − x_{k+1}` (explicit) or `r_k` (implicit).
pub trait Ocp {
    /// The sizes.
    fn shape(&self) -> &OcpShape;

    /// `x_0`.
    fn initial_state(&self) -> &[f64];

    /// Bounds of `w_k` (`±∞` where there are none; the `x_0` part of stage 0 is ignored).
    fn variable_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]);

    /// Bounds of `g_k` (`gl < gu`: a row with equal bounds belongs among the equality rows).
    fn inequality_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]);

    /// Values at the trajectory `w` (stage 0's `x` part is `x_0`): `cost`,
    /// `dynamics`, `equality`, `inequality` of every stage (the derivative
    /// fields may be left as they are).
    fn values(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError>;

    /// Values and first derivatives: every field of every stage.
    fn derivatives(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError>;

    /// The Hessian of the Lagrangian at `w` with objective factor `sigma`
    /// and the multipliers of `y` (its `dynamics`, `equality`, `inequality`).
    fn hessians(
        &mut self,
        w: &[DVector<f64>],
        sigma: f64,
        y: &crate::Iterate,
        out: &mut [StageHessian],
    ) -> Result<(), EvalError>;
}
