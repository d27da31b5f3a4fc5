//! A job's inputs: its spec with the job's overrides, the plan it tracks,
//! its scenario with the job's scenario overrides, and the list of every
//! file it reads (for the fingerprint and for `merge`'s output checks).

use crate::error::InputError;
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use wip_plan::Spec;
use wip_track::{Reference, Scenario};

/// The spec fields whose text value names a file holding the field's object
/// (`"params": "robot.json"`): an override object is merged onto that file's
/// object, not onto the name.
pub const FILE_FIELDS: &[&str] = &["params"];

/// `over` merged into `into`: objects key by key, anything else replaced.
pub fn merge_json(into: &mut Value, over: &Value) {
    match (into, over) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in b {
                merge_json(a.entry(k.clone()).or_insert(Value::Null), v);
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// A JSON object read from a file by the one JSON reader.
pub fn read_object(path: &Path) -> Result<Value, InputError> {
    let text = wip_format::read_text(path).map_err(|source| InputError::Read {
        what: "file",
        path: path.to_path_buf(),
        source,
    })?;
    let value = wip_format::json::parse_value(&text, &path.display().to_string())?;
    if !value.is_object() {
        return Err(InputError::Spec {
            message: format!("{}: expected a JSON object", path.display()),
        });
    }
    Ok(value)
}

/// A spec file's JSON with `overrides` merged: objects key by key, onto the
/// file a [`FILE_FIELDS`] field names when its override is an object. Also
/// the files this read (the spec, such a file).
pub fn merged_spec(
    path: &Path,
    overrides: &Map<String, Value>,
) -> Result<(Value, Vec<PathBuf>), InputError> {
    merged_spec_with(path, overrides, &mut read_object)
}

/// [`merged_spec`] with the files read by `read` (a cache).
pub fn merged_spec_with(
    path: &Path,
    overrides: &Map<String, Value>,
    read: &mut dyn FnMut(&Path) -> Result<Value, InputError>,
) -> Result<(Value, Vec<PathBuf>), InputError> {
    let mut value = read(path)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut files = vec![path.to_path_buf()];
    for (k, o) in overrides {
        let slot = &mut value[k.as_str()];
        if let (true, Value::String(name), Value::Object(_)) =
            (FILE_FIELDS.contains(&k.as_str()), &*slot, o)
        {
            let file = dir.join(name);
            *slot = read(&file)?;
            files.push(file);
        }
        merge_json(slot, o);
    }
    Ok((value, files))
}

/// The files a spec's JSON names (its `params` file, its warm-start plan),
/// resolved against the spec's folder `dir`.
pub fn named_files(spec: &Value, dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for field in FILE_FIELDS {
        if let Some(name) = spec[*field].as_str() {
            files.push(dir.join(name));
        }
    }
    if let Some(plan) = spec["init"]["plan"].as_str() {
        files.push(dir.join(plan));
    }
    files
}

/// A spec with a job's overrides and its linear solver chosen by the
/// planner's rule (`linear_solver`, the command line's, first).
pub fn load_spec(
    path: &Path,
    overrides: Option<&Map<String, Value>>,
    linear_solver: Option<wip_plan::LinearSolverKind>,
) -> Result<Spec, InputError> {
    let mut spec = match overrides {
        None => Spec::from_file(path).map_err(|e| InputError::Spec {
            message: e.to_string(),
        })?,
        Some(o) => {
            let (value, _) = merged_spec(path, o)?;
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let merged = serde_json::to_string_pretty(&value).unwrap_or_default();
            Spec::from_json_str(&merged, &base).map_err(|e| InputError::Spec {
                message: format!(
                    "{} with the job's overrides (lines of the merged spec): {e}",
                    path.display()
                ),
            })?
        }
    };
    // The planner's one rule: the command line's solver wins over the spec's.
    wip_plan::choose_linear_solver(&mut spec, linear_solver);
    Ok(spec)
}

/// A plan read and checked: the reference and the planner's torque bound.
#[derive(Debug, Clone)]
pub struct LoadedPlan {
    /// The reference to track.
    pub reference: Reference,
    /// The plan's torque bound (the scenario's default `tau_max`).
    pub tau_max: f64,
    /// Whether the solve converged.
    pub converged: bool,
}

impl LoadedPlan {
    /// The loaded form of a plan in memory.
    pub fn of<S>(plan: &wip_format::Plan<S>) -> Result<LoadedPlan, wip_track::TrackError> {
        Ok(LoadedPlan {
            reference: Reference::from_plan(plan)?,
            tau_max: plan.bounds.tau_max,
            converged: plan.converged,
        })
    }
}

/// Read a plan through the one plan reader (`wip_format`), then the reference from it.
pub fn load_plan(path: &Path) -> Result<LoadedPlan, InputError> {
    let plan = wip_format::read_plan(path)?;
    LoadedPlan::of(&plan).map_err(|source| InputError::Track {
        path: path.to_path_buf(),
        source: Box::new(source),
    })
}

/// Read a scenario (with `overrides` merged, objects key by key), named
/// after its file when it has no `name`, its `tau_max` the plan's by
/// default, and checked against the plan.
pub fn load_scenario(
    path: &Path,
    overrides: Option<&Map<String, Value>>,
    plan: &LoadedPlan,
) -> Result<Scenario, InputError> {
    let text = wip_format::read_text(path).map_err(|source| InputError::Read {
        what: "scenario",
        path: path.to_path_buf(),
        source,
    })?;
    let track_error = |source| InputError::Track {
        path: path.to_path_buf(),
        source: Box::new(source),
    };
    let mut sc = match overrides {
        None => Scenario::from_json_str(&text).map_err(track_error)?,
        Some(o) => {
            let mut value = wip_format::json::parse_value(&text, &path.display().to_string())?;
            for (k, v) in o {
                merge_json(&mut value[k.as_str()], v);
            }
            Scenario::from_json_str(&value.to_string()).map_err(track_error)?
        }
    };
    if sc.run.name.is_none() {
        sc.run.name = Some(
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into()),
        );
    }
    if sc.plant.tau_max.is_none() {
        sc.plant.tau_max = Some(plan.tau_max);
    }
    sc.check_against(plan.reference.duration())
        .map_err(|source| InputError::Mismatch {
            path: path.to_path_buf(),
            source: Box::new(source),
        })?;
    // Before any run: a plan too long for the scenario's substeps.
    wip_track::plant_steps(&plan.reference, &sc).map_err(track_error)?;
    Ok(sc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_merge_objects_and_replace_the_rest() {
        let mut v = serde_json::json!({"h": 0.05, "bounds": {"tau_max": 0.1, "v_max": 50}, "waypoints": [1, 2]});
        let o = serde_json::json!({"h": 0.04, "bounds": {"tau_max": 0.2}, "waypoints": [3]});
        for (k, x) in o.as_object().unwrap() {
            merge_json(&mut v[k.as_str()], x);
        }
        assert_eq!(
            v,
            serde_json::json!({"h": 0.04, "bounds": {"tau_max": 0.2, "v_max": 50}, "waypoints": [3]})
        );
    }

    #[test]
    fn a_params_override_merges_onto_the_spec_s_params_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("robot.json"), r#"{"rw": 0.08, "mb": 4.0}"#).unwrap();
        let spec = dir.path().join("lab.json");
        std::fs::write(&spec, r#"{"params": "robot.json", "h": 0.1}"#).unwrap();
        let o = serde_json::json!({"params": {"mb": 4.5}});
        let (v, files) = merged_spec(&spec, o.as_object().unwrap()).unwrap();
        // An independent route: the file's object, edited by hand.
        assert_eq!(v["params"], serde_json::json!({"rw": 0.08, "mb": 4.5}));
        assert_eq!(files, vec![spec.clone(), dir.path().join("robot.json")]);
        // A text override still replaces the name.
        let o = serde_json::json!({"params": "other.json"});
        let (v, _) = merged_spec(&spec, o.as_object().unwrap()).unwrap();
        assert_eq!(v["params"], "other.json");
        assert_eq!(
            named_files(&v, dir.path()),
            vec![dir.path().join("other.json")]
        );
    }
}
