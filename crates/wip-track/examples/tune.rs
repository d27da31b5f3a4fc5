//! Try weights on a plan file:
//! `FINAL_T=1.5 FINAL_QPOS=3 cargo run --release -p wip-track --example tune -- PLAN.json qpos qθ qα qvα qvφ r [qi_d qi_θ]`.
use wip_track::scenario::Push;
use wip_track::{run_seeds, Controller, ControllerKind, Reference, Scenario, Weights};
use wip_track::{Design, Disturbances, Plant};

fn load(path: &str) -> Result<Reference, Box<dyn std::error::Error>> {
    let plan = wip_format::read_plan(path.as_ref())?;
    Ok(Reference::from_plan(&plan)?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).expect("plan path");
    let reference = load(&path)?;
    let scale: std::collections::BTreeMap<String, f64> =
        [("mb".to_string(), 1.2), ("b".to_string(), 1.1)]
            .into_iter()
            .collect();
    let args: Vec<f64> = std::env::args()
        .skip(2)
        .map(|s| s.parse().unwrap())
        .collect();
    let (qp, qth, qa, qva, qv, r) = (args[0], args[1], args[2], args[3], args[4], args[5]);
    let qi = [*args.get(6).unwrap_or(&0.0), *args.get(7).unwrap_or(&0.0)];
    let w = Weights {
        q: [qp, qp, qth, qa, 0.0, 0.0, qva, qv, qv],
        r: [r, r],
        qi,
        final_phase: std::env::var("FINAL_T")
            .ok()
            .and_then(|v| v.parse().ok())
            .map(|duration| wip_track::lqr::FinalPhase {
                duration,
                position_scale: std::env::var("FINAL_QPOS")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(1.0),
            }),
        ..Weights::default()
    };
    let base = Scenario {
        design: Design {
            weights: w,
            ..Default::default()
        },
        ..Scenario::default()
    };
    let scen = vec![
        (
            "push2",
            Scenario {
                disturbances: Disturbances {
                    pushes: vec![Push {
                        t: 1.0,
                        d_valpha: 2.0,
                    }],
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            1,
        ),
        (
            "noise",
            Scenario {
                disturbances: Disturbances {
                    torque_noise: 0.005,
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            20,
        ),
        (
            "mismatch",
            Scenario {
                plant: Plant {
                    plant_scale: scale.clone(),
                    ..base.clone().plant
                },
                ..base.clone()
            },
            1,
        ),
        (
            "mpn",
            Scenario {
                plant: Plant {
                    plant_scale: scale.clone(),
                    ..base.clone().plant
                },
                disturbances: Disturbances {
                    pushes: vec![Push {
                        t: 1.0,
                        d_valpha: 1.0,
                    }],
                    torque_noise: 0.005,
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            20,
        ),
        (
            "mpn2",
            Scenario {
                plant: Plant {
                    plant_scale: scale.clone(),
                    ..base.clone().plant
                },
                disturbances: Disturbances {
                    pushes: vec![Push {
                        t: 1.0,
                        d_valpha: 2.0,
                    }],
                    torque_noise: 0.005,
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            20,
        ),
        (
            "sat-push2",
            Scenario {
                plant: Plant {
                    saturate: true,
                    tau_max: Some(0.1),
                    ..base.clone().plant
                },
                disturbances: Disturbances {
                    pushes: vec![Push {
                        t: 1.0,
                        d_valpha: 2.0,
                    }],
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            1,
        ),
    ];
    for (name, sc, n) in &scen {
        let c = Controller::design(ControllerKind::Tvlqr, &reference, sc)?;
        let r = run_seeds(&reference, &c, sc, *n)?;
        let w = &r.worst;
        let (xe, re) = (w.states.last().unwrap(), w.reference.last().unwrap());
        let e = wip_track::guidance::pose_errors([xe[0], xe[1], xe[2]], [re[0], re[1], re[2]]);
        print!(
            "[along {:+.2e} lat {:+.2e} head worst {:.2e}] ",
            e.e_d,
            e.e_lat,
            r.summary.worst.final_heading_error.abs()
        );
        println!("{name:10} fell {}/{} at {:?}  final med {:.2e} worst {:.2e} max {:.2e} max|α| {:.3} effort {:.2e}", r.summary.n_fell, n, r.summary.worst.fell_at, r.summary.median.final_position_error, r.summary.worst.final_position_error, r.summary.worst.max_position_error, r.summary.worst.max_abs_alpha, r.summary.worst.control_effort);
    }
    Ok(())
}
