//! The jobs tables of the batch page: one per kind of job, each with its
//! kind's columns and the swept values that vary across its rows, sized to
//! fit a 1400 px window.

use crate::html::{esc, num};
use std::fmt::Write as _;
use wip_format::batch::{BatchSummary, JobKind, JobStatus, SummaryRow};

/// The jobs tables fit a 1400 px window: small type, numbers to 3
/// significant digits, short headers with their units (the summary's field
/// on hover), long job names wrapped, a failed job's reason on a row of its
/// own, and a table per kind of job with that kind's columns only.
pub(crate) const JOBS_CSS: &str = ".batch-jobs table.grid { font-size: 12px; } \
.batch-jobs td { white-space: nowrap; } \
.batch-jobs table.grid th, .batch-jobs table.grid td { padding: 3px 5px; } \
.batch-jobs .nw { white-space: nowrap; } \
.batch-jobs .value { display: inline-block; white-space: normal; max-width: 10em; text-align: left; } \
.batch-jobs th { white-space: normal; vertical-align: bottom; max-width: 6.5em; } \
.batch-jobs th:first-child { max-width: none; } \
.batch-jobs td:first-child { white-space: normal; overflow-wrap: anywhere; min-width: 9em; \
max-width: 16em; } \
.batch-jobs tr.reason td { white-space: pre-wrap; text-align: left; color: #742a2a; \
max-width: none; } \
.batch-jobs h3 { font-size: 14px; margin: 10px 0 4px; } \
.badge.warn { background: #c05621; }";

/// A job's status as a badge: green only for an ok job none of whose runs fell.
fn status_badge(r: &SummaryRow) -> String {
    match (r.status, r.fell) {
        (JobStatus::Ok, Some(f)) if f > 0 => format!(
            "<span class=\"badge warn\">ok · {f}/{} fell</span>",
            r.runs.unwrap_or(0)
        ),
        (JobStatus::Ok, _) => "<span class=\"badge ok\">ok</span>".into(),
        (s, _) => format!("<span class=\"badge bad\">{}</span>", s.name()),
    }
}

/// A figure of a jobs table: 3 significant digits.
fn n3(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => wip_format::num::significant(v, 3),
        Some(v) => num(v),
        None => String::new(),
    }
}

fn count_cell(x: Option<usize>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// One column of a jobs table: its header (short HTML, with the unit), the
/// summary field it shows (the header's tooltip and the CSV's column), its cell.
struct JobColumn {
    head: &'static str,
    field: &'static str,
    cell: fn(&SummaryRow) -> String,
}

/// The columns every job has (a job's reason, when it has one, is a row of
/// its own under it, as wide as the table).
const COMMON_COLUMNS: [JobColumn; 2] = [
    JobColumn {
        head: "job",
        field: "job",
        cell: |r| esc(&r.job),
    },
    JobColumn {
        head: "status",
        field: "status",
        cell: status_badge,
    },
];

/// A plan job's columns after the common ones.
const PLAN_COLUMNS: [JobColumn; 5] = [
    JobColumn {
        head: "wall (s)",
        field: "wall_seconds",
        cell: |r| n3(r.wall_seconds),
    },
    JobColumn {
        head: "solve (s)",
        field: "solve_seconds",
        cell: |r| n3(r.solve_seconds),
    },
    JobColumn {
        head: "iter.",
        field: "iterations",
        cell: |r| count_cell(r.iterations),
    },
    JobColumn {
        head: "objective",
        field: "objective",
        cell: |r| n3(r.objective),
    },
    JobColumn {
        head: "dynamics residual",
        field: "max_dynamics_residual",
        cell: |r| n3(r.max_dynamics_residual),
    },
];

/// A track job's columns after the common ones.
const TRACK_COLUMNS: [JobColumn; 14] = [
    JobColumn {
        head: "wall (s)",
        field: "wall_seconds",
        cell: |r| n3(r.wall_seconds),
    },
    JobColumn {
        head: "scenario",
        field: "scenario",
        cell: |r| esc(r.scenario.as_deref().unwrap_or("")),
    },
    JobColumn {
        head: "controller",
        field: "controller",
        cell: |r| {
            r.controller
                .map(|c| c.name().to_string())
                .unwrap_or_default()
        },
    },
    JobColumn {
        head: "runs",
        field: "runs",
        cell: |r| count_cell(r.runs),
    },
    JobColumn {
        head: "fell",
        field: "fell",
        cell: |r| count_cell(r.fell),
    },
    JobColumn {
        head: "final error, median (m)",
        field: "final_position_error_median",
        cell: |r| n3(r.final_position_error_median),
    },
    JobColumn {
        head: "final error, worst (m)",
        field: "final_position_error_worst",
        cell: |r| n3(r.final_position_error_worst),
    },
    JobColumn {
        head: "max error, worst (m)",
        field: "max_position_error_worst",
        cell: |r| n3(r.max_position_error_worst),
    },
    JobColumn {
        head: "heading error, worst (rad)",
        field: "final_heading_error_worst",
        cell: |r| n3(r.final_heading_error_worst),
    },
    JobColumn {
        head: "max <span class=\"nw\">|α|</span> (rad)",
        field: "max_abs_alpha_worst",
        cell: |r| n3(r.max_abs_alpha_worst),
    },
    JobColumn {
        head: "max <span class=\"nw\">|τ|</span> (N&nbsp;m)",
        field: "max_abs_torque_worst",
        cell: |r| n3(r.max_abs_torque_worst),
    },
    JobColumn {
        head: "steps over τmax",
        field: "steps_over_torque_limit_worst",
        cell: |r| count_cell(r.steps_over_torque_limit_worst),
    },
    JobColumn {
        head: "τmax (N&nbsp;m)",
        field: "tau_max",
        cell: |r| n3(r.tau_max),
    },
    JobColumn {
        head: "clamped",
        field: "saturate",
        cell: |r| match r.saturate {
            Some(true) => "yes".into(),
            Some(false) => "no".into(),
            None => String::new(),
        },
    },
];

/// The swept parameters a table of `kind` shows: those that vary across
/// its rows, less the ones a column already shows (a track job's scenario,
/// controller); and those its rows all share, for a line above it.
fn table_parameters<'a>(
    summary: &'a BatchSummary,
    rows: &[&SummaryRow],
    kind: JobKind,
) -> (Vec<&'a str>, Vec<&'a str>) {
    let (mut varying, mut shared) = (Vec::new(), Vec::new());
    for p in summary.parameters.iter().map(String::as_str) {
        if kind == JobKind::Track && matches!(p, "scenario" | "controller") {
            continue;
        }
        let mut values = rows.iter().map(|r| r.parameters.get(p));
        let first = values.next().flatten();
        if values.any(|v| v != first) {
            varying.push(p);
        } else if first.is_some_and(|v| !v.is_null()) {
            shared.push(p);
        }
    }
    (varying, shared)
}

/// A swept parameter's header: its field without the `overrides.` part.
fn parameter_head(p: &str) -> &str {
    p.strip_prefix("overrides.")
        .or_else(|| p.strip_prefix("scenario_overrides."))
        .unwrap_or(p)
}

/// A swept value in a cell: a file by its name without the folders and
/// extension, a number as short as it reads back, other values as JSON.
fn parameter_cell(p: &str, v: Option<&serde_json::Value>) -> String {
    match v {
        Some(serde_json::Value::String(t)) if matches!(p, "spec" | "plan" | "scenario") => {
            let stem = std::path::Path::new(t)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            format!("<span title=\"{}\">{}</span>", esc(t), esc(&stem))
        }
        Some(serde_json::Value::String(t)) => esc(t),
        Some(serde_json::Value::Number(x)) => {
            x.as_f64().map(wip_format::num::short).unwrap_or_default()
        }
        Some(serde_json::Value::Null) | None => String::new(),
        Some(v) => format!(
            "<span class=\"value\" title=\"{}\">{}</span>",
            esc(&v.to_string()),
            esc(&compact(v))
        ),
    }
}

/// A JSON value as short text: `{"t": 1.0, "d_valpha": 2.0}` as
/// `d_valpha 2, t 1`, a list's entries joined by `; `.
fn compact(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Number(x) => x.as_f64().map(wip_format::num::short).unwrap_or_default(),
        Value::String(t) => t.clone(),
        Value::Array(a) => a.iter().map(compact).collect::<Vec<_>>().join("; "),
        Value::Object(m) => m
            .iter()
            .map(|(k, x)| format!("{k} {}", compact(x)))
            .collect::<Vec<_>>()
            .join(", "),
        v => v.to_string(),
    }
}

/// The table of the shown jobs of one kind, with that kind's columns and
/// the swept parameters its rows have.
pub(crate) fn jobs_table(summary: &BatchSummary, rows: &[&SummaryRow], kind: JobKind) -> String {
    let columns: Vec<&JobColumn> = COMMON_COLUMNS
        .iter()
        .chain(match kind {
            JobKind::Plan => PLAN_COLUMNS.iter(),
            JobKind::Track => TRACK_COLUMNS.iter(),
        })
        .collect();
    let (parameters, shared) = table_parameters(summary, rows, kind);
    let mut s = String::new();
    if let Some(first) = rows.first() {
        let same: Vec<String> = shared
            .iter()
            .map(|p| {
                format!(
                    "{} = {}",
                    esc(parameter_head(p)),
                    parameter_cell(p, first.parameters.get(*p))
                )
            })
            .collect();
        if !same.is_empty() {
            let _ = write!(
                s,
                "<p class=\"note\">The same for each: {}</p>",
                same.join(", ")
            );
        }
    }
    let _ = write!(
        s,
        "<table class=\"grid\" id=\"batch-jobs-{}\"><thead><tr>",
        kind.name()
    );
    for c in &columns {
        let _ = write!(s, "<th title=\"{}\">{}</th>", c.field, c.head);
    }
    for p in &parameters {
        // A break may follow a dot or an underscore: `plant_scale.mb` is one word.
        let head = esc(parameter_head(p))
            .replace('.', ".<wbr>")
            .replace('_', "_<wbr>");
        let _ = write!(s, "<th title=\"{}\">{head}</th>", esc(p));
    }
    s.push_str("</tr></thead><tbody>");
    for r in rows {
        s.push_str("<tr>");
        for c in &columns {
            let _ = write!(s, "<td>{}</td>", (c.cell)(r));
        }
        for p in &parameters {
            let _ = write!(s, "<td>{}</td>", parameter_cell(p, r.parameters.get(*p)));
        }
        s.push_str("</tr>");
        if let Some(reason) = r.reason.as_deref().filter(|t| !t.is_empty()) {
            let _ = write!(
                s,
                "<tr class=\"reason\"><td colspan=\"{}\">{}</td></tr>",
                columns.len() + parameters.len(),
                esc(reason)
            );
        }
    }
    s.push_str("</tbody></table>");
    s
}
