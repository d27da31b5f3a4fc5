//! Reads a problem's sizes, bounds, starting point and sparsity structures and
//! checks them, so that IPOPT never reads outside a buffer.

use crate::error::DefinitionError;
use crate::ConstrainedProblem;

/// Everything IPOPT is given before the first evaluation, validated.
pub(crate) struct Definition {
    pub n: usize,
    pub m: usize,
    pub x_l: Vec<f64>,
    pub x_u: Vec<f64>,
    pub g_l: Vec<f64>,
    pub g_u: Vec<f64>,
    pub x0: Vec<f64>,
    pub z_l: Vec<f64>,
    pub z_u: Vec<f64>,
    pub lambda: Vec<f64>,
    pub jac_rows: Vec<i32>,
    pub jac_cols: Vec<i32>,
    /// Empty when the Hessian is approximated.
    pub hess_rows: Vec<i32>,
    pub hess_cols: Vec<i32>,
}

fn fits_i32(what: &'static str, value: usize) -> Result<(), DefinitionError> {
    if i32::try_from(value).is_ok() {
        Ok(())
    } else {
        Err(DefinitionError::TooLarge { what, value })
    }
}

fn declined(ok: bool, callback: &'static str) -> Result<(), DefinitionError> {
    if ok {
        Ok(())
    } else {
        Err(DefinitionError::CallbackDeclined { callback })
    }
}

fn finite(what: &'static str, v: &[f64]) -> Result<(), DefinitionError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(DefinitionError::NonFinite {
            what,
            index,
            value: v[index],
        }),
    }
}

/// Bounds may be infinite (no bound) but not NaN, and lower <= upper.
fn bounds_ok(
    what: &'static str,
    names: (&'static str, &'static str),
    l: &[f64],
    u: &[f64],
) -> Result<(), DefinitionError> {
    for (name, v) in [(names.0, l), (names.1, u)] {
        if let Some(index) = v.iter().position(|x| x.is_nan()) {
            return Err(DefinitionError::NonFinite {
                what: name,
                index,
                value: v[index],
            });
        }
    }
    match l.iter().zip(u).position(|(a, b)| a > b) {
        None => Ok(()),
        Some(index) => Err(DefinitionError::InvertedBounds {
            what,
            index,
            lower: l[index],
            upper: u[index],
        }),
    }
}

fn structure_ok(
    structure: &'static str,
    rows: &[i32],
    cols: &[i32],
    num_rows: usize,
    num_cols: usize,
    lower_triangle: bool,
) -> Result<(), DefinitionError> {
    for (entry, (&row, &col)) in rows.iter().zip(cols).enumerate() {
        let inside = usize::try_from(row).is_ok_and(|r| r < num_rows)
            && usize::try_from(col).is_ok_and(|c| c < num_cols);
        if !inside {
            return Err(DefinitionError::IndexOutOfRange {
                structure,
                entry,
                row,
                col,
                num_rows,
                num_cols,
            });
        }
        if lower_triangle && row < col {
            return Err(DefinitionError::NotLowerTriangular { entry, row, col });
        }
    }
    Ok(())
}

impl Definition {
    /// Asks the problem for everything and checks it; `exact_hessian` decides
    /// whether the Hessian structure is needed.
    pub fn read<P: ConstrainedProblem>(
        p: &P,
        exact_hessian: bool,
    ) -> Result<Definition, DefinitionError> {
        let n = p.num_variables();
        let m = p.num_constraints();
        let nnz_jac = p.num_constraint_jacobian_non_zeros();
        let nnz_h = if exact_hessian {
            p.num_hessian_non_zeros()
        } else {
            0
        };
        if n == 0 {
            return Err(DefinitionError::NoVariables);
        }
        fits_i32("num_variables", n)?;
        fits_i32("num_constraints", m)?;
        fits_i32("num_constraint_jacobian_non_zeros", nnz_jac)?;
        fits_i32("num_hessian_non_zeros", nnz_h)?;
        if m > 0 && nnz_jac == 0 {
            return Err(DefinitionError::EmptyJacobian { num_constraints: m });
        }
        if m == 0 && nnz_jac > 0 {
            return Err(DefinitionError::JacobianWithoutConstraints { nnz: nnz_jac });
        }

        let (mut x_l, mut x_u) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        declined(p.bounds(&mut x_l, &mut x_u), "bounds")?;
        bounds_ok("variable", ("x_l", "x_u"), &x_l, &x_u)?;

        let mut x0 = vec![0.0; n];
        declined(p.initial_point(&mut x0), "initial_point")?;
        finite("initial point", &x0)?;

        let (mut g_l, mut g_u) = (vec![f64::NEG_INFINITY; m], vec![f64::INFINITY; m]);
        if m > 0 {
            declined(p.constraint_bounds(&mut g_l, &mut g_u), "constraint_bounds")?;
            bounds_ok("constraint", ("g_l", "g_u"), &g_l, &g_u)?;
        }

        let (mut jac_rows, mut jac_cols) = (vec![0; nnz_jac], vec![0; nnz_jac]);
        if nnz_jac > 0 {
            declined(
                p.constraint_jacobian_indices(&mut jac_rows, &mut jac_cols),
                "constraint_jacobian_indices",
            )?;
            structure_ok("Jacobian", &jac_rows, &jac_cols, m, n, false)?;
        }

        let (mut hess_rows, mut hess_cols) = (vec![0; nnz_h], vec![0; nnz_h]);
        if nnz_h > 0 {
            declined(
                p.hessian_indices(&mut hess_rows, &mut hess_cols),
                "hessian_indices",
            )?;
            structure_ok("Hessian", &hess_rows, &hess_cols, n, n, true)?;
        }

        // Multipliers only matter for a warm start; zeros when the problem has none.
        let (mut z_l, mut z_u) = (vec![0.0; n], vec![0.0; n]);
        if p.initial_bound_multipliers(&mut z_l, &mut z_u) {
            finite("z_l", &z_l)?;
            finite("z_u", &z_u)?;
        } else {
            z_l.fill(0.0);
            z_u.fill(0.0);
        }
        let mut lambda = vec![0.0; m];
        if m > 0 && p.initial_constraint_multipliers(&mut lambda) {
            finite("lambda", &lambda)?;
        } else {
            lambda.fill(0.0);
        }

        Ok(Definition {
            n,
            m,
            x_l,
            x_u,
            g_l,
            g_u,
            x0,
            z_l,
            z_u,
            lambda,
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
        })
    }
}
