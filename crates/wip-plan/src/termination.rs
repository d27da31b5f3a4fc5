//! IPOPT's return status as the solver-independent [`Termination`] of
//! `wip-ocp` (the Riccati interior point's maps by `From`).

use ipopt::SolveStatus;
use wip_ocp::Termination;

/// The termination of an IPOPT solve that ended with `status` (a time
/// limit or an interrupt the planner asked for is the caller's to say:
/// IPOPT sees both as a stop its callback requested).
pub fn ipopt_termination(status: SolveStatus) -> Termination {
    use SolveStatus as S;
    use Termination as T;
    match status {
        S::SolveSucceeded => T::Solved,
        S::SolvedToAcceptableLevel => T::Acceptable,
        S::InfeasibleProblemDetected => T::Infeasible,
        S::SearchDirectionBecomesTooSmall => T::StepTooSmall,
        S::DivergingIterates => T::Diverging,
        S::UserRequestedStop => T::CallbackStop,
        S::FeasiblePointFound => T::FeasiblePointFound,
        S::MaximumIterationsExceeded => T::IterationLimit,
        S::RestorationFailed => T::RestorationFailed,
        S::ErrorInStepComputation => T::StepComputationFailed,
        S::MaximumCpuTimeExceeded => T::CpuTimeLimit,
        S::NotEnoughDegreesOfFreedom => T::NotEnoughDegreesOfFreedom,
        S::InvalidProblemDefinition => T::InvalidProblem,
        S::InvalidOption => T::InvalidOption,
        S::InvalidNumberDetected => T::InvalidNumber,
        S::UnrecoverableException => T::UnrecoverableException,
        S::NonIpoptExceptionThrown => T::LibraryException,
        S::InsufficientMemory => T::OutOfMemory,
        S::InternalError => T::InternalError,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every IPOPT return code (`IpReturnCodes_inc.h`).
    const CODES: [i32; 19] = [
        0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
    ];

    /// The plan document keeps IPOPT's own description of its outcomes,
    /// except success, which it has always written as "solved".
    #[test]
    fn each_ipopt_status_keeps_its_words_and_reads_back() {
        for code in CODES {
            let s = SolveStatus::from_code(code);
            let t = ipopt_termination(s);
            let words = t.to_string();
            if s == SolveStatus::SolveSucceeded {
                assert_eq!(words, "solved");
            } else {
                assert_eq!(words, s.describe(), "{s:?}");
            }
            assert_eq!(words.parse::<Termination>().unwrap(), t);
            assert_eq!(t.is_converged(), s.is_success(), "{s:?}");
        }
    }
}
