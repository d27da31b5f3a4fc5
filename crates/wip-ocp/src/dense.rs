//! Small dense kernels on columns padded to a fixed length `P` (a multiple
//! of 4), for the blocks of one stage. With the length known at compile time
//! the loops unroll and vectorise; the padding is kept at zero, so it never
//! changes a result. The recursion runs them inside `pulp`'s dispatch, which
//! compiles them for the processor's vector width (AVX2 where it has it);
//! they only multiply and add, in a fixed order, so every instruction set
//! gives the same bits (`riccati_vs_dense.rs` checks). General GEMMs
//! (nalgebra's, through `matrixmultiply`) spend more on packing than these
//! blocks' arithmetic; `cargo bench -p wip-ocp --bench riccati` measures the
//! recursion.

/// A column of a stage block, padded with zeros to `P`.
pub(crate) type Col<const P: usize> = [f64; P];

/// `y += s a`.
#[inline(always)]
pub(crate) fn axpy<const P: usize>(y: &mut Col<P>, a: &Col<P>, s: f64) {
    for i in 0..P {
        y[i] += a[i] * s;
    }
}

/// `aᵀ b`, summed in four lanes.
#[inline(always)]
pub(crate) fn dot<const P: usize>(a: &Col<P>, b: &Col<P>) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut i = 0;
    while i < P {
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
        i += 4;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// The first `len` entries of `src` into `dst`, the rest zero.
#[inline(always)]
pub(crate) fn load<const P: usize>(dst: &mut Col<P>, src: &[f64]) {
    dst[..src.len()].copy_from_slice(src);
    dst[src.len()..].fill(0.0);
}

/// `c[j] = Σ_l a[l] b[l][j]` for `j < cols`: `C = A B` with `B`'s columns
/// given as padded columns of coefficients (`b[j][l]` is `B_lj`), `l < k`.
#[inline(always)]
pub(crate) fn mul_cols<const P: usize>(c: &mut [Col<P>], a: &[Col<P>], b: &[Col<P>], k: usize) {
    for (cj, bj) in c.iter_mut().zip(b) {
        *cj = [0.0; P];
        for (al, &blj) in a[..k].iter().zip(bj.iter()) {
            if blj != 0.0 {
                axpy(cj, al, blj);
            }
        }
    }
}

/// The smallest supported padding for stage blocks of up to `n` rows.
pub(crate) fn padding_for(n: usize) -> Option<usize> {
    [8, 12, 16, 24, 32, 64].into_iter().find(|&p| p >= n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_ignore_the_padding_and_match_a_plain_loop() {
        let a: Vec<Col<8>> = (0..3)
            .map(|j| {
                let mut c = [0.0; 8];
                for (i, v) in c.iter_mut().take(5).enumerate() {
                    *v = (i * 3 + j) as f64 - 4.0;
                }
                c
            })
            .collect();
        let b: Vec<Col<8>> = (0..2)
            .map(|j| {
                let mut c = [0.0; 8];
                for (i, v) in c.iter_mut().take(3).enumerate() {
                    *v = 1.0 + (i + 2 * j) as f64;
                }
                c
            })
            .collect();
        let mut c = vec![[0.0; 8]; 2];
        mul_cols(&mut c, &a, &b, 3);
        for j in 0..2 {
            for i in 0..8 {
                let want: f64 = (0..3).map(|l| a[l][i] * b[j][l]).sum();
                assert_eq!(c[j][i], want);
            }
        }
        assert_eq!(
            dot(&a[0], &a[1]),
            (0..5).map(|i| a[0][i] * a[1][i]).sum::<f64>()
        );
        assert_eq!(padding_for(11), Some(12));
        assert_eq!(padding_for(65), None);
    }
}
