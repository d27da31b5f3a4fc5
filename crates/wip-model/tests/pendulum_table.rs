//! Prints the measured figures of the pendulum study (run with `--ignored --nocapture`).
use wip_model::pendulum::{simulate, Method, PendulumParams};

#[test]
#[ignore = "prints a table of measured figures; not a check"]
fn print_table() {
    let p = PendulumParams::default();
    let mut cases = vec![];
    for &h in &[1.0, 0.1, 0.01, 0.001] {
        for m in Method::ALL {
            cases.push((m, h, 10.0));
        }
    }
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
}
