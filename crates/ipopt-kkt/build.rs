//! Builds the Pardiso-named shim (`shim/pardiso_shim.c`) as a shared object
//! with SONAME `libipopt-kkt-shim.so` (its own, so that it never answers to
//! another library's name) into `OUT_DIR`; the crate embeds its bytes and
//! loads it at run time (see `src/loader.rs`), so nothing is installed or set
//! in the environment.

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    let src = PathBuf::from("shim/pardiso_shim.c");
    println!("cargo:rerun-if-changed={}", src.display());
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("libpardiso_shim.so");
    let compiler = cc::Build::new().pic(true).opt_level(2).get_compiler();
    let mut cmd: Command = compiler.to_command();
    cmd.args([
        "-shared",
        "-fPIC",
        "-Wall",
        "-Werror",
        "-Wl,-soname,libipopt-kkt-shim.so",
        "-o",
    ])
    .arg(&out)
    .arg(&src);
    let status = cmd.status().unwrap_or_else(|e| {
        panic!("could not run the C compiler ({cmd:?}): {e}; install gcc (apt-get install gcc)")
    });
    if !status.success() {
        panic!("building the Pardiso shim failed ({cmd:?} exited with {status})");
    }
}
