//! The string choices of the Python API (`model="implicit"`), read by the
//! libraries' own deserialisers so that the names are the spec's.

use pyo3::exceptions::PyValueError;
use pyo3::PyResult;

/// `value` as the choice `T` (`what` names the argument in errors).
pub fn choice<T: serde::de::DeserializeOwned>(
    what: &str,
    value: &str,
    names: &[&str],
) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(value.into())).map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: {value:?} is not one of {}",
            names.join(", ")
        ))
    })
}

pub fn formulation(value: &str) -> PyResult<wip_plan::Formulation> {
    choice("model", value, &["explicit", "implicit"])
}

pub fn hessian(value: &str) -> PyResult<wip_plan::HessianKind> {
    choice("hessian", value, &["exact", "lbfgs"])
}

pub fn linear_solver(value: &str) -> PyResult<wip_plan::LinearSolverKind> {
    choice("linear_solver", value, wip_plan::LINEAR_SOLVER_NAMES)
}

pub fn kinematics(value: &str) -> PyResult<wip_model::Kinematics> {
    choice("kinematics", value, &["paper", "rolling"])
}

pub fn controller(value: &str) -> PyResult<wip_track::ControllerKind> {
    value
        .parse()
        .map_err(|e: wip_format::UnknownChoice| PyValueError::new_err(format!("controller: {e}")))
}
