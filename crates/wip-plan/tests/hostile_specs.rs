//! Hostile specs and settings: out-of-range time limits and
//! coordinates, refused and malformed IPOPT options, a time limit or an
//! interrupt during the set-up. Errors, never panics; nothing solved.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use wip_plan::{PlanError, PlanSettings, Spec};

const STRAIGHT: &str = include_str!("../../../examples/straight-run.json");

fn edited(f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(STRAIGHT).unwrap();
    f(&mut v);
    v.to_string()
}

fn err(text: &str) -> String {
    match Spec::from_json_str(text, Path::new(".")) {
        Ok(_) => panic!("spec accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

// Item 1: a time limit too large for a Duration was a panic.
#[test]
fn time_limits_out_of_range_are_errors_not_panics() {
    for t in [1e20, 1e7, f64::MAX] {
        let e = err(&edited(|v| {
            v["solver"] = serde_json::json!({ "time_limit": t })
        }));
        assert!(
            e.contains("solver.time_limit") && e.contains("up to 1e6"),
            "{e}"
        );
    }
    // Set after validation (a library caller, the command line's override): refused by the solve.
    let spec = Spec::from_json_str(STRAIGHT, Path::new(".")).unwrap();
    let settings = PlanSettings {
        time_limit: Some(1e20),
        ..Default::default()
    };
    let e = wip_plan::solve(&spec, &settings, None).unwrap_err();
    assert!(e.to_string().contains("solver.time_limit"), "{e}");
    let mut spec = spec;
    spec.solver.time_limit = Some(f64::INFINITY);
    assert!(wip_plan::solver_setup(&spec, false, 0).is_err());
    spec.solver.time_limit = Some(2.5);
    let setup = wip_plan::solver_setup(&spec, false, 0).unwrap();
    assert_eq!(
        setup.time_limit,
        Some(std::time::Duration::from_millis(2500))
    );
}

// Item 6: options that read or write files are refused, with the reason;
// an uninstalled linear solver and a duplicate name are bad input.
#[test]
fn file_options_uninstalled_solvers_and_duplicates_are_refused() {
    for (name, value, want) in [
        (
            "output_file",
            serde_json::json!("/tmp/x.log"),
            "write a file",
        ),
        ("file_print_level", serde_json::json!(5), "output_file"),
        (
            "option_file_name",
            serde_json::json!("/etc/passwd"),
            "read options",
        ),
        (
            "pardisolib",
            serde_json::json!("/tmp/evil.so"),
            "shared library",
        ),
        (
            "hsllib",
            serde_json::json!("/tmp/evil.so"),
            "shared library",
        ),
        (
            "linear_solver",
            serde_json::json!("ma57"),
            "only the installed solvers",
        ),
        ("tol", serde_json::json!(true), "takes a number"),
    ] {
        let e = err(&edited(|v| {
            v["solver"] = serde_json::json!({ "options": { name: value } })
        }));
        assert!(e.contains(&format!("solver.options.{name}")), "{e}");
        assert!(e.contains(want), "{want}: {e}");
    }
    // The recorded options of a plan name no file: accepted.
    let ok = edited(|v| {
        v["solver"] =
            serde_json::json!({ "options": { "option_file_name": "", "linear_solver": "mumps" } })
    });
    let spec = Spec::from_json_str(&ok, Path::new(".")).unwrap();
    assert_eq!(spec.solver.options.len(), 2);
    let text = STRAIGHT.replacen(
        "\"h\"",
        r#""solver": {"options": {"tol": 1e-3, "tol": 1e-9}}, "h""#,
        1,
    );
    let e = err(&text);
    assert!(e.contains("duplicate option `tol`"), "{e}");
    // Refused even when set after validation.
    let mut spec = Spec::from_json_str(STRAIGHT, Path::new(".")).unwrap();
    spec.solver
        .options
        .insert("output_file".into(), serde_json::json!("/tmp/leak.txt"));
    let e = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap_err();
    assert!(matches!(e, PlanError::Spec(_)), "{e}");
}

// Item 9: poses far away are refused before solving.
#[test]
fn absurd_coordinates_are_refused() {
    for (field, value) in [("x", 1e308), ("y", -2e6)] {
        let e = err(&edited(|v| {
            v["start"][field] = serde_json::json!(value);
            v["goal"][field] = serde_json::json!(value);
        }));
        assert!(
            e.contains(&format!("start.{field}")) && e.contains("1e6 m"),
            "{e}"
        );
    }
    let e =
        err(&edited(
            |v| v["waypoints"] = serde_json::json!([{"t": 1, "x": 0.1, "y": 0, "theta": 1e300}]),
        ));
    assert!(e.contains("waypoints[0].theta") && e.contains("rad"), "{e}");
    // The edge of the range is fine.
    Spec::from_json_str(
        &edited(|v| {
            v["start"]["x"] = serde_json::json!(1e6);
            v["goal"]["x"] = serde_json::json!(1e6);
        }),
        Path::new("."),
    )
    .unwrap();
}

/// A 20000-step horizon: its set-up takes far longer than a microsecond.
fn long_spec() -> Spec {
    Spec::from_json_str(
        r#"{"h": 0.001, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 20, "x": 2, "y": 0, "theta": 0}, "init": "interpolate"}"#,
        Path::new("."),
    )
    .unwrap()
}

// Item 8: the time limit covers the set-up before iteration 0, and an
// interrupt before the solve starts stops it there.
#[test]
fn the_time_limit_and_an_interrupt_cover_the_set_up() {
    let spec = long_spec();
    let settings = PlanSettings {
        time_limit: Some(1e-6),
        ..Default::default()
    };
    let started = std::time::Instant::now();
    match wip_plan::solve(&spec, &settings, None) {
        Err(PlanError::Stopped {
            interrupted: false,
            reason,
            ..
        }) => assert!(reason.contains("time limit"), "{reason}"),
        other => panic!("expected a stop during the set-up, got {other:?}"),
    }
    assert!(started.elapsed().as_secs_f64() < 5.0);
    let settings = PlanSettings {
        interrupt: Some(Arc::new(AtomicBool::new(true))),
        ..Default::default()
    };
    match wip_plan::solve(&spec, &settings, None) {
        Err(
            e @ PlanError::Stopped {
                interrupted: true, ..
            },
        ) => assert!(e.to_string().contains("no iterate to save"), "{e}"),
        other => panic!("expected an interrupted set-up, got {other:?}"),
    }
}

// Item 8: the last accepted iterate is shared while the solve runs (the
// command line's second Ctrl-C saves it without waiting).
#[test]
fn the_last_iterate_is_shared_during_the_solve() {
    let spec = Spec::from_json_str(STRAIGHT, Path::new(".")).unwrap();
    let last = wip_plan::LastIterate::new();
    assert!(last.get().is_none());
    let settings = PlanSettings {
        last_iterate: Some(last.clone()),
        ..Default::default()
    };
    let plan = wip_plan::solve(&spec, &settings, None).unwrap();
    assert!(plan.converged);
    let (iteration, z) = last.get().expect("an iterate was recorded");
    assert_eq!(iteration, plan.iterations);
    assert_eq!(z.len(), spec.layout().n_vars());
}

// A number reaches IPOPT with the option's own type: `"obj_scaling_factor":
// 100` was refused as an integer for a real option, `"max_iter": 500.0` as a
// real number for an integer one.
#[test]
fn numbers_reach_ipopt_with_the_options_own_type() {
    let solved = |options: serde_json::Value| {
        let text = edited(|v| v["solver"] = serde_json::json!({ "options": options }));
        let spec = Spec::from_json_str(&text, Path::new(".")).unwrap();
        wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap()
    };
    let plan = solved(serde_json::json!({ "obj_scaling_factor": 100, "max_iter": 40.0 }));
    assert!(plan.converged, "{}", plan.message);
    let recorded = |name: &str| {
        plan.options
            .iter()
            .rev()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(recorded("obj_scaling_factor").as_deref(), Some("1e2"));
    assert_eq!(recorded("max_iter").as_deref(), Some("40"));
    // A limit of 3 iterations given as 3.0 stops the solve there.
    let stopped = solved(serde_json::json!({ "max_iter": 3.0 }));
    assert!(
        !stopped.converged && stopped.iterations == 3,
        "{}",
        stopped.status
    );
    for (value, want) in [
        (serde_json::json!(2.5), "integer option"),
        (
            serde_json::json!(4294967296_i64),
            "outside its range 0 to 2^31 − 1",
        ),
    ] {
        let e = err(&edited(|v| {
            v["solver"] = serde_json::json!({ "options": { "max_iter": value } })
        }));
        assert!(
            e.contains("solver.options.max_iter") && e.contains(want),
            "{e}"
        );
    }
    // Any number for a real option, large or whole.
    let text = edited(|v| {
        v["solver"] =
            serde_json::json!({ "options": { "acceptable_obj_change_tol": 4294967296_i64 } })
    });
    assert!(Spec::from_json_str(&text, Path::new(".")).is_ok());
}
