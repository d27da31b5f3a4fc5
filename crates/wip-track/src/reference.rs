//! The reference to track: a planned motion (states, feedforward torques, the
//! planner's step and robot), built from the plan document of `wip-format`
//! (independent of the planner crate).

use crate::error::TrackError;
use wip_model::state::{Control, State, NX, STATE_NAMES};
use wip_model::{Model, Params};

/// A planned motion: `N + 1` states, `N` controls at step `h`, planned for `params`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The plan's time step (s).
    pub h: f64,
    /// Planned states `x_0 .. x_N`.
    pub states: Vec<State>,
    /// Planned torques `τ*_0 .. τ*_{N−1}` (the feedforward).
    pub controls: Vec<Control>,
    /// The robot the plan was made for (the controllers are designed on it).
    pub params: Params,
    /// What the plan was constrained by (from a plan document; `None` for a
    /// synthetic reference): the re-planning controller `nmpc` keeps to it.
    pub limits: Option<PlanLimits>,
}

/// The bounds, obstacles and model of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanLimits {
    /// The torque, rate and tilt bounds.
    pub bounds: wip_format::Bounds,
    /// The discs the plan keeps out of.
    pub obstacles: Vec<wip_format::Obstacle>,
    /// The robot's footprint radius of the clearance, when the plan has obstacles.
    pub robot_radius: Option<f64>,
    /// The model the plan was solved with.
    pub model: wip_model::Formulation,
}

impl Reference {
    /// The reference of a plan document (its step, states, torques and robot), checked.
    pub fn from_plan<S>(plan: &wip_format::Plan<S>) -> Result<Reference, TrackError> {
        let r = Reference {
            h: plan.h,
            states: plan.states.clone(),
            controls: plan.controls.clone(),
            params: plan.params,
            limits: Some(PlanLimits {
                bounds: plan.bounds,
                obstacles: plan.obstacles.clone(),
                robot_radius: plan.robot_radius,
                model: plan.model,
            }),
        };
        r.validate()?;
        Ok(r)
    }

    /// Check sizes, the step and that every number is finite; the error says where.
    pub fn validate(&self) -> Result<(), TrackError> {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(TrackError::Reference(format!(
                "h = {} must be positive and finite",
                self.h
            )));
        }
        if self.controls.is_empty() {
            return Err(TrackError::Reference(
                "the plan has no controls (N = 0)".into(),
            ));
        }
        if self.states.len() != self.controls.len() + 1 {
            return Err(TrackError::Reference(format!(
                "{} states for {} controls: expected N + 1 = {}",
                self.states.len(),
                self.controls.len(),
                self.controls.len() + 1
            )));
        }
        for (k, s) in self.states.iter().enumerate() {
            if let Some(i) = s.iter().position(|v| !v.is_finite()) {
                return Err(TrackError::Reference(format!(
                    "states[{k}][{i}] ({}) = {} is not finite",
                    STATE_NAMES[i], s[i]
                )));
            }
        }
        for (k, u) in self.controls.iter().enumerate() {
            if let Some(i) = u.iter().position(|v| !v.is_finite()) {
                return Err(TrackError::Reference(format!(
                    "controls[{k}][{i}] = {} is not finite",
                    u[i]
                )));
            }
        }
        self.params.validate()?;
        Ok(())
    }

    /// Number of steps `N`.
    pub fn n_steps(&self) -> usize {
        self.controls.len()
    }

    /// Duration `N h` (s).
    pub fn duration(&self) -> f64 {
        self.n_steps() as f64 * self.h
    }

    /// The planned state at node `k` plus a fraction `s ∈ [0, 1)` of the next step (linear interpolation).
    pub fn state_between(&self, k: usize, s: f64) -> State {
        let k = k.min(self.n_steps());
        if k == self.n_steps() || s == 0.0 {
            return self.states[k];
        }
        let (a, b) = (&self.states[k], &self.states[k + 1]);
        std::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
    }

    /// Largest `|x_{k+1} − F(x_k, τ*_k)|∞` of the explicit model with the plan's robot
    /// (how dynamically consistent the plan is); the error is a failed step.
    pub fn max_dynamics_residual(&self) -> Result<f64, TrackError> {
        let model = Model::new(self.params)?;
        let mut worst = 0.0f64;
        for k in 0..self.n_steps() {
            let next = model
                .explicit_step(self.h, &self.states[k], &self.controls[k])
                .map_err(|source| TrackError::ReferenceStep {
                    context: format!("the plan's step {k} cannot be taken"),
                    source,
                })?;
            for (a, b) in next.iter().zip(&self.states[k + 1]) {
                worst = worst.max((a - b).abs());
            }
        }
        Ok(worst)
    }

    /// A dynamically consistent reference for tests and demos: the explicit model
    /// driven from rest at `start = (x, y, θ)` by `controls` (the rollout's own states).
    pub fn from_rollout(
        params: Params,
        h: f64,
        start: [f64; 3],
        controls: Vec<Control>,
    ) -> Result<Reference, TrackError> {
        let model = Model::new(params)?;
        let mut x0 = [0.0; NX];
        x0[..3].copy_from_slice(&start);
        let states =
            model
                .rollout(h, &x0, &controls)
                .map_err(|source| TrackError::ReferenceStep {
                    context: "rollout of the synthetic reference".into(),
                    source,
                })?;
        Ok(Reference {
            h,
            states,
            controls,
            params,
            limits: None,
        })
    }
}

/// A dynamically consistent test reference of `n` steps at `h` for the robot
/// `params`: the explicit model, started upright at rest at `(1, 1, 0)`, driven
/// by the stationary rest LQR towards a setpoint that moves like a unicycle
/// (speed up to 0.5 m/s, turning up to 0.6 rad/s) during the first 75 % of the
/// horizon and then stops, so that the motion ends close to rest. The recorded
/// torques and states are the reference (a stand-in for a planner's output).
pub fn synthetic_reference(params: Params, h: f64, n: usize) -> Result<Reference, TrackError> {
    use crate::lqr::{design_rest_lqr, Weights};
    let model = Model::new(params)?;
    let rest = design_rest_lqr(&model, h, &Weights::default())?;
    let t_move = 0.75 * n as f64 * h;
    let bump = |t: f64| {
        if t <= 0.0 || t >= t_move {
            0.0
        } else {
            (std::f64::consts::PI * t / t_move).sin().powi(2)
        }
    };
    let mut x = [0.0; NX];
    x[0] = 1.0;
    x[1] = 1.0;
    let mut set: [f64; 3] = [1.0, 1.0, 0.0];
    let mut states = vec![x];
    let mut controls = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * h;
        let (v, w) = (
            0.5 * bump(t),
            0.6 * bump(t) * (2.0 * std::f64::consts::PI * t / t_move).cos(),
        );
        set[0] += h * v * set[2].cos();
        set[1] += h * v * set[2].sin();
        set[2] += h * w;
        let mut target = [0.0; NX];
        target[..3].copy_from_slice(&set);
        let (gain, _) = rest.gain_at(x[2]);
        let e = nalgebra::SVector::<f64, NX>::from_fn(|i, _| x[i] - target[i]);
        let u = -(gain * e);
        let u = [u[0].clamp(-0.08, 0.08), u[1].clamp(-0.08, 0.08)];
        x = model
            .explicit_step(h, &x, &u)
            .map_err(|source| TrackError::ReferenceStep {
                context: format!("synthetic reference, step {k}"),
                source,
            })?;
        states.push(x);
        controls.push(u);
    }
    Ok(Reference {
        h,
        states,
        controls,
        params,
        limits: None,
    })
}
