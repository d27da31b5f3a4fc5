//! Synthetic inputs and a headless-Chromium driver for the report tests
//! (also used by the workspace test `tests/report_browser.rs` through `#[path]`,
//! so nothing here needs more than serde_json).
#![allow(dead_code)]

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Robot parameters of MODEL.md.
pub const RW: f64 = 0.0331;
pub const DW: f64 = 0.049;

/// A smooth, kinematically consistent plan through the paper's waypoints
/// region: the path is a closed curve, the heading its tangent (continuous),
/// the wheel rates those of rolling without slip under eq. (12)
/// (u = rw (vφ1 + vφ2), θ̇ = (rw/dw)(vφ2 − vφ1)), the tilt follows the
/// forward acceleration. N = 160 steps of h = 0.05 s.
pub fn synthetic_plan_json() -> serde_json::Value {
    let n = 160;
    let h = 0.05;
    let tt = n as f64 * h;
    let t: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    let pos = |s: f64| {
        let w = 2.0 * std::f64::consts::PI * s / tt;
        (
            3.0 + 2.0 * w.sin(),
            0.5 + 2.5 * (1.0 - w.cos()) * (0.6 + 0.4 * w.sin()),
        )
    };
    let d = 1e-4;
    let vel = |s: f64| {
        let (a, b) = (pos(s + d), pos(s - d));
        ((a.0 - b.0) / (2.0 * d), (a.1 - b.1) / (2.0 * d))
    };
    let mut theta_prev: Option<f64> = None;
    let mut states = Vec::new();
    let (mut phi1, mut phi2) = (0.0, 0.0);
    for (k, &s) in t.iter().enumerate() {
        let (x, y) = pos(s);
        let (vx, vy) = vel(s);
        let mut th = vy.atan2(vx);
        if let Some(p) = theta_prev {
            // Keep the heading continuous.
            while th - p > std::f64::consts::PI {
                th -= 2.0 * std::f64::consts::PI;
            }
            while th - p < -std::f64::consts::PI {
                th += 2.0 * std::f64::consts::PI;
            }
        }
        theta_prev = Some(th);
        let speed = vx.hypot(vy);
        let (v2x, v2y) = vel(s + 1e-3);
        let (v0x, v0y) = vel(s - 1e-3);
        let acc = (v2x.hypot(v2y) - v0x.hypot(v0y)) / 2e-3;
        let curv = (vx * (v2y - v0y) - vy * (v2x - v0x)) / 2e-3 / speed.powi(2).max(1e-9);
        let sum = speed / RW;
        let diff = curv * DW / RW;
        let (v1, v2) = (0.5 * (sum - diff), 0.5 * (sum + diff));
        if k > 0 {
            phi1 += h * v1;
            phi2 += h * v2;
        }
        let alpha = (0.08 * acc).clamp(-0.45, 0.45);
        let valpha = 0.08 * 0.3 * (2.0 * std::f64::consts::PI * s / tt).cos();
        states.push(vec![x, y, th, alpha, phi1, phi2, valpha, v1, v2]);
    }
    let controls: Vec<Vec<f64>> = t[..n]
        .iter()
        .map(|&s| {
            let w = 2.0 * std::f64::consts::PI * s / tt;
            vec![0.06 * (2.0 * w).sin(), 0.05 * (2.0 * w + 0.7).sin()]
        })
        .collect();
    let waypoints: Vec<serde_json::Value> = [0usize, 40, 80, 120, 160]
        .iter()
        .map(|&k| {
            serde_json::json!({
                "node": k, "t": t[k], "x": states[k][0], "y": states[k][1], "theta": states[k][2]
            })
        })
        .collect();
    serde_json::json!({
        "format": "wip-plan/1",
        "status": "solved", "converged": true, "message": "",
        "objective": 0.0123, "iterations": 42, "solve_seconds": 0.21, "function_seconds": 0.004,
        "model": "explicit", "hessian": "exact", "init": "consistent",
        "h": h, "n_steps": n,
        "params": { "rw": RW, "dw": DW, "mw": 0.028, "mb": 0.277, "b": 0.04867, "g": 9.81,
                    "IWyy": 7.411e-6, "IWzz": 4.957e-6, "IBxx": 5.43108e-4, "IByy": 4.81457e-4,
                    "IBzz": 1.53951e-4 },
        "bounds": { "tau_max": 0.1, "v_max": 50, "alpha_max": 0.5 },
        "t": t, "states": states, "controls": controls, "waypoints": waypoints,
        "max_dynamics_residual": 1e-10, "max_bound_violation": 0.0,
        "spec": { "note": "synthetic" },
        "versions": { "wip": "0.1.0", "ipopt": "3.11.9" },
        "some_future_field": [1, 2, 3]
    })
}

/// A closed-loop run over `plan`: the plan's states with a position offset
/// that grows then decays (and, with `fall`, a tilt that runs away after 5 s).
pub fn synthetic_track_json(
    plan: &serde_json::Value,
    scenario: &str,
    fall: bool,
) -> serde_json::Value {
    // Runs differ by scenario so their lines do not coincide.
    let gain = 1.0 + scenario.len() as f64 * 0.15;
    let t: Vec<f64> = serde_json::from_value(plan["t"].clone()).unwrap();
    let reference: Vec<Vec<f64>> = serde_json::from_value(plan["states"].clone()).unwrap();
    let mut states = reference.clone();
    let mut fell_at = None;
    for (k, s) in states.iter_mut().enumerate() {
        let tk = t[k];
        let bump = 0.25 * gain * (tk / 2.0) * (-tk / 3.0).exp();
        s[0] += bump * (1.3 * tk).cos();
        s[1] += bump * (0.9 * tk).sin();
        s[2] += 0.4 * bump;
        s[3] += 0.3 * bump * (2.0 * tk).sin();
        s[7] *= 1.0 + 0.4 * bump;
        s[8] *= 1.0 - 0.3 * bump;
        if fall && tk > 5.0 {
            s[3] = (s[3] + 0.9 * (tk - 5.0).powi(2)).min(1.5);
            if s[3] > 0.5 && fell_at.is_none() {
                fell_at = Some(tk);
            }
        }
    }
    let pos_err: Vec<f64> = states
        .iter()
        .zip(&reference)
        .map(|(s, r)| (s[0] - r[0]).hypot(s[1] - r[1]))
        .collect();
    let head_err: Vec<f64> = states
        .iter()
        .zip(&reference)
        .map(|(s, r)| s[2] - r[2])
        .collect();
    let controls: Vec<Vec<f64>> = plan["controls"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(k, u)| {
            let e = pos_err[k];
            vec![
                u[0].as_f64().unwrap() + 0.1 * gain * e,
                u[1].as_f64().unwrap() - 0.1 * gain * e,
            ]
        })
        .collect();
    let max_pos = pos_err.iter().cloned().fold(0.0, f64::max);
    serde_json::json!({
        "format": "wip-track/1", "controller": "tvlqr", "scenario": scenario, "seed": 0,
        "h": 0.05, "plant_substeps": 1,
        "t": t, "states": states, "reference": reference, "controls": controls,
        "position_error": pos_err, "heading_error": head_err,
        "metrics": { "max_position_error": max_pos, "final_position_error": pos_err.last(),
                     "final_heading_error": head_err.last(), "max_abs_alpha": 0.3,
                     "fell": fall, "fell_at": fell_at, "control_effort": 0.02 }
    })
}

/// The Chromium binary, if any: `$WIP_CHROMIUM`, else the first of
/// `chromium`, `chromium-browser`, `google-chrome` on `PATH`.
pub fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("WIP_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser", "google-chrome"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Chromium for the tests, or `None` (after a loud message) when it is absent
/// outside CI. Under CI (env `CI` set) a missing Chromium fails the test.
pub fn chromium_or_skip(test: &str) -> Option<PathBuf> {
    match find_chromium() {
        Some(p) => Some(p),
        None if std::env::var_os("CI").is_some() => panic!(
            "{test}: Chromium not found (CI is set, so this is a failure): install Debian's \
             `chromium` package (`make setup`) or set WIP_CHROMIUM"
        ),
        None => {
            // Written to the stderr handle, not with eprintln!, so that the test
            // harness does not capture (and hide) it.
            let _ = writeln!(
                std::io::stderr(),
                "\n==============================================================\n\
                 SKIPPED {test}: Chromium not found on PATH (and CI is unset).\n\
                 Install it with `make setup` (Debian package `chromium`) or\n\
                 set WIP_CHROMIUM=/path/to/chromium to run this test.\n\
                 ==============================================================\n"
            );
            None
        }
    }
}

/// Run headless Chromium on `url` with `extra` arguments and a fresh profile
/// under `work`; returns stdout. Fails on an uncaught JavaScript error in
/// the page; killed after 90 s.
pub fn run_chromium(chrome: &Path, work: &Path, tag: &str, url: &str, extra: &[String]) -> String {
    let profile = work.join(format!("profile-{tag}"));
    let _ = std::fs::remove_dir_all(&profile);
    let mut cmd = Command::new(chrome);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        "--disable-default-apps",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-quic",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        "--mute-audio",
        // Page console messages go to stderr, where uncaught errors are looked for.
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("starting chromium");
    let deadline = Instant::now() + Duration::from_secs(90);
    // Read stdout on a thread so a large DOM cannot block the child.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    loop {
        match child.try_wait().expect("waiting for chromium") {
            Some(status) => {
                let stdout = reader.join().unwrap();
                let stderr = err_reader.join().unwrap();
                assert!(status.success(), "chromium failed ({status}):\n{stderr}");
                let js_errors: Vec<&str> = stderr
                    .lines()
                    .filter(|l| l.contains(":CONSOLE") && l.contains("Uncaught"))
                    .collect();
                assert!(
                    js_errors.is_empty(),
                    "JavaScript errors on {url}:\n{}",
                    js_errors.join("\n")
                );
                let _ = std::fs::remove_dir_all(&profile);
                return stdout;
            }
            None if Instant::now() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("chromium did not finish within 90 s on {url}");
            }
            None => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// The value of `attr="..."` on the element whose opening tag contains `marker` (e.g. `id="anim"`).
pub fn attr_of(dom: &str, marker: &str, attr: &str) -> Option<String> {
    let at = dom.find(marker)?;
    let start = dom[..at].rfind('<')?;
    let end = start + dom[start..].find('>')?;
    let tag = &dom[start..end];
    let key = format!("{attr}=\"");
    let i = tag.find(&key)? + key.len();
    let j = i + tag[i..].find('"')?;
    Some(tag[i..j].to_string())
}

/// `data-rect="x,y,w,h"` of an element, in CSS pixels.
pub fn rect_of(dom: &str, marker: &str) -> Option<[u32; 4]> {
    let r = attr_of(dom, marker, "data-rect")?;
    let v: Vec<u32> = r.split(',').filter_map(|s| s.trim().parse().ok()).collect();
    (v.len() == 4).then(|| [v[0], v[1], v[2], v[3]])
}
