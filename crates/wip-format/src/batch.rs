//! The documents of `wip batch` (docs/CONTRACTS.md): the manifest (JSON lines,
//! one [`ManifestJob`] a line), the sweep that expands into one ([`Sweep`]),
//! the record each job leaves beside its output ([`JobRecord`],
//! `wip-batch-job/1`) and the merged summary ([`BatchSummary`],
//! `wip-batch-summary/1`, one [`SummaryRow`] a job, also written as CSV).

use crate::choices::ControllerKind;
use crate::num::csv;
use crate::read::{Document, Problem};
use crate::track::SeedSummary;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The format tag of a job record.
pub const JOB_FORMAT: &str = "wip-batch-job/1";
/// The format tag of a merged summary.
pub const SUMMARY_FORMAT: &str = "wip-batch-summary/1";
/// The top-level spec fields a plan job's `overrides` may replace: all of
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
/// Longest output name of a job (bytes).
pub const MAX_OUTPUT_NAME: usize = 100;

/// One line of a manifest: a job, tagged by `kind`. Paths are relative to the
/// manifest's folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ManifestJob {
    /// Solve a spec (with overrides) into a plan.
    Plan {
        /// The job's output name: `DIR/<output>.plan.json` and `DIR/<output>.job.json`.
        output: String,
        /// The spec file.
        spec: PathBuf,
        /// Top-level spec fields replaced before the spec is checked (objects
        /// such as `params`, `bounds` and `solver` are merged key by key).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        overrides: Option<serde_json::Map<String, serde_json::Value>>,
    },
    /// Track a plan (or the plan of a spec) under a scenario, over seeds.
    Track {
        /// The job's output name: `DIR/<output>.track.json` and `DIR/<output>.job.json`.
        output: String,
        /// The plan file (`wip-plan/1`); give this or `spec`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        plan: Option<PathBuf>,
        /// A spec to plan first (in memory, once per process); give this or `plan`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        spec: Option<PathBuf>,
        /// With `spec`: its overrides, as a plan job's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        overrides: Option<serde_json::Map<String, serde_json::Value>>,
        /// The scenario file.
        scenario: PathBuf,
        /// Number of seeds (default: the scenario's `seeds`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seeds: Option<usize>,
        /// First seed (default: the scenario's `seed`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seed: Option<u64>,
        /// The controller (default: the scenario's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        controller: Option<ControllerKind>,
    },
}

impl ManifestJob {
    /// The job's output name.
    pub fn output(&self) -> &str {
        match self {
            ManifestJob::Plan { output, .. } | ManifestJob::Track { output, .. } => output,
        }
    }

    /// The job's kind.
    pub fn kind(&self) -> JobKind {
        match self {
            ManifestJob::Plan { .. } => JobKind::Plan,
            ManifestJob::Track { .. } => JobKind::Track,
        }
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

/// What a plan job's solve gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFigures {
    /// IPOPT's status.
    pub status: String,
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
}

/// The record of one job (`wip-batch-job/1`, `DIR/<output>.job.json`), written
/// atomically with the job's output: a job with a record whose fingerprint
/// matches is done and is skipped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// A hash of the job's line, its input files and the program's version:
    /// a record of other inputs does not count.
    pub fingerprint: String,
    /// The output file's name in the folder (absent when the job failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// Wall-clock time of the job (s).
    #[serde(deserialize_with = "crate::read::nan_if_null")]
    pub wall_seconds: f64,
    /// A plan job's figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanFigures>,
    /// A track job's figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<TrackFigures>,
}

impl Document for JobRecord {
    const FORMAT: &'static str = JOB_FORMAT;
    const KIND: &'static str = "batch job record";

    /// Format tag; a plan job's figures only on a plan job, a track job's only
    /// on a track job, and one of them unless it failed.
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
                Err(Problem::new("plan", "is missing on a plan job that ran"))
            }
            JobKind::Track if done && self.track.is_none() => {
                Err(Problem::new("track", "is missing on a track job that ran"))
            }
            _ if self.status == JobStatus::Missing => {
                Err(Problem::new("status", "a record cannot be `missing`"))
            }
            _ => Ok(()),
        }
    }
}

/// One job's line of the summary (the CSV's columns, in order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// The job's output name.
    pub job: String,
    /// Plan or track.
    pub kind: JobKind,
    /// How it ended.
    pub status: JobStatus,
    /// Why it failed or did not converge (the first line of the record's reason).
    pub reason: Option<String>,
    /// Wall-clock time of the job (s; absent with `--without-times`).
    pub wall_seconds: Option<f64>,
    /// Solve time (s; plan jobs; absent with `--without-times`).
    pub solve_seconds: Option<f64>,
    /// Iterations (plan jobs).
    pub iterations: Option<usize>,
    /// The objective (plan jobs).
    pub objective: Option<f64>,
    /// Largest residual of the dynamics constraints (plan jobs).
    pub max_dynamics_residual: Option<f64>,
    /// Scenario name (track jobs).
    pub scenario: Option<String>,
    /// The controller (track jobs).
    pub controller: Option<ControllerKind>,
    /// Number of runs (track jobs).
    pub runs: Option<usize>,
    /// How many runs fell (track jobs).
    pub fell: Option<usize>,
    /// Median final position error (m; track jobs).
    pub final_position_error_median: Option<f64>,
    /// Worst final position error (m; track jobs).
    pub final_position_error_worst: Option<f64>,
    /// Worst maximum position error (m; track jobs).
    pub max_position_error_worst: Option<f64>,
    /// Worst `|θ − θ_ref|` at the end (rad; track jobs).
    pub final_heading_error_worst: Option<f64>,
    /// Worst `max |α|` (rad; track jobs).
    pub max_abs_alpha_worst: Option<f64>,
}

/// The CSV header of [`SummaryRow`].
pub const SUMMARY_COLUMNS: [&str; 18] = [
    "job",
    "kind",
    "status",
    "reason",
    "wall_seconds",
    "solve_seconds",
    "iterations",
    "objective",
    "max_dynamics_residual",
    "scenario",
    "controller",
    "runs",
    "fell",
    "final_position_error_median",
    "final_position_error_worst",
    "max_position_error_worst",
    "final_heading_error_worst",
    "max_abs_alpha_worst",
];

impl SummaryRow {
    /// The row of a job without a valid record.
    pub fn missing(job: &str, kind: JobKind) -> SummaryRow {
        SummaryRow {
            job: job.into(),
            kind,
            status: JobStatus::Missing,
            reason: None,
            wall_seconds: None,
            solve_seconds: None,
            iterations: None,
            objective: None,
            max_dynamics_residual: None,
            scenario: None,
            controller: None,
            runs: None,
            fell: None,
            final_position_error_median: None,
            final_position_error_worst: None,
            max_position_error_worst: None,
            final_heading_error_worst: None,
            max_abs_alpha_worst: None,
        }
    }

    /// The row of a record; without times when `times` is false.
    pub fn of(record: &JobRecord, times: bool) -> SummaryRow {
        let mut row = SummaryRow::missing(&record.job, record.kind);
        row.status = record.status;
        row.reason = record
            .reason
            .as_ref()
            .map(|r| r.lines().next().unwrap_or_default().to_string());
        if times {
            row.wall_seconds = Some(record.wall_seconds);
        }
        if let Some(p) = &record.plan {
            row.solve_seconds = times.then_some(p.solve_seconds);
            row.iterations = Some(p.iterations);
            row.objective = Some(p.objective);
            row.max_dynamics_residual = Some(p.max_dynamics_residual);
        }
        if let Some(t) = &record.track {
            let s = &t.summary;
            row.scenario = Some(t.scenario.clone());
            row.controller = Some(t.controller);
            row.runs = Some(s.n);
            row.fell = Some(s.n_fell);
            row.final_position_error_median = Some(s.median.final_position_error);
            row.final_position_error_worst = Some(s.worst.final_position_error);
            row.max_position_error_worst = Some(s.worst.max_position_error);
            row.final_heading_error_worst = Some(s.worst.final_heading_error);
            row.max_abs_alpha_worst = Some(s.worst.max_abs_alpha);
        }
        row
    }

    /// The row as CSV fields (numbers as the shortest text that reads back
    /// the same, absent values empty, text quoted when it needs it).
    pub fn csv_fields(&self) -> Vec<String> {
        let n = |x: Option<f64>| x.map(csv).unwrap_or_default();
        let u = |x: Option<usize>| x.map(|v| v.to_string()).unwrap_or_default();
        vec![
            quote(&self.job),
            self.kind.name().into(),
            self.status.name().into(),
            quote(self.reason.as_deref().unwrap_or("")),
            n(self.wall_seconds),
            n(self.solve_seconds),
            u(self.iterations),
            n(self.objective),
            n(self.max_dynamics_residual),
            quote(self.scenario.as_deref().unwrap_or("")),
            self.controller
                .map(|c| c.name().to_string())
                .unwrap_or_default(),
            u(self.runs),
            u(self.fell),
            n(self.final_position_error_median),
            n(self.final_position_error_worst),
            n(self.max_position_error_worst),
            n(self.final_heading_error_worst),
            n(self.max_abs_alpha_worst),
        ]
    }
}

/// A CSV field: quoted (quotes doubled) when it holds a comma, a quote or a line break.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// How many jobs ended each way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StatusCounts {
    /// Done.
    pub ok: usize,
    /// Solves that did not converge.
    pub not_converged: usize,
    /// Jobs that failed.
    pub failed: usize,
    /// Jobs without a valid record.
    pub missing: usize,
}

impl StatusCounts {
    /// Count one more job of `status`.
    pub fn add(&mut self, status: JobStatus) {
        match status {
            JobStatus::Ok => self.ok += 1,
            JobStatus::NotConverged => self.not_converged += 1,
            JobStatus::Failed => self.failed += 1,
            JobStatus::Missing => self.missing += 1,
        }
    }
}

/// The merged summary of a batch (`wip-batch-summary/1`): every job of the
/// manifest in its order, and the counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchSummary {
    /// Always [`SUMMARY_FORMAT`].
    pub format: String,
    /// The manifest's file name.
    pub manifest: String,
    /// Jobs by status.
    pub counts: StatusCounts,
    /// Closed-loop runs of the recorded track jobs.
    pub runs: usize,
    /// Of which fell.
    pub runs_fell: usize,
    /// One row per job.
    pub rows: Vec<SummaryRow>,
}

impl BatchSummary {
    /// The summary as JSON, one row per line: the same document as serde's
    /// (it reads back into an equal summary), compact where it is long. A
    /// million jobs made 543 MB of pretty JSON, three quarters of it
    /// indentation and newlines.
    pub fn write_json(&self, out: &mut dyn std::io::Write) -> std::io::Result<()> {
        let head = [
            ("format", serde_json::to_value(&self.format)?),
            ("manifest", serde_json::to_value(&self.manifest)?),
            ("counts", serde_json::to_value(self.counts)?),
            ("runs", serde_json::to_value(self.runs)?),
            ("runs_fell", serde_json::to_value(self.runs_fell)?),
        ];
        out.write_all(b"{\n")?;
        for (name, value) in head {
            // A Value displays as compact JSON.
            writeln!(out, "  \"{name}\": {value},")?;
        }
        out.write_all(b"  \"rows\": [")?;
        for (i, row) in self.rows.iter().enumerate() {
            out.write_all(if i == 0 { b"\n    " } else { b",\n    " })?;
            serde_json::to_writer(&mut *out, row)?;
        }
        out.write_all(if self.rows.is_empty() {
            b"]\n}\n"
        } else {
            b"\n  ]\n}\n"
        })
    }

    /// The rows as CSV, with a header.
    pub fn to_csv(&self) -> String {
        let mut out = SUMMARY_COLUMNS.join(",");
        out.push('\n');
        for r in &self.rows {
            out.push_str(&r.csv_fields().join(","));
            out.push('\n');
        }
        out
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

/// One grid of a sweep: every field but `kind` and `output` is a list of
/// alternatives (`overrides` maps each spec field to its list); the jobs are
/// every combination, the first axis varying slowest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum SweepEntry {
    /// Plan jobs: specs × each override's values.
    Plan {
        /// The output name's template (default `{spec}-{n}`); see docs/CONTRACTS.md.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        output: Option<String>,
        /// The specs.
        spec: Vec<PathBuf>,
        /// Spec field → its alternatives.
        #[serde(default)]
        overrides: serde_json::Map<String, serde_json::Value>,
    },
    /// Track jobs: plans (or specs × overrides) × scenarios × controllers × seeds.
    Track {
        /// The output name's template (default `{scenario}-{controller}-{n}`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        output: Option<String>,
        /// The plans (give these or `spec`).
        #[serde(default)]
        plan: Vec<PathBuf>,
        /// The specs (give these or `plan`).
        #[serde(default)]
        spec: Vec<PathBuf>,
        /// With `spec`: spec field → its alternatives.
        #[serde(default)]
        overrides: serde_json::Map<String, serde_json::Value>,
        /// The scenarios.
        scenario: Vec<PathBuf>,
        /// The controllers (default: each scenario's).
        #[serde(default)]
        controller: Vec<ControllerKind>,
        /// Numbers of seeds (default: each scenario's).
        #[serde(default)]
        seeds: Vec<usize>,
        /// First seeds (default: each scenario's).
        #[serde(default)]
        seed: Vec<u64>,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_read_from_lines_and_unknown_fields_are_refused() {
        let j: ManifestJob = serde_json::from_str(
            r#"{"kind":"plan","output":"a","spec":"s.json","overrides":{"h":0.04}}"#,
        )
        .unwrap();
        assert_eq!(j.output(), "a");
        assert_eq!(j.kind(), JobKind::Plan);
        let e = serde_json::from_str::<ManifestJob>(
            r#"{"kind":"track","output":"a","plan":"p.json","scenario":"s.json","seedz":3}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("seedz"), "{e}");
    }

    #[test]
    fn output_names_stay_inside_the_folder() {
        assert!(check_output_name("paper-a_1.x").is_ok());
        for bad in ["", ".hidden", "../x", "a/b", "a b", &"x".repeat(101)] {
            assert!(check_output_name(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_summary_s_json_has_a_row_a_line_and_reads_back_equal() {
        let mut summary = BatchSummary {
            format: SUMMARY_FORMAT.into(),
            manifest: "sweep.jsonl".into(),
            counts: StatusCounts::default(),
            runs: 40,
            runs_fell: 3,
            rows: Vec::new(),
        };
        for rows in [0, 3] {
            summary.rows = (0..rows)
                .map(|i| {
                    let mut row = SummaryRow::missing(&format!("job-{i}"), JobKind::Track);
                    row.reason = Some("a \"quoted\" reason, é".into());
                    row.final_position_error_worst = Some(1.5e-3 * i as f64);
                    row
                })
                .collect();
            summary.counts.missing = rows;
            let mut out = Vec::new();
            summary.write_json(&mut out).unwrap();
            let text = String::from_utf8(out).unwrap();
            // Independent route: serde's own reading of the document.
            let back: BatchSummary = serde_json::from_str(&text).unwrap();
            assert_eq!(back, summary, "{text}");
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), 8 + rows + usize::from(rows > 0), "{text}");
            for (i, line) in lines.iter().filter(|l| l.contains("\"job\"")).enumerate() {
                let row: SummaryRow =
                    serde_json::from_str(line.trim().trim_end_matches(',')).unwrap();
                assert_eq!(row, summary.rows[i]);
            }
        }
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        let mut row = SummaryRow::missing("a", JobKind::Plan);
        row.reason = Some("bad \"h\", line 2".into());
        let f = row.csv_fields();
        assert_eq!(f.len(), SUMMARY_COLUMNS.len());
        assert_eq!(f[3], "\"bad \"\"h\"\", line 2\"");
    }
}
