//! Variational models of the wheeled inverted pendulum (WIP), after the
//! project's reading of the paper (`MODEL.md`).
//!
//! - [`Params`]: the robot's physical parameters (SI units, MODEL.md's JSON names).
//! - [`Model`]: the implicit model (13)–(15) and the explicit one (16)–(18),
//!   single steps with exact Jacobians, rollouts, energy.
//! - [`batch::BatchDynamics`]: all dynamics residuals of an N-step trajectory,
//!   their Jacobian and the Hessian of `Σ λ_k c_k` in fixed sparsity patterns,
//!   for the planner's NLP.
//! - [`layout::Layout`]: where node k's state and torque sit in the NLP vector.
//! - [`pendulum`]: the pendulum study of the paper's section 3.
//! - [`Kinematics`]: the paper's wheel kinematics or rolling (MODEL.md).
//! - [`geometry`]: the parameters of a robot made of simple shapes.
//!
//! ```
//! use wip_model::{state::*, Model, Params};
//!
//! let model = Model::new(Params::default()).unwrap();
//! // Upright at rest, both wheels pushed forward with the same torque.
//! let x0: State = [0.0; NX];
//! let states = model.rollout(0.05, &x0, &[[1e-3, 1e-3]; 10]).unwrap();
//! let last = states.last().unwrap();
//! assert!(last[X] > 0.0);            // it drove forward ...
//! assert!(last[THETA].abs() < 1e-12); // ... straight (equal torques)
//! // The explicit step solves the implicit model (15):
//! let r = model.implicit_residual(0.05, &states[3], &[1e-3, 1e-3], &states[4]);
//! assert!(r.iter().all(|ri| ri.abs() < 1e-12));
//! ```
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Greek local names follow the paper (ρ, μ, ψ, ...), next to Latin ones like `p`.
#![allow(confusable_idents)]

#[cfg(test)]
mod ad; // num-dual seeding: the independent derivative route of the unit tests
pub mod batch;
pub mod choice;
pub mod error;
pub mod geometry;
mod kernels;
pub mod kinematics;
pub mod layout;
mod model;
pub mod params;
pub mod pendulum;
mod scalar;
pub mod state;

pub use batch::Formulation;
pub use choice::{Choice, UnknownChoice};
pub use error::{JsonError, ModelError, StepError};
pub use kinematics::Kinematics;
pub use model::Model;
pub use params::{ParamOverrides, Params, MAX_PARAM};
