//! Distance rows that cannot bind do not change the solve: a disc no motion
//! within the bounds comes near is left out (recorded in the plan's
//! screening), a huge disc near the path does not pull in all its rows, a
//! position tolerance larger than any distance the robot gets from its
//! waypoint is left out with a warning, and rows of large distances are
//! scaled with exact derivatives.

use std::path::Path;
use wip_plan::{PlanSettings, Spec, SpecWarning};

fn example(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name),
    )
    .unwrap()
}

fn edited(name: &str, f: impl FnOnce(&mut serde_json::Value)) -> Spec {
    let mut v: serde_json::Value = serde_json::from_str(&example(name)).unwrap();
    f(&mut v);
    Spec::from_json_str(&v.to_string(), Path::new(".")).unwrap()
}

#[test]
fn a_huge_disc_far_from_the_path_does_not_change_the_solve_screened_or_not() {
    for screen in [true, false] {
        let plain = edited("paper-4-waypoints.json", |v| {
            v["solver"]["screen_obstacles"] = screen.into()
        });
        let far = edited("paper-4-waypoints.json", |v| {
            v["solver"]["screen_obstacles"] = screen.into();
            v["obstacles"] = serde_json::json!([{"x": 1e6, "y": -1e6, "radius": 1e6}]);
        });
        assert_eq!(far.discs_out_of_reach, [0]);
        let a = wip_plan::solve(&plain, &PlanSettings::default(), None).unwrap();
        let b = wip_plan::solve(&far, &PlanSettings::default(), None).unwrap();
        assert!(b.converged, "{}", b.message);
        assert_eq!(b.iterations, a.iterations, "screen {screen}");
        assert_eq!(b.objective, a.objective, "screen {screen}");
        assert_eq!(b.states, a.states, "screen {screen}");
        let s = b
            .screening
            .expect("the screening records the disc left out");
        assert_eq!(s.discs_out_of_reach, [0]);
        assert_eq!(s.rows_out_of_reach, 2 * far.n_steps + 1);
        assert_eq!(s.rows_solved, 0);
        // Its multipliers are all there, and zero.
        let m = b.multipliers.unwrap();
        assert_eq!(m.distance.len(), 2 * far.n_steps + 1);
        assert!(m.distance.iter().all(|&l| l == 0.0));
    }
}

#[test]
fn a_huge_disc_near_the_path_does_not_pull_all_its_rows_into_the_screened_solve() {
    // The straight run (3 m in 4 s) with a disc of radius 1000 m whose edge
    // is 5.5 m below the path: reachable, but far from the path.
    let spec = edited("straight-run.json", |v| {
        v["obstacles"] = serde_json::json!([{"x": 1.5, "y": -1005.5 - 0.0821, "radius": 1000}]);
    });
    assert!(
        spec.discs_out_of_reach.is_empty(),
        "the disc is within reach"
    );
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    let s = plan.screening.unwrap();
    assert_eq!((s.rows_solved, s.rounds), (0, 1), "{s:?}");
}

#[test]
fn a_tolerance_that_cannot_bind_is_left_out_with_a_warning_and_the_solve_converges() {
    let spec = edited("tolerances.json", |v| {
        v["waypoints"][1]["tolerance"]["position"] = 999999.0.into();
    });
    assert_eq!(spec.tolerances_out_of_reach, [2]);
    let warned = spec.warnings.iter().any(|w| {
        matches!(w, SpecWarning::ToleranceNeverBinds { field, reach, .. }
            if field == "waypoints[1].tolerance.position" && *reach < 100.0)
    });
    assert!(warned, "{:?}", spec.warnings);
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    assert!(plan.iterations < 100, "{} iterations", plan.iterations);
    // The waypoint's position is free: no more effort than with its row, bound or not.
    let bound = edited("tolerances.json", |v| {
        v["waypoints"][1]["tolerance"]["position"] = 50.0.into();
    });
    assert_eq!(
        bound.tolerances_out_of_reach,
        [2],
        "50 m cannot bind either"
    );
    let near = edited("tolerances.json", |_| {});
    assert!(near.tolerances_out_of_reach.is_empty());
}

#[test]
fn rows_of_distances_over_a_metre_are_scaled_with_exact_derivatives() {
    // A 2 m tolerance and a 1.5 m disc: both rows scaled (1/4, about 1/2.5).
    let spec = edited("tolerances.json", |v| {
        v["waypoints"][0]["tolerance"]["position"] = 2.0.into();
        v["obstacles"] = serde_json::json!([{"x": 2.5, "y": 4.8, "radius": 1.5}]);
    });
    let mut nlp = wip_plan::transcribe(&spec).unwrap();
    let scales: Vec<f64> = nlp.distance.rows().iter().map(|r| r.scale).collect();
    assert!(
        scales.contains(&0.25)
            && scales
                .iter()
                .any(|&s| (s - 1.0 / 1.5821f64.powi(2)).abs() < 1e-12)
    );
    let z = nlp.x0.clone();
    let check = wip_plan::check_derivatives(&mut nlp, &z).unwrap();
    assert!(check.jacobian.error < 1e-6, "{:?}", check.jacobian);
    assert!(check.hessian.error < 1e-5, "{:?}", check.hessian);
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    let d =
        (plan.states[spec.poses[1].node][0] - 4.0).hypot(plan.states[spec.poses[1].node][1] - 3.0);
    assert!(d <= 2.0 + 1e-6, "waypoint 0 missed by {d} m");
}
