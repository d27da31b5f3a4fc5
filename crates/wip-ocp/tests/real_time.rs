//! Real-time iterations against the fully converged receding-horizon
//! controller on the unicycle regulator: from a perturbed start, one Newton
//! step per sample follows the exact controller closely and reaches the
//! goal; the same inputs give the same bits.

mod common;

use common::Unicycle;
use wip_ocp::{InteriorPoint, Iterate, RealTime, Settings, Status};

const HORIZON: usize = 20;

/// The plant: the problem's own explicit step.
fn plant(p: &Unicycle, x: &[f64], u: &[f64]) -> Vec<f64> {
    let f = [x[3] * x[2].cos(), x[3] * x[2].sin(), u[1], u[0]];
    (0..4).map(|i| x[i] + p.h * f[i]).collect()
}

/// Stage k ← stage k + 1 (uniform stages; the last two share the last state).
fn shift(it: &mut Iterate) {
    let k_last = it.w.len() - 1;
    for k in 0..k_last - 1 {
        let next = it.w[k + 1].clone_owned();
        it.w[k].copy_from(&next);
        let next = it.dynamics[k + 1].clone_owned();
        it.dynamics[k].copy_from(&next);
        for v in [&mut it.z_lower, &mut it.z_upper] {
            let next = v[k + 1].clone_owned();
            v[k].copy_from(&next);
        }
    }
    let nu = 2;
    let x_last = it.w[k_last].clone_owned();
    it.w[k_last - 1].rows_mut(nu, 4).copy_from(&x_last);
}

/// The closed loop from `x0` for `steps` samples, real-time or converged.
fn closed_loop(x0: &[f64], steps: usize, real_time: bool) -> Vec<Vec<f64>> {
    let mut p = Unicycle::tracking(HORIZON, 10.0);
    p.x0 = x0.to_vec();
    let shape = p.shape.clone();
    let mut it = Iterate::zeros(&shape);
    let mut ip = InteriorPoint::new(&shape, Settings::default()).unwrap();
    let mut rt = RealTime::new(&shape, Settings::default(), 1e-6).unwrap();
    // Both start from the converged solution at the first state.
    let first = ip.solve(&mut p, &mut it);
    assert_eq!(first.status, Status::Solved);
    rt.start(&mut p, &mut it).unwrap();
    let mut x = x0.to_vec();
    let mut path = vec![x.clone()];
    let mut u = [0.0; 2];
    for step in 0..steps {
        if real_time {
            rt.prepare(&mut p, &it).unwrap();
            rt.feedback(&x, &it, &mut u);
            rt.finish(&mut it);
        } else {
            p.x0 = x.clone();
            let out = ip.solve(&mut p, &mut it);
            assert_eq!(out.status, Status::Solved);
            u = [it.w[0][0], it.w[0][1]];
        }
        let predicted = plant(&p, &x, &u);
        // The plant is the model plus a small push the prediction does not know.
        x = predicted.clone();
        x[3] += 0.01 * (step as f64 * 0.7).sin();
        path.push(x.clone());
        shift(&mut it);
        // The next linearisation starts from the prediction (the feedback
        // phase corrects it with the measurement).
        it.w[0].rows_mut(2, 4).copy_from_slice(&predicted);
    }
    path
}

#[test]
fn real_time_iterations_follow_the_converged_controller_and_reach_the_goal() {
    let x0 = [0.5, -0.4, 0.3, 0.0];
    let exact = closed_loop(&x0, 150, false);
    let rti = closed_loop(&x0, 150, true);
    let worst = exact
        .iter()
        .zip(&rti)
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let goal = [3.0, 0.5, 0.0, 0.0];
    let miss = |path: &[Vec<f64>]| {
        (0..2)
            .map(|i| (path.last().unwrap()[i] - goal[i]).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        worst < 1e-3,
        "real-time iterations leave the converged path by {worst}"
    );
    // A nonholonomic robot under a quadratic regulator settles near the goal,
    // not on it: both end at the same place, a tenth of the way from it.
    let (start, end) = (miss(&rti[..1]), miss(&rti));
    assert!(
        end < 0.1 * start,
        "the real-time loop ends {end} from the goal (started {start})"
    );
    assert!((end - miss(&exact)).abs() < 1e-3);
    // Bit for bit on a second run.
    assert_eq!(rti, closed_loop(&x0, 150, true));
}
