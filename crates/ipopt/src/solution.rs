//! What a solve returns: the owned result, per-iteration progress, and the
//! record of a failed evaluation.

use crate::SolveStatus;
use std::fmt;
use std::time::Duration;

/// The owned result of a solve. Multiplier signs follow IPOPT: at a KKT point
/// `∇f + Jᵀλ - z_l + z_u = 0` with `z_l, z_u >= 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// How the solve ended.
    pub status: SolveStatus,
    /// The final iterate (for a failed solve: the last point IPOPT reported).
    pub x: Vec<f64>,
    /// Multipliers of the lower variable bounds (length n).
    pub z_l: Vec<f64>,
    /// Multipliers of the upper variable bounds (length n).
    pub z_u: Vec<f64>,
    /// Constraint multipliers (length m).
    pub lambda: Vec<f64>,
    /// Constraint values at `x` (length m).
    pub g: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Iterations done (the last iteration number seen by the intermediate callback).
    pub iterations: usize,
    /// Wall-clock time of the whole IPOPT call.
    pub wall_time: Duration,
    /// Wall-clock time spent inside the problem's evaluation callbacks.
    pub function_time: Duration,
    /// The first evaluation that failed (returned `false` or a non-finite
    /// number), for diagnosis; IPOPT may have recovered from it.
    pub failed_callback: Option<CallbackFailure>,
}

/// The state of one IPOPT iteration, as passed to the intermediate callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// Iteration number (0 is the initial point).
    pub iter: usize,
    /// Objective value (of the original problem, unscaled).
    pub objective: f64,
    /// Primal infeasibility (max constraint violation, scaled).
    pub inf_pr: f64,
    /// Dual infeasibility (max norm of the Lagrangian gradient, scaled).
    pub inf_du: f64,
    /// Barrier parameter.
    pub mu: f64,
    /// Max norm of the primal step.
    pub d_norm: f64,
    /// Step size of the dual variables.
    pub alpha_du: f64,
    /// Step size of the primal variables.
    pub alpha_pr: f64,
    /// Line-search trials of this iteration.
    pub ls_trials: usize,
    /// `true` inside the feasibility restoration phase.
    pub restoration: bool,
}

impl std::fmt::Display for IterationInfo {
    /// The progress line of `wip plan` and the Python API's verbose solve:
    /// `iter   3  objective 1.234567e1  inf_pr 1.0e-3  inf_du 2.0e-1`, with
    /// `  (restoration)` inside the restoration phase.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "iter {:>3}  objective {:.6e}  inf_pr {:.1e}  inf_du {:.1e}{}",
            self.iter,
            self.objective,
            self.inf_pr,
            self.inf_du,
            if self.restoration {
                "  (restoration)"
            } else {
                ""
            }
        )
    }
}

/// Which evaluation failed, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CallbackFailure {
    /// IPOPT's name of the callback: `eval_f`, `eval_grad_f`, `eval_g`, `eval_jac_g` or `eval_h`.
    pub callback: &'static str,
    /// What went wrong.
    pub kind: FailureKind,
    /// The iteration in progress (the last one reported to the intermediate callback).
    pub iteration: usize,
    /// How many evaluations failed during the whole solve.
    pub occurrences: usize,
}

/// How an evaluation failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureKind {
    /// The problem's method returned `false`.
    ReturnedFalse,
    /// The output held a NaN or infinity; `index` is the first such entry
    /// (0 for the objective value).
    NonFinite {
        /// Position in the output slice.
        index: usize,
        /// The offending value.
        value: f64,
    },
}

impl fmt::Display for CallbackFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            FailureKind::ReturnedFalse => write!(f, "{} returned false", self.callback)?,
            FailureKind::NonFinite { index, value } => write!(
                f,
                "{} produced {value} at output index {index}",
                self.callback
            )?,
        }
        write!(
            f,
            " in iteration {} ({} failed evaluations in all)",
            self.iteration, self.occurrences
        )
    }
}

#[cfg(test)]
mod tests {
    use super::IterationInfo;

    #[test]
    fn the_progress_line_names_the_restoration_phase() {
        let mut info = IterationInfo {
            iter: 7,
            objective: 12.5,
            inf_pr: 1e-3,
            inf_du: 0.25,
            mu: 0.1,
            d_norm: 1.0,
            alpha_du: 1.0,
            alpha_pr: 1.0,
            ls_trials: 1,
            restoration: false,
        };
        let line = "iter   7  objective 1.250000e1  inf_pr 1.0e-3  inf_du 2.5e-1";
        assert_eq!(info.to_string(), line);
        info.restoration = true;
        assert_eq!(info.to_string(), format!("{line}  (restoration)"));
    }
}
