//! The record a job leaves beside its output (`DIR/<output>.job.json`).

use super::{JobKind, JobStatus, MAX_JOB_SEEDS};
use crate::choices::ControllerKind;
use crate::read::{Document, Problem};
use crate::track::{Actuator, SeedSummary};
use serde::{Deserialize, Serialize};

/// The format tag of a job record.
pub const JOB_FORMAT: &str = "wip-batch-job/2";

/// What a plan job's solve gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFigures {
    /// How the solve ended (in the plan document's words).
    #[serde(with = "crate::status_words")]
    pub status: wip_ocp::Termination,
    /// Iterations.
    pub iterations: usize,
    /// The objective.
    #[serde(deserialize_with = "crate::read::nan_if_null")]
    pub objective: f64,
    /// Solve time (s).
    #[serde(deserialize_with = "crate::read::nan_if_null")]
    pub solve_seconds: f64,
    /// Largest residual of the dynamics constraints.
    #[serde(deserialize_with = "crate::read::nan_if_null")]
    pub max_dynamics_residual: f64,
}

/// What a track job's runs gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackFigures {
    /// The scenario's name.
    pub scenario: String,
    /// The controller.
    pub controller: ControllerKind,
    /// The first seed.
    pub first_seed: u64,
    /// Median and worst over the seeds.
    pub summary: SeedSummary,
    /// Every run's final position error (m), in seed order (for the distributions).
    #[serde(deserialize_with = "crate::read::nan_if_null_vec")]
    pub final_position_errors: Vec<f64>,
    /// The runs' torque limit and whether they clamped to it (absent in
    /// records that do not state it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<Actuator>,
}

/// The output file a record vouches for: its name in the folder, its size
/// and its FNV-1a hash ([`crate::hash`]). A job counts as done only while
/// that file is there with that size and hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedOutput {
    /// The file's name in the output folder (`<output>.plan.json`).
    pub file: String,
    /// Its size (bytes).
    pub bytes: u64,
    /// Its FNV-1a hash, 16 hex digits.
    pub fnv1a: String,
}

/// The record of one job (`wip-batch-job/2`, `DIR/<output>.job.json`), written
/// atomically with the job's output: a job with a record whose fingerprint
/// matches is done and is skipped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobRecord {
    /// Always [`JOB_FORMAT`].
    pub format: String,
    /// The job's output name.
    pub job: String,
    /// Its line's index among the manifest's jobs (0-based).
    pub index: usize,
    /// Plan or track.
    pub kind: JobKind,
    /// How it ended.
    pub status: JobStatus,
    /// Why it failed or did not converge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// A hash of the job's line, every file it reads, the batch options that
    /// change results and the program's version: a record of other inputs
    /// does not count.
    pub fingerprint: String,
    /// The linear solver of the job's solve (`builtin`, `mumps`; absent for
    /// a track job of a plan file): part of the fingerprint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<String>,
    /// The output file (absent when the job failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<RecordedOutput>,
    /// Wall-clock time of the job (s).
    pub wall_seconds: f64,
    /// A plan job's figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanFigures>,
    /// A track job's figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<TrackFigures>,
}

/// A number that is at least 0, or NaN (not measured).
fn nonneg_or_nan(field: &str, x: f64) -> Result<(), Problem> {
    if x.is_nan() || (x.is_finite() && x >= 0.0) {
        Ok(())
    } else {
        Err(Problem::new(
            field,
            format!("is {x}, expected a number ≥ 0"),
        ))
    }
}

impl Document for JobRecord {
    const FORMAT: &'static str = JOB_FORMAT;
    const KIND: &'static str = "batch job record";

    /// Format tag; a plan job's figures only on a plan job, a track job's only
    /// on a track job, one of them and an output unless it failed, and
    /// figures that can be true (no more falls than runs, one final error
    /// per run, the worst seed among the seeds, times ≥ 0).
    fn validate(&self) -> Result<(), Problem> {
        if self.format != JOB_FORMAT {
            return Err(Problem::new(
                "format",
                format!("is {:?}, expected {JOB_FORMAT:?}", self.format),
            ));
        }
        let done = self.status != JobStatus::Failed;
        match self.kind {
            JobKind::Plan if done && self.plan.is_none() => {
                return Err(Problem::new("plan", "is missing on a plan job that ran"))
            }
            JobKind::Track if done && self.track.is_none() => {
                return Err(Problem::new("track", "is missing on a track job that ran"))
            }
            JobKind::Plan if self.track.is_some() => {
                return Err(Problem::new("track", "is on a plan job"))
            }
            JobKind::Track if self.plan.is_some() => {
                return Err(Problem::new("plan", "is on a track job"))
            }
            _ => {}
        }
        if self.status == JobStatus::Missing {
            return Err(Problem::new("status", "a record cannot be `missing`"));
        }
        if done != self.output.is_some() {
            return Err(Problem::new(
                "output",
                "is there exactly when the job did not fail",
            ));
        }
        if !(self.wall_seconds.is_finite() && self.wall_seconds >= 0.0) {
            return Err(Problem::new("wall_seconds", "must be a number ≥ 0"));
        }
        if let Some(p) = &self.plan {
            nonneg_or_nan("plan.solve_seconds", p.solve_seconds)?;
            nonneg_or_nan("plan.max_dynamics_residual", p.max_dynamics_residual)?;
        }
        self.track.as_ref().map_or(Ok(()), validate_track)
    }
}

/// A track record's figures can be true.
fn validate_track(t: &TrackFigures) -> Result<(), Problem> {
    let s = &t.summary;
    if s.n == 0 || s.n > MAX_JOB_SEEDS {
        return Err(Problem::new(
            "track.summary.n",
            format!("is {}, expected 1 to {MAX_JOB_SEEDS} runs", s.n),
        ));
    }
    if s.n_fell > s.n {
        return Err(Problem::new(
            "track.summary.n_fell",
            format!("is {}, more than the {} runs", s.n_fell, s.n),
        ));
    }
    if t.final_position_errors.len() != s.n {
        return Err(Problem::new(
            "track.final_position_errors",
            format!(
                "has {} entries for {} runs",
                t.final_position_errors.len(),
                s.n
            ),
        ));
    }
    if s.worst_seed.wrapping_sub(t.first_seed) >= s.n as u64 {
        return Err(Problem::new(
            "track.summary.worst_seed",
            format!(
                "is {}, not one of the seeds {} to {}",
                s.worst_seed,
                t.first_seed,
                t.first_seed.wrapping_add(s.n as u64 - 1)
            ),
        ));
    }
    Ok(())
}
