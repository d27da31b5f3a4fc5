//! One module per subcommand.
pub mod hs071;
pub mod pendulum;
pub mod step;
