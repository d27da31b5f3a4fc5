//! The metrics of every controller on a set of scenarios over the synthetic
//! reference (a quick look without a planner):
//! `cargo run --release -p wip-research --bin scenarios_table`.
#![warn(clippy::too_many_lines)]
use wip_research::scenario;
use wip_track::reference::synthetic_reference;
use wip_track::{run_seeds, Controller, ControllerKind, Scenario};

/// Name, the scenario file's JSON, seeds.
const SCENARIOS: [(&str, &str, usize); 8] = [
    (
        "nominal",
        r#"{"pushes": [{"t": 0.0, "d_valpha": 1e-6}]}"#,
        1,
    ),
    ("push", r#"{"pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#, 1),
    ("noise", r#"{"torque_noise": 0.005}"#, 20),
    ("mismatch", r#"{"plant_scale": {"mb": 1.2, "b": 1.1}}"#, 1),
    (
        "mismatch-push-noise",
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 1.0}], "torque_noise": 0.005}"#,
        20,
    ),
    (
        "saturation",
        r#"{"saturate": true, "pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#,
        1,
    ),
    ("substeps", r#"{"substeps": 10}"#, 1),
    (
        "substeps-plant-rate",
        r#"{"substeps": 10, "controller_rate": "plant"}"#,
        1,
    ),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let reference = synthetic_reference(wip_model::Params::default(), 0.05, 160)?;
    let end = reference.states.last().expect("a reference has states");
    println!(
        "synthetic reference: end at ({:.3}, {:.3}, {:.3}), |v| {:.2e}",
        end[0],
        end[1],
        end[2],
        end[6].abs() + end[7].abs() + end[8].abs()
    );
    for (name, json, seeds) in SCENARIOS {
        // Unsaturated but where the row says otherwise.
        let mut base = Scenario::default();
        base.plant.saturate = false;
        let sc = scenario(&base, json);
        for kind in ControllerKind::ALL {
            let c = Controller::design(kind, &reference, &sc)?;
            let r = run_seeds(&reference, &c, &sc, seeds)?;
            let w = &r.summary.worst;
            println!(
                "{name:22} {kind:10} fell {}/{} (first at {:?})  final err med {:.2e} worst {:.2e}  max err {:.2e}  max|α| {:.3}  effort {:.2e}",
                r.summary.n_fell, r.summary.n, w.fell_at, r.summary.median.final_position_error, w.final_position_error, w.max_position_error, w.max_abs_alpha, w.control_effort
            );
        }
    }
    Ok(())
}
