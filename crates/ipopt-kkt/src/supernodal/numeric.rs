//! The numeric phase on a [`Structure`]: the multifrontal factorisation
//! (assembly, pivoting, the stack of update matrices) and the solve.

// Dense kernels index several arrays with the same counters.
#![allow(clippy::needless_range_loop)]

use super::dense::*;
use super::pivot::*;
use super::*;

/// Supernodes between two polls of [`crate::interruptible`]'s predicate.
pub(super) const POLL_EVERY: usize = 64;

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

/// The shape of a factored front: `nrows × nc` (`delayed_in` of its
/// columns delayed from its children, `plen` pattern rows), `k_elim` of its
/// columns eliminated.
#[derive(Clone, Copy)]
struct FactoredFront {
    nrows: usize,
    nc: usize,
    k_elim: usize,
    delayed_in: usize,
    plen: usize,
}

/// Buffers of one factorisation, reused front by front.
#[derive(Default)]
struct FrontScratch {
    /// W = L21 D: a front's pattern rows scaled by its pivots.
    wbuf: Vec<f64>,
    /// The blocked product's padding (`minus_w_lt`).
    pad: Vec<f64>,
    /// The off-diagonals of a front's pivots.
    od: Vec<f64>,
    /// The pattern rows' part of an update matrix with delayed columns.
    pattern_part: Vec<f64>,
    /// A front's column indices, as pivoted.
    cols: Vec<usize>,
    /// Where a child's rows go in its parent's front (with delays).
    position: Vec<usize>,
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
        let mut f = self.reset_factor(storage)?;
        // Update matrices of the fronts whose parent is not done yet, pushed
        // in postorder.
        let mut stack = self.take_update_stack(w)?;
        let mut top = 0usize;
        let mut pending: Vec<Contribution> = Vec::new();
        let mut delayed_cols: Vec<usize> = Vec::new();
        let mut scratch = FrontScratch::default();
        let mut eliminated_so_far = 0usize;
        for (step, &s) in self.postorder.iter().enumerate() {
            if step % POLL_EVERY == POLL_EVERY - 1 && crate::interrupt::should_stop() {
                *w = stack;
                return Err(KktError::Interrupted);
            }
            let ncols = self.panel(s).ncols;
            let plen = self.pattern_of(s).len();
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
            self.assemble_front(
                s,
                kids,
                &delayed_cols,
                &stack,
                scaled,
                &mut f.values[start..],
                nrows,
                &mut scratch.cols,
                &mut scratch.position,
            );
            let k_elim = self.factor_and_record(
                &mut f,
                s,
                start,
                (nrows, nc),
                eliminated_so_far,
                &mut scratch,
                zero_tolerance,
            );
            eliminated_so_far += k_elim;
            let front = &f.values[start..start + nrows * nc];
            let delayed_out = nc - k_elim;
            f.delayed += delayed_out;
            let children_start = kids.first().map_or(top, |c| c.offset);
            let q = delayed_out + plen;
            if q == 0 {
                top = children_start;
                pending.truncate(first_kid);
                continue;
            }
            // This front's update matrix, written above the children's
            // matrices, then moved down over them.
            let u_start = top;
            f.stack_peak = f.stack_peak.max(u_start + q * q);
            if stack.len() < u_start + q * q {
                stack.resize(u_start + q * q, 0.0);
            }
            let (below, u) = stack.split_at_mut(u_start);
            let shape = FactoredFront {
                nrows,
                nc,
                k_elim,
                delayed_in,
                plen,
            };
            self.write_update_matrix::<A>(front, shape, kids, below, &mut u[..q * q], &mut scratch);
            if children_start < u_start {
                stack.copy_within(u_start..u_start + q * q, children_start);
            }
            top = children_start + q * q;
            pending.truncate(first_kid);
            let delayed_start = delayed_cols.len();
            delayed_cols.extend_from_slice(&scratch.cols[k_elim..]);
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

    /// `storage` emptied for a new factorisation of this structure, its
    /// arrays' memory kept.
    #[inline(always)]
    fn reset_factor(&self, storage: Factor) -> Result<Factor, KktError> {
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
        Ok(f)
    }

    /// The stack of update matrices, taken from `w`: its buffer keeps its
    /// length between factorisations (every entry is written before it is
    /// read) and is grown to this structure's need at once.
    #[inline(always)]
    fn take_update_stack(&self, w: &mut Vec<f64>) -> Result<Vec<f64>, KktError> {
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
        Ok(stack)
    }

    /// Factorises supernode `s`'s assembled front (`nrows × nc` from
    /// `start` in `f.values`), records it in `f` (its place, pivots'
    /// off-diagonals, row indices, inertia) and returns how many of its
    /// columns it eliminated; `scratch.cols` are its columns as pivoted.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn factor_and_record(
        &self,
        f: &mut Factor,
        s: usize,
        start: usize,
        (nrows, nc): (usize, usize),
        eliminated_so_far: usize,
        scratch: &mut FrontScratch,
        zero_tolerance: f64,
    ) -> usize {
        let FrontScratch { od, cols, .. } = scratch;
        od.clear();
        od.resize(nc, 0.0);
        let k_elim = factor_front(
            &mut f.values[start..],
            nrows,
            nc,
            od,
            cols,
            &mut f.inertia,
            zero_tolerance,
        );
        f.offdiag[eliminated_so_far..eliminated_so_far + k_elim].copy_from_slice(&od[..k_elim]);
        f.fronts[s] = FrontInfo {
            start,
            nrows,
            eliminated: k_elim,
            rows_start: f.rows.len(),
            elim_start: eliminated_so_far,
        };
        // Indices < n ≤ u32::MAX (the analysis checked the order).
        f.rows.extend(cols.iter().map(|&c| c as u32));
        f.rows.extend(self.pattern_of(s).iter().map(|&r| r as u32));
        k_elim
    }

    /// Writes a factored front's update matrix into `u`, q × q: its delayed
    /// columns as they stand after its eliminations, then U = −W L21ᵀ
    /// (W = L21 D) on the pattern rows plus the children's entries there
    /// (the children `kids`' matrices in `below`).
    #[inline(always)]
    fn write_update_matrix<A: Arith>(
        &self,
        front: &[f64],
        shape: FactoredFront,
        kids: &[Contribution],
        below: &[f64],
        u: &mut [f64],
        scratch: &mut FrontScratch,
    ) {
        let FactoredFront {
            nrows,
            nc,
            k_elim,
            delayed_in,
            plen,
        } = shape;
        let FrontScratch {
            wbuf,
            pad,
            od,
            pattern_part,
            position,
            ..
        } = scratch;
        let delayed_out = nc - k_elim;
        let q = delayed_out + plen;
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
            scale_by_d(front, nrows, nc, k_elim, od, wbuf);
            if delayed_out == 0 {
                minus_w_lt::<A>(front, nrows, nc, k_elim, wbuf, pad, u);
            } else {
                pattern_part.resize(plen * plen, 0.0);
                minus_w_lt::<A>(front, nrows, nc, k_elim, wbuf, pad, pattern_part);
                for j in 0..plen {
                    let at = (delayed_out + j) * q + delayed_out;
                    u[at + j..at + plen]
                        .copy_from_slice(&pattern_part[j * plen + j..(j + 1) * plen]);
                }
            }
            let mut delayed_before = 0;
            for c in kids {
                let position = self.front_positions(c, delayed_before, delayed_in, position);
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
}
