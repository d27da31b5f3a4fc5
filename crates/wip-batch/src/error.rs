//! The errors of the batch library.

use std::path::PathBuf;
use thiserror::Error;
use wip_format::output::OutputError;
use wip_format::FormatError;

/// `, column C` and `: field `F`` of a line's error, when known.
fn place(column: &Option<usize>, field: &Option<String>) -> String {
    let mut s = String::new();
    if let Some(c) = column {
        s.push_str(&format!(", column {c}"));
    }
    if let Some(f) = field.as_deref().filter(|f| !f.is_empty()) {
        s.push_str(&format!(": field `{f}`"));
    }
    s
}

/// Why a batch (or its merge, or a sweep) cannot run: bad input, named
/// with its file, line and field where it has them.
#[derive(Debug, Error)]
pub enum BatchError {
    /// A manifest line that cannot be a job.
    #[error("{}: line {line}{}: {message}", path.display(), place(column, field))]
    Line {
        /// The manifest.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// The column in that line, when known.
        column: Option<usize>,
        /// The field path (`overrides.h`), when the error is a field's.
        field: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A manifest without a job.
    #[error("{}: holds no jobs (one JSON object a line; docs/CONTRACTS.md)", path.display())]
    Empty {
        /// The manifest.
        path: PathBuf,
    },
    /// A file that cannot be read.
    #[error("reading the {what} {}: {source}", path.display())]
    Read {
        /// What it is ("manifest", "sweep").
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A document (a sweep) that does not read.
    #[error(transparent)]
    Document(#[from] FormatError),
    /// A sweep whose grid cannot be expanded.
    #[error("{}: field `{field}`{}: {message}", path.display(),
        at.map_or(String::new(), |(line, column)| format!(", line {line}, column {column}")))]
    Sweep {
        /// The sweep.
        path: PathBuf,
        /// The field path (`jobs[0].output`).
        field: String,
        /// Where the field is in the sweep's text (line, column), when known.
        at: Option<(usize, usize)>,
        /// What is wrong.
        message: String,
    },
    /// A sweep of more jobs than a manifest may hold.
    #[error("{}: the sweep holds more than {max} jobs, the most it may (`jobs[{entry}]`'s grid alone: {count}, the product of its axes' lengths)", path.display())]
    TooManyJobs {
        /// The sweep.
        path: PathBuf,
        /// The most.
        max: usize,
        /// The first entry that passes it.
        entry: usize,
        /// Its grid's size, as text (it may not fit in 64 bits).
        count: String,
    },
    /// An output that cannot be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A bad `--shard`.
    #[error("--shard {given}: expected I/K with 0 ≤ I < K, e.g. 0/4")]
    Shard {
        /// As given.
        given: String,
    },
    /// A bad `--jobs`.
    #[error("--jobs {given}: give 1 to {max}")]
    Jobs {
        /// As given.
        given: usize,
        /// The most.
        max: usize,
    },
    /// The system refused a thread.
    #[error("cannot start the batch's threads: {0}")]
    Thread(#[source] std::io::Error),
    /// A worker process was handed a job it cannot run.
    #[error("worker: {0}")]
    Worker(String),
}

/// Why a job's input (its plan, spec or scenario) cannot be used: the job
/// fails with this reason, the others go on.
#[derive(Debug, Error)]
pub enum InputError {
    /// A document that does not read.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// A file that cannot be read.
    #[error("reading the {what} {}: {source}", path.display())]
    Read {
        /// What it is ("scenario").
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A plan that cannot be tracked, or a scenario that does not read.
    #[error("{}: {source}", path.display())]
    Track {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: Box<wip_track::TrackError>,
    },
    /// A scenario that does not fit its plan.
    #[error("{} does not match the plan: {source}", path.display())]
    Mismatch {
        /// The scenario.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: Box<wip_track::TrackError>,
    },
    /// A spec that is not valid (with the job's overrides, if any).
    #[error("{message}")]
    Spec {
        /// The spec's error, with its file.
        message: String,
    },
}
