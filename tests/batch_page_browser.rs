//! The page of a merged batch study in headless Chromium: at 1400 px wide
//! its jobs tables fit the window without scrolling sideways, with plan
//! and track jobs, swept robot and scenario fields (a sweep over pushes
//! and `plant_scale`), long job names and a failed job's reason.
//!
//! Skips with a loud message when Chromium is absent and `CI` is unset;
//! under CI a missing Chromium is a failure.

#[path = "../crates/wip-report/tests/common/mod.rs"]
mod common;

use common::{attr_of, chromium_or_skip, run_chromium};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn wip(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wip"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// A study: plan jobs over the body's mass and the model, track jobs over
/// two plants, two pushes and two controllers, and a job that fails.
fn study(dir: &Path) -> PathBuf {
    let ex = |p: &str| root().join("examples").join(p);
    let sweep = dir.join("sweep.json");
    let plan = root().join("crates/wip-track/tests/data/paper-plan.json");
    let jobs = json!({"jobs": [
        {"kind": "plan", "spec": [ex("straight-run.json"), ex("turn-on-the-spot.json")],
         "output": "{spec}-mb{params.mb}-{model}-{n}",
         "overrides": {"params": [{"mb": 0.25}, {"mb": 0.3}], "model": ["explicit", "implicit"]}},
        {"kind": "track", "plan": [plan], "scenario": [ex("scenarios/push.json")],
         "output": "{scenario}-{controller}-mb{plant_scale.mb}-push{pushes}-{n}",
         "scenario_overrides": {
             "plant_scale": [{"mb": 1.0}, {"mb": 1.2}],
             "pushes": [[{"t": 1.0, "d_valpha": 1.0}], [{"t": 1.0, "d_valpha": 2.0}]]},
         "controller": ["tvlqr", "lqr-rest"], "seeds": [3]},
        {"kind": "track", "spec": [ex("straight-run.json")], "overrides": {"h": [-1]},
         "scenario": [ex("scenarios/nominal.json")], "output": "bad-{n}"}
    ]});
    std::fs::write(&sweep, jobs.to_string()).unwrap();
    let out = wip(
        dir,
        &["batch", "--sweep", "sweep.json", "-o", "study.jsonl"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let manifest = std::fs::read_to_string(dir.join("study.jsonl")).unwrap();
    // `{params.mb}` and `{plant_scale.mb}` are the values, not an index.
    assert!(
        manifest.contains("\"output\":\"straight-run-mb0.25-explicit-00\""),
        "{manifest}"
    );
    assert!(
        manifest.contains("\"output\":\"push-tvlqr-mb1.2-push1-"),
        "{manifest}"
    );
    dir.join("study.jsonl")
}

#[test]
fn a_studys_jobs_tables_fit_a_1400_px_window() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("batch_page_1400");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = study(&dir);
    let m = manifest.to_str().unwrap();
    let run = wip(&dir, &["batch", m, "--out-dir", "out", "-q", "--jobs", "2"]);
    assert_eq!(
        run.status.code(),
        Some(1),
        "the bad job fails, the others run"
    );
    let merged = wip(&dir, &["batch", "merge", m, "--out-dir", "out", "-q"]);
    assert_eq!(merged.status.code(), Some(1));
    let html = std::fs::read_to_string(dir.join("out/report.html")).unwrap();
    for part in [
        "id=\"batch-jobs-plan\"",
        "id=\"batch-jobs-track\"",
        "<tr class=\"reason\">",
    ] {
        assert!(html.contains(part), "{part}");
    }
    let Some(chrome) = chromium_or_skip("a_studys_jobs_tables_fit_a_1400_px_window") else {
        return;
    };
    // The page measured where it is drawn: how much wider than the window
    // each table and the document are.
    let measured = dir.join("out/measured.html");
    std::fs::write(
        &measured,
        html + "<script>window.addEventListener('load', function () {
  var w = document.documentElement.clientWidth, over = [];
  document.querySelectorAll('.batch-jobs table').forEach(function (t) {
    over.push(t.id + ':' + Math.round(t.getBoundingClientRect().right - w));
  });
  over.push('document:' + (document.documentElement.scrollWidth - w));
  document.body.setAttribute('data-over', over.join(','));
});</script>",
    )
    .unwrap();
    let dom = run_chromium(
        &chrome,
        &dir,
        "batch",
        &format!("file://{}", measured.display()),
        &[
            "--window-size=1400,900".into(),
            "--virtual-time-budget=1000".into(),
            "--dump-dom".into(),
        ],
    );
    let over = attr_of(&dom, "data-over=", "data-over").expect("the page measured itself");
    eprintln!("past the right edge at 1400 px (px): {over}");
    let parts: Vec<(&str, i64)> = over
        .split(',')
        .map(|p| {
            let (name, px) = p.split_once(':').unwrap();
            (name, px.parse().unwrap())
        })
        .collect();
    assert_eq!(parts.len(), 3, "{over}");
    for (name, px) in parts {
        assert!(px <= 0, "{name} is {px} px wider than a 1400 px window");
    }
}
