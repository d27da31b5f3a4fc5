//! Run a law exported by `wip export` (JSON) as a robot's controller would,
//! against the explicit model at the exported rate as the plant, and report
//! how far the robot strays from the reference (docs/EXPORT.md):
//!
//! ```text
//! wip export out/plan.json --rate 100 -o out/law.json
//! cargo run --release -p wip-track --example run_export -- out/law.json [TILT0]
//! ```
//!
//! `TILT0` (rad, default 0) starts the robot tilted off the plan's start.

use wip_model::state::*;
use wip_model::{Model, StepError};
use wip_track::export::ExportDocument;

/// The exported law in a loop: measure `z`, look up row `i`, command
/// `τ = τ_ff − K (z − z_ref)`, let the plant move one controller step.
/// The rows after the last hold it (its gain keeps the final rest).
pub fn run_law(
    law: &ExportDocument,
    plant: &Model,
    mut x: State,
    steps: usize,
) -> Result<Vec<State>, StepError> {
    // The wheels' physical angles and speeds are s times the model's (s = 2 for
    // the paper's kinematics, 1 rolling): what encoders against the vertical read.
    let s = plant.params().physical_wheel_scale();
    let mut states = vec![x];
    for step in 0..steps {
        let i = step.min(law.n_rows - 1);
        #[rustfmt::skip]
        let z = [x[X], x[Y], x[THETA], x[ALPHA], s * x[PHI1], s * x[PHI2],
                 x[VALPHA], s * x[VPHI1], s * x[VPHI2]];
        let z_ref = law.reference_state(i);
        let feedforward = [law.tau_left[i], law.tau_right[i]];
        let tau: [f64; 2] = std::array::from_fn(|side| {
            let k = &law.gain[i][side];
            feedforward[side] - (0..NX).map(|c| k[c] * (z[c] - z_ref[c])).sum::<f64>()
        });
        x = plant.explicit_step(law.h, &x, &tau)?;
        states.push(x);
    }
    Ok(states)
}

/// The model state of row `i`'s reference (the law's wheel variables back in the model's).
pub fn model_state(law: &ExportDocument, plant: &Model, i: usize) -> State {
    let s = plant.params().physical_wheel_scale();
    let mut x = law.reference_state(i);
    for j in [PHI1, PHI2, VPHI1, VPHI2] {
        x[j] /= s;
    }
    x
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: run_export LAW.json [TILT0]")?;
    let tilt: f64 = args.next().map_or(Ok(0.0), |a| a.parse())?;
    let law: ExportDocument = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let plant = Model::new(law.params)?;
    let mut x0 = model_state(&law, &plant, 0);
    x0[ALPHA] += tilt;
    let states = run_law(&law, &plant, x0, law.n_rows - 1)?;
    let worst = states
        .iter()
        .enumerate()
        .map(|(i, x)| (x[X] - law.x[i]).hypot(x[Y] - law.y[i]))
        .fold(0.0, f64::max);
    println!(
        "{} steps at {} Hz from a start tilted {tilt} rad: the robot stays within {worst:.3e} m of the reference \
         (the reference within {:.3e} m of the plan)",
        law.n_rows - 1,
        law.rate_hz,
        law.plan_deviation
    );
    Ok(())
}
