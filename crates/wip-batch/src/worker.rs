//! Worker processes: a plan job whose linear solver is MUMPS (serialised
//! within a process) runs, beside other threads, in a process of its own.
//! The worker is handed the job itself on its standard input (its line, its
//! folder and its fingerprint), never an index into a manifest that may have
//! changed; it checks the fingerprint against the files as they are now,
//! solves, and answers on its standard output with the record and the plan.
//! The batch writes them.

use crate::error::BatchError;
use crate::fingerprint::Fingerprinter;
use crate::manifest::{validate_job, Job, Manifest};
use crate::record::{failed_record, recorded_output};
use crate::run::{Ctx, Finished};
use serde::{Deserialize, Serialize};
use std::ffi::OsString;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;
use wip_format::batch::{JobRecord, ManifestJob, MAX_LINE_BYTES};
use wip_format::Document;
use wip_plan::LinearSolverKind;

/// How to start a worker process: a program and its arguments (the `wip`
/// binary: `wip batch --worker`), which then calls [`serve`].
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerCommand {
    /// The program.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<OsString>,
}

/// What a worker is handed on its standard input.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkerRequest {
    /// The job's manifest line, as read.
    pub line: serde_json::Value,
    /// Its index among the manifest's jobs.
    pub index: usize,
    /// Its line number.
    pub line_number: usize,
    /// The folder its paths are relative to.
    pub base: PathBuf,
    /// Its fingerprint when the batch read the manifest.
    pub fingerprint: String,
    /// The batch's `--linear-solver`.
    pub linear_solver: Option<LinearSolverKind>,
}

/// Run one job in a worker process and read its answer.
pub(crate) fn run_in_worker(
    ctx: &Ctx,
    job: &Job,
    worker: &WorkerCommand,
    started: Instant,
) -> Option<Finished> {
    let fail = |reason: String| Some((failed_record(job, started, reason), None));
    let request = WorkerRequest {
        line: serde_json::from_str(&job.canonical).unwrap_or_default(),
        index: job.index,
        line_number: job.line,
        base: ctx.manifest.base.clone(),
        fingerprint: job.fingerprint.clone(),
        linear_solver: ctx.settings.linear_solver,
    };
    let spawned = std::process::Command::new(&worker.program)
        .args(&worker.args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => return fail(format!("cannot start a worker process: {e}")),
    };
    if let Some(mut stdin) = child.stdin.take() {
        let _ = serde_json::to_writer(&mut stdin, &request);
    }
    let out = match child.wait_with_output() {
        Ok(o) => o,
        Err(e) => return fail(format!("its worker process: {e}")),
    };
    if ctx.interrupted() {
        return None;
    }
    match answer(job, &out.stdout) {
        Ok(finished) if out.status.success() => Some(finished),
        result => {
            let err = String::from_utf8_lossy(&out.stderr);
            let tail: Vec<&str> = err.lines().rev().take(3).collect();
            let why = result.err().unwrap_or_default();
            fail(format!(
                "its worker process ended with {} without a usable answer{}: {}",
                out.status,
                if why.is_empty() {
                    String::new()
                } else {
                    format!(" ({why})")
                },
                tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
            ))
        }
    }
}

/// A worker's answer: the record's line, then the output's bytes; the
/// record must be this job's and vouch for exactly those bytes.
fn answer(job: &Job, stdout: &[u8]) -> Result<Finished, String> {
    let cut = stdout.iter().position(|&b| b == b'\n').ok_or("no record")?;
    let text = std::str::from_utf8(&stdout[..cut]).map_err(|e| e.to_string())?;
    let record =
        JobRecord::from_json_str(text, "the worker's record").map_err(|e| e.to_string())?;
    let bytes = stdout[cut + 1..].to_vec();
    if record.fingerprint != job.fingerprint || record.job != job.spec.output() {
        return Err("the record of another job".into());
    }
    match &record.output {
        Some(o) if *o == recorded_output(job, &bytes) => Ok((record, Some(bytes))),
        None if bytes.is_empty() => Ok((record, None)),
        _ => Err("the output does not match its record".into()),
    }
}

/// The worker's side: read a [`WorkerRequest`] from `input`, check the job
/// and its fingerprint, solve, and write the record (a line) and the plan to
/// `output`. `Ok(false)` when interrupted (nothing written).
pub fn serve(
    input: &mut dyn Read,
    output: &mut dyn Write,
    interrupt: Arc<AtomicBool>,
) -> Result<bool, BatchError> {
    let mut text = String::new();
    input
        .take(4 * MAX_LINE_BYTES as u64)
        .read_to_string(&mut text)
        .map_err(|e| BatchError::Worker(format!("reading the request: {e}")))?;
    let r: WorkerRequest =
        serde_json::from_str(&text).map_err(|e| BatchError::Worker(format!("the request: {e}")))?;
    let line = r.line.to_string();
    let spec = ManifestJob::from_value(r.line.clone(), &line, "the request", "")?;
    validate_job(&spec, &r.base)
        .map_err(|(f, m)| BatchError::Worker(format!("field `{f}`: {m}")))?;
    if !matches!(spec, ManifestJob::Plan(_)) {
        return Err(BatchError::Worker("worker processes run plan jobs".into()));
    }
    let mut prints = Fingerprinter::new(r.linear_solver);
    let job = Job::new(r.index, r.line_number, spec, &r.line, &r.base, &mut prints);
    if job.fingerprint != r.fingerprint {
        return Err(BatchError::Worker(format!(
            "the job's inputs changed since the batch read them (fingerprint {}, now {}): run the batch again",
            r.fingerprint, job.fingerprint
        )));
    }
    let manifest = Manifest {
        path: PathBuf::new(),
        base: r.base.clone(),
        jobs: Vec::new(),
        total: 0,
    };
    let settings = crate::run::BatchSettings {
        dir: PathBuf::new(),
        threads: 1,
        linear_solver: r.linear_solver,
        retry_failed: false,
        interrupt,
        worker: None,
    };
    let ctx = Ctx {
        manifest: &manifest,
        settings: &settings,
        plans: Default::default(),
    };
    let Some((mut record, bytes)) = crate::plan_job::run_plan(&ctx, &job, false) else {
        return Ok(false);
    };
    record.output = bytes.as_deref().map(|b| recorded_output(&job, b));
    let mut write = || -> std::io::Result<()> {
        serde_json::to_writer(&mut *output, &record)?;
        output.write_all(b"\n")?;
        output.write_all(bytes.as_deref().unwrap_or_default())?;
        output.flush()
    };
    write().map_err(|e| BatchError::Worker(format!("answering: {e}")))?;
    Ok(true)
}
