//! Plans around obstacles: every constraint is checked on the written plan
//! by code that shares nothing with the NLP's (the clearance from the
//! discs at nodes and step midpoints, the bounds, the pinned poses, and the
//! dynamics through the model's own explicit step or implicit residual), the
//! spec refuses poses inside an obstacle, and the exact derivatives of the
//! clearance rows agree with finite differences.

use std::path::Path;
use wip_format::Document;
use wip_model::Model;
use wip_plan::{Formulation, Plan, PlanSettings, Spec};

fn example(name: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Spec::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// One start from the spec's guess (tests/multistart.rs covers the multi-start).
fn solve(spec: &Spec, model: Formulation) -> Plan {
    let settings = PlanSettings {
        model: Some(model),
        starts: Some(1),
        ..Default::default()
    };
    let plan = wip_plan::solve(spec, &settings, None).expect("the solve runs");
    assert!(plan.converged, "{}: {}", plan.status, plan.message);
    plan
}

/// Every constraint of the problem, re-checked on the plan as written (JSON
/// round trip), without the NLP's code.
fn check_plan(spec: &Spec, plan: &Plan, label: &str) {
    let text = serde_json::to_string(plan).unwrap();
    let plan: wip_format::Plan = wip_format::Plan::from_json_str(&text, label).unwrap();
    let r = spec.robot_radius;
    assert_eq!(
        plan.obstacles, spec.obstacles,
        "{label}: obstacles recorded"
    );
    assert_eq!(plan.robot_radius, Some(r), "{label}: robot radius recorded");
    let s = &plan.states;
    let mut worst = f64::INFINITY;
    for (j, o) in spec.obstacles.iter().enumerate() {
        for k in 0..s.len() {
            let mut points = vec![(s[k][0], s[k][1], format!("node {k}"))];
            if k + 1 < s.len() {
                points.push((
                    0.5 * (s[k][0] + s[k + 1][0]),
                    0.5 * (s[k][1] + s[k + 1][1]),
                    format!("midpoint {k}"),
                ));
            }
            for (x, y, at) in points {
                let clearance = ((x - o.x).powi(2) + (y - o.y).powi(2)).sqrt() - o.radius - r;
                worst = worst.min(clearance);
                assert!(
                    clearance >= -1e-6,
                    "{label}: obstacle {j} at {at}: clearance {clearance:.3e} m"
                );
            }
        }
    }
    assert!(
        worst < 1e-3,
        "{label}: no clearance is active ({worst:.3e} m): the obstacles do not bind"
    );
    let b = spec.bounds;
    for (k, u) in plan.controls.iter().enumerate() {
        for (j, t) in u.iter().enumerate() {
            assert!(
                t.abs() <= b.tau_max + 1e-8,
                "{label}: τ{} at node {k} = {t}",
                j + 1
            );
        }
    }
    for (k, x) in s.iter().enumerate() {
        assert!(x[3].abs() <= b.alpha_max + 1e-8, "{label}: α at node {k}");
        for (j, rate) in x[6..9].iter().enumerate() {
            assert!(
                rate.abs() <= b.v_max + 1e-8,
                "{label}: rate {j} at node {k}"
            );
        }
    }
    for p in &spec.poses {
        let x = s[p.node];
        match p.tolerance.and_then(|t| t.position) {
            Some(d) => assert!(
                (x[0] - p.x).hypot(x[1] - p.y) <= d + 1e-8,
                "{label}: pose at node {} farther than its tolerance",
                p.node
            ),
            None => assert!(
                (x[0] - p.x).abs() < 1e-8 && (x[1] - p.y).abs() < 1e-8,
                "{label}: pose at node {}",
                p.node
            ),
        }
    }
    let model = Model::new(spec.params).unwrap();
    let mut worst_step = 0.0f64;
    for k in 0..plan.n_steps {
        let residual: Vec<f64> = match plan.model {
            Formulation::Explicit => {
                let next = model
                    .explicit_step(plan.h, &s[k], &plan.controls[k])
                    .unwrap();
                next.iter().zip(&s[k + 1]).map(|(a, b)| a - b).collect()
            }
            Formulation::Implicit => model
                .implicit_residual(plan.h, &s[k], &plan.controls[k], &s[k + 1])
                .to_vec(),
        };
        worst_step = residual.iter().fold(worst_step, |m, v| m.max(v.abs()));
    }
    assert!(
        worst_step < 1e-7,
        "{label}: dynamics residual {worst_step:.2e}"
    );
}

#[test]
fn five_obstacles_across_the_paper_task_are_avoided_with_either_model() {
    let spec = example("obstacles-5.json");
    assert_eq!(spec.obstacles.len(), 5);
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let plan = solve(&spec, model);
        eprintln!(
            "obstacles-5 {model}: {} iterations, objective {:.8e}",
            plan.iterations, plan.objective
        );
        check_plan(&spec, &plan, &format!("obstacles-5 {model}"));
        // The detour costs effort: more than the paper task's optimum.
        assert!(plan.objective > 2.5324e-3, "objective {}", plan.objective);
        // The smoothed, steered guess keeps both models well within this.
        assert!(plan.iterations <= 40, "{} iterations", plan.iterations);
    }
}

#[test]
fn ten_obstacles_are_avoided_at_every_node_and_midpoint() {
    let spec = example("obstacles-10.json");
    assert!(spec.obstacles.len() >= 10);
    let plan = solve(&spec, Formulation::Implicit);
    check_plan(&spec, &plan, "obstacles-10 implicit");
    // From the smoothed guess both models find the same detour; from the
    // kinked one the explicit model took 78 iterations to a worse local
    // optimum (3.396e-3 against 2.753e-3).
    let explicit = solve(&spec, Formulation::Explicit);
    check_plan(&spec, &explicit, "obstacles-10 explicit");
    assert!(
        (explicit.objective - plan.objective).abs() <= 1e-8 * plan.objective,
        "explicit {:.10e}, implicit {:.10e}",
        explicit.objective,
        plan.objective
    );
}

#[test]
fn a_pose_inside_an_obstacle_is_refused_naming_both() {
    let spec = example("obstacles-5.json");
    let mut raw = spec.raw.clone();
    // The second waypoint (5, 1) inside a new disc.
    raw.obstacles.push(wip_plan::Obstacle {
        x: 5.1,
        y: 1.0,
        radius: 0.2,
    });
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(
        e.contains("waypoints[1]") && e.contains("obstacles[5]") && e.contains("too close"),
        "{e}"
    );
    let mut raw = spec.raw.clone();
    raw.obstacles[0].radius = -1.0;
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("obstacles[0].radius"), "{e}");
    // Discs beyond the poses' range: their squared clearances overflowed
    // to infinity (IPOPT then refused the problem without naming the disc).
    for (field, value) in [("x", 1e200), ("y", -2e6), ("radius", 1e300)] {
        let mut raw = spec.raw.clone();
        let o = &mut raw.obstacles[1];
        *match field {
            "x" => &mut o.x,
            "y" => &mut o.y,
            _ => &mut o.radius,
        } = value;
        let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
        assert!(
            e.contains(&format!("obstacles[1].{field}")) && e.contains("1e6 m"),
            "{e}"
        );
    }
    let mut raw = spec.raw.clone();
    raw.robot_radius = Some(1e7);
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("robot_radius"), "{e}");
}

#[test]
fn the_clearance_rows_derivatives_match_finite_differences() {
    let spec = example("obstacles-5.json");
    let mut nlp = wip_plan::transcribe(&spec).unwrap();
    assert_eq!(
        nlp.n_constraints(),
        nlp.n_dynamics_rows() + 5 * (2 * spec.n_steps + 1)
    );
    // At a point near the obstacles, where the clearance rows vary most.
    let z = nlp.x0.clone();
    let check = wip_plan::check_derivatives(&mut nlp, &z).unwrap();
    assert!(check.jacobian.error < 1e-6, "{:?}", check.jacobian);
    assert!(check.hessian.error < 1e-5, "{:?}", check.hessian);
}

#[test]
fn the_initial_guess_starts_outside_every_obstacle() {
    let spec = example("obstacles-10.json");
    let nlp = wip_plan::transcribe(&spec).unwrap();
    let rows = nlp.distance.n_rows();
    let inside: Vec<String> = (0..rows)
        .filter(|&r| nlp.distance.distance(&nlp.x0, r) < 0.0)
        .map(|r| nlp.row_label(nlp.n_dynamics_rows() + r))
        .filter(|label| !label.contains("between"))
        .collect();
    assert!(inside.is_empty(), "nodes inside obstacles: {inside:?}");
}

#[test]
fn a_warm_start_from_the_plan_reuses_its_distance_multipliers() {
    let spec = example("obstacles-5.json");
    let plan = solve(&spec, Formulation::Explicit);
    let m = plan.multipliers.as_ref().unwrap();
    assert_eq!(m.distance.len(), 5 * (2 * spec.n_steps + 1));
    assert!(
        m.distance.iter().any(|l| l.abs() > 1e-8),
        "some clearance binds"
    );
    let again = wip_plan::solve_from(&spec, &PlanSettings::default(), &plan, None).unwrap();
    assert!(again.converged, "{}", again.message);
    assert!(
        again.iterations <= 3,
        "{} iterations from the plan's own solution",
        again.iterations
    );
    assert!((again.objective - plan.objective).abs() < 1e-9 * plan.objective);
}

/// The spec with the screening of the obstacle rows switched off: IPOPT gets
/// every row at once.
fn all_rows(spec: &Spec) -> Spec {
    let mut spec = spec.clone();
    spec.solver.screen_obstacles = false;
    spec
}

#[test]
fn a_screened_solve_reaches_the_optimum_of_all_rows_with_a_fraction_of_them() {
    let spec = example("obstacles-5.json");
    let n_rows = 5 * (2 * spec.n_steps + 1);
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let label = format!("obstacles-5 {model}");
        let screened = solve(&spec, model);
        let full = solve(&all_rows(&spec), model);
        check_plan(&spec, &screened, &label);
        let s = screened.screening.expect("the solve was screened");
        assert_eq!(full.screening, None, "all rows: no screening recorded");
        eprintln!(
            "{label}: {} of {} rows, {} solve(s), {} iterations (all rows: {})",
            s.rows_solved, s.rows_all, s.rounds, screened.iterations, full.iterations
        );
        assert_eq!(s.rows_all, n_rows);
        assert!(s.rows_solved * 4 < n_rows, "{label}: {s:?}");
        assert!(
            (screened.objective - full.objective).abs() <= 1e-7 * full.objective,
            "{label}: screened {:.10e}, all rows {:.10e}",
            screened.objective,
            full.objective
        );
        // Multipliers for every row, zero on those IPOPT did not have; the
        // rows that bind are among those it had (they match all rows' solve).
        let (m, mf) = (
            screened.multipliers.as_ref().unwrap(),
            full.multipliers.as_ref().unwrap(),
        );
        assert_eq!(m.distance.len(), n_rows);
        let zero = m.distance.iter().filter(|l| **l == 0.0).count();
        assert_eq!(zero, n_rows - s.rows_solved, "{label}");
        for (r, (a, b)) in m.distance.iter().zip(&mf.distance).enumerate() {
            assert!(
                (a - b).abs() <= 1e-3 * b.abs().max(1e-6),
                "{label}: row {r}: multiplier {a:.3e} screened, {b:.3e} with all rows"
            );
        }
    }
}

#[test]
fn a_path_pulled_through_a_disc_its_guess_avoids_is_solved_again_with_that_discs_rows() {
    // The guess bends up through the loose waypoint, far from the disc;
    // without its rows the optimum runs straight through it.
    let spec = Spec::from_json_str(
        r#"{"h": 0.05,
            "start": {"x": 0, "y": 0, "theta": 0},
            "waypoints": [{"t": 2, "x": 2, "y": 1.5, "tolerance": {"position": 2.0}}],
            "goal": {"t": 4, "x": 4, "y": 0, "theta": 0},
            "obstacles": [{"x": 2, "y": 0, "radius": 0.2}]}"#,
        Path::new("."),
    )
    .unwrap();
    let nlp = wip_plan::transcribe(&spec).unwrap();
    let near_at_start = wip_plan::DistanceRows::near(&spec, &nlp.x0, wip_plan::SCREEN_MARGIN, &[]);
    assert!(
        (0..near_at_start.n_rows()).all(|r| near_at_start.distance(&nlp.x0, r) > 0.0),
        "the guess clears the disc"
    );
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let label = format!("pulled through {model}");
        let plan = solve(&spec, model);
        let s = plan.screening.clone().expect("screened");
        assert!(s.rounds >= 2, "{label}: {s:?}");
        assert!(s.rows_solved > near_at_start.n_rows(), "{label}: {s:?}");
        check_plan(&spec, &plan, &label);
    }
}
