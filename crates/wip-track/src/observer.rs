//! A disturbance observer (DOB) for the time-varying LQR: it estimates the
//! torque that the plant receives on top of the command, from the prediction
//! error of the explicit model, and the controller cancels it.
//!
//! At each controller update the previous measured state `x_k` and the
//! command `u_k` sent then are stepped with the *plan's* robot,
//! `x̂_{k+1} = F(x_k, u_k)`. The positions and shape angles of the explicit
//! model are kinematic, so the prediction error lives in the velocity rows
//! `(vα, vφ1, vφ2)`. Its least-squares torque equivalent through the
//! velocity rows `B_v` of `∂F/∂u`,
//!
//! ```text
//! d_k = (B_vᵀ B_v)⁻¹ B_vᵀ (v_{k+1} − v̂_{k+1}),
//! ```
//!
//! is what the plant behaved as if it had received in addition to `u_k`: a
//! torque bias plus the torque-equivalent of the model mismatch (a heavier
//! body or a longer arm). It is low-pass filtered, `d̂ ← d̂ + (Δt/T)(d_k − d̂)`
//! (a steady-state Kalman filter of a random-walk bias seen through white
//! torque noise, with `T` setting the trade-off), and the command is
//! `u = τ* − K δx − d̂`. The observer knows nothing of the plant but what it
//! measures and commands.

use crate::error::TrackError;
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};
use wip_model::state::{Control, State, NU, NX, VALPHA};
use wip_model::Model;

/// Default [`ObserverSettings::gate`] (rad/s).
const GATE: f64 = 0.5;
/// Gauss–Newton iterations of [`Dob::innovation`] (the residual is tiny after 3).
const GAUSS_NEWTON_ITERATIONS: usize = 3;

/// Settings of the disturbance observer (the scenario's `observer` object).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverSettings {
    /// Time constant `T` of the bias filter (s): longer averages the torque
    /// noise out better, shorter follows a mismatch that changes along the plan.
    pub time_constant: f64,
    /// Largest bias the observer may cancel, per wheel (N m): a guard against
    /// a wild estimate.
    pub max_bias: f64,
    /// Skip a step whose prediction error no torque explains by more than this
    /// (rad/s, the norm over `vα, vφ1, vφ2`): a push on the tilt is not a torque
    /// bias, and folding it in kicks the estimate.
    pub gate: f64,
}

impl Default for ObserverSettings {
    /// `T = 0.5 s`, `max_bias = 0.05 N m` (see the crate README for the sweep).
    fn default() -> Self {
        ObserverSettings {
            time_constant: 0.5,
            max_bias: 0.05,
            gate: GATE,
        }
    }
}

impl ObserverSettings {
    /// Check ranges; the error names the field.
    pub fn validate(&self) -> Result<(), TrackError> {
        if !(self.time_constant.is_finite() && self.time_constant > 0.0) {
            return Err(TrackError::Scenario {
                field: "observer.time_constant".into(),
                message: format!("{} must be finite and > 0", self.time_constant),
            });
        }
        if !(self.max_bias.is_finite() && self.max_bias >= 0.0) {
            return Err(TrackError::Scenario {
                field: "observer.max_bias".into(),
                message: format!("{} must be finite and ≥ 0", self.max_bias),
            });
        }
        if !(self.gate.is_finite() && self.gate > 0.0) {
            return Err(TrackError::Scenario {
                field: "observer.gate".into(),
                message: format!("{} must be finite and > 0", self.gate),
            });
        }
        Ok(())
    }
}

/// The observer, ready to run: the plan's model and the prediction step.
#[derive(Debug, Clone)]
pub struct Dob {
    model: Model,
    /// Time between two controller updates (s).
    pub dt: f64,
    /// Explicit steps of `dt / substeps` in one prediction (torque held).
    pub substeps: usize,
    /// The settings it was built with.
    pub settings: ObserverSettings,
}

/// One step's prediction error seen by the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Innovation {
    /// The torque offset (N m, per wheel) that best explains the measured velocities.
    pub torque: Control,
    /// The velocity error no torque explains, `|v − v̂(u + d)|` (rad/s): a push
    /// on the tilt, or the part of a model mismatch the wheels cannot cancel.
    pub unexplained: f64,
}

/// What the observer remembers between updates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DobState {
    /// The previous measured state and the command sent then.
    pub previous: Option<(State, Control)>,
    /// The current bias estimate `d̂` (N m, per wheel).
    pub bias: Control,
}

impl Dob {
    /// An observer predicting with `model` (the plan's robot) over `dt` in `substeps` steps.
    pub fn new(
        model: Model,
        dt: f64,
        substeps: usize,
        settings: ObserverSettings,
    ) -> Result<Dob, TrackError> {
        settings.validate()?;
        if !(dt.is_finite() && dt > 0.0) || substeps == 0 {
            return Err(TrackError::Scenario {
                field: "observer".into(),
                message: format!("prediction step {dt} s in {substeps} substeps is not usable"),
            });
        }
        Ok(Dob {
            model,
            dt,
            substeps,
            settings,
        })
    }

    /// The torque-equivalent prediction error of one step from `(x, u)` to
    /// the measured `next`: the least-squares torque offset that makes the
    /// predicted velocities match, by Gauss–Newton (the step is nonlinear in
    /// the torque through the tilt's quadratic), and what it leaves
    /// unexplained. `None` when a prediction fails.
    pub fn innovation(&self, x: &State, u: &Control, next: &State) -> Option<Innovation> {
        let mut d = nalgebra::Vector2::<f64>::zeros();
        let mut unexplained = f64::INFINITY;
        for _ in 0..GAUSS_NEWTON_ITERATIONS {
            let ud = [u[0] + d[0], u[1] + d[1]];
            let (xs, bt) = self.predict(x, &ud)?;
            let bv = bt.fixed_view::<3, NU>(VALPHA, 0).into_owned();
            let r = nalgebra::Vector3::from_fn(|i, _| next[VALPHA + i] - xs[VALPHA + i]);
            let step = (bv.transpose() * bv).try_inverse()? * bv.transpose() * r;
            unexplained = (r - bv * step).norm();
            d += step;
        }
        (d.iter().all(|v| v.is_finite()) && unexplained.is_finite()).then(|| Innovation {
            torque: [d[0], d[1]],
            unexplained,
        })
    }

    /// The prediction `F(x, u)` over `dt` and its torque Jacobian.
    fn predict(&self, x: &State, u: &Control) -> Option<(State, SMatrix<f64, NX, NU>)> {
        let hs = self.dt / self.substeps as f64;
        let mut xs = *x;
        let mut bt = SMatrix::<f64, NX, NU>::zeros();
        for _ in 0..self.substeps {
            let (xn, a, b) = self.model.explicit_step_jacobians(hs, &xs, u).ok()?;
            bt = a * bt + b;
            xs = xn;
        }
        Some((xs, bt))
    }

    /// Fold the measurement `measured` into the estimate (using the previous
    /// measurement and command kept in `state`).
    pub fn observe(&self, state: &mut DobState, measured: &State) {
        if let Some((x, u)) = state.previous {
            if let Some(inn) = self.innovation(&x, &u, measured) {
                if inn.unexplained > self.settings.gate {
                    // A push (or a wild excursion): not a torque, leave the estimate alone.
                    return;
                }
                let d = inn.torque;
                let g = (self.dt / self.settings.time_constant).min(1.0);
                let m = self.settings.max_bias;
                for (b, di) in state.bias.iter_mut().zip(d) {
                    *b = (*b + g * (di - *b)).clamp(-m, m);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_model::Params;

    #[test]
    fn a_constant_torque_bias_is_recovered_from_the_prediction_error() {
        // Independent route: the plant really receives u + d; the innovation must return d.
        let model = Model::new(Params::default()).unwrap();
        let dob = Dob::new(model.clone(), 0.05, 1, ObserverSettings::default()).unwrap();
        let mut x = [0.0; NX];
        x[3] = 0.1;
        x[6] = -0.3;
        x[7] = 2.0;
        x[8] = 1.5;
        let u = [0.01, -0.02];
        let d = [0.003, -0.004];
        let next = model
            .explicit_step(0.05, &x, &[u[0] + d[0], u[1] + d[1]])
            .unwrap();
        let e = dob.innovation(&x, &u, &next).unwrap().torque;
        assert!(
            (e[0] - d[0]).abs() < 1e-10 && (e[1] - d[1]).abs() < 1e-10,
            "{e:?}"
        );
        // The filter converges to it.
        let mut st = DobState::default();
        for _ in 0..400 {
            st.previous = Some((x, u));
            dob.observe(&mut st, &next);
        }
        assert!((st.bias[0] - e[0]).abs() < 1e-12 && (st.bias[1] - e[1]).abs() < 1e-12);
    }

    #[test]
    fn settings_errors_name_the_field() {
        let s = ObserverSettings {
            time_constant: 0.0,
            ..ObserverSettings::default()
        };
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("observer.time_constant"));
    }
}
