//! The model's formulas, written once, generic over the scalar type.
//!
//! Every formula of MODEL.md lives here exactly once; `f64` gives values,
//! num-dual's first-order duals give Jacobians and second-order duals give
//! Hessians, so residuals and their derivatives share one code path. Each
//! kernel takes only the variables its block actually depends on, which is
//! what makes the batch derivatives cheap and their sparsity exact.

use crate::error::StepError;
use crate::params::Params;
use num_dual::DualNum;

/// Constants derived once from validated [`Params`] (MODEL.md "Derived quantities").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Consts {
    /// Ω = mb b² + IByy.
    pub omega: f64,
    /// δ = 2 rw² (mb + 2 mw) + IWyy.
    pub delta: f64,
    /// c_r = rw² / (2 dw²) · (IBxx − IBzz + mb b²).
    pub c_r: f64,
    /// mb b rw: ψ(α) = mb b rw cos α, Φ(α) = mb b rw sin α.
    pub mbbrw: f64,
    /// mb b g (gravity torque coefficient).
    pub mbbg: f64,
    /// Iθ(α) = iθ0 + IBzz cos²α + iθs sin²α with iθ0 = 2 IWzz + 2 mw dw².
    pub i_theta0: f64,
    /// IBzz.
    pub i_bzz: f64,
    /// iθs = IBxx + mb b².
    pub i_theta_s: f64,
    /// rw².
    pub rw2: f64,
    /// dw².
    pub dw2: f64,
    /// mb + 2 mw.
    pub m_tot: f64,
    /// IWyy.
    pub i_wyy: f64,
    /// rw.
    pub rw: f64,
    /// rw / dw.
    pub rw_dw: f64,
}

impl Consts {
    pub fn new(p: &Params) -> Consts {
        Consts {
            omega: p.mb * p.b * p.b + p.i_byy,
            delta: 2.0 * p.rw * p.rw * (p.mb + 2.0 * p.mw) + p.i_wyy,
            c_r: p.rw * p.rw / (2.0 * p.dw * p.dw) * (p.i_bxx - p.i_bzz + p.mb * p.b * p.b),
            mbbrw: p.mb * p.b * p.rw,
            mbbg: p.mb * p.b * p.g,
            i_theta0: 2.0 * p.i_wzz + 2.0 * p.mw * p.dw * p.dw,
            i_bzz: p.i_bzz,
            i_theta_s: p.i_bxx + p.mb * p.b * p.b,
            rw2: p.rw * p.rw,
            dw2: p.dw * p.dw,
            m_tot: p.mb + 2.0 * p.mw,
            i_wyy: p.i_wyy,
            rw: p.rw,
            rw_dw: p.rw / p.dw,
        }
    }

    /// Iθ(α) from sin α and cos α.
    #[inline(always)]
    fn i_theta<T: DualNum<f64> + Copy>(&self, sin: T, cos: T) -> T {
        cos * cos * self.i_bzz + sin * sin * self.i_theta_s + self.i_theta0
    }

    /// ξ(α) = rw² Iθ(α) / dw² + IWyy.
    #[inline(always)]
    fn xi<T: DualNum<f64> + Copy>(&self, sin: T, cos: T) -> T {
        self.i_theta(sin, cos) * (self.rw2 / self.dw2) + self.i_wyy
    }

    /// (γ(α), K(α)) with H, K = rw² ((mb + 2 mw) ± Iθ / (2 dw²)), γ = H + IWyy.
    #[inline(always)]
    fn gamma_k<T: DualNum<f64> + Copy>(&self, sin: T, cos: T) -> (T, T) {
        let half = self.i_theta(sin, cos) * (self.rw2 / (2.0 * self.dw2));
        let base = self.rw2 * self.m_tot;
        (half + base + self.i_wyy, -half + base)
    }
}

/// `S(w) = sin w / w` and `C(w) = (1 − cos w) / w`, with their Taylor series for `|w| < 0.1`.
///
/// The series are truncated after the `w¹²` (S) and `w¹³` (C) terms: the
/// remainder there is below 1e-26, so values and derivatives are continuous
/// across the switch to rounding. `1 − cos w = 2 sin²(w/2)` avoids cancellation.
#[inline(always)]
pub(crate) fn s_c<T: DualNum<f64> + Copy>(w: T) -> (T, T) {
    if w.re().abs() < 0.1 {
        let w2 = w * w;
        // Horner in w²: S = Σ (−1)^n w^{2n}/(2n+1)!, C = w Σ (−1)^n w^{2n}/(2n+2)!.
        let s = ((((((w2 * (1.0 / 6_227_020_800.0) - 1.0 / 39_916_800.0) * w2
            + 1.0 / 362_880.0)
            * w2
            - 1.0 / 5_040.0)
            * w2
            + 1.0 / 120.0)
            * w2
            - 1.0 / 6.0)
            * w2)
            + 1.0;
        let c = (((((((w2 * (1.0 / 87_178_291_200.0) - 1.0 / 479_001_600.0) * w2
            + 1.0 / 3_628_800.0)
            * w2
            - 1.0 / 40_320.0)
            * w2
            + 1.0 / 720.0)
            * w2
            - 1.0 / 24.0)
            * w2)
            + 0.5)
            * w;
        (s, c)
    } else {
        let (sin_w, _) = w.sin_cos();
        let half = (w * 0.5).sin();
        (sin_w / w, half * half * 2.0 / w)
    }
}

/// Group update (13): `g' = g · exp(−h [A v]^)` in closed form, heading not wrapped.
///
/// `u = h rw (vφ1 + vφ2)`, `w = −h (rw/dw)(vφ1 − vφ2)`,
/// `x' = x + u (cos θ S(w) − sin θ C(w))`, `y' = y + u (sin θ S(w) + cos θ C(w))`, `θ' = θ + w`.
/// Only θ, vφ1, vφ2 enter nonlinearly; x and y enter with unit slope, so the
/// kernel returns the increments `(x' − x, y' − y, θ' − θ)`.
#[inline(always)]
pub(crate) fn group_increment<T: DualNum<f64> + Copy>(
    c: &Consts,
    h: f64,
    θ: T,
    vφ1: T,
    vφ2: T,
) -> [T; 3] {
    let u = (vφ1 + vφ2) * (h * c.rw);
    let w = (vφ1 - vφ2) * (-h * c.rw_dw);
    let (s, cc) = s_c(w);
    let (sin_θ, cos_θ) = θ.sin_cos();
    [
        u * (cos_θ * s - sin_θ * cc),
        u * (sin_θ * s + cos_θ * cc),
        w,
    ]
}

/// Check that `λ vα'² − ρ vα' + μ = 0` has the real, finite root MODEL.md selects.
fn root_check(step: Option<usize>, ρ: f64, λ: f64, μ: f64) -> Result<(), StepError> {
    let disc = ρ * ρ - 4.0 * λ * μ;
    if disc.is_nan() {
        return Err(StepError::NonFinite {
            step,
            quantity: "ρ² − 4λμ".into(),
            value: disc,
        });
    }
    if disc < 0.0 {
        return Err(StepError::NoRealRoot {
            step,
            discriminant: disc,
            rho: ρ,
            lambda: λ,
            mu: μ,
        });
    }
    let den = ρ + disc.sqrt();
    if den == 0.0 {
        return Err(StepError::ZeroDenominator {
            step,
            quantity: "ρ + sqrt(ρ² − 4λμ)",
            value: den,
        });
    }
    if !den.is_finite() {
        return Err(StepError::NonFinite {
            step,
            quantity: "ρ + sqrt(ρ² − 4λμ)".into(),
            value: den,
        });
    }
    Ok(())
}

/// Velocity update of the explicit model, eqs. (16)–(18) as corrected in MODEL.md.
///
/// Inputs `[α, vα, vφ1, vφ2, τ1, τ2]` (the only variables `v'` depends on);
/// returns `[vα', vφ1', vφ2']`, or an error when `ρ² − 4λμ < 0` or
/// `ρ + sqrt(ρ² − 4λμ) = 0`.
#[allow(non_snake_case)] // Φ is the paper's name
#[inline(always)]
pub(crate) fn velocity_update<T: DualNum<f64> + Copy>(
    c: &Consts,
    h: f64,
    p: &[T; 6],
) -> Result<[T; 3], StepError> {
    let [α, vα, vφ1, vφ2, τ1, τ2] = *p;
    let α1 = α + vα * h; // α'
    let (sin0, cos0) = α.sin_cos();
    let (sin1, cos1) = α1.sin_cos();
    let ψ0 = cos0 * c.mbbrw;
    let ψ1 = cos1 * c.mbbrw;
    let Φ1 = sin1 * c.mbbrw;
    let ξ0 = c.xi(sin0, cos0);
    let ξ1 = c.xi(sin1, cos1);
    let σv = vφ1 + vφ2;
    let d = ((vφ1 - vφ2) * ξ0 + (τ1 - τ2) * h) / ξ1; // D = vφ1' − vφ2'
    let η = ψ0 * vα * (2.0 / c.delta) + σv + (τ1 + τ2) * (h / c.delta);
    let z = vα * c.omega + ψ0 * σv;
    let c0 = sin1 * cos1 * d * d * (2.0 * c.c_r) + sin1 * c.mbbg; // c_r sin 2α' D² + mb b g sin α'
    let λ = ψ1 * Φ1 * (2.0 * h / c.delta);
    let ρ = ψ1 * ψ1 * (-2.0 / c.delta) + Φ1 * η * h + c.omega;
    let μ = z + c0 * h - ψ1 * η;
    root_check(None, ρ.re(), λ.re(), μ.re())?;
    let vα1 = μ * 2.0 / (ρ + (ρ * ρ - λ * μ * 4.0).sqrt());
    let σ1 = η - ψ1 * vα1 * (2.0 / c.delta);
    Ok([vα1, (σ1 + d) * 0.5, (σ1 - d) * 0.5])
}

/// `M(α) v` of eq. (15), inputs `[α, vα, vφ1, vφ2]`, with
/// `M(α) = [[Ω, ψ, ψ], [ψ, γ, K], [ψ, K, γ]]`.
#[inline(always)]
pub(crate) fn momentum<T: DualNum<f64> + Copy>(c: &Consts, q: &[T; 4]) -> [T; 3] {
    let [α, vα, vφ1, vφ2] = *q;
    let (sin, cos) = α.sin_cos();
    let ψ = cos * c.mbbrw;
    let (γ, k) = c.gamma_k(sin, cos);
    [
        vα * c.omega + ψ * (vφ1 + vφ2),
        ψ * vα + γ * vφ1 + k * vφ2,
        ψ * vα + k * vφ1 + γ * vφ2,
    ]
}

/// `M(α') v' − h C(α', v')` of eq. (15), inputs `[α', vα', vφ1', vφ2']`, with
/// `C(α, v) = (c_r sin 2α (vφ1 − vφ2)² − mb b rw sin α · vα (vφ1 + vφ2) + mb b g sin α, 0, 0)`.
#[inline(always)]
pub(crate) fn momentum_next<T: DualNum<f64> + Copy>(c: &Consts, h: f64, q: &[T; 4]) -> [T; 3] {
    let [α, vα, vφ1, vφ2] = *q;
    let (sin, cos) = α.sin_cos();
    let ψ = cos * c.mbbrw;
    let (γ, k) = c.gamma_k(sin, cos);
    let σ = vφ1 + vφ2;
    let δv = vφ1 - vφ2;
    let c1 = sin * cos * δv * δv * (2.0 * c.c_r) - sin * vα * σ * c.mbbrw + sin * c.mbbg;
    [
        vα * c.omega + ψ * σ - c1 * h,
        ψ * vα + γ * vφ1 + k * vφ2,
        ψ * vα + k * vφ1 + γ * vφ2,
    ]
}
