//! The built-in KKT solver on arbitrary sparse symmetric matrices: analysis,
//! factorisation and a solve must never panic, the inertia must count every
//! eigenvalue, and a nonsingular result must solve its system. The matrix is
//! read from the bytes: its order, then (row, column, value) triples.
#![no_main]

use ipopt_kkt::{KktSolver, LowerPattern};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&order, rest)) = data.split_first() else { return };
    let n = 1 + (order as usize % 48);
    let mut entries: Vec<(usize, usize, f64)> = rest
        .chunks_exact(4)
        .map(|c| {
            let (i, j) = (c[0] as usize % n, c[1] as usize % n);
            let raw = i16::from_le_bytes([c[2], c[3]]);
            // Magnitudes over many orders, zeros included: IPOPT's KKT range.
            let value = if raw == 0 { 0.0 } else { raw.signum() as f64 * 10f64.powi((raw.abs() % 25) as i32 - 12) };
            (i.max(j), i.min(j), value)
        })
        .collect();
    entries.sort_by_key(|&(i, j, _)| (j, i));
    entries.dedup_by_key(|e| (e.1, e.0));
    let mut col_ptr = vec![0usize; n + 1];
    for &(_, j, _) in &entries {
        col_ptr[j + 1] += 1;
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let row_idx: Vec<usize> = entries.iter().map(|e| e.0).collect();
    let values: Vec<f64> = entries.iter().map(|e| e.2).collect();
    let pattern = LowerPattern::new(n, col_ptr, row_idx).expect("a well-formed pattern");
    let mut solver = KktSolver::analyse(pattern.clone(), &values).expect("analysis of finite values");
    let inertia = solver.factorize(&values).expect("factorisation of finite values");
    assert_eq!(inertia.positive + inertia.negative + inertia.zero, n, "{inertia:?}");
    let mut b: Vec<f64> = (0..n).map(|i| (i as f64 + 1.0).sin()).collect();
    let rhs = b.clone();
    let report = solver.solve_in_place(&mut b).expect("solve of a finite right-hand side");
    if inertia.zero == 0 && report.backward_error.is_some_and(|e| e <= 1e-11) {
        let mut ax = vec![0.0; n];
        pattern.symmetric_matvec(&values, &b, &mut ax);
        let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs())) * b.iter().fold(0.0f64, |m, v| m.max(v.abs()))
            + rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let residual = ax.iter().zip(&rhs).fold(0.0f64, |m, (a, r)| m.max((a - r).abs()));
        assert!(!(residual > 1e-9 * scale), "reported backward error {:e} but residual {residual:e} (scale {scale:e})", report.backward_error.unwrap_or(f64::NAN));
    }
});
