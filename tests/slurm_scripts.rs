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

/// A folder of stand-ins for Slurm's commands, each a shell script.
fn fake_slurm(dir: &Path, commands: &[(&str, &str)]) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for (name, body) in commands {
        let path = bin.join(name);
        std::fs::write(&path, format!("#!/bin/bash\n{body}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    bin
}

/// `submit.sh 2 m.jsonl` with `bin` first on the PATH.
fn submit_with(dir: &Path, bin: &Path) -> Output {
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    Command::new("/bin/bash")
        .arg(script("submit.sh"))
        .args(["2", "m.jsonl"])
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .unwrap()
}

#[test]
fn submit_says_plainly_when_no_cluster_is_reachable_and_submits_nothing() {
    let dir = scratch("submit-no-cluster");
    let calls = dir.join("calls");
    // sbatch as it fails on a machine with no Slurm controller.
    let bin = fake_slurm(
        &dir,
        &[
            (
                "sbatch",
                &format!(
                    "echo x >> {}\necho 'sbatch: fatal: Could not establish a configuration source' >&2\nexit 1",
                    calls.display()
                ),
            ),
            ("scontrol", "exit 1"),
        ],
    );
    let out = submit_with(&dir, &bin);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for part in [
        "no Slurm cluster is reachable",
        "Could not establish a configuration source",
        "nothing was submitted",
        "needs a Slurm cluster",
        "wip batch m.jsonl --jobs N",
    ] {
        assert!(err.contains(part), "{part:?} in {err}");
    }
    assert_eq!(std::fs::read_to_string(&calls).unwrap().lines().count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn submit_says_which_array_to_cancel_when_only_its_merge_fails() {
    let dir = scratch("submit-merge-fails");
    let calls = dir.join("calls");
    // The first sbatch (the array) succeeds, the second (the merge) fails.
    let bin = fake_slurm(
        &dir,
        &[(
            "sbatch",
            &format!(
                "echo x >> {c}\nif [ $(wc -l < {c}) -eq 1 ]; then echo '4711;cluster'; exit 0; fi\n\
                 echo 'sbatch: error: Batch job submission failed: Invalid dependency' >&2\nexit 1",
                c = calls.display()
            ),
        )],
    );
    let out = submit_with(&dir, &bin);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for part in [
        "job array 4711 was submitted but its merge was not",
        "Invalid dependency",
        "scancel 4711",
        "--dependency=afterany:4711",
    ] {
        assert!(err.contains(part), "{part:?} in {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
