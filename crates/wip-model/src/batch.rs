//! Batch evaluation of the dynamics constraints of an N-step trajectory.
