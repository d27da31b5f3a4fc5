//! Every library error as the package's exception (python/wip/_errors.py),
//! with the field path, line, column and file where the error has them,
//! and the message the `wip` command prints (without its `error: `).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// Where an error is: the field path, the line and column, the file.
#[derive(Debug, Default)]
pub struct At {
    pub path: Option<String>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub file: Option<String>,
}

impl At {
    pub fn field(path: impl Into<String>) -> At {
        At {
            path: Some(path.into()).filter(|p: &String| !p.is_empty()),
            ..At::default()
        }
    }

    pub fn in_file(self, file: Option<&Path>) -> At {
        At {
            file: file.map(|f| f.display().to_string()),
            ..self
        }
    }
}

/// The exception `class` of `wip._errors` with `message` and the place.
pub fn raise(py: Python<'_>, class: &str, message: impl Into<String>, at: At) -> PyErr {
    let message = message.into();
    let made = (|| -> PyResult<PyErr> {
        let cls = py.import("wip._errors")?.getattr(class)?;
        let kw = PyDict::new(py);
        kw.set_item("path", at.path)?;
        kw.set_item("line", at.line)?;
        kw.set_item("column", at.column)?;
        kw.set_item("file", at.file)?;
        Ok(PyErr::from_value(cls.call((message,), Some(&kw))?))
    })();
    made.unwrap_or_else(|e| e)
}

/// An `OSError` (its subclass for the errno: `FileNotFoundError`, ...) with
/// the library's message and the file.
pub fn os_error(py: Python<'_>, source: &std::io::Error, message: String, file: &Path) -> PyErr {
    let made = (|| -> PyResult<PyErr> {
        let os_error = py.import("builtins")?.getattr("OSError")?;
        let value = match source.raw_os_error() {
            Some(errno) => os_error.call1((errno, message, file.display().to_string()))?,
            None => os_error.call1((message,))?,
        };
        Ok(PyErr::from_value(value))
    })();
    made.unwrap_or_else(|e| e)
}

/// How a spec was given: its errors' lines and columns are the user's only
/// for a file or JSON text (a dict's are of the text made from it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Located {
    Text,
    Dict,
}

/// A spec error; `spec_file` names the spec's file for an error that does
/// not (one found after the spec was read, an IPOPT option's value), as the
/// command names it.
pub fn spec_error(
    py: Python<'_>,
    e: &wip_plan::SpecError,
    located: Located,
    spec_file: Option<&Path>,
) -> PyErr {
    use wip_plan::SpecError as E;
    let file = match e {
        E::InFile { path, .. } => Some(path.as_path()),
        _ => spec_file,
    };
    let (at, bare) = match e.inner() {
        E::Io { path, source } => return os_error(py, source, e.to_string(), path),
        E::Json {
            path,
            line,
            column,
            message,
        } => (
            At {
                line: Some(*line),
                column: Some(*column),
                ..At::field(path.clone())
            },
            message.clone(),
        ),
        E::Field {
            field, message, at, ..
        } => (
            At {
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                ..At::field(field.clone())
            },
            message.clone(),
        ),
        E::Referenced { field, .. } | E::ReferencedJson { field, .. } => {
            (At::field(field.clone()), e.inner().to_string())
        }
        E::Unreachable(_) | E::InFile { .. } => (At::default(), e.inner().to_string()),
    };
    if located == Located::Dict {
        // The text's lines are not the user's: the field and what is wrong.
        let message = match &at.path {
            Some(p) if !matches!(e.inner(), E::Referenced { .. } | E::ReferencedJson { .. }) => {
                format!("field `{p}`: {bare}")
            }
            _ => bare,
        };
        return raise(
            py,
            "SpecError",
            message,
            At::field(at.path.unwrap_or_default()),
        );
    }
    let message = match (e, file) {
        (E::InFile { .. }, _) | (_, None) => e.to_string(),
        (_, Some(f)) => format!("{}: {e}", f.display()),
    };
    raise(py, "SpecError", message, at.in_file(file))
}

/// A plan or track document that cannot be read.
pub fn format_error(py: Python<'_>, e: &wip_format::FormatError) -> PyErr {
    match e {
        wip_format::FormatError::Io { path, source } => os_error(py, source, e.to_string(), path),
        wip_format::FormatError::Invalid {
            origin,
            field,
            line,
            column,
            ..
        } => raise(
            py,
            "DocumentError",
            e.to_string(),
            At {
                line: Some(*line),
                column: Some(*column),
                file: Some(origin.clone()),
                ..At::field(field.clone())
            },
        ),
        // A plan on an unequal grid given to a reader that needs equal steps.
        wip_format::FormatError::UnequalSteps(_) => {
            raise(py, "DocumentError", e.to_string(), At::default())
        }
    }
}

/// A parser's message split from the place serde_json appends to it
/// (` at line L column C`), which the libraries keep in their messages.
pub fn split_position(message: &str) -> (&str, Option<(usize, usize)>) {
    let Some(i) = message.rfind(" at line ") else {
        return (message, None);
    };
    let place = message[i + " at line ".len()..]
        .split_once(" column ")
        .and_then(|(l, c)| Some((l.parse().ok()?, c.parse().ok()?)));
    match place {
        Some(place) => (&message[..i], Some(place)),
        None => (message, None),
    }
}

/// `message` and its place, without the place for a dict's text (its
/// lines are of the text made from the dict, not the user's).
fn placed(mut message: String, located: Located) -> (String, Option<(usize, usize)>) {
    let (bare, place) = split_position(&message);
    match located {
        Located::Text => (message, place),
        Located::Dict => {
            message.truncate(bare.len());
            (message, None)
        }
    }
}

/// Invalid robot parameters (the field is the parameter's name); `file`
/// is the params file they were read from, if any.
pub fn model_error(py: Python<'_>, e: &wip_model::ModelError, file: Option<&Path>) -> PyErr {
    let message = match file {
        Some(f) => format!("{}: {e}", f.display()),
        None => e.to_string(),
    };
    let at = match e {
        wip_model::ModelError::InvalidParam { field, .. } => At::field(*field),
        wip_model::ModelError::Json(j) => At {
            line: Some(j.inner().line()),
            column: Some(j.inner().column()),
            ..At::default()
        },
    };
    raise(py, "ParamsError", message, at.in_file(file))
}

/// A model step that failed: no real solution or a non-finite value is a
/// `StepError`, a bad argument (a step size, a length) a `ValueError`.
pub fn step_error(py: Python<'_>, e: &wip_model::StepError) -> PyErr {
    use wip_model::StepError as E;
    match e {
        E::InvalidStepSize { .. } | E::Length { .. } => {
            pyo3::exceptions::PyValueError::new_err(e.to_string())
        }
        _ => raise(py, "StepError", e.to_string(), At::default()),
    }
}

/// A tracking error: a scenario's field, its robot, or the design and the
/// run; `file` is the scenario's file, `located` how the scenario was given.
pub fn track_error(
    py: Python<'_>,
    e: &wip_track::TrackError,
    file: Option<&Path>,
    located: Located,
) -> PyErr {
    use wip_track::TrackError as E;
    let (message, place) = placed(e.to_string(), located);
    let message = match file {
        Some(f) => format!("{}: {message}", f.display()),
        None => message,
    };
    let at = match e {
        E::Scenario { field, .. } => At::field(field.clone()),
        E::TooManyPlantSteps { .. } => At::field("substeps"),
        E::ScenarioJson(l) => {
            let (message, at) = match located {
                Located::Text => (
                    message,
                    At {
                        line: Some(l.line),
                        column: Some(l.column),
                        ..At::field(l.field.clone())
                    },
                ),
                // The text's lines are not the user's: the field and what is wrong.
                Located::Dict => {
                    let field = match l.field.as_str() {
                        "" => String::new(),
                        f => format!("field `{f}`: "),
                    };
                    (
                        format!("scenario: {field}{}", l.message),
                        At::field(l.field.clone()),
                    )
                }
            };
            return raise(py, "ScenarioError", message, at.in_file(file));
        }
        E::Model(m) => {
            let at = match m {
                wip_model::ModelError::InvalidParam { field, .. } => At::field(*field),
                wip_model::ModelError::Json(_) => At::default(),
            };
            return raise(py, "ParamsError", message, at.in_file(file));
        }
        _ => return raise(py, "TrackError", message, At::default().in_file(file)),
    };
    let at = At {
        line: place.map(|p| p.0),
        column: place.map(|p| p.1),
        ..at
    };
    raise(py, "ScenarioError", message, at.in_file(file))
}

/// A job input (a plan, a scenario) that cannot be used.
pub fn input_error(py: Python<'_>, e: &wip_batch::InputError) -> PyErr {
    use wip_batch::InputError as E;
    match e {
        E::Format(f) => format_error(py, f),
        E::Read { path, source, .. } => os_error(py, source, e.to_string(), path),
        E::Track { path, source } => track_error(py, source, Some(path), Located::Text),
        E::Mismatch { path, source } => {
            let at = match source.as_ref() {
                wip_track::TrackError::Scenario { field, .. } => At::field(field.clone()),
                _ => At::default(),
            };
            raise(py, "ScenarioError", e.to_string(), at.in_file(Some(path)))
        }
        E::Spec { message } => raise(py, "SpecError", message.clone(), At::default()),
    }
}

/// An output that cannot be written.
pub fn output_error(py: Python<'_>, e: &wip_format::output::OutputError) -> PyErr {
    raise(py, "OutputError", e.to_string(), At::default())
}

/// A planning error; `file` is the spec's, when it has one.
pub fn plan_error(
    py: Python<'_>,
    e: &wip_plan::PlanError,
    file: Option<&Path>,
    located: Located,
) -> PyErr {
    use wip_plan::PlanError as E;
    match e {
        E::Spec(s) => spec_error(py, s, located, file),
        E::WarmStart { path, .. } => raise(
            py,
            "WarmStartError",
            e.to_string(),
            // A plan object has no file.
            At::field("init")
                .in_file(Some(path.as_path()).filter(|p| *p != Path::new(wip_plan::IN_MEMORY))),
        ),
        E::PlanFile(f) => format_error(py, f),
        E::InitialGuess(_) | E::Solver(_) | E::Stopped { .. } | E::IterateSize { .. } => {
            raise(py, "SolverError", e.to_string(), At::default())
        }
        E::NotEnoughMemory { .. } | E::OutOfMemory { .. } => {
            raise(py, "PlanMemoryError", e.to_string(), At::default())
        }
    }
}

/// A batch that cannot run: a manifest's line and field, a sweep's field.
pub fn batch_error(py: Python<'_>, e: &wip_batch::BatchError) -> PyErr {
    use wip_batch::BatchError as E;
    let at = match e {
        E::Line {
            path,
            line,
            column,
            field,
            ..
        } => At {
            line: Some(*line),
            column: *column,
            ..At::field(field.clone().unwrap_or_default())
        }
        .in_file(Some(path)),
        E::Empty { path } | E::TooManyJobs { path, .. } => At::default().in_file(Some(path)),
        E::Sweep { path, field, .. } => At::field(field.clone()).in_file(Some(path)),
        E::Read { path, source, .. } => return os_error(py, source, e.to_string(), path),
        E::Document(f) => return format_error(py, f),
        E::Output(o) => return output_error(py, o),
        E::Shard { .. } | E::Jobs { .. } => {
            return pyo3::exceptions::PyValueError::new_err(e.to_string())
        }
        E::Thread(_) | E::Worker(_) => At::default(),
    };
    raise(py, "BatchError", e.to_string(), at)
}
