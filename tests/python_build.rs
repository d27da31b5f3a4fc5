//! `make test` builds the workspace's tests and then the Python extension
//! (maturin builds `wip-py` alone). Cargo compiles a dependency once per set
//! of features enabled on it, so every dependency of `wip-py` must have the
//! same features in both builds, or the second build recompiles most of the
//! workspace (minutes on a fresh checkout). `crates/wip-py/Cargo.toml`
//! enables what the tests' dev-dependencies add; this test checks that the
//! two feature sets still agree.

use std::collections::BTreeMap;
use std::process::Command;

/// `cargo tree ARGS` as `package version [path]` → its enabled features.
fn features(args: &[&str]) -> BTreeMap<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["tree", "--offline", "--prefix", "none", "-f", "{p}|{f}"])
        .args(args)
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|line| {
            let (package, features) = line.trim_end_matches(" (*)").split_once('|')?;
            Some((package.trim().to_string(), features.trim().to_string()))
        })
        .collect()
}

#[test]
fn the_python_extension_reuses_the_test_builds_dependencies() {
    let extension = features(&["-p", "wip-py", "-e", "normal,build"]);
    let tests = features(&["--workspace", "-e", "normal,build,dev"]);
    assert!(extension.len() > 20, "{extension:?}");
    let differing: Vec<String> = extension
        .iter()
        .filter_map(|(package, enabled)| {
            let in_tests = tests.get(package)?;
            (in_tests != enabled)
                .then(|| format!("{package}: extension [{enabled}], tests [{in_tests}]"))
        })
        .collect();
    assert!(
        differing.is_empty(),
        "enable the tests' features in crates/wip-py/Cargo.toml:\n{}",
        differing.join("\n")
    );
}
