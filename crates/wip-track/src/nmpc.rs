//! Nonlinear MPC on the variational model (`"controller": "nmpc"`).
//!
//! At every control step the controller solves a finite-horizon problem
//! from the measured state, applies the first torque and shifts. The
//! problem is the planner's own NLP ([`wip_plan::Horizon`]: the same batch
//! model, either formulation, the same exact derivatives, the plan's bounds
//! and obstacles) with a tracking objective: the weighted state and torque
//! deviation from the plan over the horizon, a terminal weight, and an
//! arrival weight on the plan's final node while the horizon reaches it (so
//! that the robot is on the goal at the plan's final time), the plan's final
//! state held after its end. Each solve is warm-started from the
//! previous solution shifted (primal and dual), within a budget of
//! iterations ([`NmpcBudget`]: deterministic; a wall-clock limit only as an
//! explicit real-time setting). A solve that does not converge in it applies
//! its last iterate when that keeps the dynamics to
//! [`APPROXIMATE_INFEASIBILITY`] and the obstacles' clearance to
//! [`APPROXIMATE_CLEARANCE_SHORTFALL`] (the real-time iteration); otherwise it
//! falls back to the previous solution, shifted, with `tvlqr`'s feedback on the
//! deviation from its predicted state (for at most `fallback_hold` steps),
//! then to `tvlqr` along the plan; the next solve goes on from the stopped
//! one's iterate. Fallbacks and deadline misses are counted, never fatal.
//!
//! With `"delay": "one-step"` the torque applied during a step is the one
//! computed from the previous measurement, as on a real controller where the
//! solve takes up to one period: the solve starts from the state predicted one
//! period ahead (the explicit model with the plan's robot, or the adaptive
//! observer's estimate of the plant, and the torque being applied) and its
//! first torque is applied at the next step.
//!
//! The settings are the scenario's `"nmpc"` object (every field optional):
//!
//! ```json
//! {"nmpc": {"horizon": null, "substeps": null, "model": "explicit", "delay": "none",
//!           "weights": {"q": [3e4, 3e4, 3e3, 1e4, 0, 0, 100, 1, 1],
//!                       "r": [1, 1], "terminal": [3e5, 3e5, 3e4, 1e4, 0, 0, 100, 1, 1],
//!                       "arrival": [1e7, 1e7, 1e6, 0, 0, 0, 0, 0, 0]},
//!           "budget": {"iterations": 25, "seconds": null, "period_share": null},
//!           "solver": "ipopt", "linear_solver": "builtin", "tol": 1e-6, "mu_init": 1e-8,
//!           "fallback_hold": 5, "observer": {"time_constant": 0.1}, "threads": 0}}
//! ```

use crate::error::TrackError;
use crate::lqr::{design_tvlqr_on, Tvlqr};
use crate::observer::{Dob, DobState};
use crate::reference::Reference;
use crate::scale::RobotScale;
use crate::scenario::{ControllerRate, Scenario};
use serde::Serialize;
use wip_format::num::short;
use wip_model::state::{Control, State, NU, NX};
use wip_model::Model;
use wip_plan::{Horizon, HorizonSolver, HorizonSpec, StepBudget};

mod settings;
use settings::field_err;
pub use settings::{Delay, NmpcBudget, NmpcSettings, NmpcWeightSettings, NmpcWeights};

/// A designed `nmpc`: the horizon problem's settings for the run's control
/// period, and the `tvlqr` fallback.
#[derive(Debug, Clone)]
pub struct NmpcDesign {
    /// The scenario's settings.
    pub settings: NmpcSettings,
    /// The horizon problem (built afresh for every run).
    pub horizon: HorizonSpec,
    /// The control period (s): the plan's step, or the plant's at `controller_rate: "plant"`.
    pub period: f64,
    /// Control steps per plan step.
    pub per_plan_step: usize,
    /// The last fallback.
    pub fallback: Tvlqr,
    /// The disturbance observer, with `observer` on.
    pub observer: Option<Dob>,
}

/// The share of the control period a real-time step's solve
/// ([`NmpcBudget::period_share`]) may take when its first iteration is not
/// done at the budget ([`StepBudget::first_iteration_deadline`]):
/// without an iterate the step falls back, and one iteration that ends
/// before the deadline is the better torque. Why 0.75: on 100 Hz
/// mismatch + push 2 + noise with a busy core, letting the first iteration
/// finish turns most of the steps that would fall back into applied
/// iterates, at the same final errors; an interrupted iteration needs time
/// to unwind, and at 0.9 such a solve overran the 10 ms period. A quarter
/// of the period leaves room for that.
pub const FIRST_ITERATION_SHARE: f64 = 0.75;

/// The largest constraint violation (dynamics residual, in the states'
/// units) of a budget-stopped solve's iterate that a step applies as an
/// approximate solution. Its torques keep to their bounds whatever the
/// residual (interior-point iterates stay inside them); what the residual
/// measures is how far its prediction is from a trajectory of the model.
/// Applying the iterate keeps the plant and the next solve's warm start
/// together (falling back while the solve goes on from the iterate parts
/// them, and the next solve starts far from its prediction). Why 0.2: at
/// 20 Hz a push of 2 rad/s under a one-step delay on the nominal plant is
/// caught only by the 25-iteration iterates of the steps after the push,
/// whose residuals are 0.08–0.17 (`tests/nmpc.rs`); 1e-2 lets that run fall.
pub const APPROXIMATE_INFEASIBILITY: f64 = 0.2;

/// How far (m) a budget-stopped solve's planned states may come inside an
/// obstacle's clearance for the step to apply it: the planner's own
/// clearance tolerance. An iterate closer than that falls back instead.
pub const APPROXIMATE_CLEARANCE_SHORTFALL: f64 = 1e-6;

/// The default [`NmpcSettings::fine_horizon`] at the plant's rate (s).
/// Why 0.25 s: at 100 Hz with a 1 s horizon it is 41 model steps instead of
/// 100, so the solves converge within the default budget where the all-fine
/// ones stop at it (the closed-loop table of docs/PERFORMANCE.md, `make
/// bench`), at final errors within 25 % under disturbances; 0.1 s is
/// little faster and less precise, and 0.5 s more precise on arrival
/// (a nominal push) but slower. The coarse tail costs precision on arrival,
/// which is why it is not the default at the plan's rate.
pub const DEFAULT_FINE_HORIZON: f64 = 0.25;

/// The default horizon (s), where it has at most
/// [`DEFAULT_HORIZON_MODEL_STEPS`] model steps: at 20 Hz, 40 steps.
pub const DEFAULT_HORIZON: f64 = 2.0;

/// The most model steps of the default horizon: a solve's work grows with
/// them and its budget with the control period. Why 200: at 200 Hz
/// (`substeps-plant-rate`) 2 s all fine is 400 steps, whose solves take
/// longer than the 2 ms budget and fall back, while 200 steps fit; at 20 Hz
/// on a plant of 10 substeps 1 s = 200 model steps ends at the same final
/// errors as 2 s with far fewer budget-stopped steps; 100 Hz keeps 2 s.
///
/// The steps are counted on the horizon's grid: with the coarse tail the
/// plant's rate has by default ([`DEFAULT_FINE_HORIZON`]), 2 s fits at 100
/// Hz (61 model steps) and 200 Hz (86).
pub const DEFAULT_HORIZON_MODEL_STEPS: usize = 200;

/// The largest number of steps of a horizon.
pub const MAX_HORIZON_STEPS: usize = 10_000;

impl NmpcDesign {
    /// Design for `reference` under `scenario` (the plan's robot, bounds and
    /// obstacles; the actuator's torque limit and the scenario's wheel-rate
    /// limit where it gives them).
    pub fn new(reference: &Reference, scenario: &Scenario) -> Result<NmpcDesign, TrackError> {
        let s = scenario.design.nmpc;
        s.validate()?;
        let per_plan_step = match scenario.design.controller_rate {
            ControllerRate::Plan => 1,
            ControllerRate::Plant => scenario.plant.substeps,
        };
        let period = reference.h / per_plan_step as f64;
        let substeps = s
            .substeps
            .unwrap_or((scenario.plant.substeps / per_plan_step).max(1));
        // The fine part in control periods, where it makes the grid coarser
        // than the control period (a plan step of several periods, or
        // periods of several model steps).
        let fine_horizon = s
            .fine_horizon
            .unwrap_or(match scenario.design.controller_rate {
                ControllerRate::Plan => None,
                ControllerRate::Plant => Some(DEFAULT_FINE_HORIZON),
            });
        let fine_periods = fine_horizon
            .map(|f| (f / period).round().max(1.0))
            .filter(|_| per_plan_step > 1 || substeps > 1);
        // The horizon of `periods` control periods, its coarse tail where
        // the fine part is shorter than it.
        let spec_of = |periods: f64| {
            let mut h = HorizonSpec::new(reference.params, period, periods as usize);
            h.substeps = substeps;
            h.coarse_tail = fine_periods
                .filter(|&f| f < periods)
                .map(|f| wip_plan::CoarseTail {
                    fine_periods: f as usize,
                    stride: per_plan_step,
                });
            h
        };
        if s.solver == HorizonSolver::Riccati && substeps > 1 {
            return Err(field_err(
                "nmpc.solver",
                format!(
                    "riccati needs one model step per control period; this run's is {substeps} \
                     (the plant's steps): set \"nmpc.substeps\": 1 or use \"ipopt\""
                ),
            ));
        }
        let model_steps = |periods: f64| spec_of(periods).model_steps() as f64;
        let horizon = s.horizon.unwrap_or_else(|| {
            // Whole periods of at most DEFAULT_HORIZON_MODEL_STEPS model steps, at least one.
            let mut periods = (DEFAULT_HORIZON / period).round().max(1.0);
            while periods > 1.0 && model_steps(periods) > DEFAULT_HORIZON_MODEL_STEPS as f64 {
                periods -= 1.0;
            }
            periods * period
        });
        let steps = (horizon / period).round();
        if steps < 1.0 {
            // A horizon in milliseconds written as seconds, say: it was
            // silently one step long.
            return Err(field_err(
                "nmpc.horizon",
                format!(
                    "{} s is shorter than one control period of {} s",
                    short(horizon),
                    short(period)
                ),
            ));
        }
        if model_steps(steps) > MAX_HORIZON_STEPS as f64 {
            return Err(field_err(
                "nmpc.horizon",
                format!(
                    "{} s is {steps} control periods of {} s in {substeps} model steps each: at most {MAX_HORIZON_STEPS} model steps",
                    short(horizon),
                    short(period)
                ),
            ));
        }
        let mut horizon = spec_of(steps);
        let scale = RobotScale::of_reference(reference);
        constrain_and_weigh(&mut horizon, reference, scenario, &scale);
        // The fallback's gains are designed on the steps the horizon
        // predicts with: at the plan's rate on a plant of 10 substeps, gains
        // of one 0.05 s step made the robot fall at 3.06 s when every solve
        // fell back, gains of the 10 composed fine steps held it up
        // (tvlqr's `design_substeps`). At the plant's rate the plan-step
        // gains run every plant step, as tvlqr's do.
        let design_substeps = match scenario.design.controller_rate {
            ControllerRate::Plan => scenario.design.design_substeps.max(substeps),
            ControllerRate::Plant => scenario.design.design_substeps,
        };
        let fallback = design_tvlqr_on(
            reference,
            design_substeps,
            &scenario.design.weights.resolve(&scale),
        )?;
        let observer = match s.observer {
            Some(o) => Some(Dob::new(
                Model::new(reference.params)?,
                reference.controls.clone(),
                period,
                substeps,
                o,
                scale.torque,
            )?),
            None => None,
        };
        Ok(NmpcDesign {
            observer,
            settings: s,
            horizon,
            period,
            per_plan_step,
            fallback,
        })
    }

    /// What the track result records of the solves' settings: the budget
    /// and the horizon's bounds.
    pub fn record(&self) -> wip_format::NmpcRecord {
        let b = self.budget();
        wip_format::NmpcRecord {
            budget: wip_format::BudgetRecord {
                iterations: b.iterations,
                wall_clock_seconds: b.seconds,
                first_iteration_seconds: b.first_iteration_deadline,
            },
            bounds: self.horizon.bounds,
            wheel_rate_max: self.horizon.wheel_rate_max,
        }
    }

    /// The budget of one step: the settings' iterations, and a wall-clock
    /// limit only when the settings ask for one (real time).
    pub fn budget(&self) -> StepBudget {
        let b = &self.settings.budget;
        // An explicit wall time is a hard limit; a share of the period lets
        // a first iteration finish.
        let (seconds, first_iteration_deadline) = match (b.seconds, b.period_share) {
            (Some(s), _) => (Some(s), None),
            (None, Some(f)) => (
                Some(f * self.period),
                Some(f.max(FIRST_ITERATION_SHARE) * self.period),
            ),
            (None, None) => (None, None),
        };
        StepBudget {
            iterations: b.iterations,
            seconds,
            first_iteration_deadline,
        }
    }
}

/// The horizon problem's model, bounds, obstacles, weights and solver: the
/// plan's bounds but the actuator's torque and wheel-rate limits where the
/// scenario gives them (plan with a margin, track with the whole
/// actuator), the plan's obstacles, the scenario's weights (those left out
/// scaled to the robot `scale`).
fn constrain_and_weigh(
    horizon: &mut HorizonSpec,
    reference: &Reference,
    scenario: &Scenario,
    scale: &RobotScale,
) {
    let s = &scenario.design.nmpc;
    let limits = reference.limits.as_ref();
    let mut bounds = limits.map(|l| l.bounds).unwrap_or_default();
    bounds.tau_max = scenario.actuator(reference).tau_max;
    horizon.model = s.model;
    horizon.bounds = bounds;
    horizon.wheel_rate_max = scenario.plant.wheel_rate_max;
    if let Some(l) = limits {
        horizon.obstacles = l.obstacles.clone();
        horizon.robot_radius = l.robot_radius;
    }
    let weights = s.weights.resolve(scale);
    horizon.q = weights.q;
    horizon.r = weights.r;
    horizon.q_terminal = weights.terminal;
    horizon.q_arrival = weights.arrival;
    horizon.solver = s.solver;
    horizon.linear_solver = s.linear_solver;
    horizon.tol = s.tol;
    horizon.mu_init = s.mu_init;
}

/// The solves of one run, step by step.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepTimes {
    /// Wall-clock time of each step's solve (s).
    pub seconds: Vec<f64>,
    /// CPU time the solving thread used in each step's solve (s).
    pub cpu_seconds: Vec<f64>,
    /// IPOPT iterations of each step's solve.
    pub iterations: Vec<usize>,
    /// Deadline misses (of them, those that waited for a core), steps not
    /// converged in budget, and of those the steps that applied the stopped
    /// solve's iterate (its dynamics residual at most
    /// [`APPROXIMATE_INFEASIBILITY`], its clearance shortfall at most
    /// [`APPROXIMATE_CLEARANCE_SHORTFALL`]).
    pub counts: wip_format::StepCounts,
    /// Of the steps not converged in budget, those `tvlqr` computed.
    pub tvlqr_steps: usize,
    /// The control period (s).
    pub period: f64,
}

/// Bins of the step-time histogram of the track result.
pub const HISTOGRAM_BINS: usize = 40;

impl StepTimes {
    /// The `timing` object of the track result, over these runs' steps.
    pub fn summary<'t>(
        runs: impl IntoIterator<Item = &'t StepTimes>,
    ) -> Option<wip_format::Timing> {
        let (mut seconds, mut cpu, mut iterations) = (Vec::new(), Vec::new(), Vec::new());
        let (mut counts, mut period) = (wip_format::StepCounts::default(), f64::NAN);
        for t in runs {
            seconds.extend_from_slice(&t.seconds);
            cpu.extend_from_slice(&t.cpu_seconds);
            iterations.extend_from_slice(&t.iterations);
            counts += t.counts;
            period = t.period;
        }
        wip_format::Timing::from_steps(&seconds, &cpu, &iterations, counts, period, HISTOGRAM_BINS)
    }
}

/// `nmpc` running in one closed loop: the horizon problem and its memory.
#[derive(Debug)]
pub struct NmpcRunner<'a> {
    design: &'a NmpcDesign,
    /// The horizon problem; its model also predicts over the one-step delay.
    horizon: Horizon,
    /// The last converged solution (states, torques) and the index of the next torque to apply.
    held: Option<(Vec<State>, Vec<Control>, usize)>,
    /// With a one-step delay: the torque computed at the previous step.
    pending: Option<Control>,
    /// The observer's memory.
    observed: DobState,
    states: Vec<State>,
    controls: Vec<Control>,
    /// What the solves took.
    pub times: StepTimes,
}

/// A horizon that cannot be built: a setting's error names it, any other
/// keeps the planner's error as its source.
fn horizon_error(e: wip_plan::PlanError) -> TrackError {
    match e {
        wip_plan::PlanError::Spec(wip_plan::SpecError::Field { field, message, .. }) => {
            field_err(format!("nmpc ({field})"), message)
        }
        source => TrackError::NmpcHorizon {
            source: Box::new(source),
        },
    }
}

impl<'a> NmpcRunner<'a> {
    /// A runner for one closed loop (the horizon NLP is built here).
    pub fn new(design: &'a NmpcDesign) -> Result<NmpcRunner<'a>, TrackError> {
        let horizon = Horizon::new(design.horizon.clone()).map_err(horizon_error)?;
        let (nodes, torques) = (horizon.model_steps() + 1, horizon.n_torques());
        Ok(NmpcRunner {
            design,
            horizon,
            held: None,
            pending: None,
            observed: DobState::default(),
            states: vec![[0.0; NX]; nodes],
            controls: vec![[0.0; NU]; torques],
            times: StepTimes {
                period: design.period,
                ..StepTimes::default()
            },
        })
    }

    /// How many of a solution's `torques` are one control period each (all
    /// of them with equal steps; those of the fine part with a coarse tail).
    fn fine_periods(&self, torques: usize) -> usize {
        self.design
            .horizon
            .coarse_tail
            .map_or(torques, |t| t.fine_periods.min(torques))
    }

    /// The feedforward at control step `c` (zero after the plan's end).
    fn feedforward(&self, reference: &Reference, c: usize) -> Control {
        let k = c / self.design.per_plan_step;
        reference.controls.get(k).copied().unwrap_or([0.0; NU])
    }

    /// The reference at control step `c`: the plan interpolated between its
    /// nodes, its final state held after its end.
    fn reference_state(&self, reference: &Reference, c: usize) -> State {
        self.reference_at_model_node(reference, c * self.design.horizon.substeps)
    }

    /// The reference at model node `f` (the horizon's nodes, `substeps` a
    /// control period from the loop's start on).
    fn reference_at_model_node(&self, reference: &Reference, f: usize) -> State {
        let sub = self.design.per_plan_step * self.design.horizon.substeps;
        reference.state_between(f / sub, (f % sub) as f64 / sub as f64)
    }

    /// The horizon's reference from control step `c0` on, and the plan's
    /// final node while the horizon reaches it.
    fn follow(&mut self, reference: &Reference, c0: usize) {
        let m = self.design.horizon.substeps;
        self.horizon.set_start_period(c0);
        for j in 0..self.states.len() {
            let offset = self.horizon.node_offsets()[j];
            self.states[j] = self.reference_at_model_node(reference, c0 * m + offset);
        }
        for j in 0..self.controls.len() {
            let period = self.horizon.torque_periods()[j];
            self.controls[j] = self.feedforward(reference, c0 + period);
        }
        let plan_end = reference.n_steps() * self.design.per_plan_step * m;
        let arrival = plan_end
            .checked_sub(c0 * m)
            .and_then(|t| self.horizon.node_at_offset(t));
        self.horizon.set_arrival(arrival);
    }

    /// The controller's initialisation before its loop starts, as on a
    /// robot: the first step's horizon problem solved from the plan's
    /// initial state (the step budget's iterations, no wall-clock limit),
    /// so that the first step is warm and IPOPT's set-up and the KKT
    /// analysis are done by then. Not a step of the loop: not timed.
    /// Without it the first step at 100 Hz spent its budget on the set-up
    /// and fell back to tvlqr.
    pub fn prepare(&mut self, reference: &Reference) {
        let x0 = reference.states[0];
        let (x, c0) = match self.design.settings.delay {
            Delay::None => (x0, 0),
            Delay::OneStep => {
                let now = self.feedforward(reference, 0);
                (self.predict_one_period(&x0, &now), 1)
            }
        };
        self.follow(reference, c0);
        let budget = StepBudget {
            iterations: self.design.settings.budget.iterations,
            seconds: None,
            first_iteration_deadline: None,
        };
        let _ = self
            .horizon
            .prepare(&x, &self.states, &self.controls, [0.0; NU], budget);
    }

    /// The state one control period after `x` under `torque`, by the
    /// horizon's model and its steps (the one-step delay's prediction); `x`
    /// itself where the explicit model has no step from it.
    fn predict_one_period(&self, x: &State, torque: &Control) -> State {
        let m = self.design.horizon.substeps;
        let mut p = *x;
        for _ in 0..m {
            match self
                .horizon
                .model()
                .explicit_step(self.design.period / m as f64, &p, torque)
            {
                Ok(next) if next.iter().all(|v| v.is_finite()) => p = next,
                _ => return *x,
            }
        }
        p
    }

    /// The torque to apply from control step `c` (time `c · period`) on, for the measured state.
    pub fn step(&mut self, c: usize, measured: &State, reference: &Reference) -> Control {
        let u = self.step_inner(c, measured, reference);
        if self.design.observer.is_some() {
            // The command sent now: what the plant receives until the next step.
            self.observed.previous = Some((*measured, u));
        }
        u
    }

    fn step_inner(&mut self, c: usize, measured: &State, reference: &Reference) -> Control {
        let bias = match &self.design.observer {
            Some(dob) => {
                dob.observe(&mut self.observed, measured);
                if let Some(p) = dob.estimated_params(&self.observed) {
                    // The adaptive observer's robot: the horizon and the
                    // delay's prediction use it. Its factors are clamped to
                    // [0.5, 2], so it is a valid robot; were it refused, the
                    // last one stays.
                    let _ = self.horizon.set_params(p);
                }
                self.observed.bias
            }
            None => [0.0; NU],
        };
        let (x, c0) = match self.design.settings.delay {
            Delay::None => (*measured, c),
            Delay::OneStep => {
                let now = self
                    .pending
                    .unwrap_or_else(|| self.feedforward(reference, c));
                let received = [now[0] + bias[0], now[1] + bias[1]];
                (self.predict_one_period(measured, &received), c + 1)
            }
        };
        self.follow(reference, c0);
        let out = self.horizon.solve_with_offset(
            &x,
            &self.states,
            &self.controls,
            bias,
            self.design.budget(),
        );
        self.times.seconds.push(out.seconds);
        self.times.cpu_seconds.push(out.cpu_seconds);
        self.times.iterations.push(out.iterations);
        self.times
            .counts
            .count_solve_time(out.seconds, out.cpu_seconds, self.design.period);
        let tau_max = self.design.horizon.bounds.tau_max;
        // A solve stopped by its budget whose iterate (nearly) keeps the
        // dynamics is an approximate solution: applying its first torque
        // keeps the next solve, which goes on from that iterate, consistent
        // with what the plant did (the real-time iteration).
        let approximate = !out.converged
            && !out.controls.is_empty()
            && out.infeasibility <= APPROXIMATE_INFEASIBILITY
            && out.clearance_shortfall <= APPROXIMATE_CLEARANCE_SHORTFALL;
        if !out.converged {
            self.times.counts.fallback_steps += 1;
        }
        let u = if out.converged || approximate {
            self.times.counts.approximate_steps += usize::from(approximate);
            let u = [out.controls[0][0] - bias[0], out.controls[0][1] - bias[1]];
            self.held = Some((out.states, out.controls, 1));
            u
        } else {
            let hold = self.design.settings.fallback_hold;
            let k = c0 / self.design.per_plan_step;
            let fine = self.fine_periods(self.held.as_ref().map_or(0, |h| h.1.len()));
            match self.held.as_mut() {
                Some((xs, us, i)) if *i < fine && *i <= hold => {
                    // The previous solution, shifted, with the tvlqr
                    // feedback on the deviation from its predicted state.
                    *i += 1;
                    let (xp, up) = (xs[(*i - 1) * self.design.horizon.substeps], us[*i - 1]);
                    let fb = crate::simulate::tvlqr_feedback(
                        &self.design.fallback,
                        k,
                        &x,
                        &xp,
                        &Default::default(),
                    );
                    [
                        (up[0] + fb[0]).clamp(-tau_max, tau_max),
                        (up[1] + fb[1]).clamp(-tau_max, tau_max),
                    ]
                }
                _ => {
                    self.times.tvlqr_steps += 1;
                    let tv = &self.design.fallback;
                    let r = self.reference_state(reference, c0);
                    let fb = crate::simulate::tvlqr_feedback(tv, k, &x, &r, &Default::default());
                    let ff = self.feedforward(reference, c0);
                    [
                        (ff[0] + fb[0]).clamp(-tau_max, tau_max),
                        (ff[1] + fb[1]).clamp(-tau_max, tau_max),
                    ]
                }
            }
        };
        match self.design.settings.delay {
            Delay::None => u,
            Delay::OneStep => {
                let now = self
                    .pending
                    .unwrap_or_else(|| self.feedforward(reference, c));
                self.pending = Some(u);
                now
            }
        }
    }
}

#[cfg(test)]
mod horizon_error_tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn a_planner_error_other_than_a_setting_is_kept_as_the_source() {
        let e = horizon_error(wip_plan::PlanError::InitialGuess("no guess".into()));
        assert!(matches!(
            &e,
            TrackError::NmpcHorizon { source } if matches!(
                source.as_ref(),
                wip_plan::PlanError::InitialGuess(m) if m == "no guess"
            )
        ));
        // The boxed error is the source (`Box<PlanError>`, as the variant holds it).
        assert!(e
            .source()
            .is_some_and(|s| s.is::<Box<wip_plan::PlanError>>()));
        let setting = wip_plan::SpecError::field("h", "must be > 0");
        match horizon_error(wip_plan::PlanError::Spec(setting)) {
            TrackError::Scenario { field, .. } => assert_eq!(field, "nmpc (h)"),
            other => panic!("{other:?}"),
        }
    }
}
