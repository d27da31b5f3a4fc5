//! Outputs end to end: all of them or none with written-through outputs, a
//! failed solve that keeps every file of the run before it, a closed
//! standard output that drops nothing, names the program makes inside a
//! folder never written through a link or a FIFO, shared folders whose
//! other hosts' temporaries are left alone.

mod common;

use common::{assert_bad_input, example, root, scratch, stderr, wip};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

fn paper_plan() -> PathBuf {
    root().join("crates/wip-track/tests/data/paper-plan.json")
}

fn mkfifo(path: &Path) {
    assert!(std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap()
        .success());
}

/// Run `cmd`, killed after `limit` (a hang is a failure, not a stuck test).
fn within(mut cmd: std::process::Command, limit: Duration) -> Output {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!("still running after {limit:?}: {}", stderr(&out));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn plan_cmd(spec: &str) -> std::process::Command {
    let mut cmd = wip();
    cmd.arg("plan").arg(example(spec)).arg("-q");
    cmd
}

#[test]
fn a_written_through_output_that_fails_replaces_nothing() {
    let dir = scratch("outputs-full");
    let keep = dir.join("keep.json");
    std::fs::write(&keep, "OLD").unwrap();
    let mut cmd = plan_cmd("straight-run.json");
    cmd.arg("-o").arg(&keep).args(["--csv", "/dev/full"]);
    let out = within(cmd, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "OLD");
    // wip track the same way.
    let mut cmd = wip();
    cmd.arg("track")
        .arg(paper_plan())
        .arg("--scenario")
        .arg(example("scenarios/push.json"))
        .arg("-o")
        .arg(&keep)
        .args(["--csv", "/dev/full", "-q"]);
    let out = within(cmd, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "OLD");
    // A FIFO nobody reads: an error at once, not a wait, and -o untouched.
    let fifo = dir.join("plan.csv");
    mkfifo(&fifo);
    let mut cmd = plan_cmd("straight-run.json");
    cmd.arg("-o").arg(&keep).arg("--csv").arg(&fifo);
    let out = within(cmd, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no process has open for reading"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "OLD");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_solve_keeps_the_plan_csv_and_log_of_the_run_before() {
    let dir = scratch("outputs-failed");
    let (plan, csv, log) = (
        dir.join("good.json"),
        dir.join("good.csv"),
        dir.join("good.log"),
    );
    let run = |spec: &str| {
        let mut cmd = plan_cmd(spec);
        cmd.arg("-o")
            .arg(&plan)
            .arg("--csv")
            .arg(&csv)
            .arg("--ipopt-log")
            .arg(&log);
        within(cmd, Duration::from_secs(120))
    };
    let good = run("straight-run.json");
    assert!(good.status.success(), "{}", stderr(&good));
    let before: Vec<Vec<u8>> = [&plan, &csv, &log]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let failed = run("infeasible-tight-torque.json");
    assert_eq!(failed.status.code(), Some(1), "{}", stderr(&failed));
    let after: Vec<Vec<u8>> = [&plan, &csv, &log]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(before == after, "the good run's files are kept");
    for name in ["good.failed.json", "good.failed.csv", "good.failed.log"] {
        assert!(dir.join(name).is_file(), "{name}: {}", stderr(&failed));
    }
    let p = wip_format::read_plan(&dir.join("good.failed.json")).unwrap();
    assert!(!p.converged);
    let text = std::fs::read_to_string(dir.join("good.failed.log")).unwrap();
    assert!(text.contains("Number of Iterations"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_standard_output_still_writes_the_other_outputs() {
    let dir = scratch("outputs-pipe");
    let csv = dir.join("pipe.csv");
    let mut child = plan_cmd("straight-run.json")
        .args(["-o", "-"])
        .arg("--csv")
        .arg(&csv)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before anything is written (`| head -c 0`).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&csv).unwrap().lines().count() > 10);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trailing_slash_is_refused_before_the_solve() {
    let dir = scratch("outputs-slash");
    let out = plan_cmd("paper-4-waypoints.json")
        .arg("-o")
        .arg(format!("{}/x/", dir.display()))
        .output()
        .unwrap();
    assert_bad_input(&out, &["-o", "ends with '/'"]);
    assert!(!dir.join("x").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

fn small_manifest(dir: &Path) -> PathBuf {
    let m = dir.join("m.jsonl");
    let lines = [
        serde_json::json!({"kind": "plan", "output": "paper", "spec": example("straight-run.json")}),
        serde_json::json!({"kind": "track", "output": "push", "plan": paper_plan(),
            "scenario": example("scenarios/push.json")}),
    ];
    std::fs::write(
        &m,
        lines.iter().map(|l| format!("{l}\n")).collect::<String>(),
    )
    .unwrap();
    m
}

fn batch(m: &Path, out_dir: &Path) -> std::process::Command {
    let mut cmd = wip();
    cmd.arg("batch")
        .arg(m)
        .arg("--out-dir")
        .arg(out_dir)
        .arg("-q");
    cmd
}

#[test]
fn planted_links_and_fifos_in_an_output_folder_are_replaced_not_followed() {
    let dir = scratch("outputs-planted");
    let m = small_manifest(&dir);
    let victim = dir.join("victim");
    std::fs::write(&victim, "precious").unwrap();
    let tc = dir.join("tc");
    std::fs::create_dir_all(&tc).unwrap();
    std::os::unix::fs::symlink(&victim, tc.join("paper.plan.json")).unwrap();
    std::os::unix::fs::symlink(&victim, tc.join("push.job.json")).unwrap();
    mkfifo(&tc.join("paper.job.json"));
    mkfifo(&tc.join("push.track.json"));
    let out = within(batch(&m, &tc), Duration::from_secs(120));
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for name in [
        "paper.plan.json",
        "paper.job.json",
        "push.track.json",
        "push.job.json",
    ] {
        let meta = std::fs::symlink_metadata(tc.join(name)).unwrap();
        assert!(meta.is_file(), "{name} is a regular file of the batch");
    }
    // wip track --out-dir the same way.
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    std::os::unix::fs::symlink(&victim, runs.join("push-tvlqr.json")).unwrap();
    let out = wip()
        .arg("track")
        .arg(paper_plan())
        .arg("--scenario")
        .arg(example("scenarios/push.json"))
        .args(["--controller", "tvlqr", "-q", "--out-dir"])
        .arg(&runs)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(wip_format::read_track(&runs.join("push-tvlqr.json")).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn another_hosts_temporaries_in_a_shared_folder_are_left_alone() {
    let dir = scratch("outputs-shared");
    let m = small_manifest(&dir);
    let shared = dir.join("shared");
    std::fs::create_dir_all(&shared).unwrap();
    // In flight on another node (pid 1 there), and in another PID namespace of this one.
    let boot = std::fs::read_to_string("/proc/sys/kernel/random/boot_id").unwrap_or_default();
    let host = format!("{:016x}", wip_format::hash::fnv1a(boot.trim().as_bytes()));
    let ns = std::fs::metadata("/proc/self/ns/pid").map_or(0, |m| {
        use std::os::unix::fs::MetadataExt;
        m.ino()
    });
    let foreign = [
        format!(".wip-0123456789abcdef-{ns}-4999999.AbCdEfGh.tmp"),
        format!(".wip-{host}-{}-4999999.AbCdEfGh.tmp", ns + 1),
        ".wip-4999999.AbCdEfGh.tmp".to_string(),
    ];
    for f in &foreign {
        std::fs::write(shared.join(f), "in flight").unwrap();
    }
    let out = within(batch(&m, &shared), Duration::from_secs(120));
    assert!(out.status.success(), "{}", stderr(&out));
    for f in &foreign {
        assert!(shared.join(f).is_file(), "{f} was removed");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_out_dir_is_named_as_given() {
    let dir = scratch("outputs-out-dir");
    let m = small_manifest(&dir);
    let out = batch(&m, Path::new("/proc/wip-batch-out"))
        .output()
        .unwrap();
    assert_bad_input(
        &out,
        &["--out-dir /proc/wip-batch-out", "does not accept new files"],
    );
    assert!(!stderr(&out).contains(".wip-batch"), "{}", stderr(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The paths of the `written:` line of a command's standard error (a
/// folder's files after its name, `DIR/{a, b}`, expanded; what the command
/// says after the names, ` (14 jobs)` or `: 801 rows …`, left out), or
/// `None` when there is no such line.
fn written(out: &Output) -> Option<Vec<PathBuf>> {
    let err = stderr(out);
    let line = err.lines().find_map(|l| l.strip_prefix("written: "))?;
    let names = line.split(" (").next().unwrap().split(": ").next().unwrap();
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in names.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&names[start..i]);
                start = i + 2;
            }
            _ => {}
        }
    }
    parts.push(&names[start..]);
    let mut paths = Vec::new();
    for part in parts {
        match part.split_once("/{") {
            Some((folder, files)) => paths.extend(
                files
                    .trim_end_matches('}')
                    .split(", ")
                    .map(|f| Path::new(folder).join(f)),
            ),
            None => paths.push(PathBuf::from(part)),
        }
    }
    Some(paths)
}

/// Run `wip ARGS` in `dir`; it succeeds and its `written:` line names
/// exactly `outputs` (relative to `dir`), each of which now exists.
fn names_its_outputs(dir: &Path, args: &[&str], outputs: &[&str]) {
    let out = wip().args(args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "wip {args:?}: {}", stderr(&out));
    let mut named = written(&out).unwrap_or_else(|| panic!("wip {args:?}: {}", stderr(&out)));
    let mut want: Vec<PathBuf> = outputs.iter().map(PathBuf::from).collect();
    named.sort();
    want.sort();
    assert_eq!(named, want, "wip {args:?}: {}", stderr(&out));
    for p in &want {
        assert!(
            dir.join(p).is_file(),
            "wip {args:?}: {} is not there",
            p.display()
        );
    }
}

#[test]
fn every_command_names_every_output_it_wrote_and_nothing_with_q() {
    let dir = scratch("outputs-named");
    let ex = |name: &str| example(name).display().to_string();
    let plan = paper_plan().display().to_string();
    let push = ex("scenarios/push.json");
    names_its_outputs(
        &dir,
        &[
            "plan",
            &ex("straight-run.json"),
            "-o",
            "p.json",
            "--csv",
            "p.csv",
            "--ipopt-log",
            "ip.log",
        ],
        &["p.json", "p.csv", "ip.log"],
    );
    names_its_outputs(
        &dir,
        &[
            "track",
            &plan,
            "--scenario",
            &push,
            "-o",
            "t.json",
            "--csv",
            "t.csv",
            "--out-dir",
            "runs",
        ],
        &["t.json", "t.csv", "runs/push-tvlqr.json"],
    );
    names_its_outputs(
        &dir,
        &[
            "track",
            &plan,
            "--compare",
            "--controller",
            "tvlqr,lqr-rest,open-loop",
            "--scenario",
            &push,
            "-o",
            "c.json",
            "--out-dir",
            "cmp",
        ],
        &[
            "c.json",
            "cmp/push-tvlqr.json",
            "cmp/push-lqr-rest.json",
            "cmp/push-open-loop.json",
        ],
    );
    names_its_outputs(&dir, &["replay", &plan, "-o", "r.json"], &["r.json"]);
    names_its_outputs(
        &dir,
        &["report", &plan, "--track", "t.json", "-o", "r.html"],
        &["r.html"],
    );
    names_its_outputs(
        &dir,
        &["export", &plan, "--rate", "100", "-o", "law.csv"],
        &["law.csv"],
    );
    names_its_outputs(
        &dir,
        &["robot", &ex("lab/robot-geometry.json"), "-o", "robot.json"],
        &["robot.json"],
    );
    names_its_outputs(
        &dir,
        &[
            "pendulum", "--method", "vi", "--h", "0.01", "--t", "1", "--out", "pend",
        ],
        &[
            "pend/vi.csv",
            "pend/vi_energy.svg",
            "pend/vi_xy.svg",
            "pend/vi_phase.svg",
            "pend/summary.json",
        ],
    );
    let m = small_manifest(&dir).display().to_string();
    let run = wip()
        .args(["batch", &m, "--out-dir", "b", "-q"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", stderr(&run));
    names_its_outputs(
        &dir,
        &["batch", "merge", &m, "--out-dir", "b"],
        &["b/summary.csv", "b/summary.json", "b/report.html"],
    );
    names_its_outputs(
        &dir,
        &["batch", "--sweep", &ex("batch/sweep.json"), "-o", "s.jsonl"],
        &["s.jsonl"],
    );
    // -q: the outputs, no line.
    for args in [
        vec!["track", &plan, "--scenario", &push, "-q", "-o", "t.json"],
        vec!["report", &plan, "-q", "-o", "r.html"],
        vec!["export", &plan, "--rate", "100", "-q", "-o", "law.csv"],
        vec!["batch", "merge", &m, "--out-dir", "b", "-q"],
    ] {
        let out = wip().args(&args).current_dir(&dir).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        assert_eq!(written(&out), None, "wip {args:?} -q: {}", stderr(&out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The pendulum's CSV spells its numbers by the workspace's one CSV rule
/// (`wip_format::num::csv`, as plans and track results do): a position of
/// 4e-5 m after one step of 3 ms is written in full, not as `4.4e-5`.
#[test]
fn pendulum_csv_numbers_follow_the_one_csv_rule() {
    let dir = scratch("pendulum-csv");
    let out = wip()
        .args(["pendulum", "--method", "vi", "--h", "0.003", "--t", "0.03"])
        .arg("--out")
        .arg(dir.join("pend"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(dir.join("pend/vi.csv")).unwrap();
    let mut small = 0;
    for field in csv.lines().skip(1).flat_map(|l| l.split(',')) {
        let v: f64 = field.parse().unwrap();
        assert_eq!(field, wip_format::num::csv(v), "{csv}");
        small += usize::from((1e-5..1e-4).contains(&v.abs()));
    }
    assert!(
        small > 0,
        "no number between 1e-5 and 1e-4 to tell the rules apart:\n{csv}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
