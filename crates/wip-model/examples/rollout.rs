//! The model's main use: step the robot. Drives MODEL.md's robot for 0.4 s
//! with equal then unequal wheel torques through the explicit variational
//! model and prints where it went (open loop the body tips: the robot is
//! unstable without feedback, which is what wip-track adds).
//!
//! `cargo run --release -p wip-model --example rollout`
use wip_model::state::{ALPHA, NX, THETA, X, Y};
use wip_model::{Model, Params};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Model::new(Params::default())?;
    let h = 0.01;
    let mut controls = vec![[1e-3, 1e-3]; 20];
    controls.extend(vec![[1e-3, -1e-3]; 20]);
    let states = model.rollout(h, &[0.0; NX], &controls)?;
    for (k, s) in states.iter().enumerate().step_by(5) {
        println!(
            "t = {:4.2} s: x = {:+.4} m, y = {:+.4} m, θ = {:+.4} rad, α = {:+.4} rad, E = {:.6} J",
            k as f64 * h,
            s[X],
            s[Y],
            s[THETA],
            s[ALPHA],
            model.energy(s)
        );
    }
    Ok(())
}
