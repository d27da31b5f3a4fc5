//! The documentation stands alone and says what the tool does: every relative
//! link resolves inside the repository, the spec and scenario examples of
//! docs/ are valid documents, every subcommand is in the README, the crate
//! graph of docs/ARCHITECTURE.md is the Cargo.toml files',
//! docs/PERFORMANCE.md is what its generator renders from its data, the
//! README's setup, library snippet and every command's `--help` example are
//! real, and the replay figures of docs/RESULTS.md are what the commands give.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn markdown_files() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md"), root().join("research/README.md")];
    for dir in ["docs", "crates"] {
        let mut stack = vec![root().join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() && !p.ends_with("target") {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "md") {
                    files.push(p);
                }
            }
        }
    }
    files
}

#[test]
fn relative_links_resolve_inside_the_repository() {
    let repo = std::fs::canonicalize(root()).unwrap();
    let mut checked = 0;
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            !text.contains("../shared"),
            "{} points into ../shared, which the repository does not have",
            file.display()
        );
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap();
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let path = file.parent().unwrap().join(target);
            let resolved = std::fs::canonicalize(&path)
                .unwrap_or_else(|_| panic!("{}: link to {target} does not exist", file.display()));
            assert!(
                resolved.starts_with(&repo),
                "{}: link to {target} leaves the repository",
                file.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 5, "only {checked} links found");
}

/// The first ```jsonc block of a markdown file under docs/, its `//`
/// comments taken out.
fn jsonc_block(doc: &str) -> String {
    let text = std::fs::read_to_string(root().join("docs").join(doc)).unwrap();
    let start = text.find("```jsonc\n").expect("a jsonc block") + "```jsonc\n".len();
    let end = start + text[start..].find("```").unwrap();
    text[start..end]
        .lines()
        .map(|line| {
            // Cut at a `//` outside strings.
            let mut in_str = false;
            let mut prev = ' ';
            for (i, c) in line.char_indices() {
                if c == '"' && prev != '\\' {
                    in_str = !in_str;
                }
                if !in_str && c == '/' && prev == '/' {
                    return &line[..i - 1];
                }
                prev = c;
            }
            line
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_spec_pages_example_is_a_valid_spec() {
    let text = jsonc_block("SPEC.md");
    let spec = wip_plan::Spec::from_json_str(&text, &root().join("examples"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(spec.n_steps, 160);
    assert_eq!(spec.poses.len(), 4);
    assert_eq!(spec.bounds, wip_plan::Bounds::default());
    assert_eq!(spec.solver.time_limit, Some(60.0));
}

/// `wip ARGS --help`.
fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "wip {args:?} --help");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The commands `wip --help` lists (without `help`).
fn subcommands() -> Vec<String> {
    help(&[])
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn every_subcommand_is_in_the_readme() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let commands = subcommands();
    assert!(commands.len() >= 9, "{commands:?}");
    for c in commands {
        assert!(
            readme.contains(&format!("$B {c}")) || readme.contains(&format!("`wip {c}")),
            "wip {c} is not in the README"
        );
    }
}

#[test]
fn the_scenario_pages_nmpc_example_is_a_valid_nmpc_scenario() {
    let text = jsonc_block("SCENARIO.md");
    let scenario =
        wip_track::Scenario::from_json_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(scenario.design.controller, wip_track::ControllerKind::Nmpc);
    let defaults = wip_track::NmpcSettings::default();
    let shown = scenario.design.nmpc;
    assert_eq!(
        shown.budget, defaults.budget,
        "the page shows the default budget"
    );
    assert_eq!(shown.fallback_hold, defaults.fallback_hold);
    assert_eq!(shown.threads, defaults.threads);
}

/// The crate graph drawn from `cargo metadata`: each workspace package's
/// normal dependencies within the workspace, then the packages by layer (a
/// package's layer is one above its highest dependency's).
fn crate_graph() -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let names: Vec<&str> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    let deps: std::collections::BTreeMap<&str, Vec<&str>> = packages
        .iter()
        .map(|p| {
            let mut d: Vec<&str> = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().unwrap())
                .filter(|n| names.contains(n))
                .collect();
            d.sort_unstable();
            d.dedup();
            (p["name"].as_str().unwrap(), d)
        })
        .collect();
    fn layer<'a>(
        n: &'a str,
        deps: &std::collections::BTreeMap<&'a str, Vec<&'a str>>,
        memo: &mut std::collections::BTreeMap<&'a str, usize>,
    ) -> usize {
        if let Some(&l) = memo.get(n) {
            return l;
        }
        let l = deps[n]
            .iter()
            .map(|d| 1 + layer(d, deps, memo))
            .max()
            .unwrap_or(0);
        memo.insert(n, l);
        l
    }
    let mut memo = std::collections::BTreeMap::new();
    let mut order: Vec<(usize, &str)> = deps
        .keys()
        .map(|n| (layer(n, &deps, &mut memo), *n))
        .collect();
    order.sort_unstable();
    let width = order.iter().map(|(_, n)| n.len()).max().unwrap_or(0);
    let mut text = String::from("```\n");
    for (_, n) in &order {
        let d = if deps[n].is_empty() {
            "(none)".to_string()
        } else {
            deps[n].join(", ")
        };
        text += &format!("{n:<width$}  → {d}\n");
    }
    text += "\n";
    let top = order.last().map_or(0, |(l, _)| *l);
    for l in (0..=top).rev() {
        let in_layer: Vec<&str> = order
            .iter()
            .filter(|(k, _)| *k == l)
            .map(|(_, n)| *n)
            .collect();
        text += &format!("layer {l}: {}\n", in_layer.join(", "));
    }
    text + "```\n"
}

#[test]
fn the_architecture_pages_crate_graph_is_the_cargo_metadata_one() {
    let page = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let begin = "<!-- crate-graph:begin -->\n";
    let start = page.find(begin).expect("the graph's begin marker") + begin.len();
    let end = start
        + page[start..]
            .find("<!-- crate-graph:end -->")
            .expect("its end marker");
    let expected = crate_graph();
    assert!(
        page[start..end] == expected,
        "docs/ARCHITECTURE.md's crate graph is stale; paste this between the markers:\n{expected}"
    );
}

#[test]
fn the_performance_page_is_rendered_from_its_data_not_edited_by_hand() {
    let out = Command::new("python3")
        .args(["scripts/performance.py", "check"])
        .current_dir(root())
        .output()
        .expect("python3 runs the page's generator");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_readme_stays_short_and_reference_material_lives_in_docs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 300,
        "README.md has {lines} lines: move reference material to docs/"
    );
}

/// The text of the first block of `lang` after `heading` in the README.
fn readme_block(heading: &str, lang: &str) -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = &readme[readme.find(heading).unwrap_or_else(|| panic!("{heading}"))..];
    let fence = format!("```{lang}\n");
    let start = section
        .find(&fence)
        .unwrap_or_else(|| panic!("a {lang} block"))
        + fence.len();
    let end = start + section[start..].find("```").unwrap();
    section[start..end].to_string()
}

#[test]
fn the_readmes_library_snippet_names_real_crates_and_shows_a_compiled_example() {
    let toml = readme_block("### As a library", "toml");
    assert!(toml.starts_with("[dependencies]\n"), "{toml}");
    let mut named = 0;
    for line in toml.lines().skip(1).filter(|l| !l.starts_with('#')) {
        let (name, rest) = line.split_once(" = ").unwrap_or_else(|| panic!("{line}"));
        let path = rest
            .split("path = \"/path/to/wip/")
            .nth(1)
            .and_then(|p| p.split('"').next())
            .unwrap_or_else(|| panic!("{line}: a path into the checkout"));
        let manifest = std::fs::read_to_string(root().join(path).join("Cargo.toml"))
            .unwrap_or_else(|e| panic!("{line}: {path}/Cargo.toml: {e}"));
        assert!(
            manifest.contains(&format!("name = \"{name}\"")),
            "{path} is not the crate {name}"
        );
        named += 1;
    }
    assert!(named >= 1, "{toml}");
    // The code shown is the example cargo builds, so it compiles.
    let example =
        std::fs::read_to_string(root().join("crates/wip-plan/examples/plan_in_code.rs")).unwrap();
    assert_eq!(readme_block("### As a library", "rust"), example);
}

#[test]
fn every_commands_help_shows_an_example() {
    let mut commands: Vec<Vec<String>> = subcommands().into_iter().map(|c| vec![c]).collect();
    commands.push(vec!["batch".into(), "merge".into()]);
    for c in commands {
        let args: Vec<&str> = c.iter().map(String::as_str).collect();
        let text = help(&args);
        // The block under "Example:" / "Examples:", up to a blank line:
        // indented command lines, the first of wip.
        let block: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("Example"))
            .skip(1)
            .take_while(|l| !l.trim().is_empty())
            .collect();
        assert!(
            block.first().is_some_and(|l| l.contains("wip "))
                && block.iter().all(|l| l.starts_with("  ")),
            "`wip {} --help` shows no example commands:\n{text}",
            c.join(" ")
        );
    }
}

/// The words of the Makefile's `DEB_PACKAGES := ...` line.
fn makefile_packages() -> Vec<String> {
    let makefile = std::fs::read_to_string(root().join("Makefile")).unwrap();
    let line = makefile
        .lines()
        .find_map(|l| l.strip_prefix("DEB_PACKAGES :="))
        .expect("a DEB_PACKAGES line in the Makefile");
    line.split_whitespace().map(str::to_string).collect()
}

#[test]
fn the_readmes_setup_names_every_package_make_setup_installs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let intro = "installs the missing Debian packages\n(`";
    let start = readme
        .find(intro)
        .expect("the README says what `make setup` installs")
        + intro.len();
    let listed: Vec<String> = readme[start..start + readme[start..].find('`').unwrap()]
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let installed = makefile_packages();
    assert!(installed.iter().any(|p| p == "g++"), "{installed:?}");
    assert_eq!(
        listed, installed,
        "the README's list against the Makefile's DEB_PACKAGES"
    );
}

/// A markdown file with every run of white space one space (its lines rewrapped freely).
fn flat(path: &str) -> String {
    let text = std::fs::read_to_string(root().join(path)).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Run `wip ARGS`; it succeeds.
fn run_wip(args: &[&std::ffi::OsStr]) {
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "wip {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_results_pages_replay_and_open_loop_figures_are_what_the_commands_give() {
    let dir = std::env::temp_dir().join(format!("wip-docs-figures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (plan, replay, track) = (
        dir.join("plan.json"),
        dir.join("replay.json"),
        dir.join("open-loop.json"),
    );
    let spec = root().join("examples/paper-4-waypoints.json");
    run_wip(&[
        "plan".as_ref(),
        spec.as_os_str(),
        "-q".as_ref(),
        "-o".as_ref(),
        plan.as_os_str(),
    ]);
    run_wip(&[
        "replay".as_ref(),
        plan.as_os_str(),
        "-o".as_ref(),
        replay.as_os_str(),
    ]);
    let nominal = root().join("examples/scenarios/nominal.json");
    run_wip(&[
        "track".as_ref(),
        plan.as_os_str(),
        "--scenario".as_ref(),
        nominal.as_os_str(),
        "--controller".as_ref(),
        "open-loop".as_ref(),
        "-q".as_ref(),
        "-o".as_ref(),
        track.as_os_str(),
    ]);
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (r, t) = (read(&replay), read(&track));
    let times: Vec<f64> = serde_json::from_value(r["t"].clone()).unwrap();
    let deviation: Vec<f64> = serde_json::from_value(r["position_deviation"].clone()).unwrap();
    let early = times
        .iter()
        .zip(&deviation)
        .filter(|(t, _)| **t <= 0.5 + 1e-9)
        .map(|(_, d)| *d)
        .fold(0.0, f64::max);
    let results = flat("docs/RESULTS.md");
    assert!(early < 1e-14, "the first 0.5 s: {early}");
    assert!(results.contains("to rounding error (below 1e-14 m) over the first 0.5 s"));
    let figures = [
        format!(
            "drift past 1 cm at t = {:.2} s",
            r["first_exceeds"].as_f64().unwrap()
        ),
        format!("stop at t = {:.2} s", times.last().unwrap()),
        format!(
            "Open loop the robot falls at {:.2} s",
            t["metrics"]["fell_at"].as_f64().unwrap()
        ),
    ];
    assert!(
        r["failure"].is_string(),
        "the replay stops for want of a step"
    );
    for figure in &figures {
        assert!(
            results.contains(figure.as_str()),
            "docs/RESULTS.md should say {figure:?}"
        );
    }
    let track_readme = flat("crates/wip-track/README.md");
    let cell = format!(
        "| nominal | fell {:.2} s |",
        t["metrics"]["fell_at"].as_f64().unwrap()
    );
    assert!(
        track_readme.contains(&cell),
        "crates/wip-track/README.md should say {cell:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
