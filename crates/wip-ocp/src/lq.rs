//! The linear-quadratic subproblem of a stage-wise OCP: the Newton system an
//! interior point solves at every iteration, one block per stage.
//!
//! Stage `k` of `K` has controls `u` (`nu`), a state `x` (`nx`) and
//! `n_eq` equality rows; the last stage has no controls and no dynamics. With
//! `w = (u, x)` the problem is
//!
//! ```text
//! min  Σ_k ½ w_kᵀ H_k w_k + g_kᵀ w_k
//! s.t. x_{k+1} = F_k w_k + f_k          (k < K − 1)        multiplier λ_{k+1}
//!      E_k w_k + e_k = 0                                    multiplier ν_k
//!      x_0 given
//! ```
//!
//! The signs of the multipliers are those of the Lagrangian
//! `Σ ½ wᵀHw + gᵀw + λ_{k+1}ᵀ (F_k w_k + f_k − x_{k+1}) + ν_kᵀ (E_k w_k + e_k)`.

use nalgebra::{DMatrix, DVector};

/// The sizes of one stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageDims {
    /// Controls.
    pub nu: usize,
    /// State.
    pub nx: usize,
    /// Equality rows on `(u, x)`.
    pub n_eq: usize,
}

impl StageDims {
    /// Variables of the stage, `nu + nx`.
    pub fn n(&self) -> usize {
        self.nu + self.nx
    }
}

/// One stage's blocks. Matrices are dense and column-major; `hessian` is
/// symmetric (both triangles are read).
#[derive(Debug, Clone)]
pub struct LqStage {
    /// The stage's sizes.
    pub dims: StageDims,
    /// `H` (`n × n`).
    pub hessian: DMatrix<f64>,
    /// `g` (`n`).
    pub gradient: DVector<f64>,
    /// `F` (`nx_next × n`), empty at the last stage.
    pub dynamics: DMatrix<f64>,
    /// `f` (`nx_next`).
    pub dynamics_offset: DVector<f64>,
    /// `E` (`n_eq × n`).
    pub equality: DMatrix<f64>,
    /// `e` (`n_eq`).
    pub equality_offset: DVector<f64>,
}

impl LqStage {
    /// A stage of zeros; `nx_next` is the next stage's state size (0 for the last stage).
    pub fn zeros(dims: StageDims, nx_next: usize) -> LqStage {
        let n = dims.n();
        LqStage {
            dims,
            hessian: DMatrix::zeros(n, n),
            gradient: DVector::zeros(n),
            dynamics: DMatrix::zeros(nx_next, n),
            dynamics_offset: DVector::zeros(nx_next),
            equality: DMatrix::zeros(dims.n_eq, n),
            equality_offset: DVector::zeros(dims.n_eq),
        }
    }

    /// The next stage's state size (0 at the last stage).
    pub fn nx_next(&self) -> usize {
        self.dynamics.nrows()
    }
}

/// The whole subproblem: the stages in order.
///
/// With `equality_regularisation` `δ > 0` the equality rows are relaxed to
/// `E w + e = δ ν` (IPOPT's `−δ_c I` block): the recursion then adds them
/// as the penalty `|E w + e|² / (2δ)` instead of eliminating them, which
/// stays solvable when the rows are linearly dependent.
#[derive(Debug, Clone)]
pub struct LqProblem {
    /// Stage `k`'s blocks.
    pub stages: Vec<LqStage>,
    /// `δ` (0: the equality rows hold exactly).
    pub equality_regularisation: f64,
}

impl LqProblem {
    /// A problem of zeros with these stage sizes (the last stage's `nu` must be 0).
    pub fn zeros(dims: &[StageDims]) -> LqProblem {
        let stages = (0..dims.len())
            .map(|k| LqStage::zeros(dims[k], dims.get(k + 1).map_or(0, |d| d.nx)))
            .collect();
        LqProblem {
            stages,
            equality_regularisation: 0.0,
        }
    }

    /// Every stage's sizes.
    pub fn dims(&self) -> Vec<StageDims> {
        self.stages.iter().map(|s| s.dims).collect()
    }
}

/// The solution of an [`LqProblem`]: the primal step and the multipliers,
/// allocated once for a shape and overwritten by every solve.
#[derive(Debug, Clone)]
pub struct LqSolution {
    /// `u_k` (empty at the last stage).
    pub u: Vec<DVector<f64>>,
    /// `x_k` (`x_0` is the given initial state).
    pub x: Vec<DVector<f64>>,
    /// `λ_{k+1}`, the multiplier of stage `k`'s dynamics (none for the last stage).
    pub dynamics: Vec<DVector<f64>>,
    /// `ν_k`, the multipliers of stage `k`'s equality rows.
    pub equality: Vec<DVector<f64>>,
}

impl LqSolution {
    /// Zeros of these sizes.
    pub fn zeros(dims: &[StageDims]) -> LqSolution {
        let k_last = dims.len().saturating_sub(1);
        LqSolution {
            u: dims.iter().map(|d| DVector::zeros(d.nu)).collect(),
            x: dims.iter().map(|d| DVector::zeros(d.nx)).collect(),
            dynamics: (0..k_last)
                .map(|k| DVector::zeros(dims[k + 1].nx))
                .collect(),
            equality: dims.iter().map(|d| DVector::zeros(d.n_eq)).collect(),
        }
    }
}
