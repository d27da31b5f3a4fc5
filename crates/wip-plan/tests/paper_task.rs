//! The paper's task (fig. 9) end to end: both models solve it, share their
//! optimum, warm starts work, and the plan replays through the explicit model.

use std::path::Path;
use std::sync::OnceLock;
use wip_plan::{Formulation, InitKind, Plan, PlanSettings, Spec};

fn paper_spec() -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper-4-waypoints.json");
    Spec::from_file(&path).expect("the paper's spec parses")
}

fn solve_with(model: Formulation, init: Option<InitKind>) -> Plan {
    let settings = PlanSettings {
        model: Some(model),
        init,
        ..Default::default()
    };
    wip_plan::solve(&paper_spec(), &settings, None).expect("the solve runs")
}

/// The explicit and implicit solutions, solved once for all tests of this file.
fn solutions() -> &'static (Plan, Plan) {
    static CELL: OnceLock<(Plan, Plan)> = OnceLock::new();
    CELL.get_or_init(|| {
        let explicit = solve_with(Formulation::Explicit, None);
        let implicit = solve_with(Formulation::Implicit, None);
        eprintln!(
            "{:<10} {:>6} {:>9} {:>9} {:>14} {:>10}",
            "model", "iters", "solve s", "funcs s", "objective", "max res"
        );
        for p in [&explicit, &implicit] {
            eprintln!(
                "{:<10} {:>6} {:>9.3} {:>9.4} {:>14.8e} {:>10.1e}",
                p.model,
                p.iterations,
                p.solve_seconds,
                p.function_seconds,
                p.objective,
                p.max_dynamics_residual
            );
        }
        (explicit, implicit)
    })
}

fn temp_plan(plan: &Plan, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("wip-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string(plan).unwrap()).unwrap();
    path
}

#[test]
fn both_models_solve_the_paper_task_to_tolerance() {
    let (e, i) = solutions();
    for p in [e, i] {
        assert!(
            p.converged,
            "{} model: {} — {}",
            p.model, p.status, p.message
        );
        assert_eq!(p.status, wip_plan::Termination::Solved);
        assert!(
            p.max_dynamics_residual < 1e-7,
            "{}: residual {}",
            p.model,
            p.max_dynamics_residual
        );
        assert!(
            p.max_bound_violation < 1e-7,
            "{}: bound violation {}",
            p.model,
            p.max_bound_violation
        );
        // Waypoints are hard constraints (the seed's code made them soft penalties).
        for w in &p.waypoints {
            let s = p.states[w.node];
            assert!(
                (s[0] - w.x).abs() < 1e-9 && (s[1] - w.y).abs() < 1e-9,
                "{} misses node {}",
                p.model,
                w.node
            );
            if let Some(th) = w.theta {
                assert!((s[2] - th).abs() < 1e-9);
            }
        }
        // Goal upright at rest.
        let last = p.states.last().unwrap();
        assert!(last[3].abs() < 1e-9 && last[6..].iter().all(|v| v.abs() < 1e-9));
    }
}

#[test]
fn both_models_reach_the_same_optimum() {
    let (e, i) = solutions();
    // The explicit step solves the implicit equation exactly (MODEL.md), so the
    // two NLPs have the same feasible set and the same optima; from the same
    // initial guess they reach the same local one.
    let rel = (e.objective - i.objective).abs() / e.objective;
    assert!(rel < 1e-5, "objectives {} vs {}", e.objective, i.objective);
}

#[test]
fn warm_starting_the_explicit_nlp_from_the_implicit_solution_converges_at_once() {
    let (e, i) = solutions();
    let path = temp_plan(i, "implicit.json");
    let warm = solve_with(Formulation::Explicit, Some(InitKind::Plan(path)));
    assert!(warm.converged, "{}", warm.message);
    assert!(warm.iterations <= 10, "{} iterations", warm.iterations);
    let rel = (warm.objective - e.objective).abs() / e.objective;
    assert!(
        rel < 1e-6,
        "objective {} vs {}",
        warm.objective,
        e.objective
    );
}

#[test]
fn resolving_a_spec_from_its_own_plan_takes_at_most_five_iterations() {
    let (e, _) = solutions();
    let path = temp_plan(e, "explicit.json");
    let warm = solve_with(Formulation::Explicit, Some(InitKind::Plan(path)));
    assert!(warm.converged, "{}", warm.message);
    assert!(warm.iterations <= 5, "{} iterations", warm.iterations);
}

#[test]
fn moving_a_waypoint_by_10_cm_warm_starts_in_far_fewer_iterations_than_cold() {
    let (e, _) = solutions();
    let path = temp_plan(e, "explicit-for-move.json");
    let mut raw = paper_spec().raw;
    raw.waypoints[1].x += 0.1;
    let moved = Spec::from_raw(raw, Path::new(".")).unwrap();
    let cold = wip_plan::solve(&moved, &PlanSettings::default(), None).unwrap();
    let warm_settings = PlanSettings {
        init: Some(InitKind::Plan(path)),
        ..Default::default()
    };
    let warm = wip_plan::solve(&moved, &warm_settings, None).unwrap();
    assert!(cold.converged && warm.converged);
    eprintln!(
        "moved waypoint: cold {} iterations, warm {}",
        cold.iterations, warm.iterations
    );
    assert!(
        2 * warm.iterations <= cold.iterations,
        "warm {} vs cold {}",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn the_replayed_plan_matches_the_planned_states_over_the_first_half_second() {
    let (e, _) = solutions();
    let r = wip_plan::replay(e, 0.01).unwrap();
    let nodes = (0.5 / e.h).round() as usize;
    for k in 0..=nodes {
        assert!(
            r.state_deviation[k] < 1e-6,
            "node {k}: deviation {}",
            r.state_deviation[k]
        );
    }
    // ... and then drifts: the robot is open-loop unstable (the paper's fig. 11).
    let drift = r
        .first_exceeds
        .expect("the open-loop replay drifts past 1 cm");
    eprintln!("replay first deviates by 1 cm at t = {drift} s");
    assert!(drift > 0.5);
}

#[test]
fn the_plan_records_its_iterate_history() {
    let (e, _) = solutions();
    let h = &e.history;
    // Iteration 0 is the initial point.
    assert_eq!(h.iter.len(), e.iterations + 1);
    assert_eq!(h.iter.first(), Some(&0));
    assert!(
        *h.inf_pr.last().unwrap() <= 1e-8,
        "last primal infeasibility {}",
        h.inf_pr.last().unwrap()
    );
    assert!(h.inf_pr[0] > 1e-3, "the initial guess is not feasible yet");
}

#[test]
fn warm_starts_from_plans_in_memory_need_no_file() {
    let (e, i) = solutions();
    // The spec says nothing of a warm start: solve_from overrides its init.
    let same = wip_plan::solve_from(&paper_spec(), &PlanSettings::default(), e, None).unwrap();
    assert!(same.converged, "{}", same.message);
    assert!(same.iterations <= 5, "{} iterations", same.iterations);
    assert_eq!(same.init, Some(InitKind::Plan(wip_plan::IN_MEMORY.into())));
    // Across models: the implicit solution's multipliers are mapped.
    let across = wip_plan::solve_from(&paper_spec(), &PlanSettings::default(), i, None).unwrap();
    assert!(
        across.converged && across.iterations <= 10,
        "{}",
        across.iterations
    );
    // A plan of another horizon is refused, naming the mismatch.
    let short = Spec::builder(0.05)
        .start(1.0, 1.0, 0.0)
        .goal(2.0, 1.5, 1.0, 0.0)
        .build()
        .unwrap();
    let err = wip_plan::solve_from(&short, &PlanSettings::default(), e, None).unwrap_err();
    assert!(err.to_string().contains("N = 160 steps"), "{err}");
}

#[test]
fn a_spec_built_in_code_equals_the_same_spec_read_from_json() {
    let file = paper_spec();
    let mut b = Spec::builder(file.h).start(
        file.poses[0].x,
        file.poses[0].y,
        file.poses[0].theta.unwrap(),
    );
    for p in &file.poses[1..file.poses.len() - 1] {
        b = b.waypoint(p.t, p.x, p.y, p.theta);
    }
    let g = file.poses.last().unwrap();
    let built = b
        .goal(g.t, g.x, g.y, g.theta.unwrap())
        .bounds(file.bounds)
        .solver(file.solver.clone())
        .build()
        .unwrap();
    assert_eq!(built.poses, file.poses);
    assert_eq!(built.start_state, file.start_state);
    let (a, b) = (
        wip_plan::solve(&built, &PlanSettings::default(), None).unwrap(),
        &solutions().0,
    );
    assert_eq!(a.states, b.states, "the same problem gives the same plan");
}

#[test]
fn the_objective_scaling_changes_the_iterations_not_the_optimum() {
    let (explicit, _) = solutions();
    // IPOPT's iteration 0 is the guess moved slightly into the bounds.
    let f0 = explicit.history.objective[0];
    let scale = explicit
        .options
        .iter()
        .find(|(k, _)| k == "obj_scaling_factor")
        .map(|(_, v)| v.parse::<f64>().unwrap())
        .expect("the plan records the factor");
    assert!(
        (scale * f0 / wip_plan::OBJECTIVE_TARGET - 1.0).abs() < 1e-2,
        "scale {scale}, f0 {f0}"
    );
    // The same solve as IPOPT sees it without the factor.
    let mut spec = paper_spec();
    spec.solver
        .options
        .insert("obj_scaling_factor".into(), serde_json::json!(1.0));
    let unscaled = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(unscaled.converged, "{}", unscaled.message);
    eprintln!(
        "scaled by {scale:.1}: {} iterations; unscaled: {}",
        explicit.iterations, unscaled.iterations
    );
    assert!(
        (unscaled.objective - explicit.objective).abs() <= 1e-9 * explicit.objective,
        "scaled {:.12e}, unscaled {:.12e}",
        explicit.objective,
        unscaled.objective
    );
    let worst = explicit
        .states
        .iter()
        .zip(&unscaled.states)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "states differ by {worst:.2e}");
    assert!(
        explicit.iterations < unscaled.iterations,
        "scaled {} iterations, unscaled {}",
        explicit.iterations,
        unscaled.iterations
    );
    // Objectives of 5 or more, zero and non-finite ones are left alone.
    assert_eq!(wip_plan::objective_scale(8.0), Some(1.0));
    assert_eq!(wip_plan::objective_scale(0.0), None);
    assert_eq!(wip_plan::objective_scale(f64::NAN), None);
    assert_eq!(
        wip_plan::objective_scale(1e-12),
        Some(wip_plan::MAX_OBJECTIVE_SCALE)
    );
}
