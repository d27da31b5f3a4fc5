//! Test problems for the interior point and an independent route to their
//! solutions: the same NLP flattened and solved by IPOPT.
#![allow(clippy::needless_range_loop)] // index loops mirror the stage blocks
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use wip_ocp::{
    DynamicsForm, EvalError, Iterate, Ocp, OcpShape, StageEval, StageHessian, StageShape,
};

/// A unicycle `(px, py, θ, v)` driven by `(a, ω)` from rest at the origin to
/// rest at a goal, around a disc (kept out of at every node and at the
/// midpoint of every step: a row on two stages), with bounded controls;
/// cost `Σ h/2 |u|²`. Explicit: `x⁺ = x + h f(x, u)` (Euler). Implicit:
/// `φ(x⁺) − φ(x) − h f(x, u) = 0` with `φ(x) = x + ε x³` elementwise.
pub struct Unicycle {
    pub shape: OcpShape,
    pub h: f64,
    pub goal: [f64; 4],
    pub disc: Option<([f64; 2], f64)>,
    pub u_max: f64,
    pub eps: f64,
    pub x0: Vec<f64>,
    /// Tracking instead of reaching: `½ q |x_k − goal|²` on every stage
    /// and no goal rows (0: the goal is pinned).
    pub track: f64,
}

pub const NX: usize = 4;
pub const NU: usize = 2;

impl Unicycle {
    pub fn new(n_steps: usize, form: DynamicsForm, disc: Option<([f64; 2], f64)>) -> Unicycle {
        let d = usize::from(disc.is_some());
        let mut stages: Vec<StageShape> = (0..=n_steps)
            .map(|k| StageShape {
                nu: if k < n_steps { NU } else { 0 },
                nx: NX,
                n_eq: 0,
                n_ineq: d * (usize::from(k > 0) + usize::from(k < n_steps)),
            })
            .collect();
        stages[n_steps].n_eq = NX;
        Unicycle {
            shape: OcpShape {
                stages,
                dynamics: form,
            },
            h: 0.1,
            goal: [3.0, 0.5, 0.0, 0.0],
            disc,
            u_max: 2.0,
            eps: if form == DynamicsForm::Implicit {
                0.05
            } else {
                0.0
            },
            x0: vec![0.0; NX],
            track: 0.0,
        }
    }

    /// The regulator: weight `q` on the distance to the goal at every stage, no goal rows.
    pub fn tracking(n_steps: usize, q: f64) -> Unicycle {
        let mut p = Unicycle::new(n_steps, DynamicsForm::Explicit, None);
        p.shape.stages[n_steps].n_eq = 0;
        p.track = q;
        p
    }

    fn last(&self) -> usize {
        self.shape.len() - 1
    }

    fn f(&self, x: &[f64], u: &[f64]) -> [f64; 4] {
        [x[3] * x[2].cos(), x[3] * x[2].sin(), u[1], u[0]]
    }

    /// `∂f/∂(u, x)` as 4 × 6.
    fn f_jac(&self, x: &[f64]) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(4, 6);
        let (s, c) = x[2].sin_cos();
        j[(0, NU + 2)] = -x[3] * s;
        j[(0, NU + 3)] = c;
        j[(1, NU + 2)] = x[3] * c;
        j[(1, NU + 3)] = s;
        j[(2, 1)] = 1.0;
        j[(3, 0)] = 1.0;
        j
    }

    /// `Σ_i λ_i ∇² f_i` over `(u, x)`.
    fn f_hess(&self, x: &[f64], lam: &[f64]) -> DMatrix<f64> {
        let mut hm = DMatrix::zeros(6, 6);
        let (s, c) = x[2].sin_cos();
        let (t, v) = (NU + 2, NU + 3);
        hm[(t, t)] = -lam[0] * x[3] * c - lam[1] * x[3] * s;
        hm[(t, v)] = -lam[0] * s + lam[1] * c;
        hm[(v, t)] = hm[(t, v)];
        hm
    }

    fn phi(&self, v: f64) -> f64 {
        v + self.eps * v.powi(3)
    }

    /// The implicit rows `φ(x⁺) − φ(x) − h f(x, u)`.
    pub fn residual(&self, w: &[f64], x_next: &[f64]) -> [f64; 4] {
        let (u, x) = (&w[..NU], &w[NU..]);
        let f = self.f(x, u);
        std::array::from_fn(|i| self.phi(x_next[i]) - self.phi(x[i]) - self.h * f[i])
    }

    /// Indices of stage k's rows: (node row, midpoint row).
    fn rows(&self, k: usize) -> (Option<usize>, Option<usize>) {
        if self.disc.is_none() {
            return (None, None);
        }
        let node = (k > 0).then_some(0);
        let mid = (k < self.last()).then_some(usize::from(k > 0));
        (node, mid)
    }

    fn stage_values(&self, k: usize, w: &[f64], xn: &[f64], out: &mut StageEval) {
        let nu = self.shape.stages[k].nu;
        let (u, x) = (&w[..nu], &w[nu..]);
        out.cost = 0.5 * self.h * u.iter().map(|v| v * v).sum::<f64>();
        if self.track > 0.0 {
            out.cost +=
                0.5 * self.track * (0..4).map(|i| (x[i] - self.goal[i]).powi(2)).sum::<f64>();
        }
        if k < self.last() {
            match self.shape.dynamics {
                DynamicsForm::Explicit => {
                    let f = self.f(x, u);
                    for i in 0..4 {
                        out.dynamics[i] = x[i] + self.h * f[i];
                    }
                }
                DynamicsForm::Implicit => {
                    out.dynamics.copy_from_slice(&self.residual(w, xn));
                }
            }
        } else if self.track == 0.0 {
            for i in 0..4 {
                out.equality[i] = x[i] - self.goal[i];
            }
        }
        if let Some((c, _)) = self.disc {
            let (node, mid) = self.rows(k);
            if let Some(r) = node {
                out.inequality[r] = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2);
            }
            if let Some(r) = mid {
                let (mx, my) = ((x[0] + xn[0]) / 2.0, (x[1] + xn[1]) / 2.0);
                out.inequality[r] = (mx - c[0]).powi(2) + (my - c[1]).powi(2);
            }
        }
    }

    fn stage_derivatives(&self, k: usize, w: &[f64], xn: &[f64], out: &mut StageEval) {
        self.stage_values(k, w, xn, out);
        let nu = self.shape.stages[k].nu;
        let x = &w[nu..];
        out.cost_gradient.fill(0.0);
        for i in 0..nu {
            out.cost_gradient[i] = self.h * w[i];
        }
        if self.track > 0.0 {
            for i in 0..4 {
                out.cost_gradient[nu + i] = self.track * (x[i] - self.goal[i]);
            }
        }
        if k < self.last() {
            let j = self.f_jac(x) * self.h;
            match self.shape.dynamics {
                DynamicsForm::Explicit => {
                    out.dynamics_jacobian.copy_from(&j);
                    for i in 0..4 {
                        out.dynamics_jacobian[(i, NU + i)] += 1.0;
                    }
                }
                DynamicsForm::Implicit => {
                    out.dynamics_jacobian.copy_from(&(-j));
                    out.dynamics_jacobian_next.fill(0.0);
                    for i in 0..4 {
                        out.dynamics_jacobian[(i, NU + i)] -= 1.0 + 3.0 * self.eps * x[i].powi(2);
                        out.dynamics_jacobian_next[(i, i)] = 1.0 + 3.0 * self.eps * xn[i].powi(2);
                    }
                }
            }
        } else if self.track == 0.0 {
            out.equality_jacobian.fill(0.0);
            for i in 0..4 {
                out.equality_jacobian[(i, i)] = 1.0;
            }
        }
        out.inequality_jacobian.fill(0.0);
        out.inequality_jacobian_next.fill(0.0);
        if let Some((c, _)) = self.disc {
            let (node, mid) = self.rows(k);
            if let Some(r) = node {
                out.inequality_jacobian[(r, nu)] = 2.0 * (x[0] - c[0]);
                out.inequality_jacobian[(r, nu + 1)] = 2.0 * (x[1] - c[1]);
            }
            if let Some(r) = mid {
                let (mx, my) = ((x[0] + xn[0]) / 2.0, (x[1] + xn[1]) / 2.0);
                for (col, v) in [(0, mx - c[0]), (1, my - c[1])] {
                    out.inequality_jacobian[(r, nu + col)] = v;
                    out.inequality_jacobian_next[(r, col)] = v;
                }
            }
        }
    }

    /// Stage k's own rows' curvature: the (w, w), (w, x⁺) and (x⁺, x⁺) blocks.
    fn stage_hessian(
        &self,
        k: usize,
        w: &[f64],
        xn: &[f64],
        sigma: f64,
        y: &Iterate,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let nu = self.shape.stages[k].nu;
        let n = nu + NX;
        let nx1 = self.shape.nx_next(k);
        let (mut ww, mut wx, mut xx) = (
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, nx1),
            DMatrix::zeros(nx1, nx1),
        );
        for i in 0..nu {
            ww[(i, i)] = sigma * self.h;
        }
        for i in 0..4 {
            ww[(nu + i, nu + i)] += sigma * self.track;
        }
        if k < self.last() {
            let lam = y.dynamics[k].as_slice();
            let sign = match self.shape.dynamics {
                DynamicsForm::Explicit => self.h,
                DynamicsForm::Implicit => -self.h,
            };
            ww += self.f_hess(&w[nu..], lam) * sign;
            if self.shape.dynamics == DynamicsForm::Implicit {
                for i in 0..4 {
                    ww[(nu + i, nu + i)] -= 6.0 * self.eps * w[nu + i] * lam[i];
                    xx[(i, i)] += 6.0 * self.eps * xn[i] * lam[i];
                }
            }
        }
        if self.disc.is_some() {
            let (node, mid) = self.rows(k);
            if let Some(r) = node {
                let eta = y.inequality[k][r];
                ww[(nu, nu)] += 2.0 * eta;
                ww[(nu + 1, nu + 1)] += 2.0 * eta;
            }
            if let Some(r) = mid {
                // ∇² of |(p + p⁺)/2 − c|²: ½ on every (p, p), (p, p⁺), (p⁺, p⁺) pair.
                let eta = y.inequality[k][r];
                for c in 0..2 {
                    ww[(nu + c, nu + c)] += 0.5 * eta;
                    wx[(nu + c, c)] += 0.5 * eta;
                    xx[(c, c)] += 0.5 * eta;
                }
            }
        }
        (ww, wx, xx)
    }

    fn x_next<'a>(&self, w: &'a [DVector<f64>], k: usize) -> &'a [f64] {
        if k < self.last() {
            &w[k + 1].as_slice()[self.shape.stages[k + 1].nu..]
        } else {
            &[]
        }
    }
}

impl Ocp for Unicycle {
    fn shape(&self) -> &OcpShape {
        &self.shape
    }

    fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    fn variable_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
        for i in 0..self.shape.stages[k].nu {
            lower[i] = -self.u_max;
            upper[i] = self.u_max;
        }
    }

    fn inequality_bounds(&self, _k: usize, lower: &mut [f64], upper: &mut [f64]) {
        if let Some((_, r)) = self.disc {
            lower.fill(r * r);
            upper.fill(f64::INFINITY);
        }
    }

    fn values(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        for k in 0..self.shape.len() {
            self.stage_values(k, w[k].as_slice(), self.x_next(w, k), &mut out[k]);
        }
        Ok(())
    }

    fn derivatives(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        for k in 0..self.shape.len() {
            self.stage_derivatives(k, w[k].as_slice(), self.x_next(w, k), &mut out[k]);
        }
        Ok(())
    }

    fn hessians(
        &mut self,
        w: &[DVector<f64>],
        sigma: f64,
        y: &Iterate,
        out: &mut [StageHessian],
    ) -> Result<(), EvalError> {
        for o in out.iter_mut() {
            o.ww.fill(0.0);
            o.wx.fill(0.0);
        }
        for k in 0..self.shape.len() {
            let (ww, wx, xx) = self.stage_hessian(k, w[k].as_slice(), self.x_next(w, k), sigma, y);
            out[k].ww += ww;
            out[k].wx += wx;
            if k < self.last() {
                let nu1 = self.shape.stages[k + 1].nu;
                let mut blk = out[k + 1].ww.view_mut((nu1, nu1), (NX, NX));
                blk += xx;
            }
        }
        Ok(())
    }
}

/// A primal guess: a straight line to the goal bent by `bend` in y, at the goal's speed.
pub fn straight_guess(p: &Unicycle, bend: f64) -> Iterate {
    let mut it = Iterate::zeros(&p.shape);
    let n = p.shape.len() - 1;
    let pos = |s: f64| {
        [
            s * p.goal[0],
            s * p.goal[1] + bend * (std::f64::consts::PI * s).sin(),
        ]
    };
    let t_total = n as f64 * p.h;
    for k in 1..=n {
        let s = k as f64 / n as f64;
        let nu = p.shape.stages[k].nu;
        let [x, y] = pos(s);
        let [xb, yb] = pos(s - 1.0 / n as f64);
        it.w[k][nu] = x;
        it.w[k][nu + 1] = y;
        it.w[k][nu + 2] = (y - yb).atan2(x - xb);
        it.w[k][nu + 3] = if k < n {
            (x - xb).hypot(y - yb) / (t_total / n as f64)
        } else {
            0.0
        };
    }
    it
}

/// Any [`Ocp`] as one flat NLP for IPOPT: the free variables stage by stage
/// (`u_0`, then every `w_k`), rows stage by stage (dynamics, equality,
/// inequality), each stage's blocks dense.
pub struct Flat<'a, P: Ocp> {
    pub p: &'a mut P,
    pub guess: Iterate,
    shape: OcpShape,
    var_off: Vec<usize>,
    row_off: Vec<usize>,
    n_vars: usize,
    n_rows: usize,
}

impl<'a, P: Ocp> Flat<'a, P> {
    pub fn new(p: &'a mut P, guess: Iterate) -> Self {
        let sh = p.shape().clone();
        let (mut var_off, mut row_off) = (Vec::new(), Vec::new());
        let (mut nv, mut nr) = (0, 0);
        for k in 0..sh.len() {
            var_off.push(nv);
            nv += if k == 0 {
                sh.stages[0].nu
            } else {
                sh.stages[k].n()
            };
            row_off.push(nr);
            nr += sh.nx_next(k) + sh.stages[k].n_eq + sh.stages[k].n_ineq;
        }
        Flat {
            p,
            guess,
            shape: sh,
            var_off,
            row_off,
            n_vars: nv,
            n_rows: nr,
        }
    }

    fn free(&self, k: usize) -> usize {
        if k == 0 {
            self.shape.stages[0].nu
        } else {
            self.shape.stages[k].n()
        }
    }

    /// Every stage's `w` from `z` (with `x_0` for stage 0).
    fn ws(&self, z: &[f64]) -> Vec<DVector<f64>> {
        (0..self.shape.len())
            .map(|k| {
                let o = self.var_off[k];
                let mut w = z[o..o + self.free(k)].to_vec();
                if k == 0 {
                    w.extend_from_slice(self.p.initial_state());
                }
                DVector::from_vec(w)
            })
            .collect()
    }

    fn eval(&mut self, z: &[f64], derivs: bool) -> Vec<StageEval> {
        let w = self.ws(z);
        let mut e: Vec<StageEval> = (0..self.shape.len())
            .map(|k| StageEval::zeros(&self.shape, k))
            .collect();
        if derivs {
            self.p.derivatives(&w, &mut e).unwrap();
        } else {
            self.p.values(&w, &mut e).unwrap();
        }
        e
    }

    /// The solution as an iterate (primal part).
    pub fn to_iterate(&self, z: &[f64]) -> Iterate {
        let mut it = Iterate::zeros(&self.shape);
        for (k, w) in self.ws(z).into_iter().enumerate() {
            it.w[k] = w;
        }
        it
    }

    /// The columns stage k's rows touch: its own free variables, then x_{k+1}.
    fn row_cols(&self, k: usize) -> Vec<usize> {
        let mut cols: Vec<usize> = (0..self.free(k)).map(|c| self.var_off[k] + c).collect();
        if k + 1 < self.shape.len() {
            let nu1 = self.shape.stages[k + 1].nu;
            cols.extend((0..self.shape.stages[k + 1].nx).map(|c| self.var_off[k + 1] + nu1 + c));
        }
        cols
    }
}

impl<P: Ocp> ipopt::BasicProblem for Flat<'_, P> {
    fn num_variables(&self) -> usize {
        self.n_vars
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        for k in 0..self.shape.len() {
            let n = self.shape.stages[k].n();
            let (mut l, mut u) = (vec![0.0; n], vec![0.0; n]);
            self.p.variable_bounds(k, &mut l, &mut u);
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                x_l[o + i] = l[i].max(-1e19);
                x_u[o + i] = u[i].min(1e19);
            }
        }
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        for k in 0..self.shape.len() {
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                x[o + i] = self.guess.w[k][i];
            }
        }
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, obj: &mut f64) -> bool {
        *obj = self.eval(x, false).iter().map(|e| e.cost).sum();
        true
    }
    fn objective_grad(&mut self, x: &[f64], _: bool, grad: &mut [f64]) -> bool {
        let e = self.eval(x, true);
        for k in 0..self.shape.len() {
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                grad[o + i] = e[k].cost_gradient[i];
            }
        }
        true
    }
}

impl<P: Ocp> ipopt::ConstrainedProblem for Flat<'_, P> {
    fn num_constraints(&self) -> usize {
        self.n_rows
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        (0..self.shape.len())
            .map(|k| {
                let st = self.shape.stages[k];
                let all = self.row_cols(k).len();
                (self.shape.nx_next(k) + st.n_ineq) * all + st.n_eq * self.free(k)
            })
            .sum()
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        g_l.fill(0.0);
        g_u.fill(0.0);
        for k in 0..self.shape.len() {
            let ni = self.shape.stages[k].n_ineq;
            let (mut l, mut u) = (vec![0.0; ni], vec![0.0; ni]);
            self.p.inequality_bounds(k, &mut l, &mut u);
            let o = self.row_off[k] + self.shape.nx_next(k) + self.shape.stages[k].n_eq;
            for i in 0..ni {
                g_l[o + i] = l[i].max(-1e19);
                g_u[o + i] = u[i].min(1e19);
            }
        }
        true
    }
    fn constraint(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        let e = self.eval(x, false);
        let w = self.ws(x);
        let sh = self.shape.clone();
        for k in 0..sh.len() {
            let mut o = self.row_off[k];
            for i in 0..sh.nx_next(k) {
                g[o + i] = match sh.dynamics {
                    DynamicsForm::Explicit => e[k].dynamics[i] - w[k + 1][sh.stages[k + 1].nu + i],
                    DynamicsForm::Implicit => e[k].dynamics[i],
                };
            }
            o += sh.nx_next(k);
            for i in 0..sh.stages[k].n_eq {
                g[o + i] = e[k].equality[i];
            }
            o += sh.stages[k].n_eq;
            for i in 0..sh.stages[k].n_ineq {
                g[o + i] = e[k].inequality[i];
            }
        }
        true
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        let mut n = 0;
        for k in 0..self.shape.len() {
            let st = self.shape.stages[k];
            let all = self.row_cols(k);
            let nx1 = self.shape.nx_next(k);
            let mut emit = |r: usize, cs: &[usize]| {
                for &c in cs {
                    rows[n] = r as i32;
                    cols[n] = c as i32;
                    n += 1;
                }
            };
            for r in 0..nx1 {
                emit(self.row_off[k] + r, &all);
            }
            for r in 0..st.n_eq {
                emit(self.row_off[k] + nx1 + r, &all[..self.free(k)]);
            }
            for r in 0..st.n_ineq {
                emit(self.row_off[k] + nx1 + st.n_eq + r, &all);
            }
        }
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], _: bool, vals: &mut [f64]) -> bool {
        let e = self.eval(x, true);
        let sh = self.shape.clone();
        let mut n = 0;
        for k in 0..sh.len() {
            let st = sh.stages[k];
            let nx1 = sh.nx_next(k);
            let free = self.free(k);
            for r in 0..nx1 {
                for c in 0..free {
                    vals[n] = e[k].dynamics_jacobian[(r, c)];
                    n += 1;
                }
                for c in 0..nx1 {
                    vals[n] = match sh.dynamics {
                        DynamicsForm::Explicit => -f64::from(u8::from(c == r)),
                        DynamicsForm::Implicit => e[k].dynamics_jacobian_next[(r, c)],
                    };
                    n += 1;
                }
            }
            for r in 0..st.n_eq {
                for c in 0..free {
                    vals[n] = e[k].equality_jacobian[(r, c)];
                    n += 1;
                }
            }
            for r in 0..st.n_ineq {
                for c in 0..free {
                    vals[n] = e[k].inequality_jacobian[(r, c)];
                    n += 1;
                }
                for c in 0..nx1 {
                    vals[n] = e[k].inequality_jacobian_next[(r, c)];
                    n += 1;
                }
            }
        }
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        // Per stage: the lower triangle of its free variables, and the (x_{k+1}, free) block.
        (0..self.shape.len())
            .map(|k| self.free(k) * (self.free(k) + 1) / 2 + self.shape.nx_next(k) * self.free(k))
            .sum()
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        let mut n = 0;
        for k in 0..self.shape.len() {
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                for j in 0..=i {
                    rows[n] = (o + i) as i32;
                    cols[n] = (o + j) as i32;
                    n += 1;
                }
            }
            let all = self.row_cols(k);
            for &xr in &all[self.free(k)..] {
                for &wc in &all[..self.free(k)] {
                    rows[n] = xr as i32;
                    cols[n] = wc as i32;
                    n += 1;
                }
            }
        }
        true
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        _: bool,
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> bool {
        let sh = self.shape.clone();
        let mut y = Iterate::zeros(&sh);
        for k in 0..sh.len() {
            let rk = self.row_off[k];
            let nx1 = sh.nx_next(k);
            let (ne, ni) = (sh.stages[k].n_eq, sh.stages[k].n_ineq);
            if nx1 > 0 {
                y.dynamics[k].copy_from_slice(&lambda[rk..rk + nx1]);
            }
            y.equality[k].copy_from_slice(&lambda[rk + nx1..rk + nx1 + ne]);
            y.inequality[k].copy_from_slice(&lambda[rk + nx1 + ne..rk + nx1 + ne + ni]);
        }
        let w = self.ws(x);
        let mut hs: Vec<StageHessian> =
            (0..sh.len()).map(|k| StageHessian::zeros(&sh, k)).collect();
        self.p.hessians(&w, obj_factor, &y, &mut hs).unwrap();
        let mut n = 0;
        for k in 0..sh.len() {
            let free = self.free(k);
            for i in 0..free {
                for j in 0..=i {
                    vals[n] = hs[k].ww[(i, j)];
                    n += 1;
                }
            }
            for xr in 0..sh.nx_next(k) {
                for wc in 0..free {
                    vals[n] = hs[k].wx[(wc, xr)];
                    n += 1;
                }
            }
        }
        true
    }
}

/// IPOPT's solution of `p` from `guess` (tight tolerance, exact bounds).
pub fn ipopt_reference<P: Ocp>(p: &mut P, guess: &Iterate) -> (f64, Iterate, usize) {
    let mut flat = Flat::new(p, guess.clone());
    // Exact bounds, as the interior point keeps them (IPOPT relaxes them by 1e-8 by default).
    let opts = ipopt::Options::new()
        .tol(1e-10)
        .raw("bound_relax_factor", 0.0);
    let sol = ipopt::solve(&mut flat, &opts, None).expect("IPOPT ran");
    assert!(sol.status.is_success(), "IPOPT: {:?}", sol.status);
    let it = flat.to_iterate(&sol.x);
    (sol.objective, it, sol.iterations)
}

/// The test's flat view as the crate's [`wip_ocp::FlatNlp`], through IPOPT's traits.
impl<P: Ocp> wip_ocp::FlatNlp for Flat<'_, P> {
    fn n_vars(&self) -> usize {
        ipopt::BasicProblem::num_variables(self)
    }
    fn n_rows(&self) -> usize {
        ipopt::ConstrainedProblem::num_constraints(self)
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        ipopt::BasicProblem::bounds(self, lower, upper);
    }
    fn row_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        ipopt::ConstrainedProblem::constraint_bounds(self, lower, upper);
    }
    fn jacobian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let n = ipopt::ConstrainedProblem::num_constraint_jacobian_non_zeros(self);
        let (mut r, mut c) = (vec![0i32; n], vec![0i32; n]);
        ipopt::ConstrainedProblem::constraint_jacobian_indices(self, &mut r, &mut c);
        (
            r.iter().map(|&v| v as usize).collect(),
            c.iter().map(|&v| v as usize).collect(),
        )
    }
    fn hessian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let n = ipopt::ConstrainedProblem::num_hessian_non_zeros(self);
        let (mut r, mut c) = (vec![0i32; n], vec![0i32; n]);
        ipopt::ConstrainedProblem::hessian_indices(self, &mut r, &mut c);
        (
            r.iter().map(|&v| v as usize).collect(),
            c.iter().map(|&v| v as usize).collect(),
        )
    }
    fn objective(&mut self, z: &[f64]) -> Result<f64, String> {
        let mut f = 0.0;
        ipopt::BasicProblem::objective(self, z, true, &mut f);
        Ok(f)
    }
    fn gradient(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        ipopt::BasicProblem::objective_grad(self, z, true, out);
        Ok(())
    }
    fn rows(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        ipopt::ConstrainedProblem::constraint(self, z, true, out);
        Ok(())
    }
    fn jacobian(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        ipopt::ConstrainedProblem::constraint_jacobian_values(self, z, true, out);
        Ok(())
    }
    fn hessian(
        &mut self,
        z: &[f64],
        sigma: f64,
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        ipopt::ConstrainedProblem::hessian_values(self, z, true, sigma, lambda, out);
        Ok(())
    }
}
