//! The constrained optimal control problem (19)–(20) of the paper: from a
//! waypoint spec to a verified, optimal plan, solved by IPOPT with either the
//! explicit or the implicit variational model.
//!
//! Everything a user needs is re-exported here; the modules are internal. The
//! path through the crate follows them: the spec (what the user writes, or
//! builds with [`Spec::builder`], validated) → initial guesses → the
//! transcription (the NLP handed to IPOPT, [`Transcription`]) → the solve
//! ([`solve`], [`solve_from`] for a warm start from a plan in memory) → the
//! [`Plan`] with a diagnosis in the user's terms when it failed, and
//! [`replay`] (the controls replayed through the explicit model). The
//! receding-horizon problem of nonlinear MPC ([`Horizon`]) is the same
//! transcription with a tracking objective and the start fixed to a measurement.
//!
//! ```no_run
//! use wip_plan::{solve, PlanSettings, Spec};
//! let spec = Spec::from_file("examples/paper-4-waypoints.json".as_ref()).unwrap();
//! let plan = solve(&spec, &PlanSettings::default(), None).unwrap();
//! assert!(plan.converged, "{}", plan.message);
//! println!("objective {} after {} iterations", plan.objective, plan.iterations);
//! ```
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod builder;
mod classes;
mod cross;
mod derivcheck;
mod diagnose;
mod distance;
mod error;
mod gaps;
mod headings;
mod horizon;
mod init;
mod ipopt_options;
mod iterate;
mod memory;
mod multistart;
mod plan;
mod raw;
mod reach;
mod riccati_plan;
mod segmented;
mod solve;
mod spec;
mod stagewise;
mod termination;
mod transcription;
mod verify;
mod warm;
mod warnings;

pub use builder::SpecBuilder;
pub use derivcheck::{check as check_derivatives, DerivativeCheck, WorstEntry};
pub use distance::{DistanceRow, DistanceRows, PathPoint, RowKind};
pub use error::{PlanError, SpecError};
pub use gaps::NarrowGap;
pub use horizon::{
    one_closed_loop, CoarseTail, Horizon, HorizonSolve, HorizonSolver, HorizonSpec, StepBudget,
};
pub use ipopt_options::{
    allowed_option, option_value, options_table, range_text, AllowedOption, Limit, OptionKind,
    ALLOWED_OPTIONS, REFUSAL_REASONS,
};
pub use iterate::iterate_plan;
pub use memory::{check_memory, memory_room, MemoryEstimate, MemoryLimit, MemoryRoom};
pub use multistart::{check_starts, default_starts, DEFAULT_STARTS, MAX_STARTS};
pub use plan::{History, Multipliers, Plan, Versions, PLAN_FORMAT};
pub use solve::{
    choose_linear_solver, linear_solver_rule, objective_scale, solve, solve_from, solver_options,
    solver_setup, transcribe, LastIterate, PlanSettings, SolverSetup, IN_MEMORY,
    MAX_OBJECTIVE_SCALE, OBJECTIVE_TARGET, SCREEN_MARGIN,
};
pub use spec::{
    check_solver_options, check_time_limit, MAX_COORDINATE, MAX_HEADING, MAX_OBSTACLES,
    MAX_TIME_LIMIT, WEIGHT_RANGE,
};
pub use spec::{
    Bounds, Formulation, FreeTiming, HeadingWinding, HessianKind, InitKind, LinearSolverKind,
    NodePose, ObjectiveWeights, Obstacle, ParamsSource, RawBounds, RawMotion, RawPose, RawSpec,
    RawTolerance, SearchSpec, SolverBackend, SolverSpec, Spec, Timing, GRID_TOLERANCE, MAX_STEPS,
};
pub use stagewise::{stage_map, StagewiseNlp};
pub use termination::ipopt_termination;
pub use transcription::{EvalFailure, Transcription};
pub use verify::{replay, Replay};
pub use warnings::{SolverSource, SpecWarning};
pub use wip_ocp::Termination;
