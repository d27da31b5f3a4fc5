//! The single-step API: explicit step vs implicit residual, group update vs
//! the SE(2) matrix exponential, Jacobians vs finite differences, energy,
//! parameters and errors.

// Index loops mirror the maths (rows i, columns j) more clearly than iterators.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::Matrix3;
use wip_model::{state::*, Model, ModelError, Params, StepError};

fn model() -> Model {
    Model::new(Params::default()).unwrap()
}

/// The default robot's model under each kinematics: the tests that hold
/// for one hold for both.
fn models() -> [Model; 2] {
    both(Params::default()).map(|p| Model::new(p).unwrap())
}

/// The implicit residual (15) written from MODEL.md independently, with the
/// scale of each row (sum of the magnitudes of its terms) for relative errors.
fn reference_residual(
    p: &Params,
    h: f64,
    x: &State,
    u: &Control,
    xn: &State,
) -> ([f64; 9], [f64; 9]) {
    let (cf, cy) = gains_ref(p);
    let (uu, w) = (
        h * cf * (x[VPHI1] + x[VPHI2]),
        -h * cy * (x[VPHI1] - x[VPHI2]),
    );
    // Closed form without the crate's series: fine away from w = 0 for this reference.
    let (s, c) = if w.abs() > 1e-6 {
        (w.sin() / w, (1.0 - w.cos()) / w)
    } else {
        (1.0, w / 2.0)
    };
    let th = x[THETA];
    let gx = x[X] + uu * (th.cos() * s - th.sin() * c);
    let gy = x[Y] + uu * (th.sin() * s + th.cos() * c);
    let v = [x[VALPHA], x[VPHI1], x[VPHI2]];
    let vn = [xn[VALPHA], xn[VPHI1], xn[VPHI2]];
    let m1 = mv(&mass_ref(p, xn[ALPHA]), vn);
    let m0 = mv(&mass_ref(p, x[ALPHA]), v);
    let c1 = coriolis_ref(p, xn[ALPHA], vn);
    let q = forces_ref(p, *u);
    let r = [
        xn[X] - gx,
        xn[Y] - gy,
        xn[THETA] - (th + w),
        xn[ALPHA] - x[ALPHA] - h * v[0],
        xn[PHI1] - x[PHI1] - h * v[1],
        xn[PHI2] - x[PHI2] - h * v[2],
        m1[0] - h * c1 - m0[0] - h * q[0],
        m1[1] - m0[1] - h * q[1],
        m1[2] - m0[2] - h * q[2],
    ];
    let sc = [
        xn[X].abs().max(x[X].abs()).max(uu.abs()).max(1.0),
        xn[Y].abs().max(x[Y].abs()).max(uu.abs()).max(1.0),
        xn[THETA].abs().max(th.abs()).max(1.0),
        xn[ALPHA]
            .abs()
            .max(x[ALPHA].abs())
            .max(h * v[0].abs())
            .max(1e-3),
        xn[PHI1].abs().max(x[PHI1].abs()).max(1.0),
        xn[PHI2].abs().max(x[PHI2].abs()).max(1.0),
        m1[0].abs() + (h * c1).abs() + m0[0].abs() + (h * q[0]).abs(),
        m1[1].abs() + m0[1].abs() + (h * u[0]).abs(),
        m1[2].abs() + m0[2].abs() + (h * u[1]).abs(),
    ];
    (r, sc)
}

#[test]
fn explicit_step_solves_implicit_model_at_10000_random_points() {
    for m in models() {
        explicit_step_solves_implicit_model(&m);
    }
}

fn explicit_step_solves_implicit_model(m: &Model) {
    let p = *m.params();
    let mut r = rng(1);
    // Draw until 10,000 admissible points (a real root exists); at |v| ~ 50 rad/s
    // and h ~ 0.1 s about a fifth of the box has none (reported below).
    let (mut ok, mut failed, mut worst, mut worst_ref) = (0, 0, 0.0_f64, 0.0_f64);
    while ok < 10_000 && ok + failed < 20_000 {
        let x = random_state(&mut r);
        let u = random_control(&mut r);
        let h = r.gen_range(0.001..0.1);
        let xn = match m.explicit_step(h, &x, &u) {
            Ok(xn) => xn,
            Err(StepError::NoRealRoot { .. }) => {
                failed += 1;
                continue;
            }
            Err(e) => panic!("unexpected error {e}"),
        };
        ok += 1;
        let (rr, sc) = reference_residual(&p, h, &x, &u, &xn);
        let own = m.implicit_residual(h, &x, &u, &xn);
        for i in 0..9 {
            worst = worst.max(own[i].abs() / sc[i]);
            worst_ref = worst_ref.max(rr[i].abs() / sc[i]);
        }
    }
    eprintln!(
        "{}: {ok} steps, {failed} without real root, worst relative residual {worst:e} (reference {worst_ref:e})",
        p.kinematics
    );
    assert_eq!(
        ok,
        10_000,
        "only {ok} admissible points among {} draws",
        ok + failed
    );
    assert!(
        worst <= 1e-12,
        "implicit residual of the explicit step {worst:e} > 1e-12"
    );
    assert!(
        worst_ref <= 1e-12,
        "independent residual of the explicit step {worst_ref:e} > 1e-12"
    );
}

use rand::Rng;

/// SE(2) element as a homogeneous matrix.
fn se2(x: f64, y: f64, th: f64) -> Matrix3<f64> {
    Matrix3::new(th.cos(), -th.sin(), x, th.sin(), th.cos(), y, 0.0, 0.0, 1.0)
}

#[test]
fn group_update_equals_matrix_exponential_of_twist() {
    for m in models() {
        group_update_is_the_exponential(&m);
    }
}

fn group_update_is_the_exponential(m: &Model) {
    let p = *m.params();
    let (cf, cy) = gains_ref(&p);
    let mut r = rng(2);
    for _ in 0..500 {
        let x = random_state(&mut r);
        let h = r.gen_range(0.001..0.1);
        let Ok(xn) = m.explicit_step(h, &x, &[0.0, 0.0]) else {
            continue;
        };
        let uu = h * cf * (x[VPHI1] + x[VPHI2]);
        let w = -h * cy * (x[VPHI1] - x[VPHI2]);
        // Twist (u, 0, w): forward displacement u, heading increment w.
        let twist = Matrix3::new(0.0, -w, uu, w, 0.0, 0.0, 0.0, 0.0, 0.0);
        let g1 = se2(x[X], x[Y], x[THETA]) * twist.exp();
        assert!(
            (g1[(0, 2)] - xn[X]).abs() < 1e-12,
            "x: {} vs {}",
            g1[(0, 2)],
            xn[X]
        );
        assert!(
            (g1[(1, 2)] - xn[Y]).abs() < 1e-12,
            "y: {} vs {}",
            g1[(1, 2)],
            xn[Y]
        );
        // Heading continuous: θ' = θ + w, and its cos/sin match the exponential's rotation.
        assert!((xn[THETA] - (x[THETA] + w)).abs() < 1e-14);
        assert!((xn[THETA].cos() - g1[(0, 0)]).abs() < 1e-12);
        assert!((xn[THETA].sin() - g1[(1, 0)]).abs() < 1e-12);
    }
}

#[test]
fn heading_is_not_wrapped() {
    for m in models() {
        let mut x = [0.0; NX];
        x[THETA] = 3.1;
        x[VPHI1] = -40.0;
        x[VPHI2] = 40.0; // turning left: θ grows past π
        let xn = m.explicit_step(0.05, &x, &[0.0, 0.0]).unwrap();
        assert!(
            xn[THETA] > std::f64::consts::PI,
            "{}: θ' = {} was wrapped",
            m.kinematics(),
            xn[THETA]
        );
    }
}

#[test]
fn group_update_is_smooth_at_zero_heading_increment() {
    for m in models() {
        group_update_is_smooth(&m);
    }
}

fn group_update_is_smooth(m: &Model) {
    let p = *m.params();
    let (cf, cy) = gains_ref(&p);
    let h = 0.05;
    let base = |dv: f64| {
        let mut x = [0.0; NX];
        x[THETA] = 0.7;
        x[VPHI1] = 10.0 + dv;
        x[VPHI2] = 10.0 - dv;
        m.explicit_step(h, &x, &[0.0, 0.0]).unwrap()
    };
    // w = −h c_y (vφ1 − vφ2) = −h c_y 2 dv.
    let dv_for = |w: f64| -w / (2.0 * h * cy);
    let x0 = base(0.0);
    let uu = h * cf * 20.0;
    // Straight line at w = 0.
    assert!((x0[X] - uu * 0.7_f64.cos()).abs() < 1e-15);
    assert!((x0[Y] - uu * 0.7_f64.sin()).abs() < 1e-15);
    for &w in &[1e-9, -1e-9, 1e-5, 0.099_999_999, 0.100_000_001, 0.3] {
        let xw = base(dv_for(w));
        // Independent series of S, C to high order (exact to rounding for |w| ≤ 0.3).
        let s_ref: f64 = (0..15)
            .map(|n| (-1f64).powi(n) * w.powi(2 * n) / fact(2 * n as u32 + 1))
            .sum();
        let c_ref: f64 = (0..15)
            .map(|n| (-1f64).powi(n) * w.powi(2 * n + 1) / fact(2 * n as u32 + 2))
            .sum();
        let th: f64 = 0.7;
        let x_ref = uu * (th.cos() * s_ref - th.sin() * c_ref);
        let y_ref = uu * (th.sin() * s_ref + th.cos() * c_ref);
        assert!(
            (xw[X] - x_ref).abs() < 1e-16,
            "w = {w}: x {} vs series {x_ref}",
            xw[X]
        );
        assert!(
            (xw[Y] - y_ref).abs() < 1e-16,
            "w = {w}: y {} vs series {y_ref}",
            xw[Y]
        );
    }
    // w = 1e-9 differs from w = 0 by O(w u) only.
    let x9 = base(dv_for(1e-9));
    assert!((x9[X] - x0[X]).abs() < 1e-9 * uu && (x9[Y] - x0[Y]).abs() < 1e-9 * uu);
}

fn fact(n: u32) -> f64 {
    (1..=n).map(f64::from).product()
}

#[test]
fn explicit_step_jacobians_match_central_differences() {
    for m in models() {
        explicit_step_jacobians_match_fd(&m);
    }
}

fn explicit_step_jacobians_match_fd(m: &Model) {
    let mut r = rng(3);
    let (mut checked, mut skipped) = (0, 0);
    while checked < 200 {
        let x = random_state(&mut r);
        let u = random_control(&mut r);
        let h = r.gen_range(0.001..0.1);
        let Ok((xn, jx, ju)) = m.explicit_step_jacobians(h, &x, &u) else {
            continue;
        };
        assert_eq!(xn, m.explicit_step(h, &x, &u).unwrap());
        let mut z = x.to_vec();
        z.extend_from_slice(&u);
        let mut f = |z: &[f64]| {
            let xs: State = z[..9].try_into().unwrap();
            let us: Control = z[9..].try_into().unwrap();
            // NaN marks a perturbed point without a real root (skipped below).
            m.explicit_step(h, &xs, &us)
                .map(|x| x.to_vec())
                .unwrap_or(vec![f64::NAN; 9])
        };
        let cols: Vec<Vec<f64>> = (0..11).map(|j| central_diff(&mut f, &z, j, 1e-5)).collect();
        let cols2: Vec<Vec<f64>> = (0..11).map(|j| central_diff(&mut f, &z, j, 2e-5)).collect();
        // Near the no-real-root boundary the step has a square-root singularity
        // and finite differences do not converge: skip points where two step
        // sizes disagree (a wrong derivative still fails: both FDs would agree
        // with each other and not with it).
        let fd_ok = cols
            .iter()
            .flatten()
            .zip(cols2.iter().flatten())
            .all(|(a, b)| close(*a, *b, 1e-8, 1.0));
        if !fd_ok {
            skipped += 1;
            continue;
        }
        for i in 0..9 {
            let row_scale = (0..11)
                .map(|j| if j < 9 { jx[(i, j)] } else { ju[(i, j - 9)] }.abs())
                .fold(0.0, f64::max);
            for j in 0..11 {
                let a = if j < 9 { jx[(i, j)] } else { ju[(i, j - 9)] };
                assert!(
                    close(a, cols[j][i], 1e-6, 1e-3 * row_scale),
                    "d{}/d z{j}: {a} vs FD {} at h={h} z={z:?}",
                    STATE_NAMES[i],
                    cols[j][i]
                );
            }
        }
        checked += 1;
    }
    assert!(
        skipped < 50,
        "{skipped} points skipped for unconverged finite differences"
    );
}

#[test]
fn energy_matches_independent_formula() {
    for m in models() {
        energy_matches(&m);
    }
}

fn energy_matches(m: &Model) {
    let p = *m.params();
    let mut r = rng(4);
    for _ in 0..100 {
        let x = random_state(&mut r);
        let v = [x[VALPHA], x[VPHI1], x[VPHI2]];
        let mm = mass_ref(&p, x[ALPHA]);
        let kin: f64 = 0.5
            * (0..3)
                .map(|i| (0..3).map(|j| v[i] * mm[i][j] * v[j]).sum::<f64>())
                .sum::<f64>();
        let e_ref = kin + p.mb * p.b * p.g * x[ALPHA].cos();
        assert!((m.energy(&x) - e_ref).abs() <= 1e-13 * e_ref.abs().max(1.0));
        let mm2 = m.mass_matrix(x[ALPHA]);
        for i in 0..3 {
            for j in 0..3 {
                assert!((mm2[(i, j)] - mm[i][j]).abs() <= 1e-15);
            }
        }
    }
}

#[test]
fn rollout_matches_repeated_steps_and_reports_step_index() {
    let m = model();
    let x0 = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let us = vec![[2e-4, -1e-4]; 20];
    let states = m.rollout(0.05, &x0, &us).unwrap();
    assert_eq!(states.len(), 21);
    let mut x = x0;
    for (k, u) in us.iter().enumerate() {
        x = m.explicit_step(0.05, &x, u).unwrap();
        assert_eq!(x, states[k + 1]);
    }
    let mut bad = us.clone();
    bad[7] = [f64::NAN, 0.0];
    let err = m.rollout(0.05, &x0, &bad).unwrap_err();
    assert_eq!(err.step(), Some(7));
    let msg = err.to_string();
    assert!(msg.contains("step 7") && msg.contains("τ1"), "{msg}");
}

#[test]
fn step_without_real_root_is_an_error_naming_the_discriminant() {
    let m = model();
    // Large tilt rate and a long step: ρ² − 4λμ < 0.
    let mut found = None;
    'outer: for &h in &[0.5, 1.0, 2.0, 5.0] {
        for &va in &[20.0, 50.0, 100.0, 300.0, -300.0] {
            for &a in &[0.3, 0.5, 1.0, -1.0] {
                let x = [0.0, 0.0, 0.0, a, 0.0, 0.0, va, 0.0, 0.0];
                if let Err(e) = m.explicit_step(h, &x, &[0.0, 0.0]) {
                    found = Some(e);
                    break 'outer;
                }
            }
        }
    }
    let e = found.expect("no state without a real root found");
    match &e {
        StepError::NoRealRoot {
            discriminant,
            rho,
            lambda,
            mu,
            step,
        } => {
            assert!(*discriminant < 0.0);
            assert!(
                (rho * rho - 4.0 * lambda * mu - discriminant).abs()
                    <= 1e-12 * rho.abs().powi(2).max(1e-30)
            );
            assert_eq!(*step, None);
        }
        other => panic!("expected NoRealRoot, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("ρ² − 4λμ"), "{msg}");
}

#[test]
fn non_finite_inputs_and_bad_step_sizes_are_errors() {
    let m = model();
    let mut x = [0.0; NX];
    x[VPHI2] = f64::INFINITY;
    let e = m.explicit_step(0.05, &x, &[0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("vφ2"), "{e}");
    for h in [0.0, -0.1, f64::NAN] {
        assert!(matches!(
            m.explicit_step(h, &[0.0; NX], &[0.0, 0.0]),
            Err(StepError::InvalidStepSize { .. })
        ));
    }
}

#[test]
fn default_params_and_json_round_trip() {
    let p = Params::default();
    assert_eq!(
        (p.rw, p.dw, p.mw, p.mb, p.b, p.g),
        (0.0331, 0.049, 0.028, 0.277, 0.04867, 9.81)
    );
    assert_eq!(
        (p.i_wyy, p.i_wzz, p.i_bxx, p.i_byy, p.i_bzz),
        (7.411e-6, 4.957e-6, 5.43108e-4, 4.81457e-4, 1.53951e-4)
    );
    let json = serde_json::to_string(&p).unwrap();
    for name in [
        "\"rw\"", "\"IWyy\"", "\"IWzz\"", "\"IBxx\"", "\"IByy\"", "\"IBzz\"",
    ] {
        assert!(json.contains(name), "{json}");
    }
    assert_eq!(Params::from_json_str(&json).unwrap(), p);
}

#[test]
fn bad_params_name_the_field() {
    type Mutate = Box<dyn Fn(&mut Params)>;
    let cases: Vec<(&str, Mutate)> = vec![
        ("rw", Box::new(|p| p.rw = 0.0)),
        ("dw", Box::new(|p| p.dw = -1.0)),
        ("mw", Box::new(|p| p.mw = 0.0)),
        ("mb", Box::new(|p| p.mb = -0.2)),
        ("b", Box::new(|p| p.b = 0.0)),
        ("g", Box::new(|p| p.g = f64::NAN)),
        ("IWyy", Box::new(|p| p.i_wyy = 0.0)),
        ("IWzz", Box::new(|p| p.i_wzz = -1e-6)),
        ("IBxx", Box::new(|p| p.i_bxx = f64::INFINITY)),
        ("IByy", Box::new(|p| p.i_byy = -1.0)),
        ("IBzz", Box::new(|p| p.i_bzz = -1.0)),
    ];
    for (field, f) in cases {
        let mut p = Params::default();
        f(&mut p);
        match Model::new(p) {
            Err(ModelError::InvalidParam { field: got, .. }) => assert_eq!(got, field),
            other => panic!("{field}: expected InvalidParam, got {other:?}"),
        }
        let msg = Model::new(p).unwrap_err().to_string();
        assert!(msg.contains(&format!("`{field}`")), "{msg}");
    }
    // JSON: unknown and missing fields are rejected with the name.
    let mut v = serde_json::to_value(Params::default()).unwrap();
    v["Ibzz"] = serde_json::json!(1.0);
    let e = Params::from_json_str(&v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("Ibzz"), "{e}");
    let mut v = serde_json::to_value(Params::default()).unwrap();
    v.as_object_mut().unwrap().remove("IByy");
    let e = Params::from_json_str(&v.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("IByy"), "{e}");
    // The parser's error stays reachable as the source.
    let err = Params::from_json_str("{ not json").unwrap_err();
    let source = std::error::Error::source(&err).expect("a JSON error has a source");
    let parser = std::error::Error::source(source).expect("the parser's own error");
    assert!(
        parser.downcast_ref::<serde_json::Error>().is_some(),
        "{parser:?}"
    );
    // Zero inertias other than IWyy are admissible.
    let p = Params {
        i_bzz: 0.0,
        i_wzz: 0.0,
        ..Params::default()
    };
    assert!(Model::new(p).is_ok());
}

/// MODEL.md's convention: wheel 1 is the left wheel, wheel 2 the right one, and
/// θ grows when vφ2 > vφ1; both forward means +x at θ = 0.
#[test]
fn wheel_convention_right_wheel_faster_turns_left() {
    for m in models() {
        wheel_convention(&m);
    }
}

fn wheel_convention(m: &Model) {
    let mut x: State = [0.0; NX];
    x[VPHI1] = 1.0;
    x[VPHI2] = 2.0;
    let next = m.explicit_step(0.05, &x, &[0.0, 0.0]).unwrap();
    assert!(next[THETA] > 0.0, "θ' = {}", next[THETA]);
    assert!(next[X] > 0.0);
    // From rest, more torque on the right wheel turns the robot left within a few steps.
    let states = m.rollout(0.05, &[0.0; NX], &[[0.0, 0.002]; 5]).unwrap();
    assert!(states[5][THETA] > 0.0, "θ = {}", states[5][THETA]);
    // Equal rates: straight along the heading.
    x[VPHI1] = 2.0;
    let next = m.explicit_step(0.05, &x, &[0.0, 0.0]).unwrap();
    assert_eq!(next[THETA], 0.0);
    assert_eq!(next[Y], 0.0);
}
