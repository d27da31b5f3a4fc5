//! Sharding on a cluster: the job-array script of `scripts/slurm/` run by a
//! single-node Slurm that this test starts on localhost (Debian's
//! `slurm-wlm`: `slurmctld` and `slurmd`, `make setup` installs them), its
//! merge submitted as a dependent job; the merged summary must equal a local
//! `--jobs 2` run's. Where Slurm is not installed or cannot start (not root,
//! a daemon that does not come up), the test says so and runs the same
//! shards as K local processes at once, merged the same way.

mod common;

use common::{example, root, scratch, stderr, wip};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Tasks of the job array.
const K: usize = 3;

fn jobs() -> Vec<serde_json::Value> {
    use serde_json::json;
    let plan = root().join("crates/wip-track/tests/data/paper-plan.json");
    let sc = |s: &str| example(&format!("scenarios/{s}.json"));
    vec![
        json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
        json!({"kind": "plan", "output": "straight", "spec": example("straight-run.json"),
               "overrides": {"bounds": {"tau_max": 0.15}}}),
        json!({"kind": "plan", "output": "turn", "spec": example("turn-on-the-spot.json")}),
        json!({"kind": "plan", "output": "unreachable-h", "spec": example("paper-4-waypoints.json"),
               "overrides": {"h": 0.3}}),
        json!({"kind": "track", "output": "noise", "plan": plan, "scenario": sc("noise"), "seeds": 50}),
        json!({"kind": "track", "output": "push-dob", "plan": plan, "scenario": sc("mismatch-push-noise"),
               "controller": "tvlqr-dob", "seeds": 50}),
        json!({"kind": "track", "output": "planned", "spec": example("straight-run.json"),
               "scenario": sc("nominal")}),
    ]
}

fn merge(manifest: &Path, dir: &Path) -> String {
    let out = wip()
        .arg("batch")
        .arg("merge")
        .arg(manifest)
        .arg("--out-dir")
        .arg(dir)
        .args(["--without-times", "-q"])
        .output()
        .unwrap();
    // 1: the manifest's job that fails by design is in the summary.
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    std::fs::read_to_string(dir.join("summary.csv")).unwrap()
}

/// A Slurm cluster of this host alone; its daemons are stopped when dropped.
struct Cluster {
    conf: PathBuf,
    daemons: Vec<Child>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // SIGTERM first: the controller then stops its own helpers too.
        for d in self.daemons.iter().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &d.id().to_string()])
                .status();
        }
        for d in &mut self.daemons {
            let until = Instant::now() + Duration::from_secs(10);
            while Instant::now() < until && matches!(d.try_wait(), Ok(None)) {
                std::thread::sleep(Duration::from_millis(100));
            }
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

impl Cluster {
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Run a job that does nothing: the cluster can run jobs (within 60 s).
    fn probe(&self, dir: &Path) -> Result<(), String> {
        let marker = dir.join("probe.done");
        let out = self
            .command("sbatch")
            .args(["--parsable", "--output=/dev/null", "--wrap"])
            .arg(format!("touch {}", marker.display()))
            .output()
            .map_err(|e| format!("sbatch does not run: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "sbatch refused a probe job: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        let started = Instant::now();
        while !marker.is_file() {
            if started.elapsed() > Duration::from_secs(60) {
                return Err("a probe job did not run within 60 s".into());
            }
            std::thread::sleep(Duration::from_millis(300));
        }
        Ok(())
    }

    /// Start slurmctld and slurmd on localhost with a configuration in `dir`,
    /// ports of their own; wait until the node is idle.
    fn start(dir: &Path) -> Result<Cluster, String> {
        for program in ["slurmctld", "slurmd", "sbatch", "sinfo", "squeue"] {
            let found = Command::new("sh")
                .args(["-c", &format!("command -v {program}")])
                .stdout(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if !found {
                return Err(format!(
                    "`{program}` is not installed (Debian's slurm-wlm; `make setup` installs it)"
                ));
            }
        }
        let uid = Command::new("id")
            .arg("-u")
            .output()
            .map_err(|e| e.to_string())?;
        if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
            return Err(
                "Slurm's daemons need root here, and this test does not run as root".into(),
            );
        }
        let host = Command::new("hostname")
            .arg("-s")
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .map_err(|e| e.to_string())?;
        if host.is_empty() {
            return Err("`hostname -s` says nothing".into());
        }
        // Ports of this process's own, so that concurrent test runs do not meet.
        let port = 20000 + (std::process::id() % 20000) * 2;
        for sub in ["state", "spool"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(|e| e.to_string())?;
        }
        let d = dir.display();
        let conf = dir.join("slurm.conf");
        let text = format!(
            "ClusterName=wiptest\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={port}\n\
             SlurmdPort={}\nAuthType=auth/none\nCredType=cred/none\nSlurmUser=root\nSlurmdUser=root\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             SchedulerType=sched/builtin\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
             MpiDefault=none\nReturnToService=2\nSlurmdTimeout=30\nMinJobAge=2\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN\n\
             PartitionName=wiptest Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            port + 1
        );
        std::fs::write(&conf, text).map_err(|e| e.to_string())?;
        let mut cluster = Cluster {
            conf: conf.clone(),
            daemons: Vec::new(),
        };
        for (program, args) in [("slurmctld", vec!["-D", "-c"]), ("slurmd", vec!["-D"])] {
            let child = Command::new(program)
                .args(&args)
                .arg("-f")
                .arg(&conf)
                .env("SLURM_CONF", &conf)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .map_err(|e| format!("{program} does not start: {e}"))?;
            cluster.daemons.push(child);
            std::thread::sleep(Duration::from_millis(500));
        }
        let started = Instant::now();
        loop {
            for (i, d) in cluster.daemons.iter_mut().enumerate() {
                if let Ok(Some(status)) = d.try_wait() {
                    let log = std::fs::read_to_string(dir.join(["slurmctld.log", "slurmd.log"][i]))
                        .unwrap_or_default();
                    let tail: Vec<&str> = log.lines().rev().take(5).collect();
                    return Err(format!(
                        "{} exited ({status}): {}",
                        ["slurmctld", "slurmd"][i],
                        tail.join(" / ")
                    ));
                }
            }
            let state = cluster
                .command("sinfo")
                .args(["-h", "-o", "%t"])
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
                .unwrap_or_default();
            if state.starts_with("idle") || state.starts_with("mix") {
                return cluster.probe(dir).map(|()| cluster);
            }
            if started.elapsed() > Duration::from_secs(45) {
                return Err(format!(
                    "the node did not become idle in 45 s (state {state:?})"
                ));
            }
            std::thread::sleep(Duration::from_millis(300));
        }
    }
}

/// Submit the array and the merge with scripts/slurm/submit.sh; wait for the summary.
fn run_on_slurm(cluster: &Cluster, dir: &Path, manifest: &Path, out: &Path) -> String {
    let submit = cluster
        .command("bash")
        .arg(root().join("scripts/slurm/submit.sh"))
        .arg(K.to_string())
        .arg(manifest)
        .arg(out)
        .current_dir(dir)
        .env("WIP", env!("CARGO_BIN_EXE_wip"))
        .env("MERGE_OPTS", "--without-times")
        .output()
        .unwrap();
    assert!(
        submit.status.success(),
        "submit.sh: {}{}",
        String::from_utf8_lossy(&submit.stdout),
        stderr(&submit)
    );
    eprintln!("slurm: {}", String::from_utf8_lossy(&submit.stdout).trim());
    let started = Instant::now();
    loop {
        let queue = cluster
            .command("squeue")
            .args(["-h", "-o", "%i %t"])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .unwrap_or_default();
        if queue.is_empty() && out.join("summary.csv").is_file() {
            break;
        }
        let logs: String = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".log"))
            .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
            .collect();
        assert!(
            started.elapsed() < Duration::from_secs(240),
            "the Slurm jobs did not finish in 240 s; queue: {queue}; logs: {logs}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    std::fs::read_to_string(out.join("summary.csv")).unwrap()
}

/// The same shards as K local processes at once.
fn run_as_processes(manifest: &Path, out: &Path) -> String {
    let children: Vec<Child> = (0..K)
        .map(|i| {
            wip()
                .arg("batch")
                .arg(manifest)
                .arg("--out-dir")
                .arg(out)
                .args(["--jobs", "1", "-q", "--shard", &format!("{i}/{K}")])
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        // 1: the job that fails by design is recorded.
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
    }
    merge(manifest, out)
}

/// A line on the real standard error, past the test harness's capture, so
/// that a normal `cargo test` shows whether Slurm ran.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

#[test]
fn a_slurm_job_array_merges_to_the_result_of_a_local_run() {
    let dir = scratch("slurm");
    let manifest = dir.join("m.jsonl");
    let text: String = jobs().iter().map(|j| format!("{j}\n")).collect();
    std::fs::write(&manifest, text).unwrap();
    let local = dir.join("local");
    let out = wip()
        .arg("batch")
        .arg(&manifest)
        .arg("--out-dir")
        .arg(&local)
        .args(["--jobs", "2", "-q"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "one job fails by design: {}",
        stderr(&out)
    );
    let reference = merge(&manifest, &local);
    assert!(
        reference.contains("unreachable-h,plan,failed,"),
        "{reference}"
    );
    let sharded = dir.join("sharded");
    let summary = match Cluster::start(&dir.join("slurm")) {
        Ok(cluster) => {
            say(&format!(
                "batch_slurm: a single-node Slurm is up; submitting a {K}-task job array"
            ));
            run_on_slurm(&cluster, &dir, &manifest, &sharded)
        }
        Err(why) => {
            say(&format!(
                "batch_slurm: SLURM NOT USED: {why}. Running the same {K} shards as {K} local \
                 processes instead."
            ));
            run_as_processes(&manifest, &sharded)
        }
    };
    assert_eq!(summary, reference);
    let _ = std::fs::remove_dir_all(&dir);
}
