//! How a solve ended, whichever solver ran it: one enum for IPOPT's return
//! codes and for the interior point of this crate (Clarabel's
//! `SolverStatus` is the model). Callers match on it; its words
//! ([`fmt::Display`], read back by [`str::parse`]) are those the plan
//! document writes, IPOPT's own descriptions for IPOPT's outcomes.

use std::fmt;
use std::str::FromStr;

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// Converged to the requested tolerance.
    Solved,
    /// Converged to the looser acceptable tolerance only (IPOPT's
    /// `Solved_To_Acceptable_Level`).
    Acceptable,
    /// A feasible point of a problem without degrees of freedom.
    FeasiblePointFound,
    /// The iteration budget was spent.
    IterationLimit,
    /// The wall-clock limit of this many seconds was reached.
    TimeLimit {
        /// The limit (s).
        seconds: f64,
    },
    /// IPOPT's own CPU time limit (`max_cpu_time`) was reached.
    CpuTimeLimit,
    /// Stopped from outside (Ctrl-C, an interrupt flag).
    Interrupted,
    /// A progress callback asked to stop.
    CallbackStop,
    /// The constraints look inconsistent: converged to a least-infeasible point.
    Infeasible,
    /// The feasibility restoration phase found no less infeasible point.
    RestorationFailed,
    /// The steps became too small to make progress.
    StepTooSmall,
    /// The line search found no acceptable step (the interior point of this
    /// crate has no restoration phase).
    NoAcceptableStep,
    /// The iterates grew without bound.
    Diverging,
    /// The linear system of the step could not be solved.
    StepComputationFailed,
    /// No Hessian perturbation gave the Newton matrix the right inertia.
    Regularisation,
    /// `∂r/∂x⁺` is singular at this stage (implicit dynamics).
    SingularDynamics {
        /// The stage.
        stage: usize,
    },
    /// The equality rows are linearly dependent at this stage.
    DependentConstraints {
        /// The stage.
        stage: usize,
    },
    /// An evaluation failed or gave NaN/Inf where the solver could not recover.
    InvalidNumber,
    /// An evaluation failed at an accepted point, in the problem's words.
    EvaluationFailed(String),
    /// Fewer free variables than equality constraints.
    NotEnoughDegreesOfFreedom,
    /// The solver refused the problem's definition (inconsistent bounds, say).
    InvalidProblem,
    /// The solver refused an option.
    InvalidOption,
    /// The solve could not start: the input or the initial point, in words.
    InvalidStart(String),
    /// The solver stopped on an internal exception.
    UnrecoverableException,
    /// A library the solver uses threw an exception.
    LibraryException,
    /// The solver ran out of memory.
    OutOfMemory,
    /// The solver reported an unknown internal error.
    InternalError,
    /// The solver failed outside its iterations, in words.
    SolverFailed(String),
    /// Words no solver of this project writes (a document from elsewhere).
    Other(String),
}

impl Termination {
    /// The solve converged ([`Termination::Solved`] or [`Termination::Acceptable`]).
    pub fn is_converged(&self) -> bool {
        matches!(self, Termination::Solved | Termination::Acceptable)
    }

    /// The solve stopped on a budget (iterations or time) or from outside,
    /// not because the solver failed: its iterate is a fair place to go on from.
    pub fn is_stopped(&self) -> bool {
        use Termination::*;
        matches!(
            self,
            IterationLimit | TimeLimit { .. } | CpuTimeLimit | Interrupted | CallbackStop
        )
    }
}

/// The seconds of a time limit as the words give them (shortest round-trip
/// text, exponent outside `[1e-4, 1e15)`).
fn seconds_text(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Every variant without data, with its words.
const FIXED: [(Termination, &str); 22] = {
    use Termination::*;
    [
        (Solved, "solved"),
        (Acceptable, "solved to the acceptable (looser) tolerance only"),
        (FeasiblePointFound, "a feasible point was found (the problem has no degrees of freedom)"),
        (IterationLimit, "not converged: the iteration limit (max_iter) was reached"),
        (CpuTimeLimit, "not converged: the CPU time limit (max_cpu_time) was reached"),
        (Interrupted, "interrupted"),
        (CallbackStop, "stopped on request of the progress callback"),
        (
            Infeasible,
            "the constraints cannot be satisfied: IPOPT converged to a point that minimises the constraint violation",
        ),
        (
            RestorationFailed,
            "the feasibility restoration phase failed: no less infeasible point was found (often an inconsistent or degenerate constraint set)",
        ),
        (
            StepTooSmall,
            "stopped: the steps became too small to make progress (the point may be nearly optimal; check scaling)",
        ),
        (NoAcceptableStep, "the line search found no acceptable step"),
        (Diverging, "the variables grew without bound: the problem may be unbounded or badly scaled"),
        (
            StepComputationFailed,
            "the linear system for the step could not be solved (singular or ill-conditioned KKT matrix)",
        ),
        (Regularisation, "no regularisation gave the right inertia"),
        (
            InvalidNumber,
            "a function, gradient, Jacobian or Hessian evaluation failed or gave NaN/Inf where IPOPT could not recover",
        ),
        (NotEnoughDegreesOfFreedom, "fewer free variables than equality constraints"),
        (InvalidProblem, "IPOPT rejected the problem definition (e.g. inconsistent bounds)"),
        (InvalidOption, "an option name or value was rejected"),
        (UnrecoverableException, "IPOPT stopped on an internal exception"),
        (
            LibraryException,
            "a library used by IPOPT (e.g. the linear solver) threw an exception",
        ),
        (OutOfMemory, "IPOPT ran out of memory"),
        (InternalError, "IPOPT reported an unknown internal error"),
    ]
};

const TIME_LIMIT: (&str, &str) = ("time limit of ", " s reached");
const SINGULAR: &str = "the dynamics are singular at stage ";
const DEPENDENT: &str = "dependent equality rows at stage ";
const EVALUATION: &str = "an evaluation failed: ";
const CANNOT_START: &str = "the solve cannot start: ";
const SOLVER_FAILED: &str = "the solver failed: ";

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Termination::*;
        match self {
            TimeLimit { seconds } => {
                let (a, b) = TIME_LIMIT;
                write!(f, "{a}{}{b}", seconds_text(*seconds))
            }
            SingularDynamics { stage } => write!(f, "{SINGULAR}{stage}"),
            DependentConstraints { stage } => write!(f, "{DEPENDENT}{stage}"),
            EvaluationFailed(why) => write!(f, "{EVALUATION}{why}"),
            InvalidStart(why) => write!(f, "{CANNOT_START}{why}"),
            SolverFailed(why) => write!(f, "{SOLVER_FAILED}{why}"),
            Other(words) => f.write_str(words),
            fixed => {
                let words = FIXED
                    .iter()
                    .find(|(t, _)| t == fixed)
                    .map_or("", |(_, w)| w);
                f.write_str(words)
            }
        }
    }
}

impl FromStr for Termination {
    type Err = std::convert::Infallible;

    /// The termination its words say; words no solver writes give
    /// [`Termination::Other`], so every document's status reads.
    fn from_str(words: &str) -> Result<Termination, Self::Err> {
        use Termination::*;
        if let Some((t, _)) = FIXED.iter().find(|(_, w)| *w == words) {
            return Ok(t.clone());
        }
        let (a, b) = TIME_LIMIT;
        let parsed = if let Some(s) = words.strip_prefix(a).and_then(|s| s.strip_suffix(b)) {
            s.parse().ok().map(|seconds| TimeLimit { seconds })
        } else if let Some(s) = words.strip_prefix(SINGULAR) {
            s.parse().ok().map(|stage| SingularDynamics { stage })
        } else if let Some(s) = words.strip_prefix(DEPENDENT) {
            s.parse().ok().map(|stage| DependentConstraints { stage })
        } else if let Some(s) = words.strip_prefix(EVALUATION) {
            Some(EvaluationFailed(s.into()))
        } else if let Some(s) = words.strip_prefix(CANNOT_START) {
            Some(InvalidStart(s.into()))
        } else {
            words
                .strip_prefix(SOLVER_FAILED)
                .map(|s| SolverFailed(s.into()))
        };
        Ok(parsed.unwrap_or_else(|| Other(words.into())))
    }
}

impl From<crate::Status> for Termination {
    /// The interior point's outcome.
    fn from(status: crate::Status) -> Termination {
        use crate::Status as S;
        match status {
            S::Solved => Termination::Solved,
            S::IterationLimit => Termination::IterationLimit,
            S::StepTooSmall => Termination::NoAcceptableStep,
            S::EvaluationFailed(e) => Termination::EvaluationFailed(e.to_string()),
            S::SingularDynamics { stage } => Termination::SingularDynamics { stage },
            S::DependentConstraints { stage } => Termination::DependentConstraints { stage },
            S::Regularisation => Termination::Regularisation,
            S::InvalidStart(why) => Termination::InvalidStart(why),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn every_kind() -> Vec<Termination> {
        let mut all: Vec<Termination> = FIXED.iter().map(|(t, _)| t.clone()).collect();
        all.extend([
            Termination::TimeLimit { seconds: 2.5 },
            Termination::TimeLimit { seconds: 5e-324 },
            Termination::SingularDynamics { stage: 7 },
            Termination::DependentConstraints { stage: 0 },
            Termination::EvaluationFailed("stage 3: the step diverged".into()),
            Termination::InvalidStart("the shapes differ".into()),
            Termination::SolverFailed("out of luck".into()),
            Termination::Other("demo".into()),
        ]);
        all
    }

    #[test]
    fn every_termination_reads_back_from_its_words() {
        for t in every_kind() {
            let words = t.to_string();
            assert!(!words.is_empty(), "{t:?} has no words");
            assert_eq!(words.parse::<Termination>().unwrap(), t, "{words}");
        }
    }

    #[test]
    fn no_two_terminations_share_their_words() {
        let words: Vec<String> = every_kind().iter().map(|t| t.to_string()).collect();
        let mut unique = words.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), words.len());
    }

    #[test]
    fn a_malformed_time_limit_reads_as_other_words() {
        let t: Termination = "time limit of soon s reached".parse().unwrap();
        assert_eq!(t, Termination::Other("time limit of soon s reached".into()));
    }
}
