//! The same spec gives bit-identical plans across runs (fixed orderings, no
//! randomness in the set-up), and the plan records what produced it.

use std::path::Path;
use std::process::Command;

/// Run `wip plan` on a spec and return the plan JSON without its timings.
fn plan_once(spec: &str, out: &Path) -> serde_json::Value {
    let status = Command::new(env!("CARGO_BIN_EXE_wip"))
        .args(["plan", spec, "--quiet", "--force", "-o"])
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success());
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    let obj = v.as_object_mut().unwrap();
    for timing in ["solve_seconds", "function_seconds"] {
        assert!(obj.remove(timing).is_some(), "the plan records {timing}");
    }
    v
}

#[test]
fn the_same_spec_gives_bit_identical_plans_across_processes() {
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper-4-waypoints.json");
    let dir = std::env::temp_dir().join(format!("wip-repro-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = plan_once(spec.to_str().unwrap(), &dir.join("a.json"));
    let b = plan_once(spec.to_str().unwrap(), &dir.join("b.json"));
    // serde_json prints floats with their shortest round-trip representation,
    // so equal text means equal bits.
    assert_eq!(a.to_string(), b.to_string(), "two runs differ");
    // What produced the plan is recorded.
    assert!(a["versions"]["ipopt"].as_str().unwrap().starts_with("3."));
    assert!(!a["versions"]["wip"].as_str().unwrap().is_empty());
    let options = a["options"].as_array().unwrap();
    assert!(
        options.iter().any(|o| o[0] == "tol"),
        "options recorded: {options:?}"
    );
    assert_eq!(a["spec"]["h"], 0.05);
}
