//! The model's formulas, written once, generic over the scalar type.
//!
//! Every formula of MODEL.md lives here exactly once; `f64` gives values,
//! num-dual's first-order duals give Jacobians and second-order duals give
//! Hessians, so residuals and their derivatives share one code path. Each
//! kernel takes only the variables its block actually depends on, which is
//! what makes the batch derivatives cheap and their sparsity exact.

use crate::error::StepError;
use crate::kinematics::Kinematics;
use crate::params::Params;
use crate::scalar::Real;
use std::ops::Mul;

/// Constants derived once from validated [`Params`] (MODEL.md "Derived
/// quantities"), for the robot's [`Kinematics`]: every formula below is the
/// same for both, with the forward and yaw gains `c_f`, `c_y` of the
/// kinematics inside these constants (MODEL.md, "Kinematics").
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Consts {
    /// Ω = mb b² + IByy.
    pub omega: f64,
    /// δ = γ + K = 2 (mb + 2 mw) c_f² + IWyy.
    pub delta: f64,
    /// The coefficient of `sin 2α (vφ1 − vφ2)²` in C.
    pub c_r: f64,
    /// mb b c_f: ψ(α) = mb b c_f cos α, Φ(α) = mb b c_f sin α.
    pub mbbcf: f64,
    /// mb b g (gravity torque coefficient).
    pub mbbg: f64,
    /// Iθ(α) = iθ0 + IBzz cos²α + iθs sin²α with iθ0 = 2 IWzz + 2 mw dw².
    pub i_theta0: f64,
    /// IBzz.
    pub i_bzz: f64,
    /// iθs = IBxx + mb b².
    pub i_theta_s: f64,
    /// ξ(α) = Iθ(α) · xi_scale + IWyy.
    pub xi_scale: f64,
    /// γ, K = base ± Iθ(α) · yaw_inertia.
    pub yaw_inertia: f64,
    /// (mb + 2 mw) c_f².
    pub base: f64,
    /// 2 IBzz · xi_scale and 2 iθs · xi_scale: ∂ξ/∂cos α = xi_cos cos α,
    /// ∂ξ/∂sin α = xi_sin sin α.
    pub xi_cos: f64,
    /// See `xi_cos`.
    pub xi_sin: f64,
    /// IWyy.
    pub i_wyy: f64,
    /// c_f: the forward displacement is `h c_f (vφ1 + vφ2)`.
    pub c_f: f64,
    /// c_y: the heading increment is `−h c_y (vφ1 − vφ2)`.
    pub c_y: f64,
    /// Whether the torques react on the body: `−h (τ1 + τ2)` in the tilt's
    /// momentum row (rolling), or not (the paper's).
    pub reaction: bool,
}

/// The constants that differ between the kinematics (MODEL.md's table in
/// "The explicit form"); see [`Consts`] for each.
struct KinematicTerms {
    delta: f64,
    c_r: f64,
    mbbcf: f64,
    xi_scale: f64,
    yaw_inertia: f64,
    base: f64,
    xi_cos: f64,
    xi_sin: f64,
}

impl KinematicTerms {
    /// The paper's, each computed as it always was (its results are pinned bit for bit).
    fn paper(p: &Params, m_tot: f64, i_theta_s: f64) -> KinematicTerms {
        let (rw2, dw2) = (p.rw * p.rw, p.dw * p.dw);
        KinematicTerms {
            delta: 2.0 * p.rw * p.rw * m_tot + p.i_wyy,
            c_r: p.rw * p.rw / (2.0 * p.dw * p.dw) * (p.i_bxx - p.i_bzz + p.mb * p.b * p.b),
            mbbcf: p.mb * p.b * p.rw,
            xi_scale: rw2 / dw2,
            yaw_inertia: rw2 / (2.0 * dw2),
            base: rw2 * m_tot,
            xi_cos: 2.0 * p.i_bzz * rw2 / dw2,
            xi_sin: 2.0 * i_theta_s * rw2 / dw2,
        }
    }

    /// The rolling Lagrangian's: `c_f = rw/2`, `c_y = rw/(2 dw)` throughout.
    fn rolling(p: &Params, m_tot: f64, i_theta_s: f64) -> KinematicTerms {
        let (cf, cy) = (p.kinematics.forward_gain(p), p.kinematics.yaw_gain(p));
        let cy2 = cy * cy;
        let base = m_tot * cf * cf;
        KinematicTerms {
            delta: 2.0 * base + p.i_wyy,
            c_r: 0.5 * cy2 * (p.i_bxx - p.i_bzz + p.mb * p.b * p.b),
            mbbcf: p.mb * p.b * cf,
            xi_scale: 2.0 * cy2,
            yaw_inertia: cy2,
            base,
            xi_cos: 4.0 * p.i_bzz * cy2,
            xi_sin: 4.0 * i_theta_s * cy2,
        }
    }
}

impl Consts {
    pub fn new(p: &Params) -> Consts {
        let m_tot = p.mb + 2.0 * p.mw;
        let i_theta_s = p.i_bxx + p.mb * p.b * p.b;
        let k = match p.kinematics {
            Kinematics::Paper => KinematicTerms::paper(p, m_tot, i_theta_s),
            Kinematics::Rolling => KinematicTerms::rolling(p, m_tot, i_theta_s),
        };
        Consts {
            omega: p.mb * p.b * p.b + p.i_byy,
            delta: k.delta,
            c_r: k.c_r,
            mbbcf: k.mbbcf,
            mbbg: p.mb * p.b * p.g,
            i_theta0: 2.0 * p.i_wzz + 2.0 * p.mw * p.dw * p.dw,
            i_bzz: p.i_bzz,
            i_theta_s,
            xi_scale: k.xi_scale,
            yaw_inertia: k.yaw_inertia,
            base: k.base,
            xi_cos: k.xi_cos,
            xi_sin: k.xi_sin,
            i_wyy: p.i_wyy,
            c_f: p.kinematics.forward_gain(p),
            c_y: p.kinematics.yaw_gain(p),
            reaction: p.kinematics == Kinematics::Rolling,
        }
    }

    /// Iθ(α) from sin α and cos α.
    #[inline(always)]
    fn i_theta<T: Real>(&self, sin: T, cos: T) -> T {
        cos * cos * self.i_bzz + sin * sin * self.i_theta_s + self.i_theta0
    }

    /// ξ(α) = γ − K = 2 c_y² Iθ(α) + IWyy (the paper's: rw² Iθ(α) / dw² + IWyy).
    #[inline(always)]
    fn xi<T: Real>(&self, sin: T, cos: T) -> T {
        self.i_theta(sin, cos) * self.xi_scale + self.i_wyy
    }

    /// (γ(α), K(α)) with γ, K = (mb + 2 mw) c_f² ± c_y² Iθ(α) (+ IWyy for γ)
    /// (the paper's: H, K = rw² ((mb + 2 mw) ± Iθ / (2 dw²)), γ = H + IWyy).
    #[inline(always)]
    fn gamma_k<T: Real>(&self, sin: T, cos: T) -> (T, T) {
        let half = self.i_theta(sin, cos) * self.yaw_inertia;
        let base = self.base;
        (half + base + self.i_wyy, -half + base)
    }
}

/// `S(w) = sin w / w` and `C(w) = (1 − cos w) / w`, with their Taylor series for `|w| < 0.1`.
///
/// The series are truncated after the `w¹²` (S) and `w¹³` (C) terms: the
/// remainder there is below 1e-26, so values and derivatives are continuous
/// across the switch to rounding. `1 − cos w = 2 sin²(w/2)` avoids cancellation.
#[inline(always)]
pub(crate) fn s_c<T: Real>(w: T) -> (T, T) {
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
        // sin w = 2 sin(w/2) cos(w/2), 1 − cos w = 2 sin²(w/2): one sin_cos.
        let (sh, ch) = (w * 0.5).sin_cos();
        let two_sh_w = sh * 2.0 / w;
        (two_sh_w * ch, two_sh_w * sh)
    }
}

/// Group update (13): `g' = g · exp(−h [A v]^)` in closed form, heading not wrapped.
///
/// `u = h c_f (vφ1 + vφ2)`, `w = −h c_y (vφ1 − vφ2)` (the paper's `c_f = rw`, `c_y = rw/dw`),
/// `x' = x + u (cos θ S(w) − sin θ C(w))`, `y' = y + u (sin θ S(w) + cos θ C(w))`, `θ' = θ + w`.
/// Only θ, vφ1, vφ2 enter nonlinearly; x and y enter with unit slope, so the
/// kernel returns the increments `(x' − x, y' − y, θ' − θ)`.
#[inline(always)]
pub(crate) fn group_increment<T, H>(c: &Consts, h: H, θ: T, vφ1: T, vφ2: T) -> [T; 3]
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let (a, b) = group_rates(c, h);
    let u = (vφ1 + vφ2) * a;
    let w = (vφ1 - vφ2) * b;
    let [f, g] = group_direction(θ, w);
    [u * f, u * g, w]
}

/// `(a, b)` with `u = a (vφ1 + vφ2)` and `w = b (vφ1 − vφ2)`: `a = h c_f`, `b = −h c_y`.
#[inline(always)]
pub(crate) fn group_rates<H: Real>(c: &Consts, h: H) -> (H, H) {
    (h * c.c_f, -h * c.c_y)
}

/// The direction of the group update's displacement, `R(θ) (S(w), C(w))`:
/// the increments are `u` times it. Depends on θ and w only, which keeps the
/// batch derivatives of the group update two-dimensional.
#[inline(always)]
pub(crate) fn group_direction<T: Real>(θ: T, w: T) -> [T; 2] {
    let (s, cc) = s_c(w);
    let (sin_θ, cos_θ) = θ.sin_cos();
    [cos_θ * s - sin_θ * cc, sin_θ * s + cos_θ * cc]
}

/// The error for a quadratic `λ vα'² − ρ vα' + μ = 0` without the root MODEL.md
/// selects (kept out of line: the hot path only tests two numbers).
#[cold]
#[inline(never)]
fn root_error(ρ: f64, λ: f64, μ: f64, disc: f64, den: f64) -> StepError {
    if disc.is_nan() {
        StepError::NonFinite {
            step: None,
            quantity: "ρ² − 4λμ".into(),
            value: disc,
        }
    } else if disc < 0.0 {
        StepError::NoRealRoot {
            step: None,
            discriminant: disc,
            rho: ρ,
            lambda: λ,
            mu: μ,
        }
    } else if den == 0.0 {
        StepError::ZeroDenominator {
            step: None,
            quantity: "ρ + sqrt(ρ² − 4λμ)",
            value: den,
        }
    } else {
        StepError::NonFinite {
            step: None,
            quantity: "ρ + sqrt(ρ² − 4λμ)".into(),
            value: den,
        }
    }
}

/// The intermediate quantities of the explicit velocity update (MODEL.md's names).
#[allow(non_snake_case)] // Φ is the paper's name
#[derive(Clone, Copy)]
struct VelocityForward<T> {
    vα: T,
    sin0: T,
    cos0: T,
    sin1: T,
    cos1: T,
    ψ0: T,
    ψ1: T,
    Φ1: T,
    ξ0: T,
    inv_ξ1: T,
    σv: T,
    δv: T,
    d: T,
    η: T,
    λ: T,
    ρ: T,
    μ: T,
    inv_r: T,
    inv_den: T,
    vα1: T,
    σ1: T,
}

/// Forward pass of eqs. (16)–(18): every intermediate, for the value and the adjoint.
#[allow(non_snake_case)] // Φ is the paper's name
#[inline(always)]
fn velocity_forward<T, H>(c: &Consts, h: H, p: &[T; 6]) -> Result<VelocityForward<T>, StepError>
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let [α, vα, vφ1, vφ2, τ1, τ2] = *p;
    let α1 = α + vα * h; // α'
    let (sin0, cos0) = α.sin_cos();
    let (sin1, cos1) = α1.sin_cos();
    let ψ0 = cos0 * c.mbbcf;
    let ψ1 = cos1 * c.mbbcf;
    let Φ1 = sin1 * c.mbbcf;
    let ξ0 = c.xi(sin0, cos0);
    let ξ1 = c.xi(sin1, cos1);
    let σv = vφ1 + vφ2;
    let δv = vφ1 - vφ2;
    // Reciprocals once: the reverse sweeps multiply by them.
    let inv_ξ1 = ξ1.recip();
    let d = (δv * ξ0 + (τ1 - τ2) * h) * inv_ξ1; // D = vφ1' − vφ2'
    let η = ψ0 * vα * (2.0 / c.delta) + σv + (τ1 + τ2) * (h / c.delta);
    let z = vα * c.omega + ψ0 * σv;
    let c0 = sin1 * cos1 * d * d * (2.0 * c.c_r) + sin1 * c.mbbg; // c_r sin 2α' D² + mb b g sin α'
    let λ = ψ1 * Φ1 * (h * (2.0 / c.delta));
    let ρ = ψ1 * ψ1 * (-2.0 / c.delta) + Φ1 * η * h + c.omega;
    let μ = z + c0 * h - ψ1 * η;
    // The motors' reaction on the body: −h (τ1 + τ2) on the tilt's momentum (rolling).
    let μ = if c.reaction { μ - (τ1 + τ2) * h } else { μ };
    let disc = ρ * ρ - λ * μ * 4.0;
    if disc.re().is_nan() || disc.re() < 0.0 {
        return Err(root_error(ρ.re(), λ.re(), μ.re(), disc.re(), f64::NAN));
    }
    let r = disc.sqrt();
    let den = ρ + r;
    if den.re() == 0.0 || !den.re().is_finite() {
        return Err(root_error(ρ.re(), λ.re(), μ.re(), disc.re(), den.re()));
    }
    let (inv_r, inv_den) = (r.recip(), den.recip());
    let vα1 = μ * 2.0 * inv_den; // the root of λ vα'² − ρ vα' + μ = 0 finite as λ → 0
    let σ1 = η - ψ1 * vα1 * (2.0 / c.delta); // Σ' = vφ1' + vφ2'
    Ok(VelocityForward {
        vα,
        sin0,
        cos0,
        sin1,
        cos1,
        ψ0,
        ψ1,
        Φ1,
        ξ0,
        inv_ξ1,
        σv,
        δv,
        d,
        η,
        λ,
        ρ,
        μ,
        inv_r,
        inv_den,
        vα1,
        σ1,
    })
}

/// Velocity update of the explicit model, eqs. (16)–(18) as corrected in MODEL.md.
///
/// Inputs `[α, vα, vφ1, vφ2, τ1, τ2]` (the only variables `v'` depends on);
/// returns `[vα', vφ1', vφ2']`, or an error when `ρ² − 4λμ < 0` or
/// `ρ + sqrt(ρ² − 4λμ) = 0`.
#[inline(always)]
pub(crate) fn velocity_update<T, H>(c: &Consts, h: H, p: &[T; 6]) -> Result<[T; 3], StepError>
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let f = velocity_forward(c, h, p)?;
    Ok([f.vα1, (f.σ1 + f.d) * 0.5, (f.σ1 - f.d) * 0.5])
}

/// Gradient `∇_p Σ_j w_j v'_j(p)` of a weighted velocity update, by a
/// hand-written reverse sweep ([`velocity_reverse`]) over [`velocity_forward`]'s intermediates.
///
/// Evaluated with `T = Jet<6>` (forward over reverse) the gradient's
/// derivative parts are the Hessian of `Σ_j w_j v'_j`: about a third of the
/// cost of second-order forward mode.
#[inline(always)]
pub(crate) fn velocity_gradient<T: Real>(
    c: &Consts,
    h: f64,
    p: &[T; 6],
    w: [f64; 3],
) -> Result<[T; 6], StepError> {
    let f = velocity_forward(c, h, p)?;
    Ok(velocity_reverse(c, h, &f, w))
}

/// The velocity update and its 3×6 Jacobian: one forward pass in `f64` and
/// three reverse sweeps (cheaper than 6-direction forward mode).
#[inline(always)]
pub(crate) fn velocity_jacobian(
    c: &Consts,
    h: f64,
    p: &[f64; 6],
) -> Result<([f64; 3], [[f64; 6]; 3]), StepError> {
    let f = velocity_forward(c, h, p)?;
    let v = [f.vα1, (f.σ1 + f.d) * 0.5, (f.σ1 - f.d) * 0.5];
    let j = [
        velocity_reverse(c, h, &f, [1.0, 0.0, 0.0]),
        velocity_reverse(c, h, &f, [0.0, 1.0, 0.0]),
        velocity_reverse(c, h, &f, [0.0, 0.0, 1.0]),
    ];
    Ok((v, j))
}

/// Reverse sweep of [`velocity_forward`] for `L = Σ_j w_j v'_j`: each line is
/// the adjoint (`x_b = ∂L/∂x`) of one forward line, in reverse order.
#[allow(non_snake_case)] // Φ is the paper's name
#[inline(always)]
fn velocity_reverse<T: Real>(c: &Consts, h: f64, f: &VelocityForward<T>, w: [f64; 3]) -> [T; 6] {
    let k2 = 2.0 / c.delta;
    // L = w0 vα' + w1 (Σ' + D)/2 + w2 (Σ' − D)/2 = w0 vα' + ws Σ' + wd D.
    let (ws, wd) = ((w[1] + w[2]) * 0.5, (w[1] - w[2]) * 0.5);
    // Σ' = η − (2/δ) ψ1 vα'
    let vα1_b = f.ψ1 * (-k2 * ws) + w[0];
    let ψ1_b = f.vα1 * (-k2 * ws);
    // vα' = 2μ / den, den = ρ + r, r = sqrt(ρ² − 4λμ)
    let q = vα1_b * f.inv_den;
    let den_b = -(q * f.vα1);
    let disc_b = den_b * f.inv_r * 0.5;
    let ρ_b = den_b + disc_b * f.ρ * 2.0;
    let λ_b = disc_b * f.μ * -4.0;
    let μ_b = q * 2.0 + disc_b * f.λ * -4.0;
    // μ = z + h C0 − ψ1 η (− h (τ1 + τ2) with the reaction, at the end)
    let (z_b, c0_b) = (μ_b, μ_b * h);
    let ψ1_b = ψ1_b - μ_b * f.η;
    let η_b = -(μ_b * f.ψ1) + ws;
    // ρ = −(2/δ) ψ1² + h Φ1 η + Ω
    let ψ1_b = ψ1_b + ρ_b * f.ψ1 * (-2.0 * k2);
    let Φ1_b = ρ_b * f.η * h;
    let η_b = η_b + ρ_b * f.Φ1 * h;
    // λ = (2h/δ) ψ1 Φ1
    let ψ1_b = ψ1_b + λ_b * f.Φ1 * (h * k2);
    let Φ1_b = Φ1_b + λ_b * f.ψ1 * (h * k2);
    // C0 = 2 c_r sin α' cos α' D² + mb b g sin α'
    let dd = f.d * f.d;
    let sin1_b = c0_b * (f.cos1 * dd * (2.0 * c.c_r) + c.mbbg);
    let cos1_b = c0_b * f.sin1 * dd * (2.0 * c.c_r);
    let d_b = c0_b * f.sin1 * f.cos1 * f.d * (4.0 * c.c_r) + wd;
    // z = Ω vα + ψ0 Σv
    let vα_b = z_b * c.omega;
    let ψ0_b = z_b * f.σv;
    let σv_b = z_b * f.ψ0;
    // η = (2/δ) ψ0 vα + Σv + (h/δ)(τ1 + τ2)
    let ψ0_b = ψ0_b + η_b * f.vα * k2;
    let vα_b = vα_b + η_b * f.ψ0 * k2;
    let σv_b = σv_b + η_b;
    let τp_b = η_b * (h / c.delta);
    // μ −= h (τ1 + τ2) with the motors' reaction
    let τp_b = if c.reaction { τp_b - μ_b * h } else { τp_b };
    // D = (Δv ξ0 + h (τ1 − τ2)) / ξ1
    let num_b = d_b * f.inv_ξ1;
    let ξ1_b = -(num_b * f.d);
    let δv_b = num_b * f.ξ0;
    let ξ0_b = num_b * f.δv;
    let τm_b = num_b * h;
    // ξ(α) = (IBzz cos²α + iθs sin²α + iθ0) xi_scale + IWyy; ψ = mb b c_f cos α; Φ = mb b c_f sin α
    let (kc, ks) = (c.xi_cos, c.xi_sin);
    let cos1_b = cos1_b + ξ1_b * f.cos1 * kc + ψ1_b * c.mbbcf;
    let sin1_b = sin1_b + ξ1_b * f.sin1 * ks + Φ1_b * c.mbbcf;
    let cos0_b = ξ0_b * f.cos0 * kc + ψ0_b * c.mbbcf;
    let sin0_b = ξ0_b * f.sin0 * ks;
    // (sin, cos) of α' and α; α' = α + h vα
    let α1_b = sin1_b * f.cos1 - cos1_b * f.sin1;
    let α_b = sin0_b * f.cos0 - cos0_b * f.sin0 + α1_b;
    let vα_b = vα_b + α1_b * h;
    [
        α_b,
        vα_b,
        σv_b + δv_b,
        σv_b - δv_b,
        τp_b + τm_b,
        τp_b - τm_b,
    ]
}

/// `M(α) v` of eq. (15), inputs `[α, vα, vφ1, vφ2]`, with
/// `M(α) = [[Ω, ψ, ψ], [ψ, γ, K], [ψ, K, γ]]`.
#[inline(always)]
pub(crate) fn momentum<T: Real>(c: &Consts, q: &[T; 4]) -> [T; 3] {
    let [α, vα, vφ1, vφ2] = *q;
    let (sin, cos) = α.sin_cos();
    let ψ = cos * c.mbbcf;
    let (γ, k) = c.gamma_k(sin, cos);
    [
        vα * c.omega + ψ * (vφ1 + vφ2),
        ψ * vα + γ * vφ1 + k * vφ2,
        ψ * vα + k * vφ1 + γ * vφ2,
    ]
}

/// `M(α') v' − h C(α', v')` of eq. (15), inputs `[α', vα', vφ1', vφ2']`, with
/// `C(α, v) = (c_r sin 2α (vφ1 − vφ2)² − mb b c_f sin α · vα (vφ1 + vφ2) + mb b g sin α, 0, 0)`.
#[inline(always)]
pub(crate) fn momentum_next<T, H>(c: &Consts, h: H, q: &[T; 4]) -> [T; 3]
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let [α, vα, vφ1, vφ2] = *q;
    let (sin, cos) = α.sin_cos();
    let ψ = cos * c.mbbcf;
    let (γ, k) = c.gamma_k(sin, cos);
    let σ = vφ1 + vφ2;
    let δv = vφ1 - vφ2;
    let c1 = sin * cos * δv * δv * (2.0 * c.c_r) - sin * vα * σ * c.mbbcf + sin * c.mbbg;
    [
        vα * c.omega + ψ * σ - c1 * h,
        ψ * vα + γ * vφ1 + k * vφ2,
        ψ * vα + k * vφ1 + γ * vφ2,
    ]
}

/// Gradient `∇_q Σ_j w_j m_j(q)` of `m = M(α) v − h C(α, v)` (so `h = 0` gives
/// `M(α) v`), by a hand-written reverse sweep over [`momentum_next`]'s formulas.
///
/// Evaluated with `T = Jet<4>` (forward over reverse) the derivative parts are
/// the Hessian of `Σ_j w_j m_j`.
#[inline(always)]
pub(crate) fn momentum_gradient<T: Real>(c: &Consts, h: f64, q: &[T; 4], w: [f64; 3]) -> [T; 4] {
    let [α, vα, vφ1, vφ2] = *q;
    let (sin, cos) = α.sin_cos();
    let ψ = cos * c.mbbcf;
    let (γ, k) = c.gamma_k(sin, cos);
    let σ = vφ1 + vφ2;
    let δv = vφ1 - vφ2;
    // m0 = Ω vα + ψ σ − h C1, m1 = ψ vα + γ vφ1 + K vφ2, m2 = ψ vα + K vφ1 + γ vφ2
    let c1_b = -h * w[0];
    let w12 = w[1] + w[2];
    let ψ_b = σ * w[0] + vα * w12;
    let γ_b = vφ1 * w[1] + vφ2 * w[2];
    let k_b = vφ2 * w[1] + vφ1 * w[2];
    // C1 = 2 c_r sin α cos α Δv² − mb b c_f sin α vα σ + mb b g sin α
    let sσk = sin * c.mbbcf;
    let σ_b = ψ * w[0] - sσk * vα * c1_b;
    let vα_b = ψ * w12 - sσk * σ * c1_b + c.omega * w[0];
    let δv_b = sin * cos * δv * (4.0 * c.c_r * c1_b);
    let sin_b = (cos * δv * δv * (2.0 * c.c_r) - vα * σ * c.mbbcf + c.mbbg) * c1_b;
    let cos_b = sin * δv * δv * (2.0 * c.c_r * c1_b);
    // γ, K = base ± Iθ yaw_inertia, Iθ = IBzz cos² + iθs sin² + iθ0; ψ = mb b c_f cos α
    let iθ_b = (γ_b - k_b) * c.yaw_inertia;
    let cos_b = cos_b + iθ_b * cos * (2.0 * c.i_bzz) + ψ_b * c.mbbcf;
    let sin_b = sin_b + iθ_b * sin * (2.0 * c.i_theta_s);
    let α_b = sin_b * cos - cos_b * sin;
    let vφ1_b = γ * w[1] + k * w[2] + σ_b + δv_b;
    let vφ2_b = k * w[1] + γ * w[2] + σ_b - δv_b;
    [α_b, vα_b, vφ1_b, vφ2_b]
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index loops mirror the matrices
mod tests {
    //! The fast derivative routes (own jets, hand-written adjoint) against
    //! num-dual's first- and second-order duals: an independent dual-number route.
    use super::*;
    use crate::ad::{grad, hess, seed, seed2};
    use crate::scalar::{Jet, Jet2};

    /// The default robot's constants under each kinematics.
    fn all_consts() -> [Consts; 2] {
        Kinematics::ALL.map(|kinematics| {
            Consts::new(&Params {
                kinematics,
                ..Params::default()
            })
        })
    }

    const POINTS: [[f64; 6]; 4] = [
        [0.1, -2.0, 13.0, -4.0, 0.01, -0.02],
        [-0.4, 7.0, -30.0, 25.0, -0.05, 0.08],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.3, 1.0, 40.0, 39.0, 0.001, 0.002],
    ];

    #[test]
    fn velocity_adjoint_and_forward_over_reverse_match_num_dual() {
        for c in all_consts() {
            velocity_adjoint_and_forward_over_reverse_match_num_dual_for(c);
        }
    }

    fn velocity_adjoint_and_forward_over_reverse_match_num_dual_for(c: Consts) {
        let w = [0.7, -1.3, 0.4];
        for h in [0.01, 0.05] {
            for p in POINTS {
                let d = velocity_update(&c, h, &seed::<6>(p)).unwrap();
                let jt: Vec<f64> = (0..6)
                    .map(|i| (0..3).map(|j| w[j] * grad(&d[j])[i]).sum())
                    .collect();
                let g = velocity_gradient(&c, h, &p, w).unwrap();
                let d2 = velocity_update(&c, h, &seed2::<6>(p)).unwrap();
                let hm = hess(&(d2[0] * w[0] + d2[1] * w[1] + d2[2] * w[2]));
                let gj = velocity_gradient(&c, h, &Jet::vars(p), w).unwrap();
                let scale = hm.iter().fold(1e-300_f64, |a, v| a.max(v.abs()));
                for a in 0..6 {
                    assert!(
                        (g[a] - jt[a]).abs() <= 1e-12 * jt[a].abs().max(1.0),
                        "grad {a}"
                    );
                    assert!((gj[a].re - g[a]).abs() <= 1e-12 * g[a].abs().max(1.0));
                    for b in 0..6 {
                        assert!(
                            (gj[a].d[b] - hm[(a, b)]).abs() <= 1e-12 * scale,
                            "h={h} p={p:?} H[{a},{b}]: {} vs {}",
                            gj[a].d[b],
                            hm[(a, b)]
                        );
                    }
                }
                let (v, jr) = velocity_jacobian(&c, h, &p).unwrap();
                for k in 0..3 {
                    assert!((v[k] - d[k].re).abs() <= 1e-14 * d[k].re.abs().max(1.0));
                    for i in 0..6 {
                        let want = grad(&d[k])[i];
                        assert!(
                            (jr[k][i] - want).abs() <= 1e-12 * want.abs().max(1.0),
                            "reverse J[{k}][{i}]"
                        );
                    }
                }
                let j = velocity_update(&c, h, &Jet::vars(p)).unwrap();
                for k in 0..3 {
                    for i in 0..6 {
                        assert!(
                            (j[k].d[i] - grad(&d[k])[i]).abs()
                                <= 1e-12 * grad(&d[k])[i].abs().max(1.0)
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn momentum_adjoint_matches_num_dual() {
        for c in all_consts() {
            momentum_adjoint_matches_num_dual_for(c);
        }
    }

    fn momentum_adjoint_matches_num_dual_for(c: Consts) {
        let w = [0.3, -0.8, 1.1];
        for q in [[0.2, -3.0, 17.0, 5.0], [-0.45, 9.0, -40.0, 33.0], [0.0; 4]] {
            for h in [0.0, 0.05] {
                let m = |q: &[num_dual::Dual2SVec64<4>; 4]| {
                    if h == 0.0 {
                        momentum(&c, q)
                    } else {
                        momentum_next(&c, h, q)
                    }
                };
                let d2 = m(&seed2::<4>(q));
                let l = d2[0] * w[0] + d2[1] * w[1] + d2[2] * w[2];
                let (g, hm) = (
                    l.v1.unwrap_generic(nalgebra::U1, nalgebra::Const::<4>),
                    hess(&l),
                );
                let gj = momentum_gradient(&c, h, &Jet::vars(q), w);
                for a in 0..4 {
                    assert!(
                        (gj[a].re - g[a]).abs() <= 1e-15 * g[a].abs().max(1.0),
                        "h={h} grad {a}"
                    );
                    for b in 0..4 {
                        assert!(
                            (gj[a].d[b] - hm[(a, b)]).abs() <= 1e-15 * hm.amax().max(1.0),
                            "h={h} H[{a},{b}]"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn second_order_jets_match_num_dual_on_group_and_momentum() {
        for c in all_consts() {
            second_order_jets_match_num_dual_on_group_and_momentum_for(c);
        }
    }

    fn second_order_jets_match_num_dual_on_group_and_momentum_for(c: Consts) {
        let q = [0.2, -3.0, 17.0, 5.0];
        let a = momentum_next(&c, 0.05, &Jet2::<4, 10>::vars(q));
        let b = momentum_next(&c, 0.05, &seed2::<4>(q));
        let a0 = momentum(&c, &Jet2::<4, 10>::vars(q));
        let b0 = momentum(&c, &seed2::<4>(q));
        for (x, y) in a.iter().zip(&b).chain(a0.iter().zip(&b0)) {
            let hm = hess(y);
            let mut n = 0;
            for i in 0..4 {
                for j in 0..=i {
                    assert!((x.h[n] - hm[(i, j)]).abs() <= 1e-15 * hm.amax().max(1.0));
                    n += 1;
                }
            }
        }
        for v in [
            [0.3, 20.0, -20.0],
            [1.0, 5.0, 5.0 + 1e-9],
            [-2.0, 40.0, 10.0],
        ] {
            let a = group_increment(
                &c,
                0.05,
                Jet2::<3, 6>::vars(v)[0],
                Jet2::<3, 6>::vars(v)[1],
                Jet2::<3, 6>::vars(v)[2],
            );
            let s = seed2::<3>(v);
            let b = group_increment(&c, 0.05, s[0], s[1], s[2]);
            for (x, y) in a.iter().zip(&b) {
                let hm = hess(y);
                let mut n = 0;
                for i in 0..3 {
                    for j in 0..=i {
                        assert!((x.h[n] - hm[(i, j)]).abs() <= 1e-14 * hm.amax().max(1e-3));
                        n += 1;
                    }
                }
            }
        }
    }

    #[test]
    fn rolling_c_is_the_lagrangians_derivative_and_the_papers_doubles_its_yaw_term() {
        // C(α, v) of the implicit model against ∂l/∂α of l = ½ vᵀ M(α) v −
        // mb b g cos α, differentiated by a dual number in α through the
        // model's own M(α) v (an independent route to C).
        let [paper, rolling] = all_consts();
        for (α, v) in [(0.3, [2.0, 15.0, -7.0]), (-0.4, [-1.0, 3.0, 30.0])] {
            for c in [paper, rolling] {
                let h = 0.01;
                let q = [α, v[0], v[1], v[2]];
                let c1 = (momentum(&c, &q)[0] - momentum_next(&c, h, &q)[0]) / h;
                let a = num_dual::Dual64::new(α, 1.0);
                let mv = momentum(&c, &[a, v[0].into(), v[1].into(), v[2].into()]);
                let half_vmv: num_dual::Dual64 = (mv[0] * v[0] + mv[1] * v[1] + mv[2] * v[2]) * 0.5;
                let l_alpha = half_vmv.eps + c.mbbg * α.sin();
                let yaw = c.c_r * (2.0 * α).sin() * (v[1] - v[2]).powi(2);
                let excess = c1 - l_alpha;
                if c.reaction {
                    assert!(
                        excess.abs() <= 1e-12 * c1.abs(),
                        "rolling: {c1} vs {l_alpha}"
                    );
                } else {
                    // The paper's C has twice the yaw term its own M(α) implies.
                    assert!(
                        (excess - 0.5 * yaw).abs() <= 1e-10 * yaw.abs(),
                        "paper: excess {excess} vs half the yaw term {}",
                        0.5 * yaw
                    );
                }
            }
        }
    }

    #[test]
    fn s_c_series_and_closed_form_agree_at_the_switch() {
        for w in [0.099_999_999_999, 0.1, 0.05, -0.0999, 1e-3] {
            let (s, cc) = s_c(w);
            let (s2, c2) = (f64::sin(w) / w, 2.0 * (w / 2.0).sin().powi(2) / w);
            assert!(
                (s - s2).abs() < 4e-16 && (cc - c2).abs() < 1e-16,
                "w = {w}: {s} {s2} {cc} {c2}"
            );
            // First and second derivatives too (second-order duals on both branches).
            let below = s_c(Jet2::<1, 1>::vars([0.1 - 1e-12])[0]);
            let above = s_c(Jet2::<1, 1>::vars([0.1 + 1e-12])[0]);
            assert!(
                (below.0.d[0] - above.0.d[0]).abs() < 1e-11
                    && (below.1.h[0] - above.1.h[0]).abs() < 1e-10
            );
        }
    }
}
