//! The documentation stands alone and says what the tool does: every relative
//! link resolves inside the repository, the README's spec example is a valid
//! spec, every subcommand is in the README.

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

/// The README's ```jsonc spec block, its `//` comments taken out.
fn readme_spec() -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("```jsonc\n").expect("a jsonc block") + "```jsonc\n".len();
    let end = start + readme[start..].find("```").unwrap();
    readme[start..end]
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
fn the_readmes_spec_example_is_a_valid_spec() {
    let text = readme_spec();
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
