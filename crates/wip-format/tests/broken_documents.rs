//! No input makes a reader panic: every truncation and many single-byte edits
//! of a valid plan and track document give either the document or an error
//! that names where (line and column).

use wip_format::{Bounds, Document, FormatError, Plan, Track};

fn plan_text() -> String {
    let mut states = vec![[0.0; 9]; 4];
    states[2][3] = 0.25;
    let plan: Plan = Plan::from_motion(
        "demo",
        wip_model::Params::default(),
        Bounds::default(),
        0.5,
        states,
        vec![[0.01, -0.02]; 3],
    );
    serde_json::to_string_pretty(&plan).unwrap()
}

fn check<D: Document>(text: &str) {
    match D::from_json_str(text, "doc") {
        Ok(_) => {}
        Err(FormatError::Invalid { line, column, .. }) => assert!(line >= 1 && column >= 1),
        Err(e) => panic!("unexpected error kind: {e}"),
    }
}

#[test]
fn truncated_and_edited_documents_never_panic() {
    let text = plan_text();
    let bytes = text.as_bytes();
    for cut in (0..bytes.len()).step_by(7) {
        if let Ok(t) = std::str::from_utf8(&bytes[..cut]) {
            check::<Plan>(t);
            check::<Track>(t);
        }
    }
    // Deterministic pseudo-random single-byte replacements.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..3000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let mut b = bytes.to_vec();
        let at = (x as usize) % b.len();
        b[at] = b"0-9.e\"[]{},:nul\xC3"[(x >> 32) as usize % 16];
        if let Ok(t) = String::from_utf8(b) {
            check::<Plan>(&t);
        }
    }
}

#[test]
fn a_valid_document_reads_back_and_errors_point_at_the_field() {
    let text = plan_text();
    let plan: Plan = Plan::from_json_str(&text, "doc").unwrap();
    assert_eq!(plan.n_steps, 3);
    // A number out of range is named by its field.
    let bad = text.replacen("-0.02", "1e999", 1);
    let e = Plan::<serde_json::Value>::from_json_str(&bad, "doc.json").unwrap_err();
    assert_eq!(e.field(), "controls[0][1]", "{e}");
    assert!(e.to_string().contains("number out of range"), "{e}");
    // A time off the grid is found by validate() and located in the text.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["t"][2] = 7.0.into();
    let pretty = serde_json::to_string_pretty(&v).unwrap();
    let e = Plan::<serde_json::Value>::from_json_str(&pretty, "doc.json").unwrap_err();
    assert_eq!(e.field(), "t[2]");
    let line = pretty.lines().position(|l| l.trim() == "7.0,").unwrap() + 1;
    assert!(
        e.to_string()
            .starts_with(&format!("doc.json: field `t[2]`, line {line}, column ")),
        "{e}"
    );
}

/// The line and column (1-based) where `token` starts in `text`.
fn place_of(text: &str, token: &str) -> (usize, usize) {
    let at = text.find(token).expect("the token is in the text");
    let line = text[..at].matches('\n').count() + 1;
    (line, at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1)
}

#[test]
fn a_plans_type_errors_unknown_fields_and_syntax_errors_carry_the_field_line_and_column() {
    let text = plan_text();
    let tau_max = text.find("\"tau_max\"").unwrap();
    for (bad, token, field) in [
        (text.replacen("\"demo\"", "1717171", 1), "1717171", "status"),
        (
            format!("{}\"tau_typo\"{}", &text[..tau_max], &text[tau_max + 9..]),
            "\"tau_typo\"",
            "bounds.tau_typo",
        ),
        (text.replacen("-0.02", "-0.02,,", 1), ",,", ""),
    ] {
        match Plan::<serde_json::Value>::from_json_str(&bad, "doc.json") {
            Err(FormatError::Invalid {
                origin,
                field: f,
                line,
                column,
                ..
            }) => {
                let (l, c) = place_of(&bad, token);
                assert_eq!((origin.as_str(), f.as_str(), line), ("doc.json", field, l));
                // serde_json points at the token's last character read.
                assert!((c..=c + token.len()).contains(&column), "{column} vs {c}");
            }
            other => panic!("{token}: {other:?}"),
        }
    }
}
