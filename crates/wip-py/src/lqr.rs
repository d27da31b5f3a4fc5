//! `wip.lqr_paper`: the paper's linearised model (21) and its LQR gain
//! (section 6.2), as `wip lqr --paper --json` reports them, with NumPy matrices.

use crate::errors;
use crate::spec::to_python;
use numpy::ndarray::Array2;
use numpy::{Complex64, IntoPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wip_track::lqr::{
    check_damping, design_paper_lqr, largest_stable_period, paper_gain_on_variational,
    sampled_stability, PAPER_Q,
};
use wip_track::nalgebra::DMatrix;

/// The control periods the sampled-data check takes (s), as `wip lqr --h`.
const PERIODS: (f64, f64) = (1e-6, 10.0);

fn matrix(py: Python<'_>, m: &DMatrix<f64>) -> Py<PyAny> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)])
        .into_pyarray(py)
        .into_any()
        .unbind()
}

/// The paper's LQR design on the linear model (21): state (d, α, θ, ḋ, α̇,
/// θ̇), input (τ1, τ2), `u = −K x`, `Q = diag(1500, 350, 0.1, 0, 0, 1)`,
/// `R = I`, for `params` (a dict of MODEL.md's names, a params file, or
/// MODEL.md's robot) with viscous damping `damping` (N m s/rad).
///
/// Returns a dict with the keys of `wip lqr --paper --json` (the same
/// numbers), its matrices as NumPy arrays: `A` (6, 6), `B` (6, 2), `K`
/// (2, 6), `Q_diag`, `R_diag`, `eigenvalues` (complex, of A − BK),
/// `riccati_residual`, `discrete_stable_at_h` (`h`, `spectral_radius`,
/// `stable`: the gain under a zero-order hold at period `h`),
/// `largest_stable_period` (s, or `None`), `on_variational_model_at_h`
/// (the gain on the variational model, which it does not hold up; see
/// wip-track's docs), and besides `Q`, `R` and `P` (the CARE solution).
///
/// >>> d = wip.lqr_paper()
/// >>> d["K"].shape, bool(np.all(d["eigenvalues"].real < 0))
/// ((2, 6), True)
#[pyfunction]
#[pyo3(signature = (params=None, *, damping=0.0, h=0.05))]
pub fn lqr_paper<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyAny>>,
    damping: f64,
    h: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(PERIODS.0..=PERIODS.1).contains(&h) {
        return Err(PyValueError::new_err(format!(
            "h {h}: the control period must be between {:e} and {} s",
            PERIODS.0, PERIODS.1
        )));
    }
    check_damping(damping).map_err(|m| PyValueError::new_err(format!("damping: {m}")))?;
    let model = crate::model::model_of(py, params)?;
    let d = design_paper_lqr(model.params(), damping)
        .map_err(|e| errors::track_error(py, &e, None, errors::Located::Text))?;
    let sampled = sampled_stability(&d.model, &d.k, h);
    let h_max = largest_stable_period(&d.model, &d.k, 1e-7, h);
    let rho = paper_gain_on_variational(&model, &d.k, h)
        .map_err(|e| errors::track_error(py, &e, None, errors::Located::Text))?;
    let eigenvalues: Vec<Complex64> = d
        .eigenvalues
        .iter()
        .map(|l| Complex64::new(l.re, l.im))
        .collect();
    let out = PyDict::new(py);
    out.set_item("design", "paper (CARE on the linear model (21))")?;
    out.set_item(
        "state_order",
        wip_track::linear::LINEAR_STATE_NAMES.to_vec(),
    )?;
    out.set_item("input_order", vec!["τ1", "τ2"])?;
    out.set_item("damping", damping)?;
    out.set_item("Q_diag", PAPER_Q.to_vec())?;
    out.set_item("R_diag", vec![1.0, 1.0])?;
    out.set_item("A", matrix(py, &d.model.a))?;
    out.set_item("B", matrix(py, &d.model.b))?;
    out.set_item("K", matrix(py, &d.k))?;
    out.set_item("Q", matrix(py, &d.q))?;
    out.set_item("R", matrix(py, &d.r))?;
    out.set_item("P", matrix(py, &d.p))?;
    out.set_item("eigenvalues", eigenvalues.into_pyarray(py))?;
    out.set_item("riccati_residual", d.riccati_residual)?;
    out.set_item("discrete_stable_at_h", to_python(py, &sampled)?)?;
    out.set_item("largest_stable_period", h_max)?;
    let variational = PyDict::new(py);
    variational.set_item("h", h)?;
    variational.set_item("spectral_radius", rho)?;
    variational.set_item("stable", rho < 1.0)?;
    out.set_item("on_variational_model_at_h", variational)?;
    Ok(out)
}
