//! Default tracking weights that scale with the robot: Bryson's rule,
//! calibrated on the paper's robot.
//!
//! Bryson's rule weighs each quantity by the inverse square of its largest
//! acceptable value, `q_i = 1/x_i,max²`, `r = 1/τ_max²`, so that a design
//! keeps its character when the units or the robot change. The largest
//! values come from the plan's bounds and the robot's size:
//!
//! | quantity | its size |
//! |---|---|
//! | torque | the plan's `bounds.tau_max` |
//! | tilt `α` | the plan's `bounds.alpha_max` |
//! | tilt and wheel rates `vα, vφ1, vφ2` | the plan's `bounds.v_max` |
//! | position `x, y` | the robot's footprint radius `rw + dw` |
//! | heading `θ` | a constant (an angle is the same on every robot) |
//!
//! The weights shipped for the paper's robot (0.1 N m, 0.5 rad, 50 rad/s,
//! `rw + dw` = 0.0821 m) are the rule's calibration: for a robot of sizes
//! `S_i` instead of the paper's `S_i⁰` the state weights are
//! `q_i = q_i⁰ (τ_max/τ_max⁰)² (S_i⁰/S_i)²` and the torque weights stay
//! (only the ratios `q_i/r` change an LQR's gain). So the paper's robot
//! gets exactly the weights it always had (every factor is 1), and a
//! robot of 4 kg with 1.5 N m, 0.3 rad and 20 rad/s gets weights that hold
//! it up under a push with its torque clamped, where the paper robot's
//! weights let every LQR design fall (`tests/lab_robot.rs`). The observer's
//! largest bias is [`OBSERVER_BIAS_SHARE`] of the torque limit, as 0.05 N m
//! is of the paper's 0.1 N m.

use crate::lqr::MAX_WEIGHT;
use crate::reference::Reference;
use wip_format::Bounds;
use wip_model::state::{ALPHA, NX, VALPHA, VPHI1, VPHI2, X, Y};
use wip_model::Params;

/// The observer's default largest bias as a share of the torque limit
/// (0.05 N m of the paper's 0.1 N m).
pub const OBSERVER_BIAS_SHARE: f64 = 0.5;

/// The sizes the default tracking weights are scaled by (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotScale {
    /// The torque limit per wheel (N m): the plan's `bounds.tau_max`.
    pub torque: f64,
    /// The largest tilt (rad): the plan's `bounds.alpha_max`.
    pub tilt: f64,
    /// The largest tilt and wheel rate (rad/s): the plan's `bounds.v_max`.
    pub rate: f64,
    /// The robot's footprint radius `rw + dw` (m): the size of a position error.
    pub length: f64,
}

impl RobotScale {
    /// The sizes of a robot `params` planned within `bounds`.
    pub fn of(params: &Params, bounds: &Bounds) -> RobotScale {
        RobotScale {
            torque: bounds.tau_max,
            tilt: bounds.alpha_max,
            rate: bounds.v_max,
            length: params.rw + params.dw,
        }
    }

    /// The sizes of the paper's robot within the paper's bounds: the
    /// calibration of the default weights.
    pub fn paper() -> RobotScale {
        RobotScale::of(&Params::default(), &Bounds::default())
    }

    /// The sizes of a reference: its robot and its plan's bounds (the
    /// default bounds for a reference without a plan's limits).
    pub fn of_reference(reference: &Reference) -> RobotScale {
        let bounds = reference
            .limits
            .as_ref()
            .map_or_else(Bounds::default, |l| l.bounds);
        RobotScale::of(&reference.params, &bounds)
    }

    /// The factor on each state weight, in the state order: `(τ/τ⁰)² (S⁰/S)²`
    /// with the state's size `S` (1 for the heading and the wheel angles).
    pub fn state_factors(&self) -> [f64; NX] {
        let paper = RobotScale::paper();
        let torque = (self.torque / paper.torque).powi(2);
        let mut f = [torque; NX];
        let inverse_square = |s0: f64, s: f64| (s0 / s).powi(2);
        for i in [X, Y] {
            f[i] *= inverse_square(paper.length, self.length);
        }
        f[ALPHA] *= inverse_square(paper.tilt, self.tilt);
        for i in [VALPHA, VPHI1, VPHI2] {
            f[i] *= inverse_square(paper.rate, self.rate);
        }
        f
    }

    /// State weights `q0` calibrated on the paper's robot, scaled to this
    /// one (at most [`MAX_WEIGHT`] each: a robot far outside the paper's
    /// range gets the largest weight a design takes, not a refused one).
    pub fn state_weights(&self, q0: [f64; NX]) -> [f64; NX] {
        let f = self.state_factors();
        std::array::from_fn(|i| (q0[i] * f[i]).min(MAX_WEIGHT))
    }

    /// The observer's default largest bias (N m): [`OBSERVER_BIAS_SHARE`] of the torque limit.
    pub fn observer_max_bias(&self) -> f64 {
        OBSERVER_BIAS_SHARE * self.torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_robot_keeps_its_weights_to_the_bit() {
        let q0 = [1e4, 1e4, 1e3, 1e3, 0.0, 0.0, 10.0, 1e-2, 1e-2];
        let q = RobotScale::paper().state_weights(q0);
        assert_eq!(q.map(f64::to_bits), q0.map(f64::to_bits));
        assert_eq!(RobotScale::paper().observer_max_bias(), 0.05);
    }

    /// Bryson's rule: `q_i/r ∝ (τ_max/x_i,max)²`. Doubling the torque limit
    /// quadruples every state weight; doubling a state's size quarters its own.
    #[test]
    fn weights_follow_the_inverse_squares_of_the_sizes() {
        let q0 = [1.0; NX];
        let paper = RobotScale::paper();
        let twice = |f: fn(&mut RobotScale)| {
            let mut s = paper;
            f(&mut s);
            s.state_weights(q0)
        };
        let torque = twice(|s| s.torque *= 2.0);
        assert!(
            torque.iter().all(|&w| (w - 4.0).abs() < 1e-12),
            "{torque:?}"
        );
        let tilt = twice(|s| s.tilt *= 2.0);
        for (i, w) in tilt.iter().enumerate() {
            let want = if i == ALPHA { 0.25 } else { 1.0 };
            assert!((w - want).abs() < 1e-12, "{i}: {w}");
        }
        let length = twice(|s| s.length *= 2.0);
        assert!((length[X] - 0.25).abs() < 1e-12 && (length[Y] - 0.25).abs() < 1e-12);
        assert!((length[2] - 1.0).abs() < 1e-12, "the heading has no size");
        let rate = twice(|s| s.rate *= 2.0);
        for i in [VALPHA, VPHI1, VPHI2] {
            assert!((rate[i] - 0.25).abs() < 1e-12);
        }
        // Far outside the paper's range the weights stop at the largest one a design takes.
        let mut huge = paper;
        huge.torque = 1e9;
        assert!(huge
            .state_weights([1e4; NX])
            .iter()
            .all(|&w| w == MAX_WEIGHT));
    }
}
