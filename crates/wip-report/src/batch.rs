//! The page of a merged batch (`wip batch merge`): the counts, the
//! distributions (final position errors of every run, falls per scenario,
//! the solve-time CDF) and the table of every job.

use crate::batch_jobs::{jobs_table, JOBS_CSS};
use crate::html::{esc, figure, grid_table, kv_table, num, page, LAYOUT_JS};
use crate::plot::LinePlot;
use std::fmt::Write as _;
use wip_format::batch::{BatchSummary, JobKind, JobStatus, SummaryRow};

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

/// The most metric-versus-parameter figures a page shows.
const MAX_PARAMETER_FIGURES: usize = 6;

/// Points of one series of a metric-versus-parameter figure.
#[derive(Default)]
struct Series {
    name: String,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// Add the point `(x, y)` to the series `name` (made when new).
fn add_point(series: &mut Vec<Series>, name: &str, x: f64, y: f64) {
    let at = match series.iter().position(|s| s.name == name) {
        Some(i) => i,
        None => {
            series.push(Series {
                name: name.into(),
                ..Series::default()
            });
            series.len() - 1
        }
    };
    series[at].x.push(x);
    series[at].y.push(y);
}

/// Whether the series hold at least two different parameter values.
fn spans_values(series: &[Series]) -> bool {
    let mut xs = series.iter().flat_map(|s| s.x.iter());
    xs.next().is_some_and(|&first| xs.any(|&x| x != first))
}

/// For each numeric swept parameter that takes two values or more: the plan
/// jobs' objective (a series per spec when the spec is swept too) and the
/// track jobs' median final position error (a series per controller)
/// against it.
fn parameter_figures(summary: &BatchSummary) -> Vec<String> {
    let mut figs = Vec::new();
    for (k, p) in summary.parameters.iter().enumerate() {
        let value = |r: &SummaryRow| r.parameters.get(p).and_then(serde_json::Value::as_f64);
        let (mut plan, mut track) = (Vec::new(), Vec::new());
        for r in summary
            .rows
            .iter()
            .filter(|r| r.status != JobStatus::Missing)
        {
            let Some(x) = value(r) else { continue };
            if let (Some(y), JobKind::Plan) = (r.objective, r.kind) {
                let spec = r.parameters.get("spec").and_then(|v| v.as_str());
                let name = spec
                    .and_then(|s| std::path::Path::new(s).file_stem())
                    .map_or("plan jobs".into(), |s| s.to_string_lossy().into_owned());
                add_point(&mut plan, &name, x, y);
            }
            if let (Some(y), Some(c)) = (r.final_position_error_median, r.controller) {
                add_point(&mut track, c.name(), x, y);
            }
        }
        if spans_values(&plan) {
            let mut chart = LinePlot::new(&format!("Objective against {p}"), p, "objective");
            for s in &plan {
                chart = chart.points(&s.name, &s.x, &s.y);
            }
            figs.push(figure(&format!("fig-parameter-{k}-objective"), plot(chart)));
        }
        if spans_values(&track) {
            let mut chart = LinePlot::new(
                &format!("Median final position error against {p}"),
                p,
                "median final position error (m)",
            );
            let positive = track.iter().all(|s| s.y.iter().all(|&y| y > 0.0));
            for s in &track {
                chart = chart.points(&s.name, &s.x, &s.y);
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
    let counts = counts_table(summary, dist);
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
    let (table_title, tables) = jobs_section(summary);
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
<section class="card wide table-card batch-jobs"><h2>{table_title}</h2>{tables}</section>
<style>{JOBS_CSS}</style>
<footer>Generated by wip-report {version}. Self-contained: no network access needed.</footer>"#,
        manifest = esc(&summary.manifest),
        jobs = summary.rows.len(),
        runs = summary.runs,
        figs = figs.join("\n"),
        table_title = esc(&table_title),
        version = env!("CARGO_PKG_VERSION"),
    );
    page(
        &format!("WIP batch {}", summary.manifest),
        &body,
        &[LAYOUT_JS],
    )
}

/// The batch's counts: jobs by outcome, runs, falls, errors off the histogram.
fn counts_table(summary: &BatchSummary, dist: &BatchDistributions) -> String {
    let c = &summary.counts;
    kv_table(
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
    )
}

/// The jobs' tables (one per kind) and their title: at most [`MAX_PAGE_ROWS`]
/// rows, those not ok first.
fn jobs_section(summary: &BatchSummary) -> (String, String) {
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
    let mut tables = String::new();
    for kind in [JobKind::Plan, JobKind::Track] {
        let rows: Vec<&SummaryRow> = shown
            .iter()
            .map(|&i| &summary.rows[i])
            .filter(|r| r.kind == kind)
            .collect();
        if !rows.is_empty() {
            let _ = write!(
                tables,
                "<h3>{} jobs</h3>{}",
                if kind == JobKind::Plan {
                    "Plan"
                } else {
                    "Track"
                },
                jobs_table(summary, &rows, kind)
            );
        }
    }
    (table_title, tables)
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
        assert!(
            html.contains("<th title=\"overrides.params.mb\">params.<wbr>mb</th>"),
            "a column"
        );
        assert!(html.contains("fig-parameter-0-error"), "a plot against it");
        assert_eq!(html.matches("badge ok").count(), 3);
        assert!(html.contains("ok · 2/10 fell"));
    }

    #[test]
    fn each_kind_of_job_gets_its_own_columns_short_numbers_and_files_by_name() {
        use wip_format::ControllerKind;
        let mut plan = SummaryRow::missing("p", JobKind::Plan);
        plan.status = JobStatus::Ok;
        plan.objective = Some(0.0025324540);
        plan.max_dynamics_residual = Some(3.6123e-14);
        plan.parameters.insert(
            "spec".into(),
            "../../examples/paper-4-waypoints.json".into(),
        );
        let mut other = plan.clone();
        other.job = "p2".into();
        other
            .parameters
            .insert("spec".into(), "../../examples/straight-run.json".into());
        let mut track = SummaryRow::missing("t", JobKind::Track);
        track.status = JobStatus::Ok;
        track.controller = Some(ControllerKind::Nmpc);
        track.scenario = Some("push".into());
        track.max_abs_torque_worst = Some(1.4999999);
        track.parameters.insert("controller".into(), "nmpc".into());
        track.parameters.insert("seeds".into(), 20.into());
        let summary = BatchSummary {
            format: SUMMARY_FORMAT.into(),
            manifest: "m.jsonl".into(),
            counts: StatusCounts::default(),
            runs: 1,
            runs_fell: 0,
            parameters: vec!["spec".into(), "controller".into(), "seeds".into()],
            rows: vec![plan, other, track],
        };
        let dist = BatchDistributions {
            final_errors: LogHistogram::new(-6, 1, 8),
            falls: vec![],
            solve_seconds: vec![],
        };
        let html = batch_report(&summary, &dist);
        let table = |id: &str| {
            let start = html.find(&format!("id=\"batch-jobs-{id}\"")).unwrap();
            html[start..start + html[start..].find("</table>").unwrap()].to_string()
        };
        let (plans, tracks) = (table("plan"), table("track"));
        assert!(plans.contains(">objective<") && !plans.contains("max |τ|"));
        assert!(tracks.contains(">max <span class=\"nw\">|τ|</span> (N&nbsp;m)<"));
        assert!(!tracks.contains(">objective<"));
        assert!(plans.contains("<td>0.00253</td>") && plans.contains("<td>3.61e-14</td>"));
        assert!(tracks.contains("<td>1.5</td>"), "{tracks}");
        assert!(
            plans.contains(">paper-4-waypoints</span>"),
            "the spec by its name"
        );
        assert_eq!(tracks.matches(">controller<").count(), 1, "not twice");
        assert!(!tracks.contains(">seeds<"), "one value: not a column");
        assert!(html.contains("The same for each: seeds = 20"));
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
