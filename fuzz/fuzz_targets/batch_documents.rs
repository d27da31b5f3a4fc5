//! The batch's documents: a manifest line, a job record and a sweep, each
//! through the one JSON reader (keys given twice, trailing text, located
//! errors), the line's job checks and the record's validation; and a sweep
//! expanded from a file. No input may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wip_format::batch::{JobRecord, ManifestJob, Sweep};
use wip_format::Document;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok((job, _)) = ManifestJob::from_line(text, "m.jsonl") {
        let _ = wip_batch::manifest::validate_job(&job, std::path::Path::new("/nonexistent"));
        let _ = job.output();
    }
    if let Ok(r) = JobRecord::from_json_str(text, "record") {
        let _ = r.validate();
    }
    if Sweep::from_json_str(text, "sweep.json").is_ok() {
        let dir = std::env::temp_dir().join(format!("wip-fuzz-sweep-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("sweep.json");
        if std::fs::write(&path, text).is_ok() {
            let _ = wip_batch::sweep::expand(&path, &dir);
        }
    }
});
