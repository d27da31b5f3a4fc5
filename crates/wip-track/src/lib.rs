//! LQR tracking of a planned WIP motion (paper, section 6).
#![warn(missing_docs)]
