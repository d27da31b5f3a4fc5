//! `wip plan`'s words for its choices and the user's numbers: the linear
//! solver's one rule with a warning when the spec disagrees, a time limit as
//! given, the accepted forms of a motion, a spec's warnings even with --quiet.

mod common;

use common::{assert_bad_input, example, scratch, stderr, wip};

#[test]
fn the_command_lines_linear_solver_wins_and_a_disagreeing_spec_is_warned_of() {
    let dir = scratch("solver-rule");
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0},
            "solver": {"options": {"linear_solver": "mumps"}}}"#,
    )
    .unwrap();
    let plan = dir.join("p.json");
    let out = wip()
        .args(["plan", "-q", "--linear-solver", "builtin", "-o"])
        .arg(&plan)
        .arg(&spec)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("warning: linear solver: --linear-solver says builtin, used")
            && err.contains("solver.options.linear_solver says mumps"),
        "{err}"
    );
    let p = wip_format::read_plan(&plan).unwrap();
    let recorded = p
        .options
        .iter()
        .rev()
        .find(|(k, _)| k == "linear_solver")
        .unwrap();
    assert_eq!(recorded.1, "builtin");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_time_limit_out_of_range_is_shown_as_given() {
    let out = wip()
        .args(["plan", "-q", "--time-limit", "1000001"])
        .arg(example("straight-run.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["--time-limit", "got 1000001"]);
}

#[test]
fn a_motion_of_the_wrong_shape_names_the_accepted_forms() {
    let dir = scratch("motion");
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0, "v": [0, 1]}, "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0}}"#,
    )
    .unwrap();
    let out = wip().args(["plan", "-q"]).arg(&spec).output().unwrap();
    assert_bad_input(
        &out,
        &[
            "spec.json",
            "start.v",
            "a forward speed in m/s",
            "[vα, vφ1, vφ2]",
        ],
    );
    assert!(!stderr(&out).contains("untagged"), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--cross-model` turns the spec's `solver.cross_model` on: on the slow
/// free-time task the explicit model's own solve stops at a higher optimum
/// than the implicit model's, and with the flag the explicit plan is seeded
/// by the implicit one and reaches its objective; the plan's spec echo and
/// `init` say so.
#[test]
fn cross_model_on_the_command_line_seeds_the_explicit_model_from_the_implicit_plan() {
    let dir = scratch("cross-model");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example("free-time-slow.json")).unwrap())
            .unwrap();
    v["solver"]["cross_model"] = false.into();
    let spec = dir.join("spec.json");
    std::fs::write(&spec, v.to_string()).unwrap();
    let solve = |model: &str, cross: bool| {
        let plan = dir.join(format!("{model}-{cross}.json"));
        let mut cmd = wip();
        cmd.args(["plan", "-q", "--model", model, "-o"])
            .arg(&plan)
            .arg(&spec);
        if cross {
            cmd.arg("--cross-model");
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        wip_format::read_plan(&plan).unwrap()
    };
    let implicit = solve("implicit", false);
    let explicit = solve("explicit", false);
    assert!(explicit.objective > implicit.objective * 1.05);
    let seeded = solve("explicit", true);
    assert_eq!(seeded.model, wip_format::Formulation::Explicit);
    assert!(
        (seeded.objective - implicit.objective).abs() <= 1e-6 * implicit.objective,
        "{} against {}",
        seeded.objective,
        implicit.objective
    );
    assert_eq!(
        seeded.init,
        Some(wip_format::InitKind::Plan("(implicit model)".into()))
    );
    assert_eq!(seeded.spec.unwrap()["solver"]["cross_model"], true);
    let _ = std::fs::remove_dir_all(&dir);
}
