//! The cost of one small solve through the safe layer (validation, option
//! setting, callbacks under `catch_unwind`), exact Hessian against L-BFGS.
//!
//! `cargo bench -p ipopt --bench hs071`

use criterion::{criterion_group, criterion_main, Criterion};
use ipopt::{HessianApproximation, Hs071, Options};

fn bench(c: &mut Criterion) {
    for (name, hessian) in [
        ("hs071 exact hessian", HessianApproximation::Exact),
        ("hs071 l-bfgs", HessianApproximation::LimitedMemory),
    ] {
        let options = Options::new().hessian_approximation(hessian);
        c.bench_function(name, |b| {
            b.iter(|| {
                let sol = ipopt::solve(&mut Hs071, &options, None).expect("HS071 solves");
                assert!(sol.status.is_success());
                sol.objective
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
