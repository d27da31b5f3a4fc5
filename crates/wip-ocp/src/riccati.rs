//! The Newton step of a stage-wise OCP by a Riccati recursion, with equality
//! rows at any stage (the generalised recursion of FATROP's KKT solver).
//!
//! Backward, from the last stage: the cost-to-go of stage `k + 1` is a
//! quadratic `½ xᵀ P x + pᵀ x` valid on the affine set `C x + c = 0` (the
//! *constraint-to-go*: equality rows of later stages that their own controls
//! could not satisfy). At stage `k` the dynamics carry both back:
//!
//! ```text
//! H̃ = H + Fᵀ P F,   g̃ = g + Fᵀ (P f + p)
//! D w + d = 0  with  D = [E; C F],  d = [e; C f + c]
//! ```
//!
//! A rank-revealing elimination of `D`'s control columns (complete pivoting,
//! rows equilibrated first) splits the rows: `ρ` of them fix `ρ` controls
//! `u_a` as an affine function of the others `u_b` and of `x`; the rest only
//! involve `x` and become stage `k`'s constraint-to-go. Substituting `u_a`
//! leaves a quadratic in `(u_b, x)`; the Cholesky factor of its `u_b` block
//! `R̂` gives the gain `u_b = K x + k` and the next `P`, `p`. The reduced
//! Hessian of the whole problem is positive definite on the null space of
//! the constraints exactly when every `R̂` is, so the recursion checks the
//! inertia the interior point needs (IPOPT asks its linear solver for it).
//! Rows left over at stage 0 would constrain the given `x_0` alone: the
//! constraints are then linearly dependent ([`KktError::RankDeficient`]).
//!
//! Forward, from `x_0`: `u_b`, `u_a`, then `x_{k+1} = F w + f`. The
//! multipliers follow from stationarity: the eliminated rows' from the `u_a`
//! equations (`σ = −U⁻ᵀ ∇_{u_a}`), the constraint-to-go rows' from the
//! previous stage, both mapped back through the elimination to the original
//! rows, and `λ_{k+1} = P x_{k+1} + p + Cᵀ μ_{k+1}` (the gradient of the
//! constrained cost-to-go).
//!
//! Memory is allocated once, in [`Riccati::new`]; factorising and solving
//! allocate nothing.

use crate::lq::{LqProblem, LqSolution, StageDims};
use crate::dense::{gemm_nn, gemm_tn, gemv_n, gemv_t, View, ViewMut};
use nalgebra::{DMatrix, DVector};

/// Why the recursion could not produce a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum KktError {
    /// The reduced Hessian is not positive definite at this stage: the
    /// Newton matrix has the wrong inertia (regularise the Hessian).
    #[error("the reduced Hessian is not positive definite at stage {stage}")]
    NotPositiveDefinite {
        /// The stage whose reduced control block failed its Cholesky factorisation.
        stage: usize,
    },
    /// The equality rows and the dynamics are linearly dependent: rows
    /// remain that no control before them can satisfy.
    #[error("the equality constraints are linearly dependent (found at stage {stage})")]
    RankDeficient {
        /// The stage where the dependent rows were found.
        stage: usize,
    },
    /// The problem's shape differs from the one the solver was made for.
    #[error("the problem's stage sizes differ from the solver's")]
    ShapeMismatch,
}

/// Pivots smaller than this (after the rows are scaled to a largest entry
/// of 1) count as zero in the elimination of the constraint rows.
const RANK_TOLERANCE: f64 = 1e-10;

/// Per-stage storage, sized for the largest case.
#[derive(Debug, Clone)]
struct StageWork {
    dims: StageDims,
    /// `H̃` and `g̃`.
    h: DMatrix<f64>,
    g: DVector<f64>,
    /// The stacked constraint rows `[D | d]`, eliminated in place.
    rows: DMatrix<f64>,
    /// Rows used: `γ`; eliminated: `ρ`.
    gamma: usize,
    rho: usize,
    /// Each row's scale (`1 / max |D_ij|`).
    row_scale: DVector<f64>,
    /// Row and control-column swaps of the elimination, in order.
    row_swaps: Vec<usize>,
    col_swaps: Vec<usize>,
    /// `order[j]`: the original control behind permuted control `j`.
    order: Vec<usize>,
    /// `[M_b | M_x | m₀]`: `u_a = M_b u_b + M_x x + m₀` (`ρ` rows).
    m: DMatrix<f64>,
    /// The map `E` from `(u_b, x)` to `w` and its offset `e₀`.
    e: DMatrix<f64>,
    e0: DVector<f64>,
    /// `H̃ E` (scratch) and the reduced Hessian and gradient over `(u_b, x)`.
    he: DMatrix<f64>,
    reduced: DMatrix<f64>,
    reduced_g: DVector<f64>,
    /// The gain `K` (`nb × nx`) and feed-forward `k`.
    gain: DMatrix<f64>,
    ff: DVector<f64>,
    /// The cost-to-go `P`, `p` and the constraint-to-go `C`, `c` (`γ − ρ` rows).
    p: DMatrix<f64>,
    pv: DVector<f64>,
    c: DMatrix<f64>,
    cv: DVector<f64>,
    /// Scratch: `P F`, `(P f + p)`, a gradient, multipliers.
    pf: DMatrix<f64>,
    pfp: DVector<f64>,
    tmp_n: DVector<f64>,
    theta: DVector<f64>,
}

impl StageWork {
    fn new(dims: StageDims, nx_next: usize) -> StageWork {
        let n = dims.n();
        let gamma_max = dims.n_eq + nx_next;
        let nb_max = dims.nu;
        StageWork {
            dims,
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            rows: DMatrix::zeros(gamma_max, n + 1),
            gamma: 0,
            rho: 0,
            row_scale: DVector::zeros(gamma_max),
            row_swaps: vec![0; dims.nu],
            col_swaps: vec![0; dims.nu],
            order: (0..dims.nu).collect(),
            m: DMatrix::zeros(dims.nu, nb_max + dims.nx + 1),
            e: DMatrix::zeros(n, nb_max + dims.nx),
            e0: DVector::zeros(n),
            he: DMatrix::zeros(n, nb_max + dims.nx),
            reduced: DMatrix::zeros(nb_max + dims.nx, nb_max + dims.nx),
            reduced_g: DVector::zeros(nb_max + dims.nx),
            gain: DMatrix::zeros(nb_max, dims.nx),
            ff: DVector::zeros(nb_max),
            p: DMatrix::zeros(dims.nx, dims.nx),
            pv: DVector::zeros(dims.nx),
            c: DMatrix::zeros(gamma_max.max(dims.nx), dims.nx),
            cv: DVector::zeros(gamma_max.max(dims.nx)),
            pf: DMatrix::zeros(nx_next, n),
            pfp: DVector::zeros(nx_next),
            tmp_n: DVector::zeros(n),
            theta: DVector::zeros(gamma_max),
        }
    }

    /// Controls left free after the elimination.
    fn nb(&self) -> usize {
        self.dims.nu - self.rho
    }

    /// Rows handed to the previous stage.
    fn n_left(&self) -> usize {
        self.gamma - self.rho
    }
}

/// The Riccati factorisation of an [`LqProblem`] of one shape, reusable
/// for any problem of that shape.
#[derive(Debug, Clone)]
pub struct Riccati {
    work: Vec<StageWork>,
}

impl Riccati {
    /// Storage for problems with these stage sizes.
    pub fn new(dims: &[StageDims]) -> Riccati {
        let work = (0..dims.len())
            .map(|k| StageWork::new(dims[k], dims.get(k + 1).map_or(0, |d| d.nx)))
            .collect();
        Riccati { work }
    }

    /// The backward recursion: factorise `lq`. On success the reduced
    /// Hessian is positive definite and the constraints have full rank.
    pub fn factor(&mut self, lq: &LqProblem) -> Result<(), KktError> {
        if lq.stages.len() != self.work.len()
            || lq.stages.iter().zip(&self.work).any(|(s, w)| s.dims != w.dims)
        {
            return Err(KktError::ShapeMismatch);
        }
        for k in (0..self.work.len()).rev() {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let next = tail.first();
            stage_backward(&mut head[k], &lq.stages[k], next, k)?;
        }
        if self.work[0].n_left() > 0 {
            return Err(KktError::RankDeficient { stage: 0 });
        }
        Ok(())
    }

    /// The forward recursion after [`Riccati::factor`]: the step from `x0`
    /// and every multiplier, written into `sol`.
    pub fn solve(&mut self, lq: &LqProblem, x0: &DVector<f64>, sol: &mut LqSolution) {
        sol.x[0].copy_from(x0);
        for k in 0..self.work.len() {
            let (head, tail) = self.work.split_at_mut(k + 1);
            let w = &mut head[k];
            let stage = &lq.stages[k];
            let (xs_head, xs_tail) = sol.x.split_at_mut(k + 1);
            stage_controls(w, &xs_head[k], &mut sol.u[k]);
            if let Some(next) = tail.first_mut() {
                let x_next = &mut xs_tail[0];
                x_next.copy_from(&stage.dynamics_offset);
                x_next.gemv(1.0, &stage.dynamics.columns(0, w.dims.nu), &sol.u[k], 1.0);
                x_next.gemv(1.0, &stage.dynamics.columns(w.dims.nu, w.dims.nx), &xs_head[k], 1.0);
                stage_multipliers(w, &sol.u[k], &xs_head[k], &mut sol.equality[k]);
                // λ_{k+1} = P x_{k+1} + p + Cᵀ μ_{k+1}; μ_{k+1} sits in w.theta[n_eq..].
                let lam = &mut sol.dynamics[k];
                lam.copy_from(&next.pv);
                lam.gemv(1.0, &next.p, x_next, 1.0);
                let n_eq = w.dims.n_eq;
                let left = next.n_left();
                lam.gemv_tr(1.0, &next.c.rows(0, left), &w.theta.rows(n_eq, left), 1.0);
                // The next stage's own constraint-to-go multipliers are these.
                next.theta.rows_mut(next.rho, left).copy_from(&w.theta.rows(n_eq, left));
            } else {
                stage_multipliers(w, &sol.u[k], &xs_head[k], &mut sol.equality[k]);
            }
        }
    }
}

/// Stage `k` of the backward recursion.
fn stage_backward(
    w: &mut StageWork,
    stage: &crate::lq::LqStage,
    next: Option<&StageWork>,
    k: usize,
) -> Result<(), KktError> {
    let (nu, nx, n_eq) = (w.dims.nu, w.dims.nx, w.dims.n_eq);
    let n = nu + nx;
    // H̃, g̃ and the stacked rows [D | d].
    w.h.copy_from(&stage.hessian);
    w.g.copy_from(&stage.gradient);
    w.rows.view_mut((0, 0), (n_eq, n)).copy_from(&stage.equality);
    w.rows.view_mut((0, n), (n_eq, 1)).copy_from(&stage.equality_offset);
    w.gamma = n_eq;
    if let Some(nx1) = next {
        // H̃ = H + Fᵀ (P F), g̃ = g + Fᵀ (P f + p).
        let f = View::of(&stage.dynamics);
        gemm_nn(0.0, View::of(&nx1.p), f, ViewMut::of(&mut w.pf));
        gemm_tn(1.0, f, View::of(&w.pf), ViewMut::of(&mut w.h));
        w.pfp.copy_from(&nx1.pv);
        gemv_n(1.0, View::of(&nx1.p), stage.dynamics_offset.as_slice(), w.pfp.as_mut_slice());
        gemv_t(1.0, f, w.pfp.as_slice(), w.g.as_mut_slice());
        let left = nx1.n_left();
        if left > 0 {
            let c = nx1.c.rows(0, left);
            let mut block = w.rows.view_mut((n_eq, 0), (left, n));
            block.gemm(1.0, &c, &stage.dynamics, 0.0);
            let mut off = w.rows.column_mut(n);
            let mut off = off.rows_mut(n_eq, left);
            off.copy_from(&nx1.cv.rows(0, left));
            off.gemv(1.0, &c, &stage.dynamics_offset, 1.0);
            w.gamma += left;
        }
    }
    eliminate(w);
    if w.n_left() > nx {
        return Err(KktError::RankDeficient { stage: k });
    }
    reduce(w);
    schur(w, k)
}

/// Equilibrate the stacked rows and eliminate the control columns with
/// complete pivoting; sets `ρ`, the swaps, `M` and the constraint-to-go.
fn eliminate(w: &mut StageWork) {
    let (nu, nx) = (w.dims.nu, w.dims.nx);
    let n = nu + nx;
    let gamma = w.gamma;
    for i in 0..gamma {
        let big = (0..n).fold(0.0f64, |m, j| m.max(w.rows[(i, j)].abs()));
        let s = if big > 0.0 { 1.0 / big } else { 1.0 };
        w.row_scale[i] = s;
        for j in 0..=n {
            w.rows[(i, j)] *= s;
        }
    }
    for (j, o) in w.order.iter_mut().enumerate() {
        *o = j;
    }
    let mut rho = 0;
    while rho < nu.min(gamma) {
        let (mut bi, mut bj, mut big) = (rho, rho, 0.0f64);
        for j in rho..nu {
            for i in rho..gamma {
                let a = w.rows[(i, j)].abs();
                if a > big {
                    (bi, bj, big) = (i, j, a);
                }
            }
        }
        if big <= RANK_TOLERANCE {
            break;
        }
        w.rows.swap_rows(rho, bi);
        w.rows.swap_columns(rho, bj);
        w.order.swap(rho, bj);
        w.row_swaps[rho] = bi;
        w.col_swaps[rho] = bj;
        let pivot = w.rows[(rho, rho)];
        for i in rho + 1..gamma {
            let l = w.rows[(i, rho)] / pivot;
            w.rows[(i, rho)] = l;
            for j in rho + 1..=n {
                let v = w.rows[(rho, j)];
                w.rows[(i, j)] -= l * v;
            }
        }
        rho += 1;
    }
    w.rho = rho;
    // u_a = −U₁₁⁻¹ [U₁₂ | (TD_x)₁ | (Td)₁] by back substitution.
    let cols = n + 1 - rho;
    for jc in 0..cols {
        for i in (0..rho).rev() {
            // m holds −U₁₁⁻¹ r: y_i = (r_i − Σ U_il y_l) / U_ii with y = −m.
            let mut s = w.rows[(i, rho + jc)];
            for l in i + 1..rho {
                s += w.rows[(i, l)] * w.m[(l, jc)];
            }
            w.m[(i, jc)] = -s / w.rows[(i, i)];
        }
    }
    // The rows left over: their x part and offset.
    let left = gamma - rho;
    for i in 0..left {
        for j in 0..nx {
            w.c[(i, j)] = w.rows[(rho + i, nu + j)];
        }
        w.cv[i] = w.rows[(rho + i, n)];
    }
}

/// The reduced Hessian and gradient over `(u_b, x)`: `Eᵀ H̃ E`, `Eᵀ (H̃ e₀ + g̃)`.
fn reduce(w: &mut StageWork) {
    let (nu, nx, rho) = (w.dims.nu, w.dims.nx, w.rho);
    let nb = nu - rho;
    let nr = nb + nx;
    if rho == 0 {
        // Nothing eliminated: E is the identity.
        w.reduced.copy_from(&w.h);
        w.reduced_g.copy_from(&w.g);
        return;
    }
    // E maps (u_b, x) to w in the original coordinates.
    w.e.fill(0.0);
    w.e0.fill(0.0);
    for a in 0..rho {
        let row = w.order[a];
        for j in 0..nr {
            w.e[(row, j)] = w.m[(a, j)];
        }
        w.e0[row] = w.m[(a, nr)];
    }
    for b in 0..nb {
        w.e[(w.order[rho + b], b)] = 1.0;
    }
    for j in 0..nx {
        w.e[(nu + j, nb + j)] = 1.0;
    }
    let e = w.e.columns(0, nr);
    let mut he = w.he.columns_mut(0, nr);
    he.gemm(1.0, &w.h, &e, 0.0);
    let mut red = w.reduced.view_mut((0, 0), (nr, nr));
    red.gemm_tr(1.0, &e, &he, 0.0);
    w.tmp_n.copy_from(&w.g);
    w.tmp_n.gemv(1.0, &w.h, &w.e0, 1.0);
    let mut rg = w.reduced_g.rows_mut(0, nr);
    rg.gemv_tr(1.0, &e, &w.tmp_n, 0.0);
}

/// Cholesky of `R̂`, the gain, the feed-forward and the cost-to-go.
fn schur(w: &mut StageWork, k: usize) -> Result<(), KktError> {
    let (nx, nb) = (w.dims.nx, w.nb());
    let nr = nb + nx;
    // Cholesky in place of the leading nb × nb block (lower triangle).
    for j in 0..nb {
        let mut d = w.reduced[(j, j)];
        for l in 0..j {
            d -= w.reduced[(j, l)] * w.reduced[(j, l)];
        }
        if !(d > 0.0) || !d.is_finite() {
            return Err(KktError::NotPositiveDefinite { stage: k });
        }
        let d = d.sqrt();
        w.reduced[(j, j)] = d;
        for i in j + 1..nr {
            let mut s = w.reduced[(i, j)];
            for l in 0..j {
                s -= w.reduced[(i, l)] * w.reduced[(j, l)];
            }
            w.reduced[(i, j)] = s / d;
        }
    }
    // Rows nb.. of column j < nb now hold (S L⁻ᵀ)ᵀ: K = −L⁻ᵀ (L⁻¹ S).
    for c in 0..nx {
        for i in 0..nb {
            w.gain[(i, c)] = w.reduced[(nb + c, i)];
        }
    }
    for i in 0..nb {
        let mut s = w.reduced_g[i];
        for l in 0..i {
            s -= w.reduced[(i, l)] * w.ff[l];
        }
        w.ff[i] = s / w.reduced[(i, i)];
    }
    // P = Q̂ − (L⁻¹S)ᵀ (L⁻¹S), p = q̂ − (L⁻¹S)ᵀ (L⁻¹ r̂): the lower-left part holds L⁻¹S transposed.
    for i in 0..nx {
        for j in 0..=i {
            let mut s = w.reduced[(nb + i, nb + j)];
            for l in 0..nb {
                s -= w.gain[(l, i)] * w.gain[(l, j)];
            }
            w.p[(i, j)] = s;
            w.p[(j, i)] = s;
        }
        let mut s = w.reduced_g[nb + i];
        for l in 0..nb {
            s -= w.gain[(l, i)] * w.ff[l];
        }
        w.pv[i] = s;
    }
    // Back substitution with Lᵀ: gain = −L⁻ᵀ (L⁻¹ S), ff = −L⁻ᵀ (L⁻¹ r̂).
    for c in 0..nx {
        for i in (0..nb).rev() {
            let mut s = w.gain[(i, c)];
            for l in i + 1..nb {
                s -= w.reduced[(l, i)] * w.gain[(l, c)];
            }
            w.gain[(i, c)] = s / w.reduced[(i, i)];
        }
    }
    for i in (0..nb).rev() {
        let mut s = w.ff[i];
        for l in i + 1..nb {
            s -= w.reduced[(l, i)] * w.ff[l];
        }
        w.ff[i] = s / w.reduced[(i, i)];
    }
    negate_rows(&mut w.gain, nb, nx);
    for i in 0..nb {
        w.ff[i] = -w.ff[i];
    }
    Ok(())
}

fn negate_rows(m: &mut DMatrix<f64>, rows: usize, cols: usize) {
    for c in 0..cols {
        for r in 0..rows {
            m[(r, c)] = -m[(r, c)];
        }
    }
}

/// `u` from `x` at one stage: `u_b = K x + k`, `u_a = M_b u_b + M_x x + m₀`.
fn stage_controls(w: &StageWork, x: &DVector<f64>, u: &mut DVector<f64>) {
    let (nu, nx, rho) = (w.dims.nu, w.dims.nx, w.rho);
    let nb = nu - rho;
    for b in 0..nb {
        let mut s = w.ff[b];
        for c in 0..nx {
            s += w.gain[(b, c)] * x[c];
        }
        u[w.order[rho + b]] = s;
    }
    for a in 0..rho {
        let mut s = w.m[(a, nb + nx)];
        for b in 0..nb {
            s += w.m[(a, b)] * u[w.order[rho + b]];
        }
        for c in 0..nx {
            s += w.m[(a, nb + c)] * x[c];
        }
        u[w.order[a]] = s;
    }
}

/// The multipliers of stage `k`'s stacked rows from stationarity; writes
/// `ν_k` and leaves `μ_{k+1}` in `w.theta[n_eq..γ]`. `theta[ρ..γ]` holds the
/// multipliers of this stage's own constraint-to-go on entry (set by the
/// previous stage; empty at stage 0).
fn stage_multipliers(
    w: &mut StageWork,
    u: &DVector<f64>,
    x: &DVector<f64>,
    nu_out: &mut DVector<f64>,
) {
    let (nu, nx, n_eq, rho, gamma) = (w.dims.nu, w.dims.nx, w.dims.n_eq, w.rho, w.gamma);
    // ∇Z = H̃ w + g̃ at the step.
    w.tmp_n.copy_from(&w.g);
    w.tmp_n.gemv(1.0, &w.h.columns(0, nu), u, 1.0);
    w.tmp_n.gemv(1.0, &w.h.columns(nu, nx), x, 1.0);
    // σ = −U₁₁⁻ᵀ ∇_{u_a} Z: forward substitution with U₁₁ᵀ.
    for i in 0..rho {
        let mut s = -w.tmp_n[w.order[i]];
        for l in 0..i {
            s -= w.rows[(l, i)] * w.theta[l];
        }
        w.theta[i] = s / w.rows[(i, i)];
    }
    if rho == 0 && gamma == 0 {
        return;
    }
    // θ → π = Sᵀ Pᵀ L̃⁻ᵀ θ (the rows were scaled, swapped, then eliminated).
    for s in (0..rho).rev() {
        let mut t = w.theta[s];
        for i in s + 1..gamma {
            t -= w.rows[(i, s)] * w.theta[i];
        }
        w.theta[s] = t;
    }
    for s in (0..rho).rev() {
        w.theta.swap_rows(s, w.row_swaps[s]);
    }
    for i in 0..gamma {
        w.theta[i] *= w.row_scale[i];
    }
    nu_out.copy_from(&w.theta.rows(0, n_eq));
}
