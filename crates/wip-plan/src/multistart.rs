//! Multi-start: solve from several initial guesses in parallel threads and
//! keep the best converged plan.
//!
//! The starts, in a fixed order: the spec's own initial guess (its `init`),
//! then consistent guesses along the shortest planar paths of other homotopy
//! classes ([`crate::classes`]), shortest first, each of a class no earlier
//! start has. Every start is an independent solve of the same spec, so its
//! result depends neither on the others nor on the threads or their timing;
//! the winner is the lowest objective among the converged starts, the
//! earlier start on a tie. The plan records every start
//! ([`wip_format::Search`]).

use crate::classes::{shortest_classes, signature, Signature};
use crate::error::PlanError;
use crate::plan::Plan;
use crate::solve::{initial_timing, model_of, solve_guess, solve_once, PlanSettings};
use crate::spec::{InitKind, Spec};
use ipopt::IterationInfo;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use wip_format::{Search, SearchStart, StartGuess};
use wip_model::state::{X, Y};

/// The most starts a solve takes (`search.starts`, `--starts`).
pub const MAX_STARTS: usize = 16;

/// Starts of a spec with obstacles that does not say (`search.starts`); 1
/// without obstacles.
pub const DEFAULT_STARTS: usize = 4;

/// The iteration limit of a start from a planar path (the spec's
/// `solver.max_iter` when lower). Such starts that reached the best optimum
/// on the example layouts took 17 to 41 iterations; those that took longer
/// (up to the limit of 500) reached worse optima or none, and made the
/// multi-start's wall time up to 40 times a single solve's.
pub const CLASS_START_ITERATIONS: usize = 60;

/// Planar paths searched per start wanted: guesses along some of them fall
/// into a class an earlier start has.
const CANDIDATES_PER_START: usize = 3;

/// Refuses a number of starts outside `1..=MAX_STARTS` (the message, for a field's error).
pub fn check_starts(starts: usize) -> Result<(), String> {
    if (1..=MAX_STARTS).contains(&starts) {
        Ok(())
    } else {
        Err(format!(
            "must be a whole number from 1 to {MAX_STARTS}, got {starts}"
        ))
    }
}

/// The starts of a spec that does not say: [`DEFAULT_STARTS`] with
/// obstacles (some within reach), else 1.
pub fn default_starts(spec: &Spec) -> usize {
    let discs_in_reach = spec.obstacles.len() > spec.discs_out_of_reach.len();
    if discs_in_reach {
        DEFAULT_STARTS
    } else {
        1
    }
}

/// The starts of a solve: the settings' (the command line's), else the
/// spec's `search.starts`, else [`default_starts`]. A warm start from a plan
/// is one start.
pub(crate) fn starts_of(spec: &Spec, settings: &PlanSettings) -> Result<usize, PlanError> {
    if let Some(k) = settings.starts {
        check_starts(k).map_err(|m| crate::SpecError::field("search.starts", m))?;
        return Ok(k);
    }
    let warm = matches!(
        settings.init.as_ref().unwrap_or(&spec.init),
        InitKind::Plan(_)
    );
    if warm {
        return Ok(1);
    }
    Ok(spec
        .raw
        .search
        .starts
        .unwrap_or_else(|| default_starts(spec)))
}

/// One start: the spec's own guess, or a guess of a class.
enum Start {
    Spec,
    Class(Vec<f64>),
}

/// The `(x, y)` of every node of an NLP point.
fn path_of(spec: &Spec, z: &[f64]) -> Vec<(f64, f64)> {
    let l = spec.layout();
    (0..=spec.n_steps)
        .map(|k| (z[l.state(k, X)], z[l.state(k, Y)]))
        .collect()
}

/// The class of the spec's own initial guess (of a warm-start plan's path).
fn own_class(spec: &Spec) -> Result<Signature, PlanError> {
    let timed = initial_timing(spec);
    let path = match &spec.init {
        InitKind::Interpolate => path_of(spec, &crate::init::interpolate(&timed)),
        InitKind::Consistent => path_of(spec, &crate::init::consistent(&timed, &model_of(spec)?)),
        InitKind::Plan(p) => wip_format::read_plan_any_steps(p)?
            .states
            .iter()
            .map(|s| (s[X], s[Y]))
            .collect(),
    };
    Ok(signature(spec, &path))
}

/// The starts of a spec: its own guess, then up to `starts - 1` guesses of
/// other classes, with the class of each.
fn plan_starts(spec: &Spec, starts: usize) -> Result<Vec<(Start, Signature)>, PlanError> {
    let mut out = vec![(Start::Spec, own_class(spec)?)];
    if starts == 1 {
        return Ok(out);
    }
    let timed = initial_timing(spec);
    let model = model_of(spec)?;
    for planar in shortest_classes(spec, CANDIDATES_PER_START * starts) {
        let z = crate::init::along_class(&timed, &model, &planar);
        let class = signature(spec, &path_of(spec, &z));
        if out.iter().all(|(_, c)| *c != class) {
            out.push((Start::Class(z), class));
            if out.len() == starts {
                break;
            }
        }
    }
    Ok(out)
}

/// Solve a spec from `starts` initial guesses (see the module's doc) and
/// return the winner's plan with every start recorded in `search`.
pub(crate) fn solve_starts(
    spec: &Spec,
    settings: &PlanSettings,
    starts: usize,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    let started = std::time::Instant::now();
    let mut resolved = spec.clone();
    settings.apply(&mut resolved);
    let jobs = plan_starts(&resolved, starts)?;
    // The other starts share the interrupt only: the last iterate a second
    // Ctrl-C saves and IPOPT's log file belong to the first.
    let quiet = PlanSettings {
        last_iterate: None,
        ipopt_log: None,
        print_level: Some(0),
        ..settings.clone()
    };
    // One time limit for the whole multi-start: each start gets what is left.
    let limit = resolved.solver.time_limit;
    let run = |i: usize, progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>| {
        let mut settings = if i == 0 { settings } else { &quiet }.clone();
        if let Some(l) = limit {
            settings.time_limit = Some((l - started.elapsed().as_secs_f64()).max(1e-9));
        }
        match &jobs[i].0 {
            Start::Spec => solve_once(spec, &settings, progress),
            Start::Class(z) => {
                let mut spec = spec.clone();
                spec.solver.max_iter = spec.solver.max_iter.min(CLASS_START_ITERATIONS);
                solve_guess(&spec, &settings, z.clone(), progress)
            }
        }
    };
    let threads = settings
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len());
    let results: Vec<Mutex<Option<Result<Plan, PlanError>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(1);
    let work = || loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        if i >= jobs.len() {
            break;
        }
        let plan = run(i, None);
        *results[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(plan);
    };
    std::thread::scope(|scope| {
        for _ in 1..threads {
            scope.spawn(work);
        }
        // The first start on this thread, with the caller's progress.
        let first = run(0, progress);
        *results[0].lock().unwrap_or_else(|e| e.into_inner()) = Some(first);
        work();
    });
    let results: Vec<Result<Plan, PlanError>> = results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every start ran")
        })
        .collect();
    pick_winner(spec, jobs, results, started.elapsed().as_secs_f64())
}

/// The winner's plan with every start recorded; the first start's error
/// when it never reached a solve (the others' are recorded in their status).
fn pick_winner(
    spec: &Spec,
    jobs: Vec<(Start, Signature)>,
    results: Vec<Result<Plan, PlanError>>,
    wall_seconds: f64,
) -> Result<Plan, PlanError> {
    let mut records = Vec::with_capacity(results.len());
    let mut winner: Option<usize> = None;
    for (i, ((start, class), result)) in jobs.iter().zip(&results).enumerate() {
        let guess = match start {
            Start::Spec => StartGuess::Spec,
            Start::Class(_) => StartGuess::Class,
        };
        records.push(match result {
            Ok(plan) => {
                let path: Vec<(f64, f64)> = plan.states.iter().map(|s| (s[X], s[Y])).collect();
                let better = winner.is_none_or(|w| match &results[w] {
                    Ok(best) => plan.objective < best.objective,
                    Err(_) => true,
                });
                if plan.converged && better {
                    winner = Some(i);
                }
                SearchStart {
                    guess,
                    class: class.clone(),
                    reached_class: signature(spec, &path),
                    status: plan.status.clone(),
                    converged: plan.converged,
                    objective: plan.objective,
                    iterations: plan.iterations,
                    solve_seconds: plan.solve_seconds,
                    path: path.iter().map(|&(x, y)| [x, y]).collect(),
                }
            }
            Err(e) => SearchStart {
                guess,
                class: class.clone(),
                reached_class: String::new(),
                status: wip_ocp::Termination::Other(e.to_string()),
                converged: false,
                objective: f64::NAN,
                iterations: 0,
                solve_seconds: f64::NAN,
                path: Vec::new(),
            },
        });
    }
    let chosen = winner.unwrap_or(0);
    let mut plan = results
        .into_iter()
        .nth(chosen)
        .expect("the chosen start exists")?;
    plan.search = Some(Search {
        starts: records,
        winner,
        wall_seconds,
    });
    Ok(plan)
}
