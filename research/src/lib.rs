//! What the research binaries share: the paper's plan fixture as a reference,
//! scenarios written in the scenario file's own (flat) JSON, and environment
//! switches.
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]

use wip_track::{Reference, Scenario};

/// The paper's task plan (`crates/wip-track/tests/data/paper-plan.json`, from
/// `wip plan examples/paper-4-waypoints.json`) as a tracking reference.
pub fn paper_reference() -> Reference {
    let text = include_str!("../../crates/wip-track/tests/data/paper-plan.json");
    let plan: wip_format::Plan = wip_format::Document::from_json_str(text, "paper-plan.json")
        .expect("the fixture is a valid plan");
    Reference::from_plan(&plan).expect("the fixture is a valid reference")
}

/// A scenario from the scenario file's JSON, on top of `base` (the JSON's
/// fields replace the base's; `base` must serialise to a flat scenario).
pub fn scenario(base: &Scenario, json: &str) -> Scenario {
    let mut v = serde_json::to_value(base).expect("a scenario serialises");
    let patch: serde_json::Value = serde_json::from_str(json).expect("valid scenario JSON");
    for (k, x) in patch.as_object().expect("a JSON object") {
        v[k] = x.clone();
    }
    Scenario::from_json_str(&v.to_string()).expect("a valid scenario")
}

/// The environment variable `name` parsed, or `default`.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
