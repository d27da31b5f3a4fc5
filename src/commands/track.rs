//! `wip track`: track a plan in closed loop (feedforward τ* plus LQR feedback)
//! under the disturbances of a scenario file, or compare the controllers.

use crate::io::{out, outln, Outputs};
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use text::{
    compare_head, compare_note, compare_row, describe, describe_seeds, describe_timing,
    fallback_hint, wide_cell, wide_head, wide_note, wrap, CompareCell, COMPARE_COLUMNS, WIDE_CELL,
    WIDE_LABEL,
};
use wip_batch::inputs::LoadedPlan;
use wip_track::{
    run_seeds_parallel, track_document, Controller, ControllerKind, Scenario, SeedRuns,
};

mod text;

/// Track a plan in closed loop under a scenario's disturbances.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wip track out/plan.json --scenario examples/scenarios/push.json -o out/track-push.json\n  \
                        wip track out/plan.json --scenario examples/scenarios/noise.json --seeds 20\n  \
                        wip track out/plan.json --compare --scenario examples/scenarios/nominal.json --scenario examples/scenarios/push.json\n  \
                        wip track out/plan.json --compare --controller tvlqr,nmpc --scenario examples/scenarios/push.json\n  \
                        wip track out/plan.json --scenario examples/scenarios/push.json --fail-on-fall -q || echo \"fell\"\n\n\
Exit codes: 0 done, 2 bad input, 3 with --fail-on-fall when a run fell."
)]
pub struct Args {
    /// The plan (JSON `wip-plan/1`, from `wip plan`).
    plan: PathBuf,
    /// Scenario file (JSON); repeat it with --compare.
    #[arg(long = "scenario", required = true)]
    scenarios: Vec<PathBuf>,
    /// Override the scenario's controller: open-loop, paper-lqr, lqr-rest, tvlqr, tvlqr-dob or nmpc.
    /// With --compare, a comma-separated list: the controllers to compare, in that order.
    #[arg(long)]
    controller: Option<String>,
    /// Override the scenario's number of seeds, 1 to 100000 (median and worst are reported).
    #[arg(long)]
    seeds: Option<usize>,
    /// Write the result (JSON `wip-track/1`; with --compare, the table as JSON).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the run's time series as CSV (plant state, reference, torques, errors).
    /// One run's: not with --compare (its --out-dir keeps every run's series).
    #[arg(long, conflicts_with = "compare")]
    csv: Option<PathBuf>,
    /// Also write every run's result (`wip-track/1`) as DIR/<scenario>-<controller>.json.
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// Run open-loop, paper-lqr, lqr-rest, tvlqr, tvlqr-dob and nmpc (or the --controller list) on every scenario and print one table.
    #[arg(long)]
    compare: bool,
    /// With --compare: one row per scenario and a column per controller
    /// (final / max errors only), wider than 120 columns.
    #[arg(long, requires = "compare")]
    wide: bool,
    /// Exit with code 3 when the robot fell in any run (any seed; with
    /// --compare, any controller but open-loop, which always falls). Outputs are still written.
    #[arg(long)]
    fail_on_fall: bool,
    /// No progress output and no summary on stdout (the outputs are still written).
    #[arg(short, long)]
    quiet: bool,
}

/// Exit code of `--fail-on-fall` when a run fell.
pub const EXIT_FELL: u8 = 3;

/// Read a plan through the one plan reader (`wip_format`), then the reference from it.
fn load_plan(path: &Path) -> anyhow::Result<LoadedPlan> {
    Ok(wip_batch::inputs::load_plan(path)?)
}

fn load_scenario(path: &Path, plan: &LoadedPlan) -> anyhow::Result<Scenario> {
    Ok(wip_batch::inputs::load_scenario(path, None, plan)?)
}

fn run_one(
    plan: &LoadedPlan,
    sc: &Scenario,
    kind: ControllerKind,
    seeds: usize,
) -> anyhow::Result<SeedRuns> {
    let controller = Controller::design(kind, &plan.reference, sc).with_context(|| {
        format!(
            "designing {kind} for scenario `{}`",
            sc.run.name.as_deref().unwrap_or("scenario")
        )
    })?;
    // The seeds run on every core; the result is the serial one's, bit for bit.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok(run_seeds_parallel(
        &plan.reference,
        &controller,
        sc,
        seeds,
        threads,
    )?)
}

/// Run `wip track`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let plan = load_plan(&args.plan)?;
    if !plan.converged {
        eprintln!(
            "warning: {} did not converge; tracking it anyway",
            args.plan.display()
        );
    }
    let chosen = chosen_controllers(args.controller.as_deref(), args.compare)?;
    let override_kind = (!args.compare).then(|| chosen.first().copied()).flatten();
    if let Some(n) = args.seeds {
        if n == 0 || n > wip_track::MAX_SEEDS {
            bail!(
                "--seeds {n}: must be between 1 and {} (as a scenario's `seeds`)",
                wip_track::MAX_SEEDS
            );
        }
    }
    let mut scenarios = Vec::new();
    for p in &args.scenarios {
        scenarios.push(load_scenario(p, &plan)?);
    }
    if scenarios.len() > 1 && !args.compare {
        bail!(
            "{} scenario files given: several --scenario files need --compare",
            scenarios.len()
        );
    }
    let compared: &[ControllerKind] = if chosen.is_empty() {
        &ControllerKind::ALL
    } else {
        &chosen
    };
    check_track_outputs(&args, &scenarios, override_kind, compared)?;
    let bar = crate::progress::spinner(args.quiet, "simulating the closed loop");
    if args.compare {
        let result = compare(&plan, &scenarios, &args, compared);
        bar.finish_and_clear();
        return result;
    }
    let sc = &scenarios[0];
    let kind = match override_kind {
        Some(k) => k,
        None => sc.design.controller,
    };
    let n = args.seeds.unwrap_or(sc.run.seeds);
    let runs = run_one(&plan, sc, kind, n)?;
    bar.finish_and_clear();
    let name = sc.run.name.clone().unwrap_or_default();
    if !args.quiet {
        print_summary(&runs, kind, &name, sc, n)?;
    }
    // Every output or none: all are staged, then renamed together.
    let mut outputs = Outputs::new();
    if args.output.is_some() || args.csv.is_some() {
        let summary = (n > 1).then_some(&runs.summary);
        let mut doc = track_document(
            kind,
            &name,
            plan.reference.h,
            sc.plant.substeps,
            &runs.worst,
            summary,
        );
        doc.timing = runs.timing.clone();
        if let Some(out) = &args.output {
            outputs.stage(out, serde_json::to_string(&doc)?.as_bytes())?;
        }
        if let Some(csv) = &args.csv {
            outputs.stage(csv, doc.to_csv().as_bytes())?;
        }
    }
    if let Some(dir) = &args.out_dir {
        stage_run(&mut outputs, dir, kind, &name, &plan, sc, &runs)?;
    }
    crate::io::commit(outputs, args.quiet)?;
    Ok(if args.fail_on_fall && runs.summary.n_fell > 0 {
        ExitCode::from(EXIT_FELL)
    } else {
        ExitCode::SUCCESS
    })
}

/// The one-line summary of a run (one seed) or of several seeds.
fn print_summary(
    runs: &SeedRuns,
    kind: ControllerKind,
    name: &str,
    sc: &Scenario,
    n: usize,
) -> std::io::Result<()> {
    let actuator = runs.worst.actuator;
    if n == 1 {
        outln!(
            "{kind} on {name} (seed {}): {}",
            runs.worst.seed,
            describe(&runs.worst.metrics, &actuator)
        )?;
    } else {
        outln!(
            "{kind} on {name}, {}",
            describe_seeds(&runs.summary, sc.run.seed, &actuator)
        )?;
    }
    if let Some(t) = &runs.timing {
        let nmpc = runs.worst.nmpc.as_ref();
        outln!("{}", describe_timing(t, nmpc).join("; "))?;
        if let Some(hint) = fallback_hint(t, nmpc) {
            outln!("hint: {hint}")?;
        }
    }
    Ok(())
}

/// The file `--out-dir` gets for a run: `DIR/<scenario>-<controller>.json`,
/// the scenario's name made a plain file name ([`file_name_part`]), so that
/// a name like `../../x` or `/etc/x` stays inside DIR.
fn run_file(dir: &Path, name: &str, kind: ControllerKind) -> PathBuf {
    dir.join(format!("{}-{}.json", file_name_part(name), kind.name()))
}

/// Longest scenario part of a `--out-dir` file name (bytes).
const MAX_NAME_PART: usize = 100;

/// A scenario's name as part of a file name: ASCII letters, digits, `-`,
/// `_` and `.` kept, every other character (`/`, `\`, spaces, control and
/// non-ASCII characters) made `_`, no leading dot (no hidden file, no `..`),
/// at most 100 bytes; `scenario` when nothing is left.
fn file_name_part(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let clean = clean.trim_start_matches('.');
    let clean = &clean[..clean.len().min(MAX_NAME_PART)];
    if clean.is_empty() {
        "scenario".into()
    } else {
        clean.to_string()
    }
}

/// Every output checked before any simulation: writable, not an input, not another output.
fn check_track_outputs(
    args: &Args,
    scenarios: &[Scenario],
    override_kind: Option<ControllerKind>,
    compared: &[ControllerKind],
) -> anyhow::Result<()> {
    let mut inputs: Vec<(&str, &Path)> = vec![("the plan", &args.plan)];
    inputs.extend(
        args.scenarios
            .iter()
            .map(|p| ("a --scenario file", p.as_path())),
    );
    let mut run_files = Vec::new();
    if let Some(dir) = &args.out_dir {
        for (i, sc) in scenarios.iter().enumerate() {
            let name = sc.run.name.clone().unwrap_or_default();
            // Two scenarios of one name would write one file of --out-dir twice.
            let part = file_name_part(&name);
            if let Some(j) = scenarios[..i].iter().position(|other| {
                file_name_part(other.run.name.as_deref().unwrap_or_default()) == part
            }) {
                bail!(
                    "--scenario {} and {} are both named {part:?} in --out-dir's file names: their runs would be the same files; give one of them another `name`",
                    args.scenarios[j].display(),
                    args.scenarios[i].display()
                );
            }
            let kinds: Vec<ControllerKind> = if args.compare {
                compared.to_vec()
            } else {
                vec![override_kind.unwrap_or(sc.design.controller)]
            };
            run_files.extend(kinds.into_iter().map(|k| run_file(dir, &name, k)));
        }
    }
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    if let Some(o) = &args.output {
        outputs.push(("-o", o));
    }
    if let Some(c) = &args.csv {
        outputs.push(("--csv", c));
    }
    // The --out-dir files are named by this program: replaced whatever is there.
    let owned: Vec<(&str, &Path)> = run_files
        .iter()
        .map(|p| ("--out-dir", p.as_path()))
        .collect();
    let guard = wip_format::output::InputGuard::named(&outputs, &owned)?;
    for (what, path) in inputs {
        guard.check(what, path)?;
    }
    Ok(())
}

/// Stage one run (the worst seed's series, with the seed summary) as DIR/<scenario>-<controller>.json.
fn stage_run(
    outputs: &mut Outputs,
    dir: &Path,
    kind: ControllerKind,
    name: &str,
    plan: &LoadedPlan,
    sc: &Scenario,
    runs: &SeedRuns,
) -> anyhow::Result<()> {
    let summary = (runs.summary.n > 1).then_some(&runs.summary);
    let mut doc = track_document(
        kind,
        name,
        plan.reference.h,
        sc.plant.substeps,
        &runs.worst,
        summary,
    );
    doc.timing = runs.timing.clone();
    outputs.stage_owned(
        &run_file(dir, name, kind),
        serde_json::to_string(&doc)?.as_bytes(),
    )?;
    Ok(())
}

/// The controllers `--controller` names: one, or with `--compare` a
/// comma-separated list without repeats (empty: none given).
fn chosen_controllers(list: Option<&str>, compare: bool) -> anyhow::Result<Vec<ControllerKind>> {
    let Some(list) = list else {
        return Ok(Vec::new());
    };
    let mut kinds = Vec::new();
    for name in list.split(',').map(str::trim) {
        let kind: ControllerKind = name
            .parse()
            .map_err(|e| anyhow::anyhow!("--controller {list}: {e}"))?;
        if kinds.contains(&kind) {
            bail!("--controller {list}: {name} is named twice");
        }
        kinds.push(kind);
    }
    if kinds.len() > 1 && !compare {
        bail!("--controller {list}: several controllers need --compare");
    }
    Ok(kinds)
}

/// `--compare`: every controller on every scenario, one row each (or, with
/// `--wide`, one row per scenario); the nmpc solves below; the table as JSON with `-o`.
fn compare(
    plan: &LoadedPlan,
    scenarios: &[Scenario],
    args: &Args,
    kinds: &[ControllerKind],
) -> anyhow::Result<ExitCode> {
    let show = !args.quiet;
    macro_rules! say {
        ($($a:tt)*) => { if show { out!($($a)*)?; } };
    }
    macro_rules! sayln {
        ($($a:tt)*) => { if show { outln!($($a)*)?; } };
    }
    let mut fell = false;
    let head = if args.wide {
        wide_head(kinds)
    } else {
        compare_head()
    };
    for line in head {
        sayln!("{}", line.trim_end());
    }
    let mut rows = Vec::new();
    let mut timings = Vec::new();
    let mut outputs = Outputs::new();
    let mut several_seeds = false;
    for sc in scenarios {
        let n = args.seeds.unwrap_or(sc.run.seeds);
        several_seeds |= n > 1;
        let name = sc.run.name.clone().unwrap_or_default();
        let label = if n > 1 {
            format!("{name} ({n} seeds)")
        } else {
            name.clone()
        };
        if args.wide {
            say!("{label:<WIDE_LABEL$}");
        }
        let mut cells = serde_json::Map::new();
        for &k in kinds {
            let runs = run_one(plan, sc, k, n)?;
            if let Some(dir) = &args.out_dir {
                stage_run(&mut outputs, dir, k, &name, plan, sc, &runs)?;
            }
            let s = &runs.summary;
            // Open loop always falls: --fail-on-fall is about the controllers.
            fell |= k != ControllerKind::OpenLoop && s.n_fell > 0;
            let actuator = runs.worst.actuator;
            if args.wide {
                say!(" {:<WIDE_CELL$}", wide_cell(s));
            } else {
                sayln!(
                    "{}",
                    compare_row(&CompareCell {
                        scenario: &name,
                        controller: k,
                        summary: s,
                        actuator,
                    })
                );
            }
            cells.insert(k.name().to_string(), cell_json(&runs)?);
            timings.extend(timing_lines(&label, &runs));
        }
        if args.wide {
            sayln!();
        }
        rows.push(serde_json::json!({ "scenario": name, "seeds": n, "controllers": cells }));
    }
    let note = if args.wide {
        vec![wide_note(several_seeds).to_string()]
    } else {
        compare_note(several_seeds)
    };
    for line in note {
        sayln!("{line}");
    }
    if !timings.is_empty() {
        sayln!("nmpc step solves:");
        for t in &timings {
            sayln!("{t}");
        }
    }
    if let Some(out) = &args.output {
        let doc = serde_json::json!({ "format": "wip-track-compare/1", "h": plan.reference.h, "rows": rows });
        outputs.stage(out, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    crate::io::commit(outputs, args.quiet)?;
    Ok(if args.fail_on_fall && fell {
        ExitCode::from(EXIT_FELL)
    } else {
        ExitCode::SUCCESS
    })
}

/// A `--compare` cell as JSON: the seeds' summary, the actuator and, for
/// nmpc, its budget and bounds and the step timing.
fn cell_json(runs: &SeedRuns) -> anyhow::Result<serde_json::Value> {
    let mut cell = serde_json::to_value(&runs.summary)?;
    if let Some(obj) = cell.as_object_mut() {
        obj.insert(
            "actuator".into(),
            serde_json::to_value(runs.worst.actuator)?,
        );
        if let Some(t) = &runs.timing {
            obj.insert("timing".into(), serde_json::to_value(t)?);
            obj.insert("nmpc".into(), serde_json::to_value(runs.worst.nmpc)?);
        }
    }
    Ok(cell)
}

/// The nmpc solves of a `--compare` cell, in lines within its width (none
/// for the other controllers).
fn timing_lines(label: &str, runs: &SeedRuns) -> Vec<String> {
    let Some(t) = &runs.timing else {
        return Vec::new();
    };
    let nmpc = runs.worst.nmpc.as_ref();
    let mut parts = describe_timing(t, nmpc);
    if let Some(hint) = fallback_hint(t, nmpc) {
        parts.push(format!("hint: {hint}"));
    }
    let mut lines = vec![format!("  {label}:")];
    for part in parts {
        let wrapped = wrap(&part, COMPARE_COLUMNS - 4, "  ");
        lines.extend(wrapped.into_iter().map(|l| format!("    {l}")));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan_json(n: usize, states: usize, controls: usize, format: &str, t_shift: f64) -> String {
        let mut plan: wip_format::Plan = wip_format::Plan::from_motion(
            "test",
            wip_model::Params::default(),
            wip_format::Bounds::default(),
            0.05,
            vec![[0.0; 9]; states],
            vec![[0.0; 2]; controls],
        );
        plan.n_steps = n;
        plan.t = (0..=n).map(|k| k as f64 * 0.05).collect();
        plan.t[1] += t_shift;
        plan.format = format.into();
        serde_json::to_string_pretty(&plan).unwrap()
    }

    fn load_str(text: &str) -> anyhow::Result<LoadedPlan> {
        let dir = std::env::temp_dir().join(format!("wip-track-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let path = dir.join(format!(
            "plan-{:x}.json",
            text.len() ^ (text.as_ptr() as usize)
        ));
        std::fs::write(&path, text)?;
        let r = load_plan(&path);
        let _ = std::fs::remove_file(&path);
        r
    }

    #[test]
    fn misses_are_counted_in_words_with_those_that_waited() {
        let counts = |misses, waiting| wip_format::StepCounts {
            deadline_misses: misses,
            deadline_misses_waiting: waiting,
            ..Default::default()
        };
        let timing = |c| wip_format::Timing::from_steps(&[1e-3], &[], &[1], c, 0.05, 4).unwrap();
        assert_eq!(
            text::describe_misses(&timing(counts(0, 0))),
            "0 deadline misses"
        );
        assert_eq!(
            text::describe_misses(&timing(counts(1, 0))),
            "1 deadline miss"
        );
        let two = text::describe_misses(&timing(counts(2, 1)));
        assert!(
            two.starts_with("2 deadline misses (1 of them waiting for a core"),
            "{two}"
        );
    }

    #[test]
    fn a_run_that_mostly_fell_back_gets_a_hint_and_others_none() {
        let timing = |fallback_steps, approximate_steps| {
            let counts = wip_format::StepCounts {
                fallback_steps,
                approximate_steps,
                ..Default::default()
            };
            wip_format::Timing::from_steps(&[1e-3; 10], &[], &[1; 10], counts, 0.005, 4).unwrap()
        };
        let hint = fallback_hint(&timing(9, 2), None).expect("7 of 10 fell back");
        assert!(
            hint.starts_with("7 of 10 steps fell back") && hint.contains("nmpc.horizon"),
            "{hint}"
        );
        // The budget it names: iterations by default, the wall clock of a real-time run.
        assert!(hint.contains("nmpc.budget.iterations"), "{hint}");
        let realtime = wip_format::NmpcRecord {
            budget: wip_format::BudgetRecord {
                iterations: 25,
                wall_clock_seconds: Some(0.002),
                first_iteration_seconds: None,
            },
            bounds: wip_format::Bounds::default(),
            wheel_rate_max: None,
        };
        let hint = fallback_hint(&timing(9, 2), Some(&realtime)).unwrap();
        assert!(hint.contains("2.0 ms of wall clock"), "{hint}");
        // Steps that applied the iterate reached did not fall back.
        assert_eq!(fallback_hint(&timing(10, 6), None), None);
        assert_eq!(fallback_hint(&timing(5, 0), None), None);
    }

    #[test]
    fn scenario_names_become_plain_file_names_inside_the_folder() {
        for (name, want) in [
            ("push", "push"),
            ("../../ESCAPED", "_.._ESCAPED"),
            ("/etc/cron.d/x", "_etc_cron.d_x"),
            ("..", "scenario"),
            ("", "scenario"),
            ("a b\\c\u{0}é", "a_b_c__"),
        ] {
            assert_eq!(file_name_part(name), want, "{name:?}");
        }
        assert_eq!(file_name_part(&"x".repeat(300)).len(), MAX_NAME_PART);
        let dir = Path::new("out/runs");
        for name in ["../../ESCAPED", "/abs/path", "..", "a/../../b"] {
            let f = run_file(dir, name, ControllerKind::Tvlqr);
            assert_eq!(f.parent(), Some(dir), "{name}: {}", f.display());
            assert!(!f.file_name().unwrap().to_string_lossy().starts_with('.'));
        }
    }

    #[test]
    fn a_good_plan_loads() {
        let p = load_str(&plan_json(4, 5, 4, "wip-plan/1", 0.0)).unwrap();
        assert_eq!(p.reference.n_steps(), 4);
        assert_eq!(p.tau_max, 0.1);
    }

    #[test]
    fn mismatched_plans_are_refused_with_the_field_and_the_reason() {
        let cases = [
            (
                plan_json(4, 4, 4, "wip-plan/1", 0.0),
                "field `states`, line ",
            ),
            (plan_json(4, 5, 3, "wip-plan/1", 0.0), "n_steps = 4 needs 4"),
            (
                plan_json(4, 5, 4, "wip-track/1", 0.0),
                "expected \"wip-plan/1\"",
            ),
            (plan_json(4, 5, 4, "wip-plan/1", 0.01), "field `t[1]`"),
        ];
        for (text, want) in cases {
            let e = format!("{:#}", load_str(&text).expect_err("must fail"));
            assert!(e.contains(want), "{want}: {e}");
        }
    }
}
