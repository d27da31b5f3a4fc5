//! The measures the interior point steers by: constraint violation `θ`,
//! the barrier objective `φ_μ` and its slope, and the optimality error.

use super::{Bounds, Evals};
use crate::ip::iterate::Iterate;
use crate::problem::{DynamicsForm, OcpShape};

/// The dynamics row values of stage `k`: `f_k(w_k) − x_{k+1}` or `r_k`.
#[inline]
pub(crate) fn dynamics_row(
    shape: &OcpShape,
    evals: &Evals,
    it: &Iterate,
    k: usize,
    i: usize,
) -> f64 {
    let d = evals[k].dynamics[i];
    match shape.dynamics {
        DynamicsForm::Explicit => d - it.w[k + 1][shape.stages[k + 1].nu + i],
        DynamicsForm::Implicit => d,
    }
}

/// `θ = ‖c‖₁`: every dynamics row, equality row and `g − s`.
pub(crate) fn theta(shape: &OcpShape, evals: &Evals, it: &Iterate) -> f64 {
    let mut t = 0.0;
    for k in 0..shape.len() {
        for i in 0..shape.nx_next(k) {
            t += dynamics_row(shape, evals, it, k, i).abs();
        }
        t += evals[k].equality.iter().map(|v| v.abs()).sum::<f64>();
        t += evals[k]
            .inequality
            .iter()
            .zip(it.s[k].iter())
            .map(|(g, s)| (g - s).abs())
            .sum::<f64>();
    }
    t
}

/// `‖c‖_∞`.
pub(crate) fn primal_infeasibility(shape: &OcpShape, evals: &Evals, it: &Iterate) -> f64 {
    let mut t = 0.0f64;
    for k in 0..shape.len() {
        for i in 0..shape.nx_next(k) {
            t = t.max(dynamics_row(shape, evals, it, k, i).abs());
        }
        t = evals[k].equality.iter().fold(t, |m, v| m.max(v.abs()));
        for (g, s) in evals[k].inequality.iter().zip(it.s[k].iter()) {
            t = t.max((g - s).abs());
        }
    }
    t
}

/// `Σ ln` of the distances to the finite bounds of `x`, or `None` when one is not positive.
fn log_barrier(x: &[f64], lower: &[f64], upper: &[f64]) -> Option<f64> {
    let mut sum = 0.0;
    for i in 0..x.len() {
        if lower[i].is_finite() {
            let d = x[i] - lower[i];
            if d <= 0.0 {
                return None;
            }
            sum += d.ln();
        }
        if upper[i].is_finite() {
            let d = upper[i] - x[i];
            if d <= 0.0 {
                return None;
            }
            sum += d.ln();
        }
    }
    Some(sum)
}

/// The objective `Σ ℓ_k` (scaled as the problem gives it).
pub(crate) fn objective(evals: &Evals) -> f64 {
    evals.iter().map(|e| e.cost).sum()
}

/// `φ_μ = Σ ℓ_k − μ Σ ln(distances to the bounds)`; `+∞` outside them.
pub(crate) fn barrier_objective(
    shape: &OcpShape,
    bounds: &Bounds,
    evals: &Evals,
    it: &Iterate,
    mu: f64,
) -> f64 {
    let mut logs = 0.0;
    for k in 0..shape.len() {
        let Some(lw) = log_barrier(
            free_part(&it.w[k], k, shape),
            free_part(&bounds.wl[k], k, shape),
            free_part(&bounds.wu[k], k, shape),
        ) else {
            return f64::INFINITY;
        };
        let Some(ls) = log_barrier(
            it.s[k].as_slice(),
            bounds.gl[k].as_slice(),
            bounds.gu[k].as_slice(),
        ) else {
            return f64::INFINITY;
        };
        logs += lw + ls;
    }
    objective(evals) - mu * logs
}

/// The free part of stage `k`'s variables: all of `w_k`, but only `u_0` at stage 0.
#[inline]
pub(crate) fn free_part<'a>(
    v: &'a nalgebra::DVector<f64>,
    k: usize,
    shape: &OcpShape,
) -> &'a [f64] {
    &v.as_slice()[..n_free(shape, k)]
}

/// How many of stage `k`'s variables are free: `n`, but `nu` at stage 0 (`x_0` is given).
#[inline]
pub(crate) fn n_free(shape: &OcpShape, k: usize) -> usize {
    if k == 0 {
        shape.stages[0].nu
    } else {
        shape.stages[k].n()
    }
}

/// The slope `∇φ_μᵀ d` along the primal step `d` (`w`, `s`).
pub(crate) fn barrier_slope(
    shape: &OcpShape,
    bounds: &Bounds,
    evals: &Evals,
    it: &Iterate,
    d: &Iterate,
    mu: f64,
) -> f64 {
    let mut slope = 0.0;
    for k in 0..shape.len() {
        for i in 0..n_free(shape, k) {
            let mut g = evals[k].cost_gradient[i];
            if bounds.wl[k][i].is_finite() {
                g -= mu / (it.w[k][i] - bounds.wl[k][i]);
            }
            if bounds.wu[k][i].is_finite() {
                g += mu / (bounds.wu[k][i] - it.w[k][i]);
            }
            slope += g * d.w[k][i];
        }
        for i in 0..shape.stages[k].n_ineq {
            let mut g = 0.0;
            if bounds.gl[k][i].is_finite() {
                g -= mu / (it.s[k][i] - bounds.gl[k][i]);
            }
            if bounds.gu[k][i].is_finite() {
                g += mu / (bounds.gu[k][i] - it.s[k][i]);
            }
            slope += g * d.s[k][i];
        }
    }
    slope
}

/// The gradient of the Lagrangian with respect to the free variables, per
/// stage, into `out` (`w` and `s` parts): `∇ℓ + Jᵀ y − z_L + z_U`, `−η − v_L + v_U`.
pub(crate) fn lagrangian_gradient(
    shape: &OcpShape,
    evals: &Evals,
    it: &Iterate,
    out: &mut Iterate,
) {
    for k in 0..shape.len() {
        let e = &evals[k];
        let g = &mut out.w[k];
        g.copy_from(&e.cost_gradient);
        if k + 1 < shape.len() {
            g.gemv_tr(1.0, &e.dynamics_jacobian, &it.dynamics[k], 1.0);
        }
        g.gemv_tr(1.0, &e.equality_jacobian, &it.equality[k], 1.0);
        g.gemv_tr(1.0, &e.inequality_jacobian, &it.inequality[k], 1.0);
        *g -= &it.z_lower[k];
        *g += &it.z_upper[k];
        if k > 0 {
            // The previous stage's dynamics rows in x_k.
            let nu = shape.stages[k].nu;
            let lam = &it.dynamics[k - 1];
            let mut gx = g.rows_mut(nu, shape.stages[k].nx);
            match shape.dynamics {
                DynamicsForm::Explicit => gx -= lam,
                DynamicsForm::Implicit => {
                    gx.gemv_tr(1.0, &evals[k - 1].dynamics_jacobian_next, lam, 1.0)
                }
            }
            // The previous stage's inequality rows that reach into x_k.
            gx.gemv_tr(
                1.0,
                &evals[k - 1].inequality_jacobian_next,
                &it.inequality[k - 1],
                1.0,
            );
        }
        if k == 0 {
            let nu = shape.stages[0].nu;
            g.rows_mut(nu, shape.stages[0].nx).fill(0.0);
        }
        let gs = &mut out.s[k];
        gs.copy_from(&it.inequality[k]);
        gs.neg_mut();
        *gs -= &it.v_lower[k];
        *gs += &it.v_upper[k];
    }
}

/// The parts of IPOPT's scaled optimality error at a point: everything but
/// the barrier parameter, which [`Errors::at`] takes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Errors {
    /// `‖∇L‖_∞ / s_d`.
    pub dual_scaled: f64,
    /// `‖c‖_∞`.
    pub primal: f64,
    /// The smallest and largest complementarity product (distance × multiplier).
    products: (f64, f64),
    /// IPOPT's `s_c`.
    s_c: f64,
}

impl Errors {
    /// The error of the barrier problem with parameter `mu` (0: the problem itself):
    /// the largest of the scaled dual infeasibility, the primal infeasibility
    /// and the scaled complementarity `max |d z − μ| / s_c`.
    pub fn at(&self, mu: f64) -> f64 {
        let (lo, hi) = self.products;
        let compl = if lo > hi { 0.0 } else { (hi - mu).max(mu - lo) };
        self.dual_scaled.max(self.primal).max(compl / self.s_c)
    }
}

/// The optimality error's parts at `it` (`grad` the Lagrangian's gradient).
pub(crate) fn optimality_errors(
    shape: &OcpShape,
    bounds: &Bounds,
    evals: &Evals,
    it: &Iterate,
    grad: &Iterate,
) -> Errors {
    let dual = grad
        .w
        .iter()
        .chain(grad.s.iter())
        .fold(0.0f64, |m, v| m.max(v.amax()));
    let primal = primal_infeasibility(shape, evals, it);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut product = |d: f64, z: f64| {
        let p = d * z;
        lo = lo.min(p);
        hi = hi.max(p);
    };
    let (mut sum_y, mut m_y, mut sum_z, mut m_z) = (0.0, 0usize, 0.0, 0usize);
    for k in 0..shape.len() {
        for v in it
            .dynamics
            .get(k)
            .into_iter()
            .chain([&it.equality[k], &it.inequality[k]])
        {
            sum_y += v.iter().map(|x| x.abs()).sum::<f64>();
            m_y += v.len();
        }
        for i in 0..n_free(shape, k) {
            if bounds.wl[k][i].is_finite() {
                product(it.w[k][i] - bounds.wl[k][i], it.z_lower[k][i]);
                sum_z += it.z_lower[k][i].abs();
                m_z += 1;
            }
            if bounds.wu[k][i].is_finite() {
                product(bounds.wu[k][i] - it.w[k][i], it.z_upper[k][i]);
                sum_z += it.z_upper[k][i].abs();
                m_z += 1;
            }
        }
        for i in 0..shape.stages[k].n_ineq {
            if bounds.gl[k][i].is_finite() {
                product(it.s[k][i] - bounds.gl[k][i], it.v_lower[k][i]);
                sum_z += it.v_lower[k][i].abs();
                m_z += 1;
            }
            if bounds.gu[k][i].is_finite() {
                product(bounds.gu[k][i] - it.s[k][i], it.v_upper[k][i]);
                sum_z += it.v_upper[k][i].abs();
                m_z += 1;
            }
        }
    }
    let s_max = 100.0;
    let n = (m_y + m_z).max(1) as f64;
    let s_d = ((sum_y + sum_z) / n).max(s_max) / s_max;
    let s_c = (sum_z / (m_z.max(1) as f64)).max(s_max) / s_max;
    Errors {
        dual_scaled: dual / s_d,
        primal,
        products: (lo, hi),
        s_c,
    }
}
