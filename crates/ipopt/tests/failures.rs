//! Solves that go wrong: panics, NaN, false returns, bad options, bad sizes.

mod common;

use common::*;
use ipopt::{
    DefinitionError, FailureKind, HessianApproximation, IterationInfo, Options, SolveError,
    SolveStatus,
};

const CALLBACKS: [&str; 5] = ["eval_f", "eval_grad_f", "eval_g", "eval_jac_g", "eval_h"];

#[test]
fn a_panic_mid_solve_is_caught_named_and_stops_all_user_code() {
    let mut p = Hs071 {
        fault: Some(Fault::PanicAt("eval_g", 5)),
        ..Default::default()
    };
    let err = ipopt::solve(&mut p, &Options::new(), None).unwrap_err();
    let SolveError::CallbackPanicked {
        callback,
        message,
        solution,
    } = err
    else {
        panic!("expected CallbackPanicked, got {err:?}")
    };
    assert_eq!(callback, "eval_g");
    assert_eq!(message, "injected panic in eval_g (call 5)");
    // The problem is never called again after its panic.
    assert_eq!(p.calls[2], 5);
    assert_eq!(solution.x.len(), 4);
    assert!(
        solution
            .x
            .iter()
            .all(|v| v.is_finite() && (1.0 - 1e-6..=5.0 + 1e-6).contains(v)),
        "{:?}",
        solution.x
    );
    assert!(!solution.status.is_success());
}

#[test]
fn a_panic_in_any_evaluation_callback_names_that_callback() {
    for name in CALLBACKS {
        let mut p = Hs071 {
            fault: Some(Fault::PanicAt(name, 1)),
            ..Default::default()
        };
        match ipopt::solve(&mut p, &Options::new(), None) {
            Err(SolveError::CallbackPanicked {
                callback, message, ..
            }) => {
                assert_eq!(callback, name);
                assert!(message.contains(name), "{message}");
            }
            other => panic!("{name}: expected CallbackPanicked, got {other:?}"),
        }
    }
}

#[test]
fn a_panic_in_the_intermediate_closure_is_caught_too() {
    let mut progress = |info: &IterationInfo| {
        if info.iter == 3 {
            panic!("progress bar broke at iteration {}", info.iter);
        }
        true
    };
    let err =
        ipopt::solve(&mut Hs071::default(), &Options::new(), Some(&mut progress)).unwrap_err();
    match err {
        SolveError::CallbackPanicked {
            callback,
            message,
            solution,
        } => {
            assert_eq!(callback, "intermediate");
            assert_eq!(message, "progress bar broke at iteration 3");
            assert_eq!(solution.status, SolveStatus::UserRequestedStop);
            assert_eq!(solution.iterations, 3);
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
}

#[test]
fn a_nan_in_the_constraints_is_refused_and_recorded() {
    let mut p = Hs071 {
        fault: Some(Fault::NanAt("eval_g", 1)),
        ..Default::default()
    };
    let sol = ipopt::solve(&mut p, &Options::new(), None).unwrap();
    assert_eq!(sol.status, SolveStatus::InvalidNumberDetected);
    let f = sol.failed_callback.expect("failure recorded");
    assert_eq!(f.callback, "eval_g");
    match f.kind {
        FailureKind::NonFinite { index, value } => {
            assert_eq!(index, 1);
            assert!(value.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(f.occurrences >= 1);
    assert!(
        f.to_string()
            .contains("eval_g produced NaN at output index 1"),
        "{f}"
    );
}

#[test]
fn a_nan_in_each_derivative_callback_is_attributed_to_it() {
    for name in CALLBACKS {
        let mut p = Hs071 {
            fault: Some(Fault::NanAt(name, 0)),
            ..Default::default()
        };
        let sol = ipopt::solve(&mut p, &Options::new(), None).unwrap();
        assert!(!sol.status.is_success(), "{name}: {:?}", sol.status);
        let f = sol
            .failed_callback
            .unwrap_or_else(|| panic!("{name}: no failure recorded"));
        assert_eq!(f.callback, name);
        assert!(
            matches!(f.kind, FailureKind::NonFinite { index: 0, .. }),
            "{name}: {:?}",
            f.kind
        );
    }
}

#[test]
fn a_callback_returning_false_is_recorded() {
    let mut p = Hs071 {
        fault: Some(Fault::ReturnFalse("eval_f")),
        ..Default::default()
    };
    let sol = ipopt::solve(&mut p, &Options::new(), None).unwrap();
    assert!(!sol.status.is_success());
    let f = sol.failed_callback.unwrap();
    assert_eq!((f.callback, f.kind), ("eval_f", FailureKind::ReturnedFalse));
}

#[test]
fn an_unknown_option_name_is_reported_by_name() {
    let opts = Options::new().raw("not_an_ipopt_option", 1);
    let mut p = Hs071::default();
    match ipopt::solve(&mut p, &opts, None) {
        Err(SolveError::InvalidOption {
            name,
            value,
            reason,
        }) => {
            assert_eq!(name, "not_an_ipopt_option");
            assert_eq!(value, "1");
            assert_eq!(reason, "IPOPT has no option of that name");
        }
        other => panic!("expected InvalidOption, got {other:?}"),
    }
    assert_eq!(
        p.calls, [0; 5],
        "no evaluation before the options are accepted"
    );
}

#[test]
fn an_out_of_range_typed_option_is_reported_by_name() {
    let err = ipopt::solve(&mut Hs071::default(), &Options::new().tol(-1.0), None).unwrap_err();
    assert!(
        matches!(&err, SolveError::InvalidOption { name, .. } if name == "tol"),
        "{err:?}"
    );
    assert!(err.to_string().contains("`tol`"), "{err}");
    assert!(err.to_string().contains("= -1 (out of its range)"), "{err}");
}

/// Each reason is told apart (the session checks IPOPT's registry before
/// setting an option, so IPOPT prints nothing of its own about it).
#[test]
fn a_wrongly_typed_or_valued_option_says_which() {
    let reason = |opts: Options| match ipopt::solve(&mut Hs071::default(), &opts, None) {
        Err(SolveError::InvalidOption { reason, .. }) => reason,
        other => panic!("expected InvalidOption, got {other:?}"),
    };
    assert_eq!(
        reason(Options::new().raw("max_iter", "100")),
        "it does not take a text"
    );
    assert_eq!(
        reason(Options::new().raw("mu_strategy", 3.0)),
        "it does not take a number"
    );
    assert_eq!(
        reason(Options::new().raw("tol", 3)),
        "it does not take an integer"
    );
    assert_eq!(
        reason(Options::new().raw("mu_strategy", "fast")),
        "not one of its values"
    );
    assert_eq!(
        reason(Options::new().raw("print_level", 13)),
        "out of its range"
    );
    // The valid settings of each kind still pass.
    let ok = Options::new()
        .raw("max_iter", 50)
        .raw("mu_strategy", "adaptive")
        .raw("tol", 1e-7);
    assert!(ipopt::solve(&mut Hs071::default(), &ok, None)
        .unwrap()
        .status
        .is_success());
}

fn definition_error(p: &mut Hs071, opts: &Options) -> DefinitionError {
    match ipopt::solve(p, opts, None) {
        Err(SolveError::InvalidSizes { reason }) => reason,
        other => panic!("expected InvalidSizes, got {other:?}"),
    }
}

#[test]
fn a_jacobian_entry_outside_the_matrix_is_refused_before_ipopt() {
    let mut p = Hs071 {
        jac_col_override: Some(4),
        ..Default::default()
    };
    let reason = definition_error(&mut p, &Options::new());
    assert_eq!(
        reason,
        DefinitionError::IndexOutOfRange {
            structure: "Jacobian",
            entry: 7,
            row: 1,
            col: 4,
            num_rows: 2,
            num_cols: 4
        }
    );
    assert_eq!(p.calls, [0; 5], "IPOPT never evaluated anything");
    let mut p = Hs071 {
        jac_col_override: Some(-1),
        ..Default::default()
    };
    assert!(matches!(
        definition_error(&mut p, &Options::new()),
        DefinitionError::IndexOutOfRange { col: -1, .. }
    ));
}

#[test]
fn an_upper_triangle_hessian_is_refused_unless_it_is_not_used() {
    let mut p = Hs071 {
        hessian_upper: true,
        ..Default::default()
    };
    let reason = definition_error(&mut p, &Options::new());
    assert_eq!(
        reason,
        DefinitionError::NotLowerTriangular {
            entry: 1,
            row: 0,
            col: 1
        }
    );
    assert_eq!(p.calls, [0; 5]);
    // With L-BFGS the Hessian structure is never asked for.
    let lbfgs = Options::new().hessian_approximation(HessianApproximation::LimitedMemory);
    let sol = ipopt::solve(&mut p, &lbfgs, None).unwrap();
    assert_eq!(sol.status, SolveStatus::SolveSucceeded);
}

#[test]
fn bad_bounds_and_starting_points_are_refused_before_ipopt() {
    let mut p = Hs071 {
        inverted_bounds: true,
        ..Default::default()
    };
    assert_eq!(
        definition_error(&mut p, &Options::new()),
        DefinitionError::InvertedBounds {
            what: "variable",
            index: 2,
            lower: 1.0,
            upper: 0.5
        }
    );
    let mut p = Hs071 {
        start: Some([1.0, f64::NAN, 5.0, 1.0]),
        ..Default::default()
    };
    assert!(matches!(
        definition_error(&mut p, &Options::new()),
        DefinitionError::NonFinite {
            what: "initial point",
            index: 1,
            ..
        }
    ));
    let mut p = Hs071 {
        start: Some([1.0, 5.0, 5.0, 1.0]),
        multipliers: Some(([0.0; 4], [0.0, 0.0, f64::INFINITY, 0.0], [0.0; 2])),
        ..Default::default()
    };
    let reason = definition_error(&mut p, &Options::new());
    assert_eq!(
        reason,
        DefinitionError::NonFinite {
            what: "z_u",
            index: 2,
            value: f64::INFINITY
        }
    );
    assert_eq!(reason.to_string(), "z_u[2] = inf is not a valid number");
}

#[test]
fn the_output_file_receives_ipopts_log() {
    let path = std::env::temp_dir().join(format!("ipopt-log-test-{}.txt", std::process::id()));
    let sol = ipopt::solve(
        &mut Hs071::default(),
        &Options::new().output_file(&path),
        None,
    )
    .unwrap();
    assert_eq!(sol.status, SolveStatus::SolveSucceeded);
    let log = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(log.contains("EXIT: Optimal Solution Found."), "{log}");
}

#[test]
fn the_version_is_the_one_pkg_config_reports() {
    let reported = std::process::Command::new("pkg-config")
        .args(["--modversion", "ipopt"])
        .output();
    match reported {
        Ok(out) if out.status.success() => {
            assert_eq!(
                ipopt::ipopt_version(),
                String::from_utf8_lossy(&out.stdout).trim()
            )
        }
        _ => assert!(ipopt::ipopt_version().starts_with("3.")),
    }
}

#[test]
fn a_nested_solve_from_a_callback_is_refused_not_deadlocked() {
    let mut nested = |_: &IterationInfo| {
        let _ = ipopt::solve(&mut ipopt::Hs071, &Options::new(), None);
        true
    };
    match ipopt::solve(&mut Hs071::default(), &Options::new(), Some(&mut nested)) {
        Err(SolveError::CallbackPanicked {
            callback, message, ..
        }) => {
            assert_eq!(callback, "intermediate");
            assert!(message.contains("not reentrant"), "{message}");
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
    // The lock and the flag are released: the next solve works.
    let sol = ipopt::solve(&mut ipopt::Hs071, &Options::new(), None).unwrap();
    assert!(sol.status.is_success());
}

#[test]
fn a_panic_with_a_non_string_payload_is_reported_too() {
    let mut odd = |_: &IterationInfo| -> bool { std::panic::panic_any(42_u32) };
    match ipopt::solve(&mut Hs071::default(), &Options::new(), Some(&mut odd)) {
        Err(SolveError::CallbackPanicked {
            callback, message, ..
        }) => {
            assert_eq!(callback, "intermediate");
            assert_eq!(message, "panic with a non-string payload");
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
}
