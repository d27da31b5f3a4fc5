//! Messages that show the user's own numbers, the forms a field accepts,
//! the objective's weights within their range, one precedence rule for the
//! linear solver, and the warning for a robot of one's own with the default
//! robot's bounds.

use std::path::Path;
use wip_plan::{LinearSolverKind, PlanSettings, SolverSource, Spec, SpecError, SpecWarning};

const STRAIGHT: &str = include_str!("../../../examples/straight-run.json");

fn edited(f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(STRAIGHT).unwrap();
    f(&mut v);
    v.to_string()
}

fn parse(text: &str) -> Result<Spec, SpecError> {
    Spec::from_json_str(text, Path::new("."))
}

fn message(text: &str) -> String {
    parse(text).expect_err("refused").to_string()
}

#[test]
fn a_time_limit_is_shown_as_given_neither_rounded_nor_in_300_digits() {
    let e = wip_plan::check_time_limit(1000001.0).unwrap_err();
    assert!(e.ends_with("got 1000001"), "{e}");
    // The smallest positive number is valid: its stop reason shows it briefly.
    let mut spec = parse(STRAIGHT).unwrap();
    spec.solver.time_limit = Some(5e-324);
    match wip_plan::solve(&spec, &PlanSettings::default(), None) {
        Err(e @ wip_plan::PlanError::Stopped { .. }) => {
            let m = e.to_string();
            assert!(m.contains("5e-324 s") && m.len() < 200, "{m}")
        }
        Ok(p) => {
            assert_eq!(
                p.status,
                wip_plan::Termination::TimeLimit { seconds: 5e-324 }
            );
            // The document's words show the limit briefly.
            let words = p.status.to_string();
            assert!(words.contains("5e-324 s") && words.len() < 100, "{words}");
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn a_goal_speed_at_the_wheel_rate_bound_is_allowed_and_one_above_shows_both_rates() {
    // 3.31 m/s = 2 rw v_max for the default robot (rw = 0.0331, v_max = 50).
    let at = edited(|v| v["goal"]["v"] = serde_json::json!(3.31));
    let spec = parse(&at).unwrap();
    let (_, rates) = *spec.pinned_rates.last().unwrap();
    assert!(
        rates.iter().all(|r| r.abs() <= spec.bounds.v_max),
        "{rates:?}"
    );
    let above = edited(|v| v["goal"]["v"] = serde_json::json!(3.3100001));
    let e = message(&above);
    assert!(
        e.contains("50.00000151057") && e.contains("v_max = 50 rad/s"),
        "{e}"
    );
}

#[test]
fn a_motion_of_the_wrong_shape_names_the_accepted_forms() {
    for bad in [
        serde_json::json!([0, 1]),
        serde_json::json!([0, 1, 2, 3]),
        serde_json::json!("fast"),
    ] {
        let e = message(&edited(|v| v["start"]["v"] = bad.clone()));
        assert!(
            e.contains("start.v")
                && e.contains("a forward speed in m/s")
                && e.contains("[vα, vφ1, vφ2]"),
            "{bad}: {e}"
        );
        assert!(!e.contains("untagged"), "{e}");
    }
    assert!(parse(&edited(|v| v["start"]["v"] = serde_json::json!([0, 1, 1]))).is_ok());
    assert!(parse(&edited(|v| v["start"]["v"] = serde_json::json!(0.5))).is_ok());
}

#[test]
fn objective_weights_are_zero_or_within_their_range() {
    let (lo, hi) = wip_plan::WEIGHT_RANGE;
    for (effort, time) in [(1e308, 1e308), (1e-300, 0.0), (hi * 10.0, 0.0), (-1.0, 0.0)] {
        let text = edited(|v| {
            v["timing"] = serde_json::json!({"free": true});
            v["objective"] = serde_json::json!({"effort": effort, "time": time});
        });
        match parse(&text) {
            Err(SpecError::Field { field, .. }) => {
                assert!(field.starts_with("objective"), "{field}")
            }
            other => panic!("{effort}, {time}: {other:?}"),
        }
    }
    for (effort, time) in [(lo, 0.0), (hi, hi), (1e-3, 1.0), (0.0, 1.0)] {
        let text = edited(|v| {
            v["timing"] = serde_json::json!({"free": true});
            v["objective"] = serde_json::json!({"effort": effort, "time": time});
        });
        assert!(parse(&text).is_ok(), "{effort}, {time}");
    }
}

#[test]
fn the_command_line_wins_the_linear_solver_and_a_disagreement_is_a_warning() {
    let with = |field: Option<&str>, option: Option<&str>| {
        let text = edited(|v| {
            let mut solver = serde_json::json!({});
            if let Some(f) = field {
                solver["linear_solver"] = f.into();
            }
            if let Some(o) = option {
                solver["options"] = serde_json::json!({ "linear_solver": o });
            }
            v["solver"] = solver;
        });
        parse(&text).unwrap()
    };
    use LinearSolverKind::{Builtin, Mumps};
    // (spec field, spec option, command line) → choice, and whether it warns.
    let cases = [
        (None, None, None, Builtin, false),
        (Some("mumps"), None, None, Mumps, false),
        (None, Some("mumps"), None, Mumps, false),
        (Some("mumps"), Some("builtin"), None, Builtin, true),
        (None, Some("mumps"), Some(Builtin), Builtin, true),
        (Some("mumps"), None, Some(Builtin), Builtin, true),
        (None, Some("builtin"), Some(Mumps), Mumps, true),
        (Some("mumps"), None, Some(Mumps), Mumps, false),
    ];
    for (field, option, cli, want, warns) in cases {
        let mut spec = with(field, option);
        let warning = wip_plan::choose_linear_solver(&mut spec, cli);
        assert_eq!(
            spec.solver.linear_solver, want,
            "{field:?} {option:?} {cli:?}"
        );
        assert!(!spec.solver.options.contains_key("linear_solver"));
        match warning {
            Some(SpecWarning::LinearSolverDisagrees { chosen, source, .. }) => {
                assert!(warns, "{field:?} {option:?} {cli:?}");
                assert_eq!(chosen, want);
                if cli.is_some() {
                    assert_eq!(source, SolverSource::CommandLine);
                }
            }
            Some(other) => panic!("{other}"),
            None => assert!(!warns, "{field:?} {option:?} {cli:?}"),
        }
        // The solve uses the same rule: the plan records the choice.
        let mut spec = with(field, option);
        let settings = PlanSettings {
            linear_solver: cli,
            ..Default::default()
        };
        settings.apply(&mut spec);
        let options = wip_plan::solver_options(&spec, false, 0).unwrap();
        assert_eq!(options.linear_solver_choice(), want.ipopt());
    }
}

#[test]
fn a_robot_of_ones_own_without_bounds_is_warned_of_the_default_robots_bounds() {
    let own = edited(|v| v["params"] = serde_json::json!({"mb": 4.0, "rw": 0.08}));
    let spec = parse(&own).unwrap();
    match spec.warnings.as_slice() {
        [SpecWarning::DefaultBounds { defaulted, .. }] => {
            assert_eq!(defaulted, &["tau_max", "v_max", "alpha_max"])
        }
        other => panic!("{other:?}"),
    }
    let partly = edited(|v| {
        v["params"] = serde_json::json!({"mb": 4.0});
        v["bounds"] = serde_json::json!({"tau_max": 1.5});
    });
    match parse(&partly).unwrap().warnings.as_slice() {
        [SpecWarning::DefaultBounds { defaulted, .. }] => {
            assert_eq!(defaulted, &["v_max", "alpha_max"])
        }
        other => panic!("{other:?}"),
    }
    // The default robot, or every bound given: nothing to say.
    assert!(parse(STRAIGHT).unwrap().warnings.is_empty());
    let all = edited(|v| {
        v["params"] = serde_json::json!({"mb": 4.0});
        v["bounds"] = serde_json::json!({"tau_max": 1.5, "v_max": 20, "alpha_max": 0.3});
    });
    assert!(parse(&all).unwrap().warnings.is_empty());
}

#[test]
fn a_failed_solve_at_a_default_bound_of_ones_own_robot_says_where_the_bound_came_from() {
    // A 4 kg robot held by the default robot's 0.1 N m cannot cover 1 m in 1 s.
    let own = r#"{"h": 0.05, "params": {"mb": 4.0, "rw": 0.08, "IByy": 0.08},
        "start": {"x": 0, "y": 0, "theta_deg": 0},
        "waypoints": [{"t": 1, "x": 1, "y": 0, "theta_deg": 0}],
        "goal": {"t": 2, "x": 1.2, "y": 0, "theta_deg": 0}}"#;
    let spec = parse(own).unwrap();
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(!plan.converged, "the default torque bound holds it");
    assert!(
        plan.message
            .contains("`bounds.tau_max` is the default 0.3 kg robot's"),
        "{}",
        plan.message
    );
}
