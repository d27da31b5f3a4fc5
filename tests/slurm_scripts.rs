//! The Slurm scripts without a cluster: the task's shard is its array index
//! out of an explicit K (validated), its exit code is wip's, and the output
//! folder defaults to wip's own rule.

mod common;

use common::{example, root, scratch, stderr};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn script(name: &str) -> PathBuf {
    root().join("scripts/slurm").join(name)
}

/// Run `wip-batch.sbatch ARGS` as task `task` of an array, in `cwd`.
fn task(cwd: &Path, task: &str, args: &[&std::ffi::OsStr]) -> Output {
    Command::new("bash")
        .arg(script("wip-batch.sbatch"))
        .args(args)
        .current_dir(cwd)
        .env("WIP", env!("CARGO_BIN_EXE_wip"))
        .env("SLURM_ARRAY_TASK_ID", task)
        .env_remove("SLURM_ARRAY_TASK_MIN")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .output()
        .unwrap()
}

/// `n` quick track jobs named t0, t1, …, and optionally one that fails.
fn manifest(path: &Path, n: usize, failing: bool) {
    let plan = root().join("crates/wip-track/tests/data/paper-plan.json");
    let mut lines: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            serde_json::json!({"kind": "track", "output": format!("t{i}"), "plan": plan,
                "scenario": example("scenarios/nominal.json")})
        })
        .collect();
    if failing {
        lines.push(serde_json::json!({"kind": "track", "output": "bad",
            "spec": example("straight-run.json"), "overrides": {"h": -1},
            "scenario": example("scenarios/nominal.json")}));
    }
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(
        path,
        lines.iter().map(|l| format!("{l}\n")).collect::<String>(),
    )
    .unwrap();
}

fn os<S: AsRef<std::ffi::OsStr> + ?Sized>(s: &S) -> &std::ffi::OsStr {
    s.as_ref()
}

#[test]
fn a_task_runs_the_shard_of_its_array_index_out_of_the_given_k() {
    let dir = scratch("sbatch-shard");
    let m = dir.join("m.jsonl");
    manifest(&m, 6, false);
    let out = dir.join("out");
    // A resubmitted task 5 of K = 6 (`--array=3,5`): shard 5/6, job t5 only.
    let run = task(&dir, "5", &[os("6"), m.as_os_str(), out.as_os_str()]);
    assert!(run.status.success(), "{}", stderr(&run));
    let records: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".job.json"))
        .collect();
    assert_eq!(records, vec!["t5.job.json".to_string()]);
    for (id, k) in [
        ("6", "4"),
        ("x", "4"),
        ("0", "0"),
        ("0", "abc"),
        ("1", "-2"),
    ] {
        let run = task(&dir, id, &[os(k), m.as_os_str(), out.as_os_str()]);
        assert_eq!(
            run.status.code(),
            Some(2),
            "task {id} of {k}: {}",
            stderr(&run)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_task_whose_job_failed_exits_1_and_the_default_folder_is_wip_s() {
    let dir = scratch("sbatch-exit");
    // A manifest without an extension in a folder with a dot: wip's default is out/m.
    let m = dir.join("runs.v2/m");
    manifest(&m, 1, true);
    let run = task(&dir, "0", &[os("1"), m.as_os_str()]);
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    assert!(dir.join("out/m/bad.job.json").is_file(), "{}", stderr(&run));
    assert!(dir.join("out/m/t0.track.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn submit_refuses_a_k_that_is_not_a_number_of_tasks() {
    let dir = scratch("submit-k");
    for k in ["0", "abc", "-3", "2x"] {
        let out = Command::new("bash")
            .arg(script("submit.sh"))
            .args([k, "m.jsonl"])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{k}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("K must be a whole number"),
            "{k}: {}",
            stderr(&out)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
