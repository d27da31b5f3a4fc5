//! Multi-start over homotopy classes: a start of another class reaches a
//! lower optimum than the single start, the plan is the same bits on one
//! and two threads, the winner is the lowest objective among the converged
//! starts, the starts' classes are distinct, and bad `search.starts` values
//! are refused with the field's path.

use std::path::Path;
use wip_format::StartGuess;
use wip_plan::{Formulation, Plan, PlanError, PlanSettings, Spec, SpecError};

fn example(name: &str) -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Spec::from_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn solve(spec: &Spec, model: Formulation, starts: usize, threads: usize) -> Plan {
    let settings = PlanSettings {
        model: Some(model),
        starts: Some(starts),
        threads: Some(threads),
        ..Default::default()
    };
    wip_plan::solve(spec, &settings, None).expect("the solve runs")
}

/// The plan's bits, without the wall times (which are the machine's).
fn bits(plan: &Plan) -> Vec<u64> {
    let mut out = vec![plan.objective.to_bits(), plan.iterations as u64];
    out.extend(plan.states.iter().flatten().map(|v| v.to_bits()));
    out.extend(plan.controls.iter().flatten().map(|v| v.to_bits()));
    for s in &plan.search.as_ref().expect("a multi-start").starts {
        out.extend([
            s.objective.to_bits(),
            s.iterations as u64,
            s.converged as u64,
        ]);
        out.extend(s.path.iter().flatten().map(|v| v.to_bits()));
    }
    out
}

#[test]
fn a_start_of_another_class_reaches_a_lower_optimum_than_the_single_start() {
    let spec = example("obstacles-3-chords.json");
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let single = solve(&spec, model, 1, 1);
        assert!(single.converged, "{model}: {}", single.message);
        assert!(single.search.is_none(), "one start records no search");
        let multi = solve(&spec, model, 6, 2);
        let search = multi.search.as_ref().unwrap();
        let winner = search.winner.expect("a converged start");
        assert!(multi.converged);
        assert_eq!(search.starts[winner].guess, StartGuess::Class, "{model}");
        assert_ne!(search.starts[winner].class, search.starts[0].class);
        // The spec's own start is the single solve, bit for bit.
        assert_eq!(
            search.starts[0].objective.to_bits(),
            single.objective.to_bits()
        );
        assert!(
            multi.objective < single.objective * (1.0 - 1e-3),
            "{model}: {} against the single start's {}",
            multi.objective,
            single.objective
        );
        // The winner's plan satisfies its own problem: its answer is as recorded.
        assert!(multi.max_dynamics_residual < 1e-8, "{model}");
        let r = spec.robot_radius;
        let worst = spec
            .obstacles
            .iter()
            .flat_map(|o| multi.states.iter().map(move |s| o.clearance(s[0], s[1], r)))
            .fold(f64::INFINITY, f64::min);
        assert!(worst > -1e-7, "{model}: {worst} m inside a disc");
    }
}

#[test]
fn the_plan_is_the_same_bits_on_one_and_two_threads() {
    let spec = example("obstacles-3-b.json");
    let one = solve(&spec, Formulation::Explicit, 4, 1);
    let two = solve(&spec, Formulation::Explicit, 4, 2);
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(
        one.search.as_ref().unwrap().winner,
        two.search.as_ref().unwrap().winner
    );
}

#[test]
fn the_winner_is_the_lowest_objective_among_the_converged_starts_and_the_classes_differ() {
    for name in [
        "obstacles-3-chords.json",
        "obstacles-3-b.json",
        "obstacles-3-c.json",
    ] {
        let spec = example(name);
        let plan = solve(&spec, Formulation::Implicit, 5, 2);
        let search = plan.search.as_ref().unwrap();
        assert_eq!(search.starts.len(), 5, "{name}: five classes exist");
        assert_eq!(search.starts[0].guess, StartGuess::Spec);
        let best = search
            .starts
            .iter()
            .enumerate()
            .filter(|(_, s)| s.converged)
            .min_by(|a, b| a.1.objective.total_cmp(&b.1.objective))
            .map(|(i, _)| i);
        assert_eq!(search.winner, best, "{name}");
        let w = search.winner.unwrap();
        assert_eq!(
            plan.objective.to_bits(),
            search.starts[w].objective.to_bits()
        );
        let states_path: Vec<[f64; 2]> = plan.states.iter().map(|s| [s[0], s[1]]).collect();
        assert_eq!(
            states_path, search.starts[w].path,
            "{name}: the plan is the winner's"
        );
        let mut classes: Vec<&str> = search.starts.iter().map(|s| s.class.as_str()).collect();
        assert!(classes.iter().all(|c| c.len() == spec.obstacles.len()));
        classes.sort();
        classes.dedup();
        assert_eq!(classes.len(), search.starts.len(), "{name}: {classes:?}");
    }
}

#[test]
fn without_obstacles_one_start_with_them_the_default() {
    let paper = example("paper-4-waypoints.json");
    assert_eq!(wip_plan::default_starts(&paper), 1);
    let spec = example("obstacles-3-c.json");
    assert_eq!(wip_plan::default_starts(&spec), wip_plan::DEFAULT_STARTS);
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert_eq!(
        plan.search.map(|s| s.starts.len()),
        Some(wip_plan::DEFAULT_STARTS)
    );
}

#[test]
fn bad_starts_values_are_refused_with_the_field_path() {
    let spec_with = |starts: &str| {
        format!(
            r#"{{"h": 0.1, "start": {{"x": 0, "y": 0, "theta": 0}},
                "goal": {{"t": 2, "x": 1, "y": 0, "theta": 0}},
                "search": {{"starts": {starts}}}}}"#
        )
    };
    for bad in ["0", "17", "1000000"] {
        match Spec::from_json_str(&spec_with(bad), Path::new("")) {
            Err(SpecError::Field { field, .. }) => assert_eq!(field, "search.starts", "{bad}"),
            other => panic!("{bad}: {other:?}"),
        }
    }
    for bad in ["-1", "2.5", "\"3\"", "null"] {
        match Spec::from_json_str(&spec_with(bad), Path::new("")) {
            Err(SpecError::Json { path, .. }) => assert_eq!(path, "search.starts", "{bad}"),
            // `null` is the field left out.
            Ok(spec) if bad == "null" => assert_eq!(spec.raw.search.starts, None),
            other => panic!("{bad}: {other:?}"),
        }
    }
    let unknown = r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
        "goal": {"t": 2, "x": 1, "y": 0, "theta": 0}, "search": {"start": 3}}"#;
    match Spec::from_json_str(unknown, Path::new("")) {
        Err(SpecError::Json { path, .. }) => assert_eq!(path, "search.start"),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        Spec::from_json_str(&spec_with("16"), Path::new(""))
            .unwrap()
            .raw
            .search
            .starts,
        Some(16)
    );
    // The settings' (the command line's) number is checked as well.
    let spec = example("obstacles-3-c.json");
    let settings = PlanSettings {
        starts: Some(0),
        ..Default::default()
    };
    match wip_plan::solve(&spec, &settings, None) {
        Err(PlanError::Spec(SpecError::Field { field, .. })) => assert_eq!(field, "search.starts"),
        other => panic!("{:?}", other.map(|p| p.status)),
    }
}
