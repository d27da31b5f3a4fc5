//! SVG plots and self-contained HTML reports.
#![warn(missing_docs)]

pub mod plot;
