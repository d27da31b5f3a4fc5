//! The tracker's main use: a plan document in, a closed-loop run out. Reads
//! a plan (default: the paper's plan fixture), designs TVLQR along it and
//! simulates a 2 rad/s push on the tilt rate at t = 1 s, with and without
//! feedback.
//!
//! `cargo run --release -p wip-track --example track_plan -- [PLAN.json]`
use std::path::PathBuf;
use wip_track::{simulate, Controller, ControllerKind, Push, Reference, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/paper-plan.json")
        });
    let plan = wip_format::read_plan(&path)?;
    let reference = Reference::from_plan(&plan)?;
    let mut scenario = Scenario::default();
    scenario.disturbances.pushes = vec![Push {
        t: 1.0,
        d_valpha: 2.0,
    }];
    for kind in [ControllerKind::OpenLoop, ControllerKind::Tvlqr] {
        let controller = Controller::design(kind, &reference, &scenario)?;
        let m = simulate(&reference, &controller, &scenario, 0)?.metrics;
        match m.fell_at {
            Some(t) if m.fell => println!("{kind:9}: falls at t = {t:.2} s"),
            _ => println!(
                "{kind:9}: stays up, final position error {:.2e} m (max {:.2e} m)",
                m.final_position_error, m.max_position_error
            ),
        }
    }
    Ok(())
}
