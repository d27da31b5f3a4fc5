//! Shared test helpers: an independent transcription of MODEL.md's matrices
//! (written from the document, not from the crate's code), random admissible
//! points, and finite differences.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use wip_model::{Kinematics, Params};

/// Iθ(α), written out from MODEL.md.
pub fn i_theta(p: &Params, a: f64) -> f64 {
    2.0 * p.i_wzz
        + p.i_bzz * a.cos().powi(2)
        + 2.0 * p.mw * p.dw * p.dw
        + (p.i_bxx + p.mb * p.b * p.b) * a.sin().powi(2)
}

/// The robot's parameters under each kinematics.
pub fn both(p: Params) -> [Params; 2] {
    Kinematics::ALL.map(|kinematics| Params { kinematics, ..p })
}

/// MODEL.md's forward and yaw gains: `u = h c_f (vφ1 + vφ2)`, `w = −h c_y (vφ1 − vφ2)`.
pub fn gains_ref(p: &Params) -> (f64, f64) {
    match p.kinematics {
        Kinematics::Paper => (p.rw, p.rw / p.dw),
        Kinematics::Rolling => (p.rw / 2.0, p.rw / (2.0 * p.dw)),
    }
}

/// M(α) = [[Ω, ψ, ψ], [ψ, γ, K], [ψ, K, γ]] from MODEL.md: the paper's
/// printed entries, or the rolling Lagrangian's.
pub fn mass_ref(p: &Params, a: f64) -> [[f64; 3]; 3] {
    let omega = p.mb * p.b * p.b + p.i_byy;
    let it = i_theta(p, a);
    let m = p.mb + 2.0 * p.mw;
    let (psi, hh, kk) = match p.kinematics {
        Kinematics::Paper => (
            p.mb * p.b * p.rw * a.cos(),
            p.rw * p.rw * (m + it / (2.0 * p.dw * p.dw)),
            p.rw * p.rw * (m - it / (2.0 * p.dw * p.dw)),
        ),
        // T = ½ m ḋ² + mb b cos α ḋ α̇ + ½ Ω α̇² + ½ IWyy (vφ1² + vφ2²) + ½ Iθ θ̇²
        // with ḋ = rw/2 (vφ1 + vφ2), θ̇ = rw/(2 dw) (vφ2 − vφ1).
        Kinematics::Rolling => {
            let (rw, dw) = (p.rw, p.dw);
            (
                p.mb * p.b * rw / 2.0 * a.cos(),
                m * rw * rw / 4.0 + it * rw * rw / (4.0 * dw * dw),
                m * rw * rw / 4.0 - it * rw * rw / (4.0 * dw * dw),
            )
        }
    };
    let gamma = hh + p.i_wyy;
    [[omega, psi, psi], [psi, gamma, kk], [psi, kk, gamma]]
}

/// First component of C(α, v) from MODEL.md.
pub fn coriolis_ref(p: &Params, a: f64, v: [f64; 3]) -> f64 {
    let k = p.i_bxx - p.i_bzz + p.mb * p.b * p.b;
    let (c_r, cf) = match p.kinematics {
        Kinematics::Paper => (p.rw * p.rw / (2.0 * p.dw * p.dw) * k, p.rw),
        // ∂/∂α of ½ Iθ(α) θ̇²: ½ sin 2α k (rw/(2 dw))² (vφ1 − vφ2)².
        Kinematics::Rolling => (p.rw * p.rw / (8.0 * p.dw * p.dw) * k, p.rw / 2.0),
    };
    c_r * (2.0 * a).sin() * (v[1] - v[2]).powi(2) - p.mb * p.b * cf * a.sin() * v[0] * (v[1] + v[2])
        + p.mb * p.b * p.g * a.sin()
}

/// The generalised forces `Q` of the torques: `(0, τ1, τ2)` (paper) or
/// `(−τ1 − τ2, τ1, τ2)` (rolling: the motors react on the body).
pub fn forces_ref(p: &Params, u: [f64; 2]) -> [f64; 3] {
    match p.kinematics {
        Kinematics::Paper => [0.0, u[0], u[1]],
        Kinematics::Rolling => [-u[0] - u[1], u[0], u[1]],
    }
}

/// `M v` from the reference matrix.
pub fn mv(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| m[i][j] * v[j]).sum())
}

/// A deterministic RNG for reproducible tests.
pub fn rng(seed: u64) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(seed)
}

/// A random state in sane ranges: |α| < 0.5, |v| < 50, positions and angles moderate.
pub fn random_state(r: &mut impl Rng) -> [f64; 9] {
    [
        r.gen_range(-5.0..5.0),
        r.gen_range(-5.0..5.0),
        r.gen_range(-7.0..7.0),
        r.gen_range(-0.5..0.5),
        r.gen_range(-50.0..50.0),
        r.gen_range(-50.0..50.0),
        r.gen_range(-50.0..50.0),
        r.gen_range(-50.0..50.0),
        r.gen_range(-50.0..50.0),
    ]
}

/// A random control with |τ| < 0.1.
pub fn random_control(r: &mut impl Rng) -> [f64; 2] {
    [r.gen_range(-0.1..0.1), r.gen_range(-0.1..0.1)]
}

/// Five-point central finite difference (error O(step⁴)) of `f` at `x` along
/// coordinate `j`, step `eps·max(1,|x_j|)`.
pub fn central_diff(
    f: &mut impl FnMut(&[f64]) -> Vec<f64>,
    x: &[f64],
    j: usize,
    eps: f64,
) -> Vec<f64> {
    let step = eps * x[j].abs().max(1.0);
    let mut at = |t: f64| {
        let mut xs = x.to_vec();
        xs[j] += t;
        f(&xs)
    };
    let (f2, f1, m1, m2) = (at(2.0 * step), at(step), at(-step), at(-2.0 * step));
    (0..f1.len())
        .map(|i| (-f2[i] + 8.0 * f1[i] - 8.0 * m1[i] + m2[i]) / (12.0 * step))
        .collect()
}

/// `|a − b| ≤ rel · max(|a|, |b|, floor)`: relative agreement, with a floor
/// (the row's scale times a small factor) below which entries are compared absolutely.
pub fn close(a: f64, b: f64, rel: f64, floor: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(floor)
}
