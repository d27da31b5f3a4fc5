//! The documents the WIP tools exchange, in one place: the plan
//! (`wip-plan/1`, written by `wip plan`) and the track result (`wip-track/1`,
//! written by `wip track`), their format tags, and one reader that every
//! consumer shares, so that a broken file gets the same message everywhere:
//! the file, the field path, the line and the column, and what is wrong.
//!
//! Outputs are written through [`output`]: atomically, all of them or none.
//!
//! The batch documents (`wip batch`'s manifest, job records and summary) are in
//! [`batch`].
//!
//! The formats are described in `docs/CONTRACTS.md`.
//!
//! ```
//! use wip_format::{Bounds, Document, Plan};
//! use wip_model::Params;
//!
//! let plan: Plan = Plan::from_motion("demo", Params::default(), Bounds::default(), 0.5,
//!     vec![[0.0; 9]; 3], vec![[0.0; 2]; 2]);
//! let text = serde_json::to_string_pretty(&plan).unwrap();
//! let back = Plan::<serde_json::Value>::from_json_str(&text, "plan").unwrap();
//! assert_eq!(back.n_steps, 2);
//!
//! // One state row too short: the error names the field, its line and column.
//! let broken = text.replacen("0.0,\n      0.0\n    ]", "0.0\n    ]", 1);
//! let e = Plan::<serde_json::Value>::from_json_str(&broken, "plan.json").unwrap_err();
//! assert!(e.to_string().starts_with("plan.json: field `states[0]`, line "), "{e}");
//! ```
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod batch;
mod choices;
mod error;
pub mod hash;
pub mod input;
pub mod json;
mod locate;
pub mod num;
pub mod output;
mod plan;
mod read;
mod track;

pub use wip_ocp::Termination;

pub use choices::{ControllerKind, HessianKind, InitKind, UnknownChoice};
pub use error::{FormatError, UnequalSteps};
pub use input::{read_text, MAX_INPUT_BYTES};
pub use locate::locate;
pub use plan::{
    Bounds, History, Multipliers, NodePose, Obstacle, Plan, Screening, Search, SearchStart,
    StartGuess, TimeSegment, Tolerance, Versions, CSV_STATE_COLUMNS, CSV_TORQUE_COLUMNS,
    GRID_TOLERANCE, PLAN_FORMAT,
};
pub use read::{Document, Problem};
pub use track::{
    Actuator, BudgetRecord, FallCause, Histogram, Metrics, NmpcRecord, SeedSummary, SolveSeconds,
    StepCounts, StepIterations, Timing, Track, TORQUE_LIMIT_TOLERANCE, TRACK_FORMAT,
};
pub use wip_model::batch::Formulation;

/// Read a plan file (the echoed spec kept as JSON) whose steps are all of
/// one length `h`: the reader of `wip track` and `wip report`. A plan of
/// segments timed apart ([`Plan::segments`]) is refused
/// ([`FormatError::UnequalSteps`]), not read as if its steps were equal.
pub fn read_plan(path: &std::path::Path) -> Result<Plan, FormatError> {
    let plan = Plan::from_file(path)?;
    if !plan.segments.is_empty() {
        return Err(error::UnequalSteps {
            path: path.to_path_buf(),
            segments: plan.segments.len(),
        }
        .into());
    }
    Ok(plan)
}

/// Read a plan file whatever its steps: equal (`h`) or by segment
/// ([`Plan::step_length`]): the reader of `wip replay` and warm starts.
pub fn read_plan_any_steps(path: &std::path::Path) -> Result<Plan, FormatError> {
    Plan::from_file(path)
}

/// Read a track result file.
pub fn read_track(path: &std::path::Path) -> Result<Track, FormatError> {
    Track::from_file(path)
}
/// A solve's [`wip_ocp::Termination`] in the document's words: its
/// `Display`, read back by its `FromStr` (which reads any words).
pub(crate) mod status_words {
    use serde::{Deserialize, Deserializer, Serializer};
    use wip_ocp::Termination;

    pub fn serialize<S: Serializer>(t: &Termination, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(t)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Termination, D::Error> {
        let words = String::deserialize(d)?;
        Ok(words.parse().unwrap_or_else(|never| match never {}))
    }
}
