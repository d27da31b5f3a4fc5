//! Writing a command's outputs: atomically, all of them or none.
//!
//! Each output is written to a temporary file beside it (a new random name,
//! created with `O_EXCL`, so a planted file or link is never followed; see
//! [`temporary`](self) for how temporaries are named and cleaned), synced,
//! and renamed over its target when every output of the command was written.
//!
//! Who named a path decides how it is written ([`Naming`]):
//! - a path the user gave ([`Naming::Given`]) that exists and is not a
//!   regular file (a device such as `/dev/null`, a FIFO) is written through;
//!   `-` is the standard output; a symbolic link to a regular file keeps
//!   being a link and its target is replaced; a link to nothing is refused;
//! - a file the program names itself inside a folder ([`Naming::Owned`]: a
//!   batch job's output and record, `wip track --out-dir` files, a merge's
//!   default summaries) is always replaced by a rename: whatever is at that
//!   name (a link, a FIFO, a device node) is never opened or followed.
//!
//! [`Outputs::commit`] first opens every written-through output (a FIFO
//! without a reader is an error, not a wait), writes them and the standard
//! output, and only then renames the temporaries: when a written-through
//! output fails, no file has been replaced. A closed standard output (its
//! reader went away: `| head`) does not stop the other outputs.

mod check;
mod temporary;

pub use check::{check_folder, check_outputs, failed_sibling, InputGuard};

use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Set this variable to make the process abort after writing the temporary
/// files and before renaming them (a crash mid-write, for the tests).
pub const CRASH_BEFORE_RENAME: &str = "WIP_TEST_CRASH_BEFORE_RENAME";

/// Who named an output's path, which decides how it may be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Naming {
    /// The user gave it on the command line: devices and FIFOs are written
    /// through, `-` is the standard output, a link to a file is kept.
    Given,
    /// The program made the name inside a folder: always replaced by a rename.
    Owned,
}

/// Why an output cannot be used, as found by the checks before any work.
#[derive(Debug, Error)]
pub enum OutputProblem {
    /// `x/`: a folder's spelling where a file is expected.
    #[error("ends with '/': give a file name, not a folder")]
    TrailingSlash,
    /// It is a folder.
    #[error("is a folder; give a file name")]
    IsFolder,
    /// No file name (`..`, `/`).
    #[error("is not a file path")]
    NotAFilePath,
    /// A symbolic link to nothing.
    #[error(
        "it is a symbolic link whose target cannot be reached ({0}); remove the link or give \
         another path"
    )]
    DanglingLink(std::io::Error),
    /// A file where a folder of the path should be.
    #[error("cannot be written: {} is not a folder (it is a file)", .0.display())]
    NotAFolder(PathBuf),
    /// The folder does not accept new files (read-only, no permission).
    #[error("cannot be written: the folder {} does not accept new files ({source})", folder.display())]
    FolderRefuses {
        /// The nearest existing folder of the path.
        folder: PathBuf,
        /// The system's error.
        source: std::io::Error,
    },
    /// It is one of the command's inputs.
    #[error("that is {0}, which this command reads: refusing to overwrite an input; choose another output path")]
    IsInput(String),
}

/// Why outputs could not be checked or written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// An output named by an option cannot be used.
    #[error("{option} {}: {problem}", path.display())]
    Refused {
        /// The option (`-o`, `--csv`, `--out-dir`).
        option: String,
        /// The path as given.
        path: PathBuf,
        /// What is wrong.
        problem: OutputProblem,
    },
    /// Two outputs are one file.
    #[error("{first} and {option} are the same file {}: give each output its own path", path.display())]
    SameFile {
        /// The first output's option.
        first: String,
        /// The second's.
        option: String,
        /// The path of the second.
        path: PathBuf,
    },
    /// An output found unusable when it was staged.
    #[error("cannot write {}: {problem}", path.display())]
    Unusable {
        /// The output.
        path: PathBuf,
        /// What is wrong.
        problem: OutputProblem,
    },
    /// The system refused a write, a folder or a rename.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A FIFO that no process reads.
    #[error(
        "writing {}: it is a FIFO that no process has open for reading (start its reader \
         first); no output was replaced",
        path.display()
    )]
    NoReader {
        /// The FIFO.
        path: PathBuf,
    },
    /// The standard output failed (other than its reader going away).
    #[error("writing the standard output: {source}")]
    Stdout {
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
}

/// Where an output goes.
#[derive(Debug, Clone, PartialEq)]
enum Destination {
    /// Replace this path (or create it) by a rename.
    Atomic(PathBuf),
    /// An existing file that is not a regular one: write into it.
    Through(PathBuf),
    /// `-`: the standard output.
    Stdout,
}

/// Where `path` is written, or why it cannot be.
fn destination(path: &Path, naming: Naming) -> Result<Destination, OutputProblem> {
    if naming == Naming::Owned {
        return match std::fs::symlink_metadata(path) {
            Ok(m) if m.is_dir() => Err(OutputProblem::IsFolder),
            _ => Ok(Destination::Atomic(path.to_path_buf())),
        };
    }
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    let Ok(link) = std::fs::symlink_metadata(path) else {
        // Nothing there yet (or a folder on the way is missing or a file: the write says so).
        return Ok(Destination::Atomic(path.to_path_buf()));
    };
    let meta = if link.file_type().is_symlink() {
        std::fs::metadata(path).map_err(OutputProblem::DanglingLink)?
    } else {
        link.clone()
    };
    if meta.is_dir() {
        return Err(OutputProblem::IsFolder);
    }
    if !meta.is_file() {
        return Ok(Destination::Through(path.to_path_buf()));
    }
    if link.file_type().is_symlink() {
        // Keep the link: replace what it points to.
        let target = std::fs::canonicalize(path).map_err(OutputProblem::DanglingLink)?;
        return Ok(Destination::Atomic(target));
    }
    Ok(Destination::Atomic(path.to_path_buf()))
}

/// One staged output.
enum Staged {
    File {
        tmp: tempfile::NamedTempFile,
        target: PathBuf,
        shown: PathBuf,
    },
    Through {
        path: PathBuf,
        bytes: Vec<u8>,
    },
    Stdout(Vec<u8>),
}

/// A command's outputs, written to temporary files first and renamed together
/// by [`Outputs::commit`]. Dropped without a commit, it removes its temporary files.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

impl Outputs {
    /// No outputs yet.
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Stage `bytes` for the path the user gave (nothing visible changes yet).
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        self.stage_with(path, Naming::Given, |w| w.write_all(bytes))
    }

    /// Stage `bytes` for a file the program names itself: replaced by a
    /// rename whatever is there now.
    pub fn stage_owned(&mut self, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        self.stage_with(path, Naming::Owned, |w| w.write_all(bytes))
    }

    /// Stage an output that `write` produces piece by piece: a file's pieces
    /// go to its temporary file as they come (a batch summary of a million
    /// jobs is hundreds of megabytes, which then never sit in memory at once).
    pub fn stage_with(
        &mut self,
        path: &Path,
        naming: Naming,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let in_memory = |write: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>| {
            let mut bytes = Vec::new();
            write(&mut bytes).map(|_| bytes)
        };
        let failed = |source| OutputError::Write {
            path: path.to_path_buf(),
            source,
        };
        let mut write = Some(write);
        let mut once = |w: &mut dyn Write| match write.take() {
            Some(f) => f(w),
            None => Ok(()),
        };
        let destination = destination(path, naming).map_err(|problem| OutputError::Unusable {
            path: path.to_path_buf(),
            problem,
        })?;
        let staged = match destination {
            Destination::Stdout => Staged::Stdout(in_memory(&mut once).map_err(failed)?),
            Destination::Through(p) => Staged::Through {
                bytes: in_memory(&mut once).map_err(failed)?,
                path: p,
            },
            Destination::Atomic(target) => Staged::File {
                tmp: write_temporary(&target, &mut once)?,
                target,
                shown: path.to_path_buf(),
            },
        };
        self.staged.push(staged);
        Ok(())
    }

    /// The staged outputs' paths as given (or named by the program), in the
    /// order they were staged; the standard output is not among them.
    pub fn paths(&self) -> Vec<&Path> {
        self.staged
            .iter()
            .filter_map(|s| match s {
                Staged::File { shown, .. } => Some(shown.as_path()),
                Staged::Through { path, .. } => Some(path.as_path()),
                Staged::Stdout(_) => None,
            })
            .collect()
    }

    /// Write every output: the written-through ones (each opened first, a
    /// FIFO without a reader refused), then the standard output, then the
    /// renames. A failure before the renames leaves every file untouched.
    pub fn commit(self) -> Result<(), OutputError> {
        if std::env::var_os(CRASH_BEFORE_RENAME).is_some() && !self.staged.is_empty() {
            // Fault injection for the tests: die the hardest way between write and rename.
            std::process::abort();
        }
        let mut opened = Vec::new();
        for staged in &self.staged {
            if let Staged::Through { path, bytes } = staged {
                opened.push((open_through(path)?, path, bytes));
            }
        }
        for (mut file, path, bytes) in opened {
            file.write_all(bytes)
                .and_then(|_| file.flush())
                .map_err(|source| OutputError::Write {
                    path: path.clone(),
                    source,
                })?;
        }
        for staged in &self.staged {
            if let Staged::Stdout(bytes) = staged {
                write_stdout(bytes)?;
            }
        }
        for staged in self.staged {
            if let Staged::File { tmp, target, shown } = staged {
                // On failure the temporary file comes back in the error and is removed with it.
                tmp.persist(&target).map_err(|e| OutputError::Write {
                    path: shown,
                    source: e.error,
                })?;
            }
        }
        Ok(())
    }
}

/// Open an existing non-regular file for writing without waiting: a FIFO
/// that nobody reads is [`OutputError::NoReader`].
fn open_through(path: &Path) -> Result<std::fs::File, OutputError> {
    use rustix::fs::OFlags;
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(OFlags::NONBLOCK.bits() as i32)
        .open(path)
        .map_err(|source| match source.raw_os_error() {
            Some(e) if e == rustix::io::Errno::NXIO.raw_os_error() => OutputError::NoReader {
                path: path.to_path_buf(),
            },
            _ => OutputError::Write {
                path: path.to_path_buf(),
                source,
            },
        })?;
    // Opened: from here on a full pipe waits for its reader, as any writer does.
    let flags = rustix::fs::fcntl_getfl(&file).map_err(|e| OutputError::Write {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    rustix::fs::fcntl_setfl(&file, flags - OFlags::NONBLOCK).map_err(|e| OutputError::Write {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    Ok(file)
}

/// The standard output's part: a reader that went away is not an error (the
/// other outputs are still written).
fn write_stdout(bytes: &[u8]) -> Result<(), OutputError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(OutputError::Stdout { source: e })
        }
        _ => Ok(()),
    }
}

/// The folder of `target` (`.` for a bare name).
fn folder_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary file of `target`, written by `write` and synced.
fn write_temporary(
    target: &Path,
    write: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<tempfile::NamedTempFile, OutputError> {
    let failed = |source| OutputError::Write {
        path: target.to_path_buf(),
        source,
    };
    if target.file_name().is_none() {
        return Err(OutputError::Unusable {
            path: target.to_path_buf(),
            problem: OutputProblem::NotAFilePath,
        });
    }
    let dir = folder_of(target);
    std::fs::create_dir_all(&dir).map_err(failed)?;
    temporary::clean_once(&dir);
    let mut tmp = new_temporary(&dir).map_err(failed)?;
    {
        let mut buffered = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut buffered)
            .and_then(|_| buffered.flush())
            .map_err(failed)?;
    }
    tmp.as_file().sync_all().map_err(failed)?;
    Ok(tmp)
}

/// A new, empty temporary file of this process in `dir`.
fn new_temporary(dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    use std::os::unix::fs::PermissionsExt;
    tempfile::Builder::new()
        .prefix(&temporary::Owner::me().prefix())
        .suffix(temporary::TEMP_SUFFIX)
        .rand_bytes(8)
        // As a newly created file would be (the umask applies).
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(dir)
}

/// A private folder (mode 0700, in the system's temporary folder) for a
/// writer that needs a file name of its own, such as IPOPT's log: no other
/// user can replace a file inside it. Removed when dropped.
pub fn private_folder() -> std::io::Result<tempfile::TempDir> {
    use std::os::unix::fs::PermissionsExt;
    tempfile::Builder::new()
        .prefix(".wip-private-")
        .permissions(std::fs::Permissions::from_mode(0o700))
        .tempdir()
}

/// Write `bytes` to the path the user gave, atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut outputs = Outputs::new();
    outputs.stage(path, bytes)?;
    outputs.commit()
}

/// Write `bytes` to a file the program names itself inside a folder,
/// atomically (whatever is at that name is replaced, never opened).
pub fn write_owned(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut outputs = Outputs::new();
    outputs.stage_owned(path, bytes)?;
    outputs.commit()
}

#[cfg(test)]
mod tests;
