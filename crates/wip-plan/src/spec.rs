//! The waypoint spec's validated form.
//!
//! A spec is parsed in two stages. [`RawSpec`] (`crate::raw`) mirrors the
//! JSON exactly (unknown fields are rejected, every field is named in
//! errors); [`Spec`] is the checked problem: node indices for every waypoint, headings in radians,
//! parameters loaded, bounds checked against the start and goal, and the
//! obviously impossible rejected before any solve.

use crate::error::SpecError;
pub use crate::raw::{
    parse_raw, FreeTiming, HeadingWinding, LinearSolverKind, ObjectiveWeights, ParamsSource,
    RawBounds, RawMotion, RawPose, RawSpec, RawTolerance, SearchSpec, SolverBackend, SolverSpec,
    Timing,
};
use std::path::Path;
use wip_format::num::{given, grid_time, short};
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
/// Most obstacles a spec may have: each adds `2N + 1` rows to the NLP
/// (20,000 discs took 6.7 GB before an allocation failed).
pub const MAX_OBSTACLES: usize = 1000;
/// The range of a positive objective weight (`objective.effort`,
/// `objective.time`; either may be 0): beyond it the objective loses its
/// scale (an effort weight of 1e-300 made IPOPT stop at 1.9 times the
/// optimal effort; 1e308 overflowed the objective to infinity).
pub const WEIGHT_RANGE: (f64, f64) = (1e-6, 1e6);
/// Largest time limit (s) of a solve, `solver.time_limit` or `--time-limit`: about 11.6 days.
pub const MAX_TIME_LIMIT: f64 = 1e6;

/// Check the raw IPOPT options of a spec against the allow-list
/// ([`crate::ALLOWED_OPTIONS`]): each name accepted, each value of its type
/// and within its range.
pub fn check_solver_options(
    options: &serde_json::Map<String, serde_json::Value>,
) -> Result<(), SpecError> {
    for (name, value) in options {
        crate::ipopt_options::option_value(name, value)
            .map_err(|m| SpecError::field(format!("solver.options.{name}"), m))?;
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
            given(t)
        ))
    }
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
                    format!("must be a positive number, got {}", given(v)),
                ));
            }
            if v >= largest {
                return Err(SpecError::field(
                    format!("{name}.tolerance.{field}"),
                    format!(
                        "{} {unit} must be below {} {unit}{hint}",
                        given(v),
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

/// The wheel rates `(vφ1, vφ2)` that move the robot at forward speed `v`
/// (m/s) and heading rate `omega` (rad/s) under its kinematics:
/// [`Params::wheel_rates`] (docs/MODEL.md, "Kinematics").
pub fn wheel_rates(params: &Params, v: f64, omega: f64) -> [f64; 2] {
    params.wheel_rates(v, omega)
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
    /// The step ranges that each have their own time scale, in order (after
    /// the final state in the NLP's variables): one range `0..N` with
    /// `"free": true`, one per segment between consecutive pinned poses with
    /// `"per-segment"`, none with a fixed final time.
    pub time_segments: Vec<std::ops::Range<usize>>,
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
    /// What the spec may get wrong without meaning to (printed by `wip plan`).
    pub warnings: Vec<crate::SpecWarning>,
    /// The obstacles no motion within the bounds comes near (their rows are
    /// left out of every solve, and checked at the answer).
    pub discs_out_of_reach: Vec<usize>,
    /// The poses (indices in `poses`) whose position tolerance cannot bind:
    /// the robot is never that far from them at their time (their rows are
    /// left out of every solve).
    pub tolerances_out_of_reach: Vec<usize>,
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
                format!("must be a positive number of seconds, got {}", given(h)),
            ));
        }
        let b = raw.bounds.resolve();
        check_bounds(&b)?;
        if let Some(t) = raw.solver.time_limit {
            check_time_limit(t).map_err(|m| SpecError::field("solver.time_limit", m))?;
        }
        check_solver_options(&raw.solver.options)?;
        if let Some(k) = raw.search.starts {
            crate::multistart::check_starts(k).map_err(|m| SpecError::field("search.starts", m))?;
        }
        if !raw.solver.tol.is_finite() || raw.solver.tol <= 0.0 {
            return Err(SpecError::field(
                "solver.tol",
                format!("must be positive, got {}", given(raw.solver.tol)),
            ));
        }

        let start_theta = start_heading(&raw.start)?;
        let (goal_t, goal_theta, n_steps) = goal_and_horizon(&raw.goal, h)?;
        let start_state = start_state(&raw.start, start_theta, &b, &params)?;
        let mut poses = pinned_poses(&raw, start_theta, (goal_t, goal_theta), n_steps)?;
        let heading_warnings = crate::headings::wind(&raw, &mut poses, raw.heading_winding);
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

        let time_segments = time_segments(raw.timing.as_ref(), &poses);
        let init = match &raw.init {
            InitKind::Plan(p) => InitKind::Plan(base.join(p)),
            other => other.clone(),
        };
        let mut spec = Spec {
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
            time_segments,
            objective,
            model: raw.model,
            hessian: raw.hessian,
            init,
            solver: raw.solver.clone(),
            warnings: heading_warnings,
            discs_out_of_reach: Vec::new(),
            tolerances_out_of_reach: Vec::new(),
            raw,
        };
        spec.survey();
        Ok(spec)
    }

    /// What the checks leave to say: the rows no motion can make bind
    /// (discs out of reach, tolerances that cannot bind), gaps narrower
    /// than the robot, default bounds on a robot of one's own; as
    /// [`Spec::warnings`] and the out-of-reach lists.
    fn survey(&mut self) {
        let stretch = self.time_scale.map_or(1.0, |(_, hi)| hi);
        let b = self.bounds;
        let reach = crate::reach::Reach::new(
            &self.params,
            b.v_max,
            &self.poses,
            self.h * stretch,
            self.n_steps,
        );
        self.discs_out_of_reach = (0..self.obstacles.len())
            .filter(|&j| reach.disc_out_of_reach(&self.obstacles[j], self.robot_radius))
            .collect();
        let gaps = crate::gaps::narrow_gaps(
            &self.obstacles,
            self.robot_radius,
            &self.poses,
            self.params.body_velocity(b.v_max, b.v_max).0,
            stretch,
        );
        self.warnings
            .extend(gaps.into_iter().map(crate::SpecWarning::NarrowGap));
        for (i, p) in self.poses.iter().enumerate() {
            if let Some(d) = p.tolerance.and_then(|t| t.position) {
                let farthest = reach.farthest_from(i);
                if farthest < d {
                    self.tolerances_out_of_reach.push(i);
                    self.warnings.push(crate::SpecWarning::ToleranceNeverBinds {
                        field: format!("waypoints[{}].tolerance.position", i - 1),
                        tolerance: d,
                        reach: farthest,
                    });
                }
            }
        }
        let defaulted = self.raw.bounds.defaulted();
        let own_robot = self.raw.params.is_some() && self.params != Params::default();
        if own_robot && !defaulted.is_empty() {
            self.warnings.push(crate::SpecWarning::DefaultBounds {
                defaulted,
                bounds: b,
            });
        }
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
            wip_format::json::read_located::<ParamOverrides>(&text).map_err(|located| {
                SpecError::ReferencedJson {
                    field: "params".into(),
                    what: "the robot's parameters file".into(),
                    path: path.clone(),
                    located: Box::new(located),
                }
            })?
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
            format!("must be after the start (t > 0), got {}", given(goal_t)),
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
                given(alpha0.abs()),
                given(b.alpha_max)
            ),
        ));
    }
    let mut v0 = v0;
    for (j, vj) in v0.iter_mut().enumerate() {
        // As at the goal: a speed of exactly `2 rw v_max` is within the bound.
        if vj.abs() <= b.v_max * (1.0 + 4.0 * f64::EPSILON) {
            *vj = vj.clamp(-b.v_max, b.v_max);
        } else {
            return Err(SpecError::field(
                format!("start.v[{j}]"),
                format!(
                    "|v| = {} rad/s already exceeds bounds.v_max = {} rad/s",
                    given(vj.abs()),
                    given(b.v_max)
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
                    given(t),
                    grid_time(prev.node, h)
                ),
            ));
        }
        if node >= n_steps {
            return Err(SpecError::field(
                format!("{name}.t"),
                format!(
                    "t = {} s is not before the goal's t = {} s",
                    given(t),
                    given(goal_t)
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
        // A speed of exactly `2 rw v_max` is allowed: its rates may exceed
        // `v_max` by the rounding of `v / (2 rw)`.
        let within = |r: f64| r.abs() <= b.v_max * (1.0 + 4.0 * f64::EPSILON);
        if let Some(r) = rates.iter().find(|r| !within(**r)) {
            return Err(SpecError::field(
                format!("{name}.v"),
                format!(
                    "needs a wheel rate of {} rad/s, more than bounds.v_max = {} rad/s",
                    given(r.abs()),
                    given(b.v_max)
                ),
            ));
        }
        out.push((node, rates.map(|r| r.clamp(-b.v_max, b.v_max))));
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
                format!("must be a positive number, got {}", given(v)),
            ));
        }
        // Beyond these, steps of s·h stop being a sensible discretisation.
        if !(1e-3..=1e3).contains(&v) {
            return Err(SpecError::field(
                format!("timing.{name}"),
                format!("must lie in [0.001, 1000], got {}", given(v)),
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
    Ok((t.free != FreeTiming::Fixed).then_some((t.min_scale, t.max_scale)))
}

/// The step ranges that each have their own time scale: none with a fixed
/// final time, the whole horizon with one scale, each segment between
/// consecutive pinned nodes with `"per-segment"`.
fn time_segments(timing: Option<&Timing>, poses: &[NodePose]) -> Vec<std::ops::Range<usize>> {
    match timing.map_or(FreeTiming::Fixed, |t| t.free) {
        FreeTiming::Fixed => Vec::new(),
        FreeTiming::Whole => std::iter::once(0..poses[poses.len() - 1].node).collect(),
        FreeTiming::PerSegment => poses.windows(2).map(|w| w[0].node..w[1].node).collect(),
    }
}

/// The objective's weights are finite, non-negative, not both zero, and a
/// time weight comes with a free final time.
fn check_objective(
    w: ObjectiveWeights,
    time_scale: Option<(f64, f64)>,
) -> Result<ObjectiveWeights, SpecError> {
    let (lo, hi) = WEIGHT_RANGE;
    for (name, v) in [("effort", w.effort), ("time", w.time)] {
        if !(v == 0.0 || (lo..=hi).contains(&v)) {
            return Err(SpecError::field(
                format!("objective.{name}"),
                format!(
                    "must be 0 or between {} and {} (only the weights' ratio matters: \
                     scale both), got {}",
                    short(lo),
                    short(hi),
                    given(v)
                ),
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
                given(robot_radius)
            ),
        ));
    }
    if obstacles.len() > MAX_OBSTACLES {
        return Err(SpecError::field(
            "obstacles",
            format!(
                "{} discs are more than the {MAX_OBSTACLES} this tool accepts (each adds \
                 2N + 1 rows to the problem)",
                obstacles.len()
            ),
        ));
    }
    for (j, o) in obstacles.iter().enumerate() {
        for (name, v) in [("x", o.x), ("y", o.y), ("radius", o.radius)] {
            if !v.is_finite() {
                return Err(SpecError::field(
                    format!("obstacles[{j}].{name}"),
                    format!("must be a finite number, got {}", given(v)),
                ));
            }
            // The clearance rows bound squared distances: a disc beyond
            // the poses' range overflowed them to infinity.
            check_coordinate(&format!("obstacles[{j}]"), name, v)?;
        }
        if o.radius <= 0.0 {
            return Err(SpecError::field(
                format!("obstacles[{j}].radius"),
                format!("must be positive, got {} m", given(o.radius)),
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
                        given(o.radius),
                        given(robot_radius),
                        short((p.x - o.x).hypot(p.y - o.y)),
                        short(-c)
                    ),
                ));
            }
        }
    }
    Ok(())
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

/// A length or coordinate `owner.field` (m) within ±[`MAX_COORDINATE`].
fn check_coordinate(owner: &str, field: &str, v: f64) -> Result<(), SpecError> {
    if v.abs() > MAX_COORDINATE {
        return Err(SpecError::field(
            format!("{owner}.{field}"),
            format!(
                "{} m is outside the range this tool accepts, |{field}| ≤ {} m",
                given(v),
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
                    format!("must be a finite number, got {}", given(v)),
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
                format!("must be a positive number, got {}", given(v)),
            ));
        }
    }
    if b.alpha_max >= std::f64::consts::FRAC_PI_2 {
        return Err(SpecError::field(
            "bounds.alpha_max",
            format!(
                "must be below π/2 (the body would lie on the ground), got {}",
                given(b.alpha_max)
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
            format!("must be a non-negative time in seconds, got {}", given(t)),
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
                given(t),
                given(h)
            ),
        ));
    }
    if (t - k * h).abs() > GRID_TOLERANCE {
        return Err(SpecError::field(
            field,
            format!(
                "t = {} s is not a multiple of h = {} s (nearest grid times: {} s and {} s)",
                given(t),
                given(h),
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
                given(b.v_max),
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
