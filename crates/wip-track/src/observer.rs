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
//! measures and commands. A step whose error no torque explains by more than
//! `gate` (a push on the tilt) is skipped.
//!
//! With `adapt`, an iterated Kalman filter estimates `θ = (s_mb, s_b, d1, d2)`:
//! factors on the plan's body mass and arm and the torque bias, from the same
//! one-step prediction error, predicted with the estimated robot
//! (sensitivities to the factors by forward differences; measurement noise
//! `σ² B_v B_vᵀ` from the assumed torque noise plus a small velocity floor;
//! random walks on the bias, with the plain filter's bandwidth, and slowly on
//! the factors; outliers by their normalised innovation are skipped). The
//! command then also gets the offset `Δ` that makes the estimated robot's
//! velocities after the step equal the plan's robot's under the command,
//! `F_θ̂(x, u + Δ)_v ≈ F(x, u)_v` (least squares, Gauss–Newton): the
//! TVLQR, designed on the plan's robot, then drives a plant that looks like
//! that robot in the directions the wheels can reach.

use crate::error::TrackError;
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};
use wip_format::num::short;
use wip_model::state::{Control, State, NU, NX, VALPHA};
use wip_model::Model;

/// Default [`ObserverSettings::gate`] (rad/s).
const GATE: f64 = 0.5;
/// Prior standard deviation of the adapted factors on `mb` and `b`.
const ADAPT_PRIOR: f64 = 0.3;
/// Prior standard deviation of the torque bias (N m).
const BIAS_PRIOR: f64 = 0.01;
/// Random-walk standard deviation of the adapted factors per update.
const FACTOR_WALK: f64 = 0.01;
/// Largest normalised innovation `rᵀ S⁻¹ r` the adaptive filter accepts (3 degrees of freedom).
const NIS_GATE: f64 = 16.0;
/// Step of the finite-difference sensitivities to the factors.
const SENSITIVITY_STEP: f64 = 1e-4;
/// Velocity noise floor of the adaptive filter (rad/s): what no torque
/// explains (unmodelled effects, rounding) is trusted to this level.
const VELOCITY_FLOOR: f64 = 1e-2;
/// Gauss–Newton iterations of [`Dob::innovation`] (the residual is tiny after 3).
const GAUSS_NEWTON_ITERATIONS: usize = 3;

/// Settings of the disturbance observer (the scenario's `observer` object).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverSettings {
    /// Time constant `T` of the bias filter (s): longer averages the torque
    /// noise out better, shorter follows a mismatch that changes along the plan.
    pub time_constant: f64,
    /// Largest bias the observer may cancel, per wheel (N m, 0 to 1e6): a
    /// guard against a wild estimate. `None` (the default): half the plan's
    /// torque limit ([`crate::scale::OBSERVER_BIAS_SHARE`]; 0.05 N m for the
    /// paper's 0.1 N m).
    pub max_bias: Option<f64>,
    /// Skip a step whose prediction error no torque explains by more than this
    /// (rad/s, the norm over `vα, vφ1, vφ2`): a push on the tilt is not a torque
    /// bias, and folding it in kicks the estimate.
    pub gate: f64,
    /// Also estimate the plant's body mass `mb` and arm `b` (as factors on the
    /// plan's values) with a Kalman filter over `(s_mb, s_b, d1, d2)`, and make
    /// the command act on the estimated robot as it would on the plan's
    /// (see the module docs). Default false.
    pub adapt: bool,
    /// The torque noise σ the adaptive filter assumes (N m per wheel and step).
    pub torque_sigma: f64,
}

impl Default for ObserverSettings {
    /// `T = 0.5 s`, `max_bias` half the plan's torque limit (the time constants compared in the crate README's `tvlqr-dob` table).
    fn default() -> Self {
        ObserverSettings {
            time_constant: 0.5,
            max_bias: None,
            gate: GATE,
            adapt: false,
            torque_sigma: 0.005,
        }
    }
}

impl ObserverSettings {
    /// Check ranges; the error names the field.
    pub fn validate(&self) -> Result<(), TrackError> {
        let check = |field: &str, v: f64, low: f64, low_allowed: bool, high: f64, unit: &str| {
            let above = if low_allowed { v >= low } else { v > low };
            if v.is_finite() && above && v <= high {
                Ok(())
            } else {
                let sign = if low_allowed { "≥" } else { ">" };
                Err(TrackError::Scenario {
                    field: format!("observer.{field}"),
                    message: format!(
                        "{} must be {sign} {} and at most {high:e} {unit}",
                        short(v),
                        short(low)
                    ),
                })
            }
        };
        check(
            "time_constant",
            self.time_constant,
            0.0,
            false,
            MAX_TIME_CONSTANT,
            "s",
        )?;
        if let Some(m) = self.max_bias {
            check("max_bias", m, 0.0, true, wip_model::MAX_PARAM, "N m")?;
        }
        check(
            "torque_sigma",
            self.torque_sigma,
            0.0,
            false,
            crate::scenario::MAX_NOISE,
            "N m",
        )?;
        check("gate", self.gate, 0.0, false, MAX_GATE, "rad/s")?;
        Ok(())
    }
}

/// The longest time constant of the observer's filter (s).
const MAX_TIME_CONSTANT: f64 = 1e6;
/// The largest gate of the observer (rad/s).
const MAX_GATE: f64 = 1e6;

/// The observer, ready to run: the plan's model and the prediction step.
#[derive(Debug, Clone)]
pub struct Dob {
    model: Model,
    /// The plan's feedforward torques (the adaptive correction acts on the total command).
    feedforward: Vec<Control>,
    /// Time between two controller updates (s).
    pub dt: f64,
    /// Explicit steps of `dt / substeps` in one prediction (torque held).
    pub substeps: usize,
    /// The settings it was built with.
    pub settings: ObserverSettings,
    /// The largest bias it cancels (N m): the settings', else half the torque limit.
    pub max_bias: f64,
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
    /// The adaptive estimate: factors `(s_mb, s_b)` on the plan's `mb`, `b`
    /// and the filter's 4×4 covariance over `(s_mb, s_b, d1, d2)` (`None`
    /// until the first adaptive update).
    pub adapted: Option<([f64; 2], [[f64; 4]; 4])>,
}

impl Dob {
    /// An observer predicting with `model` (the plan's robot) over `dt` in
    /// `substeps` steps; `feedforward` are the plan's torques, `tau_max` the
    /// plan's torque limit (the default `max_bias` is half of it).
    pub fn new(
        model: Model,
        feedforward: Vec<Control>,
        dt: f64,
        substeps: usize,
        settings: ObserverSettings,
        tau_max: f64,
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
            feedforward,
            dt,
            substeps,
            settings,
            max_bias: settings
                .max_bias
                .unwrap_or(crate::scale::OBSERVER_BIAS_SHARE * tau_max),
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
            let (xs, bt) = self.predict(&self.model, x, &ud)?;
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

    /// The prediction `F(x, u)` over `dt` with `model` and its torque Jacobian.
    fn predict(
        &self,
        model: &Model,
        x: &State,
        u: &Control,
    ) -> Option<(State, SMatrix<f64, NX, NU>)> {
        let hs = self.dt / self.substeps as f64;
        let mut xs = *x;
        let mut bt = SMatrix::<f64, NX, NU>::zeros();
        for _ in 0..self.substeps {
            let (xn, a, b) = model.explicit_step_jacobians(hs, &xs, u).ok()?;
            bt = a * bt + b;
            xs = xn;
        }
        Some((xs, bt))
    }

    /// The prediction over `dt` with `model`, without Jacobians.
    fn predict_value(&self, model: &Model, x: &State, u: &Control) -> Option<State> {
        let hs = self.dt / self.substeps as f64;
        let mut xs = *x;
        for _ in 0..self.substeps {
            xs = model.explicit_step(hs, &xs, u).ok()?;
        }
        Some(xs)
    }

    /// The plan's robot with `mb`, `b` scaled by `s`.
    fn scaled_model(&self, s: &[f64; 2]) -> Option<Model> {
        let mut p = *self.model.params();
        p.mb *= s[0];
        p.b *= s[1];
        Model::new(p).ok()
    }

    /// With `adapt`, the robot as estimated so far: the plan's with `mb`
    /// and `b` scaled by the filter's factors (`None` before its first
    /// update, or without `adapt`). `nmpc` predicts with it.
    pub fn estimated_params(&self, state: &DobState) -> Option<wip_model::Params> {
        match (self.settings.adapt, state.adapted) {
            (true, Some((s, _))) => self.scaled_model(&s).map(|m| *m.params()),
            _ => None,
        }
    }

    /// The torque to add at plan node `k` to the feedback `fb` (the command
    /// is `τ*_k + fb`): minus the bias estimate and, when adapting, the offset
    /// that makes the estimated robot's velocities after the step those the
    /// plan's robot would have under the command (least squares, Gauss–Newton).
    pub fn correction(&self, state: &DobState, k: usize, x: &State, fb: &Control) -> Control {
        let mut c = [-state.bias[0], -state.bias[1]];
        if let (true, Some((s, _))) = (self.settings.adapt, state.adapted) {
            let ff = self.feedforward[k.min(self.feedforward.len() - 1)];
            let u = [ff[0] + fb[0], ff[1] + fb[1]];
            if let Some(delta) = self.matching_offset(&s, x, &u) {
                let m = self.max_bias;
                c[0] += delta[0].clamp(-m, m);
                c[1] += delta[1].clamp(-m, m);
            }
        }
        c
    }

    fn matching_offset(&self, s: &[f64; 2], x: &State, u: &Control) -> Option<Control> {
        let want = self.predict_value(&self.model, x, u)?;
        let model = self.scaled_model(s)?;
        let mut d = nalgebra::Vector2::<f64>::zeros();
        for _ in 0..2 {
            let ud = [u[0] + d[0], u[1] + d[1]];
            let (xs, bt) = self.predict(&model, x, &ud)?;
            let bv = bt.fixed_view::<3, NU>(VALPHA, 0).into_owned();
            let r = nalgebra::Vector3::from_fn(|i, _| want[VALPHA + i] - xs[VALPHA + i]);
            d += (bv.transpose() * bv).try_inverse()? * bv.transpose() * r;
        }
        d.iter().all(|v| v.is_finite()).then(|| [d[0], d[1]])
    }

    /// One iterated-Kalman update of `θ = (s_mb, s_b, d1, d2)` from the step
    /// `(x, u) → next` (Gauss–Newton on the prior plus this step's velocity
    /// error: the step is too nonlinear in the torque for a single linear update).
    fn observe_adaptive(&self, state: &mut DobState, x: &State, u: &Control, next: &State) {
        use nalgebra::{Matrix3, SMatrix, SVector};
        let (s, cov) = state.adapted.unwrap_or((
            [1.0, 1.0],
            std::array::from_fn(|i| {
                std::array::from_fn(|j| match (i == j, i < 2) {
                    (true, true) => ADAPT_PRIOR * ADAPT_PRIOR,
                    (true, false) => BIAS_PRIOR * BIAS_PRIOR,
                    _ => 0.0,
                })
            }),
        ));
        let prior = SVector::<f64, 4>::new(s[0], s[1], state.bias[0], state.bias[1]);
        let mut p = SMatrix::<f64, 4, 4>::from_fn(|i, j| cov[i][j]);
        let sw = self.settings.torque_sigma;
        // Random-walk bias with the plain filter's bandwidth; constant parameters.
        let qd = (sw * self.dt / self.settings.time_constant).powi(2);
        p[(2, 2)] += qd;
        p[(3, 3)] += qd;
        // A slow random walk on the factors too, so that one bad step cannot freeze them.
        p[(0, 0)] += FACTOR_WALK * FACTOR_WALK;
        p[(1, 1)] += FACTOR_WALK * FACTOR_WALK;
        let mut theta = prior;
        let mut p_new = p;
        for it in 0..GAUSS_NEWTON_ITERATIONS {
            let si = [theta[0], theta[1]];
            let ud = [u[0] + theta[2], u[1] + theta[3]];
            let Some((xs, phi)) = self.measurement_jacobian(&si, x, &ud) else {
                return;
            };
            let bv = phi.fixed_view::<3, 2>(0, 2).into_owned();
            let r = nalgebra::Vector3::from_fn(|i, _| next[VALPHA + i] - xs[VALPHA + i]);
            if it == 0 {
                // A push is not explained by any torque: skip it (as the plain filter does).
                let Some(ls) = (bv.transpose() * bv).try_inverse() else {
                    return;
                };
                if (r - bv * (ls * bv.transpose() * r)).norm() > self.settings.gate {
                    state.adapted = Some((s, cov));
                    return;
                }
            }
            let rm = bv * bv.transpose() * (sw * sw)
                + Matrix3::identity() * (VELOCITY_FLOOR * VELOCITY_FLOOR);
            let Some(inv) = (phi * p * phi.transpose() + rm).try_inverse() else {
                return;
            };
            // An outlier for the filter's own statistics: skip it.
            if it == 0 && (r.transpose() * inv * r)[0] > NIS_GATE {
                state.adapted = Some((s, cov));
                return;
            }
            let gain = p * phi.transpose() * inv;
            theta = prior + gain * (r - phi * (prior - theta));
            p_new = (SMatrix::<f64, 4, 4>::identity() - gain * phi) * p;
        }
        let p = (p_new + p_new.transpose()) * 0.5;
        if theta.iter().chain(p.iter()).any(|v| !v.is_finite()) {
            return;
        }
        let m = self.max_bias;
        state.bias = [theta[2].clamp(-m, m), theta[3].clamp(-m, m)];
        state.adapted = Some((
            [theta[0].clamp(0.5, 2.0), theta[1].clamp(0.5, 2.0)],
            std::array::from_fn(|i| std::array::from_fn(|j| p[(i, j)])),
        ));
    }

    /// The prediction with factors `s` under `u` and the Jacobian of its
    /// velocities with respect to `(s_mb, s_b, τ1, τ2)` (3×4; the factors by
    /// forward differences).
    fn measurement_jacobian(
        &self,
        s: &[f64; 2],
        x: &State,
        u: &Control,
    ) -> Option<(State, SMatrix<f64, 3, 4>)> {
        let model = self.scaled_model(s)?;
        let (xs, bt) = self.predict(&model, x, u)?;
        let mut phi = SMatrix::<f64, 3, 4>::zeros();
        for i in 0..2 {
            let mut sp = *s;
            sp[i] += SENSITIVITY_STEP;
            let xp = self.predict_value(&self.scaled_model(&sp)?, x, u)?;
            for row in 0..3 {
                phi[(row, i)] = (xp[VALPHA + row] - xs[VALPHA + row]) / SENSITIVITY_STEP;
            }
        }
        phi.fixed_view_mut::<3, 2>(0, 2)
            .copy_from(&bt.fixed_view::<3, NU>(VALPHA, 0));
        Some((xs, phi))
    }

    /// Fold the measurement `measured` into the estimate (using the previous
    /// measurement and command kept in `state`).
    pub fn observe(&self, state: &mut DobState, measured: &State) {
        if self.settings.adapt {
            if let Some((x, u)) = state.previous {
                self.observe_adaptive(state, &x, &u, measured);
            }
            return;
        }
        if let Some((x, u)) = state.previous {
            if let Some(inn) = self.innovation(&x, &u, measured) {
                if inn.unexplained > self.settings.gate {
                    // A push (or a wild excursion): not a torque, leave the estimate alone.
                    return;
                }
                let d = inn.torque;
                let g = (self.dt / self.settings.time_constant).min(1.0);
                let m = self.max_bias;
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
        let dob = Dob::new(
            model.clone(),
            vec![[0.0; 2]],
            0.05,
            1,
            ObserverSettings::default(),
            0.1,
        )
        .unwrap();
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
    fn the_adaptive_filter_finds_the_plants_mass_and_arm() {
        // Independent route: the "plant" is the explicit model with mb × 1.2 and
        // b × 1.1; steps from scattered tilted, moving states under scattered
        // torques (no noise) must lead the estimate to those factors.
        let plan = Params::default();
        let mut true_p = plan;
        true_p.mb *= 1.2;
        true_p.b *= 1.1;
        let plant = Model::new(true_p).unwrap();
        let settings = ObserverSettings {
            adapt: true,
            ..ObserverSettings::default()
        };
        let dob = Dob::new(
            Model::new(plan).unwrap(),
            vec![[0.0; 2]],
            0.05,
            1,
            settings,
            0.1,
        )
        .unwrap();
        let mut st = DobState::default();
        let mut seed = 12345u64;
        let mut uniform = || {
            // A small LCG: deterministic and independent of the crate's RNG use.
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let mut x = [0.0; NX];
            x[3] = 0.3 * uniform();
            x[6] = 1.0 * uniform();
            x[7] = 20.0 * uniform();
            x[8] = 20.0 * uniform();
            let u = [0.03 * uniform(), 0.03 * uniform()];
            // Some scattered states have no step (the tilt's quadratic has no root).
            let Ok(next) = plant.explicit_step(0.05, &x, &u) else {
                continue;
            };
            st.previous = Some((x, u));
            dob.observe(&mut st, &next);
        }
        let (s, _) = st.adapted.unwrap();
        assert!(
            (s[0] - 1.2).abs() < 0.02 && (s[1] - 1.1).abs() < 0.02,
            "{s:?}"
        );
        assert!(st.bias.iter().all(|b| b.abs() < 1e-3), "{:?}", st.bias);
    }

    /// The default largest bias is half the torque limit: 0.05 N m for the
    /// paper robot's 0.1 N m, 0.75 N m for a robot of 1.5 N m; a given one
    /// is kept.
    #[test]
    fn the_default_largest_bias_scales_with_the_torque_limit() {
        let dob = |settings: ObserverSettings, tau_max: f64| {
            let model = Model::new(Params::default()).unwrap();
            Dob::new(model, vec![[0.0; 2]], 0.05, 1, settings, tau_max).unwrap()
        };
        assert_eq!(dob(ObserverSettings::default(), 0.1).max_bias, 0.05);
        assert_eq!(dob(ObserverSettings::default(), 1.5).max_bias, 0.75);
        let given = ObserverSettings {
            max_bias: Some(0.02),
            ..ObserverSettings::default()
        };
        assert_eq!(dob(given, 1.5).max_bias, 0.02);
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
