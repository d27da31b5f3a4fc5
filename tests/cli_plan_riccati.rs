//! `wip plan --solver riccati` and `"solver": {"backend": "riccati"}`: the
//! plan of the Riccati backend against IPOPT's from the command line, a
//! warm start across the backends, and the settings only IPOPT takes refused.

mod common;
use common::{assert_bad_input, example, scratch, stderr, wip};

use std::path::Path;
use wip_format::Termination;

fn plan(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    wip()
        .arg("plan")
        .arg(spec)
        .arg("--quiet")
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn solved(spec: &Path, out: &Path, extra: &[&str]) -> wip_format::Plan {
    let run = plan(spec, out, extra);
    assert!(run.status.success(), "{}", stderr(&run));
    wip_format::read_plan(out).unwrap()
}

#[test]
fn the_solver_flag_and_the_spec_field_plan_on_the_riccati_backend() {
    let dir = scratch("riccati-cli");
    for name in ["paper-4-waypoints", "slalom", "obstacles-5", "min-time"] {
        let spec = example(&format!("{name}.json"));
        let ipopt = solved(&spec, &dir.join(format!("{name}-ipopt.json")), &[]);
        let flag_out = dir.join(format!("{name}-riccati.json"));
        let by_flag = solved(&spec, &flag_out, &["--solver", "riccati"]);
        assert_eq!(by_flag.status, Termination::Solved, "{name}");
        // A free final time may stop at a neighbouring local minimum (see
        // crates/wip-plan/tests/riccati_plans.rs).
        let allowed = if name == "min-time" { 1e-3 } else { 1e-6 };
        let rel = (by_flag.objective - ipopt.objective) / ipopt.objective.abs();
        assert!(
            rel < allowed,
            "{name}: {} against {}",
            by_flag.objective,
            ipopt.objective
        );

        // The same through the spec's field.
        let mut json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&spec).unwrap()).unwrap();
        json["solver"]["backend"] = "riccati".into();
        let written = dir.join(format!("{name}-riccati-spec.json"));
        std::fs::write(&written, json.to_string()).unwrap();
        let by_field = solved(&written, &dir.join(format!("{name}-field.json")), &[]);
        assert_eq!(by_field.status, Termination::Solved, "{name}");
        assert_eq!(by_field.states, by_flag.states, "{name}: same solve");

        // The plan replays as the model steps.
        let replay = wip().arg("replay").arg(&flag_out).output().unwrap();
        assert!(replay.status.success(), "{}", stderr(&replay));

        // Warm from the Riccati plan on IPOPT.
        let init = format!("{}", flag_out.display());
        let warm = solved(
            &spec,
            &dir.join(format!("{name}-warm.json")),
            &["--init", &init],
        );
        assert!(
            warm.converged && warm.iterations < ipopt.iterations,
            "{name}"
        );
    }
}

#[test]
fn ipopt_only_settings_are_refused_with_the_riccati_backend() {
    let dir = scratch("riccati-refused");
    let spec = example("straight-run.json");
    let out = plan(
        &spec,
        &dir.join("p.json"),
        &["--solver", "riccati", "--linear-solver", "mumps"],
    );
    assert_bad_input(&out, &["solver.linear_solver"]);
    let out = plan(&spec, &dir.join("p.json"), &["--solver", "qp"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(!dir.join("p.json").exists());
}
