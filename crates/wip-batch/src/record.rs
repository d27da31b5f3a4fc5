//! A job's record: written with its output, read back to decide whether the
//! job is done. A record counts only when it is a regular file (not a link,
//! not a FIFO: nothing in the output folder is opened that the batch did
//! not make), reads as a valid `wip-batch-job/2` document, matches the
//! job's fingerprint, name and kind, and vouches for the job's own output
//! file, which is there with the size and hash the record says.

use crate::manifest::Job;
use std::path::Path;
use std::time::Instant;
use wip_format::batch::{JobRecord, JobStatus, RecordedOutput, JOB_FORMAT};
use wip_format::hash::Fnv;
use wip_format::Document;

/// A regular file in `dir` named `name` (a link or anything else is not).
fn regular(dir: &Path, name: &str) -> Option<std::path::PathBuf> {
    let path = dir.join(name);
    std::fs::symlink_metadata(&path)
        .ok()
        .filter(|m| m.file_type().is_file())
        .map(|_| path)
}

/// What a record says of `bytes` written as the job's output.
pub fn recorded_output(job: &Job, bytes: &[u8]) -> RecordedOutput {
    let mut h = Fnv::new();
    h.write(bytes);
    RecordedOutput {
        file: job.output_file(),
        bytes: bytes.len() as u64,
        fnv1a: h.hex(),
    }
}

/// Whether the output a record vouches for is `job`'s own, present in
/// `dir` as a regular file of that size and hash.
fn output_matches(dir: &Path, job: &Job, output: &RecordedOutput) -> bool {
    if output.file != job.output_file() {
        return false;
    }
    let Some(path) = regular(dir, &output.file) else {
        return false;
    };
    let Ok((mut file, meta)) = wip_format::input::open_regular(&path) else {
        return false;
    };
    if meta.len() != output.bytes {
        return false;
    }
    let mut h = Fnv::new();
    std::io::copy(&mut file, &mut h).is_ok() && h.hex() == output.fnv1a
}

/// The record of `job` in `dir` when it counts: see the module's docs. A
/// batch run's records must have the job's fingerprint, its options
/// included: [`valid_record`].
pub fn valid_record(dir: &Path, job: &Job) -> Option<JobRecord> {
    valid_record_by(dir, job, |r| r.fingerprint == job.fingerprint)
}

/// [`valid_record`] with the fingerprint checked by `fingerprint_ok` (a
/// merge, which does not know the batch's options, checks the record's
/// fingerprint against the job's inputs with the options the record states).
pub fn valid_record_by(
    dir: &Path,
    job: &Job,
    fingerprint_ok: impl FnOnce(&JobRecord) -> bool,
) -> Option<JobRecord> {
    let path = regular(dir, &job.record_file())?;
    let record = JobRecord::from_file(&path).ok()?;
    let output_ok = match (&record.output, record.status) {
        (Some(o), _) => output_matches(dir, job, o),
        (None, status) => status == JobStatus::Failed,
    };
    (record.job == job.spec.output()
        && record.kind == job.spec.kind()
        && output_ok
        && fingerprint_ok(&record))
    .then_some(record)
}

/// A record of `job` begun at `started`, `ok` so far.
pub fn new_record(job: &Job, started: Instant) -> JobRecord {
    JobRecord {
        format: JOB_FORMAT.into(),
        job: job.spec.output().into(),
        index: job.index,
        kind: job.spec.kind(),
        status: JobStatus::Ok,
        reason: None,
        fingerprint: job.fingerprint.clone(),
        linear_solver: job.solver.map(String::from),
        output: None,
        wall_seconds: started.elapsed().as_secs_f64(),
        plan: None,
        track: None,
    }
}

/// The record of a job that failed for `reason`.
pub fn failed_record(job: &Job, started: Instant, reason: String) -> JobRecord {
    let mut r = new_record(job, started);
    r.status = JobStatus::Failed;
    r.reason = Some(reason);
    r
}
