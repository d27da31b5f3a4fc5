use super::*;

#[test]
fn jobs_read_from_lines_and_unknown_fields_are_refused() {
    let j: ManifestJob = serde_json::from_str(
        r#"{"kind":"plan","output":"a","spec":"s.json","overrides":{"h":0.04}}"#,
    )
    .unwrap();
    assert_eq!(j.output(), "a");
    assert_eq!(j.kind(), JobKind::Plan);
    let e = serde_json::from_str::<ManifestJob>(
        r#"{"kind":"track","output":"a","plan":"p.json","scenario":"s.json","seedz":3}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("seedz"), "{e}");
}

#[test]
fn output_names_stay_inside_the_folder() {
    assert!(check_output_name("paper-a_1.x").is_ok());
    for bad in ["", ".hidden", "../x", "a/b", "a b", &"x".repeat(101)] {
        assert!(check_output_name(bad).is_err(), "{bad:?}");
    }
}

#[test]
fn the_summary_s_json_has_a_row_a_line_and_reads_back_equal() {
    let mut summary = BatchSummary {
        format: SUMMARY_FORMAT.into(),
        manifest: "sweep.jsonl".into(),
        counts: StatusCounts::default(),
        runs: 40,
        runs_fell: 3,
        parameters: Vec::new(),
        rows: Vec::new(),
    };
    for rows in [0, 3] {
        summary.rows = (0..rows)
            .map(|i| {
                let mut row = SummaryRow::missing(&format!("job-{i}"), JobKind::Track);
                row.reason = Some("a \"quoted\" reason, é".into());
                row.final_position_error_worst = Some(1.5e-3 * i as f64);
                row
            })
            .collect();
        summary.counts.missing = rows;
        let mut out = Vec::new();
        summary.write_json(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        // Independent route: serde's own reading of the document.
        let back: BatchSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, summary, "{text}");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 8 + rows + usize::from(rows > 0), "{text}");
        for (i, line) in lines.iter().filter(|l| l.contains("\"job\"")).enumerate() {
            let row: SummaryRow = serde_json::from_str(line.trim().trim_end_matches(',')).unwrap();
            assert_eq!(row, summary.rows[i]);
        }
    }
}

#[test]
fn the_csv_header_gives_each_column_with_a_unit_its_unit() {
    let summary = BatchSummary {
        format: SUMMARY_FORMAT.into(),
        manifest: "m.jsonl".into(),
        counts: StatusCounts::default(),
        runs: 0,
        runs_fell: 0,
        parameters: vec!["overrides.h".into()],
        rows: vec![],
    };
    let header = summary.csv_header();
    assert_eq!(header.len(), SUMMARY_COLUMNS.len() + 1);
    for (name, unit) in [
        ("final_position_error_median", "m"),
        ("final_heading_error_worst", "rad"),
        ("max_abs_torque_worst", "N m"),
        ("tau_max", "N m"),
    ] {
        assert!(header.contains(&format!("{name} [{unit}]")), "{name}");
    }
    assert!(
        header.contains(&"wall_seconds".to_string()),
        "the unit in the name"
    );
    assert_eq!(header.last().unwrap(), "overrides.h");
}

#[test]
fn csv_fields_are_quoted_when_needed() {
    let mut row = SummaryRow::missing("a", JobKind::Plan);
    row.reason = Some("bad \"h\", line 2".into());
    let f = row.csv_fields(&[]);
    assert_eq!(f.len(), SUMMARY_COLUMNS.len());
    assert_eq!(f[3], "\"bad \"\"h\"\", line 2\"");
}

#[test]
fn manifest_lines_name_the_field_of_a_type_error_and_refuse_keys_given_twice() {
    let field = |text: &str| match ManifestJob::from_line(text, "m.jsonl").unwrap_err() {
        FormatError::Invalid { field, message, .. } => (field, message),
        e => panic!("{e}"),
    };
    let (f, m) = field(r#"{"kind":"track","output":"a","plan":"p","scenario":"s","seed":-1}"#);
    assert_eq!(f, "seed", "{m}");
    let (f, m) = field(r#"{"kind":"plan","output":"a","spec":"s","overrides":{"h":1,"h":2}}"#);
    assert_eq!(f, "overrides.h", "{m}");
    let (f, m) = field(r#"{"kind":"plan","kind":"plan","output":"a","spec":"s"}"#);
    assert_eq!(f, "kind", "{m}");
    let (f, _) = field(r#"{"kind":"trak","output":"a"}"#);
    assert_eq!(f, "kind");
    let (f, _) = field(r#"{"output":"a"}"#);
    assert_eq!(f, "");
    assert!(ManifestJob::from_line(r#"{"kind":"plan","output":"a","spec":"s"} x"#, "m").is_err());
}

#[test]
fn sweep_errors_name_the_entry_s_field() {
    let field = |text: &str| match Sweep::from_json_str(text, "s.json").unwrap_err() {
        FormatError::Invalid { field, .. } => field,
        e => panic!("{e}"),
    };
    assert_eq!(
        field(r#"{"jobs": [{"kind": "plan", "spec": "x.json"}]}"#),
        "jobs[0].spec"
    );
    assert_eq!(
        field(
            r#"{"jobs": [{"kind": "plan", "spec": []}, {"kind": "track", "scenario": [], "seeds": [-1]}]}"#
        ),
        "jobs[1].seeds[0]"
    );
    assert_eq!(field(r#"{"jobs": []} {}"#), "");
    assert_eq!(
        field(r#"{"jobs": [{"kind": "plan", "spec": [], "overrides": {"h": [1], "h": [2]}}]}"#),
        "jobs[0].overrides.h"
    );
}

#[test]
fn formulas_in_csv_text_are_defused_and_numbers_untouched() {
    assert_eq!(csv_text("=HYPERLINK(\"x\")"), "\"'=HYPERLINK(\"\"x\"\")\"");
    for s in ["+1", "-x", "@SUM(A1)", "\tx", "\rx"] {
        assert!(csv_text(s).starts_with("\"'"), "{s:?}");
    }
    assert_eq!(csv_text("push"), "push");
    let mut row = SummaryRow::missing("-job", JobKind::Track);
    row.objective = Some(-0.5);
    row.parameters
        .insert("overrides.h".into(), serde_json::json!(-0.25));
    row.parameters
        .insert("scenario_overrides.name".into(), serde_json::json!("=1+1"));
    let f = row.csv_fields(&["overrides.h".into(), "scenario_overrides.name".into()]);
    assert_eq!(f[0], "\"'-job\"");
    assert_eq!(f[7], "-0.5");
    assert_eq!(f[SUMMARY_COLUMNS.len()], "-0.25");
    assert_eq!(f[SUMMARY_COLUMNS.len() + 1], "\"'=1+1\"");
}

#[test]
fn record_figures_that_cannot_be_true_are_refused() {
    use crate::read::Document;
    let metrics = crate::Metrics {
        max_position_error: 0.1,
        final_position_error: 0.01,
        final_heading_error: 0.0,
        max_abs_alpha: 0.1,
        fell: false,
        fell_at: None,
        control_effort: 0.0,
        max_abs_torque: 0.05,
        steps_over_torque_limit: 0,
        fall_cause: None,
    };
    let good = JobRecord {
        format: JOB_FORMAT.into(),
        job: "a".into(),
        index: 0,
        kind: JobKind::Track,
        status: JobStatus::Ok,
        reason: None,
        fingerprint: "0".into(),
        linear_solver: None,
        output: Some(RecordedOutput {
            file: "a.track.json".into(),
            bytes: 1,
            fnv1a: "0".into(),
        }),
        wall_seconds: 0.5,
        plan: None,
        track: Some(TrackFigures {
            scenario: "push".into(),
            controller: ControllerKind::Tvlqr,
            first_seed: 7,
            summary: crate::SeedSummary {
                n: 2,
                n_fell: 0,
                worst_seed: 8,
                median: metrics,
                worst: metrics,
            },
            final_position_errors: vec![0.01, 0.02],
            actuator: None,
        }),
    };
    good.validate().unwrap();
    let problem = |f: &dyn Fn(&mut JobRecord)| {
        let mut r = good.clone();
        f(&mut r);
        r.validate().unwrap_err().field
    };
    assert_eq!(
        problem(&|r| r.track.as_mut().unwrap().summary.n = usize::MAX),
        "track.summary.n"
    );
    assert_eq!(
        problem(&|r| r.track.as_mut().unwrap().summary.n_fell = 3),
        "track.summary.n_fell"
    );
    assert_eq!(
        problem(&|r| r
            .track
            .as_mut()
            .unwrap()
            .final_position_errors
            .pop()
            .map(drop)
            .unwrap()),
        "track.final_position_errors"
    );
    assert_eq!(
        problem(&|r| r.track.as_mut().unwrap().summary.worst_seed = 9),
        "track.summary.worst_seed"
    );
    assert_eq!(problem(&|r| r.output = None), "output");
    assert_eq!(problem(&|r| r.wall_seconds = -1.0), "wall_seconds");
}

#[test]
fn a_record_without_torque_figures_leaves_their_columns_empty() {
    // A record written before tracking measured torques: NaN, 0 steps, no actuator.
    let text = r#"{"format": "wip-batch-job/2", "job": "old", "index": 0, "kind": "track",
        "status": "ok", "fingerprint": "0", "wall_seconds": 0.1,
        "output": {"file": "old.track.json", "bytes": 1, "fnv1a": "0"},
        "track": {"scenario": "push", "controller": "tvlqr", "first_seed": 0,
            "summary": {"n": 1, "n_fell": 0, "worst_seed": 0,
                "median": {"max_position_error": 0.1, "final_position_error": 0.01,
                    "final_heading_error": 0, "max_abs_alpha": 0.1, "fell": false,
                    "fell_at": null, "control_effort": 0},
                "worst": {"max_position_error": 0.1, "final_position_error": 0.01,
                    "final_heading_error": 0, "max_abs_alpha": 0.1, "fell": false,
                    "fell_at": null, "control_effort": 0}},
            "final_position_errors": [0.01]}}"#;
    let old: JobRecord = serde_json::from_str(text).unwrap();
    let row = SummaryRow::of(&old, false);
    assert_eq!(row.max_abs_alpha_worst, Some(0.1));
    assert_eq!(
        (row.max_abs_torque_worst, row.steps_over_torque_limit_worst),
        (None, None)
    );
    assert_eq!((row.tau_max, row.saturate), (None, None));
    let fields = row.csv_fields(&[]);
    let at = |name: &str| SUMMARY_COLUMNS.iter().position(|c| *c == name).unwrap();
    assert_eq!(fields[at("max_abs_alpha_worst")], "0.1");
    for name in [
        "max_abs_torque_worst",
        "steps_over_torque_limit_worst",
        "tau_max",
        "saturate",
    ] {
        assert_eq!(fields[at(name)], "", "{name}");
    }
}
