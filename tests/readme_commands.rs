//! Every shell command the README and docs/ show is one the project has: each
//! `wip` command names an existing subcommand and only flags its `--help`
//! lists, every input file it names exists, every `cargo run --example`,
//! `cargo bench --bench`, `make` target and script exists, and the cheap
//! commands (`wip step` fed its JSON line, `wip lqr`) run and succeed.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The lines inside the ```sh (or ```bash) blocks of a markdown text, with
/// their line numbers.
fn shell_lines(text: &str) -> Vec<(usize, String)> {
    let mut lines = Vec::new();
    let mut in_shell = false;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(lang) = trimmed.strip_prefix("```") {
            in_shell = !in_shell && matches!(lang, "sh" | "bash" | "shell");
            continue;
        }
        if in_shell && !trimmed.is_empty() {
            lines.push((i + 1, trimmed.to_string()));
        }
    }
    lines
}

/// The words of a shell line as the shell splits them (quotes kept
/// together, without the quote marks), up to an unquoted `#`; `|` is a word
/// of its own.
fn words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut quote = None;
    let mut in_word = false;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                in_word = true;
            }
            (None, '#') if !in_word => break,
            (None, c) if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (None, '|') if !in_word => words.push("|".into()),
            (None, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The flags (`-x`, `--name`) a `wip` subcommand's `--help` mentions.
fn help_flags(subcommand: &[&str], cache: &mut HashMap<String, Vec<String>>) -> Vec<String> {
    let key = subcommand.join(" ");
    cache
        .entry(key)
        .or_insert_with(|| {
            let out = Command::new(env!("CARGO_BIN_EXE_wip"))
                .args(subcommand)
                .arg("--help")
                .output()
                .unwrap();
            if !out.status.success() {
                return Vec::new();
            }
            String::from_utf8_lossy(&out.stdout)
                .split(|c: char| c.is_whitespace() || ",[]()<>=`".contains(c))
                .filter(|w| w.starts_with('-') && w.len() > 1)
                .map(str::to_string)
                .collect()
        })
        .clone()
}

/// A command that could not be what it says.
#[derive(Debug, PartialEq)]
enum Problem {
    UnknownSubcommand(String),
    UnknownFlag { subcommand: String, flag: String },
    MissingFile(String),
    MissingExample { package: String, example: String },
    MissingBench { package: String, bench: String },
    MissingMakeTarget(String),
    Failed { command: String, stderr: String },
}

/// The folder of a workspace package.
fn package_dir(package: &str) -> PathBuf {
    match package {
        "wip" => root().to_path_buf(),
        "wip-research" => root().join("research"),
        p => root().join("crates").join(p),
    }
}

/// Words that name a file the command reads: a relative path with a
/// document's extension, not under `out/` (what the tour writes).
fn input_files(args: &[String]) -> impl Iterator<Item = &String> {
    args.iter().filter(|a| {
        !a.starts_with('-')
            && !a.starts_with("out/")
            && !a.starts_with('$')
            && a.contains('/')
            && [".json", ".jsonl", ".sh", ".py"]
                .iter()
                .any(|ext| a.ends_with(ext))
    })
}

/// Checks one `wip ARGS` command (the words after the program).
fn check_wip(
    args: &[String],
    stdin: Option<&str>,
    cache: &mut HashMap<String, Vec<String>>,
) -> Vec<Problem> {
    let Some(first) = args.first() else {
        return vec![Problem::UnknownSubcommand(String::new())];
    };
    let mut subcommand = vec![first.as_str()];
    if first == "batch" && args.get(1).is_some_and(|a| a == "merge") {
        subcommand.push("merge");
    }
    let flags = help_flags(&subcommand, cache);
    if flags.is_empty() {
        return vec![Problem::UnknownSubcommand(subcommand.join(" "))];
    }
    let mut problems: Vec<Problem> = args
        .iter()
        .filter(|a| a.starts_with('-') && a.len() > 1)
        .map(|a| a.split('=').next().unwrap_or(a).to_string())
        .filter(|f| !flags.contains(f))
        .map(|flag| Problem::UnknownFlag {
            subcommand: subcommand.join(" "),
            flag,
        })
        .collect();
    problems.extend(
        input_files(args)
            .filter(|f| !root().join(f).exists())
            .map(|f| Problem::MissingFile(f.clone())),
    );
    // The cheap commands run: a model step per line, the paper's gain.
    let cheap = matches!(first.as_str(), "step" | "lqr");
    if problems.is_empty() && cheap {
        let mut child = Command::new(env!("CARGO_BIN_EXE_wip"))
            .args(args)
            .current_dir(root())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut input = child.stdin.take().unwrap();
        input
            .write_all(format!("{}\n", stdin.unwrap_or("")).as_bytes())
            .unwrap();
        drop(input);
        let out = child.wait_with_output().unwrap();
        if !out.status.success() || out.stdout.is_empty() {
            problems.push(Problem::Failed {
                command: format!("wip {}", args.join(" ")),
                stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
            });
        }
    }
    problems
}

/// Checks one `cargo ...` command: its example or bench exists.
fn check_cargo(args: &[String]) -> Vec<Problem> {
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let package = value("-p").unwrap_or_else(|| "wip".into());
    let mut problems = Vec::new();
    if let Some(example) = value("--example") {
        if !package_dir(&package)
            .join("examples")
            .join(format!("{example}.rs"))
            .is_file()
        {
            problems.push(Problem::MissingExample { package, example });
        }
    } else if let Some(bench) = value("--bench") {
        if !package_dir(&package)
            .join("benches")
            .join(format!("{bench}.rs"))
            .is_file()
        {
            problems.push(Problem::MissingBench { package, bench });
        }
    } else if let Some(bin) = value("--bin") {
        let dir = package_dir(&package);
        if !dir.join(format!("src/bin/{bin}.rs")).is_file() && bin != "wip" {
            problems.push(Problem::MissingFile(format!("{package}: src/bin/{bin}.rs")));
        }
    }
    let after_dashes = args.iter().skip_while(|a| *a != "--").skip(1);
    let files: Vec<String> = after_dashes.cloned().collect();
    problems.extend(
        input_files(&files)
            .filter(|f| !root().join(f).exists())
            .map(|f| Problem::MissingFile(f.clone())),
    );
    problems
}

/// A problem of one line of a shell block.
#[derive(Debug)]
struct Found {
    line_no: usize,
    line: String,
    problem: Problem,
}

/// The number of shell commands of one markdown text, and their problems.
fn check_markdown(text: &str, cache: &mut HashMap<String, Vec<String>>) -> (usize, Vec<Found>) {
    let makefile = std::fs::read_to_string(root().join("Makefile")).unwrap();
    let mut checked = 0;
    let mut found = Vec::new();
    for (line_no, line) in shell_lines(text) {
        let all = words(&line);
        // `echo JSON | wip step ...`: the echoed text is the command's input.
        let (stdin, command) = match all.iter().position(|w| w == "|") {
            Some(bar) if all.first().is_some_and(|w| w == "echo") => {
                (all.get(1).cloned(), all[bar + 1..].to_vec())
            }
            _ => (None, all),
        };
        // Leading VAR=value assignments set the environment.
        let start = command
            .iter()
            .position(|w| !w.contains('=') || w.starts_with('-'))
            .unwrap_or(command.len());
        let Some(program) = command.get(start) else {
            continue;
        };
        let args = &command[start + 1..];
        let problems = match program.as_str() {
            "wip" | "$B" | "target/release/wip" => check_wip(args, stdin.as_deref(), cache),
            "cargo" => check_cargo(args),
            "make" => args
                .iter()
                .filter(|a| !a.contains('='))
                .filter(|t| !makefile.lines().any(|l| l.starts_with(&format!("{t}:"))))
                .map(|t| Problem::MissingMakeTarget(t.clone()))
                .collect(),
            _ => input_files(&command[start..])
                .chain(
                    command[start..]
                        .iter()
                        .filter(|w| w.starts_with("scripts/")),
                )
                .filter(|f| !root().join(f).exists())
                .map(|f| Problem::MissingFile(f.clone()))
                .collect(),
        };
        checked += 1;
        found.extend(problems.into_iter().map(|problem| Found {
            line_no,
            line: line.clone(),
            problem,
        }));
    }
    (checked, found)
}

#[test]
fn every_command_in_the_readme_and_docs_exists_and_the_cheap_ones_run() {
    let mut cache = HashMap::new();
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut problems = Vec::new();
    let mut readme_commands = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let (checked, found) = check_markdown(&text, &mut cache);
        if file.ends_with("README.md") {
            readme_commands = checked;
        }
        problems.extend(found.into_iter().map(|f| {
            format!(
                "{}:{}: `{}`: {:?}",
                file.display(),
                f.line_no,
                f.line,
                f.problem
            )
        }));
    }
    assert!(
        readme_commands >= 30,
        "only {readme_commands} commands found in the README's shell blocks"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_made_up_flag_subcommand_file_or_example_is_caught() {
    let mut cache = HashMap::new();
    let text = "```sh\n\
        $B plan examples/paper-4-waypoints.json --no-such-flag\n\
        $B planx examples/paper-4-waypoints.json\n\
        $B track examples/no-such-plan.json\n\
        cargo run --release -p wip-model --example no_such_example\n\
        make no-such-target\n\
        echo '{\"h\":0.05}' | $B step\n\
        ```\n";
    let (checked, found) = check_markdown(text, &mut cache);
    assert_eq!(checked, 6);
    let problems: Vec<Problem> = found.into_iter().map(|f| f.problem).collect();
    assert_eq!(problems.len(), 6, "{problems:#?}");
    assert_eq!(
        problems[..5],
        [
            Problem::UnknownFlag {
                subcommand: "plan".into(),
                flag: "--no-such-flag".into()
            },
            Problem::UnknownSubcommand("planx".into()),
            Problem::MissingFile("examples/no-such-plan.json".into()),
            Problem::MissingExample {
                package: "wip-model".into(),
                example: "no_such_example".into()
            },
            Problem::MissingMakeTarget("no-such-target".into()),
        ]
    );
    assert!(
        matches!(&problems[5], Problem::Failed { command, .. } if command == "wip step"),
        "{:?}",
        problems[5]
    );
}

#[test]
fn shell_words_keep_quotes_together_and_stop_at_comments() {
    assert_eq!(
        words(r#"echo '{"h": 1}' | $B step   # a comment"#),
        ["echo", r#"{"h": 1}"#, "|", "$B", "step"]
    );
    assert_eq!(words("a#b c"), ["a#b", "c"]);
}
