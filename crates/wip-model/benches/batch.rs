//! Batch dynamics at the paper's size (N = 160, h = 0.05 s), both formulations:
//! residuals, Jacobian values, Hessian values. One IPOPT iteration needs one
//! of each (plus the Jacobian again after a step is accepted).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use wip_model::batch::{BatchDynamics, Formulation};
use wip_model::{Model, Params};

/// A trajectory-like point (seeded, moderate tilts and rates, in the bounds
/// of the paper's task; not feasible, which the cost does not depend on) and multipliers.
fn point(b: &BatchDynamics) -> (Vec<f64>, Vec<f64>) {
    let mut r = rand::rngs::StdRng::seed_from_u64(7);
    let mut z = Vec::with_capacity(b.n_vars());
    for k in 0..=b.n_steps() {
        let t = k as f64 * b.h();
        z.extend_from_slice(&[1.0 + 0.3 * t, 1.0 + 0.2 * t, -0.1 * t]);
        z.push(r.gen_range(-0.2..0.2));
        z.extend_from_slice(&[10.0 * t, 9.0 * t]);
        z.extend((0..3).map(|_| r.gen_range(-5.0..5.0)));
        if k < b.n_steps() {
            z.extend((0..2).map(|_| r.gen_range(-0.01..0.01)));
        }
    }
    let lambda = (0..b.n_constraints())
        .map(|_| r.gen_range(-1.0..1.0))
        .collect();
    (z, lambda)
}

fn bench(c: &mut Criterion) {
    let model = Model::new(Params::default()).unwrap();
    for (name, f) in [
        ("explicit", Formulation::Explicit),
        ("implicit", Formulation::Implicit),
    ] {
        let b = BatchDynamics::new(model.clone(), f, 0.05, 160);
        let (z, lambda) = point(&b);
        let mut out = vec![0.0; b.n_constraints()];
        let mut jv = vec![0.0; b.jacobian_structure().0.len()];
        let mut hv = vec![0.0; b.hessian_structure().0.len()];
        let mut g = c.benchmark_group(format!("batch_n160_{name}"));
        g.bench_function("residuals", |bn| {
            bn.iter(|| b.residuals(black_box(&z), &mut out).unwrap())
        });
        g.bench_function("jacobian_values", |bn| {
            bn.iter(|| b.jacobian_values(black_box(&z), &mut jv).unwrap())
        });
        g.bench_function("residuals_and_jacobian_values", |bn| {
            bn.iter(|| {
                b.residuals_and_jacobian_values(black_box(&z), &mut out, &mut jv)
                    .unwrap()
            })
        });
        g.bench_function("hessian_values", |bn| {
            bn.iter(|| {
                b.hessian_values(black_box(&z), black_box(&lambda), &mut hv)
                    .unwrap()
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
