//! What the report reads: the plan JSON (`wip-plan/1`) and the track-result
//! JSON (`wip-track/1`) of `docs/CONTRACTS.md`.
//!
//! The loaders are tolerant (unknown fields are ignored, optional fields may be
//! absent, a `null` scalar reads as NaN since serde_json writes NaN as `null`)
//! but strict where the report depends on the data: a missing or malformed
//! required field is an error that names the field (and the row and column
//! for tables), and the lengths of `t`, `states` and `controls` must agree.

use crate::ReportError;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Number of state components `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]`.
pub const NX: usize = 9;
/// Number of control components `[τ1, τ2]`.
pub const NU: usize = 2;

/// Robot parameters as far as the report uses them. `rw`, `dw` and `b` are
/// needed to draw the robot; the rest only for the energy, which is left out
/// of the report when any of them is missing.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanParams {
    /// Wheel radius (m).
    pub rw: f64,
    /// Half the distance between the wheels (m).
    pub dw: f64,
    /// Axle to body centre of mass (m).
    pub b: f64,
    /// Mass of one wheel (kg).
    pub mw: Option<f64>,
    /// Body mass (kg).
    pub mb: Option<f64>,
    /// Gravity (m/s²).
    pub g: Option<f64>,
    /// Wheel spin inertia `IWyy` (kg m²).
    pub i_wyy: Option<f64>,
    /// Wheel yaw inertia `IWzz` (kg m²).
    pub i_wzz: Option<f64>,
    /// Body inertia `IBxx` (kg m²).
    pub i_bxx: Option<f64>,
    /// Body inertia `IByy` (kg m²).
    pub i_byy: Option<f64>,
    /// Body inertia `IBzz` (kg m²).
    pub i_bzz: Option<f64>,
}

/// The plan's variable bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Torque bound `|τ| ≤ tau_max` (N m).
    pub tau_max: f64,
    /// Rate bound `|vα|, |vφ1|, |vφ2| ≤ v_max` (rad/s).
    pub v_max: f64,
    /// Tilt bound `|α| ≤ alpha_max` (rad).
    pub alpha_max: f64,
}

/// A waypoint of the plan (start and goal included as first and last).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Node index, when given.
    pub node: Option<usize>,
    /// Time (s).
    pub t: f64,
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Heading θ (rad).
    pub theta: f64,
}

/// A plan as written by `wip plan` (format `wip-plan/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanData {
    /// IPOPT's status in words (`"solved"` on success).
    pub status: String,
    /// Whether the solver converged, when given.
    pub converged: Option<bool>,
    /// Plain-language diagnosis when not solved.
    pub message: Option<String>,
    /// Objective value `Σ h/2 |τ|²`.
    pub objective: f64,
    /// IPOPT iterations.
    pub iterations: u64,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    /// Time spent in the model's function evaluations (s).
    pub function_seconds: f64,
    /// The dynamics formulation (`"explicit"` or `"implicit"`).
    pub model: String,
    /// Hessian mode, when given (`"exact"`, `"lbfgs"`).
    pub hessian: Option<String>,
    /// Initial-guess mode, when given.
    pub init: Option<String>,
    /// Time step (s).
    pub h: f64,
    /// Robot parameters.
    pub params: PlanParams,
    /// Variable bounds.
    pub bounds: Bounds,
    /// Node times (N+1).
    pub t: Vec<f64>,
    /// Node states (N+1 rows of 9).
    pub states: Vec<[f64; NX]>,
    /// Controls (N rows of 2).
    pub controls: Vec<[f64; NU]>,
    /// Waypoints, start and goal included.
    pub waypoints: Vec<Waypoint>,
    /// Largest dynamics constraint violation at the solution.
    pub max_dynamics_residual: f64,
    /// Largest bound violation, when given.
    pub max_bound_violation: Option<f64>,
    /// Software versions (`wip`, `ipopt`, ...), as text.
    pub versions: BTreeMap<String, String>,
    /// IPOPT's iterate history, when the plan has one.
    pub history: Option<PlanHistory>,
}

/// IPOPT's iterate history (columns of equal length).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanHistory {
    /// Iteration numbers.
    pub iter: Vec<f64>,
    /// Primal infeasibility per iteration.
    pub inf_pr: Vec<f64>,
    /// Dual infeasibility per iteration.
    pub inf_du: Vec<f64>,
    /// Barrier parameter per iteration.
    pub mu: Vec<f64>,
}

/// Closed-loop metrics of a tracked run (every field optional).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackMetrics {
    /// Largest position error (m).
    pub max_position_error: Option<f64>,
    /// Position error at the end (m).
    pub final_position_error: Option<f64>,
    /// Heading error at the end (rad).
    pub final_heading_error: Option<f64>,
    /// Largest |α| (rad).
    pub max_abs_alpha: Option<f64>,
    /// Whether the robot fell.
    pub fell: Option<bool>,
    /// When it fell (s).
    pub fell_at: Option<f64>,
    /// Control effort `Σ h |τ|²` or as defined by the tracker.
    pub control_effort: Option<f64>,
}

/// A closed-loop run as written by `wip track` (format `wip-track/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackData {
    /// Controller name (e.g. `"tvlqr"`), when given.
    pub controller: Option<String>,
    /// Scenario name (e.g. `"push"`), when given.
    pub scenario: Option<String>,
    /// Random seed of the disturbances, when given.
    pub seed: Option<u64>,
    /// Control period (s), when given.
    pub h: Option<f64>,
    /// Plant times (M+1).
    pub t: Vec<f64>,
    /// Plant states (M+1 rows of 9).
    pub states: Vec<[f64; NX]>,
    /// Plan states at the same times, when given.
    pub reference: Option<Vec<[f64; NX]>>,
    /// Applied torques (M rows), possibly empty.
    pub controls: Vec<[f64; NU]>,
    /// Position error per time (m); computed from `reference` when absent.
    pub position_error: Vec<f64>,
    /// Heading error per time (rad); computed from `reference` when absent.
    pub heading_error: Vec<f64>,
    /// Summary metrics.
    pub metrics: TrackMetrics,
}

impl TrackData {
    /// A short name for legends: `"scenario (controller, seed N)"`, or `"tracked run"`.
    pub fn label(&self) -> String {
        let mut extra = Vec::new();
        if let Some(c) = &self.controller {
            extra.push(c.clone());
        }
        if let Some(s) = self.seed {
            extra.push(format!("seed {s}"));
        }
        let head = self
            .scenario
            .clone()
            .unwrap_or_else(|| "tracked run".into());
        if extra.is_empty() {
            head
        } else {
            format!("{head} ({})", extra.join(", "))
        }
    }
}

/// Field access on a JSON object with errors that name the field.
struct Fields<'a> {
    what: &'static str,
    obj: &'a Map<String, Value>,
    prefix: String,
}

impl<'a> Fields<'a> {
    fn top(what: &'static str, text: &str) -> Result<(Value, &'static str), ReportError> {
        let v: Value = serde_json::from_str(text).map_err(|e| ReportError::Json {
            what,
            message: e.to_string(),
        })?;
        if !v.is_object() {
            return Err(ReportError::Json {
                what,
                message: "the top level is not a JSON object".into(),
            });
        }
        Ok((v, what))
    }

    fn err(&self, field: &str, message: impl Into<String>) -> ReportError {
        ReportError::Field {
            what: self.what,
            field: format!("{}{field}", self.prefix),
            message: message.into(),
        }
    }

    fn get(&self, field: &str) -> Option<&'a Value> {
        self.obj.get(field)
    }

    fn req(&self, field: &str) -> Result<&'a Value, ReportError> {
        self.get(field)
            .ok_or_else(|| self.err(field, "missing (required)"))
    }

    fn object(&self, field: &str) -> Result<Fields<'a>, ReportError> {
        let v = self.req(field)?;
        let obj = v
            .as_object()
            .ok_or_else(|| self.err(field, format!("expected an object, found {}", kind(v))))?;
        Ok(Fields {
            what: self.what,
            obj,
            prefix: format!("{}{field}.", self.prefix),
        })
    }

    fn num_value(&self, field: &str, v: &Value) -> Result<f64, ReportError> {
        match v {
            Value::Number(n) => n
                .as_f64()
                .ok_or_else(|| self.err(field, "number out of range")),
            // serde_json writes NaN and infinities as null.
            Value::Null => Ok(f64::NAN),
            other => Err(self.err(field, format!("expected a number, found {}", kind(other)))),
        }
    }

    fn num(&self, field: &str) -> Result<f64, ReportError> {
        self.num_value(field, self.req(field)?)
    }

    fn opt_num(&self, field: &str) -> Result<Option<f64>, ReportError> {
        match self.get(field) {
            None => Ok(None),
            Some(v) => self.num_value(field, v).map(Some),
        }
    }

    fn uint_value(&self, field: &str, v: &Value) -> Result<u64, ReportError> {
        v.as_u64().ok_or_else(|| {
            self.err(
                field,
                format!("expected a non-negative integer, found {}", show(v)),
            )
        })
    }

    fn uint(&self, field: &str) -> Result<u64, ReportError> {
        self.uint_value(field, self.req(field)?)
    }

    fn opt_uint(&self, field: &str) -> Result<Option<u64>, ReportError> {
        match self.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => self.uint_value(field, v).map(Some),
        }
    }

    fn string_value(&self, field: &str, v: &Value) -> Result<String, ReportError> {
        v.as_str()
            .map(str::to_string)
            .ok_or_else(|| self.err(field, format!("expected a string, found {}", kind(v))))
    }

    fn string(&self, field: &str) -> Result<String, ReportError> {
        self.string_value(field, self.req(field)?)
    }

    fn opt_string(&self, field: &str) -> Result<Option<String>, ReportError> {
        match self.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => self.string_value(field, v).map(Some),
        }
    }

    fn opt_bool(&self, field: &str) -> Result<Option<bool>, ReportError> {
        match self.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(*b)),
            Some(v) => Err(self.err(field, format!("expected true or false, found {}", kind(v)))),
        }
    }

    fn array(&self, field: &str, v: &'a Value) -> Result<&'a Vec<Value>, ReportError> {
        v.as_array()
            .ok_or_else(|| self.err(field, format!("expected an array, found {}", kind(v))))
    }

    fn numbers_value(&self, field: &str, v: &'a Value) -> Result<Vec<f64>, ReportError> {
        self.array(field, v)?
            .iter()
            .enumerate()
            .map(|(i, x)| self.num_value(&format!("{field}[{i}]"), x))
            .collect()
    }

    fn numbers(&self, field: &str) -> Result<Vec<f64>, ReportError> {
        self.numbers_value(field, self.req(field)?)
    }

    fn opt_numbers(&self, field: &str) -> Result<Option<Vec<f64>>, ReportError> {
        match self.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => self.numbers_value(field, v).map(Some),
        }
    }

    /// A table of rows of exactly `N` finite numbers.
    fn rows_value<const N: usize>(
        &self,
        field: &str,
        v: &'a Value,
    ) -> Result<Vec<[f64; N]>, ReportError> {
        let rows = self.array(field, v)?;
        let mut out = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            let name = format!("{field}[{i}]");
            let cells = self.array(&name, row)?;
            if cells.len() != N {
                return Err(self.err(&name, format!("has {} numbers, expected {N}", cells.len())));
            }
            let mut r = [0.0; N];
            for (j, c) in cells.iter().enumerate() {
                let x = self.num_value(&format!("{name}[{j}]"), c)?;
                if !x.is_finite() {
                    return Err(self.err(
                        &format!("{name}[{j}]"),
                        "is null or not finite (the writer had a NaN?)",
                    ));
                }
                r[j] = x;
            }
            out.push(r);
        }
        Ok(out)
    }

    fn rows<const N: usize>(&self, field: &str) -> Result<Vec<[f64; N]>, ReportError> {
        self.rows_value(field, self.req(field)?)
    }

    fn check_format(&self, expected: &str) -> Result<(), ReportError> {
        match self.opt_string("format")? {
            Some(f) if f != expected => Err(self.err(
                "format",
                format!("is {f:?}, expected {expected:?} (is this the right file?)"),
            )),
            _ => Ok(()),
        }
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn show(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 40 {
        format!(
            "{}…",
            &s[..s.char_indices().nth(40).map_or(s.len(), |c| c.0)]
        )
    } else {
        s
    }
}

/// `t` must be finite and non-decreasing, with at least two entries.
fn check_times(f: &Fields, t: &[f64]) -> Result<(), ReportError> {
    if t.len() < 2 {
        return Err(f.err("t", format!("has {} entries, need at least 2", t.len())));
    }
    for (i, w) in t.windows(2).enumerate() {
        if !(w[0].is_finite() && w[1].is_finite()) || w[1] < w[0] {
            return Err(f.err(
                &format!("t[{}]", i + 1),
                format!(
                    "times must be finite and non-decreasing ({} then {})",
                    w[0], w[1]
                ),
            ));
        }
    }
    Ok(())
}

impl PlanData {
    /// Read a plan from the text of a `wip-plan/1` JSON file.
    pub fn from_json_str(text: &str) -> Result<PlanData, ReportError> {
        let (v, what) = Fields::top("plan", text)?;
        let f = Fields {
            what,
            obj: v.as_object().expect("checked by Fields::top"),
            prefix: String::new(),
        };
        f.check_format("wip-plan/1")?;
        let p = f.object("params")?;
        let params = PlanParams {
            rw: p.num("rw")?,
            dw: p.num("dw")?,
            b: p.num("b")?,
            mw: p.opt_num("mw")?,
            mb: p.opt_num("mb")?,
            g: p.opt_num("g")?,
            i_wyy: p.opt_num("IWyy")?,
            i_wzz: p.opt_num("IWzz")?,
            i_bxx: p.opt_num("IBxx")?,
            i_byy: p.opt_num("IByy")?,
            i_bzz: p.opt_num("IBzz")?,
        };
        for (name, x) in [("rw", params.rw), ("dw", params.dw), ("b", params.b)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(p.err(name, format!("must be a positive length, found {x}")));
            }
        }
        let bo = f.object("bounds")?;
        let bounds = Bounds {
            tau_max: bo.num("tau_max")?,
            v_max: bo.num("v_max")?,
            alpha_max: bo.num("alpha_max")?,
        };
        let wps = f.array("waypoints", f.req("waypoints")?)?;
        let mut waypoints = Vec::with_capacity(wps.len());
        for (i, w) in wps.iter().enumerate() {
            let name = format!("waypoints[{i}]");
            let obj = w
                .as_object()
                .ok_or_else(|| f.err(&name, format!("expected an object, found {}", kind(w))))?;
            let wf = Fields {
                what,
                obj,
                prefix: format!("{name}."),
            };
            waypoints.push(Waypoint {
                node: wf.opt_uint("node")?.map(|n| n as usize),
                t: wf.num("t")?,
                x: wf.num("x")?,
                y: wf.num("y")?,
                theta: wf.num("theta")?,
            });
        }
        let versions_obj = f.object("versions")?;
        let versions = versions_obj
            .obj
            .iter()
            .map(|(k, v)| {
                let text = v.as_str().map_or_else(|| v.to_string(), str::to_string);
                (k.clone(), text)
            })
            .collect();
        let t = f.numbers("t")?;
        let states = f.rows::<NX>("states")?;
        let controls = f.rows::<NU>("controls")?;
        check_times(&f, &t)?;
        if states.len() != t.len() {
            return Err(f.err(
                "states",
                format!("has {} rows but `t` has {} entries", states.len(), t.len()),
            ));
        }
        if controls.len() + 1 != t.len() {
            return Err(f.err(
                "controls",
                format!(
                    "has {} rows, expected one fewer than the {} entries of `t`",
                    controls.len(),
                    t.len()
                ),
            ));
        }
        let history = match f.obj.get("history") {
            None | Some(Value::Null) => None,
            Some(_) => {
                let hf = f.object("history")?;
                let h = PlanHistory {
                    iter: hf.numbers("iter")?,
                    inf_pr: hf.numbers("inf_pr")?,
                    inf_du: hf.numbers("inf_du")?,
                    mu: hf.numbers("mu")?,
                };
                let n = h.iter.len();
                if h.inf_pr.len() != n || h.inf_du.len() != n || h.mu.len() != n {
                    return Err(f.err(
                        "history",
                        format!("columns differ in length (iter has {n})"),
                    ));
                }
                Some(h)
            }
        };
        Ok(PlanData {
            history,
            status: f.string("status")?,
            converged: f.opt_bool("converged")?,
            message: f.opt_string("message")?,
            objective: f.num("objective")?,
            iterations: f.uint("iterations")?,
            solve_seconds: f.num("solve_seconds")?,
            function_seconds: f.num("function_seconds")?,
            model: f.string("model")?,
            hessian: f.opt_string("hessian")?,
            init: f.opt_string("init")?,
            h: f.num("h")?,
            params,
            bounds,
            t,
            states,
            controls,
            waypoints,
            max_dynamics_residual: f.num("max_dynamics_residual")?,
            max_bound_violation: f.opt_num("max_bound_violation")?,
            versions,
        })
    }
}

impl TrackData {
    /// Read a closed-loop run from the text of a `wip-track/1` JSON file.
    pub fn from_json_str(text: &str) -> Result<TrackData, ReportError> {
        let (v, what) = Fields::top("track result", text)?;
        let f = Fields {
            what,
            obj: v.as_object().expect("checked by Fields::top"),
            prefix: String::new(),
        };
        f.check_format("wip-track/1")?;
        let t = f.numbers("t")?;
        let states = f.rows::<NX>("states")?;
        check_times(&f, &t)?;
        if states.len() != t.len() {
            return Err(f.err(
                "states",
                format!("has {} rows but `t` has {} entries", states.len(), t.len()),
            ));
        }
        let reference = match f.get("reference") {
            None | Some(Value::Null) => None,
            Some(v) => Some(f.rows_value::<NX>("reference", v)?),
        };
        if let Some(r) = &reference {
            if r.len() != t.len() {
                return Err(f.err(
                    "reference",
                    format!("has {} rows but `t` has {} entries", r.len(), t.len()),
                ));
            }
        }
        let controls = match f.get("controls") {
            None | Some(Value::Null) => Vec::new(),
            Some(v) => f.rows_value::<NU>("controls", v)?,
        };
        let position_error = match (f.opt_numbers("position_error")?, &reference) {
            (Some(e), _) => e,
            (None, Some(r)) => states
                .iter()
                .zip(r)
                .map(|(s, q)| (s[0] - q[0]).hypot(s[1] - q[1]))
                .collect(),
            (None, None) => Vec::new(),
        };
        let heading_error = match (f.opt_numbers("heading_error")?, &reference) {
            (Some(e), _) => e,
            (None, Some(r)) => states.iter().zip(r).map(|(s, q)| s[2] - q[2]).collect(),
            (None, None) => Vec::new(),
        };
        for (name, e) in [
            ("position_error", &position_error),
            ("heading_error", &heading_error),
        ] {
            if !e.is_empty() && e.len() != t.len() {
                return Err(f.err(
                    name,
                    format!("has {} entries but `t` has {}", e.len(), t.len()),
                ));
            }
        }
        let metrics = match f.get("metrics") {
            None | Some(Value::Null) => TrackMetrics::default(),
            Some(_) => {
                let m = f.object("metrics")?;
                TrackMetrics {
                    max_position_error: m.opt_num("max_position_error")?,
                    final_position_error: m.opt_num("final_position_error")?,
                    final_heading_error: m.opt_num("final_heading_error")?,
                    max_abs_alpha: m.opt_num("max_abs_alpha")?,
                    fell: m.opt_bool("fell")?,
                    fell_at: match m.get("fell_at") {
                        None | Some(Value::Null) => None,
                        Some(v) => Some(m.num_value("fell_at", v)?),
                    },
                    control_effort: m.opt_num("control_effort")?,
                }
            }
        };
        Ok(TrackData {
            controller: f.opt_string("controller")?,
            scenario: f.opt_string("scenario")?,
            seed: f.opt_uint("seed")?,
            h: f.opt_num("h")?,
            t,
            states,
            reference,
            controls,
            position_error,
            heading_error,
            metrics,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn plan_json() -> Value {
        json!({
            "format": "wip-plan/1", "status": "solved", "objective": 0.5, "iterations": 7,
            "solve_seconds": 0.1, "function_seconds": 0.01, "model": "implicit", "h": 0.5,
            "params": { "rw": 0.03, "dw": 0.05, "b": 0.05, "mb": 0.3, "unknown": 1 },
            "bounds": { "tau_max": 0.1, "v_max": 50, "alpha_max": 0.5 },
            "t": [0.0, 0.5, 1.0],
            "states": [[0, 0, 0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0, 0, 0], [2, 0, 0, 0, 0, 0, 0, 0, 0]],
            "controls": [[0.0, 0.0], [0.01, -0.01]],
            "waypoints": [{ "node": 0, "t": 0.0, "x": 0.0, "y": 0.0, "theta": 0.0 }],
            "max_dynamics_residual": null, "versions": { "wip": "0.1.0", "ipopt": 3 },
            "extra": { "ignored": true }
        })
    }

    fn plan_err(edit: impl FnOnce(&mut Value)) -> String {
        let mut v = plan_json();
        edit(&mut v);
        PlanData::from_json_str(&v.to_string())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_valid_plan_loads_tolerantly() {
        let p = PlanData::from_json_str(&plan_json().to_string()).unwrap();
        assert_eq!(p.states.len(), 3);
        assert_eq!(p.controls[1], [0.01, -0.01]);
        assert!(p.max_dynamics_residual.is_nan(), "null reads as NaN");
        assert_eq!(p.params.mb, Some(0.3));
        assert_eq!(p.params.mw, None);
        assert_eq!(p.versions["ipopt"], "3");
        assert_eq!(p.waypoints[0].node, Some(0));
    }

    #[test]
    fn errors_name_the_field() {
        let cases: Vec<(String, &str)> = vec![
            (
                plan_err(|v| drop(v.as_object_mut().unwrap().remove("t"))),
                "field `t` missing",
            ),
            (
                plan_err(|v| v["params"]["rw"] = json!("big")),
                "field `params.rw` expected a number",
            ),
            (
                plan_err(|v| v["bounds"] = json!(3)),
                "field `bounds` expected an object",
            ),
            (
                plan_err(|v| v["states"][1] = json!([1, 2])),
                "field `states[1]` has 2 numbers, expected 9",
            ),
            (
                plan_err(|v| v["states"][2][4] = Value::Null),
                "field `states[2][4]` is null",
            ),
            (
                plan_err(|v| v["controls"] = json!([[0, 0]])),
                "field `controls` has 1 rows",
            ),
            (
                plan_err(|v| v["t"] = json!([0.0, 1.0, 0.5])),
                "field `t[2]` times must be",
            ),
            (
                plan_err(|v| v["waypoints"][0]["theta"] = json!(true)),
                "field `waypoints[0].theta`",
            ),
            (
                plan_err(|v| v["format"] = json!("wip-track/1")),
                "field `format` is \"wip-track/1\"",
            ),
            (
                plan_err(|v| v["iterations"] = json!(-3)),
                "field `iterations` expected a non-negative integer",
            ),
            (
                plan_err(|v| v["params"]["dw"] = json!(0.0)),
                "field `params.dw` must be a positive length",
            ),
        ];
        for (msg, want) in cases {
            assert!(msg.starts_with("plan: "), "{msg}");
            assert!(msg.contains(want), "{msg:?} should contain {want:?}");
        }
        let e = PlanData::from_json_str("{\"t\": [1,")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not valid JSON") && e.contains("line 1"), "{e}");
    }

    #[test]
    fn track_errors_are_computed_from_the_reference_when_absent() {
        let v = json!({
            "format": "wip-track/1", "scenario": "push", "controller": "tvlqr", "seed": 4,
            "t": [0.0, 1.0],
            "states": [[3, 4, 0.5, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0, 0, 0]],
            "reference": [[0, 0, 0.25, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0, 0, 0]],
            "metrics": { "fell": true, "fell_at": 0.5 }
        });
        let t = TrackData::from_json_str(&v.to_string()).unwrap();
        assert_eq!(t.position_error, vec![5.0, 0.0]);
        assert_eq!(t.heading_error, vec![0.25, 0.0]);
        assert_eq!(t.metrics.fell_at, Some(0.5));
        assert!(t.controls.is_empty());
        assert_eq!(t.label(), "push (tvlqr, seed 4)");
        let mut bad = v.clone();
        bad["reference"] = json!([[0, 0, 0, 0, 0, 0, 0, 0, 0]]);
        let e = TrackData::from_json_str(&bad.to_string())
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("track result: field `reference` has 1 rows"),
            "{e}"
        );
        let mut bad = v;
        bad["position_error"] = json!([0.0]);
        let e = TrackData::from_json_str(&bad.to_string())
            .unwrap_err()
            .to_string();
        assert!(e.contains("field `position_error` has 1 entries"), "{e}");
    }
}
