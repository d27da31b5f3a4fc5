//! Print the metrics of every controller on a set of scenarios over the
//! synthetic reference (a quick look without a planner):
//! `cargo run --release -p wip-track --example scenarios_table`.
use wip_track::reference::synthetic_reference;
use wip_track::scenario::Push;
use wip_track::{run_seeds, Controller, ControllerKind, ControllerRate, Scenario};
use wip_track::{Design, Disturbances, Plant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let reference = synthetic_reference(wip_model::Params::default(), 0.05, 160)?;
    let end = reference.states.last().unwrap();
    println!(
        "synthetic reference: end at ({:.3}, {:.3}, {:.3}), |v| {:.2e}",
        end[0],
        end[1],
        end[2],
        end[6].abs() + end[7].abs() + end[8].abs()
    );
    let base = Scenario::default();
    let mismatch = [("mb".to_string(), 1.2), ("b".to_string(), 1.1)]
        .into_iter()
        .collect();
    let scenarios: Vec<(&str, Scenario, usize)> = vec![
        (
            "nominal",
            Scenario {
                disturbances: Disturbances {
                    pushes: vec![Push {
                        t: 0.0,
                        d_valpha: 1e-6,
                    }],
                    ..base.clone().disturbances
                },
                ..base.clone()
            },
            1,
        ),
        (
            "push",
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
                    plant_scale: mismatch,
                    ..base.clone().plant
                },
                ..base.clone()
            },
            1,
        ),
        (
            "mismatch-push-noise",
            Scenario {
                plant: Plant {
                    plant_scale: [("mb".to_string(), 1.2), ("b".to_string(), 1.1)]
                        .into_iter()
                        .collect(),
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
            "saturation",
            Scenario {
                plant: Plant {
                    saturate: true,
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
        (
            "substeps",
            Scenario {
                plant: Plant {
                    substeps: 10,
                    ..base.clone().plant
                },
                ..base.clone()
            },
            1,
        ),
        (
            "substeps-plant-rate",
            Scenario {
                plant: Plant {
                    substeps: 10,
                    ..base.clone().plant
                },
                design: Design {
                    controller_rate: ControllerRate::Plant,
                    ..base.clone().design
                },
                ..base.clone()
            },
            1,
        ),
    ];
    for (name, sc, seeds) in &scenarios {
        for &kind in ControllerKind::ALL {
            let c = Controller::design(kind, &reference, sc)?;
            let r = run_seeds(&reference, &c, sc, *seeds)?;
            let w = &r.summary.worst;
            println!(
                "{name:22} {kind:10} fell {}/{} (first at {:?})  final err med {:.2e} worst {:.2e}  max err {:.2e}  max|α| {:.3}  effort {:.2e}",
                r.summary.n_fell, r.summary.n, w.fell_at, r.summary.median.final_position_error, w.final_position_error, w.max_position_error, w.max_abs_alpha, w.control_effort
            );
        }
    }
    Ok(())
}
