//! `wip step`: step the explicit variational model, JSON lines in, JSON lines out.
//!
//! Each input line is `{"params": {..}?, "kinematics": "paper" | "rolling"?,
//! "h": 0.05, "state": [9 numbers], "tau": [τ1, τ2]}` (state order `x, y, θ,
//! α, φ1, φ2, vα, vφ1, vφ2`). `params` is optional and may name only some
//! fields (MODEL.md's names); the others keep the robot of `--params FILE`
//! (a params file, as a spec names one), else MODEL.md's defaults; the
//! kinematics is the line's, else `--kinematics`, else the paper's. Each input line gives one output line: `{"state": [9 numbers]}`,
//! or `{"error": "line N: ..."}` when the line cannot be parsed or the step has
//! no solution (a line that is not UTF-8 or longer than 1 MiB is one more bad line). Blank lines are skipped. The exit status is 2 if any line was
//! bad input (not valid JSON, an unknown field, invalid parameters), else 1 if
//! a step had no solution, else 0. A `--params` file that cannot be used is
//! bad input before any line is read (exit 2).

use anyhow::Context;
use serde::Deserialize;
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use wip_model::state::{Control, State};
use wip_model::{Kinematics, Model, ParamOverrides, Params};

/// Arguments.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  echo '{\"h\": 0.05, \"state\": [0,0,0,0.01,0,0,0,0,0], \"tau\": [0,0]}' | wip step\n  \
  wip step --params examples/lab/robot.json --kinematics rolling < steps.jsonl\n\n\
`params` may give any of MODEL.md's names (rw dw mw mb b g IWyy IWzz IBxx IByy IBzz): the others are\n\
the --params file's robot, else the default robot's; `kinematics` (\"paper\" or \"rolling\") overrides --kinematics.\n\
Exit codes: 0 every line stepped, 1 a step had no real solution, 2 a line (or --params) was bad input."
)]
pub struct Args {
    /// The robot of every line: a params file (JSON, any of MODEL.md's names
    /// over the default robot, as a spec's `"params": "robot.json"`).
    #[arg(long)]
    params: Option<PathBuf>,
    /// The wheel kinematics of every line: paper (default) or rolling.
    #[arg(long)]
    kinematics: Option<Kinematics>,
}

/// The robot of `--params` and `--kinematics` (the default robot without them).
fn base_robot(args: &Args) -> anyhow::Result<Params> {
    let mut base = match &args.params {
        None => Params::default(),
        Some(path) => {
            let text = wip_format::read_text(path)
                .with_context(|| format!("--params: reading {}", path.display()))?;
            ParamOverrides::from_json_str(&text)
                .and_then(|o| o.resolve())
                .with_context(|| format!("--params {}", path.display()))?
        }
    };
    base.kinematics = args.kinematics.unwrap_or_default();
    Ok(base)
}

/// One input line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    #[serde(default)]
    params: Option<ParamOverrides>,
    #[serde(default)]
    kinematics: Option<Kinematics>,
    h: f64,
    state: State,
    tau: Control,
}

/// Why a line failed: bad input (exit 2) or a step without a solution (exit 1).
#[derive(Debug)]
enum LineError {
    Input(anyhow::Error),
    Step(anyhow::Error),
}

impl LineError {
    fn error(&self) -> &anyhow::Error {
        match self {
            LineError::Input(e) | LineError::Step(e) => e,
        }
    }
}

/// Step one line over the robot `base`: the next state, or what went wrong.
fn step_line(
    text: &str,
    base: &Params,
    cache: &mut Option<(Params, Model)>,
) -> Result<State, LineError> {
    let line: Line = serde_json::from_str(text)
        .context("invalid input line")
        .map_err(LineError::Input)?;
    // The same rule as a spec's `params`: the given fields over the base robot.
    let mut params = line.params.unwrap_or_default().over(*base);
    params.kinematics = line.kinematics.unwrap_or(base.kinematics);
    // Reuse the model while the parameters do not change (the usual case).
    let model = match cache {
        Some((p, m)) if *p == params => m,
        _ => {
            let m = Model::new(params)
                .context("params")
                .map_err(LineError::Input)?;
            &mut cache.insert((params, m)).1
        }
    };
    model
        .explicit_step(line.h, &line.state, &line.tau)
        .map_err(|e| LineError::Step(e.into()))
}

/// Longest input line (bytes): a line of a few hundred bytes is usual.
const MAX_LINE_BYTES: usize = 1 << 20;

/// Read one line into `buf` (cleared first, without its `\n` or `\r\n`).
/// `None` at the end of the input; `Some(false)` when the line was longer
/// than `max` bytes (the rest of it is skipped, `buf` holds its start).
fn read_line(
    input: &mut impl BufRead,
    buf: &mut Vec<u8>,
    max: usize,
) -> std::io::Result<Option<bool>> {
    buf.clear();
    let (mut any, mut fits) = (false, true);
    loop {
        let chunk = match input.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if chunk.is_empty() {
            break;
        }
        any = true;
        let (part, done) = match chunk.iter().position(|&b| b == b'\n') {
            Some(k) => (&chunk[..k], Some(k + 1)),
            None => (chunk, None),
        };
        if fits && buf.len() + part.len() <= max {
            buf.extend_from_slice(part);
        } else {
            fits = false;
        }
        let used = done.unwrap_or(chunk.len());
        input.consume(used);
        if done.is_some() {
            break;
        }
    }
    if !any {
        return Ok(None);
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(Some(fits))
}

/// Run the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let base = base_robot(&args)?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut cache = None;
    let (mut bad_input, mut no_solution) = (0usize, 0usize);
    let mut input = stdin.lock();
    let mut bytes = Vec::new();
    for i in 0.. {
        let Some(complete) =
            read_line(&mut input, &mut bytes, MAX_LINE_BYTES).context("reading standard input")?
        else {
            break;
        };
        // A line that is too long or not UTF-8 is one more bad line, not the end of the stream.
        let line = if !complete {
            Err(format!(
                "longer than {MAX_LINE_BYTES} bytes: a line holds one JSON object"
            ))
        } else {
            String::from_utf8(std::mem::take(&mut bytes)).map_err(|e| {
                format!(
                    "not valid UTF-8 (byte {} of the line): input lines are JSON text",
                    e.utf8_error().valid_up_to() + 1
                )
            })
        };
        let line = match line {
            Ok(text) => text,
            Err(why) => {
                bad_input += 1;
                let reply = serde_json::json!({ "error": format!("line {}: {why}", i + 1) });
                writeln!(out, "{reply}").context("writing standard output")?;
                out.flush().context("writing standard output")?;
                continue;
            }
        };
        if line.trim().is_empty() {
            continue;
        }
        let reply = match step_line(&line, &base, &mut cache) {
            Ok(state) => serde_json::json!({ "state": state }),
            Err(e) => {
                match e {
                    LineError::Input(_) => bad_input += 1,
                    LineError::Step(_) => no_solution += 1,
                }
                serde_json::json!({ "error": format!("line {}: {:#}", i + 1, e.error()) })
            }
        };
        writeln!(out, "{reply}").context("writing standard output")?;
        out.flush().context("writing standard output")?;
    }
    if bad_input + no_solution > 0 {
        eprintln!(
            "wip step: {bad_input} line(s) of bad input, {no_solution} step(s) without a solution"
        );
    }
    Ok(if bad_input > 0 {
        ExitCode::from(2)
    } else if no_solution > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_model::Params;

    #[test]
    fn lines_are_split_bounded_and_kept_as_bytes() {
        let mut input: &[u8] = b"ab\r\n\xff\xfe\n0123456789\nlast";
        let mut buf = Vec::new();
        assert_eq!(read_line(&mut input, &mut buf, 8).unwrap(), Some(true));
        assert_eq!(buf, b"ab");
        assert_eq!(read_line(&mut input, &mut buf, 8).unwrap(), Some(true));
        assert_eq!(buf, b"\xff\xfe");
        assert_eq!(read_line(&mut input, &mut buf, 8).unwrap(), Some(false));
        assert_eq!(read_line(&mut input, &mut buf, 8).unwrap(), Some(true));
        assert_eq!(buf, b"last");
        assert_eq!(read_line(&mut input, &mut buf, 8).unwrap(), None);
    }

    #[test]
    fn steps_match_the_library_and_errors_name_the_problem() {
        let mut cache = None;
        let base = Params::default();
        let x: State = [0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0];
        let got = step_line(
            r#"{"h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0.001, 0]}"#,
            &base,
            &mut cache,
        )
        .ok()
        .unwrap();
        let want = Model::new(Params::default())
            .unwrap()
            .explicit_step(0.05, &x, &[0.001, 0.0])
            .unwrap();
        assert_eq!(got, want);
        // Partial parameters override the defaults.
        let got = step_line(
            r#"{"params": {"mb": 0.5}, "h": 0.05, "state": [0,0,0,0.01,0,0,0,0,0], "tau": [0,0]}"#,
            &base,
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
            &base,
            &mut cache,
        );
        assert!(format!("{:#}", e.err().unwrap().error()).contains("`IWyy`"));
        let e = step_line(
            r#"{"h": 0.05, "state": [0,0,0,1,0,0,300,0,0], "tau": [0,0]}"#,
            &base,
            &mut cache,
        );
        assert!(matches!(&e, Err(LineError::Step(_))));
        assert!(format!("{:#}", e.err().unwrap().error()).contains("ρ² − 4λμ"));
        let e = step_line(
            r#"{"h": 0.05, "state": [0,0], "tau": [0,0]}"#,
            &base,
            &mut cache,
        );
        assert!(matches!(&e, Err(LineError::Input(_))));
        assert!(format!("{:#}", e.err().unwrap().error()).contains("length 9"));
    }
}
