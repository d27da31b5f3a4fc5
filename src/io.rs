//! The CLI's side of output: the library's atomic writer
//! (`wip_format::output`: all outputs or none, never through a link the
//! program did not make) and the standard output's macros.

use std::path::Path;
pub use wip_format::output::{check_outputs, write_atomic, Outputs};

/// The outputs' names for the `written:` line: every path in order, the
/// files of a folder that holds several after the folder's name once
/// (`out/runs/{push-tvlqr.json, push-nmpc.json}`).
pub fn names(paths: &[&Path]) -> String {
    let mut folders: Vec<(&Path, Vec<&Path>)> = Vec::new();
    for p in paths {
        let parent = p.parent().unwrap_or(Path::new(""));
        match folders.iter_mut().find(|(f, _)| *f == parent) {
            Some((_, files)) => files.push(p),
            None => folders.push((parent, vec![p])),
        }
    }
    let mut parts = Vec::new();
    for (folder, files) in folders {
        let file_names = || {
            files
                .iter()
                .map(|f| f.file_name().unwrap_or_default().to_string_lossy())
                .collect::<Vec<_>>()
                .join(", ")
        };
        if files.len() > 2 && !folder.as_os_str().is_empty() {
            parts.push(format!("{}/{{{}}}", folder.display(), file_names()));
        } else {
            parts.extend(files.iter().map(|f| f.display().to_string()));
        }
    }
    parts.join(", ")
}

/// Say on the standard error which outputs were written, `detail` after
/// their names; the standard output (`-`) is not named, and with no file
/// there is nothing to say.
pub fn say_written(paths: &[&Path], detail: &str) {
    let files: Vec<&Path> = paths
        .iter()
        .copied()
        .filter(|p| p.as_os_str() != "-")
        .collect();
    if !files.is_empty() {
        eprintln!("written: {}{detail}", names(&files));
    }
}

/// Write one output atomically and, unless `quiet`, say so.
pub fn write_one(
    path: &Path,
    bytes: &[u8],
    quiet: bool,
) -> Result<(), wip_format::output::OutputError> {
    let mut outputs = Outputs::new();
    outputs.stage(path, bytes)?;
    commit(outputs, quiet)
}

/// Write every staged output (all or none) and, unless `quiet`, say which.
pub fn commit(outputs: Outputs, quiet: bool) -> Result<(), wip_format::output::OutputError> {
    let paths: Vec<std::path::PathBuf> = outputs.paths().iter().map(|p| p.to_path_buf()).collect();
    outputs.commit()?;
    if !quiet {
        say_written(&paths.iter().map(|p| p.as_path()).collect::<Vec<_>>(), "");
    }
    Ok(())
}

/// Whether `err` is a write to a closed standard output (`wip replay PLAN | head -3`),
/// which every command treats as a normal end.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `println!` that returns the error of a closed standard output instead of
/// panicking: `outln!(...)?;` (main turns a broken pipe into a normal end).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `print!` that returns the error of a closed standard output; see [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}
pub(crate) use {out, outln};
