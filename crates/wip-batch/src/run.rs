//! Running a manifest's jobs on threads: plan jobs first (the costliest
//! first), then the track jobs' seed chunks; every job's output and record
//! written together and atomically when it ends.

use crate::error::BatchError;
use crate::manifest::{Job, Manifest};
use crate::record::{recorded_output, valid_record};
use crate::seeds::{track_units, TrackState};
use crate::worker::WorkerCommand;
use crate::PlanCell;
use std::collections::HashMap;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use wip_format::batch::{JobRecord, JobStatus, ManifestJob, StatusCounts};
use wip_format::output::Outputs;
use wip_plan::LinearSolverKind;

/// The most threads (`--jobs`) of a batch: far more than any machine's
/// cores, far fewer than the system's limits on threads and their stacks.
pub const MAX_THREADS: usize = 256;

/// How a batch runs.
#[derive(Debug, Clone)]
pub struct BatchSettings {
    /// The folder of the jobs' outputs and records.
    pub dir: PathBuf,
    /// Threads (1 to [`MAX_THREADS`]; see [`check_threads`]).
    pub threads: usize,
    /// The linear solver of every solve (else each spec's).
    pub linear_solver: Option<LinearSolverKind>,
    /// Run the jobs recorded as failed again.
    pub retry_failed: bool,
    /// Set to stop: the running jobs end without a record.
    pub interrupt: Arc<AtomicBool>,
    /// How to start a worker process for a MUMPS plan job when other
    /// threads run (MUMPS is serialised within a process); `None`: in a thread.
    pub worker: Option<WorkerCommand>,
}

/// `--jobs`: at least 1, at most [`MAX_THREADS`].
pub fn check_threads(n: usize) -> Result<usize, BatchError> {
    if n == 0 || n > MAX_THREADS {
        return Err(BatchError::Jobs {
            given: n,
            max: MAX_THREADS,
        });
    }
    Ok(n)
}

/// What a caller hears while a batch runs.
pub trait Observer: Sync {
    /// Before the first job: how many there are, how many are done already.
    fn started(&self, _jobs: usize, _done_before: usize) {}
    /// A job ended and its record is written (or it failed to be).
    fn finished(&self, _job: &Job, _record: &JobRecord) {}
}

/// An observer that hears nothing.
pub struct Silent;
impl Observer for Silent {}

/// A job that did not end ok, for the caller's message.
#[derive(Debug, Clone, PartialEq)]
pub struct JobProblem {
    /// Its manifest line.
    pub line: usize,
    /// Its output name.
    pub job: String,
    /// How it ended.
    pub status: JobStatus,
    /// The first line of its reason.
    pub reason: String,
}

/// How a batch went.
#[derive(Debug, Clone, Default)]
pub struct BatchOutcome {
    /// The jobs of this process (the shard's).
    pub jobs: usize,
    /// All of them by status, those done before included.
    pub counts: StatusCounts,
    /// Jobs that ran now.
    pub ran: usize,
    /// Jobs done before (skipped).
    pub skipped: usize,
    /// Jobs that did not run (interrupted).
    pub left: usize,
    /// Stopped by [`BatchSettings::interrupt`].
    pub interrupted: bool,
    /// Closed-loop runs that fell, over every recorded track job.
    pub runs_fell: usize,
    /// The jobs that did not end ok, in the order they ended.
    pub problems: Vec<JobProblem>,
}

/// What the threads share.
pub(crate) struct Ctx<'a> {
    pub(crate) manifest: &'a Manifest,
    pub(crate) settings: &'a BatchSettings,
    /// The plans of the track jobs' specs, solved once per process.
    pub(crate) plans: Mutex<HashMap<String, PlanCell>>,
}

impl Ctx<'_> {
    pub(crate) fn interrupted(&self) -> bool {
        self.settings.interrupt.load(Ordering::SeqCst)
    }
}

/// One piece of work: a plan job, or a range of a track job's seeds; a job
/// is named by its place in [`Manifest::jobs`].
pub(crate) enum Unit {
    Plan(usize),
    Seeds {
        job: usize,
        state: Arc<TrackState>,
        seeds: Range<usize>,
    },
}

/// A job's end: its record and its output's bytes (none when it failed).
pub(crate) type Finished = (JobRecord, Option<Vec<u8>>);

/// Write a job's output (if any) and record together, atomically; the
/// record, returned, is what the caller counts.
pub(crate) fn commit(ctx: &Ctx, job: &Job, finished: Finished) -> JobRecord {
    let (mut record, output) = finished;
    record.output = output.as_deref().map(|b| recorded_output(job, b));
    let dir = &ctx.settings.dir;
    let mut outputs = Outputs::new();
    let result = (|| -> Result<(), String> {
        if let Some(bytes) = &output {
            outputs
                .stage_owned(&dir.join(job.output_file()), bytes)
                .map_err(|e| e.to_string())?;
        }
        let text = serde_json::to_string_pretty(&record).map_err(|e| e.to_string())?;
        outputs
            .stage_owned(&dir.join(job.record_file()), text.as_bytes())
            .map_err(|e| e.to_string())?;
        outputs.commit().map_err(|e| e.to_string())
    })();
    if let Err(e) = result {
        // The output folder refused the files: say so in the count (nothing is on disk).
        record.status = JobStatus::Failed;
        record.output = None;
        record.reason = Some(format!("writing its outputs: {e}"));
    }
    record
}

/// Run the jobs of `manifest` (those without a valid record), telling
/// `observer` as they end.
pub fn run(
    manifest: &Manifest,
    settings: &BatchSettings,
    observer: &dyn Observer,
) -> Result<BatchOutcome, BatchError> {
    check_threads(settings.threads)?;
    let ctx = Ctx {
        manifest,
        settings,
        plans: Mutex::new(HashMap::new()),
    };
    let mut outcome = BatchOutcome {
        jobs: manifest.jobs.len(),
        ..Default::default()
    };
    let units = schedule(&ctx, &mut outcome);
    observer.started(outcome.jobs, outcome.skipped);
    let pending = outcome.jobs - outcome.skipped;
    let done = Mutex::new(outcome);
    run_units(&ctx, &units, &done, observer)?;
    let mut outcome = done.into_inner().unwrap_or_else(|e| e.into_inner());
    outcome.interrupted = ctx.interrupted();
    outcome.left = pending - outcome.ran;
    Ok(outcome)
}

/// Count a record into `outcome`.
fn count(outcome: &mut BatchOutcome, record: &JobRecord) {
    outcome.counts.add(record.status);
    if let Some(t) = &record.track {
        outcome.runs_fell = outcome.runs_fell.saturating_add(t.summary.n_fell);
    }
}

/// The units of the jobs not done yet; the jobs done are counted.
fn schedule(ctx: &Ctx, outcome: &mut BatchOutcome) -> Vec<Unit> {
    let mut plan_units = Vec::new();
    let mut track = Vec::new();
    let mut texts = HashMap::new();
    for (slot, job) in ctx.manifest.jobs.iter().enumerate() {
        if let Some(r) = valid_record(&ctx.settings.dir, job) {
            if !(ctx.settings.retry_failed && r.status == JobStatus::Failed) {
                count(outcome, &r);
                outcome.skipped += 1;
                continue;
            }
        }
        match &job.spec {
            ManifestJob::Plan(_) => plan_units.push((
                crate::plan_job::plan_cost(&ctx.manifest.base, job, &mut texts),
                Unit::Plan(slot),
            )),
            ManifestJob::Track(_) => track.extend(track_units(ctx, slot, job)),
        }
    }
    // Longest first, the fine-grained seed chunks last: the threads end
    // together (the order changes no result, each job's output is its own).
    plan_units.sort_by(|a, b| b.0.total_cmp(&a.0));
    plan_units
        .into_iter()
        .map(|(_, u)| u)
        .chain(track)
        .collect()
}

/// Run `units` on the threads; a thread the system refuses is an error
/// (the threads already started stop after their unit).
fn run_units(
    ctx: &Ctx,
    units: &[Unit],
    done: &Mutex<BatchOutcome>,
    observer: &dyn Observer,
) -> Result<(), BatchError> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let work = || loop {
        if ctx.interrupted() || stop.load(Ordering::SeqCst) {
            break;
        }
        let Some(unit) = units.get(next.fetch_add(1, Ordering::SeqCst)) else {
            break;
        };
        let (job, finished) = match unit {
            Unit::Plan(j) => {
                let job = &ctx.manifest.jobs[*j];
                (job, crate::plan_job::run_plan(ctx, job, true))
            }
            Unit::Seeds { job, state, seeds } => {
                let job = &ctx.manifest.jobs[*job];
                (job, crate::seeds::run_chunk(ctx, job, state, seeds.clone()))
            }
        };
        if let Some(finished) = finished {
            let record = commit(ctx, job, finished);
            let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
            count(&mut d, &record);
            d.ran += 1;
            if record.status != JobStatus::Ok {
                d.problems.push(JobProblem {
                    line: job.line,
                    job: record.job.clone(),
                    status: record.status,
                    reason: record
                        .reason
                        .as_deref()
                        .and_then(|t| t.lines().next())
                        .unwrap_or("")
                        .to_string(),
                });
            }
            drop(d);
            observer.finished(job, &record);
        }
    };
    std::thread::scope(|scope| {
        for _ in 0..ctx.settings.threads.min(units.len().max(1)) {
            if let Err(e) = std::thread::Builder::new().spawn_scoped(scope, work) {
                stop.store(true, Ordering::SeqCst);
                return Err(BatchError::Thread(e));
            }
        }
        Ok(())
    })
}
