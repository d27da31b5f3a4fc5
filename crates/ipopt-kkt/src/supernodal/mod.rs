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

mod dense;
mod numeric;
mod pivot;

pub(crate) use dense::abs_max;

use crate::ldl::Inertia;
use crate::KktError;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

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

impl Structure {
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
