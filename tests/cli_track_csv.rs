//! `wip track --csv`: the closed-loop time series as CSV, one row per plant time.

use std::path::Path;
use std::process::Command;

#[test]
fn track_writes_its_time_series_as_csv() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("wip-track-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, json) = (dir.join("push.csv"), dir.join("push.json"));
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .arg("track")
        .arg(root.join("crates/wip-track/tests/data/paper-plan.json"))
        .arg("--scenario")
        .arg(root.join("examples/scenarios/push.json"))
        .arg("--csv")
        .arg(&csv)
        .arg("-o")
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let n = doc["t"].as_array().unwrap().len();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), n + 1, "a header and one row per plant time");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 1 + 9 + 9 + 2 + 2);
    assert_eq!(header[0], "t");
    assert_eq!(*header.last().unwrap(), "heading_error");
    // The CSV agrees with the JSON result: the last row's position error.
    let last: Vec<&str> = lines[n].split(',').collect();
    let pe: f64 = last[header.len() - 2].parse().unwrap();
    let json_pe = doc["position_error"].as_array().unwrap()[n - 1]
        .as_f64()
        .unwrap();
    assert_eq!(pe, json_pe);
}

/// Sensor noise σ = 0.003 on every measured component, 20 seeds: TVLQR keeps
/// the robot up and ends within 1 cm (measured: worst 4.6 mm, median 1.8 mm).
#[test]
fn tvlqr_rejects_sensor_noise() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out_path =
        std::env::temp_dir().join(format!("wip-sensor-noise-{}.json", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .arg("track")
        .arg(root.join("crates/wip-track/tests/data/paper-plan.json"))
        .arg("--scenario")
        .arg(root.join("examples/scenarios/sensor-noise.json"))
        .arg("-o")
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    let seeds = &doc["seeds"];
    assert_eq!(seeds["n"], 20);
    assert_eq!(seeds["n_fell"], 0);
    let worst = seeds["worst"]["final_position_error"].as_f64().unwrap();
    assert!(worst < 0.01, "worst final error {worst} m");
}
