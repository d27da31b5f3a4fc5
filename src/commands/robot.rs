//! `wip robot`: a robot's eleven parameters from simple shapes
//! (`wip_model::geometry`), written as a params file a spec can name.

use crate::io::{check_outputs, outln};
use anyhow::Context;
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::process::ExitCode;
use wip_model::geometry::RobotGeometry;
use wip_model::Params;

/// Compute the robot's parameters from the shapes of its wheels and body.
#[derive(clap::Args)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:\n  \
wip robot examples/lab/robot-geometry.json -o examples/lab/robot.json\n  \
wip robot --wheel-shape disc --wheel-radius 0.08 --wheel-mass 0.5 --half-track 0.15 \\\n      \
--body-shape box --body-mass 4 --com-height 0.25 --body-depth 0.12 --body-width 0.26 --body-height 0.5\n\n\
The geometry (JSON): {\"wheels\": {\"shape\": \"disc\" | \"ring\", \"radius\", \"mass\", \"width\"?, \"inner_radius\"? (ring)},\n  \
\"half_track\", \"body\": {\"shape\": \"box\" | \"cylinder\", \"mass\", \"com_height\", \"depth\", \"width\", \"height\" (box) | \"radius\", \"height\" (cylinder)},\n  \
\"g\"? (9.81)}, SI units; each flag sets one field, over the file's.\n\
Inertias are those of uniform solids about their centres (docs/MODEL.md's axes): disc IWyy = m r²/2,\n\
IWzz = m (3r² + w²)/12; ring IWyy = m (r² + ri²)/2; box IBxx = m (w² + h²)/12, IByy = m (d² + h²)/12,\n\
IBzz = m (d² + w²)/12; cylinder IBzz = m r²/2, IBxx = IByy = m (3r² + h²)/12.\n\
Without -o the parameters go to the standard output. Exit codes: 0 written, 2 bad input."
)]
pub struct Args {
    /// The robot's shapes (JSON; see below). Optional when the flags give every field.
    geometry: Option<PathBuf>,
    /// Where to write the parameters (JSON, MODEL.md's names). Default: the standard output.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// `wheels.shape`: disc or ring.
    #[arg(long)]
    wheel_shape: Option<String>,
    /// `wheels.radius` (m): the wheel radius rw.
    #[arg(long)]
    wheel_radius: Option<f64>,
    /// `wheels.mass` (kg): one wheel.
    #[arg(long)]
    wheel_mass: Option<f64>,
    /// `wheels.width` (m, along the axle).
    #[arg(long)]
    wheel_width: Option<f64>,
    /// `wheels.inner_radius` (m, a ring's).
    #[arg(long)]
    wheel_inner_radius: Option<f64>,
    /// `half_track` (m): half the distance between the wheels, dw.
    #[arg(long)]
    half_track: Option<f64>,
    /// `body.shape`: box or cylinder.
    #[arg(long)]
    body_shape: Option<String>,
    /// `body.mass` (kg).
    #[arg(long)]
    body_mass: Option<f64>,
    /// `body.com_height` (m): axle to the body's centre of mass, b.
    #[arg(long)]
    com_height: Option<f64>,
    /// `body.depth` (m, forward; a box's).
    #[arg(long)]
    body_depth: Option<f64>,
    /// `body.width` (m, along the axle; a box's).
    #[arg(long)]
    body_width: Option<f64>,
    /// `body.height` (m, up).
    #[arg(long)]
    body_height: Option<f64>,
    /// `body.radius` (m; a cylinder's).
    #[arg(long)]
    body_radius: Option<f64>,
    /// `g` (m/s²).
    #[arg(long)]
    g: Option<f64>,
}

impl Args {
    /// `(field path, flag, value)` of every flag given.
    fn settings(&self) -> Vec<(&'static str, &'static str, Value)> {
        let n = |v: Option<f64>| v.map(Value::from);
        let s = |v: &Option<String>| v.clone().map(Value::from);
        [
            ("wheels.shape", "--wheel-shape", s(&self.wheel_shape)),
            ("wheels.radius", "--wheel-radius", n(self.wheel_radius)),
            ("wheels.mass", "--wheel-mass", n(self.wheel_mass)),
            ("wheels.width", "--wheel-width", n(self.wheel_width)),
            (
                "wheels.inner_radius",
                "--wheel-inner-radius",
                n(self.wheel_inner_radius),
            ),
            ("half_track", "--half-track", n(self.half_track)),
            ("body.shape", "--body-shape", s(&self.body_shape)),
            ("body.mass", "--body-mass", n(self.body_mass)),
            ("body.com_height", "--com-height", n(self.com_height)),
            ("body.depth", "--body-depth", n(self.body_depth)),
            ("body.width", "--body-width", n(self.body_width)),
            ("body.height", "--body-height", n(self.body_height)),
            ("body.radius", "--body-radius", n(self.body_radius)),
            ("g", "--g", n(self.g)),
        ]
        .into_iter()
        .filter_map(|(field, flag, v)| v.map(|v| (field, flag, v)))
        .collect()
    }
}

/// Set `path` (`a.b`) in a JSON object, making the objects on the way.
fn set(root: &mut Map<String, Value>, path: &str, value: Value) {
    match path.split_once('.') {
        None => {
            root.insert(path.into(), value);
        }
        Some((head, rest)) => {
            let child = root
                .entry(head)
                .or_insert_with(|| Value::Object(Map::new()));
            if !child.is_object() {
                *child = Value::Object(Map::new());
            }
            if let Value::Object(m) = child {
                set(m, rest, value);
            }
        }
    }
}

/// The geometry of the file and the flags, and the name of its source in messages.
fn read_geometry(args: &Args) -> anyhow::Result<RobotGeometry> {
    let (mut root, origin, text) = match &args.geometry {
        Some(path) => {
            let text = wip_format::read_text(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let value: Value = serde_json::from_str(&text).map_err(|e| {
                anyhow::anyhow!(
                    "{}: line {}, column {}: not valid JSON: {e}",
                    path.display(),
                    e.line(),
                    e.column()
                )
            })?;
            let Value::Object(map) = value else {
                anyhow::bail!(
                    "{}: expected a JSON object (wheels, half_track, body, g)",
                    path.display()
                );
            };
            (map, path.display().to_string(), Some(text))
        }
        None => (Map::new(), "the flags".to_string(), None),
    };
    let settings = args.settings();
    for (field, _, value) in &settings {
        set(&mut root, field, value.clone());
    }
    // Where a field's value came from: a flag, or the file at a line and column.
    let place = |field: &str| -> String {
        if let Some((_, flag, _)) = settings.iter().find(|(f, _, _)| field.starts_with(f)) {
            return flag.to_string();
        }
        match &text {
            Some(t) => {
                let (l, c) = wip_format::locate(t, field);
                format!("{origin}: line {l}, column {c}")
            }
            None => origin.clone(),
        }
    };
    let geometry: RobotGeometry = serde_path_to_error::deserialize(Value::Object(root))
        .map_err(|e| {
            let field = e.path().to_string();
            let field = if field == "." { String::new() } else { field };
            anyhow::anyhow!(
                "{}: field `{field}`: {} (give it in the file or with its flag; `wip robot --help`)",
                place(&field),
                e.into_inner()
            )
        })?;
    geometry
        .params()
        .map_err(|e| anyhow::anyhow!("{}: {e}", place(e.field)))?;
    Ok(geometry)
}

/// Run `wip robot`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if let Some(out) = &args.output {
        let inputs: Vec<(&str, &std::path::Path)> = args
            .geometry
            .iter()
            .map(|g| ("the geometry", g.as_path()))
            .collect();
        check_outputs(&inputs, &[("-o", out)])?;
    }
    let geometry = read_geometry(&args)?;
    let params: Params = geometry.params()?;
    let mut json = serde_json::to_string_pretty(&params)?;
    json.push('\n');
    match &args.output {
        None => crate::io::out!("{json}")?,
        Some(out) => {
            crate::io::write_one(out, json.as_bytes(), false)?;
            for (name, value) in params.fields() {
                outln!("  {name:>4} = {value}")?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
