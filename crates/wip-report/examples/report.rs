//! The report's main use: an HTML page of a plan (and tracked runs).
//!
//! `cargo run -p wip-report --example report -- PLAN.json out/report.html`
//! (without arguments: the paper's plan fixture of wip-track, to report.html)
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let plan = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../wip-track/tests/data/paper-plan.json")
    });
    let out = args.next().unwrap_or_else(|| "report.html".into());
    let plan = wip_format::read_plan(&plan)?;
    let html = wip_report::plan_report(&plan, &[])?;
    std::fs::write(&out, &html)?;
    println!("wrote {out} ({} KiB)", html.len() / 1024);
    Ok(())
}
