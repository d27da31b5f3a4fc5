//! The stage-wise optimal control problem and a structure-exploiting solver
//! for it: a Riccati recursion ([`Riccati`]) for the Newton step of the
//! linear-quadratic subproblem ([`LqProblem`]). It knows nothing about robots.
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Index loops mirror the block algebra of the recursion and the interior point.
#![allow(clippy::needless_range_loop)]

mod dense;
mod flat;
mod ip;
mod lq;
mod problem;
mod riccati;
mod termination;

pub use flat::{FlatNlp, FlatOcp, StageMap, VarRole};
pub use ip::{InteriorPoint, Iterate, Outcome, RealTime, Settings, Status};
pub use lq::{LqProblem, LqSolution, LqStage, StageDims};
pub use problem::{DynamicsForm, EvalError, Ocp, OcpShape, StageEval, StageHessian, StageShape};
pub use riccati::{KktError, Riccati, MAX_STAGE_SIZE};
pub use termination::Termination;
