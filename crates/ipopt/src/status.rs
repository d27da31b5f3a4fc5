//! How a solve ended: one variant per IPOPT 3.11 return code.

use std::fmt;

/// IPOPT's `ApplicationReturnStatus`, one variant per return code of IPOPT 3.11.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// Converged to a point satisfying the KKT conditions within `tol` (code 0).
    SolveSucceeded,
    /// Converged only to the looser "acceptable" tolerances (`acceptable_tol`, ...) (code 1).
    SolvedToAcceptableLevel,
    /// Converged to a point of local infeasibility: the constraints are probably inconsistent (code 2).
    InfeasibleProblemDetected,
    /// The step became too small to make progress; the point may still be usable (code 3).
    SearchDirectionBecomesTooSmall,
    /// The iterates grew without bound (`diverging_iterates_tol`): the problem may be unbounded (code 4).
    DivergingIterates,
    /// The intermediate callback asked to stop (code 5).
    UserRequestedStop,
    /// A feasible point was found for a square problem (no degrees of freedom) (code 6).
    FeasiblePointFound,
    /// `max_iter` iterations were done without convergence (code -1).
    MaximumIterationsExceeded,
    /// The feasibility restoration phase failed to find a less infeasible point (code -2).
    RestorationFailed,
    /// The linear system of the step could not be solved (code -3).
    ErrorInStepComputation,
    /// `max_cpu_time` was reached (code -4).
    MaximumCpuTimeExceeded,
    /// Fewer free variables than equality constraints (code -10).
    NotEnoughDegreesOfFreedom,
    /// IPOPT found the problem definition inconsistent (code -11).
    InvalidProblemDefinition,
    /// An option was invalid (code -12).
    InvalidOption,
    /// A callback returned NaN/Inf or failed at a point where IPOPT cannot recover (code -13).
    InvalidNumberDetected,
    /// IPOPT hit an internal exception it could not recover from (code -100).
    UnrecoverableException,
    /// A non-IPOPT exception was thrown, e.g. by the linear solver (code -101).
    NonIpoptExceptionThrown,
    /// IPOPT ran out of memory (code -102).
    InsufficientMemory,
    /// An unknown internal error (code -199; also any code IPOPT 3.11 does not define).
    InternalError,
}

impl SolveStatus {
    /// Maps IPOPT's return code; codes IPOPT 3.11 does not define give [`SolveStatus::InternalError`].
    pub fn from_code(code: i32) -> SolveStatus {
        use SolveStatus::*;
        match code {
            0 => SolveSucceeded,
            1 => SolvedToAcceptableLevel,
            2 => InfeasibleProblemDetected,
            3 => SearchDirectionBecomesTooSmall,
            4 => DivergingIterates,
            5 => UserRequestedStop,
            6 => FeasiblePointFound,
            -1 => MaximumIterationsExceeded,
            -2 => RestorationFailed,
            -3 => ErrorInStepComputation,
            -4 => MaximumCpuTimeExceeded,
            -10 => NotEnoughDegreesOfFreedom,
            -11 => InvalidProblemDefinition,
            -12 => InvalidOption,
            -13 => InvalidNumberDetected,
            -100 => UnrecoverableException,
            -101 => NonIpoptExceptionThrown,
            -102 => InsufficientMemory,
            _ => InternalError,
        }
    }

    /// IPOPT's numeric return code.
    pub fn code(self) -> i32 {
        use SolveStatus::*;
        match self {
            SolveSucceeded => 0,
            SolvedToAcceptableLevel => 1,
            InfeasibleProblemDetected => 2,
            SearchDirectionBecomesTooSmall => 3,
            DivergingIterates => 4,
            UserRequestedStop => 5,
            FeasiblePointFound => 6,
            MaximumIterationsExceeded => -1,
            RestorationFailed => -2,
            ErrorInStepComputation => -3,
            MaximumCpuTimeExceeded => -4,
            NotEnoughDegreesOfFreedom => -10,
            InvalidProblemDefinition => -11,
            InvalidOption => -12,
            InvalidNumberDetected => -13,
            UnrecoverableException => -100,
            NonIpoptExceptionThrown => -101,
            InsufficientMemory => -102,
            InternalError => -199,
        }
    }

    /// IPOPT's own name of the code, e.g. `"Solve_Succeeded"`.
    pub fn name(self) -> &'static str {
        use SolveStatus::*;
        match self {
            SolveSucceeded => "Solve_Succeeded",
            SolvedToAcceptableLevel => "Solved_To_Acceptable_Level",
            InfeasibleProblemDetected => "Infeasible_Problem_Detected",
            SearchDirectionBecomesTooSmall => "Search_Direction_Becomes_Too_Small",
            DivergingIterates => "Diverging_Iterates",
            UserRequestedStop => "User_Requested_Stop",
            FeasiblePointFound => "Feasible_Point_Found",
            MaximumIterationsExceeded => "Maximum_Iterations_Exceeded",
            RestorationFailed => "Restoration_Failed",
            ErrorInStepComputation => "Error_In_Step_Computation",
            MaximumCpuTimeExceeded => "Maximum_CpuTime_Exceeded",
            NotEnoughDegreesOfFreedom => "Not_Enough_Degrees_Of_Freedom",
            InvalidProblemDefinition => "Invalid_Problem_Definition",
            InvalidOption => "Invalid_Option",
            InvalidNumberDetected => "Invalid_Number_Detected",
            UnrecoverableException => "Unrecoverable_Exception",
            NonIpoptExceptionThrown => "NonIpopt_Exception_Thrown",
            InsufficientMemory => "Insufficient_Memory",
            InternalError => "Internal_Error",
        }
    }

    /// `true` for a converged solve: [`SolveSucceeded`](Self::SolveSucceeded) or
    /// [`SolvedToAcceptableLevel`](Self::SolvedToAcceptableLevel).
    pub fn is_success(self) -> bool {
        matches!(
            self,
            SolveStatus::SolveSucceeded | SolveStatus::SolvedToAcceptableLevel
        )
    }

    /// What happened, in plain words.
    pub fn describe(self) -> &'static str {
        use SolveStatus::*;
        match self {
            SolveSucceeded => "solved: an optimal point was found to the requested tolerance",
            SolvedToAcceptableLevel => "solved to the acceptable (looser) tolerance only",
            InfeasibleProblemDetected => {
                "the constraints cannot be satisfied: IPOPT converged to a point that minimises the constraint violation"
            }
            SearchDirectionBecomesTooSmall => {
                "stopped: the steps became too small to make progress (the point may be nearly optimal; check scaling)"
            }
            DivergingIterates => "the variables grew without bound: the problem may be unbounded or badly scaled",
            UserRequestedStop => "stopped on request of the progress callback",
            FeasiblePointFound => "a feasible point was found (the problem has no degrees of freedom)",
            MaximumIterationsExceeded => "not converged: the iteration limit (max_iter) was reached",
            RestorationFailed => {
                "the feasibility restoration phase failed: no less infeasible point was found (often an inconsistent or degenerate constraint set)"
            }
            ErrorInStepComputation => "the linear system for the step could not be solved (singular or ill-conditioned KKT matrix)",
            MaximumCpuTimeExceeded => "not converged: the CPU time limit (max_cpu_time) was reached",
            NotEnoughDegreesOfFreedom => "fewer free variables than equality constraints",
            InvalidProblemDefinition => "IPOPT rejected the problem definition (e.g. inconsistent bounds)",
            InvalidOption => "an option name or value was rejected",
            InvalidNumberDetected => {
                "a function, gradient, Jacobian or Hessian evaluation failed or gave NaN/Inf where IPOPT could not recover"
            }
            UnrecoverableException => "IPOPT stopped on an internal exception",
            NonIpoptExceptionThrown => "a library used by IPOPT (e.g. the linear solver) threw an exception",
            InsufficientMemory => "IPOPT ran out of memory",
            InternalError => "IPOPT reported an unknown internal error",
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_match_the_c_header() {
        // The header's constants, an independent source of the numbers.
        let header = [
            ipopt_sys::Solve_Succeeded,
            ipopt_sys::Solved_To_Acceptable_Level,
            ipopt_sys::Infeasible_Problem_Detected,
            ipopt_sys::Search_Direction_Becomes_Too_Small,
            ipopt_sys::Diverging_Iterates,
            ipopt_sys::User_Requested_Stop,
            ipopt_sys::Feasible_Point_Found,
            ipopt_sys::Maximum_Iterations_Exceeded,
            ipopt_sys::Restoration_Failed,
            ipopt_sys::Error_In_Step_Computation,
            ipopt_sys::Maximum_CpuTime_Exceeded,
            ipopt_sys::Not_Enough_Degrees_Of_Freedom,
            ipopt_sys::Invalid_Problem_Definition,
            ipopt_sys::Invalid_Option,
            ipopt_sys::Invalid_Number_Detected,
            ipopt_sys::Unrecoverable_Exception,
            ipopt_sys::NonIpopt_Exception_Thrown,
            ipopt_sys::Insufficient_Memory,
            ipopt_sys::Internal_Error,
        ];
        let mut seen = std::collections::HashSet::new();
        for code in header {
            let s = SolveStatus::from_code(code);
            assert_eq!(s.code(), code, "{s:?}");
            assert!(seen.insert(s), "{s:?} mapped twice");
        }
        assert_eq!(seen.len(), 19);
        assert_eq!(SolveStatus::from_code(12345), SolveStatus::InternalError);
        assert!(SolveStatus::SolveSucceeded.is_success());
        assert!(!SolveStatus::MaximumIterationsExceeded.is_success());
    }
}
