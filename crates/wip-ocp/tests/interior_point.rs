//! The interior point against IPOPT on the same NLPs (flattened in
//! `common::Flat`): a unicycle around a disc, explicit and implicit
//! dynamics, bounds active on part of the horizon.
#![allow(clippy::needless_range_loop)] // index loops mirror the stage blocks

mod common;

use common::{ipopt_reference, straight_guess, Unicycle};
use wip_ocp::{DynamicsForm, InteriorPoint, Settings, Status};

fn compare(form: DynamicsForm, disc: Option<([f64; 2], f64)>, u_max: f64) {
    let mut p = Unicycle::new(40, form, disc);
    p.u_max = u_max;
    let guess = straight_guess(&p, 0.6);
    let (obj_ref, it_ref, ipopt_iters) = ipopt_reference(&mut p, &guess);
    let settings = Settings {
        tol: 1e-10,
        ..Settings::default()
    };
    let mut ip = InteriorPoint::new(&p.shape.clone(), settings).unwrap();
    let mut it = guess.clone();
    let out = ip.solve(&mut p, &mut it);
    assert_eq!(out.status, Status::Solved, "{out:?}");
    let rel = (out.objective - obj_ref).abs() / obj_ref.abs();
    assert!(
        rel < 1e-9,
        "objective {} against IPOPT's {obj_ref} ({rel:e})",
        out.objective
    );
    let mut worst = 0.0f64;
    for (a, b) in it.w.iter().zip(&it_ref.w) {
        worst = worst.max((a - b).amax());
    }
    assert!(worst < 1e-6, "the solutions differ by {worst:e}");
    eprintln!(
        "{form:?} disc {} u_max {u_max}: {} iterations ({} factorisations), IPOPT {ipopt_iters}",
        disc.is_some(),
        out.iterations,
        out.factorisations
    );
}

#[test]
fn explicit_unicycle_without_obstacle_matches_ipopt() {
    compare(DynamicsForm::Explicit, None, 2.0);
}

#[test]
fn explicit_unicycle_around_a_disc_with_active_bounds_matches_ipopt() {
    compare(DynamicsForm::Explicit, Some(([1.5, 0.2], 0.5)), 1.0);
}

#[test]
fn implicit_unicycle_around_a_disc_matches_ipopt() {
    compare(DynamicsForm::Implicit, Some(([1.5, 0.2], 0.5)), 2.0);
}
