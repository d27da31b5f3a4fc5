//! The Riccati recursion against a dense solve of the same KKT system:
//! random stage-wise problems (sizes varying by stage, equality rows at
//! random stages and at the end), the step and every multiplier to 1e-8, and
//! the inertia the recursion reports against the dense matrix's eigenvalues.
#![allow(clippy::needless_range_loop)] // index loops mirror the stage blocks

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use wip_ocp::{KktError, LqProblem, LqSolution, Riccati, StageDims};

/// Random sizes: 2–7 stages, states 1–5, controls 1–3 (none at the end),
/// a few equality rows here and there.
fn random_dims(rng: &mut impl Rng) -> Vec<StageDims> {
    let k = rng.gen_range(2..8);
    let mut dims: Vec<StageDims> = (0..k)
        .map(|_| StageDims {
            nu: rng.gen_range(1..4),
            nx: rng.gen_range(1..6),
            n_eq: 0,
        })
        .collect();
    let last = k - 1;
    dims[last].nu = 0;
    // Equality rows: at most what the controls before them can meet.
    let mut budget = 0usize;
    for (i, d) in dims.iter_mut().enumerate() {
        let most = (budget.min(d.nx + d.nu)).min(2);
        d.n_eq = if i > 0 && rng.gen_bool(0.4) {
            rng.gen_range(0..=most)
        } else {
            0
        };
        budget = budget.saturating_sub(d.n_eq) + d.nu;
    }
    let most = budget.min(dims[last].nx);
    dims[last].n_eq = rng.gen_range(0..=most);
    dims
}

fn random_matrix(rng: &mut impl Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
}

/// A random problem; `convex`: every stage Hessian positive definite.
fn random_problem(rng: &mut impl Rng, dims: &[StageDims], convex: bool) -> LqProblem {
    let mut lq = LqProblem::zeros(dims);
    for s in &mut lq.stages {
        let n = s.dims.n();
        let m = random_matrix(rng, n, n);
        s.hessian = if convex {
            &m * m.transpose() + DMatrix::identity(n, n) * 0.1
        } else {
            (&m + m.transpose()) * 0.5
        };
        s.gradient = DVector::from_fn(n, |_, _| rng.gen_range(-1.0..1.0));
        let nx1 = s.nx_next();
        s.dynamics = random_matrix(rng, nx1, n);
        s.dynamics_offset = DVector::from_fn(nx1, |_, _| rng.gen_range(-1.0..1.0));
        s.equality = random_matrix(rng, s.dims.n_eq, n);
        s.equality_offset = DVector::from_fn(s.dims.n_eq, |_, _| rng.gen_range(-1.0..1.0));
    }
    lq
}

/// Offsets of each stage's free variables in the dense vector (x_0 is given).
struct Layout {
    /// (offset of u_k, offset of x_k or None for x_0).
    var: Vec<(usize, Option<usize>)>,
    n: usize,
    /// Offsets of stage k's dynamics rows and equality rows.
    dyn_row: Vec<usize>,
    eq_row: Vec<usize>,
    m: usize,
}

fn layout(dims: &[StageDims]) -> Layout {
    let mut var = Vec::new();
    let mut n = 0;
    for (k, d) in dims.iter().enumerate() {
        let u = n;
        n += d.nu;
        let x = if k == 0 {
            None
        } else {
            let o = n;
            n += d.nx;
            Some(o)
        };
        var.push((u, x));
    }
    let (mut dyn_row, mut eq_row, mut m) = (Vec::new(), Vec::new(), 0);
    for k in 0..dims.len() {
        dyn_row.push(m);
        if k + 1 < dims.len() {
            m += dims[k + 1].nx;
        }
        eq_row.push(m);
        m += dims[k].n_eq;
    }
    Layout {
        var,
        n,
        dyn_row,
        eq_row,
        m,
    }
}

/// The dense KKT matrix and right-hand side `[H Jᵀ; J 0] [w; y] = −[g; c]`.
fn dense_kkt(lq: &LqProblem, x0: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>, Layout) {
    let dims = lq.dims();
    let l = layout(&dims);
    let size = l.n + l.m;
    let mut kkt = DMatrix::zeros(size, size);
    let mut rhs = DVector::zeros(size);
    // Column j of stage k's w = (u, x): its dense index, or None for x_0 (given).
    let col = |k: usize, j: usize| -> Option<usize> {
        let d = dims[k];
        if j < d.nu {
            Some(l.var[k].0 + j)
        } else {
            l.var[k].1.map(|o| o + j - d.nu)
        }
    };
    let value_of_given = |k: usize, j: usize| -> f64 {
        let d = dims[k];
        if k == 0 && j >= d.nu {
            x0[j - d.nu]
        } else {
            0.0
        }
    };
    for (k, s) in lq.stages.iter().enumerate() {
        let n = s.dims.n();
        for i in 0..n {
            let Some(ci) = col(k, i) else { continue };
            rhs[ci] -= s.gradient[i];
            for j in 0..n {
                match col(k, j) {
                    Some(cj) => kkt[(ci, cj)] += s.hessian[(i, j)],
                    None => rhs[ci] -= s.hessian[(i, j)] * value_of_given(k, j),
                }
            }
        }
        let mut rows = |block: &DMatrix<f64>, offset: &DVector<f64>, row0: usize| {
            for r in 0..block.nrows() {
                let row = l.n + row0 + r;
                rhs[row] -= offset[r];
                for j in 0..n {
                    match col(k, j) {
                        Some(cj) => {
                            kkt[(row, cj)] += block[(r, j)];
                            kkt[(cj, row)] += block[(r, j)];
                        }
                        None => rhs[row] -= block[(r, j)] * value_of_given(k, j),
                    }
                }
            }
        };
        rows(&s.dynamics, &s.dynamics_offset, l.dyn_row[k]);
        rows(&s.equality, &s.equality_offset, l.eq_row[k]);
        if k + 1 < dims.len() {
            // − x_{k+1} in the dynamics rows.
            let xo = l.var[k + 1].1.unwrap();
            for r in 0..dims[k + 1].nx {
                let row = l.n + l.dyn_row[k] + r;
                kkt[(row, xo + r)] -= 1.0;
                kkt[(xo + r, row)] -= 1.0;
            }
        }
    }
    (kkt, rhs, l)
}

/// (positive, negative, zero) eigenvalues.
fn inertia(m: &DMatrix<f64>) -> (usize, usize, usize) {
    let eig = m.clone().symmetric_eigen().eigenvalues;
    let scale = eig.iter().fold(1.0f64, |a, e| a.max(e.abs()));
    let tol = 1e-10 * scale;
    (
        eig.iter().filter(|&&e| e > tol).count(),
        eig.iter().filter(|&&e| e < -tol).count(),
        eig.iter().filter(|&&e| e.abs() <= tol).count(),
    )
}

fn compare(sol: &LqSolution, dense: &DVector<f64>, l: &Layout, dims: &[StageDims]) -> f64 {
    let mut worst = 0.0f64;
    let mut diff = |a: f64, b: f64| worst = worst.max((a - b).abs() / (1.0 + b.abs()));
    for (k, d) in dims.iter().enumerate() {
        for j in 0..d.nu {
            diff(sol.u[k][j], dense[l.var[k].0 + j]);
        }
        if let Some(o) = l.var[k].1 {
            for j in 0..d.nx {
                diff(sol.x[k][j], dense[o + j]);
            }
        }
        if k + 1 < dims.len() {
            for r in 0..dims[k + 1].nx {
                diff(sol.dynamics[k][r], dense[l.n + l.dyn_row[k] + r]);
            }
        }
        for r in 0..d.n_eq {
            diff(sol.equality[k][r], dense[l.n + l.eq_row[k] + r]);
        }
    }
    worst
}

#[test]
fn convex_problems_match_the_dense_solve_step_and_multipliers() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(36);
    let mut solved = 0;
    for case in 0..400 {
        let dims = random_dims(&mut rng);
        let lq = random_problem(&mut rng, &dims, true);
        let x0 = DVector::from_fn(dims[0].nx, |_, _| rng.gen_range(-1.0..1.0));
        let (kkt, rhs, l) = dense_kkt(&lq, &x0);
        let (pos, neg, zero) = inertia(&kkt);
        let mut ric = Riccati::new(&dims);
        match ric.factor(&lq) {
            Ok(()) => {
                assert_eq!(
                    (pos, neg, zero),
                    (l.n, l.m, 0),
                    "case {case}: the recursion accepted a matrix of inertia {pos}/{neg}/{zero}"
                );
                let mut sol = LqSolution::zeros(&dims);
                ric.solve(&lq, &x0, &mut sol);
                let dense = kkt.clone().lu().solve(&rhs).unwrap();
                let worst = compare(&sol, &dense, &l, &dims);
                assert!(worst < 1e-8, "case {case} {dims:?}: differs by {worst:e}");
                solved += 1;
            }
            Err(KktError::RankDeficient { .. }) => {
                assert!(
                    zero > 0,
                    "case {case}: full rank ({pos}/{neg}/{zero}) called deficient"
                );
            }
            Err(e) => panic!("case {case}: {e} with a convex problem"),
        }
    }
    assert!(solved > 350, "only {solved} of 400 solved");
}

#[test]
fn the_recursion_reports_wrong_inertia_exactly_when_the_dense_matrix_has_it() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3636);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..400 {
        let dims = random_dims(&mut rng);
        let lq = random_problem(&mut rng, &dims, false);
        let x0 = DVector::from_fn(dims[0].nx, |_, _| rng.gen_range(-1.0..1.0));
        let (kkt, rhs, l) = dense_kkt(&lq, &x0);
        let (pos, neg, zero) = inertia(&kkt);
        let mut ric = Riccati::new(&dims);
        match ric.factor(&lq) {
            Ok(()) => {
                assert_eq!((pos, neg, zero), (l.n, l.m, 0), "case {case}");
                let mut sol = LqSolution::zeros(&dims);
                ric.solve(&lq, &x0, &mut sol);
                let dense = kkt.clone().lu().solve(&rhs).unwrap();
                let worst = compare(&sol, &dense, &l, &dims);
                assert!(worst < 1e-6, "case {case}: differs by {worst:e}");
                accepted += 1;
            }
            Err(KktError::NotPositiveDefinite { .. }) => {
                assert!(
                    zero > 0 || pos < l.n,
                    "case {case}: inertia {pos}/{neg}/{zero} is right, yet refused"
                );
                refused += 1;
            }
            Err(KktError::RankDeficient { .. }) => assert!(zero > 0 || neg < l.m, "case {case}"),
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    assert!(
        accepted > 20 && refused > 20,
        "{accepted} accepted, {refused} refused"
    );
}

#[test]
fn relaxed_equalities_match_the_dense_solve_with_the_minus_delta_block() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(99);
    for case in 0..200 {
        let dims = random_dims(&mut rng);
        let mut lq = random_problem(&mut rng, &dims, true);
        let delta = 10f64.powf(rng.gen_range(-6.0..0.0));
        lq.equality_regularisation = delta;
        let x0 = DVector::from_fn(dims[0].nx, |_, _| rng.gen_range(-1.0..1.0));
        let (mut kkt, rhs, l) = dense_kkt(&lq, &x0);
        for (k, d) in dims.iter().enumerate() {
            for r in 0..d.n_eq {
                let i = l.n + l.eq_row[k] + r;
                kkt[(i, i)] = -delta;
            }
        }
        let mut ric = Riccati::new(&dims);
        ric.factor(&lq)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let mut sol = LqSolution::zeros(&dims);
        ric.solve(&lq, &x0, &mut sol);
        let dense = kkt.lu().solve(&rhs).unwrap();
        let worst = compare(&sol, &dense, &l, &dims);
        assert!(
            worst < 1e-7,
            "case {case} δ {delta:e}: differs by {worst:e}"
        );
    }
}

#[test]
fn dependent_rows_are_refused_exactly_and_solved_relaxed() {
    // Two stages, one control: the goal fixes both states, which one control cannot do.
    let dims = [
        StageDims {
            nu: 1,
            nx: 2,
            n_eq: 0,
        },
        StageDims {
            nu: 0,
            nx: 2,
            n_eq: 2,
        },
    ];
    let mut lq = LqProblem::zeros(&dims);
    lq.stages[0].hessian = DMatrix::identity(3, 3);
    lq.stages[1].hessian = DMatrix::identity(2, 2);
    lq.stages[0].dynamics = DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    lq.stages[1].equality = DMatrix::identity(2, 2);
    lq.stages[1].equality_offset = DVector::from_vec(vec![-1.0, -1.0]);
    let mut ric = Riccati::new(&dims);
    assert_eq!(ric.factor(&lq), Err(KktError::RankDeficient { stage: 0 }));
    lq.equality_regularisation = 1e-8;
    assert_eq!(ric.factor(&lq), Ok(()));
}

#[test]
fn every_instruction_set_gives_the_same_bits() {
    // Only multiplies and adds in a fixed order: vector widths change nothing.
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for _ in 0..50 {
        let dims = random_dims(&mut rng);
        let lq = random_problem(&mut rng, &dims, true);
        let x0 = DVector::from_fn(dims[0].nx, |_, _| rng.gen_range(-1.0..1.0));
        let mut fast = Riccati::new(&dims);
        let mut base = Riccati::new(&dims);
        let (mut a, mut b) = (LqSolution::zeros(&dims), LqSolution::zeros(&dims));
        let fa = fast.factor(&lq);
        if fa.is_ok() {
            fast.solve(&lq, &x0, &mut a);
        }
        let fb = base.factor_and_solve_baseline(&lq, &x0, &mut b);
        assert_eq!(fa, fb);
        if fa.is_ok() {
            let bits = |s: &LqSolution| -> Vec<u64> {
                s.u.iter()
                    .chain(&s.x)
                    .chain(&s.dynamics)
                    .chain(&s.equality)
                    .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                    .collect()
            };
            assert_eq!(bits(&a), bits(&b));
        }
    }
}

#[test]
fn a_new_right_hand_side_resolves_as_a_fresh_factorisation() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut checked = 0;
    for case in 0..300 {
        let dims = random_dims(&mut rng);
        let mut lq = random_problem(&mut rng, &dims, true);
        if case % 3 == 0 {
            lq.equality_regularisation = 1e-3;
        }
        let x0 = DVector::from_fn(dims[0].nx, |_, _| rng.gen_range(-1.0..1.0));
        let mut ric = Riccati::new(&dims);
        if ric.factor(&lq).is_err() {
            continue;
        }
        // New vectors, the same matrices.
        for s in &mut lq.stages {
            s.gradient
                .iter_mut()
                .for_each(|v| *v = rng.gen_range(-1.0..1.0));
            s.dynamics_offset
                .iter_mut()
                .for_each(|v| *v = rng.gen_range(-1.0..1.0));
            s.equality_offset
                .iter_mut()
                .for_each(|v| *v = rng.gen_range(-1.0..1.0));
        }
        let mut resolved = LqSolution::zeros(&dims);
        ric.resolve(&lq, &x0, &mut resolved);
        let mut fresh_ric = Riccati::new(&dims);
        fresh_ric.factor(&lq).unwrap();
        let mut fresh = LqSolution::zeros(&dims);
        fresh_ric.solve(&lq, &x0, &mut fresh);
        let worst = resolved
            .u
            .iter()
            .zip(&fresh.u)
            .chain(resolved.x.iter().zip(&fresh.x))
            .chain(resolved.dynamics.iter().zip(&fresh.dynamics))
            .chain(resolved.equality.iter().zip(&fresh.equality))
            .map(|(a, b)| (a - b).amax() / (1.0 + b.amax()))
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "case {case} {dims:?}: differs by {worst:e}");
        checked += 1;
    }
    assert!(checked > 250, "{checked}");
}
