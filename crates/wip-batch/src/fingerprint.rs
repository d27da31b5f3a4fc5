//! A job's fingerprint: what its result depends on, hashed. A record whose
//! fingerprint is the job's is that job's result for these inputs.
//!
//! It covers this program's version, the job's line as canonical JSON (sorted
//! keys, no spaces), the bytes of every file the job reads (its spec and the
//! files the spec names, such as a `params` file or a warm-start plan, its
//! plan, its scenario) and the batch options that change results (the
//! linear solver a solve ends up with, `--linear-solver` or the spec's).

use crate::inputs::{merged_spec_with, named_files, read_object};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use wip_format::batch::ManifestJob;
use wip_format::hash::Fnv;
use wip_plan::LinearSolverKind;

/// Fingerprints of the jobs of one manifest: each file is read and hashed
/// once, each spec parsed once.
pub struct Fingerprinter {
    linear_solver: Option<LinearSolverKind>,
    hashes: HashMap<PathBuf, String>,
    objects: HashMap<PathBuf, Option<serde_json::Value>>,
}

impl Fingerprinter {
    /// For a batch run with `--linear-solver` (or without: `None`).
    pub fn new(linear_solver: Option<LinearSolverKind>) -> Fingerprinter {
        Fingerprinter {
            linear_solver,
            hashes: HashMap::new(),
            objects: HashMap::new(),
        }
    }

    /// The hash of a file's bytes (a file that cannot be read counts as missing).
    fn file_hash(&mut self, path: &Path) -> String {
        self.hashes
            .entry(path.to_path_buf())
            .or_insert_with(|| {
                let mut h = Fnv::new();
                let read = wip_format::input::open_regular(path)
                    .and_then(|(mut f, _)| std::io::copy(&mut f, &mut h));
                if read.is_err() {
                    h = Fnv::new();
                }
                h.part(if read.is_ok() { b"file" } else { b"\0missing" });
                h.hex()
            })
            .clone()
    }

    /// A spec's files (and its linear solver) with the job's overrides.
    fn spec_files(
        &mut self,
        spec: &Path,
        overrides: Option<&serde_json::Map<String, serde_json::Value>>,
    ) -> (Vec<PathBuf>, &'static str) {
        let empty = serde_json::Map::new();
        let objects = &mut self.objects;
        let mut read = |p: &Path| {
            objects
                .entry(p.to_path_buf())
                .or_insert_with(|| read_object(p).ok())
                .clone()
                .ok_or_else(|| crate::error::InputError::Spec {
                    message: String::new(),
                })
        };
        let Ok((value, mut files)) = merged_spec_with(spec, overrides.unwrap_or(&empty), &mut read)
        else {
            // Unreadable: the job fails when it runs, saying why.
            return (vec![spec.to_path_buf()], "unread");
        };
        files.extend(named_files(&value, spec.parent().unwrap_or(Path::new(""))));
        // The planner's one rule, on the spec as written.
        let named = |v: &serde_json::Value| v.as_str()?.parse::<LinearSolverKind>().ok();
        let solver = wip_plan::linear_solver_rule(
            self.linear_solver,
            named(&value["solver"]["options"]["linear_solver"]),
            named(&value["solver"]["linear_solver"]).unwrap_or_default(),
        );
        (files, solver.name())
    }

    /// Every file `job` reads (paths relative to `base`, the manifest's
    /// folder) and the linear solver of its solve, if it solves.
    pub fn files(
        &mut self,
        job: &ManifestJob,
        base: &Path,
    ) -> (Vec<PathBuf>, Option<&'static str>) {
        match job {
            ManifestJob::Plan(p) => {
                let (files, solver) = self.spec_files(&base.join(&p.spec), p.overrides.as_ref());
                (files, Some(solver))
            }
            ManifestJob::Track(t) => {
                let (mut files, solver) = match (&t.plan, &t.spec) {
                    (Some(plan), _) => (vec![base.join(plan)], None),
                    (None, Some(spec)) => {
                        let (f, s) = self.spec_files(&base.join(spec), t.overrides.as_ref());
                        (f, Some(s))
                    }
                    (None, None) => (Vec::new(), None),
                };
                files.push(base.join(&t.scenario));
                (files, solver)
            }
        }
    }

    /// The fingerprint of a job of line `canonical` that reads `files`.
    pub fn fingerprint(
        &mut self,
        canonical: &str,
        files: &[PathBuf],
        solver: Option<&str>,
    ) -> String {
        let mut h = Fnv::new();
        h.part(env!("CARGO_PKG_VERSION").as_bytes());
        h.part(canonical.as_bytes());
        for f in files {
            h.part(self.file_hash(f).as_bytes());
        }
        if let Some(s) = solver {
            h.part(format!("linear_solver={s}").as_bytes());
        }
        h.hex()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(line: serde_json::Value) -> ManifestJob {
        serde_json::from_value(line).unwrap()
    }

    #[test]
    fn every_file_a_job_reads_and_the_linear_solver_change_its_fingerprint() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("robot.json"), r#"{"mb": 4.0}"#).unwrap();
        std::fs::write(d.join("warm.json"), "{}").unwrap();
        std::fs::write(
            d.join("spec.json"),
            r#"{"params": "robot.json", "init": {"plan": "warm.json"}}"#,
        )
        .unwrap();
        std::fs::write(d.join("sc.json"), "{}").unwrap();
        let plan = job(serde_json::json!({"kind": "plan", "output": "a", "spec": "spec.json"}));
        let track = job(
            serde_json::json!({"kind": "track", "output": "b", "spec": "spec.json", "scenario": "sc.json"}),
        );
        let print = |j: &ManifestJob, solver: Option<LinearSolverKind>| {
            let mut f = Fingerprinter::new(solver);
            let (files, s) = f.files(j, d);
            let print = f.fingerprint("line", &files, s);
            (files, print)
        };
        let (files, before) = print(&plan, None);
        assert_eq!(
            files,
            vec![
                d.join("spec.json"),
                d.join("robot.json"),
                d.join("warm.json")
            ]
        );
        assert_eq!(
            print(&plan, Some(LinearSolverKind::Builtin)).1,
            before,
            "the default"
        );
        assert_ne!(print(&plan, Some(LinearSolverKind::Mumps)).1, before);
        let (track_files, mut previous) = print(&track, None);
        assert_eq!(track_files.last(), Some(&d.join("sc.json")));
        for (file, text) in [
            ("robot.json", r#"{"mb": 4.5}"#),
            ("warm.json", "{ }"),
            ("sc.json", "{ }"),
        ] {
            std::fs::write(d.join(file), text).unwrap();
            let after = print(&track, None).1;
            assert_ne!(after, previous, "{file}");
            previous = after;
        }
        assert_ne!(print(&plan, None).1, before);
    }

    #[test]
    fn the_fingerprint_names_the_solver_the_planners_rule_chooses() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(
            d.join("spec.json"),
            r#"{"h": 0.1, "start": {"x": 0, "y": 0, "theta": 0}, "goal": {"t": 1, "x": 0.1, "y": 0, "theta": 0},
                "solver": {"linear_solver": "builtin", "options": {"linear_solver": "mumps"}}}"#,
        )
        .unwrap();
        let plan = job(serde_json::json!({"kind": "plan", "output": "a", "spec": "spec.json"}));
        let solver = |cli: Option<LinearSolverKind>| Fingerprinter::new(cli).files(&plan, d).1;
        // The spec's option wins over its field; the command line over both.
        assert_eq!(solver(None), Some("mumps"));
        assert_eq!(solver(Some(LinearSolverKind::Mumps)), Some("mumps"));
        assert_eq!(solver(Some(LinearSolverKind::Builtin)), Some("builtin"));
        let loaded = |cli| {
            crate::inputs::load_spec(&d.join("spec.json"), None, cli)
                .map(|s| s.solver.linear_solver)
                .unwrap()
        };
        for cli in [
            None,
            Some(LinearSolverKind::Mumps),
            Some(LinearSolverKind::Builtin),
        ] {
            assert_eq!(
                Some(loaded(cli).name()),
                solver(cli),
                "the job's solve and its fingerprint agree ({cli:?})"
            );
        }
    }
}
