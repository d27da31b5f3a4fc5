//! The one reader of plan files: read a `wip-plan/1` document and print what
//! it holds, or the error every command would print (file, field, line, column).
//!
//! `cargo run -p wip-format --example read_plan -- out/plan.json`
//! (without an argument: the paper's plan fixture of wip-track)
use std::path::PathBuf;

fn main() {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../wip-track/tests/data/paper-plan.json")
        });
    match wip_format::read_plan(&path) {
        Ok(plan) => println!(
            "{}: {} ({} model), N = {} steps of h = {} s, objective {:.6e}, {}",
            path.display(),
            plan.status,
            plan.model,
            plan.n_steps,
            plan.h,
            plan.objective,
            if plan.multipliers.is_some() {
                "with multipliers (warm starts use them)"
            } else {
                "no multipliers"
            }
        ),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
