//! The checks made before any work: every output can be written, none is one
//! of the command's inputs, no two are one file.

use super::{destination, Destination, Naming, OutputError, OutputProblem};
use std::path::{Component, Path, PathBuf};

/// The path made absolute, `.` and `..` taken out, and its existing part
/// resolved (symbolic links), so that two spellings of one file compare equal.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut clean = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                clean.pop();
            }
            c => clean.push(c),
        }
    }
    let mut rest = Vec::new();
    let mut head = clean.clone();
    loop {
        if let Ok(c) = std::fs::canonicalize(&head) {
            return rest.iter().rev().fold(c, |p, part| p.join(part));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent.to_path_buf();
            }
            _ => return clean,
        }
    }
}

/// The device and inode of an existing regular file (hard links, bind mounts).
fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| (m.dev(), m.ino()))
}

/// The nearest folder on the way up from `path` that exists (`.` for a bare name).
fn existing_ancestor(path: &Path) -> Result<PathBuf, OutputProblem> {
    let mut dir = path.parent();
    while let Some(d) = dir {
        let d = if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        };
        if let Ok(meta) = std::fs::metadata(d) {
            if !meta.is_dir() {
                return Err(OutputProblem::NotAFolder(d.to_path_buf()));
            }
            return Ok(d.to_path_buf());
        }
        dir = d.parent();
    }
    Ok(PathBuf::from("."))
}

/// Whether a new file can be made in `dir` (a probe file, removed at once).
fn accepts_files(dir: &Path) -> Result<(), OutputProblem> {
    // A random name, as the temporaries have: threads of one process (tests,
    // parallel seeds) check the same folder at once without colliding.
    super::new_temporary(dir)
        .map(drop)
        .map_err(|source| OutputProblem::FolderRefuses {
            folder: dir.to_path_buf(),
            source,
        })
}

/// Check that an output file can be written: not `x/`, not a folder, and
/// the folder it goes in exists or can be created.
fn check_writable(path: &Path, naming: Naming) -> Result<(), OutputProblem> {
    use std::os::unix::ffi::OsStrExt;
    if path.as_os_str().as_bytes().ends_with(b"/") {
        return Err(OutputProblem::TrailingSlash);
    }
    match destination(path, naming)? {
        // Written through: the file exists already; its permissions decide at the write.
        Destination::Stdout | Destination::Through(_) => return Ok(()),
        Destination::Atomic(_) => {}
    }
    if path.is_dir() {
        return Err(OutputProblem::IsFolder);
    }
    if path.file_name().is_none() {
        return Err(OutputProblem::NotAFilePath);
    }
    accepts_files(&existing_ancestor(path)?)
}

/// Check a folder the command writes files of its own names into (`--out-dir`):
/// it is a folder (or can be made) and accepts new files.
pub fn check_folder(option: &str, dir: &Path) -> Result<(), OutputError> {
    let refused = |problem| OutputError::Refused {
        option: option.into(),
        path: dir.to_path_buf(),
        problem,
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => accepts_files(dir).map_err(refused),
        Ok(_) => Err(refused(OutputProblem::NotAFolder(dir.to_path_buf()))),
        Err(_) => existing_ancestor(&dir.join("x"))
            .and_then(|d| accepts_files(&d))
            .map_err(refused),
    }
}

/// An output as the guard keeps it.
struct Kept {
    option: String,
    path: PathBuf,
    resolved: PathBuf,
    id: Option<(u64, u64)>,
}

impl Kept {
    fn is(&self, resolved: &Path, id: Option<(u64, u64)>) -> bool {
        self.resolved == resolved || (id.is_some() && self.id == id)
    }
}

/// Outputs, resolved once, against which inputs are checked as they are met
/// (`wip batch merge` reads a million records, specs and plans).
pub struct InputGuard {
    outputs: Vec<Kept>,
}

impl InputGuard {
    /// Check each output on its own and against the others; keep them for
    /// [`InputGuard::check`]. `outputs` are `(option, path)`.
    pub fn new(outputs: &[(&str, &Path)]) -> Result<InputGuard, OutputError> {
        InputGuard::named(outputs, &[])
    }

    /// [`InputGuard::new`] of the outputs the user gave (`given`) and of files
    /// the program names itself (`owned`, [`Naming::Owned`]: whatever is at
    /// such a name is replaced, so only a folder there is refused).
    pub fn named(
        given: &[(&str, &Path)],
        owned: &[(&str, &Path)],
    ) -> Result<InputGuard, OutputError> {
        let mut kept: Vec<Kept> = Vec::new();
        let all = given
            .iter()
            .map(|&(o, p)| (o, p, Naming::Given))
            .chain(owned.iter().map(|&(o, p)| (o, p, Naming::Owned)));
        for (option, path, naming) in all {
            check_writable(path, naming).map_err(|problem| OutputError::Refused {
                option: option.into(),
                path: path.to_path_buf(),
                problem,
            })?;
            let (target, id) = (resolved(path), file_id(path));
            if let Some(first) = kept.iter().find(|k| k.is(&target, id)) {
                return Err(OutputError::SameFile {
                    first: first.option.clone(),
                    option: option.into(),
                    path: path.to_path_buf(),
                });
            }
            kept.push(Kept {
                option: option.into(),
                path: path.to_path_buf(),
                resolved: target,
                id,
            });
        }
        Ok(InputGuard { outputs: kept })
    }

    /// Refuse an output that is the input `path` (`what`: "the spec").
    pub fn check(&self, what: &str, path: &Path) -> Result<(), OutputError> {
        let (target, id) = (resolved(path), file_id(path));
        match self.outputs.iter().find(|k| k.is(&target, id)) {
            Some(k) => Err(OutputError::Refused {
                option: k.option.clone(),
                path: k.path.clone(),
                problem: OutputProblem::IsInput(what.into()),
            }),
            None => Ok(()),
        }
    }
}

/// Check every output before any work: each can be written, none is one of
/// the inputs, no two are the same file. `inputs` and `outputs` are
/// `(what, path)`: `("the spec", ..)`, `("-o", ..)`.
pub fn check_outputs(
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> Result<(), OutputError> {
    let guard = InputGuard::new(outputs)?;
    for &(what, path) in inputs {
        guard.check(what, path)?;
    }
    Ok(())
}

/// The name a failed run's output takes beside `path`: `plan.json` →
/// `plan.failed.json`, `ipopt.log` → `ipopt.failed.log`, `x` → `x.failed`.
pub fn failed_sibling(path: &Path) -> PathBuf {
    match path.extension() {
        Some(ext) => {
            let mut e = std::ffi::OsString::from("failed.");
            e.push(ext);
            path.with_extension(e)
        }
        None => path.with_extension("failed"),
    }
}
