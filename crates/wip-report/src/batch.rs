//! The page of a merged batch (`wip batch merge`): the counts, the
//! distributions (final position errors of every run, falls per scenario,
//! the solve-time CDF) and the table of every job.

use crate::html::{esc, figure, grid_table, kv_table, num, page, LAYOUT_JS};
use crate::plot::LinePlot;
use wip_format::batch::{BatchSummary, JobStatus, SUMMARY_COLUMNS};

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

/// Runs and falls of one scenario over all its track jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioFalls {
    /// The scenario's name.
    pub scenario: String,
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
    /// Falls per scenario, in order of first appearance.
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
        &format!("Final position error, {} runs", h.total()),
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

/// Falls per scenario: a table with a bar per row.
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
        &["scenario", "runs", "fell", "fell (%)"],
        &rows,
    )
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
        .map(|&i| &summary.rows[i])
        .map(|r| {
            let mut cells: Vec<String> = r
                .csv_fields()
                .into_iter()
                .map(|f| esc(f.trim_matches('"')))
                .collect();
            cells[2] = match r.status {
                JobStatus::Ok => format!("<span class=\"badge ok\">{}</span>", cells[2]),
                _ => format!("<span class=\"badge bad\">{}</span>", cells[2]),
            };
            cells
        })
        .collect();
    let body = format!(
        r#"<header><h1>Batch — {manifest}</h1><p class="sub">{jobs} job(s) · {runs} closed-loop run(s)</p></header>
<section class="row">
<div class="card table-card"><h2>Jobs</h2>{counts}</div>
{falls}
</section>
<section class="plots">
{figs}
</section>
<section class="card wide table-card"><h2>{table_title}</h2>{table}</section>
<footer>Generated by wip-report {version}. Self-contained: no network access needed.</footer>"#,
        manifest = esc(&summary.manifest),
        jobs = summary.rows.len(),
        runs = summary.runs,
        figs = figs.join("\n"),
        table = grid_table("batch-jobs", &SUMMARY_COLUMNS, &rows),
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
