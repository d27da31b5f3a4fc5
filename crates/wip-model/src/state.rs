//! Index constants of the state vector `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]` and the control `[τ1, τ2]`.
//!
//! `g = (x, y, θ)` is the group part (position and heading), `s = (α, φ1, φ2)`
//! the shape (tilt and wheel angles) and `v = (vα, vφ1, vφ2)` the velocities
//! of the paper's eqs. (13)–(15).

/// Position x (m).
pub const X: usize = 0;
/// Position y (m).
pub const Y: usize = 1;
/// Heading θ (rad), continuous (never wrapped).
pub const THETA: usize = 2;
/// Body tilt α (rad), 0 upright.
pub const ALPHA: usize = 3;
/// Left wheel angle φ1 (rad).
pub const PHI1: usize = 4;
/// Right wheel angle φ2 (rad).
pub const PHI2: usize = 5;
/// Tilt rate vα (rad/s).
pub const VALPHA: usize = 6;
/// Left wheel rate vφ1 (rad/s).
pub const VPHI1: usize = 7;
/// Right wheel rate vφ2 (rad/s).
pub const VPHI2: usize = 8;
/// Number of state components.
pub const NX: usize = 9;
/// Number of control components (wheel torques τ1, τ2).
pub const NU: usize = 2;

/// A state `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]`.
pub type State = [f64; NX];
/// A control `[τ1, τ2]` (N m): left and right wheel torques.
pub type Control = [f64; NU];

/// Human-readable names of the state components, for error messages.
pub const STATE_NAMES: [&str; NX] = ["x", "y", "θ", "α", "φ1", "φ2", "vα", "vφ1", "vφ2"];
/// Human-readable names of the control components, for error messages.
pub const CONTROL_NAMES: [&str; NU] = ["τ1", "τ2"];
