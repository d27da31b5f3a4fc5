//! The report's main use: an HTML page of a plan (and tracked runs).
//!
//! `cargo run -p wip-report --example report -- PLAN.json out/report.html`
//! (without arguments: the paper's plan fixture of wip-track, to out/report.html)
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let plan = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../wip-track/tests/data/paper-plan.json")
    });
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("out/report.html"));
    let plan = wip_format::read_plan(&plan)?;
    let html = wip_report::plan_report(&plan, &[])?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&out, &html)?;
    println!("wrote {} ({} KiB)", out.display(), html.len() / 1024);
    Ok(())
}
