//! The waypoint spec: what the user writes (JSON), and its validated form.
//!
//! A spec is parsed in two stages. [`RawSpec`] mirrors the JSON exactly
//! (unknown fields are rejected, every field is named in errors); [`Spec`] is
//! the checked problem: node indices for every waypoint, headings in radians,
//! parameters loaded, bounds checked against the start and goal, and the
//! obviously impossible rejected before any solve.

use crate::error::SpecError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
pub use wip_format::{Bounds, HessianKind, InitKind, NodePose};
pub use wip_model::Formulation;
use wip_model::Params;

/// Times that must land on the grid may miss it by this much (seconds).
pub const GRID_TOLERANCE: f64 = 1e-9;
/// Largest horizon accepted, in steps: beyond it the NLP would not fit in memory sensibly.
pub const MAX_STEPS: usize = 200_000;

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
    /// Initial velocities `[vα, vφ1, vφ2]`; start only. Default at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<[f64; 3]>,
}

/// The robot parameters of a spec: omitted (the default robot), inline, or a path to a JSON file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ParamsSource {
    /// A path to a JSON file with the parameters, relative to the spec's folder.
    Path(PathBuf),
    /// The parameters inline.
    Inline(Params),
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
    /// Raw IPOPT options: name to string, integer or number.
    #[serde(default)]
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
    /// Bounds (default: the paper's).
    #[serde(default)]
    pub bounds: Bounds,
    /// Model of the dynamics constraints.
    #[serde(default)]
    pub model: Formulation,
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

/// A validated spec: ready to be transcribed into an NLP.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec as written (echoed into the plan).
    pub raw: RawSpec,
    /// Robot parameters, validated.
    pub params: Params,
    /// Time step (s).
    pub h: f64,
    /// Number of steps N (the goal is at node N).
    pub n_steps: usize,
    /// The start state (9 numbers, wheel angles zero).
    pub start_state: [f64; 9],
    /// Every pinned pose in time order: the start (node 0), the waypoints, the goal (node N).
    pub poses: Vec<NodePose>,
    /// Bounds.
    pub bounds: Bounds,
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
        let text = std::fs::read_to_string(path).map_err(|source| SpecError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Spec::from_json_str(&text, &base).map_err(|e| e.in_file(path))
    }

    /// Parse and validate a spec from JSON text; `base` resolves relative paths.
    pub fn from_json_str(text: &str, base: &Path) -> Result<Spec, SpecError> {
        let raw = parse_raw(text)?;
        Spec::from_raw(raw, base)
    }

    /// Validate a parsed spec.
    pub fn from_raw(raw: RawSpec, base: &Path) -> Result<Spec, SpecError> {
        let params = match &raw.params {
            None => Params::default(),
            Some(ParamsSource::Inline(p)) => *p,
            Some(ParamsSource::Path(p)) => {
                let path = base.join(p);
                let text = std::fs::read_to_string(&path).map_err(|source| SpecError::Io {
                    path: path.clone(),
                    source,
                })?;
                Params::from_json_str(&text)
                    .map_err(|e| SpecError::field("params", e.to_string()))?
            }
        };
        params
            .validate()
            .map_err(|e| SpecError::field("params", e.to_string()))?;

        let h = raw.h;
        if !h.is_finite() || h <= 0.0 {
            return Err(SpecError::field(
                "h",
                format!("must be a positive number of seconds, got {h}"),
            ));
        }
        check_bounds(&raw.bounds)?;
        if let Some(t) = raw.solver.time_limit {
            if !t.is_finite() || t <= 0.0 {
                return Err(SpecError::field(
                    "solver.time_limit",
                    format!("must be a positive number of seconds, got {t}"),
                ));
            }
        }
        if !raw.solver.tol.is_finite() || raw.solver.tol <= 0.0 {
            return Err(SpecError::field(
                "solver.tol",
                format!("must be positive, got {}", raw.solver.tol),
            ));
        }

        let start_theta = start_heading(&raw.start)?;
        let (goal_t, goal_theta, n_steps) = goal_and_horizon(&raw.goal, h)?;
        let b = raw.bounds;
        let start_state = start_state(&raw.start, start_theta, &b)?;
        let poses = pinned_poses(&raw, start_theta, (goal_t, goal_theta), n_steps)?;
        check_reachable(&params, &b, &poses)?;

        let init = match &raw.init {
            InitKind::Plan(p) => InitKind::Plan(base.join(p)),
            other => other.clone(),
        };
        Ok(Spec {
            params,
            h,
            n_steps,
            start_state,
            poses,
            bounds: b,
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
            format!("the goal (t = {} s)", p.t)
        } else {
            format!("waypoint {index} (t = {} s)", p.t)
        }
    }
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
    if goal.alpha.is_some() || goal.v.is_some() {
        return Err(SpecError::field(
            "goal",
            "the goal is upright at rest: `alpha` and `v` are not allowed there",
        ));
    }
    let n_steps = node_of(goal_t, h, "goal.t")?;
    if n_steps == 0 {
        return Err(SpecError::field(
            "goal.t",
            format!("must be after the start (t > 0), got {goal_t}"),
        ));
    }
    if n_steps > MAX_STEPS {
        return Err(SpecError::field(
            "goal.t",
            format!("{n_steps} steps of h = {h} s is more than the {MAX_STEPS} this tool accepts"),
        ));
    }
    Ok((goal_t, goal_theta, n_steps))
}

/// The start state: the start pose, its tilt and rates (checked against the bounds), wheel angles zero.
fn start_state(start: &RawPose, start_theta: f64, b: &Bounds) -> Result<[f64; 9], SpecError> {
    let alpha0 = start.alpha.unwrap_or(0.0);
    let v0 = start.v.unwrap_or([0.0; 3]);
    if alpha0.abs() > b.alpha_max {
        return Err(SpecError::field(
            "start.alpha",
            format!(
                "|α| = {} already exceeds bounds.alpha_max = {}",
                alpha0.abs(),
                b.alpha_max
            ),
        ));
    }
    for (j, vj) in v0.iter().enumerate() {
        if vj.abs() > b.v_max {
            return Err(SpecError::field(
                format!("start.v[{j}]"),
                format!(
                    "|v| = {} already exceeds bounds.v_max = {}",
                    vj.abs(),
                    b.v_max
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
    }];
    for (i, w) in raw.waypoints.iter().enumerate() {
        let name = format!("waypoints[{i}]");
        check_finite_pose(w, &name)?;
        if w.alpha.is_some() || w.v.is_some() {
            return Err(SpecError::field(
                &name,
                "waypoints pin the pose only: `alpha` and `v` are not allowed",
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
                    "t = {t} s must be later than the previous pose's t = {} s",
                    prev.t
                ),
            ));
        }
        if node >= n_steps {
            return Err(SpecError::field(
                format!("{name}.t"),
                format!("t = {t} s is not before the goal's t = {goal_t} s"),
            ));
        }
        poses.push(NodePose {
            node,
            t: node as f64 * h,
            x: w.x,
            y: w.y,
            theta: heading(w, &name)?,
        });
    }
    poses.push(NodePose {
        node: n_steps,
        t: n_steps as f64 * h,
        x: raw.goal.x,
        y: raw.goal.y,
        theta: Some(goal_theta),
    });
    Ok(poses)
}

/// Parse JSON into a [`RawSpec`], naming the field path of any error and the line and column.
pub fn parse_raw(text: &str) -> Result<RawSpec, SpecError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SpecError::Json {
            path: if path == "." { String::new() } else { path },
            line: inner.line(),
            column: inner.column(),
            message: inner.to_string(),
        }
    })
}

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

fn check_finite_pose(p: &RawPose, name: &str) -> Result<(), SpecError> {
    let mut values = vec![
        ("x", Some(p.x)),
        ("y", Some(p.y)),
        ("t", p.t),
        ("theta", p.theta),
    ];
    values.push(("theta_deg", p.theta_deg));
    values.push(("alpha", p.alpha));
    for (field, v) in values {
        if let Some(v) = v {
            if !v.is_finite() {
                return Err(SpecError::field(
                    format!("{name}.{field}"),
                    format!("must be a finite number, got {v}"),
                ));
            }
        }
    }
    if let Some(v) = p.v {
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
                format!("must be a positive number, got {v}"),
            ));
        }
    }
    if b.alpha_max >= std::f64::consts::FRAC_PI_2 {
        return Err(SpecError::field(
            "bounds.alpha_max",
            format!(
                "must be below π/2 (the body would lie on the ground), got {}",
                b.alpha_max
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
            format!("must be a non-negative time in seconds, got {t}"),
        ));
    }
    let k = (t / h).round();
    if (t - k * h).abs() > GRID_TOLERANCE || k > MAX_STEPS as f64 {
        return Err(SpecError::field(
            field,
            format!(
                "t = {t} s is not a multiple of h = {h} s (nearest grid times: {} s and {} s)",
                (t / h).floor() * h,
                (t / h).ceil() * h
            ),
        ));
    }
    Ok(k as usize)
}

/// Reject pose pairs that no admissible motion joins: the robot's forward speed is
/// `rw (vφ1 + vφ2) ≤ 2 rw v_max` and its turn rate `(rw/dw)|vφ1 − vφ2| ≤ 2 (rw/dw) v_max`
/// (eq. (12) with the wheel-rate bound), so distance and heading change per second are capped.
fn check_reachable(p: &Params, b: &Bounds, poses: &[NodePose]) -> Result<(), SpecError> {
    let max_speed = 2.0 * p.rw * b.v_max;
    let max_turn = 2.0 * p.rw / p.dw * b.v_max;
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
                "{} (t = {} s) is {:.3} m from {} (t = {} s): covering it in {} s needs {:.3} m/s, \
                 but the wheel-rate bound v_max = {} rad/s caps the speed at 2·rw·v_max = {:.3} m/s",
                what(i + 1), c.t, dist, what(i), a.t, dt, dist / dt, b.v_max, max_speed
            )));
        }
        if let (Some(ta), Some(tc)) = (a.theta, c.theta) {
            let turn = (tc - ta).abs();
            if turn > max_turn * dt {
                return Err(SpecError::Unreachable(format!(
                    "{} (t = {} s) turns {:.1}° from {} in {} s: that needs {:.2} rad/s, \
                     but the wheel-rate bound caps the turn rate at 2·(rw/dw)·v_max = {:.2} rad/s",
                    what(i + 1),
                    c.t,
                    turn.to_degrees(),
                    what(i),
                    dt,
                    turn / dt,
                    max_turn
                )));
            }
        }
    }
    Ok(())
}
