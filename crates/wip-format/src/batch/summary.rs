//! The merged summary of a batch: one row a job, as JSON and as CSV.

use super::{JobKind, JobRecord, JobStatus};
use crate::choices::ControllerKind;
use crate::num::csv;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The format tag of a merged summary.
pub const SUMMARY_FORMAT: &str = "wip-batch-summary/1";

/// One job's line of the summary (the CSV's columns, in order, then the
/// swept parameters).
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
    /// Worst `max |τ|` of the commanded torques, after the clamp when the
    /// runs saturate (N m; track jobs).
    pub max_abs_torque_worst: Option<f64>,
    /// The most plant steps of one run whose command exceeded the torque
    /// limit: clamped to it when the runs saturate, applied beyond it when
    /// they do not (track jobs).
    pub steps_over_torque_limit_worst: Option<usize>,
    /// The runs' torque limit per wheel (N m; track jobs).
    pub tau_max: Option<f64>,
    /// Whether the runs clamped their commands to `tau_max` (track jobs).
    pub saturate: Option<bool>,
    /// The job's values of the batch's swept parameters ([`BatchSummary::parameters`]).
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub parameters: Map<String, Value>,
}

/// The unit of a summary column, for the CSV header (a time's is in its
/// name, `wall_seconds`; the objective's and the residual's depend on the job).
pub fn column_unit(column: &str) -> Option<&'static str> {
    match column {
        "final_position_error_median"
        | "final_position_error_worst"
        | "max_position_error_worst" => Some("m"),
        "final_heading_error_worst" | "max_abs_alpha_worst" => Some("rad"),
        "max_abs_torque_worst" | "tau_max" => Some("N m"),
        _ => None,
    }
}

/// The CSV header of [`SummaryRow`] (the swept parameters' columns follow).
pub const SUMMARY_COLUMNS: [&str; 22] = [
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
    "max_abs_torque_worst",
    "steps_over_torque_limit_worst",
    "tau_max",
    "saturate",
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
            max_abs_torque_worst: None,
            steps_over_torque_limit_worst: None,
            tau_max: None,
            saturate: None,
            parameters: Map::new(),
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
            // A record that predates the torque figures has NaN for the
            // largest torque and 0 for the steps: neither was measured.
            if !s.worst.max_abs_torque.is_nan() {
                row.max_abs_torque_worst = Some(s.worst.max_abs_torque);
                row.steps_over_torque_limit_worst = Some(s.worst.steps_over_torque_limit);
            }
            row.tau_max = t.actuator.map(|a| a.tau_max);
            row.saturate = t.actuator.map(|a| a.saturate);
        }
        row
    }

    /// The row as CSV fields (numbers as the shortest text that reads back
    /// the same, absent values empty, text made safe by [`csv_text`]), the
    /// columns of `parameters` last.
    pub fn csv_fields(&self, parameters: &[String]) -> Vec<String> {
        let n = |x: Option<f64>| x.map(csv).unwrap_or_default();
        let u = |x: Option<usize>| x.map(|v| v.to_string()).unwrap_or_default();
        let mut fields = vec![
            csv_text(&self.job),
            self.kind.name().into(),
            self.status.name().into(),
            csv_text(self.reason.as_deref().unwrap_or("")),
            n(self.wall_seconds),
            n(self.solve_seconds),
            u(self.iterations),
            n(self.objective),
            n(self.max_dynamics_residual),
            csv_text(self.scenario.as_deref().unwrap_or("")),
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
            n(self.max_abs_torque_worst),
            u(self.steps_over_torque_limit_worst),
            n(self.tau_max),
            self.saturate.map(|s| s.to_string()).unwrap_or_default(),
        ];
        fields.extend(parameters.iter().map(|p| match self.parameters.get(p) {
            None | Some(Value::Null) => String::new(),
            Some(Value::Number(x)) => x.as_f64().map(csv).unwrap_or_else(|| x.to_string()),
            Some(Value::String(s)) => csv_text(s),
            Some(v) => csv_text(&v.to_string()),
        }));
        fields
    }
}

/// A text cell of a CSV file: quoted (quotes doubled) when it holds a comma,
/// a quote or a line break, and, when it starts with `=`, `+`, `-`, `@`, a
/// tab or a carriage return (a spreadsheet would run it as a formula:
/// OWASP's CSV injection), prefixed with `'` and quoted. Numbers are never
/// passed through here, so `-0.5` stays a number.
pub fn csv_text(s: &str) -> String {
    let formula = s.starts_with(['=', '+', '-', '@', '\t', '\r']);
    if formula {
        format!("\"'{}\"", s.replace('"', "\"\""))
    } else if s.contains([',', '"', '\n', '\r']) {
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
    /// The swept parameters: the job fields (`overrides.params.mb`,
    /// `scenario_overrides.plant_scale.mb`, `seeds`, ...) that take more than
    /// one value across the manifest, in order of first appearance; each
    /// row's values are in its `parameters`, and the CSV has a column each.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parameters: Vec<String>,
    /// One row per job.
    pub rows: Vec<SummaryRow>,
}

impl BatchSummary {
    /// The summary as JSON, one row per line: the same document as serde's
    /// (it reads back into an equal summary), compact where it is long (a
    /// million jobs made 543 MB of pretty JSON, three quarters of it
    /// indentation and newlines).
    pub fn write_json(&self, out: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut head = vec![
            ("format", serde_json::to_value(&self.format)?),
            ("manifest", serde_json::to_value(&self.manifest)?),
            ("counts", serde_json::to_value(self.counts)?),
            ("runs", serde_json::to_value(self.runs)?),
            ("runs_fell", serde_json::to_value(self.runs_fell)?),
        ];
        if !self.parameters.is_empty() {
            head.push(("parameters", serde_json::to_value(&self.parameters)?));
        }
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

    /// The CSV header: the row's columns, each with its unit where it has
    /// one (`final_position_error_median [m]`), then the parameters'.
    pub fn csv_header(&self) -> Vec<String> {
        SUMMARY_COLUMNS
            .iter()
            .map(|c| match column_unit(c) {
                Some(unit) => format!("{c} [{unit}]"),
                None => c.to_string(),
            })
            .chain(self.parameters.iter().map(|p| csv_text(p)))
            .collect()
    }

    /// The rows as CSV, with a header.
    pub fn to_csv(&self) -> String {
        let mut out = self.csv_header().join(",");
        out.push('\n');
        for r in &self.rows {
            out.push_str(&r.csv_fields(&self.parameters).join(","));
            out.push('\n');
        }
        out
    }
}
