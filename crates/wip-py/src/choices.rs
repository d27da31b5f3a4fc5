//! The string choices of the Python API (`model="implicit"`), read by the
//! libraries' own choice types, so that the names are the spec's and the
//! command line's.

use pyo3::exceptions::PyValueError;
use pyo3::PyResult;

/// `value` as the choice `T`; the error names the argument (`what`) first.
pub fn choice<T>(what: &str, value: &str) -> PyResult<T>
where
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    value
        .parse()
        .map_err(|e: T::Err| PyValueError::new_err(format!("{what}: {e}")))
}

pub fn formulation(value: &str) -> PyResult<wip_plan::Formulation> {
    choice("model", value)
}

pub fn hessian(value: &str) -> PyResult<wip_plan::HessianKind> {
    choice("hessian", value)
}

pub fn linear_solver(value: &str) -> PyResult<wip_plan::LinearSolverKind> {
    choice("linear_solver", value)
}

pub fn kinematics(value: &str) -> PyResult<wip_model::Kinematics> {
    choice("kinematics", value)
}

pub fn controller(value: &str) -> PyResult<wip_track::ControllerKind> {
    choice("controller", value)
}
