//! The optimal control problem (19)-(20) of the paper.
#![warn(missing_docs)]
