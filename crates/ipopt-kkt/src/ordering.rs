//! A fill-reducing ordering that keeps each zero-diagonal row (a constraint
//! of a KKT system) next to the variable it is matched with, so that the
//! factorisation can take the pair as a 2×2 pivot.
//!
//! 1. Rows whose diagonal is zero relative to the row (after symmetric
//!    scaling) are matched first with a neighbour that has no other
//!    neighbour (IPOPT's slacks, whose diagonal the analysed matrix does not
//!    predict), then with an unmatched neighbour, the rows with the
//!    fewest free neighbours first, each with its neighbour of largest scaled
//!    magnitude (the 2×2 block `[[a_vv, a_vr], [a_rv, 0]]` is then well
//!    conditioned).
//! 2. Each pair becomes one node of a compressed graph, which is ordered by
//!    approximate minimum degree (faer's AMD).
//! 3. The ordering is expanded with the variable of each pair first and its
//!    row right after it.

use crate::ldl::LowerPattern;
use crate::KktError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

/// A diagonal at most this (relative to its scaled row) counts as zero.
const ZERO_DIAGONAL: f64 = 1e-8;

/// The matched ordering: `order[k]` is the original index eliminated
/// `k`-th, and `mate[i]` is the row that original row `i` is paired with
/// (or [`NONE`]).
pub(crate) struct MatchedOrdering {
    pub(crate) order: Vec<usize>,
    pub(crate) mate: Vec<usize>,
}

/// Marks no partner in [`MatchedOrdering::mate`].
pub(crate) const NONE: usize = usize::MAX;

pub(crate) fn matched_amd(
    pattern: &LowerPattern,
    values: &[f64],
) -> Result<MatchedOrdering, KktError> {
    let graph = Graph::new(pattern, values)?;
    let mate = graph.match_zero_diagonals();
    let Compressed { members, ptr, idx } = graph.compress(&mate)?;
    let perm = minimum_degree(members.len(), &ptr, &idx)?;
    // 3. Expand: each pair's variable first, its row right after it.
    let order = perm
        .iter()
        .flat_map(|&c| members[c].into_iter().filter(|&i| i != NONE))
        .collect();
    Ok(MatchedOrdering { order, mate })
}

/// The symmetric adjacency (both triangles, no diagonal) with scaled
/// magnitudes, and each row's scaled diagonal. A neighbour is a `u32` and
/// its magnitude an `f32` (the matching only compares magnitudes): half the
/// bytes of `(usize, f64)`, and the graph is built and walked in scattered
/// order (at N = 10240 it has 1.25 M entries).
struct Graph {
    n: usize,
    adj_ptr: Vec<usize>,
    adj: Vec<(u32, f32)>,
    diagonal: Vec<f64>,
}

impl Graph {
    fn new(pattern: &LowerPattern, values: &[f64]) -> Result<Graph, KktError> {
        let n = pattern.order();
        if u32::try_from(n).is_err() {
            return Err(KktError::Pattern(format!(
                "order {n} is over the ordering's limit of {} rows",
                u32::MAX
            )));
        }
        let (col_ptr, row_idx) = pattern.arrays();
        let scale = pattern.symmetric_scaling(values);
        let mut degree = vec![0usize; n];
        let mut diagonal = vec![0.0f64; n];
        for j in 0..n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                if i == j {
                    diagonal[j] = (values[p] * scale[j] * scale[j]).abs();
                } else {
                    degree[i] += 1;
                    degree[j] += 1;
                }
            }
        }
        let mut adj_ptr = vec![0usize; n + 1];
        for j in 0..n {
            adj_ptr[j + 1] = adj_ptr[j] + degree[j];
        }
        let mut fill = adj_ptr.clone();
        let mut adj =
            crate::huge_pages::filled(adj_ptr[n], (0u32, 0.0f32), "the ordering's graph")?;
        for j in 0..n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                if i != j {
                    let w = (values[p] * scale[i] * scale[j]).abs() as f32;
                    // Both fit: n ≤ u32::MAX (checked above).
                    adj[fill[i]] = (j as u32, w);
                    fill[i] += 1;
                    adj[fill[j]] = (i as u32, w);
                    fill[j] += 1;
                }
            }
        }
        Ok(Graph {
            n,
            adj_ptr,
            adj,
            diagonal,
        })
    }

    /// Row `i`'s neighbours and their scaled magnitudes.
    fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
        self.adj[self.adj_ptr[i]..self.adj_ptr[i + 1]]
            .iter()
            .map(|&(v, w)| (v as usize, w))
    }

    /// How many neighbours row `i` has.
    fn degree(&self, i: usize) -> usize {
        self.adj_ptr[i + 1] - self.adj_ptr[i]
    }

    /// 1. Matches zero-diagonal rows, the most constrained first (Karp–Sipser's
    ///    idea: a row with a single free neighbour must take it), each with
    ///    its free neighbour of largest scaled magnitude; then augmenting
    ///    paths for those left single. `mate[i]` is `i`'s partner or `NONE`.
    fn match_zero_diagonals(&self) -> Vec<usize> {
        let n = self.n;
        let mut mate = vec![NONE; n];
        let zero_diagonal: Vec<bool> = self.diagonal.iter().map(|&d| d <= ZERO_DIAGONAL).collect();
        // 0. A zero-diagonal row takes a neighbour that has no other
        //    neighbour (a leaf of the graph), whatever the leaf's diagonal.
        //    In IPOPT's augmented system these are the inequalities'
        //    multipliers y_d and their slacks s, `[[Σ_s, −1], [−1, −δ_d]]`:
        //    the analysis sees the first matrix only, where Σ_s = z/s is
        //    about 1, but Σ_s falls to 1e-12 and below for an inactive
        //    inequality, and an unmatched slack then fails the threshold
        //    test as a 1×1 pivot and is delayed up the tree (about 700
        //    delays per factorisation on 5 obstacles, 1605 inequalities).
        //    The leaf adds no edge to the compressed graph, so the pair
        //    costs no fill; matched with an `x` instead, y_d left its slack
        //    without a partner.
        for r in (0..n).filter(|&r| zero_diagonal[r]) {
            let leaf = self
                .neighbours(r)
                .filter(|&(v, _)| mate[v] == NONE && self.degree(v) == 1)
                .fold((NONE, -1.0), |b, (v, w)| if w > b.1 { (v, w) } else { b });
            if mate[r] == NONE && leaf.0 != NONE {
                mate[r] = leaf.0;
                mate[leaf.0] = r;
            }
        }
        let mut free: Vec<usize> = (0..n)
            .map(|r| self.neighbours(r).filter(|&(u, _)| mate[u] == NONE).count())
            .collect();
        // Bucket queue of unmatched zero-diagonal rows by their number of free neighbours.
        let max_degree = free.iter().copied().max().unwrap_or(0);
        let mut buckets: Vec<Vec<usize>> = vec![Vec::new(); max_degree + 1];
        for r in (0..n)
            .rev()
            .filter(|&r| zero_diagonal[r] && mate[r] == NONE)
        {
            buckets[free[r]].push(r);
        }
        let mut lowest = 0;
        loop {
            while lowest <= max_degree && buckets[lowest].is_empty() {
                lowest += 1;
            }
            let Some(r) = buckets.get_mut(lowest).and_then(Vec::pop) else {
                break;
            };
            // Entries go stale when a count drops; the current count decides.
            if mate[r] != NONE || free[r] != lowest {
                if mate[r] == NONE && free[r] < lowest {
                    buckets[free[r]].push(r);
                    lowest = free[r];
                }
                continue;
            }
            let best = self
                .neighbours(r)
                .filter(|&(v, _)| mate[v] == NONE)
                .fold((NONE, -1.0), |b, (v, w)| if w > b.1 { (v, w) } else { b });
            if best.0 == NONE {
                continue; // no free neighbour left: stays single
            }
            let v = best.0;
            mate[r] = v;
            mate[v] = r;
            for matched in [r, v] {
                for (u, _) in self.neighbours(matched) {
                    if mate[u] == NONE && free[u] > 0 {
                        free[u] -= 1;
                        if zero_diagonal[u] {
                            buckets[free[u]].push(u);
                            lowest = lowest.min(free[u]);
                        }
                    }
                }
            }
        }
        // Augmenting paths (cardinality before weight), each search bounded
        // so that the cost stays linear for large matrices.
        let mut visited = vec![NONE; n];
        for r in 0..n {
            if zero_diagonal[r] && mate[r] == NONE {
                augment(r, &self.adj_ptr, &self.adj, &mut mate, &mut visited);
            }
        }
        mate
    }

    /// 2. The compressed graph: one node per pair (the row with the larger
    ///    diagonal, the variable, first) or single row, as sorted adjacency
    ///    lists ([`Compressed`]).
    ///
    /// The adjacency is `u32`, and so are faer's AMD's indices: half the
    /// memory of `usize` for AMD's workspace and this graph, both walked in
    /// scattered order (at N = 10240 the analysis took 282–310 ms instead of
    /// 336–361 ms in alternating runs, the ordering unchanged).
    fn compress(&self, mate: &[usize]) -> Result<Compressed, KktError> {
        let n = self.n;
        // Node numbers are below n (checked by `Graph::new`), and there are
        // at most as many compressed edges as edges.
        if u32::try_from(self.adj.len()).is_err() {
            return Err(KktError::Pattern(format!(
                "{} off-diagonal entries (both triangles) are over the ordering's limit of {}",
                self.adj.len(),
                u32::MAX
            )));
        }
        let mut node = vec![NONE; n];
        let mut members: Vec<[usize; 2]> = Vec::with_capacity(n);
        for i in 0..n {
            if node[i] != NONE {
                continue;
            }
            node[i] = members.len();
            let m = mate[i];
            if m == NONE {
                members.push([i, NONE]);
            } else {
                node[m] = members.len();
                members.push(if self.diagonal[i] >= self.diagonal[m] {
                    [i, m]
                } else {
                    [m, i]
                });
            }
        }
        let nc = members.len();
        let mut ptr: Vec<u32> = Vec::with_capacity(nc + 1);
        let mut idx: Vec<u32> = Vec::new();
        let mut mark = vec![NONE; nc];
        ptr.push(0);
        for (c, m) in members.iter().enumerate() {
            let start = idx.len();
            for &i in m.iter().filter(|&&i| i != NONE) {
                for (j, _) in self.neighbours(i) {
                    let cj = node[j];
                    if cj != c && mark[cj] != c {
                        mark[cj] = c;
                        idx.push(cj as u32);
                    }
                }
            }
            idx[start..].sort_unstable();
            ptr.push(idx.len() as u32);
        }
        Ok(Compressed { members, ptr, idx })
    }
}

/// The graph of pairs and single rows (see [`Graph::compress`]).
struct Compressed {
    /// Each node's rows: a pair, or a row and [`NONE`].
    members: Vec<[usize; 2]>,
    /// Sorted adjacency lists: node `c`'s neighbours are `idx[ptr[c]..ptr[c + 1]]`.
    ptr: Vec<u32>,
    idx: Vec<u32>,
}

/// faer's approximate minimum degree ordering of a graph given by sorted
/// adjacency lists.
fn minimum_degree(n: usize, ptr: &[u32], idx: &[u32]) -> Result<Vec<usize>, KktError> {
    let graph = SymbolicSparseColMatRef::new_checked(n, n, ptr, None, idx);
    let mut perm = vec![0u32; n];
    let mut perm_inv = vec![0u32; n];
    let mut mem =
        crate::huge_pages::fallible(|| MemBuffer::try_new(amd::order_scratch::<u32>(n, idx.len())))
            .map_err(|_| KktError::OutOfMemory("ordering workspace".into()))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        graph,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| KktError::OutOfMemory(format!("ordering: {e:?}")))?;
    Ok(perm.into_iter().map(|p| p as usize).collect())
}

/// Nodes an augmenting-path search may visit.
const AUGMENT_BUDGET: usize = 2_000;

/// Looks for an alternating path from the single row `root` to a free row
/// (depth first, each row visited once, at most [`AUGMENT_BUDGET`] rows) and
/// flips it, so that `root` gets a mate and nobody loses one. A simple
/// alternating path is a valid augmentation in any graph; without blossom
/// shrinking some paths may be missed, which only leaves `root` single.
fn augment(
    root: usize,
    adj_ptr: &[usize],
    adj: &[(u32, f32)],
    mate: &mut [usize],
    visited: &mut [usize],
) {
    visited[root] = root;
    // Stack of (row seeking a partner, next neighbour index to try, neighbour taken).
    let mut stack: Vec<(usize, usize, usize)> = vec![(root, adj_ptr[root], NONE)];
    let mut budget = AUGMENT_BUDGET;
    while let Some(top) = stack.len().checked_sub(1) {
        let (x, next, _) = stack[top];
        if next == adj_ptr[x + 1] || budget == 0 {
            stack.pop();
            continue;
        }
        let v = adj[next].0 as usize;
        stack[top].1 = next + 1;
        if visited[v] == root {
            continue;
        }
        visited[v] = root;
        budget -= 1;
        stack[top].2 = v;
        if mate[v] == NONE {
            // Flip the path: every seeker on the stack takes the neighbour it went through.
            for &(seeker, _, through) in &stack {
                mate[seeker] = through;
                mate[through] = seeker;
            }
            return;
        }
        let m = mate[v];
        if visited[m] != root {
            visited[m] = root;
            stack.push((m, adj_ptr[m], NONE));
        }
    }
}
