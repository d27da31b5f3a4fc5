//! `wip report` end to end: plan and track files on disk, the command, the
//! page it writes, its errors that name the file and the field, and the page
//! in headless Chromium (the animation plays; a screenshot is written).
//! The pixel-level checks of the screenshot are in
//! `crates/wip-report/tests/report_browser.rs`.
//!
//! The browser part skips with a loud message when Chromium is absent and
//! `CI` is unset; under CI a missing Chromium is a failure.

#[path = "../crates/wip-report/tests/common/mod.rs"]
mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn work_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn wip(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .args(args)
        .output()
        .expect("running wip");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn wip_report_writes_a_page_that_plays_in_chromium() {
    let dir = work_dir("cli_report");
    let plan = synthetic_plan_json();
    let plan_path = dir.join("plan.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let mut track_paths = Vec::new();
    for (name, fall) in [("push", false), ("slope", true)] {
        let p = dir.join(format!("track-{name}.json"));
        std::fs::write(&p, synthetic_track_json(&plan, name, fall).to_string()).unwrap();
        track_paths.push(p);
    }
    let out = dir.join("out/report.html");
    let (ok, stderr) = wip(&[
        "report",
        plan_path.to_str().unwrap(),
        "--track",
        track_paths[0].to_str().unwrap(),
        "--track",
        track_paths[1].to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "wip report failed: {stderr}");
    let html = std::fs::read_to_string(&out).expect("report written");
    for id in [
        "id=\"anim\"",
        "id=\"fig-xy\"",
        "id=\"fig-energy\"",
        "id=\"fig-position-error\"",
        "id=\"solve-table\"",
        "id=\"tracking-table\"",
        "id=\"wip-data\"",
        "#2 slope (tvlqr, seed 0)",
    ] {
        assert!(html.contains(id), "page lacks {id}");
    }
    assert!(!html.contains("src=\"http") && !html.contains("<link"));

    let Some(chrome) = chromium_or_skip("wip_report_writes_a_page_that_plays_in_chromium") else {
        return;
    };
    let url = format!("file://{}?autoplay=1&speed=2", out.display());
    let dom = run_chromium(
        &chrome,
        &dir,
        "dom",
        &url,
        &[
            "--window-size=1300,900".into(),
            "--virtual-time-budget=2000".into(),
            "--dump-dom".into(),
        ],
    );
    let frame: u64 = attr_of(&dom, "id=\"anim\"", "data-frame")
        .and_then(|s| s.parse().ok())
        .expect("canvas data-frame");
    let time: f64 = attr_of(&dom, "id=\"anim\"", "data-time")
        .and_then(|s| s.parse().ok())
        .expect("canvas data-time");
    // 2 s of virtual time at 2x: about 4 s of plan time.
    assert!(frame > 5, "animation did not advance: frame {frame}");
    assert!(
        time > 1.0 && time <= 8.0,
        "animation time {time} s after 2 s at 2x"
    );
    let shot = dir.join("report.png");
    run_chromium(
        &chrome,
        &dir,
        "shot",
        &format!("file://{}?t=4&camera=follow", out.display()),
        &[
            "--window-size=1300,900".into(),
            "--virtual-time-budget=1000".into(),
            format!("--screenshot={}", shot.display()),
        ],
    );
    let len = std::fs::metadata(&shot).expect("screenshot written").len();
    assert!(len > 20_000, "screenshot suspiciously small: {len} bytes");
    eprintln!("screenshot: {}", shot.display());
}

#[test]
fn wip_report_errors_name_the_file_and_the_field() {
    let dir = work_dir("cli_report_errors");
    let out = dir.join("report.html");
    let missing = dir.join("no-such-plan.json");
    let (ok, stderr) = wip(&[
        "report",
        missing.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("cannot read") && stderr.contains("no-such-plan.json"),
        "{stderr}"
    );

    let mut plan = synthetic_plan_json();
    plan["states"][7] = serde_json::json!([1.0, 2.0]);
    let bad = dir.join("bad-plan.json");
    std::fs::write(&bad, plan.to_string()).unwrap();
    let (ok, stderr) = wip(&["report", bad.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("bad-plan.json: field `states[7]`, line 1, column")
            && stderr.contains("invalid length 2"),
        "{stderr}"
    );

    let good = dir.join("plan.json");
    std::fs::write(&good, synthetic_plan_json().to_string()).unwrap();
    let track = dir.join("track.json");
    std::fs::write(&track, "{\"format\": \"wip-track/1\", \"t\": [0, 1]}").unwrap();
    let (ok, stderr) = wip(&[
        "report",
        good.to_str().unwrap(),
        "--track",
        track.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("track.json: line 1, column") && stderr.contains("missing field"),
        "{stderr}"
    );
    assert!(!out.exists(), "no page is written on error");
}
