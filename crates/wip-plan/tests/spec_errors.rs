//! Bad specs get errors that name the field or the waypoint, and the
//! impossible is rejected before any solve.

use std::path::Path;
use wip_plan::{Spec, SpecError};

const PAPER: &str = include_str!("../../../examples/paper-4-waypoints.json");

fn parse(text: &str) -> Result<Spec, SpecError> {
    Spec::from_json_str(text, Path::new("."))
}

/// The paper's spec with one JSON edit applied by `f`.
fn edited(f: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(PAPER).unwrap();
    f(&mut v);
    v.to_string()
}

fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("spec accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_paper_task_parses_into_its_nodes() {
    let spec = parse(PAPER).unwrap();
    assert_eq!(spec.n_steps, 160);
    let nodes: Vec<usize> = spec.poses.iter().map(|p| p.node).collect();
    assert_eq!(nodes, [0, 40, 80, 120, 160]);
    let goal = spec.poses.last().unwrap();
    // Headings are continuous: −60° is −π/3, not 5π/3.
    assert!((goal.theta.unwrap() + std::f64::consts::FRAC_PI_3).abs() < 1e-15);
    assert_eq!(
        spec.start_state,
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    );
}

#[test]
fn malformed_json_names_line_and_column() {
    let e = err("{\n  \"h\": 0.05,\n  \"start\": {\"x\": 1,, }\n}");
    assert!(e.contains("line 3"), "{e}");
    assert!(e.contains("column"), "{e}");
}

#[test]
fn unknown_fields_are_named_with_their_path() {
    let e = err(&edited(|v| v["waypoints"][1]["speed"] = 3.into()));
    assert!(e.contains("waypoints[1]"), "{e}");
    assert!(e.contains("speed"), "{e}");
    let e = err(&edited(|v| v["bounds"]["tau"] = 3.into()));
    assert!(e.contains("bounds") && e.contains("tau"), "{e}");
}

#[test]
fn wrong_types_are_named() {
    let e = err(&edited(|v| v["waypoints"][2]["t"] = "six".into()));
    assert!(e.contains("waypoints[2].t"), "{e}");
}

#[test]
fn non_positive_step_is_rejected() {
    for h in [0.0, -0.05] {
        let e = err(&edited(|v| v["h"] = h.into()));
        assert!(e.contains("`h`") && e.contains("positive"), "{e}");
    }
}

#[test]
fn off_grid_waypoint_time_names_the_waypoint_and_the_grid() {
    let e = err(&edited(|v| v["waypoints"][1]["t"] = 4.01.into()));
    assert!(e.contains("waypoints[1].t"), "{e}");
    assert!(e.contains("not a multiple of h"), "{e}");
    // Within 1e-9 of the grid is accepted.
    parse(&edited(|v| v["waypoints"][1]["t"] = (4.0 + 1e-12).into())).unwrap();
}

#[test]
fn waypoint_times_must_increase_and_precede_the_goal() {
    let e = err(&edited(|v| v["waypoints"][1]["t"] = 2.0.into()));
    assert!(
        e.contains("waypoints[1].t") && e.contains("later than"),
        "{e}"
    );
    let e = err(&edited(|v| v["waypoints"][2]["t"] = 9.0.into()));
    assert!(e.contains("waypoints[2].t") && e.contains("goal"), "{e}");
}

#[test]
fn bounds_must_be_positive_and_hold_at_the_start() {
    let e = err(&edited(|v| v["bounds"]["tau_max"] = (-1.0).into()));
    assert!(e.contains("bounds.tau_max"), "{e}");
    let e = err(&edited(|v| v["start"]["alpha"] = 0.7.into()));
    assert!(e.contains("start.alpha") && e.contains("alpha_max"), "{e}");
    let e = err(&edited(|v| {
        v["start"]["v"] = serde_json::json!([0.0, 60.0, 0.0])
    }));
    assert!(e.contains("start.v[1]"), "{e}");
}

#[test]
fn heading_given_twice_or_not_at_all() {
    let e = err(&edited(|v| v["goal"]["theta"] = 1.0.into()));
    assert!(e.contains("goal") && e.contains("not both"), "{e}");
    let e = err(&edited(|v| {
        v["start"].as_object_mut().unwrap().remove("theta_deg");
    }));
    assert!(e.contains("start") && e.contains("heading"), "{e}");
}

#[test]
fn waypoints_beyond_the_wheel_speed_bound_are_rejected_before_solving() {
    // 2·rw·v_max = 2 · 0.0331 · 50 = 3.31 m/s; 10 m in 1 s is out of reach.
    let e = err(include_str!("../../../examples/unreachable.json"));
    assert!(e.contains("unreachable") && e.contains("waypoint 1"), "{e}");
    assert!(e.contains("3.31 m/s"), "{e}");
    // With a slower bound, the paper's first leg (3.6 m in 2 s) becomes impossible too.
    let e = err(&edited(|v| v["bounds"]["v_max"] = 20.0.into()));
    assert!(e.contains("waypoint 1"), "{e}");
}

#[test]
fn invalid_params_name_the_parameter() {
    let e = err(&edited(|v| {
        v["params"] = serde_json::json!({"rw": -1.0, "dw": 0.049, "mw": 0.028, "mb": 0.277, "b": 0.04867,
            "g": 9.81, "IWyy": 7.411e-6, "IWzz": 4.957e-6, "IBxx": 5.43108e-4, "IByy": 4.81457e-4, "IBzz": 1.53951e-4})
    }));
    assert!(e.contains("params") && e.contains("rw"), "{e}");
    // Far beyond 1e6 in SI units the dynamics overflow at the first
    // evaluation: the parameter is named, its value short.
    let e = err(&edited(|v| v["params"] = serde_json::json!({"mb": 1e300})));
    assert!(
        e.contains("params.mb") && e.contains("1e300") && e.contains("at most 1e6"),
        "{e}"
    );
}

#[test]
fn every_shipped_example_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let r = Spec::from_file(&path);
            if name == "unreachable.json" {
                assert!(r.is_err());
            } else {
                r.unwrap_or_else(|e| panic!("{name}: {e}"));
            }
            seen += 1;
        }
    }
    assert!(seen >= 5);
}

#[test]
fn params_may_be_a_path_relative_to_the_spec() {
    let dir = std::env::temp_dir().join(format!("wip-spec-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut p = serde_json::to_value(wip_model::Params::default()).unwrap();
    p["mb"] = 0.5.into();
    std::fs::write(dir.join("robot.json"), p.to_string()).unwrap();
    let spec_path = dir.join("spec.json");
    std::fs::write(&spec_path, edited(|v| v["params"] = "robot.json".into())).unwrap();
    let spec = Spec::from_file(&spec_path).unwrap();
    assert_eq!(spec.params.mb, 0.5);
    // A missing file is named.
    std::fs::write(&spec_path, edited(|v| v["params"] = "nowhere.json".into())).unwrap();
    let err = Spec::from_file(&spec_path).unwrap_err();
    let e = err.to_string();
    // The spec, the field, the resolved path and the system's reason, in one message.
    let resolved = dir.join("nowhere.json").display().to_string();
    assert!(
        e.starts_with(&format!("{}: field `params`", spec_path.display()))
            && e.contains(&resolved)
            && e.contains("No such file"),
        "{e}"
    );
    assert!(matches!(err.inner(), SpecError::Referenced { field, .. } if field == "params"));
}

#[test]
fn the_bounds_a_spec_file_leaves_out_are_listed() {
    let with = |bounds: serde_json::Value| {
        parse(&edited(|v| match bounds {
            serde_json::Value::Null => {
                v.as_object_mut().unwrap().remove("bounds");
            }
            b => v["bounds"] = b,
        }))
        .unwrap()
        .bounds_defaulted
    };
    assert_eq!(
        with(serde_json::Value::Null),
        ["tau_max", "v_max", "alpha_max"]
    );
    assert_eq!(
        with(serde_json::json!({"v_max": 40})),
        ["tau_max", "alpha_max"]
    );
    assert!(with(serde_json::json!({"tau_max": 0.2, "v_max": 40, "alpha_max": 0.4})).is_empty());
}
