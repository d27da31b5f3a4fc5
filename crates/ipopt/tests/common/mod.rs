//! Test problems shared by the safe-layer tests.
#![allow(dead_code)] // each test file uses a different subset

use ipopt::{BasicProblem, ConstrainedProblem};

/// HS071's documented optimum (IPOPT's example output).
pub const HS071_X: [f64; 4] = ipopt::Hs071::X_STAR;
/// HS071's optimal objective.
pub const HS071_F: f64 = ipopt::Hs071::F_STAR;
/// HS071's constraint multipliers (IPOPT's sign convention).
pub const HS071_LAMBDA: [f64; 2] = ipopt::Hs071::LAMBDA_STAR;

/// A fault to inject into one callback of [`Hs071`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// Panic on the k-th call (1-based) of the named callback.
    PanicAt(&'static str, usize),
    /// Write NaN at this output index of the named callback, always.
    NanAt(&'static str, usize),
    /// The named callback returns `false`, always.
    ReturnFalse(&'static str),
}

/// The crate's [`ipopt::Hs071`] (min x1 x4 (x1 + x2 + x3) + x3  s.t.
/// x1 x2 x3 x4 >= 25,  Σ xi² = 40,  1 <= x <= 5) with faults, call counts,
/// starts, multipliers and corrupted structures to inject.
#[derive(Default)]
pub struct Hs071 {
    pub fault: Option<Fault>,
    /// Calls of each evaluation callback, in the order f, grad_f, g, jac_g, h.
    pub calls: [usize; 5],
    /// Starting point (IPOPT's example start when `None`).
    pub start: Option<[f64; 4]>,
    /// Warm-start multipliers (z_l, z_u, lambda).
    pub multipliers: Option<([f64; 4], [f64; 4], [f64; 2])>,
    /// Structure corruption for the size tests.
    pub jac_col_override: Option<i32>,
    pub hessian_upper: bool,
    /// Upper bound of x2 below its lower bound.
    pub inverted_bounds: bool,
    /// The upper bound of every variable (5 when `None`).
    pub upper: Option<f64>,
    /// No upper bound on x4.
    pub x4_unbounded: bool,
}

impl Hs071 {
    /// Counts the call and applies the fault; the callback's return value.
    fn hit(&mut self, name: &'static str, slot: usize, out: &mut [f64]) -> bool {
        self.calls[slot] += 1;
        match self.fault {
            Some(Fault::PanicAt(n, k)) if n == name && self.calls[slot] == k => {
                panic!("injected panic in {name} (call {k})")
            }
            Some(Fault::NanAt(n, i)) if n == name => out[i] = f64::NAN,
            Some(Fault::ReturnFalse(n)) if n == name => return false,
            _ => {}
        }
        true
    }
}

impl BasicProblem for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.fill(1.0);
        x_u.fill(self.upper.unwrap_or(5.0));
        if self.x4_unbounded {
            x_u[3] = f64::INFINITY;
        }
        if self.inverted_bounds {
            x_u[2] = 0.5;
        }
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&self.start.unwrap_or([1.0, 5.0, 5.0, 1.0]));
        true
    }
    fn objective(&mut self, x: &[f64], new_x: bool, obj: &mut f64) -> bool {
        ipopt::Hs071.objective(x, new_x, obj) && self.hit("eval_f", 0, std::slice::from_mut(obj))
    }
    fn objective_grad(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool {
        ipopt::Hs071.objective_grad(x, new_x, g) && self.hit("eval_grad_f", 1, g)
    }
    fn initial_bound_multipliers(&self, z_l: &mut [f64], z_u: &mut [f64]) -> bool {
        match self.multipliers {
            Some((l, u, _)) => {
                z_l.copy_from_slice(&l);
                z_u.copy_from_slice(&u);
                true
            }
            None => false,
        }
    }
}

impl ConstrainedProblem for Hs071 {
    fn num_constraints(&self) -> usize {
        ipopt::Hs071.num_constraints()
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        ipopt::Hs071.num_constraint_jacobian_non_zeros()
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        ipopt::Hs071.constraint_bounds(g_l, g_u)
    }
    fn constraint(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool {
        ipopt::Hs071.constraint(x, new_x, g) && self.hit("eval_g", 2, g)
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        ipopt::Hs071.constraint_jacobian_indices(rows, cols);
        if let Some(c) = self.jac_col_override {
            cols[7] = c;
        }
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], new_x: bool, v: &mut [f64]) -> bool {
        ipopt::Hs071.constraint_jacobian_values(x, new_x, v) && self.hit("eval_jac_g", 3, v)
    }
    fn num_hessian_non_zeros(&self) -> usize {
        ipopt::Hs071.num_hessian_non_zeros()
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        ipopt::Hs071.hessian_indices(rows, cols);
        if self.hessian_upper {
            // The same entries named by the upper triangle.
            rows.swap_with_slice(cols);
        }
        true
    }
    fn hessian_values(&mut self, x: &[f64], new_x: bool, s: f64, l: &[f64], v: &mut [f64]) -> bool {
        ipopt::Hs071.hessian_values(x, new_x, s, l, v) && self.hit("eval_h", 4, v)
    }
    fn initial_constraint_multipliers(&self, lambda: &mut [f64]) -> bool {
        match self.multipliers {
            Some((_, _, l)) => {
                lambda.copy_from_slice(&l);
                true
            }
            None => false,
        }
    }
}

/// Asserts `a` and `b` agree to `tol`, naming `what`.
pub fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol,
            "{what}[{i}] = {x}, expected {y} (tol {tol})"
        );
    }
}
