//! Verification of a plan: its controls replayed through the explicit model
//! from its start state (the paper's fig. 11 experiment). The robot is open-loop
//! unstable, so the replay drifts away from the plan; the report says how fast.

use serde::Serialize;
use wip_format::Plan;
use wip_model::state::State;
use wip_model::state::{THETA, X, Y};
use wip_model::Model;

/// The replay of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct Replay {
    /// Node times of the replayed part.
    pub t: Vec<f64>,
    /// Replayed states (may stop early if a step fails).
    pub states: Vec<State>,
    /// Position deviation from the plan at each node (m).
    pub position_deviation: Vec<f64>,
    /// Largest deviation of any state component at each node.
    pub state_deviation: Vec<f64>,
    /// Heading deviation at each node (rad).
    pub heading_deviation: Vec<f64>,
    /// First time the position deviation exceeds the threshold, if it does.
    pub first_exceeds: Option<f64>,
    /// The threshold (m).
    pub threshold: f64,
    /// Final position deviation (m) of the replayed part.
    pub final_position_deviation: f64,
    /// Why the replay stopped early, if it did.
    pub failure: Option<String>,
}

/// Replay a plan's controls through the explicit model with the plan's
/// parameters, each step with its own length ([`Plan::step_length`]).
pub fn replay<S>(plan: &Plan<S>, threshold: f64) -> Result<Replay, wip_model::ModelError> {
    let model = Model::new(plan.params)?;
    let mut states = vec![plan.states[0]];
    let mut failure = None;
    for (k, u) in plan.controls.iter().enumerate() {
        match model.explicit_step(plan.step_length(k), &states[k], u) {
            Ok(next) if next.iter().all(|v| v.is_finite()) => states.push(next),
            Ok(_) => {
                failure = Some(format!("step {k} produced a non-finite state"));
                break;
            }
            Err(e) => {
                failure = Some(format!("step {k}: {e}"));
                break;
            }
        }
    }
    let mut r = Replay {
        t: plan.t[..states.len()].to_vec(),
        position_deviation: Vec::with_capacity(states.len()),
        state_deviation: Vec::with_capacity(states.len()),
        heading_deviation: Vec::with_capacity(states.len()),
        first_exceeds: None,
        threshold,
        final_position_deviation: 0.0,
        failure,
        states,
    };
    for (k, s) in r.states.iter().enumerate() {
        let p = &plan.states[k];
        let d = (s[X] - p[X]).hypot(s[Y] - p[Y]);
        r.position_deviation.push(d);
        r.heading_deviation.push(s[THETA] - p[THETA]);
        r.state_deviation.push(
            s.iter()
                .zip(p)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        );
        if d > threshold && r.first_exceeds.is_none() {
            r.first_exceeds = Some(plan.t[k]);
        }
    }
    r.final_position_deviation = r.position_deviation.last().copied().unwrap_or(0.0);
    Ok(r)
}
