//! The solver against dense references (nalgebra's symmetric eigenvalue
//! decomposition for the inertia, its LU for the solution) on random sparse
//! symmetric indefinite matrices: general ones, and KKT matrices
//! `[H + δI, Jᵀ; J, −εI]` like IPOPT's.

use ipopt_kkt::{Inertia, KktSolver, LowerPattern, Refinement};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A symmetric matrix as a dense matrix plus its lower-triangle pattern and values.
struct Sample {
    dense: DMatrix<f64>,
    pattern: LowerPattern,
    values: Vec<f64>,
}

fn from_dense(dense: DMatrix<f64>, keep_diagonal: bool) -> Sample {
    let n = dense.nrows();
    let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in j..n {
            if dense[(i, j)] != 0.0 || (keep_diagonal && i == j) {
                row_idx.push(i);
                values.push(dense[(i, j)]);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let pattern = LowerPattern::new(n, col_ptr, row_idx).unwrap();
    Sample {
        dense,
        pattern,
        values,
    }
}

/// A random sparse symmetric matrix with about `per_row` off-diagonal entries per row.
fn random_symmetric(rng: &mut StdRng, n: usize, per_row: usize) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        a[(i, i)] = rng.gen_range(-2.0..2.0);
        for _ in 0..per_row / 2 {
            let j = rng.gen_range(0..n);
            if j != i {
                let v = rng.gen_range(-1.0..1.0);
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        }
    }
    a
}

/// `[H + δI, Jᵀ; J, −εI]` with an indefinite sparse `H` (n × n), a random
/// banded `J` (m × n, full row rank with probability one) and ε ≥ 0.
fn random_kkt(rng: &mut StdRng, n: usize, m: usize, delta: f64, epsilon: f64) -> DMatrix<f64> {
    let h = random_symmetric(rng, n, 3);
    let mut k = DMatrix::zeros(n + m, n + m);
    for i in 0..n {
        for j in 0..n {
            k[(i, j)] = h[(i, j)];
        }
        k[(i, i)] += delta;
    }
    for r in 0..m {
        let first = r * (n - 3) / m.max(1);
        for c in first..(first + 4).min(n) {
            let v = rng.gen_range(-3.0..3.0);
            k[(n + r, c)] = v;
            k[(c, n + r)] = v;
        }
        k[(n + r, n + r)] = -epsilon;
    }
    k
}

/// The inertia from the eigenvalues; `None` when an eigenvalue is too close
/// to zero for the count to be unambiguous.
fn reference_inertia(a: &DMatrix<f64>) -> Option<Inertia> {
    let eig = SymmetricEigen::new(a.clone());
    let scale = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if eig.eigenvalues.iter().any(|v| v.abs() < 1e-8 * scale) {
        return None;
    }
    Some(Inertia {
        positive: eig.eigenvalues.iter().filter(|v| **v > 0.0).count(),
        negative: eig.eigenvalues.iter().filter(|v| **v < 0.0).count(),
        zero: 0,
    })
}

/// Factorises, compares the inertia, solves two right-hand sides at once and
/// compares with LU; returns whether the reference was unambiguous.
/// ‖b − A x‖∞ / (max|aᵢⱼ| ‖x‖∞ + ‖b‖∞).
fn backward_error(a: &DMatrix<f64>, x: &DVector<f64>, b: &[f64]) -> f64 {
    let residual = (a * x - DVector::from_column_slice(b)).amax();
    residual / (a.amax() * x.amax() + b.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

fn check(sample: &Sample, rng: &mut StdRng, label: &str) -> bool {
    let Some(expected) = reference_inertia(&sample.dense) else {
        return false;
    };
    let n = sample.dense.nrows();
    let mut solver = KktSolver::analyse(sample.pattern.clone(), &sample.values).unwrap();
    let inertia = solver.factorize(&sample.values).unwrap();
    assert_eq!(
        inertia,
        expected,
        "{label}: inertia ({:?})",
        solver.statistics()
    );
    let b: Vec<f64> = (0..2 * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut x = b.clone();
    let report = solver.solve_in_place(&mut x).unwrap();
    let lu = sample.dense.clone().lu();
    for (c, chunk) in b.chunks(n).enumerate() {
        let reference = lu.solve(&DVector::from_column_slice(chunk)).unwrap();
        let got = DVector::from_column_slice(&x[c * n..(c + 1) * n]);
        let error = (&got - &reference).amax() / reference.amax().max(1.0);
        assert!(
            error < 1e-8,
            "{label}: rhs {c}: relative error {error:.2e} (report {report:?})"
        );
        // The solver refines until 1e-11 (IPOPT checks its own residuals against 1e-10).
        let error = backward_error(&sample.dense, &got, chunk);
        assert!(
            error <= 1e-11,
            "{label}: rhs {c}: backward error {error:.2e}"
        );
    }
    // Without refinement (as IPOPT calls it: it refines its full system
    // itself, against 1e-10): one pass through the threshold-pivoted factor
    // already meets the refined solve's bound on every matrix here (the
    // worst, kkt #31 with 51 constraints on 56 variables, 2.5e-13).
    let mut y = b.clone();
    let report = solver
        .solve_in_place_with(&mut y, Refinement::None)
        .unwrap();
    assert_eq!(report.backward_error, None, "{label}: no residual computed");
    for (c, chunk) in b.chunks(n).enumerate() {
        let got = DVector::from_column_slice(&y[c * n..(c + 1) * n]);
        let error = backward_error(&sample.dense, &got, chunk);
        assert!(
            error <= 1e-11,
            "{label}: rhs {c}: unrefined backward error {error:.2e}"
        );
    }
    true
}

#[test]
fn general_symmetric_indefinite_matrices_match_the_dense_reference() {
    let mut rng = StdRng::seed_from_u64(1);
    let mut checked = 0;
    for trial in 0..60 {
        let n = rng.gen_range(1..80);
        let per_row = rng.gen_range(0..8);
        let sample = from_dense(random_symmetric(&mut rng, n, per_row), true);
        checked += usize::from(check(
            &sample,
            &mut rng,
            &format!("general #{trial} (n = {n})"),
        ));
    }
    assert!(
        checked >= 50,
        "only {checked} of 60 matrices had an unambiguous reference"
    );
}

#[test]
fn kkt_matrices_match_the_dense_reference() {
    let mut rng = StdRng::seed_from_u64(2);
    let mut checked = 0;
    for trial in 0..60 {
        let n = rng.gen_range(4..60);
        let m = rng.gen_range(1..n);
        let delta = [0.0, 1e-4, 1.0][trial % 3];
        let epsilon = [0.0, 1e-8][trial % 2];
        let sample = from_dense(random_kkt(&mut rng, n, m, delta, epsilon), true);
        checked += usize::from(check(
            &sample,
            &mut rng,
            &format!("kkt #{trial} (n = {n}, m = {m})"),
        ));
    }
    assert!(
        checked >= 50,
        "only {checked} of 60 matrices had an unambiguous reference"
    );
}

#[test]
fn missing_diagonal_entries_count_as_zeros() {
    // The saddle point [[1, 1], [1, 0]] given without its (1, 1) entry.
    let pattern = LowerPattern::new(2, vec![0, 2, 2], vec![0, 1]).unwrap();
    let mut solver = KktSolver::analyse(pattern, &[1.0, 1.0]).unwrap();
    let inertia = solver.factorize(&[1.0, 1.0]).unwrap();
    assert_eq!(
        (inertia.positive, inertia.negative, inertia.zero),
        (1, 1, 0)
    );
    let mut b = [2.0, 1.0]; // x = (1, 1)
    solver.solve_in_place(&mut b).unwrap();
    assert!(
        (b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14,
        "{b:?}"
    );
}

#[test]
fn singular_matrices_report_zero_eigenvalues() {
    let mut rng = StdRng::seed_from_u64(3);
    // A KKT matrix whose last constraint repeats the first: rank-deficient J.
    let mut k = random_kkt(&mut rng, 12, 5, 1.0, 0.0);
    let n = 12;
    for c in 0..n {
        k[(n + 4, c)] = k[(n, c)];
        k[(c, n + 4)] = k[(c, n)];
    }
    let sample = from_dense(k, true);
    let mut solver = KktSolver::analyse(sample.pattern.clone(), &sample.values).unwrap();
    let inertia = solver.factorize(&sample.values).unwrap();
    assert!(
        inertia.zero >= 1,
        "a repeated constraint row must be seen as singular: {inertia:?}"
    );
    assert_eq!(inertia.positive + inertia.negative + inertia.zero, 17);

    // The zero matrix: every eigenvalue is zero.
    let zero = from_dense(DMatrix::zeros(4, 4), true);
    let mut solver = KktSolver::analyse(zero.pattern.clone(), &zero.values).unwrap();
    assert_eq!(solver.factorize(&zero.values).unwrap().zero, 4);

    // A zero Hessian block with fewer variables than constraints is singular.
    let mut k = DMatrix::zeros(3, 3);
    k[(2, 0)] = 1.0;
    k[(0, 2)] = 1.0;
    k[(2, 1)] = 2.0;
    k[(1, 2)] = 2.0; // [[0, 0, 1], [0, 0, 2], [1, 2, 0]]: rank 2
    let s = from_dense(k, true);
    let mut solver = KktSolver::analyse(s.pattern.clone(), &s.values).unwrap();
    let inertia = solver.factorize(&s.values).unwrap();
    assert_eq!(
        (inertia.positive, inertia.negative, inertia.zero),
        (1, 1, 1)
    );
}

#[test]
fn refactorising_with_new_values_reuses_the_analysis() {
    let mut rng = StdRng::seed_from_u64(4);
    let first = from_dense(random_kkt(&mut rng, 30, 12, 1.0, 0.0), true);
    let mut solver = KktSolver::analyse(first.pattern.clone(), &first.values).unwrap();
    for trial in 0..10 {
        // Same pattern, new numbers (as IPOPT changes Σ and δ between iterations).
        let values: Vec<f64> = first
            .values
            .iter()
            .map(|v| v * rng.gen_range(0.5..2.0))
            .collect();
        let mut dense = DMatrix::zeros(42, 42);
        let mut p = 0;
        for j in 0..42 {
            for i in j..42 {
                if first.dense[(i, j)] != 0.0 || i == j {
                    dense[(i, j)] = values[p];
                    dense[(j, i)] = values[p];
                    p += 1;
                }
            }
        }
        assert_eq!(p, first.pattern.nnz());
        let Some(expected) = reference_inertia(&dense) else {
            continue;
        };
        assert_eq!(
            solver.factorize(&values).unwrap(),
            expected,
            "refactorisation {trial}"
        );
        let b: Vec<f64> = (0..42).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        solver.solve_in_place(&mut x).unwrap();
        let residual =
            (&dense * DVector::from_column_slice(&x) - DVector::from_column_slice(&b)).amax();
        assert!(
            residual < 1e-10,
            "refactorisation {trial}: residual {residual:.2e}"
        );
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert!(
        LowerPattern::new(2, vec![0, 1], vec![0]).is_err(),
        "short column pointers"
    );
    assert!(
        LowerPattern::new(2, vec![1, 1, 1], vec![0]).is_err(),
        "first pointer not 0"
    );
    assert!(
        LowerPattern::new(2, vec![0, 1, 1], vec![1, 0]).is_err(),
        "count mismatch"
    );
    assert!(
        LowerPattern::new(2, vec![0, 2, 1], vec![0, 1]).is_err(),
        "decreasing pointers"
    );
    assert!(
        LowerPattern::new(2, vec![0, 1, 2], vec![0, 0]).is_err(),
        "above the diagonal"
    );
    assert!(
        LowerPattern::new(2, vec![0, 2, 2], vec![1, 0]).is_err(),
        "unsorted rows"
    );
    assert!(
        LowerPattern::new(2, vec![0, 1, 2], vec![0, 2]).is_err(),
        "row out of range"
    );
    let pattern = LowerPattern::new(2, vec![0, 2, 3], vec![0, 1, 1]).unwrap();
    assert!(
        KktSolver::analyse(pattern.clone(), &[1.0, 2.0]).is_err(),
        "too few values"
    );
    let mut solver = KktSolver::analyse(pattern, &[1.0, 0.5, 1.0]).unwrap();
    assert!(
        solver.solve_in_place(&mut [1.0, 1.0]).is_err(),
        "solve before factorisation"
    );
    assert!(
        solver.factorize(&[1.0, f64::NAN, 1.0]).is_err(),
        "NaN entry"
    );
    assert!(
        solver.inertia().is_none(),
        "a failed factorisation leaves none behind"
    );
    solver.factorize(&[1.0, 0.5, 1.0]).unwrap();
    assert!(
        solver.solve_in_place(&mut [1.0, 1.0, 1.0]).is_err(),
        "rhs length not a multiple of n"
    );
    assert!(
        solver.solve_in_place(&mut [1.0, f64::INFINITY]).is_err(),
        "infinite rhs"
    );
}

#[test]
fn matrices_with_zero_diagonals_need_and_get_two_by_two_pivots() {
    // Every diagonal entry zero: no 1×1 pivot is usable until fill arrives.
    let mut rng = StdRng::seed_from_u64(5);
    let mut checked = 0;
    for trial in 0..40 {
        let n = rng.gen_range(2..50);
        let mut a = random_symmetric(&mut rng, n, 4);
        for i in 0..n {
            a[(i, i)] = 0.0;
        }
        // A chain keeps the matrix irreducible, so most samples are nonsingular.
        for i in 1..n {
            let v = rng.gen_range(0.5..1.5);
            a[(i, i - 1)] = v;
            a[(i - 1, i)] = v;
        }
        let sample = from_dense(a, true);
        checked += usize::from(check(
            &sample,
            &mut rng,
            &format!("zero diagonal #{trial} (n = {n})"),
        ));
    }
    assert!(
        checked >= 20,
        "only {checked} of 40 matrices had an unambiguous reference"
    );
}

#[test]
fn interruptible_stops_factorisations_and_solves_without_losing_the_solver() {
    // A long chain of 2×2 saddle blocks: hundreds of supernodes, so the
    // factorisation polls the predicate several times.
    let blocks = 2000;
    let n = 2 * blocks;
    let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        row_idx.push(j);
        values.push(if j % 2 == 0 { 2.0 } else { 0.0 });
        if j + 1 < n {
            row_idx.push(j + 1);
            values.push(1.0);
        }
        col_ptr.push(row_idx.len());
    }
    let pattern = LowerPattern::new(n, col_ptr, row_idx).unwrap();
    let mut solver = KktSolver::analyse(pattern, &values).unwrap();
    let calls = std::cell::Cell::new(0);
    let stop = || {
        calls.set(calls.get() + 1);
        true
    };
    let result = ipopt_kkt::interruptible(&stop, || solver.factorize(&values));
    assert_eq!(result, Err(ipopt_kkt::KktError::Interrupted));
    assert_eq!(calls.get(), 1, "the first poll stops it");
    // Outside `interruptible` nothing polls: the same solver works.
    let inertia = solver.factorize(&values).unwrap();
    assert_eq!(inertia.positive + inertia.negative, n);
    let mut b = vec![1.0; n];
    let never = || false;
    ipopt_kkt::interruptible(&never, || solver.solve_in_place(&mut b)).unwrap();
    let mut b2 = vec![1.0; n];
    let always = || true;
    let stopped = ipopt_kkt::interruptible(&always, || solver.solve_in_place(&mut b2));
    assert_eq!(stopped, Err(ipopt_kkt::KktError::Interrupted));
}

/// The KKT matrix of a discrete-time optimal control problem, stage-wise
/// ordered like a transcription: per stage the state (nx), the control (nu),
/// then the initial-state rows `x_0 = x̄` and the dynamics rows
/// `x_{k+1} − A_k x_k − B_k u_k = 0`, with `A_k`'s
/// first row `(1, h, 0, …)` (a position integrating a rate, entries like
/// the ±1 of a transcription). The Hessian block is `hessian_diagonal` per
/// stage variable (state entries first).
fn optimal_control_kkt(
    rng: &mut StdRng,
    stages: usize,
    nx: usize,
    nu: usize,
    hessian_diagonal: &dyn Fn(usize) -> f64,
) -> DMatrix<f64> {
    let nz = nx + nu;
    let n_var = (stages + 1) * nz;
    let n = n_var + (stages + 1) * nx;
    let mut k = DMatrix::zeros(n, n);
    for r in 0..nx {
        k[(n_var + r, r)] = 1.0;
        k[(r, n_var + r)] = 1.0;
    }
    for stage in 0..=stages {
        for v in 0..nz {
            k[(stage * nz + v, stage * nz + v)] = hessian_diagonal(v);
        }
    }
    for stage in 0..stages {
        for r in 0..nx {
            let row = n_var + (stage + 1) * nx + r;
            let mut set = |col: usize, v: f64| {
                k[(row, col)] = v;
                k[(col, row)] = v;
            };
            set((stage + 1) * nz + r, 1.0);
            if r == 0 {
                set(stage * nz, -1.0);
                set(stage * nz + 1, -0.05);
            } else {
                for c in 0..nx {
                    if rng.gen_bool(0.5) || c == r {
                        set(stage * nz + c, rng.gen_range(-1.0..1.0));
                    }
                }
                for c in 0..nu {
                    set(stage * nz + nx + c, rng.gen_range(-1.0..1.0));
                }
            }
        }
    }
    k
}

/// IPOPT factorises first the least-squares multipliers' system (identity in
/// the Hessian block), then matrices whose Hessian block is zero on states
/// that enter the problem linearly. The ordering, guided by the first
/// matrix, pairs each dynamics row with a state; the supernodes must keep
/// every pair together, or the later matrices have zero pivots inside a
/// front and every factorisation has to delay them to the parent's front.
#[test]
fn an_ordering_from_the_first_kkt_matrix_serves_the_later_ones() {
    let mut rng = StdRng::seed_from_u64(7);
    for trial in 0..6 {
        let (stages, nx, nu) = (30 + 10 * trial, 4 + trial % 3, 1 + trial % 2);
        let first_matrix = optimal_control_kkt(&mut rng, stages, nx, nu, &|_| 1.0);
        let mut later_matrix = first_matrix.clone();
        let nz = nx + nu;
        for i in 0..(stages + 1) * nz {
            later_matrix[(i, i)] = if i % nz < nx { 0.0 } else { 0.1 };
        }
        let (first, later) = (
            from_dense(first_matrix, true),
            from_dense(later_matrix, true),
        );
        assert_eq!(first.pattern, later.pattern, "trial {trial}: same pattern");
        let mut solver = KktSolver::analyse(first.pattern.clone(), &first.values).unwrap();
        solver.factorize(&first.values).unwrap();
        let expected = reference_inertia(&later.dense);
        let inertia = solver.factorize(&later.values).unwrap();
        if let Some(expected) = expected {
            assert_eq!(inertia, expected, "trial {trial}: inertia");
        }
        assert_eq!(
            solver.delayed_pivots(),
            0,
            "trial {trial} ({stages} stages, nx {nx}, nu {nu}): pivots delayed"
        );
    }
}

/// [`optimal_control_kkt`] with inequalities in IPOPT's augmented form
/// (variables, slacks, equality rows, inequality rows): per stage one
/// inequality row `y_d` with the gradient of a squared distance on the
/// stage's first two states (entries of 2 to 4 in magnitude), its slack `s`
/// with `Σ_s` on the diagonal and −1 to `y_d`, and `−δ_d = 0` on `y_d`'s
/// diagonal.
fn inequality_kkt(
    rng: &mut StdRng,
    stages: usize,
    nx: usize,
    nu: usize,
    sigma: f64,
) -> DMatrix<f64> {
    let base = optimal_control_kkt(rng, stages, nx, nu, &|_| 1.0);
    let (nz, n_base) = (nx + nu, base.nrows());
    let n_var = (stages + 1) * nz;
    let m = stages + 1;
    let n = n_base + 2 * m;
    // Base rows keep their order, the slacks go after the variables.
    let place = |i: usize| if i < n_var { i } else { i + m };
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n_base {
        for j in 0..n_base {
            k[(place(i), place(j))] = base[(i, j)];
        }
    }
    for d in 0..m {
        let (slack, row) = (n_var + d, n_base + m + d);
        k[(slack, slack)] = sigma;
        k[(slack, row)] = -1.0;
        k[(row, slack)] = -1.0;
        for c in 0..2 {
            let v = rng.gen_range(2.0..4.0) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            k[(row, d * nz + c)] = v;
            k[(d * nz + c, row)] = v;
        }
    }
    k
}

/// IPOPT analyses its first matrix, where an inequality's `Σ_s = z/s` is
/// about 1; for an inactive inequality it falls to 1e-12 and below later.
/// The ordering must pair each slack with its inequality row even so: a
/// slack left single is a 1×1 pivot of 1e-12 against its −1 and fails the
/// threshold test, and was delayed to the parent front (about 700 delays
/// per factorisation on the paper task with 5 obstacles).
#[test]
fn slacks_are_paired_with_their_rows_whatever_their_first_diagonal() {
    let mut rng = StdRng::seed_from_u64(11);
    for trial in 0..6 {
        let (stages, nx, nu) = (30 + 10 * trial, 4 + trial % 3, 1 + trial % 2);
        let mut pair_rng = StdRng::seed_from_u64(100 + trial as u64);
        let first = from_dense(inequality_kkt(&mut pair_rng, stages, nx, nu, 1.0), true);
        let mut pair_rng = StdRng::seed_from_u64(100 + trial as u64);
        let sigma = 10f64.powf(-rng.gen_range(11.0..14.0));
        let later = from_dense(inequality_kkt(&mut pair_rng, stages, nx, nu, sigma), true);
        assert_eq!(first.pattern, later.pattern, "trial {trial}: same pattern");
        let mut solver = KktSolver::analyse(first.pattern.clone(), &first.values).unwrap();
        solver.factorize(&first.values).unwrap();
        let expected = reference_inertia(&later.dense).expect("an unambiguous inertia");
        let inertia = solver.factorize(&later.values).unwrap();
        assert_eq!(inertia, expected, "trial {trial}: inertia");
        assert_eq!(
            solver.delayed_pivots(),
            0,
            "trial {trial} ({stages} stages, nx {nx}, nu {nu}, Σ_s {sigma:.1e}): pivots delayed"
        );
        let n = later.dense.nrows();
        let b: Vec<f64> = (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        solver.solve_in_place(&mut x).unwrap();
        let residual =
            (&later.dense * DVector::from_column_slice(&x) - DVector::from_column_slice(&b)).amax();
        assert!(residual < 1e-9, "trial {trial}: residual {residual:.2e}");
    }
}

/// The kernels have AVX2+FMA versions and baseline ones, chosen at run time:
/// this runs every other test of this file again in a child process with
/// the baseline versions forced (`IPOPT_KKT_NO_SIMD`), so both are checked
/// against the dense references on any machine.
#[test]
fn the_baseline_kernels_pass_these_tests_too() {
    if std::env::var_os("IPOPT_KKT_NO_SIMD").is_some() {
        return; // already the child
    }
    let output = std::process::Command::new(std::env::current_exe().unwrap())
        .env("IPOPT_KKT_NO_SIMD", "1")
        .args([
            "--skip",
            "the_baseline_kernels_pass_these_tests_too",
            "--test-threads",
            "2",
        ])
        .output()
        .expect("the test binary runs again");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "with the baseline kernels:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("test result: ok") && !stdout.contains(" 0 passed"),
        "the child ran no tests:\n{stdout}"
    );
}

/// `[H, Jᵀ; J, 0]` whose Hessian block is a sum of rank-one terms `v vᵀ`
/// with entries ±1 on a few neighbouring variables: eliminating one of
/// those variables cancels another's pivot exactly, which leaves fronts
/// with a zero pivot and nonzeros below it. Such columns must be delayed to
/// the parent front (not reported as zero eigenvalues, not perturbed).
fn cancelling_kkt(rng: &mut StdRng, n: usize, m: usize) -> DMatrix<f64> {
    let mut k = DMatrix::zeros(n + m, n + m);
    for _ in 0..n {
        let first = rng.gen_range(0..n - 2);
        let v: Vec<(usize, f64)> = (first..first + 3)
            .map(|i| (i, if rng.gen_bool(0.5) { 1.0 } else { -1.0 }))
            .collect();
        let weight = if rng.gen_bool(0.7) { 1.0 } else { -1.0 };
        for &(i, a) in &v {
            for &(j, b) in &v {
                k[(i, j)] += weight * a * b;
            }
        }
    }
    for i in 0..n {
        if rng.gen_bool(0.3) {
            k[(i, i)] += rng.gen_range(0.5..2.0);
        }
    }
    for r in 0..m {
        let first = r * (n - 3) / m.max(1);
        for c in first..(first + 3).min(n) {
            if rng.gen_bool(0.7) {
                let v = if rng.gen_bool(0.5) { 1.0 } else { -2.0 };
                k[(n + r, c)] = v;
                k[(c, n + r)] = v;
            }
        }
    }
    k
}

#[test]
fn delayed_pivots_keep_the_inertia_and_the_solution_exact() {
    let mut rng = StdRng::seed_from_u64(11);
    let (mut checked, mut delayed) = (0, 0);
    for trial in 0..1000 {
        let (n, m) = (12 + trial % 40, 3 + trial % 9);
        let sample = from_dense(cancelling_kkt(&mut rng, n, m), true);
        let mut solver = KktSolver::analyse(sample.pattern.clone(), &sample.values).unwrap();
        solver.factorize(&sample.values).unwrap();
        let delays = solver.delayed_pivots();
        if check(
            &sample,
            &mut rng,
            &format!("trial {trial} ({delays} delayed)"),
        ) {
            checked += 1;
            delayed += usize::from(delays > 0);
        }
    }
    assert!(checked >= 100, "only {checked} unambiguous samples");
    assert!(
        delayed >= 10,
        "only {delayed} of {checked} samples delayed a pivot"
    );
}
