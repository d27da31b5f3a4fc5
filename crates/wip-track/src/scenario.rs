//! The scenario file: which controller, which plant, which disturbances.
//!
//! ```json
//! {
//!   "controller": "tvlqr",
//!   "plant_scale": {"mb": 1.2, "b": 1.1},
//!   "torque_noise": 0.005, "sensor_noise": 0.0,
//!   "pushes": [{"t": 1.0, "d_valpha": 2.0}],
//!   "saturate": true, "tau_max": 0.1, "wheel_rate_max": 50,
//!   "substeps": 1, "controller_rate": "plan", "design_substeps": 1,
//!   "weights": {"q": null, "r": null, "qi": [0, 0],
//!               "final_phase": null, "terminal_pose": [0, 0, 0]},
//!   "observer": {"time_constant": 0.5, "max_bias": null, "gate": 0.5,
//!                "adapt": false, "torque_sigma": 0.005},
//!   "seed": 0, "seeds": 1, "alpha_fall": 0.5, "damping": 0.0,
//!   "nmpc": {"horizon": 2.0, "delay": "none", "budget": {"iterations": 25}}
//! }
//! ```
//!
//! Every field is optional (defaults below) and unknown fields are rejected;
//! errors name the field (`pushes[0].t`, `plant_scale.mb`, ...). Every
//! magnitude has a range a physical study stays inside ([`MAX_NOISE`],
//! [`MAX_PUSH`], [`PLANT_SCALE_RANGE`], `alpha_fall` ≤ π/2, ...): beyond them
//! the numbers overflowed and a run said "stays up" with a tilt of 1e80 rad.
//! Weights left out are scaled to the plan's robot ([`crate::scale`]).

use crate::error::TrackError;
use crate::lqr::WeightSettings;
use crate::nmpc::NmpcSettings;
use crate::observer::ObserverSettings;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use wip_format::num::short;
use wip_model::Params;

pub use wip_format::ControllerKind;

/// When the controller computes a new torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ControllerRate {
    /// Once per plan step (the torque is held over the plant's substeps).
    #[default]
    Plan,
    /// Every plant substep, with the gain of the enclosing plan node and the
    /// reference interpolated linearly between nodes.
    Plant,
}

/// A push: `d_valpha` (rad/s) added to the tilt rate at time `t` (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// When (s, from the start of the plan).
    pub t: f64,
    /// Tilt-rate change (rad/s).
    pub d_valpha: f64,
}

/// Largest number of seeds of one run (`seeds` in a scenario file, `wip track --seeds`).
pub const MAX_SEEDS: usize = 100_000;

/// Largest σ of the torque and sensor noises and of the observer's assumed
/// torque noise (N m, or the state's units): far beyond any actuator's
/// noise, and small enough that the arithmetic stays finite.
pub const MAX_NOISE: f64 = 1e3;

/// Largest push on the tilt rate, `|d_valpha|` (rad/s).
pub const MAX_PUSH: f64 = 1e3;

/// The factors `plant_scale` may put on a parameter: a plant a thousand
/// times off the plan's robot is another robot, not a mismatch.
pub const PLANT_SCALE_RANGE: (f64, f64) = (1e-3, 1e3);

/// Largest torque limit and wheel-rate limit of a scenario (N m, rad/s).
pub const MAX_ACTUATOR: f64 = wip_model::MAX_PARAM;

fn default_saturate() -> bool {
    true
}

fn default_substeps() -> usize {
    1
}
fn default_seeds() -> usize {
    1
}
fn default_alpha_fall() -> f64 {
    0.5
}

/// A closed-loop scenario: the plant, the disturbances, the controller's
/// design and the run settings. The file is flat (see the module docs; each
/// field belongs to one group, named as in the file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(from = "ScenarioFile", into = "ScenarioFile")]
pub struct Scenario {
    /// The robot being driven.
    pub plant: Plant,
    /// What disturbs it.
    pub disturbances: Disturbances,
    /// How the feedback is designed and run.
    pub design: Design,
    /// Name, seeds and the fall criterion.
    pub run: RunSettings,
}

/// The plant: the plan's robot scaled, its step and its actuators.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    /// Plant parameter = plan parameter × factor, by MODEL.md name (default: none).
    pub plant_scale: BTreeMap<String, f64>,
    /// Plant steps per plan step (default 1).
    pub substeps: usize,
    /// Clamp the commanded torques to `±tau_max`, as a real actuator does
    /// (default true; false: the unsaturated study, commands beyond the
    /// limit applied and counted).
    pub saturate: bool,
    /// The actuators' torque limit per wheel (N m; default: the plan's
    /// `bounds.tau_max`, else 0.1): what `saturate` clamps to, what the
    /// run counts steps over, and `nmpc`'s torque bound.
    pub tau_max: Option<f64>,
    /// The motors' wheel-rate limit `|vφ1|, |vφ2|` (rad/s) that `nmpc`'s
    /// horizon keeps to (default: the plan's `bounds.v_max`).
    pub wheel_rate_max: Option<f64>,
}

impl Default for Plant {
    fn default() -> Self {
        Plant {
            plant_scale: BTreeMap::new(),
            substeps: 1,
            saturate: true,
            tau_max: None,
            wheel_rate_max: None,
        }
    }
}

/// Disturbances: random torques, sensor noise, pushes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Disturbances {
    /// σ of the Gaussian torque disturbance added to each torque at every plant step (N m, default 0).
    pub torque_noise: f64,
    /// σ of the Gaussian noise added to every component of the measured state (default 0).
    pub sensor_noise: f64,
    /// Pushes on the tilt rate (default none).
    pub pushes: Vec<Push>,
}

/// The controller and its design.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Which feedback (default `tvlqr`).
    pub controller: ControllerKind,
    /// `plan` (default) or `plant`.
    pub controller_rate: ControllerRate,
    /// The discrete designs (`lqr-rest`, `tvlqr`) linearise this many explicit
    /// steps of `h / design_substeps` per plan step, torque held (default 1:
    /// the plan's own model). Set it to `substeps` to design for the finer plant.
    pub design_substeps: usize,
    /// Weights of the discrete designs (`lqr-rest`, `tvlqr`, `tvlqr-dob`;
    /// those left out scaled to the plan's robot, [`WeightSettings::resolve`]).
    pub weights: WeightSettings,
    /// The disturbance observer of `tvlqr-dob` (default [`ObserverSettings::default`]).
    pub observer: ObserverSettings,
    /// Viscous damping `d_v` of the paper's linear model used by `paper-lqr` (default 0).
    pub damping: f64,
    /// The settings of `nmpc` (default [`NmpcSettings::default`]).
    pub nmpc: NmpcSettings,
}

impl Default for Design {
    fn default() -> Self {
        Design {
            controller: ControllerKind::default(),
            controller_rate: ControllerRate::Plan,
            design_substeps: 1,
            weights: WeightSettings::default(),
            observer: ObserverSettings::default(),
            damping: 0.0,
            nmpc: NmpcSettings::default(),
        }
    }
}

/// The run: its name, its seeds, when the robot counts as fallen.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// A name for reports (default: the file's stem, filled in by the CLI).
    pub name: Option<String>,
    /// First seed of the random disturbances (default 0).
    pub seed: u64,
    /// Number of seeds to run (default 1).
    pub seeds: usize,
    /// The robot has fallen when `|α|` exceeds this (rad, default 0.5, at most π/2).
    pub alpha_fall: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            name: None,
            seed: 0,
            seeds: 1,
            alpha_fall: 0.5,
        }
    }
}

/// The scenario file as written: flat, every field optional (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    /// A name for reports (default: the file's stem, filled in by the CLI).
    #[serde(default)]
    name: Option<String>,
    /// `open-loop` | `paper-lqr` | `lqr-rest` | `tvlqr` | `tvlqr-dob` (default `tvlqr`).
    #[serde(default)]
    controller: ControllerKind,
    /// Plant parameter = plan parameter × factor, by MODEL.md name (default: none).
    #[serde(default)]
    plant_scale: BTreeMap<String, f64>,
    /// σ of the Gaussian torque disturbance added to each torque at every plant step (N m, default 0).
    #[serde(default)]
    torque_noise: f64,
    /// σ of the Gaussian noise added to every component of the measured state (default 0).
    #[serde(default)]
    sensor_noise: f64,
    /// Pushes on the tilt rate (default none).
    #[serde(default)]
    pushes: Vec<Push>,
    /// Clamp the commanded torques to `±tau_max` (default true).
    #[serde(default = "default_saturate")]
    saturate: bool,
    /// The actuators' torque limit (N m; default: the plan's bound, else 0.1).
    #[serde(default)]
    tau_max: Option<f64>,
    /// The motors' wheel-rate limit for `nmpc` (rad/s; default: the plan's `v_max`).
    #[serde(default)]
    wheel_rate_max: Option<f64>,
    /// Plant steps per plan step (default 1).
    #[serde(default = "default_substeps")]
    substeps: usize,
    /// `plan` (default) or `plant`.
    #[serde(default)]
    controller_rate: ControllerRate,
    /// The discrete designs (`lqr-rest`, `tvlqr`) linearise this many explicit
    /// steps of `h / design_substeps` per plan step, torque held (default 1:
    /// the plan's own model). Set it to `substeps` to design for the finer plant.
    #[serde(default = "default_substeps")]
    design_substeps: usize,
    /// Weights of the discrete designs (`lqr-rest`, `tvlqr`, `tvlqr-dob`; those left out scaled to the robot).
    #[serde(default)]
    weights: WeightSettings,
    /// The disturbance observer of `tvlqr-dob` (default [`ObserverSettings::default`]).
    #[serde(default)]
    observer: ObserverSettings,
    /// First seed of the random disturbances (default 0).
    #[serde(default)]
    seed: u64,
    /// Number of seeds to run (default 1).
    #[serde(default = "default_seeds")]
    seeds: usize,
    /// The robot has fallen when `|α|` exceeds this (rad, default 0.5).
    #[serde(default = "default_alpha_fall")]
    alpha_fall: f64,
    /// Viscous damping `d_v` of the paper's linear model used by `paper-lqr` (default 0).
    #[serde(default)]
    damping: f64,
    /// The settings of `nmpc` (default [`NmpcSettings::default`]).
    #[serde(default)]
    nmpc: NmpcSettings,
}

impl From<ScenarioFile> for Scenario {
    fn from(f: ScenarioFile) -> Scenario {
        Scenario {
            plant: Plant {
                plant_scale: f.plant_scale,
                substeps: f.substeps,
                saturate: f.saturate,
                tau_max: f.tau_max,
                wheel_rate_max: f.wheel_rate_max,
            },
            disturbances: Disturbances {
                torque_noise: f.torque_noise,
                sensor_noise: f.sensor_noise,
                pushes: f.pushes,
            },
            design: Design {
                controller: f.controller,
                controller_rate: f.controller_rate,
                design_substeps: f.design_substeps,
                weights: f.weights,
                observer: f.observer,
                damping: f.damping,
                nmpc: f.nmpc,
            },
            run: RunSettings {
                name: f.name,
                seed: f.seed,
                seeds: f.seeds,
                alpha_fall: f.alpha_fall,
            },
        }
    }
}

impl From<Scenario> for ScenarioFile {
    fn from(s: Scenario) -> ScenarioFile {
        let Scenario {
            plant: p,
            disturbances: d,
            design: c,
            run: r,
        } = s;
        ScenarioFile {
            name: r.name,
            controller: c.controller,
            plant_scale: p.plant_scale,
            torque_noise: d.torque_noise,
            sensor_noise: d.sensor_noise,
            pushes: d.pushes,
            saturate: p.saturate,
            tau_max: p.tau_max,
            wheel_rate_max: p.wheel_rate_max,
            substeps: p.substeps,
            controller_rate: c.controller_rate,
            design_substeps: c.design_substeps,
            weights: c.weights,
            observer: c.observer,
            seed: r.seed,
            seeds: r.seeds,
            alpha_fall: r.alpha_fall,
            damping: c.damping,
            nmpc: c.nmpc,
        }
    }
}

fn field_err(field: impl Into<String>, message: impl Into<String>) -> TrackError {
    TrackError::Scenario {
        field: field.into(),
        message: message.into(),
    }
}

impl Scenario {
    /// Parse a scenario from JSON and check it; errors name the field.
    pub fn from_json_str(s: &str) -> Result<Scenario, TrackError> {
        let sc: Scenario = wip_format::json::read_located::<ScenarioFile>(s)
            .map(Scenario::from)
            .map_err(TrackError::ScenarioJson)?;
        sc.validate()?;
        Ok(sc)
    }

    /// Check every field on its own (ranges, names); [`Scenario::check_against`] checks it against a plan.
    pub fn validate(&self) -> Result<(), TrackError> {
        let within = |field: &str, v: f64, high: f64, unit: &str| {
            if v.is_finite() && v >= 0.0 && v <= high {
                Ok(())
            } else {
                Err(field_err(
                    field,
                    format!("{} must be ≥ 0 and at most {high:e} {unit}", short(v)),
                ))
            }
        };
        let positive = |field: &str, v: f64, high: f64, unit: &str| {
            if v.is_finite() && v > 0.0 && v <= high {
                Ok(())
            } else {
                Err(field_err(
                    field,
                    format!("{} must be > 0 and at most {high:e} {unit}", short(v)),
                ))
            }
        };
        within(
            "torque_noise",
            self.disturbances.torque_noise,
            MAX_NOISE,
            "N m",
        )?;
        within(
            "sensor_noise",
            self.disturbances.sensor_noise,
            MAX_NOISE,
            "(state units)",
        )?;
        crate::lqr::check_damping(self.design.damping).map_err(|m| field_err("damping", m))?;
        if let Some(t) = self.plant.tau_max {
            positive("tau_max", t, MAX_ACTUATOR, "N m")?;
        }
        if let Some(v) = self.plant.wheel_rate_max {
            positive("wheel_rate_max", v, MAX_ACTUATOR, "rad/s")?;
        }
        if self.plant.substeps == 0 || self.plant.substeps > 10_000 {
            return Err(field_err(
                "substeps",
                format!("{} must be between 1 and 10000", self.plant.substeps),
            ));
        }
        if self.design.design_substeps == 0 || self.design.design_substeps > 1000 {
            return Err(field_err(
                "design_substeps",
                format!("{} must be between 1 and 1000", self.design.design_substeps),
            ));
        }
        if self.run.seeds == 0 || self.run.seeds > MAX_SEEDS {
            return Err(field_err(
                "seeds",
                format!("{} must be between 1 and {MAX_SEEDS}", self.run.seeds),
            ));
        }
        // Past π/2 the body lies on the ground: a bound of 1e300 let a run
        // "stay up" with a tilt of 1e80 rad.
        if !(self.run.alpha_fall.is_finite()
            && self.run.alpha_fall > 0.0
            && self.run.alpha_fall <= std::f64::consts::FRAC_PI_2)
        {
            return Err(field_err(
                "alpha_fall",
                format!(
                    "{} must be > 0 and at most π/2 rad (the body on the ground)",
                    short(self.run.alpha_fall)
                ),
            ));
        }
        for (i, p) in self.disturbances.pushes.iter().enumerate() {
            if !(p.t.is_finite() && p.t >= 0.0) {
                return Err(field_err(
                    format!("pushes[{i}].t"),
                    format!("{} must be finite and ≥ 0", short(p.t)),
                ));
            }
            if !(p.d_valpha.is_finite() && p.d_valpha.abs() <= MAX_PUSH) {
                return Err(field_err(
                    format!("pushes[{i}].d_valpha"),
                    format!("{} must be within ±{MAX_PUSH:e} rad/s", short(p.d_valpha)),
                ));
            }
        }
        self.design.weights.validate()?;
        self.design.observer.validate()?;
        self.design.nmpc.validate()?;
        self.plant_params(&Params::default())?;
        Ok(())
    }

    /// The plant's parameters: the plan's, scaled per `plant_scale`.
    pub fn plant_params(&self, plan: &Params) -> Result<Params, TrackError> {
        let mut p = *plan;
        let (low, high) = PLANT_SCALE_RANGE;
        for (name, &f) in &self.plant.plant_scale {
            if !(f.is_finite() && (low..=high).contains(&f)) {
                return Err(field_err(
                    format!("plant_scale.{name}"),
                    format!("{} must be between {low:e} and {high:e}", short(f)),
                ));
            }
            let slot = match name.as_str() {
                "rw" => &mut p.rw,
                "dw" => &mut p.dw,
                "mw" => &mut p.mw,
                "mb" => &mut p.mb,
                "b" => &mut p.b,
                "g" => &mut p.g,
                "IWyy" => &mut p.i_wyy,
                "IWzz" => &mut p.i_wzz,
                "IBxx" => &mut p.i_bxx,
                "IByy" => &mut p.i_byy,
                "IBzz" => &mut p.i_bzz,
                _ => return Err(field_err(
                    format!("plant_scale.{name}"),
                    "unknown parameter: expected one of rw dw mw mb b g IWyy IWzz IBxx IByy IBzz",
                )),
            };
            *slot *= f;
        }
        p.validate()
            .map_err(|e| field_err("plant_scale", format!("the scaled plant is invalid: {e}")))?;
        Ok(p)
    }

    /// The run's actuator: the torque limit (the scenario's `tau_max`, else
    /// the plan's bound, else the default 0.1 N m) and whether it clamps.
    pub fn actuator(&self, reference: &crate::Reference) -> wip_format::Actuator {
        let plan = reference
            .limits
            .as_ref()
            .map_or_else(wip_format::Bounds::default, |l| l.bounds);
        wip_format::Actuator {
            tau_max: self.plant.tau_max.unwrap_or(plan.tau_max),
            saturate: self.plant.saturate,
        }
    }

    /// Check the scenario against a plan of duration `duration` (s): pushes must fall inside it.
    pub fn check_against(&self, duration: f64) -> Result<(), TrackError> {
        for (i, p) in self.disturbances.pushes.iter().enumerate() {
            if p.t > duration {
                return Err(field_err(
                    format!("pushes[{i}].t"),
                    format!("{} s is after the end of the plan ({} s): the scenario does not match this plan", short(p.t), short(duration)),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reading_errors_carry_the_field_line_and_column() {
        let text = "{\n  \"seed\": 3,\n  \"pushes\": [{\"t\": 1, \"d_valpha\": 2}]\n}";
        for (edit, token, field) in [
            (("\"t\": 1", "\"t\": \"soon\""), "\"soon\"", "pushes[0].t"),
            (
                ("\"d_valpha\"", "\"d_valphax\""),
                "\"d_valphax\"",
                "pushes[0].d_valphax",
            ),
            (("3,", "3,,"), ",,", ""),
            (("]\n}", "]\n} {}"), "{}", ""),
        ] {
            let bad = text.replacen(edit.0, edit.1, 1);
            let at = bad.find(token).unwrap();
            let line = bad[..at].matches('\n').count() + 1;
            let column = at - bad[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
            match Scenario::from_json_str(&bad) {
                Err(TrackError::ScenarioJson(e)) => {
                    assert_eq!(e.field, field, "{bad}");
                    assert_eq!(e.line, line, "{bad}");
                    // serde_json points at the token's last character read.
                    assert!((column..=column + token.len()).contains(&e.column), "{e:?}");
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn defaults_and_a_full_file() {
        let s = Scenario::from_json_str("{}").unwrap();
        assert_eq!(s, Scenario::default());
        let s = Scenario::from_json_str(
            r#"{"controller":"paper-lqr","plant_scale":{"mb":1.2,"b":1.1},"torque_noise":0.005,
               "pushes":[{"t":1.0,"d_valpha":2.0}],"saturate":true,"tau_max":0.1,"substeps":10,
               "controller_rate":"plant","seed":3,"seeds":20,"alpha_fall":0.4}"#,
        )
        .unwrap();
        assert_eq!(s.design.controller, ControllerKind::PaperLqr);
        let p = s.plant_params(&Params::default()).unwrap();
        assert!((p.mb - 1.2 * Params::default().mb).abs() < 1e-15);
        assert_eq!(s.design.controller_rate, ControllerRate::Plant);
    }

    #[test]
    fn numbers_in_errors_are_short() {
        let e = Scenario::from_json_str(r#"{"torque_noise": -1e300}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("torque_noise") && e.contains("-1e300 must be ≥ 0"),
            "{e}"
        );
        let sc = Scenario::from_json_str(r#"{"pushes": [{"t": 1e300, "d_valpha": 1}]}"#).unwrap();
        let e = sc.check_against(8.0).unwrap_err().to_string();
        assert!(
            e.contains("1e300 s is after the end of the plan (8 s)"),
            "{e}"
        );
        assert!(e.len() < 200, "{e}");
    }

    /// Every magnitude of a scenario has a physical range; beyond it the
    /// numbers overflowed (`alpha_fall` 1e300 with torque noise: "stays up"
    /// at a tilt of 1.8e80 rad). The error names the field.
    #[test]
    fn magnitudes_beyond_their_physical_range_are_refused_naming_the_field() {
        let field_of = |json: &str| match Scenario::from_json_str(json) {
            Err(TrackError::Scenario { field, .. }) => field,
            other => panic!("{json}: {other:?}"),
        };
        for (json, field) in [
            (
                r#"{"alpha_fall": 1e300, "torque_noise": 0.1}"#,
                "alpha_fall",
            ),
            (r#"{"alpha_fall": 1.6}"#, "alpha_fall"),
            (r#"{"torque_noise": 1e300}"#, "torque_noise"),
            (r#"{"torque_noise": 1001}"#, "torque_noise"),
            (r#"{"sensor_noise": 1e300}"#, "sensor_noise"),
            (
                r#"{"pushes": [{"t": 1, "d_valpha": 1e300}]}"#,
                "pushes[0].d_valpha",
            ),
            (
                r#"{"pushes": [{"t": 1, "d_valpha": -1001}]}"#,
                "pushes[0].d_valpha",
            ),
            (r#"{"plant_scale": {"mb": 1e300}}"#, "plant_scale.mb"),
            (r#"{"plant_scale": {"IBzz": 1e-300}}"#, "plant_scale.IBzz"),
            (r#"{"tau_max": 1e300}"#, "tau_max"),
            (r#"{"wheel_rate_max": 0}"#, "wheel_rate_max"),
            (
                r#"{"observer": {"torque_sigma": 1e300}}"#,
                "observer.torque_sigma",
            ),
            (
                r#"{"observer": {"time_constant": 1e300}}"#,
                "observer.time_constant",
            ),
            (r#"{"observer": {"max_bias": 1e300}}"#, "observer.max_bias"),
            (r#"{"observer": {"gate": 1e300}}"#, "observer.gate"),
            (
                r#"{"weights": {"final_phase": {"duration": 1, "position_scale": 1e300}}}"#,
                "weights.final_phase.position_scale",
            ),
            (
                r#"{"weights": {"final_phase": {"duration": 1e300, "position_scale": 3}}}"#,
                "weights.final_phase.duration",
            ),
        ] {
            assert_eq!(field_of(json), field, "{json}");
        }
        // The ends of the ranges are accepted.
        for json in [
            r#"{"alpha_fall": 1.5707963267948966, "torque_noise": 1000, "sensor_noise": 1000}"#,
            r#"{"pushes": [{"t": 1, "d_valpha": -1000}], "plant_scale": {"mb": 1000, "b": 0.001}}"#,
            r#"{"weights": {"final_phase": {"duration": 1, "position_scale": 1e8}}}"#,
        ] {
            assert!(Scenario::from_json_str(json).is_ok(), "{json}");
        }
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (r#"{"controler":"tvlqr"}"#, "controler"),
            (r#"{"controller":"pid"}"#, "controller"),
            (r#"{"pushes":[{"t":"soon","d_valpha":1}]}"#, "pushes[0].t"),
            (r#"{"pushes":[{"t":1,"dv":1}]}"#, "dv"),
            (r#"{"plant_scale":{"mass":2}}"#, "plant_scale.mass"),
            (r#"{"plant_scale":{"mb":-1}}"#, "plant_scale.mb"),
            (r#"{"torque_noise":-0.1}"#, "torque_noise"),
            (r#"{"substeps":0}"#, "substeps"),
            (r#"{"design_substeps":0}"#, "design_substeps"),
            (r#"{"weights":{"q":[1,2,3],"r":[1,1]}}"#, "weights.q"),
            (r#"{"controller_rate":"fast"}"#, "controller_rate"),
            // Weights that overflow the Riccati iteration, a damping of 1e300.
            (
                r#"{"weights":{"q":[1e300,1,1,1,0,0,1,1,1]}}"#,
                "weights.q[0] (x): 1e300 must be between 0 and 1e12",
            ),
            (
                r#"{"weights":{"r":[1,1e-300]}}"#,
                "weights.r[1]: 1e-300 must be between 1e-12 and 1e12",
            ),
            (r#"{"weights":{"qi":[1e13,0]}}"#, "weights.qi[0]"),
            (r#"{"damping":1e300}"#, "damping: 1e300 must be at most 1e6"),
            (
                r#"{"nmpc":{"weights":{"q":[1e300,1,1,1,0,0,1,1,1]}}}"#,
                "nmpc.weights.q[0]: 1e300 must be between 0 and 1e12",
            ),
            (
                r#"{"nmpc":{"weights":{"r":[1e-300,1]}}}"#,
                "nmpc.weights.r[0]: 1e-300 must be at least 1e-12",
            ),
            (
                r#"{"observer":{"time_constant":-1}}"#,
                "observer.time_constant",
            ),
            (r#"{"observer":{"gain":1}}"#, "gain"),
            (r#"{"nmpc":{"horizon":-1}}"#, "nmpc.horizon"),
            (r#"{"nmpc":{"delay":"two-steps"}}"#, "nmpc.delay"),
            (
                r#"{"nmpc":{"weights":{"q":[1,1,1,1,0,0,1,1,-1]}}}"#,
                "nmpc.weights.q[8]",
            ),
            (r#"{"nmpc":{"weights":{"r":[1,0]}}}"#, "nmpc.weights.r[1]"),
            (
                r#"{"nmpc":{"budget":{"iterations":0}}}"#,
                "nmpc.budget.iterations",
            ),
            (
                r#"{"nmpc":{"budget":{"seconds":0}}}"#,
                "nmpc.budget.seconds",
            ),
            (r#"{"nmpc":{"model":"symplectic"}}"#, "nmpc.model"),
            (r#"{"nmpc":{"linear_solver":"ma27"}}"#, "nmpc.linear_solver"),
            (r#"{"nmpc":{"horizn":1}}"#, "horizn"),
            (
                r#"{"weights":{"terminal_pose":[1,-1,0]}}"#,
                "weights.terminal_pose[1]",
            ),
        ];
        for (json, field) in cases {
            let e = Scenario::from_json_str(json).unwrap_err().to_string();
            assert!(e.contains(field), "{json}: {e}");
        }
        let s = Scenario {
            disturbances: Disturbances {
                pushes: vec![Push {
                    t: 9.0,
                    d_valpha: 1.0,
                }],
                ..Default::default()
            },
            ..Scenario::default()
        };
        assert!(s
            .check_against(8.0)
            .unwrap_err()
            .to_string()
            .contains("pushes[0].t"));
    }
}
