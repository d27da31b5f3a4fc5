//! The Newton step of the barrier problem: the primal-dual system condensed
//! to the stage-wise [`LqProblem`] the Riccati recursion solves, and the
//! full step recovered from its solution.
//!
//! Bounds enter as `Σ = Z/(w − l) + Z_U/(u − w)` on the Hessian's diagonal
//! and `∓μ/(distance)` in the gradient (IPOPT's primal-dual system). An
//! inequality row `g(w) − s = 0` is condensed with its slack: `Jᵀ Σ_s J` on
//! the Hessian and `Jᵀ (Σ_s (g − s) + ∇_s φ)` in the gradient, so it stays
//! inside its stage. Implicit dynamics `r(w, x⁺) = 0` are solved for the
//! step of `x⁺` through an LU factorisation of `∂r/∂x⁺`:
//! `F = −(∂r/∂x⁺)⁻¹ ∂r/∂w`, `f = −(∂r/∂x⁺)⁻¹ r`; the recursion's multiplier
//! `λ̂` of `F w + f − x⁺` is `−(∂r/∂x⁺)ᵀ λ_r`.
//!
//! The gradient leaves out `Jᵀ y`, so the recursion's multipliers are the
//! new ones, not their steps.

use super::{Bounds, Evals};
use crate::ip::iterate::Iterate;
use crate::ip::measure::n_free;
use crate::lq::{LqProblem, LqSolution};
use crate::problem::{DynamicsForm, OcpShape};
use nalgebra::DMatrix;

/// Why `∂r/∂x⁺` could not be factorised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SingularNext {
    pub stage: usize,
}

/// LU factors of `∂r_k/∂x_{k+1}` (implicit dynamics), one per stage.
#[derive(Debug, Clone)]
pub(crate) struct NextFactors {
    lu: Vec<DMatrix<f64>>,
    piv: Vec<Vec<usize>>,
    /// Whether stage k's `∂r/∂x⁺` is exactly the identity (an explicit
    /// model's rows `x⁺ − f(w)`): its solves are then no-ops.
    identity: Vec<bool>,
}

impl NextFactors {
    pub fn new(shape: &OcpShape) -> NextFactors {
        let k_dyn = shape.len() - 1;
        let n = |k: usize| shape.nx_next(k);
        NextFactors {
            lu: (0..k_dyn).map(|k| DMatrix::zeros(n(k), n(k))).collect(),
            piv: (0..k_dyn).map(|k| vec![0; n(k)]).collect(),
            identity: vec![false; k_dyn],
        }
    }

    /// Factorise `a` in place for stage `k` (partial pivoting).
    fn factor(&mut self, k: usize, a: &DMatrix<f64>) -> Result<(), SingularNext> {
        let n = a.nrows();
        self.identity[k] = a
            .as_slice()
            .iter()
            .enumerate()
            .all(|(at, &v)| v == f64::from(u8::from(at % (n + 1) == 0)));
        if self.identity[k] {
            return Ok(());
        }
        let lu = &mut self.lu[k];
        lu.copy_from(a);
        let n = lu.nrows();
        let scale = lu.amax().max(f64::MIN_POSITIVE);
        for j in 0..n {
            let (mut p, mut big) = (j, 0.0);
            for i in j..n {
                if lu[(i, j)].abs() > big {
                    (p, big) = (i, lu[(i, j)].abs());
                }
            }
            if big <= 1e-14 * scale || big.is_nan() {
                return Err(SingularNext { stage: k });
            }
            self.piv[k][j] = p;
            lu.swap_rows(j, p);
            let d = lu[(j, j)];
            for i in j + 1..n {
                let l = lu[(i, j)] / d;
                lu[(i, j)] = l;
                for c in j + 1..n {
                    let v = lu[(j, c)];
                    lu[(i, c)] -= l * v;
                }
            }
        }
        Ok(())
    }

    /// `b ← A⁻¹ b` for stage `k`'s factor.
    fn solve(&self, k: usize, b: &mut [f64]) {
        if self.identity[k] {
            return;
        }
        let lu = &self.lu[k];
        let n = lu.nrows();
        for j in 0..n {
            b.swap(j, self.piv[k][j]);
        }
        for j in 0..n {
            let bj = b[j];
            for i in j + 1..n {
                b[i] -= lu[(i, j)] * bj;
            }
        }
        for j in (0..n).rev() {
            b[j] /= lu[(j, j)];
            let bj = b[j];
            for i in 0..j {
                b[i] -= lu[(i, j)] * bj;
            }
        }
    }

    /// `b ← A⁻ᵀ b` for stage `k`'s factor.
    fn solve_transposed(&self, k: usize, b: &mut [f64]) {
        if self.identity[k] {
            return;
        }
        let lu = &self.lu[k];
        let n = lu.nrows();
        for j in 0..n {
            let mut v = b[j];
            for i in 0..j {
                v -= lu[(i, j)] * b[i];
            }
            b[j] = v / lu[(j, j)];
        }
        for j in (0..n).rev() {
            let mut v = b[j];
            for i in j + 1..n {
                v -= lu[(i, j)] * b[i];
            }
            b[j] = v;
        }
        for j in (0..n).rev() {
            b.swap(j, self.piv[k][j]);
        }
    }
}

/// The barrier terms of one variable: `(Σ, −μ/(x − l) + μ/(u − x))`.
#[inline]
fn barrier(x: f64, l: f64, u: f64, zl: f64, zu: f64, mu: f64) -> (f64, f64) {
    let (mut sigma, mut grad) = (0.0, 0.0);
    if l.is_finite() {
        let d = x - l;
        sigma += zl / d;
        grad -= mu / d;
    }
    if u.is_finite() {
        let d = u - x;
        sigma += zu / d;
        grad += mu / d;
    }
    (sigma, grad)
}

/// Everything the condensed system needs besides the problem's evaluations.
pub(crate) struct Condense<'a> {
    pub shape: &'a OcpShape,
    pub bounds: &'a Bounds,
    pub evals: &'a Evals,
    pub hessians: &'a [crate::problem::StageHessian],
    pub it: &'a Iterate,
    pub mu: f64,
    pub delta_w: f64,
}

/// Fill `lq` with the condensed Newton system at `c.it`.
pub(crate) fn build_lq(
    c: &Condense,
    lq: &mut LqProblem,
    next: &mut NextFactors,
    scratch: &mut Scratch,
) -> Result<(), SingularNext> {
    let shape = c.shape;
    for k in 0..shape.len() {
        let e = &c.evals[k];
        let stage = &mut lq.stages[k];
        copy(&mut stage.hessian, &c.hessians[k].ww);
        copy(&mut stage.gradient, &e.cost_gradient);
        for i in 0..n_free(shape, k) {
            let (sigma, grad) = barrier(
                c.it.w[k][i],
                c.bounds.wl[k][i],
                c.bounds.wu[k][i],
                c.it.z_lower[k][i],
                c.it.z_upper[k][i],
                c.mu,
            );
            stage.hessian[(i, i)] += sigma + c.delta_w;
            stage.gradient[i] += grad;
        }
        copy(&mut stage.equality, &e.equality_jacobian);
        copy(&mut stage.equality_offset, &e.equality);
        if k + 1 < shape.len() {
            dynamics_blocks(c, k, stage, next)?;
            substitute_cross_terms(&c.hessians[k].wx, stage, scratch);
        }
        condense_inequalities(c, k, stage, scratch);
    }
    Ok(())
}

/// `to ← from`, two matrices of one size, as the flat copy of their storage.
#[inline]
fn copy<R: nalgebra::Dim, C: nalgebra::Dim>(
    to: &mut nalgebra::OMatrix<f64, R, C>,
    from: &nalgebra::OMatrix<f64, R, C>,
) where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<R, C>,
{
    to.as_mut_slice().copy_from_slice(from.as_slice());
}

/// `to ← −from`, two matrices of one size.
#[inline]
fn copy_negated(to: &mut DMatrix<f64>, from: &DMatrix<f64>) {
    for (t, f) in to.as_mut_slice().iter_mut().zip(from.as_slice()) {
        *t = -f;
    }
}

/// Scratch of the condensation, sized for the largest stage.
#[derive(Debug, Clone)]
pub(crate) struct Scratch {
    /// `C F` (`n × n`).
    cf: DMatrix<f64>,
    /// One row `J̃ = J_w + J_+ F` (`n`).
    row: nalgebra::DVector<f64>,
}

impl Scratch {
    pub fn new(shape: &OcpShape) -> Scratch {
        let n = shape.stages.iter().map(|s| s.n()).max().unwrap_or(0);
        Scratch {
            cf: DMatrix::zeros(n, n),
            row: nalgebra::DVector::zeros(n),
        }
    }
}

/// The Hessian's `(w_k, x_{k+1})` block `C` with `dx_{k+1} = F dw + f`
/// substituted: `H += C F + (C F)ᵀ`, `g += C f`.
fn substitute_cross_terms(cross: &DMatrix<f64>, stage: &mut crate::lq::LqStage, s: &mut Scratch) {
    if cross.as_slice().iter().all(|v| *v == 0.0) {
        return;
    }
    let n = stage.hessian.nrows();
    let mut cf = s.cf.view_mut((0, 0), (n, n));
    cf.gemm(1.0, cross, &stage.dynamics, 0.0);
    let h = stage.hessian.as_mut_slice();
    for j in 0..n {
        for i in 0..n {
            h[i + j * n] += cf[(i, j)] + cf[(j, i)];
        }
    }
    stage.gradient.gemv(1.0, cross, &stage.dynamics_offset, 1.0);
}

/// Stage `k`'s inequality rows condensed with their slacks, after the
/// substitution of the dynamics: `J̃ = J_w + J_+ F` and `g − s + J_+ f`.
fn condense_inequalities(c: &Condense, k: usize, stage: &mut crate::lq::LqStage, s: &mut Scratch) {
    let e = &c.evals[k];
    let n = stage.hessian.nrows();
    let has_next = k + 1 < c.shape.len();
    for i in 0..c.shape.stages[k].n_ineq {
        let (sigma, grad_s) = barrier(
            c.it.s[k][i],
            c.bounds.gl[k][i],
            c.bounds.gu[k][i],
            c.it.v_lower[k][i],
            c.it.v_upper[k][i],
            c.mu,
        );
        let row = &mut s.row.as_mut_slice()[..n];
        for (j, r) in row.iter_mut().enumerate() {
            *r = e.inequality_jacobian[(i, j)];
        }
        let mut offset = e.inequality[i] - c.it.s[k][i];
        if has_next {
            // J̃ = J_w + J_+ F and the offset J_+ f.
            for l in 0..stage.dynamics.nrows() {
                let jl = e.inequality_jacobian_next[(i, l)];
                if jl != 0.0 {
                    for (j, r) in row.iter_mut().enumerate() {
                        *r += jl * stage.dynamics[(l, j)];
                    }
                    offset += jl * stage.dynamics_offset[l];
                }
            }
        }
        let weight = sigma * offset + grad_s;
        let h = stage.hessian.as_mut_slice();
        for (j, &rj) in row.iter().enumerate() {
            stage.gradient[j] += weight * rj;
            if rj != 0.0 {
                for (hl, &rl) in h[j * n..(j + 1) * n].iter_mut().zip(row.iter()) {
                    *hl += sigma * rl * rj;
                }
            }
        }
    }
}

/// `F` and `f` of stage `k`.
fn dynamics_blocks(
    c: &Condense,
    k: usize,
    stage: &mut crate::lq::LqStage,
    next: &mut NextFactors,
) -> Result<(), SingularNext> {
    let e = &c.evals[k];
    let nu1 = c.shape.stages[k + 1].nu;
    match c.shape.dynamics {
        DynamicsForm::Explicit => {
            copy(&mut stage.dynamics, &e.dynamics_jacobian);
            let x_next = &c.it.w[k + 1].as_slice()[nu1..];
            for ((o, f), x) in stage
                .dynamics_offset
                .as_mut_slice()
                .iter_mut()
                .zip(e.dynamics.as_slice())
                .zip(x_next)
            {
                *o = f - x;
            }
        }
        DynamicsForm::Implicit => {
            next.factor(k, &e.dynamics_jacobian_next)?;
            if next.identity[k] {
                // ∂r/∂x⁺ = I: F = −∂r/∂w, f = −r without a solve.
                copy_negated(&mut stage.dynamics, &e.dynamics_jacobian);
                for (o, r) in stage.dynamics_offset.iter_mut().zip(e.dynamics.as_slice()) {
                    *o = -r;
                }
                return Ok(());
            }
            copy(&mut stage.dynamics, &e.dynamics_jacobian);
            let rows = stage.dynamics.nrows();
            for col in stage.dynamics.as_mut_slice().chunks_exact_mut(rows) {
                next.solve(k, col);
            }
            stage.dynamics.neg_mut();
            stage.dynamics_offset.copy_from(&e.dynamics);
            next.solve(k, stage.dynamics_offset.as_mut_slice());
            stage.dynamics_offset.neg_mut();
        }
    }
    Ok(())
}

/// The full step from the recursion's solution: `d.w`, `d.s`, the
/// multipliers' steps and the bound multipliers' steps.
pub(crate) fn recover_step(c: &Condense, sol: &LqSolution, next: &NextFactors, d: &mut Iterate) {
    let shape = c.shape;
    for k in 0..shape.len() {
        let st = shape.stages[k];
        d.w[k].rows_mut(0, st.nu).copy_from(&sol.u[k]);
        d.w[k].rows_mut(st.nu, st.nx).copy_from(&sol.x[k]);
    }
    for k in 0..shape.len() {
        let st = shape.stages[k];
        let e = &c.evals[k];
        d.equality[k].copy_from(&sol.equality[k]);
        d.equality[k] -= &c.it.equality[k];
        for i in 0..n_free(shape, k) {
            let (x, l, u) = (c.it.w[k][i], c.bounds.wl[k][i], c.bounds.wu[k][i]);
            let dx = d.w[k][i];
            d.z_lower[k][i] = if l.is_finite() {
                let dist = x - l;
                c.mu / dist - c.it.z_lower[k][i] - c.it.z_lower[k][i] / dist * dx
            } else {
                0.0
            };
            d.z_upper[k][i] = if u.is_finite() {
                let dist = u - x;
                c.mu / dist - c.it.z_upper[k][i] + c.it.z_upper[k][i] / dist * dx
            } else {
                0.0
            };
        }
        for i in 0..st.n_ineq {
            let mut ds = e.inequality[i] - c.it.s[k][i];
            for j in 0..st.n() {
                ds += e.inequality_jacobian[(i, j)] * d.w[k][j];
            }
            if k + 1 < shape.len() {
                let nu1 = shape.stages[k + 1].nu;
                for l in 0..shape.stages[k + 1].nx {
                    ds += e.inequality_jacobian_next[(i, l)] * d.w[k + 1][nu1 + l];
                }
            }
            d.s[k][i] = ds;
            let (s, l, u) = (c.it.s[k][i], c.bounds.gl[k][i], c.bounds.gu[k][i]);
            let (vl, vu) = (c.it.v_lower[k][i], c.it.v_upper[k][i]);
            let (sigma, grad_s) = barrier(s, l, u, vl, vu, c.mu);
            d.inequality[k][i] = sigma * ds + grad_s - c.it.inequality[k][i];
            d.v_lower[k][i] = if l.is_finite() {
                c.mu / (s - l) - vl - vl / (s - l) * ds
            } else {
                0.0
            };
            d.v_upper[k][i] = if u.is_finite() {
                c.mu / (u - s) - vu + vu / (u - s) * ds
            } else {
                0.0
            };
        }
    }
    for k in 0..shape.len() - 1 {
        dynamics_multipliers(c, k, sol, next, d);
    }
}

/// Stage `k`'s new dynamics multipliers as a step. The recursion solved the
/// problem with the `(w_k, x_{k+1})` terms substituted into stage `k`, whose
/// dynamics multiplier lacks their `x_{k+1}` gradient: `λ̂ = λ̃ + J_+ᵀ η⁺ + Cᵀ dw_k`
/// restores it (`η⁺` the new inequality multipliers, `C` the cross block).
/// Implicit dynamics then give `λ_r = −(∂r/∂x⁺)⁻ᵀ λ̂`.
fn dynamics_multipliers(
    c: &Condense,
    k: usize,
    sol: &LqSolution,
    next: &NextFactors,
    d: &mut Iterate,
) {
    let e = &c.evals[k];
    let dl = &mut d.dynamics[k];
    dl.copy_from(&sol.dynamics[k]);
    for i in 0..e.inequality.len() {
        let eta_new = d.inequality[k][i] + c.it.inequality[k][i];
        for l in 0..dl.len() {
            dl[l] += e.inequality_jacobian_next[(i, l)] * eta_new;
        }
    }
    dl.gemv_tr(1.0, &c.hessians[k].wx, &d.w[k], 1.0);
    if c.shape.dynamics == DynamicsForm::Implicit {
        next.solve_transposed(k, dl.as_mut_slice());
        dl.neg_mut();
    }
    *dl -= &c.it.dynamics[k];
}
