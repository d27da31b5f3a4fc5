//! Small dense kernels on column-major storage, for the blocks of one stage
//! (a few to a dozen rows). nalgebra's general products go through a
//! packing GEMM whose set-up costs more than these blocks' arithmetic
//! (`cargo bench -p wip-ocp --bench riccati` measures the recursion); these
//! loops run down contiguous columns, which the compiler vectorises.

/// A column-major view: `rows × cols`, column `j` at `data[j * ld..]`.
#[derive(Clone, Copy)]
pub(crate) struct View<'a> {
    pub data: &'a [f64],
    pub ld: usize,
    pub rows: usize,
    pub cols: usize,
}

/// A mutable column-major view.
pub(crate) struct ViewMut<'a> {
    pub data: &'a mut [f64],
    pub ld: usize,
    pub rows: usize,
    pub cols: usize,
}

impl<'a> View<'a> {
    /// The whole of a matrix.
    pub fn of(m: &'a nalgebra::DMatrix<f64>) -> View<'a> {
        View {
            data: m.as_slice(),
            ld: m.nrows(),
            rows: m.nrows(),
            cols: m.ncols(),
        }
    }

    /// Columns `c0..c0 + n`.
    pub fn columns(self, c0: usize, n: usize) -> View<'a> {
        View {
            data: &self.data[(c0 * self.ld).min(self.data.len())..],
            cols: n,
            ..self
        }
    }

    /// The top `r` rows.
    pub fn top(self, r: usize) -> View<'a> {
        View { rows: r, ..self }
    }

    #[inline(always)]
    fn col(&self, j: usize) -> &'a [f64] {
        &self.data[j * self.ld..j * self.ld + self.rows]
    }
}

impl<'a> ViewMut<'a> {
    /// The whole of a matrix.
    pub fn of(m: &'a mut nalgebra::DMatrix<f64>) -> ViewMut<'a> {
        let (ld, cols) = (m.nrows(), m.ncols());
        ViewMut {
            data: m.as_mut_slice(),
            ld,
            rows: ld,
            cols,
        }
    }

    /// The top-left `r × c` block.
    pub fn block(self, r: usize, c: usize) -> ViewMut<'a> {
        ViewMut {
            rows: r,
            cols: c,
            ..self
        }
    }

    #[inline(always)]
    fn col_mut(&mut self, j: usize) -> &mut [f64] {
        let ld = self.ld;
        &mut self.data[j * ld..j * ld + self.rows]
    }
}

/// `C = β C + A B` (`A`: m × k, `B`: k × n).
pub(crate) fn gemm_nn(beta: f64, a: View, b: View, mut c: ViewMut) {
    debug_assert!(a.rows == c.rows && b.cols == c.cols && a.cols == b.rows);
    for j in 0..c.cols {
        let bj = b.col(j);
        let cj = c.col_mut(j);
        if beta == 0.0 {
            cj.fill(0.0);
        } else if beta != 1.0 {
            cj.iter_mut().for_each(|v| *v *= beta);
        }
        for (l, &blj) in bj.iter().enumerate() {
            if blj != 0.0 {
                for (ci, ai) in cj.iter_mut().zip(a.col(l)) {
                    *ci += ai * blj;
                }
            }
        }
    }
}

/// `C = β C + Aᵀ B` (`A`: k × m, `B`: k × n).
pub(crate) fn gemm_tn(beta: f64, a: View, b: View, mut c: ViewMut) {
    debug_assert!(a.cols == c.rows && b.cols == c.cols && a.rows == b.rows);
    for j in 0..c.cols {
        let bj = b.col(j);
        let cj = c.col_mut(j);
        for (i, ci) in cj.iter_mut().enumerate() {
            let s: f64 = a.col(i).iter().zip(bj).map(|(x, y)| x * y).sum();
            *ci = if beta == 0.0 { s } else { beta * *ci + s };
        }
    }
}

/// `y = β y + A x`.
pub(crate) fn gemv_n(beta: f64, a: View, x: &[f64], y: &mut [f64]) {
    debug_assert!(a.rows == y.len() && a.cols == x.len());
    if beta == 0.0 {
        y.fill(0.0);
    } else if beta != 1.0 {
        y.iter_mut().for_each(|v| *v *= beta);
    }
    for (l, &xl) in x.iter().enumerate() {
        for (yi, ai) in y.iter_mut().zip(a.col(l)) {
            *yi += ai * xl;
        }
    }
}

/// `y = β y + Aᵀ x`.
pub(crate) fn gemv_t(beta: f64, a: View, x: &[f64], y: &mut [f64]) {
    debug_assert!(a.cols == y.len() && a.rows == x.len());
    for (i, yi) in y.iter_mut().enumerate() {
        let s: f64 = a.col(i).iter().zip(x).map(|(p, q)| p * q).sum();
        *yi = if beta == 0.0 { s } else { beta * *yi + s };
    }
}
