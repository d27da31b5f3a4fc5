//! The numeric kernel: multifrontal LDLᵀ with Bunch–Kaufman 1×1 and 2×2
//! pivots and delayed pivots, on faer's symbolic structure.
//!
//! Written by hand because faer's own supernodal Bunch–Kaufman spent about
//! 2.2 ms on the paper task's KKT matrix (order 3184, 62 k entries in L), most
//! of it per-supernode overhead, where plain loops over small column-major
//! fronts need about 0.4 ms. A left-looking variant executed the same number
//! of instructions (callgrind); the multifrontal one is kept because delayed
//! pivots need fronts.
//!
//! Each supernode's front holds, in this order, the columns its children
//! delayed, its own columns (`begin[s]..end[s]` of the permuted matrix; all
//! of these are fully summed), then its pattern rows. Bunch–Kaufman picks
//! pivots among the fully summed columns; a column whose best pivot is zero
//! or fails the threshold test against the rows outside the block
//! ([`PIVOT_THRESHOLD`]) is delayed: it stays in the front's update matrix
//! and joins the parent's fully summed columns. After factorisation a front
//! holds `L` below the diagonal and `D`'s diagonal on it, with its row
//! indices (see [`Factor`]).

// Dense kernels index several arrays with the same counters.
#![allow(clippy::needless_range_loop)]

use crate::ldl::Inertia;
use crate::KktError;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// A method that runs its `generic` body compiled for AVX2 with FMA where the
/// processor has them (chosen at run time), else for the x86-64 baseline.
/// The body is `#[inline(always)]`, so each entry point gets its own copy,
/// and generic over [`Arith`]: fused multiply-adds with FMA, plain ones
/// without (a fused multiply-add without the instruction is a slow libm call).
macro_rules! simd_dispatch {
    (
        $(#[$doc:meta])*
        $vis:vis fn $name:ident => $avx2:ident / $generic:ident(
            $($arg:ident: $ty:ty),* $(,)?
        ) -> $ret:ty
    ) => {
        $(#[$doc])*
        $vis fn $name(&self, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            if avx2_enabled() {
                // SAFETY: the processor supports the features `$avx2` is compiled for.
                return unsafe { self.$avx2($($arg),*) };
            }
            self.$generic::<Plain>($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn $avx2(&self, $($arg: $ty),*) -> $ret {
            self.$generic::<Fused>($($arg),*)
        }
    };
}

/// Whether the kernels run their AVX2+FMA versions: the processor has both
/// and the environment variable `IPOPT_KKT_NO_SIMD` is not set (it forces
/// the baseline versions, to compare or to test them on any machine).
#[cfg(target_arch = "x86_64")]
fn avx2_enabled() -> bool {
    static ENABLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ENABLED.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::env::var_os("IPOPT_KKT_NO_SIMD").is_none()
    })
}

/// The arithmetic of the kernels, by instruction set.
trait Arith {
    /// `a · b + c`.
    fn madd(a: f64, b: f64, c: f64) -> f64;

    /// One register block of [`minus_w_lt`]: `acc[j][r] = Σ_k w[k·ld + r] ·
    /// l[k·l_stride + j]` for `k < ncols`. `w` holds at least
    /// `(ncols − 1)·ld + 4` entries and `l` at least `(ncols − 1)·l_stride + 4`.
    #[inline(always)]
    fn block(
        ncols: usize,
        w: &[f64],
        ld: usize,
        l: &[f64],
        l_stride: usize,
    ) -> [[f64; BLOCK]; BLOCK]
    where
        Self: Sized,
    {
        block_loops::<Self>(ncols, w, ld, l, l_stride)
    }
}

/// [`Arith::block`] in plain loops, with `A`'s multiply-add.
#[inline(always)]
fn block_loops<A: Arith>(
    ncols: usize,
    w: &[f64],
    ld: usize,
    l: &[f64],
    l_stride: usize,
) -> [[f64; BLOCK]; BLOCK] {
    let mut acc = [[0.0f64; BLOCK]; BLOCK];
    for k in 0..ncols {
        let wk = &w[k * ld..k * ld + BLOCK];
        let lk = &l[k * l_stride..k * l_stride + BLOCK];
        for jj in 0..BLOCK {
            for r in 0..BLOCK {
                acc[jj][r] = A::madd(wk[r], lk[jj], acc[jj][r]);
            }
        }
    }
    acc
}

/// AVX2 with FMA. Only [`simd_dispatch!`]'s AVX2 entry points use this type,
/// after checking that the processor has both.
struct Fused;

/// Two roundings, for processors without FMA.
struct Plain;

impl Arith for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }

    #[inline(always)]
    fn block(
        ncols: usize,
        w: &[f64],
        ld: usize,
        l: &[f64],
        l_stride: usize,
    ) -> [[f64; BLOCK]; BLOCK] {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `Fused` runs only on processors with AVX2 and FMA (above).
            unsafe { block_avx2(ncols, w, ld, l, l_stride) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            block_loops::<Self>(ncols, w, ld, l, l_stride)
        }
    }
}

impl Arith for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// [`Arith::block`] in AVX2 registers: per column one load of `w`, four
/// broadcasts of `lt`, four fused multiply-adds.
///
/// # Safety
/// The processor supports AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn block_avx2(
    ncols: usize,
    w: &[f64],
    ld: usize,
    l: &[f64],
    l_stride: usize,
) -> [[f64; BLOCK]; BLOCK] {
    use std::arch::x86_64::*;
    let mut acc = [[0.0f64; BLOCK]; BLOCK];
    if ncols == 0 {
        return acc;
    }
    assert!(w.len() >= (ncols - 1) * ld + BLOCK && l.len() >= (ncols - 1) * l_stride + BLOCK);
    let (mut a0, mut a1, mut a2, mut a3) = (
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
    );
    for k in 0..ncols {
        // SAFETY: k·ld + 4 ≤ w.len() (asserted above).
        let wk = unsafe { _mm256_loadu_pd(w.as_ptr().add(k * ld)) };
        let lk = &l[k * l_stride..k * l_stride + BLOCK];
        a0 = _mm256_fmadd_pd(wk, _mm256_broadcast_sd(&lk[0]), a0);
        a1 = _mm256_fmadd_pd(wk, _mm256_broadcast_sd(&lk[1]), a1);
        a2 = _mm256_fmadd_pd(wk, _mm256_broadcast_sd(&lk[2]), a2);
        a3 = _mm256_fmadd_pd(wk, _mm256_broadcast_sd(&lk[3]), a3);
    }
    for (row, a) in acc.iter_mut().zip([a0, a1, a2, a3]) {
        // SAFETY: `row` has 4 writable entries.
        unsafe { _mm256_storeu_pd(row.as_mut_ptr(), a) };
    }
    acc
}

/// Supernodes between two polls of [`crate::interruptible`]'s predicate.
const POLL_EVERY: usize = 64;

/// Bunch–Kaufman's α = (1 + √17) / 8, which bounds element growth.
const ALPHA: f64 = 0.640_388_203_202_208;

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
const PIVOT_THRESHOLD: f64 = 1e-6;

/// The supernodal structure, copied out of faer's symbolic factorisation and
/// extended with what the kernel needs.
#[derive(Debug)]
pub(crate) struct Structure {
    n: usize,
    begin: Vec<usize>,
    end: Vec<usize>,
    pattern_ptr: Vec<usize>,
    pattern: Vec<usize>,
    panel_ptr: Vec<usize>,
    /// Multifrontal data: for each supernode, where its pattern rows sit in
    /// its parent's front (block rows first, then the parent's pattern), how
    /// many children each has (`children_ptr`), and a postorder to process
    /// the tree with a stack.
    relative: Vec<usize>,
    /// Per supernode, how many of its pattern rows are its parent's columns.
    split: Vec<usize>,
    children_ptr: Vec<usize>,
    postorder: Vec<usize>,
    /// The longest the stack of update matrices gets without delayed
    /// pivots (entries), reserved before a factorisation.
    stack_len: usize,
    /// Per supernode (`assembly_ptr`), which input entries (`assembly_source`)
    /// go where in its front (`assembly_offset`: the offset in its panel
    /// without delayed columns, column-major); see [`Structure::assemble_from`].
    assembly_ptr: Vec<usize>,
    /// `u32`: every factorisation streams both (a share of the memory it
    /// touches); [`Structure::assemble_from`] checks that they fit.
    assembly_source: Vec<u32>,
    assembly_offset: Vec<u32>,
}

impl Structure {
    /// Takes faer's supernodes, joining a supernode with the next one where
    /// `joined_with_next[k]` says that columns `k` and `k + 1` must be in the
    /// same supernode (a matched pair of the ordering, a 2×2 pivot that
    /// pivoting inside supernodes could not form if they were apart).
    pub(crate) fn new(s: &SymbolicSupernodalCholesky<u32>, joined_with_next: &[bool]) -> Structure {
        let n = s.nrows();
        let mut begin = Vec::new();
        let mut end: Vec<usize> = Vec::new();
        // The supernodes' patterns one after the other (`pattern_ptr[k]..`):
        // flat, not a vector per supernode (45 k allocations at N = 10240).
        let mut pattern: Vec<usize> = Vec::new();
        let mut pattern_ptr = vec![0usize];
        let mut union: Vec<usize> = Vec::new();
        for k in 0..s.n_supernodes() {
            let (b, e) = (
                s.supernode_begin()[k] as usize,
                s.supernode_end()[k] as usize,
            );
            let p = s.supernode(k).pattern().iter().map(|&r| r as usize);
            let join = end
                .last()
                .is_some_and(|&previous_end| previous_end == b && joined_with_next[b - 1]);
            if join {
                // Column b-1's first off-diagonal row is b (the pair's
                // entry), so supernode k is the previous one's parent: the
                // joined supernode's rows below are the union of both
                // patterns without the joined columns.
                let last_start = pattern_ptr[pattern_ptr.len() - 2];
                union.clear();
                union.extend(pattern[last_start..].iter().copied().filter(|&r| r >= e));
                union.extend(p);
                union.sort_unstable();
                union.dedup();
                pattern.truncate(last_start);
                pattern.extend_from_slice(&union);
                *pattern_ptr.last_mut().expect("a supernode before") = pattern.len();
                *end.last_mut().expect("a supernode before") = e;
            } else {
                begin.push(b);
                end.push(e);
                pattern.extend(p);
                pattern_ptr.push(pattern.len());
            }
        }
        Structure::from_supernodes(n, begin, end, pattern_ptr, pattern)
    }

    /// The structure of the supernodes `begin[k]..end[k]` whose rows below
    /// the diagonal block are `pattern[pattern_ptr[k]..pattern_ptr[k + 1]]`
    /// (sorted).
    fn from_supernodes(
        n: usize,
        begin: Vec<usize>,
        end: Vec<usize>,
        pattern_ptr: Vec<usize>,
        pattern: Vec<usize>,
    ) -> Structure {
        let ns = begin.len();
        let mut panel_ptr = Vec::with_capacity(ns + 1);
        panel_ptr.push(0);
        for k in 0..ns {
            let ncols = end[k] - begin[k];
            let nrows = ncols + pattern_ptr[k + 1] - pattern_ptr[k];
            panel_ptr.push(panel_ptr[k] + nrows * ncols);
        }
        let super_of = supernode_of(n, &begin, &end);
        let (relative, children_ptr, _children, postorder) =
            tree(&begin, &end, &pattern_ptr, &pattern, &super_of);
        let split = (0..ns)
            .map(|k| {
                let p = &pattern[pattern_ptr[k]..pattern_ptr[k + 1]];
                p.first()
                    .map_or(0, |&first| p.partition_point(|&r| r < end[super_of[first]]))
            })
            .collect();
        let stack_len = stack_len(&pattern_ptr, &children_ptr, &postorder);
        Structure {
            n,
            begin,
            end,
            pattern_ptr,
            pattern,
            panel_ptr,
            relative,
            split,
            children_ptr,
            postorder,
            stack_len,
            assembly_ptr: vec![0; ns + 1],
            assembly_source: Vec::new(),
            assembly_offset: Vec::new(),
        }
    }

    /// The longest the stack of update matrices gets without delayed pivots (entries).
    #[cfg(test)]
    pub(crate) fn stack_len(&self) -> usize {
        self.stack_len
    }

    pub(crate) fn len_values(&self) -> usize {
        *self.panel_ptr.last().unwrap_or(&0)
    }

    fn n_supernodes(&self) -> usize {
        self.begin.len()
    }

    fn pattern_of(&self, s: usize) -> &[usize] {
        &self.pattern[self.pattern_ptr[s]..self.pattern_ptr[s + 1]]
    }

    /// Records where each input entry goes: entry `p` of the lower
    /// triangle in compressed columns (`col_ptr`, `row_idx`) lands at
    /// permuted position (`inverse[row]`, `inverse[col]`), swapped into the
    /// lower triangle. The kernel then assembles each panel right before
    /// factorising it, while the panel is in cache.
    ///
    /// The entries are bucketed by supernode (counting sort), then each
    /// supernode's rows are looked up in a dense position map, not by binary
    /// search in its pattern (a fifth of the analysis at N = 10240).
    pub(crate) fn assemble_from(
        &mut self,
        col_ptr: &[usize],
        row_idx: &[usize],
        inverse: &[usize],
    ) -> Result<(), KktError> {
        let super_of = supernode_of(self.n, &self.begin, &self.end);
        let ns = self.n_supernodes();
        let permuted = |j: usize, p: usize| {
            let (pi, pj) = (inverse[row_idx[p]], inverse[j]);
            (pi.max(pj), pi.min(pj))
        };
        let mut ptr = vec![0usize; ns + 1];
        for j in 0..self.n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                ptr[super_of[permuted(j, p).1] + 1] += 1;
            }
        }
        for s in 0..ns {
            ptr[s + 1] += ptr[s];
        }
        let mut fill = ptr.clone();
        let len = ptr[ns];
        // `u32` from the start: entry indices and rows fit (the analysis
        // checked the order and the number of entries), offsets are checked.
        let mut source = crate::huge_pages::filled(len, 0u32, "the assembly map")?;
        // The permuted (row, column) of each bucketed entry, until its offset replaces it.
        let mut offset = crate::huge_pages::filled(len, 0u32, "the assembly map")?;
        let mut row_of = crate::huge_pages::filled(len, 0u32, "the assembly map")?;
        for j in 0..self.n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (row, col) = permuted(j, p);
                let s = super_of[col];
                source[fill[s]] = p as u32;
                offset[fill[s]] = col as u32;
                row_of[fill[s]] = row as u32;
                fill[s] += 1;
            }
        }
        // position[row] = the row's place in the panel of supernode owner[row].
        let (mut position, mut owner) = (vec![0usize; self.n], vec![usize::MAX; self.n]);
        for s in 0..ns {
            let panel = self.panel(s);
            for (i, &r) in self.pattern_of(s).iter().enumerate() {
                position[r] = panel.ncols + i;
                owner[r] = s;
            }
            for q in ptr[s]..ptr[s + 1] {
                let (row, col) = (row_of[q] as usize, offset[q] as usize);
                let local_row = if row < panel.end {
                    row - panel.begin
                } else if owner[row] == s {
                    position[row]
                } else {
                    return Err(KktError::Internal(format!(
                        "entry ({row}, {col}) is outside the factor"
                    )));
                };
                let at = (col - panel.begin) * panel.nrows + local_row;
                offset[q] = u32::try_from(at).map_err(|_| {
                    KktError::Pattern(format!(
                        "a front offset over the solver's limit of {} (a front too large)",
                        u32::MAX
                    ))
                })?;
            }
        }
        self.assembly_source = source;
        self.assembly_offset = offset;
        self.assembly_ptr = ptr;
        Ok(())
    }
}

/// Storage for `len` entries (the fronts' or the stack's size without
/// delayed pivots) with room for delayed pivots, which make fronts and
/// update matrices larger: at N = 10240, 676 delays needed 0.74 % more
/// front entries than the analysis's sizes, and growing past a reservation
/// doubles it (60 MB of fronts for 31 MB used).
fn with_room_for_delays(len: usize) -> usize {
    len + len / 32 + 64
}

/// The longest the multifrontal stack of update matrices gets (entries)
/// when no pivot is delayed: [`Structure::factorize`]'s pushes and pops
/// replayed with each supernode's update matrix of its pattern rows.
fn stack_len(pattern_ptr: &[usize], children_ptr: &[usize], postorder: &[usize]) -> usize {
    // Offsets and sizes of the pending update matrices.
    let mut pending: Vec<(usize, usize)> = Vec::new();
    let (mut top, mut longest) = (0usize, 0usize);
    for &s in postorder {
        let q = pattern_ptr[s + 1] - pattern_ptr[s];
        let first_kid = pending.len() - (children_ptr[s + 1] - children_ptr[s]);
        let children_start = pending.get(first_kid).map_or(top, |&(offset, _)| offset);
        // Written above the children's matrices, then moved down over them.
        longest = longest.max(top + q * q);
        pending.truncate(first_kid);
        top = children_start + q * q;
        if q > 0 {
            pending.push((children_start, q * q));
        }
    }
    longest
}

/// `super_of[j]` is the supernode that owns column `j`.
fn supernode_of(n: usize, begin: &[usize], end: &[usize]) -> Vec<usize> {
    let mut super_of = vec![0usize; n];
    for (k, (&b, &e)) in begin.iter().zip(end).enumerate() {
        super_of[b..e].fill(k);
    }
    super_of
}

/// The supernodal elimination tree: each pattern row's position in the
/// parent's front, the children of each supernode, and a postorder.
fn tree(
    begin: &[usize],
    end: &[usize],
    pattern_ptr: &[usize],
    pattern: &[usize],
    super_of: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<usize>, Vec<usize>) {
    let ns = begin.len();
    let mut parent = vec![usize::MAX; ns];
    let mut relative = vec![0usize; pattern.len()];
    for s in 0..ns {
        let p_s = &pattern[pattern_ptr[s]..pattern_ptr[s + 1]];
        let Some(&first) = p_s.first() else { continue };
        let p = super_of[first];
        parent[s] = p;
        let p_pattern = &pattern[pattern_ptr[p]..pattern_ptr[p + 1]];
        let ncols_p = end[p] - begin[p];
        // Both lists are sorted: one merge finds every position.
        let mut at = 0;
        for (i, &row) in p_s.iter().enumerate() {
            relative[pattern_ptr[s] + i] = if row < end[p] {
                row - begin[p]
            } else {
                while p_pattern[at] < row {
                    at += 1;
                }
                ncols_p + at
            };
        }
    }
    let mut count = vec![0usize; ns + 1];
    for &p in &parent {
        if p != usize::MAX {
            count[p] += 1;
        }
    }
    let mut children_ptr = vec![0usize; ns + 1];
    for s in 0..ns {
        children_ptr[s + 1] = children_ptr[s] + count[s];
    }
    let mut fill = children_ptr.clone();
    let mut children = vec![0usize; children_ptr[ns]];
    for (s, &p) in parent.iter().enumerate() {
        if p != usize::MAX {
            children[fill[p]] = s;
            fill[p] += 1;
        }
    }
    // Postorder by an explicit stack (children in increasing order).
    let mut postorder = Vec::with_capacity(ns);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in (0..ns).filter(|&s| parent[s] == usize::MAX) {
        stack.push((root, children_ptr[root]));
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            if *next < children_ptr[node + 1] {
                let child = children[*next];
                *next += 1;
                stack.push((child, children_ptr[child]));
            } else {
                postorder.push(node);
                stack.pop();
            }
        }
    }
    (relative, children_ptr, children, postorder)
}

/// A supernode's place in the static structure (see [`Structure::panel`]):
/// its own columns and its panel's shape without delayed pivots.
struct Panel {
    begin: usize,
    end: usize,
    ncols: usize,
    nrows: usize,
}

/// Where a factorised front lives in a [`Factor`]: its entries (column-major,
/// `nrows` rows, the eliminated columns first) from `start`, its row
/// indices (permuted; the eliminated columns in pivot order, then the
/// columns it delayed, then its pattern rows) from `rows_start`, and its
/// pivots' off-diagonals from `elim_start`.
#[derive(Debug, Clone, Copy, Default)]
struct FrontInfo {
    start: usize,
    nrows: usize,
    eliminated: usize,
    rows_start: usize,
    elim_start: usize,
}

/// The numbers of one factorisation, front by front (see [`FrontInfo`]).
/// `offdiag[k]` is the off-diagonal entry of a 2×2 pivot starting at the
/// `k`-th eliminated column overall (0 for a 1×1 pivot).
#[derive(Debug, Clone, Default)]
pub(crate) struct Factor {
    values: Vec<f64>,
    fronts: Vec<FrontInfo>,
    /// Each front's row indices (its columns as pivoted, then its pattern),
    /// `u32` because every solve reads them twice, half of them far apart
    /// (the structure's order fits: checked by the analysis).
    rows: Vec<u32>,
    offdiag: Vec<f64>,
    max_rows: usize,
    pub(crate) inertia: Inertia,
    /// Columns whose pivot was delayed to a parent front (once per delay).
    pub(crate) delayed: usize,
    /// The longest the stack of update matrices got (entries).
    pub(crate) stack_peak: usize,
}

impl Factor {
    /// Rows of the tallest front (the solve's scratch length).
    pub(crate) fn max_rows(&self) -> usize {
        self.max_rows
    }
}

/// Counts one eigenvalue into `inertia`.
/// Without branches: the sign of each pivot is data, and a mispredicted
/// branch per pivot cost more than the counting.
#[inline(always)]
fn count(inertia: &mut Inertia, lambda: f64, zero_tolerance: f64) {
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
fn swap_symmetric(a: &mut [f64], nrows: usize, k: usize, p: usize) {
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

/// Rows and columns of the register blocks of the update `U = −W L21ᵀ`.
const BLOCK: usize = 4;

/// `W = L21 · D` for a factorised front: its rows from `row0` down (`m =
/// nrows − row0` of them) in its first `k` (eliminated) columns, times their
/// 1×1 and 2×2 pivots; column-major with leading dimension `m` rounded up to
/// [`BLOCK`] (padding rows are zero), for [`minus_w_lt`].
#[inline(always)]
fn scale_by_d(
    panel: &[f64],
    nrows: usize,
    row0: usize,
    k_cols: usize,
    offdiag: &[f64],
    w: &mut [f64],
) {
    let m = nrows - row0;
    let ld = m.next_multiple_of(BLOCK);
    let col = |c: usize| &panel[c * nrows + row0..(c + 1) * nrows];
    let mut k = 0;
    while k < k_cols {
        let dk = panel[k * nrows + k];
        if offdiag[k] == 0.0 {
            let (src, dst) = (col(k), &mut w[k * ld..(k + 1) * ld]);
            for i in 0..m {
                dst[i] = src[i] * dk;
            }
            dst[m..].fill(0.0);
            k += 1;
        } else {
            let (q, r) = (offdiag[k], panel[(k + 1) * nrows + k + 1]);
            let (c0, c1) = (col(k), col(k + 1));
            for i in 0..m {
                w[k * ld + i] = c0[i] * dk + c1[i] * q;
                w[(k + 1) * ld + i] = c0[i] * q + c1[i] * r;
            }
            w[k * ld + m..(k + 1) * ld].fill(0.0);
            w[(k + 1) * ld + m..(k + 2) * ld].fill(0.0);
            k += 2;
        }
    }
}

/// `u = −W L21ᵀ` (lower part), the pattern-rows part of a factorised front's
/// update matrix, by assignment; `u` is `m × m` column-major (`m = nrows −
/// row0`), `w` as [`scale_by_d`] left it for the first `k_cols` columns.
/// Register blocks of `BLOCK × BLOCK` entries accumulate over those columns
/// and are stored once; the blocks on the diagonal also write some of `u`'s
/// upper part, never read. `L21` is read in place (4 consecutive rows of a
/// column), except in the last, partial block of rows, copied zero-padded
/// into `pad` (`4·k_cols`).
#[inline(always)]
fn minus_w_lt<A: Arith>(
    panel: &[f64],
    nrows: usize,
    row0: usize,
    k_cols: usize,
    w: &[f64],
    pad: &mut [f64],
    u: &mut [f64],
) {
    let m = nrows - row0;
    let ld = m.next_multiple_of(BLOCK);
    if k_cols == 0 {
        for j in 0..m {
            u[j * m + j..(j + 1) * m].fill(0.0);
        }
        return;
    }
    for jb in (0..m).step_by(BLOCK) {
        let jn = (m - jb).min(BLOCK);
        let (l, l_stride): (&[f64], usize) = if jn == BLOCK {
            (&panel[row0 + jb..], nrows)
        } else {
            for k in 0..k_cols {
                for jj in 0..BLOCK {
                    pad[k * BLOCK + jj] = if jj < jn {
                        panel[k * nrows + row0 + jb + jj]
                    } else {
                        0.0
                    };
                }
            }
            (&pad[..], BLOCK)
        };
        for ib in (jb..m).step_by(BLOCK) {
            let acc = A::block(k_cols, &w[ib..], ld, l, l_stride);
            let rows = (m - ib).min(BLOCK);
            for jj in 0..jn {
                let target = &mut u[(jb + jj) * m + ib..(jb + jj) * m + ib + rows];
                for r in 0..rows {
                    target[r] = -acc[jj][r];
                }
            }
        }
    }
}

/// The largest magnitude in `v` (0 if empty; NaNs are skipped). Four
/// independent maxima, which the compiler turns into one vector register:
/// a single running `f64::max` was a serial chain of NaN-aware compares
/// that cost more than the eliminations it guards.
#[inline(always)]
pub(crate) fn abs_max(v: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            let x = c[l].abs();
            m[l] = if x > m[l] { x } else { m[l] };
        }
    }
    for (l, &x) in rest.iter().enumerate() {
        let x = x.abs();
        m[l] = if x > m[l] { x } else { m[l] };
    }
    let (a, b) = (
        if m[0] > m[1] { m[0] } else { m[1] },
        if m[2] > m[3] { m[2] } else { m[3] },
    );
    if a > b {
        a
    } else {
        b
    }
}

/// Bunch–Kaufman's choice at column `k` of a front's fully summed block
/// (candidates among the block's columns `k..active` only).
enum Pivot {
    /// Nothing usable is left in this column of the block.
    None,
    /// A 1×1 pivot, after swapping `k` with the given position.
    One(Option<usize>),
    /// A 2×2 pivot of `k` and `k + 1`, after swapping `k + 1` with the given position.
    Two(Option<usize>),
}

#[inline(always)]
fn choose_pivot(a: &[f64], nrows: usize, active: usize, k: usize, zero_tolerance: f64) -> Pivot {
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
fn eliminate_one(a: &mut [f64], nrows: usize, nc: usize, k: usize) {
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
fn eliminate_two(a: &mut [f64], nrows: usize, nc: usize, k: usize, offdiag: &mut f64) {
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
fn factor_front(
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
fn stable_enough(a: &[f64], nrows: usize, active: usize, k: usize, choice: &Pivot) -> bool {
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

/// A factorised front's update matrix waiting on the stack for its parent:
/// `q × q` column-major (lower part) from `offset`, its first `delayed` rows
/// being the delayed columns (their indices in `delayed_cols` from
/// `delayed_start`), the others the supernode's pattern rows.
#[derive(Clone, Copy)]
struct Contribution {
    child: usize,
    offset: usize,
    q: usize,
    delayed: usize,
    delayed_start: usize,
}

impl Structure {
    simd_dispatch! {
        /// Factorises the permuted, scaled matrix whose input entries are
        /// `scaled` (placed as [`Structure::assemble_from`] recorded), into
        /// `storage` (a previous factor's, reused), using `w` as the stack of
        /// update matrices (kept by the caller between factorisations).
        pub(crate) fn factorize => factorize_avx2 / factorize_generic(
            storage: Factor,
            scaled: &[f64],
            w: &mut Vec<f64>,
            zero_tolerance: f64,
        ) -> Result<Factor, KktError>
    }

    #[inline(always)]
    fn factorize_generic<A: Arith>(
        &self,
        storage: Factor,
        scaled: &[f64],
        w: &mut Vec<f64>,
        zero_tolerance: f64,
    ) -> Result<Factor, KktError> {
        // Every array of the previous factor is reused: fresh pages for them
        // cost milliseconds per factorisation at large orders.
        let mut f = storage;
        f.fronts.clear();
        f.fronts.resize(self.n_supernodes(), FrontInfo::default());
        f.rows.clear();
        crate::huge_pages::reserve(
            &mut f.rows,
            self.pattern.len() + self.n,
            "the factor's row indices",
        )?;
        f.offdiag.clear();
        f.offdiag.resize(self.n, 0.0);
        f.max_rows = 0;
        f.inertia = Inertia::default();
        f.delayed = 0;
        f.stack_peak = 0;
        // Fronts are laid out one after the other in postorder; each is
        // zeroed as it is appended (cache-hot, and a huge factorisation
        // touches its memory as it goes, so it can be interrupted early).
        f.values.clear();
        crate::huge_pages::reserve(
            &mut f.values,
            with_room_for_delays(self.len_values()),
            "the factor",
        )?;
        // Update matrices of the fronts whose parent is not done yet, pushed
        // in postorder; the stack's buffer keeps its length between
        // factorisations (every entry is written before it is read).
        let mut stack: Vec<f64> = std::mem::take(w);
        // Sized once, not grown front by front: each growth copies what is
        // pending. Growing this and the fronts made a solve's first
        // factorisation at N = 10240 take 1.2–1.7× as long (`kkt_dump`).
        if stack.len() < with_room_for_delays(self.stack_len) {
            crate::huge_pages::reserve(
                &mut stack,
                with_room_for_delays(self.stack_len),
                "the factorisation's update stack",
            )?;
            stack.resize(with_room_for_delays(self.stack_len), 0.0);
        }
        let mut top = 0usize;
        let mut pending: Vec<Contribution> = Vec::new();
        let mut delayed_cols: Vec<usize> = Vec::new();
        let (mut wbuf, mut pad, mut od, mut pattern_part) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut cols, mut position): (Vec<usize>, Vec<usize>) = (Vec::new(), Vec::new());
        let mut eliminated_so_far = 0usize;
        for (step, &s) in self.postorder.iter().enumerate() {
            if step % POLL_EVERY == POLL_EVERY - 1 && crate::interrupt::should_stop() {
                *w = stack;
                return Err(KktError::Interrupted);
            }
            let ncols = self.panel(s).ncols;
            let pattern = self.pattern_of(s);
            let plen = pattern.len();
            // The children's contributions are the last ones pending.
            let first_kid = pending.len() - (self.children_ptr[s + 1] - self.children_ptr[s]);
            let kids = &pending[first_kid..];
            let delayed_in: usize = kids.iter().map(|c| c.delayed).sum();
            // The front: the children's delayed columns, this supernode's
            // own columns (all fully summed here), then its pattern rows.
            let nc = delayed_in + ncols;
            let nrows = nc + plen;
            f.max_rows = f.max_rows.max(nrows);
            let start = f.values.len();
            f.values.resize(start + nrows * nc, 0.0);
            let front = &mut f.values[start..];
            self.assemble_front(
                s,
                kids,
                &delayed_cols,
                &stack,
                scaled,
                front,
                nrows,
                &mut cols,
                &mut position,
            );
            od.clear();
            od.resize(nc, 0.0);
            let k_elim = factor_front(
                front,
                nrows,
                nc,
                &mut od,
                &mut cols,
                &mut f.inertia,
                zero_tolerance,
            );
            let front = &f.values[start..start + nrows * nc];
            f.offdiag[eliminated_so_far..eliminated_so_far + k_elim].copy_from_slice(&od[..k_elim]);
            f.fronts[s] = FrontInfo {
                start,
                nrows,
                eliminated: k_elim,
                rows_start: f.rows.len(),
                elim_start: eliminated_so_far,
            };
            eliminated_so_far += k_elim;
            // Indices < n ≤ u32::MAX (the analysis checked the order).
            f.rows.extend(cols.iter().map(|&c| c as u32));
            f.rows.extend(pattern.iter().map(|&r| r as u32));
            let delayed_out = nc - k_elim;
            f.delayed += delayed_out;
            let children_start = kids.first().map_or(top, |c| c.offset);
            let q = delayed_out + plen;
            if q == 0 {
                top = children_start;
                pending.truncate(first_kid);
                continue;
            }
            // This front's update matrix, q × q: its delayed columns as they
            // stand after its eliminations, then U = −W L21ᵀ (W = L21 D) on
            // the pattern rows plus the children's entries there; written
            // above the children's matrices, then moved down over them.
            let u_start = top;
            f.stack_peak = f.stack_peak.max(u_start + q * q);
            if stack.len() < u_start + q * q {
                stack.resize(u_start + q * q, 0.0);
            }
            let (below, u) = stack.split_at_mut(u_start);
            let u = &mut u[..q * q];
            for j in 0..delayed_out {
                let column = &front[(k_elim + j) * nrows..(k_elim + j + 1) * nrows];
                u[j * q + j..j * q + delayed_out].copy_from_slice(&column[k_elim + j..nc]);
                u[j * q + delayed_out..(j + 1) * q].copy_from_slice(&column[nc..]);
            }
            if plen > 0 {
                let ld = plen.next_multiple_of(BLOCK);
                if wbuf.len() < ld * k_elim {
                    wbuf.resize(ld * k_elim, 0.0);
                }
                if pad.len() < BLOCK * k_elim {
                    pad.resize(BLOCK * k_elim, 0.0);
                }
                scale_by_d(front, nrows, nc, k_elim, &od, &mut wbuf);
                if delayed_out == 0 {
                    minus_w_lt::<A>(front, nrows, nc, k_elim, &wbuf, &mut pad, u);
                } else {
                    pattern_part.resize(plen * plen, 0.0);
                    minus_w_lt::<A>(front, nrows, nc, k_elim, &wbuf, &mut pad, &mut pattern_part);
                    for j in 0..plen {
                        let at = (delayed_out + j) * q + delayed_out;
                        u[at + j..at + plen]
                            .copy_from_slice(&pattern_part[j * plen + j..(j + 1) * plen]);
                    }
                }
                let mut delayed_before = 0;
                for c in kids {
                    let position =
                        self.front_positions(c, delayed_before, delayed_in, &mut position);
                    delayed_before += c.delayed;
                    let split = self.split(c, delayed_in, nc, position);
                    add_columns(
                        &below[c.offset..],
                        c.q,
                        position,
                        split..position.len(),
                        u,
                        q,
                        nc - delayed_out,
                    );
                }
            }
            if children_start < u_start {
                stack.copy_within(u_start..u_start + q * q, children_start);
            }
            top = children_start + q * q;
            pending.truncate(first_kid);
            let delayed_start = delayed_cols.len();
            delayed_cols.extend_from_slice(&cols[k_elim..]);
            pending.push(Contribution {
                child: s,
                offset: children_start,
                q,
                delayed: delayed_out,
                delayed_start,
            });
        }
        *w = stack;
        if eliminated_so_far != self.n {
            return Err(KktError::Internal(format!(
                "{eliminated_so_far} of {} columns eliminated",
                self.n
            )));
        }
        Ok(f)
    }

    /// Assembles supernode `s`'s front (zeroed, `nrows` rows): the input
    /// entries `scaled`, then the update matrices of its children `kids`
    /// (on `stack`); `cols` becomes the front's column indices (the
    /// children's delayed columns, then `s`'s own).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn assemble_front(
        &self,
        s: usize,
        kids: &[Contribution],
        delayed_cols: &[usize],
        stack: &[f64],
        scaled: &[f64],
        front: &mut [f64],
        nrows: usize,
        cols: &mut Vec<usize>,
        position: &mut Vec<usize>,
    ) {
        let Panel { begin, end, .. } = self.panel(s);
        cols.clear();
        for c in kids {
            cols.extend_from_slice(&delayed_cols[c.delayed_start..c.delayed_start + c.delayed]);
        }
        let delayed_in = cols.len();
        cols.extend(begin..end);
        let nc = cols.len();
        let entries = self.assembly_ptr[s]..self.assembly_ptr[s + 1];
        let sources = &self.assembly_source[entries.clone()];
        if delayed_in == 0 {
            for (&p, &t) in sources.iter().zip(&self.assembly_offset[entries]) {
                front[t as usize] += scaled[p as usize];
            }
        } else {
            // Rare: the static offsets shift by the delayed columns.
            let static_rows = nrows - delayed_in;
            for (&p, &t) in sources.iter().zip(&self.assembly_offset[entries]) {
                let t = t as usize;
                let (c, r) = (t / static_rows, t % static_rows);
                front[(delayed_in + c) * nrows + delayed_in + r] += scaled[p as usize];
            }
        }
        let mut delayed_before = 0;
        for c in kids {
            let position = self.front_positions(c, delayed_before, delayed_in, position);
            delayed_before += c.delayed;
            let split = self.split(c, delayed_in, nc, position);
            add_columns(&stack[c.offset..], c.q, position, 0..split, front, nrows, 0);
        }
    }

    /// How many rows of child contribution `c` land among its parent's `nc`
    /// fully summed columns (`position` from [`Structure::front_positions`]):
    /// static without delayed columns, else counted.
    #[inline(always)]
    fn split(&self, c: &Contribution, delayed_in: usize, nc: usize, position: &[usize]) -> usize {
        if delayed_in == 0 {
            self.split[c.child]
        } else {
            position.partition_point(|&t| t < nc)
        }
    }

    /// Where the rows of child contribution `c` go in its parent's front:
    /// its delayed columns after the `delayed_before` of earlier children,
    /// its pattern rows after all `delayed_in` delayed columns (at their
    /// static positions among the parent's own columns and pattern). Without
    /// delayed columns (the usual case) these are the static positions.
    #[inline(always)]
    fn front_positions<'a>(
        &'a self,
        c: &Contribution,
        delayed_before: usize,
        delayed_in: usize,
        buffer: &'a mut Vec<usize>,
    ) -> &'a [usize] {
        if delayed_in == 0 {
            return self.relative_of(c.child);
        }
        buffer.clear();
        buffer.extend(delayed_before..delayed_before + c.delayed);
        buffer.extend(self.relative_of(c.child).iter().map(|&r| delayed_in + r));
        buffer
    }

    simd_dispatch! {
        /// Solves `L D Lᵀ y = y` in place (permuted, scaled coordinates);
        /// `z` has at least [`Factor::max_rows`] entries.
        pub(crate) fn solve => solve_avx2 / solve_generic(
            f: &Factor,
            y: &mut [f64],
            z: &mut [f64],
        ) -> Result<(), KktError>
    }

    #[inline(always)]
    fn solve_generic<A: Arith>(
        &self,
        f: &Factor,
        y: &mut [f64],
        z: &mut [f64],
    ) -> Result<(), KktError> {
        // A factor that fits the caches gains nothing from prefetching.
        let prefetching = f.values.len() > PREFETCH_FROM;
        // Forward, L z = y then D⁻¹, children before parents.
        for (step, &s) in self.postorder.iter().enumerate() {
            if step % POLL_EVERY == POLL_EVERY - 1 && crate::interrupt::should_stop() {
                return Err(KktError::Interrupted);
            }
            let fr = f.fronts[s];
            let (m, k) = (fr.nrows, fr.eliminated);
            if prefetching {
                prefetch(&f.values, fr.start + PREFETCH_DISTANCE, m * k);
            }
            let rows = &f.rows[fr.rows_start..fr.rows_start + m];
            let front = &f.values[fr.start..fr.start + m * k];
            let (zb, t) = z[..m].split_at_mut(k);
            for (zi, &r) in zb.iter_mut().zip(&rows[..k]) {
                *zi = y[r as usize];
            }
            // The block's triangle, then the rows below at once (t = L21 z,
            // accumulated contiguously, scattered once).
            for j in 0..k {
                let zj = zb[j];
                if zj != 0.0 {
                    let col = &front[j * m..j * m + k];
                    for i in j + 1..k {
                        zb[i] -= col[i] * zj;
                    }
                }
            }
            t.fill(0.0);
            for j in 0..k {
                let zj = zb[j];
                if zj != 0.0 {
                    let below = &front[j * m + k..(j + 1) * m];
                    for (ti, &l) in t.iter_mut().zip(below) {
                        *ti = A::madd(l, zj, *ti);
                    }
                }
            }
            for (&ti, &r) in t.iter().zip(&rows[k..]) {
                y[r as usize] -= ti;
            }
            let od = &f.offdiag[fr.elim_start..fr.elim_start + k];
            let mut j = 0;
            while j < k {
                let dj = front[j * m + j];
                if od[j] == 0.0 {
                    zb[j] = if dj != 0.0 { zb[j] / dj } else { 0.0 };
                    j += 1;
                } else {
                    let (q, r) = (od[j], front[(j + 1) * m + j + 1]);
                    let det = dj * r - q * q;
                    let (z0, z1) = (zb[j], zb[j + 1]);
                    zb[j] = (r * z0 - q * z1) / det;
                    zb[j + 1] = (dj * z1 - q * z0) / det;
                    j += 2;
                }
            }
            for (&zi, &r) in zb.iter().zip(&rows[..k]) {
                y[r as usize] = zi;
            }
        }
        // Backward, Lᵀ x = z, parents before children.
        for (step, &s) in self.postorder.iter().rev().enumerate() {
            if step % POLL_EVERY == POLL_EVERY - 1 && crate::interrupt::should_stop() {
                return Err(KktError::Interrupted);
            }
            let fr = f.fronts[s];
            let (m, k) = (fr.nrows, fr.eliminated);
            if let Some(behind) = fr
                .start
                .checked_sub(PREFETCH_DISTANCE)
                .filter(|_| prefetching)
            {
                prefetch(&f.values, behind, m * k);
            }
            let rows = &f.rows[fr.rows_start..fr.rows_start + m];
            let front = &f.values[fr.start..fr.start + m * k];
            let (zb, g) = z[..m].split_at_mut(k);
            for (gi, &r) in g.iter_mut().zip(&rows[k..]) {
                *gi = y[r as usize];
            }
            for (zi, &r) in zb.iter_mut().zip(&rows[..k]) {
                *zi = y[r as usize];
            }
            for j in 0..k {
                zb[j] -= dot::<A>(&front[j * m + k..(j + 1) * m], g);
            }
            for j in (0..k).rev() {
                let col = &front[j * m..j * m + k];
                let mut acc = zb[j];
                for i in j + 1..k {
                    acc -= col[i] * zb[i];
                }
                zb[j] = acc;
            }
            for (&zi, &r) in zb.iter().zip(&rows[..k]) {
                y[r as usize] = zi;
            }
        }
        Ok(())
    }

    /// Supernode `s`'s static geometry: its first and one-past-last column,
    /// its block's width, and its panel's rows without delayed pivots.
    #[inline(always)]
    fn panel(&self, s: usize) -> Panel {
        let (begin, end) = (self.begin[s], self.end[s]);
        let ncols = end - begin;
        let nrows = ncols + self.pattern_ptr[s + 1] - self.pattern_ptr[s];
        Panel {
            begin,
            end,
            ncols,
            nrows,
        }
    }

    /// Where supernode `c`'s pattern rows sit in its parent's front (block
    /// columns first, then the parent's pattern; before delayed columns).
    fn relative_of(&self, c: usize) -> &[usize] {
        &self.relative[self.pattern_ptr[c]..self.pattern_ptr[c + 1]]
    }

    /// (columns, rows) of every supernode's panel, without delayed pivots.
    pub(crate) fn panel_shapes(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.n_supernodes()).map(|s| {
            let p = self.panel(s);
            (p.ncols, p.nrows)
        })
    }
}

/// How far (in entries) the solve fetches the factor ahead of the front it
/// works on: the fronts lie one after the other in postorder, the forward
/// pass walks them up and the backward pass down. At N = 10240 (31 MB of
/// factor) the two passes took 3.5 + 5.3 ms without it and 3.1 + 4.0 ms with
/// 2048 entries (512: 3.4 + 4.4; 8192: 3.2 + 4.1); at N ≤ 2560 no change.
const PREFETCH_DISTANCE: usize = 2048;

/// Factors of at most this many entries (4 MiB; the paper task's up to N =
/// 640) are solved without [`prefetch`]: its hints cost instructions and
/// saved no time at such sizes.
const PREFETCH_FROM: usize = 1 << 19;

/// Asks the processor to fetch `v[start..start + len]` (clipped to `v`) into
/// its caches: one hint per cache line of 8 entries.
#[inline(always)]
fn prefetch(v: &[f64], start: usize, len: usize) {
    #[cfg(target_arch = "x86_64")]
    for at in (start..(start + len).min(v.len())).step_by(8) {
        // SAFETY: `at` is in bounds; a prefetch is a hint that reads nothing
        // the program sees and never faults.
        unsafe {
            std::arch::x86_64::_mm_prefetch(
                v.as_ptr().add(at).cast::<i8>(),
                std::arch::x86_64::_MM_HINT_T0,
            )
        };
    }
}

/// `Σ a[i] b[i]` over the shorter of the two, in four independent sums:
/// one running sum was a chain of dependent multiply-adds, a fifth of the
/// solve's samples (the back substitution's dot products).
#[inline(always)]
fn dot<A: Arith>(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] = A::madd(x[l], y[l], acc[l]);
        }
    }
    let mut tail = 0.0;
    for (&x, &y) in ra.iter().zip(rb) {
        tail = A::madd(x, y, tail);
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Adds the columns `js` of a child's update matrix (`q × q`, lower part, at
/// the start of `src`) to `target` (column-major, leading dimension `ld`,
/// front position `shift` at index 0); `position[i]` is where the child's
/// row `i` goes (increasing). The caller splits the columns at
/// [`Structure::split`] (those landing among the front's fully summed
/// columns, then the rest), which saves four binary searches per child.
#[inline(always)]
fn add_columns(
    src: &[f64],
    q: usize,
    position: &[usize],
    js: std::ops::Range<usize>,
    target: &mut [f64],
    ld: usize,
    shift: usize,
) {
    for j in js {
        let col = &src[j * q..(j + 1) * q];
        let tj = position[j] - shift;
        let column = &mut target[tj * ld..(tj + 1) * ld];
        for (&p, &v) in position[j..].iter().zip(&col[j..]) {
            column[p - shift] += v;
        }
    }
}
