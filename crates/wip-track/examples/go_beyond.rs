//! The go-beyond study of issue 5 on the paper's task plan (the test fixture):
//! plant mb × 1.2, b × 1.1, a push on vα at 1 s, torque noise σ = 0.005 N m,
//! 20 seeds. Each line is one design; the README's table comes from here:
//! `cargo run --release -p wip-track --example go_beyond [-- SEEDS]`.
use wip_track::lqr::FinalPhase;
use wip_track::observer::ObserverSettings;
use wip_track::{run_seeds, Controller, ControllerKind, Push, Reference, Scenario, Weights};

fn plan() -> Reference {
    let text = include_str!("../tests/data/paper-plan.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    Reference {
        h: v["h"].as_f64().unwrap(),
        states: serde_json::from_value(v["states"].clone()).unwrap(),
        controls: serde_json::from_value(v["controls"].clone()).unwrap(),
        params: serde_json::from_value(v["params"].clone()).unwrap(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seeds: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(20);
    let r = plan();
    let mismatch: std::collections::BTreeMap<_, _> =
        [("mb".to_string(), 1.2), ("b".to_string(), 1.1)]
            .into_iter()
            .collect();
    let base = Scenario {
        plant_scale: mismatch,
        torque_noise: 0.005,
        ..Scenario::default()
    };
    let final_w = Weights {
        q: [1e4, 1e4, 1e3, 1e4, 0.0, 0.0, 100.0, 1e-2, 1e-2],
        qi: [3e5, 3e3],
        final_phase: Some(FinalPhase {
            duration: 1.5,
            position_scale: 3.0,
        }),
        ..Weights::default()
    };
    let tilt_w = Weights {
        q: [1e4, 1e4, 1e3, 1e4, 0.0, 0.0, 100.0, 1e-2, 1e-2],
        ..Weights::default()
    };
    let obs = |t: f64| ObserverSettings {
        time_constant: t,
        ..ObserverSettings::default()
    };
    let tp = |w: Weights, v: f64| Weights {
        terminal_pose: [v, v, v / 10.0],
        ..w
    };
    let designs: Vec<(String, ControllerKind, Weights, ObserverSettings)> = vec![
        (
            "tvlqr default".into(),
            ControllerKind::Tvlqr,
            Weights::default(),
            obs(0.5),
        ),
        (
            "tvlqr final phase".into(),
            ControllerKind::Tvlqr,
            final_w,
            obs(0.5),
        ),
        (
            "tvlqr tilt w".into(),
            ControllerKind::Tvlqr,
            tilt_w,
            obs(0.5),
        ),
        (
            "dob T=.25 tilt w".into(),
            ControllerKind::TvlqrDob,
            tilt_w,
            obs(0.25),
        ),
        (
            "dob T=.5 tilt w".into(),
            ControllerKind::TvlqrDob,
            tilt_w,
            obs(0.5),
        ),
        (
            "dob T=.25 tilt w term 1e6".into(),
            ControllerKind::TvlqrDob,
            tp(tilt_w, 1e6),
            obs(0.25),
        ),
        (
            "dob T=.25 tilt w term 1e7".into(),
            ControllerKind::TvlqrDob,
            tp(tilt_w, 1e7),
            obs(0.25),
        ),
        (
            "dob T=.25 final w".into(),
            ControllerKind::TvlqrDob,
            final_w,
            obs(0.25),
        ),
        (
            "dob T=.5 final w".into(),
            ControllerKind::TvlqrDob,
            final_w,
            obs(0.5),
        ),
        (
            "tvlqr tilt w term 1e7".into(),
            ControllerKind::Tvlqr,
            tp(tilt_w, 1e7),
            obs(0.25),
        ),
        (
            "tvlqr final w term 1e7".into(),
            ControllerKind::Tvlqr,
            tp(final_w, 1e7),
            obs(0.25),
        ),
        (
            "dob T=.1 tilt w term 1e7".into(),
            ControllerKind::TvlqrDob,
            tp(tilt_w, 1e7),
            obs(0.1),
        ),
        (
            "dob T=.5 tilt w term 1e7".into(),
            ControllerKind::TvlqrDob,
            tp(tilt_w, 1e7),
            obs(0.5),
        ),
        (
            "dob T=.25 tilt w term 1e8".into(),
            ControllerKind::TvlqrDob,
            tp(tilt_w, 1e8),
            obs(0.25),
        ),
        (
            "dob T=.25 default w term 1e7".into(),
            ControllerKind::TvlqrDob,
            tp(Weights::default(), 1e7),
            obs(0.25),
        ),
    ];
    let only: Option<String> = std::env::args().nth(2);
    for push in [1.0, 2.0] {
        for (name, kind, w, obs) in &designs {
            if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
                continue;
            }
            let sc = Scenario {
                pushes: vec![Push {
                    t: 1.0,
                    d_valpha: push,
                }],
                weights: *w,
                observer: *obs,
                ..base.clone()
            };
            let c = Controller::design(*kind, &r, &sc)?;
            let runs = run_seeds(&r, &c, &sc, seeds)?;
            let s = runs.summary;
            let last = runs.worst.states.last().unwrap();
            println!(
                "push {push} | {name:36} | fell {:2}/{} | final worst {:.2e} med {:.2e} | max err {:.2e} | max|α| {:.3} | heading worst {:.1e} | worst seed end α {:.3} vα {:.2} vφ {:.1} {:.1}",
                s.n_fell, s.n, s.worst.final_position_error, s.median.final_position_error,
                s.worst.max_position_error, s.worst.max_abs_alpha, s.worst.final_heading_error, last[3], last[6], last[7], last[8]
            );
        }
    }
    Ok(())
}
