//! The parts agree under the rolling kinematics (docs/MODEL.md, "Which parts
//! agree"): the variational model's explicit step, linearised at upright rest
//! by finite differences, is the continuous linear model (21) to O(h); its
//! continuous limit away from rest is the section 6.1 equations without
//! their two curvature terms. Under the paper's kinematics neither holds.

use nalgebra::DMatrix;
use wip_model::state::*;
use wip_model::{Kinematics, Model, Params};
use wip_track::linear::{
    paper_linear_model, section61_accelerations, LALPHA, LD, LDALPHA, LDD, LDTHETA, LTHETA,
};

/// A robot unlike the default one (so that no coincidence hides a wrong term),
/// and the default one.
fn robots() -> [Params; 2] {
    [
        Params::default(),
        Params {
            rw: 0.08,
            dw: 0.15,
            mw: 0.6,
            mb: 4.0,
            b: 0.25,
            i_wyy: 1.9e-3,
            i_wzz: 1.0e-3,
            i_bxx: 0.12,
            i_byy: 0.1,
            i_bzz: 0.03,
            ..Params::default()
        },
    ]
}

/// The variational state at heading 0 of a linear state `(d, α, θ, ḋ, α̇, θ̇)`.
fn to_variational(p: &Params, e: &[f64; 6]) -> State {
    let [l, r] = p.wheel_rates(e[LDD], e[LDTHETA]);
    let mut x = [0.0; NX];
    x[X] = e[LD];
    x[THETA] = e[LTHETA];
    x[ALPHA] = e[LALPHA];
    x[VALPHA] = e[LDALPHA];
    x[VPHI1] = l;
    x[VPHI2] = r;
    x
}

/// The linear state of a variational one near heading 0 (to first order).
fn to_linear(p: &Params, x: &State) -> [f64; 6] {
    let (v, omega) = p.body_velocity(x[VPHI1], x[VPHI2]);
    let mut e = [0.0; 6];
    e[LD] = x[X];
    e[LALPHA] = x[ALPHA];
    e[LTHETA] = x[THETA];
    e[LDD] = v;
    e[LDALPHA] = x[VALPHA];
    e[LDTHETA] = omega;
    e
}

/// `((T F(P e, u) − e)/h` linearised by central differences at rest: the
/// explicit step's `(A_h, B_h)` on the linear state, which tend to (21)'s
/// `(A, B)` as `h → 0` if the models agree.
fn linearised_step(model: &Model, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let p = *model.params();
    let step = |e: &[f64; 6], u: &[f64; 2]| -> [f64; 6] {
        let next = model.explicit_step(h, &to_variational(&p, e), u).unwrap();
        let l = to_linear(&p, &next);
        std::array::from_fn(|i| (l[i] - e[i]) / h)
    };
    let eps = 1e-7;
    let mut a = DMatrix::zeros(6, 6);
    let mut b = DMatrix::zeros(6, 2);
    for j in 0..6 {
        let (mut ep, mut em) = ([0.0; 6], [0.0; 6]);
        ep[j] = eps;
        em[j] = -eps;
        let (fp, fm) = (step(&ep, &[0.0; 2]), step(&em, &[0.0; 2]));
        for i in 0..6 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * eps);
        }
    }
    for j in 0..2 {
        let (mut up, mut um) = ([0.0; 2], [0.0; 2]);
        up[j] = eps;
        um[j] = -eps;
        let (fp, fm) = (step(&[0.0; 6], &up), step(&[0.0; 6], &um));
        for i in 0..6 {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * eps);
        }
    }
    (a, b)
}

/// Largest difference of `[A_h B_h]` from (21)'s `[A B]`, relative to (21)'s largest entry.
fn distance_from_21(p: &Params, h: f64) -> f64 {
    let lin = paper_linear_model(p, 0.0);
    let (a, b) = linearised_step(&Model::new(*p).unwrap(), h);
    let scale = lin.a.amax().max(lin.b.amax());
    (a - &lin.a).amax().max((b - &lin.b).amax()) / scale
}

#[test]
fn rolling_explicit_step_linearised_at_rest_is_the_linear_model_to_first_order_in_h() {
    for robot in robots() {
        let p = Params {
            kinematics: Kinematics::Rolling,
            ..robot
        };
        let (h1, h2) = (1e-3, 5e-4);
        let (e1, e2) = (distance_from_21(&p, h1), distance_from_21(&p, h2));
        eprintln!(
            "rolling, rw = {}: relative distance from (21) {e1:.3e} at h = {h1}, {e2:.3e} at h = {h2} (ratio {:.3})",
            p.rw,
            e1 / e2
        );
        // O(h): halving the step halves the distance, and it is small.
        assert!(e1 < 0.05, "{e1}");
        assert!((e1 / e2 - 2.0).abs() < 0.05, "ratio {}", e1 / e2);
        // The paper's kinematics does not tend to (21): twice the speed, no
        // reaction of the motors on the body.
        let paper = Params {
            kinematics: Kinematics::Paper,
            ..robot
        };
        let (q1, q2) = (distance_from_21(&paper, h1), distance_from_21(&paper, h2));
        eprintln!(
            "paper, rw = {}: {q1:.3e} at h = {h1}, {q2:.3e} at h = {h2}",
            p.rw
        );
        assert!(q1 > 0.1 && q2 > 0.1, "{q1} {q2}");
    }
}

#[test]
fn rolling_continuous_limit_is_section_6_1_without_its_curvature_terms() {
    // Away from rest: (v' − v)/h of a tiny step against the section 6.1
    // accelerations, which add −mb b θ̇² sin α (forward) and mb b ḋ θ̇ sin α
    // (heading) to the left-hand sides; the variational model has neither.
    for robot in robots() {
        let p = Params {
            kinematics: Kinematics::Rolling,
            ..robot
        };
        let model = Model::new(p).unwrap();
        let h = 1e-7;
        for (alpha, dd, da, dth, u) in [
            (0.2, 0.8, -1.5, 1.2, [0.01, -0.02]),
            (-0.35, -0.4, 2.0, -2.5, [0.03, 0.05]),
        ] {
            let e = [0.0, alpha, 0.0, dd, da, dth];
            let x = to_variational(&p, &e);
            let fwd = to_linear(&p, &model.explicit_step(h, &x, &u).unwrap());
            let var = [
                (fwd[LDD] - dd) / h,
                (fwd[LDALPHA] - da) / h,
                (fwd[LDTHETA] - dth) / h,
            ];
            let full = section61_accelerations(&p, 0.0, &e, &u);
            // The curvature terms' accelerations, through (21)'s mass matrices.
            let (m11, m12, m22) = (
                p.mb + 2.0 * p.mw + 2.0 * p.i_wyy / (p.rw * p.rw),
                p.mb * p.b * alpha.cos(),
                p.mb * p.b * p.b + p.i_byy,
            );
            let k = p.i_bzz - p.i_bxx - p.mb * p.b * p.b;
            let m33 = p.i_bzz
                + 2.0 * p.i_wzz
                + 2.0 * p.mw * p.dw * p.dw
                + 2.0 * p.i_wyy * p.dw * p.dw / (p.rw * p.rw)
                - k * alpha.sin().powi(2);
            let f1 = p.mb * p.b * dth * dth * alpha.sin();
            let det = m11 * m22 - m12 * m12;
            let curvature = [
                m22 * f1 / det,
                -m12 * f1 / det,
                -p.mb * p.b * dd * dth * alpha.sin() / m33,
            ];
            for i in 0..3 {
                let want = full[i] - curvature[i];
                let scale = full.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
                assert!(
                    (var[i] - want).abs() < 1e-5 * scale,
                    "rw = {}: acceleration {i}: variational {} vs 6.1 without curvature {want} (6.1: {})",
                    p.rw,
                    var[i],
                    full[i]
                );
                // The curvature terms are not negligible here (the check can fail).
                assert!(curvature.iter().any(|c| c.abs() > 1e-3 * scale));
            }
        }
    }
}

#[test]
fn the_papers_gain_holds_the_rolling_model_where_it_holds_the_linear_one() {
    // Sampled at h, the paper's LQR gain on (21) has the spectral radius
    // ρ_lin; closed around the variational model linearised at rest (its own
    // kinematics for the measured rates) it has ρ_var. Rolling: the same, so
    // stable below h ≈ 3.2e-4 s like (21). The paper's kinematics: above 1 at
    // every h (no motor reaction on the body).
    use wip_track::lqr::{design_paper_lqr, paper_gain_on_variational, sampled_stability};
    for h in [3e-4, 1e-4, 3e-5] {
        let rho = |k: Kinematics| {
            let p = Params {
                kinematics: k,
                ..Params::default()
            };
            let d = design_paper_lqr(&p, 0.0).unwrap();
            let lin = sampled_stability(&d.model, &d.k, h).spectral_radius;
            let var = paper_gain_on_variational(&Model::new(p).unwrap(), &d.k, h).unwrap();
            (lin, var)
        };
        let (lin, rolling) = rho(Kinematics::Rolling);
        let (_, paper) = rho(Kinematics::Paper);
        eprintln!("h = {h}: (21) {lin:.6}, rolling {rolling:.6}, paper {paper:.6}");
        assert!(lin < 1.0 && rolling < 1.0 && (rolling - lin).abs() < 1e-5 * lin);
        assert!(paper > 1.0 + 100.0 * h, "{paper}");
    }
}
