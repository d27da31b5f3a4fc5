//! The plan document `wip-plan/1`: what `wip plan` writes and every other
//! command reads (docs/CONTRACTS.md).

use crate::choices::{init_text, HessianKind, InitKind};
use crate::num::csv;
use crate::read::{check_finite_rows, nan_if_null, nan_if_null_vec, Document, Problem};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use wip_model::batch::Formulation;
use wip_model::state::{Control, State, CONTROL_NAMES, STATE_NAMES};
use wip_model::Params;

/// The format tag of plan files.
pub const PLAN_FORMAT: &str = "wip-plan/1";

/// The CSV headers of the state's columns, in the state order, with their
/// units (SI; angles in rad): the same in every CSV the tools write.
pub const CSV_STATE_COLUMNS: [&str; 9] = [
    "x [m]",
    "y [m]",
    "theta [rad]",
    "alpha [rad]",
    "phi1 [rad]",
    "phi2 [rad]",
    "v_alpha [rad/s]",
    "v_phi1 [rad/s]",
    "v_phi2 [rad/s]",
];

/// The CSV headers of the torques' columns, with their unit.
pub const CSV_TORQUE_COLUMNS: [&str; 2] = ["tau1 [N m]", "tau2 [N m]"];

/// Times that must land on the grid `k h` may miss it by this much, relative to `1 + |t|`.
pub const GRID_TOLERANCE: f64 = 1e-9;

/// Bounds of the problem (20). All are variable bounds in the NLP.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// `|τ_k|∞ ≤ tau_max` (N m).
    pub tau_max: f64,
    /// `|v_k^j| ≤ v_max` for the tilt and wheel rates (rad/s).
    pub v_max: f64,
    /// `|α_k| ≤ alpha_max` (rad).
    pub alpha_max: f64,
}

impl Default for Bounds {
    /// The bounds of the paper's task for the default robot (MODEL.md).
    fn default() -> Self {
        Bounds {
            tau_max: 0.1,
            v_max: 50.0,
            alpha_max: 0.5,
        }
    }
}

impl Bounds {
    /// Check the bounds a plan records: `tau_max` and `v_max` positive and
    /// finite, `alpha_max` in (0, π/2] (beyond, the body lies on the
    /// ground); the problem names the field (`bounds.alpha_max`).
    pub fn check(&self) -> Result<(), Problem> {
        for (field, v, unit) in [
            ("bounds.tau_max", self.tau_max, "N m"),
            ("bounds.v_max", self.v_max, "rad/s"),
            ("bounds.alpha_max", self.alpha_max, "rad"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Problem::new(
                    field,
                    format!(
                        "must be a positive number of {unit}, got {}",
                        crate::num::short(v)
                    ),
                ));
            }
        }
        if self.alpha_max > std::f64::consts::FRAC_PI_2 {
            return Err(Problem::new(
                "bounds.alpha_max",
                format!(
                    "must be at most π/2 rad (the body would lie on the ground), got {}",
                    crate::num::short(self.alpha_max)
                ),
            ));
        }
        Ok(())
    }
}

/// A pose pinned at a node of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NodePose {
    /// Node index k (time k·h).
    pub node: usize,
    /// Time (s).
    pub t: f64,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Heading (rad); `None` leaves it free (waypoints only).
    pub theta: Option<f64>,
    /// How near the plan must pass (waypoints only); `None`: exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<Tolerance>,
}

/// A waypoint's tolerance: the plan's pose at its node lies within
/// `position` (m) of `(x, y)` and within `heading` (rad) of `theta`; a part
/// left out is pinned exactly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Distance from the waypoint's position (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// Difference from the waypoint's heading (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
}

/// A disc the robot must stay out of: its centre keeps at least `radius +
/// robot_radius` from `(x, y)` at every node and at the midpoint of every step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub radius: f64,
}

impl Obstacle {
    /// The robot centre's clearance from this disc inflated by `robot_radius`
    /// (m; negative inside).
    pub fn clearance(&self, x: f64, y: f64, robot_radius: f64) -> f64 {
        (x - self.x).hypot(y - self.y) - (self.radius + robot_radius)
    }
}

/// Multipliers of the solve, for warm starts and sensitivity.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Multipliers {
    /// One per dynamics row (of the scaled constraints IPOPT saw).
    pub dynamics: Vec<f64>,
    /// Lower-bound multipliers, one per variable.
    pub bound_lower: Vec<f64>,
    /// Upper-bound multipliers, one per variable.
    pub bound_upper: Vec<f64>,
    /// One per distance row: the obstacles' clearance rows (nodes then
    /// midpoints, per obstacle), then the waypoints' position tolerances (see
    /// docs/CONTRACTS.md); empty without either.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distance: Vec<f64>,
}

/// How the obstacle rows were screened: the solve had the rows near the
/// initial path; every row was checked at the answer, and while some were
/// violated the solve was repeated from the same initial point with the rows
/// near the answer added.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Screening {
    /// Distance rows IPOPT had in the last solve.
    pub rows_solved: usize,
    /// Distance rows of the spec (every one is satisfied by the plan).
    pub rows_all: usize,
    /// Solves in all (1 when the first already satisfied every row).
    pub rounds: usize,
    /// Rows left out of every solve because no motion within the bounds can
    /// make them bind (discs out of reach, position tolerances larger than
    /// any distance the robot gets from its waypoint); checked at the answer.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rows_out_of_reach: usize,
    /// The obstacles (indices) whose rows are all out of reach.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub discs_out_of_reach: Vec<usize>,
}

/// The multi-start of a solve (`search.starts` above 1): every start, and
/// which one the plan is. Absent when the plan came from one start.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Search {
    /// The starts in their fixed order: the spec's own initial guess first,
    /// then guesses along planar paths of other homotopy classes, shortest first.
    pub starts: Vec<SearchStart>,
    /// The start this plan is (index in `starts`): the lowest objective among
    /// the converged ones, the earlier on a tie; absent when none converged
    /// (the plan is then the first start's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub winner: Option<usize>,
    /// Wall time of the whole multi-start (s).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub wall_seconds: f64,
}

/// Where a start of a multi-start solve started from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum StartGuess {
    /// The spec's own initial guess (its `init`).
    #[default]
    Spec,
    /// A consistent guess along a planar path of another homotopy class.
    Class,
}

/// One start of a multi-start solve.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SearchStart {
    /// Where it started.
    pub guess: StartGuess,
    /// The homotopy class of the initial guess: per obstacle, in the spec's
    /// order, `L` when the disc lies to the path's left (the path winds
    /// counter-clockwise round its centre), `R` to its right.
    pub class: String,
    /// The class of the start's answer (the solve may change sides).
    pub reached_class: String,
    /// How its solve ended (in the document, its words: "solved", or why
    /// it stopped; an error before any solve is its message).
    #[serde(with = "crate::status_words")]
    pub status: wip_ocp::Termination,
    /// Whether it converged.
    pub converged: bool,
    /// Its objective (NaN when it never reached a solve).
    #[serde(deserialize_with = "nan_if_null")]
    pub objective: f64,
    /// IPOPT iterations.
    pub iterations: usize,
    /// Wall time of its solve (s).
    #[serde(deserialize_with = "nan_if_null")]
    pub solve_seconds: f64,
    /// Its answer's path: `(x, y)` of every node (empty when it never reached a solve).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 2]>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// A run of steps of one length: one segment between two pinned poses of a
/// plan whose segments were timed apart (`"timing": {"free": "per-segment"}`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeSegment {
    /// Its number of steps.
    pub steps: usize,
    /// Its time scale: its steps last `time_scale` times the spec's `h`.
    pub time_scale: f64,
    /// The length of its steps (s).
    pub h: f64,
}

/// Tool and solver versions.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Versions {
    /// This tool's version.
    pub wip: String,
    /// IPOPT's version.
    pub ipopt: String,
}

/// IPOPT's iterations, one entry per iteration in column form (for convergence plots).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct History {
    /// Iteration number.
    pub iter: Vec<usize>,
    /// Objective.
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub objective: Vec<f64>,
    /// Primal infeasibility (largest scaled constraint violation).
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub inf_pr: Vec<f64>,
    /// Dual infeasibility.
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub inf_du: Vec<f64>,
    /// Barrier parameter.
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub mu: Vec<f64>,
    /// Whether the iteration was in the restoration phase.
    pub restoration: Vec<bool>,
}

fn nan() -> f64 {
    f64::NAN
}

/// A planned motion, converged or not (`wip-plan/1`).
///
/// Required: the motion (`h`, `n_steps`, `params`, `bounds`, `t`, `states`,
/// `controls`) and the outcome (`status`, `converged`, `objective`, `model`,
/// `max_dynamics_residual`); the rest of the solve's record may be absent
/// (plans from other tools, trimmed fixtures).
///
/// `S` is the type of the echoed spec: the planner writes its own spec type;
/// readers that do not look at it keep it as JSON (the default).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Plan<S = serde_json::Value> {
    /// Always [`PLAN_FORMAT`].
    pub format: String,
    /// How the solve ended; the document says it in words ("solved", "time
    /// limit of 5 s reached", IPOPT's status described, ...).
    #[serde(with = "crate::status_words")]
    pub status: wip_ocp::Termination,
    /// True when IPOPT reported success.
    pub converged: bool,
    /// A plain-language diagnosis (empty when solved).
    #[serde(default)]
    pub message: String,
    /// Objective (19) at the returned point.
    #[serde(deserialize_with = "nan_if_null")]
    pub objective: f64,
    /// IPOPT iterations (0 when absent).
    #[serde(default)]
    pub iterations: usize,
    /// Wall time of the solve (s; NaN when absent).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub solve_seconds: f64,
    /// Time spent evaluating the NLP functions (s; NaN when absent).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub function_seconds: f64,
    /// The model of the dynamics constraints.
    pub model: Formulation,
    /// How second derivatives were computed (absent in plans not made by a solve).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hessian: Option<HessianKind>,
    /// The initial guess used (`"interpolate"`, `"consistent"`, `"plan:PATH"`).
    #[serde(default, with = "init_text", skip_serializing_if = "Option::is_none")]
    pub init: Option<InitKind>,
    /// Time step (s): the true one, `time_scale` times the spec's `h` when
    /// the final time was free.
    pub h: f64,
    /// The time scale the solve chose when the spec's final time was free
    /// (`timing.free`): every time of the spec, and its step, multiplied by it.
    /// Absent when the timing was fixed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_scale: Option<f64>,
    /// The segments of steps of one length, in order, when the plan's
    /// segments were timed apart (then `h` is the mean step and `t` the
    /// true times); empty when every step lasts `h`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<TimeSegment>,
    /// Number of steps N.
    pub n_steps: usize,
    /// Robot parameters.
    pub params: Params,
    /// Bounds.
    pub bounds: Bounds,
    /// Node times (N+1).
    pub t: Vec<f64>,
    /// States (N+1 rows of 9: x, y, θ, α, φ1, φ2, vα, vφ1, vφ2).
    pub states: Vec<State>,
    /// Controls (N rows of τ1, τ2).
    pub controls: Vec<Control>,
    /// Pinned poses: the start, the waypoints and the goal.
    #[serde(default)]
    pub waypoints: Vec<NodePose>,
    /// Discs the robot kept out of (empty when none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
    /// The robot's footprint radius the clearance counts with (m; absent without obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_radius: Option<f64>,
    /// Multipliers (absent in plans not made by a solve; warm starts then start cold).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multipliers: Option<Multipliers>,
    /// The screening of the obstacle rows (absent when the solve had them all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screening: Option<Screening>,
    /// Every start of a multi-start solve and which one won (absent after one start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<Search>,
    /// Largest dynamics residual in model units (unscaled).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_dynamics_residual: f64,
    /// Largest violation of a variable bound (NaN when absent).
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_bound_violation: f64,
    /// The spec, echoed.
    #[serde(default = "Option::default", skip_serializing_if = "Option::is_none")]
    pub spec: Option<S>,
    /// The iterate history.
    #[serde(default)]
    pub history: History,
    /// IPOPT options set for this solve (name, value).
    #[serde(default)]
    pub options: Vec<(String, String)>,
    /// Versions.
    #[serde(default)]
    pub versions: Versions,
}

impl<S> Plan<S> {
    /// The points the obstacles' clearance is kept at: every node's `(x, y)`
    /// and every step's midpoint, with the node (a midpoint `k + ½` gives `k`).
    pub fn clearance_points(&self) -> impl Iterator<Item = (f64, f64, usize)> + '_ {
        let s = &self.states;
        let nodes = s.iter().enumerate().map(|(k, a)| (a[0], a[1], k));
        let midpoints = s
            .windows(2)
            .enumerate()
            .map(|(k, w)| (0.5 * (w[0][0] + w[1][0]), 0.5 * (w[0][1] + w[1][1]), k));
        nodes.chain(midpoints)
    }

    /// The smallest clearance from the obstacles (m; negative inside one) over
    /// [`Plan::clearance_points`], with the obstacle's index and the node;
    /// `None` without obstacles.
    pub fn min_clearance(&self) -> Option<(f64, usize, usize)> {
        let r = self.robot_radius.unwrap_or(0.0);
        self.obstacles
            .iter()
            .enumerate()
            .flat_map(|(i, o)| {
                self.clearance_points()
                    .map(move |(x, y, k)| (o.clearance(x, y, r), i, k))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// A plan document for a motion that did not come from a solve (tests,
    /// demos, other planners): `states` has one row more than `controls`, the
    /// times are `k h`, the solve's fields are empty and `status` says `status`.
    pub fn from_motion(
        status: &str,
        params: Params,
        bounds: Bounds,
        h: f64,
        states: Vec<State>,
        controls: Vec<Control>,
    ) -> Plan<S> {
        let n = controls.len();
        Plan {
            format: PLAN_FORMAT.into(),
            status: status.parse().unwrap_or_else(|never| match never {}),
            converged: true,
            message: String::new(),
            objective: controls
                .iter()
                .map(|u| 0.5 * h * (u[0] * u[0] + u[1] * u[1]))
                .sum(),
            iterations: 0,
            solve_seconds: 0.0,
            function_seconds: 0.0,
            model: Formulation::Explicit,
            hessian: None,
            init: None,
            h,
            n_steps: n,
            params,
            bounds,
            t: (0..=n).map(|k| k as f64 * h).collect(),
            states,
            controls,
            waypoints: Vec::new(),
            obstacles: Vec::new(),
            robot_radius: None,
            time_scale: None,
            segments: Vec::new(),
            multipliers: None,
            screening: None,
            search: None,
            max_dynamics_residual: f64::NAN,
            max_bound_violation: 0.0,
            spec: None,
            history: History::default(),
            options: Vec::new(),
            versions: Versions::default(),
        }
    }

    /// Duration (s): `N h`, or the sum of the segments' steps.
    pub fn duration(&self) -> f64 {
        if self.segments.is_empty() {
            self.n_steps as f64 * self.h
        } else {
            self.segments.iter().map(|s| s.steps as f64 * s.h).sum()
        }
    }

    /// The length of step `k` (s): `h`, or its segment's step.
    pub fn step_length(&self, k: usize) -> f64 {
        let mut first = 0;
        for s in &self.segments {
            if k < first + s.steps {
                return s.h;
            }
            first += s.steps;
        }
        self.h
    }

    /// CSV: one row per node, `t, x, y, θ, α, φ1, φ2, vα, vφ1, vφ2, τ1, τ2`
    /// (no torques at the last node), each column's unit in its header
    /// ([`CSV_STATE_COLUMNS`]).
    pub fn to_csv(&self) -> String {
        let mut out = format!(
            "t [s],{},{}\n",
            CSV_STATE_COLUMNS.join(","),
            CSV_TORQUE_COLUMNS.join(",")
        );
        for (k, s) in self.states.iter().enumerate() {
            out.push_str(&csv(self.t[k]));
            for v in s {
                out.push(',');
                out.push_str(&csv(*v));
            }
            match self.controls.get(k) {
                Some(u) => out.push_str(&format!(",{},{}\n", csv(u[0]), csv(u[1]))),
                None => out.push_str(",,\n"),
            }
        }
        out
    }

    /// Check the plan's consistency: format tag, step, bounds, lengths, the
    /// uniform grid, finite states and controls, the robot's parameters, the
    /// history's columns.
    pub fn check(&self) -> Result<(), Problem> {
        if self.format != PLAN_FORMAT {
            return Err(Problem::new(
                "format",
                format!("is {:?}, expected {PLAN_FORMAT:?}", self.format),
            ));
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(Problem::new(
                "h",
                format!("must be a positive number of seconds, got {}", self.h),
            ));
        }
        self.bounds.check()?;
        if let Some(s) = self.time_scale {
            if !(s.is_finite() && s > 0.0) {
                return Err(Problem::new(
                    "time_scale",
                    format!("must be a positive number, got {s}"),
                ));
            }
        }
        let n = self.n_steps;
        if n == 0 {
            return Err(Problem::new("n_steps", "must be at least 1"));
        }
        // n_steps = 2^64 − 1 would wrap to 0 rows.
        let Some(nodes) = n.checked_add(1) else {
            return Err(Problem::new(
                "n_steps",
                format!("{n} is not a number of steps this plan can hold"),
            ));
        };
        for (name, len, want) in [
            ("states", self.states.len(), nodes),
            ("t", self.t.len(), nodes),
            ("controls", self.controls.len(), n),
        ] {
            if len != want {
                return Err(Problem::new(
                    name,
                    format!("has {len} rows; n_steps = {n} needs {want}"),
                ));
            }
        }
        if self.segments.is_empty() {
            for (k, &t) in self.t.iter().enumerate() {
                let grid = k as f64 * self.h;
                let on_grid = (t - grid).abs() <= GRID_TOLERANCE * (1.0 + t.abs());
                if !on_grid {
                    return Err(Problem::new(
                        format!("t[{k}]"),
                        format!("{t} is not k h = {grid} (the grid must be uniform with step h)"),
                    ));
                }
            }
        } else {
            self.check_segments()?;
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            if !(o.x.is_finite() && o.y.is_finite() && o.radius.is_finite() && o.radius > 0.0) {
                return Err(Problem::new(
                    format!("obstacles[{i}]"),
                    "needs a finite centre and a positive radius",
                ));
            }
        }
        if let Some(r) = self.robot_radius {
            if !(r.is_finite() && r >= 0.0) {
                return Err(Problem::new(
                    "robot_radius",
                    format!("must be a non-negative number of metres, got {r}"),
                ));
            }
        }
        check_finite_rows("states", &self.states, &STATE_NAMES)?;
        check_finite_rows("controls", &self.controls, &CONTROL_NAMES)?;
        self.params
            .validate()
            .map_err(|e| Problem::new("params", e.to_string()))?;
        let h = &self.history;
        let m = h.iter.len();
        for (name, len) in [
            ("objective", h.objective.len()),
            ("inf_pr", h.inf_pr.len()),
            ("inf_du", h.inf_du.len()),
            ("mu", h.mu.len()),
            ("restoration", h.restoration.len()),
        ] {
            if len != m {
                return Err(Problem::new(
                    format!("history.{name}"),
                    format!("has {len} entries but history.iter has {m}"),
                ));
            }
        }
        Ok(())
    }
}

impl<S> Plan<S> {
    /// The segments cover the steps, each of a positive step, and the times
    /// add their steps up from 0.
    fn check_segments(&self) -> Result<(), Problem> {
        let total: usize = self.segments.iter().map(|s| s.steps).sum();
        if total != self.n_steps {
            return Err(Problem::new(
                "segments",
                format!("hold {total} steps; n_steps = {}", self.n_steps),
            ));
        }
        for (i, s) in self.segments.iter().enumerate() {
            if !(s.h.is_finite() && s.h > 0.0 && s.time_scale.is_finite() && s.time_scale > 0.0) {
                return Err(Problem::new(
                    format!("segments[{i}]"),
                    "needs a positive step h and time_scale",
                ));
            }
        }
        let mut t = 0.0;
        for (k, &tk) in self.t.iter().enumerate() {
            if (tk - t).abs() > GRID_TOLERANCE * (1.0 + t.abs()) {
                return Err(Problem::new(
                    format!("t[{k}]"),
                    format!("{tk} is not the sum of the segments' steps before it, {t}"),
                ));
            }
            if k < self.n_steps {
                t += self.step_length(k);
            }
        }
        Ok(())
    }
}

impl<S: Serialize> Plan<S> {
    /// The plan document as JSON (pretty-printed, as `wip plan` writes it).
    pub fn to_json(&self) -> String {
        // Plain data with string keys: serialising it cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Write the plan document (JSON) to `writer`.
    pub fn write_to(&self, mut writer: impl std::io::Write) -> std::io::Result<()> {
        writer.write_all(self.to_json().as_bytes())?;
        writer.write_all(b"\n")?;
        writer.flush()
    }

    /// Save the plan document to `path` atomically, by the rules of `wip
    /// plan -o` ([`crate::output::write_atomic`]): written to a temporary
    /// file beside it (its missing folders made), then renamed over it, so
    /// that `path` holds the old document or the new one, never part of one.
    pub fn save(&self, path: &std::path::Path) -> Result<(), crate::output::OutputError> {
        let mut bytes = self.to_json().into_bytes();
        bytes.push(b'\n');
        crate::output::write_atomic(path, &bytes)
    }
}

impl<S: DeserializeOwned> Document for Plan<S> {
    const FORMAT: &'static str = PLAN_FORMAT;
    const KIND: &'static str = "plan";
    fn validate(&self) -> Result<(), Problem> {
        self.check()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_plan_reads_back_and_a_failed_save_keeps_the_old_file() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let path = dir.join("p.json");
        let plan: Plan = Plan::from_motion(
            "test",
            Params::default(),
            Bounds::default(),
            0.1,
            vec![[0.0; 9]; 3],
            vec![[0.5, -0.5]; 2],
        );
        plan.save(&path).unwrap();
        let back = crate::read_plan(&path).unwrap();
        assert_eq!(back.controls, plan.controls);
        let mut bytes = Vec::new();
        plan.write_to(&mut bytes).unwrap();
        assert_eq!(bytes, std::fs::read(&path).unwrap());
        // Under a file as if it were a folder: an error, and the file and
        // the folder stay as they were.
        let before = std::fs::read(&path).unwrap();
        assert!(plan.save(&path.join("p.json")).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), before);
        assert_eq!(std::fs::read_dir(dir).unwrap().count(), 1);
        // A missing folder is made, as `wip plan -o` makes it.
        plan.save(&dir.join("new/p.json")).unwrap();
        assert_eq!(std::fs::read(dir.join("new/p.json")).unwrap(), before);
    }

    #[test]
    fn csv_numbers_are_short_and_read_back_exactly() {
        let mut states = vec![[0.0; 9]; 2];
        states[1][3] = 1.5990250355182585e-34;
        states[1][0] = 0.30000000000000004;
        let plan: Plan = Plan::from_motion(
            "test",
            Params::default(),
            Bounds::default(),
            0.1,
            states.clone(),
            vec![[-2.5e-20, 0.01]],
        );
        let csv = plan.to_csv();
        assert!(csv.contains(",1.5990250355182585e-34,"), "{csv}");
        assert!(csv.contains("-2.5e-20,0.01"), "{csv}");
        // Every field reads back to the same number, and none is long.
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        for (k, row) in rows.iter().enumerate() {
            let fields: Vec<&str> = row.split(',').collect();
            assert!(fields.iter().all(|f| f.len() <= 24), "{row}");
            for (j, f) in fields[1..10].iter().enumerate() {
                assert_eq!(f.parse::<f64>().unwrap(), states[k][j]);
            }
        }
    }

    #[test]
    fn a_plan_whose_bounds_no_robot_can_have_is_refused_naming_the_bound() {
        let good: Plan = Plan::from_motion(
            "test",
            Params::default(),
            Bounds::default(),
            0.1,
            vec![[0.0; 9]; 3],
            vec![[0.0; 2]; 2],
        );
        let read = |bounds: serde_json::Value| {
            let mut v = serde_json::to_value(&good).unwrap();
            v["bounds"] = bounds;
            Plan::<serde_json::Value>::from_json_str(&v.to_string(), "plan.json")
        };
        assert!(read(serde_json::json!({"tau_max": 0.1, "v_max": 50, "alpha_max": 0.5})).is_ok());
        // π/2 itself is the last tilt a plan may allow.
        let upright_limit = std::f64::consts::FRAC_PI_2;
        assert!(
            read(serde_json::json!({"tau_max": 0.1, "v_max": 50, "alpha_max": upright_limit}))
                .is_ok()
        );
        for (bounds, field) in [
            (
                serde_json::json!({"tau_max": 0, "v_max": 50, "alpha_max": 0.5}),
                "bounds.tau_max",
            ),
            (
                serde_json::json!({"tau_max": -1, "v_max": 50, "alpha_max": 0.5}),
                "bounds.tau_max",
            ),
            (
                serde_json::json!({"tau_max": 0.1, "v_max": 0, "alpha_max": 0.5}),
                "bounds.v_max",
            ),
            (
                serde_json::json!({"tau_max": 0.1, "v_max": 50, "alpha_max": 1e300}),
                "bounds.alpha_max",
            ),
            (
                serde_json::json!({"tau_max": 0.1, "v_max": 50, "alpha_max": 0}),
                "bounds.alpha_max",
            ),
        ] {
            match read(bounds.clone()) {
                Err(e) => assert_eq!(e.field(), field, "{bounds}: {e}"),
                Ok(_) => panic!("{bounds} was accepted"),
            }
        }
    }
}
