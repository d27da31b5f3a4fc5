//! LQR tracking of a planned WIP motion (the paper's section 6, and better).
//!
//! - [`linear`]: the paper's linearised model (21), corrected, with damping.
//! - [`riccati`]: continuous and discrete algebraic Riccati solvers, PBH test.
//! - [`lqr`]: the paper's LQR design, and discrete LQR on the variational model
//!   (stationary at rest, time-varying along a plan).
//! - [`guidance`]: distance and heading errors; the map between the two models.
//! - [`reference`]: the plan to track (filled by the CLI from a plan file).
//! - [`scenario`]: the scenario file (controller, plant, disturbances).
//! - [`simulate`]: the closed loop, one run or many seeds.
//! - [`metrics`]: figures of merit and their summary over seeds.
#![warn(missing_docs)]

pub mod error;
pub mod guidance;
pub mod linear;
pub mod lqr;
pub mod metrics;
pub mod reference;
pub mod riccati;
pub mod scenario;
pub mod simulate;

pub use error::TrackError;
pub use lqr::Weights;
/// The linear-algebra crate of the public API (matrices of gains and models).
pub use nalgebra;
pub use reference::Reference;
pub use scenario::{ControllerKind, ControllerRate, Push, Scenario};
pub use simulate::{run_seeds, simulate, Controller, ControllerState, Run, SeedRuns, TrackResult};
