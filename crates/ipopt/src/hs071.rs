//! HS071, IPOPT's own example problem: a smoke test of the set-up
//! (`wip hs071`, `wip doctor`) with a documented optimum.

use crate::{BasicProblem, ConstrainedProblem};

/// min x1 x4 (x1 + x2 + x3) + x3  s.t.  x1 x2 x3 x4 >= 25,  Σ xi² = 40,
/// 1 <= x <= 5, from x0 = (1, 5, 5, 1) (Hock & Schittkowski problem 71).
#[derive(Debug, Clone, Copy, Default)]
pub struct Hs071;

impl Hs071 {
    /// The optimum printed by IPOPT's documentation of this example.
    pub const X_STAR: [f64; 4] = [1.0, 4.742_999_63, 3.821_149_98, 1.379_408_29];
    /// The optimal objective value.
    pub const F_STAR: f64 = 17.014_017_14;
    /// The constraint multipliers at the optimum (IPOPT's sign convention).
    pub const LAMBDA_STAR: [f64; 2] = [-0.552_293_66, 0.161_468_56];
}

impl BasicProblem for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.fill(1.0);
        x_u.fill(5.0);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
        true
    }
    fn objective(&mut self, x: &[f64], _new_x: bool, obj: &mut f64) -> bool {
        *obj = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
        true
    }
    fn objective_grad(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        g[0] = x[0] * x[3] + x[3] * (x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        true
    }
}

impl ConstrainedProblem for Hs071 {
    fn num_constraints(&self) -> usize {
        2
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        8
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        g_l.copy_from_slice(&[25.0, 40.0]);
        g_u.copy_from_slice(&[f64::INFINITY, 40.0]);
        true
    }
    fn constraint(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
        true
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        // Dense 2 x 4, row by row.
        for (k, (r, c)) in rows.iter_mut().zip(cols.iter_mut()).enumerate() {
            *r = (k / 4) as i32;
            *c = (k % 4) as i32;
        }
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], _new_x: bool, v: &mut [f64]) -> bool {
        v[0] = x[1] * x[2] * x[3];
        v[1] = x[0] * x[2] * x[3];
        v[2] = x[0] * x[1] * x[3];
        v[3] = x[0] * x[1] * x[2];
        for k in 0..4 {
            v[4 + k] = 2.0 * x[k];
        }
        true
    }
    fn num_hessian_non_zeros(&self) -> usize {
        10
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        // Lower triangle, row by row: (0,0) (1,0) (1,1) (2,0) ...
        let mut k = 0;
        for r in 0..4 {
            for c in 0..=r {
                rows[k] = r;
                cols[k] = c;
                k += 1;
            }
        }
        true
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        _new_x: bool,
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> bool {
        v[0] = s * 2.0 * x[3] + l[1] * 2.0;
        v[1] = s * x[3] + l[0] * x[2] * x[3];
        v[2] = l[1] * 2.0;
        v[3] = s * x[3] + l[0] * x[1] * x[3];
        v[4] = l[0] * x[0] * x[3];
        v[5] = l[1] * 2.0;
        v[6] = s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
        v[7] = s * x[0] + l[0] * x[0] * x[2];
        v[8] = s * x[0] + l[0] * x[0] * x[1];
        v[9] = l[1] * 2.0;
        true
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index loops mirror the maths
mod tests {
    use super::*;

    /// The analytic gradient and Jacobian against central differences.
    #[test]
    fn derivatives_match_finite_differences() {
        let mut p = Hs071;
        let x = [1.3, 4.1, 3.7, 1.9];
        let h = 1e-6;
        let mut grad = [0.0; 4];
        p.objective_grad(&x, true, &mut grad);
        let mut jac = [0.0; 8];
        p.constraint_jacobian_values(&x, true, &mut jac);
        for j in 0..4 {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let (mut fp, mut fm) = (0.0, 0.0);
            p.objective(&xp, true, &mut fp);
            p.objective(&xm, true, &mut fm);
            assert!(((fp - fm) / (2.0 * h) - grad[j]).abs() < 1e-6, "df/dx{j}");
            let (mut gp, mut gm) = ([0.0; 2], [0.0; 2]);
            p.constraint(&xp, true, &mut gp);
            p.constraint(&xm, true, &mut gm);
            for i in 0..2 {
                assert!(
                    ((gp[i] - gm[i]) / (2.0 * h) - jac[4 * i + j]).abs() < 1e-6,
                    "dg{i}/dx{j}"
                );
            }
        }
    }

    /// The Hessian of the Lagrangian against differences of its gradient.
    #[test]
    fn hessian_matches_differences_of_the_lagrangian_gradient() {
        let mut p = Hs071;
        let (x, s, l) = ([1.3, 4.1, 3.7, 1.9], 0.7, [-0.4, 1.3]);
        let mut grad_lagrangian = |x: &[f64; 4]| {
            let (mut gf, mut jac) = ([0.0; 4], [0.0; 8]);
            p.objective_grad(x, true, &mut gf);
            p.constraint_jacobian_values(x, true, &mut jac);
            let mut out = [0.0; 4];
            for j in 0..4 {
                out[j] = s * gf[j] + l[0] * jac[j] + l[1] * jac[4 + j];
            }
            out
        };
        let h = 1e-6;
        let mut dense = [[0.0; 4]; 4];
        for c in 0..4 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let (gp, gm) = (grad_lagrangian(&xp), grad_lagrangian(&xm));
            for r in 0..4 {
                dense[r][c] = (gp[r] - gm[r]) / (2.0 * h);
            }
        }
        let (mut rows, mut cols, mut vals) = ([0; 10], [0; 10], [0.0; 10]);
        p.hessian_indices(&mut rows, &mut cols);
        p.hessian_values(&x, true, s, &l, &mut vals);
        for k in 0..10 {
            let (r, c) = (rows[k] as usize, cols[k] as usize);
            assert!(r >= c);
            assert!(
                (dense[r][c] - vals[k]).abs() < 1e-5,
                "H[{r}][{c}] = {} vs {}",
                vals[k],
                dense[r][c]
            );
        }
    }
}
