//! The one error of every document reader: the file, the field path, the line
//! and the column, and what is wrong.

use std::path::PathBuf;
use thiserror::Error;

/// Why a document cannot be read.
#[derive(Debug, Error)]
pub enum FormatError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A plan of unequal steps where equal steps are needed ([`crate::read_plan`]).
    #[error(transparent)]
    UnequalSteps(#[from] UnequalSteps),
    /// The text is not a valid document: malformed JSON, a missing or
    /// mistyped field, or a value the document cannot hold.
    #[error("{}", describe(origin, field, *line, *column, message))]
    Invalid {
        /// The file, or the kind of document when read from text (`"plan"`).
        origin: String,
        /// Field path (`states[3][2]`, `params.rw`); empty at the top level.
        field: String,
        /// Line (1-based) of the field's value, or where the parser stopped.
        line: usize,
        /// Column (1-based).
        column: usize,
        /// What is wrong.
        message: String,
    },
}

fn describe(origin: &str, field: &str, line: usize, column: usize, message: &str) -> String {
    let at = if field.is_empty() {
        String::new()
    } else {
        format!("field `{field}`, ")
    };
    format!("{origin}: {at}line {line}, column {column}: {message}")
}

/// Why a plan of unequal steps cannot be read where equal steps are needed.
#[derive(Debug, Error)]
#[error(
    "{}: the plan's steps differ in length ({segments} segments timed apart: \
     \"timing\": {{\"free\": \"per-segment\"}}), and this command reads plans of equal steps \
     only (`wip replay` and warm starts read it); plan with \"timing\": {{\"free\": true}} \
     for one step length",
    path.display()
)]
pub struct UnequalSteps {
    /// The plan file.
    pub path: PathBuf,
    /// Its number of segments.
    pub segments: usize,
}

impl FormatError {
    /// The field path of an [`FormatError::Invalid`] error (empty otherwise).
    pub fn field(&self) -> &str {
        match self {
            FormatError::Invalid { field, .. } => field,
            FormatError::Io { .. } | FormatError::UnequalSteps(_) => "",
        }
    }
}
