//! `wip batch` throughput, measured on the release binary (so the threads,
//! the records and the atomic writes count):
//!
//! 1. 40 plan jobs (the converging examples, waypoints moved by up to
//!    ±`WIP_BENCH_SHIFT` m, default 0.05): wall time with `--jobs 1` and
//!    `--jobs 2`, and the ratio of throughputs (target ≥ 1.7 on two cores);
//! 2. 10^4 closed-loop runs (`tvlqr-dob`, every shipped scenario × 556
//!    seeds) with `--jobs 2` (target ≤ 60 s), and the peak memory of that
//!    batch against one of 10^3 runs (it must not grow with the runs).
//!
//! Each batch runs `WIP_BENCH_RUNS` times (default 1) into a fresh folder;
//! the median is reported. Printed, and saved as JSON under `out/bench/batch.json`.
//! Run with `cargo bench -p wip --bench batch`.

use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// 40 plan jobs: the examples in turn, each waypoint (the goal when there is
/// none) moved by a deterministic random shift.
fn plan_manifest(dir: &Path) -> PathBuf {
    let examples = [
        "paper-4-waypoints",
        "slalom",
        "straight-run",
        "turn-on-the-spot",
        "obstacles-5",
        "obstacles-10",
        "tolerances",
    ];
    let shift = env_f64("WIP_BENCH_SHIFT", 0.05);
    let mut rng = rand::rngs::StdRng::seed_from_u64(16);
    let mut text = String::new();
    for i in 0..40 {
        let name = examples[i % examples.len()];
        let path = root().join(format!("examples/{name}.json"));
        let spec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let mut nudge = |pose: &mut serde_json::Value| {
            for axis in ["x", "y"] {
                let v = pose[axis].as_f64().unwrap_or(0.0);
                pose[axis] = serde_json::json!(v + rng.gen_range(-shift..=shift));
            }
        };
        let overrides = match spec["waypoints"].as_array() {
            Some(w) if !w.is_empty() => {
                let mut w = w.clone();
                w.iter_mut().for_each(&mut nudge);
                serde_json::json!({ "waypoints": w })
            }
            _ => {
                let mut g = spec["goal"].clone();
                nudge(&mut g);
                serde_json::json!({ "goal": g })
            }
        };
        let job = serde_json::json!({
            "kind": "plan", "output": format!("{name}-{i:02}"), "spec": path, "overrides": overrides
        });
        text.push_str(&format!("{job}\n"));
    }
    let m = dir.join("plans.jsonl");
    std::fs::write(&m, text).unwrap();
    m
}

/// Every shipped scenario × `seeds` seeds of `tvlqr-dob` on the paper's plan.
fn track_manifest(dir: &Path, seeds: usize, name: &str) -> (PathBuf, usize) {
    let plan = root().join("crates/wip-track/tests/data/paper-plan.json");
    let mut scenarios: Vec<PathBuf> = std::fs::read_dir(root().join("examples/scenarios"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    scenarios.sort();
    let mut text = String::new();
    for s in &scenarios {
        let stem = s.file_stem().unwrap().to_string_lossy();
        let job = serde_json::json!({
            "kind": "track", "output": stem, "plan": plan, "scenario": s,
            "controller": "tvlqr-dob", "seeds": seeds
        });
        text.push_str(&format!("{job}\n"));
    }
    let m = dir.join(name);
    std::fs::write(&m, text).unwrap();
    (m, scenarios.len() * seeds)
}

/// What one batch took.
#[derive(Clone, Copy)]
struct Took {
    /// Wall-clock seconds.
    wall: f64,
    /// Peak memory (KiB), when /usr/bin/time is there.
    kib: Option<u64>,
    /// CPU seconds (user + system), when /usr/bin/time is there: the cores it
    /// got on a shared machine are `cpu / wall`.
    cpu: Option<f64>,
}

/// Run a batch into a fresh folder.
fn run(manifest: &Path, out: &Path, jobs: usize) -> Took {
    let _ = std::fs::remove_dir_all(out);
    let time = Path::new("/usr/bin/time");
    let mut cmd = if time.is_file() {
        let mut c = Command::new(time);
        c.args(["-f", "%M %U %S"]).arg(env!("CARGO_BIN_EXE_wip"));
        c
    } else {
        Command::new(env!("CARGO_BIN_EXE_wip"))
    };
    cmd.arg("batch")
        .arg(manifest)
        .arg("--out-dir")
        .arg(out)
        .args(["--jobs", &jobs.to_string(), "-q"]);
    let started = Instant::now();
    let o = cmd.output().unwrap();
    let seconds = started.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    // 1: a job did not converge (recorded); the throughput still counts.
    assert!(matches!(o.status.code(), Some(0 | 1)), "{err}");
    let last: Vec<&str> = err
        .lines()
        .last()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let kib = last.first().and_then(|v| v.parse().ok());
    let cpu = match (
        last.get(1).and_then(|v| v.parse::<f64>().ok()),
        last.get(2).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => Some(u + s),
        _ => None,
    };
    Took {
        wall: seconds,
        kib,
        cpu,
    }
}

/// The median wall time of `runs` batches and the cores the median one got.
fn timed(runs: usize, manifest: &Path, out: &Path, jobs: usize) -> (f64, Option<f64>) {
    let mut took: Vec<Took> = (0..runs).map(|_| run(manifest, out, jobs)).collect();
    took.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    let m = took[took.len() / 2];
    (m.wall, m.cpu.map(|c| c / m.wall))
}

fn main() {
    let runs = std::env::var("WIP_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1usize)
        .max(1);
    let dir = std::env::temp_dir().join(format!("wip-bench-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let plans = plan_manifest(&dir);
    let (t1, c1) = timed(runs, &plans, &dir.join("p1"), 1);
    let (t2, c2) = timed(runs, &plans, &dir.join("p2"), 2);
    let summary = Command::new(env!("CARGO_BIN_EXE_wip"))
        .arg("batch")
        .arg("merge")
        .arg(&plans)
        .arg("--out-dir")
        .arg(dir.join("p2"))
        .arg("-q")
        .output()
        .unwrap();
    assert!(summary.status.success());
    let csv = std::fs::read_to_string(dir.join("p2/summary.csv")).unwrap();
    let converged = csv.lines().filter(|l| l.contains(",plan,ok,")).count();
    // The jobs' own times (the records of the serial run): the best a
    // two-thread schedule can do is max(sum / 2, longest job).
    let mut job_seconds: Vec<f64> = std::fs::read_dir(dir.join("p1"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".job.json"))
        .map(|e| {
            let r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(e.path()).unwrap()).unwrap();
            r["wall_seconds"].as_f64().unwrap_or(f64::NAN)
        })
        .collect();
    job_seconds.sort_by(f64::total_cmp);
    let sum: f64 = job_seconds.iter().sum();
    let longest = job_seconds.last().copied().unwrap_or(0.0);
    println!("== 40 plan jobs (examples, waypoints moved; {converged} converged)");
    println!(
        "jobs' own times: {sum:.2} s in all, longest {longest:.2} s: two threads can at best \
         take {:.2} s (ratio {:.2})",
        (sum / 2.0).max(longest),
        t1 / (sum / 2.0).max(longest)
    );
    let cores = |c: Option<f64>| c.map_or("?".into(), |c| format!("{c:.2}"));
    println!(
        "--jobs 1: {t1:.2} s ({:.1} jobs/s; {} cores used on average)",
        40.0 / t1,
        cores(c1)
    );
    println!(
        "--jobs 2: {t2:.2} s ({:.1} jobs/s; {} cores used on average)",
        40.0 / t2,
        cores(c2)
    );
    println!("throughput ratio: {:.2} (target ≥ 1.7)", t1 / t2);

    let (small, n_small) = track_manifest(&dir, 56, "runs-1e3.jsonl");
    let (big, n_big) = track_manifest(&dir, 556, "runs-1e4.jsonl");
    let small_runs: Vec<Took> = (0..runs).map(|_| run(&small, &dir.join("r3"), 2)).collect();
    let big_runs: Vec<Took> = (0..runs).map(|_| run(&big, &dir.join("r4"), 2)).collect();
    let ts = median(small_runs.iter().map(|r| r.wall).collect());
    let tb = median(big_runs.iter().map(|r| r.wall).collect());
    let ms = small_runs.iter().filter_map(|r| r.kib).max();
    let mb = big_runs.iter().filter_map(|r| r.kib).max();
    println!("== closed-loop runs, tvlqr-dob, every shipped scenario × seeds, --jobs 2");
    println!(
        "{n_small} runs: {ts:.2} s, peak memory {}",
        ms.map_or("?".into(), |k| format!("{:.1} MiB", k as f64 / 1024.0))
    );
    println!(
        "{n_big} runs: {tb:.2} s (target ≤ 60 s; {:.0} runs/s), peak memory {}",
        n_big as f64 / tb,
        mb.map_or("?".into(), |k| format!("{:.1} MiB", k as f64 / 1024.0))
    );
    let json = serde_json::json!({
        "plan_jobs": 40, "plan_converged": converged,
        "plan_job_seconds_sum": sum, "plan_job_seconds_longest": longest,
        "plan_cores_jobs1": c1, "plan_cores_jobs2": c2,
        "plan_seconds_jobs1": t1, "plan_seconds_jobs2": t2, "plan_throughput_ratio": t1 / t2,
        "track_runs_small": n_small, "track_seconds_small": ts, "track_peak_kib_small": ms,
        "track_runs": n_big, "track_seconds": tb, "track_peak_kib": mb,
    });
    let out = root().join("out/bench");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join("batch.json"),
        serde_json::to_string_pretty(&json).unwrap(),
    )
    .unwrap();
    println!("saved {}", out.join("batch.json").display());
    let _ = std::fs::remove_dir_all(&dir);
}
