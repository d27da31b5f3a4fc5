//! A primal-dual interior point for stage-wise OCPs, on the Riccati
//! recursion: IPOPT's algorithm (Wächter and Biegler, 2006) with its
//! linear algebra replaced by the structure of the problem.
//!
//! Each iteration condenses the barrier problem's Newton system into an
//! [`crate::LqProblem`] ([`newton`]), factorises it with the recursion
//! (which reports the inertia: a wrong one is corrected by a Hessian
//! perturbation `δ_w I`, as IPOPT does), recovers the full step, and takes
//! it with a filter line search on the constraint violation `θ` and the
//! barrier objective `φ_μ` ([`filter`]). The barrier parameter falls
//! monotonically (IPOPT's Fiacco–McCormick strategy) once each barrier
//! problem is solved to `κ_ε μ`.

mod filter;
mod iterate;
mod measure;
mod newton;
mod realtime;
mod settings;

pub use iterate::Iterate;
pub use realtime::RealTime;
pub use settings::Settings;

use crate::lq::{LqProblem, LqSolution, StageDims};
use crate::problem::{EvalError, Ocp, OcpShape, StageEval, StageHessian};
use crate::riccati::{KktError, Riccati};
use filter::Filter;
use measure::n_free;
use nalgebra::DVector;
use newton::{Condense, NextFactors};

/// Every stage's evaluation.
pub(crate) type Evals = Vec<StageEval>;

/// The bounds of every stage.
#[derive(Debug, Clone)]
pub(crate) struct Bounds {
    pub wl: Vec<DVector<f64>>,
    pub wu: Vec<DVector<f64>>,
    pub gl: Vec<DVector<f64>>,
    pub gu: Vec<DVector<f64>>,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// The optimality error is below `tol`.
    Solved,
    /// `max_iter` iterations without convergence.
    IterationLimit,
    /// The line search found no acceptable step (IPOPT would restore feasibility here).
    StepTooSmall,
    /// An evaluation failed at an accepted point (not a trial point, which is backed off from).
    EvaluationFailed(EvalError),
    /// `∂r/∂x⁺` is singular at this stage (implicit dynamics).
    SingularDynamics {
        /// The stage.
        stage: usize,
    },
    /// The equality constraints are linearly dependent at the current point.
    DependentConstraints {
        /// Where the recursion found the dependent rows.
        stage: usize,
    },
    /// No Hessian perturbation up to `max_perturbation` gave the right inertia.
    Regularisation,
    /// The initial point or the problem's shape is unusable.
    InvalidStart(String),
}

/// What a solve reports besides the iterate it leaves behind.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Iterations taken.
    pub iterations: usize,
    /// `Σ ℓ_k` at the final point.
    pub objective: f64,
    /// `‖c‖_∞` at the final point.
    pub primal_infeasibility: f64,
    /// The unscaled dual infeasibility `‖∇L‖_∞` at the final point (after
    /// an iteration limit: at the point before it, whose derivatives were
    /// the last evaluated).
    pub dual_infeasibility: f64,
    /// The barrier parameter at the end.
    pub mu: f64,
    /// Factorisations, including those of inertia corrections.
    pub factorisations: usize,
}

/// The interior point, with every buffer sized for one shape.
#[derive(Debug)]
pub struct InteriorPoint {
    shape: OcpShape,
    settings: Settings,
    bounds: Bounds,
    evals: Evals,
    trial_evals: Evals,
    hessians: Vec<StageHessian>,
    lq: LqProblem,
    ric: Riccati,
    lq_sol: LqSolution,
    next: NextFactors,
    scratch: newton::Scratch,
    step: Iterate,
    trial: Iterate,
    grad: Iterate,
    dx0: DVector<f64>,
    filter: Filter,
    delta_w: f64,
    delta_w_last: f64,
    factorisations: usize,
}

impl InteriorPoint {
    /// A solver for problems of this shape.
    pub fn new(shape: &OcpShape, settings: Settings) -> Result<InteriorPoint, String> {
        shape.check()?;
        let dims: Vec<StageDims> = shape
            .stages
            .iter()
            .map(|s| StageDims {
                nu: s.nu,
                nx: s.nx,
                n_eq: s.n_eq,
            })
            .collect();
        let per = |f: &dyn Fn(usize) -> usize| -> Vec<DVector<f64>> {
            (0..shape.len()).map(|k| DVector::zeros(f(k))).collect()
        };
        let st = &shape.stages;
        let bounds = Bounds {
            wl: per(&|k| st[k].n()),
            wu: per(&|k| st[k].n()),
            gl: per(&|k| st[k].n_ineq),
            gu: per(&|k| st[k].n_ineq),
        };
        let evals: Evals = (0..shape.len())
            .map(|k| StageEval::zeros(shape, k))
            .collect();
        Ok(InteriorPoint {
            shape: shape.clone(),
            settings,
            bounds,
            trial_evals: evals.clone(),
            evals,
            hessians: (0..shape.len())
                .map(|k| StageHessian::zeros(shape, k))
                .collect(),
            lq: LqProblem::zeros(&dims),
            ric: Riccati::try_new(&dims).ok_or("a stage is too large")?,
            lq_sol: LqSolution::zeros(&dims),
            next: NextFactors::new(shape),
            scratch: newton::Scratch::new(shape),
            step: Iterate::zeros(shape),
            trial: Iterate::zeros(shape),
            grad: Iterate::zeros(shape),
            dx0: DVector::zeros(st[0].nx),
            filter: Filter::default(),
            delta_w: 0.0,
            delta_w_last: 0.0,
            factorisations: 0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replace the settings (a warm solve after a cold one, another budget).
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
    }

    /// Solve `problem` from `it` (primal guess; multipliers too when
    /// warm-starting, else zeros), leaving the last iterate in `it`.
    pub fn solve(&mut self, problem: &mut impl Ocp, it: &mut Iterate) -> Outcome {
        self.factorisations = 0;
        if problem.shape() != &self.shape || !it.fits(&self.shape) {
            return self.outcome(it, Status::InvalidStart("the shapes differ".into()), 0, 0.0);
        }
        if let Err(status) = self.initialise(problem, it) {
            return self.outcome(it, status, 0, self.settings.mu_init);
        }
        let theta0 = measure::theta(&self.shape, &self.evals, it);
        // The filter's storage is kept from solve to solve: a warm solve allocates nothing.
        let mut filter = std::mem::take(&mut self.filter);
        filter.restart(theta0);
        let outcome = self.run_iterations(problem, it, &mut filter);
        self.filter = filter;
        outcome
    }

    /// The iterations of [`InteriorPoint::solve`] from an initialised `it`.
    fn run_iterations(
        &mut self,
        problem: &mut impl Ocp,
        it: &mut Iterate,
        filter: &mut Filter,
    ) -> Outcome {
        let mut mu = self.settings.mu_init;
        for iter in 0..self.settings.max_iter {
            measure::lagrangian_gradient(&self.shape, &self.evals, it, &mut self.grad);
            let errors = self.errors(it);
            if errors.at(0.0) <= self.settings.tol {
                return self.outcome(it, Status::Solved, iter, mu);
            }
            while mu > self.settings.mu_min
                && errors.at(mu) <= self.settings.barrier_tol_factor * mu
            {
                let s = &self.settings;
                mu = (s.tol / 10.0)
                    .max((s.mu_linear_decrease * mu).min(mu.powf(s.mu_superlinear_power)));
                filter.reset();
            }
            if let Err(status) = self.newton_step(problem, it, mu) {
                return self.outcome(it, status, iter, mu);
            }
            match self.line_search(problem, it, mu, filter) {
                Ok(()) => {}
                Err(status) => return self.outcome(it, status, iter + 1, mu),
            }
            // After the last allowed iteration only the values are needed
            // (the outcome's objective and infeasibility), and the line
            // search evaluated them at the accepted point: a real-time
            // iteration of one step evaluates no more.
            if iter + 1 == self.settings.max_iter {
                std::mem::swap(&mut self.evals, &mut self.trial_evals);
            } else if let Err(e) = self.evaluate(problem, it, true) {
                return self.outcome(it, Status::EvaluationFailed(e), iter + 1, mu);
            }
        }
        self.outcome(it, Status::IterationLimit, self.settings.max_iter, mu)
    }

    /// The Newton direction of the barrier problem with parameter `mu` at
    /// `it` (the step of every primal and dual quantity; the constraint
    /// multipliers' steps are to the new multipliers), for tests that check
    /// it against a dense solve. `it` must be inside its bounds.
    pub fn newton_direction(
        &mut self,
        problem: &mut impl Ocp,
        it: &Iterate,
        mu: f64,
    ) -> Result<&Iterate, Status> {
        for k in 0..self.shape.len() {
            let b = &mut self.bounds;
            problem.variable_bounds(k, b.wl[k].as_mut_slice(), b.wu[k].as_mut_slice());
            problem.inequality_bounds(k, b.gl[k].as_mut_slice(), b.gu[k].as_mut_slice());
        }
        self.evaluate(problem, it, true)
            .map_err(Status::EvaluationFailed)?;
        self.newton_step(problem, it, mu)?;
        Ok(&self.step)
    }

    fn errors(&self, it: &Iterate) -> measure::Errors {
        measure::optimality_errors(&self.shape, &self.bounds, &self.evals, it, &self.grad)
    }

    fn outcome(&self, it: &Iterate, status: Status, iterations: usize, mu: f64) -> Outcome {
        let dual = self
            .grad
            .w
            .iter()
            .chain(self.grad.s.iter())
            .fold(0.0f64, |m, v| m.max(v.amax()));
        Outcome {
            status,
            iterations,
            objective: measure::objective(&self.evals),
            primal_infeasibility: measure::primal_infeasibility(&self.shape, &self.evals, it),
            dual_infeasibility: dual,
            mu,
            factorisations: self.factorisations,
        }
    }

    /// Bounds, the start pushed inside them, slacks, bound multipliers.
    fn initialise(&mut self, problem: &mut impl Ocp, it: &mut Iterate) -> Result<(), Status> {
        for k in 0..self.shape.len() {
            let b = &mut self.bounds;
            problem.variable_bounds(k, b.wl[k].as_mut_slice(), b.wu[k].as_mut_slice());
            problem.inequality_bounds(k, b.gl[k].as_mut_slice(), b.gu[k].as_mut_slice());
            for i in 0..self.shape.stages[k].n_ineq {
                if b.gl[k][i] >= b.gu[k][i] || b.gl[k][i].is_nan() || b.gu[k][i].is_nan() {
                    return Err(Status::InvalidStart(format!(
                        "stage {k}: inequality row {i} has bounds [{}, {}]",
                        b.gl[k][i], b.gu[k][i]
                    )));
                }
            }
        }
        let nu0 = self.shape.stages[0].nu;
        let x0 = problem.initial_state();
        if x0.len() != self.shape.stages[0].nx {
            return Err(Status::InvalidStart("the initial state's size".into()));
        }
        it.w[0].rows_mut(nu0, x0.len()).copy_from_slice(x0);
        let s = &self.settings;
        let (push, least) = if s.warm_start {
            (s.warm_start_bound_push, s.warm_start_mult_bound_push)
        } else {
            (s.bound_push, 1.0)
        };
        for k in 0..self.shape.len() {
            for i in 0..n_free(&self.shape, k) {
                let (l, u) = (self.bounds.wl[k][i], self.bounds.wu[k][i]);
                it.w[k][i] = push_inside(it.w[k][i], l, u, push);
                it.z_lower[k][i] = start_multiplier(it.z_lower[k][i], l, least);
                it.z_upper[k][i] = start_multiplier(it.z_upper[k][i], u, least);
            }
            if it.w[k].iter().any(|v| !v.is_finite()) {
                return Err(Status::InvalidStart(format!("stage {k} is not finite")));
            }
        }
        self.evaluate(problem, it, true)
            .map_err(Status::EvaluationFailed)?;
        for k in 0..self.shape.len() {
            for i in 0..self.shape.stages[k].n_ineq {
                let (l, u) = (self.bounds.gl[k][i], self.bounds.gu[k][i]);
                let g = self.evals[k].inequality[i];
                it.s[k][i] = push_inside(g, l, u, push);
                it.v_lower[k][i] = start_multiplier(it.v_lower[k][i], l, least);
                it.v_upper[k][i] = start_multiplier(it.v_upper[k][i], u, least);
            }
        }
        Ok(())
    }

    /// Evaluate every stage at `it` (values, and derivatives when asked) into `self.evals`.
    fn evaluate(
        &mut self,
        problem: &mut impl Ocp,
        it: &Iterate,
        derivatives: bool,
    ) -> Result<(), EvalError> {
        evaluate_into(problem, it, derivatives, &mut self.evals)
    }

    /// The Newton direction at `it` into `self.step`, with inertia correction.
    fn newton_step(&mut self, problem: &mut impl Ocp, it: &Iterate, mu: f64) -> Result<(), Status> {
        self.factorise(problem, it, mu)?;
        self.direction(it, mu);
        Ok(())
    }

    /// Hessians at `it` and the condensed Newton matrix factorised, its
    /// inertia corrected (`δ_w`) and its rank regularised (`δ_c`) as needed.
    fn factorise(&mut self, problem: &mut impl Ocp, it: &Iterate, mu: f64) -> Result<(), Status> {
        problem
            .hessians(&it.w, 1.0, it, &mut self.hessians)
            .map_err(Status::EvaluationFailed)?;
        self.delta_w = 0.0;
        self.lq.equality_regularisation = 0.0;
        loop {
            let c = Condense {
                shape: &self.shape,
                bounds: &self.bounds,
                evals: &self.evals,
                hessians: &self.hessians,
                it,
                mu,
                delta_w: self.delta_w,
            };
            newton::build_lq(&c, &mut self.lq, &mut self.next, &mut self.scratch)
                .map_err(|e| Status::SingularDynamics { stage: e.stage })?;
            self.factorisations += 1;
            match self.ric.factor(&self.lq) {
                Ok(()) => {
                    if self.delta_w > 0.0 {
                        self.delta_w_last = self.delta_w;
                    }
                    return Ok(());
                }
                Err(KktError::NotPositiveDefinite { .. }) => {
                    let s = &self.settings;
                    self.delta_w = if self.delta_w == 0.0 {
                        if self.delta_w_last == 0.0 {
                            s.first_perturbation
                        } else {
                            (self.delta_w_last / 3.0).max(1e-20)
                        }
                    } else if self.delta_w_last == 0.0 {
                        self.delta_w * 100.0
                    } else {
                        self.delta_w * 8.0
                    };
                    if self.delta_w > s.max_perturbation {
                        return Err(Status::Regularisation);
                    }
                }
                Err(KktError::RankDeficient { stage }) => {
                    if self.lq.equality_regularisation > 0.0 {
                        return Err(Status::DependentConstraints { stage });
                    }
                    // IPOPT's δ_c = 1e-8 μ^¼ on the equality rows.
                    self.lq.equality_regularisation = 1e-8 * mu.powf(0.25);
                }
                Err(KktError::ShapeMismatch) => return Err(Status::InvalidStart("shape".into())),
            }
        }
    }

    /// The step of the factorised system from `self.dx0` (the initial
    /// state's change; zero but in real-time iterations) into `self.step`.
    fn direction(&mut self, it: &Iterate, mu: f64) {
        self.ric.solve(&self.lq, &self.dx0, &mut self.lq_sol);
        let c = Condense {
            shape: &self.shape,
            bounds: &self.bounds,
            evals: &self.evals,
            hessians: &self.hessians,
            it,
            mu,
            delta_w: self.delta_w,
        };
        newton::recover_step(&c, &self.lq_sol, &self.next, &mut self.step);
    }

    /// Backtracking along `self.step` until the filter accepts; then take the step.
    fn line_search(
        &mut self,
        problem: &mut impl Ocp,
        it: &mut Iterate,
        mu: f64,
        filter: &mut Filter,
    ) -> Result<(), Status> {
        let tau = self.settings.tau_min.max(1.0 - mu);
        let alpha_max = fraction_to_boundary(&self.shape, &self.bounds, it, &self.step, tau);
        let alpha_z = dual_fraction_to_boundary(&self.shape, it, &self.step, tau);
        let theta0 = measure::theta(&self.shape, &self.evals, it);
        let phi0 = measure::barrier_objective(&self.shape, &self.bounds, &self.evals, it, mu);
        let slope =
            measure::barrier_slope(&self.shape, &self.bounds, &self.evals, it, &self.step, mu);
        let mut alpha = alpha_max;
        loop {
            self.trial.copy_primal(it);
            self.trial.add_primal(alpha, &self.step);
            let ok = evaluate_into(problem, &self.trial, false, &mut self.trial_evals);
            if ok.is_ok() {
                let theta = measure::theta(&self.shape, &self.trial_evals, &self.trial);
                let phi = measure::barrier_objective(
                    &self.shape,
                    &self.bounds,
                    &self.trial_evals,
                    &self.trial,
                    mu,
                );
                if let Some(kind) = filter.accepts(theta0, phi0, slope, alpha, theta, phi) {
                    if kind == filter::Kind::Feasibility {
                        filter.add(theta0, phi0);
                    }
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < self.settings.min_step {
                return Err(Status::StepTooSmall);
            }
        }
        it.copy_primal(&self.trial);
        it.add_multipliers(alpha, &self.step);
        it.add_bound_multipliers(alpha_z, &self.step);
        safeguard_bound_multipliers(&self.shape, &self.bounds, it, mu, self.settings.kappa_sigma);
        Ok(())
    }
}

fn evaluate_into(
    problem: &mut impl Ocp,
    it: &Iterate,
    derivatives: bool,
    evals: &mut Evals,
) -> Result<(), EvalError> {
    if derivatives {
        problem.derivatives(&it.w, evals)?;
    } else {
        problem.values(&it.w, evals)?;
    }
    for (k, e) in evals.iter().enumerate() {
        if !e.cost.is_finite() {
            return Err(EvalError {
                stage: k,
                message: "the cost is not finite".into(),
            });
        }
    }
    Ok(())
}

/// `x` moved at least `push · max(1, |bound|)` (at most half the gap) inside `[l, u]`.
/// A bound multiplier to start from: at least `least` where the bound
/// exists, 0 where it does not.
fn start_multiplier(z: f64, bound: f64, least: f64) -> f64 {
    if bound.is_finite() {
        z.max(least)
    } else {
        0.0
    }
}

fn push_inside(x: f64, l: f64, u: f64, push: f64) -> f64 {
    let gap = u - l;
    let pl = if l.is_finite() {
        (push * l.abs().max(1.0)).min(push * gap)
    } else {
        0.0
    };
    let pu = if u.is_finite() {
        (push * u.abs().max(1.0)).min(push * gap)
    } else {
        0.0
    };
    let x = if x.is_finite() { x } else { 0.0 };
    x.max(l + pl).min(u - pu)
}

/// The largest `α ≤ 1` keeping `w + α dw` and `s + α ds` a fraction `τ` inside their bounds.
fn fraction_to_boundary(shape: &OcpShape, b: &Bounds, it: &Iterate, d: &Iterate, tau: f64) -> f64 {
    let mut alpha = 1.0f64;
    let mut limit = |x: f64, dx: f64, l: f64, u: f64| {
        if l.is_finite() && dx < 0.0 {
            alpha = alpha.min(-tau * (x - l) / dx);
        }
        if u.is_finite() && dx > 0.0 {
            alpha = alpha.min(tau * (u - x) / dx);
        }
    };
    for k in 0..shape.len() {
        for i in 0..n_free(shape, k) {
            limit(it.w[k][i], d.w[k][i], b.wl[k][i], b.wu[k][i]);
        }
        for i in 0..shape.stages[k].n_ineq {
            limit(it.s[k][i], d.s[k][i], b.gl[k][i], b.gu[k][i]);
        }
    }
    alpha
}

/// The largest `α ≤ 1` keeping every bound multiplier a fraction `τ` above zero.
fn dual_fraction_to_boundary(shape: &OcpShape, it: &Iterate, d: &Iterate, tau: f64) -> f64 {
    let mut alpha = 1.0f64;
    let pairs = [
        (&it.z_lower, &d.z_lower),
        (&it.z_upper, &d.z_upper),
        (&it.v_lower, &d.v_lower),
        (&it.v_upper, &d.v_upper),
    ];
    for (zs, dzs) in pairs {
        for k in 0..shape.len() {
            for (z, dz) in zs[k].iter().zip(dzs[k].iter()) {
                if *z > 0.0 && *dz < 0.0 {
                    alpha = alpha.min(-tau * z / dz);
                }
            }
        }
    }
    alpha
}

/// Keep each bound multiplier within `[μ/(κ_Σ d), κ_Σ μ/d]` of its distance `d` (IPOPT's safeguard).
fn safeguard_bound_multipliers(
    shape: &OcpShape,
    b: &Bounds,
    it: &mut Iterate,
    mu: f64,
    kappa: f64,
) {
    let clamp = |z: &mut f64, d: f64| {
        *z = z.max(mu / (kappa * d)).min(kappa * mu / d);
    };
    for k in 0..shape.len() {
        for i in 0..n_free(shape, k) {
            if b.wl[k][i].is_finite() {
                clamp(&mut it.z_lower[k][i], it.w[k][i] - b.wl[k][i]);
            }
            if b.wu[k][i].is_finite() {
                clamp(&mut it.z_upper[k][i], b.wu[k][i] - it.w[k][i]);
            }
        }
        for i in 0..shape.stages[k].n_ineq {
            if b.gl[k][i].is_finite() {
                clamp(&mut it.v_lower[k][i], it.s[k][i] - b.gl[k][i]);
            }
            if b.gu[k][i].is_finite() {
                clamp(&mut it.v_upper[k][i], b.gu[k][i] - it.s[k][i]);
            }
        }
    }
}
