//! `wip.Spec`: a planning spec read and checked as `wip plan` reads it.

use crate::errors::{self, Located};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// A planning spec, validated (the waypoints, the robot, the bounds, the
/// solver settings of `wip plan`'s JSON spec: docs/CONTRACTS.md).
///
/// `Spec(source)` takes a dict, a JSON string (text that starts with `{`)
/// or a path (`str` or `os.PathLike`). Relative paths inside it (a
/// `params` file, a warm-start plan) are taken from the spec file's folder,
/// or from the current folder for a dict or text. Errors raise
/// `wip.SpecError` with `.path` (the field path, `waypoints[1].t`), `.line`
/// and `.column` (1-based, in the file or text; `None` for a dict), `.file`
/// and the message `wip plan` prints.
///
/// >>> spec = wip.Spec("examples/paper-4-waypoints.json")
/// >>> spec.n_steps, spec.h
/// (160, 0.05)
/// >>> heavy = spec.with_overrides({"params": {"mb": 0.3}})
#[pyclass(module = "wip", name = "Spec", frozen)]
#[derive(Clone)]
pub struct Spec {
    pub spec: wip_plan::Spec,
    /// The spec's file, if read from one.
    pub file: Option<PathBuf>,
    /// The folder its relative paths are taken from.
    base: PathBuf,
    /// Whether its errors' lines are the user's.
    pub located: Located,
}

impl Spec {
    fn read_file(py: Python<'_>, path: PathBuf) -> PyResult<Spec> {
        let spec = wip_plan::Spec::from_file(&path)
            .map_err(|e| errors::spec_error(py, &e, Located::Text, None))?;
        Ok(Spec {
            spec,
            base: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            file: Some(path),
            located: Located::Text,
        })
    }

    fn read_text(py: Python<'_>, text: &str, located: Located) -> PyResult<Spec> {
        let base = PathBuf::new();
        let spec = wip_plan::Spec::from_json_str(text, &base)
            .map_err(|e| errors::spec_error(py, &e, located, None))?;
        Ok(Spec {
            spec,
            file: None,
            base,
            located,
        })
    }

    /// A spec from anything `Spec(...)` takes, or a `Spec` itself.
    pub fn from_any(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Spec> {
        if let Ok(spec) = source.cast::<Spec>() {
            return Ok(spec.get().clone());
        }
        if let Ok(text) = source.extract::<String>() {
            return if text.trim_start().starts_with('{') {
                Spec::read_text(py, &text, Located::Text)
            } else {
                Spec::read_file(py, PathBuf::from(text))
            };
        }
        if source.hasattr("__fspath__")? {
            return Spec::read_file(py, source.extract::<PathBuf>()?);
        }
        if source.hasattr("keys")? {
            let text = dict_json(py, source, "SpecError")?;
            return Spec::read_text(py, &text, Located::Dict);
        }
        Err(PyTypeError::new_err(format!(
            "a spec is a dict, a JSON string or a path, not {}",
            source.get_type().name()?
        )))
    }

    /// Where it was read from, for messages.
    pub fn origin(&self) -> String {
        self.file
            .as_ref()
            .map_or("spec".into(), |f| f.display().to_string())
    }
}

/// A mapping as JSON text, numbers checked finite with the field named
/// (python/wip/_convert.py); a non-finite number raises the exception
/// `error` of python/wip/_errors.py (`"SpecError"`, `"ParamsError"`, ...).
pub fn dict_json(py: Python<'_>, value: &Bound<'_, PyAny>, error: &str) -> PyResult<String> {
    py.import("wip._convert")?
        .getattr("to_json")?
        .call1((value, error))?
        .extract()
}

/// A library value (serde) as the Python value of its JSON.
pub fn to_python<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    py.import("json")?.getattr("loads")?.call1((text,))
}

#[pymethods]
impl Spec {
    #[new]
    fn new(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Spec> {
        Spec::from_any(py, source)
    }

    /// Read a spec file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Spec> {
        Spec::read_file(py, path)
    }

    /// Read a spec from JSON text.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Spec> {
        Spec::read_text(py, text, Located::Text)
    }

    /// A spec from a dict (the JSON spec's fields).
    #[staticmethod]
    fn from_dict(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<Spec> {
        Spec::read_text(py, &dict_json(py, value, "SpecError")?, Located::Dict)
    }

    /// This spec with `overrides` merged in, objects key by key (as a batch
    /// job's `overrides`: `{"params": {"mb": 0.3}, "bounds": {"tau_max":
    /// 0.15}}`; a `params` file is merged into, not replaced), checked again.
    ///
    /// >>> spec.with_overrides({"model": "implicit", "params": {"mb": 0.3}}).model
    /// 'implicit'
    fn with_overrides(&self, py: Python<'_>, overrides: &Bound<'_, PyAny>) -> PyResult<Spec> {
        let over: serde_json::Value = serde_json::from_str(&dict_json(py, overrides, "SpecError")?)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        let serde_json::Value::Object(over) = over else {
            return Err(PyTypeError::new_err(
                "overrides are a dict of the spec's fields",
            ));
        };
        let mut value = serde_json::to_value(&self.spec.raw)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        for (k, o) in &over {
            let slot = &mut value[k.as_str()];
            if let (true, serde_json::Value::String(name), serde_json::Value::Object(_)) = (
                wip_batch::inputs::FILE_FIELDS.contains(&k.as_str()),
                &*slot,
                o,
            ) {
                *slot = wip_batch::inputs::read_object(&self.base.join(name))
                    .map_err(|e| errors::input_error(py, &e))?;
            }
            wip_batch::inputs::merge_json(slot, o);
        }
        let text = serde_json::to_string_pretty(&value)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        let spec = wip_plan::Spec::from_json_str(&text, &self.base)
            .map_err(|e| errors::spec_error(py, &e, Located::Dict, None))?;
        Ok(Spec {
            spec,
            file: None,
            base: self.base.clone(),
            located: Located::Dict,
        })
    }

    /// Time step h (s).
    #[getter]
    fn h(&self) -> f64 {
        self.spec.h
    }

    /// Number of steps N (the goal is at node N).
    #[getter]
    fn n_steps(&self) -> usize {
        self.spec.n_steps
    }

    /// The horizon N h (s), before any free-time scaling.
    #[getter]
    fn duration(&self) -> f64 {
        self.spec.n_steps as f64 * self.spec.h
    }

    /// The model of the dynamics constraints: "explicit" or "implicit".
    #[getter]
    fn model(&self) -> &'static str {
        self.spec.model.name()
    }

    /// Second derivatives: "exact" or "lbfgs".
    #[getter]
    fn hessian(&self) -> &'static str {
        self.spec.hessian.name()
    }

    /// The initial guess: "consistent", "interpolate" or "plan:PATH".
    #[getter]
    fn init(&self) -> String {
        self.spec.init.to_text()
    }

    /// The linear solver of IPOPT's KKT systems: "builtin" or "mumps".
    #[getter]
    fn linear_solver(&self) -> &'static str {
        self.spec.solver.linear_solver.ipopt().name()
    }

    /// The solve's wall-clock limit (s), if any.
    #[getter]
    fn time_limit(&self) -> Option<f64> {
        self.spec.solver.time_limit
    }

    /// The robot's parameters (MODEL.md's names, SI units) and its kinematics.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.spec.params)
    }

    /// The parameters the spec did not give (the default robot's were used).
    #[getter]
    fn params_defaulted(&self) -> Vec<&'static str> {
        self.spec.params_defaulted.clone()
    }

    /// The spec's file, or `None` for a dict or text.
    #[getter]
    fn file(&self) -> Option<String> {
        self.file.as_ref().map(|f| f.display().to_string())
    }

    /// The spec as written (its JSON as a dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.spec.raw)
    }

    /// The spec as written, as JSON text.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.spec.raw)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Spec({}: {} steps of {} s, {} model)",
            self.origin(),
            self.spec.n_steps,
            self.spec.h,
            self.spec.model.name()
        )
    }
}
