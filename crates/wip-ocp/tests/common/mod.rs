//! Test problems for the interior point and an independent route to their
//! solutions: the same NLP flattened and solved by IPOPT.
#![allow(dead_code)]

use nalgebra::DMatrix;
use wip_ocp::{
    DynamicsForm, EvalError, Ocp, OcpShape, StageEval, StagePoint, StageShape, StageWeights,
};

/// A unicycle `(px, py, θ, v)` driven by `(a, ω)` from rest at the origin to
/// rest at a goal, around a disc, with bounded controls; cost `Σ h/2 |u|²`.
/// Explicit: `x⁺ = x + h f(x, u)` (Euler). Implicit: `φ(x⁺) − φ(x) − h f(x, u) = 0`
/// with `φ(x) = x + ε x³` elementwise (solvable for `x⁺`, separable).
pub struct Unicycle {
    pub shape: OcpShape,
    pub h: f64,
    pub goal: [f64; 4],
    pub disc: Option<([f64; 2], f64)>,
    pub u_max: f64,
    pub eps: f64,
    pub x0: Vec<f64>,
}

pub const NX: usize = 4;
pub const NU: usize = 2;

impl Unicycle {
    pub fn new(n_steps: usize, form: DynamicsForm, disc: Option<([f64; 2], f64)>) -> Unicycle {
        let mut stages: Vec<StageShape> = (0..=n_steps)
            .map(|k| StageShape {
                nu: if k < n_steps { NU } else { 0 },
                nx: NX,
                n_eq: 0,
                n_ineq: usize::from(disc.is_some() && k > 0),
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
            eps: if form == DynamicsForm::Implicit { 0.05 } else { 0.0 },
            x0: vec![0.0; NX],
        }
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
        // f0 = v cos θ, f1 = v sin θ.
        hm[(t, t)] = -lam[0] * x[3] * c - lam[1] * x[3] * s;
        hm[(t, v)] = -lam[0] * s + lam[1] * c;
        hm[(v, t)] = hm[(t, v)];
        hm
    }

    /// The rows `x⁺ − stuff` in the problem's form, for the flat view: the value.
    pub fn residual(&self, w: &[f64], x_next: &[f64]) -> [f64; 4] {
        let (u, x) = (&w[..NU], &w[NU..]);
        let f = self.f(x, u);
        let mut r = [0.0; 4];
        for i in 0..4 {
            let phi = |v: f64| v + self.eps * v.powi(3);
            r[i] = phi(x_next[i]) - phi(x[i]) - self.h * f[i];
        }
        r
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

    fn values(&self, k: usize, at: StagePoint, out: &mut StageEval) -> Result<(), EvalError> {
        let nu = self.shape.stages[k].nu;
        let (u, x) = (&at.w[..nu], &at.w[nu..]);
        out.cost = 0.5 * self.h * u.iter().map(|v| v * v).sum::<f64>();
        if k + 1 < self.shape.len() {
            match self.shape.dynamics {
                DynamicsForm::Explicit => {
                    let f = self.f(x, u);
                    for i in 0..4 {
                        out.dynamics[i] = x[i] + self.h * f[i];
                    }
                }
                DynamicsForm::Implicit => {
                    let r = self.residual(at.w, at.x_next);
                    out.dynamics.copy_from_slice(&r);
                }
            }
        } else {
            for i in 0..4 {
                out.equality[i] = x[i] - self.goal[i];
            }
        }
        if let (Some((c, _)), true) = (self.disc, k > 0) {
            out.inequality[0] = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2);
        }
        Ok(())
    }

    fn derivatives(&self, k: usize, at: StagePoint, out: &mut StageEval) -> Result<(), EvalError> {
        self.values(k, at, out)?;
        let nu = self.shape.stages[k].nu;
        let x = &at.w[nu..];
        out.cost_gradient.fill(0.0);
        for i in 0..nu {
            out.cost_gradient[i] = self.h * at.w[i];
        }
        if k + 1 < self.shape.len() {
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
                        out.dynamics_jacobian_next[(i, i)] =
                            1.0 + 3.0 * self.eps * at.x_next[i].powi(2);
                    }
                }
            }
        } else {
            out.equality_jacobian.fill(0.0);
            for i in 0..4 {
                out.equality_jacobian[(i, i)] = 1.0;
            }
        }
        if let (Some((c, _)), true) = (self.disc, k > 0) {
            out.inequality_jacobian.fill(0.0);
            out.inequality_jacobian[(0, nu)] = 2.0 * (x[0] - c[0]);
            out.inequality_jacobian[(0, nu + 1)] = 2.0 * (x[1] - c[1]);
        }
        Ok(())
    }

    fn hessian(
        &self,
        k: usize,
        at: StagePoint,
        wt: StageWeights,
        out: &mut DMatrix<f64>,
    ) -> Result<(), EvalError> {
        let nu = self.shape.stages[k].nu;
        out.fill(0.0);
        for i in 0..nu {
            out[(i, i)] = wt.objective * self.h;
        }
        if k + 1 < self.shape.len() {
            let sign = match self.shape.dynamics {
                DynamicsForm::Explicit => self.h,
                DynamicsForm::Implicit => -self.h,
            };
            *out += self.f_hess(&at.w[nu..], wt.dynamics) * sign;
            if self.shape.dynamics == DynamicsForm::Implicit {
                // −λ · φ(x): −6 ε x λ on the diagonal.
                for i in 0..4 {
                    out[(nu + i, nu + i)] -= 6.0 * self.eps * at.w[nu + i] * wt.dynamics[i];
                }
            }
        }
        if self.shape.dynamics == DynamicsForm::Implicit && k > 0 {
            // The x part of r_{k−1}: ∇² (λ · φ(x)) = diag(6 ε x λ).
            for i in 0..4 {
                out[(nu + i, nu + i)] += 6.0 * self.eps * at.w[nu + i] * wt.dynamics_prev[i];
            }
        }
        if self.disc.is_some() && k > 0 {
            out[(nu, nu)] += 2.0 * wt.inequality[0];
            out[(nu + 1, nu + 1)] += 2.0 * wt.inequality[0];
        }
        Ok(())
    }
}

/// A primal guess: a straight line to the goal bent by `bend` in y, at the goal's speed.
pub fn straight_guess(p: &Unicycle, bend: f64) -> wip_ocp::Iterate {
    let mut it = wip_ocp::Iterate::zeros(&p.shape);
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
        it.w[k][nu + 3] = if k < n { (x - xb).hypot(y - yb) / (t_total / n as f64) } else { 0.0 };
    }
    it
}

/// Any [`Ocp`] as one flat NLP for IPOPT: the free variables stage by stage
/// (`u_0`, then every `w_k`), rows stage by stage (dynamics, equality,
/// inequality), each stage's blocks dense.
pub struct Flat<'a, P: Ocp> {
    pub p: &'a P,
    pub guess: wip_ocp::Iterate,
    var_off: Vec<usize>,
    row_off: Vec<usize>,
    n_vars: usize,
    n_rows: usize,
}

impl<'a, P: Ocp> Flat<'a, P> {
    pub fn new(p: &'a P, guess: wip_ocp::Iterate) -> Self {
        let sh = p.shape();
        let (mut var_off, mut row_off) = (Vec::new(), Vec::new());
        let (mut nv, mut nr) = (0, 0);
        for k in 0..sh.len() {
            var_off.push(nv);
            nv += if k == 0 { sh.stages[0].nu } else { sh.stages[k].n() };
            row_off.push(nr);
            nr += sh.nx_next(k) + sh.stages[k].n_eq + sh.stages[k].n_ineq;
        }
        Flat { p, guess, var_off, row_off, n_vars: nv, n_rows: nr }
    }

    fn free(&self, k: usize) -> usize {
        let sh = self.p.shape();
        if k == 0 { sh.stages[0].nu } else { sh.stages[k].n() }
    }

    /// Stage `k`'s `w` from `z` (with `x_0` for stage 0).
    fn w(&self, z: &[f64], k: usize) -> Vec<f64> {
        let o = self.var_off[k];
        let mut w = z[o..o + self.free(k)].to_vec();
        if k == 0 {
            w.extend_from_slice(self.p.initial_state());
        }
        w
    }

    fn eval(&self, z: &[f64], k: usize, derivs: bool) -> (StageEval, Vec<f64>, Vec<f64>) {
        let sh = self.p.shape();
        let w = self.w(z, k);
        let xn = if k + 1 < sh.len() {
            let wn = self.w(z, k + 1);
            wn[sh.stages[k + 1].nu..].to_vec()
        } else {
            vec![]
        };
        let wp = if k > 0 { self.w(z, k - 1) } else { vec![] };
        let mut e = StageEval::zeros(sh, k);
        let at = StagePoint { w: &w, x_next: &xn, w_prev: &wp };
        if derivs {
            self.p.derivatives(k, at, &mut e).unwrap();
        } else {
            self.p.values(k, at, &mut e).unwrap();
        }
        (e, w, xn)
    }

    /// The solution as an iterate (primal part).
    pub fn to_iterate(&self, z: &[f64]) -> wip_ocp::Iterate {
        let mut it = wip_ocp::Iterate::zeros(self.p.shape());
        for k in 0..self.p.shape().len() {
            let w = self.w(z, k);
            it.w[k].copy_from_slice(&w);
        }
        it
    }
}

impl<P: Ocp> ipopt::BasicProblem for Flat<'_, P> {
    fn num_variables(&self) -> usize {
        self.n_vars
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        for k in 0..self.p.shape().len() {
            let n = self.p.shape().stages[k].n();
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
        for k in 0..self.p.shape().len() {
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                x[o + i] = self.guess.w[k][i];
            }
        }
        true
    }
    fn objective(&mut self, x: &[f64], _: bool, obj: &mut f64) -> bool {
        *obj = (0..self.p.shape().len()).map(|k| self.eval(x, k, false).0.cost).sum();
        true
    }
    fn objective_grad(&mut self, x: &[f64], _: bool, grad: &mut [f64]) -> bool {
        for k in 0..self.p.shape().len() {
            let (e, ..) = self.eval(x, k, true);
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                grad[o + i] = e.cost_gradient[i];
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
        let sh = self.p.shape();
        (0..sh.len())
            .map(|k| {
                let next = if k + 1 < sh.len() { self.free(k + 1) } else { 0 };
                sh.nx_next(k) * (self.free(k) + next)
                    + (sh.stages[k].n_eq + sh.stages[k].n_ineq) * self.free(k)
            })
            .sum()
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        let sh = self.p.shape();
        g_l.fill(0.0);
        g_u.fill(0.0);
        for k in 0..sh.len() {
            let ni = sh.stages[k].n_ineq;
            let (mut l, mut u) = (vec![0.0; ni], vec![0.0; ni]);
            self.p.inequality_bounds(k, &mut l, &mut u);
            let o = self.row_off[k] + sh.nx_next(k) + sh.stages[k].n_eq;
            for i in 0..ni {
                g_l[o + i] = l[i].max(-1e19);
                g_u[o + i] = u[i].min(1e19);
            }
        }
        true
    }
    fn constraint(&mut self, x: &[f64], _: bool, g: &mut [f64]) -> bool {
        let sh = self.p.shape().clone();
        for k in 0..sh.len() {
            let (e, _, xn) = self.eval(x, k, false);
            let mut o = self.row_off[k];
            for i in 0..sh.nx_next(k) {
                g[o + i] = match sh.dynamics {
                    DynamicsForm::Explicit => e.dynamics[i] - xn[i],
                    DynamicsForm::Implicit => e.dynamics[i],
                };
            }
            o += sh.nx_next(k);
            for i in 0..sh.stages[k].n_eq {
                g[o + i] = e.equality[i];
            }
            o += sh.stages[k].n_eq;
            for i in 0..sh.stages[k].n_ineq {
                g[o + i] = e.inequality[i];
            }
        }
        true
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        let sh = self.p.shape();
        let mut n = 0;
        for k in 0..sh.len() {
            let rk = self.row_off[k];
            let nx1 = sh.nx_next(k);
            for r in 0..nx1 {
                for c in 0..self.free(k) {
                    rows[n] = (rk + r) as i32;
                    cols[n] = (self.var_off[k] + c) as i32;
                    n += 1;
                }
                if k + 1 < sh.len() {
                    for c in 0..self.free(k + 1) {
                        rows[n] = (rk + r) as i32;
                        cols[n] = (self.var_off[k + 1] + c) as i32;
                        n += 1;
                    }
                }
            }
            for r in 0..sh.stages[k].n_eq + sh.stages[k].n_ineq {
                for c in 0..self.free(k) {
                    rows[n] = (rk + nx1 + r) as i32;
                    cols[n] = (self.var_off[k] + c) as i32;
                    n += 1;
                }
            }
        }
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], _: bool, vals: &mut [f64]) -> bool {
        let sh = self.p.shape().clone();
        let mut n = 0;
        for k in 0..sh.len() {
            let (e, ..) = self.eval(x, k, true);
            let nx1 = sh.nx_next(k);
            for r in 0..nx1 {
                for c in 0..self.free(k) {
                    vals[n] = e.dynamics_jacobian[(r, c)];
                    n += 1;
                }
                if k + 1 < sh.len() {
                    let nu1 = sh.stages[k + 1].nu;
                    for c in 0..self.free(k + 1) {
                        vals[n] = if c < nu1 {
                            0.0
                        } else {
                            match sh.dynamics {
                                DynamicsForm::Explicit => -f64::from(u8::from(c - nu1 == r)),
                                DynamicsForm::Implicit => e.dynamics_jacobian_next[(r, c - nu1)],
                            }
                        };
                        n += 1;
                    }
                }
            }
            for r in 0..sh.stages[k].n_eq {
                for c in 0..self.free(k) {
                    vals[n] = e.equality_jacobian[(r, c)];
                    n += 1;
                }
            }
            for r in 0..sh.stages[k].n_ineq {
                for c in 0..self.free(k) {
                    vals[n] = e.inequality_jacobian[(r, c)];
                    n += 1;
                }
            }
        }
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        (0..self.p.shape().len()).map(|k| self.free(k) * (self.free(k) + 1) / 2).sum()
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        let mut n = 0;
        for k in 0..self.p.shape().len() {
            let o = self.var_off[k];
            for i in 0..self.free(k) {
                for j in 0..=i {
                    rows[n] = (o + i) as i32;
                    cols[n] = (o + j) as i32;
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
        let sh = self.p.shape().clone();
        let mut n = 0;
        for k in 0..sh.len() {
            let w = self.w(x, k);
            let xn = if k + 1 < sh.len() { self.w(x, k + 1)[sh.stages[k + 1].nu..].to_vec() } else { vec![] };
            let wp = if k > 0 { self.w(x, k - 1) } else { vec![] };
            let rk = self.row_off[k];
            let nx1 = sh.nx_next(k);
            let (ne, ni) = (sh.stages[k].n_eq, sh.stages[k].n_ineq);
            let prev: Vec<f64> = if k > 0 {
                let rp = self.row_off[k - 1];
                lambda[rp..rp + sh.nx_next(k - 1)].to_vec()
            } else {
                vec![]
            };
            let wt = StageWeights {
                objective: obj_factor,
                dynamics: &lambda[rk..rk + nx1],
                dynamics_prev: &prev,
                equality: &lambda[rk + nx1..rk + nx1 + ne],
                inequality: &lambda[rk + nx1 + ne..rk + nx1 + ne + ni],
            };
            let nn = sh.stages[k].n();
            let mut hm = DMatrix::zeros(nn, nn);
            self.p
                .hessian(k, StagePoint { w: &w, x_next: &xn, w_prev: &wp }, wt, &mut hm)
                .unwrap();
            for i in 0..self.free(k) {
                for j in 0..=i {
                    vals[n] = hm[(i, j)];
                    n += 1;
                }
            }
        }
        true
    }
}

/// IPOPT's solution of `p` from `guess` (MUMPS, tight tolerance).
pub fn ipopt_reference<P: Ocp>(p: &P, guess: &wip_ocp::Iterate) -> (f64, wip_ocp::Iterate, usize) {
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
