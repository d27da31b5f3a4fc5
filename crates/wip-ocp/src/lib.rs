//! The stage-wise optimal control problem and a structure-exploiting solver
//! for it: a Riccati recursion ([`Riccati`]) for the Newton step of the
//! linear-quadratic subproblem ([`LqProblem`]). It knows nothing about robots.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod dense;
mod ip;
mod lq;
mod problem;
mod riccati;

pub use lq::{LqProblem, LqSolution, LqStage, StageDims};
pub use ip::{InteriorPoint, Iterate, Outcome, Settings, Status};
pub use problem::{
    DynamicsForm, EvalError, Ocp, OcpShape, StageEval, StageHessian, StageShape,
};
pub use riccati::{KktError, Riccati, MAX_STAGE_SIZE};
