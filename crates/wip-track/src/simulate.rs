//! Closed-loop simulation: the explicit model as the plant (with its own
//! parameters), `τ = τ*_k + feedback`, disturbances, saturation and plant
//! substeps; seeded and reproducible.

use crate::error::TrackError;
use crate::guidance::{linear_error, linear_to_variational_torque};
use crate::lqr::{
    design_paper_lqr, design_rest_lqr_on, design_tvlqr_on, Gain, IntegralGain, RestLqr, Tvlqr,
};
use crate::metrics::{summarise, Metrics, SeedSummary};
use crate::nmpc::{NmpcDesign, NmpcRunner, StepTimes};
use crate::observer::{Dob, DobState};
use crate::reference::Reference;
use crate::scale::RobotScale;
use crate::scenario::{ControllerKind, ControllerRate, Scenario, MAX_SEEDS};
use nalgebra::{SMatrix, SVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use wip_format::FallCause;
use wip_model::state::{Control, State, ALPHA, NX, THETA, VALPHA, X, Y};
use wip_model::{Model, Params};

/// A designed feedback law, ready to run.
#[derive(Debug, Clone)]
pub enum Controller {
    /// No feedback.
    OpenLoop,
    /// The paper's gain on the guidance errors, torques mapped to the variational model.
    PaperLqr {
        /// Gain 2×6 on `(e_d, α, e_θ, ḋ, α̇, θ̇)` errors.
        k: SMatrix<f64, 2, 6>,
        /// The plan's robot (for the measured rates).
        params: Params,
    },
    /// The stationary rest gain, applied in the robot's body frame.
    LqrRest(RestLqr),
    /// The time-varying gains along the plan.
    Tvlqr(Tvlqr),
    /// The time-varying gains plus a disturbance observer whose bias estimate is cancelled.
    TvlqrDob(Tvlqr, Box<Dob>),
    /// Nonlinear MPC (its state lives in the closed loop: [`NmpcRunner`]).
    Nmpc(Box<NmpcDesign>),
}

/// What a controller remembers between updates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControllerState {
    /// Integrators `(ζ_d, ζ_θ)` of the along-heading position and heading errors.
    pub zeta: [f64; 2],
    /// The disturbance observer's memory (`tvlqr-dob` only).
    pub observer: DobState,
}

impl Controller {
    /// Design the controller `kind` for `reference` with the scenario's weights
    /// (designs use the plan's robot, never the plant's; weights the
    /// scenario leaves out are scaled to the plan's robot and bounds,
    /// [`crate::scale`]).
    pub fn design(
        kind: ControllerKind,
        reference: &Reference,
        scenario: &Scenario,
    ) -> Result<Controller, TrackError> {
        reference.validate()?;
        let scale = RobotScale::of_reference(reference);
        let weights = scenario.design.weights.resolve(&scale);
        Ok(match kind {
            ControllerKind::OpenLoop => Controller::OpenLoop,
            ControllerKind::PaperLqr => {
                let d = design_paper_lqr(&reference.params, scenario.design.damping)?;
                Controller::PaperLqr {
                    k: SMatrix::from_fn(|i, j| d.k[(i, j)]),
                    params: reference.params,
                }
            }
            ControllerKind::LqrRest => Controller::LqrRest(design_rest_lqr_on(
                &Model::new(reference.params)?,
                reference.h,
                scenario.design.design_substeps,
                &weights,
            )?),
            ControllerKind::Tvlqr => Controller::Tvlqr(design_tvlqr_on(
                reference,
                scenario.design.design_substeps,
                &weights,
            )?),
            ControllerKind::TvlqrDob => {
                let tv = design_tvlqr_on(reference, scenario.design.design_substeps, &weights)?;
                // The observer predicts over the time between two updates with the plan's robot.
                let (dt, sub) = match scenario.design.controller_rate {
                    ControllerRate::Plan => (reference.h, scenario.design.design_substeps),
                    ControllerRate::Plant => (reference.h / scenario.plant.substeps as f64, 1),
                };
                let dob = Dob::new(
                    Model::new(reference.params)?,
                    reference.controls.clone(),
                    dt,
                    sub,
                    scenario.design.observer,
                    scale.torque,
                )?;
                Controller::TvlqrDob(tv, Box::new(dob))
            }
            ControllerKind::Nmpc => {
                Controller::Nmpc(Box::new(NmpcDesign::new(reference, scenario)?))
            }
        })
    }

    /// Which controller this is.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Controller::OpenLoop => ControllerKind::OpenLoop,
            Controller::PaperLqr { .. } => ControllerKind::PaperLqr,
            Controller::LqrRest(_) => ControllerKind::LqrRest,
            Controller::Tvlqr(_) => ControllerKind::Tvlqr,
            Controller::TvlqrDob(..) => ControllerKind::TvlqrDob,
            Controller::Nmpc(_) => ControllerKind::Nmpc,
        }
    }

    /// The feedback torque (added to the feedforward) at plan node `k` for a
    /// measured state against the reference state, with the integrator state
    /// `zeta = (ζ_d, ζ_θ)` (see [`Controller::integrand`]) and, for
    /// `tvlqr-dob`, the observer's estimates `observer` (the bias is cancelled,
    /// and with adaptation the command is matched to the estimated robot).
    /// For `nmpc`, which re-plans in the closed loop ([`NmpcRunner`]), this
    /// is its last fallback's: `tvlqr`.
    pub fn feedback(
        &self,
        k: usize,
        measured: &State,
        desired: &State,
        zeta: &[f64; 2],
        observer: &DobState,
    ) -> Control {
        let z = SVector::<f64, 2>::from(*zeta);
        match self {
            Controller::OpenLoop => [0.0, 0.0],
            Controller::PaperLqr { k: gain, params } => {
                let e = SVector::<f64, 6>::from(linear_error(params, measured, desired));
                let u = -(gain * e);
                linear_to_variational_torque(params.kinematics, [u[0], u[1]])
            }
            Controller::LqrRest(rest) => {
                // Body-frame errors at the robot's heading, as the guidance law does.
                let (gain, gz): (Gain, IntegralGain) = rest.gain_at(measured[THETA]);
                let u = -(gain * state_error(measured, desired)) - gz * z;
                [u[0], u[1]]
            }
            Controller::Tvlqr(tv) => tvlqr_feedback(tv, k, measured, desired, &z),
            Controller::TvlqrDob(tv, dob) => {
                let u = tvlqr_feedback(tv, k, measured, desired, &z);
                let c = dob.correction(observer, k, measured, &u);
                [u[0] + c[0], u[1] + c[1]]
            }
            Controller::Nmpc(d) => tvlqr_feedback(&d.fallback, k, measured, desired, &z),
        }
    }

    /// One controller update: the feedback torque at node `k`, then the
    /// integrators advanced over `dt` (the time to the next update).
    pub fn update(
        &self,
        k: usize,
        measured: &State,
        desired: &State,
        state: &mut ControllerState,
        dt: f64,
    ) -> Control {
        if let Controller::TvlqrDob(_, dob) = self {
            dob.observe(&mut state.observer, measured);
        }
        let fb = self.feedback(k, measured, desired, &state.zeta, &state.observer);
        let mut e = self.integrand(measured, desired);
        if let Controller::Tvlqr(tv) | Controller::TvlqrDob(tv, _) = self {
            if k < tv.integrate_from {
                e = [0.0, 0.0];
            }
        }
        state.zeta = [state.zeta[0] + dt * e[0], state.zeta[1] + dt * e[1]];
        fb
    }

    /// Tell the controller the total command sent after an update (feedforward
    /// plus feedback, saturated): the observer predicts with it.
    pub fn commanded(&self, state: &mut ControllerState, measured: &State, command: &Control) {
        if let Controller::TvlqrDob(..) = self {
            state.observer.previous = Some((*measured, *command));
        }
    }

    /// The rates of the integrators `(ζ̇_d, ζ̇_θ) = (e_d, e_θ)`: the position
    /// error along the heading the design uses (the reference's for `tvlqr`,
    /// the robot's for `lqr-rest`) and the heading error.
    pub fn integrand(&self, measured: &State, desired: &State) -> [f64; 2] {
        let heading = match self {
            Controller::Tvlqr(_) | Controller::TvlqrDob(..) => desired[THETA],
            _ => measured[THETA],
        };
        let (s, c) = heading.sin_cos();
        [
            c * (measured[X] - desired[X]) + s * (measured[Y] - desired[Y]),
            measured[THETA] - desired[THETA],
        ]
    }
}

pub(crate) fn tvlqr_feedback(
    tv: &Tvlqr,
    k: usize,
    measured: &State,
    desired: &State,
    z: &SVector<f64, 2>,
) -> Control {
    let i = k.min(tv.gains.len() - 1);
    let u = -(tv.gains[i] * state_error(measured, desired)) - tv.integral_gains[i] * z;
    [u[0], u[1]]
}

fn state_error(measured: &State, desired: &State) -> SVector<f64, NX> {
    SVector::<f64, NX>::from_fn(|i, _| measured[i] - desired[i])
}

/// One closed-loop run: time series and metrics.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// The seed of its disturbances.
    pub seed: u64,
    /// Plant step (s).
    pub h_plant: f64,
    /// Plant times (M + 1, fewer when it fell).
    pub t: Vec<f64>,
    /// Plant states.
    pub states: Vec<State>,
    /// Reference states at the same times (interpolated between plan nodes).
    pub reference: Vec<State>,
    /// Commanded torques (after saturation; the torque noise is a disturbance on top), M rows.
    pub controls: Vec<Control>,
    /// `|(x, y) − (x_ref, y_ref)|` (m).
    pub position_error: Vec<f64>,
    /// `θ − θ_ref` (rad).
    pub heading_error: Vec<f64>,
    /// The figures of merit.
    pub metrics: Metrics,
    /// The torque limit of the run and whether it clamped to it.
    pub actuator: wip_format::Actuator,
    /// The budget and bounds of `nmpc`'s solves (`None` for the other controllers).
    pub nmpc: Option<wip_format::NmpcRecord>,
    /// The step solves of `nmpc` (`None` for the other controllers).
    pub timing: Option<StepTimes>,
}

/// Largest number of plant steps of one run (the plan's steps × `substeps`).
/// A run keeps its series, [`RUN_BYTES_PER_STEP`] a step: a 20000-step plan
/// at 10000 substeps asked for 14 GB and aborted.
pub const MAX_PLANT_STEPS: usize = 5_000_000;

/// Bytes a run holds per plant step: the time, the state, the reference, the
/// torques and the two errors.
pub const RUN_BYTES_PER_STEP: usize = std::mem::size_of::<f64>() * (1 + 2 * NX + 2 + 2);

/// The most memory the runs of one [`run_seeds_parallel`] hold at once
/// (bytes): its threads are fewer where their runs would need more.
pub const MAX_RUNS_MEMORY: usize = 4 << 30;

/// The plant steps of a run of `reference` under `scenario`, refused beyond
/// [`MAX_PLANT_STEPS`] before anything is allocated.
pub fn plant_steps(reference: &Reference, scenario: &Scenario) -> Result<usize, TrackError> {
    let (n, sub) = (reference.n_steps(), scenario.plant.substeps);
    match n.checked_mul(sub) {
        Some(m) if m <= MAX_PLANT_STEPS => Ok(m),
        _ => Err(TrackError::TooManyPlantSteps {
            plan_steps: n,
            substeps: sub,
            max: MAX_PLANT_STEPS,
            bytes: (n as f64) * (sub as f64) * RUN_BYTES_PER_STEP as f64,
        }),
    }
}

/// Simulate the closed loop once with disturbance seed `seed`.
///
/// Plant: the explicit model with the plan's parameters scaled per the
/// scenario, step `h / substeps`, starting at the plan's initial state. At
/// each plant step: pushes due by then are added to `vα`; the controller
/// measures (state + sensor noise) at plan nodes (or every substep); the
/// command `τ*_k + feedback` is clamped to `±tau_max` when saturating (the
/// default), and the steps whose command exceeded the limit are counted;
/// Gaussian torque noise is added; the plant steps. `|α| > alpha_fall`, a
/// failed step or a state that is no longer finite ends the run as fallen,
/// with its cause ([`wip_format::FallCause`]); the series end at the last
/// finite state. A run of more than [`MAX_PLANT_STEPS`] plant steps is
/// refused before it starts.
pub fn simulate(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    seed: u64,
) -> Result<Run, TrackError> {
    // nmpc's horizon solves share one KKT analysis per pattern over the run.
    wip_plan::one_closed_loop(|| simulate_run(reference, controller, scenario, seed))
}

/// What [`simulate_run`] keeps of the run as it goes: the series and the metrics.
struct Recorder {
    run: Run,
    /// The torque limit, and whether the last command exceeded it.
    tau_max: f64,
    over_limit: bool,
}

impl Recorder {
    fn new(seed: u64, hp: f64, steps: usize, actuator: wip_format::Actuator) -> Recorder {
        Recorder {
            run: Run {
                seed,
                h_plant: hp,
                t: Vec::with_capacity(steps + 1),
                states: Vec::with_capacity(steps + 1),
                reference: Vec::with_capacity(steps + 1),
                controls: Vec::with_capacity(steps),
                position_error: Vec::with_capacity(steps + 1),
                heading_error: Vec::with_capacity(steps + 1),
                metrics: Metrics {
                    max_position_error: 0.0,
                    final_position_error: 0.0,
                    final_heading_error: 0.0,
                    max_abs_alpha: 0.0,
                    fell: false,
                    fell_at: None,
                    control_effort: 0.0,
                    max_abs_torque: 0.0,
                    steps_over_torque_limit: 0,
                    fall_cause: None,
                },
                actuator,
                nmpc: None,
                timing: None,
            },
            tau_max: actuator.tau_max,
            over_limit: false,
        }
    }

    /// The state `x` at time `t` against the reference `r`.
    fn state(&mut self, t: f64, x: &State, r: &State) {
        let run = &mut self.run;
        let pe = ((x[X] - r[X]).powi(2) + (x[Y] - r[Y]).powi(2)).sqrt();
        run.t.push(t);
        run.states.push(*x);
        run.reference.push(*r);
        run.position_error.push(pe);
        run.heading_error.push(x[THETA] - r[THETA]);
        run.metrics.max_position_error = run.metrics.max_position_error.max(pe);
        run.metrics.max_abs_alpha = run.metrics.max_abs_alpha.max(x[ALPHA].abs());
    }

    /// The controller's command, clamped when the actuator saturates.
    fn command(&mut self, u: Control) -> Control {
        let limit = self.tau_max * (1.0 + wip_format::TORQUE_LIMIT_TOLERANCE);
        self.over_limit = u.iter().any(|v| v.abs() > limit);
        if self.run.actuator.saturate {
            u.map(|v| v.clamp(-self.tau_max, self.tau_max))
        } else {
            u
        }
    }

    /// The torque applied over one plant step of `hp`.
    fn torque(&mut self, hp: f64, u: &Control) {
        let m = &mut self.run.metrics;
        self.run.controls.push(*u);
        m.control_effort += hp * (u[0] * u[0] + u[1] * u[1]);
        m.max_abs_torque = m.max_abs_torque.max(u[0].abs()).max(u[1].abs());
        m.steps_over_torque_limit += usize::from(self.over_limit);
    }

    fn fell(&mut self, t: f64, cause: FallCause) {
        let m = &mut self.run.metrics;
        m.fell = true;
        m.fell_at = Some(t);
        m.fall_cause = Some(cause);
    }

    /// The run, its final errors those of its last state.
    fn finish(mut self) -> Run {
        let run = &mut self.run;
        // Keep `controls` one shorter than the states even when the run stopped early.
        run.controls.truncate(run.states.len().saturating_sub(1));
        if let (Some(pe), Some(he)) = (run.position_error.last(), run.heading_error.last()) {
            run.metrics.final_position_error = *pe;
            run.metrics.final_heading_error = *he;
        }
        self.run
    }
}

/// [`simulate`]'s closed loop.
fn simulate_run(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    seed: u64,
) -> Result<Run, TrackError> {
    reference.validate()?;
    scenario.validate()?;
    scenario.check_against(reference.duration())?;
    let m_steps = plant_steps(reference, scenario)?;
    let plant = Model::new(scenario.plant_params(&reference.params)?)?;
    let sub = scenario.plant.substeps;
    let hp = reference.h / sub as f64;
    let n = reference.n_steps();
    let at_plant_rate = scenario.design.controller_rate == ControllerRate::Plant;
    // Separate streams so that one kind of noise does not shift the other.
    let mut rng_torque = StdRng::seed_from_u64(seed);
    let mut rng_sensor = StdRng::seed_from_u64(seed ^ 0x5eed_5e45_0123_4567);
    let mut pushes: Vec<_> = scenario.disturbances.pushes.clone();
    pushes.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next_push = 0;

    let mut x = reference.states[0];
    let mut rec = Recorder::new(seed, hp, m_steps, scenario.actuator(reference));
    let mut nmpc = match controller {
        Controller::Nmpc(d) => {
            let mut runner = NmpcRunner::new(d)?;
            runner.prepare(reference);
            rec.run.nmpc = Some(d.record());
            Some(runner)
        }
        _ => None,
    };
    let mut u_cmd: Control = [0.0; 2];
    let mut cstate = ControllerState::default();
    for j in 0..m_steps {
        let (k, i) = (j / sub, j % sub);
        let t = j as f64 * hp;
        while next_push < pushes.len() && pushes[next_push].t <= t + 1e-9 * hp {
            x[VALPHA] += pushes[next_push].d_valpha;
            next_push += 1;
        }
        let r = reference.state_between(k, i as f64 / sub as f64);
        rec.state(t, &x, &r);
        if x[ALPHA].abs() > scenario.run.alpha_fall {
            rec.fell(t, FallCause::Tilt);
            break;
        }
        // Draw the sensor noise every substep whatever the rate, so runs at both rates share torque-noise draws.
        let noise: [f64; NX] = std::array::from_fn(|_| {
            scenario.disturbances.sensor_noise * rng_sensor.sample::<f64, _>(StandardNormal)
        });
        if i == 0 || at_plant_rate {
            let measured: State = std::array::from_fn(|c| x[c] + noise[c]);
            let wanted = match nmpc.as_mut() {
                Some(runner) => {
                    runner.step(if at_plant_rate { j } else { k }, &measured, reference)
                }
                None => {
                    // The integrators advance over the time to the next update.
                    let dt = if at_plant_rate { hp } else { reference.h };
                    let fb = controller.update(k, &measured, &r, &mut cstate, dt);
                    let ff = reference.controls[k];
                    [ff[0] + fb[0], ff[1] + fb[1]]
                }
            };
            u_cmd = rec.command(wanted);
            controller.commanded(&mut cstate, &measured, &u_cmd);
        }
        let w: [f64; 2] = std::array::from_fn(|_| {
            scenario.disturbances.torque_noise * rng_torque.sample::<f64, _>(StandardNormal)
        });
        let u_plant = [u_cmd[0] + w[0], u_cmd[1] + w[1]];
        rec.torque(hp, &u_cmd);
        let t_next = (j + 1) as f64 * hp;
        match plant.explicit_step(hp, &x, &u_plant) {
            Ok(next) if next.iter().all(|v| v.is_finite()) => x = next,
            Ok(_) => {
                rec.fell(t_next, FallCause::NotFinite);
                break;
            }
            Err(_) => {
                rec.fell(t, FallCause::NoStep);
                break;
            }
        }
        if j + 1 == m_steps {
            rec.state(t_next, &x, &reference.states[n]);
            if x[ALPHA].abs() > scenario.run.alpha_fall {
                rec.fell(t_next, FallCause::Tilt);
            }
        }
    }
    let mut run = rec.finish();
    run.timing = nmpc.map(|r| r.times);
    Ok(run)
}

/// Runs over seeds `seed .. seed + n` with their summary; `worst` is the worst
/// run and `median` the run of the median final position error.
#[derive(Debug, Clone)]
pub struct SeedRuns {
    /// Median and worst figures.
    pub summary: SeedSummary,
    /// The metrics of every run, in seed order.
    pub metrics: Vec<Metrics>,
    /// The worst run in full.
    pub worst: Run,
    /// The run whose final position error is the median (the lower of the
    /// two middle ones for an even number of seeds), in full.
    pub median: Run,
    /// The step solves of `nmpc` over every seed (`None` for the other controllers).
    pub timing: Option<wip_format::Timing>,
}

/// The threads the seeds of a run are spread over, `requested` at most the
/// seeds: for `nmpc` its own `threads` setting (0: one per core) when its
/// linear solver is thread-safe, and one with MUMPS (serialised anyway); for
/// the other controllers `requested`.
fn seed_threads(controller: &Controller, requested: usize, n: usize) -> usize {
    let t = match controller {
        Controller::Nmpc(d)
            if d.settings.solver == wip_plan::HorizonSolver::Riccati
                || d.settings.linear_solver.ipopt().is_thread_safe() =>
        {
            if d.settings.threads == 0 {
                std::thread::available_parallelism().map_or(1, |c| c.get())
            } else {
                d.settings.threads
            }
        }
        Controller::Nmpc(_) => 1,
        _ => requested,
    };
    t.clamp(1, n.max(1))
}

/// The most threads whose runs fit in [`MAX_RUNS_MEMORY`]: each thread
/// holds its current run and its worst, and the end the worst, the median
/// and one more (at least one thread; the plant-step bound keeps one run
/// under a quarter of it).
fn memory_threads(reference: &Reference, scenario: &Scenario) -> Result<usize, TrackError> {
    let run_bytes = plant_steps(reference, scenario)?.max(1) * RUN_BYTES_PER_STEP;
    Ok(((MAX_RUNS_MEMORY / run_bytes).saturating_sub(1) / 2).max(1))
}

/// What one thread of [`run_seeds_parallel`] brings back: per seed (by
/// index) its metrics and step times, and its worst run; or the first
/// failure of its seeds, with the seed's index.
type ThreadRuns = Result<
    (
        Vec<(usize, Metrics, Option<StepTimes>)>,
        Option<(usize, Run)>,
    ),
    (usize, TrackError),
>;

/// Simulate the seeds `indices` of `seeds`, keeping the worst run (the last
/// of equally bad ones).
fn simulate_some(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    seeds: &[u64],
    indices: impl Iterator<Item = usize>,
    stop: &AtomicBool,
) -> ThreadRuns {
    let mut out = Vec::new();
    let mut worst: Option<(usize, Run)> = None;
    for i in indices {
        if stop.load(Ordering::Relaxed) {
            return Err((i, TrackError::Interrupted { seeds: seeds.len() }));
        }
        let r = simulate(reference, controller, scenario, seeds[i]).map_err(|e| (i, e))?;
        out.push((i, r.metrics, r.timing.clone()));
        let replace = worst.as_ref().is_none_or(|(_, w)| {
            crate::metrics::compare_badness(&r.metrics, &w.metrics) != std::cmp::Ordering::Less
        });
        if replace {
            worst = Some((i, r));
        }
    }
    Ok((out, worst))
}

/// Run `n` seeds starting at the scenario's `seed`, at most [`MAX_SEEDS`]:
/// [`run_seeds_parallel`] on one thread (`nmpc` on the threads its settings ask for).
pub fn run_seeds(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    n: usize,
) -> Result<SeedRuns, TrackError> {
    run_seeds_parallel(reference, controller, scenario, n, 1)
}

/// Run `n` seeds starting at the scenario's `seed`, at most [`MAX_SEEDS`],
/// on up to `threads` threads (`nmpc`: see its `threads` setting).
///
/// Thread t runs the seeds t, t + T, t + 2T, ...: every run is deterministic
/// whatever thread runs it, so the result is a serial run's, bit for bit, and
/// so is the error of a failed run (the first in seed order). The runs are
/// streamed: only their metrics, the worst run so far and, at the end, the
/// median run (simulated again from its seed) are kept, so memory does not
/// grow with `n` beyond one [`Metrics`] per seed.
pub fn run_seeds_parallel(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    n: usize,
    threads: usize,
) -> Result<SeedRuns, TrackError> {
    let never = AtomicBool::new(false);
    run_seeds_until(reference, controller, scenario, n, threads, &never)
}

/// [`run_seeds_parallel`] that stops when `stop` is set: each thread looks
/// before every run and ends there, and the call returns
/// [`TrackError::Interrupted`] (a run under way finishes first: a caller
/// that gives up waiting frees the cores within one run).
pub fn run_seeds_until(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    n: usize,
    threads: usize,
    stop: &AtomicBool,
) -> Result<SeedRuns, TrackError> {
    if n == 0 || n > MAX_SEEDS {
        return Err(TrackError::Scenario {
            field: "seeds".into(),
            message: format!("{n} must be between 1 and {MAX_SEEDS}"),
        });
    }
    let seeds: Vec<u64> = (0..n as u64)
        .map(|i| scenario.run.seed.wrapping_add(i))
        .collect();
    let threads = seed_threads(controller, threads, n).min(memory_threads(reference, scenario)?);
    let parts: Vec<ThreadRuns> = if threads == 1 {
        vec![simulate_some(
            reference,
            controller,
            scenario,
            &seeds,
            0..n,
            stop,
        )]
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let seeds = &seeds;
                    scope.spawn(move || {
                        simulate_some(
                            reference,
                            controller,
                            scenario,
                            seeds,
                            (t..n).step_by(threads),
                            stop,
                        )
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        })
    };
    let mut per_seed: Vec<Option<(Metrics, Option<StepTimes>)>> = vec![None; n];
    let mut worst: Option<(usize, Run)> = None;
    let mut failure: Option<(usize, TrackError)> = None;
    for part in parts {
        let (runs, w) = match part {
            Ok(p) => p,
            Err((i, e)) => {
                if failure.as_ref().is_none_or(|(j, _)| i < *j) {
                    failure = Some((i, e));
                }
                continue;
            }
        };
        for (i, m, t) in runs {
            per_seed[i] = Some((m, t));
        }
        if let Some((i, r)) = w {
            // The last (by seed) of equally bad runs, as `summarise` picks it.
            let replace =
                worst.as_ref().is_none_or(|(j, w)| {
                    match crate::metrics::compare_badness(&r.metrics, &w.metrics) {
                        std::cmp::Ordering::Greater => true,
                        std::cmp::Ordering::Equal => i > *j,
                        std::cmp::Ordering::Less => false,
                    }
                });
            if replace {
                worst = Some((i, r));
            }
        }
    }
    if let Some((_, e)) = failure {
        return Err(e);
    }
    let per_seed: Vec<(Metrics, Option<StepTimes>)> = per_seed
        .into_iter()
        .map(|p| p.expect("every seed ran"))
        .collect();
    let metrics: Vec<Metrics> = per_seed.iter().map(|p| p.0).collect();
    let timing = StepTimes::summary(per_seed.iter().filter_map(|p| p.1.as_ref()));
    let worst = worst.map(|w| w.1);
    finish_seeds(
        reference, controller, scenario, &seeds, metrics, worst, timing,
    )
}

/// The summary, the worst run and the median run of runs over `seeds`
/// (`worst`: the worst run already in hand, if any).
fn finish_seeds(
    reference: &Reference,
    controller: &Controller,
    scenario: &Scenario,
    seeds: &[u64],
    metrics: Vec<Metrics>,
    worst: Option<Run>,
    timing: Option<wip_format::Timing>,
) -> Result<SeedRuns, TrackError> {
    let n = seeds.len();
    let summary = summarise(seeds, &metrics).expect("n ≥ 1 runs");
    let worst = match worst {
        Some(w) if w.seed == summary.worst_seed => w,
        _ => simulate(reference, controller, scenario, summary.worst_seed)?,
    };
    let median_seed = {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            metrics[a]
                .final_position_error
                .total_cmp(&metrics[b].final_position_error)
        });
        seeds[order[(n - 1) / 2]]
    };
    let median = if median_seed == worst.seed {
        worst.clone()
    } else {
        simulate(reference, controller, scenario, median_seed)?
    };
    Ok(SeedRuns {
        summary,
        metrics,
        worst,
        median,
        timing,
    })
}

/// The track result document (`wip-track/1`) of `run`: its series, its metrics
/// and, when several seeds ran, their summary.
pub fn track_document(
    controller: ControllerKind,
    scenario: &str,
    h: f64,
    substeps: usize,
    run: &Run,
    seeds: Option<&SeedSummary>,
) -> wip_format::Track {
    wip_format::Track {
        format: wip_format::TRACK_FORMAT.into(),
        controller,
        scenario: scenario.to_string(),
        seed: run.seed,
        h,
        plant_substeps: substeps,
        t: run.t.clone(),
        states: run.states.clone(),
        reference: run.reference.clone(),
        controls: run.controls.clone(),
        position_error: run.position_error.clone(),
        heading_error: run.heading_error.clone(),
        metrics: run.metrics,
        seeds: seeds.cloned(),
        timing: run.timing.as_ref().and_then(|t| StepTimes::summary([t])),
        actuator: Some(run.actuator),
        nmpc: run.nmpc,
    }
}
