//! The settings of `nmpc` (the scenario's `"nmpc"` object): the tracking
//! weights, the budget of a step's solve, the delay and the rest, checked.

use crate::error::TrackError;
use crate::lqr::{MAX_WEIGHT, MIN_TORQUE_WEIGHT};
use crate::observer::ObserverSettings;
use crate::scale::RobotScale;
use serde::{Deserialize, Serialize};
use wip_format::num::short;
use wip_model::state::{NU, NX};
use wip_model::Formulation;
use wip_plan::{HorizonSolver, LinearSolverKind};

/// When the computed torque is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Delay {
    /// At once: the solve is taken to be instantaneous.
    #[default]
    None,
    /// One control period later (computed from the previous measurement).
    OneStep,
}

/// Weights of the tracking objective, per second of horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NmpcWeights {
    /// State weights `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]` (≥ 0).
    pub q: [f64; NX],
    /// Torque weights `[τ1, τ2]` (> 0).
    pub r: [f64; NU],
    /// Terminal state weights on the horizon's last node, on top of `q` (≥ 0).
    pub terminal: [f64; NX],
    /// Arrival weights on the plan's final node while it lies within the
    /// horizon, on top of `q` (≥ 0): they pull the robot onto the goal at
    /// the plan's final time, as tvlqr's `terminal_pose` does.
    pub arrival: [f64; NX],
}

/// The weights of the tracking objective as a scenario gives them: those
/// left out (or `null`) are [`NmpcWeights::default`]'s scaled to the plan's
/// robot and bounds by Bryson's rule ([`crate::scale`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NmpcWeightSettings {
    /// As [`NmpcWeights::q`].
    pub q: Option<[f64; NX]>,
    /// As [`NmpcWeights::r`].
    pub r: Option<[f64; NU]>,
    /// As [`NmpcWeights::terminal`].
    pub terminal: Option<[f64; NX]>,
    /// As [`NmpcWeights::arrival`].
    pub arrival: Option<[f64; NX]>,
}

impl NmpcWeightSettings {
    /// The weights for a robot of sizes `scale`: the given ones as they
    /// are, the others the paper robot's defaults scaled.
    pub fn resolve(&self, scale: &RobotScale) -> NmpcWeights {
        let d = NmpcWeights::default();
        NmpcWeights {
            q: self.q.unwrap_or_else(|| scale.state_weights(d.q)),
            r: self.r.unwrap_or(d.r),
            terminal: self
                .terminal
                .unwrap_or_else(|| scale.state_weights(d.terminal)),
            arrival: self
                .arrival
                .unwrap_or_else(|| scale.state_weights(d.arrival)),
        }
    }
}

impl From<NmpcWeights> for NmpcWeightSettings {
    /// Every weight given.
    fn from(w: NmpcWeights) -> NmpcWeightSettings {
        NmpcWeightSettings {
            q: Some(w.q),
            r: Some(w.r),
            terminal: Some(w.terminal),
            arrival: Some(w.arrival),
        }
    }
}

impl Default for NmpcWeights {
    /// The paper robot's (a scenario's defaults are these scaled to the
    /// plan's robot: [`NmpcWeightSettings::resolve`]).
    /// Chosen by measurement on the paper's plan (crates/wip-track/README.md):
    /// `q = (3e4, 3e4, 3e3, 1e4, 0, 0, 100, 1, 1)`, `r = (1, 1)`, terminal ten
    /// seconds of the position and heading weights. Higher position weights
    /// cut the final error under mismatch further but make the robot fall
    /// after a push under mismatch and torque noise; lower tilt weights too.
    /// Arrival `(1e7, 1e7, 1e6, 0, …)` on the plan's final node: under
    /// mismatch + push 2 + noise at 20 Hz the worst final error of 20 seeds
    /// goes from 3.7e-2 to 5.7e-3 m (1e6 on the position: 9.0e-3 m), and
    /// every other scenario of the table ends as near or nearer, but sensor
    /// noise (3.6e-3 → 6.3e-3 m: the pull acts on noisy measurements).
    fn default() -> Self {
        NmpcWeights {
            q: [3e4, 3e4, 3e3, 1e4, 0.0, 0.0, 100.0, 1.0, 1.0],
            r: [1.0, 1.0],
            terminal: [3e5, 3e5, 3e4, 1e4, 0.0, 0.0, 100.0, 1.0, 1.0],
            arrival: [1e7, 1e7, 1e6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

/// How much one step's solve may take.
///
/// By default a number of IPOPT iterations only: a simulation study then
/// gives the same bits on any machine, under any load and on any number of
/// threads. A wall-clock limit is a real-time setting, asked for with
/// `seconds` or `period_share` (at most one of them): the torques then depend
/// on how fast the machine solves at that moment, and the track result
/// records it (`nmpc.budget`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NmpcBudget {
    /// IPOPT iterations of one step's solve (1 to 10000; default 25). At
    /// 20 Hz on mismatch + push 2 + noise 25 iterations left 4 of 3200
    /// steps unconverged against 28 with 10, the same errors.
    pub iterations: usize,
    /// Real time: a hard wall-clock limit of one step's solve (s, > 0, at
    /// most 3600); `null` (the default): none.
    pub seconds: Option<f64>,
    /// Real time: a wall-clock limit as this share of the control period
    /// (in (0, 1]), and a solve whose first iteration is not done by then
    /// may finish it up to [`FIRST_ITERATION_SHARE`](super::FIRST_ITERATION_SHARE) of the period (or the
    /// share, if larger); `null` (the default): none. 0.4 leaves a real
    /// control loop half the period for the rest of its work
    /// (crates/wip-track/README.md).
    pub period_share: Option<f64>,
}

impl Default for NmpcBudget {
    fn default() -> Self {
        NmpcBudget {
            iterations: 25,
            seconds: None,
            period_share: None,
        }
    }
}

impl NmpcBudget {
    /// Check the iterations and the real-time limits; errors name the field.
    pub fn validate(&self) -> Result<(), TrackError> {
        if self.iterations == 0 || self.iterations > 10_000 {
            return Err(field_err(
                "nmpc.budget.iterations",
                format!("{} must be between 1 and 10000", self.iterations),
            ));
        }
        if let Some(s) = self.seconds {
            if !(s.is_finite() && s > 0.0 && s <= 3600.0) {
                return Err(field_err(
                    "nmpc.budget.seconds",
                    format!("{} must be > 0 and at most 3600", short(s)),
                ));
            }
        }
        if let Some(f) = self.period_share {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return Err(field_err(
                    "nmpc.budget.period_share",
                    format!("{} must be in (0, 1]", short(f)),
                ));
            }
            if self.seconds.is_some() {
                return Err(field_err(
                    "nmpc.budget.period_share",
                    "give one wall-clock limit: `seconds` or `period_share`, not both",
                ));
            }
        }
        Ok(())
    }
}

/// The settings of `nmpc` (the scenario's `"nmpc"` object).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NmpcSettings {
    /// Length of the horizon (s; rounded to whole control periods);
    /// `null` (the default): [`DEFAULT_HORIZON`](super::DEFAULT_HORIZON) seconds, shortened to
    /// [`DEFAULT_HORIZON_MODEL_STEPS`](super::DEFAULT_HORIZON_MODEL_STEPS) model steps where it would have more.
    pub horizon: Option<f64>,
    /// Model steps per control period of the horizon problem, the torque
    /// held over them (1 to 1000); `null` (the default): the plant's step,
    /// `substeps` of them at the plan's rate and one at the plant's. With
    /// one step of the control period on a plant that steps finer, the
    /// prediction is that of a coarser robot: at the plan's rate on
    /// `substeps: 10` the robot fell (crates/wip-track/README.md).
    pub substeps: Option<usize>,
    /// Seconds at the start of the horizon predicted at the control period
    /// (`substeps` model steps each); after them one model step per plan
    /// step, on the plan's nodes (rounded to whole control periods, at
    /// least one; as long as the horizon or longer: all of it fine). Only
    /// the first torque is applied, so the far end of the horizon needs
    /// less resolution than its start: at 100 Hz a 1 s horizon with 0.25 s
    /// fine is 41 model steps instead of 100. `null`: the whole horizon at
    /// the control period. Absent (`None` here, the default):
    /// [`DEFAULT_FINE_HORIZON`](super::DEFAULT_FINE_HORIZON) at the plant's rate, where a period is a
    /// fraction of the plan's step, and `null` at the plan's rate, where the
    /// budget fits the whole horizon and the coarse steps would only cost
    /// arrival precision (at 20 Hz on a plant of 5 substeps 5.2e-5 m
    /// against 8.2e-7 m). With one model step a period at the plan's rate
    /// both are the same grid.
    #[serde(
        default,
        deserialize_with = "present",
        skip_serializing_if = "Option::is_none"
    )]
    pub fine_horizon: Option<Option<f64>>,
    /// Weights of the tracking objective (those left out scaled to the robot).
    pub weights: NmpcWeightSettings,
    /// The model of the horizon problem (default explicit).
    pub model: Formulation,
    /// The budget of one step's solve.
    pub budget: NmpcBudget,
    /// `none` or `one-step`.
    pub delay: Delay,
    /// The solver of the horizon problem: `ipopt` (with `linear_solver`)
    /// or `riccati` (the stage-wise interior point of `wip-ocp`, one model
    /// step per control period: `substeps` 1).
    pub solver: HorizonSolver,
    /// IPOPT's linear solver: `builtin` or `mumps`.
    pub linear_solver: LinearSolverKind,
    /// IPOPT's `tol` (default 1e-6: on the paper's plan 2 iterations a
    /// step against 3 at 1e-8, the nominal final error 2e-12 m either way).
    pub tol: f64,
    /// IPOPT's `mu_init` of the warm-started solves (default 1e-8).
    pub mu_init: f64,
    /// Steps the previous solution is followed after failed solves before `tvlqr` takes over.
    pub fallback_hold: usize,
    /// Offset-free tracking: the disturbance observer of `tvlqr-dob` (its
    /// settings, the same fields as the scenario's `observer`) estimates the
    /// torque the plant receives on top of the command, and the horizon
    /// problem predicts with it; with `adapt` it also estimates factors on
    /// `mb` and `b`, and the horizon and the delay's prediction use that
    /// robot (not the default: it helps where the mismatch is in `mb` and
    /// `b` and hurts where it is not, crates/wip-track/README.md); `null`:
    /// none. Default: the observer's defaults with a time constant of 0.1 s.
    pub observer: Option<ObserverSettings>,
    /// Threads the seeds of a run are spread over (0: one per core); with
    /// MUMPS the solves are serialised whatever this says.
    pub threads: usize,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        NmpcSettings {
            horizon: None,
            substeps: None,
            fine_horizon: None,
            weights: NmpcWeightSettings::default(),
            model: Formulation::Explicit,
            budget: NmpcBudget::default(),
            delay: Delay::None,
            solver: HorizonSolver::Ipopt,
            linear_solver: LinearSolverKind::Builtin,
            tol: 1e-6,
            mu_init: 1e-8,
            fallback_hold: 5,
            observer: Some(ObserverSettings {
                time_constant: 0.1,
                ..ObserverSettings::default()
            }),
            threads: 0,
        }
    }
}

/// A field that is present, `null` included: `Some(None)` for `null`
/// (absent fields take the struct's default).
fn present<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Option<f64>>, D::Error> {
    Option::<f64>::deserialize(d).map(Some)
}

pub(super) fn field_err(field: impl Into<String>, message: impl Into<String>) -> TrackError {
    TrackError::Scenario {
        field: field.into(),
        message: message.into(),
    }
}

impl NmpcSettings {
    /// Check every field; errors name it (`nmpc.weights.q[3]`).
    pub fn validate(&self) -> Result<(), TrackError> {
        if let Some(h) = self.horizon {
            if !(h.is_finite() && h > 0.0 && h <= 1000.0) {
                return Err(field_err(
                    "nmpc.horizon",
                    format!("{} must be > 0 and at most 1000 s", short(h)),
                ));
            }
        }
        if let Some(Some(h)) = self.fine_horizon {
            if !(h.is_finite() && h > 0.0 && h <= 1000.0) {
                return Err(field_err(
                    "nmpc.fine_horizon",
                    format!("{} must be > 0 and at most 1000 s", short(h)),
                ));
            }
        }
        if self.solver == HorizonSolver::Riccati
            && (self.budget.seconds.is_some() || self.budget.period_share.is_some())
        {
            let field = if self.budget.seconds.is_some() {
                "nmpc.budget.seconds"
            } else {
                "nmpc.budget.period_share"
            };
            return Err(field_err(
                field,
                "the riccati solver's budget is its iterations (nmpc.budget.iterations); \
                 a wall-clock limit needs \"solver\": \"ipopt\"",
            ));
        }
        let w = &self.weights.resolve(&RobotScale::paper());
        for (name, v) in [
            ("q", &w.q[..]),
            ("r", &w.r[..]),
            ("terminal", &w.terminal[..]),
            ("arrival", &w.arrival[..]),
        ] {
            // At most MAX_WEIGHT, as for the LQR designs: q = 1e300 made
            // every solve of a run fail (IPOPT's objective overflowed).
            if let Some(i) = v
                .iter()
                .position(|x| !(x.is_finite() && (0.0..=MAX_WEIGHT).contains(x)))
            {
                return Err(field_err(
                    format!("nmpc.weights.{name}[{i}]"),
                    format!("{} must be between 0 and {MAX_WEIGHT:e}", short(v[i])),
                ));
            }
        }
        if let Some(i) = w.r.iter().position(|x| *x < MIN_TORQUE_WEIGHT) {
            return Err(field_err(
                format!("nmpc.weights.r[{i}]"),
                format!(
                    "{} must be at least {MIN_TORQUE_WEIGHT:e} (a torque weight of 0 leaves the problem singular)",
                    short(w.r[i])
                ),
            ));
        }
        if let Some(m) = self.substeps {
            if !(1..=1000).contains(&m) {
                return Err(field_err(
                    "nmpc.substeps",
                    format!("{m} must be between 1 and 1000"),
                ));
            }
        }
        self.budget.validate()?;
        for (name, v) in [("nmpc.tol", self.tol), ("nmpc.mu_init", self.mu_init)] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(field_err(name, format!("{} must be in (0, 1)", short(v))));
            }
        }
        if let Some(o) = &self.observer {
            o.validate().map_err(|e| match e {
                TrackError::Scenario { field, message } => {
                    field_err(format!("nmpc.{field}"), message)
                }
                e => e,
            })?;
        }
        if self.threads > 1024 {
            return Err(field_err(
                "nmpc.threads",
                format!("{} must be at most 1024", self.threads),
            ));
        }
        Ok(())
    }
}
