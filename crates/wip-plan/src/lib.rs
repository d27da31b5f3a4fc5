//! The constrained optimal control problem (19)–(20) of the paper: from a JSON
//! waypoint spec to a verified, optimal plan, solved by IPOPT with either the
//! explicit or the implicit variational model.
//!
//! The path through the crate follows the files:
//! [`spec`] (what the user writes, validated) → [`init`] (initial guesses) →
//! [`transcription`] (the NLP handed to IPOPT) → [`solve`](mod@solve) (options, the solve,
//! the [`plan::Plan`]) → [`diagnose`] (failures in the user's terms) and
//! [`verify`] (the controls replayed through the explicit model).
//!
//! ```no_run
//! use wip_plan::{solve, PlanSettings, Spec};
//! let spec = Spec::from_file("examples/paper-4-waypoints.json".as_ref()).unwrap();
//! let plan = solve(&spec, &PlanSettings::default(), None).unwrap();
//! assert!(plan.converged, "{}", plan.message);
//! println!("objective {} after {} iterations", plan.objective, plan.iterations);
//! ```
#![warn(missing_docs)]

pub mod derivcheck;
pub mod diagnose;
pub mod error;
pub mod init;
pub mod plan;
pub mod solve;
pub mod spec;
pub mod transcription;
pub mod verify;
pub mod warm;

pub use error::{PlanError, SpecError};
pub use plan::Plan;
pub use solve::{solve, transcribe, PlanSettings};
pub use spec::{Formulation, HessianKind, InitKind, Spec};
