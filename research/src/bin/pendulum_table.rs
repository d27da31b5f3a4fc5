//! The figures of the pendulum study (docs/RESULTS.md, "The pendulum study", and
//! the table in `crates/wip-model/src/pendulum.rs`): energy and constraint
//! errors of each method over h ∈ {1, 0.1, 0.01, 0.001}, long runs, the
//! small-amplitude period and RK4's order.
//! `cargo run --release -p wip-research --bin pendulum_table`.
#![warn(clippy::too_many_lines)]
use wip_model::pendulum::{simulate, Method, PendulumParams};

fn main() {
    let p = PendulumParams::default();
    let mut cases = vec![];
    for &h in &[1.0, 0.1, 0.01, 0.001] {
        for m in Method::ALL {
            cases.push((m, h, 10.0));
        }
    }
    cases.push((Method::Rk4, 0.01, 30.0));
    cases.push((Method::Rk4, 0.01, 60.0));
    cases.push((Method::Rk4, 0.01, 80.0));
    cases.push((Method::Rk4, 0.01, 100.0));
    cases.push((Method::Vi, 0.01, 2000.0));
    cases.push((Method::Lie, 0.01, 2000.0));
    cases.push((Method::Rk4, 0.01, 2000.0));
    cases.push((Method::Fem, 0.001, 20.0));
    cases.push((Method::Fem, 0.0001, 10.0));
    cases.push((Method::Rk4, 0.001, 100.0));
    cases.push((Method::Rk4, 0.001, 2000.0));
    cases.push((Method::Rk4, 0.005, 100.0));
    cases.push((Method::Rk4, 0.02, 100.0));
    println!("method      h       T   steps  max|dE|     drift[J/s]   max|c|      diverged_at");
    for (m, h, t) in cases {
        let r = simulate(m, h, t, &p).unwrap();
        let s = &r.summary;
        println!(
            "{:4} {:8} {:6} {:7} {:11.3e} {:11.3e} {:11.3e} {:?} {:?}",
            m.name(),
            h,
            t,
            s.steps,
            s.max_abs_energy_error,
            s.energy_drift_rate,
            s.max_constraint_error,
            s.diverged_at,
            s.divergence_reason
        );
    }
    let low = PendulumParams {
        theta0: -std::f64::consts::FRAC_PI_4,
        ..p
    };
    for m in Method::ALL {
        let s = simulate(m, 0.01, 2000.0, &low).unwrap().summary;
        println!("theta0=-45deg {} h=0.01 T=2000: max|dE| {:.3e} drift {:.3e} max|c| {:.3e} diverged_at {:?}",
            m, s.max_abs_energy_error, s.energy_drift_rate, s.max_constraint_error, s.diverged_at);
    }
    // Small-amplitude period (zero crossings of x, linear interpolation).
    let eps = 0.01;
    let small = PendulumParams {
        theta0: -std::f64::consts::FRAC_PI_2 + eps,
        ..p
    };
    let exact = small.small_amplitude_period() * (1.0 + eps * eps / 16.0);
    for m in Method::ALL {
        let r = simulate(m, 1e-3, 20.0, &small).unwrap();
        let mut c = Vec::new();
        for k in 1..r.q.len() {
            let (x0, x1) = (r.q[k - 1][0], r.q[k][0]);
            if x0 < 0.0 && x1 >= 0.0 {
                c.push(r.t[k - 1] + x0 / (x0 - x1) * (r.t[k] - r.t[k - 1]));
            }
        }
        let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
        println!(
            "period {m}: {period:.9} s vs {exact:.9} s, rel {:.2e}",
            period / exact - 1.0
        );
    }
    let at1 = |m: Method, h: f64| *simulate(m, h, 1.0, &p).unwrap().q.last().unwrap();
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let (a, b, c) = (
        at1(Method::Rk4, 0.01),
        at1(Method::Rk4, 0.005),
        at1(Method::Rk4, 0.0025),
    );
    println!(
        "rk4 order at t=1: {:.3} (diffs {:.2e}, {:.2e})",
        (d(a, b) / d(b, c)).log2(),
        d(a, b),
        d(b, c)
    );
}
