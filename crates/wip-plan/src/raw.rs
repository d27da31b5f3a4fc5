//! The spec document as written: [`RawSpec`] mirrors the JSON exactly
//! (unknown fields are rejected, a field given twice too, every field is
//! named in errors), and [`parse_raw`] reads it with the line and column of
//! any error. [`crate::Spec::from_raw`] checks it.

use crate::error::SpecError;
pub use crate::headings::HeadingWinding;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::PathBuf;
use wip_format::{Bounds, HessianKind, InitKind, Obstacle};
use wip_model::{Formulation, Kinematics, ParamOverrides, Params};

/// `solver.options` as written, refusing a name given twice (serde's map would keep the last).
fn unique_options<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<serde_json::Map<String, serde_json::Value>, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = serde_json::Map<String, serde_json::Value>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object of IPOPT options (name: string or number)")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut out = serde_json::Map::new();
            while let Some(name) = map.next_key::<String>()? {
                if out.contains_key(&name) {
                    return Err(de::Error::custom(format!(
                        "duplicate option `{name}`: give each IPOPT option once"
                    )));
                }
                let value = map.next_value()?;
                out.insert(name, value);
            }
            Ok(out)
        }
    }
    d.deserialize_map(V)
}

/// A pose in the plane as written in a spec: `x`, `y` and a heading given as
/// `theta` (radians) or `theta_deg` (degrees). Headings are continuous:
/// −60° means θ = −π/3, not 300°.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawPose {
    /// Time in seconds (required for waypoints and the goal; ignored for the start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Heading (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// Heading (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
    /// Initial tilt (rad); start only. Default 0 (upright).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// The motion through this pose: a forward speed (m/s, with `omega`), or
    /// at the start also the rates `[vα, vφ1, vφ2]` (rad/s). Default: at rest
    /// at the start and the goal, free at waypoints.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<RawMotion>,
    /// Heading rate (rad/s, counter-clockwise) through this pose, with `v`
    /// (default 0 when `v` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// How near the plan must pass (waypoints only; default: exactly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<RawTolerance>,
}

/// A waypoint's `tolerance` as written: either part optional.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawTolerance {
    /// Largest distance from the waypoint's `(x, y)` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// Largest difference from the waypoint's heading (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_deg: Option<f64>,
}

/// A pose's `v`: a forward speed (m/s), or the start's three rates.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
#[serde(untagged)]
pub enum RawMotion {
    /// Forward speed along the heading (m/s).
    Speed(f64),
    /// Tilt and wheel rates `[vα, vφ1, vφ2]` (rad/s); the start only.
    Rates([f64; 3]),
}

/// What a pose's `v` may be, for messages.
const MOTION_FORMS: &str = "a forward speed in m/s (a number), or at the start the rates \
     [vα, vφ1, vφ2] in rad/s (a list of three numbers)";

impl<'de> Deserialize<'de> for RawMotion {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawMotion;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(MOTION_FORMS)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawMotion, E> {
                Ok(RawMotion::Speed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawMotion, E> {
                Ok(RawMotion::Speed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawMotion, E> {
                Ok(RawMotion::Speed(v as f64))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<RawMotion, A::Error> {
                let mut rates = [0.0; 3];
                for (i, r) in rates.iter_mut().enumerate() {
                    *r = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(RawMotion::Rates(rates))
            }
        }
        d.deserialize_any(V)
    }
}

/// The robot parameters of a spec: omitted (the default robot), inline, or a path to a JSON file.
///
/// Inline or in the file, any subset of MODEL.md's names may be given: the
/// others keep the default robot's values (as in `wip step`). Unknown names
/// are errors that list the known ones.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(untagged)]
pub enum ParamsSource {
    /// A path to a JSON file with the parameters, relative to the spec's folder.
    Path(PathBuf),
    /// The parameters inline (any subset; the others are the default robot's).
    Inline(ParamOverrides),
}

impl From<Params> for ParamsSource {
    fn from(p: Params) -> Self {
        ParamsSource::Inline(p.into())
    }
}

impl<'de> Deserialize<'de> for ParamsSource {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamsSource;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "the robot's parameters: an object with any of rw, dw, mw, mb, b, g, IWyy, \
                     IWzz, IBxx, IByy, IBzz (the others keep the default robot's values), \
                     or the path of a JSON file holding one",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ParamsSource, E> {
                Ok(ParamsSource::Path(PathBuf::from(v)))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ParamsSource, A::Error> {
                ParamOverrides::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(ParamsSource::Inline)
            }
        }
        d.deserialize_any(V)
    }
}

/// The spec's `bounds` as written: any subset of the three; each one left
/// out is the default robot's ([`Bounds::default`]).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawBounds {
    /// `|τ| ≤ tau_max` (N m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_max: Option<f64>,
    /// `|v| ≤ v_max` for the tilt and wheel rates (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
    /// `|α| ≤ alpha_max` (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_max: Option<f64>,
}

impl RawBounds {
    /// The bounds, each one left out the default robot's.
    pub fn resolve(&self) -> Bounds {
        let d = Bounds::default();
        Bounds {
            tau_max: self.tau_max.unwrap_or(d.tau_max),
            v_max: self.v_max.unwrap_or(d.v_max),
            alpha_max: self.alpha_max.unwrap_or(d.alpha_max),
        }
    }

    /// The names of the bounds left out (taken from the default robot).
    pub fn defaulted(&self) -> Vec<&'static str> {
        [
            ("tau_max", self.tau_max),
            ("v_max", self.v_max),
            ("alpha_max", self.alpha_max),
        ]
        .into_iter()
        .filter_map(|(n, v)| v.is_none().then_some(n))
        .collect()
    }

    fn is_empty(&self) -> bool {
        self.defaulted().len() == 3
    }
}

impl From<Bounds> for RawBounds {
    fn from(b: Bounds) -> Self {
        RawBounds {
            tau_max: Some(b.tau_max),
            v_max: Some(b.v_max),
            alpha_max: Some(b.alpha_max),
        }
    }
}

/// Solver settings of a spec.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// IPOPT's `tol` (default 1e-8).
    #[serde(default = "default_tol")]
    pub tol: f64,
    /// IPOPT's `max_iter` (default 500).
    #[serde(default = "default_max_iter")]
    pub max_iter: usize,
    /// Wall-clock limit of the solve in seconds (none by default). Unlike IPOPT's
    /// `max_cpu_time` it also counts time spent waiting, e.g. in slow callbacks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<f64>,
    /// The solver of the problem (default `ipopt`).
    #[serde(default, skip_serializing_if = "SolverBackend::is_default")]
    pub backend: SolverBackend,
    /// The linear solver of IPOPT's KKT systems (default `builtin`).
    #[serde(default, skip_serializing_if = "LinearSolverKind::is_default")]
    pub linear_solver: LinearSolverKind,
    /// Solve with the obstacle rows near the path only, check every row at
    /// the answer and solve again with the violated ones added (default
    /// `true`; the answer satisfies every row either way). `false` gives
    /// IPOPT all of them at once.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub screen_obstacles: bool,
    /// Solve with both models and, when the other model's plan is better
    /// (converged where this one is not, or a lower objective), warm-start
    /// this model from it (default `false`; `crate::cross`).
    #[serde(default, skip_serializing_if = "is_no")]
    pub cross_model: bool,
    /// Raw IPOPT options: name to string, integer or number. A name may be
    /// given once; only the options of [`crate::ALLOWED_OPTIONS`] are accepted,
    /// each within its range.
    #[serde(default, deserialize_with = "unique_options")]
    pub options: serde_json::Map<String, serde_json::Value>,
}

/// The solver of an optimal control problem, for plans (`solver.backend`,
/// `wip plan --solver`) and for `nmpc`'s horizons (`nmpc.solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverBackend {
    /// IPOPT with the spec's linear solver: the reference.
    #[default]
    Ipopt,
    /// The Riccati interior point of `wip-ocp`: the Newton step by a
    /// recursion over the stages. A horizon needs one model step per
    /// control period (`substeps` 1): held torques couple the controls of
    /// two stages.
    Riccati,
}

impl SolverBackend {
    fn is_default(&self) -> bool {
        *self == SolverBackend::Ipopt
    }
}

wip_model::named_choice!(SolverBackend, "solver", Ipopt => "ipopt", Riccati => "riccati");

/// Which linear solver IPOPT uses for its KKT systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverKind {
    /// The built-in `ipopt-kkt` solver: fast, linear in the horizon,
    /// interruptible, and thread-safe.
    #[default]
    Builtin,
    /// Debian's MUMPS: serialised across threads, and its analysis cannot be
    /// interrupted by a time limit or Ctrl-C.
    Mumps,
}

wip_model::named_choice!(LinearSolverKind, "linear solver", Builtin => "builtin", Mumps => "mumps");

impl LinearSolverKind {
    fn is_default(&self) -> bool {
        *self == LinearSolverKind::Builtin
    }

    /// The `ipopt` crate's choice.
    pub fn ipopt(self) -> ipopt::LinearSolver {
        match self {
            LinearSolverKind::Builtin => ipopt::LinearSolver::Builtin,
            LinearSolverKind::Mumps => ipopt::LinearSolver::Mumps,
        }
    }
}

fn default_tol() -> f64 {
    1e-8
}
fn yes() -> bool {
    true
}
fn is_yes(b: &bool) -> bool {
    *b
}
fn is_no(b: &bool) -> bool {
    !*b
}
fn default_max_iter() -> usize {
    500
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            tol: default_tol(),
            max_iter: default_max_iter(),
            time_limit: None,
            backend: SolverBackend::Ipopt,
            linear_solver: LinearSolverKind::Builtin,
            screen_obstacles: true,
            cross_model: false,
            options: Default::default(),
        }
    }
}

/// The spec exactly as written in JSON.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    /// Robot parameters (default: MODEL.md's robot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<ParamsSource>,
    /// Time step (s).
    pub h: f64,
    /// Start pose (upright at rest unless `alpha`/`v` are given).
    pub start: RawPose,
    /// Intermediate waypoints, strictly increasing in time.
    #[serde(default)]
    pub waypoints: Vec<RawPose>,
    /// Goal pose at the final time; the robot is upright at rest there.
    pub goal: RawPose,
    /// Bounds; each one left out is the default robot's (`tau_max` 0.1 N m,
    /// `v_max` 50 rad/s, `alpha_max` 0.5 rad).
    #[serde(default, skip_serializing_if = "RawBounds::is_empty")]
    pub bounds: RawBounds,
    /// Discs the robot must stay out of (none by default).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
    /// The robot's footprint radius for the obstacles' clearance (m; default
    /// `dw + rw`, the wheels' half track plus a wheel radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_radius: Option<f64>,
    /// Whether the final time is free (fixed by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
    /// The objective's weights (default: effort 1, time 0, the paper's (19)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveWeights>,
    /// Model of the dynamics constraints.
    #[serde(default)]
    pub model: Formulation,
    /// The wheel kinematics of the model (`"paper"` by default, or `"rolling"`).
    #[serde(default, skip_serializing_if = "Kinematics::is_paper")]
    pub kinematics: Kinematics,
    /// Second derivatives.
    #[serde(default)]
    pub hessian: HessianKind,
    /// Initial guess.
    #[serde(default)]
    pub init: InitKind,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// How pinned headings are wound: the winding nearest the path's own
    /// heading (default), or exactly as written.
    #[serde(default, skip_serializing_if = "HeadingWinding::is_default")]
    pub heading_winding: HeadingWinding,
    /// The multi-start over homotopy classes (default: see [`SearchSpec`]).
    #[serde(default, skip_serializing_if = "SearchSpec::is_empty")]
    pub search: SearchSpec,
}

/// The spec's `search`: how many initial guesses a solve starts from
/// (in parallel threads), keeping the best converged plan.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct SearchSpec {
    /// Starts: the spec's own initial guess and guesses along planar paths
    /// of other homotopy classes, 1 to [`crate::MAX_STARTS`]; default
    /// [`crate::DEFAULT_STARTS`] with obstacles, 1 without.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
}

impl SearchSpec {
    fn is_empty(&self) -> bool {
        self.starts.is_none()
    }
}

/// The spec's `timing`: with `free`, one time scale `s` in
/// `[min_scale, max_scale]` is a decision variable; every time of the spec
/// (waypoints, goal) is multiplied by it and every step lasts `s·h`, with the
/// number of steps fixed. With `"free": "per-segment"` each segment between
/// two consecutive pinned poses has its own scale in that range.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Which times are free (default: none).
    #[serde(default)]
    pub free: FreeTiming,
    /// Smallest time scale (default 0.25).
    #[serde(default = "default_min_scale")]
    pub min_scale: f64,
    /// Largest time scale (default 4).
    #[serde(default = "default_max_scale")]
    pub max_scale: f64,
}

/// Which times of a spec are decision variables (`timing.free`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FreeTiming {
    /// None: every step lasts `h` (`false`).
    #[default]
    Fixed,
    /// One time scale for the whole horizon (`true`).
    Whole,
    /// One time scale per segment between consecutive pinned poses (`"per-segment"`).
    PerSegment,
}

impl Serialize for FreeTiming {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            FreeTiming::Fixed => s.serialize_bool(false),
            FreeTiming::Whole => s.serialize_bool(true),
            FreeTiming::PerSegment => s.serialize_str("per-segment"),
        }
    }
}

impl<'de> Deserialize<'de> for FreeTiming {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FreeTiming;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "false (a fixed final time), true (one time scale) or \"per-segment\" \
                     (a time scale per segment between pinned poses)",
                )
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<FreeTiming, E> {
                Ok(if v {
                    FreeTiming::Whole
                } else {
                    FreeTiming::Fixed
                })
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<FreeTiming, E> {
                match v {
                    "per-segment" => Ok(FreeTiming::PerSegment),
                    _ => Err(de::Error::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

fn default_min_scale() -> f64 {
    0.25
}
fn default_max_scale() -> f64 {
    4.0
}

/// The spec's `objective`: `effort · Σ (s h)/2 |τ_k|² + time · s N h`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveWeights {
    /// Weight of the torque effort (default 1).
    #[serde(default = "one")]
    pub effort: f64,
    /// Weight of the final time (default 0; needs `timing.free`).
    #[serde(default)]
    pub time: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for ObjectiveWeights {
    fn default() -> Self {
        ObjectiveWeights {
            effort: 1.0,
            time: 0.0,
        }
    }
}

/// Parse JSON into a [`RawSpec`], naming the field path of any error and the line and column.
pub fn parse_raw(text: &str) -> Result<RawSpec, SpecError> {
    if text.trim().is_empty() {
        return Err(SpecError::Json {
            path: String::new(),
            line: 1,
            column: 1,
            message: "the spec is empty: expected a JSON object with `h`, `start` and `goal`"
                .into(),
        });
    }
    wip_format::json::read_located(text).map_err(|e| SpecError::Json {
        path: e.field,
        line: e.line,
        column: e.column,
        message: e.message,
    })
}

#[cfg(test)]
mod linear_solver_tests {
    use super::LinearSolverKind;

    #[test]
    fn linear_solver_names_are_its_serde_names_and_the_ipopt_choice_follows() {
        for k in LinearSolverKind::ALL {
            let serde_name = serde_json::to_value(k).unwrap();
            assert_eq!(serde_name.as_str(), Some(k.name()));
            assert_eq!(k.name().parse::<LinearSolverKind>(), Ok(k));
            assert_eq!(k.ipopt().name(), k.name());
        }
        let e = "ma27".parse::<LinearSolverKind>().unwrap_err();
        assert_eq!(
            (e.what, e.expected.as_str()),
            ("linear solver", "builtin, mumps")
        );
    }
}
