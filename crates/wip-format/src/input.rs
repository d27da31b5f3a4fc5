//! Reading an input file: regular files only, at most [`MAX_INPUT_BYTES`].
//!
//! Every input of the tools (a spec, a robot's parameters file, a plan, a
//! warm-start plan, a track result, a scenario) is read here, so that a path
//! to `/dev/zero`, `/dev/urandom` or a FIFO is refused at once instead of
//! being read until memory runs out.

use std::io::Read;
use std::path::Path;

/// The largest input file read: 256 MiB (a plan of the 200000-step horizon
/// with its multipliers is about 100 MiB).
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// The text of the regular file `path`, refused when it is not a regular file
/// (a device, FIFO, socket or folder) or is larger than [`MAX_INPUT_BYTES`].
/// The error says which, without the path (callers name the file).
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let invalid = |message: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, message);
    let (file, meta) = open_regular(path)?;
    let too_big = |bytes: u64| {
        invalid(format!(
            "it has {bytes} bytes or more, over the limit of {MAX_INPUT_BYTES} bytes (256 MiB) an \
             input may have"
        ))
    };
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // Bounded even if the file grows while it is read.
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    utf8_text(bytes).map_err(invalid)
}

/// Open the regular file `path` for reading: a folder, device, FIFO or
/// socket is refused before it is opened (opening a FIFO would wait for a
/// writer), and again on what was opened (the path may have changed in
/// between). The error says which, without the path (callers name the file).
pub fn open_regular(path: &Path) -> std::io::Result<(std::fs::File, std::fs::Metadata)> {
    let invalid = |message: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, message);
    let check = |meta: &std::fs::Metadata| {
        if meta.is_dir() {
            return Err(invalid("it is a folder, not a file".into()));
        }
        if !meta.is_file() {
            return Err(invalid(
                "it is not a regular file (a device, FIFO or socket): inputs are read from \
                 regular files only"
                    .into(),
            ));
        }
        Ok(())
    };
    check(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    check(&meta)?;
    Ok((file, meta))
}

/// The file's bytes as text: UTF-8, a leading byte-order mark dropped (some
/// Windows editors write one; JSON parsers may ignore it, RFC 8259 § 8.1, and
/// serde_json's "expected value at line 1, column 1" named nothing visible).
/// UTF-16 and bytes that are not UTF-8 are refused, saying where.
fn utf8_text(mut bytes: Vec<u8>) -> Result<String, String> {
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        return Err(
            "it is UTF-16 text (it starts with that encoding's byte-order mark): save it as UTF-8"
                .into(),
        );
    }
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        let column = 1 + before.iter().rev().take_while(|&&b| b != b'\n').count();
        format!(
            "it is not UTF-8 text: byte {at} (line {line}, column {column}) is 0x{:02X}; inputs are UTF-8 JSON",
            e.as_bytes()[at]
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_folders_are_refused_and_files_read() {
        for dev in ["/dev/zero", "/dev/urandom", "/dev/null"] {
            let e = read_text(Path::new(dev)).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{dev}: {e}");
        }
        let e = read_text(Path::new("/")).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        // A FIFO is refused without waiting for a writer.
        let fifo = std::env::temp_dir().join(format!("wip-format-fifo-{}", std::process::id()));
        let _ = std::fs::remove_file(&fifo);
        assert!(std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let e = read_text(&fifo).unwrap_err();
        let _ = std::fs::remove_file(&fifo);
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let dir = std::env::temp_dir().join(format!("wip-format-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let small = dir.join("small.json");
        std::fs::write(&small, "{}").unwrap();
        assert_eq!(read_text(&small).unwrap(), "{}");
        // A UTF-8 byte-order mark is dropped; UTF-16 and other bytes are refused, saying where.
        let marked = dir.join("bom.json");
        std::fs::write(&marked, b"\xEF\xBB\xBF{\"h\": 0.05}").unwrap();
        assert_eq!(read_text(&marked).unwrap(), "{\"h\": 0.05}");
        std::fs::write(&marked, b"\xFF\xFE{\x00}\x00").unwrap();
        let e = read_text(&marked).unwrap_err().to_string();
        assert!(
            e.contains("UTF-16") && e.contains("save it as UTF-8"),
            "{e}"
        );
        std::fs::write(&marked, b"{\n  \"name\": \"caf\xE9\"}").unwrap();
        let e = read_text(&marked).unwrap_err().to_string();
        assert!(
            e.contains("not UTF-8") && e.contains("line 2, column 15") && e.contains("0xE9"),
            "{e}"
        );
        // A sparse file over the limit: refused from its size, nothing read.
        let big = dir.join("big.json");
        std::fs::File::create(&big)
            .unwrap()
            .set_len(MAX_INPUT_BYTES + 1)
            .unwrap();
        let e = read_text(&big).unwrap_err();
        assert!(e.to_string().contains("256 MiB"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
