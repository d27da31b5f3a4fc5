//! The plan: what a solve produces and what the other commands read
//! (schema `wip-plan/1`, documented in `docs/CONTRACTS.md` and the README).

use crate::error::PlanError;
use crate::spec::{Bounds, NodePose, RawSpec};
use serde::{Deserialize, Serialize};
use std::path::Path;
use wip_model::state::{Control, State};
use wip_model::Params;

/// The format tag of plan files.
pub const PLAN_FORMAT: &str = "wip-plan/1";

/// Multipliers of the solve, for warm starts and sensitivity.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Multipliers {
    /// One per dynamics row (of the scaled constraints IPOPT saw).
    pub dynamics: Vec<f64>,
    /// Lower-bound multipliers, one per variable.
    pub bound_lower: Vec<f64>,
    /// Upper-bound multipliers, one per variable.
    pub bound_upper: Vec<f64>,
}

/// Tool and solver versions, and the options that produced a plan.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct Versions {
    /// This tool's version.
    pub wip: String,
    /// IPOPT's version.
    pub ipopt: String,
}

/// IPOPT's iterations, one entry per iteration in column form (for convergence plots).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct History {
    /// Iteration number.
    pub iter: Vec<usize>,
    /// Objective.
    pub objective: Vec<f64>,
    /// Primal infeasibility (largest scaled constraint violation).
    pub inf_pr: Vec<f64>,
    /// Dual infeasibility.
    pub inf_du: Vec<f64>,
    /// Barrier parameter.
    pub mu: Vec<f64>,
    /// Whether the iteration was in the restoration phase.
    pub restoration: Vec<bool>,
}

impl History {
    /// Append one iteration.
    pub fn push(&mut self, info: &ipopt::IterationInfo) {
        self.iter.push(info.iter);
        self.objective.push(info.objective);
        self.inf_pr.push(info.inf_pr);
        self.inf_du.push(info.inf_du);
        self.mu.push(info.mu);
        self.restoration.push(info.restoration);
    }
}

/// A planned motion, converged or not.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Plan {
    /// Always [`PLAN_FORMAT`].
    pub format: String,
    /// "solved", or IPOPT's status in words.
    pub status: String,
    /// True when IPOPT reported success.
    pub converged: bool,
    /// A plain-language diagnosis (empty when solved).
    #[serde(default)]
    pub message: String,
    /// Objective (19) at the returned point.
    pub objective: f64,
    /// IPOPT iterations.
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    /// Time spent evaluating the NLP functions (s).
    pub function_seconds: f64,
    /// "explicit" or "implicit".
    pub model: String,
    /// "exact" or "lbfgs".
    pub hessian: String,
    /// The initial guess used ("interpolate", "consistent", or `"plan:PATH"`).
    pub init: String,
    /// Time step (s).
    pub h: f64,
    /// Number of steps N.
    pub n_steps: usize,
    /// Robot parameters.
    pub params: Params,
    /// Bounds.
    pub bounds: Bounds,
    /// Node times (N+1).
    pub t: Vec<f64>,
    /// States (N+1 rows of 9: x, y, θ, α, φ1, φ2, vα, vφ1, vφ2).
    pub states: Vec<State>,
    /// Controls (N rows of τ1, τ2).
    pub controls: Vec<Control>,
    /// Pinned poses: the start, the waypoints and the goal.
    pub waypoints: Vec<NodePose>,
    /// Multipliers.
    pub multipliers: Multipliers,
    /// Largest dynamics residual in model units (unscaled).
    pub max_dynamics_residual: f64,
    /// Largest violation of a variable bound.
    pub max_bound_violation: f64,
    /// The spec, echoed.
    pub spec: RawSpec,
    /// The iterate history.
    #[serde(default)]
    pub history: History,
    /// IPOPT options set for this solve (name, value).
    #[serde(default)]
    pub options: Vec<(String, String)>,
    /// Versions.
    pub versions: Versions,
}

impl Plan {
    /// Read a plan file, checking its format and shape.
    pub fn from_file(path: &Path) -> Result<Plan, PlanError> {
        let err = |message: String| PlanError::PlanFile {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let plan: Plan = serde_json::from_str(&text).map_err(|e| err(e.to_string()))?;
        plan.check().map_err(err)?;
        Ok(plan)
    }

    /// Check the plan's internal consistency (format tag, lengths, finiteness).
    pub fn check(&self) -> Result<(), String> {
        if self.format != PLAN_FORMAT {
            return Err(format!(
                "format is `{}`, expected `{PLAN_FORMAT}`",
                self.format
            ));
        }
        let n = self.n_steps;
        if self.states.len() != n + 1 || self.t.len() != n + 1 || self.controls.len() != n {
            return Err(format!(
                "n_steps = {n} needs {} states, times and {n} controls; found {} states, {} times, {} controls",
                n + 1,
                self.states.len(),
                self.t.len(),
                self.controls.len()
            ));
        }
        if self.h.is_nan() || self.h <= 0.0 {
            return Err(format!("h must be positive, got {}", self.h));
        }
        for (k, s) in self.states.iter().enumerate() {
            if s.iter().any(|v| !v.is_finite()) {
                return Err(format!("states[{k}] has a non-finite number"));
            }
        }
        for (k, u) in self.controls.iter().enumerate() {
            if u.iter().any(|v| !v.is_finite()) {
                return Err(format!("controls[{k}] has a non-finite number"));
            }
        }
        Ok(())
    }

    /// The plan as a flat NLP vector (layout of `wip_model::batch`).
    pub fn to_vector(&self) -> Vec<f64> {
        let mut z = Vec::with_capacity(11 * self.n_steps + 9);
        for k in 0..self.n_steps {
            z.extend_from_slice(&self.states[k]);
            z.extend_from_slice(&self.controls[k]);
        }
        z.extend_from_slice(&self.states[self.n_steps]);
        z
    }

    /// CSV: one row per node, `t, x, y, θ, α, φ1, φ2, vα, vφ1, vφ2, τ1, τ2` (no torques at the last node).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t,x,y,theta,alpha,phi1,phi2,v_alpha,v_phi1,v_phi2,tau1,tau2\n");
        for (k, s) in self.states.iter().enumerate() {
            out.push_str(&format!("{}", self.t[k]));
            for v in s {
                out.push_str(&format!(",{v}"));
            }
            match self.controls.get(k) {
                Some(u) => out.push_str(&format!(",{},{}\n", u[0], u[1])),
                None => out.push_str(",,\n"),
            }
        }
        out
    }
}
