//! The guidance law of the paper's section 6.3, and the map between the
//! variational model's state/torques and the linear model (21)'s.
//!
//! # Distance and heading errors
//!
//! From the pose `(x, y, θ)` and the reference `(x_d, y_d, θ_d)`:
//! `e_d = (x − x_d) cos θ + (y − y_d) sin θ` (the position error along the
//! robot's heading, what the wheels can correct), `e_lat = −(x − x_d) sin θ +
//! (y − y_d) cos θ` (sideways, for reports), `e_θ = θ − θ_d` (continuous, not wrapped).
//!
//! # The two kinematics (MODEL.md, "Kinematics")
//!
//! The measured rates fed to the paper's controller are computed with the
//! plan's own kinematics ([`Params::body_velocity`]): `ḋ = c_f (vφ1 + vφ2)`,
//! `θ̇ = c_y (vφ2 − vφ1)`, where the paper's variational model has `c_f = rw`,
//! `c_y = rw/dw` and the linear model (21) uses eq. (3), rolling, half those.
//!
//! The torques differ too. Linearised at rest, the paper's variational model reads
//! `(δ/2rw) d̈ + mb b α̈ = (τ1 + τ2)/(2rw)` and
//! `(Iθ + IWyy dw²/rw²) θ̈ = (dw/rw)(τ2 − τ1)`, while (21) comes from
//! `m11 d̈ + mb b α̈ = (τL + τR)/rw` and `m33 θ̈ = (dw/rw)(τR − τL)`, with the
//! motor's reaction `−(τL + τR)` on the body's tilt (absent from the paper's
//! variational model). Matching the generalised forces on `d` and `θ` gives
//! `τ1 + τ2 = 2(τL + τR)`, `τ2 − τ1 = τR − τL`, i.e.
//! `τ1 = (3τL + τR)/2`, `τ2 = (τL + 3τR)/2` ([`linear_to_variational_torque`]).
//! The rolling variational model linearises to (21) itself: its torques are (21)'s.

use crate::linear::{LALPHA, LD, LDALPHA, LDD, LDTHETA, LTHETA};
use wip_model::state::{Control, State, ALPHA, THETA, VALPHA, VPHI1, VPHI2, X, Y};
use wip_model::{Kinematics, Params};

/// The guidance errors of a pose against a reference pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseErrors {
    /// Position error along the robot's heading (m).
    pub e_d: f64,
    /// Position error perpendicular to the heading, positive to the left (m).
    pub e_lat: f64,
    /// Heading error `θ − θ_d` (rad), not wrapped.
    pub e_theta: f64,
}

/// Distance and heading errors of `(x, y, θ)` against `(x_d, y_d, θ_d)`.
pub fn pose_errors(pose: [f64; 3], desired: [f64; 3]) -> PoseErrors {
    let (dx, dy) = (pose[0] - desired[0], pose[1] - desired[1]);
    let (s, c) = pose[2].sin_cos();
    PoseErrors {
        e_d: dx * c + dy * s,
        e_lat: -dx * s + dy * c,
        e_theta: pose[2] - desired[2],
    }
}

/// Forward speed `ḋ = c_f (vφ1 + vφ2)` and heading rate `θ̇ = c_y (vφ2 − vφ1)`
/// of a variational state, under the robot's kinematics ([`Params::body_velocity`]).
pub fn body_rates(p: &Params, x: &State) -> (f64, f64) {
    p.body_velocity(x[VPHI1], x[VPHI2])
}

/// The paper controller's error vector `(e_d, α − α_d, e_θ, ḋ − ḋ_d, α̇ − α̇_d, θ̇ − θ̇_d)`
/// of a measured variational state against the reference state.
pub fn linear_error(p: &Params, measured: &State, desired: &State) -> [f64; 6] {
    let e = pose_errors(
        [measured[X], measured[Y], measured[THETA]],
        [desired[X], desired[Y], desired[THETA]],
    );
    let (dd, dth) = body_rates(p, measured);
    let (dd_d, dth_d) = body_rates(p, desired);
    let mut out = [0.0; 6];
    out[LD] = e.e_d;
    out[LALPHA] = measured[ALPHA] - desired[ALPHA];
    out[LTHETA] = e.e_theta;
    out[LDD] = dd - dd_d;
    out[LDALPHA] = measured[VALPHA] - desired[VALPHA];
    out[LDTHETA] = dth - dth_d;
    out
}

/// The variational model's torques that exert the same generalised forces on
/// `d` and `θ` as the linear model's `(τL, τR)` (see the module docs): the
/// linear model's own under the rolling kinematics.
pub fn linear_to_variational_torque(kinematics: Kinematics, u: [f64; 2]) -> Control {
    match kinematics {
        Kinematics::Paper => [(3.0 * u[0] + u[1]) / 2.0, (u[0] + 3.0 * u[1]) / 2.0],
        Kinematics::Rolling => u,
    }
}

/// [`linear_to_variational_torque`] as a matrix (rows τ1, τ2; columns τL, τR).
pub fn linear_to_variational_map(kinematics: Kinematics) -> [[f64; 2]; 2] {
    let [a, b] = [[1.0, 0.0], [0.0, 1.0]].map(|u| linear_to_variational_torque(kinematics, u));
    [[a[0], b[0]], [a[1], b[1]]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_model::state::NX;
    use wip_model::Model;

    #[test]
    fn errors_in_the_body_frame() {
        // Robot at (1, 1) heading 90°, reference 0.5 m behind it and 0.2 m to its right.
        let e = pose_errors([1.0, 1.0, std::f64::consts::FRAC_PI_2], [1.2, 0.5, 0.0]);
        assert!((e.e_d - 0.5).abs() < 1e-12);
        assert!((e.e_lat - 0.2).abs() < 1e-12);
        assert!((e.e_theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Not wrapped: a heading two turns ahead is an error of 4π.
        let e = pose_errors([0.0, 0.0, 4.0 * std::f64::consts::PI], [0.0, 0.0, 0.0]);
        assert!((e.e_theta - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    }

    proptest::proptest! {
        #[test]
        fn errors_are_a_rotation_of_the_position_error(
            x in -10.0f64..10.0, y in -10.0f64..10.0, th in -7.0f64..7.0,
            xd in -10.0f64..10.0, yd in -10.0f64..10.0, thd in -7.0f64..7.0, turn in -3.0f64..3.0,
        ) {
            let e = pose_errors([x, y, th], [xd, yd, thd]);
            let d2 = (x - xd).powi(2) + (y - yd).powi(2);
            proptest::prop_assert!((e.e_d.powi(2) + e.e_lat.powi(2) - d2).abs() < 1e-9 * (1.0 + d2));
            // Rotating the whole scene about the origin changes nothing.
            let (s, c) = turn.sin_cos();
            let rot = |px: f64, py: f64| (c * px - s * py, s * px + c * py);
            let (xr, yr) = rot(x, y);
            let (xdr, ydr) = rot(xd, yd);
            let f = pose_errors([xr, yr, th + turn], [xdr, ydr, thd + turn]);
            proptest::prop_assert!((e.e_d - f.e_d).abs() < 1e-9 && (e.e_lat - f.e_lat).abs() < 1e-9);
            proptest::prop_assert!((e.e_theta - f.e_theta).abs() < 1e-9);
        }
    }

    #[test]
    fn body_rates_match_the_group_update_of_the_model() {
        // One tiny step of the explicit model: displacement / h and heading change / h.
        let p = Params::default();
        let model = Model::new(p).unwrap();
        let mut x = [0.0; NX];
        x[THETA] = 0.3;
        x[VPHI1] = 2.0;
        x[VPHI2] = 3.0;
        let h = 1e-7;
        let next = model.explicit_step(h, &x, &[0.0, 0.0]).unwrap();
        let (dd, dth) = body_rates(&p, &x);
        let along = ((next[X] - x[X]) * x[THETA].cos() + (next[Y] - x[Y]) * x[THETA].sin()) / h;
        assert!((along - dd).abs() < 1e-5 * dd.abs(), "{along} {dd}");
        assert!(((next[THETA] - x[THETA]) / h - dth).abs() < 1e-5 * dth.abs());
        assert!(dth > 0.0, "θ grows when the right wheel is faster");
    }

    #[test]
    fn torque_map_matches_the_variational_models_response() {
        // Linearised at rest, the variational model's heading acceleration under
        // the mapped torques equals (dw/rw)(τR − τL)/(Iθ + IWyy dw²/rw²), and the
        // sum of the mapped torques is twice the linear one: check both from the
        // model's own Jacobian (finite in h: take the rate change over one small step).
        let p = Params::default();
        let model = Model::new(p).unwrap();
        let h = 1e-4;
        let u_lin = [0.002, 0.005];
        let u = linear_to_variational_torque(Kinematics::Paper, u_lin);
        assert!((u[0] + u[1] - 2.0 * (u_lin[0] + u_lin[1])).abs() < 1e-15);
        let next = model.explicit_step(h, &[0.0; NX], &u).unwrap();
        let (_, dth) = body_rates(&p, &next);
        let i_theta = 2.0 * p.i_wzz
            + p.i_bzz
            + 2.0 * p.mw * p.dw * p.dw
            + p.i_wyy * p.dw * p.dw / (p.rw * p.rw);
        let want = p.dw / p.rw * (u_lin[1] - u_lin[0]) / i_theta;
        assert!(
            (dth / h - want).abs() < 1e-6 * want.abs(),
            "{} vs {want}",
            dth / h
        );
    }
}
