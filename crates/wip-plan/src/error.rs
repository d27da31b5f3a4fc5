//! Errors of the planner: one enum for specs, one for planning.

use std::path::PathBuf;
use thiserror::Error;

/// What is wrong with a spec, and where.
#[derive(Debug, Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// Malformed JSON, an unknown field or a value of the wrong type.
    #[error("{}line {line}, column {column}: {message}", if path.is_empty() { String::new() } else { format!("field `{path}`, ") })]
    Json {
        /// Field path (`waypoints[2].t`), empty at top level.
        path: String,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// serde's message.
        message: String,
    },
    /// A field has a value the problem cannot take.
    #[error("field `{field}`: {message}")]
    Field {
        /// Field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No admissible motion joins two pinned poses.
    #[error("unreachable: {0}")]
    Unreachable(String),
    /// An error inside a file, with the file named.
    #[error("{path}: {source}")]
    InFile {
        /// The spec file.
        path: PathBuf,
        /// The error.
        #[source]
        source: Box<SpecError>,
    },
}

impl SpecError {
    /// An error about one field.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> SpecError {
        SpecError::Field {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Attach the file name (once).
    pub fn in_file(self, path: &std::path::Path) -> SpecError {
        match self {
            e @ (SpecError::Io { .. } | SpecError::InFile { .. }) => e,
            e => SpecError::InFile {
                path: path.to_path_buf(),
                source: Box::new(e),
            },
        }
    }
}

/// Why planning failed before or around the solve.
#[derive(Debug, Error)]
pub enum PlanError {
    /// The spec is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The warm-start plan cannot be used.
    #[error("warm start from {path}: {message}")]
    WarmStart {
        /// The plan file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The initial guess contains a non-finite number or the model fails on it.
    #[error("initial guess: {0}")]
    InitialGuess(String),
    /// IPOPT refused the problem or an option, or failed before a solution.
    #[error("IPOPT: {0}")]
    Solver(#[source] ipopt::SolveError),
    /// A plan file cannot be read.
    #[error(transparent)]
    PlanFile(#[from] wip_format::FormatError),
}
