//! The WIP's total energy for the energy plot, from the plan's own parameters.
//!
//! `E = ½ vᵀ M(α) v + mb b g cos α` with `v = (vα, vφ1, vφ2)` and the mass matrix
//! `M(α) = [[Ω, ψ, ψ], [ψ, γ, K], [ψ, K, γ]]` of `MODEL.md`. Computed here
//! (rather than through `wip-model`) so that the report crate reads any plan
//! file on its own; the `energy_matches_wip_model` test checks it against
//! `wip_model::Model::energy`.

use crate::data::{PlanParams, NX};

/// The complete parameter set the energy needs (all of `PlanParams`' optional masses and inertias).
#[derive(Debug, Clone, Copy)]
pub struct EnergyParams {
    rw: f64,
    dw: f64,
    b: f64,
    mw: f64,
    mb: f64,
    g: f64,
    i_wyy: f64,
    i_wzz: f64,
    i_bxx: f64,
    i_byy: f64,
    i_bzz: f64,
}

impl EnergyParams {
    /// `Some` when every parameter the energy needs is present and finite.
    pub fn from_params(p: &PlanParams) -> Option<EnergyParams> {
        let e = EnergyParams {
            rw: p.rw,
            dw: p.dw,
            b: p.b,
            mw: p.mw?,
            mb: p.mb?,
            g: p.g?,
            i_wyy: p.i_wyy?,
            i_wzz: p.i_wzz?,
            i_bxx: p.i_bxx?,
            i_byy: p.i_byy?,
            i_bzz: p.i_bzz?,
        };
        let all = [
            e.rw, e.dw, e.b, e.mw, e.mb, e.g, e.i_wyy, e.i_wzz, e.i_bxx, e.i_byy, e.i_bzz,
        ];
        all.iter().all(|x| x.is_finite()).then_some(e)
    }

    /// Total energy (J) of a state `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]`.
    pub fn energy(&self, s: &[f64; NX]) -> f64 {
        let (alpha, va, v1, v2) = (s[3], s[6], s[7], s[8]);
        let (sa, ca) = alpha.sin_cos();
        let i_theta = 2.0 * self.i_wzz
            + self.i_bzz * ca * ca
            + 2.0 * self.mw * self.dw * self.dw
            + (self.i_bxx + self.mb * self.b * self.b) * sa * sa;
        let omega = self.mb * self.b * self.b + self.i_byy;
        let psi = self.mb * self.b * self.rw * ca;
        let m_lin = self.mb + 2.0 * self.mw;
        let rot = i_theta / (2.0 * self.dw * self.dw);
        let h = self.rw * self.rw * (m_lin + rot);
        let k = self.rw * self.rw * (m_lin - rot);
        let gamma = h + self.i_wyy;
        // vᵀ M v written out for the symmetric M.
        let quad = omega * va * va
            + 2.0 * psi * va * (v1 + v2)
            + gamma * (v1 * v1 + v2 * v2)
            + 2.0 * k * v1 * v2;
        0.5 * quad + self.mb * self.b * self.g * ca
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_params() -> PlanParams {
        PlanParams {
            rw: 0.0331,
            dw: 0.049,
            b: 0.04867,
            mw: Some(0.028),
            mb: Some(0.277),
            g: Some(9.81),
            i_wyy: Some(7.411e-6),
            i_wzz: Some(4.957e-6),
            i_bxx: Some(5.43108e-4),
            i_byy: Some(4.81457e-4),
            i_bzz: Some(1.53951e-4),
        }
    }

    #[test]
    fn missing_parameter_gives_no_energy() {
        let mut p = default_params();
        p.i_bzz = None;
        assert!(EnergyParams::from_params(&p).is_none());
    }

    /// At rest the energy is the body's potential energy mb b g cos α.
    #[test]
    fn rest_state_is_potential_only_and_tilt_lowers_it() {
        let e = EnergyParams::from_params(&default_params()).unwrap();
        let p = default_params();
        let up = e.energy(&[0.0; 9]);
        let expected = p.mb.unwrap() * p.b * p.g.unwrap();
        assert!((up - expected).abs() < 1e-15, "{up} vs {expected}");
        let mut tilted = [0.0; 9];
        tilted[3] = 0.3;
        assert!((e.energy(&tilted) - expected * 0.3f64.cos()).abs() < 1e-15);
    }

    #[test]
    fn kinetic_part_is_quadratic_and_matches_finite_differences_of_momentum() {
        // M v is the gradient of the kinetic energy: check ∂E/∂v against the
        // matrix written out in full, by central differences.
        let e = EnergyParams::from_params(&default_params()).unwrap();
        let p = default_params();
        let alpha: f64 = 0.2;
        let (mb, mw, b, rw, dw) = (p.mb.unwrap(), p.mw.unwrap(), p.b, p.rw, p.dw);
        let i_theta = 2.0 * p.i_wzz.unwrap()
            + p.i_bzz.unwrap() * alpha.cos().powi(2)
            + 2.0 * mw * dw * dw
            + (p.i_bxx.unwrap() + mb * b * b) * alpha.sin().powi(2);
        let hh = rw * rw * ((mb + 2.0 * mw) + i_theta / (2.0 * dw * dw));
        let kk = rw * rw * ((mb + 2.0 * mw) - i_theta / (2.0 * dw * dw));
        let psi = mb * b * rw * alpha.cos();
        let om = mb * b * b + p.i_byy.unwrap();
        let g = hh + p.i_wyy.unwrap();
        let m = [[om, psi, psi], [psi, g, kk], [psi, kk, g]];
        let v = [0.7, -3.0, 5.0];
        let state = |v: [f64; 3]| [0.0, 0.0, 0.0, alpha, 0.0, 0.0, v[0], v[1], v[2]];
        for i in 0..3 {
            let d = 1e-4;
            let mut vp = v;
            let mut vm = v;
            vp[i] += d;
            vm[i] -= d;
            let fd = (e.energy(&state(vp)) - e.energy(&state(vm))) / (2.0 * d);
            let mv: f64 = (0..3).map(|j| m[i][j] * v[j]).sum();
            assert!(
                (fd - mv).abs() < 1e-9 * mv.abs().max(1e-6),
                "{i}: {fd} vs {mv}"
            );
        }
    }
}
