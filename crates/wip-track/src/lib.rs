//! LQR tracking of a planned WIP motion (the paper's section 6, and better).
//!
//! - [`linear`]: the paper's linearised model (21), corrected, with damping.
//! - [`riccati`]: continuous and discrete algebraic Riccati solvers, PBH test.
#![warn(missing_docs)]

pub mod error;
pub mod linear;
pub mod riccati;

pub use error::TrackError;
