//! One module per subcommand.
pub mod batch;
pub mod doctor;
pub mod export;
pub mod hs071;
pub mod lqr;
pub mod pendulum;
pub mod plan;
pub mod replay;
pub mod report;
pub mod robot;
pub mod step;
pub mod track;
