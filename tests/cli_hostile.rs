//! Hostile inputs and faults: no panic, no write outside the named path,
//! bounded resources. Each test names what it checks.

mod common;
use common::{assert_bad_input, example, scratch, stderr, wip};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// A plan of the straight run, solved once per test that needs one.
fn straight_plan(dir: &Path) -> PathBuf {
    let plan = dir.join("straight.plan.json");
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    plan
}

// Item 5: an existing FIFO is written through, not replaced by a regular file;
// `-` is the standard output.
#[test]
fn a_fifo_is_written_through_and_dash_is_stdout() {
    let dir = scratch("fifo");
    let fifo = dir.join("plan.fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .arg("-q")
        .arg("-o")
        .arg(&fifo)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = reader.join().unwrap();
    assert!(text.contains("\"format\": \"wip-plan/1\""), "{text}");
    let meta = std::fs::symlink_metadata(&fifo).unwrap();
    assert!(!meta.is_file(), "the FIFO is still a FIFO");

    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .args(["-q", "-o", "-"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("wip-plan/1"));
    assert!(!dir.join("-").exists(), "no file named -");
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 12: a legal 250-character name, a hard link to the spec, and `--csv` on `-o`.
#[test]
fn long_names_work_and_aliases_of_inputs_are_refused() {
    let dir = scratch("names");
    let long = dir.join(format!("{}.json", "p".repeat(250)));
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .arg("-q")
        .arg("-o")
        .arg(&long)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(long.is_file());

    let spec = dir.join("spec.json");
    std::fs::copy(example("straight-run.json"), &spec).unwrap();
    let hard = dir.join("hard.json");
    std::fs::hard_link(&spec, &hard).unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-q")
        .arg("-o")
        .arg(&hard)
        .output()
        .unwrap();
    assert_bad_input(&out, &["-o", "the spec, which this command reads"]);
    let plan = dir.join("plan.json");
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .arg("--csv")
        .arg(dir.join("x/../plan.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["-o and --csv are the same file"]);
    assert!(!plan.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 14: a crash between write and rename leaves a temporary file; the next
// write into the folder removes it.
#[test]
fn a_crashed_runs_temporary_file_is_cleaned_up() {
    let dir = scratch("stale");
    let plan = dir.join("plan.json");
    let run = |crash: bool| {
        let mut cmd = wip();
        cmd.arg("plan")
            .arg(example("straight-run.json"))
            .arg("-q")
            .arg("-o")
            .arg(&plan);
        if crash {
            cmd.env("WIP_TEST_CRASH_BEFORE_RENAME", "1");
        }
        cmd.output().unwrap()
    };
    let out = run(true);
    assert!(!out.status.success());
    assert_eq!(temporaries(&dir).len(), 1, "{:?}", temporaries(&dir));
    assert!(!plan.exists());
    let out = run(false);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    assert!(plan.is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 7: inputs are regular files of at most 256 MiB; a device is refused at once.
#[test]
fn devices_as_inputs_are_refused_at_once() {
    let dir = scratch("devices");
    let plan = straight_plan(&dir);
    let scenario = example("scenarios/push.json");
    let spec_with_params = dir.join("params-dev.json");
    std::fs::write(
        &spec_with_params,
        r#"{"params": "/dev/zero", "h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0}}"#,
    )
    .unwrap();
    let out_plan = dir.join("out.json");
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str)> = vec![
        (
            vec![
                "plan".as_ref(),
                "/dev/zero".as_ref(),
                "-o".as_ref(),
                out_plan.as_os_str(),
            ],
            "/dev/zero",
        ),
        (
            vec![
                "plan".as_ref(),
                spec_with_params.as_os_str(),
                "-o".as_ref(),
                out_plan.as_os_str(),
            ],
            "params",
        ),
        (
            vec![
                "plan".as_ref(),
                example("straight-run.json").into_os_string().leak() as &std::ffi::OsStr,
                "--init".as_ref(),
                "/dev/urandom".as_ref(),
                "-o".as_ref(),
                out_plan.as_os_str(),
            ],
            "/dev/urandom",
        ),
        (
            vec!["replay".as_ref(), "/dev/urandom".as_ref()],
            "/dev/urandom",
        ),
        (
            vec![
                "track".as_ref(),
                "/dev/zero".as_ref(),
                "--scenario".as_ref(),
                scenario.as_os_str(),
            ],
            "/dev/zero",
        ),
        (
            vec![
                "track".as_ref(),
                plan.as_os_str(),
                "--scenario".as_ref(),
                "/dev/zero".as_ref(),
            ],
            "/dev/zero",
        ),
        (
            vec![
                "report".as_ref(),
                plan.as_os_str(),
                "--track".as_ref(),
                "/dev/zero".as_ref(),
                "-o".as_ref(),
                dir.join("r.html").into_os_string().leak() as &std::ffi::OsStr,
            ],
            "/dev/zero",
        ),
    ];
    for (args, name) in cases {
        let started = std::time::Instant::now();
        let mut cmd = wip();
        cmd.args(&args);
        if args[0] != "replay" {
            cmd.arg("-q");
        }
        let out = cmd.output().unwrap();
        assert_bad_input(&out, &[name, "not a regular file"]);
        assert!(started.elapsed().as_secs() < 10, "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 10: one JSON value per file, nothing after it (specs, parameter files, scenarios).
#[test]
fn text_after_the_json_value_is_refused() {
    let dir = scratch("trailing");
    let spec = std::fs::read_to_string(example("straight-run.json")).unwrap();
    for (i, tail) in [" xyz", "{}", "\0\0"].iter().enumerate() {
        let path = dir.join(format!("spec{i}.json"));
        std::fs::write(&path, format!("{}{tail}", spec.trim_end())).unwrap();
        let out = wip()
            .arg("plan")
            .arg(&path)
            .arg("-q")
            .arg("-o")
            .arg(dir.join("p.json"))
            .output()
            .unwrap();
        assert_bad_input(&out, &[&format!("spec{i}.json"), "after the JSON value"]);
    }
    std::fs::write(dir.join("robot.json"), r#"{"mb": 0.3} 1"#).unwrap();
    let path = dir.join("with-robot.json");
    std::fs::write(
        &path,
        r#"{"params": "robot.json", "h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0}}"#,
    )
    .unwrap();
    let out = wip()
        .arg("plan")
        .arg(&path)
        .arg("-q")
        .arg("-o")
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["robot.json", "after the JSON value"]);
    let plan = straight_plan(&dir);
    let scenario = std::fs::read_to_string(example("scenarios/push.json")).unwrap();
    for (i, tail) in [" xyz", "{}", "\0"].iter().enumerate() {
        let path = dir.join(format!("scenario{i}.json"));
        std::fs::write(&path, format!("{}{tail}", scenario.trim_end())).unwrap();
        let out = wip()
            .arg("track")
            .arg(&plan)
            .arg("--scenario")
            .arg(&path)
            .arg("-q")
            .output()
            .unwrap();
        assert_bad_input(
            &out,
            &[&format!("scenario{i}.json"), "after the JSON object"],
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 1: a time limit too large for a Duration was a panic (exit 101).
#[test]
fn huge_time_limits_are_bad_input() {
    let dir = scratch("time-limit");
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .args(["-q", "--time-limit", "1e20", "-o"])
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["--time-limit", "up to 1e6"]);
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0}, "solver": {"time_limit": 1e20}}"#,
    )
    .unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-q")
        .arg("-o")
        .arg(dir.join("p.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["spec.json", "solver.time_limit", "up to 1e6"]);
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 6: `output_file` wrote a file outside the outputs; an uninstalled
// linear solver was a failed 0-iteration plan (exit 1) instead of bad input.
#[test]
fn file_options_and_uninstalled_solvers_are_bad_input_before_solving() {
    let dir = scratch("options");
    let leak = dir.join("leak.txt");
    let cases = [
        (
            format!(
                r#"{{"output_file": "{}", "file_print_level": 5}}"#,
                leak.display()
            ),
            "solver.options.",
        ),
        (
            r#"{"option_file_name": "/etc/passwd"}"#.to_string(),
            "solver.options.option_file_name",
        ),
        (
            r#"{"linear_solver": "ma57"}"#.to_string(),
            "only the installed solvers",
        ),
        (
            r#"{"tol": 1e-3, "tol": 1e-9}"#.to_string(),
            "duplicate option `tol`",
        ),
        // Checked against the allow-list before IPOPT sees them.
        (
            r#"{"print_level": 13}"#.to_string(),
            "13 is outside its range 0 to 12",
        ),
        (
            r#"{"mu_strategy": "fast"}"#.to_string(),
            "\"fast\" is not one of its values",
        ),
        (
            r#"{"no_such_option": 1}"#.to_string(),
            "`no_such_option` is not among the IPOPT options a spec may set",
        ),
        (
            r#"{"linear_system_scaling": "mc19"}"#.to_string(),
            "libhsl.so",
        ),
    ];
    for (i, (options, want)) in cases.iter().enumerate() {
        let spec = dir.join(format!("spec{i}.json"));
        std::fs::write(
            &spec,
            format!(
                r#"{{"h": 0.1, "start": {{"x": 0, "y": 0, "theta": 0}},
                    "goal": {{"t": 2, "x": 0.5, "y": 0, "theta": 0}}, "solver": {{"options": {options}}}}}"#
            ),
        )
        .unwrap();
        let plan = dir.join(format!("p{i}.json"));
        let out = wip()
            .arg("plan")
            .arg(&spec)
            .arg("-q")
            .arg("-o")
            .arg(&plan)
            .output()
            .unwrap();
        assert_bad_input(&out, &[&format!("spec{i}.json"), want]);
        assert!(
            out.stdout.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert!(!plan.exists(), "nothing solved, nothing written");
    }
    assert!(!leak.exists(), "IPOPT wrote no file of its own");
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 8: a second Ctrl-C exits at once, even in a phase that cannot be
// interrupted (MUMPS's analysis of a 20000-step horizon takes many seconds).
#[test]
fn a_second_ctrl_c_exits_at_once() {
    let dir = scratch("sigint-twice");
    let spec = dir.join("long.json");
    std::fs::write(
        &spec,
        r#"{"h": 0.001, "start": {"x": 0, "y": 0, "theta": 0},
            "waypoints": [{"t": 10, "x": 2, "y": 1, "theta_deg": 45}],
            "goal": {"t": 20, "x": 2, "y": 0, "theta": 0}, "init": "interpolate"}"#,
    )
    .unwrap();
    let plan = dir.join("plan.json");
    let mut child = wip()
        .arg("plan")
        .arg(&spec)
        .args(["-q", "--linear-solver", "mumps", "-o"])
        .arg(&plan)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let int = |child: &std::process::Child| {
        let kill = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
    };
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still setting up");
    int(&child);
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert!(
        child.try_wait().unwrap().is_none(),
        "MUMPS's analysis does not see the first Ctrl-C"
    );
    int(&child);
    let second = std::time::Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        second.elapsed().as_secs_f64() < 2.0,
        "{:?} after the second Ctrl-C",
        second.elapsed()
    );
    assert_eq!(out.status.code(), Some(130));
    let err = stderr(&out);
    assert!(err.contains("interrupted twice: exiting now"), "{err}");
    // Before IPOPT's first iteration there is no iterate: nothing is written.
    assert!(!plan.exists() || wip_format::read_plan(&plan).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 2: `--seeds 1000000000000` aborted allocating 8 TB; it is bounded like the file's `seeds`.
#[test]
fn seeds_are_bounded_on_the_command_line() {
    let dir = scratch("seeds");
    let plan = straight_plan(&dir);
    for n in ["1000000000000", "100001", "0"] {
        let out = wip()
            .arg("track")
            .arg(&plan)
            .arg("--scenario")
            .arg(example("scenarios/noise.json"))
            .args(["-q", "--seeds", n])
            .output()
            .unwrap();
        assert_bad_input(&out, &["--seeds", "between 1 and 100000"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 3: a scenario's name became a path: `../../ESCAPED` wrote outside --out-dir.
#[test]
fn scenario_names_stay_inside_the_out_dir() {
    let dir = scratch("names-escape");
    let plan = straight_plan(&dir);
    let runs = dir.join("out/runs");
    for (i, name) in ["../../ESCAPED", "/tmp/wip-hostile-ABSOLUTE"]
        .iter()
        .enumerate()
    {
        let scenario = dir.join(format!("s{i}.json"));
        std::fs::write(&scenario, format!(r#"{{"name": "{name}"}}"#)).unwrap();
        let out = wip()
            .arg("track")
            .arg(&plan)
            .arg("--scenario")
            .arg(&scenario)
            .arg("-q")
            .arg("--out-dir")
            .arg(&runs)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let mut written: Vec<String> = std::fs::read_dir(&runs)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(
        written,
        [
            "_.._ESCAPED-tvlqr.json",
            "_tmp_wip-hostile-ABSOLUTE-tvlqr.json"
        ]
    );
    assert!(!dir.join("ESCAPED-tvlqr.json").exists());
    assert!(!Path::new("/tmp/wip-hostile-ABSOLUTE-tvlqr.json").exists());
    // The report still shows the name as written.
    let doc = wip_format::read_track(&runs.join("_.._ESCAPED-tvlqr.json")).unwrap();
    assert_eq!(doc.scenario, "../../ESCAPED");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `wip report PLAN [--track TRACK] -o OUT -q`.
fn report(plan: &Path, track: Option<&Path>, out: &Path) -> Output {
    let mut cmd = wip();
    cmd.arg("report").arg(plan).arg("-q").arg("-o").arg(out);
    if let Some(t) = track {
        cmd.arg("--track").arg(t);
    }
    cmd.output().unwrap()
}

// Item 11: every command refuses the same broken plans and track results.
#[test]
fn broken_plans_and_tracks_are_refused_by_every_command() {
    let dir = scratch("plan-checks");
    let plan = straight_plan(&dir);
    let text = std::fs::read_to_string(&plan).unwrap();
    let good: serde_json::Value = serde_json::from_str(&text).unwrap();
    let edit = |name: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        f(&mut v);
        let p = dir.join(format!("{name}.json"));
        std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
        p
    };
    let mut broken: Vec<(PathBuf, &str)> = vec![
        (
            edit("no-format", &|v| {
                v.as_object_mut().unwrap().remove("format");
            }),
            "format",
        ),
        (edit("h-zero", &|v| v["h"] = 0.into()), "`h`"),
        (edit("h-negative", &|v| v["h"] = (-0.05).into()), "`h`"),
        (edit("h-null", &|v| v["h"] = serde_json::Value::Null), "`h`"),
        (edit("mb-zero", &|v| v["params"]["mb"] = 0.into()), "mb"),
        (edit("n-steps", &|v| v["n_steps"] = 7.into()), "n_steps = 7"),
        (
            edit("n-steps-max", &|v| v["n_steps"] = u64::MAX.into()),
            "n_steps",
        ),
        (edit("t-grid", &|v| v["h"] = 0.051.into()), "t[1]"),
    ];
    let dup = dir.join("dup-states.json");
    let trimmed = text.trim_end().strip_suffix('}').unwrap();
    std::fs::write(&dup, format!("{trimmed}, \"states\": []}}")).unwrap();
    broken.push((dup, "duplicate field `states`"));
    let scenario = example("scenarios/nominal.json");
    for (path, want) in &broken {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = report(path, None, &dir.join("r.html"));
        assert_bad_input(&out, &[&name, want]);
        let out = wip().arg("replay").arg(path).output().unwrap();
        assert_bad_input(&out, &[&name, want]);
        let out = wip()
            .arg("track")
            .arg(path)
            .arg("--scenario")
            .arg(&scenario)
            .arg("-q")
            .output()
            .unwrap();
        assert_bad_input(&out, &[&name, want]);
    }
    // Track results: one torque per time but the last, a positive step.
    let track = dir.join("track.json");
    let out = wip()
        .arg("track")
        .arg(&plan)
        .arg("--scenario")
        .arg(&scenario)
        .arg("-q")
        .arg("-o")
        .arg(&track)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&track).unwrap()).unwrap();
    let out = report(&plan, Some(&track), &dir.join("r.html"));
    assert!(out.status.success(), "{}", stderr(&out));
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let tracks: Vec<(&str, Edit, &str)> = vec![
        (
            "controls",
            Box::new(|v| {
                let c = v["controls"].as_array_mut().unwrap();
                c.push(c[0].clone());
            }),
            "`controls`",
        ),
        ("h-zero", Box::new(|v| v["h"] = 0.into()), "`h`"),
        ("h-negative", Box::new(|v| v["h"] = (-0.05).into()), "`h`"),
        (
            "substeps",
            Box::new(|v| v["plant_substeps"] = 0.into()),
            "plant_substeps",
        ),
    ];
    for (name, f, want) in tracks {
        let mut v = good.clone();
        f(&mut v);
        let p = dir.join(format!("track-{name}.json"));
        std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
        let out = report(&plan, Some(&p), &dir.join("r.html"));
        assert_bad_input(&out, &[&format!("track-{name}.json"), want]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 13: a line of invalid UTF-8 ended the stream; it is one more bad line.
#[test]
fn invalid_utf8_is_one_more_bad_line_in_wip_step() {
    use std::io::Write;
    let good = br#"{"h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0,0]}"#;
    let mut input = Vec::new();
    input.extend_from_slice(good);
    input.extend_from_slice(b"\n\xff\xfe{\"h\": 1}\n");
    input.extend_from_slice(&vec![b' '; 2 << 20]);
    input.extend_from_slice(b"x\n");
    input.extend_from_slice(good);
    input.push(b'\n');
    let mut child = wip()
        .arg("step")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(lines[0].starts_with("{\"state\""), "{}", lines[0]);
    assert!(lines[1].contains("line 2: not valid UTF-8"), "{}", lines[1]);
    assert!(lines[2].contains("line 3: longer than"), "{}", lines[2]);
    assert!(lines[3].starts_with("{\"state\""), "{}", lines[3]);
}

// What held must keep holding: 2 × 20 concurrent writers of one output always
// leave a valid file and no temporary file (the stale-file clean-up removes
// only the temporaries of processes that are gone).
#[test]
fn held_concurrent_writers_leave_a_valid_file_and_no_temporaries() {
    let dir = scratch("concurrent");
    let plan = dir.join("plan.json");
    let children: Vec<_> = (0..40)
        .map(|i| {
            let spec = if i % 2 == 0 {
                "straight-run.json"
            } else {
                "turn-on-the-spot.json"
            };
            wip()
                .arg("plan")
                .arg(example(spec))
                .arg("-q")
                .arg("--force")
                .arg("-o")
                .arg(&plan)
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let p = wip_format::read_plan(&plan).unwrap();
    assert!(p.converged);
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 6: IPOPT's log has its own flag, written atomically with the plan.
#[test]
fn ipopt_log_has_its_own_flag_and_is_written_with_the_plan() {
    let dir = scratch("ipopt-log");
    let plan = dir.join("plan.json");
    let log = dir.join("ipopt.log");
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .arg("--ipopt-log")
        .arg(&log)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("Number of Iterations"), "{text}");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let p = wip_format::read_plan(&plan).unwrap();
    assert!(p.options.iter().all(|(name, _)| name != "output_file"));
    // The log is an output like the others: not on an input.
    let out = wip()
        .arg("plan")
        .arg(example("straight-run.json"))
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .arg("--ipopt-log")
        .arg(example("straight-run.json"))
        .output()
        .unwrap();
    assert_bad_input(&out, &["--ipopt-log", "the spec, which this command reads"]);
    let _ = std::fs::remove_dir_all(&dir);
}

// Item 12: a failed solve beside an existing plan goes to NAME.failed.json,
// which must not be the spec either.
#[test]
fn the_failed_plan_beside_an_output_is_not_an_input() {
    let dir = scratch("failed-name");
    let spec = dir.join("p.failed.json");
    std::fs::copy(example("infeasible-tight-torque.json"), &spec).unwrap();
    let plan = dir.join("p.json");
    std::fs::write(&plan, "previous plan").unwrap();
    let out = wip()
        .arg("plan")
        .arg(&spec)
        .arg("-q")
        .arg("-o")
        .arg(&plan)
        .output()
        .unwrap();
    assert_bad_input(
        &out,
        &["p.failed.json", "the spec, which this command reads"],
    );
    assert_eq!(
        std::fs::read_to_string(&spec).unwrap(),
        std::fs::read_to_string(example("infeasible-tight-torque.json")).unwrap()
    );
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "previous plan");
    let _ = std::fs::remove_dir_all(&dir);
}
