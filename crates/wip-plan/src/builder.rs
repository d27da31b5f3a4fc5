//! A spec built in code: the same checks as a spec file (the builder writes
//! a [`RawSpec`] and validates it with [`Spec::from_raw`]).

use crate::error::SpecError;
use crate::spec::{
    Bounds, Formulation, HessianKind, InitKind, Obstacle, ParamsSource, RawBounds, RawMotion,
    RawPose, RawSpec, SolverSpec, Spec,
};
use std::path::Path;
use wip_model::{Kinematics, Params};

/// Builds a [`Spec`] step by step; [`SpecBuilder::build`] validates it.
///
/// ```
/// use wip_plan::{Formulation, Spec};
/// let spec = Spec::builder(0.05)
///     .start(0.0, 0.0, 0.0)
///     .waypoint(2.0, 1.0, 0.5, None)
///     .goal(4.0, 2.0, 0.0, 0.0)
///     .model(Formulation::Implicit)
///     .build()
///     .unwrap();
/// assert_eq!(spec.n_steps, 80);
/// assert_eq!(spec.poses[1].node, 40);
/// // Started tilted and moving:
/// let moving = Spec::builder(0.05).start(0.0, 0.0, 0.0).start_motion(0.1, [0.0, 2.0, 2.0])
///     .goal(2.0, 1.0, 0.0, 0.0).build().unwrap();
/// assert_eq!(moving.start_state[3..4], [0.1]);
/// assert_eq!(moving.start_state[6..], [0.0, 2.0, 2.0]);
/// // The checks of spec files apply: a time off the grid is named.
/// let e = Spec::builder(0.05).start(0.0, 0.0, 0.0).goal(1.03, 1.0, 0.0, 0.0).build();
/// assert!(e.unwrap_err().to_string().contains("goal.t"));
/// // Every field of a spec file has its setter: tolerances, bounds, timing,
/// // the objective, obstacles, the solver.
/// let full = Spec::builder(0.05)
///     .start(0.0, 0.0, 0.0)
///     .waypoint(2.0, 1.0, 0.5, Some(0.3))
///     .waypoint_tolerance(Some(0.1), Some(5.0))
///     .goal(4.0, 2.0, 0.0, 0.0)
///     .tau_max(0.2)
///     .obstacle(1.0, -1.0, 0.2)
///     .timing(wip_plan::FreeTiming::PerSegment, 0.5, 2.0)
///     .objective(1.0, 0.1)
///     .tol(1e-9)
///     .max_iter(200)
///     .ipopt_option("acceptable_tol", 1e-6)
///     .build()
///     .unwrap();
/// assert_eq!(full.bounds.tau_max, 0.2);
/// assert_eq!(full.poses[1].tolerance.unwrap().position, Some(0.1));
/// assert_eq!(full.time_segments.len(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct SpecBuilder {
    raw: RawSpec,
}

fn pose(t: Option<f64>, x: f64, y: f64, theta: Option<f64>) -> RawPose {
    RawPose {
        t,
        x,
        y,
        theta,
        theta_deg: None,
        alpha: None,
        v: None,
        omega: None,
        tolerance: None,
    }
}

impl Spec {
    /// Start building a spec with time step `h` (s); the start and the goal are required.
    pub fn builder(h: f64) -> SpecBuilder {
        SpecBuilder {
            raw: RawSpec {
                params: None,
                h,
                start: pose(None, f64::NAN, f64::NAN, None),
                waypoints: Vec::new(),
                goal: pose(None, f64::NAN, f64::NAN, None),
                bounds: RawBounds::default(),
                obstacles: Vec::new(),
                robot_radius: None,
                timing: None,
                objective: None,
                model: Formulation::default(),
                kinematics: Kinematics::default(),
                hessian: HessianKind::default(),
                init: InitKind::default(),
                solver: SolverSpec::default(),
                heading_winding: Default::default(),
                search: Default::default(),
            },
        }
    }
}

impl SpecBuilder {
    /// The robot (default: MODEL.md's), with its kinematics (as
    /// [`SpecBuilder::kinematics`] sets it: the later call wins).
    pub fn params(mut self, params: Params) -> Self {
        self.raw.params = Some(ParamsSource::from(params));
        self.raw.kinematics = params.kinematics;
        self
    }

    /// The wheel kinematics of the model (default the paper's).
    pub fn kinematics(mut self, kinematics: Kinematics) -> Self {
        self.raw.kinematics = kinematics;
        self
    }

    /// The start pose `(x, y)` (m) and heading `theta` (rad), upright at rest.
    pub fn start(mut self, x: f64, y: f64, theta: f64) -> Self {
        self.raw.start = pose(None, x, y, Some(theta));
        self
    }

    /// Start tilted by `alpha` (rad) and moving with rates `[vα, vφ1, vφ2]` (rad/s).
    pub fn start_motion(mut self, alpha: f64, v: [f64; 3]) -> Self {
        self.raw.start.alpha = Some(alpha);
        self.raw.start.v = Some(RawMotion::Rates(v));
        self
    }

    /// A waypoint at time `t` (s): position, and a heading or `None` (free).
    pub fn waypoint(mut self, t: f64, x: f64, y: f64, theta: Option<f64>) -> Self {
        self.raw.waypoints.push(pose(Some(t), x, y, theta));
        self
    }

    /// The goal at time `t` (s), upright at rest.
    pub fn goal(mut self, t: f64, x: f64, y: f64, theta: f64) -> Self {
        self.raw.goal = pose(Some(t), x, y, Some(theta));
        self
    }

    /// The goal in motion: forward speed `v` (m/s) and heading rate `omega`
    /// (rad/s) there (default at rest).
    pub fn goal_motion(mut self, v: f64, omega: f64) -> Self {
        self.raw.goal.v = Some(RawMotion::Speed(v));
        self.raw.goal.omega = Some(omega);
        self
    }

    /// The bounds (default: the paper's).
    pub fn bounds(mut self, bounds: Bounds) -> Self {
        self.raw.bounds = bounds.into();
        self
    }

    /// A disc the robot must stay out of: centre `(x, y)` and `radius` (m).
    pub fn obstacle(mut self, x: f64, y: f64, radius: f64) -> Self {
        self.raw.obstacles.push(Obstacle { x, y, radius });
        self
    }

    /// The robot's footprint radius for the clearance (m; default `dw + rw`).
    pub fn robot_radius(mut self, radius: f64) -> Self {
        self.raw.robot_radius = Some(radius);
        self
    }

    /// A free final time: one time scale in `[min_scale, max_scale]` stretches every step.
    pub fn free_time(self, min_scale: f64, max_scale: f64) -> Self {
        self.timing(crate::spec::FreeTiming::Whole, min_scale, max_scale)
    }

    /// Which times are free, each time scale within `[min_scale, max_scale]`
    /// (`timing`; fixed by default).
    pub fn timing(mut self, free: crate::spec::FreeTiming, min_scale: f64, max_scale: f64) -> Self {
        self.raw.timing = Some(crate::spec::Timing {
            free,
            min_scale,
            max_scale,
        });
        self
    }

    /// The objective's weights of torque effort and final time.
    pub fn objective(mut self, effort: f64, time: f64) -> Self {
        self.raw.objective = Some(crate::spec::ObjectiveWeights { effort, time });
        self
    }

    /// The model of the dynamics constraints (default explicit).
    pub fn model(mut self, model: Formulation) -> Self {
        self.raw.model = model;
        self
    }

    /// Second derivatives (default exact).
    pub fn hessian(mut self, hessian: HessianKind) -> Self {
        self.raw.hessian = hessian;
        self
    }

    /// The initial guess (default consistent; a plan path is taken as given).
    pub fn init(mut self, init: InitKind) -> Self {
        self.raw.init = init;
        self
    }

    /// The solver settings (default [`SolverSpec::default`]).
    pub fn solver(mut self, solver: SolverSpec) -> Self {
        self.raw.solver = solver;
        self
    }

    /// The start in motion: forward speed `v` (m/s) and heading rate
    /// `omega` (rad/s), upright (instead of [`SpecBuilder::start_motion`]'s rates).
    pub fn start_speed(mut self, v: f64, omega: f64) -> Self {
        self.raw.start.v = Some(RawMotion::Speed(v));
        self.raw.start.omega = Some(omega);
        self
    }

    /// The last waypoint added in motion: forward speed `v` (m/s) and
    /// heading rate `omega` (rad/s) there (default: free).
    pub fn waypoint_motion(mut self, v: f64, omega: f64) -> Self {
        if let Some(w) = self.raw.waypoints.last_mut() {
            w.v = Some(RawMotion::Speed(v));
            w.omega = Some(omega);
        }
        self
    }

    /// The last waypoint added passed within `position` (m) of its `(x, y)`
    /// and within `heading_deg` (degrees) of its heading; `None` keeps that
    /// part exact (default: both exact).
    pub fn waypoint_tolerance(mut self, position: Option<f64>, heading_deg: Option<f64>) -> Self {
        if let Some(w) = self.raw.waypoints.last_mut() {
            w.tolerance = Some(crate::spec::RawTolerance {
                position,
                heading_deg,
            });
        }
        self
    }

    /// The torque bound (N m; default the default robot's 0.1).
    pub fn tau_max(mut self, tau_max: f64) -> Self {
        self.raw.bounds.tau_max = Some(tau_max);
        self
    }

    /// The tilt- and wheel-rate bound (rad/s; default 50).
    pub fn v_max(mut self, v_max: f64) -> Self {
        self.raw.bounds.v_max = Some(v_max);
        self
    }

    /// The tilt bound (rad; default 0.5).
    pub fn alpha_max(mut self, alpha_max: f64) -> Self {
        self.raw.bounds.alpha_max = Some(alpha_max);
        self
    }

    /// How pinned headings are wound (default: nearest the path's own heading).
    pub fn heading_winding(mut self, winding: crate::spec::HeadingWinding) -> Self {
        self.raw.heading_winding = winding;
        self
    }

    /// IPOPT's convergence tolerance `solver.tol` (default 1e-8).
    pub fn tol(mut self, tol: f64) -> Self {
        self.raw.solver.tol = tol;
        self
    }

    /// IPOPT's iteration limit `solver.max_iter` (default 500).
    pub fn max_iter(mut self, max_iter: usize) -> Self {
        self.raw.solver.max_iter = max_iter;
        self
    }

    /// The solve's wall-clock limit `solver.time_limit` (s; default none).
    pub fn time_limit(mut self, seconds: f64) -> Self {
        self.raw.solver.time_limit = Some(seconds);
        self
    }

    /// The linear solver of IPOPT's KKT systems (default built-in).
    pub fn linear_solver(mut self, solver: crate::spec::LinearSolverKind) -> Self {
        self.raw.solver.linear_solver = solver;
        self
    }

    /// Whether the obstacle rows are screened (default true).
    pub fn screen_obstacles(mut self, screen: bool) -> Self {
        self.raw.solver.screen_obstacles = screen;
        self
    }

    /// Solve with both models and seed this one from the better plan
    /// (`"solver": {"cross_model": true}`).
    pub fn cross_model(mut self, cross: bool) -> Self {
        self.raw.solver.cross_model = cross;
        self
    }

    /// One raw IPOPT option (`solver.options`; only those of
    /// [`crate::ALLOWED_OPTIONS`] pass [`SpecBuilder::build`]).
    pub fn ipopt_option(mut self, name: &str, value: impl Into<serde_json::Value>) -> Self {
        self.raw.solver.options.insert(name.into(), value.into());
        self
    }

    /// Validate: the checks of [`Spec::from_raw`], errors naming the field.
    pub fn build(self) -> Result<Spec, SpecError> {
        Spec::from_raw(self.raw, Path::new(""))
    }
}
