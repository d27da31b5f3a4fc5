//! `wip` answers IPOPT's CPU-clock calls (`getrusage`, see
//! `crates/ipopt/src/cpu_time.rs`) by an explicit opt-in at start that
//! rewrites libipopt's own slot; it defines no `getrusage` of its own, so
//! the dynamic linker binds every reference, libipopt's included, to the C
//! library's, and `wip doctor` reports the opt-in.

mod common;

#[test]
fn the_loader_binds_getrusage_to_the_c_library_not_to_the_program() {
    // glibc's loader reports every binding with LD_DEBUG=bindings; BIND_NOW
    // resolves them all at start-up, so `--version` is enough.
    let out = common::wip()
        .arg("--version")
        .env("LD_BIND_NOW", "1")
        .env("LD_DEBUG", "bindings")
        .output()
        .unwrap();
    assert!(out.status.success());
    let log = String::from_utf8_lossy(&out.stderr);
    let line = log
        .lines()
        .find(|l| l.contains("libipopt") && l.contains("`getrusage'"))
        .unwrap_or_else(|| {
            panic!(
                "no binding of libipopt's getrusage in:\n{}",
                &log[..log.len().min(2000)]
            )
        });
    let target = line.split(" to ").nth(1).unwrap_or_default();
    assert!(
        target.contains("libc.so") && !target.contains("wip"),
        "libipopt's getrusage binds to {target}"
    );
}

#[test]
fn wip_doctor_says_which_cpu_clock_ipopt_reads() {
    let out = common::wip().arg("doctor").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("IPOPT's CPU clock: the solving thread's"),
        "{text}"
    );
}
