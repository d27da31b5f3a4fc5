//! LQR tracking of a planned WIP motion (the paper's section 6, and better).
//!
//! - [`linear`]: the paper's linearised model (21), corrected, with damping
//!   derived from the section 6.1 equations (and checked by finite differences).
//! - [`riccati`]: continuous (matrix sign function) and discrete (structured
//!   doubling) algebraic Riccati solvers, a PBH stabilisability test, residuals.
//! - [`lqr`]: the paper's LQR design; discrete LQR on the variational model
//!   (stationary at upright rest on a reduced state, time-varying along a plan,
//!   optionally with integral action).
//! - [`observer`]: a disturbance observer (torque bias from the explicit
//!   model's one-step prediction error) for `tvlqr-dob`.
//! - [`guidance`]: distance and heading errors; the map between the two models.
//! - [`reference`](mod@reference): the plan to track (filled by the CLI from a plan file).
//! - [`export`]: the plan as a control law at a controller's rate (`wip export`).
//! - [`scenario`]: the scenario file (controller, plant, disturbances).
//! - [`simulate`](mod@simulate): the closed loop, one run or many seeds; the result document.
//! - [`metrics`]: figures of merit and their summary over seeds.
//! - [`nmpc`]: nonlinear MPC on the variational model, re-planning at every
//!   control step with the planner's NLP (`wip_plan::Horizon`).
//! - [`scale`]: default weights that scale with the robot (Bryson's rule,
//!   calibrated on the paper's robot).
//!
//! ```
//! use wip_track::{Disturbances, reference::synthetic_reference, simulate, Controller, ControllerKind, Push, Scenario};
//!
//! // A dynamically consistent 8 s reference (a stand-in for a plan).
//! let reference = synthetic_reference(wip_model::Params::default(), 0.05, 160).unwrap();
//! // Push the robot's tilt rate by 2 rad/s after one second.
//! let scenario = Scenario { disturbances: Disturbances { pushes: vec![Push { t: 1.0, d_valpha: 2.0 }], ..Default::default() }, ..Scenario::default() };
//! let tvlqr = Controller::design(ControllerKind::Tvlqr, &reference, &scenario).unwrap();
//! let run = simulate(&reference, &tvlqr, &scenario, 0).unwrap();
//! assert!(!run.metrics.fell && run.metrics.final_position_error < 0.01);
//! // Without feedback the same push knocks it over.
//! let open = Controller::design(ControllerKind::OpenLoop, &reference, &scenario).unwrap();
//! assert!(simulate(&reference, &open, &scenario, 0).unwrap().metrics.fell);
//! ```
//!
//! # What the paper's design does on this robot
//!
//! With `Q = diag(1500, 350, 0.1, 0, 0, 1)`, `R = I` and MODEL.md's robot, the
//! closed-loop poles of (21) are −6329 (heading), −218 ± 217i, −2.48 ± 2.18i and
//! −0.32 /s; the CARE residual is ~4e-11. Sampled with a zero-order hold the
//! loop is stable only below h ≈ 3.2e-4 s (3.2 kHz); at the plan's 20 Hz the
//! spectral radius is 318. Applied to the *variational* model (rates from its
//! kinematics, torques through the force-matching map of [`guidance`]) the
//! spectral radius behaves as 1 + 750 h for small h: a closed-loop pole near
//! +750 /s, so the paper's gain does not hold the variational robot up at any
//! rate (the variational model has no motor reaction on the tilt, which (21)
//! relies on). `paper-lqr` therefore falls in every scenario; it is kept as the
//! paper's baseline. The discrete designs on the variational model are what
//! track.
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
pub mod export;
pub mod guidance;
pub mod linear;
pub mod lqr;
pub mod metrics;
pub mod nmpc;
pub mod observer;
pub mod reference;
pub mod riccati;
pub mod scale;
pub mod scenario;
pub mod simulate;

pub use error::TrackError;
pub use lqr::{WeightSettings, Weights};
/// The linear-algebra crate of the public API (matrices of gains and models).
pub use nalgebra;
pub use nmpc::{Delay, NmpcSettings};
pub use reference::{PlanLimits, Reference};
pub use scale::RobotScale;
pub use scenario::{
    ControllerKind, ControllerRate, Design, Disturbances, Plant, Push, RunSettings, Scenario,
    MAX_SEEDS,
};
pub use simulate::{
    plant_steps, run_seeds, run_seeds_parallel, run_seeds_until, simulate, track_document,
    Controller, ControllerState, Run, SeedRuns, MAX_PLANT_STEPS,
};
