//! The go-beyond study of issue 5 on the paper's task plan (the test fixture):
//! plant mb × 1.2, b × 1.1, a push on vα at 1 s, torque noise σ = 0.005 N m,
//! 20 seeds. Each row is one design; the README's table comes from here:
//!
//! ```text
//! TABLE=1 cargo run --release -p wip-track --example go_beyond      # markdown table
//! cargo run --release -p wip-track --example go_beyond -- 100 DOB   # 100 seeds, designs whose name contains "DOB"
//! SEED=1000 PUSHES=1,2 cargo run ... --example go_beyond            # other seeds / pushes, with the worst run's end state
//! ORACLE=1 ...   # gains designed on the plant's own robot (a bound for re-designs; not a controller)
//! ```
use wip_track::lqr::FinalPhase;
use wip_track::observer::ObserverSettings;
use wip_track::{run_seeds, Controller, ControllerKind, Push, Reference, Scenario, Weights};
use wip_track::{Design, Disturbances, Plant, RunSettings};

fn plan() -> Reference {
    let text = include_str!("../tests/data/paper-plan.json");
    let plan: wip_format::Plan =
        wip_format::Document::from_json_str(text, "paper-plan.json").unwrap();
    Reference::from_plan(&plan).unwrap()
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
        plant: Plant {
            plant_scale: mismatch,
            ..Default::default()
        },
        disturbances: Disturbances {
            torque_noise: 0.005,
            ..Default::default()
        },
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
    let fp = |w: Weights, duration: f64, position_scale: f64| Weights {
        final_phase: Some(FinalPhase {
            duration,
            position_scale,
        }),
        ..w
    };
    let ad = |t: f64| ObserverSettings {
        adapt: true,
        ..obs(t)
    };
    let rr = |w: Weights, r: f64| Weights { r: [r, r], ..w };
    use ControllerKind::{Tvlqr as TV, TvlqrDob as DOB};
    let designs: Vec<(&str, ControllerKind, Weights, ObserverSettings)> = vec![
        (
            "tvlqr, default weights (baseline)",
            TV,
            Weights::default(),
            obs(0.5),
        ),
        ("tvlqr, final phase (previous best)", TV, final_w, obs(0.5)),
        (
            "DOB T = 0.25 s, default weights",
            DOB,
            Weights::default(),
            obs(0.25),
        ),
        (
            "DOB T = 0.5 s, default weights",
            DOB,
            Weights::default(),
            obs(0.5),
        ),
        (
            "DOB T = 1 s, default weights",
            DOB,
            Weights::default(),
            obs(1.0),
        ),
        ("DOB T = 0.5 s, final phase", DOB, final_w, obs(0.5)),
        ("tvlqr, tilt weights (α 1e4, vα 100)", TV, tilt_w, obs(0.5)),
        ("DOB T = 0.5 s, tilt weights", DOB, tilt_w, obs(0.5)),
        (
            "tvlqr, tilt w, terminal pose 1e7",
            TV,
            tp(tilt_w, 1e7),
            obs(0.5),
        ),
        (
            "tvlqr, final phase, terminal pose 1e7",
            TV,
            tp(final_w, 1e7),
            obs(0.5),
        ),
        (
            "DOB T = 0.5 s, tilt w, terminal 1e6",
            DOB,
            tp(tilt_w, 1e6),
            obs(0.5),
        ),
        (
            "DOB T = 0.5 s, tilt w, terminal 3e6",
            DOB,
            tp(tilt_w, 3e6),
            obs(0.5),
        ),
        (
            "DOB T = 0.5 s, tilt w, terminal 1e7",
            DOB,
            tp(tilt_w, 1e7),
            obs(0.5),
        ),
        (
            "DOB T = 0.5 s, tilt w, terminal 3e7",
            DOB,
            tp(tilt_w, 3e7),
            obs(0.5),
        ),
        (
            "DOB T = 0.5 s, tilt w, terminal 1e8",
            DOB,
            tp(tilt_w, 1e8),
            obs(0.5),
        ),
        (
            "DOB T = 0.1 s, tilt w, terminal 1e7",
            DOB,
            tp(tilt_w, 1e7),
            obs(0.1),
        ),
        (
            "DOB T = 0.25 s, tilt w, terminal 1e7",
            DOB,
            tp(tilt_w, 1e7),
            obs(0.25),
        ),
        (
            "DOB T = 1 s, tilt w, terminal 1e7",
            DOB,
            tp(tilt_w, 1e7),
            obs(1.0),
        ),
        (
            "DOB 0.5, tilt w, terminal 1e7, final 0.3 s × 10",
            DOB,
            fp(tp(tilt_w, 1e7), 0.3, 10.0),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 1e7, final 1 s × 3",
            DOB,
            fp(tp(tilt_w, 1e7), 1.0, 3.0),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 1e7, r 1e3",
            DOB,
            rr(tp(tilt_w, 1e7), 1e3),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 1e7, r 1e4",
            DOB,
            rr(tp(tilt_w, 1e7), 1e4),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 1e7, r 1e5",
            DOB,
            rr(tp(tilt_w, 1e7), 1e5),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 3e7, r 1e5",
            DOB,
            rr(tp(tilt_w, 3e7), 1e5),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 3e7, r 3e5",
            DOB,
            rr(tp(tilt_w, 3e7), 3e5),
            obs(0.5),
        ),
        (
            "tvlqr, tilt w, r 1e4 (no terminal)",
            TV,
            rr(tilt_w, 1e4),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, r 1e4 (no terminal)",
            DOB,
            rr(tilt_w, 1e4),
            obs(0.5),
        ),
        (
            "tvlqr, tilt w, terminal 3e7, r 1e4",
            TV,
            rr(tp(tilt_w, 3e7), 1e4),
            obs(0.5),
        ),
        (
            "DOB 0.5, tilt w, terminal 3e7, r 1e4, no gate",
            DOB,
            rr(tp(tilt_w, 3e7), 1e4),
            ObserverSettings {
                gate: 1e9,
                ..obs(0.5)
            },
        ),
        (
            "adaptive mb, b: default weights",
            DOB,
            Weights::default(),
            ad(0.5),
        ),
        (
            "adaptive mb, b: tilt w, r 1e4 (no terminal)",
            DOB,
            rr(tilt_w, 1e4),
            ad(0.5),
        ),
        (
            "adaptive mb, b: tilt w, terminal 3e7, r 1e4",
            DOB,
            rr(tp(tilt_w, 3e7), 1e4),
            ad(0.5),
        ),
        (
            "adaptive mb, b: tilt w, terminal 3e7, r 1e4, max_bias 0.02",
            DOB,
            rr(tp(tilt_w, 3e7), 1e4),
            ObserverSettings {
                max_bias: 0.02,
                ..ad(0.5)
            },
        ),
        (
            "adaptive mb, b: tilt w, terminal 3e7, r 1e5",
            DOB,
            rr(tp(tilt_w, 3e7), 1e5),
            ad(0.5),
        ),
        (
            "**tvlqr-dob: DOB 0.5, tilt w, terminal 3e7, r 1e4 (shipped)**",
            DOB,
            rr(tp(tilt_w, 3e7), 1e4),
            obs(0.5),
        ),
    ];
    let only: Option<String> = std::env::args().nth(2);
    let cell = |kind: ControllerKind,
                w: &Weights,
                obs: &ObserverSettings,
                push: f64,
                seed: u64,
                n: usize| {
        let sc = Scenario {
            disturbances: Disturbances {
                pushes: vec![Push {
                    t: 1.0,
                    d_valpha: push,
                }],
                ..base.clone().disturbances
            },
            design: Design {
                weights: *w,
                observer: *obs,
                ..base.clone().design
            },
            run: RunSettings {
                seed,
                ..base.clone().run
            },
            ..base.clone()
        };
        // ORACLE (a bound, not a controller: it knows the plant) designs the
        // gains on the plant's own robot, along the same plan.
        let c = if std::env::var("ORACLE").is_ok_and(|v| v == "1") {
            let mut oracle = r.clone();
            oracle.params = sc.plant_params(&r.params)?;
            Controller::design(kind, &oracle, &sc)?
        } else {
            Controller::design(kind, &r, &sc)?
        };
        run_seeds(&r, &c, &sc, n)
    };
    if std::env::var("TABLE").is_ok() {
        println!("| design | push 1, seeds 0–19: worst (median) | push 2, seeds 0–19 | push 2, seeds 1000–1099 | max abs α, seeds 1000–1099 (rad) |");
        println!("|---|---|---|---|---|");
        for (name, kind, w, obs) in &designs {
            if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
                continue;
            }
            let fmt = |s: &wip_track::metrics::SeedSummary| {
                let fell = if s.n_fell > 0 {
                    format!("**{} fell**, ", s.n_fell)
                } else {
                    String::new()
                };
                format!(
                    "{fell}{:.1e} ({:.1e})",
                    s.worst.final_position_error, s.median.final_position_error
                )
            };
            let a = cell(*kind, w, obs, 1.0, 0, seeds)?.summary;
            let b = cell(*kind, w, obs, 2.0, 0, seeds)?.summary;
            let c = cell(*kind, w, obs, 2.0, 1000, 100)?.summary;
            println!(
                "| {name} | {} | {} | {} | {:.2} |",
                fmt(&a),
                fmt(&b),
                fmt(&c),
                c.worst.max_abs_alpha
            );
        }
        return Ok(());
    }
    let pushes: Vec<f64> = std::env::var("PUSHES")
        .ok()
        .and_then(|v| v.split(',').map(|x| x.parse().ok()).collect())
        .unwrap_or(vec![1.0, 2.0]);
    let seed0: u64 = std::env::var("SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    for &push in &pushes {
        for (name, kind, w, obs) in &designs {
            if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
                continue;
            }
            let runs = cell(*kind, w, obs, push, seed0, seeds)?;
            let s = runs.summary;
            let last = runs.worst.states.last().unwrap();
            println!(
                "push {push} | {name:36} | fell {:2}/{} | final worst {:.2e} med {:.2e} | max err {:.2e} | max|α| {:.3} | heading worst {:.1e} | worst seed {} fell_at {:?} end α {:.3} vα {:.2} vφ {:.1} {:.1}",
                s.n_fell, s.n, s.worst.final_position_error, s.median.final_position_error,
                s.worst.max_position_error, s.worst.max_abs_alpha, s.worst.final_heading_error, s.worst_seed, runs.worst.metrics.fell_at, last[3], last[6], last[7], last[8]
            );
        }
    }
    Ok(())
}
