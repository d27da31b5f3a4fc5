//! The documentation stands alone and says what the tool does: every relative
//! link resolves inside the repository, the spec and scenario examples of
//! docs/ are valid documents, every subcommand is in the README, the crate
//! graph of docs/ARCHITECTURE.md is the Cargo.toml files', and
//! docs/PERFORMANCE.md is what its generator renders from its data.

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

#[test]
fn every_subcommand_is_in_the_readme() {
    let out = Command::new(env!("CARGO_BIN_EXE_wip"))
        .arg("--help")
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let commands: Vec<&str> = help
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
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
