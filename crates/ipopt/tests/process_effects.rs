//! A program that links the crates and does not opt in sees nothing of them
//! outside its IPOPT solves: `getrusage` is the C library's (for the program
//! and for libipopt), and a library named `libpardiso.so` is still what
//! `dlopen("libpardiso.so")` finds, by the program and by IPOPT itself with
//! `LinearSolver::Pardiso`, after solves with the built-in solver.
//!
//! No test in this file calls `ipopt::use_thread_cpu_clock` (the opt-in is
//! checked in `thread_clock.rs`, another process).

use ipopt::{Hs071, LinearSolver, Options};
use std::ffi::{c_void, CStr};
use std::path::{Path, PathBuf};
use std::process::Command;

fn symbol(handle: *mut c_void, name: &CStr) -> *mut c_void {
    // SAFETY: a lookup in a valid handle (or RTLD_DEFAULT).
    unsafe { libc::dlsym(handle, name.as_ptr()) }
}

fn c_library_getrusage() -> *mut c_void {
    // SAFETY: RTLD_NOLOAD only looks up the already loaded C library.
    let libc_handle =
        unsafe { libc::dlopen(c"libc.so.6".as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD) };
    assert!(!libc_handle.is_null(), "the C library is loaded");
    symbol(libc_handle, c"getrusage")
}

fn builtin_solve() {
    let before = ipopt_kkt::thread_statistics().factorizations;
    let options = Options::new().linear_solver(LinearSolver::Builtin);
    let solution = ipopt::solve(&mut Hs071, &options, None).expect("HS071 solves");
    assert!(solution.status.is_success(), "{:?}", solution.status);
    assert!(
        ipopt_kkt::thread_statistics().factorizations > before,
        "the built-in solver factorised"
    );
}

#[test]
fn without_the_opt_in_getrusage_is_the_c_library_s_for_the_program_and_libipopt() {
    builtin_solve();
    assert_eq!(
        symbol(libc::RTLD_DEFAULT, c"getrusage"),
        c_library_getrusage(),
        "the program's getrusage is the C library's"
    );
    assert!(
        !ipopt::cpu_clock_is_per_thread(),
        "libipopt's getrusage was rebound without the opt-in"
    );
}

/// A stand-in for a real Pardiso: the entry points IPOPT looks up, which
/// count their calls and report Pardiso's "input inconsistent".
const FAKE_PARDISO: &str = r#"
int fake_pardiso_calls;
void pardiso_ipopt_newinterface(void) {}
void pardisoinit(void *pt, const int *mtype, const int *solver, int *iparm,
                 double *dparm, int *error) { fake_pardiso_calls++; *error = 0; }
void pardiso(void **pt, const int *maxfct, const int *mnum, const int *mtype,
             const int *phase, const int *n, const double *a, const int *ia,
             const int *ja, const int *perm, const int *nrhs, int *iparm,
             const int *msglvl, double *b, double *x, int *error, double *dparm)
{ fake_pardiso_calls++; *error = -1; }
"#;

/// Builds the stand-in as `DIR/libpardiso.so`.
fn fake_pardiso_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fake-pardiso");
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("fake_pardiso.c");
    std::fs::write(&src, FAKE_PARDISO).unwrap();
    let status = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args(["-shared", "-fPIC", "-Wl,-soname,libpardiso.so", "-o"])
        .arg(dir.join("libpardiso.so"))
        .arg(&src)
        .status()
        .expect("a C compiler (cc) builds the stand-in Pardiso");
    assert!(status.success(), "building the stand-in Pardiso failed");
    dir
}

#[test]
fn another_libpardiso_so_is_still_reached_after_builtin_solves() {
    let dir = fake_pardiso_dir();
    // The loader reads LD_LIBRARY_PATH at start: the check runs in a child.
    let out = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_reaches_the_library_path_s_libpardiso_so",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("LD_LIBRARY_PATH", &dir)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the child failed:\n{text}");
    assert!(text.contains("1 passed"), "the child did not run:\n{text}");
}

/// Run by the test above with the stand-in on `LD_LIBRARY_PATH`.
#[test]
#[ignore = "run by another_libpardiso_so_is_still_reached_after_builtin_solves"]
fn child_reaches_the_library_path_s_libpardiso_so() {
    builtin_solve();
    // The program's dlopen by name finds the stand-in, not the built-in shim.
    // SAFETY: loads the stand-in (no initialisers).
    let handle = unsafe { libc::dlopen(c"libpardiso.so".as_ptr(), libc::RTLD_NOW) };
    assert!(
        !handle.is_null(),
        "libpardiso.so not found on LD_LIBRARY_PATH"
    );
    let calls = symbol(handle, c"fake_pardiso_calls").cast::<i32>();
    assert!(
        !calls.is_null(),
        "dlopen(\"libpardiso.so\") found another library than the stand-in"
    );
    // IPOPT asked for a real Pardiso gets the stand-in too.
    // SAFETY: the stand-in's int, written only by IPOPT's calls on this thread.
    let before = unsafe { calls.read() };
    let options = Options::new().linear_solver(LinearSolver::Pardiso);
    let outcome = ipopt::solve(&mut Hs071, &options, None);
    let after = unsafe { calls.read() };
    assert!(
        after > before,
        "IPOPT's Pardiso solve did not call the library path's libpardiso.so ({outcome:?})"
    );
    assert!(
        !matches!(&outcome, Ok(s) if s.status.is_success()),
        "the stand-in cannot solve: {outcome:?}"
    );
    // And the built-in solver is still reached afterwards.
    builtin_solve();
}
