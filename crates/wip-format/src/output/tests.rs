use super::*;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wip-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn temporaries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    v.sort();
    v
}

fn mkfifo(path: &Path) {
    rustix::fs::mkfifoat(rustix::fs::CWD, path, rustix::fs::Mode::from(0o600)).unwrap();
}

#[test]
fn a_planted_symlink_at_the_old_temporary_name_is_not_followed() {
    let dir = scratch("planted");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let plan = dir.join("plan.json");
    // The name the writer once chose: `.NAME.PID.tmp`.
    let planted = dir.join(format!(".plan.json.{}.tmp", std::process::id()));
    std::os::unix::fs::symlink(&victim, &planted).unwrap();
    write_atomic(&plan, b"new plan").unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "new plan");
    assert!(std::fs::symlink_metadata(&planted)
        .unwrap()
        .file_type()
        .is_symlink());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn outputs_are_all_written_or_none_and_no_temporary_stays() {
    let dir = scratch("all-or-none");
    let plan = dir.join("plan.json");
    std::fs::write(&plan, "old").unwrap();
    std::fs::write(dir.join("file"), "").unwrap();
    let mut outputs = Outputs::new();
    outputs.stage(&plan, b"new").unwrap();
    // The second output cannot be written: its folder is a file.
    let e = outputs.stage(&dir.join("file/x.csv"), b"csv").unwrap_err();
    assert!(
        matches!(&e, OutputError::Write { path, .. } if path.ends_with("file/x.csv")),
        "{e:?}"
    );
    drop(outputs);
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "old");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    let mut outputs = Outputs::new();
    outputs.stage(&plan, b"new").unwrap();
    outputs.stage(&dir.join("plan.csv"), b"csv").unwrap();
    assert_eq!(
        std::fs::read_to_string(&plan).unwrap(),
        "old",
        "not before the commit"
    );
    outputs.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&plan).unwrap(), "new");
    assert_eq!(
        std::fs::read_to_string(dir.join("plan.csv")).unwrap(),
        "csv"
    );
    assert!(temporaries(&dir).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_longest_legal_name_can_be_written() {
    let dir = scratch("long");
    let name = format!("{}.json", "a".repeat(250));
    assert_eq!(name.len(), 255);
    write_atomic(&dir.join(&name), b"x").unwrap();
    assert_eq!(std::fs::read_to_string(dir.join(&name)).unwrap(), "x");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn only_provably_stale_temporaries_are_removed_and_each_folder_is_scanned_once() {
    let me = temporary::Owner::me().clone();
    let dir = scratch("stale");
    // No process has this id (above the kernel's pid_max of 2^22).
    let dead = temporary::Owner {
        pid: 4_999_999,
        ..me.clone()
    };
    let stale = format!("{}AbCdEfGh.tmp", dead.prefix());
    let kept = [
        // Another machine's process, another PID namespace's: maybe in flight.
        format!(
            "{}AbCdEfGh.tmp",
            temporary::Owner {
                host: "0123456789abcdef".into(),
                ..dead.clone()
            }
            .prefix()
        ),
        format!(
            "{}AbCdEfGh.tmp",
            temporary::Owner {
                namespace: me.namespace + 1,
                ..dead.clone()
            }
            .prefix()
        ),
        // This process's own, and names that say no owner.
        format!("{}XyZ12345.tmp", me.prefix()),
        ".wip-4999999.AbCdEfGh.tmp".to_string(),
        ".plan.json.4999999.tmp".to_string(),
    ];
    for n in kept.iter().chain([&stale]) {
        std::fs::write(dir.join(n), "left over").unwrap();
    }
    write_atomic(&dir.join("plan.json"), b"x").unwrap();
    let mut want = kept.to_vec();
    if !dead.is_gone() {
        // Nothing can be proved on this machine (no boot id, a foreign /proc).
        want.push(stale.clone());
    }
    want.sort();
    assert_eq!(temporaries(&dir), want);
    // A second write into the folder does not scan it again.
    std::fs::write(dir.join(&stale), "left over").unwrap();
    write_atomic(&dir.join("plan.csv"), b"y").unwrap();
    assert!(dir.join(&stale).exists(), "scanned once per process");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn owned_names_replace_links_and_fifos_without_opening_them() {
    let dir = scratch("owned");
    let victim = dir.join("victim.json");
    std::fs::write(&victim, "precious").unwrap();
    let link = dir.join("job.plan.json");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let fifo = dir.join("job.job.json");
    mkfifo(&fifo);
    let mut outputs = Outputs::new();
    outputs.stage_owned(&link, b"plan").unwrap();
    outputs.stage_owned(&fifo, b"record").unwrap();
    // No reader on the FIFO: a write through it would wait forever.
    outputs.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for (path, text) in [(&link, "plan"), (&fifo, "record")] {
        let meta = std::fs::symlink_metadata(path).unwrap();
        assert!(meta.is_file(), "{} is a regular file now", path.display());
        assert_eq!(std::fs::read_to_string(path).unwrap(), text);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn devices_and_stdout_are_written_through_and_dangling_links_refused() {
    assert_eq!(
        destination(Path::new("-"), Naming::Given).unwrap(),
        Destination::Stdout
    );
    assert_eq!(
        destination(Path::new("/dev/null"), Naming::Given).unwrap(),
        Destination::Through("/dev/null".into())
    );
    write_atomic(Path::new("/dev/null"), b"discarded").unwrap();
    assert!(!std::fs::symlink_metadata("/dev/null").unwrap().is_file());
    let dir = scratch("links");
    let link = dir.join("dangling.json");
    std::os::unix::fs::symlink(dir.join("missing/nowhere"), &link).unwrap();
    let e = write_atomic(&link, b"x").unwrap_err();
    assert!(
        matches!(
            &e,
            OutputError::Unusable {
                problem: OutputProblem::DanglingLink(_),
                ..
            }
        ),
        "{e:?}"
    );
    assert!(!e.to_string().contains("  "), "no stray spaces: {e}");
    let target = dir.join("target.json");
    std::fs::write(&target, "old").unwrap();
    let good = dir.join("good.json");
    std::os::unix::fs::symlink(&target, &good).unwrap();
    write_atomic(&good, b"new").unwrap();
    assert!(std::fs::symlink_metadata(&good)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_written_through_output_leaves_every_file_untouched() {
    let dir = scratch("through-fails");
    let keep = dir.join("keep.json");
    std::fs::write(&keep, "OLD").unwrap();
    let mut outputs = Outputs::new();
    outputs.stage(&keep, b"NEW").unwrap();
    outputs.stage(Path::new("/dev/full"), b"csv").unwrap();
    let e = outputs.commit().unwrap_err();
    assert!(
        matches!(&e, OutputError::Write { path, .. } if path == Path::new("/dev/full")),
        "{e:?}"
    );
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "OLD");
    assert!(temporaries(&dir).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fifo_without_a_reader_is_an_error_not_a_wait() {
    let dir = scratch("fifo-no-reader");
    let keep = dir.join("keep.json");
    std::fs::write(&keep, "OLD").unwrap();
    let fifo = dir.join("out.csv");
    mkfifo(&fifo);
    let mut outputs = Outputs::new();
    outputs.stage(&keep, b"NEW").unwrap();
    outputs.stage(&fifo, b"csv").unwrap();
    let e = outputs.commit().unwrap_err();
    assert!(
        matches!(&e, OutputError::NoReader { path } if path == &fifo),
        "{e:?}"
    );
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "OLD");
    // With a reader it is written through, and stays a FIFO.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let mut opened = None;
    for _ in 0..200 {
        match open_through(&fifo) {
            Ok(f) => {
                opened = Some(f);
                break;
            }
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(10)),
        }
    }
    drop(opened.expect("the reader opened the FIFO"));
    let _ = reader.join();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_hard_link_to_an_input_is_the_input() {
    let dir = scratch("hard");
    let spec = dir.join("spec.json");
    std::fs::write(&spec, "{}").unwrap();
    let hard = dir.join("hard.json");
    std::fs::hard_link(&spec, &hard).unwrap();
    let e = check_outputs(&[("the spec", &spec)], &[("-o", &hard)]).unwrap_err();
    assert!(
        matches!(&e, OutputError::Refused { problem: OutputProblem::IsInput(w), .. } if w == "the spec"),
        "{e:?}"
    );
    let e = check_outputs(&[], &[("-o", &spec), ("--csv", &hard)]).unwrap_err();
    assert!(
        matches!(&e, OutputError::SameFile { first, option, .. } if first == "-o" && option == "--csv"),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn outputs_are_checked_against_inputs_each_other_and_the_file_system() {
    let dir = scratch("check");
    let spec = dir.join("spec.json");
    std::fs::write(&spec, "{}").unwrap();
    let plan = dir.join("out/new/plan.json");
    check_outputs(&[("the spec", &spec)], &[("-o", &plan)]).unwrap();
    assert!(!dir.join("out").exists(), "the check creates nothing");
    let other = dir.join("out/../spec.json");
    let e = check_outputs(&[("the spec", &spec)], &[("-o", &other)]).unwrap_err();
    assert!(matches!(
        e,
        OutputError::Refused {
            problem: OutputProblem::IsInput(_),
            ..
        }
    ));
    let e = check_outputs(&[], &[("-o", &plan), ("--csv", &plan)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "-o and --csv are the same file {}: give each output its own path",
            plan.display()
        )
    );
    let e = check_outputs(&[], &[("-o", &dir)]).unwrap_err();
    assert!(
        matches!(
            e,
            OutputError::Refused {
                problem: OutputProblem::IsFolder,
                ..
            }
        ),
        "{e:?}"
    );
    let e = check_outputs(&[], &[("--csv", &spec.join("x.csv"))]).unwrap_err();
    assert!(
        matches!(&e, OutputError::Refused { problem: OutputProblem::NotAFolder(p), .. } if p == &spec),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trailing_slash_is_refused_before_any_work() {
    let dir = scratch("slash");
    let missing = PathBuf::from(format!("{}/x/", dir.display()));
    let e = check_outputs(&[], &[("-o", &missing)]).unwrap_err();
    assert!(
        matches!(
            e,
            OutputError::Refused {
                problem: OutputProblem::TrailingSlash,
                ..
            }
        ),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_out_dir_is_named_as_given() {
    let dir = scratch("out-dir");
    let file = dir.join("file");
    std::fs::write(&file, "").unwrap();
    let e = check_folder("--out-dir", &file).unwrap_err();
    assert!(
        matches!(
            &e,
            OutputError::Refused {
                problem: OutputProblem::NotAFolder(_),
                ..
            }
        ),
        "{e:?}"
    );
    check_folder("--out-dir", &dir.join("new/deeper")).unwrap();
    // /proc accepts no new file, root or not.
    let e = check_folder("--out-dir", Path::new("/proc/wip-out")).unwrap_err();
    assert!(
        matches!(&e, OutputError::Refused { problem: OutputProblem::FolderRefuses { folder, .. }, .. } if folder == Path::new("/proc")),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("--out-dir /proc/wip-out: "),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn failed_siblings_keep_the_extension() {
    assert_eq!(
        failed_sibling(Path::new("a/plan.json")),
        Path::new("a/plan.failed.json")
    );
    assert_eq!(
        failed_sibling(Path::new("ipopt.log")),
        Path::new("ipopt.failed.log")
    );
    assert_eq!(failed_sibling(Path::new("x")), Path::new("x.failed"));
}

#[test]
fn threads_of_one_process_check_one_folder_at_once() {
    let dir = scratch("concurrent-check");
    let outputs: Vec<PathBuf> = (0..8)
        .map(|i| dir.join(format!("sub{i}/out.json")))
        .collect();
    std::thread::scope(|s| {
        let checks: Vec<_> = outputs
            .iter()
            .map(|out| {
                s.spawn(move || {
                    (0..200)
                        .map(|_| check_outputs(&[], &[("-o", out)]).map_err(|e| e.to_string()))
                        .collect::<Result<Vec<()>, String>>()
                })
            })
            .collect();
        for c in checks {
            c.join().unwrap().unwrap();
        }
    });
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no probe stays"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_private_folder_is_this_user_s_alone() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let dir = private_folder().unwrap();
    let meta = std::fs::symlink_metadata(dir.path()).unwrap();
    assert!(meta.is_dir());
    assert_eq!(meta.permissions().mode() & 0o777, 0o700);
    assert_eq!(meta.uid(), rustix::process::getuid().as_raw());
}
