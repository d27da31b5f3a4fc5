//! Batches of plan and track jobs, as a library: what `wip batch` runs.
//!
//! - [`Manifest`]: JSON lines, one job a line (`wip_format::batch::ManifestJob`),
//!   every line checked before any work; a [`Shard`] keeps every K-th job.
//! - [`run()`]: the jobs on threads, each job's output and record written
//!   together and atomically (`wip_format::output`); a job whose record
//!   matches its [fingerprint] (its line, every file it reads,
//!   the options that change results, this program's version) and whose
//!   output is there as recorded is done and skipped, so an interrupted
//!   batch picks up where it stopped. A MUMPS plan job runs in a worker
//!   process ([`worker`]) that is handed the job itself.
//! - [`merge()`]: the records gathered into a summary and a report page.
//! - [`sweep::expand`]: grids of jobs expanded into a manifest.
//!
//! Every result is the same as a serial run's: the solves and runs are
//! deterministic and gathered in seed order.
//!
//! ```no_run
//! use std::path::Path;
//! use wip_batch::{BatchSettings, Fingerprinter, Manifest, Selection, Silent};
//!
//! let settings = BatchSettings {
//!     dir: "out/small".into(),
//!     threads: 2,
//!     linear_solver: None,
//!     retry_failed: false,
//!     interrupt: Default::default(),
//!     worker: None,
//! };
//! let mut prints = Fingerprinter::new(settings.linear_solver);
//! let manifest = Manifest::load(Path::new("examples/batch/small.jsonl"), Selection::All, &mut prints)?;
//! let outcome = wip_batch::run(&manifest, &settings, &Silent)?;
//! println!("{} ok, {} failed", outcome.counts.ok, outcome.counts.failed);
//! # Ok::<(), wip_batch::BatchError>(())
//! ```
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod error;
pub mod fingerprint;
pub mod inputs;
pub mod manifest;
pub mod merge;
mod plan_job;
pub mod record;
pub mod run;
mod seeds;
pub mod shard;
pub mod sweep;
pub mod worker;

pub use error::{BatchError, InputError};
pub use fingerprint::Fingerprinter;
pub use manifest::{Job, Manifest, Selection};
pub use merge::{merge, MergeOutcome, MergeSettings};
pub use run::{
    check_threads, run, BatchOutcome, BatchSettings, JobProblem, Observer, Silent, MAX_THREADS,
};
pub use shard::Shard;
pub use worker::WorkerCommand;

/// A track job's plan solved from its spec, once per process (or why it could not be).
type PlanCell =
    std::sync::Arc<std::sync::OnceLock<Result<std::sync::Arc<inputs::LoadedPlan>, String>>>;

/// The default output folder of a manifest: `out/<manifest name>`, its
/// extension dropped (`out/sweep` for `sweep.jsonl`).
pub fn default_dir(manifest: &std::path::Path) -> std::path::PathBuf {
    let stem = manifest
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "batch".into());
    std::path::PathBuf::from("out").join(stem)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_job_s_seeds_are_bounded_as_a_scenario_s() {
        assert_eq!(wip_format::batch::MAX_JOB_SEEDS, wip_track::MAX_SEEDS);
    }
}
