//! The builder reaches every field of a spec file: the shipped examples
//! built in code are the same problems as their files.

use std::path::Path;
use wip_plan::{FreeTiming, Spec};

fn example(name: &str) -> Spec {
    Spec::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name),
    )
    .unwrap()
}

/// The same problem: poses, rates, bounds, obstacles, timing, objective, solver.
fn assert_same_problem(a: &Spec, b: &Spec) {
    assert_eq!(a.poses, b.poses);
    assert_eq!(a.pinned_rates, b.pinned_rates);
    assert_eq!(a.start_state, b.start_state);
    assert_eq!(a.bounds, b.bounds);
    assert_eq!(a.obstacles, b.obstacles);
    assert_eq!(a.robot_radius, b.robot_radius);
    assert_eq!(
        (a.time_scale, &a.time_segments),
        (b.time_scale, &b.time_segments)
    );
    assert_eq!(a.objective, b.objective);
    assert_eq!((a.model, a.hessian), (b.model, b.hessian));
    assert_eq!(a.solver, b.solver);
}

fn paper_poses(b: wip_plan::SpecBuilder, tolerance: bool) -> wip_plan::SpecBuilder {
    let deg = f64::to_radians;
    let mut b = b.start(1.0, 1.0, 0.0).waypoint(2.0, 4.0, 3.0, Some(0.0));
    if tolerance {
        b = b.waypoint_tolerance(Some(0.3), Some(10.0));
    }
    b = b.waypoint(4.0, 5.0, 1.0, Some(0.0));
    if tolerance {
        b = b.waypoint_tolerance(Some(0.3), Some(10.0));
    }
    b = b.waypoint(6.0, 3.0, -2.0, Some(deg(-30.0)));
    if tolerance {
        b = b.waypoint_tolerance(Some(0.3), Some(10.0));
    }
    b.goal(8.0, 1.0, 1.0, deg(-60.0))
        .tau_max(0.1)
        .v_max(50.0)
        .alpha_max(0.5)
        .tol(1e-8)
        .max_iter(500)
}

#[test]
fn the_examples_built_in_code_are_the_problems_of_their_files() {
    let tolerances = paper_poses(Spec::builder(0.05), true).build().unwrap();
    assert_same_problem(&tolerances, &example("tolerances.json"));
    let min_time = paper_poses(Spec::builder(0.05), false)
        .timing(FreeTiming::Whole, 0.25, 4.0)
        .objective(1e-3, 1.0)
        .build()
        .unwrap();
    assert_same_problem(&min_time, &example("min-time.json"));
    let mut obstacles = paper_poses(Spec::builder(0.05), false);
    for (x, y, r) in [
        (2.5, 2.0, 0.3),
        (4.55, 2.0, 0.25),
        (4.0, -0.5, 0.3),
        (2.0, -0.5, 0.3),
        (1.6, 2.2, 0.2),
    ] {
        obstacles = obstacles.obstacle(x, y, r);
    }
    assert_same_problem(&obstacles.build().unwrap(), &example("obstacles-5.json"));
    // The solver's settings and raw options have setters too.
    let solver = Spec::builder(0.05)
        .start(0.0, 0.0, 0.0)
        .goal(4.0, 3.0, 0.0, 0.0)
        .time_limit(60.0)
        .linear_solver(wip_plan::LinearSolverKind::Mumps)
        .screen_obstacles(false)
        .ipopt_option("acceptable_tol", 1e-6)
        .heading_winding(wip_plan::HeadingWinding::Exact)
        .build()
        .unwrap();
    assert_eq!(solver.solver.time_limit, Some(60.0));
    assert!(!solver.solver.screen_obstacles);
    assert_eq!(solver.solver.options["acceptable_tol"], 1e-6);
    // And the allow-list applies to them.
    let refused = Spec::builder(0.05)
        .start(0.0, 0.0, 0.0)
        .goal(4.0, 3.0, 0.0, 0.0)
        .ipopt_option("linear_system_scaling", "mc19")
        .build();
    assert!(refused.is_err());
}
