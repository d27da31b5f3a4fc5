//! `wip batch`: the jobs of a manifest (plans and closed-loop studies) on
//! every core, resumable, shardable for job arrays; `wip batch merge` gathers
//! their records into one summary and a report page; `wip batch --sweep`
//! expands a grid into a manifest.
//!
//! Each job leaves two files in the output folder, written together and
//! atomically: its output (`<output>.plan.json` or `<output>.track.json`) and
//! its record (`<output>.job.json`, `wip-batch-job/1`). A job whose record
//! matches its fingerprint (its line, its input files, this program's
//! version) is done and skipped, so an interrupted batch picks up where it
//! stopped. Jobs run in threads (the built-in linear solver is thread-safe),
//! a plan job with MUMPS in a worker process of its own (MUMPS is serialised
//! within a process); the seeds of a track job are split across the threads
//! too. Every result is the same as a serial run's: the runs are
//! deterministic and are gathered in seed order.

use crate::commands::plan::LinearSolverArg;
use crate::commands::track::{load_plan, load_scenario, LoadedPlan};
use crate::io::{check_outputs, Outputs};
use anyhow::{bail, Context};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;
use wip_format::batch::{
    check_output_name, BatchSummary, JobKind, JobRecord, JobStatus, ManifestJob, PlanFigures,
    StatusCounts, SummaryRow, Sweep, SweepEntry, TrackFigures, JOB_FORMAT, OVERRIDE_FIELDS,
    SUMMARY_FORMAT,
};
use wip_format::{Document, Metrics};
use wip_plan::{LinearSolverKind, PlanSettings, Spec};
use wip_track::{simulate, track_document, Controller, ControllerKind, Reference, Scenario};

/// Exit code when a job failed or a solve did not converge (the others ran).
pub const EXIT_JOB_FAILED: u8 = 1;
/// Exit code of a batch stopped by Ctrl-C (finished jobs are kept).
pub const EXIT_INTERRUPTED: u8 = 130;

/// Run the jobs of a manifest (JSON lines) on every core; resumable, shardable.
#[derive(clap::Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Examples:\n  wip batch --sweep examples/batch/sweep.json -o out/sweep.jsonl\n  \
wip batch out/sweep.jsonl --jobs 2 --out-dir out/sweep\n  \
wip batch out/sweep.jsonl --out-dir out/sweep --shard 0/4   # every 4th job, from the first\n  \
wip batch merge out/sweep.jsonl --out-dir out/sweep   # summary.csv, summary.json, report.html\n\n\
Jobs already done (a record beside the output whose inputs match) are skipped.\n\
Exit codes: 0 every job done, 1 a job failed or did not converge (the others ran), 2 bad input, 130 interrupted."
)]
pub struct Args {
    #[command(subcommand)]
    command: Option<BatchCommand>,
    /// The manifest: JSON lines, one plan or track job a line (docs/CONTRACTS.md).
    #[arg(required_unless_present = "sweep")]
    manifest: Option<PathBuf>,
    /// Expand this sweep (grids of jobs, docs/CONTRACTS.md) into a manifest, written to -o, and exit.
    #[arg(long, value_name = "FILE", conflicts_with = "manifest")]
    sweep: Option<PathBuf>,
    /// With --sweep: where to write the manifest (default: the standard output).
    #[arg(short, long, requires = "sweep")]
    output: Option<PathBuf>,
    /// Folder of the jobs' outputs and records. Default: out/<manifest name>
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// Jobs (and seed chunks) at once. Default: the number of cores.
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Run only the jobs whose index modulo K is I (0 ≤ I < K): one task of a job array.
    #[arg(long, value_name = "I/K")]
    shard: Option<String>,
    /// Run the jobs recorded as failed again (by default a failure is final, as a success is).
    #[arg(long)]
    retry_failed: bool,
    /// Linear solver of every solve (overrides the specs).
    #[arg(long, value_enum)]
    linear_solver: Option<LinearSolverArg>,
    /// No progress bar and no summary (failures are still said).
    #[arg(short, long)]
    quiet: bool,
    /// Run the job of this index here and exit (what a worker process does).
    #[arg(long, hide = true)]
    run_job: Option<usize>,
}

#[derive(clap::Subcommand)]
enum BatchCommand {
    /// Gather the jobs' records into a summary (CSV and JSON) and a report page.
    Merge(MergeArgs),
}

/// Gather the records of a batch into summary.csv, summary.json and report.html.
#[derive(clap::Args)]
#[command(
    after_help = "Exit codes: 0 every job ok, 1 a job failed, did not converge or has no record yet \
(the summary is written all the same), 2 bad input."
)]
struct MergeArgs {
    /// The manifest of the batch.
    manifest: PathBuf,
    /// The batch's output folder. Default: out/<manifest name>
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// The summary as CSV. Default: DIR/summary.csv
    #[arg(long)]
    csv: Option<PathBuf>,
    /// The summary as JSON (`wip-batch-summary/1`). Default: DIR/summary.json
    #[arg(long)]
    json: Option<PathBuf>,
    /// The report page. Default: DIR/report.html
    #[arg(long)]
    html: Option<PathBuf>,
    /// Leave the times out (wall and solve seconds), so that two runs' summaries compare equal.
    #[arg(long)]
    without_times: bool,
    /// No summary line.
    #[arg(short, long)]
    quiet: bool,
}

/// Run `wip batch`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if let Some(BatchCommand::Merge(m)) = args.command {
        return merge(m);
    }
    if let Some(sweep) = &args.sweep {
        return expand_sweep(sweep, args.output.as_deref());
    }
    let Some(manifest_path) = args.manifest.clone() else {
        bail!("give a manifest (or --sweep FILE)");
    };
    let shard = match &args.shard {
        Some(s) => Some(parse_shard(s)?),
        None => None,
    };
    let selection = match (args.run_job, shard) {
        (Some(index), _) => Selection::One(index),
        (None, Some((i, k))) => Selection::Shard(i, k),
        (None, None) => Selection::All,
    };
    let manifest = Manifest::load(&manifest_path, selection)?;
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| default_dir(&manifest_path));
    let threads = match args.jobs {
        Some(0) => bail!("--jobs 0: give at least 1"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    check_outputs(
        &[("the manifest", &manifest_path)],
        &[("--out-dir", &dir.join(".wip-batch"))],
    )?;
    let ctx = Arc::new(Ctx {
        manifest,
        dir,
        linear_solver: args.linear_solver.map(LinearSolverArg::kind),
        threads,
        worker: args.run_job.is_some(),
        interrupted: Arc::new(AtomicBool::new(false)),
        plans: Mutex::new(HashMap::new()),
        quiet: args.quiet,
        retry_failed: args.retry_failed,
        manifest_path,
    });
    {
        let flag = ctx.interrupted.clone();
        // The first Ctrl-C lets the running jobs stop (nothing of theirs is
        // written); the second exits at once. Finished jobs are on disk.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
    }
    if let Some(index) = args.run_job {
        let job = ctx.manifest.job(index).with_context(|| {
            format!(
                "--run-job {index}: the manifest has {} jobs",
                ctx.manifest.total
            )
        })?;
        if job.spec.kind() != JobKind::Plan {
            bail!("--run-job {index}: that is a track job; worker processes run plan jobs");
        }
        let record = run_plan_job(&ctx, job, false);
        return Ok(match record {
            Some(_) => ExitCode::SUCCESS,
            None => ExitCode::from(EXIT_INTERRUPTED),
        });
    }
    run_batch(ctx, shard)
}

/// `I/K` of `--shard`.
fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--shard {s}: expected I/K with 0 ≤ I < K, e.g. 0/4");
    let (i, k) = s.split_once('/').ok_or_else(bad)?;
    let (i, k): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        k.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || i >= k {
        return Err(bad());
    }
    Ok((i, k))
}

/// `out/<manifest name>` (its extension dropped).
fn default_dir(manifest: &Path) -> PathBuf {
    let stem = manifest
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "batch".into());
    PathBuf::from("out").join(stem)
}

// ---------------------------------------------------------------- manifest

/// A manifest read and checked: the jobs this process runs (or merges).
struct Manifest {
    /// The folder its paths are relative to.
    base: PathBuf,
    /// The selected jobs, in manifest order.
    jobs: Vec<Job>,
    /// How many jobs the whole manifest holds.
    total: usize,
}

/// Which jobs of a manifest a process keeps. Every line is read, so that
/// every process refuses a line that is not JSON or repeats another line's
/// `output`; the other checks (fields, input files) and the fingerprint are
/// made for the kept jobs only. A shard of a million-job manifest used to
/// check and hold every job: 2 GB and 12 s per task of a Slurm array.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Selection {
    All,
    /// `--shard I/K`: the jobs whose index is I modulo K.
    Shard(usize, usize),
    /// `--run-job INDEX` (a worker process).
    One(usize),
}

impl Selection {
    fn keeps(self, index: usize) -> bool {
        match self {
            Selection::All => true,
            Selection::Shard(i, k) => index % k == i,
            Selection::One(j) => index == j,
        }
    }
}

/// The one field of a job line that the jobs a process does not keep are read for.
#[derive(serde::Deserialize)]
struct OutputOnly<'a> {
    #[serde(borrow)]
    output: std::borrow::Cow<'a, str>,
}

/// One job of the manifest.
struct Job {
    /// Its index among the jobs.
    index: usize,
    /// Its line in the manifest (1-based).
    line: usize,
    /// What it asks for.
    spec: ManifestJob,
    /// Its fingerprint, from its inputs as they were when the manifest was read.
    fingerprint: String,
}

impl Job {
    /// The output document's file name.
    fn output_file(&self) -> String {
        match self.spec.kind() {
            JobKind::Plan => format!("{}.plan.json", self.spec.output()),
            JobKind::Track => format!("{}.track.json", self.spec.output()),
        }
    }

    /// The record's file name.
    fn record_file(&self) -> String {
        format!("{}.job.json", self.spec.output())
    }

    /// The input files, relative to the manifest's folder made whole.
    fn inputs(&self, base: &Path) -> Vec<PathBuf> {
        let mut v = Vec::new();
        match &self.spec {
            ManifestJob::Plan { spec, .. } => v.push(base.join(spec)),
            ManifestJob::Track {
                plan,
                spec,
                scenario,
                ..
            } => {
                v.extend(plan.iter().chain(spec).map(|p| base.join(p)));
                v.push(base.join(scenario));
            }
        }
        v
    }
}

impl Manifest {
    /// Read and check a manifest: every line a job, every output name usable
    /// and unique, every input file of the `selection`'s jobs present.
    /// Errors name the file, the line and the field.
    fn load(path: &Path, selection: Selection) -> anyhow::Result<Manifest> {
        let mut jobs = Vec::new();
        let (base, total) = Manifest::visit(path, selection, |job| jobs.push(job))?;
        Ok(Manifest { base, jobs, total })
    }

    /// [`Manifest::load`] without keeping the jobs: each kept job goes to
    /// `each` as soon as it is read and checked (a merge of a million jobs
    /// holds none of them). Returns the folder the paths are relative to
    /// and the number of jobs.
    fn visit(
        path: &Path,
        selection: Selection,
        mut each: impl FnMut(Job),
    ) -> anyhow::Result<(PathBuf, usize)> {
        let text = wip_format::read_text(path)
            .with_context(|| format!("reading the manifest {}", path.display()))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let at = |line: usize| format!("{}: line {line}", path.display());
        let mut total = 0usize;
        let mut names: HashMap<String, usize> = HashMap::new();
        // Input files hashed once per manifest, for the fingerprints.
        let mut files = HashMap::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() {
                continue;
            }
            let index = total;
            total += 1;
            let keep = selection.keeps(index);
            if !keep {
                // A line that does not read this way gets the full checks
                // below, for their error message.
                if let Ok(o) = serde_json::from_str::<OutputOnly>(trimmed) {
                    if check_output_name(&o.output).is_ok() {
                        claim_output(&mut names, &o.output, line, &at(line))?;
                        continue;
                    }
                }
            }
            let value: serde_json::Value = serde_json::from_str(trimmed).map_err(|e| {
                anyhow::anyhow!("{}, column {}: {}", at(line), e.column(), bare(&e))
            })?;
            if !value.is_object() {
                bail!(
                    "{}: a job is a JSON object with `kind` (\"plan\" or \"track\") and `output`",
                    at(line)
                );
            }
            let spec: ManifestJob = serde_path_to_error::deserialize(&value).map_err(|e| {
                let field = e.path().to_string();
                let inner = e.into_inner().to_string();
                if field == "." || field == "?" {
                    anyhow::anyhow!("{}: {inner}", at(line))
                } else {
                    anyhow::anyhow!("{}: field `{field}`: {inner}", at(line))
                }
            })?;
            let field_err = |field: &str, message: String| {
                anyhow::anyhow!("{}: field `{field}`: {message}", at(line))
            };
            check_output_name(spec.output()).map_err(|m| field_err("output", m))?;
            claim_output(&mut names, spec.output(), line, &at(line))?;
            let check_file = |field: &str, p: &Path| -> anyhow::Result<()> {
                let full = base.join(p);
                match std::fs::metadata(&full) {
                    Ok(m) if m.is_file() => Ok(()),
                    Ok(_) => Err(field_err(
                        field,
                        format!("{} is not a regular file", full.display()),
                    )),
                    Err(e) => Err(field_err(field, format!("{}: {e}", full.display()))),
                }
            };
            let check_overrides = |o: &Option<serde_json::Map<String, serde_json::Value>>| {
                for key in o.iter().flat_map(|m| m.keys()) {
                    if !OVERRIDE_FIELDS.contains(&key.as_str()) {
                        return Err(field_err(
                            &format!("overrides.{key}"),
                            format!(
                                "is not a spec field that can be overridden (one of {})",
                                OVERRIDE_FIELDS.join(", ")
                            ),
                        ));
                    }
                }
                Ok(())
            };
            match &spec {
                ManifestJob::Plan {
                    spec: s, overrides, ..
                } => {
                    check_file("spec", s)?;
                    check_overrides(overrides)?;
                }
                ManifestJob::Track {
                    plan,
                    spec: s,
                    overrides,
                    scenario,
                    seeds,
                    ..
                } => {
                    match (plan, s) {
                        (Some(p), None) => {
                            check_file("plan", p)?;
                            if overrides.is_some() {
                                return Err(field_err(
                                    "overrides",
                                    "applies to a `spec`; a track job of a `plan` has none".into(),
                                ));
                            }
                        }
                        (None, Some(s)) => check_file("spec", s)?,
                        _ => {
                            return Err(field_err(
                                "plan",
                                "give `plan` (a plan file) or `spec` (a spec to plan first), one of them"
                                    .into(),
                            ))
                        }
                    }
                    check_overrides(overrides)?;
                    check_file("scenario", scenario)?;
                    if let Some(n) = seeds {
                        if *n == 0 || *n > wip_track::MAX_SEEDS {
                            return Err(field_err(
                                "seeds",
                                format!("{n} must be between 1 and {}", wip_track::MAX_SEEDS),
                            ));
                        }
                    }
                }
            }
            if keep {
                let mut job = Job {
                    index,
                    line,
                    spec,
                    fingerprint: String::new(),
                };
                // The line as canonical JSON (sorted keys, no spaces).
                job.fingerprint = fingerprint(&job, &value.to_string(), &base, &mut files);
                each(job);
            }
        }
        if total == 0 {
            bail!(
                "{}: holds no jobs (one JSON object a line; docs/CONTRACTS.md)",
                path.display()
            );
        }
        Ok((base, total))
    }

    /// The kept job of manifest index `index`.
    fn job(&self, index: usize) -> Option<&Job> {
        self.jobs
            .binary_search_by_key(&index, |j| j.index)
            .ok()
            .map(|slot| &self.jobs[slot])
    }
}

/// Records `name` as the output of `line` (`at` names the file and line);
/// an error naming the first line when another job already has it.
fn claim_output(
    names: &mut HashMap<String, usize>,
    name: &str,
    line: usize,
    at: &str,
) -> anyhow::Result<()> {
    match names.entry(name.to_string()) {
        std::collections::hash_map::Entry::Occupied(first) => bail!(
            "{at}: field `output`: {name:?} is also the output of line {}: give every job its own",
            first.get()
        ),
        std::collections::hash_map::Entry::Vacant(slot) => {
            slot.insert(line);
            Ok(())
        }
    }
}

/// serde_json's message without its trailing " at line L column C".
fn bare(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&tail).unwrap_or(&s).to_string()
}

/// 64-bit FNV-1a, as hex: stable across runs, machines and builds.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }
    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The fingerprint of a job: this program's version, the job's line as
/// canonical JSON and the bytes of its input files (a file that cannot be
/// read counts as missing), each file hashed once per manifest (`files`).
fn fingerprint(
    job: &Job,
    canonical: &str,
    base: &Path,
    files: &mut HashMap<PathBuf, String>,
) -> String {
    let mut h = Fnv::new();
    h.bytes(env!("CARGO_PKG_VERSION").as_bytes());
    h.bytes(canonical.as_bytes());
    for p in job.inputs(base) {
        let file = files.entry(p.clone()).or_insert_with(|| {
            let mut f = Fnv::new();
            match wip_format::read_text(&p) {
                Ok(t) => f.bytes(t.as_bytes()),
                Err(_) => f.bytes(b"\0missing"),
            }
            f.hex()
        });
        h.bytes(file.as_bytes());
    }
    h.hex()
}

/// The job's record in `dir`, when it is there, reads and matches `fingerprint`.
fn valid_record(dir: &Path, job: &Job, fingerprint: &str) -> Option<JobRecord> {
    let path = dir.join(job.record_file());
    if !path.is_file() {
        return None;
    }
    let record = JobRecord::from_file(&path).ok()?;
    let output_ok = match &record.output {
        Some(o) => dir.join(o).is_file(),
        None => record.status == JobStatus::Failed,
    };
    (record.fingerprint == fingerprint
        && record.job == job.spec.output()
        && record.kind == job.spec.kind()
        && output_ok)
        .then_some(record)
}

// ---------------------------------------------------------------- running

/// A track job's plan solved from its spec, once (or why it could not be).
type PlanCell = Arc<OnceLock<Result<Arc<LoadedPlan>, String>>>;

/// What every worker thread shares.
struct Ctx {
    manifest: Manifest,
    manifest_path: PathBuf,
    dir: PathBuf,
    linear_solver: Option<LinearSolverKind>,
    threads: usize,
    /// This process is a worker running one job.
    worker: bool,
    interrupted: Arc<AtomicBool>,
    /// The plans of the track jobs' specs, solved once per process (by canonical spec text).
    plans: Mutex<HashMap<String, PlanCell>>,
    quiet: bool,
    retry_failed: bool,
}

/// One piece of work: a plan job, or a range of a track job's seeds; a job
/// is named by its place in [`Manifest::jobs`].
enum Unit {
    Plan(usize),
    Seeds {
        job: usize,
        state: Arc<TrackState>,
        seeds: Range<usize>,
    },
}

/// A track job in progress: its set-up (shared by its chunks, dropped when
/// it ends) and its runs' metrics so far.
struct TrackState {
    chunks: usize,
    prepared: Mutex<Option<Arc<Result<PreparedTrack, String>>>>,
    progress: Mutex<TrackProgress>,
    started: OnceLock<Instant>,
}

#[derive(Default)]
struct TrackProgress {
    metrics: Vec<Option<Metrics>>,
    chunks_done: usize,
    error: Option<String>,
    finished: bool,
}

/// What the runs of a track job need: the reference, the scenario, the controller.
struct PreparedTrack {
    plan: Arc<LoadedPlan>,
    scenario: Scenario,
    controller: Controller,
    kind: ControllerKind,
    first_seed: u64,
    n: usize,
}

fn run_batch(ctx: Arc<Ctx>, shard: Option<(usize, usize)>) -> anyhow::Result<ExitCode> {
    let mut counts = StatusCounts::default();
    let mut skipped = 0usize;
    let mut units = Vec::new();
    let mut pending = 0usize;
    let mut plan_units = Vec::new();
    let mut spec_texts = HashMap::new();
    // The manifest holds this shard's jobs only; a unit names its job by
    // its place among them.
    let selected = &ctx.manifest.jobs;
    for (slot, job) in selected.iter().enumerate() {
        if let Some(r) = valid_record(&ctx.dir, job, &job.fingerprint) {
            if !(ctx.retry_failed && r.status == JobStatus::Failed) {
                counts.add(r.status);
                skipped += 1;
                continue;
            }
        }
        pending += 1;
        match &job.spec {
            ManifestJob::Plan { .. } => plan_units.push((
                plan_cost(&ctx.manifest.base, job, &mut spec_texts),
                Unit::Plan(slot),
            )),
            ManifestJob::Track { .. } => {
                // The seeds are known once the scenario is read: read it here
                // (cheap) so that the chunks can be made; a bad scenario makes
                // one chunk, whose set-up fails the job.
                let n = track_seed_count(&ctx, job).unwrap_or(1);
                let chunk = n.div_ceil(ctx.threads).clamp(1, 2048);
                let ranges: Vec<Range<usize>> = (0..n)
                    .step_by(chunk)
                    .map(|a| a..(a + chunk).min(n))
                    .collect();
                let state = Arc::new(TrackState {
                    chunks: ranges.len(),
                    prepared: Mutex::new(None),
                    progress: Mutex::new(TrackProgress {
                        metrics: Vec::new(),
                        ..Default::default()
                    }),
                    started: OnceLock::new(),
                });
                for seeds in ranges {
                    units.push(Unit::Seeds {
                        job: slot,
                        state: state.clone(),
                        seeds,
                    });
                }
            }
        }
    }
    // Longest first, the fine-grained seed chunks last: the threads end
    // together (the order changes no result, each job's output is its own).
    plan_units.sort_by(|a, b| b.0.total_cmp(&a.0));
    let units: Vec<Unit> = plan_units
        .into_iter()
        .map(|(_, u)| u)
        .chain(units)
        .collect();
    let bar = crate::progress::counter(ctx.quiet, selected.len() as u64, "jobs");
    bar.set_position(skipped as u64);
    bar.reset_eta();
    let next = AtomicUsize::new(0);
    let done: Mutex<(StatusCounts, Vec<String>)> =
        Mutex::new((StatusCounts::default(), Vec::new()));
    std::thread::scope(|scope| {
        for _ in 0..ctx.threads.min(units.len().max(1)) {
            scope.spawn(|| loop {
                if ctx.interrupted.load(Ordering::SeqCst) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(unit) = units.get(i) else { break };
                let record = match unit {
                    Unit::Plan(job) => run_plan_job(&ctx, &ctx.manifest.jobs[*job], true),
                    Unit::Seeds { job, state, seeds } => {
                        run_seed_chunk(&ctx, &ctx.manifest.jobs[*job], state, seeds.clone())
                    }
                };
                if let Some(r) = record {
                    let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
                    d.0.add(r.status);
                    if r.status != JobStatus::Ok {
                        let line = ctx.manifest.job(r.index).map_or(0, |j| j.line);
                        d.1.push(format!(
                            "{}: line {}: job {}: {}: {}",
                            ctx.manifest_path.display(),
                            line,
                            r.job,
                            r.status.name(),
                            r.reason
                                .as_deref()
                                .and_then(|t| t.lines().next())
                                .unwrap_or("")
                        ));
                    }
                    bar.inc(1);
                    bar.set_message(format!("{} not ok", d.0.failed + d.0.not_converged));
                }
            });
        }
    });
    bar.finish_and_clear();
    let (ran, problems) = done.into_inner().unwrap_or_else(|e| e.into_inner());
    for p in &problems {
        eprintln!("{p}");
    }
    let total = StatusCounts {
        ok: counts.ok + ran.ok,
        not_converged: counts.not_converged + ran.not_converged,
        failed: counts.failed + ran.failed,
        missing: 0,
    };
    let finished = ran.ok + ran.not_converged + ran.failed;
    let interrupted = ctx.interrupted.load(Ordering::SeqCst);
    if !ctx.quiet {
        eprintln!(
            "{} job(s){}: {} ok, {} not converged, {} failed; {} ran now, {} done before{}; outputs in {}",
            selected.len(),
            shard.map_or(String::new(), |(i, k)| format!(" of shard {i}/{k}")),
            total.ok,
            total.not_converged,
            total.failed,
            finished,
            skipped,
            if interrupted {
                format!(", {} left (interrupted)", pending - finished)
            } else {
                String::new()
            },
            ctx.dir.display()
        );
    }
    Ok(if interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else if total.failed + total.not_converged > 0 {
        ExitCode::from(EXIT_JOB_FAILED)
    } else {
        ExitCode::SUCCESS
    })
}

/// A rough cost of a plan job for the schedule: its nodes times one plus its
/// distance rows per node (obstacles, waypoint tolerances), from the spec's
/// JSON with the overrides (each spec file read once); 0 when it cannot be read.
fn plan_cost(
    base: &Path,
    job: &Job,
    texts: &mut HashMap<PathBuf, Option<serde_json::Value>>,
) -> f64 {
    let ManifestJob::Plan {
        spec, overrides, ..
    } = &job.spec
    else {
        return 0.0;
    };
    let path = base.join(spec);
    let Some(mut v) = texts
        .entry(path.clone())
        .or_insert_with(|| {
            wip_format::read_text(&path)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
        })
        .clone()
    else {
        return 0.0;
    };
    for (k, o) in overrides.iter().flatten() {
        merge_json(&mut v[k.as_str()], o);
    }
    let h = v["h"].as_f64().filter(|h| *h > 0.0).unwrap_or(1.0);
    let nodes = (v["goal"]["t"].as_f64().unwrap_or(0.0) / h).clamp(0.0, 1e7);
    let obstacles = v["obstacles"].as_array().map_or(0, Vec::len);
    let tolerances = v["waypoints"].as_array().map_or(0, |w| {
        w.iter().filter(|p| p.get("tolerance").is_some()).count()
    });
    nodes * (1 + obstacles + tolerances) as f64
}

/// The number of seeds a track job runs (its `seeds`, else the scenario's).
fn track_seed_count(ctx: &Ctx, job: &Job) -> Option<usize> {
    let ManifestJob::Track {
        scenario, seeds, ..
    } = &job.spec
    else {
        return None;
    };
    if let Some(n) = seeds {
        return Some(*n);
    }
    let text = wip_format::read_text(&ctx.manifest.base.join(scenario)).ok()?;
    let sc = Scenario::from_json_str(&text).ok()?;
    Some(sc.run.seeds.clamp(1, wip_track::MAX_SEEDS))
}

/// Write a job's output (if any) and record together, atomically; the
/// record, returned, is what the caller counts.
fn commit(
    ctx: &Ctx,
    job: &Job,
    mut record: JobRecord,
    output: Option<Vec<u8>>,
) -> Option<JobRecord> {
    let mut outputs = Outputs::new();
    let result = (|| -> anyhow::Result<()> {
        if let Some(bytes) = &output {
            let name = job.output_file();
            outputs.stage(&ctx.dir.join(&name), bytes)?;
        }
        outputs.stage(
            &ctx.dir.join(job.record_file()),
            serde_json::to_string_pretty(&record)?.as_bytes(),
        )?;
        outputs.commit()
    })();
    if let Err(e) = result {
        // The output folder refused the files: say so in the count (nothing is on disk).
        record.status = JobStatus::Failed;
        record.reason = Some(format!("writing its outputs: {}", crate::describe(&e)));
    }
    Some(record)
}

fn new_record(job: &Job, started: Instant) -> JobRecord {
    JobRecord {
        format: JOB_FORMAT.into(),
        job: job.spec.output().into(),
        index: job.index,
        kind: job.spec.kind(),
        status: JobStatus::Ok,
        reason: None,
        fingerprint: job.fingerprint.clone(),
        output: None,
        wall_seconds: started.elapsed().as_secs_f64(),
        plan: None,
        track: None,
    }
}

fn failed(ctx: &Ctx, job: &Job, started: Instant, reason: String) -> Option<JobRecord> {
    let mut r = new_record(job, started);
    r.status = JobStatus::Failed;
    r.reason = Some(reason);
    commit(ctx, job, r, None)
}

/// A spec with a job's overrides (objects merged key by key, the rest replaced).
fn load_spec(
    path: &Path,
    overrides: Option<&serde_json::Map<String, serde_json::Value>>,
    linear_solver: Option<LinearSolverKind>,
) -> Result<Spec, String> {
    let mut spec = match overrides {
        None => Spec::from_file(path).map_err(|e| e.to_string())?,
        Some(o) => {
            let text = wip_format::read_text(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let mut value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                format!(
                    "{}: line {}, column {}: {}",
                    path.display(),
                    e.line(),
                    e.column(),
                    bare(&e)
                )
            })?;
            if !value.is_object() {
                return Err(format!("{}: a spec is a JSON object", path.display()));
            }
            for (k, v) in o {
                merge_json(&mut value[k.as_str()], v);
            }
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let merged = serde_json::to_string_pretty(&value).map_err(|e| e.to_string())?;
            Spec::from_json_str(&merged, &base).map_err(|e| {
                format!(
                    "{} with the job's overrides (lines of the merged spec): {e}",
                    path.display()
                )
            })?
        }
    };
    // The planner's one rule: the command line's solver wins over the spec's.
    wip_plan::choose_linear_solver(&mut spec, linear_solver);
    Ok(spec)
}

/// `over` merged into `into`: objects key by key, anything else replaced.
fn merge_json(into: &mut serde_json::Value, over: &serde_json::Value) {
    match (into, over) {
        (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
            for (k, v) in b {
                merge_json(a.entry(k.clone()).or_insert(serde_json::Value::Null), v);
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// Run a plan job: in this thread, or (MUMPS with other threads about, and
/// `spawn`) in a worker process. `None` when interrupted (nothing written).
fn run_plan_job(ctx: &Ctx, job: &Job, spawn: bool) -> Option<JobRecord> {
    let started = Instant::now();
    let ManifestJob::Plan {
        spec, overrides, ..
    } = &job.spec
    else {
        return None;
    };
    let path = ctx.manifest.base.join(spec);
    let spec = match load_spec(&path, overrides.as_ref(), ctx.linear_solver) {
        Ok(s) => s,
        Err(e) => return failed(ctx, job, started, e),
    };
    if spawn
        && !ctx.worker
        && ctx.threads > 1
        && spec.solver.linear_solver == LinearSolverKind::Mumps
    {
        return run_in_worker(ctx, job, started);
    }
    let settings = PlanSettings {
        print_level: Some(0),
        interrupt: Some(ctx.interrupted.clone()),
        ..Default::default()
    };
    let result = wip_plan::solve(&spec, &settings, None);
    if ctx.interrupted.load(Ordering::SeqCst) {
        return None;
    }
    let plan = match result {
        Ok(p) => p,
        Err(e) => return failed(ctx, job, started, e.to_string()),
    };
    let mut r = new_record(job, started);
    if !plan.converged {
        r.status = JobStatus::NotConverged;
        r.reason = Some(plan.message.clone());
    }
    r.output = Some(job.output_file());
    r.plan = Some(PlanFigures {
        status: plan.status.clone(),
        iterations: plan.iterations,
        objective: plan.objective,
        solve_seconds: plan.solve_seconds,
        max_dynamics_residual: plan.max_dynamics_residual,
    });
    let bytes = match serde_json::to_string_pretty(&plan) {
        Ok(s) => s.into_bytes(),
        Err(e) => return failed(ctx, job, started, format!("writing the plan: {e}")),
    };
    commit(ctx, job, r, Some(bytes))
}

/// Run one job in a worker process (`wip batch MANIFEST --run-job I`), then read its record.
fn run_in_worker(ctx: &Ctx, job: &Job, started: Instant) -> Option<JobRecord> {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            return failed(
                ctx,
                job,
                started,
                format!("cannot start a worker process: {e}"),
            )
        }
    };
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("batch")
        .arg(&ctx.manifest_path)
        .arg("--out-dir")
        .arg(&ctx.dir)
        .arg("--run-job")
        .arg(job.index.to_string())
        .arg("-q");
    if let Some(l) = ctx.linear_solver {
        cmd.arg("--linear-solver").arg(match l {
            LinearSolverKind::Builtin => "builtin",
            LinearSolverKind::Mumps => "mumps",
        });
    }
    let out = match cmd.stdin(std::process::Stdio::null()).output() {
        Ok(o) => o,
        Err(e) => {
            return failed(
                ctx,
                job,
                started,
                format!("cannot start a worker process: {e}"),
            )
        }
    };
    if ctx.interrupted.load(Ordering::SeqCst) {
        return None;
    }
    match valid_record(&ctx.dir, job, &job.fingerprint) {
        Some(r) if out.status.success() => Some(r),
        _ => {
            let err = String::from_utf8_lossy(&out.stderr);
            let tail: Vec<&str> = err.lines().rev().take(3).collect();
            failed(
                ctx,
                job,
                started,
                format!(
                    "its worker process ended with {} without a record: {}",
                    out.status,
                    tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
                ),
            )
        }
    }
}

/// The plan a track job follows: its plan file, or its spec solved (once per process).
fn track_plan(ctx: &Ctx, job: &Job) -> Result<Arc<LoadedPlan>, String> {
    let ManifestJob::Track {
        plan,
        spec,
        overrides,
        ..
    } = &job.spec
    else {
        return Err("not a track job".into());
    };
    if let Some(p) = plan {
        return load_plan(&ctx.manifest.base.join(p))
            .map(Arc::new)
            .map_err(|e| crate::describe(&e));
    }
    let Some(spec) = spec else {
        return Err("the job has neither `plan` nor `spec`".into());
    };
    let path = ctx.manifest.base.join(spec);
    let key = serde_json::json!([path, overrides]).to_string();
    let cell = {
        let mut plans = ctx.plans.lock().unwrap_or_else(|e| e.into_inner());
        plans.entry(key).or_default().clone()
    };
    cell.get_or_init(|| {
        let spec = load_spec(&path, overrides.as_ref(), ctx.linear_solver)?;
        let settings = PlanSettings {
            print_level: Some(0),
            interrupt: Some(ctx.interrupted.clone()),
            ..Default::default()
        };
        let plan = wip_plan::solve(&spec, &settings, None).map_err(|e| e.to_string())?;
        let reference = Reference::from_plan(&plan).map_err(|e| e.to_string())?;
        Ok(Arc::new(LoadedPlan {
            reference,
            tau_max: plan.bounds.tau_max,
            converged: plan.converged,
        }))
    })
    .clone()
}

/// The set-up of a track job: its plan, scenario and controller.
fn prepare_track(ctx: &Ctx, job: &Job) -> Result<PreparedTrack, String> {
    let ManifestJob::Track {
        scenario,
        seeds,
        seed,
        controller,
        ..
    } = &job.spec
    else {
        return Err("not a track job".into());
    };
    let plan = track_plan(ctx, job)?;
    let mut sc =
        load_scenario(&ctx.manifest.base.join(scenario), &plan).map_err(|e| crate::describe(&e))?;
    if let Some(s) = seed {
        sc.run.seed = *s;
    }
    let kind = controller.unwrap_or(sc.design.controller);
    let n = seeds.unwrap_or(sc.run.seeds);
    if n == 0 || n > wip_track::MAX_SEEDS {
        return Err(format!(
            "seeds: {n} must be between 1 and {}",
            wip_track::MAX_SEEDS
        ));
    }
    let controller = Controller::design(kind, &plan.reference, &sc)
        .map_err(|e| format!("designing {kind}: {e}"))?;
    Ok(PreparedTrack {
        first_seed: sc.run.seed,
        plan,
        scenario: sc,
        controller,
        kind,
        n,
    })
}

/// Run the seeds `range` of a track job; the chunk that completes the job
/// summarises it and writes its output. `Some(record)` from that chunk only.
fn run_seed_chunk(
    ctx: &Ctx,
    job: &Job,
    state: &TrackState,
    range: Range<usize>,
) -> Option<JobRecord> {
    let started = *state.started.get_or_init(Instant::now);
    let prepared = {
        let mut slot = state.prepared.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert_with(|| Arc::new(prepare_track(ctx, job)))
            .clone()
    };
    let result: Result<Vec<Metrics>, String> = match prepared.as_ref() {
        Ok(p) => range
            .clone()
            .filter(|&i| i < p.n)
            .map(|i| {
                if ctx.interrupted.load(Ordering::Relaxed) {
                    return Err("interrupted".to_string());
                }
                simulate(
                    &p.plan.reference,
                    &p.controller,
                    &p.scenario,
                    p.first_seed.wrapping_add(i as u64),
                )
                .map(|r| r.metrics)
                .map_err(|e| format!("seed {}: {e}", p.first_seed.wrapping_add(i as u64)))
            })
            .collect(),
        Err(e) => Err(e.clone()),
    };
    let (metrics, error) = {
        let mut pr = state.progress.lock().unwrap_or_else(|e| e.into_inner());
        if let Ok(p) = prepared.as_ref() {
            if pr.metrics.len() < p.n {
                pr.metrics.resize(p.n, None);
            }
        }
        match result {
            Ok(ms) => {
                for (i, m) in range.clone().zip(ms) {
                    if let Some(slot) = pr.metrics.get_mut(i) {
                        *slot = Some(m);
                    }
                }
            }
            Err(e) => {
                pr.error.get_or_insert(e);
            }
        }
        pr.chunks_done += 1;
        if pr.chunks_done < state.chunks || pr.finished {
            return None;
        }
        pr.finished = true;
        (std::mem::take(&mut pr.metrics), pr.error.take())
    };
    // The last chunk: the set-up is no longer needed by anyone else.
    *state.prepared.lock().unwrap_or_else(|e| e.into_inner()) = None;
    if ctx.interrupted.load(Ordering::SeqCst) {
        return None;
    }
    if let Some(e) = error {
        return failed(ctx, job, started, e);
    }
    let p = match prepared.as_ref() {
        Ok(p) => p,
        Err(e) => return failed(ctx, job, started, e.clone()),
    };
    if metrics.len() != p.n || metrics.iter().any(Option::is_none) {
        return failed(
            ctx,
            job,
            started,
            "the scenario's number of seeds changed while the batch ran; run it again".into(),
        );
    }
    let metrics: Vec<Metrics> = metrics.into_iter().flatten().collect();
    let seeds: Vec<u64> = (0..p.n as u64)
        .map(|i| p.first_seed.wrapping_add(i))
        .collect();
    let Some(summary) = wip_track::metrics::summarise(&seeds, &metrics) else {
        return failed(ctx, job, started, "no runs".into());
    };
    let worst = match simulate(
        &p.plan.reference,
        &p.controller,
        &p.scenario,
        summary.worst_seed,
    ) {
        Ok(r) => r,
        Err(e) => {
            return failed(
                ctx,
                job,
                started,
                format!("seed {}: {e}", summary.worst_seed),
            )
        }
    };
    let name = p.scenario.run.name.clone().unwrap_or_default();
    let doc = track_document(
        p.kind,
        &name,
        p.plan.reference.h,
        p.scenario.plant.substeps,
        &worst,
        (p.n > 1).then_some(&summary),
    );
    let bytes = match serde_json::to_string(&doc) {
        Ok(s) => s.into_bytes(),
        Err(e) => return failed(ctx, job, started, format!("writing the result: {e}")),
    };
    let mut r = new_record(job, started);
    r.output = Some(job.output_file());
    r.track = Some(TrackFigures {
        scenario: name,
        controller: p.kind,
        first_seed: p.first_seed,
        final_position_errors: metrics.iter().map(|m| m.final_position_error).collect(),
        summary,
    });
    if !p.plan.converged {
        r.reason = Some("the plan did not converge; tracked anyway".into());
    }
    commit(ctx, job, r, Some(bytes))
}

// ---------------------------------------------------------------- merge

fn merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| default_dir(&args.manifest));
    let csv = args.csv.clone().unwrap_or_else(|| dir.join("summary.csv"));
    let json = args
        .json
        .clone()
        .unwrap_or_else(|| dir.join("summary.json"));
    let html = args.html.clone().unwrap_or_else(|| dir.join("report.html"));
    check_outputs(
        &[("the manifest", &args.manifest)],
        &[("--csv", &csv), ("--json", &json), ("--html", &html)],
    )?;
    let times = !args.without_times;
    let mut counts = StatusCounts::default();
    let mut rows = Vec::new();
    let mut final_errors = wip_report::LogHistogram::new(-14, 2, 8);
    let mut falls: Vec<wip_report::ScenarioFalls> = Vec::new();
    let mut solve_seconds = Vec::new();
    let (mut runs, mut runs_fell) = (0, 0);
    // One job and one record at a time, as the manifest is read: the runs'
    // errors go into the histogram's fixed bins, and no job is kept.
    Manifest::visit(&args.manifest, Selection::All, |job| {
        let row = match valid_record(&dir, &job, &job.fingerprint) {
            Some(r) => {
                if let Some(t) = &r.track {
                    for &e in &t.final_position_errors {
                        final_errors.add(e);
                    }
                    runs += t.summary.n;
                    runs_fell += t.summary.n_fell;
                    match falls.iter_mut().find(|f| f.scenario == t.scenario) {
                        Some(f) => {
                            f.runs += t.summary.n;
                            f.fell += t.summary.n_fell;
                        }
                        None => falls.push(wip_report::ScenarioFalls {
                            scenario: t.scenario.clone(),
                            runs: t.summary.n,
                            fell: t.summary.n_fell,
                        }),
                    }
                }
                if let (Some(p), true) = (&r.plan, times) {
                    solve_seconds.push(p.solve_seconds);
                }
                SummaryRow::of(&r, times)
            }
            None => SummaryRow::missing(job.spec.output(), job.spec.kind()),
        };
        counts.add(row.status);
        rows.push(row);
    })?;
    let summary = BatchSummary {
        format: SUMMARY_FORMAT.into(),
        manifest: args
            .manifest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        counts,
        runs,
        runs_fell,
        rows,
    };
    let dist = wip_report::BatchDistributions {
        final_errors,
        falls,
        solve_seconds,
    };
    let page = wip_report::batch_report(&summary, &dist);
    let mut outputs = Outputs::new();
    outputs.stage(&csv, summary.to_csv().as_bytes())?;
    outputs.stage_with(&json, |w| summary.write_json(w))?;
    outputs.stage(&html, page.as_bytes())?;
    outputs.commit()?;
    if !args.quiet {
        eprintln!(
            "{} job(s): {} ok, {} not converged, {} failed, {} missing; {} closed-loop run(s), {} fell; written {}, {}, {}",
            summary.rows.len(),
            counts.ok,
            counts.not_converged,
            counts.failed,
            counts.missing,
            runs,
            runs_fell,
            csv.display(),
            json.display(),
            html.display()
        );
    }
    // A merge run after a job array (Slurm's afterany) is how a cluster user
    // learns that a task died or a job failed: say it in the exit code too.
    let not_ok = counts.not_converged + counts.failed + counts.missing;
    if not_ok > 0 {
        if args.quiet {
            eprintln!(
                "{not_ok} of {} job(s) not ok (see {})",
                summary.rows.len(),
                csv.display()
            );
        }
        return Ok(ExitCode::from(EXIT_JOB_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}

// ---------------------------------------------------------------- sweep

/// One axis of a grid: its name and its alternatives.
type Axis = (String, Vec<serde_json::Value>);

fn expand_sweep(path: &Path, output: Option<&Path>) -> anyhow::Result<ExitCode> {
    let text = wip_format::read_text(path)
        .with_context(|| format!("reading the sweep {}", path.display()))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let sweep: Sweep = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        anyhow::anyhow!(
            "{}: {}line {}, column {}: {}",
            path.display(),
            if field == "." || field == "?" {
                String::new()
            } else {
                format!("field `{field}`, ")
            },
            inner.line().max(1),
            inner.column().max(1),
            bare(&inner)
        )
    })?;
    let from = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let to = output
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let rebase = |p: &PathBuf| -> serde_json::Value {
        serde_json::Value::String(relative(&from.join(p), &to).to_string_lossy().into_owned())
    };
    let err = |e: usize, field: &str, m: &str| {
        anyhow::anyhow!("{}: field `jobs[{e}].{field}`: {m}", path.display())
    };
    // Each entry: its kind, its output template and its axes.
    let mut grids: Vec<(&'static str, String, Vec<Axis>)> = Vec::new();
    for (e, entry) in sweep.jobs.iter().enumerate() {
        let list = |field: &str, v: &serde_json::Value| -> anyhow::Result<Vec<serde_json::Value>> {
            match v.as_array() {
                Some(a) if !a.is_empty() => Ok(a.clone()),
                _ => Err(err(
                    e,
                    field,
                    "must be a non-empty list of alternatives (e.g. [0.05, 0.04]; a list value is itself in a list: [[…]])",
                )),
            }
        };
        let mut axes: Vec<Axis> = Vec::new();
        let override_axes = |overrides: &serde_json::Map<String, serde_json::Value>,
                             axes: &mut Vec<Axis>|
         -> anyhow::Result<()> {
            for (k, v) in overrides {
                if !OVERRIDE_FIELDS.contains(&k.as_str()) {
                    return Err(err(
                        e,
                        &format!("overrides.{k}"),
                        &format!(
                            "is not a spec field that can be overridden (one of {})",
                            OVERRIDE_FIELDS.join(", ")
                        ),
                    ));
                }
                axes.push((
                    format!("overrides.{k}"),
                    list(&format!("overrides.{k}"), v)?,
                ));
            }
            Ok(())
        };
        match entry {
            SweepEntry::Plan {
                output,
                spec,
                overrides,
            } => {
                if spec.is_empty() {
                    return Err(err(e, "spec", "must list at least one spec"));
                }
                axes.push(("spec".into(), spec.iter().map(rebase).collect()));
                override_axes(overrides, &mut axes)?;
                grids.push((
                    "plan",
                    output.clone().unwrap_or_else(|| "{spec}-{n}".into()),
                    axes,
                ));
            }
            SweepEntry::Track {
                output,
                plan,
                spec,
                overrides,
                scenario,
                controller,
                seeds,
                seed,
            } => {
                match (plan.is_empty(), spec.is_empty()) {
                    (false, true) => axes.push(("plan".into(), plan.iter().map(rebase).collect())),
                    (true, false) => {
                        axes.push(("spec".into(), spec.iter().map(rebase).collect()));
                        override_axes(overrides, &mut axes)?;
                    }
                    _ => {
                        return Err(err(
                            e,
                            "plan",
                            "give `plan` or `spec` (one of them), each a list",
                        ))
                    }
                }
                if !overrides.is_empty() && spec.is_empty() {
                    return Err(err(e, "overrides", "applies to `spec`"));
                }
                if scenario.is_empty() {
                    return Err(err(e, "scenario", "must list at least one scenario"));
                }
                axes.push(("scenario".into(), scenario.iter().map(rebase).collect()));
                for (name, values) in [
                    (
                        "controller",
                        controller
                            .iter()
                            .map(|c| serde_json::json!(c))
                            .collect::<Vec<_>>(),
                    ),
                    (
                        "seeds",
                        seeds.iter().map(|s| serde_json::json!(s)).collect(),
                    ),
                    ("seed", seed.iter().map(|s| serde_json::json!(s)).collect()),
                ] {
                    if !values.is_empty() {
                        axes.push((name.into(), values));
                    }
                }
                grids.push((
                    "track",
                    output
                        .clone()
                        .unwrap_or_else(|| "{scenario}-{controller}-{n}".into()),
                    axes,
                ));
            }
        }
    }
    // Every placeholder of a template must name something of its grid: a
    // misspelt one would otherwise surface as a '{' in the first job's name.
    for (e, (kind, template, axes)) in grids.iter().enumerate() {
        // A track job without a controller axis is named after its scenario's.
        let controller = (*kind == "track").then_some("controller");
        let known: Vec<&str> = ["n", "i"]
            .into_iter()
            .chain(controller)
            .chain(
                axes.iter()
                    .map(|a| a.0.strip_prefix("overrides.").unwrap_or(&a.0)),
            )
            .collect();
        let mut rest = template.as_str();
        while let Some(open) = rest.find('{') {
            let Some(close) = rest[open..].find('}') else {
                break;
            };
            let name = &rest[open + 1..open + close];
            if !known.contains(&name) {
                return Err(err(
                    e,
                    "output",
                    &format!(
                        "the template {template:?} has the placeholder {{{name}}}, which is none of this entry's: {}",
                        known.iter().map(|k| format!("{{{k}}}")).collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
            rest = &rest[open + close + 1..];
        }
    }
    // Counted without overflow: fifteen axes of 20 alternatives are 3e19
    // jobs, which a wrapping product would turn into a handful (or none).
    // A manifest is an input file (at most 256 MiB, `wip_format::MAX_INPUT_BYTES`)
    // and a job line takes 100–300 bytes, so a million is about what one can
    // hold; ten million lines were a 1.6 GB manifest built in memory.
    const MAX_JOBS: usize = 1_000_000;
    let mut total = 0usize;
    for (e, (_, _, axes)) in grids.iter().enumerate() {
        let count = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.1.len()))
            .and_then(|n| n.checked_add(total))
            .filter(|&n| n <= MAX_JOBS);
        total = count.ok_or_else(|| {
            let product: f64 = axes.iter().map(|a| a.1.len() as f64).product();
            anyhow::anyhow!(
                "{}: the sweep holds more than {MAX_JOBS} jobs, the most it may (`jobs[{e}]`'s grid alone: {}, the product of its axes' lengths)",
                path.display(),
                short_count(product)
            )
        })?;
    }
    if total == 0 {
        bail!(
            "{}: field `jobs`: lists no jobs (a sweep is {{\"jobs\": [ENTRY, …]}}, docs/CONTRACTS.md)",
            path.display()
        );
    }
    let width = total.saturating_sub(1).to_string().len();
    let mut out = String::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut n = 0usize;
    for (e, (kind, template, axes)) in grids.iter().enumerate() {
        let count: usize = axes.iter().map(|a| a.1.len()).product();
        for i in 0..count {
            // The first axis varies slowest.
            let mut pick = Vec::with_capacity(axes.len());
            let mut rest = i;
            for (_, values) in axes.iter().rev() {
                pick.push(rest % values.len());
                rest /= values.len();
            }
            pick.reverse();
            let mut job = serde_json::Map::new();
            job.insert("kind".into(), serde_json::json!(kind));
            let mut overrides = serde_json::Map::new();
            let mut name = template.replace("{n}", &format!("{n:0width$}"));
            name = name.replace("{i}", &i.to_string());
            let mut has_controller = false;
            for ((axis, values), &k) in axes.iter().zip(&pick) {
                let v = &values[k];
                let (key, placeholder) = match axis.strip_prefix("overrides.") {
                    Some(field) => {
                        overrides.insert(field.into(), v.clone());
                        (None, field)
                    }
                    None => (Some(axis.as_str()), axis.as_str()),
                };
                if let Some(key) = key {
                    job.insert(key.into(), v.clone());
                }
                has_controller |= placeholder == "controller";
                let text = match v {
                    serde_json::Value::String(s)
                        if matches!(placeholder, "spec" | "plan" | "scenario") =>
                    {
                        Path::new(s)
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    }
                    serde_json::Value::String(s) => s.clone(),
                    serde_json::Value::Number(x) => x.to_string(),
                    serde_json::Value::Bool(b) => b.to_string(),
                    _ => k.to_string(),
                };
                name = name.replace(&format!("{{{placeholder}}}"), &name_part(&text));
            }
            if !has_controller {
                name = name.replace("{controller}", "scenario");
            }
            if !overrides.is_empty() {
                job.insert("overrides".into(), serde_json::Value::Object(overrides));
            }
            let name = name.trim_start_matches('.').to_string();
            check_output_name(&name)
                .map_err(|m| err(e, "output", &format!("the name of job {n}: {m}")))?;
            if let Some(first) = names.insert(name.clone(), n) {
                return Err(err(
                    e,
                    "output",
                    &format!(
                        "jobs {first} and {n} are both named {name:?}: put a placeholder such as {{n}} in the template"
                    ),
                ));
            }
            // The output name first, then the rest (sorted): one line per job.
            let mut line = serde_json::Map::new();
            line.insert("output".into(), serde_json::json!(name));
            line.extend(job);
            let value = serde_json::Value::Object(line);
            out.push_str(&value.to_string());
            out.push('\n');
            n += 1;
        }
    }
    match output {
        Some(o) => {
            check_outputs(&[("the sweep", path)], &[("-o", o)])?;
            crate::io::write_atomic(o, out.as_bytes())?;
            eprintln!("{n} job(s) written to {}", o.display());
        }
        None => crate::io::outln!("{}", out.trim_end())?,
    }
    Ok(ExitCode::SUCCESS)
}

/// A job count for a message: exact while an integer prints short, else like 5.05e20.
fn short_count(n: f64) -> String {
    if n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

/// A value as part of an output name: letters, digits, `-`, `_`, `.`; anything else `_`.
fn name_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `path` (absolute or relative to the current folder) relative to the folder `base`.
fn relative(path: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| -> PathBuf {
        let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let mut clean = PathBuf::new();
        for c in p.components() {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    clean.pop();
                }
                c => clean.push(c),
            }
        }
        clean
    };
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let (p, b) = (abs(path), abs(base));
    let pc: Vec<_> = p.components().collect();
    let bc: Vec<_> = b.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &pc[common..] {
        r.push(c);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_and_paths() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        for bad in ["4/4", "0/0", "x", "1/", "-1/3"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
        assert_eq!(
            relative(Path::new("/a/b/c.json"), Path::new("/a/d")),
            PathBuf::from("../b/c.json")
        );
        assert_eq!(
            relative(Path::new("/a/b/c.json"), Path::new("/a/b")),
            PathBuf::from("c.json")
        );
    }

    #[test]
    fn overrides_merge_objects_and_replace_the_rest() {
        let mut v = serde_json::json!({"h": 0.05, "bounds": {"tau_max": 0.1, "v_max": 50}, "waypoints": [1, 2]});
        let o = serde_json::json!({"h": 0.04, "bounds": {"tau_max": 0.2}, "waypoints": [3]});
        for (k, x) in o.as_object().unwrap() {
            merge_json(&mut v[k.as_str()], x);
        }
        assert_eq!(
            v,
            serde_json::json!({"h": 0.04, "bounds": {"tau_max": 0.2, "v_max": 50}, "waypoints": [3]})
        );
    }

    #[test]
    fn the_fingerprint_separates_its_parts() {
        let mut a = Fnv::new();
        a.bytes(b"ab");
        a.bytes(b"c");
        let mut b = Fnv::new();
        b.bytes(b"a");
        b.bytes(b"bc");
        assert_ne!(a.hex(), b.hex());
    }
}
