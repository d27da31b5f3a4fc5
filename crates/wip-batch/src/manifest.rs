//! Reading a manifest: JSON lines, one job a line, each checked before any
//! work (the file, the line, the column and the field of every error).

use crate::error::BatchError;
use crate::fingerprint::Fingerprinter;
use crate::shard::Shard;
use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use wip_format::batch::{
    check_output_name, JobKind, ManifestJob, MAX_JOB_SEEDS, MAX_LINE_BYTES, OVERRIDE_FIELDS,
    SCENARIO_OVERRIDE_FIELDS,
};
use wip_format::FormatError;

/// Which jobs of a manifest a process keeps. Every line is read, so that
/// every process refuses a line that is not JSON or repeats another line's
/// `output`; the other checks (fields, input files) and the fingerprint are
/// made for the kept jobs only (a shard of a million-job manifest does not
/// hold every job).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Selection {
    /// Every job.
    All,
    /// `--shard I/K`: the jobs whose index is I modulo K.
    Shard(Shard),
}

impl Selection {
    fn keeps(self, index: usize) -> bool {
        match self {
            Selection::All => true,
            Selection::Shard(s) => s.keeps(index),
        }
    }
}

/// One job of a manifest.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its index among the jobs (0-based, blank lines not counted).
    pub index: usize,
    /// Its line in the manifest (1-based).
    pub line: usize,
    /// What it asks for.
    pub spec: ManifestJob,
    /// Its line as canonical JSON (sorted keys, no spaces).
    pub canonical: String,
    /// Every file it reads.
    pub files: Vec<PathBuf>,
    /// The linear solver of its solve (`builtin`, `mumps`), if it solves.
    pub solver: Option<&'static str>,
    /// Its fingerprint, from its inputs as they were when it was read.
    pub fingerprint: String,
}

impl Job {
    /// The output document's file name.
    pub fn output_file(&self) -> String {
        match self.spec.kind() {
            JobKind::Plan => format!("{}.plan.json", self.spec.output()),
            JobKind::Track => format!("{}.track.json", self.spec.output()),
        }
    }

    /// The record's file name.
    pub fn record_file(&self) -> String {
        format!("{}.job.json", self.spec.output())
    }

    /// A job of `value` (a line read by the JSON reader), its files and
    /// fingerprint found by `prints`.
    pub fn new(
        index: usize,
        line: usize,
        spec: ManifestJob,
        value: &serde_json::Value,
        base: &Path,
        prints: &mut Fingerprinter,
    ) -> Job {
        // A Value displays as compact JSON with its keys sorted.
        let canonical = value.to_string();
        let (files, solver) = prints.files(&spec, base);
        let fingerprint = prints.fingerprint(&canonical, &files, solver);
        Job {
            index,
            line,
            spec,
            canonical,
            files,
            solver,
            fingerprint,
        }
    }
}

/// A manifest read and checked: the jobs this process runs (or merges).
#[derive(Debug)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// The folder its paths are relative to.
    pub base: PathBuf,
    /// The selected jobs, in manifest order.
    pub jobs: Vec<Job>,
    /// How many jobs the whole manifest holds.
    pub total: usize,
}

/// Why a job's fields cannot be used: the field and the message.
pub type FieldProblem = (String, String);

/// The checks of a job's fields that its types cannot make: the output
/// name, the input files (relative to `base`), the overridden fields, the
/// seeds. Made for every job of a manifest and of a sweep.
pub fn validate_job(job: &ManifestJob, base: &Path) -> Result<(), FieldProblem> {
    let problem = |field: &str, m: String| (field.to_string(), m);
    check_output_name(job.output()).map_err(|m| problem("output", m))?;
    let file = |field: &str, p: &Path| -> Result<(), FieldProblem> {
        let full = base.join(p);
        match std::fs::metadata(&full) {
            Ok(m) if m.is_file() => Ok(()),
            Ok(_) => Err(problem(
                field,
                format!("{} is not a regular file", full.display()),
            )),
            Err(e) => Err(problem(field, format!("{}: {e}", full.display()))),
        }
    };
    let fields = |name: &str,
                  o: &Option<serde_json::Map<String, serde_json::Value>>,
                  known: &[&str]| {
        match o
            .iter()
            .flat_map(|m| m.keys())
            .find(|k| !known.contains(&k.as_str()))
        {
            Some(k) => Err(problem(
                &format!("{name}.{k}"),
                format!(
                    "is not a field that can be overridden (one of {})",
                    known.join(", ")
                ),
            )),
            None => Ok(()),
        }
    };
    match job {
        ManifestJob::Plan(p) => {
            file("spec", &p.spec)?;
            fields("overrides", &p.overrides, OVERRIDE_FIELDS)
        }
        ManifestJob::Track(t) => {
            match (&t.plan, &t.spec) {
                (Some(p), None) if t.overrides.is_some() => {
                    file("plan", p)?;
                    return Err(problem(
                        "overrides",
                        "applies to a `spec`; a track job of a `plan` has none".into(),
                    ));
                }
                (Some(p), None) => file("plan", p)?,
                (None, Some(s)) => file("spec", s)?,
                _ => {
                    return Err(problem(
                        "plan",
                        "give `plan` (a plan file) or `spec` (a spec to plan first), one of them"
                            .into(),
                    ))
                }
            }
            fields("overrides", &t.overrides, OVERRIDE_FIELDS)?;
            file("scenario", &t.scenario)?;
            fields(
                "scenario_overrides",
                &t.scenario_overrides,
                SCENARIO_OVERRIDE_FIELDS,
            )?;
            match t.seeds {
                Some(n) if n == 0 || n > MAX_JOB_SEEDS => Err(problem(
                    "seeds",
                    format!("{n} must be between 1 and {MAX_JOB_SEEDS}"),
                )),
                _ => Ok(()),
            }
        }
    }
}

/// The one field of a job line that the jobs a process does not keep are read for.
#[derive(serde::Deserialize)]
struct OutputOnly<'a> {
    #[serde(borrow)]
    output: std::borrow::Cow<'a, str>,
}

/// A manifest's lines, one at a time, each at most [`MAX_LINE_BYTES`].
struct Lines {
    reader: std::io::BufReader<std::fs::File>,
    path: PathBuf,
    number: usize,
    buffer: Vec<u8>,
}

impl Lines {
    fn open(path: &Path) -> Result<Lines, BatchError> {
        let (file, _) =
            wip_format::input::open_regular(path).map_err(|source| BatchError::Read {
                what: "manifest",
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Lines {
            reader: std::io::BufReader::new(file),
            path: path.to_path_buf(),
            number: 0,
            buffer: Vec::new(),
        })
    }

    fn error(&self, message: String) -> BatchError {
        BatchError::Line {
            path: self.path.clone(),
            line: self.number,
            column: None,
            field: None,
            message,
        }
    }

    /// The next line's number and text (its line break dropped), `None` at the end.
    fn next_line(&mut self) -> Result<Option<(usize, String)>, BatchError> {
        self.buffer.clear();
        let read = (&mut self.reader)
            .take(MAX_LINE_BYTES as u64 + 2)
            .read_until(b'\n', &mut self.buffer)
            .map_err(|source| BatchError::Read {
                what: "manifest",
                path: self.path.clone(),
                source,
            })?;
        if read == 0 {
            return Ok(None);
        }
        self.number += 1;
        while matches!(self.buffer.last(), Some(b'\n' | b'\r')) {
            self.buffer.pop();
        }
        if self.buffer.len() > MAX_LINE_BYTES {
            return Err(self.error(format!(
                "longer than {MAX_LINE_BYTES} bytes, the most a job line may have"
            )));
        }
        if self.number == 1 && self.buffer.starts_with(&[0xEF, 0xBB, 0xBF]) {
            self.buffer.drain(..3);
        }
        match std::str::from_utf8(&self.buffer) {
            Ok(text) => Ok(Some((self.number, text.to_string()))),
            Err(e) => Err(self.error(format!(
                "not UTF-8 text at byte {} of the line; manifests are UTF-8 JSON lines",
                e.valid_up_to()
            ))),
        }
    }
}

/// A located JSON error of a line as a batch error.
fn line_error(path: &Path, line: usize, e: FormatError) -> BatchError {
    match e {
        FormatError::Invalid {
            field,
            column,
            message,
            ..
        } => BatchError::Line {
            path: path.to_path_buf(),
            line,
            column: Some(column),
            field: (!field.is_empty()).then_some(field),
            message,
        },
        e => BatchError::Line {
            path: path.to_path_buf(),
            line,
            column: None,
            field: None,
            message: e.to_string(),
        },
    }
}

impl Manifest {
    /// Read and check a manifest: every line a job, every output name usable
    /// and unique, every input file of the `selection`'s jobs present.
    pub fn load(
        path: &Path,
        selection: Selection,
        prints: &mut Fingerprinter,
    ) -> Result<Manifest, BatchError> {
        let mut jobs = Vec::new();
        let (base, total) = Manifest::visit(path, selection, prints, |job| jobs.push(job))?;
        Ok(Manifest {
            path: path.to_path_buf(),
            base,
            jobs,
            total,
        })
    }

    /// [`Manifest::load`] without keeping the jobs: each kept job goes to
    /// `each` as soon as it is read and checked (a merge of a million jobs
    /// holds none of them). Returns the folder the paths are relative to
    /// and the number of jobs.
    pub fn visit(
        path: &Path,
        selection: Selection,
        prints: &mut Fingerprinter,
        mut each: impl FnMut(Job),
    ) -> Result<(PathBuf, usize), BatchError> {
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let origin = path.display().to_string();
        let mut lines = Lines::open(path)?;
        let mut total = 0usize;
        let mut names: HashMap<String, usize> = HashMap::new();
        while let Some((line, raw)) = lines.next_line()? {
            let text = raw.trim();
            if text.is_empty() {
                continue;
            }
            let index = total;
            total += 1;
            let keep = selection.keeps(index);
            if !keep {
                // A line that does not read this way gets the full checks, for their message.
                if let Ok(o) = serde_json::from_str::<OutputOnly>(text) {
                    if check_output_name(&o.output).is_ok() {
                        claim_output(&mut names, &o.output, line, path)?;
                        continue;
                    }
                }
            }
            let (job, value) =
                ManifestJob::from_line(text, &origin).map_err(|e| line_error(path, line, e))?;
            validate_job(&job, &base).map_err(|(field, message)| BatchError::Line {
                path: path.to_path_buf(),
                line,
                column: Some(wip_format::locate(text, &field).1),
                field: Some(field),
                message,
            })?;
            claim_output(&mut names, job.output(), line, path)?;
            if keep {
                each(Job::new(index, line, job, &value, &base, prints));
            }
        }
        if total == 0 {
            return Err(BatchError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok((base, total))
    }
}

/// Records `name` as the output of `line`; an error naming the first line
/// when another job already has it.
fn claim_output(
    names: &mut HashMap<String, usize>,
    name: &str,
    line: usize,
    path: &Path,
) -> Result<(), BatchError> {
    match names.entry(name.to_string()) {
        std::collections::hash_map::Entry::Occupied(first) => Err(BatchError::Line {
            path: path.to_path_buf(),
            line,
            column: None,
            field: Some("output".into()),
            message: format!(
                "{name:?} is also the output of line {}: give every job its own",
                first.get()
            ),
        }),
        std::collections::hash_map::Entry::Vacant(slot) => {
            slot.insert(line);
            Ok(())
        }
    }
}
