//! The paper's linearised model (21), as corrected in MODEL.md, with optional
//! viscous damping `d_v` between body and wheels; the section 6.1 nonlinear
//! equations it comes from; and zero-order-hold discretisation.
//!
//! # State and input order
//!
//! State `(d, α, θ, ḋ, α̇, θ̇)`: distance travelled, tilt, heading and their
//! rates. The paper prints `x = [x θ ψ ẋ θ̇ ψ̇]` in the notation of its
//! reference \[Ngu20\], where θ is the *tilt* and ψ the *heading*: the positions
//! in the vector are the same, only the letters differ (the paper's θ is our
//! α, its ψ is our θ). Input `(τ1, τ2) = (τL, τR)` (wheel 1 is the left wheel).
//!
//! # The section 6.1 equations as read here
//!
//! With `m11 = mb + 2mw + 2IWyy/rw²`, `m12 = m21 = mb b cos α`,
//! `m22 = mb b² + IByy`, `m23 = (IBzz − IBxx − mb b²)/2`,
//! `m32 = 2(IBzz − IBxx − mb b²)`, `m33(α) = IBzz + 2IWzz + 2mw dw² +
//! 2IWyy dw²/rw² − (IBzz − IBxx − mb b²) sin²α`, and `s = ḋ/rw − α̇` (the wheels'
//! spin relative to the body):
//!
//! ```text
//! m11 d̈ + m12 α̈ − mb b (θ̇² + α̇²) sin α + (2dv/rw) s        = (τL + τR)/rw
//! m21 d̈ + m22 α̈ + m23 θ̇² sin 2α − mb b g sin α − 2dv s     = −(τL + τR)
//! m33 θ̈ + (mb b ḋ − m32 α̇ cos α) θ̇ sin α + 2dv dw² θ̇/rw²   = dw (τR − τL)/rw
//! ```
//!
//! Corrections to the printed text (each follows from the Lagrangian of the
//! robot and the virtual work `Σ (τi − dv ṡi) δsi` of the motor and damping
//! torques on the wheel-body joints): the damping of the first equation is
//! `2dv/rw · s` (printed `2/dv`); the second equation has `+m22 α̈` (printed
//! `−m22`, which would not give MODEL.md's Λ); `mb b` multiplies `(θ̇² + α̇²) sin α`
//! (printed `mb`); the yaw inertia varies with `sin²α` (printed `α`) and its
//! derivative brings `α̇ cos α` into the `m32` term. The velocity-product terms
//! vanish at rest and do not change (21).
//!
//! # Damping terms of (21), derived
//!
//! Solving the 2×2 mass system at rest, with `Λ = rw² det M`:
//!
//! ```text
//! a44 = −2dv (m22 + mb b rw)/Λ           a45 = 2dv rw (m22 + mb b rw)/Λ
//! a54 = 2dv (mb b rw + m11 rw²)/(rw Λ)    a55 = −2dv (mb b rw + m11 rw²)/Λ
//! a66 = −2dv dw² / (rw² m33)
//! ```
//!
//! The paper's a44 and a54 agree. Its a45 has `2dv mb l²` where `2dv mb l rw²`
//! belongs; its a55 has the wrong sign (damping must dissipate), `rw³` for `rw²`
//! and `mb l²` for `mb l rw`; its a66 has `2IWyy(2dw)²` where `IWyy(2dw)²`
//! belongs (it disagrees with its own m33 and b61). The tests check all of them
//! against a finite-difference linearisation of the equations above.

use nalgebra::{Complex, DMatrix, DVector, Schur};
use wip_model::Params;

/// Index of `d` in the linear state.
pub const LD: usize = 0;
/// Index of `α` in the linear state.
pub const LALPHA: usize = 1;
/// Index of `θ` in the linear state.
pub const LTHETA: usize = 2;
/// Index of `ḋ` in the linear state.
pub const LDD: usize = 3;
/// Index of `α̇` in the linear state.
pub const LDALPHA: usize = 4;
/// Index of `θ̇` in the linear state.
pub const LDTHETA: usize = 5;
/// Names of the linear state's components, in order.
pub const LINEAR_STATE_NAMES: [&str; 6] = ["d", "α", "θ", "ḋ", "α̇", "θ̇"];

/// A continuous-time linear model `ẋ = A x + B u`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State matrix (6×6).
    pub a: DMatrix<f64>,
    /// Input matrix (6×2).
    pub b: DMatrix<f64>,
}

/// The constants of the section 6.1 equations at a tilt `α`.
struct Masses {
    m11: f64,
    m12: f64,
    m22: f64,
    m23: f64,
    m32: f64,
    m33: f64,
}

fn masses(p: &Params, alpha: f64) -> Masses {
    let k = p.i_bzz - p.i_bxx - p.mb * p.b * p.b;
    Masses {
        m11: p.mb + 2.0 * p.mw + 2.0 * p.i_wyy / (p.rw * p.rw),
        m12: p.mb * p.b * alpha.cos(),
        m22: p.mb * p.b * p.b + p.i_byy,
        m23: k / 2.0,
        m32: 2.0 * k,
        m33: p.i_bzz
            + 2.0 * p.i_wzz
            + 2.0 * p.mw * p.dw * p.dw
            + 2.0 * p.i_wyy * p.dw * p.dw / (p.rw * p.rw)
            - k * alpha.sin().powi(2),
    }
}

/// MODEL.md's Λ = `2 IByy IWyy + 2 IWyy mb b² + IByy mb rw² + 2 IByy mw rw² + 2 mb b² mw rw²`.
pub fn lambda(p: &Params) -> f64 {
    let (rw2, b2) = (p.rw * p.rw, p.b * p.b);
    2.0 * p.i_byy * p.i_wyy
        + 2.0 * p.i_wyy * p.mb * b2
        + p.i_byy * p.mb * rw2
        + 2.0 * p.i_byy * p.mw * rw2
        + 2.0 * p.mb * b2 * p.mw * rw2
}

/// The nonlinear equations of section 6.1 (as read in the module docs):
/// `(d̈, α̈, θ̈)` at the state `x = (d, α, θ, ḋ, α̇, θ̇)` and torques `u = (τL, τR)`,
/// with viscous damping `dv`. Solves the 2×2 mass system for `d̈, α̈`.
pub fn section61_accelerations(p: &Params, dv: f64, x: &[f64; 6], u: &[f64; 2]) -> [f64; 3] {
    let (alpha, dd, da, dth) = (x[LALPHA], x[LDD], x[LDALPHA], x[LDTHETA]);
    let m = masses(p, alpha);
    let tau = u[0] + u[1];
    let s = dd / p.rw - da;
    let (sa, ca) = alpha.sin_cos();
    // Right-hand sides after moving every non-acceleration term across.
    let f1 = tau / p.rw + p.mb * p.b * (dth * dth + da * da) * sa - 2.0 * dv / p.rw * s;
    let f2 = -tau - m.m23 * dth * dth * (2.0 * alpha).sin() + p.mb * p.b * p.g * sa + 2.0 * dv * s;
    let det = m.m11 * m.m22 - m.m12 * m.m12;
    let ddd = (m.m22 * f1 - m.m12 * f2) / det;
    let dda = (m.m11 * f2 - m.m12 * f1) / det;
    let f3 = p.dw * (u[1] - u[0]) / p.rw
        - (p.mb * p.b * dd - m.m32 * da * ca) * dth * sa
        - 2.0 * dv * p.dw * p.dw * dth / (p.rw * p.rw);
    [ddd, dda, f3 / m.m33]
}

/// The linearised model (21) at rest, closed form (MODEL.md's entries and the
/// damping terms derived in the module docs).
pub fn paper_linear_model(p: &Params, dv: f64) -> LinearModel {
    let m = masses(p, 0.0);
    let lam = lambda(p);
    let (rw, rw2) = (p.rw, p.rw * p.rw);
    let mbr = p.mb * p.b * rw;
    let wheel = 2.0 * p.i_wyy + p.mb * rw2 + 2.0 * p.mw * rw2; // = m11 rw²
    let mut a = DMatrix::<f64>::zeros(6, 6);
    a[(LD, LDD)] = 1.0;
    a[(LALPHA, LDALPHA)] = 1.0;
    a[(LTHETA, LDTHETA)] = 1.0;
    a[(LDD, LALPHA)] = -(mbr * mbr) * p.g / lam;
    a[(LDD, LDD)] = -2.0 * dv * (m.m22 + mbr) / lam;
    a[(LDD, LDALPHA)] = 2.0 * dv * rw * (m.m22 + mbr) / lam;
    a[(LDALPHA, LALPHA)] = p.mb * p.g * p.b * wheel / lam;
    a[(LDALPHA, LDD)] = 2.0 * dv * (mbr + wheel) / (rw * lam);
    a[(LDALPHA, LDALPHA)] = -2.0 * dv * (mbr + wheel) / lam;
    a[(LDTHETA, LDTHETA)] = -2.0 * dv * p.dw * p.dw / (rw2 * m.m33);
    let mut b = DMatrix::<f64>::zeros(6, 2);
    let b4 = rw * (m.m22 + mbr) / lam;
    let b5 = -(wheel + mbr) / lam;
    let b6 = p.dw / (rw * m.m33);
    for j in 0..2 {
        b[(LDD, j)] = b4;
        b[(LDALPHA, j)] = b5;
    }
    b[(LDTHETA, 0)] = -b6;
    b[(LDTHETA, 1)] = b6;
    // Adding 0.0 turns the −0.0 of the undamped terms into 0.0 (tidier output).
    LinearModel {
        a: a.map(|v| v + 0.0),
        b,
    }
}

/// Central finite-difference linearisation of [`section61_accelerations`] at rest
/// (an independent route to (21), used by the tests and by `wip lqr` as a check).
pub fn finite_difference_model(p: &Params, dv: f64) -> LinearModel {
    let f = |x: &[f64; 6], u: &[f64; 2]| -> [f64; 6] {
        let acc = section61_accelerations(p, dv, x, u);
        [x[LDD], x[LDALPHA], x[LDTHETA], acc[0], acc[1], acc[2]]
    };
    let mut a = DMatrix::<f64>::zeros(6, 6);
    let mut b = DMatrix::<f64>::zeros(6, 2);
    let e = 1e-6;
    for j in 0..6 {
        let mut xp = [0.0; 6];
        let mut xm = [0.0; 6];
        xp[j] = e;
        xm[j] = -e;
        let (fp, fm) = (f(&xp, &[0.0; 2]), f(&xm, &[0.0; 2]));
        for i in 0..6 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    for j in 0..2 {
        let mut up = [0.0; 2];
        let mut um = [0.0; 2];
        up[j] = e;
        um[j] = -e;
        let (fp, fm) = (f(&[0.0; 6], &up), f(&[0.0; 6], &um));
        for i in 0..6 {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    LinearModel { a, b }
}

/// Zero-order-hold discretisation at period `h`: `Φ = e^{Ah}`, `Γ = ∫₀ʰ e^{As} ds B`,
/// both read from the exponential of the augmented matrix `[[A, B], [0, 0]] h`.
pub fn discretise_zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// QR sweeps [`eigenvalues`] allows: convergence takes a few per eigenvalue.
const MAX_QR_ITERATIONS: usize = 10_000;

/// The eigenvalues of a square matrix, or `None` when an entry is not finite
/// or the QR iteration does not converge. nalgebra's `complex_eigenvalues`
/// iterates without a limit and never returns on such a matrix: `wip lqr
/// --h 1e300` hung on the overflowed matrix exponential.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<DVector<Complex<f64>>> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Schur::try_new(m.clone(), f64::EPSILON, MAX_QR_ITERATIONS).map(|s| s.complex_eigenvalues())
}

/// Spectral radius of a square matrix (largest eigenvalue modulus); infinite
/// when its eigenvalues cannot be computed (see [`eigenvalues`]), so that
/// such a loop counts as unstable.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    eigenvalues(m).map_or(f64::INFINITY, |e| {
        e.iter().map(|l| l.norm()).fold(0.0, f64::max)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_non_finite_matrices_are_none_not_a_hang() {
        let mut m = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
        let mut e: Vec<f64> = eigenvalues(&m).unwrap().iter().map(|l| l.re).collect();
        e.sort_by(f64::total_cmp);
        assert!(
            (e[0] + 2.0).abs() < 1e-12 && (e[1] + 1.0).abs() < 1e-12,
            "{e:?}"
        );
        for bad in [f64::NAN, f64::INFINITY] {
            m[(0, 1)] = bad;
            assert!(eigenvalues(&m).is_none());
            assert_eq!(spectral_radius(&m), f64::INFINITY);
        }
    }

    fn rel_close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())))
    }

    #[test]
    fn closed_form_matches_finite_differences_without_and_with_damping() {
        let p = Params::default();
        for dv in [0.0, 1e-4, 3e-3] {
            let lin = paper_linear_model(&p, dv);
            let fd = finite_difference_model(&p, dv);
            assert!(
                rel_close(&lin.a, &fd.a, 1e-6),
                "dv {dv}: A\n{}\nFD\n{}",
                lin.a,
                fd.a
            );
            assert!(
                rel_close(&lin.b, &fd.b, 1e-6),
                "dv {dv}: B\n{}\nFD\n{}",
                lin.b,
                fd.b
            );
        }
    }

    #[test]
    fn model_md_entries_hold_for_a_different_robot() {
        // A robot unlike the default one, so that coincidences cannot hide a wrong term.
        let p = Params {
            rw: 0.1,
            dw: 0.2,
            mw: 0.5,
            mb: 3.0,
            b: 0.3,
            i_wyy: 2e-3,
            i_wzz: 1e-3,
            ..Params::default()
        };
        let lam = lambda(&p);
        let fd = finite_difference_model(&p, 0.0);
        let (rw, mb, b, g) = (p.rw, p.mb, p.b, p.g);
        let a42 = -(mb * b * rw).powi(2) * g / lam;
        let a52 = mb * g * b * (2.0 * p.i_wyy + mb * rw * rw + 2.0 * p.mw * rw * rw) / lam;
        let b41 = rw * (mb * b * b + p.i_byy + mb * b * rw) / lam;
        let b51 = -(2.0 * p.i_wyy + mb * rw * rw + 2.0 * p.mw * rw * rw + mb * b * rw) / lam;
        let m33 = p.i_bzz
            + 2.0 * p.i_wzz
            + 2.0 * p.mw * p.dw * p.dw
            + 2.0 * p.i_wyy * p.dw * p.dw / (rw * rw);
        let b61 = -p.dw / (rw * m33);
        for (got, want) in [
            (fd.a[(3, 1)], a42),
            (fd.a[(4, 1)], a52),
            (fd.b[(3, 0)], b41),
            (fd.b[(3, 1)], b41),
            (fd.b[(4, 0)], b51),
            (fd.b[(5, 0)], b61),
            (fd.b[(5, 1)], -b61),
        ] {
            assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
        }
    }

    #[test]
    fn paper_printed_damping_terms_are_wrong_where_documented() {
        // The paper's a55 (positive, i.e. anti-damping) disagrees with the finite-difference value.
        let p = Params::default();
        let dv = 1e-3;
        let fd = finite_difference_model(&p, dv);
        let lam = lambda(&p);
        let (rw, mb, b) = (p.rw, p.mb, p.b);
        let paper_a55 = (2.0 * dv * (2.0 * p.i_wyy + mb * rw * rw + 2.0 * p.mw * rw.powi(3))
            + 2.0 * dv * mb * b * b)
            / lam;
        assert!(fd.a[(4, 4)] < 0.0 && paper_a55 > 0.0);
        let paper_a45 = (2.0 * dv * rw * (mb * b * b + p.i_byy) + 2.0 * dv * mb * b * b) / lam;
        assert!((paper_a45 - fd.a[(3, 4)]).abs() > 1e-3 * fd.a[(3, 4)].abs());
    }

    #[test]
    fn zoh_of_a_double_integrator_is_exact() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let h = 0.1;
        let (phi, gamma) = discretise_zoh(&a, &b, h);
        assert!((phi - DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0])).norm() < 1e-14);
        assert!((gamma - DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h])).norm() < 1e-14);
    }
}
