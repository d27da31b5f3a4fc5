//! Algebraic Riccati equations: continuous (matrix sign function of the
//! Hamiltonian) and discrete (structured doubling), a PBH stabilisability test,
//! residuals, and the backward Riccati recursion of finite-horizon LQR.
//!
//! Conventions: `P` solves
//! - CARE `AᵀP + PA − PBR⁻¹BᵀP + Q = 0`, gain `K = R⁻¹BᵀP`, `u = −Kx`;
//! - DARE `P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q`, gain `K = (R + BᵀPB)⁻¹BᵀPA`.

use crate::error::TrackError;
use nalgebra::{Complex, DMatrix};

/// Continuous or discrete time (decides which eigenvalues need stabilising).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Time {
    /// `ẋ = Ax + Bu`: modes with `Re λ ≥ 0` must be controllable.
    Continuous,
    /// `x' = Ax + Bu`: modes with `|λ| ≥ 1` must be controllable.
    Discrete,
}

/// A solved Riccati equation with its gain and checks.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// The stabilising solution (symmetric, positive semi-definite).
    pub p: DMatrix<f64>,
    /// The optimal gain, `u = −K x`.
    pub k: DMatrix<f64>,
    /// Relative residual of the equation (Frobenius norm over the sum of the terms' norms).
    pub residual: f64,
    /// Solver iterations.
    pub iterations: usize,
}

/// Iteration limits and tolerances of the Riccati solvers.
#[derive(Debug, Clone, Copy)]
pub struct RiccatiSettings {
    /// Maximum iterations (sign function or doubling steps).
    pub max_iter: usize,
    /// Relative change at which the iteration stops.
    pub tol: f64,
    /// Largest accepted relative residual of the final solution.
    pub max_residual: f64,
}

impl Default for RiccatiSettings {
    fn default() -> Self {
        RiccatiSettings {
            max_iter: 100,
            tol: 1e-13,
            max_residual: 1e-8,
        }
    }
}

fn check_shapes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(), TrackError> {
    let n = a.nrows();
    let m = b.ncols();
    let dim = |what: &str, expected: String, got: (usize, usize)| TrackError::Dimension {
        what: what.to_string(),
        expected,
        got: format!("{}x{}", got.0, got.1),
    };
    if a.ncols() != n || n == 0 {
        return Err(dim("A", "a non-empty square matrix".into(), a.shape()));
    }
    if b.nrows() != n || m == 0 {
        return Err(dim("B", format!("{n}xm with m ≥ 1"), b.shape()));
    }
    if q.shape() != (n, n) {
        return Err(dim("Q", format!("{n}x{n}"), q.shape()));
    }
    if r.shape() != (m, m) {
        return Err(dim("R", format!("{m}x{m}"), r.shape()));
    }
    Ok(())
}

/// PBH test: every eigenvalue of `A` that needs stabilising must satisfy
/// `rank [A − λI, B] = n`. `context` names the design in the error.
pub fn check_stabilisable(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    time: Time,
    context: &str,
) -> Result<(), TrackError> {
    let n = a.nrows();
    let m = b.ncols();
    // The PBH test's SVD, like the eigenvalues, never returns on a non-finite matrix.
    if b.iter().any(|v| !v.is_finite()) {
        return Err(TrackError::Eigenvalues {
            context: context.to_string(),
            what: "[A − λI, B] (B has a non-finite entry)",
        });
    }
    let Some(eig) = crate::linear::eigenvalues(a) else {
        return Err(TrackError::Eigenvalues {
            context: context.to_string(),
            what: "A",
        });
    };
    let scale = a.norm() + b.norm();
    for lambda in eig.iter() {
        let needs = match time {
            Time::Continuous => lambda.re >= -1e-9 * (1.0 + scale),
            Time::Discrete => lambda.norm() >= 1.0 - 1e-9,
        };
        if !needs {
            continue;
        }
        let mut pbh = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for i in 0..n {
            for j in 0..n {
                pbh[(i, j)] = Complex::new(a[(i, j)], 0.0);
            }
            pbh[(i, i)] -= lambda;
            for j in 0..m {
                pbh[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let sv = pbh.singular_values();
        let smin = sv.iter().cloned().fold(f64::INFINITY, f64::min);
        let rel = smin / (scale + lambda.norm()).max(f64::MIN_POSITIVE);
        if rel < 1e-10 {
            return Err(TrackError::NotStabilisable {
                context: context.to_string(),
                re: lambda.re,
                sign: if lambda.im < 0.0 { "-" } else { "+" },
                im_abs: lambda.im.abs(),
                criterion: match time {
                    Time::Continuous => "Re λ ≥ 0",
                    Time::Discrete => "|λ| ≥ 1",
                },
                sigma: rel,
                hint: "remove the uncontrollable state from the design (or give the input a way to reach it)".into(),
            });
        }
    }
    Ok(())
}

/// Relative residual of the CARE at `p`.
pub fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let Some(rinv) = r.clone().try_inverse() else {
        return f64::INFINITY;
    };
    let atp = a.transpose() * p;
    let pa = p * a;
    let pgp = p * b * &rinv * b.transpose() * p;
    let res = &atp + &pa - &pgp + q;
    res.norm() / (atp.norm() + pa.norm() + pgp.norm() + q.norm()).max(f64::MIN_POSITIVE)
}

/// Relative residual of the DARE at `p`.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let s = r + b.transpose() * p * b;
    let Some(sinv) = s.try_inverse() else {
        return f64::INFINITY;
    };
    let atpa = a.transpose() * p * a;
    let atpb = a.transpose() * p * b;
    let corr = &atpb * sinv * atpb.transpose();
    let res = &atpa - &corr + q - p;
    res.norm() / (atpa.norm() + corr.norm() + q.norm() + p.norm()).max(f64::MIN_POSITIVE)
}

/// `ln |det M|` through an LU factorisation (no overflow for large matrices); `None` when singular.
fn log_abs_det(m: &DMatrix<f64>) -> Option<f64> {
    let lu = m.clone().lu();
    let u = lu.u();
    let mut s = 0.0;
    for i in 0..u.nrows() {
        let d = u[(i, i)].abs();
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        s += d.ln();
    }
    Some(s)
}

fn symmetrise(p: &DMatrix<f64>) -> DMatrix<f64> {
    (p + p.transpose()) * 0.5
}

/// Check a solution: finite, positive semi-definite, stabilising, small residual.
fn verify(
    solver: &'static str,
    context: &str,
    p: &DMatrix<f64>,
    closed_loop: &DMatrix<f64>,
    time: Time,
    residual: f64,
    settings: &RiccatiSettings,
) -> Result<(), TrackError> {
    let bad = |what: String| TrackError::BadSolution {
        solver,
        context: context.to_string(),
        what,
    };
    if p.iter().any(|v| !v.is_finite()) {
        return Err(bad("P has non-finite entries".into()));
    }
    if residual.is_nan() || residual > settings.max_residual {
        return Err(bad(format!(
            "relative residual {residual:.2e} > {:.0e}",
            settings.max_residual
        )));
    }
    let ev = p.clone().symmetric_eigenvalues();
    let pmin = ev.iter().cloned().fold(f64::INFINITY, f64::min);
    let pmax = ev.iter().cloned().fold(0.0f64, |a, b| a.max(b.abs()));
    if pmin < -1e-8 * pmax.max(1.0) {
        return Err(bad(format!(
            "P is not positive semi-definite (eigenvalue {pmin:.3e})"
        )));
    }
    let Some(closed_eigenvalues) = crate::linear::eigenvalues(closed_loop) else {
        return Err(bad(
            "the closed loop's eigenvalues could not be computed".into()
        ));
    };
    for l in closed_eigenvalues.iter() {
        let unstable = match time {
            Time::Continuous => l.re >= 0.0,
            Time::Discrete => l.norm() >= 1.0,
        };
        if unstable {
            return Err(bad(format!(
                "closed loop not stable (eigenvalue {:.6} {} {:.6}i)",
                l.re,
                if l.im < 0.0 { "-" } else { "+" },
                l.im.abs()
            )));
        }
    }
    Ok(())
}

/// The checks both Riccati solvers start with (shapes, stabilisability of
/// `(A, B)`), and `R⁻¹`, or an error naming the solver.
fn checked_r_inverse(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    time: Time,
    solver: &'static str,
    context: &str,
) -> Result<DMatrix<f64>, TrackError> {
    check_shapes(a, b, q, r)?;
    check_stabilisable(a, b, time, context)?;
    r.clone().try_inverse().ok_or_else(|| TrackError::Singular {
        solver,
        context: context.to_string(),
        what: "R",
        hint: "R must be positive definite".into(),
    })
}

/// Solve the continuous algebraic Riccati equation through the matrix sign
/// function of the Hamiltonian `H = [[A, −BR⁻¹Bᵀ], [−Q, −Aᵀ]]` (Newton
/// iteration with determinant scaling). `P` spans the stable invariant
/// subspace `[I; P]`, read from `(sign H + I) [I; P] = 0` by least squares.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &RiccatiSettings,
    context: &str,
) -> Result<RiccatiSolution, TrackError> {
    const SOLVER: &str = "CARE (matrix sign function)";
    let rinv = checked_r_inverse(a, b, q, r, Time::Continuous, SOLVER, context)?;
    let n = a.nrows();
    let g = b * &rinv * b.transpose();
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-&g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let imaginary_axis = || {
        TrackError::Singular {
        solver: SOLVER,
        context: context.to_string(),
        what: "an iterate of the Hamiltonian",
        hint: "the Hamiltonian has eigenvalues on the imaginary axis: (A, B) not stabilisable or (Q, A) not detectable".into(),
    }
    };
    let mut iterations = 0;
    let mut change = f64::INFINITY;
    while iterations < settings.max_iter {
        iterations += 1;
        let zinv = z.clone().try_inverse().ok_or_else(imaginary_axis)?;
        let ld = log_abs_det(&z).ok_or_else(imaginary_axis)?;
        // Determinant scaling c = |det Z|^(-1/2n); once close, plain Newton converges quadratically.
        let c = if change > 1e-2 {
            (-ld / (2 * n) as f64).exp()
        } else {
            1.0
        };
        let z_next = (&z * c + zinv / c) * 0.5;
        change = (&z_next - &z).norm() / z_next.norm();
        z = z_next;
        if !change.is_finite() {
            return Err(imaginary_axis());
        }
        if change <= settings.tol {
            break;
        }
    }
    if change > settings.tol.max(1e-10) {
        return Err(TrackError::NoConvergence {
            solver: SOLVER,
            context: context.to_string(),
            iterations,
            change,
            hint: "eigenvalues of the Hamiltonian are (nearly) on the imaginary axis".into(),
        });
    }
    let w = z;
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|_| TrackError::Singular {
            solver: SOLVER,
            context: context.to_string(),
            what: "the stable subspace basis",
            hint: "least-squares solve failed".into(),
        })?;
    let mut p = symmetrise(&p);
    // One Newton (Kleinman) refinement step would need a Lyapunov solver; a
    // residual check is enough here, and the sign function is accurate to ~1e-12.
    let mut residual = care_residual(a, b, q, r, &p);
    if residual > settings.max_residual {
        p = refine_care(a, &g, q, &p).unwrap_or(p);
        residual = care_residual(a, b, q, r, &p);
    }
    let k = &rinv * b.transpose() * &p;
    let closed = a - b * &k;
    verify(
        SOLVER,
        context,
        &p,
        &closed,
        Time::Continuous,
        residual,
        settings,
    )?;
    Ok(RiccatiSolution {
        p,
        k,
        residual,
        iterations,
    })
}

/// One Newton step on the CARE: solve the Lyapunov equation
/// `(A − GP)ᵀX + X(A − GP) = −(Q + PGP)` by vectorisation (small n only).
fn refine_care(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let ac = a - g * p;
    let rhs = -(q + p * g * p);
    // vec(AcᵀX + XAc) = (I ⊗ Acᵀ + Acᵀ ⊗ I) vec(X), column-major vec.
    let eye = DMatrix::<f64>::identity(n, n);
    let act = ac.transpose();
    let l = eye.kronecker(&act) + act.kronecker(&eye);
    let v = DMatrix::from_column_slice(n * n, 1, rhs.as_slice());
    let x = l.lu().solve(&v)?;
    Some(symmetrise(&DMatrix::from_column_slice(n, n, x.as_slice())))
}

/// Solve the discrete algebraic Riccati equation by the structured doubling
/// algorithm (Chu, Fan, Lin 2005): `A₀ = A, G₀ = BR⁻¹Bᵀ, H₀ = Q`,
/// `W = I + GₖHₖ`, `Aₖ₊₁ = AₖW⁻¹Aₖ`, `Gₖ₊₁ = Gₖ + AₖW⁻¹GₖAₖᵀ`,
/// `Hₖ₊₁ = Hₖ + AₖᵀHₖW⁻¹Aₖ`; `Hₖ → P` quadratically.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &RiccatiSettings,
    context: &str,
) -> Result<RiccatiSolution, TrackError> {
    const SOLVER: &str = "DARE (structured doubling)";
    let rinv = checked_r_inverse(a, b, q, r, Time::Discrete, SOLVER, context)?;
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * &rinv * b.transpose();
    let mut hk = q.clone();
    let mut iterations = 0;
    let mut change = f64::INFINITY;
    while iterations < settings.max_iter {
        iterations += 1;
        let w = &eye + &gk * &hk;
        let lu = w.lu();
        let singular = || TrackError::Singular {
            solver: SOLVER,
            context: context.to_string(),
            what: "I + G H",
            hint: "the doubling iteration broke down (not stabilisable or not detectable)".into(),
        };
        let wa = lu.solve(&ak).ok_or_else(singular)?; // W⁻¹A
        let wg = lu.solve(&gk).ok_or_else(singular)?; // W⁻¹G
        let h_next = &hk + ak.transpose() * &hk * &wa;
        let g_next = &gk + &ak * wg * ak.transpose();
        let a_next = &ak * &wa;
        change = (&h_next - &hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = symmetrise(&g_next);
        hk = symmetrise(&h_next);
        if !change.is_finite() {
            break;
        }
        if change <= settings.tol {
            break;
        }
    }
    if change.is_nan() || change > settings.tol.max(1e-10) {
        return Err(TrackError::NoConvergence {
            solver: SOLVER,
            context: context.to_string(),
            iterations,
            change,
            hint: "a mode on or outside the unit circle is (nearly) uncontrollable or unobservable in the cost".into(),
        });
    }
    let (p, residual) = refined(a, b, q, r, hk, settings.max_residual);
    let k = dare_gain(a, b, r, &p).ok_or_else(|| TrackError::Singular {
        solver: SOLVER,
        context: context.to_string(),
        what: "R + BᵀPB",
        hint: "R must be positive definite".into(),
    })?;
    let closed = a - b * &k;
    verify(
        SOLVER,
        context,
        &p,
        &closed,
        Time::Discrete,
        residual,
        settings,
    )?;
    Ok(RiccatiSolution {
        p,
        k,
        residual,
        iterations,
    })
}

/// Most Riccati steps [`refined`] takes.
const REFINEMENT_STEPS: usize = 50;

/// The doubling's `p` with its relative residual, or, where that residual
/// is above `max_residual`, `p` refined by Riccati steps (`P ← Q + AᵀPA −
/// AᵀPB (R + BᵀPB)⁻¹ BᵀPA` in Joseph form: a contraction near the solution
/// at the rate of the closed loop's spectral radius squared), keeping the
/// best residual. With a large state weight against the torque weight (a
/// nearly deadbeat design: the paper robot's weights on a 5 N m plan) the
/// doubling's last iterate is off by 1e-7 and a few steps bring it to
/// rounding. Where the doubling's residual is already small it is kept as
/// it is, to the bit.
fn refined(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: DMatrix<f64>,
    max_residual: f64,
) -> (DMatrix<f64>, f64) {
    let mut best = (dare_residual(a, b, q, r, &p), p);
    let mut current = best.1.clone();
    for _ in 0..REFINEMENT_STEPS {
        // A NaN residual is not refined either: P itself is broken.
        let too_large = best.0 > max_residual;
        if !too_large {
            break;
        }
        let Some((next, _)) = riccati_step(a, b, q, r, &current) else {
            break;
        };
        let residual = dare_residual(a, b, q, r, &next);
        if residual < best.0 {
            best = (residual, next.clone());
        }
        current = next;
    }
    (best.1, best.0)
}

/// The discrete LQR gain `K = (R + BᵀPB)⁻¹BᵀPA` for a cost-to-go `P`.
pub fn dare_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let s = r + b.transpose() * p * b;
    s.lu().solve(&(b.transpose() * p * a))
}

/// One backward step of the finite-horizon Riccati recursion: from the
/// cost-to-go `P'` at k+1 to `(Pₖ, Kₖ)`, in Joseph-like symmetric form
/// `P = Q + KᵀRK + (A − BK)ᵀP'(A − BK)` (stays symmetric positive semi-definite).
pub fn riccati_step(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p_next: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let k = dare_gain(a, b, r, p_next)?;
    let acl = a - b * &k;
    let p = q + k.transpose() * r * &k + acl.transpose() * p_next * &acl;
    Some((symmetrise(&p), k))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-finite `A` or `B` is an error, not a hang in nalgebra's
    /// eigenvalue or SVD iteration (neither returns on such a matrix).
    #[test]
    fn the_pbh_test_refuses_non_finite_matrices() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(check_stabilisable(&a, &b, Time::Continuous, "ok").is_ok());
        let mut bad_b = b.clone();
        bad_b[(1, 0)] = f64::NAN;
        let e = check_stabilisable(&a, &bad_b, Time::Continuous, "nan b").unwrap_err();
        assert!(matches!(e, TrackError::Eigenvalues { .. }), "{e}");
        let mut bad_a = a.clone();
        bad_a[(0, 1)] = f64::INFINITY;
        let e = check_stabilisable(&bad_a, &b, Time::Discrete, "inf a").unwrap_err();
        assert!(e.to_string().contains("inf a: the eigenvalues of A"), "{e}");
    }

    fn double_integrator() -> (DMatrix<f64>, DMatrix<f64>) {
        (
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        )
    }

    #[test]
    fn care_double_integrator_matches_closed_form() {
        // For ẍ = u, Q = I, R = 1 the CARE solution is known in closed form:
        // P = [[√3, 1], [1, √3]].
        let (a, b) = double_integrator();
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let s = solve_care(&a, &b, &q, &r, &RiccatiSettings::default(), "test").unwrap();
        let s3 = 3f64.sqrt();
        let expect = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((&s.p - expect).norm() < 1e-10, "{}", s.p);
        assert!(s.residual < 1e-12);
    }

    #[test]
    fn dare_scalar_matches_quadratic_root() {
        // Scalar DARE p = a²p − a²b²p²/(r + b²p) + q has the positive root of
        // b²p² + (r(1 − a²) − qb²)p − qr = 0.
        let (a, b, q, r) = (1.3f64, 0.7f64, 2.0f64, 0.5f64);
        let qa = b * b;
        let qb = r * (1.0 - a * a) - q * b * b;
        let qc = -q * r;
        let p_ref = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let s = solve_dare(
            &m(a),
            &m(b),
            &m(q),
            &m(r),
            &RiccatiSettings::default(),
            "scalar",
        )
        .unwrap();
        assert!((s.p[(0, 0)] - p_ref).abs() < 1e-12 * p_ref);
    }

    #[test]
    fn random_systems_have_small_residuals() {
        // Deterministic pseudo-random systems (LCG) of a few sizes.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for &(n, m) in &[(3usize, 1usize), (5, 2), (7, 3)] {
            let a = DMatrix::from_fn(n, n, |_, _| rnd());
            let b = DMatrix::from_fn(n, m, |_, _| rnd());
            let l = DMatrix::from_fn(n, n, |_, _| rnd());
            let q = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
            let r = DMatrix::identity(m, m);
            let c = solve_care(&a, &b, &q, &r, &RiccatiSettings::default(), "random").unwrap();
            assert!(care_residual(&a, &b, &q, &r, &c.p) < 1e-10);
            let ad = &a * 0.6;
            let d = solve_dare(&ad, &b, &q, &r, &RiccatiSettings::default(), "random").unwrap();
            assert!(dare_residual(&ad, &b, &q, &r, &d.p) < 1e-10);
            // The finite-horizon recursion converges to the DARE solution.
            let mut p = q.clone();
            for _ in 0..500 {
                p = riccati_step(&ad, &b, &q, &r, &p).unwrap().0;
            }
            assert!((&p - &d.p).norm() < 1e-8 * d.p.norm());
        }
    }

    #[test]
    fn uncontrollable_unstable_mode_is_reported() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let e = solve_care(&a, &b, &q, &r, &RiccatiSettings::default(), "toy").unwrap_err();
        assert!(matches!(e, TrackError::NotStabilisable { .. }), "{e}");
        // Discrete: a marginal uncontrollable mode (λ = 1) cannot be stabilised.
        let ad = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]);
        let e = solve_dare(&ad, &b, &q, &r, &RiccatiSettings::default(), "toy").unwrap_err();
        assert!(e.to_string().contains("not stabilisable"), "{e}");
    }

    #[test]
    fn too_few_iterations_is_a_convergence_error() {
        let (a, b) = double_integrator();
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let s = RiccatiSettings {
            max_iter: 2,
            ..RiccatiSettings::default()
        };
        let e = solve_care(&a, &b, &q, &r, &s, "test").unwrap_err();
        assert!(
            matches!(e, TrackError::NoConvergence { iterations: 2, .. }),
            "{e}"
        );
        let ad = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        let e = solve_dare(&ad, &b, &q, &r, &s, "test").unwrap_err();
        assert!(matches!(e, TrackError::NoConvergence { .. }), "{e}");
    }

    #[test]
    fn undetectable_marginal_mode_is_an_error_not_a_wrong_answer() {
        // ẋ1 = 0 (uncontrollable is excluded: make it controllable but unweighted
        // and marginal): the Hamiltonian has eigenvalues at 0.
        let a = DMatrix::from_row_slice(1, 1, &[0.0]);
        let b = DMatrix::from_row_slice(1, 1, &[1.0]);
        let q = DMatrix::zeros(1, 1);
        let r = DMatrix::identity(1, 1);
        assert!(solve_care(&a, &b, &q, &r, &RiccatiSettings::default(), "marginal").is_err());
    }
}
