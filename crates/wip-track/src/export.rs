//! A plan as a control law a robot's controller can run at its own rate
//! (what `wip export` writes; docs/EXPORT.md).
//!
//! The law is `τ_i = τ*_i − K_i (z_i − z*_i)` at `t_i = i h_c`, `h_c = 1 / rate`,
//! on the state `z = (x, y, θ, α, φL, φR, α̇, ωL, ωR)` with the wheels' physical
//! angles and angular speeds. It is built at the controller's step, not
//! interpolated:
//!
//! 1. the plan sampled at `t_i` (states interpolated between its nodes, each
//!    torque held over its step) is a first, inconsistent reference at `h_c`;
//! 2. the explicit model at `h_c`, from the plan's start, tracks it with a
//!    TVLQR designed along it on that step: its states and torques are the
//!    reference `(z*_i, τ*_i)`, which the model at `h_c` follows exactly;
//! 3. the gains `K_i` are the TVLQR designed along that reference on `h_c`
//!    ([`design_tvlqr`]); after the last row the stationary rest gain at the
//!    final pose holds the robot (`τ* = 0`).
//!
//! So a plant that is the model at `h_c` and starts on the plan follows the
//! reference with zero feedback, and the reference stays close to the plan
//! ([`ControlLaw::plan_deviation`]).

use crate::error::TrackError;
use crate::lqr::{design_tvlqr, Gain, Weights};
use crate::reference::Reference;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use wip_model::state::*;
use wip_model::{Kinematics, Model, Params};

/// The format tag of an exported law.
pub const EXPORT_FORMAT: &str = "wip-export/1";

/// Most rows an export may have (10 minutes at 1 kHz is 600 000).
pub const MAX_EXPORT_ROWS: usize = 2_000_000;

/// The names of the law's state `z`, in the order of a gain's columns.
pub const LAW_STATE: [&str; NX] = [
    "x",
    "y",
    "theta",
    "alpha",
    "phi_left",
    "phi_right",
    "alpha_dot",
    "wheel_left",
    "wheel_right",
];

/// Units of [`LAW_STATE`].
pub const LAW_STATE_UNITS: [&str; NX] = [
    "m", "m", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s",
];

/// Why a law cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The controller's rate cannot be used (it names the requirement).
    #[error("rate {rate} Hz: {requirement}")]
    Rate {
        /// The rate asked for (Hz).
        rate: f64,
        /// What it must satisfy.
        requirement: String,
    },
    /// The weights ask for integral action, which a state-feedback export cannot carry.
    #[error(
        "weights.qi = {qi:?}: the export is a state-feedback law without integrators; \
         give weights.qi = [0, 0]"
    )]
    Integrators {
        /// The integrators' weights.
        qi: [f64; 2],
    },
    /// The reference cannot be built at the controller's step.
    #[error(
        "the model at the controller's step cannot follow the plan: step {step} (t = {t} s): {source} \
         (with the torques kept within the limit; give the actuators' real limit with --tau-max, \
         or plan with a torque margin)"
    )]
    Step {
        /// The controller step.
        step: usize,
        /// Its time (s).
        t: f64,
        /// The model's error.
        #[source]
        source: wip_model::StepError,
    },
    /// The reference at the controller's step cannot follow the plan within
    /// the allowed distance (an aggressive plan at its torque bound).
    #[error(
        "at the controller's step the model strays {deviation:.3e} m from the plan (at t = {t:.3} s), \
         more than {max_deviation} m; {saturated} of its {steps} steps are at the torque limit \
         {tau_max} N m. Give the actuators' real limit (--tau-max), plan with a torque margin, \
         or allow more (--max-deviation)"
    )]
    Strays {
        /// The largest distance (m).
        deviation: f64,
        /// Where it is (s).
        t: f64,
        /// The distance allowed (m).
        max_deviation: f64,
        /// The torque limit the reference kept to (N m).
        tau_max: f64,
        /// Controller steps at that limit.
        saturated: usize,
        /// Controller steps in all.
        steps: usize,
    },
    /// A design failed.
    #[error(transparent)]
    Track(#[from] TrackError),
}

/// A time-varying state-feedback law at a controller's step, in the model's
/// variables (the document converts the wheels' to physical ones).
#[derive(Debug, Clone)]
pub struct ControlLaw {
    /// The robot (and its kinematics) of the plan.
    pub params: Params,
    /// The controller's step `h_c` (s).
    pub h: f64,
    /// Reference states `x*_0 .. x*_M` (the model's variables).
    pub states: Vec<State>,
    /// Feedforward torques `τ*_0 .. τ*_M` (N m; the last, 0, holds the final rest).
    pub feedforward: Vec<Control>,
    /// Gains `K_0 .. K_M` on `x − x*` (the last is the rest gain at the final pose).
    pub gains: Vec<Gain>,
    /// Largest distance of the reference's position from the plan's at the
    /// same time (m; the plan interpolated between its nodes).
    pub plan_deviation: f64,
    /// The torque limit the feedforward keeps to (N m; infinite without one).
    pub tau_max: f64,
}

/// Linear interpolation of per-node values `f(k)` (`k = 0..n`) at the
/// fractional node `pos`, held constant outside `[0, n]`.
fn interpolate<const D: usize>(n: usize, pos: f64, f: impl Fn(usize) -> [f64; D]) -> [f64; D] {
    if pos <= 0.0 {
        return f(0);
    }
    let k = pos.floor() as usize;
    if k >= n {
        return f(n);
    }
    let (a, b, s) = (f(k), f(k + 1), pos - k as f64);
    std::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
}

/// The plan sampled for a controller step `hc` at `t_i = i hc`: its poses,
/// tilt and wheel angles at `t_i`; its rates at `t_i + (hc − h)/2`; its
/// torque at `t_i + hc − h`.
///
/// The variational step is a staggered (symplectic Euler) one: a step's
/// rates `v_k` move the angles from `t_k` to `t_k + h`, so they are the rates
/// of `t_k + h/2`, and its torque `τ_k` changes them from `t_k + h/2` to
/// `t_k + 3h/2`, so it is the torque of `t_k + h`. Sampled at the times these
/// mean, the plan is nearly a trajectory of the model at `hc` (sampled all
/// at `t_i`, the paper task's reference at 100 Hz strayed 2 cm from its plan).
fn plan_at(reference: &Reference, hc: f64, i: usize) -> (State, Control) {
    let (h, n) = (reference.h, reference.n_steps());
    let t = i as f64 * hc;
    let node = |dt: f64| {
        let pos = (t + dt) / h;
        // A time on a node (to rounding) is that node's.
        if (pos - pos.round()).abs() < 1e-9 {
            pos.round()
        } else {
            pos
        }
    };
    let s = &reference.states;
    let pose: [f64; 6] = interpolate(n, node(0.0), |k| std::array::from_fn(|j| s[k][j]));
    let rates: [f64; 3] = interpolate(n, node(0.5 * (hc - h)), |k| {
        std::array::from_fn(|j| s[k][VALPHA + j])
    });
    // τ_k belongs to node k + 1; none before node 1 (the first is τ_0's) or after node N.
    let at = node(hc - h) + 1.0;
    let tau = if at > n as f64 + 1e-9 {
        [0.0, 0.0]
    } else {
        interpolate(n - 1, at - 1.0, |k| reference.controls[k])
    };
    let mut x = [0.0; NX];
    x[..6].copy_from_slice(&pose);
    x[VALPHA..].copy_from_slice(&rates);
    (x, tau)
}

/// Number of controller steps that cover the plan's duration `T` at `h_c`
/// (the last may end after `T`), checked against [`MAX_EXPORT_ROWS`].
fn controller_steps(reference: &Reference, rate: f64) -> Result<usize, ExportError> {
    let bad = |requirement: String| ExportError::Rate { rate, requirement };
    if !(rate.is_finite() && rate > 0.0) {
        return Err(bad("must be a positive number of hertz".into()));
    }
    let plan_rate = 1.0 / reference.h;
    if rate < plan_rate * (1.0 - 1e-9) {
        return Err(bad(format!(
            "must be at least the plan's rate, {} Hz (its step is {} s)",
            wip_format::num::short(plan_rate),
            wip_format::num::short(reference.h)
        )));
    }
    let steps = (reference.duration() * rate - 1e-9).ceil();
    if steps >= MAX_EXPORT_ROWS as f64 {
        return Err(bad(format!(
            "{} s at this rate is more than {MAX_EXPORT_ROWS} rows",
            wip_format::num::short(reference.duration())
        )));
    }
    Ok(steps.max(1.0) as usize)
}

/// The farthest the reference may stray from the plan by default (m).
pub const DEFAULT_MAX_DEVIATION: f64 = 0.05;

/// What the law is designed with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportSettings {
    /// The controller's rate (Hz), at least the plan's.
    pub rate: f64,
    /// The TVLQR weights (without integral action).
    pub weights: Weights,
    /// The actuators' limit the reference's torques keep to (N m); `None`:
    /// the plan's `tau_max` (unbounded for a reference without one).
    pub tau_max: Option<f64>,
    /// The farthest the reference may stray from the plan (m): further, the
    /// export is refused ([`ExportError::Strays`]).
    pub max_deviation: f64,
}

impl ExportSettings {
    /// At `rate` Hz with the default weights, the plan's torque bound and
    /// [`DEFAULT_MAX_DEVIATION`].
    pub fn new(rate: f64) -> ExportSettings {
        ExportSettings {
            rate,
            weights: Weights::default(),
            tau_max: None,
            max_deviation: DEFAULT_MAX_DEVIATION,
        }
    }
}

/// Step 2 of the module docs: the model at `first.h`, from `start`, tracking
/// `first` with the TVLQR designed along it, its torques within `±tau_max`.
fn track_at_controller_step(
    first: &Reference,
    start: State,
    weights: &Weights,
    tau_max: f64,
) -> Result<Reference, ExportError> {
    let pass = design_tvlqr(first, weights)?;
    let model = Model::new(first.params).map_err(TrackError::from)?;
    let m = first.n_steps();
    let mut states = Vec::with_capacity(m + 1);
    let mut controls = Vec::with_capacity(m);
    let mut x = start;
    states.push(x);
    for i in 0..m {
        let e = nalgebra::SVector::<f64, NX>::from_fn(|j, _| x[j] - first.states[i][j]);
        let fb = pass.gains[i] * e;
        let u = [first.controls[i][0] - fb[0], first.controls[i][1] - fb[1]]
            .map(|u| u.clamp(-tau_max, tau_max));
        x = model
            .explicit_step(first.h, &x, &u)
            .map_err(|source| ExportError::Step {
                step: i,
                t: i as f64 * first.h,
                source,
            })?;
        states.push(x);
        controls.push(u);
    }
    Ok(Reference {
        h: first.h,
        states,
        controls,
        params: first.params,
        limits: None,
    })
}

/// Design the law of `reference` with `settings` (see the module docs for
/// the three steps).
pub fn design_control_law(
    reference: &Reference,
    settings: &ExportSettings,
) -> Result<ControlLaw, ExportError> {
    let weights = &settings.weights;
    reference.validate()?;
    weights.validate()?;
    if weights.qi != [0.0, 0.0] {
        return Err(ExportError::Integrators { qi: weights.qi });
    }
    let m = controller_steps(reference, settings.rate)?;
    let h = 1.0 / settings.rate;
    let plan_tau_max = reference.limits.as_ref().map(|l| l.bounds.tau_max);
    let tau_max = settings.tau_max.or(plan_tau_max).unwrap_or(f64::INFINITY);
    // 1. The plan sampled at the controller's times.
    let sampled: Vec<(State, Control)> = (0..=m).map(|i| plan_at(reference, h, i)).collect();
    let first = Reference {
        h,
        states: sampled.iter().map(|s| s.0).collect(),
        controls: sampled[..m].iter().map(|s| s.1).collect(),
        params: reference.params,
        limits: None,
    };
    // 2. A reference the model at h follows exactly.
    let consistent = track_at_controller_step(&first, reference.states[0], weights, tau_max)?;
    let (plan_deviation, worst) = consistent
        .states
        .iter()
        .zip(&sampled)
        .map(|(a, (b, _))| (a[X] - b[X]).hypot(a[Y] - b[Y]))
        .zip(0..)
        .fold((0.0, 0), |a, (d, i)| if d > a.0 { (d, i) } else { a });
    if plan_deviation.is_nan() || plan_deviation > settings.max_deviation {
        let saturated = consistent
            .controls
            .iter()
            .filter(|u| u.iter().any(|v| v.abs() >= tau_max))
            .count();
        return Err(ExportError::Strays {
            deviation: plan_deviation,
            t: worst as f64 * h,
            max_deviation: settings.max_deviation,
            tau_max,
            saturated,
            steps: m,
        });
    }
    // 3. The gains along it, on the controller's step; the rest gain after it.
    let tv = design_tvlqr(&consistent, weights)?;
    let mut gains = tv.gains;
    gains.push(tv.terminal.gain_at(consistent.states[m][THETA]).0);
    let mut feedforward = consistent.controls;
    feedforward.push([0.0, 0.0]);
    Ok(ControlLaw {
        params: reference.params,
        h,
        states: consistent.states,
        feedforward,
        gains,
        plan_deviation,
        tau_max,
    })
}

/// The exported law as a document (`wip-export/1`): one entry per row in
/// each column, the wheels' angles, rates and gain columns physical
/// (docs/EXPORT.md). Readers keep it as typed data or JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportDocument {
    /// Always [`EXPORT_FORMAT`].
    pub format: String,
    /// The controller's rate (Hz).
    pub rate_hz: f64,
    /// The controller's step `1 / rate_hz` (s).
    pub h: f64,
    /// Rows `M + 1`: `M` steps of the motion, then the row that holds the final rest.
    pub n_rows: usize,
    /// The plan's wheel kinematics (`"paper"`: its wheel rates are half the
    /// physical ones written here).
    pub kinematics: Kinematics,
    /// The plan's robot.
    pub params: Params,
    /// The unit of every column (and of a gain's entries, `gain.<state>`).
    pub units: BTreeMap<String, String>,
    /// The order of a gain's columns: [`LAW_STATE`].
    pub state: Vec<String>,
    /// Largest distance of the reference from the plan (m).
    pub plan_deviation: f64,
    /// The torque limit the feedforward keeps to (N m; `null` without one):
    /// a controller saturates its commands there.
    #[serde(deserialize_with = "infinite_if_null")]
    pub tau_max: f64,
    /// Time (s).
    pub t: Vec<f64>,
    /// Position x (m).
    pub x: Vec<f64>,
    /// Position y (m).
    pub y: Vec<f64>,
    /// Heading (rad, counter-clockwise, continuous).
    pub theta: Vec<f64>,
    /// Forward speed (m/s).
    pub v: Vec<f64>,
    /// Heading rate (rad/s).
    pub omega: Vec<f64>,
    /// Tilt (rad, forward positive).
    pub alpha: Vec<f64>,
    /// Tilt rate (rad/s).
    pub alpha_dot: Vec<f64>,
    /// Left wheel angle (rad, physical, forward positive).
    pub phi_left: Vec<f64>,
    /// Right wheel angle (rad).
    pub phi_right: Vec<f64>,
    /// Left wheel's angular speed (rad/s, against the vertical, forward positive).
    pub wheel_left: Vec<f64>,
    /// Right wheel's angular speed (rad/s).
    pub wheel_right: Vec<f64>,
    /// Left motor's speed, wheel against body (rad/s): `wheel_left − alpha_dot`.
    pub motor_left: Vec<f64>,
    /// Right motor's speed (rad/s).
    pub motor_right: Vec<f64>,
    /// Left feedforward torque (N m).
    pub tau_left: Vec<f64>,
    /// Right feedforward torque (N m).
    pub tau_right: Vec<f64>,
    /// Per row, `K_i` (rows τL, τR; columns [`LAW_STATE`]).
    pub gain: Vec<[[f64; NX]; NU]>,
}

/// serde writes an infinite limit as `null`: read it back as infinity.
fn infinite_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// The columns of a row besides the gain: name, unit.
const COLUMNS: [(&str, &str); 16] = [
    ("t", "s"),
    ("x", "m"),
    ("y", "m"),
    ("theta", "rad"),
    ("v", "m/s"),
    ("omega", "rad/s"),
    ("alpha", "rad"),
    ("alpha_dot", "rad/s"),
    ("phi_left", "rad"),
    ("phi_right", "rad"),
    ("wheel_left", "rad/s"),
    ("wheel_right", "rad/s"),
    ("motor_left", "rad/s"),
    ("motor_right", "rad/s"),
    ("tau_left", "N m"),
    ("tau_right", "N m"),
];

/// The unit of a gain entry on a state component of unit `unit`.
fn gain_unit(unit: &str) -> String {
    match unit {
        "rad/s" => "N m s/rad".into(),
        u => format!("N m/{u}"),
    }
}

impl ControlLaw {
    /// The law's state `z` of a model state: the wheels' angles and rates physical.
    pub fn law_state(params: &Params, x: &State) -> State {
        let s = params.physical_wheel_scale();
        let mut z = *x;
        for j in [PHI1, PHI2, VPHI1, VPHI2] {
            z[j] *= s;
        }
        z
    }

    /// The gain on the law's state `z` of a gain on the model's state.
    pub fn law_gain(params: &Params, k: &Gain) -> [[f64; NX]; NU] {
        let s = params.physical_wheel_scale();
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let wheel = [PHI1, PHI2, VPHI1, VPHI2].contains(&j);
                if wheel {
                    k[(i, j)] / s
                } else {
                    k[(i, j)]
                }
            })
        })
    }

    /// The document of the law (`wip-export/1`).
    pub fn document(&self) -> ExportDocument {
        let p = &self.params;
        let rows = self.states.len();
        let z: Vec<State> = self.states.iter().map(|x| Self::law_state(p, x)).collect();
        let col = |f: &dyn Fn(usize) -> f64| (0..rows).map(f).collect::<Vec<f64>>();
        let body = |i: usize| p.body_velocity(self.states[i][VPHI1], self.states[i][VPHI2]);
        let mut units: BTreeMap<String, String> = COLUMNS
            .iter()
            .map(|(n, u)| (n.to_string(), u.to_string()))
            .collect();
        for (name, unit) in LAW_STATE.iter().zip(LAW_STATE_UNITS) {
            units.insert(format!("gain.{name}"), gain_unit(unit));
        }
        ExportDocument {
            format: EXPORT_FORMAT.into(),
            rate_hz: 1.0 / self.h,
            h: self.h,
            n_rows: rows,
            kinematics: p.kinematics,
            params: *p,
            units,
            state: LAW_STATE.iter().map(|s| s.to_string()).collect(),
            plan_deviation: self.plan_deviation,
            tau_max: self.tau_max,
            t: col(&|i| i as f64 * self.h),
            x: col(&|i| z[i][X]),
            y: col(&|i| z[i][Y]),
            theta: col(&|i| z[i][THETA]),
            v: col(&|i| body(i).0),
            omega: col(&|i| body(i).1),
            alpha: col(&|i| z[i][ALPHA]),
            alpha_dot: col(&|i| z[i][VALPHA]),
            phi_left: col(&|i| z[i][PHI1]),
            phi_right: col(&|i| z[i][PHI2]),
            wheel_left: col(&|i| z[i][VPHI1]),
            wheel_right: col(&|i| z[i][VPHI2]),
            motor_left: col(&|i| z[i][VPHI1] - z[i][VALPHA]),
            motor_right: col(&|i| z[i][VPHI2] - z[i][VALPHA]),
            tau_left: col(&|i| self.feedforward[i][0]),
            tau_right: col(&|i| self.feedforward[i][1]),
            gain: self.gains.iter().map(|k| Self::law_gain(p, k)).collect(),
        }
    }
}

impl ExportDocument {
    /// The CSV header: every column as `name_unit` (`t_s`, `tau_left_Nm`,
    /// `K_left_wheel_right_Nms_per_rad`), the gain's entries row by row.
    pub fn csv_header() -> String {
        let unit = |u: &str| u.replace(' ', "").replace('/', "_per_");
        let mut names: Vec<String> = COLUMNS
            .iter()
            .map(|(n, u)| format!("{n}_{}", unit(u)))
            .collect();
        for side in ["left", "right"] {
            for (name, u) in LAW_STATE.iter().zip(LAW_STATE_UNITS) {
                names.push(format!("K_{side}_{name}_{}", unit(&gain_unit(u))));
            }
        }
        names.join(",")
    }

    /// The document as CSV: the header of [`ExportDocument::csv_header`], one
    /// row per controller step, numbers that read back to the same bits.
    pub fn to_csv(&self) -> String {
        let mut out = Self::csv_header();
        out.push('\n');
        let columns = [
            &self.t,
            &self.x,
            &self.y,
            &self.theta,
            &self.v,
            &self.omega,
            &self.alpha,
            &self.alpha_dot,
            &self.phi_left,
            &self.phi_right,
            &self.wheel_left,
            &self.wheel_right,
            &self.motor_left,
            &self.motor_right,
            &self.tau_left,
            &self.tau_right,
        ];
        for i in 0..self.n_rows {
            let values = columns
                .iter()
                .map(|c| c[i])
                .chain(self.gain[i].iter().flatten().copied());
            let row: Vec<String> = values.map(wip_format::num::csv).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// Row `i`'s reference state `z*_i`, in [`LAW_STATE`] order.
    pub fn reference_state(&self, i: usize) -> State {
        [
            self.x[i],
            self.y[i],
            self.theta[i],
            self.alpha[i],
            self.phi_left[i],
            self.phi_right[i],
            self.alpha_dot[i],
            self.wheel_left[i],
            self.wheel_right[i],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::synthetic_reference;

    #[test]
    fn the_reference_is_the_models_at_the_controllers_step_and_near_the_plan() {
        let plan = synthetic_reference(Params::default(), 0.05, 60).unwrap();
        let law = design_control_law(&plan, &ExportSettings::new(100.0)).unwrap();
        assert_eq!(law.states.len(), 301); // 3 s at 100 Hz, and the final row
        let model = Model::new(plan.params).unwrap();
        for i in 0..law.states.len() - 1 {
            let next = model
                .explicit_step(law.h, &law.states[i], &law.feedforward[i])
                .unwrap();
            assert_eq!(next, law.states[i + 1], "step {i}");
        }
        assert!(law.plan_deviation < 0.01, "{}", law.plan_deviation);
        // On the plan's nodes the reference is near the plan's states.
        for k in 0..=60 {
            let d = (law.states[5 * k][X] - plan.states[k][X])
                .hypot(law.states[5 * k][Y] - plan.states[k][Y]);
            assert!(d <= law.plan_deviation + 1e-15);
        }
    }

    #[test]
    fn rates_slower_than_the_plan_or_integrators_are_refused() {
        let plan = synthetic_reference(Params::default(), 0.05, 20).unwrap();
        for rate in [10.0, 0.0, f64::NAN, 1e12] {
            assert!(matches!(
                design_control_law(&plan, &ExportSettings::new(rate)),
                Err(ExportError::Rate { .. })
            ));
        }
        let integral = ExportSettings {
            weights: Weights {
                qi: [1.0, 0.0],
                ..Weights::default()
            },
            ..ExportSettings::new(20.0)
        };
        assert!(matches!(
            design_control_law(&plan, &integral),
            Err(ExportError::Integrators { .. })
        ));
    }

    #[test]
    fn physical_wheel_columns_and_gains_describe_the_same_law() {
        // τ = −K (x − x*) in the model's variables equals −K_z (z − z*) in the law's.
        for kinematics in Kinematics::ALL {
            let p = Params {
                kinematics,
                ..Params::default()
            };
            let plan = synthetic_reference(p, 0.05, 20).unwrap();
            let law = design_control_law(&plan, &ExportSettings::new(40.0)).unwrap();
            let doc = law.document();
            let mut x = law.states[7];
            x[VPHI1] += 0.3;
            x[PHI2] -= 0.1;
            x[ALPHA] += 0.02;
            let e = nalgebra::SVector::<f64, NX>::from_fn(|j, _| x[j] - law.states[7][j]);
            let model_u = law.gains[7] * e;
            let z = ControlLaw::law_state(&p, &x);
            let zr = doc.reference_state(7);
            for i in 0..NU {
                let u: f64 = (0..NX).map(|j| doc.gain[7][i][j] * (z[j] - zr[j])).sum();
                assert!((u - model_u[i]).abs() < 1e-12 * model_u[i].abs().max(1.0));
            }
            let (v, _) = p.body_velocity(x[VPHI1], x[VPHI2]);
            assert!((p.rw * (z[VPHI1] + z[VPHI2]) / 2.0 - v).abs() < 1e-12);
        }
    }
}
