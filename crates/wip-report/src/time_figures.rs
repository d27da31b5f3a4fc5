//! The plan report's time charts (interactive, see [`crate::chart`]): the
//! planned and applied torques, tilt, rates, heading, tracking errors and
//! energy of the plan and the tracked runs.

use crate::chart::TimeChart;
use crate::html::figure;
use crate::plot::PALETTE;
use crate::report::{column, pose_heading, run_color, Ctx, PLAN_COLOR, WAYPOINT, WAYPOINT_FREE};
use plotters::style::RGBColor;
use wip_format::num::short;

/// The unit of heading errors: the track document's (`wip_format::Track::heading_error`).
pub(crate) const HEADING_ERROR_UNIT: &str = "rad";

/// The plan's line in every chart: black, dashed, drawn over the runs.
fn plan_series(c: TimeChart, name: &str, x: &[f64], y: &[f64]) -> TimeChart {
    c.series(name, x, y, PLAN_COLOR)
        .dashed()
        .on_top()
        .line_width(2)
}

impl<S> Ctx<'_, S> {
    /// Add run `i`'s series `y` over `x` to `c`: its colour, toggled with the
    /// run, off the y axis's fit and crossed at the fall when it fell while
    /// another run stayed up.
    fn run_chart(&self, c: TimeChart, i: usize, name: &str, x: &[f64], y: &[f64]) -> TimeChart {
        let tr = &self.tracks[i];
        let color = run_color(i);
        let mut c = c.series(name, x, y, color).run(i);
        if tr.metrics.fell {
            if self.some_stayed_up() {
                c = c.off_range();
            }
            let at = tr.metrics.fell_at.unwrap_or(f64::NAN);
            // The value at the fall: the last finite one at or before it.
            let last = x
                .iter()
                .zip(y)
                .rfind(|(&t, v)| v.is_finite() && (at.is_nan() || t <= at + 1e-9));
            if let Some((&t, &v)) = last {
                c = c.mark(t, v, color);
            }
        }
        c
    }
}

/// The planned torques and, with tracked runs, the applied ones. The axes fit
/// the torques (not ±τmax), and torques above τmax are marked.
pub(crate) fn control_figures<S>(ctx: &Ctx<S>, figs: &mut Vec<String>) {
    let n = ctx.plan.controls.len();
    let plan = ctx.plan;
    let tracks = ctx.tracks;
    let t = &plan.t;
    let tau_max = plan.bounds.tau_max;
    let tu = &t[..n];
    let mut controls = TimeChart::new("fig-controls", "Planned wheel torques", "t [s]", "τ [N m]")
        .fit_data()
        .series(
            "τ1 (left)",
            tu,
            &plan.controls.iter().map(|u| u[0]).collect::<Vec<_>>(),
            PALETTE[0],
        )
        .series(
            "τ2 (right)",
            tu,
            &plan.controls.iter().map(|u| u[1]).collect::<Vec<_>>(),
            PALETTE[1],
        )
        .hline(tau_max, &format!("+τmax = {} N m", short(tau_max)))
        .hline(-tau_max, &format!("−τmax = {} N m", short(tau_max)));
    let (vt, vu) = above_bound(
        tu,
        plan.controls.iter().map(|u| u[0].abs().max(u[1].abs())),
        tau_max,
    );
    if !vt.is_empty() {
        controls = controls.points(
            &format!("above τmax ({} nodes)", vt.len()),
            &vt,
            &vu,
            VIOLATION,
        );
    }
    figs.push(controls.to_html());

    if tracks.iter().any(|tr| !tr.controls.is_empty()) {
        figs.push(applied_torques(ctx, tau_max));
    }
}

/// The tracked runs' applied torques against ±τmax, those above it marked:
/// both wheels of up to two runs, beyond that the larger |τ| of each run.
fn applied_torques<S>(ctx: &Ctx<S>, tau_max: f64) -> String {
    let tracks = ctx.tracks;
    // Both wheels of up to two runs; beyond that the larger |τ| of each run
    // (what matters against the bound), so the legend stays readable.
    let both = tracks.len() <= 2;
    let title = if both {
        "Applied torques (tracked runs)"
    } else {
        "Applied torques (tracked runs): max(|τ1|, |τ2|)"
    };
    let mut applied = TimeChart::new("fig-applied", title, "t [s]", "τ [N m]").fit_data();
    let mut over: (Vec<f64>, Vec<f64>) = Default::default();
    let mut who = Vec::new();
    for (i, (tr, label)) in tracks.iter().zip(&ctx.legend).enumerate() {
        let m = tr.controls.len().min(tr.t.len());
        let tt = &tr.t[..m];
        let u = &tr.controls[..m];
        if both {
            applied = ctx.run_chart(
                applied,
                i,
                &format!("{label} τ1"),
                tt,
                &u.iter().map(|u| u[0]).collect::<Vec<_>>(),
            );
            applied = ctx
                .run_chart(
                    applied,
                    i,
                    &format!("{label} τ2"),
                    tt,
                    &u.iter().map(|u| u[1]).collect::<Vec<_>>(),
                )
                .dashed();
        } else {
            applied = ctx.run_chart(
                applied,
                i,
                label,
                tt,
                &u.iter()
                    .map(|u| u[0].abs().max(u[1].abs()))
                    .collect::<Vec<_>>(),
            );
        }
        let above = above_index(tt, u, tau_max);
        if !above.is_empty() {
            let larger = |k: usize| {
                if u[k][0].abs() >= u[k][1].abs() {
                    u[k][0]
                } else {
                    u[k][1]
                }
            };
            let peak = above.iter().map(|&k| larger(k).abs()).fold(0.0, f64::max);
            who.push((i + 1, peak));
            for k in above {
                over.0.push(tt[k]);
                // At the wheel's signed torque when both wheels are drawn.
                over.1.push(if both { larger(k) } else { larger(k).abs() });
            }
        }
    }
    applied = applied.hline(tau_max, &format!("+τmax = {} N m", short(tau_max)));
    if both {
        applied = applied.hline(-tau_max, &format!("−τmax = {} N m", short(tau_max)));
    }
    if !who.is_empty() {
        applied = applied.points(&violators(&who), &over.0, &over.1, VIOLATION);
    }
    applied.to_html()
}

/// The legend of the torques above τmax: the runs and their peaks, or with
/// more than three runs their number and the worst.
fn violators(who: &[(usize, f64)]) -> String {
    if who.len() <= 3 {
        let list: Vec<String> = who
            .iter()
            .map(|(k, p)| format!("#{k} ({} N m)", short(*p)))
            .collect();
        format!("above τmax: {}", list.join(", "))
    } else {
        let (k, p) = who
            .iter()
            .copied()
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        format!(
            "above τmax: {} runs, the worst #{k} ({} N m)",
            who.len(),
            short(p)
        )
    }
}

/// The colour of bound violations.
const VIOLATION: RGBColor = RGBColor(255, 0, 0);

/// The times and values of `values` above `bound` (by more than rounding).
fn above_bound(t: &[f64], values: impl Iterator<Item = f64>, bound: f64) -> (Vec<f64>, Vec<f64>) {
    t.iter()
        .zip(values)
        .filter(|(_, v)| *v > bound * (1.0 + 1e-9))
        .map(|(&t, v)| (t, v))
        .unzip()
}

/// The indices of the torques whose larger wheel is above `bound`.
fn above_index(t: &[f64], u: &[[f64; 2]], bound: f64) -> Vec<usize> {
    (0..t.len().min(u.len()))
        .filter(|&k| u[k][0].abs().max(u[k][1].abs()) > bound * (1.0 + 1e-9))
        .collect()
}

/// Tilt, rates and heading of the plan and the runs; the tracking errors.
pub(crate) fn state_figures<S>(ctx: &Ctx<S>, figs: &mut Vec<String>) {
    let plan = ctx.plan;
    let tracks = ctx.tracks;
    let t = &plan.t;
    let bounds = plan.bounds;
    let mut tilt = plan_series(
        TimeChart::new("fig-tilt", "Tilt", "t [s]", "α [rad]"),
        "plan",
        t,
        &column(&plan.states, 3),
    );
    for (i, (tr, label)) in tracks.iter().zip(&ctx.legend).enumerate() {
        tilt = ctx.run_chart(tilt, i, label, &tr.t, &column(&tr.states, 3));
    }
    tilt = tilt
        .hline(
            bounds.alpha_max,
            &format!("+αmax = {} rad", short(bounds.alpha_max)),
        )
        .hline(
            -bounds.alpha_max,
            &format!("−αmax = {} rad", short(bounds.alpha_max)),
        );
    figs.push(tilt.to_html());

    let rates = TimeChart::new(
        "fig-rates",
        "Planned tilt and wheel rates",
        "t [s]",
        "rate [rad/s]",
    )
    .series("vα", t, &column(&plan.states, 6), PALETTE[0])
    .series("vφ1 (left)", t, &column(&plan.states, 7), PALETTE[1])
    .series("vφ2 (right)", t, &column(&plan.states, 8), PALETTE[2])
    .hline(bounds.v_max, &format!("+ν = {} rad/s", short(bounds.v_max)))
    .hline(
        -bounds.v_max,
        &format!("−ν = {} rad/s", short(bounds.v_max)),
    );
    figs.push(rates.to_html());

    let heading = {
        let mut p = plan_series(
            TimeChart::new("fig-heading", "Heading", "t [s]", "θ [rad]"),
            "plan",
            t,
            &column(&plan.states, 2),
        );
        for (i, (tr, label)) in tracks.iter().zip(&ctx.legend).enumerate() {
            p = ctx.run_chart(p, i, label, &tr.t, &column(&tr.states, 2));
        }
        let (pinned, free): (Vec<&wip_format::NodePose>, Vec<_>) =
            plan.waypoints.iter().partition(|w| w.theta.is_some());
        let wt: Vec<f64> = pinned.iter().map(|w| w.t).collect();
        let wth: Vec<f64> = pinned.iter().map(|w| pose_heading(plan, w)).collect();
        p = p.points("waypoint headings", &wt, &wth, WAYPOINT);
        if !free.is_empty() {
            let ft: Vec<f64> = free.iter().map(|w| w.t).collect();
            let fth: Vec<f64> = free.iter().map(|w| pose_heading(plan, w)).collect();
            p = p.points(
                "free waypoint headings (the plan's)",
                &ft,
                &fth,
                WAYPOINT_FREE,
            );
        }
        p
    };
    figs.push(heading.to_html());

    if !tracks.is_empty() {
        let mut pos = TimeChart::new(
            "fig-position-error",
            "Tracking: position error",
            "t [s]",
            "|Δ(x, y)| [m]",
        );
        // In the track document's unit, as in the tracking table.
        let mut head = TimeChart::new(
            "fig-heading-error",
            "Tracking: heading error",
            "t [s]",
            &format!("Δθ [{HEADING_ERROR_UNIT}]"),
        );
        for (i, (tr, label)) in tracks.iter().zip(&ctx.legend).enumerate() {
            if !tr.position_error.is_empty() {
                pos = ctx.run_chart(pos, i, label, &tr.t, &tr.position_error);
            }
            if !tr.heading_error.is_empty() {
                head = ctx.run_chart(head, i, label, &tr.t, &tr.heading_error);
            }
        }
        figs.push(pos.to_html());
        figs.push(head.to_html());
    }
}

/// The total energy (from `wip_model::Model::energy`) of the plan and the runs.
pub(crate) fn energy_figure<S>(ctx: &Ctx<S>, figs: &mut Vec<String>) {
    let plan = ctx.plan;
    let tracks = ctx.tracks;
    let t = &plan.t;
    // The energy from the model itself (`wip_model::Model::energy`).
    match wip_model::Model::new(plan.params) {
        Ok(ep) => {
            let e: Vec<f64> = plan.states.iter().map(|s| ep.energy(s)).collect();
            let mut p = plan_series(
                TimeChart::new(
                    "fig-energy",
                    "Total energy ½vᵀM(α)v + mb·b·g·cos α",
                    "t [s]",
                    "E [J]",
                ),
                "plan",
                t,
                &e,
            );
            for (i, (tr, label)) in tracks.iter().zip(&ctx.legend).enumerate() {
                let e: Vec<f64> = tr.states.iter().map(|s| ep.energy(s)).collect();
                p = ctx.run_chart(p, i, label, &tr.t, &e);
            }
            figs.push(p.to_html());
        }
        Err(e) => figs.push(figure(
            "fig-energy",
            Err(format!("the energy cannot be computed: {e}")),
        )),
    }
}
