//! `wip batch`: results equal to a serial run and to the single commands,
//! resumable (a killed batch restarted ten times merges to the same summary),
//! failures recorded without stopping the others, bad manifests refused with
//! the file, the line and the field, MUMPS jobs in worker processes, sweeps.

mod common;

use common::{assert_bad_input, example, root, scratch, stderr, wip};
use std::path::{Path, PathBuf};
use std::process::Output;

/// The paper's plan fixture (no solve needed to track it).
fn paper_plan() -> PathBuf {
    root().join("crates/wip-track/tests/data/paper-plan.json")
}

fn scenario(name: &str) -> PathBuf {
    example(&format!("scenarios/{name}.json"))
}

/// Write a manifest of `lines` (JSON values) into `dir`.
fn manifest(dir: &Path, name: &str, lines: &[serde_json::Value]) -> PathBuf {
    let path = dir.join(name);
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(&path, text).unwrap();
    path
}

fn batch(args: &[&std::ffi::OsStr]) -> Output {
    wip().arg("batch").args(args).output().unwrap()
}

fn os<S: AsRef<std::ffi::OsStr> + ?Sized>(s: &S) -> &std::ffi::OsStr {
    s.as_ref()
}

/// A few jobs of each kind: plans (one with overrides), track jobs over seeds.
fn mixed_jobs() -> Vec<serde_json::Value> {
    use serde_json::json;
    vec![
        json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
        json!({"kind": "plan", "output": "straight-heavy", "spec": example("straight-run.json"),
               "overrides": {"params": {"mb": 0.3}, "bounds": {"tau_max": 0.15}, "model": "implicit"}}),
        json!({"kind": "plan", "output": "slalom", "spec": example("slalom.json")}),
        json!({"kind": "track", "output": "noise-dob", "plan": paper_plan(),
               "scenario": scenario("mismatch-push-noise"), "controller": "tvlqr-dob", "seeds": 60}),
        json!({"kind": "track", "output": "push", "plan": paper_plan(), "scenario": scenario("push")}),
        json!({"kind": "track", "output": "sat", "plan": paper_plan(),
               "scenario": scenario("saturation-mismatch-push-noise"), "seeds": 30, "seed": 7}),
    ]
}

/// A plan document without its times (which differ from run to run).
fn without_times(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("solve_seconds");
    o.remove("function_seconds");
    v
}

fn merged(m: &Path, dir: &Path) -> (String, String) {
    let out = batch(&[
        os("merge"),
        m.as_os_str(),
        os("--out-dir"),
        dir.as_os_str(),
        os("--without-times"),
        os("-q"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    (
        std::fs::read_to_string(dir.join("summary.csv")).unwrap(),
        std::fs::read_to_string(dir.join("summary.json")).unwrap(),
    )
}

#[test]
fn two_threads_give_the_serial_results_and_the_single_commands_results() {
    let dir = scratch("batch-equal");
    let m = manifest(&dir, "m.jsonl", &mixed_jobs());
    for (jobs, out) in [("1", "serial"), ("2", "two")] {
        let run = batch(&[
            m.as_os_str(),
            os("--jobs"),
            os(jobs),
            os("--out-dir"),
            dir.join(out).as_os_str(),
            os("-q"),
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    for name in ["paper", "straight-heavy", "slalom"] {
        let f = format!("{name}.plan.json");
        assert_eq!(
            without_times(&dir.join("serial").join(&f)),
            without_times(&dir.join("two").join(&f)),
            "{f}"
        );
    }
    for name in ["noise-dob", "push", "sat"] {
        let f = format!("{name}.track.json");
        assert_eq!(
            std::fs::read(dir.join("serial").join(&f)).unwrap(),
            std::fs::read(dir.join("two").join(&f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(
        merged(&m, &dir.join("serial")),
        merged(&m, &dir.join("two"))
    );
    // The track job's output is what `wip track` writes for the same runs.
    let single = dir.join("single.json");
    let out = wip()
        .arg("track")
        .arg(paper_plan())
        .arg("--scenario")
        .arg(scenario("mismatch-push-noise"))
        .args(["--controller", "tvlqr-dob", "--seeds", "60", "-q", "-o"])
        .arg(&single)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(dir.join("two/noise-dob.track.json")).unwrap()
    );
    // And the plan job's is `wip plan`'s.
    let plan = dir.join("single.plan.json");
    let out = wip()
        .arg("plan")
        .arg(example("slalom.json"))
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        without_times(&plan),
        without_times(&dir.join("two/slalom.plan.json"))
    );
    // The summary holds every job, the report page the distributions.
    let summary: wip_format::batch::BatchSummary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("two/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary.rows.len(), 6);
    assert_eq!(summary.counts.ok, 6);
    assert_eq!(summary.runs, 60 + 1 + 30);
    let html = std::fs::read_to_string(dir.join("two/report.html")).unwrap();
    for part in ["fig-final-errors", "falls-table", "batch-jobs"] {
        assert!(html.contains(part), "{part}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn done_jobs_are_skipped_changed_inputs_rerun_and_failures_recorded() {
    use serde_json::json;
    let dir = scratch("batch-resume");
    let sc = dir.join("push.json");
    std::fs::copy(scenario("push"), &sc).unwrap();
    let m = manifest(
        &dir,
        "m.jsonl",
        &[
            json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
            json!({"kind": "plan", "output": "bad-h", "spec": example("paper-4-waypoints.json"),
                   "overrides": {"h": -1}}),
            json!({"kind": "track", "output": "push", "plan": paper_plan(), "scenario": "push.json"}),
        ],
    );
    let out_dir = dir.join("out");
    let run = || {
        batch(&[
            m.as_os_str(),
            os("--out-dir"),
            out_dir.as_os_str(),
            os("--jobs"),
            os("2"),
        ])
    };
    let first = run();
    let err = stderr(&first);
    assert_eq!(first.status.code(), Some(1), "{err}");
    assert!(err.contains("line 2: job bad-h: failed"), "{err}");
    assert!(err.contains("field `h`"), "{err}");
    assert!(err.contains("3 ran now, 0 done before"), "{err}");
    let record: wip_format::batch::JobRecord =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("bad-h.job.json")).unwrap())
            .unwrap();
    assert_eq!(record.status, wip_format::batch::JobStatus::Failed);
    assert!(record.reason.unwrap().contains("must be a positive number"));
    assert!(out_dir.join("paper.plan.json").is_file());
    // The merge writes the summary and says in its exit code that a job failed,
    // or has no record (a task of a job array that died), or none of that.
    let merge = |m: &Path| {
        batch(&[
            os("merge"),
            m.as_os_str(),
            os("--out-dir"),
            out_dir.as_os_str(),
        ])
    };
    let merged = merge(&m);
    assert_eq!(merged.status.code(), Some(1), "{}", stderr(&merged));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["counts"]["failed"], 1, "{summary}");
    let good = manifest(
        &dir,
        "good.jsonl",
        &[json!({"kind": "plan", "output": "paper",
        "spec": example("paper-4-waypoints.json")})],
    );
    let merged = merge(&good);
    assert_eq!(merged.status.code(), Some(0), "{}", stderr(&merged));
    let unrun = manifest(
        &dir,
        "unrun.jsonl",
        &[
            json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
            json!({"kind": "plan", "output": "never-ran", "spec": example("straight-run.json")}),
        ],
    );
    let merged = batch(&[
        os("merge"),
        unrun.as_os_str(),
        os("--out-dir"),
        out_dir.as_os_str(),
        os("-q"),
    ]);
    assert_eq!(merged.status.code(), Some(1), "{}", stderr(&merged));
    assert!(
        stderr(&merged).contains("1 of 2 job(s) not ok"),
        "{}",
        stderr(&merged)
    );
    // Everything is done: nothing runs again.
    let second = run();
    assert!(
        stderr(&second).contains("0 ran now, 3 done before"),
        "{}",
        stderr(&second)
    );
    // A changed input makes its job run again, and only that one.
    let text = std::fs::read_to_string(&sc).unwrap();
    std::fs::write(&sc, text.replacen('{', "{\"seeds\": 2, ", 1)).unwrap();
    let third = run();
    assert!(
        stderr(&third).contains("1 ran now, 2 done before"),
        "{}",
        stderr(&third)
    );
    // --retry-failed runs the failure again.
    let fourth = batch(&[
        m.as_os_str(),
        os("--out-dir"),
        out_dir.as_os_str(),
        os("--retry-failed"),
    ]);
    assert!(
        stderr(&fourth).contains("1 ran now, 2 done before"),
        "{}",
        stderr(&fourth)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_batch_killed_ten_times_merges_to_the_summary_of_an_uninterrupted_run() {
    use rand::Rng;
    use serde_json::json;
    let dir = scratch("batch-kill");
    let mut jobs = vec![
        json!({"kind": "plan", "output": "obstacles-10", "spec": example("obstacles-10.json")}),
        json!({"kind": "plan", "output": "tolerances", "spec": example("tolerances.json")}),
        json!({"kind": "plan", "output": "slalom", "spec": example("slalom.json")}),
        json!({"kind": "plan", "output": "obstacles-5", "spec": example("obstacles-5.json")}),
        json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
    ];
    for (i, s) in ["noise", "mismatch-push-noise", "sensor-noise", "saturation"]
        .iter()
        .enumerate()
    {
        jobs.push(
            json!({"kind": "track", "output": format!("t{i}-{s}"), "plan": paper_plan(),
                         "scenario": scenario(s), "controller": "tvlqr-dob", "seeds": 1500}),
        );
    }
    let m = manifest(&dir, "m.jsonl", &jobs);
    let run_to_end = |out: &Path| {
        let run = batch(&[
            m.as_os_str(),
            os("--out-dir"),
            out.as_os_str(),
            os("--jobs"),
            os("2"),
            os("-q"),
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
    };
    let whole = dir.join("whole");
    let started = std::time::Instant::now();
    run_to_end(&whole);
    let full_ms = started.elapsed().as_millis().max(50) as u64;
    let reference = merged(&m, &whole);

    let killed = dir.join("killed");
    let mut rng = rand::thread_rng();
    let mut delays = Vec::new();
    for _ in 0..10 {
        let delay = rng.gen_range(0..full_ms);
        delays.push(delay);
        let mut child = wip()
            .arg("batch")
            .arg(&m)
            .arg("--out-dir")
            .arg(&killed)
            .args(["--jobs", "2", "-q"])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay));
        // SIGKILL: no handler runs, whatever was in flight is lost.
        let _ = child.kill();
        let _ = child.wait();
    }
    run_to_end(&killed);
    assert_eq!(
        merged(&m, &killed),
        reference,
        "kills after {delays:?} ms of a {full_ms} ms batch"
    );
    // No temporary file is left over by the kills once the batch has finished.
    let left: Vec<_> = std::fs::read_dir(&killed)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mumps_jobs_run_in_worker_processes_with_the_serial_results() {
    use serde_json::json;
    let dir = scratch("batch-mumps");
    let m = manifest(
        &dir,
        "m.jsonl",
        &[
            json!({"kind": "plan", "output": "paper", "spec": example("paper-4-waypoints.json")}),
            json!({"kind": "plan", "output": "straight", "spec": example("straight-run.json")}),
            json!({"kind": "plan", "output": "turn", "spec": example("turn-on-the-spot.json")}),
        ],
    );
    for (jobs, out) in [("1", "serial"), ("2", "two")] {
        let run = batch(&[
            m.as_os_str(),
            os("--jobs"),
            os(jobs),
            os("--linear-solver"),
            os("mumps"),
            os("--out-dir"),
            dir.join(out).as_os_str(),
            os("-q"),
        ]);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    for name in ["paper", "straight", "turn"] {
        let f = format!("{name}.plan.json");
        let a = without_times(&dir.join("serial").join(&f));
        assert_eq!(a, without_times(&dir.join("two").join(&f)), "{f}");
        let options = a["options"].as_array().unwrap();
        assert!(
            options.contains(&serde_json::json!(["linear_solver", "mumps"])),
            "{options:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_manifests_name_the_file_the_line_and_the_field() {
    let dir = scratch("batch-bad");
    let spec = example("paper-4-waypoints.json");
    let spec = spec.to_string_lossy();
    let plan = paper_plan();
    let plan = plan.to_string_lossy();
    let good = format!(r#"{{"kind": "plan", "output": "a", "spec": "{spec}"}}"#);
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            format!("{good}\n{{\"kind\": \"plan\",\n"),
            vec!["line 2, column", "EOF"],
        ),
        (
            format!("{good}\n\n{{\"kind\": \"plan\", \"output\": \"b\", \"spek\": \"x\"}}"),
            vec!["line 3", "spek"],
        ),
        (
            format!("{good}\n{good}"),
            vec!["line 2", "field `output`", "also the output of line 1"],
        ),
        (
            r#"{"kind": "plan", "output": "a/x", "spec": "s.json"}"#.into(),
            vec!["line 1", "field `output`", "'/'"],
        ),
        (
            r#"{"kind": "plan", "output": "a", "spec": "nowhere.json"}"#.into(),
            vec!["line 1", "field `spec`", "nowhere.json"],
        ),
        (
            format!(
                r#"{{"kind": "plan", "output": "a", "spec": "{spec}", "overrides": {{"goal_x": 1}}}}"#
            ),
            vec!["line 1", "field `overrides.goal_x`", "bounds"],
        ),
        (
            format!(
                r#"{{"kind": "track", "output": "a", "plan": "{plan}", "scenario": "{plan}", "seeds": 0}}"#
            ),
            vec!["line 1", "field `seeds`", "between 1 and"],
        ),
        (
            format!(r#"{{"kind": "track", "output": "a", "scenario": "{plan}"}}"#),
            vec!["line 1", "field `plan`", "one of them"],
        ),
        (
            format!(r#"{{"kind": "trak", "output": "a", "spec": "{spec}"}}"#),
            vec!["line 1", "trak"],
        ),
        ("\n\n".into(), vec!["holds no jobs"]),
    ];
    for (i, (text, parts)) in cases.iter().enumerate() {
        let m = dir.join(format!("bad-{i}.jsonl"));
        std::fs::write(&m, text).unwrap();
        let out = batch(&[m.as_os_str(), os("--out-dir"), dir.join("out").as_os_str()]);
        let mut all = vec![m.to_str().unwrap()];
        all.extend(parts);
        assert_bad_input(&out, &all);
    }
    let m = dir.join("ok.jsonl");
    std::fs::write(&m, &good).unwrap();
    for shard in ["2/2", "x", "1/0"] {
        let out = batch(&[m.as_os_str(), os("--shard"), os(shard)]);
        assert_bad_input(&out, &["--shard", shard]);
    }
    assert_bad_input(
        &batch(&[m.as_os_str(), os("--jobs"), os("0")]),
        &["--jobs 0"],
    );
    assert!(
        !dir.join("out").exists(),
        "nothing is written for a bad manifest"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shard reads every line but checks and fingerprints only its own jobs
/// (a task of a job array holds only its share of a million jobs): another shard's
/// missing input is that shard's error, while a repeated `output` or a line
/// that is not JSON is every shard's.
#[test]
fn a_shard_checks_its_own_jobs_and_every_line_s_output() {
    let dir = scratch("batch-shard-checks");
    let spec = example("paper-4-waypoints.json");
    let spec = spec.to_string_lossy();
    let good = format!(r#"{{"kind": "plan", "output": "a", "spec": "{spec}"}}"#);
    let missing = r#"{"kind": "plan", "output": "b", "spec": "nowhere.json"}"#;
    let m = dir.join("m.jsonl");
    std::fs::write(&m, format!("{good}\n{missing}\n")).unwrap();
    let out_dir = dir.join("out");
    let run = |m: &Path, shard: &str| {
        batch(&[
            m.as_os_str(),
            os("--shard"),
            os(shard),
            os("--out-dir"),
            out_dir.as_os_str(),
            os("-q"),
        ])
    };
    let first = run(&m, "0/2");
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(out_dir.join("a.plan.json").is_file());
    assert!(!out_dir.join("b.job.json").exists());
    assert_bad_input(
        &run(&m, "1/2"),
        &[
            m.to_str().unwrap(),
            "line 2",
            "field `spec`",
            "nowhere.json",
        ],
    );
    let twice = dir.join("twice.jsonl");
    std::fs::write(&twice, format!("{good}\n{good}\n")).unwrap();
    let not_json = dir.join("not-json.jsonl");
    std::fs::write(&not_json, format!("{good}\n{{\"kind\": \"plan\",\n")).unwrap();
    for shard in ["0/2", "1/2"] {
        assert_bad_input(
            &run(&twice, shard),
            &["line 2", "field `output`", "also the output of line 1"],
        );
        assert_bad_input(&run(&not_json, shard), &["line 2, column", "EOF"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `overrides` reach every top-level spec field: each field of every
/// shipped example spec is in the list (`timing` and `objective` were not
/// when free final time came), and a plan job made a minimum-time problem
/// by its overrides alone solves one.
#[test]
fn every_spec_field_can_be_overridden_and_a_min_time_override_runs() {
    let mut fields = std::collections::BTreeSet::new();
    for entry in std::fs::read_dir(root().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            fields.extend(v.as_object().unwrap().keys().cloned());
        }
    }
    assert!(fields.contains("timing") && fields.contains("obstacles"));
    for f in &fields {
        assert!(
            wip_format::batch::OVERRIDE_FIELDS.contains(&f.as_str()),
            "spec field `{f}` cannot be overridden"
        );
    }
    let dir = scratch("batch-min-time");
    let spec = example("paper-4-waypoints.json");
    let job = serde_json::json!({
        "kind": "plan", "output": "min-time", "spec": spec,
        "overrides": {
            "timing": {"free": true, "min_scale": 0.25, "max_scale": 4},
            "objective": {"effort": 1e-3, "time": 1},
            "solver": {"max_iter": 500}
        }
    });
    let m = manifest(&dir, "m.jsonl", &[job]);
    let out_dir = dir.join("out");
    let out = batch(&[
        m.as_os_str(),
        os("--out-dir"),
        out_dir.as_os_str(),
        os("-q"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("min-time.plan.json")).unwrap())
            .unwrap();
    let scale = plan["time_scale"].as_f64().expect("a free final time");
    assert!(
        scale < 1.0,
        "minimum time shortens the paper task: s = {scale}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_expands_its_grid_into_a_manifest_that_runs() {
    let dir = scratch("batch-sweep");
    let m = dir.join("sub/sweep.jsonl");
    let out = batch(&[
        os("--sweep"),
        root().join("examples/batch/sweep.json").as_os_str(),
        os("-o"),
        m.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&m).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // 2 specs × 2 params × 2 models, then 1 spec × 3 scenarios × 2 controllers.
    assert_eq!(lines.len(), 8 + 6);
    assert_eq!(lines[0]["output"], "paper-4-waypoints-params0-explicit");
    // The axes after the spec are the overrides by name: `model`, then `params` (fastest).
    assert_eq!(lines[1]["output"], "paper-4-waypoints-params1-explicit");
    assert_eq!(lines[2]["overrides"]["model"], "implicit");
    assert_eq!(lines[13]["output"], "saturation-tvlqr-dob-13");
    // Paths are relative to the manifest's folder.
    let spec = lines[0]["spec"].as_str().unwrap();
    assert!(m.parent().unwrap().join(spec).is_file(), "{spec}");
    // A bad axis names the entry and the field.
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"jobs": [{"kind": "plan", "spec": ["a.json"], "overrides": {"h": 0.05}}]}"#,
    )
    .unwrap();
    let out = batch(&[os("--sweep"), bad.as_os_str()]);
    assert_bad_input(
        &out,
        &["bad.json", "jobs[0].overrides.h", "list of alternatives"],
    );
    // Grids too large to count in 64 bits: 32^12 × 16 = 2^64 jobs, which a
    // wrapping product counts as none (an empty manifest, exit 0).
    let axis = |n: usize| serde_json::json!(vec![0; n]);
    let fields = &wip_format::batch::OVERRIDE_FIELDS[..13];
    let overrides: serde_json::Map<String, serde_json::Value> = fields
        .iter()
        .enumerate()
        .map(|(i, f)| (f.to_string(), axis(if i == 12 { 16 } else { 32 })))
        .collect();
    let sweep = |name: &str, v: serde_json::Value| {
        let path = dir.join(name);
        std::fs::write(&path, v.to_string()).unwrap();
        batch(&[os("--sweep"), path.as_os_str()])
    };
    let out = sweep(
        "wraps.json",
        serde_json::json!({"jobs": [{"kind": "plan", "spec": ["a.json"],
        "overrides": overrides}]}),
    );
    assert_bad_input(
        &out,
        &["wraps.json", "more than 1000000 jobs", "jobs[0]", "1.84e19"],
    );
    // No jobs at all, and a placeholder the entry does not have.
    assert_bad_input(
        &sweep("none.json", serde_json::json!({"jobs": []})),
        &["none.json", "lists no jobs"],
    );
    let out = sweep(
        "typo.json",
        serde_json::json!({"jobs": [{"kind": "plan", "spec": ["a.json"],
        "output": "{spec}-{modle}", "overrides": {"model": ["explicit"]}}]}),
    );
    assert_bad_input(&out, &["typo.json", "jobs[0].output", "{modle}", "{model}"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_batch_examples_run() {
    let dir = scratch("batch-examples");
    let small = root().join("examples/batch/small.jsonl");
    let out = batch(&[
        small.as_os_str(),
        os("--out-dir"),
        dir.join("small").as_os_str(),
        os("-q"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let m = dir.join("sweep.jsonl");
    let out = batch(&[
        os("--sweep"),
        root().join("examples/batch/sweep.json").as_os_str(),
        os("-o"),
        m.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = batch(&[
        m.as_os_str(),
        os("--out-dir"),
        dir.join("sweep").as_os_str(),
        os("-q"),
    ]);
    assert!(
        out.status.success(),
        "every job of the sweep converges: {}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
