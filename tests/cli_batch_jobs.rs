//! `wip batch` jobs whose results must not go stale or wrong: every option
//! and file a job depends on is in its fingerprint, a record counts only
//! for its own output as recorded, workers check the job they are handed,
//! merge never overwrites what it reads, studies get their swept values as
//! columns and `--fail-on-fall`.

mod common;

use common::{assert_bad_input, example, root, scratch, stderr, wip};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Output;

fn paper_plan() -> PathBuf {
    root().join("crates/wip-track/tests/data/paper-plan.json")
}

fn manifest(dir: &Path, name: &str, lines: &[serde_json::Value]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(
        &path,
        lines.iter().map(|l| format!("{l}\n")).collect::<String>(),
    )
    .unwrap();
    path
}

fn batch(m: &Path, out: &Path, extra: &[&str]) -> Output {
    wip()
        .arg("batch")
        .arg(m)
        .arg("--out-dir")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn merge(m: &Path, out: &Path, extra: &[&std::ffi::OsStr]) -> Output {
    wip()
        .args(["batch", "merge"])
        .arg(m)
        .arg("--out-dir")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn ran(out: &Output) -> (usize, usize) {
    let err = stderr(out);
    let at = err.find(" ran now, ").unwrap_or_else(|| panic!("{err}"));
    let ran: usize = err[..at].rsplit(' ').next().unwrap().parse().unwrap();
    let before: usize = err[at + 10..].split(' ').next().unwrap().parse().unwrap();
    (ran, before)
}

#[test]
fn the_linear_solver_and_every_file_a_job_reads_rerun_it() {
    let dir = scratch("jobs-fingerprint");
    std::fs::write(dir.join("robot.json"), r#"{"mb": 0.3, "rw": 0.04}"#).unwrap();
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example("straight-run.json")).unwrap())
            .unwrap();
    spec["params"] = json!("robot.json");
    std::fs::write(dir.join("lab.json"), spec.to_string()).unwrap();
    let m = manifest(
        &dir,
        "m.jsonl",
        &[
            json!({"kind": "plan", "output": "heavy", "spec": "lab.json", "overrides": {"params": {"mb": 0.45}}}),
        ],
    );
    let out = dir.join("out");
    let first = batch(&m, &out, &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    // The override merged onto the params file: its rw kept, mb replaced.
    let plan = wip_format::read_plan(&out.join("heavy.plan.json")).unwrap();
    assert_eq!((plan.params.rw, plan.params.mb), (0.04, 0.45));
    assert_eq!(ran(&batch(&m, &out, &[])), (0, 1));
    assert_eq!(
        ran(&batch(&m, &out, &["--linear-solver", "builtin"])),
        (0, 1),
        "the default"
    );
    let mumps = batch(&m, &out, &["--linear-solver", "mumps"]);
    assert_eq!(ran(&mumps), (1, 0), "{}", stderr(&mumps));
    let plan = wip_format::read_plan(&out.join("heavy.plan.json")).unwrap();
    assert!(plan
        .options
        .iter()
        .any(|(n, v)| n == "linear_solver" && v == &json!("mumps")));
    // The merge checks the records against the options they state.
    let merged = merge(&m, &out, &[std::ffi::OsStr::new("-q")]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    // A changed params file reruns the job.
    std::fs::write(dir.join("robot.json"), r#"{"mb": 0.3, "rw": 0.05}"#).unwrap();
    assert_eq!(ran(&batch(&m, &out, &["--linear-solver", "mumps"])), (1, 0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_record_counts_only_for_its_own_output_as_recorded() {
    let dir = scratch("jobs-records");
    let job = |name: &str| {
        json!({"kind": "track", "output": name, "plan": paper_plan(),
        "scenario": example("scenarios/push.json")})
    };
    let m = manifest(&dir, "m.jsonl", &[job("a"), job("b")]);
    let out = dir.join("out");
    assert_eq!(ran(&batch(&m, &out, &[])), (2, 0));
    let record_path = out.join("a.job.json");
    let mut record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&record_path).unwrap()).unwrap();
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("b.job.json")).unwrap()).unwrap();
    // Pointed at another job's output (a valid file with its size and hash).
    let mut other = record.clone();
    other["output"] = b["output"].clone();
    std::fs::write(&record_path, other.to_string()).unwrap();
    assert_eq!(ran(&batch(&m, &out, &[])), (1, 1));
    // Its own output changed, or gone.
    let track = out.join("a.track.json");
    let text = std::fs::read_to_string(&track).unwrap();
    std::fs::write(&track, text.replacen("0", "1", 1)).unwrap();
    assert_eq!(ran(&batch(&m, &out, &[])), (1, 1));
    std::fs::remove_file(&track).unwrap();
    assert_eq!(ran(&batch(&m, &out, &[])), (1, 1));
    // Figures that cannot be true.
    record = serde_json::from_str(&std::fs::read_to_string(&record_path).unwrap()).unwrap();
    record["track"]["summary"]["n_fell"] = json!(5);
    std::fs::write(&record_path, record.to_string()).unwrap();
    assert_eq!(ran(&batch(&m, &out, &[])), (1, 1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn jobs_and_lines_are_bounded() {
    let dir = scratch("jobs-bounds");
    let m = manifest(
        &dir,
        "m.jsonl",
        &[json!({"kind": "track", "output": "a", "plan": paper_plan(),
        "scenario": example("scenarios/push.json")})],
    );
    assert_bad_input(
        &batch(&m, &dir.join("out"), &["--jobs", "5000"]),
        &["--jobs 5000", "256"],
    );
    let long = format!(
        "{{\"kind\": \"plan\", \"output\": \"x\", \"spec\": \"{}\"}}\n",
        "s".repeat(2 << 20)
    );
    let big = dir.join("big.jsonl");
    std::fs::write(&big, long).unwrap();
    assert_bad_input(
        &batch(&big, &dir.join("out"), &[]),
        &["big.jsonl: line 1", "longer than"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_worker_checks_the_job_it_is_handed() {
    use std::io::Write;
    let dir = scratch("jobs-worker");
    let line = json!({"kind": "plan", "output": "s", "spec": example("straight-run.json")});
    let job: wip_format::batch::ManifestJob = serde_json::from_value(line.clone()).unwrap();
    let mut prints = wip_batch::Fingerprinter::new(None);
    let j = wip_batch::Job::new(0, 1, job, &line, Path::new(""), &mut prints);
    let request = |fingerprint: &str| {
        json!({"line": line, "index": 0, "line_number": 1, "base": "", "fingerprint": fingerprint,
               "linear_solver": null})
    };
    let serve = |r: serde_json::Value| {
        let mut child = wip()
            .args(["batch", "--worker"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(r.to_string().as_bytes())
            .unwrap();
        child.wait_with_output().unwrap()
    };
    let stale = serve(request("0123456789abcdef"));
    assert_bad_input(&stale, &["inputs changed since the batch read them"]);
    let good = serve(request(&j.fingerprint));
    assert!(good.status.success(), "{}", stderr(&good));
    let text = String::from_utf8(good.stdout).unwrap();
    let (record, plan) = text.split_once('\n').unwrap();
    let record: wip_format::batch::JobRecord = serde_json::from_str(record).unwrap();
    assert_eq!(record.fingerprint, j.fingerprint);
    use wip_format::Document as _;
    assert!(wip_format::Plan::<serde_json::Value>::from_json_str(plan, "plan").is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merge_never_writes_over_what_it_reads_or_through_a_failing_output() {
    let dir = scratch("jobs-merge");
    let spec = dir.join("spec.json");
    std::fs::copy(example("straight-run.json"), &spec).unwrap();
    let m = manifest(
        &dir,
        "m.jsonl",
        &[json!({"kind": "plan", "output": "p", "spec": "spec.json"})],
    );
    let out = dir.join("out");
    assert!(batch(&m, &out, &["-q"]).status.success());
    let o = |s: &str| std::ffi::OsString::from(s);
    for (option, target, what) in [
        ("--csv", out.join("p.job.json"), "a job's record"),
        ("--json", spec.clone(), "a job's input"),
        ("--html", out.join("p.plan.json"), "a job's output"),
    ] {
        let before = std::fs::read(&target).unwrap();
        let r = merge(&m, &out, &[&o(option), target.as_os_str()]);
        assert_bad_input(&r, &[option, what]);
        assert_eq!(std::fs::read(&target).unwrap(), before);
    }
    assert!(merge(&m, &out, &[&o("-q")]).status.success());
    let csv = std::fs::read(out.join("summary.csv")).unwrap();
    let r = merge(&m, &out, &[&o("--html"), &o("/dev/full")]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    std::fs::write(out.join("summary.csv"), b"sentinel").unwrap();
    let r = merge(&m, &out, &[&o("--html"), &o("/dev/full")]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(
        std::fs::read(out.join("summary.csv")).unwrap(),
        b"sentinel",
        "nothing replaced"
    );
    assert!(!csv.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_study_has_its_swept_values_as_columns_falls_per_controller_and_fail_on_fall() {
    let dir = scratch("jobs-study");
    let sweep = dir.join("sweep.json");
    std::fs::write(
        &sweep,
        json!({"jobs": [{"kind": "track", "plan": [paper_plan()], "scenario": [example("scenarios/push.json")],
            "output": "{scenario}-{controller}-{plant_scale.mb}-{n}",
            "scenario_overrides": {"plant_scale": [{"mb": 1.0}, {"mb": 1.2}], "name": ["=HYPERLINK(\"x\")"]},
            "controller": ["tvlqr", "open-loop"]}]})
        .to_string(),
    )
    .unwrap();
    let m = dir.join("study.jsonl");
    let out = wip()
        .args(["batch", "--sweep"])
        .arg(&sweep)
        .arg("-o")
        .arg(&m)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&m).unwrap();
    let names: Vec<String> = text
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["output"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(names[0], "push-tvlqr-1.0-0");
    assert_eq!(names[3], "push-open-loop-1.2-3");
    let dirs = dir.join("out");
    let run = batch(&m, &dirs, &["--fail-on-fall"]);
    assert_eq!(
        run.status.code(),
        Some(3),
        "open loop falls: {}",
        stderr(&run)
    );
    let merged = merge(&m, &dirs, &[std::ffi::OsStr::new("--fail-on-fall")]);
    assert_eq!(merged.status.code(), Some(3), "{}", stderr(&merged));
    let summary: wip_format::batch::BatchSummary =
        serde_json::from_str(&std::fs::read_to_string(dirs.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary.parameters,
        vec!["controller", "scenario_overrides.plant_scale.mb"]
    );
    assert_eq!(
        summary.rows[1].parameters["scenario_overrides.plant_scale.mb"],
        json!(1.0)
    );
    let csv = std::fs::read_to_string(dirs.join("summary.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(",controller,scenario_overrides.plant_scale.mb"),
        "{header}"
    );
    assert!(csv.contains(",\"'=HYPERLINK(\"\"x\"\")\","), "{csv}");
    let html = std::fs::read_to_string(dirs.join("report.html")).unwrap();
    assert!(html.contains("fig-parameter-1-error"));
    assert!(html.contains("<td>open-loop</td>"), "falls per controller");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_checks_each_job_as_the_batch_does() {
    let dir = scratch("jobs-sweep-check");
    let sweep = dir.join("sweep.json");
    std::fs::write(
        &sweep,
        json!({"jobs": [{"kind": "track", "plan": [paper_plan()], "scenario": [example("scenarios/push.json")],
            "seeds": [5, 100001]}]})
        .to_string(),
    )
    .unwrap();
    let out = wip()
        .args(["batch", "--sweep"])
        .arg(&sweep)
        .output()
        .unwrap();
    assert_bad_input(
        &out,
        &["sweep.json", "jobs[0].seeds", "between 1 and 100000"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_track_job_s_torque_against_its_limit_is_in_every_summary() {
    // The paper plan under a push with 0.06 N m of its 0.1: clamped, and applied
    // beyond the limit (saturate false); a plan job has no torque columns.
    let dir = scratch("jobs-torque");
    let track = |name: &str, saturate: bool| {
        json!({"kind": "track", "output": name, "plan": paper_plan(),
            "scenario": example("scenarios/push.json"),
            "scenario_overrides": {"tau_max": 0.06, "saturate": saturate}})
    };
    let m = manifest(
        &dir,
        "m.jsonl",
        &[
            track("clamped", true),
            track("beyond", false),
            json!({"kind": "plan", "output": "plan", "spec": example("straight-run.json")}),
        ],
    );
    let out = dir.join("out");
    let run = batch(&m, &out, &["-q"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let merged = merge(&m, &out, &[std::ffi::OsStr::new("-q")]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    let summary: wip_format::batch::BatchSummary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    // Units after the names where a column has one.
    for with_unit in [
        "max_abs_torque_worst [N m]",
        "tau_max [N m]",
        "final_position_error_worst [m]",
    ] {
        assert!(header.contains(&with_unit), "{with_unit} in {header:?}");
    }
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h.split(" [").next() == Some(name))
            .unwrap()
    };
    let cells: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    for (i, (name, saturate)) in [("clamped", true), ("beyond", false)].iter().enumerate() {
        // Independent route: the torques of the job's own series.
        let doc: wip_format::Track = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{name}.track.json"))).unwrap(),
        )
        .unwrap();
        let max_tau = doc
            .controls
            .iter()
            .flat_map(|u| u.iter())
            .fold(0.0_f64, |a, t| a.max(t.abs()));
        let limit = 0.06 * (1.0 + wip_format::TORQUE_LIMIT_TOLERANCE);
        // A clamped command is the limit itself; an unclamped one passes it.
        let over = doc
            .controls
            .iter()
            .filter(|u| {
                u.iter().any(|t| {
                    if *saturate {
                        t.abs() == 0.06
                    } else {
                        t.abs() > limit
                    }
                })
            })
            .count();
        assert!(over > 0, "{name}: the push needs more than 0.06 N m");
        let row = &summary.rows[i];
        assert_eq!(row.job, *name);
        assert_eq!(row.max_abs_torque_worst, Some(max_tau), "{name}");
        assert_eq!(row.steps_over_torque_limit_worst, Some(over), "{name}");
        assert_eq!((row.tau_max, row.saturate), (Some(0.06), Some(*saturate)));
        assert_eq!(
            cells[i][column("max_abs_torque_worst")]
                .parse::<f64>()
                .unwrap(),
            max_tau
        );
        assert_eq!(
            cells[i][column("steps_over_torque_limit_worst")],
            over.to_string()
        );
        assert_eq!(cells[i][column("saturate")], saturate.to_string());
    }
    assert!(summary.rows[0].max_abs_torque_worst.unwrap() <= 0.06);
    assert!(summary.rows[1].max_abs_torque_worst.unwrap() > 0.06);
    let plan = &summary.rows[2];
    assert_eq!((plan.max_abs_torque_worst, plan.tau_max), (None, None));
    assert_eq!(cells[2][column("tau_max")], "");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<th title=\"steps_over_torque_limit_worst\">steps over τmax</th>"));
    let _ = std::fs::remove_dir_all(&dir);
}
