//! `wip.Model`: the variational model (MODEL.md), one step at a time or a
//! whole trajectory's dynamics constraints with their sparse Jacobian, for
//! users who build their own NLPs; `wip.pack` / `wip.unpack` for the NLP
//! vector's layout.

use crate::arrays::{fixed, rows_array, table, vector_array};
use crate::errors;
use crate::spec::{dict_json, to_python};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use wip_model::batch::BatchDynamics;
use wip_model::layout::Layout;
use wip_model::state::{NU, NX};
use wip_model::{ModelError, ParamOverrides, Params};

/// The WIP's variational model for one robot.
///
/// `Model(params=None, kinematics="paper")`: `params` is a dict of any of
/// MODEL.md's names (`rw`, `mb`, `IByy`, ...; the others the default
/// robot's), a params JSON file, or `None` for MODEL.md's robot. Invalid
/// values raise `wip.ParamsError` naming the parameter.
///
/// States are 9 numbers (x, y, θ, α, φ1, φ2, vα, vφ1, vφ2), torques 2
/// (τ1, τ2). A trajectory's NLP vector `z` is node by node `[x_k, u_k]`,
/// the last node a state only (`wip.pack`): 11 N + 9 numbers, and the
/// dynamics rows of step k are rows 9k .. 9k + 8.
///
/// >>> m = wip.Model({"mb": 0.3})
/// >>> x1 = m.step(np.zeros(9), [1e-3, 1e-3], 0.05)
/// >>> m.residuals(np.array([np.zeros(9), x1]), [[1e-3, 1e-3]], 0.05)  # zeros
#[pyclass(module = "wip", name = "Model", frozen)]
pub struct Model {
    model: wip_model::Model,
}

fn params_of(py: Python<'_>, params: Option<&Bound<'_, PyAny>>) -> PyResult<Params> {
    let Some(params) = params else {
        return Ok(Params::default());
    };
    if params.hasattr("keys")? {
        let text = dict_json(py, params, "ParamsError")?;
        return resolve(&text).map_err(|e| dict_params_error(py, &text, &e));
    }
    let Ok(path) = params.extract::<PathBuf>() else {
        return Err(PyTypeError::new_err(
            "params: a dict of MODEL.md's names or a params file",
        ));
    };
    let text = wip_format::read_text(&path).map_err(|e| {
        errors::os_error(
            py,
            &e,
            format!("cannot read {}: {e}", path.display()),
            &path,
        )
    })?;
    resolve(&text).map_err(|e| errors::model_error(py, &e, Some(&path)))
}

/// Parameters from their JSON, MODEL.md's robot's where not given.
fn resolve(text: &str) -> Result<Params, ModelError> {
    ParamOverrides::from_json_str(text)?.resolve()
}

/// The error of a dict of parameters, named by its key: the parser's line
/// and column are of the text made from the dict, so a key it rejects (an
/// unknown name, a string for a number) is found by reading each key alone.
fn dict_params_error(py: Python<'_>, text: &str, e: &ModelError) -> PyErr {
    if let (ModelError::Json(_), Ok(serde_json::Value::Object(map))) =
        (e, serde_json::from_str(text))
    {
        for (key, value) in map {
            let alone = serde_json::Value::Object([(key.clone(), value)].into_iter().collect());
            if let Err(ModelError::Json(j)) = ParamOverrides::from_json_str(&alone.to_string()) {
                let full = j.inner().to_string();
                let message = format!("parameter `{key}`: {}", errors::split_position(&full).0);
                return errors::raise(py, "ParamsError", message, errors::At::field(key));
            }
        }
    }
    errors::model_error(py, e, None)
}

/// The trajectory's NLP vector from (N+1, 9) states and (N, 2) torques.
fn packed(
    states: PyArrayLike2<'_, f64, AllowTypeChange>,
    controls: PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<(Layout, Vec<f64>)> {
    let controls = table::<NU>(controls, "controls", None)?;
    let states = table::<NX>(states, "states", Some(controls.len() + 1))?;
    if controls.is_empty() {
        return Err(PyValueError::new_err("controls: at least one step"));
    }
    let layout = Layout::new(controls.len());
    Ok((layout, layout.pack(&states, &controls)))
}

/// The model of `params` as `Model(params)` takes them (the paper's kinematics).
pub fn model_of(py: Python<'_>, params: Option<&Bound<'_, PyAny>>) -> PyResult<wip_model::Model> {
    wip_model::Model::new(params_of(py, params)?).map_err(|e| errors::model_error(py, &e, None))
}

impl Model {
    fn batch(&self, model: &str, h: f64, n: usize) -> PyResult<BatchDynamics> {
        let formulation = crate::choices::formulation(model)?;
        Ok(BatchDynamics::new(self.model.clone(), formulation, h, n))
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (params=None, kinematics="paper"))]
    fn new(py: Python<'_>, params: Option<&Bound<'_, PyAny>>, kinematics: &str) -> PyResult<Model> {
        let mut p = params_of(py, params)?;
        p.kinematics = crate::choices::kinematics(kinematics)?;
        let model = wip_model::Model::new(p).map_err(|e| errors::model_error(py, &e, None))?;
        Ok(Model { model })
    }

    /// The robot's parameters (MODEL.md's names, SI units) and its kinematics.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, self.model.params())
    }

    /// One step of the explicit model (16)-(18): the state after `h` seconds
    /// under torques `tau` held over the step. Raises `wip.StepError` when
    /// the step has no real solution.
    ///
    /// >>> wip.Model().step(np.zeros(9), [0.01, 0.01], 0.05)[0] > 0
    /// True
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: PyArrayLike1<'py, f64, AllowTypeChange>,
        tau: PyArrayLike1<'py, f64, AllowTypeChange>,
        h: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, u) = (fixed::<NX>(state, "state")?, fixed::<NU>(tau, "tau")?);
        let next = self
            .model
            .explicit_step(h, &x, &u)
            .map_err(|e| errors::step_error(py, &e))?;
        Ok(next.to_vec().into_pyarray(py))
    }

    /// The explicit model rolled out from `state` under `controls` (N, 2): (N+1, 9) states.
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        state: PyArrayLike1<'py, f64, AllowTypeChange>,
        controls: PyArrayLike2<'py, f64, AllowTypeChange>,
        h: f64,
    ) -> PyResult<Py<PyArray2<f64>>> {
        let x = fixed::<NX>(state, "state")?;
        let u = table::<NU>(controls, "controls", None)?;
        let states = self
            .model
            .rollout(h, &x, &u)
            .map_err(|e| errors::step_error(py, &e))?;
        Ok(rows_array(py, states))
    }

    /// The implicit model's residual (15) of one step: zero exactly when
    /// `next_state` is the step from `state` under `tau`.
    fn implicit_residual<'py>(
        &self,
        py: Python<'py>,
        state: PyArrayLike1<'py, f64, AllowTypeChange>,
        tau: PyArrayLike1<'py, f64, AllowTypeChange>,
        next_state: PyArrayLike1<'py, f64, AllowTypeChange>,
        h: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, u) = (fixed::<NX>(state, "state")?, fixed::<NU>(tau, "tau")?);
        let xn = fixed::<NX>(next_state, "next_state")?;
        Ok(self
            .model
            .implicit_residual(h, &x, &u, &xn)
            .to_vec()
            .into_pyarray(py))
    }

    /// The energy ½ vᵀ M(α) v + mb b g cos α of a state (J).
    fn energy(&self, state: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<f64> {
        Ok(self.model.energy(&fixed::<NX>(state, "state")?))
    }

    /// Every dynamics residual of a trajectory: (9N,) for (N+1, 9) `states`
    /// and (N, 2) `controls` at step `h`, with the explicit or the implicit
    /// model (the planner's constraints, unscaled).
    #[pyo3(signature = (states, controls, h, *, model="explicit"))]
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        states: PyArrayLike2<'py, f64, AllowTypeChange>,
        controls: PyArrayLike2<'py, f64, AllowTypeChange>,
        h: f64,
        model: &str,
    ) -> PyResult<Py<PyArray1<f64>>> {
        let (layout, z) = packed(states, controls)?;
        let batch = self.batch(model, h, layout.n_steps())?;
        let mut out = vec![0.0; batch.n_constraints()];
        batch
            .residuals(&z, &mut out)
            .map_err(|e| errors::step_error(py, &e))?;
        Ok(vector_array(py, out))
    }

    /// The residuals' exact Jacobian with respect to `z = wip.pack(states,
    /// controls)`, in coordinate form: `wip.Coo(rows, cols, values, shape)`
    /// (int64 indices, float64 values, shape (9N, 11N + 9); the pattern is
    /// the same at every point), or with `format="scipy"` a
    /// `scipy.sparse.coo_array` (SciPy must be installed).
    ///
    /// >>> J = m.jacobian(states, controls, 0.05, format="scipy").tocsr()
    #[pyo3(signature = (states, controls, h, *, model="explicit", format="coo"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        states: PyArrayLike2<'py, f64, AllowTypeChange>,
        controls: PyArrayLike2<'py, f64, AllowTypeChange>,
        h: f64,
        model: &str,
        format: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        if format != "coo" && format != "scipy" {
            return Err(PyValueError::new_err(format!(
                "format: {format:?} is not one of coo, scipy"
            )));
        }
        let (layout, z) = packed(states, controls)?;
        let batch = self.batch(model, h, layout.n_steps())?;
        let (rows, cols) = batch.jacobian_structure();
        let index = |v: &[usize]| -> Vec<i64> { v.iter().map(|&i| i as i64).collect() };
        let (rows, cols) = (index(rows), index(cols));
        let mut values = vec![0.0; rows.len()];
        batch
            .jacobian_values(&z, &mut values)
            .map_err(|e| errors::step_error(py, &e))?;
        let coo = py.import("wip._sparse")?.getattr("Coo")?.call1((
            rows.into_pyarray(py),
            cols.into_pyarray(py),
            vector_array(py, values),
            (batch.n_constraints(), batch.n_vars()),
        ))?;
        if format == "scipy" {
            return coo.call_method0("to_scipy");
        }
        Ok(coo)
    }

    fn __repr__(&self) -> String {
        let p = self.model.params();
        format!(
            "Model(rw={}, dw={}, mw={}, mb={}, b={}, kinematics={:?})",
            p.rw, p.dw, p.mw, p.mb, p.b, p.kinematics
        )
    }
}

/// The NLP vector `z` of a trajectory: node by node `[x_k (9), u_k (2)]`,
/// then the final state (11 N + 9 numbers), the order of `Model.jacobian`'s columns.
#[pyfunction]
pub fn pack(
    py: Python<'_>,
    states: PyArrayLike2<'_, f64, AllowTypeChange>,
    controls: PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<Py<PyArray1<f64>>> {
    let (_, z) = packed(states, controls)?;
    Ok(vector_array(py, z))
}

/// A trajectory's states and controls as NumPy arrays.
type StatesAndControls = (Py<PyArray2<f64>>, Py<PyArray2<f64>>);

/// The states (N+1, 9) and controls (N, 2) of an NLP vector `z` (11 N + 9 numbers).
#[pyfunction]
pub fn unpack(
    py: Python<'_>,
    z: PyArrayLike1<'_, f64, AllowTypeChange>,
) -> PyResult<StatesAndControls> {
    let z = z.as_array().to_vec();
    let n = z.len().saturating_sub(NX) / (NX + NU);
    if n == 0 || Layout::new(n).n_vars() != z.len() {
        return Err(PyValueError::new_err(format!(
            "z: {} numbers is not 11 N + 9 for any N ≥ 1",
            z.len()
        )));
    }
    let (states, controls) = Layout::new(n).unpack(&z);
    Ok((rows_array(py, states), rows_array(py, controls)))
}
