//! What the closed-loop tests share: scenarios written as in a file, and
//! the paper task's plan as the reference.

use std::sync::OnceLock;
use wip_track::{Reference, Scenario};

/// A scenario written as in a scenario file (JSON; every other field at its default).
pub fn scenario(json: &str) -> Scenario {
    Scenario::from_json_str(json).expect("a valid scenario")
}

/// The paper task's plan (`data/paper-plan.json`), read once.
pub fn plan() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let text = include_str!("../data/paper-plan.json");
        let plan: wip_format::Plan =
            wip_format::Document::from_json_str(text, "paper-plan.json").unwrap();
        Reference::from_plan(&plan).unwrap()
    })
}
