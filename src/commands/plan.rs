//! `wip plan`: solve the optimal control problem of a spec and write the plan.

use super::{choice, EXIT_INTERRUPTED};
use crate::io::{check_outputs, outln, write_atomic, Outputs};
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wip_plan::{Formulation, HessianKind, InitKind, LinearSolverKind, PlanSettings, Spec};

/// Exit code of a solve that ran but did not converge.
pub const EXIT_NOT_CONVERGED: u8 = 1;

/// Plan an optimal motion through the waypoints of a JSON spec.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wip plan examples/paper-4-waypoints.json -o out/plan.json --csv out/plan.csv\n  \
wip plan examples/paper-4-waypoints.json --model implicit --init interpolate\n  \
wip plan examples/paper-4-waypoints.json --init out/plan.json   # warm start\n  \
wip plan examples/paper-4-waypoints.json --check-derivatives\n  \
wip plan examples/paper-4-waypoints.json --linear-solver mumps   # IPOPT's MUMPS instead of the built-in solver\n\n\
Exit codes: 0 solved, 1 not converged (the last iterate is still written), 2 bad input, 130 interrupted."
)]
pub struct Args {
    /// The spec (JSON): start, waypoints, goal, bounds, model, solver options.
    spec: PathBuf,
    /// Where to write the plan (JSON). Default: out/<spec name>.plan.json
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the plan as CSV (one row per node).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Model of the dynamics constraints (overrides the spec).
    #[arg(long, value_parser = choice::<Formulation>())]
    model: Option<Formulation>,
    /// Second derivatives (overrides the spec).
    #[arg(long, value_parser = choice::<HessianKind>())]
    hessian: Option<HessianKind>,
    /// Initial guess: `interpolate`, `consistent`, or the path of a plan to warm-start from.
    #[arg(long)]
    init: Option<String>,
    /// Compare the exact derivatives with finite differences at the initial point, then exit
    /// (nothing is solved or written, so it takes no output options).
    #[arg(long, conflicts_with_all = ["output", "csv", "ipopt_log", "force"])]
    check_derivatives: bool,
    /// No progress output.
    #[arg(short, long)]
    quiet: bool,
    /// IPOPT's own output level (0–12; 5 is IPOPT's usual iteration table).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(i32).range(0..=12))]
    print_level: i32,
    /// Stop the solve after this many seconds of wall-clock time, counted from
    /// the start of the set-up (the last iterate is saved; at most 1e6 s).
    /// IPOPT's own set-up and, with `--linear-solver mumps`, MUMPS's analysis
    /// are not interrupted. Ctrl-C stops like the limit; a second Ctrl-C exits at once.
    #[arg(long)]
    time_limit: Option<f64>,
    /// Linear solver of IPOPT's KKT systems (overrides the spec's solver.linear_solver):
    /// builtin, the built-in KKT solver (fast, thread-safe, interruptible), or mumps,
    /// Debian's MUMPS (serialised; its analysis cannot be interrupted by --time-limit or Ctrl-C).
    #[arg(long, value_parser = choice::<LinearSolverKind>())]
    linear_solver: Option<LinearSolverKind>,
    /// The solver: `ipopt` or `riccati`, the Riccati interior point of
    /// wip-ocp (overrides the spec's solver.backend; default ipopt).
    #[arg(long, value_parser = choice::<wip_plan::SolverBackend>())]
    solver: Option<wip_plan::SolverBackend>,
    /// Solve with both models and warm-start the spec's model from the
    /// other's plan when that one is better (sets the spec's `solver.cross_model`).
    #[arg(long)]
    cross_model: bool,
    /// Solve from this many initial guesses of distinct homotopy classes in
    /// parallel and keep the best converged plan (overrides the spec's
    /// search.starts; default 4 with obstacles, 1 without).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=wip_plan::MAX_STARTS as i64))]
    starts: Option<u16>,
    /// Threads of a multi-start (default: the machine's cores); the plan does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// Overwrite an existing output even when the solve fails.
    #[arg(long)]
    force: bool,
    /// Also write IPOPT's own log (its print level 5) to this file, atomically
    /// with the other outputs (the spec's `solver.options` may not name files).
    #[arg(long, value_name = "FILE")]
    ipopt_log: Option<PathBuf>,
}

/// Run `wip plan`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut spec = Spec::from_file(&args.spec)?;
    if args.cross_model {
        spec.solver.cross_model = true;
        spec.raw.solver.cross_model = true;
    }
    let settings = settings_of(&args)?;
    if args.check_derivatives {
        return check_derivatives(&mut spec, &settings);
    }
    // The command line's linear solver wins over the spec's (one rule, said when they disagree).
    let mut warnings = spec.warnings.clone();
    warnings.extend(wip_plan::choose_linear_solver(
        &mut spec,
        settings.linear_solver,
    ));
    settings.apply(&mut spec);
    let (outs, log_dir) = checked_outputs(&args, &spec)?;
    say_notes(&args, &spec, &warnings);
    let interrupted = Arc::new(AtomicBool::new(false));
    let last_iterate = wip_plan::LastIterate::new();
    on_ctrl_c(&interrupted, &last_iterate, &spec, outs.targets(true).plan);
    let settings = PlanSettings {
        interrupt: Some(interrupted.clone()),
        last_iterate: Some(last_iterate),
        ipopt_log: log_dir.as_ref().map(|d| d.path().join(IPOPT_LOG)),
        ..settings
    };
    let plan = match solve_with_progress(&args, &spec, &settings, &interrupted)? {
        Ok(plan) => plan,
        Err(code) => return Ok(code),
    };
    let was_interrupted = interrupted.load(Ordering::SeqCst);

    let targets = outs.targets(!plan.converged);
    targets.write(&plan, log_dir.as_ref().map(|d| d.path().join(IPOPT_LOG)))?;
    drop(log_dir);
    if !args.quiet || !plan.converged {
        print_summary(&args.spec, &plan);
        crate::io::say_written(&targets.files(), "");
    }
    if !plan.converged {
        eprintln!("{}", plan.message);
    }
    Ok(if was_interrupted {
        eprintln!("interrupted: the last iterate is saved, marked as not converged");
        ExitCode::from(EXIT_INTERRUPTED)
    } else if plan.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NOT_CONVERGED)
    })
}

/// The command line's settings of the solve, checked.
fn settings_of(args: &Args) -> anyhow::Result<PlanSettings> {
    if let Some(t) = args.time_limit {
        wip_plan::check_time_limit(t).map_err(|m| anyhow::anyhow!("--time-limit {m}"))?;
    }
    Ok(PlanSettings {
        model: args.model,
        hessian: args.hessian,
        init: args.init.as_deref().map(InitKind::from_arg),
        print_level: Some(args.print_level),
        time_limit: args.time_limit,
        linear_solver: args.linear_solver,
        backend: args.solver,
        interrupt: None,
        last_iterate: None,
        ipopt_log: None,
        starts: args.starts.map(usize::from),
        threads: args.threads.map(usize::from),
    })
}

/// Every output checked before the solve (against the inputs too), the
/// plan's memory checked, and the private folder of IPOPT's log.
fn checked_outputs(
    args: &Args,
    spec: &Spec,
) -> anyhow::Result<(PlanOutputs, Option<tempfile::TempDir>)> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.spec));
    let params_file = match &spec.raw.params {
        Some(wip_plan::ParamsSource::Path(p)) => {
            Some(args.spec.parent().unwrap_or(Path::new("")).join(p))
        }
        _ => None,
    };
    let mut inputs: Vec<(&str, &Path)> = vec![("the spec", &args.spec)];
    if let InitKind::Plan(p) = &spec.init {
        inputs.push(("the warm-start plan", p));
    }
    if let Some(p) = &params_file {
        inputs.push(("the robot's parameters file", p));
    }
    let outs = PlanOutputs::new(args, output);
    outs.check(&inputs)?;
    // Before any thread or buffer of the solve: a plan that cannot fit is refused with the figures.
    wip_plan::check_memory(spec).with_context(|| args.spec.display().to_string())?;
    // IPOPT opens its log by name: a name inside a private folder, which no
    // one else can replace; the log is then staged like the other outputs.
    let log_dir = match &args.ipopt_log {
        Some(log) => Some(
            wip_format::output::private_folder()
                .with_context(|| format!("--ipopt-log {}: cannot be written", log.display()))?,
        ),
        None => None,
    };
    Ok((outs, log_dir))
}

/// The defaulted robot parameters (unless `--quiet`) and the warnings
/// (always: they are not progress).
fn say_notes(args: &Args, spec: &Spec, warnings: &[impl std::fmt::Display]) {
    if !args.quiet && !spec.params_defaulted.is_empty() && spec.params_defaulted.len() < 11 {
        eprintln!(
            "note: params: {} not given, the default robot's values are used (docs/MODEL.md)",
            spec.params_defaulted.join(", ")
        );
    }
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// The solve with its progress on a spinner: the plan, or the exit code of
/// a solve stopped before it had an iterate (nothing is written then).
fn solve_with_progress(
    args: &Args,
    spec: &Spec,
    settings: &PlanSettings,
    interrupted: &AtomicBool,
) -> anyhow::Result<Result<wip_plan::Plan, ExitCode>> {
    let bar = crate::progress::spinner(args.quiet, "solving");
    let mut progress = |info: &ipopt::IterationInfo| {
        bar.set_message(info.to_string());
        bar.tick();
        !interrupted.load(Ordering::SeqCst)
    };
    let solved = wip_plan::solve(spec, settings, Some(&mut progress));
    bar.finish_and_clear();
    match solved {
        Ok(plan) => Ok(Ok(plan)),
        // Stopped during the set-up: no iterate exists, nothing is written.
        Err(e @ wip_plan::PlanError::Stopped { interrupted, .. }) => {
            eprintln!("{}: {e}", args.spec.display());
            Ok(Err(ExitCode::from(if interrupted {
                EXIT_INTERRUPTED
            } else {
                EXIT_NOT_CONVERGED
            })))
        }
        // A spec field only IPOPT could judge (an option's value), or a plan
        // too large for the memory: named with its file, as the spec's other errors.
        Err(
            e @ (wip_plan::PlanError::Spec(_)
            | wip_plan::PlanError::NotEnoughMemory { .. }
            | wip_plan::PlanError::OutOfMemory { .. }),
        ) => anyhow::bail!("{}: {e}", args.spec.display()),
        Err(e) => Err(e.into()),
    }
}

/// The starts of a multi-start, one line each, the winner marked.
fn print_search(search: &wip_format::Search) {
    eprintln!(
        "multi-start: {} starts in {:.3} s",
        search.starts.len(),
        search.wall_seconds
    );
    for (i, s) in search.starts.iter().enumerate() {
        eprintln!(
            "  {} start {i} ({}, class {}{}): {}, objective {:.6e}, {}, {:.3} s",
            if search.winner == Some(i) { "*" } else { " " },
            match s.guess {
                wip_format::StartGuess::Spec => "the spec's init",
                wip_format::StartGuess::Class => "planar path",
            },
            s.class,
            if s.reached_class != s.class && !s.reached_class.is_empty() {
                format!(" → {}", s.reached_class)
            } else {
                String::new()
            },
            s.status,
            s.objective,
            wip_format::num::count(s.iterations, "iteration"),
            s.solve_seconds
        );
    }
}

/// The solve's summary on the standard error: its outcome and figures, the
/// screening of the obstacle rows, the free final time.
fn print_summary(spec: &Path, plan: &wip_plan::Plan) {
    eprintln!(
        "{}: {} ({} model, {} Hessian, init {}): objective {:.6e}, {}, {:.3} s ({:.1} % in function evaluations), max dynamics residual {:.1e}",
        spec.display(),
        plan.status,
        plan.model,
        plan.hessian.map_or("?", HessianKind::name),
        plan.init.as_ref().map_or("?".into(), InitKind::to_text),
        plan.objective,
        wip_format::num::count(plan.iterations, "iteration"),
        plan.solve_seconds,
        100.0 * plan.function_seconds / plan.solve_seconds.max(1e-12),
        plan.max_dynamics_residual
    );
    if let Some(search) = &plan.search {
        print_search(search);
    }
    if let Some(s) = &plan.screening {
        eprintln!(
            "obstacle rows: IPOPT had the {} of {} near the path, in {} solve{}{}",
            s.rows_solved,
            s.rows_all,
            s.rounds,
            if s.rounds == 1 { "" } else { "s" },
            if plan.converged {
                "; the plan satisfies all of them"
            } else {
                ""
            }
        );
        if s.rows_out_of_reach > 0 {
            let discs: Vec<String> = s
                .discs_out_of_reach
                .iter()
                .map(|j| format!("obstacles[{j}]"))
                .collect();
            eprintln!(
                "{} rows out of reach were left out of the solve{}: no motion within the bounds can make them bind",
                s.rows_out_of_reach,
                if discs.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", discs.join(", "))
                }
            );
        }
    }
    if !plan.segments.is_empty() {
        let scales: Vec<String> = plan
            .segments
            .iter()
            .map(|s| format!("{:.6}", s.time_scale))
            .collect();
        eprintln!(
            "free final time by segment: time scales {}, final time {:.6} s",
            scales.join(", "),
            plan.duration()
        );
    } else if let Some(scale) = plan.time_scale {
        eprintln!(
            "free final time: time scale {scale:.6}, final time {:.6} s (steps of {:.6} s)",
            plan.duration(),
            plan.h
        );
    }
}

/// `--check-derivatives`: compare the exact derivatives with finite
/// differences at the initial point; exit 1 when they disagree.
fn check_derivatives(spec: &mut Spec, settings: &PlanSettings) -> anyhow::Result<ExitCode> {
    settings.apply(spec);
    let mut nlp = wip_plan::transcribe(spec)?;
    let z = nlp.x0.clone();
    let check = wip_plan::check_derivatives(&mut nlp, &z)
        .context("evaluating the model at the initial point")?;
    for w in [&check.jacobian, &check.hessian] {
        outln!(
            "{:<20} worst relative error {:.2e} at {} (exact {:.6e}, finite difference {:.6e}){}",
            w.what,
            w.error,
            w.location,
            w.exact,
            w.finite_difference,
            if w.outside_pattern {
                "; NON-ZERO ENTRIES OUTSIDE THE PATTERN"
            } else {
                ""
            }
        )?;
    }
    let ok = check.jacobian.error < 1e-5
        && check.hessian.error < 1e-4
        && !check.jacobian.outside_pattern
        && !check.hessian.outside_pattern;
    outln!(
        "{}",
        if ok {
            "derivatives OK"
        } else {
            "derivatives DISAGREE"
        }
    )?;
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NOT_CONVERGED)
    })
}

/// The first Ctrl-C stops the solve at the next check (its last iterate is
/// saved as usual); a second one exits at once, saving the last accepted
/// iterate to `target` if there is one. A second handler registration
/// fails harmlessly (tests call `run` twice).
fn on_ctrl_c(
    interrupted: &Arc<AtomicBool>,
    last_iterate: &wip_plan::LastIterate,
    spec: &Spec,
    target: PathBuf,
) {
    let flag = interrupted.clone();
    let last = last_iterate.clone();
    let spec = spec.clone();
    let _ = ctrlc::set_handler(move || {
        if !flag.swap(true, Ordering::SeqCst) {
            return;
        }
        let code = i32::from(EXIT_INTERRUPTED);
        match last.get() {
            Some((iteration, z)) => match save_iterate(&spec, &target, iteration, &z) {
                Ok(()) => eprintln!(
                    "interrupted twice: exiting now; the iterate of iteration {iteration} is \
                     saved to {} (no multipliers, no diagnosis)",
                    target.display()
                ),
                Err(e) => eprintln!("interrupted twice: exiting now; saving failed: {e:#}"),
            },
            None => eprintln!(
                "interrupted twice: exiting now, before IPOPT's first iteration: nothing saved"
            ),
        }
        std::process::exit(code);
    });
}

/// Write the iterate `z` of `iteration` as a plan marked not converged (the
/// second Ctrl-C: without waiting for the solver).
fn save_iterate(spec: &Spec, target: &Path, iteration: usize, z: &[f64]) -> anyhow::Result<()> {
    let plan = wip_plan::iterate_plan(spec, iteration, z)?;
    write_atomic(target, serde_json::to_string_pretty(&plan)?.as_bytes())?;
    Ok(())
}

/// The file name IPOPT writes its log to, inside a private folder.
const IPOPT_LOG: &str = "ipopt.log";

/// The outputs of `wip plan` (`-o`, `--csv`, `--ipopt-log`), and whether a
/// failed solve keeps the files already there: then every output of the
/// failed run goes to its `.failed` name (`plan.failed.json`,
/// `plan.failed.csv`, `ipopt.failed.log`), and none replaces a file of a
/// run that succeeded. Written-through outputs (a FIFO, a device, `-`) keep
/// their name.
struct PlanOutputs {
    all: Targets,
    keep_aside: bool,
}

/// Where each output of one run goes.
#[derive(Clone)]
struct Targets {
    plan: PathBuf,
    csv: Option<PathBuf>,
    log: Option<PathBuf>,
}

impl PlanOutputs {
    fn new(args: &Args, plan: PathBuf) -> PlanOutputs {
        let all = Targets {
            plan,
            csv: args.csv.clone(),
            log: args.ipopt_log.clone(),
        };
        let keep_aside = !args.force && all.paths().iter().any(|p| p.is_file());
        PlanOutputs { all, keep_aside }
    }

    /// Every output the run may write, checked against the inputs and each other.
    fn check(&self, inputs: &[(&str, &Path)]) -> anyhow::Result<()> {
        let failed = self.targets(true);
        let mut outputs: Vec<(&str, &Path)> = vec![("-o", &self.all.plan)];
        outputs.extend(self.all.csv.as_deref().map(|p| ("--csv", p)));
        outputs.extend(self.all.log.as_deref().map(|p| ("--ipopt-log", p)));
        if self.keep_aside {
            let (o, c, l) = (&failed.plan, &failed.csv, &failed.log);
            if o != &self.all.plan {
                outputs.push(("-o (its .failed name for a failed solve)", o));
            }
            if let Some(c) = c.as_deref().filter(|c| Some(*c) != self.all.csv.as_deref()) {
                outputs.push(("--csv (its .failed name for a failed solve)", c));
            }
            if let Some(l) = l.as_deref().filter(|l| Some(*l) != self.all.log.as_deref()) {
                outputs.push(("--ipopt-log (its .failed name for a failed solve)", l));
            }
        }
        check_outputs(inputs, &outputs)?;
        Ok(())
    }

    /// Where the outputs go: their own names, or their `.failed` names for
    /// a failed solve beside files that are kept.
    fn targets(&self, failed: bool) -> Targets {
        if !(failed && self.keep_aside) {
            return self.all.clone();
        }
        let aside = |p: &PathBuf| {
            let through = p.as_os_str() == "-"
                || std::fs::metadata(p).is_ok_and(|m| !m.is_file() && !m.is_dir());
            if through {
                p.clone()
            } else {
                wip_format::output::failed_sibling(p)
            }
        };
        Targets {
            plan: aside(&self.all.plan),
            csv: self.all.csv.as_ref().map(aside),
            log: self.all.log.as_ref().map(aside),
        }
    }
}

impl Targets {
    fn paths(&self) -> Vec<&Path> {
        let mut v = vec![self.plan.as_path()];
        v.extend(self.csv.as_deref());
        v.extend(self.log.as_deref());
        v
    }

    /// The outputs written to files (the standard output, `-`, is not one).
    fn files(&self) -> Vec<&Path> {
        let mut v = self.paths();
        v.retain(|p| p.as_os_str() != "-");
        v
    }

    /// Every output or none: all are staged, then renamed together.
    fn write(&self, plan: &wip_plan::Plan, ipopt_log: Option<PathBuf>) -> anyhow::Result<()> {
        let mut outputs = Outputs::new();
        outputs.stage(&self.plan, serde_json::to_string_pretty(plan)?.as_bytes())?;
        if let Some(csv) = &self.csv {
            outputs.stage(csv, plan.to_csv().as_bytes())?;
        }
        if let (Some(log), Some(written)) = (&self.log, ipopt_log) {
            let text = match wip_format::read_text(&written) {
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
                read => {
                    read.with_context(|| format!("reading IPOPT's log for {}", log.display()))?
                }
            };
            outputs.stage(log, text.as_bytes())?;
        }
        outputs.commit()?;
        Ok(())
    }
}

fn default_output(spec: &Path) -> PathBuf {
    let stem = spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plan".into());
    PathBuf::from("out").join(format!("{stem}.plan.json"))
}
