//! Plans on the Riccati interior point of `wip-ocp` (`"solver": {"backend":
//! "riccati"}`, `wip plan --solver riccati`).
//!
//! The NLP is IPOPT's own (the transcription seen stage-wise through
//! [`crate::stage_map`], the objective scaled as IPOPT's
//! `obj_scaling_factor` scales it, every obstacle row present): the two
//! backends differ only in how they step. The plan's multipliers are the
//! flat NLP's in IPOPT's convention ([`wip_ocp::FlatOcp::flat_multipliers`],
//! unscaled), so a plan of either backend warm-starts either.
//!
//! The budget is the iteration count (`solver.max_iter`); a wall-clock
//! limit (`solver.time_limit`) and an interrupt are checked once per
//! iteration, before its Hessian: the solve then stops at its last
//! accepted iterate.

use crate::error::{PlanError, SpecError};
use crate::plan::{History, Multipliers, Plan, Versions, PLAN_FORMAT};
use crate::solve::{objective_scale, PlanSettings};
use crate::spec::{HessianKind, LinearSolverKind, Spec};
use crate::stagewise::{stage_map, StagewiseNlp};
use crate::transcription::Transcription;
use ipopt::IterationInfo;
use nalgebra::DVector;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use wip_ocp::{
    EvalError, FlatOcp, InteriorPoint, Iterate, Ocp, OcpShape, Settings, StageEval, StageHessian,
    Termination,
};

/// Refuse what only IPOPT can use: raw IPOPT options, another linear
/// solver, the L-BFGS Hessian (from the spec or the command line).
pub(crate) fn check_ipopt_only(spec: &Spec, settings: &PlanSettings) -> Result<(), SpecError> {
    let why = "applies to IPOPT only; the riccati backend (`solver.backend`) takes none";
    // The overrides applied, `solver.options` has lost its linear solver
    // to `solver.linear_solver`: the one as written counts too.
    let written = spec
        .raw
        .solver
        .options
        .keys()
        .find(|k| *k == "linear_solver");
    if let Some(name) = spec.solver.options.keys().next().or(written) {
        return Err(SpecError::field(format!("solver.options.{name}"), why));
    }
    if spec.solver.linear_solver != LinearSolverKind::Builtin || settings.linear_solver.is_some() {
        return Err(SpecError::field(
            "solver.linear_solver",
            format!("(or --linear-solver) {why}"),
        ));
    }
    if spec.hessian != HessianKind::Exact {
        return Err(SpecError::field(
            "hessian",
            "the riccati backend (`solver.backend`) needs the exact Hessian",
        ));
    }
    if settings.ipopt_log.is_some() {
        return Err(SpecError::field("--ipopt-log", why));
    }
    Ok(())
}

/// Why a solve must stop before its next iteration.
struct Stops<'a, 'p> {
    started: Instant,
    limit: Option<Duration>,
    settings: &'a PlanSettings,
    progress: Option<&'p mut dyn FnMut(&IterationInfo) -> bool>,
    timed_out: bool,
    interrupted: bool,
    /// The progress callback asked to stop.
    called_off: bool,
    iterations: usize,
}

/// The planner's OCP with the stops checked at every iteration: a stop
/// fails the Hessian evaluation of the accepted iterate, which ends the
/// solve there.
struct Watched<'a, 'p> {
    ocp: FlatOcp<StagewiseNlp>,
    stops: Stops<'a, 'p>,
    z: Vec<f64>,
}

const STOPPED: &str = "stopped";

/// The first barrier parameter of a warm-started solve.
const WARM_MU: f64 = 1e-6;

impl Ocp for Watched<'_, '_> {
    fn shape(&self) -> &OcpShape {
        self.ocp.shape()
    }
    fn initial_state(&self) -> &[f64] {
        self.ocp.initial_state()
    }
    fn variable_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]) {
        self.ocp.variable_bounds(k, lower, upper)
    }
    fn inequality_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]) {
        self.ocp.inequality_bounds(k, lower, upper)
    }
    fn values(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        self.ocp.values(w, out)
    }
    fn derivatives(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        self.ocp.derivatives(w, out)
    }
    fn hessians(
        &mut self,
        w: &[DVector<f64>],
        sigma: f64,
        y: &Iterate,
        out: &mut [StageHessian],
    ) -> Result<(), EvalError> {
        if !self.iteration(w) {
            return Err(EvalError {
                stage: 0,
                message: STOPPED.into(),
            });
        }
        self.ocp.hessians(w, sigma, y, out)
    }
}

impl Watched<'_, '_> {
    /// An accepted iterate: record it, tell the caller, ask whether to go on.
    fn iteration(&mut self, w: &[DVector<f64>]) -> bool {
        let s = &mut self.stops;
        let iter = s.iterations;
        s.iterations += 1;
        self.ocp.flatten(w, &mut self.z);
        if let Some(last) = &s.settings.last_iterate {
            last.set(iter, &self.z);
        }
        let objective = self.ocp.nlp().nlp.objective_value(&self.z);
        let info = IterationInfo {
            iter,
            objective,
            inf_pr: f64::NAN,
            inf_du: f64::NAN,
            mu: f64::NAN,
            d_norm: f64::NAN,
            alpha_du: f64::NAN,
            alpha_pr: f64::NAN,
            ls_trials: 0,
            restoration: false,
        };
        let go_on = s.progress.as_mut().is_none_or(|p| p(&info));
        s.called_off |= !go_on;
        // After the callback: time it took counts, a flag it saw raised too.
        s.timed_out |= s.limit.is_some_and(|l| s.started.elapsed() > l);
        s.interrupted |= s
            .settings
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst));
        !(s.timed_out || s.interrupted || s.called_off)
    }
}

/// [`crate::solve`] on the Riccati backend, from the transcription `nlp`
/// (its warm multipliers used when present) of `spec` (overrides applied).
pub(crate) fn solve(
    spec: &Spec,
    settings: &PlanSettings,
    nlp: Transcription,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
    (started, limit): (Instant, Option<Duration>),
) -> Result<Plan, PlanError> {
    let x0 = nlp.x0.clone();
    let warm = nlp.warm.clone();
    let scale = objective_scale(nlp.objective_value(&x0)).unwrap_or(1.0);
    let map = stage_map(&nlp);
    let ocp = FlatOcp::new(
        StagewiseNlp {
            nlp,
            objective_scale: scale,
        },
        map,
    )
    .map_err(|e| PlanError::Spec(SpecError::field("solver.backend", e)))?;
    let shape = ocp.shape().clone();
    let mut ip = InteriorPoint::new(
        &shape,
        Settings {
            tol: spec.solver.tol,
            max_iter: spec.solver.max_iter,
            warm_start: warm.is_some(),
            // A warm start is near its optimum: a barrier parameter of 0.1
            // would pull it back into the interior first.
            mu_init: if warm.is_some() {
                WARM_MU
            } else {
                Settings::default().mu_init
            },
            ..Settings::default()
        },
    )
    .map_err(|e| PlanError::Spec(SpecError::field("solver.backend", e)))?;
    let mut it = Iterate::zeros(&shape);
    ocp.unflatten(&x0, &mut it.w);
    if let Some((z_l, z_u, lambda)) = &warm {
        // The plan's multipliers are of the unscaled objective.
        let times = |v: &[f64]| v.iter().map(|x| x * scale).collect::<Vec<_>>();
        ocp.set_multipliers(&times(lambda), &times(z_l), &times(z_u), &mut it);
    }
    let mut watched = Watched {
        z: vec![0.0; x0.len()],
        ocp,
        stops: Stops {
            started,
            limit,
            settings,
            progress,
            timed_out: false,
            interrupted: false,
            called_off: false,
            iterations: 0,
        },
    };
    let solve_started = Instant::now();
    let outcome = ip.solve(&mut watched, &mut it);
    let wall = solve_started.elapsed().as_secs_f64();
    let Watched { ocp, stops, .. } = watched;
    let stopped =
        matches!(&outcome.status, wip_ocp::Status::EvaluationFailed(e) if e.message == STOPPED);
    let status = if stopped {
        crate::solve::stop_reason(
            spec,
            stops.timed_out,
            stops.interrupted,
            Termination::CallbackStop,
        )
    } else {
        Termination::from(outcome.status.clone())
    };
    Ok(plan_of(
        spec,
        &ocp,
        &it,
        status,
        (outcome.iterations, wall, scale),
    ))
}

/// The plan of the iterate `it` the solve ended with.
fn plan_of(
    spec: &Spec,
    ocp: &FlatOcp<StagewiseNlp>,
    it: &Iterate,
    status: Termination,
    (iterations, wall, scale): (usize, f64, f64),
) -> Plan {
    let nlp = &ocp.nlp().nlp;
    let (n, m) = (nlp.n_vars(), nlp.n_constraints());
    let mut z = vec![0.0; n];
    ocp.flatten(&it.w, &mut z);
    let (mut lambda, mut z_l, mut z_u) = (vec![0.0; m], vec![0.0; n], vec![0.0; n]);
    ocp.flat_multipliers(it, &mut lambda, &mut z_l, &mut z_u);
    for v in [&mut lambda, &mut z_l, &mut z_u] {
        v.iter_mut().for_each(|x| *x /= scale);
    }
    let converged = status.is_converged();
    let (states, controls) = nlp.layout.unpack(&z);
    let (_, max_dynamics_residual, max_bound_violation) = crate::solve::violations(nlp, &z);
    let grid = crate::iterate::Grid::of(spec, &z);
    let all_rows = crate::distance::DistanceRows::new(spec);
    let rows_out_of_reach = all_rows.rows().iter().filter(|r| r.out_of_reach).count();
    let dynamics = nlp.n_dynamics_rows();
    Plan {
        format: PLAN_FORMAT.into(),
        message: if converged {
            String::new()
        } else {
            format!("the riccati backend stopped after {iterations} iterations: {status}")
        },
        status,
        converged,
        objective: nlp.objective_value(&z),
        iterations,
        solve_seconds: wall,
        function_seconds: f64::NAN,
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
            dynamics: lambda[..dynamics].to_vec(),
            bound_lower: z_l,
            bound_upper: z_u,
            distance: nlp.distance.expand(&lambda[dynamics..]),
        }),
        search: None,
        screening: (rows_out_of_reach > 0).then(|| wip_format::Screening {
            rows_solved: nlp.distance.n_rows(),
            rows_all: all_rows.n_rows(),
            rounds: 1,
            rows_out_of_reach,
            discs_out_of_reach: spec.discs_out_of_reach.clone(),
        }),
        max_dynamics_residual,
        max_bound_violation,
        spec: Some(spec.raw.clone()),
        history: History::default(),
        options: Vec::new(),
        versions: Versions {
            wip: env!("CARGO_PKG_VERSION").into(),
            ipopt: ipopt::ipopt_version().into(),
        },
    }
}
