//! The pendulum study's report (the paper's figs. 3–7): per method and step
//! size, the energy, the coordinates and the phase portrait x–y side by side,
//! plus each method's energy for all its step sizes overlaid.

use crate::html::{esc, figure, grid_table, num, page, LAYOUT_JS};
use crate::plot::LinePlot;

/// One simulation of the pendulum study, as plain data.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PendulumRunData {
    /// Method name (`"FEM"`, `"RK4"`, `"VI"`, `"Lie"`, ...).
    pub method: String,
    /// Time step (s).
    pub h: f64,
    /// Times (s).
    pub t: Vec<f64>,
    /// Bob position x (m) per time.
    pub qx: Vec<f64>,
    /// Bob position y (m) per time.
    pub qy: Vec<f64>,
    /// Total energy (J) per time.
    pub energy: Vec<f64>,
    /// Constraint error (e.g. `| |q| − L |` (m)) per time; may be empty.
    pub constraint_error: Vec<f64>,
}

/// Points per plotted series: long runs (2000 s at h = 0.01) are thinned
/// keeping each bucket's extremes, so energy envelopes survive.
const MAX_POINTS: usize = 2000;
/// Overlay plots (three to a row on a 1300 px window).
const W: u32 = 400;
const H: u32 = 290;
/// Per-run plots (energy, coordinates, phase portrait, constraint error: four to a row).
const W_RUN: u32 = 292;
const H_RUN: u32 = 270;

fn plot(p: LinePlot) -> Result<String, String> {
    plot_sized(p, W, H)
}

fn plot_sized(p: LinePlot, w: u32, h: u32) -> Result<String, String> {
    p.size(w, h)
        .max_points(MAX_POINTS)
        .to_svg()
        .map_err(|e| e.to_string())
}

fn run_name(r: &PendulumRunData) -> String {
    format!("{}, h = {} s", r.method, num(r.h))
}

/// Largest absolute value of the finite entries, `NaN` when there are none.
fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.filter(|x| x.is_finite())
        .map(f64::abs)
        .fold(f64::NAN, f64::max)
}

/// Build the HTML page of the pendulum study. Runs keep the order given;
/// a run whose arrays disagree in length gets a note in place of its plots.
pub fn pendulum_report(runs: &[PendulumRunData]) -> String {
    // Methods in order of first appearance.
    let mut methods: Vec<&str> = Vec::new();
    for r in runs {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }

    let summary_rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let e0 = r.energy.first().copied().unwrap_or(f64::NAN);
            let drift = max_abs(r.energy.iter().map(|e| e - e0));
            let last = r.energy.last().map_or(f64::NAN, |e| e - e0);
            vec![
                esc(&r.method),
                num(r.h),
                num(r.t.last().copied().unwrap_or(f64::NAN)),
                r.t.len().saturating_sub(1).to_string(),
                num(e0),
                num(drift),
                num(last),
                num(max_abs(r.constraint_error.iter().copied())),
            ]
        })
        .collect();
    let summary = grid_table(
        "pendulum-table",
        &[
            "method",
            "h [s]",
            "T [s]",
            "steps",
            "E(0) [J]",
            "max |E − E(0)| [J]",
            "E(T) − E(0) [J]",
            "max constraint error",
        ],
        &summary_rows,
    );

    // Figs. 6–7: each method's energy error for all its step sizes, on a log
    // scale so that 1e-14 and 1e4 can be compared (exact zeros are skipped).
    let mut overlay = Vec::new();
    for (mi, m) in methods.iter().enumerate() {
        let mut p = LinePlot::new(
            &format!("{m}: energy error for each step size"),
            "t [s]",
            "|E − E(0)| [J]",
        )
        .log_y();
        // Largest step first, as in the paper's figures.
        let mut of_m: Vec<&PendulumRunData> = runs.iter().filter(|r| r.method == *m).collect();
        of_m.sort_by(|a, b| b.h.total_cmp(&a.h));
        for r in of_m {
            let e0 = r.energy.first().copied().unwrap_or(f64::NAN);
            let de: Vec<f64> = r.energy.iter().map(|e| (e - e0).abs()).collect();
            p = p.series(&format!("h = {} s", num(r.h)), &r.t, &de);
        }
        overlay.push(figure(&format!("fig-overlay-{mi}"), plot(p)));
    }

    // Figs. 3–5: one row per run.
    let mut rows = String::new();
    for (i, r) in runs.iter().enumerate() {
        let name = run_name(r);
        let n = r.t.len();
        let bad: Vec<&str> = [
            ("qx", r.qx.len()),
            ("qy", r.qy.len()),
            ("energy", r.energy.len()),
        ]
        .iter()
        .filter(|(_, len)| *len != n)
        .map(|(k, _)| *k)
        .collect();
        rows.push_str(&format!("<h3>{}</h3><div class=\"prow\">", esc(&name)));
        if !bad.is_empty() {
            rows.push_str(&format!(
                "<p class=\"warn\">run {}: {} do not have the {n} entries of t; not plotted.</p></div>",
                esc(&name),
                bad.join(", ")
            ));
            continue;
        }
        let energy =
            LinePlot::new("Total energy", "t [s]", "E [J]").series(&r.method, &r.t, &r.energy);
        let coords = LinePlot::new("Coordinates", "t [s]", "position [m]")
            .series("x", &r.t, &r.qx)
            .series("y", &r.t, &r.qy);
        let phase = LinePlot::new("Phase portrait x–y", "x [m]", "y [m]")
            .equal_aspect()
            .series(&r.method, &r.qx, &r.qy);
        rows.push_str(&figure(
            &format!("fig-run-{i}-energy"),
            plot_sized(energy, W_RUN, H_RUN),
        ));
        rows.push_str(&figure(
            &format!("fig-run-{i}-coords"),
            plot_sized(coords, W_RUN, H_RUN),
        ));
        rows.push_str(&figure(
            &format!("fig-run-{i}-phase"),
            plot_sized(phase, W_RUN, H_RUN),
        ));
        if r.constraint_error.len() == n {
            let c = LinePlot::new("Constraint error", "t [s]", "error [m]").series(
                &r.method,
                &r.t,
                &r.constraint_error,
            );
            rows.push_str(&figure(
                &format!("fig-run-{i}-constraint"),
                plot_sized(c, W_RUN, H_RUN),
            ));
        }
        rows.push_str("</div>");
    }

    let body = format!(
        r#"<header><h1>Pendulum study — energy and phase portraits</h1><p class="sub">{} run(s) · methods: {}</p></header>
<section class="card table-card wide"><h2>Summary</h2>{summary}</section>
<section class="plots">{}</section>
<section class="card wide">{rows}</section>
<footer>Generated by wip-report {}. Self-contained: no network access needed.</footer>"#,
        runs.len(),
        esc(&methods.join(", ")),
        overlay.join("\n"),
        env!("CARGO_PKG_VERSION"),
    );
    page("WIP pendulum study", &body, &[LAYOUT_JS])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(method: &str, h: f64, n: usize) -> PendulumRunData {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        PendulumRunData {
            method: method.into(),
            h,
            qx: t.iter().map(|s| s.sin()).collect(),
            qy: t.iter().map(|s| -s.cos()).collect(),
            energy: t.iter().map(|s| 1e-3 * s).collect(),
            constraint_error: vec![0.0; n],
            t,
        }
    }

    #[test]
    fn every_run_gets_its_figures_and_a_summary_row() {
        let runs = [
            run("RK4", 0.1, 50),
            run("RK4", 0.01, 500),
            run("VI", 0.1, 50),
        ];
        let html = pendulum_report(&runs);
        for id in [
            "fig-overlay-0",
            "fig-overlay-1",
            "fig-run-0-phase",
            "fig-run-2-energy",
            "fig-run-1-constraint",
        ] {
            assert!(html.contains(&format!("id=\"{id}\"")), "missing {id}");
        }
        assert!(!html.contains("fig-overlay-2"));
        // Drift of E = 1e-3 t over 49 steps of 0.1 s is 4.9e-3 (4 significant digits).
        assert!(html.contains("<td>0.004900</td>"), "summary drift missing");
        assert!(!html.contains("src=\"http") && !html.contains("<link"));
    }

    #[test]
    fn mismatched_run_is_reported_not_plotted() {
        let mut bad = run("FEM", 0.01, 20);
        bad.qy.pop();
        let html = pendulum_report(&[bad]);
        assert!(html.contains("qy do not have the 20 entries"));
        assert!(!html.contains("fig-run-0-phase"));
    }
}
