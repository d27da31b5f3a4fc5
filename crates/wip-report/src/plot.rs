//! Line plots rendered to SVG.
