//! The allow-list of IPOPT options: every value it accepts is one IPOPT's
//! own registry accepts, anything else is refused before a solve, and the
//! documents list exactly the options the code accepts.

use std::path::Path;
use wip_plan::{OptionKind, PlanError, PlanSettings, Spec, ALLOWED_OPTIONS};

const STRAIGHT: &str = r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0},
    "goal": {"t": 2, "x": 0.5, "y": 0, "theta": 0}}"#;

fn with_options(options: serde_json::Value) -> String {
    let mut v: serde_json::Value = serde_json::from_str(STRAIGHT).unwrap();
    v["solver"] = serde_json::json!({ "options": options });
    v.to_string()
}

/// The values at the ends of an option's range (just inside an open end).
fn extremes(kind: &OptionKind) -> Vec<serde_json::Value> {
    use wip_plan::Limit::{Exclusive, Inclusive};
    let inside = |l: wip_plan::Limit, up: bool| match l {
        Inclusive(v) => v,
        Exclusive(v) if up => v.next_up(),
        Exclusive(v) => v.next_down(),
    };
    match *kind {
        OptionKind::Real(lo, hi) => vec![inside(lo, true).into(), inside(hi, false).into()],
        OptionKind::Integer(a, b) => vec![a.into(), b.into()],
        OptionKind::Text(words) => words.iter().map(|w| (*w).into()).collect(),
    }
}

#[test]
fn every_value_the_allow_list_accepts_is_accepted_by_ipopts_registry() {
    // `print_level` 12 prints pages to the standard output, outside the
    // test harness's capture: send them to /dev/null meanwhile.
    let null = std::fs::File::create("/dev/null").unwrap();
    let stdout = rustix::io::dup(rustix::stdio::stdout()).unwrap();
    rustix::stdio::dup2_stdout(&null).unwrap();
    let mut checked = 0;
    for option in ALLOWED_OPTIONS {
        for value in extremes(&option.kind) {
            let v = wip_plan::option_value(option.name, &value)
                .unwrap_or_else(|e| panic!("{} = {value}: {e}", option.name));
            // "builtin" is the typed choice, not an IPOPT value.
            let options = ipopt::Options::new().max_iter(0).raw(option.name, v);
            match ipopt::solve(&mut ipopt::Hs071, &options, None) {
                Err(e @ ipopt::SolveError::InvalidOption { .. }) => {
                    panic!("{} = {value}: {e}", option.name)
                }
                Err(ipopt::SolveError::InvalidSizes { .. }) => {
                    panic!("{} = {value}: HS071 refused", option.name)
                }
                _ => checked += 1,
            }
        }
    }
    rustix::stdio::dup2_stdout(&stdout).unwrap();
    assert!(checked >= 2 * ALLOWED_OPTIONS.len(), "{checked}");
}

#[test]
fn an_option_outside_the_allow_list_or_its_range_is_refused_naming_the_field() {
    for (name, value) in [
        ("linear_system_scaling", serde_json::json!("mc19")),
        ("linear_system_scaling", serde_json::json!("none")),
        (
            "nlp_scaling_method",
            serde_json::json!("equilibration-based"),
        ),
        ("obj_scaling_factor", serde_json::json!(-1)),
        ("no_such_option", serde_json::json!(1)),
        ("pardisolib", serde_json::json!("/tmp/evil.so")),
        ("nlp_upper_bound_inf", serde_json::json!(1e3)),
        ("limited_memory_max_history", serde_json::json!(100000)),
    ] {
        let e = Spec::from_json_str(
            &with_options(serde_json::json!({ name: value })),
            Path::new("."),
        )
        .unwrap_err();
        match e {
            wip_plan::SpecError::Field { field, .. } => {
                assert_eq!(field, format!("solver.options.{name}"), "{name}")
            }
            other => panic!("{name}: {other}"),
        }
    }
    // Refused as well when set after validation (the library's solve checks again).
    let mut spec = Spec::from_json_str(STRAIGHT, Path::new(".")).unwrap();
    spec.solver
        .options
        .insert("linear_system_scaling".into(), serde_json::json!("mc19"));
    let e = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap_err();
    assert!(matches!(e, PlanError::Spec(_)), "{e}");
}

#[test]
fn a_negative_objective_scaling_cannot_turn_the_minimum_into_a_maximum() {
    let text = with_options(serde_json::json!({ "obj_scaling_factor": -1 }));
    assert!(Spec::from_json_str(&text, Path::new(".")).is_err());
}

#[test]
fn a_plans_recorded_options_given_back_reproduce_its_solve() {
    let spec = Spec::from_json_str(STRAIGHT, Path::new(".")).unwrap();
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    // As the contract says: each name once, its last value.
    let mut options = serde_json::Map::new();
    for (name, value) in &plan.options {
        options.insert(name.clone(), serde_json::Value::String(value.clone()));
    }
    let again = Spec::from_json_str(
        &with_options(serde_json::Value::Object(options)),
        Path::new("."),
    )
    .unwrap();
    let replayed = wip_plan::solve(&again, &PlanSettings::default(), None).unwrap();
    assert_eq!(replayed.states, plan.states);
    assert_eq!(replayed.iterations, plan.iterations);
}

/// Where the text between `<!-- NAME:begin -->` and `<!-- NAME:end -->` lies in a document.
fn section(text: &str, name: &str) -> std::ops::Range<usize> {
    let begin = format!("<!-- {name}:begin -->\n");
    let end = format!("<!-- {name}:end -->");
    let a = text.find(&begin).unwrap_or_else(|| panic!("no {begin}")) + begin.len();
    let b = text[a..].find(&end).unwrap_or_else(|| panic!("no {end}")) + a;
    a..b
}

#[test]
fn the_documents_list_exactly_the_options_the_code_accepts() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (file, full) in [("docs/CONTRACTS.md", true), ("docs/SPEC.md", false)] {
        let path = root.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let want = wip_plan::options_table(full);
        let at = section(&text, "ipopt-options");
        if std::env::var_os("WIP_DOCS_WRITE").is_some() {
            let mut text = text.clone();
            text.replace_range(at, &want);
            std::fs::write(&path, text).unwrap();
            continue;
        }
        let (got, want): (Vec<&str>, Vec<&str>) =
            (text[at].lines().collect(), want.lines().collect());
        let first = (0..got.len().max(want.len())).find(|&i| got.get(i) != want.get(i));
        assert!(
            first.is_none(),
            "{file} lists other IPOPT options than the code accepts (line {} of its table: {:?}, \
             the code: {:?}): `WIP_DOCS_WRITE=1 cargo test -p wip-plan --test ipopt_options` \
             rewrites the table",
            first.unwrap_or(0) + 1,
            first.and_then(|i| got.get(i)),
            first.and_then(|i| want.get(i)),
        );
    }
}
