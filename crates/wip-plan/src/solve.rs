//! From a validated spec to a plan: initial guess, IPOPT options, the solve,
//! and the plan with its diagnosis.

use crate::diagnose;
use crate::distance::DistanceRows;
use crate::error::PlanError;
use crate::init;
pub use crate::iterate::LastIterate;
use crate::plan::{push_history, History, Multipliers, Plan, Versions, PLAN_FORMAT};
use crate::spec::{Formulation, HessianKind, InitKind, LinearSolverKind, Spec};
use crate::transcription::{Transcription, INF};
use crate::warnings::SpecWarning;
use ipopt::{HessianApproximation, IterationInfo, MuStrategy, Options};
use std::path::Path;
use wip_model::Model;
use wip_ocp::Termination;

/// Overrides of the spec's choices (from the command line).
#[derive(Debug, Clone, Default)]
pub struct PlanSettings {
    /// Model of the dynamics constraints.
    pub model: Option<Formulation>,
    /// Second derivatives.
    pub hessian: Option<HessianKind>,
    /// Initial guess.
    pub init: Option<InitKind>,
    /// IPOPT's print level (0: silent).
    pub print_level: Option<i32>,
    /// Wall-clock limit of the solve (s).
    pub time_limit: Option<f64>,
    /// Linear solver of IPOPT's KKT systems.
    pub linear_solver: Option<LinearSolverKind>,
    /// The solver (`--solver`; overrides the spec's `solver.backend`).
    pub backend: Option<crate::SolverBackend>,
    /// Set from elsewhere (a Ctrl-C handler) to stop the solve. Checked at
    /// every iteration and, with the built-in linear solver, inside the
    /// factorisations too, so that a long horizon stops within milliseconds.
    pub interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Filled with each accepted iterate while the solve runs, for a caller
    /// that must save it without waiting for the solve to end (a second Ctrl-C).
    pub last_iterate: Option<LastIterate>,
    /// Also write IPOPT's own log (print level 5) to this file. IPOPT writes it
    /// directly, not atomically: the command line gives it a temporary file
    /// and renames that with its other outputs. Not recorded in the plan.
    pub ipopt_log: Option<std::path::PathBuf>,
    /// Initial guesses to solve from (the spec's `search.starts`; see [`crate::MAX_STARTS`]).
    pub starts: Option<usize>,
    /// Threads of a multi-start (default: the machine's cores, at most one
    /// per start). The plan does not depend on it.
    pub threads: Option<usize>,
}

/// What a solve is set up with: IPOPT's options and the wall-clock limit,
/// both checked (the limit converted to a `Duration` without overflow).
#[derive(Debug, Clone)]
pub struct SolverSetup {
    /// The IPOPT options.
    pub options: Options,
    /// The wall-clock limit, if any.
    pub time_limit: Option<std::time::Duration>,
}

/// The options and the time limit of a spec's solve; refuses what the spec
/// check refuses (a time limit out of range, refused or malformed options),
/// for specs whose solver settings were changed after validation.
pub fn solver_setup(spec: &Spec, warm: bool, print_level: i32) -> Result<SolverSetup, PlanError> {
    crate::spec::check_solver_options(&spec.solver.options)?;
    let time_limit = match spec.solver.time_limit {
        Some(t) => {
            crate::spec::check_time_limit(t)
                .map_err(|m| crate::SpecError::field("solver.time_limit", m))?;
            Some(std::time::Duration::try_from_secs_f64(t).map_err(|e| {
                crate::SpecError::field(
                    "solver.time_limit",
                    format!("{} s: {e}", wip_format::num::given(t)),
                )
            })?)
        }
        None => None,
    };
    Ok(SolverSetup {
        options: solver_options(spec, warm, print_level)?,
        time_limit,
    })
}

impl PlanSettings {
    /// Apply the overrides to a spec.
    pub fn apply(&self, spec: &mut Spec) {
        if let Some(m) = self.model {
            spec.model = m;
        }
        if let Some(h) = self.hessian {
            spec.hessian = h;
        }
        if let Some(i) = &self.init {
            spec.init = i.clone();
        }
        if let Some(t) = self.time_limit {
            spec.solver.time_limit = Some(t);
        }
        if let Some(b) = self.backend {
            spec.solver.backend = b;
        }
        choose_linear_solver(spec, self.linear_solver);
    }
}

/// The linear solver of one rule, from where it may be named: the command
/// line (`--linear-solver`) wins, then the spec's `solver.options.linear_solver`,
/// then its `solver.linear_solver` (whose default is `builtin`).
/// [`choose_linear_solver`] applies it to a spec; `wip batch` also applies it
/// to a spec's JSON for a job's fingerprint.
pub fn linear_solver_rule(
    command_line: Option<LinearSolverKind>,
    spec_option: Option<LinearSolverKind>,
    spec_field: LinearSolverKind,
) -> LinearSolverKind {
    command_line.or(spec_option).unwrap_or(spec_field)
}

/// Choose the linear solver of a solve by one rule: the command line
/// (`command_line`, `--linear-solver`) wins, then the spec's
/// `solver.options.linear_solver`, then its `solver.linear_solver` (default
/// `builtin`). Leaves the spec naming only the choice (in
/// `solver.linear_solver`; `solver.options.linear_solver` removed) and
/// returns a warning when two of them named different solvers.
pub fn choose_linear_solver(
    spec: &mut Spec,
    command_line: Option<LinearSolverKind>,
) -> Option<SpecWarning> {
    use crate::warnings::SolverSource;
    let option = spec
        .solver
        .options
        .remove("linear_solver")
        .and_then(|v| v.as_str()?.parse::<LinearSolverKind>().ok());
    let field = spec.solver.linear_solver;
    // In order of precedence; the spec's field counts only when it names one.
    let named: Vec<(SolverSource, LinearSolverKind)> = [
        command_line.map(|k| (SolverSource::CommandLine, k)),
        option.map(|k| (SolverSource::SpecOption, k)),
        Some((SolverSource::SpecField, field)),
    ]
    .into_iter()
    .flatten()
    .collect();
    let (source, chosen) = named[0];
    debug_assert_eq!(chosen, linear_solver_rule(command_line, option, field));
    spec.solver.linear_solver = chosen;
    // The field's default (builtin) disagrees with nothing unless written.
    let written_field = spec.raw.solver.linear_solver != LinearSolverKind::Builtin
        || field != LinearSolverKind::Builtin;
    let ignored: Vec<(SolverSource, LinearSolverKind)> = named[1..]
        .iter()
        .copied()
        .filter(|&(s, k)| k != chosen && (s != SolverSource::SpecField || written_field))
        .collect();
    (!ignored.is_empty()).then_some(SpecWarning::LinearSolverDisagrees {
        chosen,
        source,
        ignored,
    })
}

/// Warm-start values: the primal point and, when the plan has all of them,
/// the bound multipliers and the dynamics multipliers mapped to the spec's model.
type WarmStart = (Vec<f64>, Option<(Vec<f64>, Vec<f64>, Vec<f64>)>);

/// The initial point and multipliers from a plan (read from `origin`, for messages).
fn warm_from_plan<S>(
    spec: &Spec,
    model: &Model,
    plan: &wip_format::Plan<S>,
    origin: &Path,
) -> Result<WarmStart, PlanError> {
    let err = |message: String| PlanError::WarmStart {
        path: origin.to_path_buf(),
        message,
    };
    // With a free final time the plan's steps may be any s·h with s in the
    // spec's range (per segment, when the spec times its segments apart);
    // with a fixed one they must be the spec's h.
    let (lo, hi) = spec.time_scale.unwrap_or((1.0, 1.0));
    let fits = |scale: f64| scale >= lo * (1.0 - 1e-12) && scale <= hi * (1.0 + 1e-12);
    let scales: Option<Vec<f64>> = if plan.segments.is_empty() {
        Some(vec![plan.h / spec.h; spec.time_segments.len().max(1)])
    } else {
        let same = plan
            .segments
            .iter()
            .map(|s| s.steps)
            .eq(spec.time_segments.iter().map(|r| r.len()));
        same.then(|| plan.segments.iter().map(|s| s.h / spec.h).collect())
    };
    let scales = scales.filter(|v| v.iter().all(|&s| fits(s)));
    let Some(scales) = scales.filter(|_| plan.n_steps == spec.n_steps) else {
        let steps = match spec.time_scale {
            Some((lo, hi)) if spec.time_segments.len() > 1 => format!(
                "steps of s_j·h with h = {} s and each segment's s_j in [{lo}, {hi}]",
                spec.h
            ),
            Some((lo, hi)) => format!("steps of s·h with h = {} s and s in [{lo}, {hi}]", spec.h),
            None => format!("steps of h = {} s", spec.h),
        };
        let plan_steps = if plan.segments.is_empty() {
            format!("steps of h = {} s", plan.h)
        } else {
            format!("steps in {} segments timed apart", plan.segments.len())
        };
        return Err(err(format!(
            "the plan has N = {} {plan_steps}, the spec N = {} {steps}",
            plan.n_steps, spec.n_steps
        )));
    };
    let layout = spec.layout();
    let mut z = layout.pack(&plan.states, &plan.controls);
    if spec.time_scale.is_some() {
        z.extend(scales.iter().map(|s| s.clamp(lo, hi)));
    }
    let Some(m) = plan.multipliers.as_ref().filter(|m| {
        m.dynamics.len() == layout.n_rows()
            && m.bound_lower.len() == m.bound_upper.len()
            && m.bound_lower.len() >= layout.n_vars()
    }) else {
        return Ok((z, None));
    };
    // A plan of another timing has other time scales' bound multipliers
    // after the states' and controls': start the spec's at zero, or drop them.
    let resized = |v: &[f64]| {
        let mut v = v.to_vec();
        v.resize(z.len(), 0.0);
        v
    };
    // Each step's true length: the plan's segments may be timed apart.
    let steps: Vec<f64> = (0..spec.n_steps).map(|k| plan.step_length(k)).collect();
    let mut lambda = crate::warm::convert_multipliers(
        model,
        &steps,
        &z[..layout.n_vars()],
        &m.dynamics,
        plan.model,
        spec.model,
    )
    .map_err(err)?;
    // The distance rows' multipliers when the plan had the same rows (same
    // obstacles and tolerances), else zero.
    let distance_rows = crate::distance::DistanceRows::new(spec).n_rows();
    let same_poses = plan.waypoints.len() == spec.poses.len()
        && plan.waypoints.iter().zip(&spec.poses).all(|(a, b)| {
            (a.node, a.x, a.y, a.theta, a.tolerance) == (b.node, b.x, b.y, b.theta, b.tolerance)
        });
    let same_rows = plan.obstacles == spec.obstacles && same_poses;
    if m.distance.len() == distance_rows && same_rows {
        lambda.extend_from_slice(&m.distance);
    } else {
        lambda.resize(lambda.len() + distance_rows, 0.0);
    }
    let (z_l, z_u) = (resized(&m.bound_lower), resized(&m.bound_upper));
    Ok((z, Some((z_l, z_u, lambda))))
}

/// Build the NLP of a spec (initial guess included, all its distance rows),
/// without solving it.
pub fn transcribe(spec: &Spec) -> Result<Transcription, PlanError> {
    transcribe_from::<serde_json::Value>(spec, None, None, &|| Ok(()), None)
}

/// How near its disc's edge an obstacle row's point must be, in units of the
/// inflated radius, for a screened solve to include the row (see
/// [`DistanceRows::near`]). On obstacles-5, obstacles-10 and twelve variants
/// of them with the discs moved at random (both models, 28 solves), 1.5
/// never needs a second solve, reaches the same optima as all the rows in
/// 645 iterations against 691, and takes 0.56× their time (1.25: two second
/// solves; 0.75: all of them).
pub const SCREEN_MARGIN: f64 = 1.5;

/// After this many screened solves that each found rows violated, the next
/// solve has all the rows.
const MAX_SCREENED_ROUNDS: usize = 3;

/// A row left out of a screened solve counts as violated when the answer is
/// more than this far inside its disc (m).
const SCREEN_VIOLATION: f64 = 1e-9;

/// What [`objective_scale`] brings the objective at the initial point to.
pub const OBJECTIVE_TARGET: f64 = 5.0;

/// The largest factor [`objective_scale`] scales an objective by.
pub const MAX_OBJECTIVE_SCALE: f64 = 1e4;

/// IPOPT's `obj_scaling_factor` for an objective worth `f0` at the initial
/// point: `OBJECTIVE_TARGET / |f0|` within `[1, MAX_OBJECTIVE_SCALE]`
/// (`None` for a non-finite or zero `f0`: a guess without torques says
/// nothing about the scale). Objectives are only scaled up: the effort of a
/// robot this size is about 1e-3, and unscaled, IPOPT's dual infeasibility
/// meets `tol` while the objective is still far from its optimum, and its
/// adaptive barrier parameter falls to its floor early (IPOPT's own
/// gradient-based scaling only ever scales down). Why the target 5: on 80
/// solves (ten random variants each of obstacles-5, obstacles-10,
/// tolerances and the paper task, both models) it takes about half the
/// iterations of unscaled solves, with no failure, and fewer than 3 or 10.
/// An infeasible problem takes longer to be called so (about twice the
/// iterations on examples/infeasible-tight-torque.json). Used with the
/// exact Hessian only: with L-BFGS the scaling doubles the paper task's
/// iterations.
pub fn objective_scale(f0: f64) -> Option<f64> {
    (f0.is_finite() && f0 != 0.0)
        .then(|| (OBJECTIVE_TARGET / f0.abs()).clamp(1.0, MAX_OBJECTIVE_SCALE))
}

/// The model of a spec's parameters.
pub(crate) fn model_of(spec: &Spec) -> Result<Model, PlanError> {
    Model::new(spec.params)
        .map_err(|e| PlanError::Spec(crate::SpecError::field("params", e.to_string())))
}

/// [`transcribe`], warm-started from `warm` when given, else from `guess`
/// when given (instead of the spec's `init`); `stopped` is asked between the set-up's steps and its error
/// returned. With `screen`, the obstacle rows are those near the initial
/// point within that margin ([`DistanceRows::near`]) and those with a
/// multiplier in the warm start; else all of them.
pub(crate) fn transcribe_from<S>(
    spec: &Spec,
    warm: Option<&wip_format::Plan<S>>,
    guess: Option<Vec<f64>>,
    stopped: &dyn Fn() -> Result<(), PlanError>,
    screen: Option<f64>,
) -> Result<Transcription, PlanError> {
    let model = model_of(spec)?;
    let (x0, warm) = match (warm, &spec.init) {
        (Some(plan), _) => warm_from_plan(spec, &model, plan, Path::new(IN_MEMORY))?,
        (None, _) if guess.is_some() => (guess.unwrap_or_default(), None),
        (None, InitKind::Interpolate) => (init::interpolate(&initial_timing(spec)), None),
        (None, InitKind::Consistent) => (init::consistent(&initial_timing(spec), &model), None),
        (None, InitKind::Plan(path)) => {
            warm_from_plan(spec, &model, &wip_format::read_plan_any_steps(path)?, path)?
        }
    };
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        let v = spec.layout().variable(i);
        return Err(PlanError::InitialGuess(format!(
            "{} at node {} is not finite",
            v.name(),
            v.node()
        )));
    }
    stopped()?;
    let dynamics_rows = spec.layout().n_rows();
    let distance = match screen {
        Some(margin) => {
            // A row with a multiplier in the warm start was active there.
            let active: Vec<bool> = warm
                .as_ref()
                .map(|(_, _, l)| l[dynamics_rows..].iter().map(|v| *v != 0.0).collect())
                .unwrap_or_default();
            DistanceRows::near(spec, &x0, margin, &active)
        }
        None => DistanceRows::needed(spec),
    };
    let warm = warm.map(|(z_l, z_u, mut lambda)| {
        let rows = distance.restrict(&lambda[dynamics_rows..]);
        lambda.truncate(dynamics_rows);
        lambda.extend(rows);
        (z_l, z_u, lambda)
    });
    let Some(mut nlp) =
        Transcription::new_stoppable(spec, &model, x0, distance, &|| stopped().is_err())
    else {
        // Asked to stop (the flag cannot be cleared: say it was an interrupt if it was).
        return Err(stopped().err().unwrap_or(PlanError::Stopped {
            reason: Termination::Interrupted,
            interrupted: true,
            seconds: f64::NAN,
        }));
    };
    // Start inside the bounds: IPOPT would move the point anyway, and a guess
    // outside them is a sign of trouble worth fixing here.
    nlp.clamp_start();
    nlp.warm = warm;
    Ok(nlp)
}

/// The spec whose fixed timing a guess is built for: the spec itself, or
/// with a free final time, its step stretched by the time scale the solve
/// starts from (1 when the range allows it).
pub(crate) fn initial_timing(spec: &Spec) -> std::borrow::Cow<'_, Spec> {
    match spec.time_scale {
        Some((lo, hi)) if !(lo..=hi).contains(&1.0) => {
            let mut s = spec.clone();
            s.h *= 1.0_f64.clamp(lo, hi);
            std::borrow::Cow::Owned(s)
        }
        _ => std::borrow::Cow::Borrowed(spec),
    }
}

/// What a plan warm-started from memory records as its initial guess.
pub const IN_MEMORY: &str = "(in memory)";

/// IPOPT options for a spec.
pub fn solver_options(spec: &Spec, warm: bool, print_level: i32) -> Result<Options, PlanError> {
    let mut o = Options::new()
        .tol(spec.solver.tol)
        .max_iter(spec.solver.max_iter)
        .print_level(print_level)
        .linear_solver(spec.solver.linear_solver.ipopt())
        .hessian_approximation(match spec.hessian {
            HessianKind::Exact => HessianApproximation::Exact,
            HessianKind::Lbfgs => HessianApproximation::LimitedMemory,
        })
        // Adaptive μ: on the paper task 11 iterations and 16 factorisations
        // with either model, against 14 / 17 iterations and 22 / 27
        // factorisations (explicit / implicit) with IPOPT's default monotone
        // strategy, whose extra inertia corrections cost more time than the
        // adaptive oracle's second solve per iteration.
        .mu_strategy(MuStrategy::Adaptive)
        // IPOPT relaxes bounds by 1e-8 relative and projects its answer back
        // onto them at the end, which breaks the dynamics of a plan whose rate
        // bound is active (v_max = 50 rad/s: residuals of 1.5e-6 instead of
        // 2e-11 on examples/min-time.json). Unrelaxed bounds keep plans exact;
        // the paper task takes the same 11 iterations either way.
        .raw("bound_relax_factor", 0.0)
        // IPOPT's first Hessian perturbation for a matrix of wrong inertia
        // is 1e-4, and on every example spec that needed one (both models,
        // 16 solves) it failed and 1e-2 (100× more) succeeded: starting at
        // 1e-2 saves that factorisation (654 → 642 in all; the paper task
        // 17 → 16, obstacles-5 27 → 26 and 31 → 30) with the same
        // iterations and optima. 1e-3 changed iterations (paper task 13,
        // tolerances 32) and one optimum (slalom, implicit model).
        .raw("first_hessian_perturbation", 1e-2)
        .raw("nlp_lower_bound_inf", -INF)
        .raw("nlp_upper_bound_inf", INF);
    if warm {
        o = o.warm_start(true);
    }
    for (name, value) in &spec.solver.options {
        let value = crate::ipopt_options::option_value(name, value).map_err(|m| {
            PlanError::Spec(crate::SpecError::field(format!("solver.options.{name}"), m))
        })?;
        o = o.raw(name.as_str(), value);
    }
    Ok(o)
}

/// Solve a spec. Returns the plan whether or not IPOPT converged (see
/// [`Plan::converged`]); errors are for problems that never reached a solve.
/// `progress` sees every iteration and stops the solve by returning false.
pub fn solve(
    spec: &Spec,
    settings: &PlanSettings,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    if spec.solver.cross_model
        && !matches!(
            settings.init.as_ref().unwrap_or(&spec.init),
            InitKind::Plan(_)
        )
    {
        return crate::cross::solve_cross_model(spec, settings, progress);
    }
    let starts = crate::multistart::starts_of(spec, settings)?;
    if starts > 1 {
        return crate::multistart::solve_starts(spec, settings, starts, progress);
    }
    solve_impl::<serde_json::Value>(spec, settings, None, None, progress)
}

/// [`solve`] from the initial point `guess` (the NLP's variables), whatever
/// the spec's `init` says: one start of a multi-start.
pub(crate) fn solve_guess(
    spec: &Spec,
    settings: &PlanSettings,
    guess: Vec<f64>,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    solve_impl::<serde_json::Value>(spec, settings, None, Some(guess), progress)
}

/// One start's plain solve of a spec (its own `init`), never a multi-start.
pub(crate) fn solve_once(
    spec: &Spec,
    settings: &PlanSettings,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    solve_impl::<serde_json::Value>(spec, settings, None, None, progress)
}

/// [`solve`] warm-started from a plan in memory (its states, controls and, when
/// complete, multipliers; another model's multipliers are mapped), whatever
/// the spec's `init` says. The plan records `init` as `plan:(in memory)`.
pub fn solve_from<S>(
    spec: &Spec,
    settings: &PlanSettings,
    warm: &wip_format::Plan<S>,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    solve_impl(spec, settings, Some(warm), None, progress)
}

fn solve_impl<S>(
    spec: &Spec,
    settings: &PlanSettings,
    warm: Option<&wip_format::Plan<S>>,
    guess: Option<Vec<f64>>,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    // The wall-clock limit covers the set-up too: the initial guess, the
    // transcription and IPOPT's own set-up before iteration 0.
    let started = std::time::Instant::now();
    let mut spec = spec.clone();
    settings.apply(&mut spec);
    if warm.is_some() {
        spec.init = InitKind::Plan(IN_MEMORY.into());
    }
    let limit = solver_setup(&spec, false, 0)?.time_limit;
    let stop = StopCheck::new(started, limit, settings.interrupt.as_deref());
    stop.before_start(&spec)?;
    crate::memory::check_memory(&spec)?;
    if spec.solver.backend == crate::SolverBackend::Riccati {
        crate::riccati_plan::check_ipopt_only(&spec, settings).map_err(PlanError::Spec)?;
        let nlp = transcribe_from(&spec, warm, guess, &|| stop.before_start(&spec), None)?;
        stop.before_start(&spec)?;
        return crate::riccati_plan::solve(&spec, settings, nlp, progress, (started, limit));
    }
    let screen =
        (spec.solver.screen_obstacles && !spec.obstacles.is_empty()).then_some(SCREEN_MARGIN);
    let mut nlp = transcribe_from(&spec, warm, guess, &|| stop.before_start(&spec), screen)?;
    stop.before_start(&spec)?;
    let options = ipopt_options(&spec, settings, &nlp)?;
    // The first solve's options are the plan's: a screened solve repeats
    // from them deterministically.
    let recorded = recorded_options(&options);
    let last_iterate = settings.last_iterate.clone();
    let watch = Watch {
        history: History::default(),
        progress,
        evaluated: last_iterate
            .as_ref()
            .map(|_| std::sync::Arc::new(std::sync::Mutex::new(Vec::new()))),
        last_iterate,
        iterations_before: 0,
        stop: &stop,
    };
    let all_rows = DistanceRows::new(&spec);
    let solved = solve_screened(&spec, &mut nlp, &options, screen, &all_rows, watch)?;
    if solved.solution.status == ipopt::SolveStatus::InvalidOption
        && solved.solution.iterations == 0
    {
        // IPOPT took an option's value but could not use it (a linear solver
        // that is not installed): bad input, not a failed solve.
        return Err(PlanError::Spec(crate::SpecError::field(
            "solver",
            invalid_option_message(&options),
        )));
    }
    Ok(plan_of(
        &spec,
        &nlp,
        solved,
        recorded,
        &all_rows,
        screen.is_some(),
        &stop,
    ))
}

/// IPOPT's options for a solve of `nlp`: the spec's and the settings', IPOPT's
/// own log file, and the objective's scaling unless the spec sets one.
fn ipopt_options(
    spec: &Spec,
    settings: &PlanSettings,
    nlp: &Transcription,
) -> Result<Options, PlanError> {
    let mut options =
        solver_setup(spec, nlp.warm.is_some(), settings.print_level.unwrap_or(0))?.options;
    if let Some(log) = &settings.ipopt_log {
        options = options.output_file(log);
    }
    // With L-BFGS the scaling costs iterations for accuracy (paper task:
    // 148 iterations to 2.53245400e-3 against 74 to 2.53245546e-3).
    if spec.hessian == HessianKind::Exact && !spec.solver.options.contains_key("obj_scaling_factor")
    {
        if let Some(scale) = objective_scale(nlp.objective_value(&nlp.x0)) {
            options = options.raw("obj_scaling_factor", scale);
        }
    }
    Ok(options)
}

/// The wall-clock limit and the interrupt flag of one solve, and whether
/// either has stopped it. The limit is checked at every iteration, around the
/// caller's progress callback, and inside the built-in solver's analysis and
/// factorisations.
struct StopCheck<'a> {
    started: std::time::Instant,
    limit: Option<std::time::Duration>,
    interrupt: Option<&'a std::sync::atomic::AtomicBool>,
    timed_out: std::cell::Cell<bool>,
    interrupted: std::cell::Cell<bool>,
}

impl<'a> StopCheck<'a> {
    fn new(
        started: std::time::Instant,
        limit: Option<std::time::Duration>,
        interrupt: Option<&'a std::sync::atomic::AtomicBool>,
    ) -> Self {
        Self {
            started,
            limit,
            interrupt,
            timed_out: std::cell::Cell::new(false),
            interrupted: std::cell::Cell::new(false),
        }
    }

    fn interrupt_raised(&self) -> bool {
        self.interrupt
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }

    fn past_limit(&self) -> bool {
        self.limit.is_some_and(|l| self.started.elapsed() > l)
    }

    /// The error of a solve stopped (by the limit or an interrupt) before
    /// IPOPT started; does not record the stop.
    fn before_start(&self, spec: &Spec) -> Result<(), PlanError> {
        let interrupted = self.interrupt_raised();
        let timed_out = self.past_limit();
        if timed_out || interrupted {
            return Err(PlanError::Stopped {
                reason: stop_reason(spec, timed_out, interrupted, Termination::CallbackStop),
                interrupted: interrupted && !timed_out,
                seconds: self.started.elapsed().as_secs_f64(),
            });
        }
        Ok(())
    }

    /// Whether the limit has passed, recorded.
    fn over_time(&self) -> bool {
        let over = self.past_limit();
        self.timed_out.set(self.timed_out.get() || over);
        over
    }

    /// Whether the interrupt flag is raised, recorded.
    fn asked_to_stop(&self) -> bool {
        let stop = self.interrupt_raised();
        self.interrupted.set(self.interrupted.get() || stop);
        stop
    }

    /// Whether the solve must stop now (the limit first), recorded.
    fn stop_now(&self) -> bool {
        self.over_time() || self.asked_to_stop()
    }
}

/// What IPOPT's intermediate callback does at every iteration of every
/// screened round: the history, the last iterate, the stop checks and the
/// caller's progress callback.
struct Watch<'a, 'p> {
    history: History,
    progress: Option<&'p mut dyn FnMut(&IterationInfo) -> bool>,
    last_iterate: Option<LastIterate>,
    /// The point of the last evaluation, shared with the transcription.
    evaluated: Option<std::sync::Arc<std::sync::Mutex<Vec<f64>>>>,
    /// Iterations of earlier screened solves, so that the history counts on.
    iterations_before: usize,
    stop: &'a StopCheck<'a>,
}

impl Watch<'_, '_> {
    /// One iteration: false stops the solve.
    fn iteration(&mut self, info: &IterationInfo) -> bool {
        let info = IterationInfo {
            iter: info.iter + self.iterations_before,
            ..*info
        };
        push_history(&mut self.history, &info);
        if let (Some(last), Some(Ok(z))) = (
            &self.last_iterate,
            self.evaluated.as_ref().map(|e| e.lock()),
        ) {
            if !z.is_empty() {
                last.set(info.iter, &z);
            }
        }
        if self.stop.stop_now() {
            return false;
        }
        self.progress.as_mut().is_none_or(|p| p(&info))
    }
}

/// The outcome of the solve rounds: the last round's solution and what the
/// rounds add up to.
struct Solved {
    solution: ipopt::Solution,
    /// A callback's panic that ended the last round.
    panic_message: Option<String>,
    /// Distance rows the last round left unsatisfied (a screened solve
    /// stopped between rounds).
    rows_missed: usize,
    rounds: usize,
    iterations: usize,
    wall_seconds: f64,
    function_seconds: f64,
    history: History,
}

/// Solve `nlp` with IPOPT; with `screen`, again with the violated distance
/// rows added until the answer satisfies every row of `all_rows` (or the
/// solve fails or stops). `nlp` ends as the last round's transcription.
fn solve_screened(
    spec: &Spec,
    nlp: &mut Transcription,
    options: &Options,
    screen: Option<f64>,
    all_rows: &DistanceRows,
    mut watch: Watch<'_, '_>,
) -> Result<Solved, PlanError> {
    // Inside the built-in solver's factorisations too: one iteration of a
    // long horizon takes seconds.
    let stop = watch.stop;
    let stop_now = || stop.stop_now();
    let start = RoundStart {
        x0: nlp.x0.clone(),
        warm: nlp.warm.clone(),
        distance: nlp.distance.clone(),
    };
    let (mut wall, mut function, mut rounds) = (0.0, 0.0, 0);
    let (solution, panic_message, rows_missed) = loop {
        nlp.last_point = watch.evaluated.clone();
        let outcome = ipopt::interruptible(&stop_now, || {
            ipopt::solve(
                &mut *nlp,
                options,
                Some(&mut |info: &IterationInfo| watch.iteration(info)),
            )
        });
        rounds += 1;
        let (solution, panic_message) = match outcome {
            Ok(s) => (s, None),
            Err(ipopt::SolveError::CallbackPanicked {
                callback,
                message,
                solution,
            }) => (
                *solution,
                Some(format!(
                    "internal error: callback {callback} panicked: {message}"
                )),
            ),
            Err(e) => return Err(solver_error(spec, e)),
        };
        wall += solution.wall_time.as_secs_f64();
        function += solution.function_time.as_secs_f64();
        watch.iterations_before += solution.iterations;
        let solved = solution.status.is_success() && panic_message.is_none();
        if screen.is_none() || !solved {
            break (solution, panic_message, 0);
        }
        // The rows the solve had hold to IPOPT's tolerance; check the others.
        let had = nlp.distance.membership();
        let missed = (0..all_rows.n_rows())
            .filter(|&r| !had[r] && all_rows.distance(&solution.x, r) < -SCREEN_VIOLATION)
            .count();
        if missed == 0 {
            break (solution, panic_message, 0);
        }
        // Again with the rows it had and those near its answer (all rows
        // once the rounds run out).
        let keep = if rounds >= MAX_SCREENED_ROUNDS {
            vec![true; all_rows.n_rows()]
        } else {
            had
        };
        let Some(next) = next_round(spec, nlp, &start, &solution.x, &keep, &stop_now)? else {
            break (solution, panic_message, missed);
        };
        *nlp = next;
    };
    Ok(Solved {
        solution,
        panic_message,
        rows_missed,
        rounds,
        iterations: watch.iterations_before,
        wall_seconds: wall,
        function_seconds: function,
        history: watch.history,
    })
}

/// Where every screened round starts: the first round's initial point, warm
/// start and distance rows.
struct RoundStart {
    x0: Vec<f64>,
    warm: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    distance: DistanceRows,
}

/// The next screened round's transcription: again from the same `start`
/// (initial point, warm start, distance rows), with the rows `keep` and those
/// near the answer `x`, the warm start's multipliers mapped to those rows.
/// The answer lies inside a disc, a poor point to start from (from there the
/// explicit model took 254 iterations to a worse optimum on a path the
/// waypoint pulls through a disc). `None` when stopped while transcribing.
fn next_round(
    spec: &Spec,
    nlp: &Transcription,
    start: &RoundStart,
    x: &[f64],
    keep: &[bool],
    stop_now: &dyn Fn() -> bool,
) -> Result<Option<Transcription>, PlanError> {
    let distance = DistanceRows::near(spec, x, SCREEN_MARGIN, keep);
    let RoundStart {
        x0,
        warm,
        distance: first_rows,
    } = start;
    let m = nlp.n_dynamics_rows();
    let warm = warm.as_ref().map(|(z_l, z_u, l)| {
        let mut lambda = l[..m].to_vec();
        lambda.extend(distance.restrict(&first_rows.expand(&l[m..])));
        (z_l.clone(), z_u.clone(), lambda)
    });
    let model = model_of(spec)?;
    let Some(mut next) = Transcription::new_stoppable(spec, &model, x0.clone(), distance, stop_now)
    else {
        return Ok(None);
    };
    next.warm = warm;
    Ok(Some(next))
}

/// The plan of the solve rounds `solved` of `nlp` (its last transcription),
/// with the diagnosis when it did not converge.
fn plan_of(
    spec: &Spec,
    nlp: &Transcription,
    solved: Solved,
    options: Vec<(String, String)>,
    all_rows: &DistanceRows,
    screened: bool,
    stop: &StopCheck<'_>,
) -> Plan {
    let (timed_out, interrupted) = (stop.timed_out.get(), stop.interrupted.get());
    let Solved {
        solution,
        panic_message,
        rows_missed,
        rounds,
        iterations,
        wall_seconds,
        function_seconds,
        history,
    } = solved;
    let rows_out_of_reach = all_rows.rows().iter().filter(|r| r.out_of_reach).count();
    // A screened solve stopped between its rounds has rows it did not satisfy.
    let converged = solution.status.is_success() && panic_message.is_none() && rows_missed == 0;
    let z = &solution.x;
    let (states, controls) = nlp.layout.unpack(z);
    let (residuals, max_dynamics_residual, max_bound_violation) = violations(nlp, z);
    // The true step: `s·h` with a free final time.
    let grid = crate::iterate::Grid::of(spec, z);
    let mut plan = Plan {
        format: PLAN_FORMAT.into(),
        status: if converged {
            crate::termination::ipopt_termination(solution.status)
        } else if let (Some(p), false) = (&panic_message, timed_out || interrupted) {
            Termination::SolverFailed(p.clone())
        } else {
            stop_reason(
                spec,
                timed_out,
                interrupted,
                crate::termination::ipopt_termination(solution.status),
            )
        },
        converged,
        message: String::new(),
        objective: nlp.objective_value(z),
        iterations,
        solve_seconds: wall_seconds,
        function_seconds,
        model: spec.model,
        hessian: Some(spec.hessian),
        init: Some(spec.init.clone()),
        h: grid.h,
        time_scale: grid.time_scale,
        n_steps: spec.n_steps,
        params: spec.params,
        bounds: spec.bounds,
        waypoints: grid.waypoints(spec),
        t: grid.t,
        segments: grid.segments,
        states,
        controls,
        obstacles: spec.obstacles.clone(),
        robot_radius: (!spec.obstacles.is_empty()).then_some(spec.robot_radius),
        multipliers: Some(Multipliers {
            dynamics: solution.lambda[..nlp.n_dynamics_rows()].to_vec(),
            bound_lower: solution.z_l.clone(),
            bound_upper: solution.z_u.clone(),
            distance: nlp
                .distance
                .expand(&solution.lambda[nlp.n_dynamics_rows()..]),
        }),
        screening: (screened || rows_out_of_reach > 0).then(|| wip_format::Screening {
            rows_solved: nlp.distance.n_rows(),
            rows_all: all_rows.n_rows(),
            rounds,
            rows_out_of_reach,
            discs_out_of_reach: spec.discs_out_of_reach.clone(),
        }),
        search: None,
        max_dynamics_residual,
        max_bound_violation,
        spec: Some(spec.raw.clone()),
        history,
        options,
        versions: Versions {
            wip: env!("CARGO_PKG_VERSION").into(),
            ipopt: ipopt::ipopt_version().into(),
        },
    };
    if !converged {
        let mut msg = diagnose::explain(spec, nlp, &plan, &residuals, &solution);
        if let Some(p) = panic_message {
            msg = format!("{p}\n{msg}");
        }
        plan.message = msg;
    }
    plan
}

/// The message of a solve IPOPT refused to start with `options` (status
/// `Invalid_Option`): IPOPT says why on its console, which it prints only
/// at a print level above 0.
fn invalid_option_message(options: &Options) -> String {
    let print_level = options
        .ipopt_options()
        .into_iter()
        .rev()
        .find(|(name, _)| name == "print_level")
        .map_or(0, |(_, v)| match v {
            ipopt::OptionValue::Int(l) => l,
            _ => 0,
        });
    let why = if print_level > 0 {
        "its own message is above"
    } else {
        "IPOPT says why with `--print-level 1` or more"
    };
    format!(
        "IPOPT took the options but could not start with them (status Invalid_Option; \
         {why}): check `solver.options`"
    )
}

/// Why a solve stopped: the time limit, an interrupt, or `status`.
pub(crate) fn stop_reason(
    spec: &Spec,
    timed_out: bool,
    interrupted: bool,
    status: Termination,
) -> Termination {
    if timed_out {
        Termination::TimeLimit {
            seconds: spec.solver.time_limit.unwrap_or_default(),
        }
    } else if interrupted {
        Termination::Interrupted
    } else {
        status
    }
}

/// The options recorded in the plan: as IPOPT got them, except the linear
/// solver by its user-facing name ("builtin" reaches IPOPT as its "pardiso" interface).
fn recorded_options(options: &Options) -> Vec<(String, String)> {
    options
        .ipopt_options()
        .into_iter()
        .map(|(k, v)| match k.as_str() {
            "linear_solver" => (k, options.linear_solver_choice().name().to_string()),
            _ => (k, v.to_string()),
        })
        .collect()
}

/// An error of the solver, naming the spec's field when an invalid option came from the spec.
fn solver_error(spec: &Spec, e: ipopt::SolveError) -> PlanError {
    match &e {
        ipopt::SolveError::OutOfMemory { what } => PlanError::OutOfMemory { what: what.clone() },
        ipopt::SolveError::InvalidOption { name, .. } if spec.solver.options.contains_key(name) => {
            PlanError::Spec(crate::SpecError::field(
                format!("solver.options.{name}"),
                e.to_string(),
            ))
        }
        _ => PlanError::Solver(e),
    }
}

/// The unscaled dynamics residuals at `z`, the largest (NaN if any is) and the
/// largest violation of a variable bound.
pub(crate) fn violations(nlp: &Transcription, z: &[f64]) -> (Vec<f64>, f64, f64) {
    let residuals = nlp
        .raw_residuals(z)
        .unwrap_or_else(|_| vec![f64::NAN; nlp.n_dynamics_rows()]);
    let max_dynamics_residual =
        residuals.iter().fold(
            0.0f64,
            |m, r| if r.is_nan() { f64::NAN } else { m.max(r.abs()) },
        );
    let max_bound_violation = z
        .iter()
        .zip(nlp.x_l.iter().zip(&nlp.x_u))
        .map(|(v, (l, u))| (l - v).max(v - u).max(0.0))
        .fold(0.0, f64::max);
    (residuals, max_dynamics_residual, max_bound_violation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_option_message_points_above_only_when_ipopt_printed_there() {
        let silent = invalid_option_message(&Options::new());
        assert!(!silent.contains("above"), "{silent}");
        assert!(silent.contains("--print-level"), "{silent}");
        let loud = invalid_option_message(&Options::new().raw("print_level", 5));
        assert!(loud.contains("its own message is above"), "{loud}");
    }
}
