//! Write the synthetic reference as a `wip-plan/1` file, for trying `wip track`
//! without a planner: `cargo run -p wip-track --example synthetic_plan -- out/synthetic-plan.json`.
use wip_track::reference::synthetic_reference;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "out/synthetic-plan.json".into());
    let (h, n) = (0.05, 160);
    let r = synthetic_reference(wip_model::Params::default(), h, n)?;
    let mut doc: wip_format::Plan = wip_format::Plan::from_motion(
        "synthetic",
        r.params,
        wip_format::Bounds::default(),
        h,
        r.states,
        r.controls,
    );
    doc.message =
        "not a plan: the explicit model driven by the rest LQR towards a moving setpoint".into();
    if let Some(dir) = std::path::Path::new(&path).parent() {
        std::fs::create_dir_all(dir)?;
    }
    doc.save(std::path::Path::new(&path))?;
    println!("wrote {path}");
    Ok(())
}
