//! Pinned headings are angles (a full turn apart names the same heading),
//! and a gap between discs narrower than the robot is named before the solve.

use std::path::Path;
use wip_plan::{HeadingWinding, PlanSettings, Spec, SpecWarning};

/// A counter-clockwise loop round a 2 m square, ending facing −y: its own
/// heading ends at 270°, which −90° names too.
fn square_loop(goal_deg: f64, winding: &str) -> Spec {
    let text = format!(
        r#"{{"h": 0.05, "start": {{"x": 0, "y": 0, "theta_deg": 0}},
            "waypoints": [{{"t": 2, "x": 2, "y": 0}}, {{"t": 4, "x": 2, "y": 2}}, {{"t": 6, "x": 0, "y": 2}}],
            "goal": {{"t": 8, "x": 0, "y": 0.5, "theta_deg": {goal_deg}}},
            "heading_winding": "{winding}"}}"#
    );
    Spec::from_json_str(&text, Path::new(".")).unwrap()
}

#[test]
fn a_goal_heading_a_full_turn_away_gives_the_same_plan_by_default() {
    let (a, b) = (square_loop(270.0, "nearest"), square_loop(-90.0, "nearest"));
    let goal = |s: &Spec| s.poses.last().unwrap().theta.unwrap();
    assert!(
        (goal(&a) - goal(&b)).abs() < 1e-12,
        "{} {}",
        goal(&a),
        goal(&b)
    );
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    match b.warnings.as_slice() {
        [SpecWarning::HeadingRewound { field, given, used }] => {
            assert_eq!(field, "goal.theta_deg");
            assert!((used - given - std::f64::consts::TAU).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let settings = PlanSettings::default();
    let pa = wip_plan::solve(&a, &settings, None).unwrap();
    let pb = wip_plan::solve(&b, &settings, None).unwrap();
    assert!(
        pa.converged && pb.converged,
        "{} / {}",
        pa.message,
        pb.message
    );
    assert!(
        (pa.objective - pb.objective).abs() <= 1e-9 * pa.objective,
        "{} against {}",
        pa.objective,
        pb.objective
    );
}

#[test]
fn an_exact_winding_keeps_the_heading_and_warns_of_the_extra_turn() {
    let exact = square_loop(-90.0, "exact");
    assert_eq!(exact.raw.heading_winding, HeadingWinding::Exact);
    assert!(
        (exact.poses.last().unwrap().theta.unwrap() + std::f64::consts::FRAC_PI_2).abs() < 1e-15
    );
    match exact.warnings.as_slice() {
        [SpecWarning::ExtraTurns { field, nearest, .. }] => {
            assert_eq!(field, "goal.theta_deg");
            assert!((nearest - 1.5 * std::f64::consts::PI).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let settings = PlanSettings::default();
    let turned = wip_plan::solve(&exact, &settings, None).unwrap();
    let nearest = wip_plan::solve(&square_loop(270.0, "exact"), &settings, None).unwrap();
    assert!(turned.converged && nearest.converged);
    assert!(
        turned.objective > 1.5 * nearest.objective,
        "the extra turn costs effort"
    );
}

#[test]
fn headings_within_half_a_turn_of_the_path_stay_as_written() {
    // The paper task's headings (0, 0, 0, −30, −60 degrees) and a turn on
    // the spot by exactly half a turn are kept, bit for bit.
    for (name, want) in [
        (
            "paper-4-waypoints.json",
            vec![0.0, 0.0, 0.0, -30f64.to_radians(), -60f64.to_radians()],
        ),
        ("turn-on-the-spot.json", vec![0.0, 180f64.to_radians()]),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name);
        let spec = Spec::from_file(&path).unwrap();
        let got: Vec<f64> = spec.poses.iter().map(|p| p.theta.unwrap()).collect();
        assert_eq!(got, want, "{name}");
        assert!(spec.warnings.is_empty(), "{name}: {:?}", spec.warnings);
    }
}

/// The issue's lab robot (4 kg, wheel radius 0.08 m, half-track 0.15 m:
/// 0.46 m wide) and two discs 0.4 m apart across its way.
fn narrow(y: f64) -> Spec {
    let text = format!(
        r#"{{"h": 0.05, "params": {{"rw": 0.08, "dw": 0.15, "mw": 0.5, "mb": 4.0, "b": 0.25,
              "IWyy": 0.0016, "IWzz": 0.0008, "IBxx": 0.1, "IByy": 0.09, "IBzz": 0.03}},
            "bounds": {{"tau_max": 1.5, "v_max": 20, "alpha_max": 0.3}},
            "start": {{"x": 0, "y": 0, "theta_deg": 0}},
            "goal": {{"t": 6, "x": 4, "y": 0, "theta_deg": 0}},
            "obstacles": [{{"x": 2, "y": {}, "radius": 0.5}}, {{"x": 2, "y": {}, "radius": 0.5}}]}}"#,
        y + 0.7,
        y - 0.7
    );
    Spec::from_json_str(&text, Path::new(".")).unwrap()
}

#[test]
fn a_gap_narrower_than_the_robot_across_its_way_is_named_with_a_way_around() {
    let spec = narrow(0.0);
    let gaps: Vec<&wip_plan::NarrowGap> = spec
        .warnings
        .iter()
        .filter_map(|w| match w {
            SpecWarning::NarrowGap(g) => Some(g),
            _ => None,
        })
        .collect();
    assert_eq!(gaps.len(), 1, "{:?}", spec.warnings);
    let g = gaps[0];
    assert_eq!((g.discs, g.between), ((0, 1), (0, 1)));
    assert!(
        (g.gap - 0.4).abs() < 1e-12 && (g.width - 0.46).abs() < 1e-12,
        "{g:?}"
    );
    let (around, reach) = g.around.expect("a way around is bounded");
    assert!(around > 4.0 && around <= reach, "{around} {reach}");
    let text = SpecWarning::NarrowGap(g.clone()).to_string();
    assert!(
        text.contains("obstacles[0] and obstacles[1]") && text.contains("a way around them exists"),
        "{text}"
    );
    // Not across its way: nothing to say.
    assert!(narrow(3.0).warnings.is_empty());
}
