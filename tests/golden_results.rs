//! Every plan of the shipped examples and every tracked run of the shipped
//! scenarios gives the same bits as the documents recorded in
//! `tests/data/golden/results.json`.
//!
//! The record holds, per case, a hash of the bits of the numbers of the
//! document's arrays (states, controls, multipliers; a track's states and
//! torques) beside its objective and iterations, so a refactoring that changes
//! any bit of any result fails here, naming the case and the field.
//!
//! The scenarios are those of `examples/scenarios/` with the settings that do
//! not depend on the machine spelled out (`tests/data/golden/scenarios/`):
//! saturation as the scenario gives it (off when it says nothing), and for
//! `nmpc` a wall-clock budget that no solve reaches, so the iteration budget
//! alone decides.
//!
//! `WIP_GOLDEN_WRITE=1 cargo test --release --test golden_results` records
//! the results of the code as it is (only for a change that is meant to
//! change results; say so in the commit).

mod common;

use common::{example, root, scratch, wip};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The example specs whose plans are recorded (both models each).
const SPECS: &[&str] = &[
    "paper-4-waypoints",
    "slalom",
    "straight-run",
    "turn-on-the-spot",
    "obstacles-5",
    "obstacles-10",
    "tolerances",
    "min-time",
    "infeasible-tight-torque",
];

/// FNV-1a over the bits of every number in `value` (arrays nested in any way), in order.
fn bits_hash(value: &Value) -> String {
    fn walk(v: &Value, h: &mut u64) {
        match v {
            Value::Array(items) => items.iter().for_each(|x| walk(x, h)),
            Value::Number(n) => {
                for byte in n.as_f64().unwrap_or(f64::NAN).to_bits().to_le_bytes() {
                    *h ^= u64::from(byte);
                    *h = h.wrapping_mul(0x0100_0000_01b3);
                }
            }
            // serde writes NaN as null: keep its place in the hash.
            Value::Null => *h = h.wrapping_mul(0x0100_0000_01b3) ^ 0xff,
            other => panic!("a number array holds {other}"),
        }
    }
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    walk(value, &mut h);
    format!("{h:016x}")
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// What is recorded of a plan document.
fn plan_record(doc: &Value) -> Value {
    let mut multipliers = BTreeMap::new();
    if let Some(Value::Object(m)) = doc.get("multipliers") {
        for (k, v) in m {
            multipliers.insert(k.clone(), bits_hash(v));
        }
    }
    json!({
        "converged": doc["converged"],
        "objective": doc["objective"],
        "iterations": doc["iterations"],
        "states": bits_hash(&doc["states"]),
        "controls": bits_hash(&doc["controls"]),
        "multipliers": multipliers,
    })
}

/// What is recorded of a track document.
fn track_record(doc: &Value) -> Value {
    json!({
        "controller": doc["controller"],
        "states": bits_hash(&doc["states"]),
        "controls": bits_hash(&doc["controls"]),
        "position_error": bits_hash(&doc["position_error"]),
        "final_position_error": doc["metrics"]["final_position_error"],
    })
}

/// Plan `spec` with `model` into `out`; the plan document.
fn plan(spec: &Path, model: &str, out: &Path) -> Value {
    let status = wip()
        .arg("plan")
        .arg(spec)
        .args(["--model", model, "-q", "--force", "-o"])
        .arg(out)
        .status()
        .unwrap();
    assert!(
        matches!(status.code(), Some(0 | 1)),
        "{} {model}: {status}",
        spec.display()
    );
    read_json(out)
}

/// The recorded scenarios, in name order.
fn golden_scenarios() -> Vec<PathBuf> {
    let dir = root().join("tests/data/golden/scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
}

/// The shipped scenario with the machine-independent settings spelled out.
fn pinned_scenario(shipped: &Path) -> Value {
    let mut s = read_json(shipped);
    let o = s.as_object_mut().unwrap();
    o.entry("saturate").or_insert(json!(false));
    if o.get("controller") == Some(&json!("nmpc")) {
        let nmpc = o.entry("nmpc").or_insert(json!({}));
        let budget = nmpc
            .as_object_mut()
            .unwrap()
            .entry("budget")
            .or_insert(json!({}));
        budget
            .as_object_mut()
            .unwrap()
            .insert("seconds".into(), json!(1000.0));
    }
    s
}

/// Every case's record, computed by the code as it is.
fn results(dir: &Path) -> BTreeMap<String, Value> {
    let mut out = BTreeMap::new();
    for name in SPECS {
        for model in ["explicit", "implicit"] {
            let file = dir.join(format!("{name}-{model}.json"));
            let doc = plan(&example(&format!("{name}.json")), model, &file);
            out.insert(format!("plan {name} {model}"), plan_record(&doc));
        }
    }
    let paper = dir.join("paper-4-waypoints-explicit.json");
    for scenario in golden_scenarios() {
        let name = scenario.file_stem().unwrap().to_string_lossy().into_owned();
        let file = dir.join(format!("track-{name}.json"));
        let status = wip()
            .arg("track")
            .arg(&paper)
            .arg("--scenario")
            .arg(&scenario)
            .args(["--seeds", "1", "-q", "-o"])
            .arg(&file)
            .status()
            .unwrap();
        assert!(status.success(), "track {name}: {status}");
        out.insert(format!("track {name}"), track_record(&read_json(&file)));
    }
    out
}

#[test]
fn plans_and_tracks_match_the_recorded_results_bit_for_bit() {
    let dir = scratch("golden");
    let record = root().join("tests/data/golden/results.json");
    if std::env::var_os("WIP_GOLDEN_WRITE").is_some() {
        let scenarios = root().join("tests/data/golden/scenarios");
        std::fs::create_dir_all(&scenarios).unwrap();
        for entry in std::fs::read_dir(example("scenarios")).unwrap() {
            let shipped = entry.unwrap().path();
            let pinned = pinned_scenario(&shipped);
            let text = serde_json::to_string_pretty(&pinned).unwrap() + "\n";
            std::fs::write(scenarios.join(shipped.file_name().unwrap()), text).unwrap();
        }
        let now = results(&dir);
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        std::fs::write(&record, text).unwrap();
        return;
    }
    let want: BTreeMap<String, Value> =
        serde_json::from_value(read_json(&record)).expect("the recorded results");
    let got = results(&dir);
    let mut differ = Vec::new();
    for (case, w) in &want {
        match got.get(case) {
            None => differ.push(format!("{case}: not computed")),
            Some(g) if g != w => differ.push(format!("{case}:\n  recorded {w}\n  now      {g}")),
            Some(_) => {}
        }
    }
    assert!(
        differ.is_empty(),
        "{} of {} cases differ:\n{}",
        differ.len(),
        want.len(),
        differ.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
