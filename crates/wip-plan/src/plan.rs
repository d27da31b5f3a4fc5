//! The plan: what a solve produces (the document `wip-plan/1` of
//! [`wip_format`], with the spec echoed as this crate's [`RawSpec`]).

use crate::spec::RawSpec;
pub use wip_format::{History, Multipliers, Versions, PLAN_FORMAT};

/// A planned motion, converged or not, as the planner writes it.
pub type Plan = wip_format::Plan<RawSpec>;

/// Append one IPOPT iteration to a history.
pub(crate) fn push_history(history: &mut History, info: &ipopt::IterationInfo) {
    history.iter.push(info.iter);
    history.objective.push(info.objective);
    history.inf_pr.push(info.inf_pr);
    history.inf_du.push(info.inf_du);
    history.mu.push(info.mu);
    history.restoration.push(info.restoration);
}
