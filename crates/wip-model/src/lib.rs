//! Variational models of the wheeled inverted pendulum (WIP).
#![warn(missing_docs)]

pub mod pendulum;
