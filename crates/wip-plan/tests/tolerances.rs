//! Waypoint tolerances: the plan passes within the position and heading
//! tolerance of each waypoint (checked on the written plan, not with the
//! NLP's code), uses the freedom (less effort than passing exactly), and
//! the spec refuses tolerances where they mean nothing.

use std::path::Path;
use wip_plan::{Formulation, PlanSettings, Spec};

fn spec(name: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Spec::from_file(&path).unwrap()
}

#[test]
fn the_plan_passes_within_each_tolerance_and_saves_effort() {
    let exact = spec("paper-4-waypoints.json");
    let loose = spec("tolerances.json");
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let settings = PlanSettings {
            model: Some(model),
            ..Default::default()
        };
        let plan = wip_plan::solve(&loose, &settings, None).unwrap();
        assert!(plan.converged, "{model}: {}", plan.message);
        let mut binding = 0;
        for (i, raw) in loose.raw.waypoints.iter().enumerate() {
            let t = raw.tolerance.unwrap();
            let node = loose.poses[i + 1].node;
            let s = plan.states[node];
            let d = (s[0] - raw.x).hypot(s[1] - raw.y);
            let dth = (s[2] - raw.theta_deg.unwrap().to_radians()).abs();
            let (dmax, thmax) = (t.position.unwrap(), t.heading_deg.unwrap().to_radians());
            assert!(d <= dmax + 1e-6, "{model}: waypoint {i} missed by {d} m");
            assert!(
                dth <= thmax + 1e-9,
                "{model}: waypoint {i} heading off by {dth} rad"
            );
            binding += usize::from(d > dmax - 1e-4);
        }
        assert!(binding > 0, "{model}: no position tolerance binds");
        // The tolerances are recorded with the waypoints.
        assert!(plan.waypoints[1].tolerance.is_some());
        let pinned = wip_plan::solve(&exact, &settings, None).unwrap();
        assert!(
            plan.objective < pinned.objective - 1e-5,
            "{model}: {} with tolerances, {} exact",
            plan.objective,
            pinned.objective
        );
    }
}

#[test]
fn tolerances_are_refused_where_they_mean_nothing() {
    let base = spec("tolerances.json").raw;
    let tolerance = base.waypoints[0].tolerance;
    let mut raw = base.clone();
    raw.goal.tolerance = tolerance;
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("goal.tolerance"), "{e}");
    let mut raw = base.clone();
    raw.waypoints[1].theta_deg = None;
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("waypoints[1].tolerance.heading_deg"), "{e}");
    let mut raw = base.clone();
    raw.waypoints[2].tolerance.as_mut().unwrap().position = Some(-0.1);
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(e.contains("waypoints[2].tolerance.position"), "{e}");
    // An empty tolerance, one that allows every heading, one beyond the plane.
    let mut raw = base.clone();
    raw.waypoints[0].tolerance = Some(wip_plan::RawTolerance {
        position: None,
        heading_deg: None,
    });
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(
        e.contains("waypoints[0].tolerance") && e.contains("neither"),
        "{e}"
    );
    let mut raw = base.clone();
    raw.waypoints[1].tolerance.as_mut().unwrap().heading_deg = Some(180.0);
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(
        e.contains("waypoints[1].tolerance.heading_deg") && e.contains("every heading"),
        "{e}"
    );
    let mut raw = base.clone();
    raw.waypoints[1].tolerance.as_mut().unwrap().heading_deg = Some(179.0);
    Spec::from_raw(raw, Path::new("")).unwrap();
    let mut raw = base;
    raw.waypoints[2].tolerance.as_mut().unwrap().position = Some(1e300);
    let e = Spec::from_raw(raw, Path::new("")).unwrap_err().to_string();
    assert!(
        e.contains("waypoints[2].tolerance.position") && e.contains("1e6 m"),
        "{e}"
    );
}

#[test]
fn the_tolerance_rows_derivatives_match_finite_differences() {
    let spec = spec("tolerances.json");
    let mut nlp = wip_plan::transcribe(&spec).unwrap();
    assert_eq!(
        nlp.n_constraints(),
        nlp.n_dynamics_rows() + 3,
        "one row per waypoint"
    );
    // Off the waypoints, where the rows' gradients are not zero.
    let mut z = nlp.x0.clone();
    for (i, v) in z.iter_mut().enumerate() {
        *v += 1e-3 * ((i as f64 * 0.618).fract() - 0.5);
    }
    let check = wip_plan::check_derivatives(&mut nlp, &z).unwrap();
    assert!(check.jacobian.error < 1e-6, "{:?}", check.jacobian);
    assert!(check.hessian.error < 1e-5, "{:?}", check.hessian);
}
