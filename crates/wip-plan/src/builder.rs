//! A spec built in code: the same checks as a spec file (the builder writes
//! a [`RawSpec`] and validates it with [`Spec::from_raw`]).

use crate::error::SpecError;
use crate::spec::{
    Bounds, Formulation, HessianKind, InitKind, Obstacle, ParamsSource, RawMotion, RawPose,
    RawSpec, SolverSpec, Spec,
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
                bounds: Bounds::default(),
                obstacles: Vec::new(),
                robot_radius: None,
                timing: None,
                objective: None,
                model: Formulation::default(),
                kinematics: Kinematics::default(),
                hessian: HessianKind::default(),
                init: InitKind::default(),
                solver: SolverSpec::default(),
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
        self.raw.bounds = bounds;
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
    pub fn free_time(mut self, min_scale: f64, max_scale: f64) -> Self {
        self.raw.timing = Some(crate::spec::Timing {
            free: true,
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

    /// Validate: the checks of [`Spec::from_raw`], errors naming the field.
    pub fn build(self) -> Result<Spec, SpecError> {
        Spec::from_raw(self.raw, Path::new(""))
    }
}
