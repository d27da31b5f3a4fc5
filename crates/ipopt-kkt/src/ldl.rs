//! Sparse symmetric indefinite factorisation `P S A S Pᵀ = L B Lᵀ` with its
//! inertia: faer's fill-reducing ordering and supernodal structure, our own
//! numeric kernel ([`crate::supernodal`]).
//!
//! - **Analysis** ([`KktSolver::analyse`]): checks the pattern, computes a
//!   fill-reducing ordering (AMD on zero-diagonal rows matched with
//!   neighbours) and the supernodal structure, which never separates a
//!   matched pair. Done once per
//!   pattern; IPOPT's KKT pattern never changes during a solve.
//! - **Factorisation** ([`KktSolver::factorize`]): scales the matrix
//!   symmetrically (every row's largest entry becomes 1, which leaves the
//!   inertia unchanged by Sylvester's law and makes one pivot tolerance fit all
//!   rows), factorises with Bunch–Kaufman pivoting inside each supernode, and
//!   counts positive, negative and zero eigenvalues from the 1×1 and 2×2 blocks
//!   of `B`.
//! - **Solve** ([`KktSolver::solve_in_place`]): forward/back substitution
//!   plus a few steps of iterative refinement against the unscaled matrix.
//!
//! A pivot that is zero to rounding, or too small against the rows outside
//! its front, is delayed to the parent front; one left zero at the root is
//! reported as a zero eigenvalue, never perturbed, so a caller that needs
//! exact inertia (IPOPT) sees a singular matrix as singular.

// Index loops over compressed columns read clearer than iterator chains here.
#![allow(clippy::needless_range_loop)]

use crate::supernodal::{Factor, Structure};
use crate::KktError;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
use faer::sparse::SymbolicSparseColMatRef;
use faer::Side;

/// A pivot (or eigenvalue of a 2×2 pivot block) of the scaled matrix whose
/// magnitude is at most this is counted as zero (or, with nonzeros in rows
/// outside its front, delayed to the parent front). The scaled matrix has
/// entries of magnitude ≤ 1 with a 1 in every row, so this is about two
/// roundings of a unit entry: only cancellation to rounding counts. Chosen
/// by measurement against MUMPS (the example specs and the `ipopt` crate's
/// infeasible problem): at 3e-16 or less the infeasible problem is not
/// detected (IPOPT iterates to max_iter on its rank-deficient restoration
/// matrices); at 1e-15 or more matrices that MUMPS factorises are reported
/// singular.
pub const ZERO_PIVOT_TOLERANCE: f64 = 5e-16;

/// Iterative refinement runs until the backward error
/// ‖b − A x‖∞ / (max|aᵢⱼ| ‖x‖∞ + ‖b‖∞) is at most this. IPOPT checks its own
/// residuals against 1e-10 and refines the full system itself; refining ours
/// to 1e-15 cost a refinement step on most solves at N = 2560 (77 of 79) for
/// no change in the iterations.
const REFINEMENT_TOLERANCE: f64 = 1e-11;

/// At most this many refinement steps per right-hand side.
const MAX_REFINEMENT_STEPS: usize = 3;

/// How many eigenvalues of the factorised matrix are positive, negative and zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Positive eigenvalues.
    pub positive: usize,
    /// Negative eigenvalues.
    pub negative: usize,
    /// Eigenvalues that are zero to rounding (see [`ZERO_PIVOT_TOLERANCE`]).
    pub zero: usize,
}

/// The pattern of a symmetric matrix of order `n` given by its lower triangle
/// in compressed columns (equivalently: its upper triangle in compressed rows),
/// 0-based, with strictly increasing row indices in each column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LowerPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl LowerPattern {
    /// Checks and takes a pattern: `col_ptr` has `n + 1` non-decreasing
    /// entries starting at 0, and column `j` lists rows in `j..n`, strictly
    /// increasing. The diagonal may be absent (it is then zero).
    pub fn new(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<Self, KktError> {
        if col_ptr.len() != n + 1 {
            return Err(KktError::Pattern(format!(
                "{} column pointers for order {n} (expected {})",
                col_ptr.len(),
                n + 1
            )));
        }
        if col_ptr[0] != 0 {
            return Err(KktError::Pattern(format!(
                "the first column pointer is {} (expected 0)",
                col_ptr[0]
            )));
        }
        if col_ptr[n] != row_idx.len() {
            return Err(KktError::Pattern(format!(
                "the last column pointer is {} but there are {} row indices",
                col_ptr[n],
                row_idx.len()
            )));
        }
        for j in 0..n {
            let (start, end) = (col_ptr[j], col_ptr[j + 1]);
            if end < start {
                return Err(KktError::Pattern(format!(
                    "column pointers decrease at column {j} ({start} > {end})"
                )));
            }
            let mut previous: Option<usize> = None;
            for &i in &row_idx[start..end] {
                if i < j || i >= n {
                    return Err(KktError::Pattern(format!(
                        "entry ({i}, {j}) is outside the lower triangle of order {n}"
                    )));
                }
                if previous.is_some_and(|p| p >= i) {
                    return Err(KktError::Pattern(format!(
                        "row indices of column {j} are not strictly increasing at row {i}"
                    )));
                }
                previous = Some(i);
            }
        }
        Ok(LowerPattern {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// The order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Whether this is the pattern of the 1-based compressed arrays `ia`
    /// (`n + 1` column starts) and `ja` (row indices), as IPOPT passes them.
    pub(crate) fn matches_one_based(
        &self,
        ia: &[std::os::raw::c_int],
        ja: &[std::os::raw::c_int],
    ) -> bool {
        let one_based = |a: &[usize], b: &[std::os::raw::c_int]| {
            a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| x as i64 + 1 == i64::from(y))
        };
        one_based(&self.col_ptr, ia) && one_based(&self.row_idx, ja)
    }

    /// The number of stored entries (lower triangle with diagonal).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The column pointers and row indices.
    pub fn arrays(&self) -> (&[usize], &[usize]) {
        (&self.col_ptr, &self.row_idx)
    }

    /// `y = A x` for the symmetric matrix with these lower-triangle `values`.
    pub fn symmetric_matvec(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for j in 0..self.n {
            let (mut start, end) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let xj = x[j];
            // Rows increase from the diagonal, which comes first if stored;
            // column j's dot product accumulates in a register (no branch
            // per entry, no store to y[j] per entry: 25 % of a solve was here).
            let mut dot = 0.0;
            if start < end && self.row_idx[start] == j {
                dot = values[start] * xj;
                start += 1;
            }
            for (&i, &a) in self.row_idx[start..end].iter().zip(&values[start..end]) {
                y[i] += a * xj;
                dot += a * x[i];
            }
            y[j] += dot;
        }
    }

    /// The symmetric scaling `S` that makes every row's largest entry of
    /// `S A S` equal to 1: `s_i = 1/√(max_j |a_ij|)` (1 for an empty row).
    pub(crate) fn symmetric_scaling(&self, values: &[f64]) -> Vec<f64> {
        let mut scale = Vec::new();
        self.symmetric_scaling_into(values, &mut scale);
        scale
    }

    /// [`LowerPattern::symmetric_scaling`] into `scale`'s storage.
    fn symmetric_scaling_into(&self, values: &[f64], scale: &mut Vec<f64>) {
        self.row_maxima(values, scale);
        for m in scale.iter_mut() {
            *m = if *m > 0.0 { 1.0 / m.sqrt() } else { 1.0 };
        }
    }

    /// The largest magnitude in each row of the full symmetric matrix, into `max`.
    fn row_maxima(&self, values: &[f64], max: &mut Vec<f64>) {
        max.clear();
        max.resize(self.n, 0.0);
        // Selects, as in the factorisation's scaling (values are finite here).
        for j in 0..self.n {
            let mut column_max = max[j];
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let (i, a) = (self.row_idx[p], values[p].abs());
                let m = max[i];
                max[i] = if a > m { a } else { m };
                column_max = if a > column_max { a } else { column_max };
            }
            max[j] = if max[j] > column_max {
                max[j]
            } else {
                column_max
            };
        }
    }
}

/// The symbolic analysis of one pattern: ordering and supernodes. Reused for
/// every matrix with that pattern.
#[derive(Debug)]
pub(crate) struct Analysis {
    pub(crate) pattern: LowerPattern,
    /// `order[k]` is the original row eliminated `k`-th.
    order: Vec<usize>,
    structure: Structure,
}

/// How much faer may merge supernodes (its `relax` thresholds: up to so
/// many columns, so large a share of explicit zeros): its defaults.
const RELAX: &[(usize, f64)] = &[(4, 1.0), (16, 0.8), (48, 0.1), (usize::MAX, 0.05)];

/// The matched AMD ordering and faer's supernodal structure for it:
/// `(order, inverse, structure)`.
fn supernodal_structure(
    pattern: &LowerPattern,
    values: &[f64],
) -> Result<(Vec<usize>, Vec<usize>, Structure), KktError> {
    // The order fits `u32` (checked by the ordering).
    let matched = crate::ordering::matched_amd(pattern, values)?;
    if u32::try_from(pattern.nnz()).is_err() {
        return Err(KktError::Pattern(format!(
            "{} entries are over the solver's limit of {}",
            pattern.nnz(),
            u32::MAX
        )));
    }
    // faer's symbolic analysis in `u32` indices: half the bytes of `usize`
    // for what it builds and walks (at N = 10240 the analysis took 251 and
    // 255 ms of CPU instead of 289 and 294 ms in alternating runs, the
    // structure unchanged).
    let order: Vec<u32> = matched.order.iter().map(|&i| i as u32).collect();
    let mut inverse = vec![0u32; order.len()];
    for (k, &i) in order.iter().enumerate() {
        inverse[i as usize] = k as u32;
    }
    let col_ptr: Vec<u32> = pattern.col_ptr.iter().map(|&p| p as u32).collect();
    let row_idx: Vec<u32> = pattern.row_idx.iter().map(|&i| i as u32).collect();
    let lower =
        SymbolicSparseColMatRef::new_checked(pattern.n, pattern.n, &col_ptr, None, &row_idx);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        supernodal_params: SymbolicSupernodalParams { relax: Some(RELAX) },
        ..Default::default()
    };
    // faer allocates what it builds fallibly: its failure is an error here.
    let symbolic = crate::huge_pages::fallible(|| {
        factorize_symbolic_cholesky(
            lower,
            Side::Lower,
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(
                &order,
                &inverse,
                order.len(),
            )),
            params,
        )
    })
    .map_err(|e| KktError::OutOfMemory(format!("symbolic analysis: {e:?}")))?;
    let SymbolicCholeskyRaw::Supernodal(supernodal) = symbolic.raw() else {
        return Err(KktError::Internal(
            "faer chose a simplicial structure although supernodal was forced".into(),
        ));
    };
    // faer may refine the ordering (postorder); its permutation is the one in force.
    let (order, inverse) = match symbolic.perm() {
        Some(perm) => (perm.arrays().0, perm.arrays().1),
        None => (&order[..], &inverse[..]),
    };
    let widen = |v: &[u32]| v.iter().map(|&i| i as usize).collect::<Vec<usize>>();
    let (order, inverse) = (widen(order), widen(inverse));
    // A matched pair is a 2×2 pivot only if one supernode holds both rows.
    let joined_with_next: Vec<bool> = (0..order.len())
        .map(|k| {
            let mate = matched.mate[order[k]];
            mate != crate::ordering::NONE && inverse[mate] == k + 1
        })
        .collect();
    let structure = Structure::new(supernodal, &joined_with_next);
    Ok((order, inverse, structure))
}

impl Analysis {
    /// Orders the matrix and computes its supernodal structure.
    fn new(pattern: LowerPattern, values: &[f64]) -> Result<Self, KktError> {
        check_values(&pattern, values)?;
        let (order, inverse, mut structure) = supernodal_structure(&pattern, values)?;
        structure.assemble_from(&pattern.col_ptr, &pattern.row_idx, &inverse)?;
        Ok(Analysis {
            pattern,
            order,
            structure,
        })
    }

    /// Factorises the matrix with this pattern and lower-triangle `values`.
    /// Factorises `values`, reusing `buffers` (a previous factorisation's
    /// storage and the W scratch), which saves fresh pages on every call.
    fn factorize(
        &self,
        values: &[f64],
        buffers: &mut Buffers,
        keep_values: bool,
    ) -> Result<Numeric, KktError> {
        let pattern = &self.pattern;
        let (n, col_ptr, row_idx) = (pattern.n, &pattern.col_ptr, &pattern.row_idx);
        if values.len() != pattern.nnz() {
            // The error message.
            check_values(pattern, values)?;
        }
        // Two passes over the entries, not five (check, row maxima, norm,
        // scaled copy, copy): at large orders each pass streams megabytes.
        // 1. Row maxima, and whether every entry is finite (NaN fails too).
        let mut scale = std::mem::take(&mut buffers.scale);
        scale.clear();
        scale.resize(n, 0.0);
        let mut finite = true;
        for j in 0..n {
            // Selects, not branches (whether an entry raises a maximum is
            // data, not a pattern the predictor learns); column j's own
            // maximum in a register.
            let mut column_max = scale[j];
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (i, a) = (row_idx[p], values[p].abs());
                finite &= a < f64::INFINITY;
                let m = scale[i];
                scale[i] = if a > m { a } else { m };
                column_max = if a > column_max { a } else { column_max };
            }
            // Column j's entries include its diagonal (row j), written above.
            scale[j] = if scale[j] > column_max {
                scale[j]
            } else {
                column_max
            };
        }
        if !finite {
            check_values(pattern, values)?;
        }
        let max_entry = norm_inf(&scale);
        for m in scale.iter_mut() {
            *m = if *m > 0.0 { 1.0 / m.sqrt() } else { 1.0 };
        }
        // 2. The scaled entries for the kernel, and the entries for the solves' residuals.
        buffers.scaled.resize(values.len(), 0.0);
        for j in 0..n {
            let sj = scale[j];
            for p in col_ptr[j]..col_ptr[j + 1] {
                buffers.scaled[p] = values[p] * scale[row_idx[p]] * sj;
            }
        }
        // Without `keep_values` nothing will refine against them (see
        // `KktSolver::factorize_for_unrefined_solves`).
        let mut copy = std::mem::take(&mut buffers.values);
        copy.clear();
        if keep_values {
            copy.extend_from_slice(values);
        }
        let factor = self.structure.factorize(
            std::mem::take(&mut buffers.factor),
            &buffers.scaled,
            &mut buffers.w,
            ZERO_PIVOT_TOLERANCE,
        )?;
        Ok(Numeric {
            values: copy,
            max_entry,
            scale,
            factor,
        })
    }
}

/// The values fit the pattern and are finite.
fn check_values(pattern: &LowerPattern, values: &[f64]) -> Result<(), KktError> {
    if values.len() != pattern.nnz() {
        return Err(KktError::Values(format!(
            "{} values for {} entries",
            values.len(),
            pattern.nnz()
        )));
    }
    if let Some(p) = values.iter().position(|v| !v.is_finite()) {
        let column = pattern.col_ptr.partition_point(|&c| c <= p) - 1;
        return Err(KktError::Values(format!(
            "entry ({}, {column}) is {}",
            pattern.row_idx[p], values[p]
        )));
    }
    Ok(())
}

/// A numeric factorisation of a matrix with the analysed pattern.
#[derive(Debug)]
struct Numeric {
    values: Vec<f64>,
    /// max |aᵢⱼ|, for the backward error of every solve.
    max_entry: f64,
    scale: Vec<f64>,
    factor: Factor,
}

/// The shape of an analysis ([`KktSolver::statistics`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnalysisStatistics {
    /// Number of supernodes.
    pub supernodes: usize,
    /// Columns of the largest supernode.
    pub largest_supernode: usize,
    /// Stored entries of `L` (explicit zeros of merged supernodes included).
    pub factor_nnz: usize,
    /// Multiply-adds of one factorisation (approximately).
    pub flops: f64,
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveReport {
    /// Refinement steps taken over all right-hand sides.
    pub refinement_steps: usize,
    /// The largest backward error left, ‖b − A x‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)
    /// (`None` after a solve with [`Refinement::None`], which computes no residual).
    pub backward_error: Option<f64>,
}

/// How a solve checks its answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Refinement {
    /// Computes the residual and refines while the backward error is above
    /// 1e-11 and falls (at most 3 steps): the answer comes with its backward error.
    #[default]
    ToBackwardError,
    /// One pass through the factor, no residual: for a caller that checks
    /// and refines the residual itself, as IPOPT does on its full system.
    /// The factorisation is threshold-pivoted (every pivot passes the test
    /// against its column or is delayed), so it is backward stable; the
    /// residual check cost 20 % of a solve at N = 10240 (2.4 of 11.4 ms)
    /// and found nothing to refine on the paper task.
    None,
}

/// A sparse symmetric indefinite solver for one sparsity pattern: analyse
/// once, then factorise and solve as often as the values change.
#[derive(Debug)]
pub struct KktSolver {
    /// Shared, never changed after the analysis: a reused analysis serves
    /// several solvers (see [`crate::reusing_analyses`]).
    analysis: std::sync::Arc<Analysis>,
    numeric: Option<Numeric>,
    buffers: Buffers,
}

impl KktSolver {
    /// Orders the pattern and computes its supernodal structure. `values`
    /// (a matrix with this pattern, usually the first one to factorise) guide
    /// the pairing of zero-diagonal rows with variables in the ordering.
    pub fn analyse(pattern: LowerPattern, values: &[f64]) -> Result<Self, KktError> {
        Ok(KktSolver::from_analysis(std::sync::Arc::new(
            Analysis::new(pattern, values)?,
        )))
    }

    /// A solver on an existing analysis (of the same pattern), with no
    /// factorisation yet.
    pub(crate) fn from_analysis(analysis: std::sync::Arc<Analysis>) -> Self {
        KktSolver {
            analysis,
            numeric: None,
            buffers: Buffers::default(),
        }
    }

    /// The analysis, to share with another solver of the same pattern.
    pub(crate) fn analysis(&self) -> std::sync::Arc<Analysis> {
        self.analysis.clone()
    }

    /// Whether this solver works on `analysis` (the same one, not an equal one).
    pub(crate) fn is_on(&self, analysis: &std::sync::Arc<Analysis>) -> bool {
        std::sync::Arc::ptr_eq(&self.analysis, analysis)
    }

    /// This solver with no factorisation, its storage kept for the next one
    /// (a solver of a later solve with the same analysis: fresh pages for
    /// the factor cost a share of every warm receding-horizon step).
    pub(crate) fn recycled(mut self) -> KktSolver {
        self.reclaim_buffers();
        self
    }

    /// Drops the factorisation, keeping its storage for the next one.
    fn reclaim_buffers(&mut self) {
        if let Some(old) = self.numeric.take() {
            self.buffers.factor = old.factor;
            self.buffers.values = old.values;
            self.buffers.scale = old.scale;
        }
    }

    /// The analysed pattern.
    pub fn pattern(&self) -> &LowerPattern {
        &self.analysis.pattern
    }

    /// The number of entries of the factor `L` (fill included).
    pub fn factor_nnz(&self) -> usize {
        self.analysis.structure.len_values()
    }

    /// Factorises the matrix with the analysed pattern and these
    /// lower-triangle `values` (in the pattern's order) and returns its
    /// inertia. A non-finite value is an error and leaves no factorisation; a
    /// singular matrix is not an error: its [`Inertia::zero`] is positive and
    /// solves with it are meaningless.
    pub fn factorize(&mut self, values: &[f64]) -> Result<Inertia, KktError> {
        self.factorize_keeping(values, true)
    }

    /// [`KktSolver::factorize`] for a caller whose solves all use
    /// [`Refinement::None`] (IPOPT, which refines its own system): the
    /// values are not copied for the residuals (at N = 10240 a 6.6 MB
    /// stream per factorisation). A refining solve after it is an error.
    pub(crate) fn factorize_for_unrefined_solves(
        &mut self,
        values: &[f64],
    ) -> Result<Inertia, KktError> {
        self.factorize_keeping(values, false)
    }

    fn factorize_keeping(
        &mut self,
        values: &[f64],
        keep_values: bool,
    ) -> Result<Inertia, KktError> {
        self.reclaim_buffers();
        let numeric = self
            .analysis
            .factorize(values, &mut self.buffers, keep_values)?;
        let inertia = numeric.factor.inertia;
        self.numeric = Some(numeric);
        Ok(inertia)
    }

    /// The shape of the analysis: supernodes and the work of one factorisation.
    pub fn statistics(&self) -> AnalysisStatistics {
        let mut stats = AnalysisStatistics {
            factor_nnz: self.factor_nnz(),
            ..Default::default()
        };
        for (ncols, nrows) in self.analysis.structure.panel_shapes() {
            stats.supernodes += 1;
            stats.largest_supernode = stats.largest_supernode.max(ncols);
            // Σ over the panel's columns of (rows below the pivot)²: the multiply-adds of LDLᵀ.
            stats.flops += (0..ncols)
                .map(|k| ((nrows - k) as f64).powi(2))
                .sum::<f64>();
        }
        stats
    }

    /// How many columns the last successful factorisation delayed from a
    /// front to its parent's (no acceptable pivot among the front's fully
    /// summed columns, or one too small against the rows outside them). 0
    /// for most matrices.
    pub fn delayed_pivots(&self) -> usize {
        self.numeric.as_ref().map_or(0, |n| n.factor.delayed)
    }

    /// The inertia of the last successful factorisation.
    pub fn inertia(&self) -> Option<Inertia> {
        self.numeric.as_ref().map(|n| n.factor.inertia)
    }

    /// Solves `A x = b` for each of the `rhs.len() / n` right-hand sides
    /// stored one after the other in `rhs`, overwriting them with the
    /// solutions.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<SolveReport, KktError> {
        self.solve_in_place_with(rhs, Refinement::ToBackwardError)
    }

    /// [`KktSolver::solve_in_place`] with the given [`Refinement`].
    pub fn solve_in_place_with(
        &mut self,
        rhs: &mut [f64],
        refinement: Refinement,
    ) -> Result<SolveReport, KktError> {
        let numeric = self
            .numeric
            .as_ref()
            .ok_or_else(|| KktError::Order("solve before a successful factorisation".into()))?;
        numeric.solve_in_place(&self.analysis, rhs, refinement, &mut self.buffers.solve)
    }
}

impl Numeric {
    fn solve_in_place(
        &self,
        analysis: &Analysis,
        rhs: &mut [f64],
        refinement: Refinement,
        work: &mut Workspace,
    ) -> Result<SolveReport, KktError> {
        let n = analysis.pattern.n;
        if n == 0 {
            return Ok(SolveReport::default());
        }
        if !rhs.len().is_multiple_of(n) {
            return Err(KktError::Values(format!(
                "{} right-hand-side entries is not a multiple of the order {n}",
                rhs.len()
            )));
        }
        if let Some(p) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(KktError::Values(format!(
                "right-hand side {} entry {} is {}",
                p / n,
                p % n,
                rhs[p]
            )));
        }
        work.resize(n, self.factor.max_rows());
        let norm_a = self.max_entry;
        let mut report = SolveReport::default();
        if refinement == Refinement::None {
            for b in rhs.chunks_exact_mut(n) {
                self.solve_scaled(analysis, b, work)?;
            }
            return Ok(report);
        }
        if self.values.len() != analysis.pattern.nnz() {
            return Err(KktError::Internal(
                "a refining solve after a factorisation that kept no values".into(),
            ));
        }
        for b in rhs.chunks_exact_mut(n) {
            let mut x = std::mem::take(&mut work.x);
            let mut residual = std::mem::take(&mut work.residual);
            x.copy_from_slice(b);
            self.solve_scaled(analysis, &mut x, work)?;
            let norm_b = norm_inf(b);
            let mut backward = f64::INFINITY;
            for step in 0..=MAX_REFINEMENT_STEPS {
                analysis
                    .pattern
                    .symmetric_matvec(&self.values, &x, &mut residual);
                for i in 0..n {
                    residual[i] = b[i] - residual[i];
                }
                let denominator = norm_a * norm_inf(&x) + norm_b;
                let error = if denominator > 0.0 {
                    norm_inf(&residual) / denominator
                } else {
                    0.0
                };
                // Stop when accurate, or when refinement no longer helps.
                if error <= REFINEMENT_TOLERANCE
                    || error > 0.5 * backward
                    || step == MAX_REFINEMENT_STEPS
                {
                    backward = backward.min(error);
                    break;
                }
                backward = error;
                self.solve_scaled(analysis, &mut residual, work)?;
                for i in 0..n {
                    x[i] += residual[i];
                }
                report.refinement_steps += 1;
            }
            report.backward_error = Some(report.backward_error.unwrap_or(0.0).max(backward));
            b.copy_from_slice(&x);
            work.x = x;
            work.residual = residual;
        }
        Ok(report)
    }

    /// `x ← A⁻¹ x` through the scaled factorisation: A⁻¹ = S Pᵀ (P S A S Pᵀ)⁻¹ P S.
    fn solve_scaled(
        &self,
        analysis: &Analysis,
        x: &mut [f64],
        work: &mut Workspace,
    ) -> Result<(), KktError> {
        for (k, &i) in analysis.order.iter().enumerate() {
            work.permuted[k] = x[i] * self.scale[i];
        }
        analysis
            .structure
            .solve(&self.factor, &mut work.permuted, &mut work.block)?;
        for (k, &i) in analysis.order.iter().enumerate() {
            x[i] = work.permuted[k] * self.scale[i];
        }
        Ok(())
    }
}

/// Storage kept between factorisations.
#[derive(Debug, Default)]
struct Buffers {
    /// The last factor (refilled by the next factorisation), and the last
    /// matrix's values and scaling.
    factor: Factor,
    values: Vec<f64>,
    scale: Vec<f64>,
    /// The input entries scaled, in the pattern's order.
    scaled: Vec<f64>,
    /// The multifrontal stack of update matrices.
    w: Vec<f64>,
    /// The solves' scratch vectors.
    solve: Workspace,
}

/// Scratch vectors of the solves, kept between them (fresh pages on every
/// solve cost more than the solve at large orders).
#[derive(Debug, Default)]
struct Workspace {
    x: Vec<f64>,
    residual: Vec<f64>,
    permuted: Vec<f64>,
    block: Vec<f64>,
}

impl Workspace {
    fn resize(&mut self, n: usize, max_rows: usize) {
        self.x.resize(n, 0.0);
        self.residual.resize(n, 0.0);
        self.permuted.resize(n, 0.0);
        self.block.resize(max_rows, 0.0);
    }
}

fn norm_inf(v: &[f64]) -> f64 {
    crate::supernodal::abs_max(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// The stack reserved before a factorisation is exactly what it needs
    /// without delayed pivots: the analysis's replay of the pushes and pops
    /// against the factorisation's own peak, on random sparse indefinite
    /// matrices (lower CSC with every diagonal entry).
    #[test]
    fn the_reserved_stack_is_the_factorisations_peak() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut checked = 0;
        for trial in 0..40 {
            let n = rng.gen_range(20..400);
            let mut columns: Vec<Vec<(usize, f64)>> = (0..n)
                .map(|j| {
                    vec![(
                        j,
                        rng.gen_range(2.0..4.0) * if j % 3 == 0 { -1.0 } else { 1.0 },
                    )]
                })
                .collect();
            for _ in 0..3 * n {
                let (a, b) = (rng.gen_range(0..n), rng.gen_range(0..n));
                let (i, j) = (a.max(b), a.min(b));
                if i != j && !columns[j].iter().any(|&(r, _)| r == i) {
                    columns[j].push((i, rng.gen_range(-1.0..1.0)));
                }
            }
            let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
            for column in &mut columns {
                column.sort_by_key(|&(r, _)| r);
                row_idx.extend(column.iter().map(|&(r, _)| r));
                values.extend(column.iter().map(|&(_, v)| v));
                col_ptr.push(row_idx.len());
            }
            let pattern = LowerPattern::new(n, col_ptr, row_idx).unwrap();
            let mut solver = KktSolver::analyse(pattern, &values).unwrap();
            solver.factorize(&values).unwrap();
            let factor = &solver.numeric.as_ref().unwrap().factor;
            if factor.delayed == 0 {
                assert_eq!(
                    factor.stack_peak,
                    solver.analysis.structure.stack_len(),
                    "trial {trial} (n {n})"
                );
                checked += 1;
            }
        }
        assert!(
            checked >= 30,
            "only {checked} of 40 trials without delayed pivots"
        );
    }

    /// The Pardiso path's factorisation keeps no values: its unrefined
    /// solves are right, and a refining solve is refused, not answered
    /// against missing values.
    #[test]
    fn a_factorisation_for_unrefined_solves_refuses_to_refine() {
        // [[2, 1], [1, -3]] in lower CSC: column 0 rows 0, 1; column 1 row 1.
        let pattern = LowerPattern::new(2, vec![0, 2, 3], vec![0, 1, 1]).unwrap();
        let values = [2.0, 1.0, -3.0];
        let mut solver = KktSolver::analyse(pattern, &values).unwrap();
        let inertia = solver.factorize_for_unrefined_solves(&values).unwrap();
        assert_eq!(
            (inertia.positive, inertia.negative, inertia.zero),
            (1, 1, 0)
        );
        // A x = b for x = (1, 2): b = (2 + 2, 1 − 6) = (4, −5).
        let mut x = [4.0, -5.0];
        solver
            .solve_in_place_with(&mut x, Refinement::None)
            .unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-14 && (x[1] - 2.0).abs() < 1e-14,
            "{x:?}"
        );
        let mut y = [4.0, -5.0];
        assert!(matches!(
            solver.solve_in_place(&mut y),
            Err(KktError::Internal(_))
        ));
        // The public factorisation keeps them again.
        solver.factorize(&values).unwrap();
        let report = solver.solve_in_place(&mut y).unwrap();
        assert!(report.backward_error.is_some());
        assert!(
            (y[0] - 1.0).abs() < 1e-14 && (y[1] - 2.0).abs() < 1e-14,
            "{y:?}"
        );
    }
}
