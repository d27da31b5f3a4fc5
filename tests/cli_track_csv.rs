//! `wip track -o` and `--csv`: the result document (read back through the one
//! reader of `wip-format`) and the closed-loop time series as CSV.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `wip track` of the paper's plan fixture under `examples/scenarios/SCENARIO.json`
/// with the result written to `out` (and the extra arguments); the result read back.
fn track(scenario: &str, out: &Path, extra: &[&std::ffi::OsStr]) -> wip_format::Track {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = Command::new(env!("CARGO_BIN_EXE_wip"))
        .arg("track")
        .arg(root.join("crates/wip-track/tests/data/paper-plan.json"))
        .arg("--scenario")
        .arg(root.join(format!("examples/scenarios/{scenario}.json")))
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    wip_format::read_track(out).expect("a valid track result")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wip-track-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn track_writes_its_time_series_as_csv() {
    let dir = scratch("csv");
    let csv = dir.join("push.csv");
    let doc = track(
        "push",
        &dir.join("push.json"),
        &["--csv".as_ref(), csv.as_os_str()],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let n = doc.t.len();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), n + 1, "a header and one row per plant time");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 1 + 9 + 9 + 2 + 2);
    // Every column says its unit; the heading error is in rad, as in the JSON.
    assert_eq!(header[0], "t [s]");
    assert_eq!(*header.last().unwrap(), "heading_error [rad]");
    assert!(
        header.iter().all(|h| h.ends_with(']') && h.contains(" [")),
        "{header:?}"
    );
    // The CSV agrees with the JSON result: the last row's position error.
    let last: Vec<&str> = lines[n].split(',').collect();
    let pe: f64 = last[header.len() - 2].parse().unwrap();
    assert_eq!(pe, doc.position_error[n - 1]);
}

/// Sensor noise σ = 0.003 on every measured component, 20 seeds: TVLQR keeps
/// the robot up and ends within 1 cm (measured: worst 4.6 mm, median 1.8 mm).
#[test]
fn tvlqr_rejects_sensor_noise() {
    let doc = track("sensor-noise", &scratch("noise").join("noise.json"), &[]);
    let seeds = doc.seeds.expect("several seeds give a summary");
    assert_eq!((seeds.n, seeds.n_fell), (20, 0));
    let worst = seeds.worst.final_position_error;
    assert!(worst < 0.01, "worst final error {worst} m");
}
