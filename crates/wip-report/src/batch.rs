//! The page of a merged batch (`wip batch merge`): the counts, the
//! distributions (final position errors of every run, falls per scenario,
//! the solve-time CDF) and the table of every job.

use crate::html::{esc, figure, grid_table, kv_table, num, page, LAYOUT_JS};
use crate::plot::LinePlot;
use wip_format::batch::{BatchSummary, JobStatus, SummaryRow, SUMMARY_COLUMNS};

/// A histogram on a logarithmic axis with fixed bins, filled one value at a
/// time (its memory does not grow with the number of values).
#[derive(Debug, Clone, PartialEq)]
pub struct LogHistogram {
    /// log10 of the lower edge of the first bin.
    pub lo_exp: i32,
    /// Bins per decade.
    pub per_decade: usize,
    /// Counts of the bins, from `10^lo_exp` up.
    pub counts: Vec<u64>,
    /// Values below the first bin (zero included).
    pub below: u64,
    /// Values above the last bin.
    pub above: u64,
    /// Values that are not numbers (a NaN).
    pub not_finite: u64,
}

impl LogHistogram {
    /// Bins from `10^lo_exp` to `10^hi_exp`, `per_decade` in each decade.
    pub fn new(lo_exp: i32, hi_exp: i32, per_decade: usize) -> LogHistogram {
        let decades = (hi_exp - lo_exp).max(1) as usize;
        LogHistogram {
            lo_exp,
            per_decade: per_decade.max(1),
            counts: vec![0; decades * per_decade.max(1)],
            below: 0,
            above: 0,
            not_finite: 0,
        }
    }

    /// Count one value.
    pub fn add(&mut self, x: f64) {
        if x.is_nan() {
            self.not_finite += 1;
            return;
        }
        if x <= 0.0 {
            self.below += 1;
            return;
        }
        let pos = (x.log10() - self.lo_exp as f64) * self.per_decade as f64;
        if pos < 0.0 {
            self.below += 1;
        } else if pos >= self.counts.len() as f64 {
            self.above += 1;
        } else {
            self.counts[pos as usize] += 1;
        }
    }

    /// Every value counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.below + self.above + self.not_finite
    }

    /// The lower edge of bin `i`.
    pub fn edge(&self, i: usize) -> f64 {
        10f64.powf(self.lo_exp as f64 + i as f64 / self.per_decade as f64)
    }
}

/// Runs and falls of one scenario under one controller, over all its track jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioFalls {
    /// The scenario's name.
    pub scenario: String,
    /// The controller.
    pub controller: String,
    /// Runs.
    pub runs: usize,
    /// Runs that fell.
    pub fell: usize,
}

/// What the batch page shows besides the summary's rows.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchDistributions {
    /// The final position error of every run of every track job.
    pub final_errors: LogHistogram,
    /// Falls per scenario and controller, in order of first appearance.
    pub falls: Vec<ScenarioFalls>,
    /// The plan jobs' solve times (s), any order (empty without times).
    pub solve_seconds: Vec<f64>,
}

const W: u32 = 520;
const H: u32 = 330;

fn plot(p: LinePlot) -> Result<String, String> {
    p.size(W, H).to_svg().map_err(|e| e.to_string())
}

/// The histogram as a staircase over log10 of the values.
fn histogram_figure(h: &LogHistogram) -> String {
    let mut x = Vec::new();
    let mut y = Vec::new();
    // Trim the empty decades at both ends.
    let first = h.counts.iter().position(|&c| c > 0);
    let last = h.counts.iter().rposition(|&c| c > 0);
    if let (Some(first), Some(last)) = (first, last) {
        let (a, b) = (first.saturating_sub(1), (last + 2).min(h.counts.len()));
        for i in a..b {
            let (l, r) = (h.edge(i).log10(), h.edge(i + 1).log10());
            let c = h.counts[i] as f64;
            x.extend([l, r]);
            y.extend([c, c]);
        }
    }
    let p = LinePlot::new(
        &format!(
            "Final position error, {}",
            wip_format::num::count(h.total() as usize, "run")
        ),
        "log10 final position error (m)",
        "runs",
    )
    .series("runs per bin", &x, &y);
    figure("fig-final-errors", plot(p))
}

/// The empirical CDF of the solve times.
fn cdf_figure(times: &[f64]) -> String {
    let mut t: Vec<f64> = times.iter().copied().filter(|x| x.is_finite()).collect();
    t.sort_by(f64::total_cmp);
    let n = t.len();
    let mut x = Vec::with_capacity(2 * n);
    let mut y = Vec::with_capacity(2 * n);
    for (i, v) in t.iter().enumerate() {
        x.extend([*v, *v]);
        y.extend([i as f64 / n as f64, (i + 1) as f64 / n as f64]);
    }
    let p = LinePlot::new(
        &format!("Solve-time CDF of {n} plan job(s)"),
        "solve time (s)",
        "fraction of jobs",
    )
    .series("solve time", &x, &y);
    figure("fig-solve-cdf", plot(p))
}

/// Falls per scenario and controller: a table with a bar per row.
fn falls_table(falls: &[ScenarioFalls]) -> String {
    let rows: Vec<Vec<String>> = falls
        .iter()
        .map(|f| {
            let share = if f.runs > 0 {
                f.fell as f64 / f.runs as f64
            } else {
                0.0
            };
            vec![
                esc(&f.scenario),
                esc(&f.controller),
                f.runs.to_string(),
                f.fell.to_string(),
                format!(
                    "<span class=\"swatch\" style=\"width:{:.1}em;background:#c53030\"></span>{}",
                    (8.0 * share).max(0.05),
                    num(100.0 * share)
                ),
            ]
        })
        .collect();
    grid_table(
        "falls-table",
        &["scenario", "controller", "runs", "fell", "fell (%)"],
        &rows,
    )
}

/// The jobs table fits a 1400 px window: small type, short numbers, the
/// reason cut to its first words (all of it on hover).
const JOBS_CSS: &str = ".batch-jobs table.grid { font-size: 12px; } \
.batch-jobs td { white-space: nowrap; } \
.batch-jobs td.reason { max-width: 18em; overflow: hidden; text-overflow: ellipsis; } \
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

/// A job's cells: numbers to 4 significant digits, the reason shortened.
fn job_cells(r: &SummaryRow, parameters: &[String]) -> Vec<String> {
    let n = |x: Option<f64>| x.map(num).unwrap_or_default();
    let u = |x: Option<usize>| x.map(|v| v.to_string()).unwrap_or_default();
    let reason = r.reason.as_deref().unwrap_or("");
    let mut cells = vec![
        esc(&r.job),
        r.kind.name().into(),
        status_badge(r),
        format!(
            "<span class=\"reason\" title=\"{}\">{}</span>",
            esc(reason),
            esc(reason)
        ),
        n(r.wall_seconds),
        n(r.solve_seconds),
        u(r.iterations),
        n(r.objective),
        n(r.max_dynamics_residual),
        esc(r.scenario.as_deref().unwrap_or("")),
        r.controller
            .map(|c| c.name().to_string())
            .unwrap_or_default(),
        u(r.runs),
        u(r.fell),
        n(r.final_position_error_median),
        n(r.final_position_error_worst),
        n(r.max_position_error_worst),
        n(r.final_heading_error_worst),
        n(r.max_abs_alpha_worst),
        n(r.max_abs_torque_worst),
        u(r.steps_over_torque_limit_worst),
        n(r.tau_max),
        r.saturate.map(|s| s.to_string()).unwrap_or_default(),
    ];
    cells.extend(parameters.iter().map(|p| match r.parameters.get(p) {
        Some(serde_json::Value::Number(x)) => x.as_f64().map(num).unwrap_or_default(),
        Some(serde_json::Value::String(t)) => esc(t),
        Some(serde_json::Value::Null) | None => String::new(),
        Some(v) => esc(&v.to_string()),
    }));
    cells
}

/// The most metric-versus-parameter figures a page shows.
const MAX_PARAMETER_FIGURES: usize = 6;

/// For each numeric swept parameter: the plan jobs' objective and the track
/// jobs' median final position error (a series per controller) against it.
fn parameter_figures(summary: &BatchSummary) -> Vec<String> {
    let mut figs = Vec::new();
    for (k, p) in summary.parameters.iter().enumerate() {
        let value = |r: &SummaryRow| r.parameters.get(p).and_then(serde_json::Value::as_f64);
        let mut plan = (Vec::new(), Vec::new());
        let mut track: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for r in summary
            .rows
            .iter()
            .filter(|r| r.status != JobStatus::Missing)
        {
            let Some(x) = value(r) else { continue };
            if let Some(y) = r.objective {
                plan.0.push(x);
                plan.1.push(y);
            }
            if let (Some(y), Some(c)) = (r.final_position_error_median, r.controller) {
                match track.iter_mut().find(|s| s.0 == c.name()) {
                    Some(s) => {
                        s.1.push(x);
                        s.2.push(y);
                    }
                    None => track.push((c.name().into(), vec![x], vec![y])),
                }
            }
        }
        if plan.0.len() >= 2 {
            let chart = LinePlot::new(&format!("Objective against {p}"), p, "objective").points(
                "plan jobs",
                &plan.0,
                &plan.1,
            );
            figs.push(figure(&format!("fig-parameter-{k}-objective"), plot(chart)));
        }
        if track.iter().map(|s| s.1.len()).sum::<usize>() >= 2 {
            let mut chart = LinePlot::new(
                &format!("Median final position error against {p}"),
                p,
                "median final position error (m)",
            );
            let positive = track.iter().all(|s| s.2.iter().all(|&y| y > 0.0));
            for (name, x, y) in &track {
                chart = chart.points(name, x, y);
            }
            if positive {
                chart = chart.log_y();
            }
            figs.push(figure(&format!("fig-parameter-{k}-error"), plot(chart)));
        }
    }
    figs.truncate(MAX_PARAMETER_FIGURES);
    figs
}

/// The most jobs the batch page lists (the CSV and JSON summaries hold them all).
pub const MAX_PAGE_ROWS: usize = 2000;

/// The HTML page of a merged batch: counts, the distributions and the jobs'
/// rows (at most [`MAX_PAGE_ROWS`], those not ok first).
pub fn batch_report(summary: &BatchSummary, dist: &BatchDistributions) -> String {
    let c = &summary.counts;
    let counts = kv_table(
        "batch-counts",
        &[
            ("jobs", summary.rows.len().to_string()),
            ("ok", c.ok.to_string()),
            ("not converged", c.not_converged.to_string()),
            ("failed", c.failed.to_string()),
            ("missing", c.missing.to_string()),
            ("closed-loop runs", summary.runs.to_string()),
            ("runs that fell", summary.runs_fell.to_string()),
            (
                "final errors off the histogram",
                format!(
                    "{} below 1e{} m, {} above 1e{} m, {} NaN",
                    dist.final_errors.below,
                    dist.final_errors.lo_exp,
                    dist.final_errors.above,
                    dist.final_errors.lo_exp
                        + (dist.final_errors.counts.len() / dist.final_errors.per_decade) as i32,
                    dist.final_errors.not_finite
                ),
            ),
        ],
    );
    let mut figs = Vec::new();
    if dist.final_errors.total() > 0 {
        figs.push(histogram_figure(&dist.final_errors));
    }
    if !dist.solve_seconds.is_empty() {
        figs.push(cdf_figure(&dist.solve_seconds));
    }
    let falls = if dist.falls.is_empty() {
        String::new()
    } else {
        format!(
            "<div class=\"card table-card\"><h2>Falls per scenario</h2>{}</div>",
            falls_table(&dist.falls)
        )
    };
    // A page a browser can open: a million rows made a 221 MB page. Every job
    // that is not ok is listed first, ok ones fill the rest, in manifest order.
    let mut shown: Vec<usize> = (0..summary.rows.len())
        .filter(|&i| summary.rows[i].status != JobStatus::Ok)
        .take(MAX_PAGE_ROWS)
        .collect();
    let room = MAX_PAGE_ROWS - shown.len();
    shown.extend(
        (0..summary.rows.len())
            .filter(|&i| summary.rows[i].status == JobStatus::Ok)
            .take(room),
    );
    shown.sort_unstable();
    let table_title = if shown.len() < summary.rows.len() {
        format!(
            "Jobs: {} of {} (those not ok first; every job is in summary.csv)",
            shown.len(),
            summary.rows.len()
        )
    } else {
        "Every job".to_string()
    };
    let rows: Vec<Vec<String>> = shown
        .iter()
        .map(|&i| job_cells(&summary.rows[i], &summary.parameters))
        .collect();
    let mut header: Vec<&str> = SUMMARY_COLUMNS.to_vec();
    header.extend(summary.parameters.iter().map(String::as_str));
    figs.extend(parameter_figures(summary));
    let body = format!(
        r#"<header><h1>Batch — {manifest}</h1><p class="sub">{jobs} job(s) · {runs} closed-loop run(s)</p></header>
<section class="row">
<div class="card table-card"><h2>Jobs</h2>{counts}</div>
{falls}
</section>
<section class="plots">
{figs}
</section>
<section class="card wide table-card batch-jobs"><h2>{table_title}</h2>{table}</section>
<style>{JOBS_CSS}</style>
<footer>Generated by wip-report {version}. Self-contained: no network access needed.</footer>"#,
        manifest = esc(&summary.manifest),
        jobs = summary.rows.len(),
        runs = summary.runs,
        figs = figs.join("\n"),
        table = grid_table("batch-jobs", &header, &rows),
        table_title = esc(&table_title),
        version = env!("CARGO_PKG_VERSION"),
    );
    page(
        &format!("WIP batch {}", summary.manifest),
        &body,
        &[LAYOUT_JS],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_format::batch::{JobKind, StatusCounts, SummaryRow, SUMMARY_FORMAT};

    #[test]
    fn the_histogram_counts_every_value_once() {
        let mut h = LogHistogram::new(-6, 1, 4);
        for x in [1e-7, 0.0, 1e-3, 1e-3, 0.5, 100.0, f64::NAN] {
            h.add(x);
        }
        assert_eq!(h.total(), 7);
        assert_eq!((h.below, h.above, h.not_finite), (2, 1, 1));
        assert_eq!(h.counts.iter().sum::<u64>(), 3);
        assert!((h.edge(4) - 1e-5).abs() < 1e-18);
    }

    #[test]
    fn the_page_holds_the_jobs_and_the_distributions() {
        let mut row = SummaryRow::missing("a<b>", JobKind::Plan);
        row.status = JobStatus::Failed;
        let summary = BatchSummary {
            format: SUMMARY_FORMAT.into(),
            manifest: "m.jsonl".into(),
            counts: StatusCounts {
                failed: 1,
                ..Default::default()
            },
            runs: 3,
            runs_fell: 1,
            parameters: Vec::new(),
            rows: vec![row],
        };
        let mut h = LogHistogram::new(-6, 1, 8);
        for x in [1e-3, 2e-3, 0.2] {
            h.add(x);
        }
        let dist = BatchDistributions {
            final_errors: h,
            falls: vec![ScenarioFalls {
                scenario: "push".into(),
                controller: "tvlqr".into(),
                runs: 3,
                fell: 1,
            }],
            solve_seconds: vec![0.2, 0.1],
        };
        let html = batch_report(&summary, &dist);
        assert!(html.starts_with("<!DOCTYPE html>"));
        for part in [
            "fig-final-errors",
            "fig-solve-cdf",
            "falls-table",
            "a&lt;b&gt;",
        ] {
            assert!(html.contains(part), "{part}");
        }
    }

    #[test]
    fn swept_values_are_columns_and_plots_and_a_track_job_that_fell_is_not_green() {
        use wip_format::ControllerKind;
        let rows: Vec<SummaryRow> = (0..4)
            .map(|i| {
                let mut row = SummaryRow::missing(&format!("job-{i}"), JobKind::Track);
                row.status = JobStatus::Ok;
                row.controller = Some(ControllerKind::Tvlqr);
                row.runs = Some(10);
                row.fell = Some(if i == 3 { 2 } else { 0 });
                row.final_position_error_median = Some(1e-3 * (i + 1) as f64);
                row.parameters.insert(
                    "overrides.params.mb".into(),
                    serde_json::json!(0.25 + 0.05 * i as f64),
                );
                row
            })
            .collect();
        let summary = BatchSummary {
            format: SUMMARY_FORMAT.into(),
            manifest: "study.jsonl".into(),
            counts: StatusCounts::default(),
            runs: 40,
            runs_fell: 2,
            parameters: vec!["overrides.params.mb".into()],
            rows,
        };
        let dist = BatchDistributions {
            final_errors: LogHistogram::new(-6, 1, 8),
            falls: vec![],
            solve_seconds: vec![],
        };
        let html = batch_report(&summary, &dist);
        assert!(html.contains("<th>overrides.params.mb</th>"), "a column");
        assert!(html.contains("fig-parameter-0-error"), "a plot against it");
        assert_eq!(html.matches("badge ok").count(), 3);
        assert!(html.contains("ok · 2/10 fell"));
    }

    #[test]
    fn a_large_batch_lists_its_failures_first_and_at_most_max_page_rows() {
        let n = MAX_PAGE_ROWS + 500;
        let rows: Vec<SummaryRow> = (0..n)
            .map(|i| {
                let mut row = SummaryRow::missing(&format!("job-{i:05}"), JobKind::Plan);
                // Three failures, one past the page's ok rows.
                row.status = if [7, 1500, n - 1].contains(&i) {
                    JobStatus::Failed
                } else {
                    JobStatus::Ok
                };
                row
            })
            .collect();
        let summary = BatchSummary {
            format: SUMMARY_FORMAT.into(),
            manifest: "big.jsonl".into(),
            counts: StatusCounts::default(),
            runs: 0,
            runs_fell: 0,
            parameters: Vec::new(),
            rows,
        };
        let dist = BatchDistributions {
            final_errors: LogHistogram::new(-6, 1, 8),
            falls: vec![],
            solve_seconds: vec![],
        };
        let html = batch_report(&summary, &dist);
        let listed = (0..n)
            .filter(|i| html.contains(&format!(">job-{i:05}<")))
            .count();
        assert_eq!(listed, MAX_PAGE_ROWS);
        assert!(
            html.contains(&format!(">job-{:05}<", n - 1)),
            "the last failure is listed"
        );
        assert!(
            !html.contains(&format!(">job-{:05}<", n - 2)),
            "an ok job past the room is not"
        );
        assert!(html.contains(&format!("Jobs: {MAX_PAGE_ROWS} of {n}")));
    }
}
