//! Batch dynamics: residuals agree with the single-step API, Jacobians and
//! Hessians agree with finite differences, and the sparsity patterns contain
//! every structurally non-zero entry (dense finite differences vanish outside them).

// Index loops mirror the maths (rows i, columns j) more clearly than iterators.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use rand::Rng;
use std::collections::HashSet;
use wip_model::batch::{BatchDynamics, Formulation};
use wip_model::{state::*, Model, Params, StepError};

const BOTH: [Formulation; 2] = [Formulation::Explicit, Formulation::Implicit];

fn model() -> Model {
    Model::new(Params::default()).unwrap()
}

/// The default robot's model under each kinematics (the rolling one has two
/// more Jacobian entries per implicit step: the torques' reaction on the tilt).
fn models() -> [Model; 2] {
    both(Params::default()).map(|p| Model::new(p).unwrap())
}

/// The batch with the step length fixed, and with it scaled by a variable time scale.
fn variants(m: &Model, f: Formulation, h: f64, n: usize) -> [BatchDynamics; 2] {
    [
        BatchDynamics::new(m.clone(), f, h, n),
        BatchDynamics::with_time_scale(m.clone(), f, h, n),
    ]
}

/// A random NLP point (states need not be consistent) where every explicit
/// step has a real root, also with any one variable moved by twice the
/// coarsest finite-difference step, and random multipliers.
fn random_point(b: &BatchDynamics, r: &mut impl Rng) -> (Vec<f64>, Vec<f64>) {
    let mut out = vec![0.0; b.n_constraints()];
    let mut steps_everywhere = |z: &[f64]| {
        b.residuals(z, &mut out).is_ok()
            && (0..z.len()).all(|j| {
                [-2e-3, 2e-3].iter().all(|e| {
                    let mut zj = z.to_vec();
                    zj[j] += e * z[j].abs().max(1.0);
                    b.residuals(&zj, &mut out).is_ok()
                })
            })
    };
    loop {
        let mut z = Vec::with_capacity(b.n_vars());
        for k in 0..=b.n_steps() {
            let mut x = random_state(r);
            for v in &mut x[VALPHA..] {
                *v *= 0.4; // |v| < 20 rad/s keeps FD neighbourhoods away from the no-root boundary
            }
            z.extend_from_slice(&x);
            if k < b.n_steps() {
                z.extend_from_slice(&random_control(r));
            }
        }
        if b.time_scale_index().is_some() {
            z.push(r.gen_range(0.7..1.3));
        }
        if steps_everywhere(&z) {
            let lambda = (0..b.n_constraints())
                .map(|_| r.gen_range(-1.0..1.0))
                .collect();
            return (z, lambda);
        }
    }
}

#[test]
fn residuals_agree_with_single_step_api() {
    for m in models() {
        residuals_agree_with_single_step_api_for(m);
    }
}

fn residuals_agree_with_single_step_api_for(m: Model) {
    let mut r = rng(10);
    for f in BOTH {
        let b = BatchDynamics::new(m.clone(), f, 0.05, 5);
        assert_eq!(b.n_vars(), 11 * 5 + 9);
        assert_eq!(b.n_constraints(), 45);
        let (z, _) = random_point(&b, &mut r);
        let mut out = vec![0.0; 45];
        b.residuals(&z, &mut out).unwrap();
        for k in 0..5 {
            let x: State = z[11 * k..11 * k + 9].try_into().unwrap();
            let u: Control = z[11 * k + 9..11 * k + 11].try_into().unwrap();
            let xn: State = z[11 * k + 11..11 * k + 20].try_into().unwrap();
            let want: Vec<f64> = match f {
                Formulation::Explicit => {
                    let f = m.explicit_step(0.05, &x, &u).unwrap();
                    (0..9).map(|i| xn[i] - f[i]).collect()
                }
                Formulation::Implicit => m.implicit_residual(0.05, &x, &u, &xn).to_vec(),
            };
            assert_eq!(&out[9 * k..9 * k + 9], &want[..], "{f:?} step {k}");
        }
    }
}

#[test]
fn jacobian_matches_finite_differences_and_pattern_is_complete() {
    for m in models() {
        jacobian_matches_finite_differences_and_pattern_is_complete_for(m);
    }
}

fn jacobian_matches_finite_differences_and_pattern_is_complete_for(m: Model) {
    let mut r = rng(11);
    for f in BOTH {
        for (h, b) in [0.01, 0.05, 0.1]
            .into_iter()
            .flat_map(|h| variants(&m, f, h, 3).map(|b| (h, b)))
        {
            let (rows, cols) = b.jacobian_structure();
            let pattern: HashSet<(usize, usize)> =
                rows.iter().copied().zip(cols.iter().copied()).collect();
            assert_eq!(
                pattern.len(),
                rows.len(),
                "{f:?}: duplicate Jacobian entries"
            );
            for _ in 0..5 {
                let (z, _) = random_point(&b, &mut r);
                let mut vals = vec![0.0; rows.len()];
                b.jacobian_values(&z, &mut vals).unwrap();
                let mut res = |z: &[f64]| {
                    let mut out = vec![0.0; b.n_constraints()];
                    match b.residuals(z, &mut out) {
                        Ok(()) => out,
                        Err(_) => vec![f64::NAN; b.n_constraints()],
                    }
                };
                let dense: Vec<Vec<f64>> = (0..b.n_vars())
                    .map(|j| central_diff(&mut res, &z, j, 1e-5))
                    .collect();
                let row_scale: Vec<f64> = (0..b.n_constraints())
                    .map(|i| {
                        (0..b.n_vars())
                            .map(|j| dense[j][i].abs())
                            .fold(0.0, f64::max)
                    })
                    .collect();
                for (n, (&i, &j)) in rows.iter().zip(cols.iter()).enumerate() {
                    assert!(
                        close(vals[n], dense[j][i], 1e-6, 1e-3 * row_scale[i]),
                        "{f:?} h={h}: dc{i}/dz{j} = {} vs FD {}",
                        vals[n],
                        dense[j][i]
                    );
                }
                // Entries outside the pattern: a large step keeps rounding noise
                // low; a structural zero has no truncation error anyway.
                let coarse: Vec<Vec<f64>> = (0..b.n_vars())
                    .map(|j| central_diff(&mut res, &z, j, 1e-3))
                    .collect();
                for i in 0..b.n_constraints() {
                    for (j, col) in coarse.iter().enumerate() {
                        if !pattern.contains(&(i, j)) {
                            assert!(
                                col[i].abs() <= 1e-11 * row_scale[i].max(1.0),
                                "{f:?}: dc{i}/dz{j} = {} is outside the pattern",
                                col[i]
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn hessian_matches_finite_differences_and_pattern_is_complete() {
    for m in models() {
        hessian_matches_finite_differences_and_pattern_is_complete_for(m);
    }
}

fn hessian_matches_finite_differences_and_pattern_is_complete_for(m: Model) {
    let mut r = rng(12);
    for f in BOTH {
        for (h, b) in [0.01, 0.05, 0.1]
            .into_iter()
            .flat_map(|h| variants(&m, f, h, 3).map(|b| (h, b)))
        {
            let (hr, hc) = b.hessian_structure();
            assert!(
                hr.iter().zip(hc).all(|(i, j)| i >= j),
                "{f:?}: entry above the diagonal"
            );
            let pattern: HashSet<(usize, usize)> =
                hr.iter().copied().zip(hc.iter().copied()).collect();
            assert_eq!(pattern.len(), hr.len(), "{f:?}: duplicate Hessian entries");
            let (jr, jc) = b.jacobian_structure();
            for _ in 0..5 {
                let (z, lambda) = random_point(&b, &mut r);
                let mut vals = vec![0.0; hr.len()];
                b.hessian_values(&z, &lambda, &mut vals).unwrap();
                // ∇(Σ λ_i c_i) = Jᵀλ from the (separately FD-checked) Jacobian; its FD is the Hessian.
                let mut gradient = |z: &[f64]| {
                    let mut jv = vec![0.0; jr.len()];
                    if b.jacobian_values(z, &mut jv).is_err() {
                        return vec![f64::NAN; b.n_vars()];
                    }
                    let mut g = vec![0.0; b.n_vars()];
                    for n in 0..jr.len() {
                        g[jc[n]] += lambda[jr[n]] * jv[n];
                    }
                    g
                };
                let dense: Vec<Vec<f64>> = (0..b.n_vars())
                    .map(|j| central_diff(&mut gradient, &z, j, 1e-5))
                    .collect();
                let scale = dense.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
                // The rounding noise of a 1e-5 step on the gradient's entries.
                let fd_noise = 1e-10 * gradient(&z).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                for (n, (&i, &j)) in hr.iter().zip(hc.iter()).enumerate() {
                    assert!(
                        close(vals[n], dense[j][i], 1e-6, 1e-4 * scale)
                            || (vals[n] - dense[j][i]).abs() <= fd_noise,
                        "{f:?} h={h}: H[{i},{j}] = {} vs FD {}",
                        vals[n],
                        dense[j][i]
                    );
                }
                // Outside the pattern: a large step keeps rounding noise low
                // (structural zeros have no truncation error).
                let coarse: Vec<Vec<f64>> = (0..b.n_vars())
                    .map(|j| central_diff(&mut gradient, &z, j, 1e-3))
                    .collect();
                // Rounding noise of the coarse FD ~ 1e-16 |∇L| / 1e-3.
                let noise = 1e-11 * gradient(&z).iter().fold(1.0_f64, |a, v| a.max(v.abs()));
                for i in 0..b.n_vars() {
                    for j in 0..=i {
                        if !pattern.contains(&(i, j)) {
                            assert!(
                                coarse[j][i].abs() <= noise && coarse[i][j].abs() <= noise,
                                "{f:?}: H[{i},{j}] = {} is outside the pattern",
                                coarse[j][i]
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn hessian_of_shared_nodes_sums_both_steps() {
    for m in models() {
        hessian_of_shared_nodes_sums_both_steps_for(m);
    }
}

fn hessian_of_shared_nodes_sums_both_steps_for(m: Model) {
    // Implicit steps k−1 and k share node k: the Hessian of λ over both equals
    // the sum of the Hessians with each step's multipliers alone.
    let mut r = rng(13);
    let b = BatchDynamics::new(m, Formulation::Implicit, 0.05, 2);
    let (z, lambda) = random_point(&b, &mut r);
    let nnz = b.hessian_structure().0.len();
    let (mut all, mut first, mut second) = (vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]);
    b.hessian_values(&z, &lambda, &mut all).unwrap();
    let mut l1 = lambda.clone();
    l1[9..].iter_mut().for_each(|v| *v = 0.0);
    let mut l2 = lambda.clone();
    l2[..9].iter_mut().for_each(|v| *v = 0.0);
    b.hessian_values(&z, &l1, &mut first).unwrap();
    b.hessian_values(&z, &l2, &mut second).unwrap();
    let mut shared = 0;
    for n in 0..nnz {
        assert!((all[n] - first[n] - second[n]).abs() <= 1e-15 * all[n].abs().max(1e-3));
        if first[n] != 0.0 && second[n] != 0.0 {
            shared += 1;
        }
    }
    // Node 1: the α row of M(α)v (4 entries) and the vφ pairs of the group update (3).
    assert_eq!(shared, 7, "entries of node 1 that both steps contribute to");
}

#[test]
fn errors_name_step_and_variable() {
    let m = model();
    let b = BatchDynamics::new(m, Formulation::Explicit, 0.05, 4);
    let mut z = vec![0.0; b.n_vars()];
    let mut out = vec![0.0; b.n_constraints()];
    b.residuals(&z, &mut out).unwrap(); // upright at rest is an equilibrium
    assert!(out.iter().all(|v| *v == 0.0));
    z[11 * 2 + 7] = f64::NAN;
    let e = b.residuals(&z, &mut out).unwrap_err();
    assert_eq!(e.step(), Some(2));
    assert!(e.to_string().contains("node 2 vφ1"), "{e}");
    // A step without a real root names the step.
    let mut z = vec![0.0; b.n_vars()];
    z[11 * 3 + ALPHA] = 1.0;
    z[11 * 3 + VALPHA] = 300.0;
    let e = b.residuals(&z, &mut out).unwrap_err();
    assert!(
        matches!(e, StepError::NoRealRoot { step: Some(3), .. }),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("step 3:"), "{e}");
    // Non-finite multipliers are named too.
    let z = vec![0.0; b.n_vars()];
    let mut lambda = vec![0.0; b.n_constraints()];
    lambda[9 + 4] = f64::INFINITY; // step 1, row 4
    let mut hv = vec![0.0; b.hessian_structure().0.len()];
    let e = b.hessian_values(&z, &lambda, &mut hv).unwrap_err();
    assert!(
        e.to_string().contains("lambda[13]") && e.step() == Some(1),
        "{e}"
    );
    // Wrong lengths are errors, not panics.
    let mut short = vec![0.0; 3];
    assert!(matches!(
        b.residuals(&z, &mut short),
        Err(StepError::Length { what: "out", .. })
    ));
    assert!(matches!(
        b.jacobian_values(&z[1..], &mut short),
        Err(StepError::Length { what: "z", .. })
    ));
    // No steps: a single node, no constraints.
    let b0 = BatchDynamics::new(model(), Formulation::Implicit, 0.05, 0);
    assert_eq!((b0.n_vars(), b0.n_constraints()), (9, 0));
    assert!(b0.jacobian_structure().0.is_empty() && b0.hessian_structure().0.is_empty());
    b0.residuals(&[0.0; 9], &mut []).unwrap();
    // An invalid step size is reported by every evaluation.
    let bh = BatchDynamics::new(model(), Formulation::Explicit, -1.0, 2);
    let mut out = vec![0.0; 18];
    assert!(matches!(
        bh.residuals(&[0.0; 31], &mut out),
        Err(StepError::InvalidStepSize { .. })
    ));
}

#[test]
fn patterns_hold_no_structural_zeros() {
    for m in models() {
        patterns_hold_no_structural_zeros_for(m);
    }
}

fn patterns_hold_no_structural_zeros_for(m: Model) {
    // Every pattern entry is non-zero at a generic point: the patterns are minimal.
    let mut r = rng(14);
    for b in BOTH.into_iter().flat_map(|f| variants(&m, f, 0.05, 4)) {
        let f = b.formulation();
        let (z, lambda) = random_point(&b, &mut r);
        let mut jv = vec![0.0; b.jacobian_structure().0.len()];
        b.jacobian_values(&z, &mut jv).unwrap();
        let mut hv = vec![0.0; b.hessian_structure().0.len()];
        b.hessian_values(&z, &lambda, &mut hv).unwrap();
        let (jr, jc) = b.jacobian_structure();
        for (n, v) in jv.iter().enumerate() {
            assert!(
                *v != 0.0,
                "{f:?}: Jacobian entry ({}, {}) is zero",
                jr[n],
                jc[n]
            );
        }
        let (hr, hc) = b.hessian_structure();
        for (n, v) in hv.iter().enumerate() {
            assert!(
                *v != 0.0,
                "{f:?}: Hessian entry ({}, {}) is zero",
                hr[n],
                hc[n]
            );
        }
        eprintln!(
            "{f:?}, N = 4: {} Jacobian and {} Hessian entries",
            jv.len(),
            hv.len()
        );
    }
}

#[test]
fn combined_residuals_and_jacobian_agree_with_separate_calls() {
    for m in models() {
        combined_residuals_and_jacobian_agree_with_separate_calls_for(m);
    }
}

fn combined_residuals_and_jacobian_agree_with_separate_calls_for(m: Model) {
    let mut r = rng(15);
    for b in BOTH.into_iter().flat_map(|f| variants(&m, f, 0.05, 6)) {
        let f = b.formulation();
        let (z, _) = random_point(&b, &mut r);
        let nnz = b.jacobian_structure().0.len();
        let (mut out, mut vals) = (vec![0.0; b.n_constraints()], vec![0.0; nnz]);
        let (mut out2, mut vals2) = (vec![0.0; b.n_constraints()], vec![0.0; nnz]);
        b.residuals_and_jacobian_values(&z, &mut out, &mut vals)
            .unwrap();
        b.residuals(&z, &mut out2).unwrap();
        b.jacobian_values(&z, &mut vals2).unwrap();
        assert_eq!(vals, vals2, "{f:?}");
        for (a, c) in out.iter().zip(&out2) {
            // Same formulas; the jets divide as a·(1/b), hence rounding-level differences.
            assert!(
                (a - c).abs() <= 1e-14 * c.abs().max(1.0),
                "{f:?}: {a} vs {c}"
            );
        }
    }
}

#[test]
fn a_time_scale_stretches_every_step() {
    for m in models() {
        a_time_scale_stretches_every_step_for(m);
    }
}

fn a_time_scale_stretches_every_step_for(m: Model) {
    // Residuals at scale s equal the fixed-step residuals at step s·h, and the
    // scale's column holds the derivative along it (FD-checked above; here its meaning).
    let mut r = rng(16);
    for f in BOTH {
        let [fixed, scaled] = variants(&m, f, 0.05, 4);
        assert_eq!(scaled.n_vars(), fixed.n_vars() + 1);
        assert_eq!(scaled.time_scale_index(), Some(fixed.n_vars()));
        let (mut z, _) = random_point(&scaled, &mut r);
        let s = z[fixed.n_vars()];
        let stretched = BatchDynamics::new(m.clone(), f, 0.05 * s, 4);
        assert_eq!(scaled.step_length(&z), 0.05 * s);
        let (mut a, mut b) = (vec![0.0; 36], vec![0.0; 36]);
        scaled.residuals(&z, &mut a).unwrap();
        stretched.residuals(&z[..fixed.n_vars()], &mut b).unwrap();
        assert_eq!(a, b, "{f:?}");
        // A non-positive scale is an invalid step length, named as such.
        *z.last_mut().unwrap() = 0.0;
        assert!(matches!(
            scaled.residuals(&z, &mut a),
            Err(StepError::InvalidStepSize { .. })
        ));
        *z.last_mut().unwrap() = f64::NAN;
        let e = scaled.residuals(&z, &mut a).unwrap_err();
        assert!(e.to_string().contains("time scale"), "{e}");
    }
}

/// Step k of `b` alone: the multipliers of every other step's rows set to zero.
fn only_step(lambda: &[f64], k: usize) -> Vec<f64> {
    let mut l = vec![0.0; lambda.len()];
    l[9 * k..9 * k + 9].copy_from_slice(&lambda[9 * k..9 * k + 9]);
    l
}

#[test]
fn unequal_steps_are_steps_of_their_own_lengths() {
    for m in models() {
        unequal_steps_are_steps_of_their_own_lengths_for(m);
    }
}

fn unequal_steps_are_steps_of_their_own_lengths_for(m: Model) {
    // Step k with factor f_k is a step of f_k·h (f_k·s·h with a time scale):
    // its residuals are the single-step API's, and its Jacobian entries and
    // Hessian (the other steps' multipliers zero) those of an equal-step
    // batch of that length, itself checked against finite differences above.
    let mut r = rng(17);
    let factors = [0.2, 0.2, 1.0, 5.0];
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0);
    for f in BOTH {
        for (scaled, mut b) in variants(&m, f, 0.05, 4).into_iter().enumerate() {
            let (jac, hess) = (b.jacobian_structure(), b.hessian_structure());
            let (jac, hess) = (
                (jac.0.to_vec(), jac.1.to_vec()),
                (hess.0.to_vec(), hess.1.to_vec()),
            );
            b.set_step_factors(&factors).unwrap();
            assert_eq!(
                (b.jacobian_structure().0, b.jacobian_structure().1),
                (&jac.0[..], &jac.1[..])
            );
            assert_eq!(
                (b.hessian_structure().0, b.hessian_structure().1),
                (&hess.0[..], &hess.1[..])
            );
            let (z, lambda) = random_point(&b, &mut r);
            let s = b.time_scale_index().map_or(1.0, |i| z[i]);
            let mut out = vec![0.0; 36];
            b.residuals(&z, &mut out).unwrap();
            let mut jv = vec![0.0; jac.0.len()];
            b.jacobian_values(&z, &mut jv).unwrap();
            let per = jv.len() / 4;
            for (k, factor) in factors.iter().enumerate() {
                assert_eq!(b.step_factor(k), *factor);
                let h = 0.05 * s * factor;
                let x: State = z[11 * k..11 * k + 9].try_into().unwrap();
                let u: Control = z[11 * k + 9..11 * k + 11].try_into().unwrap();
                let xn: State = z[11 * k + 11..11 * k + 20].try_into().unwrap();
                let want: Vec<f64> = match f {
                    Formulation::Explicit => {
                        let next = m.explicit_step(h, &x, &u).unwrap();
                        (0..9).map(|i| xn[i] - next[i]).collect()
                    }
                    Formulation::Implicit => m.implicit_residual(h, &x, &u, &xn).to_vec(),
                };
                for (a, w) in out[9 * k..9 * k + 9].iter().zip(&want) {
                    assert!(near(*a, *w), "{f:?} step {k}: {a} vs {w}");
                }
                // A one-step batch of step k's length on step k's variables.
                let single = variants(&m, f, 0.05 * factor, 1)
                    .into_iter()
                    .nth(scaled)
                    .unwrap();
                let local = |g: usize| -> Option<usize> {
                    match b.time_scale_index() {
                        Some(sg) if g == sg => single.time_scale_index(),
                        _ => (11 * k..11 * k + 20).contains(&g).then(|| g - 11 * k),
                    }
                };
                let mut zk = z[11 * k..11 * k + 20].to_vec();
                zk.extend(b.time_scale_index().map(|i| z[i]));
                let mut jw = vec![0.0; single.jacobian_structure().0.len()];
                single.jacobian_values(&zk, &mut jw).unwrap();
                assert_eq!(jw.len(), per);
                for (a, w) in jv[per * k..per * (k + 1)].iter().zip(&jw) {
                    assert!(
                        near(*a, *w),
                        "{f:?} scaled {scaled} step {k}: Jacobian {a} vs {w}"
                    );
                }
                let mut hw = vec![0.0; single.hessian_structure().0.len()];
                single
                    .hessian_values(&zk, &lambda[9 * k..9 * k + 9], &mut hw)
                    .unwrap();
                let (sr, sc) = single.hessian_structure();
                let want: std::collections::HashMap<(usize, usize), f64> = sr
                    .iter()
                    .zip(sc)
                    .zip(&hw)
                    .map(|((&i, &j), &v)| ((i, j), v))
                    .collect();
                let mut hv = vec![0.0; hess.0.len()];
                b.hessian_values(&z, &only_step(&lambda, k), &mut hv)
                    .unwrap();
                for ((&i, &j), a) in hess.0.iter().zip(&hess.1).zip(&hv) {
                    let w = match (local(i), local(j)) {
                        (Some(i), Some(j)) => want.get(&(i, j)).copied().unwrap_or(0.0),
                        _ => 0.0,
                    };
                    assert!(
                        near(*a, w),
                        "{f:?} scaled {scaled} step {k}: H[{i},{j}] {a} vs {w}"
                    );
                }
            }
        }
        // A wrong number of factors is refused; a bad factor names its step.
        let [mut b, _] = variants(&m, f, 0.05, 4);
        assert!(b.set_step_factors(&[1.0; 3]).is_err());
        b.set_step_factors(&[1.0, 1.0, -1.0, 1.0]).unwrap();
        // A point of equal steps of h (the scaled variant's would be of s·h).
        let (z, _) = random_point(&BatchDynamics::new(m.clone(), f, 0.05, 4), &mut r);
        let z = &z[..b.n_vars()];
        let mut out = vec![0.0; 36];
        let e = b.residuals(z, &mut out).unwrap_err();
        assert!(
            matches!(e, StepError::InvalidStepSize { step: Some(2), .. }),
            "{e:?}"
        );
        // An empty slice restores equal steps.
        b.set_step_factors(&[]).unwrap();
        let mut plain = vec![0.0; 36];
        BatchDynamics::new(m.clone(), f, 0.05, 4)
            .residuals(z, &mut plain)
            .unwrap();
        b.residuals(z, &mut out).unwrap();
        assert_eq!(out, plain);
    }
}
