//! A real-time iteration's feedback and finish allocate nothing (the
//! allocator of this test binary counts; the binary holds this test only,
//! so no other thread allocates meanwhile).

mod common;

use common::Unicycle;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use wip_ocp::{Iterate, RealTime, Settings};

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
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const HORIZON: usize = 20;

#[test]
fn a_real_time_step_allocates_nothing() {
    let mut p = Unicycle::tracking(HORIZON, 10.0);
    p.x0 = vec![0.5, -0.4, 0.3, 0.0];
    let shape = p.shape.clone();
    let mut it = Iterate::zeros(&shape);
    let mut rt = RealTime::new(&shape, Settings::default(), 1e-6).unwrap();
    rt.start(&mut p, &mut it).unwrap();
    let x = p.x0.clone();
    let mut u = [0.0; 2];
    // The test problem's evaluation allocates; the solver's phases after it must not.
    rt.prepare(&mut p, &it).unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    rt.feedback(&x, &it, &mut u);
    rt.finish(&mut it);
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "feedback and finish allocated");
}
