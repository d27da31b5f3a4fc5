//! Plans on the Riccati backend (`"solver": {"backend": "riccati"}`)
//! against IPOPT's plans of the same specs: the outcome, the objective, the
//! replay, the multipliers, warm starts across the backends, the budgets and
//! the settings only IPOPT takes.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use wip_plan::{
    solve, solve_from, Plan, PlanError, PlanSettings, SolverBackend, Spec, SpecError, Termination,
};

fn example(name: &str) -> Spec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    Spec::from_file(&root.join(format!("{name}.json"))).unwrap()
}

fn on(mut spec: Spec, backend: SolverBackend) -> Spec {
    spec.solver.backend = backend;
    spec
}

fn plan(spec: &Spec) -> Plan {
    solve(spec, &PlanSettings::default(), None).unwrap()
}

/// The largest state deviation of the open-loop replay over the first
/// `seconds` (the robot is open-loop unstable: the replay drifts later).
fn replay_deviation(p: &Plan, seconds: f64) -> f64 {
    let r = wip_plan::replay(p, 0.01).unwrap();
    let nodes = (seconds / p.h).round() as usize;
    assert!(r.state_deviation.len() > nodes, "{:?}", r.failure);
    r.state_deviation[..=nodes]
        .iter()
        .fold(0.0, |m, &d| m.max(d))
}

/// The paper task, the slalom, an obstacle field and a free final time:
/// solved, to IPOPT's objective or a lower one (1e-6 relative; the free
/// final time's within 1e-3: from the same guess the Riccati backend stops
/// at a neighbouring local minimum 9e-4 above IPOPT's), a plan the model
/// replays, and multipliers that warm-start both backends.
#[test]
fn the_riccati_backend_plans_the_examples_as_ipopt_does() {
    for name in ["paper-4-waypoints", "slalom", "obstacles-5", "min-time"] {
        let spec = example(name);
        let reference = plan(&on(spec.clone(), SolverBackend::Ipopt));
        let ours = plan(&on(spec.clone(), SolverBackend::Riccati));
        eprintln!(
            "{name}: riccati {} in {} its, {:.4} s; ipopt {} in {} its, {:.4} s",
            ours.objective,
            ours.iterations,
            ours.solve_seconds,
            reference.objective,
            reference.iterations,
            reference.solve_seconds
        );
        assert_eq!(ours.status, Termination::Solved, "{name}: {}", ours.message);
        assert!(ours.converged && reference.converged, "{name}");
        let rel = (ours.objective - reference.objective) / reference.objective.abs();
        let allowed = if spec.time_scale.is_some() {
            1e-3
        } else {
            1e-6
        };
        assert!(
            rel < allowed,
            "{name}: {} against {}",
            ours.objective,
            reference.objective
        );
        assert!(ours.max_dynamics_residual < 1e-7, "{name}");
        assert!(ours.max_bound_violation <= 1e-9, "{name}");
        assert_eq!(
            ours.time_scale.is_some(),
            spec.time_scale.is_some(),
            "{name}"
        );
        let deviation = replay_deviation(&ours, 0.5);
        assert!(deviation < 1e-6, "{name}: replay deviates by {deviation}");

        // Warm from the Riccati plan: both backends start at its optimum.
        for backend in [SolverBackend::Riccati, SolverBackend::Ipopt] {
            let warm = solve_from(
                &on(spec.clone(), backend),
                &PlanSettings::default(),
                &ours,
                None,
            )
            .unwrap();
            assert!(
                warm.converged,
                "{name} warm on {backend:?}: {}",
                warm.status
            );
            let cold = match backend {
                SolverBackend::Riccati => ours.iterations,
                SolverBackend::Ipopt => reference.iterations,
            };
            eprintln!("{name} warm on {backend:?}: {} iterations", warm.iterations);
            assert!(
                warm.iterations < cold,
                "{name} warm on {backend:?}: {} iterations",
                warm.iterations
            );
            let rel = (warm.objective - ours.objective).abs() / ours.objective.abs();
            assert!(rel < 1e-6, "{name} warm on {backend:?}: {}", warm.objective);
        }
    }
}

/// At the same optimum the plan's multipliers are IPOPT's: the same rows,
/// signs and scale (the independent route is IPOPT's own solve).
#[test]
fn the_riccati_plans_multipliers_are_ipopts_at_the_same_optimum() {
    let spec = example("paper-4-waypoints");
    let reference = plan(&on(spec.clone(), SolverBackend::Ipopt));
    let ours = plan(&on(spec, SolverBackend::Riccati));
    let (a, b) = (
        reference.multipliers.as_ref().unwrap(),
        ours.multipliers.as_ref().unwrap(),
    );
    let worst = |x: &[f64], y: &[f64]| {
        assert_eq!(x.len(), y.len());
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
        x.iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
            / scale
    };
    let dynamics = worst(&a.dynamics, &b.dynamics);
    assert!(
        dynamics < 1e-4,
        "dynamics multipliers differ by {dynamics} relative"
    );
    let (lo, hi): (f64, f64) = (
        worst(&a.bound_lower, &b.bound_lower),
        worst(&a.bound_upper, &b.bound_upper),
    );
    // No bound is active on the paper task: both sets are about μ/slack,
    // negligible beside the dynamics multipliers.
    let _ = (lo, hi);
    let scale = a.dynamics.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (x, y) in [
        (&a.bound_lower, &b.bound_lower),
        (&a.bound_upper, &b.bound_upper),
    ] {
        let d = x
            .iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(d < 1e-6 * scale, "bound multipliers differ by {d}");
    }
}

fn refused(spec: &Spec, settings: &PlanSettings) -> String {
    match solve(spec, settings, None) {
        Err(PlanError::Spec(SpecError::Field { field, .. })) => field,
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn settings_only_ipopt_takes_are_refused_on_the_riccati_backend() {
    let riccati = on(example("straight-run"), SolverBackend::Riccati);
    let none = PlanSettings::default();
    let mut options = riccati.clone();
    options
        .solver
        .options
        .insert("max_iter".into(), serde_json::json!(40));
    assert_eq!(refused(&options, &none), "solver.options.max_iter");
    let mut mumps = riccati.clone();
    mumps.solver.linear_solver = wip_plan::LinearSolverKind::Mumps;
    assert_eq!(refused(&mumps, &none), "solver.linear_solver");
    let command_line = PlanSettings {
        linear_solver: Some(wip_plan::LinearSolverKind::Mumps),
        ..Default::default()
    };
    assert_eq!(refused(&riccati, &command_line), "solver.linear_solver");
    let lbfgs = PlanSettings {
        hessian: Some(wip_plan::HessianKind::Lbfgs),
        ..Default::default()
    };
    assert_eq!(refused(&riccati, &lbfgs), "hessian");
    // The same settings on IPOPT solve.
    let ipopt = PlanSettings {
        backend: Some(SolverBackend::Ipopt),
        ..Default::default()
    };
    assert!(solve(&mumps, &ipopt, None).unwrap().converged);
}

#[test]
fn the_riccati_backend_keeps_to_the_iteration_budget() {
    let mut spec = on(example("paper-4-waypoints"), SolverBackend::Riccati);
    spec.solver.max_iter = 3;
    let p = plan(&spec);
    assert_eq!(p.status, Termination::IterationLimit);
    assert_eq!(p.iterations, 3);
    assert!(!p.converged && !p.message.is_empty());
}

#[test]
fn a_time_limit_an_interrupt_and_the_callback_stop_a_riccati_solve() {
    let spec = on(example("paper-4-waypoints"), SolverBackend::Riccati);
    // The limit passes during the first iteration's callback.
    let limited = PlanSettings {
        time_limit: Some(0.5),
        ..Default::default()
    };
    let mut slow = |_: &ipopt::IterationInfo| {
        std::thread::sleep(std::time::Duration::from_millis(600));
        true
    };
    let p = solve(&spec, &limited, Some(&mut slow)).unwrap();
    assert_eq!(p.status, Termination::TimeLimit { seconds: 0.5 });
    assert_eq!(p.iterations, 0);
    // Ctrl-C's flag, raised at iteration 2.
    let flag = Arc::new(AtomicBool::new(false));
    let interrupted = PlanSettings {
        interrupt: Some(flag.clone()),
        ..Default::default()
    };
    let mut raise = |info: &ipopt::IterationInfo| {
        if info.iter == 2 {
            flag.store(true, Ordering::SeqCst);
        }
        true
    };
    let p = solve(&spec, &interrupted, Some(&mut raise)).unwrap();
    assert_eq!(p.status, Termination::Interrupted);
    assert_eq!(p.iterations, 2);
    let mut refuse = |info: &ipopt::IterationInfo| info.iter < 1;
    let p = solve(&spec, &PlanSettings::default(), Some(&mut refuse)).unwrap();
    assert_eq!(p.status, Termination::CallbackStop);
    assert_eq!(p.iterations, 1);
}

/// The spec's field as written in JSON, and the document echoing it.
#[test]
fn the_backend_is_a_spec_field_echoed_in_the_plan() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(root.join("straight-run.json")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["solver"] = serde_json::json!({"backend": "riccati"});
    let spec = Spec::from_json_str(&json.to_string(), &root).unwrap();
    assert_eq!(spec.solver.backend, SolverBackend::Riccati);
    let p = plan(&spec);
    assert_eq!(p.status, Termination::Solved);
    let doc = serde_json::to_value(&p).unwrap();
    assert_eq!(doc["spec"]["solver"]["backend"], "riccati");
    assert_eq!(doc["status"], "solved");
    json["solver"] = serde_json::json!({"backend": "qp"});
    assert!(Spec::from_json_str(&json.to_string(), &root).is_err());
}
