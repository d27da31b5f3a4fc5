//! The dense kernels of the numeric factorisation and the solve: register
//! blocks of the update matrices (AVX2 with FMA where the processor has
//! them, chosen at run time), `L21 · D`, dot products and prefetching.

// Dense kernels index several arrays with the same counters.
#![allow(clippy::needless_range_loop)]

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
pub(super) use simd_dispatch;

/// Whether the kernels run their AVX2+FMA versions: the processor has both
/// and the environment variable `IPOPT_KKT_NO_SIMD` is not set (it forces
/// the baseline versions, to compare or to test them on any machine).
#[cfg(target_arch = "x86_64")]
pub(super) fn avx2_enabled() -> bool {
    static ENABLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ENABLED.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::env::var_os("IPOPT_KKT_NO_SIMD").is_none()
    })
}

/// The arithmetic of the kernels, by instruction set.
pub(super) trait Arith {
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
pub(super) fn block_loops<A: Arith>(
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
pub(super) struct Fused;

/// Two roundings, for processors without FMA.
pub(super) struct Plain;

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
pub(super) unsafe fn block_avx2(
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

/// Rows and columns of the register blocks of the update `U = −W L21ᵀ`.
pub(super) const BLOCK: usize = 4;

/// `W = L21 · D` for a factorised front: its rows from `row0` down (`m =
/// nrows − row0` of them) in its first `k` (eliminated) columns, times their
/// 1×1 and 2×2 pivots; column-major with leading dimension `m` rounded up to
/// [`BLOCK`] (padding rows are zero), for [`minus_w_lt`].
#[inline(always)]
pub(super) fn scale_by_d(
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
pub(super) fn minus_w_lt<A: Arith>(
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

/// How far (in entries) the solve fetches the factor ahead of the front it
/// works on: the fronts lie one after the other in postorder, the forward
/// pass walks them up and the backward pass down. At N = 10240 (31 MB of
/// factor) the two passes took 3.5 + 5.3 ms without it and 3.1 + 4.0 ms with
/// 2048 entries (512: 3.4 + 4.4; 8192: 3.2 + 4.1); at N ≤ 2560 no change.
pub(super) const PREFETCH_DISTANCE: usize = 2048;

/// Factors of at most this many entries (4 MiB; the paper task's up to N =
/// 640) are solved without [`prefetch`]: its hints cost instructions and
/// saved no time at such sizes.
pub(super) const PREFETCH_FROM: usize = 1 << 19;

/// Asks the processor to fetch `v[start..start + len]` (clipped to `v`) into
/// its caches: one hint per cache line of 8 entries.
#[inline(always)]
pub(super) fn prefetch(v: &[f64], start: usize, len: usize) {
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
pub(super) fn dot<A: Arith>(a: &[f64], b: &[f64]) -> f64 {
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
pub(super) fn add_columns(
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
