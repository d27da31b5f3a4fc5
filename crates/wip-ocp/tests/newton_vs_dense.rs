//! The interior point's Newton direction (condensed, substituted, solved by
//! the Riccati recursion, then recovered) against IPOPT's primal-dual
//! augmented system solved densely, at points of a real solve.
#![allow(clippy::needless_range_loop)] // index loops mirror the stage blocks

mod common;

use common::{straight_guess, Flat, Unicycle};
use ipopt::{BasicProblem, ConstrainedProblem};
use nalgebra::{DMatrix, DVector};
use wip_ocp::{DynamicsForm, InteriorPoint, Iterate, Settings};

/// The dense direction `(dz, ds, y⁺)` of IPOPT's system at `it`, barrier `mu`.
fn dense_direction(
    p: &mut Unicycle,
    it: &Iterate,
    mu: f64,
) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let shape = p.shape.clone();
    let mut flat = Flat::new(p, it.clone());
    let (n, m) = (flat.num_variables(), flat.num_constraints());
    let mut z = vec![0.0; n];
    flat.initial_point(&mut z);
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    flat.bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    flat.constraint_bounds(&mut gl, &mut gu);
    let mut grad = vec![0.0; n];
    flat.objective_grad(&z, true, &mut grad);
    let mut c = vec![0.0; m];
    flat.constraint(&z, true, &mut c);
    let nnz = flat.num_constraint_jacobian_non_zeros();
    let (mut jr, mut jc, mut jv) = (vec![0; nnz], vec![0; nnz], vec![0.0; nnz]);
    flat.constraint_jacobian_indices(&mut jr, &mut jc);
    flat.constraint_jacobian_values(&z, true, &mut jv);
    let mut jac = DMatrix::zeros(m, n);
    for i in 0..nnz {
        jac[(jr[i] as usize, jc[i] as usize)] += jv[i];
    }
    // Multipliers in the flat row order: per stage dynamics, equality, inequality.
    let mut lambda = Vec::new();
    let mut z_l = vec![0.0; n];
    let mut z_u = vec![0.0; n];
    let mut slack = Vec::new();
    let mut v = Vec::new();
    let mut off = 0;
    for k in 0..shape.len() {
        if k + 1 < shape.len() {
            lambda.extend(it.dynamics[k].iter());
        }
        lambda.extend(it.equality[k].iter());
        lambda.extend(it.inequality[k].iter());
        let free = if k == 0 {
            shape.stages[0].nu
        } else {
            shape.stages[k].n()
        };
        for i in 0..free {
            z_l[off + i] = it.z_lower[k][i];
            z_u[off + i] = it.z_upper[k][i];
        }
        off += free;
        for i in 0..shape.stages[k].n_ineq {
            slack.push(it.s[k][i]);
            v.push((it.v_lower[k][i], it.v_upper[k][i]));
        }
    }
    let hn = flat.num_hessian_non_zeros();
    let (mut hr, mut hc, mut hv) = (vec![0; hn], vec![0; hn], vec![0.0; hn]);
    flat.hessian_indices(&mut hr, &mut hc);
    flat.hessian_values(&z, true, 1.0, &lambda, &mut hv);
    let mut w = DMatrix::zeros(n, n);
    for i in 0..hn {
        let (r, cc) = (hr[i] as usize, hc[i] as usize);
        w[(r, cc)] += hv[i];
        if r != cc {
            w[(cc, r)] += hv[i];
        }
    }
    // Which flat rows are inequalities (finite bounds apart).
    let ineq: Vec<usize> = (0..m).filter(|&r| gl[r] != gu[r]).collect();
    let ns = ineq.len();
    let size = n + ns + m;
    let mut kkt = DMatrix::zeros(size, size);
    let mut rhs = DVector::zeros(size);
    kkt.view_mut((0, 0), (n, n)).copy_from(&w);
    for i in 0..n {
        let mut sig = 0.0;
        let mut g = grad[i];
        if xl[i] > -1e19 {
            sig += z_l[i] / (z[i] - xl[i]);
            g -= mu / (z[i] - xl[i]);
        }
        if xu[i] < 1e19 {
            sig += z_u[i] / (xu[i] - z[i]);
            g += mu / (xu[i] - z[i]);
        }
        kkt[(i, i)] += sig;
        rhs[i] = -g;
    }
    for (j, &r) in ineq.iter().enumerate() {
        let (s, (vl, vu)) = (slack[j], v[j]);
        let mut sig = 0.0;
        let mut g = 0.0;
        if gl[r] > -1e19 {
            sig += vl / (s - gl[r]);
            g -= mu / (s - gl[r]);
        }
        if gu[r] < 1e19 {
            sig += vu / (gu[r] - s);
            g += mu / (gu[r] - s);
        }
        kkt[(n + j, n + j)] = sig;
        rhs[n + j] = -g;
    }
    for r in 0..m {
        for col in 0..n {
            kkt[(n + ns + r, col)] = jac[(r, col)];
            kkt[(col, n + ns + r)] = jac[(r, col)];
        }
        let mut value = if gl[r] == gu[r] { c[r] - gl[r] } else { c[r] };
        if let Some(j) = ineq.iter().position(|&q| q == r) {
            kkt[(n + ns + r, n + j)] = -1.0;
            kkt[(n + j, n + ns + r)] = -1.0;
            value = c[r] - slack[j];
        }
        rhs[n + ns + r] = -value;
    }
    let sol = kkt.lu().solve(&rhs).expect("a regular KKT matrix");
    (
        sol.rows(0, n).into_owned(),
        sol.rows(n, ns).into_owned(),
        sol.rows(n + ns, m).into_owned(),
    )
}

fn check(form: DynamicsForm, disc: Option<([f64; 2], f64)>, iterations: usize) {
    let mut p = Unicycle::new(12, form, disc);
    let guess = straight_guess(&p, 0.6);
    let settings = Settings {
        max_iter: iterations,
        ..Settings::default()
    };
    let mut ip = InteriorPoint::new(&p.shape.clone(), settings).unwrap();
    let mut it = guess.clone();
    let out = ip.solve(&mut p, &mut it);
    // The barrier parameter the solve reached: the step the next iteration
    // takes. Differences are relative to the step's largest entry; the dense
    // LU of a KKT matrix this ill-conditioned (bound multipliers over
    // distances up to 1e8) is itself good to about 1e-8.
    let mu = out.mu;
    let d = ip.newton_direction(&mut p, &it, mu).unwrap().clone();
    let (dz, ds, y_new) = dense_direction(&mut p, &it, mu);
    let shape = p.shape.clone();
    let (mut worst_w, mut worst_s, mut worst_y) = (0.0f64, 0.0f64, 0.0f64);
    let (mut off, mut soff, mut roff) = (0, 0, 0);
    for k in 0..shape.len() {
        let free = if k == 0 {
            shape.stages[0].nu
        } else {
            shape.stages[k].n()
        };
        for i in 0..free {
            worst_w = worst_w.max((d.w[k][i] - dz[off + i]).abs() / dz.amax().max(1.0));
        }
        off += free;
        for i in 0..shape.stages[k].n_ineq {
            worst_s = worst_s.max((d.s[k][i] - ds[soff + i]).abs() / ds.amax().max(1.0));
        }
        soff += shape.stages[k].n_ineq;
        let mut ys: Vec<f64> = Vec::new();
        if k + 1 < shape.len() {
            ys.extend((&d.dynamics[k] + &it.dynamics[k]).iter());
        }
        ys.extend((&d.equality[k] + &it.equality[k]).iter());
        ys.extend((&d.inequality[k] + &it.inequality[k]).iter());
        for (i, y) in ys.iter().enumerate() {
            worst_y = worst_y.max((y - y_new[roff + i]).abs() / (1.0 + y_new[roff + i].abs()));
        }
        roff += ys.len();
    }
    assert!(
        worst_w < 1e-7 && worst_s < 1e-7 && worst_y < 1e-6,
        "{form:?} after {iterations}: dw {worst_w:e}, ds {worst_s:e}, y {worst_y:e}"
    );
}

#[test]
fn explicit_directions_match_the_dense_system() {
    for iters in [0, 2, 5] {
        check(DynamicsForm::Explicit, None, iters);
        check(DynamicsForm::Explicit, Some(([1.5, 0.2], 0.5)), iters);
    }
}

#[test]
fn implicit_directions_match_the_dense_system() {
    for iters in [0, 2, 5] {
        check(DynamicsForm::Implicit, Some(([1.5, 0.2], 0.5)), iters);
    }
}
