//! `wip batch`: the command line of the `wip-batch` library: run a
//! manifest's jobs (resumable, shardable), merge their records, expand a
//! sweep. The library holds the job system; this file parses the options,
//! shows progress and turns outcomes into messages and exit codes.

use super::EXIT_INTERRUPTED;
use crate::io::{check_outputs, outln, write_atomic};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wip_batch::{
    BatchOutcome, BatchSettings, Fingerprinter, Job, Manifest, MergeSettings, Selection, Shard,
    WorkerCommand,
};
use wip_format::batch::{JobRecord, JobStatus};
use wip_plan::LinearSolverKind;

/// Exit code when a job failed or a solve did not converge (the others ran).
pub const EXIT_JOB_FAILED: u8 = 1;
/// Exit code of `--fail-on-fall` when a closed-loop run fell.
pub const EXIT_FELL: u8 = 3;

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
Exit codes: 0 every job done, 1 a job failed or did not converge (the others ran), 2 bad input, \
3 with --fail-on-fall when a run fell, 130 interrupted."
)]
pub struct Args {
    #[command(subcommand)]
    command: Option<BatchCommand>,
    /// The manifest: JSON lines, one plan or track job a line (docs/CONTRACTS.md).
    #[arg(required_unless_present_any = ["sweep", "worker"])]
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
    /// Jobs (and seed chunks) at once, 1 to 256. Default: the number of cores.
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Run only the jobs whose index modulo K is I (0 ≤ I < K): one task of a job array.
    #[arg(long, value_name = "I/K")]
    shard: Option<String>,
    /// Run the jobs recorded as failed again (by default a failure is final, as a success is).
    #[arg(long)]
    retry_failed: bool,
    /// Linear solver of every solve (overrides the specs; part of each job's fingerprint).
    #[arg(long, value_parser = super::choice::<LinearSolverKind>())]
    linear_solver: Option<LinearSolverKind>,
    /// Exit with code 3 when a closed-loop run of any job fell (the jobs are recorded all the same).
    #[arg(long)]
    fail_on_fall: bool,
    /// No progress bar and no summary (failures are still said).
    #[arg(short, long)]
    quiet: bool,
    /// Run the job handed on the standard input and answer on the standard output (a worker process).
    #[arg(long, hide = true, conflicts_with_all = ["manifest", "sweep"])]
    worker: bool,
}

#[derive(clap::Subcommand)]
enum BatchCommand {
    /// Gather the jobs' records into a summary (CSV and JSON) and a report page.
    Merge(MergeArgs),
}

/// Gather the records of a batch into summary.csv, summary.json and report.html.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wip batch merge out/sweep.jsonl --out-dir out/sweep --without-times\n\n\
Exit codes: 0 every job ok, 1 a job failed, did not converge or has no record yet \
(the summary is written all the same), 2 bad input, 3 with --fail-on-fall when a run fell."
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
    /// Exit with code 3 when a closed-loop run fell (and every job is ok otherwise).
    #[arg(long)]
    fail_on_fall: bool,
    /// No summary line.
    #[arg(short, long)]
    quiet: bool,
}

/// Run `wip batch`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if let Some(BatchCommand::Merge(m)) = args.command {
        return merge(m);
    }
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // The first Ctrl-C lets the running jobs stop (nothing of theirs is
        // written); the second exits at once. Finished jobs are on disk.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
    }
    if args.worker {
        let finished = wip_batch::worker::serve(
            &mut std::io::stdin().lock(),
            &mut std::io::stdout().lock(),
            interrupt,
        )?;
        return Ok(if finished {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(EXIT_INTERRUPTED)
        });
    }
    if let Some(sweep) = &args.sweep {
        return expand_sweep(sweep, args.output.as_deref());
    }
    let Some(manifest_path) = args.manifest.clone() else {
        anyhow::bail!("give a manifest (or --sweep FILE)");
    };
    let shard = args.shard.as_deref().map(str::parse::<Shard>).transpose()?;
    let threads = wip_batch::check_threads(
        args.jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    )?;
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| wip_batch::default_dir(&manifest_path));
    let selection = shard.map_or(Selection::All, Selection::Shard);
    let mut prints = Fingerprinter::new(args.linear_solver);
    let manifest = Manifest::load(&manifest_path, selection, &mut prints)?;
    wip_format::output::check_folder("--out-dir", &dir)?;
    let settings = BatchSettings {
        dir,
        threads,
        linear_solver: args.linear_solver,
        retry_failed: args.retry_failed,
        interrupt,
        worker: Some(WorkerCommand {
            program: std::env::current_exe()?,
            args: vec!["batch".into(), "--worker".into()],
        }),
    };
    let bar = Bar::new(args.quiet, &manifest);
    let outcome = wip_batch::run(&manifest, &settings, &bar)?;
    bar.bar.finish_and_clear();
    report(&args, &manifest, &settings, shard, &outcome);
    Ok(exit_code(&outcome, args.fail_on_fall))
}

/// The progress bar of a batch run.
struct Bar {
    bar: indicatif::ProgressBar,
    path: PathBuf,
}

impl Bar {
    fn new(quiet: bool, manifest: &Manifest) -> Bar {
        Bar {
            bar: crate::progress::counter(quiet, manifest.jobs.len() as u64, "jobs"),
            path: manifest.path.clone(),
        }
    }
}

impl wip_batch::Observer for Bar {
    fn started(&self, _jobs: usize, done_before: usize) {
        self.bar.set_position(done_before as u64);
        self.bar.reset_eta();
    }

    fn finished(&self, job: &Job, record: &JobRecord) {
        if record.status != JobStatus::Ok {
            // Said as it happens, above the bar.
            self.bar.suspend(|| {
                eprintln!(
                    "{}: line {}: job {}: {}: {}",
                    self.path.display(),
                    job.line,
                    record.job,
                    record.status.name(),
                    record
                        .reason
                        .as_deref()
                        .and_then(|t| t.lines().next())
                        .unwrap_or("")
                )
            });
        }
        self.bar.inc(1);
    }
}

/// The summary line of a batch run.
fn report(
    args: &Args,
    manifest: &Manifest,
    settings: &BatchSettings,
    shard: Option<Shard>,
    o: &BatchOutcome,
) {
    if args.quiet {
        return;
    }
    eprintln!(
        "{} job(s){}: {} ok, {} not converged, {} failed; {} ran now, {} done before{}; {} closed-loop run(s) fell; outputs in {}",
        manifest.jobs.len(),
        shard.map_or(String::new(), |s| format!(" of shard {s}")),
        o.counts.ok,
        o.counts.not_converged,
        o.counts.failed,
        o.ran,
        o.skipped,
        if o.interrupted {
            format!(", {} left (interrupted)", o.left)
        } else {
            String::new()
        },
        o.runs_fell,
        settings.dir.display()
    );
}

fn exit_code(o: &BatchOutcome, fail_on_fall: bool) -> ExitCode {
    if o.interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else if o.counts.failed + o.counts.not_converged > 0 {
        ExitCode::from(EXIT_JOB_FAILED)
    } else if fail_on_fall && o.runs_fell > 0 {
        ExitCode::from(EXIT_FELL)
    } else {
        ExitCode::SUCCESS
    }
}

fn merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let settings = MergeSettings {
        dir: args
            .out_dir
            .clone()
            .unwrap_or_else(|| wip_batch::default_dir(&args.manifest)),
        csv: args.csv.clone(),
        json: args.json.clone(),
        html: args.html.clone(),
        times: !args.without_times,
    };
    let o = wip_batch::merge(&args.manifest, &settings)?;
    let [csv, json, html] = &o.written;
    let c = &o.counts;
    if !args.quiet {
        eprintln!(
            "{} job(s): {} ok, {} not converged, {} failed, {} missing; {} closed-loop run(s), {} fell",
            o.jobs, c.ok, c.not_converged, c.failed, c.missing, o.runs, o.runs_fell,
        );
        crate::io::say_written(&[csv.as_path(), json.as_path(), html.as_path()], "");
    }
    // A merge run after a job array (Slurm's afterany) is how a cluster user
    // learns that a task died or a job failed: say it in the exit code too.
    let not_ok = c.not_converged + c.failed + c.missing;
    if not_ok > 0 {
        if args.quiet {
            eprintln!(
                "{not_ok} of {} job(s) not ok (see {})",
                o.jobs,
                csv.display()
            );
        }
        return Ok(ExitCode::from(EXIT_JOB_FAILED));
    }
    Ok(if args.fail_on_fall && o.runs_fell > 0 {
        ExitCode::from(EXIT_FELL)
    } else {
        ExitCode::SUCCESS
    })
}

fn expand_sweep(
    path: &std::path::Path,
    output: Option<&std::path::Path>,
) -> anyhow::Result<ExitCode> {
    if let Some(o) = output {
        check_outputs(&[("the sweep", path)], &[("-o", o)])?;
    }
    let dir = output
        .and_then(std::path::Path::parent)
        .map(PathBuf::from)
        .unwrap_or_default();
    let expanded = wip_batch::sweep::expand(path, &dir)?;
    match output {
        Some(o) => {
            write_atomic(o, expanded.text.as_bytes())?;
            crate::io::say_written(
                &[o],
                &format!(" ({})", wip_format::num::count(expanded.jobs, "job")),
            );
        }
        None => outln!("{}", expanded.text.trim_end())?,
    }
    Ok(ExitCode::SUCCESS)
}
