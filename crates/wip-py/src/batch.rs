//! The batch runner of `wip batch` (the `wip-batch` library): a manifest's
//! plan and track jobs on threads, resumable, and their merged summary.
//! `wip.batch` (python/wip/_batch.py) calls these two.

use crate::detached::{self, Lines, OnInterrupt};
use crate::errors;
use crate::spec::to_python;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use wip_batch::{BatchSettings, Fingerprinter, Job, Manifest, MergeSettings, Selection};
use wip_format::batch::{JobRecord, JobStatus};

/// What a batch says as its jobs end (when verbose): the failures, as the command does.
struct Said<'a>(&'a Lines, PathBuf);

impl wip_batch::Observer for Said<'_> {
    fn finished(&self, job: &Job, record: &JobRecord) {
        let reason = record
            .reason
            .as_deref()
            .and_then(|t| t.lines().next())
            .unwrap_or("");
        self.0.say(format!(
            "{}: line {}: job {}: {}{}",
            self.1.display(),
            job.line,
            record.job,
            record.status.name(),
            if record.status == JobStatus::Ok {
                String::new()
            } else {
                format!(": {reason}")
            }
        ));
    }
}

/// Run a manifest's jobs into `out_dir` on `threads` threads (jobs already
/// done are skipped); a dict of the outcome. Ctrl-C stops the running jobs
/// (finished ones are kept) and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (manifest, out_dir, threads, linear_solver=None, retry_failed=false, verbose=false))]
pub fn run_batch<'py>(
    py: Python<'py>,
    manifest: PathBuf,
    out_dir: PathBuf,
    threads: usize,
    linear_solver: Option<&str>,
    retry_failed: bool,
    verbose: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let threads = wip_batch::check_threads(threads).map_err(|e| errors::batch_error(py, &e))?;
    let linear_solver = linear_solver
        .map(crate::choices::linear_solver)
        .transpose()?;
    let mut prints = Fingerprinter::new(linear_solver);
    let loaded = Manifest::load(&manifest, Selection::All, &mut prints)
        .map_err(|e| errors::batch_error(py, &e))?;
    wip_format::output::check_folder("out_dir", &out_dir)
        .map_err(|e| errors::output_error(py, &e))?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let settings = BatchSettings {
        dir: out_dir,
        threads,
        linear_solver,
        retry_failed,
        interrupt: interrupt.clone(),
        // MUMPS plan jobs run in a thread (MUMPS is serialised within the process).
        worker: None,
    };
    let finished = detached::run(py, verbose, OnInterrupt::Stop(interrupt), move |lines| {
        wip_batch::run(&loaded, &settings, &Said(lines, loaded.path.clone()))
    })?;
    if let Some(e) = finished.interrupted {
        return Err(e);
    }
    let outcome = match finished.value {
        Some(Ok(o)) => o,
        Some(Err(e)) => return Err(errors::batch_error(py, &e)),
        None => {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "internal error: the batch did not end",
            ))
        }
    };
    let out = PyDict::new(py);
    out.set_item("jobs", outcome.jobs)?;
    out.set_item("counts", to_python(py, &outcome.counts)?)?;
    out.set_item("ran", outcome.ran)?;
    out.set_item("skipped", outcome.skipped)?;
    out.set_item("runs_fell", outcome.runs_fell)?;
    let problems = outcome
        .problems
        .iter()
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("line", p.line)?;
            d.set_item("job", &p.job)?;
            d.set_item("status", p.status.name())?;
            d.set_item("reason", &p.reason)?;
            Ok(d)
        })
        .collect::<PyResult<Vec<_>>>()?;
    out.set_item("problems", problems)?;
    Ok(out)
}

/// Merge a batch's records into `summary.csv`, `summary.json` and
/// `report.html` in `out_dir` (`wip batch merge`); a dict of the outcome.
#[pyfunction]
#[pyo3(signature = (manifest, out_dir, times=true))]
pub fn merge_batch<'py>(
    py: Python<'py>,
    manifest: PathBuf,
    out_dir: PathBuf,
    times: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let settings = MergeSettings {
        dir: out_dir,
        csv: None,
        json: None,
        html: None,
        times,
    };
    let o = py
        .detach(|| wip_batch::merge(&manifest, &settings))
        .map_err(|e| errors::batch_error(py, &e))?;
    let out = PyDict::new(py);
    out.set_item("jobs", o.jobs)?;
    out.set_item("counts", to_python(py, &o.counts)?)?;
    out.set_item("runs", o.runs)?;
    out.set_item("runs_fell", o.runs_fell)?;
    let [csv, json, html] = &o.written;
    out.set_item("csv", csv.display().to_string())?;
    out.set_item("json", json.display().to_string())?;
    out.set_item("html", html.display().to_string())?;
    Ok(out)
}
