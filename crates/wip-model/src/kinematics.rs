//! How the wheel rates move the robot over the ground: the paper's
//! convention, or rolling without slipping (MODEL.md, "Kinematics").
//!
//! ```
//! use wip_model::{Kinematics, Params};
//!
//! let p = Params { kinematics: Kinematics::Rolling, ..Params::default() };
//! // Both wheels at 10 rad/s roll the robot forward at rw · 10 m/s, straight.
//! let (v, omega) = p.body_velocity(10.0, 10.0);
//! assert!((v - 10.0 * p.rw).abs() < 1e-15 && omega == 0.0);
//! // The inverse: the wheel rates of a speed and a turn rate.
//! let [l, r] = p.wheel_rates(0.5, 1.0);
//! let (v, omega) = p.body_velocity(l, r);
//! assert!((v - 0.5).abs() < 1e-15 && (omega - 1.0).abs() < 1e-15);
//! // The paper's convention moves twice as fast for the same rates; its
//! // physical wheel rates (the ones that roll the same distance) are twice its own.
//! let paper = Params::default();
//! assert_eq!(paper.physical_wheel_rates(3.0, 4.0), [6.0, 8.0]);
//! ```

use crate::params::Params;
use serde::{Deserialize, Serialize};

/// The wheel kinematics a model is derived with: a spec's and a plan's
/// `"kinematics"` (`"paper"` or `"rolling"`).
///
/// Both variants have the same state, controls and structure (implicit and
/// explicit forms, the same derivative patterns except one block); they differ
/// in the constants of MODEL.md's formulas and, for [`Kinematics::Rolling`],
/// in the motors' reaction on the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kinematics {
    /// The paper's variational model (eqs. (12)–(18), as corrected in
    /// MODEL.md): the robot moves at `rw (vφ1 + vφ2)` and turns at
    /// `(rw/dw)(vφ2 − vφ1)`, twice what wheels of radius `rw` rolling at
    /// those rates do; the torques act on the wheels alone.
    #[default]
    Paper,
    /// Rolling without slipping: `rw/2 (vφ1 + vφ2)` and `rw/(2dw)(vφ2 − vφ1)`,
    /// the continuous model's eq. (3); the model derived from the robot's
    /// Lagrangian with these kinematics, the motors acting between body and
    /// wheels. Its wheel rates are the wheels' own angular speeds.
    Rolling,
}

crate::named_choice!(Kinematics, "kinematics", Paper => "paper", Rolling => "rolling");

impl Kinematics {
    /// Whether this is [`Kinematics::Paper`] (the default, left out of files).
    pub fn is_paper(&self) -> bool {
        *self == Kinematics::Paper
    }

    /// Forward displacement per radian of `vφ1 + vφ2`, `c_f` (m): `rw`, or `rw/2` rolling.
    pub fn forward_gain(self, p: &Params) -> f64 {
        match self {
            Kinematics::Paper => p.rw,
            Kinematics::Rolling => 0.5 * p.rw,
        }
    }

    /// Heading change per radian of `vφ2 − vφ1`, `c_y`: `rw/dw`, or `rw/(2 dw)` rolling.
    pub fn yaw_gain(self, p: &Params) -> f64 {
        match self {
            Kinematics::Paper => p.rw / p.dw,
            Kinematics::Rolling => p.rw / (2.0 * p.dw),
        }
    }
}

impl Params {
    /// Forward speed `v` (m/s) and heading rate `ω` (rad/s, counter-clockwise)
    /// of the wheel rates `(vφ1, vφ2)` (left, right) under this robot's kinematics:
    /// `v = c_f (vφ1 + vφ2)`, `ω = c_y (vφ2 − vφ1)`.
    pub fn body_velocity(&self, vφ1: f64, vφ2: f64) -> (f64, f64) {
        let k = self.kinematics;
        (
            k.forward_gain(self) * (vφ1 + vφ2),
            k.yaw_gain(self) * (vφ2 - vφ1),
        )
    }

    /// The wheel rates `[vφ1, vφ2]` (the model's, rad/s) that move the robot
    /// at forward speed `v` (m/s) and heading rate `omega` (rad/s): the
    /// inverse of [`Params::body_velocity`].
    pub fn wheel_rates(&self, v: f64, omega: f64) -> [f64; 2] {
        // c_f / c_y = dw under both kinematics.
        let twice_cf = 2.0 * self.kinematics.forward_gain(self);
        [
            (v - omega * self.dw) / twice_cf,
            (v + omega * self.dw) / twice_cf,
        ]
    }

    /// The angular speeds (rad/s, left and right, positive rolling forward)
    /// of real wheels of radius `rw` moving the robot as the model's wheel
    /// rates `(vφ1, vφ2)` do: wheel j's contact point moves at `v ∓ dw ω`,
    /// so it turns at `(v ∓ dw ω)/rw`. The model's own rates under
    /// [`Kinematics::Rolling`]; twice them under [`Kinematics::Paper`].
    pub fn physical_wheel_rates(&self, vφ1: f64, vφ2: f64) -> [f64; 2] {
        match self.kinematics {
            Kinematics::Rolling => [vφ1, vφ2],
            Kinematics::Paper => [2.0 * vφ1, 2.0 * vφ2],
        }
    }

    /// How many physical wheel radians one model wheel radian is (see
    /// [`Params::physical_wheel_rates`]): 2 for the paper's kinematics, 1 rolling.
    pub fn physical_wheel_scale(&self) -> f64 {
        match self.kinematics {
            Kinematics::Rolling => 1.0,
            Kinematics::Paper => 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_serde_uses_them() {
        for k in Kinematics::ALL {
            assert_eq!(k.name().parse::<Kinematics>().unwrap(), k);
            assert_eq!(
                serde_json::to_string(&k).unwrap(),
                format!("\"{}\"", k.name())
            );
        }
        let unknown = "roll".parse::<Kinematics>().unwrap_err();
        assert_eq!(
            (
                unknown.what,
                unknown.got.as_str(),
                unknown.expected.as_str()
            ),
            ("kinematics", "roll", "paper, rolling")
        );
    }

    #[test]
    fn physical_rates_roll_the_distance_the_model_moves() {
        // A wheel turning at ω_j rad/s moves its contact point rw ω_j m/s; the
        // two contact points are 2 dw apart: v = rw (ωL + ωR)/2, ω = rw (ωR − ωL)/(2 dw).
        for k in Kinematics::ALL {
            let p = Params {
                kinematics: k,
                ..Params::default()
            };
            let (vl, vr) = (3.0, -1.5);
            let (v, omega) = p.body_velocity(vl, vr);
            let [wl, wr] = p.physical_wheel_rates(vl, vr);
            assert!((p.rw * (wl + wr) / 2.0 - v).abs() < 1e-14, "{k}");
            assert!(
                (p.rw * (wr - wl) / (2.0 * p.dw) - omega).abs() < 1e-14,
                "{k}"
            );
            assert_eq!(wl, p.physical_wheel_scale() * vl);
        }
    }
}
