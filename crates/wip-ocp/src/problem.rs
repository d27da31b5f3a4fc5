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
//!      e_k(w_k) = 0                      (n_eq rows)
//!      gl_k ≤ g_k(w_k) ≤ gu_k            (n_ineq rows)
//!      wl_k ≤ w_k ≤ wu_k                 (bounds; ±∞ for none)
//! ```
//!
//! An implicit `r_k` must be solvable for `x_{k+1}` (`∂r_k/∂x_{k+1}`
//! invertible) and have no second derivative coupling `w_k` with `x_{k+1}`:
//! the Newton step eliminates `x_{k+1}` per stage and the Hessian stays
//! block-diagonal by stage.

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
            return Err(format!("{} stages; at least 2 are needed", self.stages.len()));
        }
        if self.stages[self.stages.len() - 1].nu != 0 {
            return Err("the last stage has controls".into());
        }
        for (k, s) in self.stages.iter().enumerate() {
            if s.n() + 1 > crate::MAX_STAGE_SIZE || s.nx == 0 {
                return Err(format!("stage {k} has {} states and {} controls", s.nx, s.nu));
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
    /// `g_k(w_k)` and its Jacobian (`n_ineq × n`).
    pub inequality: DVector<f64>,
    /// `∂g_k/∂w_k`.
    pub inequality_jacobian: DMatrix<f64>,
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
        }
    }
}

/// The multipliers the Hessian of stage `k` is weighted with.
#[derive(Debug, Clone, Copy)]
pub struct StageWeights<'a> {
    /// The objective's factor.
    pub objective: f64,
    /// Stage `k`'s dynamics rows (`nx_next`; empty at the last stage).
    pub dynamics: &'a [f64],
    /// Implicit only: stage `k − 1`'s dynamics rows, whose `x_k` part is curved too (empty at stage 0).
    pub dynamics_prev: &'a [f64],
    /// The equality rows.
    pub equality: &'a [f64],
    /// The inequality rows.
    pub inequality: &'a [f64],
}

/// Where one stage's variables sit: `w_k`, and for the implicit form the
/// neighbours the evaluation may need.
#[derive(Debug, Clone, Copy)]
pub struct StagePoint<'a> {
    /// `w_k = (u_k, x_k)`.
    pub w: &'a [f64],
    /// `x_{k+1}` (empty at the last stage).
    pub x_next: &'a [f64],
    /// `w_{k−1}` (empty at stage 0).
    pub w_prev: &'a [f64],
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

/// A stage-wise OCP.
pub trait Ocp {
    /// The sizes.
    fn shape(&self) -> &OcpShape;

    /// `x_0`.
    fn initial_state(&self) -> &[f64];

    /// Bounds of `w_k` (`±∞` where there are none; the `x_0` part of stage 0 is ignored).
    fn variable_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]);

    /// Bounds of `g_k` (`gl ≤ g ≤ gu`; equal bounds are not allowed: use an equality row).
    fn inequality_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]);

    /// Values at stage `k`: `cost`, `dynamics`, `equality`, `inequality`
    /// (the derivative fields may be left as they are).
    fn values(&self, k: usize, at: StagePoint, out: &mut StageEval) -> Result<(), EvalError>;

    /// Values and first derivatives at stage `k`: every field of `out`.
    fn derivatives(&self, k: usize, at: StagePoint, out: &mut StageEval) -> Result<(), EvalError>;

    /// The Hessian of the Lagrangian with respect to `w_k` (`n × n`,
    /// both triangles): `σ ∇²ℓ_k + Σ λ ∇²(dynamics of k) + Σ ν ∇² e_k + Σ η ∇² g_k`
    /// and, for implicit dynamics, the `x_k` part of stage `k − 1`'s rows.
    fn hessian(
        &self,
        k: usize,
        at: StagePoint,
        weights: StageWeights,
        out: &mut DMatrix<f64>,
    ) -> Result<(), EvalError>;
}
