//! `wip track`'s words: the summary line of a run, its nmpc solves, and the
//! `--compare` table (at most [`COMPARE_COLUMNS`] columns, or `--wide`).

use wip_format::num::short;
use wip_format::{Actuator, BudgetRecord, NmpcRecord, SeedSummary, Timing};
use wip_track::metrics::Metrics;
use wip_track::ControllerKind;

/// The widest line of `wip track --compare` without `--wide`.
pub(crate) const COMPARE_COLUMNS: usize = 120;

use wip_format::num::count;

/// "FELL at t = 3.30 s (the tilt passed alpha_fall)", "stays up", or, for an
/// unsaturated run whose torques went over its limit, that it stayed up only so.
fn state(m: &Metrics, a: &Actuator) -> String {
    let cause = m
        .fall_cause
        .map(|c| format!(" ({})", c.describe()))
        .unwrap_or_default();
    match m.fell_at {
        Some(t) if m.fell => format!("FELL at t = {t:.2} s{cause}"),
        _ if m.fell => format!("FELL{cause}"),
        _ if !a.saturate && m.steps_over_torque_limit > 0 => format!(
            "stays up only beyond its actuator: the torque went over the ±{} N m limit (saturate: false)",
            short(a.tau_max)
        ),
        _ => "stays up".to_string(),
    }
}

/// The torques of a run against its limit: the largest, and the steps over it.
fn torque(m: &Metrics, a: &Actuator) -> String {
    let steps = count(m.steps_over_torque_limit, "step");
    let limit = short(a.tau_max);
    if a.saturate {
        format!(
            "max |τ| {:.3} N m, clamped to ±{limit} N m on {steps}",
            m.max_abs_torque
        )
    } else {
        format!(
            "max |τ| {:.3} N m, over ±{limit} N m on {steps} (not clamped: saturate is false)",
            m.max_abs_torque
        )
    }
}

/// The summary of one run.
pub(crate) fn describe(m: &Metrics, a: &Actuator) -> String {
    format!(
        "{}, final position error {:.3e} m (max {:.3e} m), final heading error {:.3e} rad, max |α| {:.3} rad, \
         control effort {:.3e} N² m² s; {}",
        state(m, a),
        m.final_position_error,
        m.max_position_error,
        m.final_heading_error,
        m.max_abs_alpha,
        m.control_effort,
        torque(m, a)
    )
}

/// The summary of several seeds' runs (first seed `first`).
pub(crate) fn describe_seeds(s: &SeedSummary, first: u64, a: &Actuator) -> String {
    let w = &s.worst;
    let unsaturated = if !a.saturate && w.steps_over_torque_limit > 0 {
        " (those that stayed up did so beyond their actuator: saturate is false)"
    } else {
        ""
    };
    format!(
        "{} from {first}: {} fell{unsaturated}; final position error median {:.3e} m, worst {:.3e} m (seed {}); \
         final heading error worst {:.3e} rad; max |α| worst {:.3} rad; worst {}",
        count(s.n, "seed"),
        s.n_fell,
        s.median.final_position_error,
        w.final_position_error,
        s.worst_seed,
        w.final_heading_error,
        w.max_abs_alpha,
        torque(w, a)
    )
}

/// The budget of an nmpc run's solves in words.
fn budget(b: &BudgetRecord) -> String {
    match b.wall_clock_seconds {
        None => format!(
            "budget {} a step, no wall clock (the same on any machine)",
            count(b.iterations, "iteration")
        ),
        Some(s) => format!(
            "budget {} and {:.2} ms of wall clock a step (real time: results depend on the machine's speed and load)",
            count(b.iterations, "iteration"),
            1e3 * s
        ),
    }
}

/// The step solves of an nmpc run, in short parts (the summary joins them,
/// `--compare` puts each on a line of its own).
pub(crate) fn describe_timing(t: &Timing, nmpc: Option<&NmpcRecord>) -> Vec<String> {
    let s = &t.step_solve_seconds;
    let cpu = t
        .step_cpu_seconds
        .map(|c| format!(" (CPU time p99 {:.2} ms)", 1e3 * c.p99))
        .unwrap_or_default();
    let mut parts = vec![format!(
        "step solve median {:.2} ms, p99 {:.2} ms, max {:.2} ms{cpu} (period {:.1} ms)",
        1e3 * s.median,
        1e3 * s.p99,
        1e3 * s.max,
        1e3 * t.control_period
    )];
    let iterations = format!(
        "iterations median {}, max {}",
        t.step_iterations.median, t.step_iterations.max
    );
    parts.push(match nmpc {
        Some(r) => format!("{iterations}; {}", budget(&r.budget)),
        None => iterations,
    });
    parts.push(format!(
        "{}; {} of {} not converged in budget ({} applied the iterate reached, {} fell back)",
        describe_misses(t),
        t.fallback_steps,
        count(t.steps, "step"),
        t.approximate_steps,
        t.fallback_steps.saturating_sub(t.approximate_steps)
    ));
    parts
}

/// "N deadline misses", saying how many of them waited for a core.
pub(crate) fn describe_misses(t: &Timing) -> String {
    let misses = match t.deadline_misses {
        1 => "1 deadline miss".to_string(),
        n => format!("{n} deadline misses"),
    };
    match t.deadline_misses_waiting {
        0 => misses,
        w => format!(
            "{misses} ({w} of them waiting for a core: their CPU time was within the period)"
        ),
    }
}

/// What to change when most of a run's steps fell back (their solve neither
/// converged nor reached a usable iterate in budget): the run is then
/// mostly tvlqr's, and its result says little about nmpc.
pub(crate) fn fallback_hint(t: &Timing, nmpc: Option<&NmpcRecord>) -> Option<String> {
    let fell_back = t.fallback_steps.saturating_sub(t.approximate_steps);
    let wall_clock = nmpc.and_then(|r| r.budget.wall_clock_seconds);
    (2 * fell_back > t.steps).then(|| {
        let budget = match wall_clock {
            Some(s) => format!(
                "one step's budget ({:.1} ms of wall clock: nmpc.budget)",
                1e3 * s
            ),
            None => "one step's budget of iterations (nmpc.budget.iterations)".to_string(),
        };
        format!(
            "{fell_back} of {} fell back: the horizon problem does not fit in {budget}. Make it smaller \
             (a shorter nmpc.horizon, fewer nmpc.substeps, a coarse tail with nmpc.fine_horizon) or \
             control at a lower rate (controller_rate \"plan\": its horizon still steps with the plant)",
            count(t.steps, "step")
        )
    })
}

/// `text` broken into lines of at most `width` characters (at spaces; a
/// word longer than that has a line of its own), the later lines indented
/// by `indent`.
pub(crate) fn wrap(text: &str, width: usize, indent: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let len = line.chars().count();
        if len > 0 && len + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if line.is_empty() {
            if !lines.is_empty() {
                line.push_str(indent);
            }
        } else {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// `s` cut to `width` characters, an ellipsis marking the cut.
fn fit(s: &str, width: usize) -> String {
    if s.chars().count() <= width {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(width.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

/// One controller's runs on one scenario, as `--compare` shows them.
pub(crate) struct CompareCell<'a> {
    /// The scenario's name.
    pub(crate) scenario: &'a str,
    /// The controller.
    pub(crate) controller: ControllerKind,
    /// The seeds' summary.
    pub(crate) summary: &'a SeedSummary,
    /// The torque limit of the runs.
    pub(crate) actuator: Actuator,
}

/// The long table's columns: scenario, controller, runs, fell, final,
/// median and max errors, max |τ|, steps over the limit (at most 119 characters).
macro_rules! compare_line {
    ($($a:expr),* $(,)?) => {
        format!("{:<26} {:<10} {:>6} {:<22} {:>8} {:>8} {:>8} {:>8} {:<15}", $($a),*)
    };
}

/// The long table's head: one row per scenario and controller.
pub(crate) fn compare_head() -> Vec<String> {
    vec![
        compare_line!(
            "scenario",
            "controller",
            "runs",
            "fell",
            "final",
            "median",
            "max",
            "max |τ|",
            "over τmax"
        ),
        compare_line!("", "", "", "", "err (m)", "err (m)", "err (m)", "(N m)", "(steps)")
            .trim_end()
            .to_string(),
    ]
}

/// A torque in at most 8 characters.
fn torque_cell(v: f64) -> String {
    if v.abs() < 1e4 || !v.is_finite() {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

/// The long table's row of one cell.
pub(crate) fn compare_row(c: &CompareCell) -> String {
    let s = c.summary;
    let w = &s.worst;
    // At most 8 characters for any time of a plan (200000 steps).
    let when = w
        .fell_at
        .map(|t| {
            if t < 1e3 {
                format!(" @{t:.2}s")
            } else {
                format!(" @{t:.0}s")
            }
        })
        .unwrap_or_default();
    let fell = match (w.fell, s.n) {
        (false, _) => "no".to_string(),
        (true, 1) => format!("yes{when}"),
        (true, n) => format!("{}/{n}{when}", s.n_fell),
    };
    let median = if s.n > 1 {
        format!("{:.1e}", s.median.final_position_error)
    } else {
        "-".to_string()
    };
    let over = match (c.actuator.saturate, w.steps_over_torque_limit) {
        (true, k) => format!("{k} clamped"),
        (false, 0) => "0 (unclamped)".to_string(),
        (false, k) => format!("{k} OVER"),
    };
    compare_line!(
        fit(c.scenario, 26),
        c.controller.name(),
        s.n,
        fell,
        format!("{:.1e}", w.final_position_error),
        median,
        format!("{:.1e}", w.max_position_error),
        torque_cell(w.max_abs_torque),
        over
    )
    .trim_end()
    .to_string()
}

/// What the long table's columns mean (the seeds' part only when some
/// scenario ran several seeds).
pub(crate) fn compare_note(several_seeds: bool) -> Vec<String> {
    let mut note = String::from(
        "errors are distances to the plan's position (m); max |τ|: the largest command; over τmax: plant \
         steps whose command exceeded the torque limit (clamped to it unless the scenario says \"saturate\": false)",
    );
    if several_seeds {
        note.push_str(
            "; with several seeds: final and max are the worst runs', median the median final error, \
             fell the runs that fell and the first fall",
        );
    }
    wrap(&format!("({note})"), COMPARE_COLUMNS, " ")
}

/// The wide table's scenario column (characters).
pub(crate) const WIDE_LABEL: usize = 40;
/// The wide table's controller columns (characters).
pub(crate) const WIDE_CELL: usize = 30;

/// The wide table's head: a column per controller.
pub(crate) fn wide_head(kinds: &[ControllerKind]) -> Vec<String> {
    let mut names = format!("{:<WIDE_LABEL$}", "scenario");
    for k in kinds {
        names.push_str(&format!(" {:<WIDE_CELL$}", k.name()));
    }
    let units = format!(" {:<WIDE_CELL$}", "final err / max err (m)").repeat(kinds.len());
    vec![names, format!("{:<WIDE_LABEL$}{units}", "")]
}

/// The wide table's note (the seeds' part only when some scenario ran several).
pub(crate) fn wide_note(several_seeds: bool) -> &'static str {
    if several_seeds {
        "(several seeds: worst final error (median) / worst max error; errors are distances to the plan's position)"
    } else {
        "(errors are distances to the plan's position)"
    }
}

/// The wide table's cell of one controller: "final / max" errors or the falls.
pub(crate) fn wide_cell(s: &SeedSummary) -> String {
    let w = &s.worst;
    if w.fell {
        let when = w
            .fell_at
            .map(|t| format!(" at {t:.2}s"))
            .unwrap_or_default();
        if s.n > 1 {
            format!("{}/{} fell (first{when})", s.n_fell, s.n)
        } else {
            format!("fell{when}")
        }
    } else if s.n > 1 {
        format!(
            "{:.1e} (med {:.1e}) / {:.1e}",
            w.final_position_error, s.median.final_position_error, w.max_position_error
        )
    } else {
        format!(
            "{:.1e} / {:.1e}",
            w.final_position_error, w.max_position_error
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wip_format::FallCause;

    fn metrics(fell: bool, over: usize) -> Metrics {
        Metrics {
            max_position_error: 0.1,
            final_position_error: 1e-3,
            final_heading_error: -2e-3,
            max_abs_alpha: 0.3,
            fell,
            fell_at: fell.then_some(3.3),
            control_effort: 1e-3,
            max_abs_torque: 5.75,
            steps_over_torque_limit: over,
            fall_cause: fell.then_some(FallCause::NotFinite),
        }
    }

    #[test]
    fn an_unsaturated_run_over_its_limit_does_not_just_stay_up() {
        let off = Actuator {
            tau_max: 1.5,
            saturate: false,
        };
        let text = describe(&metrics(false, 40), &off);
        assert!(!text.starts_with("stays up,"), "{text}");
        assert!(
            text.contains("over ±1.5 N m on 40 steps") && text.contains("max |τ| 5.750 N m"),
            "{text}"
        );
        // Within its limit it stays up plainly; saturated it says how often it clamped.
        assert!(describe(&metrics(false, 0), &off).starts_with("stays up,"));
        let on = Actuator {
            tau_max: 1.5,
            saturate: true,
        };
        let text = describe(&metrics(false, 1), &on);
        assert!(
            text.starts_with("stays up,") && text.contains("clamped to ±1.5 N m on 1 step"),
            "{text}"
        );
        // A fall says why.
        let text = describe(&metrics(true, 0), &on);
        assert!(
            text.starts_with("FELL at t = 3.30 s (the plant's state is not finite)"),
            "{text}"
        );
    }

    #[test]
    fn the_long_compare_table_fits_in_120_columns_at_its_widest() {
        let mut m = metrics(true, 5_000_000);
        m.max_abs_torque = 1e6;
        // Distances: never negative, but with three exponent digits.
        m.final_position_error = 1.234e-300;
        m.max_position_error = f64::NAN;
        m.fell_at = Some(123456.789);
        let summary = SeedSummary {
            n: 100_000,
            n_fell: 100_000,
            worst_seed: u64::MAX,
            median: m,
            worst: m,
        };
        let cell = CompareCell {
            scenario: &"a very long scenario name ".repeat(10),
            controller: ControllerKind::TvlqrDob,
            summary: &summary,
            actuator: Actuator {
                tau_max: 1e6,
                saturate: true,
            },
        };
        let mut lines = compare_head();
        lines.push(compare_row(&cell));
        lines.extend(compare_note(true));
        for l in &lines {
            assert!(
                l.chars().count() <= COMPARE_COLUMNS,
                "{} columns: {l}",
                l.chars().count()
            );
        }
    }

    /// The note on several seeds only when some scenario ran several.
    #[test]
    fn the_compare_note_speaks_of_seeds_only_when_several_ran() {
        let one = compare_note(false).join(" ");
        let several = compare_note(true).join(" ");
        assert!(!one.contains("seeds") && one.contains("over τmax"), "{one}");
        assert!(several.contains("with several seeds"), "{several}");
    }

    #[test]
    fn wrapped_lines_fit_and_keep_every_word() {
        let text = "a ".repeat(100) + &"x".repeat(130);
        let lines = wrap(&text, 20, "  ");
        assert!(lines
            .iter()
            .all(|l| l.chars().count() <= 20 || !l.trim_start().contains(' ')));
        let words: Vec<&str> = lines.iter().flat_map(|l| l.split_whitespace()).collect();
        assert_eq!(words, text.split_whitespace().collect::<Vec<_>>());
    }
}
