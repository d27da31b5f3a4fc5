//! `wip batch --sweep`: grids of jobs expanded into a manifest. Every
//! expanded job is checked as a manifest line is (a sweep never writes a
//! manifest the batch would refuse), and its paths are resolved as the file
//! system resolves them (symbolic links included), then written relative
//! to the manifest's folder.

use crate::error::BatchError;
use crate::manifest::validate_job;
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use wip_format::batch::{
    check_output_name, ManifestJob, Sweep, SweepEntry, OVERRIDE_FIELDS, SCENARIO_OVERRIDE_FIELDS,
};

/// The most jobs a sweep may expand into: a manifest of a million job lines
/// is a few hundred megabytes.
pub const MAX_SWEEP_JOBS: usize = 1_000_000;

/// One axis of a grid: its name (`spec`, `overrides.h`, `scenario_overrides.pushes`) and its alternatives.
struct Axis {
    name: String,
    values: Vec<Value>,
}

/// One entry's grid.
struct Grid {
    kind: &'static str,
    template: String,
    axes: Vec<Axis>,
}

/// A sweep expanded: the manifest's text and its number of jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct Expanded {
    /// JSON lines, one job a line.
    pub text: String,
    /// Jobs.
    pub jobs: usize,
}

/// The error of `jobs[e].FIELD`.
fn err(path: &Path, e: usize, field: &str, message: impl Into<String>) -> BatchError {
    BatchError::Sweep {
        path: path.to_path_buf(),
        field: format!("jobs[{e}].{field}"),
        at: None,
        message: message.into(),
    }
}

/// `path` absolute, its existing part resolved by the file system (links
/// included), the rest appended as written.
fn resolve(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut head = absolute.clone();
    loop {
        if let Ok(c) = std::fs::canonicalize(&head) {
            return rest
                .iter()
                .rev()
                .fold(c, |p, part: &std::ffi::OsString| p.join(part));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent.to_path_buf();
            }
            _ => return absolute,
        }
    }
}

/// `path` relative to the folder `base` (both resolved and absolute).
fn relative(path: &Path, base: &Path) -> PathBuf {
    let pc: Vec<Component> = path.components().collect();
    let bc: Vec<Component> = base.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &pc[common..] {
        r.push(c);
    }
    r
}

/// An axis of files, as written (relative to the sweep's folder `from`);
/// [`resolve_files`] resolves them once the grid is known to be usable.
fn file_axis(from: &Path, name: &str, files: &[PathBuf]) -> Axis {
    Axis {
        name: name.into(),
        values: files
            .iter()
            .map(|f| Value::String(from.join(f).display().to_string()))
            .collect(),
    }
}

/// The file axes' paths resolved by the file system (links included): each
/// file must exist.
fn resolve_files(path: &Path, grids: &mut [Grid]) -> Result<(), BatchError> {
    for (e, g) in grids.iter_mut().enumerate() {
        for a in g
            .axes
            .iter_mut()
            .filter(|a| matches!(a.name.as_str(), "spec" | "plan" | "scenario"))
        {
            for (k, v) in a.values.iter_mut().enumerate() {
                let full = PathBuf::from(v.as_str().unwrap_or_default());
                let real = std::fs::canonicalize(&full).map_err(|x| {
                    err(
                        path,
                        e,
                        &format!("{}[{k}]", a.name),
                        format!("{}: {x}", full.display()),
                    )
                })?;
                *v = Value::String(real.display().to_string());
            }
        }
    }
    Ok(())
}

/// The axes of an override map (`overrides` or `scenario_overrides`).
fn override_axes(
    path: &Path,
    e: usize,
    name: &str,
    known: &[&str],
    overrides: &Map<String, Value>,
) -> Result<Vec<Axis>, BatchError> {
    overrides
        .iter()
        .map(|(k, v)| {
            let field = format!("{name}.{k}");
            if !known.contains(&k.as_str()) {
                return Err(err(path, e, &field, format!(
                    "is not a field that can be overridden (one of {})",
                    known.join(", ")
                )));
            }
            match v.as_array() {
                Some(a) if !a.is_empty() => Ok(Axis { name: field, values: a.clone() }),
                _ => Err(err(path, e, &field,
                    "must be a non-empty list of alternatives (e.g. [0.05, 0.04]; a list value is itself in a list: [[…]])")),
            }
        })
        .collect()
}

/// A list axis of plain values, when the list is not empty.
fn list_axis<T: serde::Serialize>(name: &str, values: &[T]) -> Option<Axis> {
    (!values.is_empty()).then(|| Axis {
        name: name.into(),
        values: values.iter().map(|v| serde_json::json!(v)).collect(),
    })
}

/// An entry's grid: its kind, template and axes in order.
fn grid(path: &Path, from: &Path, e: usize, entry: &SweepEntry) -> Result<Grid, BatchError> {
    match entry {
        SweepEntry::Plan(p) => {
            if p.spec.is_empty() {
                return Err(err(path, e, "spec", "must list at least one spec"));
            }
            let mut axes = vec![file_axis(from, "spec", &p.spec)];
            axes.extend(override_axes(
                path,
                e,
                "overrides",
                OVERRIDE_FIELDS,
                &p.overrides,
            )?);
            let template = p.output.clone().unwrap_or_else(|| "{spec}-{n}".into());
            Ok(Grid {
                kind: "plan",
                template,
                axes,
            })
        }
        SweepEntry::Track(t) => {
            let mut axes = match (t.plan.is_empty(), t.spec.is_empty()) {
                (false, true) if !t.overrides.is_empty() => {
                    return Err(err(path, e, "overrides", "applies to `spec`"))
                }
                (false, true) => vec![file_axis(from, "plan", &t.plan)],
                (true, false) => {
                    let mut a = vec![file_axis(from, "spec", &t.spec)];
                    a.extend(override_axes(
                        path,
                        e,
                        "overrides",
                        OVERRIDE_FIELDS,
                        &t.overrides,
                    )?);
                    a
                }
                _ => {
                    return Err(err(
                        path,
                        e,
                        "plan",
                        "give `plan` or `spec` (one of them), each a list",
                    ))
                }
            };
            if t.scenario.is_empty() {
                return Err(err(path, e, "scenario", "must list at least one scenario"));
            }
            axes.push(file_axis(from, "scenario", &t.scenario));
            axes.extend(override_axes(
                path,
                e,
                "scenario_overrides",
                SCENARIO_OVERRIDE_FIELDS,
                &t.scenario_overrides,
            )?);
            axes.extend(list_axis("controller", &t.controller));
            axes.extend(list_axis("seeds", &t.seeds));
            axes.extend(list_axis("seed", &t.seed));
            let template = t
                .output
                .clone()
                .unwrap_or_else(|| "{scenario}-{controller}-{n}".into());
            Ok(Grid {
                kind: "track",
                template,
                axes,
            })
        }
    }
}

/// The placeholder name of an axis: its field without the `overrides.` part.
fn placeholder(axis: &str) -> &str {
    axis.strip_prefix("overrides.")
        .or_else(|| axis.strip_prefix("scenario_overrides."))
        .unwrap_or(axis)
}

/// The placeholders of a template (`{n}`, `{params.mb}`).
fn placeholders(template: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        let Some(close) = rest[open..].find('}') else {
            break;
        };
        out.push(&rest[open + 1..open + close]);
        rest = &rest[open + close + 1..];
    }
    out
}

/// Every placeholder of a template names something of its grid (a dotted
/// one, `{params.mb}`, starts with an axis).
fn check_template(path: &Path, e: usize, g: &Grid) -> Result<(), BatchError> {
    let controller = (g.kind == "track").then_some("controller");
    let known: Vec<&str> = ["n", "i"]
        .into_iter()
        .chain(controller)
        .chain(g.axes.iter().map(|a| placeholder(&a.name)))
        .collect();
    for name in placeholders(&g.template) {
        let head = name.split('.').next().unwrap_or(name);
        if !known.contains(&head) || (head != name && matches!(head, "n" | "i")) {
            return Err(err(path, e, "output", format!(
                "the template {:?} has the placeholder {{{name}}}, which is none of this entry's: {}",
                g.template,
                known.iter().map(|k| format!("{{{k}}}")).collect::<Vec<_>>().join(", ")
            )));
        }
    }
    Ok(())
}

/// How many jobs the grids hold, counted without overflow.
fn count(path: &Path, grids: &[Grid]) -> Result<usize, BatchError> {
    let mut total = 0usize;
    for (e, g) in grids.iter().enumerate() {
        let n = g
            .axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .and_then(|n| n.checked_add(total))
            .filter(|&n| n <= MAX_SWEEP_JOBS);
        total = n.ok_or_else(|| {
            let product: f64 = g.axes.iter().map(|a| a.values.len() as f64).product();
            BatchError::TooManyJobs {
                path: path.to_path_buf(),
                max: MAX_SWEEP_JOBS,
                entry: e,
                count: if product < 1e15 {
                    format!("{product:.0}")
                } else {
                    format!("{product:.2e}")
                },
            }
        })?;
    }
    if total == 0 {
        return Err(BatchError::Sweep {
            path: path.to_path_buf(),
            field: "jobs".into(),
            at: None,
            message: "lists no jobs (a sweep is {\"jobs\": [ENTRY, …]}, docs/CONTRACTS.md)".into(),
        });
    }
    Ok(total)
}

/// A value as part of an output name: letters, digits, `-`, `_`, `.`; anything else `_`.
fn name_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The text a placeholder stands for: a file's stem, a text or a number as
/// it is, the value at a dotted path inside the alternative, else the
/// alternative's index.
fn placeholder_text(
    axis: &str,
    value: &Value,
    k: usize,
    rest: Option<&str>,
) -> Result<String, String> {
    let v = match rest {
        None => value,
        Some(path) => path
            .split('.')
            .try_fold(value, |v, key| v.get(key))
            .ok_or_else(|| {
                format!("{{{axis}.{path}}}: the alternative {value} has no field `{path}`")
            })?,
    };
    Ok(match v {
        Value::String(s) if rest.is_none() && matches!(axis, "spec" | "plan" | "scenario") => {
            Path::new(s)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }
        Value::String(s) => s.clone(),
        Value::Number(x) => x.to_string(),
        Value::Bool(b) => b.to_string(),
        _ if rest.is_some() => {
            return Err(format!(
                "{{{axis}.{}}} is {v}, not a number or a text",
                rest.unwrap_or("")
            ))
        }
        _ => k.to_string(),
    })
}

/// The output name of job `n` (`i` within its entry), whose alternatives are `pick`.
fn job_name(g: &Grid, pick: &[usize], n: usize, i: usize, width: usize) -> Result<String, String> {
    let mut name = g.template.clone();
    for p in placeholders(&g.template) {
        let (head, rest) = match p.split_once('.') {
            Some((h, r)) => (h, Some(r)),
            None => (p, None),
        };
        let text = match head {
            "n" => format!("{n:0width$}"),
            "i" => i.to_string(),
            _ => match g.axes.iter().position(|a| placeholder(&a.name) == head) {
                Some(a) => placeholder_text(head, &g.axes[a].values[pick[a]], pick[a], rest)?,
                // A track job without a controller axis is named after its scenario's.
                None => "scenario".into(),
            },
        };
        name = name.replacen(&format!("{{{p}}}"), &name_part(&text), 1);
    }
    Ok(name.trim_start_matches('.').to_string())
}

/// Job `i` of a grid as a manifest line's object (absolute paths).
fn job_value(g: &Grid, pick: &[usize], name: &str) -> Map<String, Value> {
    let mut line = Map::new();
    line.insert("output".into(), name.into());
    line.insert("kind".into(), g.kind.into());
    for (axis, &k) in g.axes.iter().zip(pick) {
        let v = axis.values[k].clone();
        match axis.name.split_once('.') {
            Some((group, field)) => {
                let slot = line
                    .entry(group.to_string())
                    .or_insert_with(|| Value::Object(Map::new()));
                slot[field] = v;
            }
            None => {
                line.insert(axis.name.clone(), v);
            }
        }
    }
    line
}

/// Rewrite the path fields of a line relative to `to`.
fn rebase(line: &mut Map<String, Value>, to: &Path) {
    for field in ["spec", "plan", "scenario"] {
        if let Some(Value::String(p)) = line.get(field) {
            let r = relative(Path::new(p), to).display().to_string();
            line.insert(field.into(), r.into());
        }
    }
}

/// Expand the sweep `path` into a manifest whose paths are relative to the
/// folder `manifest_dir` (the manifest's, or the current one).
pub fn expand(path: &Path, manifest_dir: &Path) -> Result<Expanded, BatchError> {
    let text = wip_format::read_text(path).map_err(|source| BatchError::Read {
        what: "sweep",
        path: path.to_path_buf(),
        source,
    })?;
    let sweep = Sweep::from_json_str(&text, &path.display().to_string())?;
    expand_grids(path, &sweep, manifest_dir).map_err(|e| match e {
        BatchError::Sweep {
            path,
            field,
            at: None,
            message,
        } => BatchError::Sweep {
            at: Some(wip_format::locate(&text, &field)),
            path,
            field,
            message,
        },
        e => e,
    })
}

/// The grids of a parsed sweep expanded into a manifest (see [`expand`]).
fn expand_grids(path: &Path, sweep: &Sweep, manifest_dir: &Path) -> Result<Expanded, BatchError> {
    let from = path.parent().unwrap_or(Path::new(""));
    let mut grids = sweep
        .jobs
        .iter()
        .enumerate()
        .map(|(e, entry)| grid(path, from, e, entry))
        .collect::<Result<Vec<_>, _>>()?;
    for (e, g) in grids.iter().enumerate() {
        check_template(path, e, g)?;
    }
    let total = count(path, &grids)?;
    resolve_files(path, &mut grids)?;
    let to = resolve(if manifest_dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        manifest_dir
    });
    let width = total.saturating_sub(1).to_string().len();
    let mut out = String::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut n = 0usize;
    for (e, g) in grids.iter().enumerate() {
        let size: usize = g.axes.iter().map(|a| a.values.len()).product();
        for i in 0..size {
            // The first axis varies slowest.
            let mut pick = vec![0; g.axes.len()];
            let mut rest = i;
            for (slot, a) in pick.iter_mut().zip(&g.axes).rev() {
                *slot = rest % a.values.len();
                rest /= a.values.len();
            }
            let name = job_name(g, &pick, n, i, width).map_err(|m| err(path, e, "output", m))?;
            check_output_name(&name)
                .map_err(|m| err(path, e, "output", format!("the name of job {n}: {m}")))?;
            if let Some(first) = names.insert(name.clone(), n) {
                return Err(err(path, e, "output", format!(
                    "jobs {first} and {n} are both named {name:?}: put a placeholder such as {{n}} in the template"
                )));
            }
            let mut line = job_value(g, &pick, &name);
            check_job(path, e, n, &line)?;
            rebase(&mut line, &to);
            out.push_str(&Value::Object(line).to_string());
            out.push('\n');
            n += 1;
        }
    }
    Ok(Expanded { text: out, jobs: n })
}

/// A job of the sweep checked as the batch checks a manifest line.
fn check_job(path: &Path, e: usize, n: usize, line: &Map<String, Value>) -> Result<(), BatchError> {
    let value = Value::Object(line.clone());
    let text = value.to_string();
    let job = ManifestJob::from_value(value, &text, "", "").map_err(|x| match x {
        wip_format::FormatError::Invalid { field, message, .. } => err(
            path,
            e,
            &field,
            format!("job {n} ({}): {message}", line["output"]),
        ),
        x => err(path, e, "", x.to_string()),
    })?;
    validate_job(&job, Path::new("")).map_err(|(field, message)| {
        err(
            path,
            e,
            &field,
            format!("job {n} ({}): {message}", line["output"]),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_between_resolved_folders() {
        assert_eq!(
            relative(Path::new("/a/b/c.json"), Path::new("/a/d")),
            PathBuf::from("../b/c.json")
        );
        assert_eq!(
            relative(Path::new("/a/b/c.json"), Path::new("/a/b")),
            PathBuf::from("c.json")
        );
    }

    #[test]
    fn a_grid_error_names_the_field_and_where_it_is() {
        let dir = tempfile::tempdir().unwrap();
        let spec = dir.path().join("s.json");
        std::fs::write(&spec, "{}").unwrap();
        let sweep = dir.path().join("sweep.json");
        let text = format!(
            "{{\"jobs\": [\n  {{\"kind\": \"plan\", \"spec\": [{:?}],\n   \"overrides\": {{\"params\": {{\"mb\": 0.3}}}}}}\n]}}\n",
            spec.display().to_string()
        );
        std::fs::write(&sweep, &text).unwrap();
        match expand(&sweep, dir.path()).unwrap_err() {
            BatchError::Sweep { field, at, .. } => {
                assert_eq!(field, "jobs[0].overrides.params");
                assert_eq!(at, Some((3, 28)), "{text}");
            }
            e => panic!("{e}"),
        }
    }

    #[test]
    fn a_path_through_a_link_is_resolved_as_the_file_system_does() {
        let dir = tempfile::tempdir().unwrap();
        let d = std::fs::canonicalize(dir.path()).unwrap();
        std::fs::create_dir_all(d.join("real/sub")).unwrap();
        std::fs::write(d.join("real/x.json"), "{}").unwrap();
        std::os::unix::fs::symlink(d.join("real/sub"), d.join("link")).unwrap();
        // `link/../x.json` is real/x.json to the file system, not ./x.json.
        let mut grids = vec![Grid {
            kind: "plan",
            template: String::new(),
            axes: vec![file_axis(&d, "spec", &[PathBuf::from("link/../x.json")])],
        }];
        resolve_files(Path::new("s.json"), &mut grids).unwrap();
        assert_eq!(
            grids[0].axes[0].values[0],
            Value::String(d.join("real/x.json").display().to_string())
        );
        let out = resolve(&d.join("link/new"));
        assert_eq!(out, d.join("real/sub/new"));
    }
}
