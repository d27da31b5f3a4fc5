//! The waypoint spec: what the user writes (JSON), and its validated form.
//!
//! A spec is parsed in two stages. [`RawSpec`] mirrors the JSON exactly
//! (unknown fields are rejected, every field is named in errors); [`Spec`] is
//! the checked problem: node indices for every waypoint, headings in radians,
//! parameters loaded, bounds checked against the start and goal, and the
//! obviously impossible rejected before any solve.

use crate::error::SpecError;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};
use wip_format::num::{grid_time, short};
pub use wip_format::{Bounds, HessianKind, InitKind, NodePose, Obstacle, Tolerance};
pub use wip_model::Formulation;
use wip_model::{Kinematics, ModelError, ParamOverrides, Params};

/// Times that must land on the grid may miss it by this much (seconds).
pub const GRID_TOLERANCE: f64 = 1e-9;
/// Largest horizon accepted, in steps: beyond it the NLP would not fit in memory sensibly.
pub const MAX_STEPS: usize = 200_000;
/// Largest `|x|`, `|y|` (m) of a pinned pose: beyond it the dynamics lose
/// every digit of a step (1e308 cost seconds per iteration and ended with a
/// residual of 1e308).
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest `|θ|` (rad) of a pinned pose (headings are continuous, so many turns are allowed).
pub const MAX_HEADING: f64 = 1e6;
/// Largest time limit (s) of a solve, `solver.time_limit` or `--time-limit`: about 11.6 days.
pub const MAX_TIME_LIMIT: f64 = 1e6;

/// Raw IPOPT options a spec may not set, and why: each would make the solver
/// read or write a file of its own choosing, outside the tool's checked,
/// atomic inputs and outputs, or load a library into the process.
pub const REFUSED_OPTIONS: &[(&str, &str)] = &[
    (
        "output_file",
        "it makes IPOPT write a file of its own, not atomically and unchecked; \
         `wip plan --ipopt-log FILE` writes IPOPT's log as a checked, atomic output",
    ),
    (
        "file_print_level",
        "it only sets the level of `output_file`, which is refused",
    ),
    (
        "option_file_name",
        "it makes IPOPT read options from another file; give them in `solver.options`",
    ),
    (
        "hsllib",
        "it makes IPOPT load a shared library of that name into the process",
    ),
    (
        "pardisolib",
        "it makes IPOPT load a shared library of that name into the process",
    ),
];

/// The linear solvers `solver.options.linear_solver` may name (the ones installed).
pub const LINEAR_SOLVER_NAMES: &[&str] = &["builtin", "mumps"];

/// IPOPT 3.11.9's integer options (sorted; from its source, tag
/// `releases/3.11.9`: every `Add…IntegerOption`). A number in
/// `solver.options` reaches IPOPT as an integer for these and as a real
/// number for any other name, so that `"obj_scaling_factor": 100` and
/// `"max_iter": 500.0` both mean what they say.
pub const IPOPT_INTEGER_OPTIONS: &[&str] = &[
    "accept_after_max_steps",
    "acceptable_iter",
    "adaptive_mu_kkterror_red_iters",
    "debug_print_level",
    "derivative_test_first_index",
    "file_print_level",
    "filter_reset_trigger",
    "inexact_desired_pd_residual_iter",
    "inexact_normal_max_iter",
    "inexact_regularization_ls_count_trigger",
    "limited_memory_max_history",
    "limited_memory_max_skipping",
    "ma57_block_size",
    "ma57_node_amalgamation",
    "ma57_pivot_order",
    "ma57_small_pivot_flag",
    "ma77_buffer_lpage",
    "ma77_buffer_npage",
    "ma77_file_size",
    "ma77_maxstore",
    "ma77_nemin",
    "ma77_print_level",
    "ma86_nemin",
    "ma86_print_level",
    "ma97_nemin",
    "ma97_print_level",
    "max_filter_resets",
    "max_iter",
    "max_refinement_steps",
    "max_resto_iter",
    "max_soc",
    "max_soft_resto_iters",
    "min_refinement_steps",
    "mumps_mem_percent",
    "mumps_permuting_scaling",
    "mumps_pivot_order",
    "mumps_scaling",
    "num_linear_variables",
    "pardiso_iter_coarse_size",
    "pardiso_iter_max_levels",
    "pardiso_iter_max_row_fill",
    "pardiso_max_droptol_corrections",
    "pardiso_max_iter",
    "pardiso_max_iterative_refinement_steps",
    "pardiso_msglvl",
    "pardiso_out_of_core_power",
    "print_frequency_iter",
    "print_level",
    "quality_function_max_section_steps",
    "watchdog_shortened_iter_trigger",
    "watchdog_trial_iter_max",
    "wsmp_max_iter",
    "wsmp_num_threads",
    "wsmp_ordering_option",
    "wsmp_ordering_option2",
    "wsmp_scaling",
    "wsmp_write_matrix_iteration",
];

/// The value IPOPT gets for the number `n` given as option `name`: an
/// integer for [`IPOPT_INTEGER_OPTIONS`] (refused unless whole and within 32
/// bits), else a real number.
pub fn ipopt_number(name: &str, n: &serde_json::Number) -> Result<ipopt::OptionValue, String> {
    if IPOPT_INTEGER_OPTIONS.binary_search(&name).is_ok() {
        let whole = n.as_i64().or_else(|| {
            n.as_f64()
                .filter(|v| v.fract() == 0.0 && v.abs() < 1e18)
                .map(|v| v as i64)
        });
        match whole {
            Some(i) => i32::try_from(i)
                .map(ipopt::OptionValue::Int)
                .map_err(|_| format!("integer {n} is out of range (IPOPT's integers are 32-bit)")),
            None => Err(format!("IPOPT's `{name}` is an integer option: got {n}")),
        }
    } else {
        Ok(ipopt::OptionValue::Num(n.as_f64().unwrap_or(f64::NAN)))
    }
}

/// Check the raw IPOPT options of a spec: none of [`REFUSED_OPTIONS`], a
/// linear solver that is installed, strings or numbers only.
pub fn check_solver_options(
    options: &serde_json::Map<String, serde_json::Value>,
) -> Result<(), SpecError> {
    for (name, value) in options {
        let field = format!("solver.options.{name}");
        if let Some((_, why)) = REFUSED_OPTIONS.iter().find(|(n, _)| n == name) {
            // The recorded options of a plan hold `option_file_name` = "" (read no file): harmless.
            let harmless = name == "option_file_name" && value.as_str() == Some("");
            if !harmless {
                return Err(SpecError::field(
                    field,
                    format!("the IPOPT option `{name}` is not accepted in a spec: {why}"),
                ));
            }
        }
        match value {
            serde_json::Value::Number(n) => {
                ipopt_number(name, n).map_err(|m| SpecError::field(field.clone(), m))?;
            }
            serde_json::Value::String(_) => {}
            other => {
                return Err(SpecError::field(
                    field,
                    format!("must be a string or a number, got {other}"),
                ))
            }
        }
        if name == "linear_solver" {
            let ok = value
                .as_str()
                .is_some_and(|v| LINEAR_SOLVER_NAMES.contains(&v));
            if !ok {
                return Err(SpecError::field(
                    field,
                    format!(
                        "{value} is not an installed linear solver: choose {} (better in \
                         `solver.linear_solver`)",
                        LINEAR_SOLVER_NAMES.join(" or ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Check a time limit (s): positive, finite, at most [`MAX_TIME_LIMIT`].
pub fn check_time_limit(t: f64) -> Result<(), String> {
    if t.is_finite() && t > 0.0 && t <= MAX_TIME_LIMIT {
        Ok(())
    } else {
        Err(format!(
            "must be a positive number of seconds up to {} (about 11.6 days), got {}",
            short(MAX_TIME_LIMIT),
            short(t)
        ))
    }
}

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

/// A waypoint's tolerance, checked: positive finite parts, a heading part
/// only with a heading.
fn tolerance(w: &RawPose, name: &str) -> Result<Option<Tolerance>, SpecError> {
    let Some(t) = w.tolerance else {
        return Ok(None);
    };
    if t.position.is_none() && t.heading_deg.is_none() {
        return Err(SpecError::field(
            format!("{name}.tolerance"),
            "gives neither `position` nor `heading_deg`: give one or both, or leave `tolerance` out to pin the waypoint",
        ));
    }
    // A position tolerance is a distance in the plane; a heading tolerance
    // of 180° or more allows every heading (leave the heading out instead).
    for (field, v, largest, unit, hint) in [
        ("position", t.position, MAX_COORDINATE, "m", ""),
        (
            "heading_deg",
            t.heading_deg,
            180.0,
            "°",
            ": it would allow every heading; leave `theta`/`theta_deg` out to free the heading",
        ),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(SpecError::field(
                    format!("{name}.tolerance.{field}"),
                    format!("must be a positive number, got {}", short(v)),
                ));
            }
            if v >= largest {
                return Err(SpecError::field(
                    format!("{name}.tolerance.{field}"),
                    format!(
                        "{} {unit} must be below {} {unit}{hint}",
                        short(v),
                        short(largest)
                    ),
                ));
            }
        }
    }
    if t.heading_deg.is_some() && w.theta.is_none() && w.theta_deg.is_none() {
        return Err(SpecError::field(
            format!("{name}.tolerance.heading_deg"),
            "the waypoint has no heading (it is free): give `theta` or `theta_deg`, or leave the heading tolerance out",
        ));
    }
    Ok(Some(Tolerance {
        position: t.position,
        heading: t.heading_deg.map(f64::to_radians),
    }))
}

/// A pose's `v`: a forward speed (m/s), or the start's three rates.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum RawMotion {
    /// Forward speed along the heading (m/s).
    Speed(f64),
    /// Tilt and wheel rates `[vα, vφ1, vφ2]` (rad/s); the start only.
    Rates([f64; 3]),
}

/// The wheel rates `(vφ1, vφ2)` that move the robot at forward speed `v`
/// (m/s) and heading rate `omega` (rad/s) under its kinematics:
/// [`Params::wheel_rates`] (docs/MODEL.md, "Kinematics").
pub fn wheel_rates(params: &Params, v: f64, omega: f64) -> [f64; 2] {
    params.wheel_rates(v, omega)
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

/// The spec's `bounds` as written: any subset, the others the defaults of [`Bounds::default`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PartialBounds {
    tau_max: Option<f64>,
    v_max: Option<f64>,
    alpha_max: Option<f64>,
}

fn partial_bounds<'de, D: Deserializer<'de>>(d: D) -> Result<Bounds, D::Error> {
    let p = PartialBounds::deserialize(d)?;
    let b = Bounds::default();
    Ok(Bounds {
        tau_max: p.tau_max.unwrap_or(b.tau_max),
        v_max: p.v_max.unwrap_or(b.v_max),
        alpha_max: p.alpha_max.unwrap_or(b.alpha_max),
    })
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
    /// The linear solver of IPOPT's KKT systems (default `builtin`).
    #[serde(default, skip_serializing_if = "LinearSolverKind::is_default")]
    pub linear_solver: LinearSolverKind,
    /// Solve with the obstacle rows near the path only, check every row at
    /// the answer and solve again with the violated ones added (default
    /// `true`; the answer satisfies every row either way). `false` gives
    /// IPOPT all of them at once.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub screen_obstacles: bool,
    /// Raw IPOPT options: name to string, integer or number. A name may be
    /// given once; the options of [`REFUSED_OPTIONS`] are refused.
    #[serde(default, deserialize_with = "unique_options")]
    pub options: serde_json::Map<String, serde_json::Value>,
}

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
fn default_max_iter() -> usize {
    500
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            tol: default_tol(),
            max_iter: default_max_iter(),
            time_limit: None,
            linear_solver: LinearSolverKind::Builtin,
            screen_obstacles: true,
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
    /// Bounds; each one left out is the paper's (`tau_max` 0.1 N m,
    /// `v_max` 50 rad/s, `alpha_max` 0.5 rad).
    #[serde(default, deserialize_with = "partial_bounds")]
    pub bounds: Bounds,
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
}

/// The spec's `timing`: with `free`, one time scale `s` in
/// `[min_scale, max_scale]` is a decision variable; every time of the spec
/// (waypoints, goal) is multiplied by it and every step lasts `s·h`, with the
/// number of steps fixed.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Whether the time scale is a decision variable (default false).
    #[serde(default)]
    pub free: bool,
    /// Smallest time scale (default 0.25).
    #[serde(default = "default_min_scale")]
    pub min_scale: f64,
    /// Largest time scale (default 4).
    #[serde(default = "default_max_scale")]
    pub max_scale: f64,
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

/// A validated spec: ready to be transcribed into an NLP.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec as written (echoed into the plan).
    pub raw: RawSpec,
    /// Robot parameters, validated.
    pub params: Params,
    /// The parameters the spec did not give, taken from the default robot
    /// (empty when `params` is omitted: the whole default robot was asked for).
    pub params_defaulted: Vec<&'static str>,
    /// Time step (s).
    pub h: f64,
    /// Number of steps N (the goal is at node N).
    pub n_steps: usize,
    /// The start state (9 numbers, wheel angles zero).
    pub start_state: [f64; 9],
    /// Every pinned pose in time order: the start (node 0), the waypoints, the goal (node N).
    pub poses: Vec<NodePose>,
    /// Wheel rates `(node, [vφ1, vφ2])` pinned by a waypoint's or the goal's
    /// `v`/`omega` (the goal's is always there: at rest by default).
    pub pinned_rates: Vec<(usize, [f64; 2])>,
    /// Bounds.
    pub bounds: Bounds,
    /// The bounds a spec file left out (`tau_max`, `v_max`, `alpha_max`),
    /// which are then the default robot's; empty for a spec built in code.
    pub bounds_defaulted: Vec<&'static str>,
    /// Discs the robot keeps out of.
    pub obstacles: Vec<Obstacle>,
    /// The robot's footprint radius the clearance counts with (m).
    pub robot_radius: f64,
    /// The time scale's bounds `[min_scale, max_scale]` when the final time
    /// is free (`timing.free`), else `None`.
    pub time_scale: Option<(f64, f64)>,
    /// The objective's weights.
    pub objective: ObjectiveWeights,
    /// Model of the dynamics constraints.
    pub model: Formulation,
    /// Second derivatives.
    pub hessian: HessianKind,
    /// Initial guess (a plan path is resolved against the spec's folder).
    pub init: InitKind,
    /// Solver settings.
    pub solver: SolverSpec,
}

impl Spec {
    /// Read and validate a spec file. Relative paths inside it (params, init plan)
    /// are taken relative to the spec's folder.
    pub fn from_file(path: &Path) -> Result<Spec, SpecError> {
        let text = wip_format::read_text(path).map_err(|source| SpecError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Spec::from_json_str(&text, &base).map_err(|e| e.in_file(path))
    }

    /// Parse and validate a spec from JSON text; `base` resolves relative paths.
    pub fn from_json_str(text: &str, base: &Path) -> Result<Spec, SpecError> {
        let raw = parse_raw(text)?;
        let mut spec = Spec::from_raw(raw, base).map_err(|e| match e {
            SpecError::Field {
                field,
                message,
                at: None,
            } => SpecError::Field {
                at: Some(wip_format::locate(text, &field)),
                field,
                message,
            },
            e => e,
        })?;
        spec.bounds_defaulted = bounds_left_out(text);
        Ok(spec)
    }

    /// Validate a parsed spec.
    pub fn from_raw(raw: RawSpec, base: &Path) -> Result<Spec, SpecError> {
        let (mut params, params_defaulted) = resolve_params(raw.params.as_ref(), base)?;
        params.kinematics = raw.kinematics;

        let h = raw.h;
        if !h.is_finite() || h <= 0.0 {
            return Err(SpecError::field(
                "h",
                format!("must be a positive number of seconds, got {}", short(h)),
            ));
        }
        check_bounds(&raw.bounds)?;
        if let Some(t) = raw.solver.time_limit {
            check_time_limit(t).map_err(|m| SpecError::field("solver.time_limit", m))?;
        }
        check_solver_options(&raw.solver.options)?;
        if !raw.solver.tol.is_finite() || raw.solver.tol <= 0.0 {
            return Err(SpecError::field(
                "solver.tol",
                format!("must be positive, got {}", short(raw.solver.tol)),
            ));
        }

        let start_theta = start_heading(&raw.start)?;
        let (goal_t, goal_theta, n_steps) = goal_and_horizon(&raw.goal, h)?;
        let b = raw.bounds;
        let start_state = start_state(&raw.start, start_theta, &b, &params)?;
        let poses = pinned_poses(&raw, start_theta, (goal_t, goal_theta), n_steps)?;
        let pinned_rates = pinned_rates(&raw, &poses, &params, &b)?;
        let time_scale = check_timing(raw.timing.as_ref())?;
        let objective = check_objective(raw.objective.unwrap_or_default(), time_scale)?;
        // With a free final time the steps may stretch to `max_scale · h`.
        check_reachable(
            &params,
            &b,
            &poses,
            h * time_scale.map_or(1.0, |(_, hi)| hi),
        )?;
        let robot_radius = raw.robot_radius.unwrap_or(params.dw + params.rw);
        check_obstacles(&raw.obstacles, robot_radius, &poses, raw.waypoints.len())?;

        let init = match &raw.init {
            InitKind::Plan(p) => InitKind::Plan(base.join(p)),
            other => other.clone(),
        };
        Ok(Spec {
            params,
            params_defaulted,
            h,
            n_steps,
            start_state,
            poses,
            pinned_rates,
            bounds: b,
            bounds_defaulted: Vec::new(),
            obstacles: raw.obstacles.clone(),
            robot_radius,
            time_scale,
            objective,
            model: raw.model,
            hessian: raw.hessian,
            init,
            solver: raw.solver.clone(),
            raw,
        })
    }

    /// The layout of the NLP vector of this spec's horizon.
    pub fn layout(&self) -> wip_model::layout::Layout {
        wip_model::layout::Layout::new(self.n_steps)
    }

    /// The pose's name in messages: "start", "waypoint 2 (t = 4 s)", "goal".
    pub fn pose_name(&self, index: usize) -> String {
        let p = &self.poses[index];
        if index == 0 {
            "the start".into()
        } else if index + 1 == self.poses.len() {
            format!("the goal (t = {} s)", grid_time(p.node, self.h))
        } else {
            format!("waypoint {index} (t = {} s)", grid_time(p.node, self.h))
        }
    }
}

/// The bounds a spec's text leaves out (it is known to parse as a spec).
fn bounds_left_out(text: &str) -> Vec<&'static str> {
    let value: serde_json::Value = serde_json::from_str(text).unwrap_or_default();
    let given = value.get("bounds").and_then(serde_json::Value::as_object);
    ["tau_max", "v_max", "alpha_max"]
        .into_iter()
        .filter(|b| given.is_none_or(|g| !g.contains_key(*b)))
        .collect()
}

/// The robot of a spec's `params` (omitted, inline or a file; any subset of
/// the fields over the default robot), validated, and the fields defaulted.
fn resolve_params(
    source: Option<&ParamsSource>,
    base: &Path,
) -> Result<(Params, Vec<&'static str>), SpecError> {
    let overrides = match source {
        None => return Ok((Params::default(), Vec::new())),
        Some(ParamsSource::Inline(o)) => *o,
        Some(ParamsSource::Path(p)) => {
            let path = base.join(p);
            let referenced = |message: String| SpecError::Referenced {
                field: "params".into(),
                what: "the robot's parameters file".into(),
                path: path.clone(),
                message,
            };
            let text = wip_format::read_text(&path)
                .map_err(|e| referenced(format!("cannot be read: {e}")))?;
            let mut de = serde_json::Deserializer::from_str(&text);
            let overrides = serde_path_to_error::deserialize::<_, ParamOverrides>(&mut de)
                .map_err(|e| {
                    let field = e.path().to_string();
                    let inner = e.into_inner();
                    let at = if field == "." || field == "?" {
                        String::new()
                    } else {
                        format!("field `{field}`, ")
                    };
                    referenced(format!(
                        "{at}line {}, column {}: {}",
                        inner.line().max(1),
                        inner.column().max(1),
                        bare_message(&inner)
                    ))
                })?;
            de.end().map_err(|e| {
                referenced(format!(
                    "line {}, column {}: {TRAILING}",
                    e.line().max(1),
                    e.column().max(1)
                ))
            })?;
            overrides
        }
    };
    let params = overrides.resolve().map_err(|e| match e {
        ModelError::InvalidParam { field, .. } => {
            SpecError::field(format!("params.{field}"), e.to_string())
        }
        e => SpecError::field("params", e.to_string()),
    })?;
    Ok((params, overrides.missing()))
}

/// serde_json's message without its trailing " at line L column C" (said separately).
fn bare_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&tail).unwrap_or(&s).to_string()
}

/// The start's heading, after checking that it is finite and at t = 0.
fn start_heading(start: &RawPose) -> Result<f64, SpecError> {
    let start_theta = heading(start, "start")?.ok_or_else(|| {
        SpecError::field(
            "start",
            "give the heading as `theta` (rad) or `theta_deg` (degrees)",
        )
    })?;
    check_finite_pose(start, "start")?;
    if start.tolerance.is_some() {
        return Err(SpecError::field(
            "start.tolerance",
            "the start is where the robot is: tolerances are for waypoints",
        ));
    }
    if start.t.is_some_and(|t| t != 0.0) {
        return Err(SpecError::field(
            "start.t",
            "the start is at t = 0; leave `t` out",
        ));
    }
    Ok(start_theta)
}

/// The goal's time and heading, and the number of steps N it sets.
fn goal_and_horizon(goal: &RawPose, h: f64) -> Result<(f64, f64, usize), SpecError> {
    let goal_t = goal
        .t
        .ok_or_else(|| SpecError::field("goal.t", "the goal needs its time `t` (s)"))?;
    let goal_theta = heading(goal, "goal")?.ok_or_else(|| {
        SpecError::field(
            "goal",
            "give the heading as `theta` (rad) or `theta_deg` (degrees)",
        )
    })?;
    check_finite_pose(goal, "goal")?;
    if goal.tolerance.is_some() {
        return Err(SpecError::field(
            "goal.tolerance",
            "the goal is pinned exactly: tolerances are for waypoints (add one just before the goal)",
        ));
    }
    if goal.alpha.is_some() {
        return Err(SpecError::field(
            "goal.alpha",
            "the goal is upright: `alpha` is not allowed there (give `v` and `omega` for a goal in motion)",
        ));
    }
    let n_steps = node_of(goal_t, h, "goal.t")?;
    if n_steps == 0 {
        return Err(SpecError::field(
            "goal.t",
            format!("must be after the start (t > 0), got {}", short(goal_t)),
        ));
    }
    Ok((goal_t, goal_theta, n_steps))
}

/// The start state: the start pose, its tilt and rates (checked against the bounds), wheel angles zero.
fn start_state(
    start: &RawPose,
    start_theta: f64,
    b: &Bounds,
    params: &Params,
) -> Result<[f64; 9], SpecError> {
    let alpha0 = start.alpha.unwrap_or(0.0);
    let v0 =
        match (start.v, start.omega) {
            (Some(RawMotion::Rates(rates)), None) => rates,
            (Some(RawMotion::Rates(_)), Some(_)) => return Err(SpecError::field(
                "start.omega",
                "give `omega` with a forward speed `v` (m/s), not with the rates [vα, vφ1, vφ2]",
            )),
            (Some(RawMotion::Speed(v)), omega) => {
                let [a, c] = wheel_rates(params, v, omega.unwrap_or(0.0));
                [0.0, a, c]
            }
            (None, Some(omega)) => {
                let [a, c] = wheel_rates(params, 0.0, omega);
                [0.0, a, c]
            }
            (None, None) => [0.0; 3],
        };
    if alpha0.abs() > b.alpha_max {
        return Err(SpecError::field(
            "start.alpha",
            format!(
                "|α| = {} rad already exceeds bounds.alpha_max = {} rad",
                short(alpha0.abs()),
                short(b.alpha_max)
            ),
        ));
    }
    for (j, vj) in v0.iter().enumerate() {
        if vj.abs() > b.v_max {
            return Err(SpecError::field(
                format!("start.v[{j}]"),
                format!(
                    "|v| = {} rad/s already exceeds bounds.v_max = {} rad/s",
                    short(vj.abs()),
                    short(b.v_max)
                ),
            ));
        }
    }
    let start_state = [
        start.x,
        start.y,
        start_theta,
        alpha0,
        0.0,
        0.0,
        v0[0],
        v0[1],
        v0[2],
    ];
    Ok(start_state)
}

/// Every pinned pose in time order: the start, the waypoints (on the grid,
/// strictly increasing, before the goal) and the goal.
fn pinned_poses(
    raw: &RawSpec,
    start_theta: f64,
    (goal_t, goal_theta): (f64, f64),
    n_steps: usize,
) -> Result<Vec<NodePose>, SpecError> {
    let h = raw.h;
    let mut poses = vec![NodePose {
        node: 0,
        t: 0.0,
        x: raw.start.x,
        y: raw.start.y,
        theta: Some(start_theta),
        tolerance: None,
    }];
    for (i, w) in raw.waypoints.iter().enumerate() {
        let name = format!("waypoints[{i}]");
        check_finite_pose(w, &name)?;
        if w.alpha.is_some() {
            return Err(SpecError::field(
                format!("{name}.alpha"),
                "waypoints do not pin the tilt: `alpha` is not allowed (`v` and `omega` are)",
            ));
        }
        let t = w.t.ok_or_else(|| {
            SpecError::field(format!("{name}.t"), "every waypoint needs its time `t` (s)")
        })?;
        let node = node_of(t, h, &format!("{name}.t"))?;
        let prev = poses.last().expect("start is first");
        if node <= prev.node {
            return Err(SpecError::field(
                format!("{name}.t"),
                format!(
                    "t = {} s must be later than the previous pose's t = {} s",
                    short(t),
                    grid_time(prev.node, h)
                ),
            ));
        }
        if node >= n_steps {
            return Err(SpecError::field(
                format!("{name}.t"),
                format!(
                    "t = {} s is not before the goal's t = {} s",
                    short(t),
                    short(goal_t)
                ),
            ));
        }
        poses.push(NodePose {
            node,
            t: node as f64 * h,
            x: w.x,
            y: w.y,
            theta: heading(w, &name)?,
            tolerance: tolerance(w, &name)?,
        });
    }
    poses.push(NodePose {
        node: n_steps,
        t: n_steps as f64 * h,
        x: raw.goal.x,
        y: raw.goal.y,
        theta: Some(goal_theta),
        tolerance: None,
    });
    Ok(poses)
}

/// The wheel rates the waypoints' and the goal's `v`/`omega` pin (the goal
/// at rest by default), checked against `v_max`.
fn pinned_rates(
    raw: &RawSpec,
    poses: &[NodePose],
    params: &Params,
    b: &Bounds,
) -> Result<Vec<(usize, [f64; 2])>, SpecError> {
    let mut out = Vec::new();
    let named = raw
        .waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| (format!("waypoints[{i}]"), w, poses[i + 1].node, false))
        .chain(std::iter::once((
            "goal".to_string(),
            &raw.goal,
            poses[poses.len() - 1].node,
            true,
        )));
    for (name, pose, node, is_goal) in named {
        let speed = match pose.v {
            Some(RawMotion::Speed(v)) => Some(v),
            Some(RawMotion::Rates(_)) => {
                return Err(SpecError::field(
                    format!("{name}.v"),
                    "give the forward speed in m/s (a number); the rates [vα, vφ1, vφ2] are for the start only",
                ))
            }
            None => None,
        };
        if speed.is_none() && pose.omega.is_none() && !is_goal {
            continue;
        }
        let rates = wheel_rates(params, speed.unwrap_or(0.0), pose.omega.unwrap_or(0.0));
        if let Some(r) = rates.iter().find(|r| r.abs() > b.v_max) {
            return Err(SpecError::field(
                format!("{name}.v"),
                format!(
                    "needs a wheel rate of {} rad/s, more than bounds.v_max = {} rad/s",
                    short(r.abs()),
                    short(b.v_max)
                ),
            ));
        }
        out.push((node, rates));
    }
    Ok(out)
}

/// The time scale's bounds when the final time is free: `0 < min_scale ≤ max_scale`, finite.
fn check_timing(timing: Option<&Timing>) -> Result<Option<(f64, f64)>, SpecError> {
    let Some(t) = timing else { return Ok(None) };
    for (name, v) in [("min_scale", t.min_scale), ("max_scale", t.max_scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(SpecError::field(
                format!("timing.{name}"),
                format!("must be a positive number, got {}", short(v)),
            ));
        }
        // Beyond these, steps of s·h stop being a sensible discretisation.
        if !(1e-3..=1e3).contains(&v) {
            return Err(SpecError::field(
                format!("timing.{name}"),
                format!("must lie in [0.001, 1000], got {}", short(v)),
            ));
        }
    }
    if t.min_scale > t.max_scale {
        return Err(SpecError::field(
            "timing",
            format!(
                "min_scale {} is larger than max_scale {}",
                short(t.min_scale),
                short(t.max_scale)
            ),
        ));
    }
    Ok(t.free.then_some((t.min_scale, t.max_scale)))
}

/// The objective's weights are finite, non-negative, not both zero, and a
/// time weight comes with a free final time.
fn check_objective(
    w: ObjectiveWeights,
    time_scale: Option<(f64, f64)>,
) -> Result<ObjectiveWeights, SpecError> {
    for (name, v) in [("effort", w.effort), ("time", w.time)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SpecError::field(
                format!("objective.{name}"),
                format!("must be a non-negative number, got {}", short(v)),
            ));
        }
    }
    if w.effort == 0.0 && w.time == 0.0 {
        return Err(SpecError::field(
            "objective",
            "has no positive weight: give `effort`, `time` or both",
        ));
    }
    if w.time > 0.0 && time_scale.is_none() {
        return Err(SpecError::field(
            "objective.time",
            "weights the final time, which is fixed: add \"timing\": {\"free\": true}",
        ));
    }
    Ok(w)
}

/// The obstacles are finite discs, the robot radius a length, and no pinned
/// pose lies inside an obstacle inflated by the robot's radius.
fn check_obstacles(
    obstacles: &[Obstacle],
    robot_radius: f64,
    poses: &[NodePose],
    n_waypoints: usize,
) -> Result<(), SpecError> {
    if !(robot_radius.is_finite() && (0.0..=MAX_COORDINATE).contains(&robot_radius)) {
        return Err(SpecError::field(
            "robot_radius",
            format!(
                "must be a non-negative number of metres up to {}, got {}",
                short(MAX_COORDINATE),
                short(robot_radius)
            ),
        ));
    }
    for (j, o) in obstacles.iter().enumerate() {
        for (name, v) in [("x", o.x), ("y", o.y), ("radius", o.radius)] {
            if !v.is_finite() {
                return Err(SpecError::field(
                    format!("obstacles[{j}].{name}"),
                    format!("must be a finite number, got {}", short(v)),
                ));
            }
            // The clearance rows bound squared distances: a disc beyond
            // the poses' range overflowed them to infinity.
            check_coordinate(&format!("obstacles[{j}]"), name, v)?;
        }
        if o.radius <= 0.0 {
            return Err(SpecError::field(
                format!("obstacles[{j}].radius"),
                format!("must be positive, got {} m", short(o.radius)),
            ));
        }
    }
    for (i, p) in poses.iter().enumerate() {
        for (j, o) in obstacles.iter().enumerate() {
            let c = o.clearance(p.x, p.y, robot_radius);
            if c < 0.0 {
                let field = if i == 0 {
                    "start".to_string()
                } else if i == n_waypoints + 1 {
                    "goal".to_string()
                } else {
                    format!("waypoints[{}]", i - 1)
                };
                return Err(SpecError::field(
                    field,
                    format!(
                        "({}, {}) lies inside obstacles[{j}] (centre ({}, {}), radius {} m, \
                         plus the robot radius {} m): {} m from the centre, {} m too close",
                        short(p.x),
                        short(p.y),
                        short(o.x),
                        short(o.y),
                        short(o.radius),
                        short(robot_radius),
                        short((p.x - o.x).hypot(p.y - o.y)),
                        short(-c)
                    ),
                ));
            }
        }
    }
    Ok(())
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
    let mut de = serde_json::Deserializer::from_str(text);
    let raw = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SpecError::Json {
            // "." is the top level, "?" a position serde could not name (the end of the text).
            path: if path == "." || path == "?" {
                String::new()
            } else {
                path
            },
            // serde_json says column 0 at the start of a line.
            line: inner.line().max(1),
            column: inner.column().max(1),
            message: bare_message(&inner),
        }
    })?;
    // `{…} xyz`, `{…}{}` or `{…}\0`: one JSON value and nothing but white space after it.
    de.end().map_err(|e| SpecError::Json {
        path: String::new(),
        line: e.line().max(1),
        column: e.column().max(1),
        message: TRAILING.into(),
    })?;
    Ok(raw)
}

/// The message of text after a file's JSON value.
pub(crate) const TRAILING: &str =
    "unexpected text after the JSON value: a file holds one JSON object and nothing after it";

fn heading(p: &RawPose, name: &str) -> Result<Option<f64>, SpecError> {
    match (p.theta, p.theta_deg) {
        (Some(_), Some(_)) => Err(SpecError::field(
            name,
            "give `theta` or `theta_deg`, not both",
        )),
        (Some(t), None) => Ok(Some(t)),
        (None, Some(d)) => Ok(Some(d.to_radians())),
        (None, None) => Ok(None),
    }
}

/// A length or coordinate `owner.field` (m) within ±[`MAX_COORDINATE`].
fn check_coordinate(owner: &str, field: &str, v: f64) -> Result<(), SpecError> {
    if v.abs() > MAX_COORDINATE {
        return Err(SpecError::field(
            format!("{owner}.{field}"),
            format!(
                "{} m is outside the range this tool accepts, |{field}| ≤ {} m",
                short(v),
                short(MAX_COORDINATE)
            ),
        ));
    }
    Ok(())
}

fn check_finite_pose(p: &RawPose, name: &str) -> Result<(), SpecError> {
    let mut values = vec![
        ("x", Some(p.x)),
        ("y", Some(p.y)),
        ("t", p.t),
        ("theta", p.theta),
    ];
    values.push(("theta_deg", p.theta_deg));
    values.push(("alpha", p.alpha));
    values.push(("omega", p.omega));
    if let Some(RawMotion::Speed(v)) = p.v {
        values.push(("v", Some(v)));
    }
    for (field, v) in values {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(SpecError::field(
                    format!("{name}.{field}"),
                    format!("must be a finite number, got {}", short(v)),
                ));
            }
        }
    }
    for (field, v) in [("x", p.x), ("y", p.y)] {
        check_coordinate(name, field, v)?;
    }
    let theta = [
        ("theta", p.theta.unwrap_or(0.0)),
        ("theta_deg", p.theta_deg.unwrap_or(0.0).to_radians()),
    ];
    for (field, v) in theta {
        if v.abs() > MAX_HEADING {
            return Err(SpecError::field(
                format!("{name}.{field}"),
                format!(
                    "the heading is outside the range this tool accepts, |θ| ≤ {} rad",
                    short(MAX_HEADING)
                ),
            ));
        }
    }
    if let Some(RawMotion::Rates(v)) = p.v {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(SpecError::field(
                format!("{name}.v"),
                "must be finite numbers",
            ));
        }
    }
    Ok(())
}

fn check_bounds(b: &Bounds) -> Result<(), SpecError> {
    for (name, v) in [
        ("bounds.tau_max", b.tau_max),
        ("bounds.v_max", b.v_max),
        ("bounds.alpha_max", b.alpha_max),
    ] {
        if !v.is_finite() || v <= 0.0 {
            return Err(SpecError::field(
                name,
                format!("must be a positive number, got {}", short(v)),
            ));
        }
    }
    if b.alpha_max >= std::f64::consts::FRAC_PI_2 {
        return Err(SpecError::field(
            "bounds.alpha_max",
            format!(
                "must be below π/2 (the body would lie on the ground), got {}",
                short(b.alpha_max)
            ),
        ));
    }
    Ok(())
}

/// The node of time `t` on the grid of step `h`, or an error naming `field`.
fn node_of(t: f64, h: f64, field: &str) -> Result<usize, SpecError> {
    if !t.is_finite() || t < 0.0 {
        return Err(SpecError::field(
            field,
            format!("must be a non-negative time in seconds, got {}", short(t)),
        ));
    }
    let k = (t / h).round();
    if k > MAX_STEPS as f64 {
        let steps = if k < 1e15 {
            format!("{}", k as u64)
        } else {
            short(k)
        };
        return Err(SpecError::field(
            field,
            format!(
                "t = {} s is {steps} steps of h = {} s, more than the {MAX_STEPS} steps this tool \
                 accepts: use a larger h or a shorter horizon",
                short(t),
                short(h)
            ),
        ));
    }
    if (t - k * h).abs() > GRID_TOLERANCE {
        return Err(SpecError::field(
            field,
            format!(
                "t = {} s is not a multiple of h = {} s (nearest grid times: {} s and {} s)",
                short(t),
                short(h),
                grid_time((t / h).floor() as usize, h),
                grid_time((t / h).ceil() as usize, h)
            ),
        ));
    }
    Ok(k as usize)
}

/// Reject pose pairs that no admissible motion joins: the robot's forward speed is
/// `c_f (vφ1 + vφ2) ≤ 2 c_f v_max` and its turn rate `c_y |vφ1 − vφ2| ≤ 2 c_y v_max`
/// (the kinematics' gains: `rw`, `rw/dw` for the paper's, half those rolling;
/// docs/MODEL.md), so distance and heading change per second are capped.
fn check_reachable(p: &Params, b: &Bounds, poses: &[NodePose], h: f64) -> Result<(), SpecError> {
    let (max_speed, _) = p.body_velocity(b.v_max, b.v_max);
    let (_, max_turn) = p.body_velocity(-b.v_max, b.v_max);
    let (speed_rule, turn_rule) = match p.kinematics {
        Kinematics::Paper => ("2·rw·v_max", "2·(rw/dw)·v_max"),
        Kinematics::Rolling => ("rw·v_max", "(rw/dw)·v_max"),
    };
    for (i, pair) in poses.windows(2).enumerate() {
        let (a, c) = (pair[0], pair[1]);
        let dt = c.t - a.t;
        let dist = (c.x - a.x).hypot(c.y - a.y);
        let what = |k: usize| match k {
            0 => "the start".to_string(),
            k if k + 1 == poses.len() => "the goal".to_string(),
            k => format!("waypoint {k}"),
        };
        if dist > max_speed * dt {
            return Err(SpecError::Unreachable(format!(
                "{} (t = {} s) is {} m from {} (t = {} s): covering it in {} s needs {} m/s, \
                 but the wheel-rate bound v_max = {} rad/s caps the speed at {speed_rule} = {} m/s",
                what(i + 1),
                grid_time(c.node, h),
                short(dist),
                what(i),
                grid_time(a.node, h),
                grid_time(c.node - a.node, h),
                short(dist / dt),
                short(b.v_max),
                short(max_speed)
            )));
        }
        if let (Some(ta), Some(tc)) = (a.theta, c.theta) {
            let turn = (tc - ta).abs();
            if turn > max_turn * dt {
                return Err(SpecError::Unreachable(format!(
                    "{} (t = {} s) turns {}° from {} in {} s: that needs {} rad/s, \
                     but the wheel-rate bound caps the turn rate at {turn_rule} = {} rad/s",
                    what(i + 1),
                    grid_time(c.node, h),
                    short(turn.to_degrees()),
                    what(i),
                    grid_time(c.node - a.node, h),
                    short(turn / dt),
                    short(max_turn)
                )));
            }
        }
    }
    Ok(())
}
