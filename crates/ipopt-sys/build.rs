//! Finds Debian's IPOPT 3.11, compiles the session shim (`shim/`: one
//! IPOPT application kept across solves, see its header) and generates
//! bindings of `IpStdCInterface.h` and the shim's header.
//!
//! Every way of finding IPOPT is tried in turn; when all fail, the build
//! stops with one message that lists each attempt's error and names the
//! Debian packages to install.

use std::env;
use std::path::{Path, PathBuf};

/// The oldest IPOPT whose C interface matches these bindings.
const MIN_VERSION: &str = "3.11.9";
/// What to run when something is missing (the Makefile's `make setup` does it).
const INSTALL_HINT: &str = "apt-get install coinor-libipopt-dev libclang-dev pkg-config";
/// Debian's layout, used when pkg-config itself is unavailable.
const DEBIAN_INCLUDE_DIR: &str = "/usr/include/coin";
const DEBIAN_LIB_DIRS: &[&str] = &[
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib",
];

/// Where IPOPT was found.
struct Found {
    include_dirs: Vec<PathBuf>,
    defines: Vec<(String, Option<String>)>,
    lib_dirs: Vec<PathBuf>,
    version: String,
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=shim/ipopt_session.h");
    println!("cargo:rerun-if-changed=shim/ipopt_session.cpp");
    for var in [
        "IPOPT_INCLUDE_DIR",
        "IPOPT_LIB_DIR",
        "PKG_CONFIG_PATH",
        "LIBCLANG_PATH",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }

    let mut attempts: Vec<String> = Vec::new();
    let found = match probe_pkg_config() {
        Ok(found) => Some(found),
        Err(e) => {
            attempts.push(format!("pkg-config (ipopt >= {MIN_VERSION}): {e}"));
            match probe_paths() {
                Ok(found) => Some(found),
                Err(e) => {
                    attempts.push(format!(
                        "fixed paths (IPOPT_INCLUDE_DIR/IPOPT_LIB_DIR or Debian's): {e}"
                    ));
                    None
                }
            }
        }
    };

    let Some(found) = found else { fail(&attempts) };
    match generate_bindings(&found) {
        Ok(()) => {}
        Err(e) => {
            attempts.push(format!("bindgen on IpStdCInterface.h: {e}"));
            fail(&attempts);
        }
    }

    if let Err(e) = compile_shim(&found) {
        attempts.push(format!("compiling shim/ipopt_session.cpp (needs g++): {e}"));
        fail(&attempts);
    }
    for dir in &found.lib_dirs {
        println!("cargo:rustc-link-search=native={}", dir.display());
    }
    // Only libipopt: Debian's ipopt.pc also lists -llapack -lblas, which resolve
    // only with the -dev packages installed, and the shared library needs neither.
    println!("cargo:rustc-link-lib=ipopt");
    println!("cargo:rustc-env=IPOPT_VERSION={}", found.version);
    // Visible to dependents' build scripts as DEP_IPOPT_VERSION.
    println!("cargo:version={}", found.version);
}

/// Stops the build with every attempt's error and what to install.
fn fail(attempts: &[String]) -> ! {
    let mut msg =
        String::from("could not build ipopt-sys: IPOPT's C interface or libclang was not found.\n");
    for (i, a) in attempts.iter().enumerate() {
        msg.push_str(&format!(
            "  attempt {}: {}\n",
            i + 1,
            a.trim_end().replace('\n', "\n    ")
        ));
    }
    msg.push_str(&format!(
        "On Debian/Ubuntu install the missing packages with:\n    {INSTALL_HINT}\n(`make setup` in the workspace root does it.)"
    ));
    panic!("{msg}");
}

fn probe_pkg_config() -> Result<Found, String> {
    let lib = pkg_config::Config::new()
        .atleast_version(MIN_VERSION)
        // We print our own link lines: pkg-config's would add -llapack -lblas.
        .cargo_metadata(false)
        .probe("ipopt")
        .map_err(|e| e.to_string())?;
    let mut lib_dirs = Vec::new();
    if let Ok(libdir) = pkg_config::get_variable("ipopt", "libdir") {
        if !libdir.is_empty() {
            lib_dirs.push(PathBuf::from(libdir));
        }
    }
    let header_present = lib
        .include_paths
        .iter()
        .any(|d| d.join("IpStdCInterface.h").is_file());
    if !header_present {
        return Err(format!(
            "pkg-config found ipopt {} but no IpStdCInterface.h in its include dirs {:?}",
            lib.version, lib.include_paths
        ));
    }
    Ok(Found {
        include_dirs: lib.include_paths,
        defines: lib.defines.into_iter().collect(),
        lib_dirs,
        version: lib.version,
    })
}

/// Without pkg-config: `IPOPT_INCLUDE_DIR`/`IPOPT_LIB_DIR`, else Debian's paths.
fn probe_paths() -> Result<Found, String> {
    let include = env::var("IPOPT_INCLUDE_DIR").unwrap_or_else(|_| DEBIAN_INCLUDE_DIR.to_string());
    let include = PathBuf::from(include);
    if !include.join("IpStdCInterface.h").is_file() {
        return Err(format!("no IpStdCInterface.h in {}", include.display()));
    }
    let lib_dirs: Vec<PathBuf> = match env::var("IPOPT_LIB_DIR") {
        Ok(d) => vec![PathBuf::from(d)],
        Err(_) => DEBIAN_LIB_DIRS.iter().map(PathBuf::from).collect(),
    };
    let lib_dir = lib_dirs
        .iter()
        .find(|d| d.join("libipopt.so").exists())
        .ok_or_else(|| format!("no libipopt.so in {lib_dirs:?}"))?
        .clone();
    let version = version_from_config(&include.join("IpoptConfig.h")).ok_or_else(|| {
        format!(
            "no IPOPT_VERSION in {}",
            include.join("IpoptConfig.h").display()
        )
    })?;
    if version_tuple(&version) < version_tuple(MIN_VERSION) {
        return Err(format!(
            "IPOPT {version} found in {}, need >= {MIN_VERSION}",
            include.display()
        ));
    }
    Ok(Found {
        include_dirs: vec![include],
        defines: Vec::new(),
        lib_dirs: vec![lib_dir],
        version,
    })
}

/// Reads `#define IPOPT_VERSION "x.y.z"` from IpoptConfig.h.
fn version_from_config(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines().find_map(|l| {
        let rest = l.trim().strip_prefix("#define IPOPT_VERSION ")?;
        Some(rest.trim().trim_matches('"').to_string())
    })
}

fn version_tuple(v: &str) -> Vec<u32> {
    v.split('.').map(|p| p.parse().unwrap_or(0)).collect()
}

/// Compiles the session shim against IPOPT's C++ headers (linked
/// statically, with libstdc++). A C++ exception never leaves it.
fn compile_shim(found: &Found) -> Result<(), String> {
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .file("shim/ipopt_session.cpp")
        .include("shim")
        .flag_if_supported("-std=c++11")
        .cargo_warnings(true);
    // IPOPT's headers as system headers: their unused parameters are not ours to warn about.
    for dir in &found.include_dirs {
        build.flag(format!("-isystem{}", dir.display()));
    }
    for (name, value) in &found.defines {
        build.define(name, value.as_deref());
    }
    build
        .try_compile("ipopt_session")
        .map_err(|e| e.to_string())
}

fn generate_bindings(found: &Found) -> Result<(), String> {
    let header = found
        .include_dirs
        .iter()
        .map(|d| d.join("IpStdCInterface.h"))
        .find(|p| p.is_file())
        .ok_or_else(|| "IpStdCInterface.h not found".to_string())?;
    println!("cargo:rerun-if-changed={}", header.display());

    // The shim's header includes IpStdCInterface.h.
    let mut builder = bindgen::Builder::default()
        .header("shim/ipopt_session.h")
        .clang_arg("-Ishim");
    for dir in &found.include_dirs {
        builder = builder.clang_arg(format!("-I{}", dir.display()));
    }
    for (name, value) in &found.defines {
        builder = builder.clang_arg(match value {
            Some(v) => format!("-D{name}={v}"),
            None => format!("-D{name}"),
        });
    }
    for f in [
        "CreateIpoptProblem",
        "FreeIpoptProblem",
        "AddIpoptStrOption",
        "AddIpoptNumOption",
        "AddIpoptIntOption",
        "OpenIpoptOutputFile",
        "SetIpoptProblemScaling",
        "SetIntermediateCallback",
        "IpoptSolve",
        "CreateIpoptSession",
        "FreeIpoptSession",
        "ClearIpoptSessionOptions",
        "AddIpoptSessionStrOption",
        "AddIpoptSessionNumOption",
        "AddIpoptSessionIntOption",
        "OpenIpoptSessionOutputFile",
        "IpoptSessionSolve",
    ] {
        builder = builder.allowlist_function(f);
    }
    for t in [
        "Eval_F_CB",
        "Eval_Grad_F_CB",
        "Eval_G_CB",
        "Eval_Jac_G_CB",
        "Eval_H_CB",
        "Intermediate_CB",
        "IpoptProblem",
        "IpoptSession",
        "IpoptSessionProblem",
        "UserDataPtr",
        "Number",
        "Index",
        "Int",
        "Bool",
    ] {
        builder = builder.allowlist_type(t);
    }
    let builder = builder
        .allowlist_type("ApplicationReturnStatus")
        .allowlist_type("AlgorithmMode")
        .allowlist_var("IPOPT_SESSION_OPTION_.*")
        // Plain `i32` constants: matched against in the safe layer.
        .default_enum_style(bindgen::EnumVariation::Consts)
        .prepend_enum_name(false)
        .layout_tests(false)
        .generate_comments(true);

    // bindgen panics (rather than erring) when it cannot load libclang; turn
    // that into an attempt's error so the build fails with the install hint.
    let previous_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let generated =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
    std::panic::set_hook(previous_hook);
    let bindings = match generated {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => return Err(format!("bindgen failed: {e}")),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            return Err(format!("libclang could not be used ({msg})"));
        }
    };
    let out = PathBuf::from(env::var("OUT_DIR").map_err(|e| format!("OUT_DIR: {e}"))?)
        .join("bindings.rs");
    bindings
        .write_to_file(&out)
        .map_err(|e| format!("writing {}: {e}", out.display()))
}
