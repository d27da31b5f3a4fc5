//! The receding-horizon problem of nonlinear MPC, on the planner's own NLP.
//!
//! [`Horizon`] is the transcription of [`crate::Transcription`] (the same
//! batch model of `wip-model`, either formulation, the same exact first and
//! second derivatives, the same obstacle rows) with three changes, all made
//! through the transcription's public bounds and its tracking hook:
//!
//! - the start is fixed to the measured state (no waypoint, no pinned goal);
//! - the objective is a weighted tracking cost instead of (19):
//!   `Σ_{j=1..N} h/2 |x_j − r_j|²_Q + Σ_{j<N} h/2 |u_j − u*_j|²_R + ½ |x_N − r_N|²_{Q_N}`,
//!   with the reference `(r, u*)` given at every solve (the caller holds the
//!   plan's goal after the plan's end);
//! - the plan's bounds (`τ`, `|α|`, the rates) are hard bounds at every node
//!   (a measured tilt or rate beyond its bound widens that bound to the
//!   measurement, so that the problem stays feasible).
//!
//! A control period may span several model steps ([`HorizonSpec::substeps`]):
//! the NLP then has `N · substeps` steps of `h / substeps`, and linear hold
//! rows (`τ_k = τ_{k−1}` inside a period, the transcription's last rows)
//! keep one torque per period, so that the horizon predicts with the step
//! of a plant that is integrated finer than it is controlled.
//!
//! A horizon may be fine where it starts and coarse after
//! ([`HorizonSpec::coarse_tail`]): its first control periods at `substeps`
//! model steps each, then one model step per `stride` periods, the coarse
//! steps ending at whole multiples of `stride` periods counted from the
//! loop's start (the plan's nodes when `stride` is the control periods per
//! plan step), so that most nodes of one solve are nodes of the next. A
//! variable bridge step (1 to `stride` periods) joins the two parts; the
//! number of model steps never changes, only their lengths
//! ([`Horizon::set_start_period`]). At 100 Hz a 1 s horizon with 0.1 s
//! fine is then 29 model steps instead of 100.
//!
//! Every solve after the first is warm-started, primal and dual, from the
//! previous solution shifted by one step (the new last node is the explicit
//! model's step from the old one with the last torque held), so that a solve
//! from a measurement close to the prediction takes one to three iterations.
//! A solve stops at its budget and says so; what to do then is the caller's
//! (the tracker falls back). The budget is a number of iterations, so a
//! solve's result depends on its inputs only, not on the machine or its
//! load; a wall-clock limit ([`StepBudget::seconds`]) is a real-time setting
//! a caller asks for, read from the horizon's [`BudgetClock`].
//!
//! ```
//! use wip_plan::{Bounds, Formulation, Horizon, HorizonSpec, StepBudget};
//! let spec = HorizonSpec::new(wip_model::Params::default(), 0.05, 20);
//! let mut mpc = Horizon::new(spec).unwrap();
//! // Hold the origin from a state tilted by 0.05 rad.
//! let mut x0 = [0.0; 9];
//! x0[3] = 0.05;
//! let rest = vec![[0.0; 9]; 21];
//! let first = mpc.solve(&x0, &rest, &vec![[0.0; 2]; 20], StepBudget::default());
//! assert!(first.converged, "{}", first.status);
//! // The next solve, from the predicted state, is warm and takes few iterations.
//! let next = mpc.solve(&first.states[1], &rest, &vec![[0.0; 2]; 20], StepBudget::default());
//! assert!(next.converged && next.warm && next.iterations <= 3, "{next:?}");
//! ```

use crate::error::{PlanError, SpecError};
use crate::spec::{Bounds, Formulation, LinearSolverKind, Obstacle, Spec};
use crate::transcription::{Transcription, INF};

mod riccati;
use ipopt::{IterationInfo, MuStrategy, Options};
pub use riccati::HorizonSolver;
use std::sync::Arc;
use std::time::Instant;
use wip_model::layout::Layout;
use wip_model::state::{Control, State, ALPHA, NU, NX, VALPHA, VPHI1, VPHI2};
use wip_model::{Model, Params};

/// The tracking objective `Σ w_i/2 (z_i − r_i)²` over the weighted variables.
#[derive(Debug, Clone)]
pub(crate) struct Tracking {
    /// Variable index of each term.
    vars: Vec<usize>,
    /// Its weight.
    weights: Vec<f64>,
    /// Its target.
    target: Vec<f64>,
    /// Its position in the merged Hessian.
    hess: Vec<usize>,
}

impl Tracking {
    pub(crate) fn value(&self, z: &[f64]) -> f64 {
        let mut s = 0.0;
        for ((&i, w), r) in self.vars.iter().zip(&self.weights).zip(&self.target) {
            let d = z[i] - r;
            s += w * d * d;
        }
        0.5 * s
    }

    pub(crate) fn gradient(&self, z: &[f64], grad: &mut [f64]) {
        for ((&i, w), r) in self.vars.iter().zip(&self.weights).zip(&self.target) {
            grad[i] += w * (z[i] - r);
        }
    }

    pub(crate) fn add_hessian(&self, obj_factor: f64, vals: &mut [f64]) {
        for (&p, w) in self.hess.iter().zip(&self.weights) {
            vals[p] += obj_factor * w;
        }
    }
}

/// The coarse part of a horizon ([`HorizonSpec::coarse_tail`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoarseTail {
    /// Control periods at the start of the horizon at `substeps` model
    /// steps each (at least 1, fewer than the horizon's periods).
    pub fine_periods: usize,
    /// Control periods per model step after them (at least 1). The coarse
    /// steps end at whole multiples of it counted from the loop's start.
    pub stride: usize,
}

/// What a horizon problem is made of: the robot, the step and length, the
/// model, the plan's bounds and obstacles, the weights and the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonSpec {
    /// The robot of the model (the plan's).
    pub params: Params,
    /// Step of the horizon (s): the control period.
    pub h: f64,
    /// Number of steps N of the horizon (control periods).
    pub n_steps: usize,
    /// Model steps per control period (≥ 1), each torque held over them:
    /// the horizon predicts with steps of `h / substeps`, as a plant that
    /// steps finer than it is controlled moves. One coarse variational step
    /// is a poor prediction of several fine ones: from rest, a step of
    /// 0.05 s under a torque changes only the velocities, five of 0.01 s
    /// also tilt the body by 0.1 rad. Default 1.
    pub substeps: usize,
    /// Fine where it starts, coarse after (`None`: every period at
    /// `substeps` model steps). The horizon then covers at least `n_steps`
    /// periods and at most `stride` more.
    pub coarse_tail: Option<CoarseTail>,
    /// Model of the dynamics rows.
    pub model: Formulation,
    /// Hard bounds at every node.
    pub bounds: Bounds,
    /// The bound on each wheel rate `|vφ1|, |vφ2|` (rad/s) where it differs
    /// from `bounds.v_max` (a motor's speed limit; the tilt rate keeps
    /// `bounds.v_max`); `None`: `bounds.v_max`.
    pub wheel_rate_max: Option<f64>,
    /// Discs the robot keeps out of (the plan's), at every node and midpoint.
    pub obstacles: Vec<Obstacle>,
    /// Footprint radius of the clearance (m; default `dw + rw`).
    pub robot_radius: Option<f64>,
    /// State weights per second, `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]`.
    pub q: [f64; NX],
    /// Torque weights per second.
    pub r: [f64; NU],
    /// Terminal state weights (on node N, on top of `q`).
    pub q_terminal: [f64; NX],
    /// Arrival weights: on the states of the one node that
    /// [`Horizon::set_arrival`] names (the reference's end, say, so that the
    /// robot arrives on time), on top of `q`; none by default.
    pub q_arrival: [f64; NX],
    /// Linear solver of IPOPT's KKT systems.
    pub linear_solver: LinearSolverKind,
    /// IPOPT's `tol`.
    pub tol: f64,
    /// IPOPT's `mu_init` of the warm-started solves.
    pub mu_init: f64,
    /// The solver of every solve.
    pub solver: HorizonSolver,
}

impl HorizonSpec {
    /// `n_steps` steps of `h` for `params`, explicit model, the paper's
    /// bounds, no obstacle, unit weights, the built-in linear solver.
    pub fn new(params: Params, h: f64, n_steps: usize) -> HorizonSpec {
        HorizonSpec {
            params,
            h,
            n_steps,
            substeps: 1,
            coarse_tail: None,
            model: Formulation::Explicit,
            bounds: Bounds::default(),
            wheel_rate_max: None,
            obstacles: Vec::new(),
            robot_radius: None,
            q: [1.0; NX],
            r: [1.0; NU],
            q_terminal: [1.0; NX],
            q_arrival: [0.0; NX],
            linear_solver: LinearSolverKind::Builtin,
            tol: 1e-8,
            mu_init: 1e-6,
            solver: HorizonSolver::Ipopt,
        }
    }

    /// The number of model steps of the horizon NLP: `n_steps · substeps`,
    /// or with a coarse tail the fine part's, the bridge and the coarse
    /// steps (the same at every start period).
    pub fn model_steps(&self) -> usize {
        let (n, m) = (self.n_steps, self.substeps);
        match self.coarse_tail {
            Some(CoarseTail {
                fine_periods: f,
                stride: c,
            }) if f < n && c > 0 => f
                .saturating_mul(m)
                .saturating_add(1 + (n - f - 1).div_ceil(c)),
            _ => n.saturating_mul(m),
        }
    }

    fn check(&self) -> Result<(), SpecError> {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(SpecError::field("h", format!("{} must be > 0", self.h)));
        }
        if self.n_steps == 0 || self.n_steps > crate::MAX_STEPS {
            return Err(SpecError::field(
                "horizon",
                format!(
                    "{} steps: must be between 1 and {}",
                    self.n_steps,
                    crate::MAX_STEPS
                ),
            ));
        }
        if self.substeps == 0 || self.n_steps.saturating_mul(self.substeps) > crate::MAX_STEPS {
            return Err(SpecError::field(
                "substeps",
                format!(
                    "{} model steps per control period over {} periods: must be at least 1 and at most {} model steps in all",
                    self.substeps,
                    self.n_steps,
                    crate::MAX_STEPS
                ),
            ));
        }
        if let Some(t) = self.coarse_tail {
            if t.fine_periods == 0 || t.fine_periods >= self.n_steps {
                return Err(SpecError::field(
                    "fine_periods",
                    format!(
                        "{} fine control periods: must be at least 1 and fewer than the horizon's {}",
                        t.fine_periods, self.n_steps
                    ),
                ));
            }
            if t.stride == 0 || t.stride > crate::MAX_STEPS {
                return Err(SpecError::field(
                    "stride",
                    format!(
                        "{} control periods per coarse step: must be at least 1",
                        t.stride
                    ),
                ));
            }
        }
        let weights = [
            ("weights.q", &self.q[..]),
            ("weights.r", &self.r[..]),
            ("weights.terminal", &self.q_terminal[..]),
            ("weights.arrival", &self.q_arrival[..]),
        ];
        for (name, w) in weights {
            if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(SpecError::field(
                    format!("{name}[{i}]"),
                    format!("{} must be finite and ≥ 0", w[i]),
                ));
            }
        }
        if let Some(i) = self.r.iter().position(|v| *v <= 0.0) {
            return Err(SpecError::field(
                format!("weights.r[{i}]"),
                "must be > 0 (a torque weight of 0 leaves the problem singular)",
            ));
        }
        for (name, v) in [("tol", self.tol), ("mu_init", self.mu_init)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SpecError::field(name, format!("{v} must be > 0")));
            }
        }
        if let Some(v) = self.wheel_rate_max {
            if !(v.is_finite() && v > 0.0) {
                return Err(SpecError::field(
                    "wheel_rate_max",
                    format!("{v} must be a positive number of rad/s"),
                ));
            }
        }
        Ok(())
    }
}

/// How much one solve may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBudget {
    /// Iteration limit (IPOPT's `max_iter`): the deterministic budget.
    pub iterations: usize,
    /// Wall-clock limit (s), checked at every iteration and polled by the
    /// built-in linear solver; `None`: none, and the solve reads no clock
    /// to decide anything (its result is the same on any machine and load).
    pub seconds: Option<f64>,
    /// How long (s) a solve that has not completed its first iteration when
    /// `seconds` runs out may go on: it has no iterate to apply yet, and one
    /// iteration is worth more than a fallback as long as it ends before the
    /// controller's deadline. `None` (or less than `seconds`): stopped at
    /// `seconds` like any other.
    pub first_iteration_deadline: Option<f64>,
}

impl Default for StepBudget {
    /// 20 iterations, no time limit.
    fn default() -> Self {
        StepBudget {
            iterations: 20,
            seconds: None,
            first_iteration_deadline: None,
        }
    }
}

/// The clock a wall-clock budget ([`StepBudget::seconds`]) reads: a
/// monotonic instant by default ([`Instant::now`]); tests replace it
/// ([`Horizon::set_budget_clock`]) to show what a budget reads. The
/// measured times of [`HorizonSolve`] always come from the real clock.
pub type BudgetClock = Arc<dyn Fn() -> Instant + Send + Sync>;

/// The outcome of one horizon solve.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonSolve {
    /// IPOPT converged (to `tol`, or to its acceptable level) within the budget.
    pub converged: bool,
    /// How it ended.
    pub status: wip_ocp::Termination,
    /// IPOPT's iterations.
    pub iterations: usize,
    /// Wall-clock time of the solve (s), IPOPT's set-up included.
    pub seconds: f64,
    /// CPU time the solving thread used in it (s): `seconds` less the time
    /// the thread waited for a core.
    pub cpu_seconds: f64,
    /// It was warm-started from the previous solution.
    pub warm: bool,
    /// The planned states at every model node ([`Horizon::node_offsets`];
    /// `x_0 .. x_{N·substeps}` with equal steps), the last iterate when not
    /// converged: control period `i` of the fine part starts at
    /// `states[i · substeps]`.
    pub states: Vec<State>,
    /// The planned torques ([`Horizon::torque_periods`]; one per control
    /// period, `u_0 .. u_{N−1}`, with equal steps).
    pub controls: Vec<Control>,
    /// The largest dynamics residual of `states` and `controls` (in the
    /// states' units), evaluated afresh: within IPOPT's tolerance for a
    /// converged solve, +∞ when IPOPT returned no iterate of its own (a
    /// failure before its first iteration). A solve stopped by its budget
    /// with a small residual is an approximate solution a controller may
    /// apply (the real-time iteration).
    pub infeasibility: f64,
    /// How far `states` come inside the obstacles' clearance at most (m;
    /// 0 when they keep out, and without obstacles), +∞ like
    /// `infeasibility`.
    pub clearance_shortfall: f64,
}

/// Where the model nodes of one solve lie, in model steps of `h /
/// substeps` ("ticks") from the horizon's start, and which torque each
/// model step takes.
#[derive(Debug, Clone, PartialEq)]
struct Grid {
    /// The control period (counted from the loop's start) of node 0.
    start_period: usize,
    /// Each node's offset in ticks (`N · substeps + 1` of them with equal steps).
    offsets: Vec<usize>,
    /// The torque (index into the solve's `controls`) of each model step.
    torque_of_step: Vec<usize>,
    /// The period offset at which each torque starts.
    torque_periods: Vec<usize>,
}

impl Grid {
    /// The grid of `spec` for a horizon starting at control period `start`.
    fn new(spec: &HorizonSpec, start: usize) -> Grid {
        let (n, m) = (spec.n_steps, spec.substeps);
        let Some(CoarseTail {
            fine_periods: f,
            stride: c,
        }) = spec.coarse_tail
        else {
            return Grid {
                start_period: start,
                offsets: (0..=n * m).collect(),
                torque_of_step: (0..n * m).map(|k| k / m).collect(),
                torque_periods: (0..n).collect(),
            };
        };
        // The bridge ends at the first multiple of `c` periods after the fine part.
        let bridge = c - (start + f) % c;
        let coarse = (n - f - 1).div_ceil(c);
        let mut offsets: Vec<usize> = (0..=f * m).collect();
        let mut torque_periods: Vec<usize> = (0..=f).collect();
        let mut end = f + bridge;
        offsets.push(end * m);
        for _ in 0..coarse {
            torque_periods.push(end);
            end += c;
            offsets.push(end * m);
        }
        let mut torque_of_step: Vec<usize> = (0..f * m).map(|k| k / m).collect();
        torque_of_step.extend(f..f + 1 + coarse);
        debug_assert_eq!(torque_of_step.len(), spec.model_steps());
        Grid {
            start_period: start,
            offsets,
            torque_of_step,
            torque_periods,
        }
    }

    /// Each model step's length in ticks, or none when all are one tick.
    fn step_factors(&self) -> Vec<f64> {
        let f: Vec<f64> = self
            .offsets
            .windows(2)
            .map(|w| (w[1] - w[0]) as f64)
            .collect();
        if f.iter().all(|&v| v == 1.0) {
            Vec::new()
        } else {
            f
        }
    }

    /// The model step whose interval `[offset_k, offset_{k+1})` holds tick
    /// `t` (the last step from its start on).
    fn step_at(&self, t: usize) -> usize {
        let n = self.offsets.len() - 1;
        self.offsets
            .partition_point(|&o| o <= t)
            .saturating_sub(1)
            .min(n - 1)
    }
}

/// A primal-dual point of the horizon NLP.
#[derive(Debug, Clone)]
struct Point {
    z: Vec<f64>,
    z_l: Vec<f64>,
    z_u: Vec<f64>,
    lambda: Vec<f64>,
}

/// The receding-horizon problem, kept between solves (its structures are
/// built once).
pub struct Horizon {
    nlp: Transcription,
    spec: HorizonSpec,
    model: Model,
    layout: Layout,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The constraint rows' bounds (fixed: the dynamics rows' zeros, the
    /// distance rows' squared clearances).
    g_l: Vec<f64>,
    g_u: Vec<f64>,
    /// The tracking terms' weights without the arrival weights.
    base_weights: Vec<f64>,
    /// The node that carries the arrival weights, if any.
    arrival: Option<usize>,
    /// Where the nodes of the next solve lie.
    grid: Grid,
    /// Each model step's first hold row, if it has hold rows.
    hold_rows: Vec<Option<usize>>,
    /// The previous solution shifted by one step, for the next solve.
    warm: Option<Point>,
    /// The start period the warm start is for (it is dropped for another
    /// one when the grid has a coarse tail).
    warm_period: usize,
    /// IPOPT's application and structures, kept between solves: a solve
    /// of the same shape as the previous one re-optimises it (about a
    /// quarter of a 100 Hz step was IPOPT setting the problem up again).
    session: Option<ipopt::Session>,
    /// What a wall-clock budget reads.
    clock: BudgetClock,
    /// The Riccati interior point's problem and iterate, kept between solves.
    riccati: Option<riccati::Session>,
}

impl std::fmt::Debug for Horizon {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Horizon")
            .field("spec", &self.spec)
            .field("warm", &self.warm.is_some())
            .finish_non_exhaustive()
    }
}

impl Horizon {
    /// Build the horizon NLP (checked: errors name the setting).
    pub fn new(spec: HorizonSpec) -> Result<Horizon, PlanError> {
        spec.check()?;
        let model = Model::new(spec.params)
            .map_err(|e| PlanError::Spec(SpecError::field("params", e.to_string())))?;
        // The NLP's steps are the model steps, of `h` (one tick) unless the
        // grid says otherwise.
        let grid = Grid::new(&spec, 0);
        let (n, h) = (grid.offsets.len() - 1, spec.h / spec.substeps as f64);
        // A plan spec of the horizon's length: its start and goal pins are
        // replaced below, its obstacles set after the checks (a measured
        // start may sit anywhere).
        let mut s = Spec::builder(h)
            .params(spec.params)
            .start(0.0, 0.0, 0.0)
            .goal(n as f64 * h, 0.0, 0.0, 0.0)
            .bounds(spec.bounds)
            .model(spec.model)
            .build()?;
        s.n_steps = n;
        s.obstacles = spec.obstacles.clone();
        if let Some(r) = spec.robot_radius {
            s.robot_radius = r;
        }
        let layout = s.layout();
        let mut nlp = Transcription::new(&s, &model, vec![0.0; layout.n_vars()]);
        // The torques are held over the periods of the fine part (all of
        // them with equal steps).
        let fine_steps = spec
            .coarse_tail
            .map_or(n, |t| t.fine_periods * spec.substeps);
        if spec.substeps > 1 {
            nlp.hold_torques(spec.substeps, fine_steps);
        }
        // Each step's first hold row: the transcription's, NU a step.
        let mut hold_rows = vec![None; n];
        for r in (0..nlp.n_hold_rows()).step_by(NU) {
            hold_rows[nlp.hold_step(r)] = Some(r);
        }
        let (mut lo, mut hi) = crate::transcription::hard_bounds(&layout, &spec.bounds);
        if let Some(w) = spec.wheel_rate_max {
            for k in 0..=n {
                for c in [VPHI1, VPHI2] {
                    (lo[layout.state(k, c)], hi[layout.state(k, c)]) = (-w, w);
                }
            }
        }
        let mut vars = Vec::new();
        for j in 1..=n {
            for c in 0..NX {
                // A component with an arrival weight is a term at every
                // node (weight 0 where the arrival is not), so that the
                // arrival can move without changing the Hessian's pattern.
                if spec.q[c] > 0.0
                    || (j == n && spec.q_terminal[c] > 0.0)
                    || spec.q_arrival[c] > 0.0
                {
                    vars.push(layout.state(j, c));
                }
            }
        }
        for j in 0..n {
            for c in 0..NU {
                vars.push(layout.control(j, c));
            }
        }
        let hess = nlp.diagonal_positions(&vars);
        nlp.tracking = Some(Tracking {
            target: vec![0.0; vars.len()],
            weights: vec![0.0; vars.len()],
            vars,
            hess,
        });
        let m = ipopt::ConstrainedProblem::num_constraints(&nlp);
        let (mut g_l, mut g_u) = (vec![0.0; m], vec![0.0; m]);
        ipopt::ConstrainedProblem::constraint_bounds(&nlp, &mut g_l, &mut g_u);
        let mut horizon = Horizon {
            nlp,
            spec,
            model,
            layout,
            lo,
            hi,
            g_l,
            g_u,
            base_weights: Vec::new(),
            arrival: None,
            grid: grid.clone(),
            hold_rows,
            warm: None,
            warm_period: 0,
            session: None,
            clock: Arc::new(Instant::now),
            riccati: None,
        };
        horizon.use_grid(grid);
        Ok(horizon)
    }

    /// Lay the next solve's nodes out on `grid`: the model steps' lengths,
    /// the tracking weights (per second of horizon: a node's state weight
    /// is that of the step before it, a torque's that of its step).
    fn use_grid(&mut self, grid: Grid) {
        let factors = grid.step_factors();
        // The factors' count is that of the model steps, by construction.
        let _ = self.nlp.set_step_factors(&factors);
        let h = self.spec.h / self.spec.substeps as f64;
        let n = grid.offsets.len() - 1;
        let length = |k: usize| h * factors.get(k).copied().unwrap_or(1.0);
        if let Some(t) = self.nlp.tracking.as_ref() {
            self.base_weights = t
                .vars
                .iter()
                .map(|&i| match self.layout.variable(i) {
                    wip_model::layout::Variable::State {
                        node: j,
                        component: c,
                    } => {
                        length(j - 1) * self.spec.q[c]
                            + if j == n { self.spec.q_terminal[c] } else { 0.0 }
                    }
                    wip_model::layout::Variable::Control {
                        node: k,
                        component: c,
                    } => length(k) * self.spec.r[c],
                })
                .collect();
        }
        self.grid = grid;
        self.apply_weights();
    }

    /// The tracking weights: the grid's, the arrival weights on their node.
    fn apply_weights(&mut self) {
        let Some(t) = self.nlp.tracking.as_mut() else {
            return;
        };
        for ((w, &base), &i) in t.weights.iter_mut().zip(&self.base_weights).zip(&t.vars) {
            *w = base;
            if let wip_model::layout::Variable::State { node: j, component } =
                self.layout.variable(i)
            {
                if Some(j) == self.arrival {
                    *w += self.spec.q_arrival[component];
                }
            }
        }
    }

    /// Start the next solve's horizon at control period `period` (counted
    /// from the loop's start; a solve moves it on by one period itself):
    /// with a coarse tail its bridge and coarse steps move to the multiples
    /// of `stride` periods, and a warm start shifted to another period is
    /// dropped. With equal steps nothing changes.
    pub fn set_start_period(&mut self, period: usize) {
        if period == self.grid.start_period {
            return;
        }
        if self.spec.coarse_tail.is_none() {
            self.grid.start_period = period;
            return;
        }
        let grid = Grid::new(&self.spec, period);
        self.use_grid(grid);
    }

    /// The warm start is now for `period`; so is the grid.
    fn advance_to(&mut self, period: usize) {
        self.warm_period = period;
        self.set_start_period(period);
    }

    /// The control period the next solve starts at ([`Horizon::set_start_period`]).
    pub fn start_period(&self) -> usize {
        self.grid.start_period
    }

    /// Each node's offset from the horizon's start in model steps of `h /
    /// substeps` (`0, 1, …, N · substeps` with equal steps): the reference
    /// states of a solve are the plan's at these times.
    pub fn node_offsets(&self) -> &[usize] {
        &self.grid.offsets
    }

    /// The control period offset at which each torque of the horizon
    /// starts (`0, 1, …, N − 1` with equal steps): a solve's reference
    /// torques are the plan's there, and its `controls` these torques.
    pub fn torque_periods(&self) -> &[usize] {
        &self.grid.torque_periods
    }

    /// The node at `offset` ticks from the horizon's start, or the first
    /// one after it (`None` past the horizon's end).
    pub fn node_at_offset(&self, offset: usize) -> Option<usize> {
        let j = self.grid.offsets.partition_point(|&o| o < offset);
        (j < self.grid.offsets.len()).then_some(j)
    }

    /// The settings it was built with.
    pub fn spec(&self) -> &HorizonSpec {
        &self.spec
    }

    /// The number of model steps (`N · substeps` with equal steps): a
    /// reference gives a state at each of their nodes
    /// ([`Horizon::node_offsets`]).
    pub fn model_steps(&self) -> usize {
        self.grid.offsets.len() - 1
    }

    /// The number of torques of the horizon (`N` with equal steps):
    /// [`Horizon::torque_periods`].
    pub fn n_torques(&self) -> usize {
        self.grid.torque_periods.len()
    }

    /// Predict with the robot `params` from the next solve on (an estimate
    /// of the plant, updated between solves). The NLP, IPOPT's session and
    /// the warm start are kept: only the dynamics' values change. The
    /// error names the parameter a robot cannot have.
    pub fn set_params(&mut self, params: Params) -> Result<(), PlanError> {
        if params == *self.model.params() {
            return Ok(());
        }
        self.model = Model::new(params)
            .map_err(|e| PlanError::Spec(SpecError::field("params", e.to_string())))?;
        self.nlp.set_model(&self.model);
        Ok(())
    }

    /// Put the arrival weights (`HorizonSpec::q_arrival`) on the states of
    /// model node `node` (1..=N·substeps) from the next solve on, or on no
    /// node (`None`, and any node outside that range). Only the objective's
    /// values change.
    pub fn set_arrival(&mut self, node: Option<usize>) {
        let node = node.filter(|j| (1..=self.model_steps()).contains(j));
        if node == self.arrival {
            return;
        }
        self.arrival = node;
        self.apply_weights();
    }

    /// The node that carries the arrival weights ([`Horizon::set_arrival`]).
    pub fn arrival(&self) -> Option<usize> {
        self.arrival
    }

    /// The model the next solve predicts with (the plan's robot, or the
    /// last one [`Horizon::set_params`] gave).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The NLP (its sizes, patterns and evaluations).
    pub fn transcription(&self) -> &Transcription {
        &self.nlp
    }

    /// The clock a wall-clock budget reads from the next solve on (default
    /// [`Instant::now`]). A budget of iterations alone never reads it.
    pub fn set_budget_clock(&mut self, clock: BudgetClock) {
        self.clock = clock;
    }

    /// Forget the previous solution: the next solve starts cold from the reference.
    pub fn reset(&mut self) {
        self.warm = None;
    }

    /// Whether the next solve is warm-started.
    pub fn is_warm(&self) -> bool {
        self.warm.is_some()
    }

    /// Drops IPOPT's session: the next solve sets IPOPT up afresh (tests
    /// compare the two).
    #[cfg(test)]
    fn forget_session(&mut self) {
        self.session = None;
    }

    /// Solve from the measured state `x0` along the reference `states` (at
    /// every model node, [`Horizon::node_offsets`]: `N · substeps + 1` with
    /// equal steps) and `controls` (one per torque, [`Horizon::torque_periods`]:
    /// `N` with equal steps), within `budget`. The solution, shifted,
    /// warm-starts the next solve, and so does the last iterate of a solve
    /// stopped by its budget (the next solve goes on from it); after a
    /// failure with nothing usable the previous warm start is shifted once more. Never panics on bad numbers: a
    /// reference of the wrong length or a non-finite state is a failed solve.
    pub fn solve(
        &mut self,
        x0: &State,
        states: &[State],
        controls: &[Control],
        budget: StepBudget,
    ) -> HorizonSolve {
        self.solve_with_offset(x0, states, controls, [0.0; NU], budget)
    }

    /// A solve whose solution warm-starts the next solve at the same
    /// instant, not one step later: a controller's initialisation before
    /// its loop starts, so that its first step is warm and IPOPT's set-up
    /// (and the KKT analysis) are done by then. Otherwise as
    /// [`Horizon::solve_with_offset`].
    pub fn prepare(
        &mut self,
        x0: &State,
        states: &[State],
        controls: &[Control],
        offset: Control,
        budget: StepBudget,
    ) -> HorizonSolve {
        self.solve_and_keep(x0, states, controls, offset, budget, false)
    }

    /// [`Horizon::solve`] for a robot that receives `offset` on top of every
    /// command (an estimated torque disturbance): the torques of the
    /// problem are the effective ones, command + offset, bounded by
    /// `±τ_max + offset` so that the commands, the solution's torques minus
    /// `offset`, keep to the plan's bound.
    pub fn solve_with_offset(
        &mut self,
        x0: &State,
        states: &[State],
        controls: &[Control],
        offset: Control,
        budget: StepBudget,
    ) -> HorizonSolve {
        self.solve_and_keep(x0, states, controls, offset, budget, true)
    }

    /// [`Horizon::solve_with_offset`], keeping the solution for the next
    /// solve shifted by one step (`shift`) or as it is ([`Horizon::prepare`]).
    fn solve_and_keep(
        &mut self,
        x0: &State,
        states: &[State],
        controls: &[Control],
        offset: Control,
        budget: StepBudget,
        shift: bool,
    ) -> HorizonSolve {
        let started = Instant::now();
        let cpu_started = ipopt::thread_cpu_seconds();
        let fail = |status: wip_ocp::Termination, warm: bool| HorizonSolve {
            converged: false,
            status,
            iterations: 0,
            seconds: started.elapsed().as_secs_f64(),
            cpu_seconds: ipopt::thread_cpu_seconds() - cpu_started,
            warm,
            states: Vec::new(),
            controls: Vec::new(),
            infeasibility: f64::INFINITY,
            clearance_shortfall: f64::INFINITY,
        };
        if let Some(why) = self.invalid_start(x0, states, controls, &offset) {
            return fail(wip_ocp::Termination::InvalidStart(why), false);
        }
        self.set_reference(states, controls);
        self.set_bounds(x0, &offset);
        let warm = self.set_initial_point(x0, states, controls);
        let is_warm = warm.is_some();
        if self.spec.solver == HorizonSolver::Riccati {
            return self.solve_on_riccati(warm, budget, shift, (started, cpu_started));
        }
        let options = self.ipopt_options(&budget, is_warm);
        let (outcome, stopped_by_budget) = self.solve_within_budget(&options, &budget);
        let seconds = started.elapsed().as_secs_f64();
        let cpu_seconds = ipopt::thread_cpu_seconds() - cpu_started;
        let solution = match outcome {
            Ok(s) => s,
            Err(e) => {
                self.warm = warm.map(|p| self.shift(&p));
                self.advance_to(self.grid.start_period + 1);
                let mut f = fail(wip_ocp::Termination::SolverFailed(e.to_string()), is_warm);
                (f.seconds, f.cpu_seconds) = (seconds, cpu_seconds);
                return f;
            }
        };
        let converged = solution.status.is_success();
        let status = if stopped_by_budget {
            wip_ocp::Termination::TimeLimit {
                seconds: budget.seconds.unwrap_or_default(),
            }
        } else {
            crate::termination::ipopt_termination(solution.status)
        };
        let (st, co) = self.solution_parts(&solution.x);
        let (infeasibility, clearance_shortfall) = self.solution_violations(&solution, converged);
        let iterations = solution.iterations;
        let usable = self.keep_warm_start(solution, warm, converged, shift);
        self.advance_to(self.grid.start_period + usize::from(shift || !usable));
        HorizonSolve {
            converged,
            status,
            iterations,
            seconds,
            cpu_seconds,
            warm: is_warm,
            states: st,
            controls: co,
            infeasibility,
            clearance_shortfall,
        }
    }

    /// Why a solve from `x0` on the reference `(states, controls)` with the
    /// torque `offset` cannot start (the reference's length for this
    /// horizon, a non-finite number), if it cannot.
    fn invalid_start(
        &self,
        x0: &State,
        states: &[State],
        controls: &[Control],
        offset: &Control,
    ) -> Option<String> {
        let periods = self.n_torques();
        let n = self.model_steps();
        if states.len() != n + 1 || controls.len() != periods {
            return Some(format!(
                "the reference has {} states and {} torques, the horizon needs {} and {periods}",
                states.len(),
                controls.len(),
                n + 1
            ));
        }
        if x0
            .iter()
            .chain(offset)
            .chain(states.iter().flatten())
            .chain(controls.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Some("the measured state or the reference is not finite".into());
        }
        None
    }

    /// Writes the reference into the tracking cost's targets.
    fn set_reference(&mut self, states: &[State], controls: &[Control]) {
        let l = self.layout;
        if let Some(t) = self.nlp.tracking.as_mut() {
            for (slot, &i) in t.target.iter_mut().zip(&t.vars) {
                *slot = match l.variable(i) {
                    wip_model::layout::Variable::State { node, component } => {
                        states[node][component]
                    }
                    wip_model::layout::Variable::Control { node, component } => {
                        controls[self.grid.torque_of_step[node]][component]
                    }
                };
            }
        }
    }

    /// The bounds: the plan's, shifted by the torque `offset`, the start
    /// fixed to the measurement `x0`.
    fn set_bounds(&mut self, x0: &State, offset: &Control) {
        let l = self.layout;
        let n = self.model_steps();
        self.nlp.x_l.copy_from_slice(&self.lo);
        self.nlp.x_u.copy_from_slice(&self.hi);
        for k in 0..n {
            for (c, o) in offset.iter().enumerate() {
                self.nlp.x_l[l.control(k, c)] += o;
                self.nlp.x_u[l.control(k, c)] += o;
            }
        }
        // A measurement beyond a bound (a push, a mismatched plant) widens
        // that bound to it over the horizon: the problem stays feasible and
        // the cost pulls the state back.
        for c in [ALPHA, VALPHA, VPHI1, VPHI2] {
            let b = self.hi[l.state(0, c)];
            if x0[c].abs() > b {
                for k in 1..=n {
                    self.nlp.x_l[l.state(k, c)] = -x0[c].abs();
                    self.nlp.x_u[l.state(k, c)] = x0[c].abs();
                }
            }
        }
        for (c, &v) in x0.iter().enumerate() {
            self.nlp.x_l[l.state(0, c)] = v;
            self.nlp.x_u[l.state(0, c)] = v;
        }
    }

    /// Sets the NLP's initial point, primal and dual: the warm start if one
    /// fits this solve (returned, taken from the horizon), else the
    /// reference with its torques held over each period; the start is the
    /// measurement `x0` and every value is clamped into the bounds.
    fn set_initial_point(
        &mut self,
        x0: &State,
        states: &[State],
        controls: &[Control],
    ) -> Option<Point> {
        let l = self.layout;
        // A warm start shifted to another period than this one does not fit
        // a coarse tail's nodes.
        let warm = self.warm.take().filter(|_| {
            self.spec.coarse_tail.is_none() || self.warm_period == self.grid.start_period
        });
        let mut z = match &warm {
            Some(p) => p.z.clone(),
            None => {
                let held: Vec<Control> = self
                    .grid
                    .torque_of_step
                    .iter()
                    .map(|&t| controls[t])
                    .collect();
                l.pack(states, &held)
            }
        };
        z[..NX].copy_from_slice(x0);
        for (i, v) in z.iter_mut().enumerate() {
            *v = v.clamp(self.nlp.x_l[i], self.nlp.x_u[i]);
        }
        self.nlp.x0 = z;
        self.nlp.warm = warm
            .as_ref()
            .map(|p| (p.z_l.clone(), p.z_u.clone(), p.lambda.clone()));
        warm
    }

    /// IPOPT's options for one solve within `budget`'s iterations, warm
    /// started when `is_warm`.
    fn ipopt_options(&self, budget: &StepBudget, is_warm: bool) -> Options {
        let mut options = Options::new()
            .tol(self.spec.tol)
            .max_iter(budget.iterations)
            .print_level(0)
            .linear_solver(self.spec.linear_solver.ipopt())
            .mu_strategy(MuStrategy::Monotone)
            // IPOPT fixes its gradient-based scaling when it sets a problem
            // up, and the session re-optimises later steps with the scaling
            // of the first warm step: on mismatch + push 2 + noise the
            // steps after the push then hit the iteration budget and one
            // seed of 20 fell. Unscaled, a re-optimised step gives the
            // results of a fresh one (the test below), and the table's
            // results are those of the scaled fresh solves before.
            .raw("nlp_scaling_method", "none")
            .raw("nlp_lower_bound_inf", -INF)
            .raw("nlp_upper_bound_inf", INF);
        if is_warm {
            // Every warm solve starts at the converged point's small barrier
            // parameter, a push or not. A larger one (0.1) for measurements
            // more than 0.05 away from the prediction would aim at pushes,
            // but under torque noise nearly every measurement is that far:
            // at 100 Hz on mismatch + push 2 + noise it takes more than
            // twice the iterations a step at the same final error, and
            // more after the push itself.
            options = options.warm_start(true).raw("mu_init", self.spec.mu_init);
        }
        options
    }

    /// Solves the NLP with IPOPT in the kept session, stopped at the
    /// budget's wall-clock limit if it has one; with whether a stopped
    /// solve was stopped by that limit.
    fn solve_within_budget(
        &mut self,
        options: &Options,
        budget: &StepBudget,
    ) -> (Result<ipopt::Solution, ipopt::SolveError>, bool) {
        // A wall-clock budget, when one is asked for, reads the budget's
        // clock from here; without one nothing below depends on time.
        let limit = budget.seconds;
        let clock = &self.clock;
        let budget_started = limit.map(|_| clock());
        let elapsed = |now: Instant| budget_started.map_or(0.0, |s| (now - s).as_secs_f64());
        // Until its first iteration is done a solve may go on to the
        // deadline (it has nothing to apply before); from then on it is
        // stopped at the budget, mid-iteration if need be.
        let first_done = std::cell::Cell::new(false);
        let hard_limit = limit.map(|s| s.max(budget.first_iteration_deadline.unwrap_or(s)));
        let cap = || if first_done.get() { limit } else { hard_limit };
        let over = || cap().is_some_and(|s| elapsed(clock()) > s);
        // Stop before the budget, not after it: when one more iteration as
        // long as the longest so far would end past it. Guessing with the
        // last one instead, iterations after a push ran up to 0.7 ms past a
        // 10 ms budget: their lengths vary by 2×. The time to IPOPT's
        // iteration 0 is its set-up, not an iteration (with MUMPS at 100 Hz
        // it is half the budget): it does not count, and a solve whose
        // first iteration would overrun is stopped by `over` mid-iteration.
        let mut previous: Option<Instant> = None;
        let mut longest = std::time::Duration::ZERO;
        let budget_spent = std::cell::Cell::new(false);
        let mut watch = |info: &IterationInfo| {
            first_done.set(info.iter >= 1);
            let Some(s) = cap() else {
                return true;
            };
            let now = clock();
            if let Some(p) = previous {
                longest = longest.max(now - p);
            }
            previous = Some(now);
            let spent = elapsed(now) + longest.as_secs_f64() > s;
            budget_spent.set(spent);
            !spent
        };
        let session = match &mut self.session {
            Some(session) => Ok(session),
            slot @ None => ipopt::Session::new().map(|s| slot.insert(s)),
        };
        let outcome = session.and_then(|session| {
            ipopt::interruptible(&over, || {
                session.solve(&mut self.nlp, options, Some(&mut watch))
            })
        });
        let stopped_by_budget = matches!(
            &outcome,
            Ok(s) if s.status == ipopt::SolveStatus::UserRequestedStop
        ) && (budget_spent.get() || over());
        (outcome, stopped_by_budget)
    }

    /// The solution's constraint violations (infeasibility, clearance
    /// shortfall). A converged solve's constraint values are IPOPT's own at
    /// its point; a stopped one's are evaluated afresh (IPOPT's may be of
    /// another point), and one stopped before its first iteration has no
    /// iterate of its own.
    fn solution_violations(&mut self, solution: &ipopt::Solution, converged: bool) -> (f64, f64) {
        if converged {
            self.violations(&solution.g)
        } else if solution.iterations > 0 {
            let mut g = vec![0.0; solution.g.len()];
            if ipopt::ConstrainedProblem::constraint(&mut self.nlp, &solution.x, true, &mut g) {
                self.violations(&g)
            } else {
                (f64::INFINITY, f64::INFINITY)
            }
        } else {
            (f64::INFINITY, f64::INFINITY)
        }
    }

    /// Keeps the next solve's warm start: the solution (shifted by one step
    /// when `shift`) if it is usable, else the previous warm start `warm`
    /// shifted. Whether the solution was usable.
    fn keep_warm_start(
        &mut self,
        solution: ipopt::Solution,
        warm: Option<Point>,
        converged: bool,
        shift: bool,
    ) -> bool {
        // An iterate stopped by the budget is where the next solve goes on
        // from (the real-time iteration idea: the solve continues over the
        // steps); an iterate with non-finite numbers is dropped.
        let usable = converged
            || (solution.iterations > 0
                && solution
                    .x
                    .iter()
                    .chain(&solution.z_l)
                    .chain(&solution.z_u)
                    .chain(&solution.lambda)
                    .all(|v| v.is_finite()));
        self.warm = if usable {
            let point = Point {
                z: solution.x,
                z_l: solution.z_l,
                z_u: solution.z_u,
                lambda: solution.lambda,
            };
            Some(if shift { self.shift(&point) } else { point })
        } else {
            warm.map(|p| self.shift(&p))
        };
        usable
    }

    /// The states at every node and one torque per torque of the grid (its
    /// first model step's: the hold rows keep the others equal to it) of a
    /// point of the NLP.
    fn solution_parts(&self, z: &[f64]) -> (Vec<State>, Vec<Control>) {
        let (st, co) = self.layout.unpack(z);
        let co: Vec<Control> = co
            .into_iter()
            .zip(&self.grid.torque_of_step)
            .enumerate()
            .filter(|&(k, (_, &t))| k == 0 || self.grid.torque_of_step[k - 1] != t)
            .map(|(_, (u, _))| u)
            .collect();
        (st, co)
    }

    /// The largest violations of the constraint bounds by the constraint
    /// values `g`: of the dynamics and hold rows, and of the distance rows
    /// (+∞ for a non-finite value or a wrong length).
    fn violations(&self, g: &[f64]) -> (f64, f64) {
        let m = self.g_l.len();
        if g.len() != m {
            return (f64::INFINITY, f64::INFINITY);
        }
        // The distance rows bound squared distances: their shortfall is
        // compared in metres, `√bound − √g`.
        let worst = |range: std::ops::Range<usize>, metres: bool| {
            let f = |v: f64| if metres { v.max(0.0).sqrt() } else { v };
            range
                .map(|i| {
                    let v = g[i];
                    if v.is_finite() {
                        (f(self.g_l[i]) - f(v)).max(f(v) - f(self.g_u[i])).max(0.0)
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(0.0, f64::max)
        };
        let dynamics = self.nlp.n_dynamics_rows();
        let holds = m - self.nlp.n_hold_rows();
        (
            worst(0..dynamics, false).max(worst(holds..m, false)),
            worst(dynamics..holds, true),
        )
    }

    /// A point shifted by one control period, onto the grid of the next
    /// period: a node at a time the point has a node at takes that node's
    /// values; another one inside the point's horizon is the explicit step
    /// from the node before it with the torque the point applies there, and
    /// one past its end the same with its last torque held. Each model
    /// step's torque and multipliers are those of the point's step at the
    /// same time (its last one past the end); so are a node's bound and
    /// distance multipliers, from the node that starts that step.
    fn shift(&self, p: &Point) -> Point {
        let (n, m) = (self.model_steps(), self.spec.substeps);
        let l = self.layout;
        let tick = self.spec.h / m as f64;
        let (old, new) = (
            &self.grid,
            Grid::new(&self.spec, self.grid.start_period + 1),
        );
        // Each new node's time on the old grid, and the old step holding it.
        let time = |i: usize| new.offsets[i] + m;
        let exact = |i: usize| old.offsets.binary_search(&time(i)).ok();
        let source_step: Vec<usize> = (0..n).map(|k| old.step_at(time(k))).collect();
        // The node whose bound and distance multipliers node i takes.
        let source_node =
            |i: usize| exact(i).unwrap_or_else(|| if i < n { source_step[i] } else { n });
        let node_vars = |v: &[f64], out: &mut Vec<f64>| {
            for i in 0..=n {
                let j = source_node(i);
                out[l.state(i, 0)..l.state(i, 0) + NX]
                    .copy_from_slice(&v[l.state(j, 0)..l.state(j, 0) + NX]);
                if i < n {
                    let k = source_step[i];
                    out[l.control(i, 0)..l.control(i, 0) + NU]
                        .copy_from_slice(&v[l.control(k, 0)..l.control(k, 0) + NU]);
                }
            }
        };
        let mut z = p.z.clone();
        let mut z_l = p.z_l.clone();
        let mut z_u = p.z_u.clone();
        node_vars(&p.z, &mut z);
        node_vars(&p.z_l, &mut z_l);
        node_vars(&p.z_u, &mut z_u);
        // States at times between the old nodes or past them: stepped.
        for i in 1..=n {
            if exact(i).is_some() {
                continue;
            }
            let x: State = std::array::from_fn(|c| z[l.state(i - 1, c)]);
            let u: Control = std::array::from_fn(|c| z[l.control(i - 1, c)]);
            let dt = (new.offsets[i] - new.offsets[i - 1]) as f64 * tick;
            let next = self
                .model
                .explicit_step(dt, &x, &u)
                .ok()
                .filter(|x| x.iter().all(|v| v.is_finite()))
                .unwrap_or(x);
            z[l.state(i, 0)..l.state(i, 0) + NX].copy_from_slice(&next);
        }
        let mut lambda = p.lambda.clone();
        let dynamics = self.nlp.n_dynamics_rows();
        // Dynamics rows: 9 per step.
        for (k, &j) in source_step.iter().enumerate() {
            lambda[NX * k..NX * (k + 1)].copy_from_slice(&p.lambda[NX * j..NX * (j + 1)]);
        }
        // Distance rows: per obstacle, N + 1 nodes then N midpoints.
        for o in 0..self.spec.obstacles.len() {
            let base = dynamics + o * (2 * n + 1);
            for i in 0..=n {
                lambda[base + i] = p.lambda[base + source_node(i)];
            }
            for (k, &j) in source_step.iter().enumerate() {
                lambda[base + n + 1 + k] = p.lambda[base + n + 1 + j];
            }
        }
        // Hold rows: NU for each model step inside a fine period.
        let holds = lambda.len() - self.nlp.n_hold_rows();
        for (k, &j) in source_step.iter().enumerate() {
            if let Some(r) = self.hold_rows[k] {
                for c in 0..NU {
                    lambda[holds + r + c] =
                        self.hold_rows[j].map_or(0.0, |q| p.lambda[holds + q + c]);
                }
            }
        }
        Point {
            z,
            z_l,
            z_u,
            lambda,
        }
    }
}

/// Run the horizon solves of one closed loop inside `f`: the built-in linear
/// solver then analyses each KKT pattern once for the whole loop instead of
/// once per control step ([`ipopt::reusing_analyses`]). The loop's results
/// depend on its own sequence of solves only, so they are the same on any
/// thread and with other loops running at the same time.
pub fn one_closed_loop<R>(f: impl FnOnce() -> R) -> R {
    ipopt::reusing_analyses(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_model::state::{X, Y};

    fn rest(n: usize) -> (Vec<State>, Vec<Control>) {
        (vec![[0.0; NX]; n + 1], vec![[0.0; NU]; n])
    }

    /// Independent check of a solve: each of its first `steps` steps is the
    /// explicit step of `model` (h = 0.05) with its torque, to 1e-8.
    fn assert_explicit_steps(model: &Model, out: &HorizonSolve, steps: usize) {
        for k in 0..steps {
            let next = model
                .explicit_step(0.05, &out.states[k], &out.controls[k])
                .unwrap();
            for (p, q) in next.iter().zip(&out.states[k + 1]) {
                assert!((p - q).abs() < 1e-8, "step {k}: {p} vs {q}");
            }
        }
    }

    #[test]
    fn after_set_params_the_solution_follows_the_new_robot() {
        let mut spec = HorizonSpec::new(Params::default(), 0.05, 20);
        spec.q = [10.0, 10.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        let mut h = Horizon::new(spec).unwrap();
        let mut x0 = [0.0; NX];
        x0[ALPHA] = 0.2;
        let (s, c) = rest(20);
        // A warm solve first: the new robot must take effect on a kept session.
        assert!(h.solve(&x0, &s, &c, StepBudget::default()).converged);
        let heavy = Params {
            mb: 1.2 * Params::default().mb,
            b: 1.1 * Params::default().b,
            ..Params::default()
        };
        h.set_params(heavy).unwrap();
        assert_eq!(*h.model().params(), heavy);
        let out = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(out.converged, "{}", out.status);
        // Independent route: the explicit steps of both robots.
        let (new, old) = (
            Model::new(heavy).unwrap(),
            Model::new(Params::default()).unwrap(),
        );
        assert_explicit_steps(&new, &out, 20);
        let mut off_old: f64 = 0.0;
        for k in 0..20 {
            let was = old
                .explicit_step(0.05, &out.states[k], &out.controls[k])
                .unwrap();
            off_old = was
                .iter()
                .zip(&out.states[k + 1])
                .fold(off_old, |m, (p, q)| m.max((p - q).abs()));
        }
        assert!(
            off_old > 1e-3,
            "the old robot's steps fit too well: {off_old}"
        );
        let bad = Params { mb: -1.0, ..heavy };
        let e = h.set_params(bad).unwrap_err().to_string();
        assert!(e.contains("params"), "{e}");
        assert_eq!(
            *h.model().params(),
            heavy,
            "a refused robot leaves the last one"
        );
    }

    #[test]
    fn arrival_weights_pull_their_node_onto_the_reference() {
        // The robot starts 0.1 m behind a reference at rest: by node 15 the
        // tracking weights alone leave it some way off, the arrival weights
        // on node 15 bring it (nearly) there, and the steps stay the
        // explicit model's.
        let mut spec = HorizonSpec::new(Params::default(), 0.05, 20);
        spec.q = [10.0, 10.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        spec.q_arrival = [1e4, 1e4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut h = Horizon::new(spec).unwrap();
        let mut x0 = [0.0; NX];
        x0[X] = -0.1;
        let budget = StepBudget {
            iterations: 500,
            seconds: None,
            first_iteration_deadline: None,
        };
        let (s, c) = rest(20);
        let off_at = |out: &HorizonSolve, j: usize| out.states[j][X].hypot(out.states[j][Y]);
        let plain = h.solve(&x0, &s, &c, budget);
        assert!(plain.converged, "{}", plain.status);
        h.set_arrival(Some(15));
        assert_eq!(h.arrival(), Some(15));
        let pulled = h.solve(&x0, &s, &c, budget);
        assert!(pulled.converged, "{}", pulled.status);
        assert!(
            off_at(&pulled, 15) < 0.1 * off_at(&plain, 15),
            "node 15: {} m with arrival weights, {} m without",
            off_at(&pulled, 15),
            off_at(&plain, 15)
        );
        assert_explicit_steps(&Model::new(Params::default()).unwrap(), &pulled, 20);
        // Outside 1..=N there is no node to weigh; the weights come off.
        for j in [Some(0), Some(21), None] {
            h.set_arrival(j);
            assert_eq!(h.arrival(), None);
        }
        h.reset();
        let again = h.solve(&x0, &s, &c, budget);
        assert!((off_at(&again, 15) - off_at(&plain, 15)).abs() < 1e-6);
    }

    #[test]
    fn the_solution_satisfies_the_explicit_model_and_the_bounds() {
        let mut spec = HorizonSpec::new(Params::default(), 0.05, 30);
        spec.q = [10.0, 10.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        let mut h = Horizon::new(spec).unwrap();
        let mut x0 = [0.0; NX];
        x0[ALPHA] = 0.2;
        x0[VALPHA] = 1.0;
        let (s, c) = rest(30);
        let out = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(out.converged, "{}", out.status);
        assert_eq!(out.states[0], x0);
        let model = Model::new(Params::default()).unwrap();
        // Independent check: every step is the explicit step of its torque,
        // and the torques replayed from x0 give the states (the tilt is
        // unstable: errors grow e-fold in a few steps, so over the first 10).
        assert_explicit_steps(&model, &out, 30);
        let replay = model.rollout(0.05, &x0, &out.controls[..10]).unwrap();
        for (a, b) in replay.iter().zip(&out.states) {
            for (p, q) in a.iter().zip(b) {
                assert!((p - q).abs() < 1e-6, "{p} vs {q}");
            }
        }
        let tau = Bounds::default().tau_max;
        assert!(out.controls.iter().flatten().all(|t| t.abs() <= tau + 1e-7));
    }

    /// A wheel-rate limit binds the wheel rates only: the tilt rate keeps
    /// `v_max`. Driving 1 m in 1 s needs wheel rates of 15 rad/s; with
    /// the limit at 2 rad/s every node keeps to it and the rest follows.
    #[test]
    fn a_wheel_rate_limit_bounds_the_wheel_rates_at_every_node() {
        let solve = |limit: Option<f64>| {
            let mut spec = HorizonSpec::new(Params::default(), 0.05, 20);
            spec.q = [100.0, 100.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
            spec.wheel_rate_max = limit;
            let mut h = Horizon::new(spec).unwrap();
            let (mut s, c) = rest(20);
            for (j, x) in s.iter_mut().enumerate() {
                x[0] = j as f64 / 20.0;
            }
            let budget = StepBudget {
                iterations: 200,
                ..StepBudget::default()
            };
            h.solve(&[0.0; NX], &s, &c, budget)
        };
        let fastest =
            |o: &HorizonSolve, i: usize| o.states.iter().map(|x| x[i].abs()).fold(0.0, f64::max);
        let free = solve(None);
        assert!(free.converged, "{}", free.status);
        assert!(fastest(&free, VPHI1) > 2.5, "{}", fastest(&free, VPHI1));
        let limited = solve(Some(2.0));
        assert!(limited.converged, "{}", limited.status);
        for i in [VPHI1, VPHI2] {
            assert!(
                fastest(&limited, i) <= 2.0 + 1e-7,
                "{}",
                fastest(&limited, i)
            );
        }
        assert_explicit_steps(&Model::new(Params::default()).unwrap(), &limited, 20);
        let mut bad = HorizonSpec::new(Params::default(), 0.05, 20);
        bad.wheel_rate_max = Some(-1.0);
        assert!(matches!(
            Horizon::new(bad),
            Err(PlanError::Spec(SpecError::Field { ref field, .. })) if field == "wheel_rate_max"
        ));
    }

    #[test]
    fn a_warm_solve_from_the_prediction_takes_few_iterations() {
        let spec = HorizonSpec::new(Params::default(), 0.05, 40);
        let mut h = Horizon::new(spec).unwrap();
        let mut x0 = [0.0; NX];
        x0[VALPHA] = 0.5;
        let (s, c) = rest(40);
        let first = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(first.converged && !first.warm);
        let mut x = first.states[1];
        for _ in 0..5 {
            let next = h.solve(&x, &s, &c, StepBudget::default());
            assert!(next.converged && next.warm, "{}", next.status);
            assert!(next.iterations <= 3, "{} iterations", next.iterations);
            x = next.states[1];
        }
    }

    #[test]
    fn a_prepared_solve_warm_starts_a_solve_of_the_same_instant() {
        let spec = HorizonSpec::new(Params::default(), 0.05, 40);
        let mut x0 = [0.0; NX];
        x0[VALPHA] = 0.5;
        let (s, c) = rest(40);
        let mut h = Horizon::new(spec.clone()).unwrap();
        let prepared = h.prepare(&x0, &s, &c, [0.0; NU], StepBudget::default());
        assert!(prepared.converged && !prepared.warm, "{}", prepared.status);
        assert!(h.is_warm());
        // The same instant again: warm, from the prepared solution unshifted
        // (a shifted start would be one step off and take iterations).
        let same = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(same.converged && same.warm, "{}", same.status);
        assert!(same.iterations <= 1, "{} iterations", same.iterations);
        let cold = Horizon::new(spec)
            .unwrap()
            .solve(&x0, &s, &c, StepBudget::default());
        for (a, b) in same.controls.iter().zip(&cold.controls) {
            for j in 0..NU {
                assert!(
                    (a[j] - b[j]).abs() < 1e-5,
                    "{a:?} against a cold solve's {b:?}"
                );
            }
        }
        // And the solve after it goes on one step later, as usual.
        let next = h.solve(&same.states[1], &s, &c, StepBudget::default());
        assert!(
            next.converged && next.warm && next.iterations <= 3,
            "{}",
            next.status
        );
    }

    #[test]
    fn measurements_off_the_prediction_as_under_noise_still_take_few_iterations() {
        // Each measurement 0.1 rad/s off the predicted tilt rate, alternating
        // in sign, as torque noise makes it: the warm start stays good.
        let spec = HorizonSpec::new(Params::default(), 0.05, 40);
        let mut h = Horizon::new(spec).unwrap();
        let (s, c) = rest(40);
        let mut x = [0.0; NX];
        x[VALPHA] = 0.5;
        let first = h.solve(&x, &s, &c, StepBudget::default());
        assert!(first.converged);
        x = first.states[1];
        for k in 0..6 {
            x[VALPHA] += if k % 2 == 0 { 0.1 } else { -0.1 };
            let next = h.solve(&x, &s, &c, StepBudget::default());
            assert!(next.converged && next.warm, "{}", next.status);
            assert!(
                next.iterations <= 3,
                "step {k}: {} iterations",
                next.iterations
            );
            x = next.states[1];
        }
    }

    #[test]
    fn reoptimised_steps_give_the_results_of_fresh_solves() {
        // One horizon keeps IPOPT's session, the other sets IPOPT up afresh
        // at every step.
        let mut spec = HorizonSpec::new(Params::default(), 0.05, 30);
        spec.q = [3e4, 3e4, 3e3, 1e4, 0.0, 0.0, 100.0, 1.0, 1.0];
        let (mut kept, mut fresh) = (
            Horizon::new(spec.clone()).unwrap(),
            Horizon::new(spec).unwrap(),
        );
        let (s, c) = rest(30);
        let budget = StepBudget {
            iterations: 200,
            seconds: None,
            first_iteration_deadline: None,
        };
        // The first two measurements (the cold solve and the first warm
        // one, which sets up what later warm solves reuse) leaning and
        // rolling fast, the later ones near rest.
        let mut x = [0.0; NX];
        (x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2]) = (0.3, 1.0, 30.0, 25.0);
        for k in 0..10 {
            if k > 1 {
                x = [0.0; NX];
                x[VALPHA] = if k % 2 == 0 { 0.02 } else { -0.02 };
            }
            fresh.forget_session();
            let a = kept.solve(&x, &s, &c, budget);
            let b = fresh.solve(&x, &s, &c, budget);
            assert!(
                a.converged && b.converged,
                "step {k}: {} / {}",
                a.status,
                b.status
            );
            assert_eq!(a.iterations, b.iterations, "step {k}: iterations");
            for (j, (p, q)) in a.controls.iter().zip(&b.controls).enumerate() {
                for i in 0..NU {
                    assert!(
                        (p[i] - q[i]).abs() <= 1e-9 * (1.0 + q[i].abs()),
                        "step {k}, torque {j}.{i}: {} against {}",
                        p[i],
                        q[i]
                    );
                }
            }
        }
    }

    #[test]
    fn a_budget_of_one_iteration_is_reported_not_converged() {
        let spec = HorizonSpec::new(Params::default(), 0.05, 40);
        let mut h = Horizon::new(spec).unwrap();
        let mut x0 = [0.0; NX];
        x0[ALPHA] = 0.3;
        let (s, c) = rest(40);
        let out = h.solve(
            &x0,
            &s,
            &c,
            StepBudget {
                iterations: 1,
                seconds: None,
                first_iteration_deadline: None,
            },
        );
        assert!(!out.converged, "{out:?}");
        // Its reported violation is that of the returned iterate: the
        // explicit step's residual node by node (an independent route).
        let model = Model::new(Params::default()).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..40 {
            let next = model
                .explicit_step(0.05, &out.states[k], &out.controls[k])
                .unwrap();
            for (got, want) in out.states[k + 1].iter().zip(&next) {
                worst = worst.max((got - want).abs());
            }
        }
        assert!(
            out.infeasibility > 0.0 && (out.infeasibility - worst).abs() <= 1e-12 * (1.0 + worst),
            "{} against {worst}",
            out.infeasibility
        );
        let solved = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(
            solved.converged && solved.infeasibility <= 1e-8,
            "{solved:?}"
        );
        let bad = h.solve(&x0, &s[..3], &c, StepBudget::default());
        assert!(bad.infeasibility.is_infinite());
        assert!(!bad.converged);
        assert!(
            matches!(&bad.status, wip_ocp::Termination::InvalidStart(_)),
            "{:?}",
            bad.status
        );
        let mut nan = x0;
        nan[0] = f64::NAN;
        assert!(!h.solve(&nan, &s, &c, StepBudget::default()).converged);
    }

    /// A solve whose time budget runs out before its first iteration is done
    /// goes on to `first_iteration_deadline`, and stops after that iteration;
    /// without one it is stopped with nothing to apply.
    #[test]
    fn a_first_iteration_may_finish_past_the_budget_up_to_its_deadline() {
        let solve = |deadline: Option<f64>| {
            let mut h = Horizon::new(HorizonSpec::new(Params::default(), 0.05, 40)).unwrap();
            let mut x0 = [0.0; NX];
            x0[ALPHA] = 0.3;
            let (s, c) = rest(40);
            h.solve(
                &x0,
                &s,
                &c,
                StepBudget {
                    iterations: 50,
                    // Spent before IPOPT's first factorisation.
                    seconds: Some(1e-9),
                    first_iteration_deadline: deadline,
                },
            )
        };
        let stopped = solve(None);
        assert_eq!(stopped.iterations, 0, "{stopped:?}");
        assert!(
            matches!(stopped.status, wip_ocp::Termination::TimeLimit { seconds } if seconds == 1e-9),
            "{}",
            stopped.status
        );
        let one = solve(Some(60.0));
        assert!(!one.converged);
        assert_eq!(one.iterations, 1, "{}", one.status);
        assert!(
            matches!(one.status, wip_ocp::Termination::TimeLimit { .. }),
            "{}",
            one.status
        );
        assert!(
            one.infeasibility.is_finite() && one.controls.len() == 40,
            "{one:?}"
        );
    }

    /// A budget of iterations alone never reads the budget's clock, so its
    /// solves are the same whatever the clock says; a wall-clock budget
    /// reads it and stops where the clock says the time is up.
    #[test]
    fn only_a_wall_clock_budget_reads_the_budget_clock() {
        use std::sync::atomic::{AtomicU64, Ordering};
        // A clock on which every reading is one second after the last: a
        // machine infinitely slow, or infinitely loaded.
        let crawling = || {
            let reads = Arc::new(AtomicU64::new(0));
            let start = Instant::now();
            let counter = reads.clone();
            let clock: BudgetClock = Arc::new(move || {
                let n = counter.fetch_add(1, Ordering::SeqCst) + 1;
                start + std::time::Duration::from_secs(n)
            });
            (clock, reads)
        };
        let solve_twice = |clock: Option<BudgetClock>, seconds: Option<f64>| {
            let mut h = Horizon::new(HorizonSpec::new(Params::default(), 0.05, 40)).unwrap();
            if let Some(c) = clock {
                h.set_budget_clock(c);
            }
            let mut x0 = [0.0; NX];
            x0[ALPHA] = 0.3;
            let (s, c) = rest(40);
            let budget = StepBudget {
                iterations: 30,
                seconds,
                first_iteration_deadline: None,
            };
            let first = h.solve(&x0, &s, &c, budget);
            let second = h.solve(&first.states[1], &s, &c, budget);
            (first, second)
        };
        let (plain, plain_next) = solve_twice(None, None);
        assert!(plain.converged && plain_next.converged, "{plain:?}");
        let (clock, reads) = crawling();
        let (crawled, crawled_next) = solve_twice(Some(clock), None);
        assert_eq!(
            reads.load(Ordering::SeqCst),
            0,
            "an iteration budget read the clock"
        );
        let bits = |o: &HorizonSolve| -> Vec<u64> {
            o.states
                .iter()
                .flatten()
                .chain(o.controls.iter().flatten())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&plain), bits(&crawled));
        assert_eq!(bits(&plain_next), bits(&crawled_next));
        assert_eq!(
            (plain.iterations, plain_next.iterations),
            (crawled.iterations, crawled_next.iterations)
        );
        // Half a second of wall clock on the crawling clock: spent at once.
        let (clock, reads) = crawling();
        let (stopped, _) = solve_twice(Some(clock), Some(0.5));
        assert!(reads.load(Ordering::SeqCst) > 0);
        assert!(
            !stopped.converged
                && matches!(stopped.status, wip_ocp::Termination::TimeLimit { seconds } if seconds == 0.5),
            "{}",
            stopped.status
        );
    }

    /// `n` steps of `h` tracking positions closely, past a disc of radius
    /// 0.1 m at (0.5, 0.05) with a robot radius of 0.05 m.
    fn past_a_disc(h: f64, n: usize) -> HorizonSpec {
        let mut spec = HorizonSpec::new(Params::default(), h, n);
        spec.q = [100.0, 100.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        spec.obstacles = vec![Obstacle {
            x: 0.5,
            y: 0.05,
            radius: 0.1,
        }];
        spec.robot_radius = Some(0.05);
        spec
    }

    #[test]
    fn the_plans_obstacles_are_kept_out_of() {
        let n = 40;
        let mut h = Horizon::new(past_a_disc(0.05, n)).unwrap();
        // The reference runs straight through the disc.
        let states: Vec<State> = (0..=n)
            .map(|j| {
                let mut x = [0.0; NX];
                x[0] = j as f64 / n as f64;
                x
            })
            .collect();
        let controls = vec![[0.0; NU]; n];
        let out = h.solve(
            &[0.0; NX],
            &states,
            &controls,
            StepBudget {
                iterations: 500,
                seconds: None,
                first_iteration_deadline: None,
            },
        );
        assert!(out.converged, "{}", out.status);
        let clearance = out
            .states
            .iter()
            .map(|x| ((x[0] - 0.5).powi(2) + (x[1] - 0.05).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(clearance >= 0.15 - 1e-6, "clearance {clearance}");
        assert!(
            out.clearance_shortfall <= 1e-6,
            "{}",
            out.clearance_shortfall
        );
        // It did go past the disc's centre line.
        assert!(out.states[n][0] > 0.6, "{:?}", out.states[n]);
        // Cold and stopped after one iteration, the iterate cuts into the
        // disc: the reported shortfall is the deepest one over the nodes and
        // midpoints, computed here from the positions alone.
        h.reset();
        let stopped = h.solve(
            &[0.0; NX],
            &states,
            &controls,
            StepBudget {
                iterations: 1,
                seconds: None,
                first_iteration_deadline: None,
            },
        );
        assert!(!stopped.converged);
        let p = |x: &State| [x[0], x[1]];
        let mut deepest: f64 = 0.0;
        for w in stopped.states.windows(2) {
            let (a, b) = (p(&w[0]), p(&w[1]));
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            for q in [a, mid, b] {
                let d = ((q[0] - 0.5).powi(2) + (q[1] - 0.05).powi(2)).sqrt();
                deepest = deepest.max(0.15 - d);
            }
        }
        assert!(deepest > 1e-3, "the stopped iterate keeps out: {deepest}");
        assert!(
            (stopped.clearance_shortfall - deepest).abs() <= 1e-9,
            "{} against {deepest}",
            stopped.clearance_shortfall
        );
    }

    #[test]
    fn the_tracking_objective_s_derivatives_match_finite_differences() {
        use ipopt::BasicProblem;
        let n = 5;
        let mut spec = HorizonSpec::new(Params::default(), 0.05, n);
        spec.q = [3.0, 5.0, 7.0, 11.0, 0.0, 0.0, 13.0, 0.5, 0.25];
        spec.q_terminal = [100.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0, 4.0];
        spec.r = [2.0, 0.5];
        let mut h = Horizon::new(spec).unwrap();
        let states: Vec<State> = (0..=n)
            .map(|j| std::array::from_fn(|c| 0.01 * (j * NX + c) as f64))
            .collect();
        let controls: Vec<Control> = (0..n).map(|j| [0.01 * j as f64, -0.02]).collect();
        // Sets the targets (the solve itself does not matter here).
        h.solve(&[0.0; NX], &states, &controls, StepBudget::default());
        let nlp = &mut h.nlp;
        let nv = nlp.n_vars();
        let z: Vec<f64> = (0..nv).map(|i| (i as f64 * 0.37).sin() * 0.01).collect();
        let mut g = vec![0.0; nv];
        assert!(nlp.objective_grad(&z, true, &mut g));
        let mut zp = z.clone();
        for i in 0..nv {
            let e = 1e-6;
            zp[i] = z[i] + e;
            let fp = nlp.objective_value(&zp);
            zp[i] = z[i] - e;
            let fm = nlp.objective_value(&zp);
            zp[i] = z[i];
            let fd = (fp - fm) / (2.0 * e);
            assert!(
                (fd - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()),
                "gradient {i}: {fd} vs {}",
                g[i]
            );
        }
        // With zero multipliers the Hessian is the objective's: diagonal, the weights.
        let m = nlp.n_constraints();
        let (hr, hc) = {
            let (r, c) = nlp.hessian_pattern();
            (r.to_vec(), c.to_vec())
        };
        let mut hv = vec![0.0; hr.len()];
        nlp.hessian(&z, 1.0, &vec![0.0; m], &mut hv).unwrap();
        let mut diag = vec![0.0; nv];
        for ((&r, &c), v) in hr.iter().zip(&hc).zip(&hv) {
            if r == c {
                diag[r] += v;
            } else {
                assert_eq!(*v, 0.0, "off-diagonal ({r}, {c})");
            }
        }
        for i in 0..nv {
            let e = 1e-6;
            zp[i] = z[i] + e;
            let mut gp = vec![0.0; nv];
            nlp.objective_grad(&zp, true, &mut gp);
            zp[i] = z[i];
            let fd = (gp[i] - g[i]) / e;
            assert!(
                (fd - diag[i]).abs() < 1e-5 * (1.0 + diag[i]),
                "Hessian {i}: {fd} vs {}",
                diag[i]
            );
        }
    }

    /// A horizon of `n` periods of 0.05 s in `m` model steps each, from a tilted state.
    fn held(n: usize, m: usize) -> (Horizon, State, Vec<State>, Vec<Control>) {
        let mut spec = HorizonSpec::new(Params::default(), 0.05, n);
        spec.substeps = m;
        spec.q = [10.0, 10.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        let mut x0 = [0.0; NX];
        x0[ALPHA] = 0.2;
        let (s, _) = rest(n * m);
        (Horizon::new(spec).unwrap(), x0, s, vec![[0.0; NU]; n])
    }

    #[test]
    fn a_torque_held_over_substeps_moves_the_states_by_the_fine_model() {
        // 40 periods: on a short horizon from this tilt, the end of the
        // horizon moves the solution from step to step (10 periods: 5 warm
        // iterations whatever the substeps).
        let (n, m) = (40, 5);
        let (mut h, x0, s, c) = held(n, m);
        assert_eq!(h.model_steps(), 200);
        assert_eq!(h.transcription().n_hold_rows(), n * (m - 1) * NU);
        let out = h.solve(&x0, &s, &c, StepBudget::default());
        assert!(out.converged, "{}", out.status);
        assert_eq!((out.states.len(), out.controls.len()), (n * m + 1, n));
        // Independent route: every model step is the explicit step of 0.01 s
        // with its period's torque.
        let model = Model::new(Params::default()).unwrap();
        for k in 0..n * m {
            let next = model
                .explicit_step(0.01, &out.states[k], &out.controls[k / m])
                .unwrap();
            for (p, q) in next.iter().zip(&out.states[k + 1]) {
                assert!((p - q).abs() < 1e-8, "model step {k}: {p} vs {q}");
            }
        }
        // The torque moves: a held torque that stayed 0 would prove nothing.
        assert!(
            out.controls[0].iter().any(|t| t.abs() > 1e-3),
            "{:?}",
            out.controls[0]
        );
        // The hold rows' label names the torque and the steps.
        let first_hold = h.transcription().n_constraints() - h.transcription().n_hold_rows();
        let label = h.transcription().row_label(first_hold);
        assert!(label.contains("step 1 held from step 0"), "{label}");
        // The next period's solve, warm from the shifted solution and the
        // prediction, takes few iterations.
        let next = h.solve(&out.states[m], &s, &c, StepBudget::default());
        assert!(
            next.converged && next.warm && next.iterations <= 3,
            "{next:?}"
        );
        // A reference of the periods' length, not the model steps', is refused.
        let (short, _) = rest(n);
        let bad = h.solve(&x0, &short, &c, StepBudget::default());
        assert!(!bad.converged, "{bad:?}");
        // The refusal counts the horizon's 201 states.
        let wip_ocp::Termination::InvalidStart(why) = &bad.status else {
            panic!("{:?}", bad.status)
        };
        assert!(why.contains("201"), "{why}");
    }

    #[test]
    fn the_hold_and_clearance_rows_derivatives_match_finite_differences() {
        let (n, m) = (4, 3);
        let mut spec = HorizonSpec::new(Params::default(), 0.05, n);
        spec.substeps = m;
        spec.obstacles = vec![Obstacle {
            x: 0.3,
            y: 0.1,
            radius: 0.05,
        }];
        let mut h = Horizon::new(spec).unwrap();
        let nv = h.nlp.n_vars();
        let z: Vec<f64> = (0..nv).map(|i| (i as f64 * 0.37).sin() * 0.05).collect();
        let check = crate::derivcheck::check(&mut h.nlp, &z).unwrap();
        for w in [&check.jacobian, &check.hessian] {
            assert!(w.error < 1e-6 && !w.outside_pattern, "{w:?}");
        }
        // The hold rows are the differences of neighbouring torques.
        let mut g = vec![0.0; h.nlp.n_constraints()];
        h.nlp.residuals(&z, &mut g).unwrap();
        let first_hold = g.len() - h.nlp.n_hold_rows();
        let l = h.layout;
        assert_eq!(g[first_hold], z[l.control(1, 0)] - z[l.control(0, 0)]);
        assert_eq!(h.nlp.n_hold_rows(), n * (m - 1) * NU);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let mut spec = HorizonSpec::new(Params::default(), 0.05, 0);
        assert!(Horizon::new(spec.clone())
            .unwrap_err()
            .to_string()
            .contains("horizon"));
        spec.n_steps = 10;
        spec.q[3] = -1.0;
        assert!(Horizon::new(spec.clone())
            .unwrap_err()
            .to_string()
            .contains("weights.q[3]"));
        spec.q[3] = 1.0;
        spec.r[1] = 0.0;
        assert!(Horizon::new(spec.clone())
            .unwrap_err()
            .to_string()
            .contains("weights.r[1]"));
        spec.r[1] = 1.0;
        spec.substeps = 0;
        assert!(Horizon::new(spec)
            .unwrap_err()
            .to_string()
            .contains("substeps"));
    }

    /// A horizon of `n` periods of 0.01 s with `fine` of them fine and one
    /// model step per `stride` after, tracking rest from a tilt.
    fn tailed(n: usize, m: usize, fine: usize, stride: usize) -> (Horizon, State) {
        let mut spec = HorizonSpec::new(Params::default(), 0.01, n);
        spec.substeps = m;
        spec.coarse_tail = Some(CoarseTail {
            fine_periods: fine,
            stride,
        });
        spec.q = [10.0, 10.0, 1.0, 10.0, 0.0, 0.0, 1.0, 0.01, 0.01];
        let mut x0 = [0.0; NX];
        x0[ALPHA] = 0.2;
        (Horizon::new(spec).unwrap(), x0)
    }

    #[test]
    fn a_coarse_tail_ends_its_steps_on_multiples_of_the_stride() {
        // 100 periods, 10 fine, 5 a coarse step: 10 + 1 + 18 model steps
        // whatever the start, the coarse nodes on whole multiples of 5
        // periods from the loop's start, the bridge 1 to 5 periods.
        let (mut h, _) = tailed(100, 1, 10, 5);
        assert_eq!((h.model_steps(), h.n_torques()), (29, 29));
        assert_eq!(h.spec().model_steps(), 29);
        for start in 0..12 {
            h.set_start_period(start);
            assert_eq!(h.start_period(), start);
            let o = h.node_offsets().to_vec();
            assert_eq!(o.len(), 30, "start {start}");
            assert_eq!(&o[..11], &(0..=10).collect::<Vec<_>>()[..]);
            let bridge = o[11] - o[10];
            assert!((1..=5).contains(&bridge), "start {start}: bridge {bridge}");
            for (j, w) in o[11..].windows(2).enumerate() {
                assert_eq!(w[1] - w[0], 5, "start {start} coarse step {j}");
            }
            assert!(
                o[11..].iter().all(|t| (start + t) % 5 == 0),
                "start {start}: {o:?}"
            );
            assert!(
                (100..=105).contains(&o[29]),
                "start {start}: ends at {}",
                o[29]
            );
            // A torque per fine period, the bridge and each coarse step.
            assert_eq!(h.torque_periods()[10], 10);
            assert_eq!(h.torque_periods()[11], 10 + bridge);
            assert_eq!(h.node_at_offset(o[20]), Some(20));
            assert_eq!(h.node_at_offset(o[20] - 1), Some(20));
            assert_eq!(h.node_at_offset(o[29] + 1), None);
        }
        // Settings that cannot make a tail are refused, naming the field.
        let mut spec = HorizonSpec::new(Params::default(), 0.01, 10);
        for (tail, field) in [
            ((10, 5), "fine_periods"),
            ((0, 5), "fine_periods"),
            ((3, 0), "stride"),
        ] {
            spec.coarse_tail = Some(CoarseTail {
                fine_periods: tail.0,
                stride: tail.1,
            });
            let e = Horizon::new(spec.clone()).unwrap_err().to_string();
            assert!(e.contains(field), "{tail:?}: {e}");
        }
    }

    #[test]
    fn every_step_of_a_coarse_tail_is_the_model_step_of_its_length() {
        // Fine periods of 2 model steps (torque held), then steps of 5
        // periods, on two consecutive periods (two bridges).
        let (n, m, fine, stride) = (40, 2, 4, 5);
        let (mut h, x0) = tailed(n, m, fine, stride);
        let model = Model::new(Params::default()).unwrap();
        let mut x = x0;
        for start in 0..2 {
            let (s, c) = (
                vec![[0.0; NX]; h.model_steps() + 1],
                vec![[0.0; NU]; h.n_torques()],
            );
            let out = h.solve(&x, &s, &c, StepBudget::default());
            assert!(out.converged, "{}", out.status);
            assert_eq!(out.controls.len(), h.n_torques());
            assert!(
                out.controls[0].iter().any(|t| t.abs() > 1e-3),
                "{:?}",
                out.controls[0]
            );
            // The grid of this solve (the solve moved it on by a period).
            let grid = Grid::new(h.spec(), start);
            for k in 0..h.model_steps() {
                let dt = (grid.offsets[k + 1] - grid.offsets[k]) as f64 * 0.01 / m as f64;
                let u = out.controls[grid.torque_of_step[k]];
                let next = model.explicit_step(dt, &out.states[k], &u).unwrap();
                for (p, q) in next.iter().zip(&out.states[k + 1]) {
                    assert!(
                        (p - q).abs() < 1e-8,
                        "start {start} step {k} ({dt} s): {p} vs {q}"
                    );
                }
            }
            assert_eq!(h.start_period(), start + 1);
            x = out.states[m];
        }
    }

    #[test]
    fn the_shift_onto_the_next_grid_keeps_the_nodes_both_have() {
        // After a solve, the warm start of the next period holds the
        // solution's states at every time both grids have a node at, and
        // the next solve from the predicted state is warm and quick.
        let (n, fine, stride) = (100, 10, 5);
        for start in [0, 4] {
            let (mut h, x0) = tailed(n, 1, fine, stride);
            h.set_start_period(start);
            let (s, c) = (
                vec![[0.0; NX]; h.model_steps() + 1],
                vec![[0.0; NU]; h.n_torques()],
            );
            let out = h.solve(&x0, &s, &c, StepBudget::default());
            assert!(out.converged, "{}", out.status);
            let old = Grid::new(h.spec(), start);
            let warm = h.warm.as_ref().expect("a warm start").clone();
            let (states, _) = h.layout.unpack(&warm.z);
            let mut shared = 0;
            for (i, &t) in h.node_offsets().iter().enumerate() {
                if let Ok(j) = old.offsets.binary_search(&(t + 1)) {
                    assert_eq!(
                        states[i], out.states[j],
                        "start {start}: node {i} (old {j})"
                    );
                    shared += 1;
                }
            }
            // All but the new last nodes (one fine, or a coarse one as well).
            assert!(
                shared >= h.model_steps() - 1,
                "start {start}: {shared} shared"
            );
            let next = h.solve(&out.states[1], &s, &c, StepBudget::default());
            let (mut fresh, _) = tailed(n, 1, fine, stride);
            fresh.set_start_period(start + 1);
            let cold = fresh.solve(&out.states[1], &s, &c, StepBudget::default());
            assert!(next.converged && next.warm && cold.converged && !cold.warm);
            assert!(
                next.iterations < cold.iterations,
                "start {start}: {} warm iterations, {} cold",
                next.iterations,
                cold.iterations
            );
            // The same problem: the same solution.
            for (a, b) in next
                .controls
                .iter()
                .flatten()
                .zip(cold.controls.iter().flatten())
            {
                assert!((a - b).abs() < 1e-5, "start {start}: {a} vs {b}");
            }
            // A solve at another period than the warm start's is cold.
            h.set_start_period(start + 7);
            let other = h.solve(&out.states[1], &s, &c, StepBudget::default());
            assert!(!other.warm, "start {start}");
        }
    }

    #[test]
    fn a_coarse_tail_keeps_out_of_the_obstacles_from_solve_to_solve() {
        // 100 periods of 0.01 s, 10 fine, 5 a coarse step, a reference at
        // 1 m/s straight through a disc: over ten consecutive warm solves
        // (the bridge moving through all its lengths, the distance rows'
        // multipliers carried across grids) every node and midpoint keeps
        // its clearance.
        let (n, fine, stride) = (100, 10, 5);
        let mut spec = past_a_disc(0.01, n);
        spec.coarse_tail = Some(CoarseTail {
            fine_periods: fine,
            stride,
        });
        let mut h = Horizon::new(spec).unwrap();
        let budget = StepBudget {
            iterations: 500,
            seconds: None,
            first_iteration_deadline: None,
        };
        let mut x = [0.0; NX];
        for c in 0..10 {
            h.set_start_period(c);
            let states: Vec<State> = h
                .node_offsets()
                .iter()
                .map(|&t| {
                    let mut r = [0.0; NX];
                    r[0] = ((c + t) as f64 * 0.01).min(1.0);
                    r
                })
                .collect();
            let controls = vec![[0.0; NU]; h.n_torques()];
            let out = h.solve(&x, &states, &controls, budget);
            assert!(out.converged, "period {c}: {}", out.status);
            assert_eq!(out.warm, c > 0, "period {c}");
            let distance = |p: [f64; 2]| ((p[0] - 0.5).powi(2) + (p[1] - 0.05).powi(2)).sqrt();
            for (j, w) in out.states.windows(2).enumerate() {
                let mid = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
                for d in [distance([w[1][0], w[1][1]]), distance(mid)] {
                    assert!(d >= 0.15 - 1e-6, "period {c} step {j}: {d}");
                }
            }
            assert!(out.clearance_shortfall <= 1e-6, "period {c}");
            // It goes round the disc, not back from it.
            assert!(out.states.last().unwrap()[0] > 0.6, "period {c}");
            x = out.states[1];
        }
    }
}
