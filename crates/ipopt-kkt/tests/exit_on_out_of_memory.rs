//! A program whose global allocator is `ExitOnOutOfMemory` ends with its
//! message and exit status when an allocation fails, not with Rust's abort
//! (SIGABRT, status 134); inside a `fallible` section the failure is the
//! caller's error instead.

#[global_allocator]
static ALLOCATOR: ipopt_kkt::ExitOnOutOfMemory = ipopt_kkt::ExitOnOutOfMemory {
    message: "test: out of memory\n",
    code: 7,
};

/// Far more than any address space (4 EiB), yet not a capacity overflow.
const TOO_MANY: usize = 1 << 59;

#[test]
fn a_failed_allocation_ends_the_process_with_the_message_and_status() {
    if std::env::var_os("EXIT_ON_OOM_CHILD").is_some() {
        let v: Vec<u64> = Vec::with_capacity(TOO_MANY);
        // Not reached: the allocator ended the process.
        println!("allocated {}", v.capacity());
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "a_failed_allocation_ends_the_process_with_the_message_and_status",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("EXIT_ON_OOM_CHILD", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(7), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.ends_with("test: out of memory\n"), "{stderr}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("allocated"));
}

#[test]
fn inside_a_fallible_section_the_failure_is_the_callers_error() {
    let mut v: Vec<u64> = Vec::new();
    assert!(ipopt_kkt::fallible(|| v.try_reserve(TOO_MANY)).is_err());
    // And the process goes on allocating.
    v.extend([1, 2, 3]);
    assert_eq!(v.len(), 3);
}
