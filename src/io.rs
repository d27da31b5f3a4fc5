//! Output files are written atomically: to a temporary file beside the
//! target, flushed and synced, then renamed over it. A crash mid-write leaves
//! the previous file intact.

use anyhow::Context;
use std::io::Write;
use std::path::Path;

/// Set this variable to make the process abort after writing the temporary
/// file and before renaming it (a crash mid-write, for the tests).
pub const CRASH_BEFORE_RENAME: &str = "WIP_TEST_CRASH_BEFORE_RENAME";

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating folder {}", dir.display()))?;
    let file_name = path
        .file_name()
        .with_context(|| format!("{} is not a file path", path.display()))?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        if std::env::var_os(CRASH_BEFORE_RENAME).is_some() {
            // Fault injection for the tests: die the hardest way between write and rename.
            std::process::abort();
        }
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", path.display()));
    }
    Ok(())
}
