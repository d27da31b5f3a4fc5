//! Speed of the tracking pieces: TVLQR design along a 160-step reference,
//! one closed-loop run, the paper's CARE and the rest DARE.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wip_model::{Model, Params};
use wip_track::lqr::{design_paper_lqr, design_rest_lqr, design_tvlqr};
use wip_track::reference::synthetic_reference;
use wip_track::Disturbances;
use wip_track::{simulate, Controller, ControllerKind, Scenario, Weights};

fn benches(c: &mut Criterion) {
    let reference = synthetic_reference(Params::default(), 0.05, 160).unwrap();
    let w = Weights::default();
    c.bench_function("tvlqr design, N = 160", |b| {
        b.iter(|| design_tvlqr(black_box(&reference), &w).unwrap())
    });
    let sc = Scenario {
        disturbances: Disturbances {
            torque_noise: 0.005,
            ..Default::default()
        },
        ..Scenario::default()
    };
    let ctl = Controller::design(ControllerKind::Tvlqr, &reference, &sc).unwrap();
    c.bench_function("closed-loop run, 160 steps", |b| {
        b.iter(|| simulate(&reference, &ctl, black_box(&sc), 3).unwrap())
    });
    c.bench_function("paper CARE (sign function)", |b| {
        b.iter(|| design_paper_lqr(black_box(&Params::default()), 0.0).unwrap())
    });
    let model = Model::new(Params::default()).unwrap();
    c.bench_function("rest DARE (doubling)", |b| {
        b.iter(|| design_rest_lqr(black_box(&model), 0.05, &w).unwrap())
    });
}

criterion_group!(group, benches);
criterion_main!(group);
