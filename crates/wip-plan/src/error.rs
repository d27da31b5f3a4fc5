//! Errors of the planner: one enum for specs, one for planning.

use std::path::PathBuf;
use thiserror::Error;

/// What is wrong with a spec, and where.
///
/// Each message is complete in its `Display`: the file, the field, the line
/// and column, what is wrong, said once. Only [`SpecError::Io`] has a
/// [`std::error::Error::source`] (the system's error, whose text its message
/// already holds: a printer of the whole chain, like the CLI's, skips it).
#[derive(Debug, Error)]
pub enum SpecError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// A file the spec refers to (`params`) could not be read or parsed.
    #[error("field `{field}`: {what} {}: {message}", path.display())]
    Referenced {
        /// The spec's field holding the path (`params`).
        field: String,
        /// What the file is (`the robot's parameters`).
        what: String,
        /// The path as resolved (against the spec's folder).
        path: PathBuf,
        /// What is wrong, with the line and column in that file when it parses wrongly.
        message: String,
    },
    /// A file the spec refers to (`params`) is not valid JSON for its type:
    /// malformed, an unknown field or a value of the wrong type.
    #[error("field `{field}`: {what} {}: {located}", path.display())]
    ReferencedJson {
        /// The spec's field holding the path (`params`).
        field: String,
        /// What the file is (`the robot's parameters file`).
        what: String,
        /// The path as resolved (against the spec's folder).
        path: PathBuf,
        /// What is wrong, and where in that file.
        located: Box<wip_format::json::Located>,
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
        /// serde's message, without its own "at line L column C".
        message: String,
    },
    /// A field has a value the problem cannot take.
    #[error("field `{field}`{}: {message}", at.map_or(String::new(), |(l, c)| format!(", line {l}, column {c}")))]
    Field {
        /// Field path.
        field: String,
        /// What is wrong.
        message: String,
        /// Line and column of the field's value in the spec's text, when read from text.
        at: Option<(usize, usize)>,
    },
    /// No admissible motion joins two pinned poses.
    #[error("unreachable: {0}")]
    Unreachable(String),
    /// An error inside a file, with the file named.
    #[error("{}: {inner}", path.display())]
    InFile {
        /// The spec file.
        path: PathBuf,
        /// The error (its message is part of this one's).
        inner: Box<SpecError>,
    },
}

impl SpecError {
    /// An error about one field.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> SpecError {
        SpecError::Field {
            field: field.into(),
            message: message.into(),
            at: None,
        }
    }

    /// Attach the file name (once).
    pub fn in_file(self, path: &std::path::Path) -> SpecError {
        match self {
            e @ SpecError::InFile { .. } => e,
            e => SpecError::InFile {
                path: path.to_path_buf(),
                inner: Box::new(e),
            },
        }
    }

    /// The error without the file it is in.
    pub fn inner(&self) -> &SpecError {
        match self {
            SpecError::InFile { inner, .. } => inner.inner(),
            e => e,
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
    /// The solve would need more memory than the process may use (checked
    /// before it starts, [`crate::check_memory`]).
    #[error(
        "not enough memory: the plan needs {estimate}, but the process may use only {} more \
         under {}; use a larger h, a shorter horizon or fewer obstacles, or raise the limit",
        crate::memory::bytes_text(room.bytes),
        room.limit
    )]
    NotEnoughMemory {
        /// What the plan needs.
        estimate: crate::MemoryEstimate,
        /// What the process may still use, and its limit.
        room: crate::MemoryRoom,
    },
    /// The solve ran out of memory after all (an allocation the estimate
    /// did not foresee failed); nothing was planned.
    #[error("out of memory during the solve: {what}; use a larger h, a shorter horizon or fewer obstacles, or raise the memory limit")]
    OutOfMemory {
        /// What could not be allocated.
        what: String,
    },
    /// An iterate given to [`crate::iterate_plan`] is not of its spec's NLP.
    #[error("the iterate has {got} numbers, the spec's NLP {want}")]
    IterateSize {
        /// Its length.
        got: usize,
        /// The NLP's number of variables.
        want: usize,
    },
    /// IPOPT refused the problem or an option, or failed before a solution.
    #[error("IPOPT: {0}")]
    Solver(#[source] ipopt::SolveError),
    /// A plan file cannot be read.
    #[error(transparent)]
    PlanFile(#[from] wip_format::FormatError),
    /// The time limit or an interrupt stopped the set-up before IPOPT's
    /// first iteration: there is no iterate to save.
    #[error("{reason} after {seconds:.3} s, during the set-up before IPOPT's first iteration: no iterate to save")]
    Stopped {
        /// [`wip_ocp::Termination::TimeLimit`] or [`wip_ocp::Termination::Interrupted`].
        reason: wip_ocp::Termination,
        /// Whether an interrupt (not the time limit) stopped it.
        interrupted: bool,
        /// Seconds since the solve was asked for.
        seconds: f64,
    },
}
