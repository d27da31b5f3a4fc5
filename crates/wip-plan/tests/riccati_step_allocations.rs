//! A warm step of the Riccati horizon solver allocates nothing: the
//! horizon's own NLP (its transcription seen stage-wise, as the `nmpc`
//! Riccati route solves it) is solved again from the previous iterate after
//! the measured state moved, the bounds read again, by the full iteration
//! budget and by one iteration (a real-time iteration). The allocator of
//! this test binary counts; the binary holds this test only, so no other
//! thread allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use wip_model::Params;
use wip_ocp::{FlatOcp, InteriorPoint, Iterate, Ocp, Settings, Status};
use wip_plan::{stage_map, Bounds, Horizon, HorizonSolver, HorizonSpec, StagewiseNlp, StepBudget};

/// Counts the allocations of this test binary.
struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, new_size) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const N: usize = 40;
const H: f64 = 0.05;

/// The horizon problem of a pushed robot rolling towards rest, as the
/// Riccati route of `nmpc` holds it after its first solve.
fn horizon_problem() -> (FlatOcp<StagewiseNlp>, [f64; 9]) {
    let mut s = HorizonSpec::new(Params::default(), H, N);
    s.bounds = Bounds {
        tau_max: 0.1,
        v_max: 30.0,
        alpha_max: 0.5,
    };
    s.q = [10.0, 10.0, 1.0, 5.0, 0.0, 0.0, 0.1, 0.01, 0.01];
    s.r = [100.0, 100.0];
    s.q_terminal = [50.0, 50.0, 5.0, 20.0, 0.0, 0.0, 1.0, 0.1, 0.1];
    s.solver = HorizonSolver::Riccati;
    let mut h = Horizon::new(s).unwrap();
    let mut x = [0.0; 9];
    x[6] = 0.8;
    x[7] = 3.0;
    x[8] = 3.0;
    let out = h.solve(
        &x,
        &[[0.0; 9]; N + 1],
        &[[0.0; 2]; N],
        StepBudget::default(),
    );
    assert!(out.converged, "{}", out.status);
    let nlp = h.transcription().clone();
    let map = stage_map(&nlp);
    let ocp = FlatOcp::new(
        StagewiseNlp {
            nlp,
            objective_scale: 1.0,
        },
        map,
    )
    .unwrap();
    (ocp, x)
}

/// Allocations of `steps` warm solves of `max_iter` iterations each, the
/// measured tilt rate moved before each; every solve must end as `expect`.
fn warm_step_allocations(max_iter: usize, expect: Status) -> usize {
    let (mut ocp, x) = horizon_problem();
    let shape = ocp.shape().clone();
    let mut ip = InteriorPoint::new(&shape, Settings::default()).unwrap();
    let mut it = Iterate::zeros(&shape);
    ocp.unflatten(&ocp.nlp().nlp.x0.clone(), &mut it.w);
    assert_eq!(ip.solve(&mut ocp, &mut it).status, Status::Solved);
    ip.set_settings(Settings {
        tol: 1e-8,
        max_iter,
        warm_start: true,
        mu_init: 1e-6,
        ..Settings::default()
    });
    let mut allocated = 0;
    for step in 1..=4 {
        let push = if step % 2 == 0 { 0.01 } else { -0.01 };
        let nlp = &mut ocp.nlp_mut().nlp;
        nlp.x_l[6] = x[6] + push;
        nlp.x_u[6] = x[6] + push;
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        ocp.refresh_bounds().unwrap();
        let out = ip.solve(&mut ocp, &mut it);
        allocated += ALLOCATIONS.load(Ordering::SeqCst) - before;
        assert_eq!(out.status, expect, "step {step}");
    }
    allocated
}

#[test]
fn a_warm_riccati_horizon_step_allocates_nothing() {
    assert_eq!(
        warm_step_allocations(25, Status::Solved),
        0,
        "warm solves allocated"
    );
    assert_eq!(
        warm_step_allocations(1, Status::IterationLimit),
        0,
        "one-iteration steps allocated"
    );
}
