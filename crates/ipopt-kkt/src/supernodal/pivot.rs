//! Bunch–Kaufman pivoting inside a front: the choice of a 1×1 or 2×2 pivot,
//! the threshold test against the rows outside the block (a column that
//! fails it is delayed to the parent), the eliminations and the inertia count.

// Dense kernels index several arrays with the same counters.
#![allow(clippy::needless_range_loop)]

use super::dense::abs_max;
use crate::ldl::Inertia;

/// Bunch–Kaufman's α = (1 + √17) / 8, which bounds element growth.
pub(super) const ALPHA: f64 = 0.640_388_203_202_208;

/// Threshold partial pivoting against the rows outside a front's candidate
/// columns (delayed columns and pattern rows, which Bunch–Kaufman inside
/// the block does not see): a pivot is accepted only if no entry of `L` it
/// makes exceeds `1 / PIVOT_THRESHOLD`, else its column is delayed to the
/// parent's front. Measured on the example specs (4 solvable × 2 models × 2
/// initial guesses, the infeasible one × 4), against MUMPS:
/// - no test (delays for zero pivots only): the paper task from the
///   interpolated guess ends at the iteration limit (explicit) or at another
///   local optimum (implicit); the infeasible one (implicit) at the limit;
/// - 1e-8: the paper task (explicit, interpolated) at another local optimum;
/// - 1e-6: every run ends as with MUMPS (same status and optimum), with
///   about 10 % more instructions per factorisation than without the test;
/// - 1e-2 (MUMPS's and MA57's default): the same outcomes, iteration counts
///   closer to MUMPS's from the interpolated guess, but about 1400 delays and
///   twice the instructions per factorisation on the paper task.
pub(super) const PIVOT_THRESHOLD: f64 = 1e-6;

/// Counts one eigenvalue into `inertia`.
/// Without branches: the sign of each pivot is data, and a mispredicted
/// branch per pivot cost more than the counting.
#[inline(always)]
pub(super) fn count(inertia: &mut Inertia, lambda: f64, zero_tolerance: f64) {
    // A NaN fails both comparisons and counts as zero.
    let positive = usize::from(lambda > zero_tolerance);
    let negative = usize::from(lambda < -zero_tolerance);
    inertia.positive += positive;
    inertia.negative += negative;
    inertia.zero += 1 - positive - negative;
}

/// Swaps positions `k < p` of a front's fully summed block in its
/// column-major storage (lower triangle stored, `nrows` rows), rows below
/// the block included.
#[inline(always)]
pub(super) fn swap_symmetric(a: &mut [f64], nrows: usize, k: usize, p: usize) {
    let at = |i: usize, j: usize| j * nrows + i;
    for j in 0..k {
        a.swap(at(k, j), at(p, j));
    }
    a.swap(at(k, k), at(p, p));
    for i in k + 1..p {
        a.swap(at(i, k), at(p, i));
    }
    for i in p + 1..nrows {
        a.swap(at(i, k), at(i, p));
    }
}

/// Bunch–Kaufman's choice at column `k` of a front's fully summed block
/// (candidates among the block's columns `k..active` only).
pub(super) enum Pivot {
    /// Nothing usable is left in this column of the block.
    None,
    /// A 1×1 pivot, after swapping `k` with the given position.
    One(Option<usize>),
    /// A 2×2 pivot of `k` and `k + 1`, after swapping `k + 1` with the given position.
    Two(Option<usize>),
}

#[inline(always)]
pub(super) fn choose_pivot(
    a: &[f64],
    nrows: usize,
    active: usize,
    k: usize,
    zero_tolerance: f64,
) -> Pivot {
    let at = |i: usize, j: usize| j * nrows + i;
    let absakk = a[at(k, k)].abs();
    let (mut imax, mut colmax) = (k, 0.0f64);
    for i in k + 1..active {
        let v = a[at(i, k)].abs();
        if v > colmax {
            (imax, colmax) = (i, v);
        }
    }
    // As `absakk.max(colmax) <= zero_tolerance` (a NaN `absakk` defers to
    // `colmax`, which is never NaN), without `f64::max`'s NaN handling.
    if (absakk <= zero_tolerance || absakk.is_nan()) && colmax <= zero_tolerance {
        return Pivot::None;
    }
    if absakk >= ALPHA * colmax {
        return Pivot::One(None);
    }
    let mut rowmax = abs_max(&a[at(imax + 1, imax)..at(active, imax)]);
    for j in k..imax {
        let v = a[at(imax, j)].abs();
        if v > rowmax {
            rowmax = v;
        }
    }
    if absakk * rowmax >= ALPHA * colmax * colmax {
        Pivot::One(None)
    } else if a[at(imax, imax)].abs() >= ALPHA * rowmax {
        Pivot::One(Some(imax))
    } else {
        Pivot::Two((imax != k + 1).then_some(imax))
    }
}

/// Eliminates the 1×1 pivot at `k`: trailing update of the front's fully
/// summed columns `k+1..nc` (rows below carried along), then `L`'s column.
#[inline(always)]
pub(super) fn eliminate_one(a: &mut [f64], nrows: usize, nc: usize, k: usize) {
    let at = |i: usize, j: usize| j * nrows + i;
    let inv = 1.0 / a[at(k, k)];
    for j in k + 1..nc {
        let t = a[at(j, k)];
        if t != 0.0 {
            let f = t * inv;
            let (left, right) = a.split_at_mut(at(0, j));
            let col_k = &left[at(0, k)..at(0, k) + nrows];
            let col_j = &mut right[..nrows];
            for i in j..nrows {
                col_j[i] -= col_k[i] * f;
            }
        }
    }
    for i in k + 1..nrows {
        a[at(i, k)] *= inv;
    }
}

/// Eliminates the 2×2 pivot at `k, k+1` (its off-diagonal goes to `offdiag`,
/// `L`'s entry inside the block becomes 0).
#[inline(always)]
pub(super) fn eliminate_two(a: &mut [f64], nrows: usize, nc: usize, k: usize, offdiag: &mut f64) {
    let at = |i: usize, j: usize| j * nrows + i;
    let (p, q, r) = (a[at(k, k)], a[at(k + 1, k)], a[at(k + 1, k + 1)]);
    let det = p * r - q * q;
    let (i11, i12, i22) = (r / det, -q / det, p / det);
    *offdiag = q;
    a[at(k + 1, k)] = 0.0;
    for j in k + 2..nc {
        let (w1, w2) = (a[at(j, k)], a[at(j, k + 1)]);
        let (f1, f2) = (w1 * i11 + w2 * i12, w1 * i12 + w2 * i22);
        if f1 != 0.0 || f2 != 0.0 {
            let (left, right) = a.split_at_mut(at(0, j));
            let col_k = &left[at(0, k)..at(0, k) + nrows];
            let col_k1 = &left[at(0, k + 1)..at(0, k + 1) + nrows];
            let col_j = &mut right[..nrows];
            for i in j..nrows {
                col_j[i] -= col_k[i] * f1 + col_k1[i] * f2;
            }
        }
    }
    for i in k + 2..nrows {
        let (w1, w2) = (a[at(i, k)], a[at(i, k + 1)]);
        a[at(i, k)] = w1 * i11 + w2 * i12;
        a[at(i, k + 1)] = w1 * i12 + w2 * i22;
    }
}

/// Factorises a front in place: Bunch–Kaufman on its `nc` fully summed
/// columns, the rows below carried along. A column with nothing usable left
/// in the block but nonzeros in the rows below it is delayed: moved behind
/// the columns still to be tried, updated by every later pivot, and left
/// for the parent's front, where those rows are fully summed (a root front
/// has no rows below, so nothing is delayed past it). Returns how many
/// columns were eliminated (they come first); `cols` (the front's column
/// indices) and `offdiag` follow the pivoting. Counts each pivot's
/// eigenvalues into `inertia` (a column with nothing anywhere is a zero).
#[inline(always)]
pub(super) fn factor_front(
    a: &mut [f64],
    nrows: usize,
    nc: usize,
    offdiag: &mut [f64],
    cols: &mut [usize],
    inertia: &mut Inertia,
    zero_tolerance: f64,
) -> usize {
    let at = |i: usize, j: usize| j * nrows + i;
    offdiag.fill(0.0);
    let mut active = nc;
    let mut k = 0;
    while k < active {
        let mut choice = choose_pivot(a, nrows, active, k, zero_tolerance);
        if !stable_enough(a, nrows, active, k, &choice) {
            choice = Pivot::None;
        }
        match choice {
            Pivot::None => {
                // Only the rows below the front's fully summed block can
                // offer a pivot later (in the parent's front).
                if nc < nrows && abs_max(&a[at(nc, k)..at(nrows, k)]) > zero_tolerance {
                    active -= 1;
                    if k != active {
                        swap_symmetric(a, nrows, k, active);
                        cols.swap(k, active);
                    }
                } else {
                    // Zero to rounding in every row: a zero eigenvalue. Keep
                    // going with L's column zeroed, so the count of the
                    // remaining pivots stays meaningful.
                    count(inertia, 0.0, zero_tolerance);
                    for i in k + 1..nrows {
                        a[at(i, k)] = 0.0;
                    }
                    k += 1;
                }
            }
            Pivot::One(swap) => {
                if let Some(p) = swap {
                    swap_symmetric(a, nrows, k, p);
                    cols.swap(k, p);
                }
                count(inertia, a[at(k, k)], zero_tolerance);
                eliminate_one(a, nrows, nc, k);
                k += 1;
            }
            Pivot::Two(swap) => {
                if let Some(p) = swap {
                    swap_symmetric(a, nrows, k + 1, p);
                    cols.swap(k + 1, p);
                }
                let (p, q, r) = (a[at(k, k)], a[at(k + 1, k)], a[at(k + 1, k + 1)]);
                // No overflow to fear in the scaled matrix: a plain square root, not hypot.
                let (mean, radius) = (0.5 * (p + r), (0.25 * (p - r) * (p - r) + q * q).sqrt());
                count(inertia, mean + radius, zero_tolerance);
                count(inertia, mean - radius, zero_tolerance);
                eliminate_two(a, nrows, nc, k, &mut offdiag[k]);
                k += 2;
            }
        }
    }
    active
}

/// Whether Bunch–Kaufman's `choice` at column `k` also passes the threshold
/// test against the rows from `active` down (see [`PIVOT_THRESHOLD`]). A
/// front without rows below (a root) accepts every pivot.
#[inline(always)]
pub(super) fn stable_enough(
    a: &[f64],
    nrows: usize,
    active: usize,
    k: usize,
    choice: &Pivot,
) -> bool {
    let at = |i: usize, j: usize| j * nrows + i;
    let outside_max = |col: usize| abs_max(&a[at(active, col)..at(nrows, col)]);
    match *choice {
        Pivot::None => true,
        Pivot::One(swap) => {
            let p = swap.unwrap_or(k);
            // Column p's rows outside the block (p's column is stored from
            // its diagonal down; rows ≥ active are all below it).
            a[at(p, p)].abs() >= PIVOT_THRESHOLD * outside_max(p)
        }
        Pivot::Two(swap) => {
            let p = swap.unwrap_or(k + 1);
            let (d11, d21, d22) = (a[at(k, k)], a[at(p, k)], a[at(p, p)]);
            let det = (d11 * d22 - d21 * d21).abs();
            let (m1, m2) = (outside_max(k), outside_max(p));
            // |P⁻¹| (m1, m2)ᵀ ≤ 1/u, componentwise (MA57's test).
            (d22.abs() * m1 + d21.abs() * m2) * PIVOT_THRESHOLD <= det
                && (d21.abs() * m1 + d11.abs() * m2) * PIVOT_THRESHOLD <= det
        }
    }
}
