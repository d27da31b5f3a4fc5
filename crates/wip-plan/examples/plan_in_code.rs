//! The planner as a library: build a spec in code, solve it, move a waypoint,
//! warm-start the new solve from the first plan in memory, and save it.
//!
//! `cargo run --release -p wip-plan --example plan_in_code`
use wip_plan::{solve, solve_from, PlanSettings, Spec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spec = |x: f64| {
        Spec::builder(0.05)
            .start(0.0, 0.0, 0.0)
            .waypoint(2.0, x, 0.5, None)
            .goal(4.0, 2.0, 0.0, 0.0)
            .build()
    };
    let settings = PlanSettings::default();
    let first = solve(&spec(1.0)?, &settings, None)?;
    println!(
        "cold: {} after {} iterations, objective {:.6e}",
        first.status, first.iterations, first.objective
    );
    let moved = solve_from(&spec(1.1)?, &settings, &first, None)?;
    println!(
        "waypoint moved 10 cm, warm start: {} after {} iterations, objective {:.6e}",
        moved.status, moved.iterations, moved.objective
    );
    let replay = wip_plan::replay(&moved, 0.01)?;
    println!(
        "open-loop replay leaves the plan by 1 cm at t = {:?} s",
        replay.first_exceeds
    );
    // Saved atomically, as `wip plan` writes plans (into the temporary
    // folder, not the working directory).
    let path = std::env::temp_dir().join("plan_in_code.plan.json");
    moved.save(&path)?;
    println!("plan saved to {}", path.display());
    Ok(())
}
