//! `wip step`: step the explicit variational model, JSON lines in, JSON lines out.
//!
//! Each input line is `{"params": {..}?, "h": 0.05, "state": [9 numbers], "tau": [τ1, τ2]}`
//! (state order `x, y, θ, α, φ1, φ2, vα, vφ1, vφ2`). `params` is optional and
//! may name only some fields (MODEL.md's names); the others keep MODEL.md's
//! defaults. Each input line gives one output line: `{"state": [9 numbers]}`,
//! or `{"error": "line N: ..."}` when the line cannot be parsed or the step has
//! no solution. Blank lines are skipped. The exit status is 1 if any line failed.

use anyhow::Context;
use serde::Deserialize;
use std::io::{BufRead, Write};
use std::process::ExitCode;
use wip_model::state::{Control, State};
use wip_model::{Model, Params};

/// Arguments.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  echo '{\"h\": 0.05, \"state\": [0,0,0,0.01,0,0,0,0,0], \"tau\": [0,0]}' | wip step"
)]
pub struct Args {}

/// One input line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    #[serde(default)]
    params: Option<serde_json::Map<String, serde_json::Value>>,
    h: f64,
    state: State,
    tau: Control,
}

/// Build the model of a line's (partial) parameters over MODEL.md's defaults.
fn model_for(overrides: &serde_json::Map<String, serde_json::Value>) -> anyhow::Result<Model> {
    let mut full = serde_json::to_value(Params::default())?;
    let obj = full
        .as_object_mut()
        .context("default parameters are an object")?;
    for (k, v) in overrides {
        obj.insert(k.clone(), v.clone());
    }
    let params = Params::from_json_str(&full.to_string())?;
    Ok(Model::new(params)?)
}

/// Step one line: the next state, or an error message.
fn step_line(
    text: &str,
    cache: &mut Option<(serde_json::Map<String, serde_json::Value>, Model)>,
) -> anyhow::Result<State> {
    let line: Line = serde_json::from_str(text).context("invalid input line")?;
    let overrides = line.params.unwrap_or_default();
    // Reuse the model while the parameters do not change (the usual case).
    let model = match cache {
        Some((p, m)) if *p == overrides => m,
        _ => {
            let m = model_for(&overrides)?;
            &mut cache.insert((overrides, m)).1
        }
    };
    Ok(model.explicit_step(line.h, &line.state, &line.tau)?)
}

/// Run the subcommand.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut cache = None;
    let mut failed = 0usize;
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading standard input")?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match step_line(&line, &mut cache) {
            Ok(state) => serde_json::json!({ "state": state }),
            Err(e) => {
                failed += 1;
                serde_json::json!({ "error": format!("line {}: {e:#}", i + 1) })
            }
        };
        writeln!(out, "{reply}").context("writing standard output")?;
        out.flush().context("writing standard output")?;
    }
    if failed > 0 {
        eprintln!("wip step: {failed} line(s) failed");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_match_the_library_and_errors_name_the_problem() {
        let mut cache = None;
        let x: State = [0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0];
        let got = step_line(
            r#"{"h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0.001, 0]}"#,
            &mut cache,
        )
        .unwrap();
        let want = Model::new(Params::default())
            .unwrap()
            .explicit_step(0.05, &x, &[0.001, 0.0])
            .unwrap();
        assert_eq!(got, want);
        // Partial parameters override the defaults.
        let got = step_line(
            r#"{"params": {"mb": 0.5}, "h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0,0]}"#,
            &mut cache,
        )
        .unwrap();
        let p = Params {
            mb: 0.5,
            ..Params::default()
        };
        assert_eq!(
            got,
            Model::new(p)
                .unwrap()
                .explicit_step(0.05, &x, &[0.0, 0.0])
                .unwrap()
        );
        let e = step_line(
            r#"{"params": {"IWyy": 0}, "h": 0.05, "state": [0,0,0,0,0,0,0,0,0], "tau": [0,0]}"#,
            &mut cache,
        );
        assert!(format!("{:#}", e.unwrap_err()).contains("`IWyy`"));
        let e = step_line(
            r#"{"h": 0.05, "state": [0,0,0,1,0,0,300,0,0], "tau": [0,0]}"#,
            &mut cache,
        );
        assert!(format!("{:#}", e.unwrap_err()).contains("ρ² − 4λμ"));
        let e = step_line(r#"{"h": 0.05, "state": [0,0], "tau": [0,0]}"#, &mut cache);
        assert!(format!("{:#}", e.unwrap_err()).contains("length 9"));
    }
}
