//! `wip batch merge`: every job's record gathered into one summary (CSV and
//! JSON) and a report page, one job and one record at a time.

use crate::error::BatchError;
use crate::fingerprint::Fingerprinter;
use crate::manifest::{Job, Manifest, Selection};
use crate::record::valid_record_by;
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use wip_format::batch::{
    BatchSummary, JobKind, JobRecord, ManifestJob, StatusCounts, SummaryRow, SUMMARY_FORMAT,
};
use wip_format::output::{InputGuard, Naming, Outputs};
use wip_report::{BatchDistributions, LogHistogram, ScenarioFalls};

/// Where a merge writes, and what it leaves out.
#[derive(Debug, Clone)]
pub struct MergeSettings {
    /// The batch's output folder (its records; the default outputs' folder).
    pub dir: PathBuf,
    /// The CSV summary (default `DIR/summary.csv`).
    pub csv: Option<PathBuf>,
    /// The JSON summary (default `DIR/summary.json`).
    pub json: Option<PathBuf>,
    /// The report page (default `DIR/report.html`).
    pub html: Option<PathBuf>,
    /// Keep the wall and solve times (off: two runs' summaries compare equal).
    pub times: bool,
}

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct MergeOutcome {
    /// Jobs by status.
    pub counts: StatusCounts,
    /// Jobs.
    pub jobs: usize,
    /// Closed-loop runs, and how many fell.
    pub runs: usize,
    /// Of which fell.
    pub runs_fell: usize,
    /// The CSV, JSON and HTML files written.
    pub written: [PathBuf; 3],
}

/// The batch parameters of a job: its files, controller, seeds and every
/// leaf of its overrides, by field path.
fn job_parameters(job: &ManifestJob) -> Map<String, Value> {
    fn leaves(prefix: &str, v: &Value, out: &mut Map<String, Value>) {
        match v {
            Value::Object(m) if !m.is_empty() => {
                for (k, x) in m {
                    leaves(&format!("{prefix}.{k}"), x, out);
                }
            }
            v => {
                out.insert(prefix.to_string(), v.clone());
            }
        }
    }
    let mut out = Map::new();
    let path = |p: &Path| Value::String(p.display().to_string());
    match job {
        ManifestJob::Plan(p) => {
            out.insert("spec".into(), path(&p.spec));
            for (k, v) in p.overrides.iter().flatten() {
                leaves(&format!("overrides.{k}"), v, &mut out);
            }
        }
        ManifestJob::Track(t) => {
            for (name, p) in [("plan", &t.plan), ("spec", &t.spec)] {
                if let Some(p) = p {
                    out.insert(name.into(), path(p));
                }
            }
            out.insert("scenario".into(), path(&t.scenario));
            for (k, v) in t.overrides.iter().flatten() {
                leaves(&format!("overrides.{k}"), v, &mut out);
            }
            for (k, v) in t.scenario_overrides.iter().flatten() {
                leaves(&format!("scenario_overrides.{k}"), v, &mut out);
            }
            if let Some(c) = t.controller {
                out.insert("controller".into(), c.name().into());
            }
            if let Some(n) = t.seeds {
                out.insert("seeds".into(), n.into());
            }
            if let Some(s) = t.seed {
                out.insert("seed".into(), s.into());
            }
        }
    }
    out
}

/// The parameters that take more than one value across the rows of one
/// kind (absent counts as a value; a track job's `seeds` is not swept
/// because plan jobs have none), in order of first appearance; each row
/// keeps those.
fn keep_varying(rows: &mut [SummaryRow]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in rows.iter() {
        for k in r.parameters.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    names.retain(|k| {
        [JobKind::Plan, JobKind::Track].into_iter().any(|kind| {
            let mut values = rows
                .iter()
                .filter(|r| r.kind == kind)
                .map(|r| r.parameters.get(k));
            values
                .next()
                .is_some_and(|first| values.any(|v| v != first))
        })
    });
    for r in rows.iter_mut() {
        r.parameters.retain(|k, _| names.contains(k));
    }
    names
}

/// What the merge gathers while it reads.
struct Gathered {
    counts: StatusCounts,
    rows: Vec<SummaryRow>,
    dist: BatchDistributions,
    runs: usize,
    runs_fell: usize,
}

impl Gathered {
    fn add(&mut self, job: &Job, record: Option<JobRecord>, times: bool) {
        let mut row = match &record {
            Some(r) => SummaryRow::of(r, times),
            None => SummaryRow::missing(job.spec.output(), job.spec.kind()),
        };
        row.parameters = job_parameters(&job.spec);
        if let Some(t) = record.as_ref().and_then(|r| r.track.as_ref()) {
            for &e in &t.final_position_errors {
                self.dist.final_errors.add(e);
            }
            self.runs = self.runs.saturating_add(t.summary.n);
            self.runs_fell = self.runs_fell.saturating_add(t.summary.n_fell);
            let controller = t.controller.name();
            match self
                .dist
                .falls
                .iter_mut()
                .find(|f| f.scenario == t.scenario && f.controller == controller)
            {
                Some(f) => {
                    f.runs = f.runs.saturating_add(t.summary.n);
                    f.fell = f.fell.saturating_add(t.summary.n_fell);
                }
                None => self.dist.falls.push(ScenarioFalls {
                    scenario: t.scenario.clone(),
                    controller: controller.into(),
                    runs: t.summary.n,
                    fell: t.summary.n_fell,
                }),
            }
        }
        if let (Some(p), true) = (record.as_ref().and_then(|r| r.plan.as_ref()), times) {
            self.dist.solve_seconds.push(p.solve_seconds);
        }
        self.counts.add(row.status);
        self.rows.push(row);
    }
}

/// The three outputs, each `(option, path, naming)`: given, or `DIR/NAME`.
fn outputs(s: &MergeSettings) -> [(&'static str, PathBuf, Naming); 3] {
    let pick = |option, given: &Option<PathBuf>, name| match given {
        Some(p) => (option, p.clone(), Naming::Given),
        None => (option, s.dir.join(name), Naming::Owned),
    };
    [
        pick("--csv", &s.csv, "summary.csv"),
        pick("--json", &s.json, "summary.json"),
        pick("--html", &s.html, "report.html"),
    ]
}

/// Merge the records of the batch of `manifest`; every output is checked
/// first against each other and against every file the merge reads (the
/// manifest, each record, each job's inputs and output).
pub fn merge(manifest: &Path, s: &MergeSettings) -> Result<MergeOutcome, BatchError> {
    let outs = outputs(s);
    let pick = |n: Naming| -> Vec<(&str, &Path)> {
        outs.iter()
            .filter(|o| o.2 == n)
            .map(|o| (o.0, o.1.as_path()))
            .collect()
    };
    let guard = InputGuard::named(&pick(Naming::Given), &pick(Naming::Owned))?;
    guard.check("the manifest", manifest)?;
    let mut g = Gathered {
        counts: StatusCounts::default(),
        rows: Vec::new(),
        dist: BatchDistributions {
            final_errors: LogHistogram::new(-14, 2, 8),
            falls: Vec::new(),
            solve_seconds: Vec::new(),
        },
        runs: 0,
        runs_fell: 0,
    };
    let mut prints = Fingerprinter::new(None);
    let mut refused = None;
    let mut files = Fingerprinter::new(None);
    Manifest::visit(manifest, Selection::All, &mut prints, |job| {
        let checks = [
            ("a job's record", s.dir.join(job.record_file())),
            ("a job's output", s.dir.join(job.output_file())),
        ];
        for (what, p) in checks
            .iter()
            .map(|(w, p)| (*w, p))
            .chain(job.files.iter().map(|p| ("a job's input", p)))
        {
            if let Err(e) = guard.check(what, p) {
                refused.get_or_insert(e);
            }
        }
        let record = valid_record_by(&s.dir, &job, |r| {
            r.fingerprint
                == files.fingerprint(&job.canonical, &job.files, r.linear_solver.as_deref())
        });
        g.add(&job, record, s.times);
    })?;
    if let Some(e) = refused {
        return Err(e.into());
    }
    write(manifest, g, outs)
}

/// Write the summary and the page, all or none.
fn write(
    manifest: &Path,
    mut g: Gathered,
    outs: [(&'static str, PathBuf, Naming); 3],
) -> Result<MergeOutcome, BatchError> {
    let parameters = keep_varying(&mut g.rows);
    let summary = BatchSummary {
        format: SUMMARY_FORMAT.into(),
        manifest: manifest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        counts: g.counts,
        runs: g.runs,
        runs_fell: g.runs_fell,
        parameters,
        rows: g.rows,
    };
    let page = wip_report::batch_report(&summary, &g.dist);
    let [(_, csv, csv_n), (_, json, json_n), (_, html, html_n)] = &outs;
    let mut staged = Outputs::new();
    staged.stage_with(csv, *csv_n, |w| w.write_all(summary.to_csv().as_bytes()))?;
    staged.stage_with(json, *json_n, |w| summary.write_json(w))?;
    staged.stage_with(html, *html_n, |w| w.write_all(page.as_bytes()))?;
    staged.commit()?;
    Ok(MergeOutcome {
        counts: summary.counts,
        jobs: summary.rows.len(),
        runs: summary.runs,
        runs_fell: summary.runs_fell,
        written: [csv.clone(), json.clone(), html.clone()],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(kind: JobKind, parameters: Value) -> SummaryRow {
        let mut r = SummaryRow::missing("j", kind);
        r.parameters = parameters.as_object().unwrap().clone();
        r
    }

    #[test]
    fn a_value_that_varies_only_between_kinds_is_not_swept() {
        use serde_json::json;
        let mut rows = vec![
            row(
                JobKind::Plan,
                json!({"spec": "a.json", "overrides.params.mb": 0.25}),
            ),
            row(
                JobKind::Plan,
                json!({"spec": "b.json", "overrides.params.mb": 0.3}),
            ),
            row(
                JobKind::Track,
                json!({"spec": "a.json", "scenario": "s.json", "seeds": 20}),
            ),
            row(
                JobKind::Track,
                json!({"spec": "a.json", "scenario": "t.json", "seeds": 20}),
            ),
        ];
        assert_eq!(
            keep_varying(&mut rows),
            ["overrides.params.mb", "spec", "scenario"]
        );
        assert!(!rows[2].parameters.contains_key("seeds"));
    }
}
