//! SVG plots and self-contained HTML reports.
//!
//! - [`plan_report`]: one HTML page for a plan and any closed-loop runs over it:
//!   the XY path with waypoints and headings, controls, tilt, rates, tracking
//!   errors and energy against time, a 3-D animation (2-D canvas, own
//!   projection, no libraries), the solve report and the tracking metrics.
//! - [`pendulum_report`]: the pendulum study's page (energy, coordinates,
//!   phase portraits and constraint errors of each method and step size).
//! - [`batch_report`]: the page of a merged batch (`wip batch merge`): the
//!   final errors' histogram, falls per scenario, the solve-time CDF, every job.
//!
//! Pages need no network: the path, histograms and the pendulum's plots are
//! inline SVG; the plan page's time charts are drawn by uPlot, embedded in
//! the page with the other scripts and styles (docs/CONTRACTS.md says why uPlot);
//! the data of the charts and of the animation is embedded as JSON in
//! `<script type="application/json">` elements.
//!
//! ```
//! use wip_report::{pendulum_report, PendulumRunData};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
//! let run = PendulumRunData {
//!     method: "VI".into(),
//!     h: 0.01,
//!     qx: t.iter().map(|s| s.sin()).collect(),
//!     qy: t.iter().map(|s| -s.cos()).collect(),
//!     energy: vec![0.0; 100],
//!     constraint_error: vec![0.0; 100],
//!     t,
//! };
//! let html = pendulum_report(&[run]);
//! assert!(html.starts_with("<!DOCTYPE html>") && html.contains("VI"));
//! ```
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod batch;
mod batch_jobs;
mod chart;
mod html;
mod labels;
mod pendulum;
pub mod plot;
mod report;
mod time_figures;

pub use batch::{batch_report, BatchDistributions, LogHistogram, ScenarioFalls, MAX_PAGE_ROWS};
pub use pendulum::{pendulum_report, PendulumRunData};
pub use report::{plan_report, robot_scale};
/// The documents the report reads (`wip-plan/1`, `wip-track/1`).
pub use wip_format::{Plan, Track};

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A tracked run followed another plan than the report's.
    #[error("track {index} ({label}) was tracked on another plan: {reason}")]
    OtherPlan {
        /// Its position among the tracks (1-based, as in the report).
        index: usize,
        /// Its scenario, controller and seed.
        label: String,
        /// Where its reference leaves this plan.
        reason: String,
    },
}
