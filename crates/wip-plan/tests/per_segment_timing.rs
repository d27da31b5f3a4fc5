//! Per-segment free timing (`"timing": {"free": "per-segment"}`): a time
//! scale per segment between pinned poses, so that the minimum time does
//! not depend on the waypoint times guessed in the spec; exact
//! derivatives; the plan's true, unequal grid, checked without the NLP's
//! code.

use std::path::Path;
use wip_model::Model;
use wip_plan::{Plan, PlanSettings, Spec};

/// The paper task's poses, the waypoints at the times guessed, the goal at
/// 20 s, minimum time (with a little effort).
fn spec(times: [f64; 3], free: &str, model: &str) -> Spec {
    let text = format!(
        r#"{{"h": 0.1, "start": {{"x": 1, "y": 1, "theta_deg": 0}},
            "waypoints": [{{"t": {}, "x": 4, "y": 3, "theta_deg": 0}}, {{"t": {}, "x": 5, "y": 1, "theta_deg": 0}},
                          {{"t": {}, "x": 3, "y": -2, "theta_deg": -30}}],
            "goal": {{"t": 20, "x": 1, "y": 1, "theta_deg": -60}},
            "timing": {{"free": {free}, "min_scale": 0.02, "max_scale": 4}},
            "objective": {{"effort": 1e-3, "time": 1}}, "model": "{model}"}}"#,
        times[0], times[1], times[2]
    );
    Spec::from_json_str(&text, Path::new(".")).unwrap()
}

/// The largest dynamics residual of the plan through the model's own
/// implicit residual, each step at its own length from the plan's times.
fn residual_on_the_plans_grid(plan: &Plan) -> f64 {
    let m = Model::new(plan.params).unwrap();
    (0..plan.n_steps)
        .map(|k| {
            let h = plan.t[k + 1] - plan.t[k];
            let r = m.implicit_residual(h, &plan.states[k], &plan.controls[k], &plan.states[k + 1]);
            r.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_minimum_time_does_not_depend_on_the_guessed_waypoint_times() {
    let settings = PlanSettings::default();
    let late = wip_plan::solve(
        &spec([10.0, 15.0, 18.0], "\"per-segment\"", "implicit"),
        &settings,
        None,
    )
    .unwrap();
    let early = wip_plan::solve(
        &spec([6.0, 11.0, 16.0], "\"per-segment\"", "implicit"),
        &settings,
        None,
    )
    .unwrap();
    for p in [&late, &early] {
        assert!(p.converged, "{}", p.message);
        assert_eq!(p.segments.len(), 4);
        // The plan's own record: its grid adds its segments' steps up.
        <Plan as wip_format::Document>::validate(p).unwrap();
        assert!(
            residual_on_the_plans_grid(p) < 1e-8,
            "{}",
            residual_on_the_plans_grid(p)
        );
        // Each waypoint at its node's true time.
        for w in &p.waypoints {
            assert_eq!(w.t, p.t[w.node]);
        }
    }
    let (a, b) = (late.duration(), early.duration());
    assert!((a - b).abs() < 5e-3 * a, "{a} s against {b} s");
    // Each segment takes the same time whatever its guess.
    for (sa, sb) in late.segments.iter().zip(&early.segments) {
        let (ta, tb) = (sa.steps as f64 * sa.h, sb.steps as f64 * sb.h);
        assert!((ta - tb).abs() < 0.02 * ta, "{ta} s against {tb} s");
    }
    // One scale for the whole route keeps the guessed proportions: a much
    // longer minimum for the late guess.
    let whole = wip_plan::solve(
        &spec([6.0, 11.0, 16.0], "true", "implicit"),
        &settings,
        None,
    )
    .unwrap();
    assert!(
        whole.converged && whole.duration() > 1.2 * b,
        "{} s",
        whole.duration()
    );
}

#[test]
fn the_per_segment_derivatives_match_finite_differences_at_unequal_scales() {
    for model in ["explicit", "implicit"] {
        let spec = spec([6.0, 11.0, 16.0], "\"per-segment\"", model);
        let mut nlp = wip_plan::transcribe(&spec).unwrap();
        let scales = nlp.time_scale_indices();
        assert_eq!(scales.len(), 4);
        assert_eq!(nlp.time_scale_index(), None);
        let mut z = nlp.x0.clone();
        for (i, s) in scales.zip([0.5, 0.8, 1.2, 0.3]) {
            z[i] = s;
        }
        let check = wip_plan::check_derivatives(&mut nlp, &z).unwrap();
        assert!(check.jacobian.error < 1e-6, "{model}: {:?}", check.jacobian);
        assert!(check.hessian.error < 1e-5, "{model}: {:?}", check.hessian);
        // The objective: Σ_k (effort/2 |τ_k|² + time) h s_j(k), its gradient by differences.
        let mut g = vec![0.0; z.len()];
        nlp.objective_gradient(&z, &mut g);
        for i in nlp.time_scale_indices() {
            let e = 1e-6;
            let (mut up, mut down) = (z.clone(), z.clone());
            up[i] += e;
            down[i] -= e;
            let fd = (nlp.objective_value(&up) - nlp.objective_value(&down)) / (2.0 * e);
            assert!(
                (fd - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()),
                "{model}: {fd} {}",
                g[i]
            );
        }
    }
}

#[test]
fn a_per_segment_plan_warm_starts_its_spec_and_its_iterate_keeps_every_scale() {
    let spec = spec([6.0, 11.0, 16.0], "\"per-segment\"", "implicit");
    let last = wip_plan::LastIterate::new();
    let settings = PlanSettings {
        last_iterate: Some(last.clone()),
        ..Default::default()
    };
    let cold = wip_plan::solve(&spec, &settings, None).unwrap();
    assert!(cold.converged, "{}", cold.message);
    let (iteration, z) = last.get().unwrap();
    let saved = wip_plan::iterate_plan(&spec, iteration, &z).unwrap();
    assert_eq!(saved.segments, cold.segments);
    let warm = wip_plan::solve_from(&spec, &PlanSettings::default(), &cold, None).unwrap();
    assert!(
        warm.converged && warm.iterations <= 3,
        "{} iterations",
        warm.iterations
    );
    assert!((warm.duration() - cold.duration()).abs() < 1e-9 * cold.duration());
}

#[test]
fn readers_that_need_equal_steps_refuse_a_per_segment_plan_and_the_others_read_it() {
    let spec = spec([6.0, 11.0, 16.0], "\"per-segment\"", "implicit");
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    let dir = std::env::temp_dir().join(format!("wip-per-segment-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plan.json");
    std::fs::write(&path, serde_json::to_string(&plan).unwrap()).unwrap();
    match wip_format::read_plan(&path) {
        Err(wip_format::FormatError::UnequalSteps(e)) => assert_eq!(e.segments, 4),
        other => panic!("{other:?}"),
    }
    let back = wip_format::read_plan_any_steps(&path).unwrap();
    assert_eq!(back.segments, plan.segments);
    // The replay takes each step with its own length: its first step is the plan's.
    let replay = wip_plan::replay(&back, 0.01).unwrap();
    assert!(
        replay.position_deviation[1] < 1e-9,
        "{}",
        replay.position_deviation[1]
    );
    // A grid that does not add the segments up is refused.
    let mut broken = serde_json::to_value(&plan).unwrap();
    broken["t"][3] = serde_json::json!(99.0);
    let e = <wip_format::Plan as wip_format::Document>::from_json_str(&broken.to_string(), "plan")
        .unwrap_err();
    assert_eq!(e.field(), "t[3]");
    let _ = std::fs::remove_dir_all(&dir);
}
