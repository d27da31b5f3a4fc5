//! A session keeps IPOPT's application and structures across solves: a
//! solve of the previous shape is re-optimised, anything else set up
//! afresh, and either way the results are those of a one-shot solve.

mod common;

use common::*;
use ipopt::{LinearSolver, Options, Session, Solution, SolveError};

fn options() -> Options {
    Options::new().tol(1e-10)
}

fn fresh(p: &mut Hs071, o: &Options) -> Solution {
    ipopt::solve(p, o, None).expect("the one-shot solve runs")
}

/// HS071 without an upper bound on x4.
fn x4_unbounded() -> Hs071 {
    Hs071 {
        x4_unbounded: true,
        ..Default::default()
    }
}

fn assert_same(a: &Solution, b: &Solution, label: &str) {
    assert_eq!(a.status, b.status, "{label}: status");
    for (i, (x, y)) in a.x.iter().zip(&b.x).enumerate() {
        assert!((x - y).abs() <= 1e-9, "{label}: x[{i}] {x} against {y}");
    }
    assert!(
        (a.objective - b.objective).abs() <= 1e-9 * b.objective.abs(),
        "{label}: objective {} against {}",
        a.objective,
        b.objective
    );
}

#[test]
fn a_second_solve_of_the_same_shape_is_reoptimised_and_matches_a_fresh_one() {
    let mut session = Session::new().unwrap();
    let o = options();
    let mut p = Hs071::default();
    let first = session.solve(&mut p, &o, None).unwrap();
    assert!(!session.reused_last_structure(), "the first solve sets up");
    assert_same(&first, &fresh(&mut Hs071::default(), &o), "first");
    for (x, y) in first.x.iter().zip(HS071_X) {
        assert!((x - y).abs() < 1e-6, "{x} against the documented {y}");
    }

    // New bound values and a new start, the same kinds of bounds: reused.
    let mut moved = Hs071 {
        upper: Some(4.5),
        start: Some([1.2, 4.0, 4.0, 1.3]),
        ..Default::default()
    };
    let second = session.solve(&mut moved, &o, None).unwrap();
    assert!(session.reused_last_structure(), "same shape: re-optimised");
    let reference = fresh(
        &mut Hs071 {
            upper: Some(4.5),
            start: Some([1.2, 4.0, 4.0, 1.3]),
            ..Default::default()
        },
        &o,
    );
    assert_same(&second, &reference, "new bounds and start");
    assert!(second.x.iter().all(|&v| v <= 4.5 + 1e-8), "{:?}", second.x);
    assert!(
        (second.objective - first.objective).abs() > 1e-6,
        "the tighter bound moves the optimum"
    );

    // max_iter may change without a new set-up.
    let third = session
        .solve(&mut Hs071::default(), &o.clone().max_iter(50), None)
        .unwrap();
    assert!(session.reused_last_structure());
    assert_same(&third, &first, "back to the original");

    // Options are set again only when they change, and a change reaches
    // IPOPT each time: 2 iterations stop the solve, then the original ones
    // give the first solve's answer again.
    let stopped = session
        .solve(&mut Hs071::default(), &o.clone().max_iter(2), None)
        .unwrap();
    assert_eq!(stopped.iterations, 2);
    assert!(!stopped.status.is_success(), "{:?}", stopped.status);
    let again = session.solve(&mut Hs071::default(), &o, None).unwrap();
    assert_same(&again, &first, "the original options again");
    let again = session.solve(&mut Hs071::default(), &o, None).unwrap();
    assert_same(&again, &first, "the same options, not set again");
}

#[test]
fn another_kind_of_bound_or_option_sets_the_solve_up_afresh() {
    let mut session = Session::new().unwrap();
    let o = options();
    session.solve(&mut Hs071::default(), &o, None).unwrap();

    // An upper bound that disappears changes IPOPT's spaces.
    let mut open = x4_unbounded();
    let s = session.solve(&mut open, &o, None).unwrap();
    assert!(!session.reused_last_structure(), "another kind of bound");
    assert_same(&s, &fresh(&mut x4_unbounded(), &o), "x4 unbounded");

    // The linear solver is chosen when IPOPT builds its algorithm.
    let mumps = o.clone().linear_solver(LinearSolver::Mumps);
    let s = session.solve(&mut open, &mumps, None).unwrap();
    assert!(!session.reused_last_structure(), "another linear solver");
    assert_same(&s, &fresh(&mut x4_unbounded(), &mumps), "with MUMPS");
    // And with it unchanged, reused again.
    session.solve(&mut open, &mumps, None).unwrap();
    assert!(session.reused_last_structure());
}

#[test]
fn after_a_panic_the_next_solve_starts_afresh_and_succeeds() {
    let mut session = Session::new().unwrap();
    let o = options();
    session.solve(&mut Hs071::default(), &o, None).unwrap();
    let mut faulty = Hs071 {
        fault: Some(Fault::PanicAt("eval_h", 3)),
        ..Default::default()
    };
    let err = session.solve(&mut faulty, &o, None).unwrap_err();
    assert!(
        matches!(
            err,
            SolveError::CallbackPanicked {
                callback: "eval_h",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(!session.reused_last_structure());
    let after = session.solve(&mut Hs071::default(), &o, None).unwrap();
    assert!(
        !session.reused_last_structure(),
        "the panicked solve leaves nothing to reuse"
    );
    assert_same(&after, &fresh(&mut Hs071::default(), &o), "after the panic");
}

#[test]
fn bad_options_in_a_session_are_errors_and_the_session_stays_usable() {
    let mut session = Session::new().unwrap();
    let o = options();
    session.solve(&mut Hs071::default(), &o, None).unwrap();
    let err = session
        .solve(
            &mut Hs071::default(),
            &o.clone().raw("no_such_option", 1.0),
            None,
        )
        .unwrap_err();
    assert!(
        matches!(&err, SolveError::InvalidOption { name, .. } if name == "no_such_option"),
        "{err:?}"
    );
    // The bad option is gone: options are set anew for every solve.
    let s = session.solve(&mut Hs071::default(), &o, None).unwrap();
    assert_same(&s, &fresh(&mut Hs071::default(), &o), "after the error");
}

/// A solve that converges at IPOPT's iteration 0 (warm-started at the
/// optimum) factorises nothing, and IPOPT 3.11 then has no augmented system
/// to re-optimise: the next solve of that shape stopped on IPOPT's
/// INVALID_WARMSTART exception ("StdAugSystemSolver called with
/// warm_start_same_structure, but augmented system is not initialized").
/// Found in nmpc, whose first step, prepared before the loop, converged at
/// once. The next solve is set up afresh instead.
#[test]
fn a_solve_converged_at_iteration_0_leaves_no_structure_to_reuse() {
    let mut session = Session::new().unwrap();
    let o = options();
    let first = session.solve(&mut Hs071::default(), &o, None).unwrap();
    let at_optimum = || Hs071 {
        start: Some(first.x.clone().try_into().unwrap()),
        multipliers: Some((
            first.z_l.clone().try_into().unwrap(),
            first.z_u.clone().try_into().unwrap(),
            first.lambda.clone().try_into().unwrap(),
        )),
        ..Default::default()
    };
    // A loose tolerance: the pushed-in warm start passes it at once.
    let warm = o.clone().tol(1e-2).warm_start(true).raw("mu_init", 1e-12);
    let immediate = session.solve(&mut at_optimum(), &warm, None).unwrap();
    assert!(immediate.status.is_success(), "{:?}", immediate.status);
    assert_eq!(immediate.iterations, 0, "converged at iteration 0");
    for _ in 0..2 {
        let next = session.solve(&mut at_optimum(), &warm, None).unwrap();
        assert!(next.status.is_success(), "{:?}", next.status);
        assert!((next.objective - first.objective).abs() <= 1e-3 * first.objective);
    }
    let moved = session.solve(&mut Hs071::default(), &o, None).unwrap();
    assert_same(&moved, &first, "a cold solve after them");
}
