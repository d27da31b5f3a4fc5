//! The documents of `wip batch` (docs/CONTRACTS.md): the manifest (JSON lines,
//! one [`ManifestJob`] a line), the sweep that expands into one ([`Sweep`]),
//! the record each job leaves beside its output ([`JobRecord`],
//! `wip-batch-job/2`) and the merged summary ([`BatchSummary`],
//! `wip-batch-summary/1`, one [`SummaryRow`] a job, also written as CSV).
//!
//! Manifest lines, sweeps and records are read by the one JSON reader of
//! [`crate::json`]: a key given twice is refused, nothing may follow the
//! value, and every error names the field, the line and the column.

mod record;
mod summary;

pub use record::{JobRecord, PlanFigures, RecordedOutput, TrackFigures, JOB_FORMAT};
pub use summary::{
    column_unit, csv_text, BatchSummary, StatusCounts, SummaryRow, SUMMARY_COLUMNS, SUMMARY_FORMAT,
};

use crate::choices::ControllerKind;
use crate::error::FormatError;
use crate::json::{from_value, parse_value, tagged};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::PathBuf;

/// The top-level spec fields a job's `overrides` may replace: all of
/// them (a test checks every field of the shipped example specs is here).
pub const OVERRIDE_FIELDS: &[&str] = &[
    "params",
    "bounds",
    "h",
    "model",
    "hessian",
    "init",
    "start",
    "waypoints",
    "goal",
    "obstacles",
    "robot_radius",
    "timing",
    "objective",
    "solver",
    "kinematics",
];
/// The scenario fields a track job's `scenario_overrides` may replace: every
/// field but those the job sets itself (`controller`, `seeds`, `seed`).
pub const SCENARIO_OVERRIDE_FIELDS: &[&str] = &[
    "name",
    "plant_scale",
    "torque_noise",
    "sensor_noise",
    "pushes",
    "saturate",
    "tau_max",
    "substeps",
    "controller_rate",
    "design_substeps",
    "weights",
    "observer",
    "alpha_fall",
    "damping",
    "nmpc",
];
/// Longest output name of a job (bytes).
pub const MAX_OUTPUT_NAME: usize = 100;
/// Longest manifest line (bytes): a job line is a few hundred bytes; one
/// with a spec's worth of overrides (obstacles, waypoints) a few ten
/// thousand. A longer line is refused before it is parsed.
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// Most seeds of one track job (`wip_track::MAX_SEEDS`).
pub const MAX_JOB_SEEDS: usize = 100_000;

/// One line of a manifest: a job, tagged by `kind`. Paths are relative to the
/// manifest's folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ManifestJob {
    /// Solve a spec (with overrides) into a plan.
    Plan(PlanJob),
    /// Track a plan (or the plan of a spec) under a scenario, over seeds.
    Track(TrackJob),
}

/// A plan job's fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanJob {
    /// The job's output name: `DIR/<output>.plan.json` and `DIR/<output>.job.json`.
    pub output: String,
    /// The spec file.
    pub spec: PathBuf,
    /// Top-level spec fields replaced before the spec is checked (objects
    /// such as `params`, `bounds` and `solver` are merged key by key, onto
    /// the file a field names when it names one, such as `params`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overrides: Option<Map<String, Value>>,
}

/// A track job's fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackJob {
    /// The job's output name: `DIR/<output>.track.json` and `DIR/<output>.job.json`.
    pub output: String,
    /// The plan file (`wip-plan/1`); give this or `spec`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PathBuf>,
    /// A spec to plan first (in memory, once per process); give this or `plan`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<PathBuf>,
    /// With `spec`: its overrides, as a plan job's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub overrides: Option<Map<String, Value>>,
    /// The scenario file.
    pub scenario: PathBuf,
    /// Scenario fields replaced before the scenario is checked (objects such
    /// as `plant_scale` merged key by key): [`SCENARIO_OVERRIDE_FIELDS`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_overrides: Option<Map<String, Value>>,
    /// Number of seeds (default: the scenario's `seeds`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<usize>,
    /// First seed (default: the scenario's `seed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The controller (default: the scenario's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerKind>,
}

/// A located error at `field` of `text`.
fn located(text: &str, origin: &str, field: String, message: String) -> FormatError {
    let at = crate::locate(text, &field);
    crate::json::invalid(origin, field, at, message)
}

impl ManifestJob {
    /// The job's output name.
    pub fn output(&self) -> &str {
        match self {
            ManifestJob::Plan(j) => &j.output,
            ManifestJob::Track(j) => &j.output,
        }
    }

    /// The job's kind.
    pub fn kind(&self) -> JobKind {
        match self {
            ManifestJob::Plan(_) => JobKind::Plan,
            ManifestJob::Track(_) => JobKind::Track,
        }
    }

    /// Read one manifest line (`origin` names it in errors): the JSON
    /// reader's rules, and the field paths of the job's own fields.
    pub fn from_line(text: &str, origin: &str) -> Result<(ManifestJob, Value), FormatError> {
        let value = parse_value(text, origin)?;
        let job = ManifestJob::from_value(value.clone(), text, origin, "")?;
        Ok((job, value))
    }

    /// A job from a JSON value read from `text`; `prefix` starts the field paths.
    pub fn from_value(
        value: Value,
        text: &str,
        origin: &str,
        prefix: &str,
    ) -> Result<ManifestJob, FormatError> {
        tagged(
            value,
            "kind",
            prefix,
            "\"plan\" or \"track\"",
            |kind, rest| match kind {
                "plan" => from_value(rest, text, origin, prefix).map(ManifestJob::Plan),
                "track" => from_value(rest, text, origin, prefix).map(ManifestJob::Track),
                other => Err(located(
                    text,
                    origin,
                    format!("{prefix}kind"),
                    format!("unknown kind {other:?}: a job is \"plan\" or \"track\""),
                )),
            },
            |field, message| located(text, origin, field, message),
        )
    }
}

/// Why an output name cannot be used, if it cannot: ASCII letters, digits,
/// `-`, `_` and `.` only, not starting with a dot, 1 to [`MAX_OUTPUT_NAME`] bytes.
pub fn check_output_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("is empty: give a file name part such as \"paper-a\"".into());
    }
    if name.len() > MAX_OUTPUT_NAME {
        return Err(format!(
            "is {} bytes long, at most {MAX_OUTPUT_NAME}",
            name.len()
        ));
    }
    if name.starts_with('.') {
        return Err(format!("{name:?} starts with a dot"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')))
    {
        return Err(format!(
            "{name:?} holds {c:?}: only ASCII letters, digits, `-`, `_` and `.` (it names files in the output folder)"
        ));
    }
    Ok(())
}

/// A plan job or a track job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobKind {
    /// A solve.
    Plan,
    /// Closed-loop runs.
    Track,
}

impl JobKind {
    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            JobKind::Plan => "plan",
            JobKind::Track => "track",
        }
    }
}

/// How a job ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JobStatus {
    /// Done: a converged plan, or the runs of a track job.
    Ok,
    /// The solve ran but did not converge (its last iterate is the output).
    NotConverged,
    /// The job could not be done; `reason` says why (no output).
    Failed,
    /// No valid record (only in a summary: not run yet, or its inputs changed).
    Missing,
}

impl JobStatus {
    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            JobStatus::Ok => "ok",
            JobStatus::NotConverged => "not-converged",
            JobStatus::Failed => "failed",
            JobStatus::Missing => "missing",
        }
    }
}

/// A sweep (`wip batch --sweep FILE`): entries, each a job whose axes are
/// lists of alternatives, expanded into the manifest of every combination.
/// Paths are relative to the sweep's folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// The grids, expanded in order.
    pub jobs: Vec<SweepEntry>,
}

/// The top level of a sweep as read, before its entries are.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    jobs: Vec<Value>,
}

impl Sweep {
    /// Read a sweep (`origin` names it in errors): the JSON reader's rules,
    /// and each entry's fields named by their path (`jobs[0].spec`).
    pub fn from_json_str(text: &str, origin: &str) -> Result<Sweep, FormatError> {
        let raw: RawSweep = crate::json::from_text(text, origin)?;
        let jobs = raw
            .jobs
            .into_iter()
            .enumerate()
            .map(|(e, v)| SweepEntry::from_value(v, text, origin, &format!("jobs[{e}].")))
            .collect::<Result<_, _>>()?;
        Ok(Sweep { jobs })
    }
}

/// One grid of a sweep: every field but `kind` and `output` is a list of
/// alternatives (`overrides` maps each spec field to its list); the jobs are
/// every combination, the first axis varying slowest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SweepEntry {
    /// Plan jobs: specs × each override's values.
    Plan(SweepPlan),
    /// Track jobs: plans (or specs × overrides) × scenarios × scenario
    /// overrides × controllers × seeds.
    Track(SweepTrack),
}

impl SweepEntry {
    fn from_value(
        v: Value,
        text: &str,
        origin: &str,
        prefix: &str,
    ) -> Result<SweepEntry, FormatError> {
        tagged(
            v,
            "kind",
            prefix,
            "\"plan\" or \"track\"",
            |kind, rest| match kind {
                "plan" => from_value(rest, text, origin, prefix).map(SweepEntry::Plan),
                "track" => from_value(rest, text, origin, prefix).map(SweepEntry::Track),
                other => Err(located(
                    text,
                    origin,
                    format!("{prefix}kind"),
                    format!("unknown kind {other:?}: an entry is \"plan\" or \"track\""),
                )),
            },
            |field, message| located(text, origin, field, message),
        )
    }
}

/// A sweep's plan entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// The output name's template (default `{spec}-{n}`); see docs/CONTRACTS.md.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// The specs.
    pub spec: Vec<PathBuf>,
    /// Spec field → its alternatives.
    #[serde(default)]
    pub overrides: Map<String, Value>,
}

/// A sweep's track entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepTrack {
    /// The output name's template (default `{scenario}-{controller}-{n}`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// The plans (give these or `spec`).
    #[serde(default)]
    pub plan: Vec<PathBuf>,
    /// The specs (give these or `plan`).
    #[serde(default)]
    pub spec: Vec<PathBuf>,
    /// With `spec`: spec field → its alternatives.
    #[serde(default)]
    pub overrides: Map<String, Value>,
    /// The scenarios.
    pub scenario: Vec<PathBuf>,
    /// Scenario field → its alternatives ([`SCENARIO_OVERRIDE_FIELDS`]).
    #[serde(default)]
    pub scenario_overrides: Map<String, Value>,
    /// The controllers (default: each scenario's).
    #[serde(default)]
    pub controller: Vec<ControllerKind>,
    /// Numbers of seeds (default: each scenario's).
    #[serde(default)]
    pub seeds: Vec<usize>,
    /// First seeds (default: each scenario's).
    #[serde(default)]
    pub seed: Vec<u64>,
}

#[cfg(test)]
mod tests;
