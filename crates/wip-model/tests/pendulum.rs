//! The pendulum study of the paper's section 3: its qualitative claims,
//! asserted with figures measured on this code (and, for FEM and RK4,
//! reproduced by an independent Python transcription of (8)/(9) during
//! development), plus independent checks: forward Euler written as a
//! (q, q̇) scheme, the discrete Euler–Lagrange residuals, the small-amplitude
//! period, the constraint wobble of (10) against its closed form, and
//! convergence orders.
//!
//! Energy scale for the bounds below: `m g L = 9.81 J` (the kinetic energy at
//! the bottom of the swing from the horizontal).

use wip_model::pendulum::{discrete_energy, simulate, Method, PendulumParams, PendulumRun};

fn paper() -> PendulumParams {
    PendulumParams::default()
}

fn run(method: Method, h: f64, t: f64) -> PendulumRun {
    simulate(method, h, t, &paper()).expect("valid inputs")
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// (9) is forward Euler on (q, q̇): `q_{k+1} = q_k + h v_k`, `v_{k+1} = v_k + h a(q_k, v_k)`,
/// written here independently from the acceleration of (8). Started at rest from q0, its
/// q_{k+1} equals (9)'s q_k started from the history (q_{−1}, q_0) = (q0, q0).
#[test]
fn fem_formula_is_forward_euler_on_position_and_velocity() {
    let (p, h) = (paper(), 1e-3);
    let r = run(Method::Fem, h, 2.0);
    let (mut q, mut v) = (p.q0(), [0.0f64; 2]);
    let mut fe = vec![q];
    for _ in 0..r.q.len() {
        let v2 = v[0] * v[0] + v[1] * v[1];
        // q̈ = −|q̇|² q / L² − g (I − q qᵀ / L²) e2
        let a = [
            -v2 * q[0] + p.g * q[0] * q[1],
            -v2 * q[1] - p.g * (1.0 - q[1] * q[1]),
        ];
        q = [q[0] + h * v[0], q[1] + h * v[1]];
        v = [v[0] + h * a[0], v[1] + h * a[1]];
        fe.push(q);
    }
    let worst = (0..r.q.len())
        .map(|k| dist(r.q[k], fe[k + 1]))
        .fold(0.0, f64::max);
    // Same arithmetic up to reordering: rounding level, amplified a little over 2000 steps.
    assert!(worst < 1e-10, "forward Euler and (9) differ by {worst:e}");
}

/// Paper, fig. 3: FEM at h = 0.001 s cannot handle 10 s. Measured: the energy
/// swings between +0.36 J and −4.9 J (max |ΔE| = 4.90 J, half of mgL) and |q|
/// strays from L by up to 0.066 m (6.6 %) — the same figures as an independent
/// Python transcription. It does not blow up within 10 s at this step.
#[test]
fn fem_loses_energy_and_structure_within_10_s_at_h_1e_3() {
    let r = run(Method::Fem, 1e-3, 10.0);
    let s = &r.summary;
    assert!(!s.diverged);
    assert!(s.max_abs_energy_error > 1.0, "{}", s.max_abs_energy_error);
    assert!(s.max_constraint_error > 0.01, "{}", s.max_constraint_error);
    // Far worse than the VI at the same step (next tests): not a plotting artefact.
    let vi = run(Method::Vi, 1e-3, 10.0);
    assert!(vi.summary.max_abs_energy_error < 1e-9 * s.max_abs_energy_error);
}

/// The paper's central claim (fig. 5): the VI's energy stays at rounding level
/// over 2000 s at h = 0.01 s. It holds, and exactly so: (10)'s second row is
/// `q_{k+1}ᵀq_k = L²`, which makes the discrete energy an exact invariant
/// (`E_{k+1} − E_k = (mμ_k/2h²) q_kᵀ(q_{k+1} − q_{k−1}) = 0`, see the module
/// docs). Measured: max |ΔE| = 7.1e-12 J over 200,000 steps (rounding growing
/// like a random walk), so 1e-10 leaves a factor 14.
#[test]
fn vi_energy_stays_at_rounding_level_over_2000_s() {
    let r = run(Method::Vi, 0.01, 2000.0);
    let s = &r.summary;
    assert_eq!(s.steps, 200_000);
    assert!(!s.diverged);
    assert!(
        s.max_abs_energy_error <= 1e-10,
        "{:e}",
        s.max_abs_energy_error
    );
    // The price: |q| is kept only to O(h²) (next test), bounded, no drift.
    assert!(
        s.max_constraint_error < 1e-3,
        "{:e}",
        s.max_constraint_error
    );
}

/// (10) keeps `|q| = L` only approximately: `|q_{k+1}| |q_k| = sqrt(L⁴ + c_k²)`
/// with `c_k ≈ L² Δθ`. The norm alternates about L with half-width ≈ c²/(4L³);
/// at the bottom of the swing `Δθ = h sqrt(2g/L)`, so the worst error is
/// `g h² / (2L)`: 4.905e-4 m at h = 0.01 and 4.905e-6 m at h = 0.001
/// (measured 4.906e-4 and 4.905e-6).
#[test]
fn vi_constraint_error_matches_its_closed_form() {
    let p = paper();
    for h in [0.01, 0.001] {
        let s = run(Method::Vi, h, 10.0).summary;
        let predicted = p.g * h * h / (2.0 * p.l);
        let rel = (s.max_constraint_error - predicted).abs() / predicted;
        assert!(
            rel < 0.01,
            "h = {h}: {:e} vs {predicted:e}",
            s.max_constraint_error
        );
    }
}

/// Both discrete VIs satisfy their discrete Euler–Lagrange equations
/// `q_{k+1} − 2q_k + q_{k−1} + h² g e2 ∥ q_k` (checked as a vanishing cross
/// product), (10) with `q_{k+1}ᵀq_k = L²` and the Lie variant with `|q_{k+1}| = L`.
#[test]
fn discrete_euler_lagrange_residuals_vanish() {
    let (p, h) = (paper(), 0.01);
    for m in [Method::Vi, Method::Lie] {
        let r = run(m, h, 5.0);
        let mut worst_del = 0.0f64;
        let mut worst_con = 0.0f64;
        for k in 1..r.q.len() - 1 {
            let (a, b, c) = (r.q[k - 1], r.q[k], r.q[k + 1]);
            let f = [
                c[0] - 2.0 * b[0] + a[0],
                c[1] - 2.0 * b[1] + a[1] + h * h * p.g,
            ];
            worst_del = worst_del.max((f[0] * b[1] - f[1] * b[0]).abs());
            let con = match m {
                Method::Vi => c[0] * b[0] + c[1] * b[1] - p.l * p.l,
                _ => c[0].hypot(c[1]) - p.l,
            };
            worst_con = worst_con.max(con.abs());
        }
        // Terms are O(h² g) = 1e-3; rounding of O(1) numbers is 1e-16.
        assert!(worst_del < 1e-14, "{m}: DEL residual {worst_del:e}");
        assert!(worst_con < 1e-14, "{m}: constraint residual {worst_con:e}");
    }
}

/// The go-beyond: the Lie-group variant keeps `|q| = L` to rounding
/// (measured 2.4e-14 m after 200,000 steps). Its discrete energy is not exact
/// but bounded and O(h²): measured max |ΔE| = 7.224e-3 J at h = 0.01 over
/// both 10 s and 2000 s (no drift), and 7.218e-5 J at h = 0.001.
#[test]
fn lie_variant_keeps_the_constraint_to_rounding_with_bounded_energy_error() {
    let long = run(Method::Lie, 0.01, 2000.0).summary;
    assert!(!long.diverged);
    assert!(
        long.max_constraint_error <= 1e-12,
        "{:e}",
        long.max_constraint_error
    );
    let short = run(Method::Lie, 0.01, 10.0).summary;
    // No secular growth: 200 times longer, the same worst error (to 5 %).
    assert!(long.max_abs_energy_error <= 1.05 * short.max_abs_energy_error);
    let fine = run(Method::Lie, 0.001, 10.0).summary;
    let ratio = short.max_abs_energy_error / fine.max_abs_energy_error;
    // Second order: a tenth of the step, a hundredth of the error.
    assert!((90.0..110.0).contains(&ratio), "ratio {ratio}");
}

/// RK4 over 100 s at h = 0.01 s (paper fig. 4). What it really does with (8)
/// as printed: for the first ~30 s the energy error is small and negative
/// (max |ΔE| 3.9e-4 J over 10 s), then it turns positive and grows (max |ΔE|
/// 1.0e-3 J over 30 s, 4.1e-2 J over 60 s, 0.34 J over 80 s: roughly tenfold
/// every 15 s, not a linear drift); once E > 0 the bob rises above the
/// horizontal at its turning points, where the embedding (8) is unstable
/// off the circle (for e = |q|² − L², ë = −(2e/L²)(|q̇|² − g q_y), which has
/// growing solutions where g q_y > |q̇|²). The run leaves |q| ≤ 10 L at
/// t = 91.78 s (an independent Python RK4 of (8) gives the same instant).
/// So the paper's "RK4 keeps the phase portrait for 100 s" does not hold
/// for this start; RK4 does not merely drift, it eventually blows up.
#[test]
fn rk4_over_100_s_drifts_then_blows_up() {
    let r = run(Method::Rk4, 0.01, 100.0);
    let s = &r.summary;
    assert!(s.diverged);
    let at = s.diverged_at.unwrap();
    assert!((85.0..95.0).contains(&at), "diverged at {at}");
    let e_ref = s.energy_reference;
    let max_err_until = |t_max: f64| {
        r.t.iter()
            .zip(&r.energy)
            .filter(|(t, _)| **t <= t_max)
            .map(|(_, e)| (e - e_ref).abs())
            .fold(0.0, f64::max)
    };
    let (e10, e80) = (max_err_until(10.0), max_err_until(80.0));
    assert!(e10 < 1e-3, "{e10:e}");
    assert!(e80 > 100.0 * e10, "{e80:e} vs {e10:e}");
}

/// The blow-up is a property of the E = 0 orbit, whose turning points lie on
/// the unstable boundary g q_y = |q̇|²: started lower (θ0 = −45°), RK4 at
/// h = 0.01 s stays bounded over 2000 s and its energy error only drifts slowly.
/// Measured: max |ΔE| = 5.0e-5 J, fitted drift +2.5e-8 J/s, max | |q| − L | = 1.3e-7 m
/// (the VI: 4.5e-12 J; the Lie variant: 1.6e-3 J with |q| exact to 4e-14).
/// For the paper's start, a finer RK4 step only postpones the blow-up:
/// h = 0.001 s survives 100 s (max |ΔE| = 4.1e-6 J) but leaves at t = 921.8 s.
#[test]
fn rk4_from_a_lower_start_only_drifts() {
    let p = PendulumParams {
        theta0: -std::f64::consts::FRAC_PI_4,
        ..paper()
    };
    let s = simulate(Method::Rk4, 0.01, 2000.0, &p).unwrap().summary;
    assert!(!s.diverged);
    assert!(
        s.max_abs_energy_error < 1e-2,
        "{:e}",
        s.max_abs_energy_error
    );
    assert!(
        s.max_constraint_error < 1e-3,
        "{:e}",
        s.max_constraint_error
    );
}

/// All methods over 10 s for h ∈ {1, 0.1, 0.01, 0.001} (paper figs. 6–7).
/// Measured:
///
/// | h     | FEM               | RK4                | VI max|ΔE| | Lie              |
/// |-------|-------------------|--------------------|------------|------------------|
/// | 1     | diverges at 2 s   | diverges at 1 s    | 2e-14      | no real step at 1 s |
/// | 0.1   | diverges at 1 s   | diverges at 8.2 s  | 2e-14      | ΔE 0.79 J        |
/// | 0.01  | diverges at 5.4 s | ΔE 3.9e-4 J        | 3.5e-13    | ΔE 7.2e-3 J      |
/// | 0.001 | ΔE 4.9 J          | ΔE 6.1e-8 J        | 2.2e-11    | ΔE 7.2e-5 J      |
///
/// The VI conserves its energy at every step size, even h = 1 s where its
/// constraint error (8.9 m) shows the motion itself is meaningless.
#[test]
fn all_methods_over_10_s_for_four_step_sizes() {
    for h in [1.0, 0.1, 0.01, 0.001] {
        let fem = run(Method::Fem, h, 10.0).summary;
        let rk4 = run(Method::Rk4, h, 10.0).summary;
        let vi = run(Method::Vi, h, 10.0).summary;
        let lie = run(Method::Lie, h, 10.0).summary;
        assert_eq!(fem.diverged, h >= 0.01, "FEM at h = {h}");
        assert_eq!(rk4.diverged, h >= 0.1, "RK4 at h = {h}");
        assert!(
            !vi.diverged && vi.max_abs_energy_error <= 1e-10,
            "VI at h = {h}"
        );
        assert_eq!(lie.diverged, h >= 1.0, "Lie at h = {h}");
        if lie.diverged {
            // sin Δθ_0 = −h² g / L = −9.81 at h = 1: no rotation does it.
            assert!(lie
                .divergence_reason
                .unwrap()
                .contains("no real angle increment"));
        } else {
            assert!(lie.max_constraint_error <= 1e-13);
        }
        if !rk4.diverged {
            // The VI beats RK4's energy by orders of magnitude at any usable step.
            assert!(vi.max_abs_energy_error < 1e-3 * rk4.max_abs_energy_error);
        }
    }
}

/// Period from upward zero crossings of x (linear interpolation), averaged.
fn measured_period(r: &PendulumRun) -> f64 {
    let mut crossings = Vec::new();
    for k in 1..r.q.len() {
        let (x0, x1) = (r.q[k - 1][0], r.q[k][0]);
        if x0 < 0.0 && x1 >= 0.0 {
            let s = x0 / (x0 - x1);
            crossings.push(r.t[k - 1] + s * (r.t[k] - r.t[k - 1]));
        }
    }
    assert!(crossings.len() >= 3, "too few crossings");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

/// Independent check: a small swing about the bottom (ε = 0.01 rad) has the
/// period 2π sqrt(L/g) (1 + ε²/16 + …) = 2.006079 s (the amplitude correction is 6e-6).
/// At h = 1e-3, RK4's period error is O(h⁴) (measured 5e-11). The two VIs are, at small
/// amplitude, the Störmer–Verlet recursion `Δ²θ = −h² ω² δθ`, whose discrete frequency
/// satisfies `2 sin(ω̃h/2) = ωh`: the period is short by `(ωh)²/24` = 4.09e-7
/// (measured −4.09e-7 for both). Forward Euler's period is off by 4e-6.
#[test]
fn small_amplitude_period() {
    let eps = 0.01;
    let p = PendulumParams {
        theta0: -std::f64::consts::FRAC_PI_2 + eps,
        ..paper()
    };
    let h = 1e-3;
    let exact = p.small_amplitude_period() * (1.0 + eps * eps / 16.0);
    let omega_h = (p.g / p.l).sqrt() * h;
    for (m, expected, tol) in [
        (Method::Rk4, 0.0, 1e-9),
        (Method::Vi, -omega_h * omega_h / 24.0, 2e-8),
        (Method::Lie, -omega_h * omega_h / 24.0, 2e-8),
        (Method::Fem, 0.0, 1e-5),
    ] {
        let r = simulate(m, h, 20.0, &p).unwrap();
        let period = measured_period(&r);
        let rel = period / exact - 1.0;
        assert!(
            (rel - expected).abs() < tol,
            "{m}: period {period} vs {exact} (rel {rel:e}, expected {expected:e})"
        );
    }
}

/// Independent check: RK4's error at t = 1 s shrinks 16-fold per halving of h
/// (order 4), measured by the differences of three runs.
#[test]
fn rk4_converges_at_order_4() {
    let at1 = |h: f64| *run(Method::Rk4, h, 1.0).q.last().unwrap();
    let (a, b, c) = (at1(0.01), at1(0.005), at1(0.0025));
    let order = (dist(a, b) / dist(b, c)).log2();
    assert!((3.8..4.2).contains(&order), "order {order}");
}

/// Independent check: the VI is second order. Its at-rest start `q_{−1} = q0`
/// (which makes the discrete energy start at exactly 0) releases the bob half a
/// step early, so its q_k approximates q(t_k + h/2); against a fine RK4
/// reference at those times the error falls fourfold per halving of h.
#[test]
fn vi_converges_at_order_2_with_half_step_shift() {
    let err = |h: f64| {
        let t = 1.0;
        let vi = *run(Method::Vi, h, t).q.last().unwrap();
        let fine = h / 50.0;
        let reference = *run(Method::Rk4, fine, t + h / 2.0).q.last().unwrap();
        dist(vi, reference)
    };
    let (a, b, c) = (err(0.01), err(0.005), err(0.0025));
    for (e1, e2) in [(a, b), (b, c)] {
        let order = (e1 / e2).log2();
        assert!(
            (1.8..2.2).contains(&order),
            "order {order} ({e1:e} -> {e2:e})"
        );
    }
}

/// The energy of the start is exactly the reference (0 J for the paper's start),
/// and the recorded series have one sample per step plus the initial one.
#[test]
fn start_and_bookkeeping() {
    let p = paper();
    for m in [Method::Fem, Method::Rk4, Method::Vi, Method::Lie] {
        let r = run(m, 0.01, 0.1);
        assert_eq!(r.t.len(), 11);
        assert_eq!(r.q.len(), 11);
        assert_eq!(r.energy[0], 0.0);
        assert_eq!(r.summary.energy_reference, 0.0);
        assert!((r.t[10] - 0.1).abs() < 1e-15);
    }
    assert_eq!(discrete_energy(&p, 0.1, p.q0(), p.q0()), 0.0);
}
