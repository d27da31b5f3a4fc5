//! The plan report: one self-contained HTML page for a plan and the
//! closed-loop runs tracked over it.

use crate::html::{
    decimate_indices, embed_json, esc, figure, grid_table, kv_table, num, opt_num, page_styled,
    round5, LAYOUT_JS,
};
use crate::plot::{LinePlot, Pose, PALETTE};
use crate::time_figures::{control_figures, energy_figure, state_figures, HEADING_ERROR_UNIT};
use crate::ReportError;
use plotters::style::RGBColor;
use serde_json::json;
use std::fmt::Write as _;
use wip_format::num::short;
use wip_format::{Plan, Track};
use wip_model::state::{NX, X, Y};

/// The animation: a 2-D canvas with its own perspective projection.
const ANIM_JS: &str = include_str!("../assets/anim.js");
/// uPlot (MIT, `assets/vendor/uPlot.LICENSE`), which draws the time charts.
const UPLOT_JS: &str = include_str!("../assets/vendor/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../assets/vendor/uPlot.min.css");
/// The time charts: zoom, run toggles (assets/charts.js).
const CHARTS_JS: &str = include_str!("../assets/charts.js");

/// Frames embedded per run for the animation (linearly interpolated in the page).
const MAX_FRAMES: usize = 2000;
/// Points per plotted series (LinePlot thins beyond this, keeping extremes).
const MAX_PLOT_POINTS: usize = 1500;
/// Size of the time plots [px].
const PLOT_W: u32 = 600;
const PLOT_H: u32 = 330;
/// Colours of the pinned poses, shared with the 3-D view (assets/anim.js).
const START: RGBColor = RGBColor(0x2f, 0x85, 0x5a);
const GOAL: RGBColor = RGBColor(0xc5, 0x30, 0x30);
pub(crate) const WAYPOINT: RGBColor = RGBColor(0x6b, 0x46, 0xc1);
/// Waypoints whose heading is free: drawn with the plan's heading, lighter.
pub(crate) const WAYPOINT_FREE: RGBColor = RGBColor(0xa9, 0x8e, 0xe0);
/// Obstacles (the discs), their robot-radius margin, and where the clearance binds.
const OBSTACLE: RGBColor = RGBColor(0x4a, 0x55, 0x68);
const MARGIN: RGBColor = RGBColor(0xa0, 0xae, 0xc0);
/// The other starts' answers of a multi-start, faint under the plan.
const CANDIDATE: RGBColor = RGBColor(0xcb, 0xd2, 0xdc);
const CLEARANCE_ACTIVE: RGBColor = RGBColor(0xdd, 0x6b, 0x20);
/// A node's clearance at most this (m) counts as active in the report.
const ACTIVE_CLEARANCE: f64 = 1e-4;
/// Size of the XY plot's axes area [px] (its legend goes below).
const XY_W: u32 = 460;
const XY_H: u32 = 520;

/// How much larger than life the animation draws the robot: the nice number
/// (1, 2, 3, 5 × 10^k, at least 1) closest below the factor that makes the
/// robot's height (`rw + 2b`) a sixth of the scene's extent `extent` (m).
pub fn robot_scale(rw: f64, b: f64, extent: f64) -> f64 {
    let height = rw + 2.0 * b;
    let target = extent / 6.0 / height;
    if !(target.is_finite() && target > 1.0) {
        return 1.0;
    }
    let decade = 10f64.powf(target.log10().floor());
    let mut best = decade;
    for m in [1.0, 2.0, 3.0, 5.0] {
        if m * decade <= target * (1.0 + 1e-12) {
            best = m * decade;
        }
    }
    best
}

/// Component `i` of every state.
pub(crate) fn column(states: &[[f64; NX]], i: usize) -> Vec<f64> {
    states.iter().map(|s| s[i]).collect()
}

/// The bounding box `(xmin, xmax, ymin, ymax)` of the plan, tracks and waypoints.
fn scene_box<S>(plan: &Plan<S>, tracks: &[Track]) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut add = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
        }
    };
    plan.states.iter().for_each(|s| add(s[0], s[1]));
    plan.waypoints.iter().for_each(|w| add(w.x, w.y));
    let margin = plan.robot_radius.unwrap_or(0.0);
    for o in &plan.obstacles {
        let r = o.radius + margin;
        add(o.x - r, o.y - r);
        add(o.x + r, o.y + r);
    }
    tracks
        .iter()
        .flat_map(|t| &t.states)
        .for_each(|s| add(s[0], s[1]));
    b
}

fn svg(plot: LinePlot) -> Result<Result<String, String>, ReportError> {
    Ok(Ok(plot.max_points(MAX_PLOT_POINTS).to_svg()?))
}

/// The run's animation frames: times and `[x, y, θ, α, φ1, φ2]`, decimated and rounded.
fn frames(t: &[f64], states: &[[f64; NX]]) -> serde_json::Value {
    let idx = decimate_indices(t.len().min(states.len()), MAX_FRAMES);
    let ts: Vec<f64> = idx.iter().map(|&i| round5(t[i])).collect();
    let qs: Vec<Vec<f64>> = idx
        .iter()
        .map(|&i| states[i][..6].iter().map(|&x| round5(x)).collect())
        .collect();
    json!({ "t": ts, "q": qs })
}

/// Build the HTML page of a plan and the closed-loop runs over it.
///
/// The page holds: the XY path (waypoints with heading arrows, start, goal,
/// tracked paths), a 3-D animation of the plan with the selected tracked run as
/// a ghost (play/pause, time slider, speed 0.25x–4x, follow/orbit camera, drag
/// to orbit, wheel to zoom; `?autoplay=1` starts it, `?t=SECONDS` sets the
/// time), the solve report and waypoint tables, the tracking metrics, and plots
/// of the controls (±τmax), tilt (±αmax), rates (±ν), tracking errors and
/// energy against time. Every series is drawn from the inputs as given.
pub fn plan_report<S>(plan: &Plan<S>, tracks: &[Track]) -> Result<String, ReportError> {
    for (i, track) in tracks.iter().enumerate() {
        check_same_plan(plan, track).map_err(|reason| ReportError::OtherPlan {
            index: i + 1,
            label: track.label(),
            reason,
        })?;
    }
    let ctx = Ctx::new(plan, tracks);
    let fig_xy = xy_figure(&ctx)?;
    let mut figs = Vec::new();
    control_figures(&ctx, &mut figs);
    state_figures(&ctx, &mut figs);
    energy_figure(&ctx, &mut figs);
    convergence_figure(&ctx, &mut figs)?;
    timing_figure(&ctx, &mut figs)?;
    let solve_table = solve_table(&ctx);
    let wp_table = waypoint_table(&ctx);
    let track_table = tracking_table(&ctx);
    let (data, scale) = animation_data(&ctx);
    let labels = &ctx.labels;
    let n = plan.controls.len();
    let t_end = plan.t.last().copied().unwrap_or(0.0);
    let track_select = if tracks.is_empty() {
        String::new()
    } else {
        let mut s =
            String::from("<label>ghost <select id=\"ghost\"><option value=\"-1\">none</option>");
        for (i, l) in labels.iter().enumerate() {
            s.push_str(&format!(
                "<option value=\"{i}\"{}>{}</option>",
                if i == 0 { " selected" } else { "" },
                esc(l)
            ));
        }
        s.push_str("</select></label>");
        s
    };
    let subtitle = format!(
        "{} · {} model · N = {n}, {}, T = {} s · {} waypoint(s) · {} tracked run(s)",
        status_text(plan),
        esc(plan.model.name()),
        steps_text(plan),
        num(t_end),
        plan.waypoints.len(),
        tracks.len()
    );
    let body = format!(
        r#"<header><h1>Wheeled inverted pendulum — plan report</h1><p class="sub">{subtitle}</p></header>
<section class="row">
<div class="card anim-card" id="anim-card">
<canvas id="anim" width="740" height="460" data-frame="0" data-time="0" data-playing="0"></canvas>
<div class="controls">
<button id="play" type="button">▶ Play</button>
<input id="slider" type="range" min="0" max="1000" value="0" step="1" aria-label="time">
<span id="tlabel" class="mono">t = 0.00 s</span>
<label>speed <select id="speed"><option value="0.25">0.25×</option><option value="0.5">0.5×</option><option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option></select></label>
<button id="camera" type="button">camera: orbit</button>
{track_select}
</div>
<p class="note">3-D view: the robot (blue) follows the plan{ghost_note}. The robot is drawn <b id="scale-note">{scale}×</b> larger than life so it can be seen on the path; positions, headings, tilt and wheel angles are to scale. Drag to orbit, wheel to zoom; <i>camera</i> switches between orbiting the scene and following the robot. Keys (click the view first): space play/pause, ←/→ step 0.1 s, c camera.</p>
</div>
{fig_xy}
</section>
<section class="row">
<div class="card table-card"><h2>Solve report</h2>{solve_table}</div>
<div class="card table-card"><h2>Waypoints</h2>{wp_table}</div>
</section>
<section class="row">
<div class="card table-card"><h2>Tracking metrics</h2>{track_table}</div>
</section>
{toggles}
<section class="plots">
{figs}
</section>
<footer>Generated by wip-report {version}. Self-contained: no network access needed.</footer>
<script type="application/json" id="wip-data">{data}</script>"#,
        ghost_note = if tracks.is_empty() {
            ""
        } else {
            "; the orange ghost is the selected tracked run"
        },
        figs = figs.join("\n"),
        toggles = run_toggles(&ctx),
        version = env!("CARGO_PKG_VERSION"),
        data = embed_json(&data),
    );
    Ok(page_styled(
        "WIP plan report",
        &body,
        &[UPLOT_CSS],
        &[UPLOT_JS, CHARTS_JS, ANIM_JS, LAYOUT_JS],
    ))
}

/// The run toggles above the time charts: one checkbox per run (in its
/// colour), all, none, and a reset of the charts' time window.
fn run_toggles<S>(ctx: &Ctx<S>) -> String {
    let mut s = String::from(
        "<section class=\"card run-toggles\" id=\"run-toggles\"><b>Time charts</b>: drag across \
         a chart to zoom every chart to that time window, double-click to reset \
         <button type=\"button\" data-reset=\"1\">reset zoom</button>",
    );
    if !ctx.tracks.is_empty() {
        s.push_str(
            "; runs shown <button type=\"button\" data-all=\"1\">all</button> \
             <button type=\"button\" data-all=\"0\">none</button><div class=\"toggles\">",
        );
        for (i, label) in ctx.labels.iter().enumerate() {
            let c = run_color(i);
            let _ = write!(
                s,
                "<label><input type=\"checkbox\" data-run=\"{i}\" checked>\
                 <span class=\"swatch\" style=\"background:#{:02x}{:02x}{:02x}\"></span>{}</label>",
                c.0,
                c.1,
                c.2,
                esc(label)
            );
        }
        s.push_str("</div>");
    }
    s.push_str("</section>");
    s
}

/// The plan's step in words: `h = 0.05 s`, or each segment's when its
/// segments were timed apart.
fn steps_text<S>(plan: &Plan<S>) -> String {
    if plan.segments.is_empty() {
        format!("h = {} s", num(plan.h))
    } else {
        let hs: Vec<String> = plan.segments.iter().map(|s| num(s.h)).collect();
        format!("h = {} s by segment", hs.join(", "))
    }
}

/// Whether `track` followed `plan`: the same step, and its reference at
/// every plan node it reached is the plan's position there (a run of another
/// plan was drawn over this one's path without a word).
fn check_same_plan<S>(plan: &Plan<S>, track: &Track) -> Result<(), String> {
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
    if !same(track.h, plan.h) {
        return Err(format!(
            "its plan step is {} s, this plan's {} s",
            short(track.h),
            short(plan.h)
        ));
    }
    let sub = track.plant_substeps.max(1);
    let steps = plan.states.len().saturating_sub(1);
    if track.reference.len() > steps * sub + 1 {
        return Err(format!(
            "its reference has {} samples, more than this plan's {steps} steps of {sub} substeps",
            track.reference.len(),
        ));
    }
    for (k, state) in plan.states.iter().enumerate() {
        let Some(r) = track.reference.get(k * sub) else {
            break;
        };
        if !(same(r[X], state[X]) && same(r[Y], state[Y])) {
            return Err(format!(
                "at t = {} s its reference is at ({}, {}), this plan at ({}, {})",
                short(plan.t[k]),
                short(r[X]),
                short(r[Y]),
                short(state[X]),
                short(state[Y])
            ));
        }
    }
    Ok(())
}

/// What every section of the plan page reads: the inputs and the runs' names.
pub(crate) struct Ctx<'a, S> {
    pub(crate) plan: &'a Plan<S>,
    pub(crate) tracks: &'a [Track],
    /// Full run names (`#1 push (tvlqr, seed 0)`), never cut, for the tables and the legends.
    pub(crate) labels: Vec<String>,
    /// The legend names: the full name, with the fall when the run fell.
    pub(crate) legend: Vec<String>,
}

impl<'a, S> Ctx<'a, S> {
    fn new(plan: &'a Plan<S>, tracks: &'a [Track]) -> Self {
        let labels: Vec<String> = tracks
            .iter()
            .enumerate()
            .map(|(i, tr)| format!("#{} {}", i + 1, tr.label()))
            .collect();
        let legend = tracks
            .iter()
            .zip(&labels)
            .map(|(tr, l)| match (tr.metrics.fell, tr.metrics.fell_at) {
                (true, Some(at)) => format!("{l}: FELL at {} s ✕", short(at)),
                (true, None) => format!("{l}: FELL ✕"),
                _ => l.clone(),
            })
            .collect();
        Ctx {
            plan,
            tracks,
            labels,
            legend,
        }
    }

    /// Whether some run stayed up (then the fallen ones do not set the axes).
    pub(crate) fn some_stayed_up(&self) -> bool {
        self.tracks.iter().any(|t| !t.metrics.fell)
    }

    /// Add run `i`'s series `y` over `x` to `p`: its colour, cut off the scale
    /// and crossed at the fall when it fell while another run stayed up.
    fn run_series(&self, p: LinePlot, i: usize, name: &str, x: &[f64], y: &[f64]) -> LinePlot {
        let tr = &self.tracks[i];
        let color = run_color(i);
        let mut p = p.series(name, x, y).color(color);
        if tr.metrics.fell {
            if self.some_stayed_up() {
                p = p.off_range();
            }
            let at = tr.metrics.fell_at.unwrap_or(f64::NAN);
            // The value at the fall: the last finite one at or before it.
            // (With no known fall time, the last finite value.)
            let last = x
                .iter()
                .zip(y)
                .rfind(|(&t, v)| v.is_finite() && (at.is_nan() || t <= at + 1e-9));
            if let Some((&t, &v)) = last {
                p = p.mark(t, v, color);
            }
        }
        p
    }
}

/// The colour of run `i` in every plot and table (the plan is black).
pub(crate) fn run_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The plan's line in every plot: black, dashed, drawn over the runs.
pub(crate) const PLAN_COLOR: RGBColor = RGBColor(20, 20, 20);

fn plan_series(p: LinePlot, name: &str, x: &[f64], y: &[f64]) -> LinePlot {
    p.series(name, x, y)
        .color(PLAN_COLOR)
        .dashed()
        .on_top()
        .line_width(2)
}

/// A time plot of the report: its size, the legend below the axes.
fn time_plot(title: &str, x_label: &str, y_label: &str) -> LinePlot {
    LinePlot::new(title, x_label, y_label)
        .size(PLOT_W, PLOT_H)
        .legend_below()
}

/// The XY path: the plan, the tracked paths, the pinned poses with their headings.
fn xy_figure<S>(ctx: &Ctx<S>) -> Result<String, ReportError> {
    let plan = ctx.plan;
    let xs = |states: &[[f64; NX]]| column(states, 0);
    let ys = |states: &[[f64; NX]]| column(states, 1);
    let mut p = LinePlot::new("Path in the plane", "x [m]", "y [m]")
        .size(XY_W, XY_H)
        .equal_aspect()
        .legend_below()
        // Paths are not thinned: a min/max subsequence would cut their corners.
        .max_points(usize::MAX);
    if !plan.obstacles.is_empty() {
        p = obstacle_series(p, plan);
    }
    if let Some(search) = &plan.search {
        p = candidate_series(p, search);
    }
    // The plan over the runs, dashed, so that neither hides the other.
    p = plan_series(p, "plan", &xs(&plan.states), &ys(&plan.states)).line_width(3);
    if !plan.obstacles.is_empty() {
        let (ax, ay) = active_clearance_nodes(plan);
        p = p
            .points("clearance active (within 0.1 mm)", &ax, &ay)
            .color(CLEARANCE_ACTIVE)
            .on_top();
    }
    for (i, (tr, label)) in ctx.tracks.iter().zip(&ctx.legend).enumerate() {
        p = ctx.run_series(p, i, label, &xs(&tr.states), &ys(&tr.states));
    }
    let nw = plan.waypoints.len();
    // waypoints, start, goal, waypoints with a free heading (drawn with the plan's)
    let mut groups: [Vec<Pose>; 4] = Default::default();
    for (i, w) in plan.waypoints.iter().enumerate() {
        let (group, name) = match i {
            0 => (1, "start".to_string()),
            i if i + 1 == nw => (2, "goal".to_string()),
            i if w.theta.is_none() => (3, format!("wp {i}")),
            i => (0, format!("wp {i}")),
        };
        let free = if w.theta.is_none() { ", θ free" } else { "" };
        groups[group].push(Pose {
            x: w.x,
            y: w.y,
            theta: pose_heading(plan, w),
            label: format!("{name} ({} s{free})", num_short(w.t)),
        });
    }
    let [wps, start, goal, free] = groups;
    let mut p = p.poses("waypoint, heading", WAYPOINT, wps);
    if !free.is_empty() {
        p = p.poses("waypoint, free heading (the plan's)", WAYPOINT_FREE, free);
    }
    let p = p.poses("start", START, start).poses("goal", GOAL, goal);
    Ok(figure("fig-xy", Ok(p.to_svg()?)))
}

/// The paths the other starts of a multi-start reached (one faint series,
/// broken between paths); nothing when no other start reached a solve.
fn candidate_series(p: LinePlot, search: &wip_format::Search) -> LinePlot {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let others = search
        .starts
        .iter()
        .enumerate()
        .filter(|(i, s)| search.winner != Some(*i) && !s.path.is_empty());
    let mut count = 0;
    for (_, s) in others {
        x.extend(s.path.iter().map(|q| q[0]));
        y.extend(s.path.iter().map(|q| q[1]));
        x.push(f64::NAN);
        y.push(f64::NAN);
        count += 1;
    }
    if count == 0 {
        return p;
    }
    p.series(
        &format!(
            "answers of the other starts ({count} of {})",
            search.starts.len()
        ),
        &x,
        &y,
    )
    .color(CANDIDATE)
    .line_width(1)
    .keep_labels_off()
}

/// The obstacles' outlines (one series, broken between discs) and their
/// robot-radius margins (dashed): the robot's centre stays outside the margin.
fn obstacle_series<S>(p: LinePlot, plan: &Plan<S>) -> LinePlot {
    let margin = plan.robot_radius.unwrap_or(0.0);
    let circles = |extra: f64| {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for o in &plan.obstacles {
            for i in 0..=72 {
                let a = std::f64::consts::TAU * i as f64 / 72.0;
                x.push(o.x + (o.radius + extra) * a.cos());
                y.push(o.y + (o.radius + extra) * a.sin());
            }
            x.push(f64::NAN);
            y.push(f64::NAN);
        }
        (x, y)
    };
    let (ox, oy) = circles(0.0);
    let (mx, my) = circles(margin);
    p.series("obstacles", &ox, &oy)
        .color(OBSTACLE)
        .line_width(2)
        .keep_labels_off()
        .series(
            &format!("obstacle + robot radius {} m", num_short(margin)),
            &mx,
            &my,
        )
        .color(MARGIN)
        .dashed()
        .keep_labels_off()
}

/// The plan's nodes (and step midpoints) whose clearance from an obstacle
/// is within [`ACTIVE_CLEARANCE`].
fn active_clearance_nodes<S>(plan: &Plan<S>) -> (Vec<f64>, Vec<f64>) {
    let margin = plan.robot_radius.unwrap_or(0.0);
    plan.clearance_points()
        .filter(|&(x, y, _)| {
            plan.obstacles
                .iter()
                .any(|o| o.clearance(x, y, margin) <= ACTIVE_CLEARANCE)
        })
        .map(|(x, y, _)| (x, y))
        .unzip()
}

/// The control period is drawn in the solve-time histogram when it is at
/// most this many times the slowest step's time (else it is named only).
const PERIOD_SHOWN_WITHIN: f64 = 3.0;

/// The step solve times of the `nmpc` runs: a histogram per run (its
/// counts as a step line over the bins, in ms) against the control period.
fn timing_figure<S>(ctx: &Ctx<S>, figs: &mut Vec<String>) -> Result<(), ReportError> {
    let timed: Vec<(usize, &wip_format::Timing)> = ctx
        .tracks
        .iter()
        .enumerate()
        .filter_map(|(i, t)| t.timing.as_ref().map(|timing| (i, timing)))
        .collect();
    if timed.is_empty() {
        return Ok(());
    }
    let mut p = time_plot(
        "nmpc: step solve times against the control period",
        "solve time of one step (ms)",
        "steps",
    );
    let mut top = 1.0f64;
    // The slowest step's bin end (ms): the x axis spans the occupied bins,
    // whatever range the document's bins cover.
    let mut slowest = 0.0f64;
    for &(i, t) in &timed {
        let h = &t.histogram;
        let (mut x, mut y) = (Vec::new(), Vec::new());
        let occupied: Vec<usize> = (0..h.counts.len().min(h.edges.len().saturating_sub(1)))
            .filter(|&b| h.counts[b] > 0)
            .collect();
        if let (Some(&first), Some(&last)) = (occupied.first(), occupied.last()) {
            x.push(1e3 * h.edges[first]);
            y.push(0.0);
            for b in first..=last {
                let (a, e) = (1e3 * h.edges[b], 1e3 * h.edges[b + 1]);
                let c = h.counts[b] as f64;
                x.extend([a, e]);
                y.extend([c, c]);
                top = top.max(c);
            }
            x.push(1e3 * h.edges[last + 1]);
            y.push(0.0);
            slowest = slowest.max(1e3 * h.edges[last + 1]);
        }
        let s = &t.step_solve_seconds;
        let name = format!(
            "{}: median {:.2} ms, p99 {:.2} ms, max {:.2} ms, {} misses ({} waiting for a core), {} out of budget ({} fell back)",
            ctx.labels[i],
            1e3 * s.median,
            1e3 * s.p99,
            1e3 * s.max,
            t.deadline_misses,
            t.deadline_misses_waiting,
            t.fallback_steps,
            t.fallback_steps.saturating_sub(t.approximate_steps)
        );
        p = p.series(&name, &x, &y).color(run_color(i));
    }
    let periods: Vec<f64> = timed.iter().map(|(_, t)| 1e3 * t.control_period).collect();
    for (j, period) in periods.iter().enumerate() {
        if periods[..j].iter().any(|q| (q - period).abs() < 1e-12) {
            continue;
        }
        // A deadline far beyond the slowest step would squash the bins: named, not drawn.
        let far = *period > PERIOD_SHOWN_WITHIN * slowest && slowest > 0.0;
        let name = if far {
            format!(
                "control period {period:.1} ms (the deadline; off the scale, {:.0}× the slowest step)",
                period / slowest
            )
        } else {
            format!("control period {period:.1} ms (the deadline)")
        };
        let (px, py): (&[f64], &[f64]) = if far {
            (&[], &[])
        } else {
            (&[*period, *period], &[0.0, top])
        };
        p = plan_series(p, &name, px, py).dashed();
    }
    figs.push(figure("fig-step-times", svg(p)?));
    Ok(())
}

/// IPOPT's convergence, when the plan has its iterate history.
fn convergence_figure<S>(ctx: &Ctx<S>, figs: &mut Vec<String>) -> Result<(), ReportError> {
    let plan = ctx.plan;
    if !plan.history.iter.is_empty() {
        let h = &plan.history;
        let iter: Vec<f64> = h.iter.iter().map(|&i| i as f64).collect();
        let p = time_plot(
            "Convergence of the solve",
            "IPOPT iteration",
            "infeasibility, μ (IPOPT's scaled NLP)",
        )
        .log_y()
        .series("primal infeasibility (max |c(z)|)", &iter, &h.inf_pr)
        .series("dual infeasibility (KKT stationarity)", &iter, &h.inf_du)
        .series("barrier parameter μ", &iter, &h.mu);
        figs.push(figure("fig-convergence", svg(p)?));
    }
    Ok(())
}

/// The solve report: status, diagnosis, iterations, times, residuals, model, bounds, versions.
fn solve_table<S>(ctx: &Ctx<S>) -> String {
    let plan = ctx.plan;
    let n = plan.controls.len();
    let t_end = plan.t.last().copied().unwrap_or(0.0);
    let bounds = plan.bounds;
    // Tables.
    let solved = plan.converged;
    let status = format!(
        "<span class=\"badge {}\">{}</span>",
        if solved { "ok" } else { "bad" },
        esc(&plan.status.to_string())
    );
    // Sorted by name, as the page always listed them.
    let v = &plan.versions;
    let versions = [("ipopt", &v.ipopt), ("wip", &v.wip)]
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| format!("{} {}", esc(k), esc(v)))
        .collect::<Vec<_>>()
        .join(", ");
    let mut rows: Vec<(&str, String)> = vec![("status", status)];
    if let Some(m) = Some(&plan.message).filter(|m| !m.trim().is_empty()) {
        rows.push(("diagnosis", esc(m)));
    }
    rows.extend([
        ("iterations", plan.iterations.to_string()),
        ("solve time [s]", num(plan.solve_seconds)),
        ("in model functions [s]", num(plan.function_seconds)),
        // The spec's weights decide the objective: (19) by default.
        ("objective", num(plan.objective)),
        (
            "max dynamics residual",
            opt_num(Some(plan.max_dynamics_residual).filter(|v| !v.is_nan())),
        ),
        (
            "max bound violation",
            opt_num(Some(plan.max_bound_violation).filter(|v| !v.is_nan())),
        ),
        ("model", esc(plan.model.name())),
    ]);
    if let Some((c, j, k)) = plan.min_clearance() {
        // Which rows IPOPT had, when the solve screened them.
        let screened = plan.screening.as_ref().map_or(String::new(), |s| {
            format!(
                "; IPOPT had {} of the {} clearance rows (those near the path), in {} solve(s)",
                s.rows_solved, s.rows_all, s.rounds
            )
        });
        rows.push((
            "obstacles",
            format!(
                "{} discs, robot radius {} m; smallest clearance {} m (obstacles[{j}], node {k}); \
                 active on {} nodes or midpoints{screened}",
                plan.obstacles.len(),
                num(plan.robot_radius.unwrap_or(0.0)),
                num(c),
                active_clearance_nodes(plan).0.len()
            ),
        ));
    }
    if let Some(h) = plan.hessian {
        rows.push(("Hessian", esc(h.name())));
    }
    if let Some(i) = &plan.init {
        rows.push(("initial guess", esc(&i.to_text())));
    }
    if let Some(scale) = plan.time_scale {
        rows.push((
            "time scale",
            format!(
                "s = {} (free final time): every time of the spec × s, T = {} s instead of {} s",
                num(scale),
                num(t_end),
                num(t_end / scale)
            ),
        ));
    }
    rows.extend([
        (
            "steps",
            format!("N = {n}, {}, T = {} s", steps_text(plan), num(t_end)),
        ),
        (
            "bounds",
            format!(
                "τmax = {} N m, ν = {} rad/s, αmax = {} rad",
                num(bounds.tau_max),
                num(bounds.v_max),
                num(bounds.alpha_max)
            ),
        ),
        ("versions", versions),
    ]);
    kv_table("solve-table", &rows)
}

/// The pinned poses and how far the plan's pose is from each.
fn waypoint_table<S>(ctx: &Ctx<S>) -> String {
    let plan = ctx.plan;
    let t = &plan.t;
    let wp_rows: Vec<Vec<String>> = plan
        .waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| {
            // The plan's pose at the waypoint's node (or the nearest time).
            let k = Some(w.node)
                .filter(|&k| k < plan.states.len())
                .unwrap_or_else(|| nearest(t, w.t));
            let s = plan.states[k];
            let (theta, dtheta) = match w.theta {
                Some(th) => (
                    format!("{:.1}", th.to_degrees()),
                    format!("{:.2}", (s[2] - th).to_degrees()),
                ),
                // A free heading: the plan's own, marked.
                None => (
                    format!(
                        "{:.1} <span class=\"note\">(free: the plan's)</span>",
                        s[2].to_degrees()
                    ),
                    "free".to_string(),
                ),
            };
            let tolerance = match w.tolerance {
                None => "exact".to_string(),
                Some(t) => [
                    t.position.map(|d| format!("{} m", num(d))),
                    t.heading.map(|a| format!("{:.1}°", a.to_degrees())),
                ]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(", "),
            };
            vec![
                i.to_string(),
                num(w.t),
                format!("({}, {})", num(w.x), num(w.y)),
                theta,
                tolerance,
                num((s[0] - w.x).hypot(s[1] - w.y)),
                dtheta,
            ]
        })
        .collect();
    grid_table(
        "waypoint-table",
        &[
            "#",
            "t [s]",
            "(x, y) [m]",
            "θ [°]",
            "tolerance",
            "plan's distance [m]",
            "plan's Δθ [°]",
        ],
        &wp_rows,
    )
}

/// The tracked runs' metrics (or a hint on how to add runs).
fn tracking_table<S>(ctx: &Ctx<S>) -> String {
    let tracks = ctx.tracks;
    let labels = &ctx.labels;
    let tau_max = ctx.plan.bounds.tau_max;
    let track_rows: Vec<Vec<String>> = tracks
        .iter()
        .zip(labels)
        .enumerate()
        .map(|(i, (tr, label))| {
            let m = &tr.metrics;
            let c = run_color(i);
            let swatch = format!(
                "<span class=\"swatch\" style=\"background:#{:02x}{:02x}{:02x}\"></span>",
                c.0, c.1, c.2
            );
            let peak = tr
                .controls
                .iter()
                .flatten()
                .fold(0.0f64, |a, u| a.max(u.abs()));
            // The run's own torque limit where its result records one.
            let limit = tr.actuator.map_or(tau_max, |a| a.tau_max);
            let peak = if peak > limit * (1.0 + 1e-9) {
                format!(
                    "<b class=\"bad-text\">{} (above τmax = {})</b>",
                    short(peak),
                    short(limit)
                )
            } else {
                num(peak)
            };
            let fell = match (m.fell, m.fell_at) {
                (true, Some(at)) => {
                    format!("<b class=\"bad-text\">yes, at {} s</b>", num(at))
                }
                (true, None) => "<b class=\"bad-text\">yes</b>".into(),
                (false, _) => "no".into(),
            };
            vec![
                format!("{swatch}{}", esc(label)),
                num(m.max_position_error),
                num(m.final_position_error),
                num(m.final_heading_error),
                num(m.max_abs_alpha),
                peak,
                fell,
                num(m.control_effort),
            ]
        })
        .collect();
    let final_heading = format!("final heading error [{HEADING_ERROR_UNIT}]");
    if tracks.is_empty() {
        "<p class=\"note\">No tracked runs given (<code>wip report PLAN.json --track RESULT.json</code> adds them).</p>".to_string()
    } else {
        grid_table(
            "tracking-table",
            &[
                "run",
                "max position error [m]",
                "final position error [m]",
                &final_heading,
                "max |α| [rad]",
                "max |τ| [N m]",
                "fell",
                "control effort Σ h|τ|² [N² m² s]",
            ],
            &track_rows,
        )
    }
}

/// The animation's data (robot, scene box, frames, waypoints) and the robot's drawing scale.
fn animation_data<S>(ctx: &Ctx<S>) -> (serde_json::Value, f64) {
    let plan = ctx.plan;
    let tracks = ctx.tracks;
    let labels = &ctx.labels;
    let t = &plan.t;
    // Animation data.
    let bx = scene_box(plan, tracks);
    let extent = (bx.1 - bx.0).max(bx.3 - bx.2).max(1e-3);
    let scale = robot_scale(plan.params.rw, plan.params.b, extent);
    let data = json!({
        "scale": scale,
        "robot": { "rw": plan.params.rw, "dw": plan.params.dw, "b": plan.params.b },
        "box": [bx.0, bx.1, bx.2, bx.3],
        "plan": { "label": "plan", "frames": frames(t, &plan.states) },
        "tracks": tracks.iter().zip(labels).map(|(tr, label)| json!({
            "label": label,
            "fell": tr.metrics.fell,
            "frames": frames(&tr.t, &tr.states),
        })).collect::<Vec<_>>(),
        "waypoints": plan.waypoints.iter().map(|w| json!({
            "t": w.t, "x": w.x, "y": w.y, "theta": w.theta
        })).collect::<Vec<_>>(),
        "obstacles": plan.obstacles.iter().map(|o| json!({
            "x": o.x, "y": o.y, "r": o.radius,
            "margin": o.radius + plan.robot_radius.unwrap_or(0.0),
        })).collect::<Vec<_>>(),
    });
    (data, scale)
}

fn status_text<S>(plan: &Plan<S>) -> String {
    format!("status <b>{}</b>", esc(&plan.status.to_string()))
}

/// A time for a label: one decimal, or more when needed.
fn num_short(t: f64) -> String {
    if (t * 10.0 - (t * 10.0).round()).abs() < 1e-9 {
        format!("{t:.1}")
    } else {
        num(t)
    }
}

/// The heading drawn at a pinned pose: its own, or the plan's at its node when it is free.
pub(crate) fn pose_heading<S>(plan: &Plan<S>, w: &wip_format::NodePose) -> f64 {
    w.theta.unwrap_or_else(|| {
        let k = Some(w.node)
            .filter(|&k| k < plan.states.len())
            .unwrap_or_else(|| nearest(&plan.t, w.t));
        plan.states.get(k).map_or(f64::NAN, |s| s[2])
    })
}

/// Index of the time in `t` nearest to `x`.
fn nearest(t: &[f64], x: f64) -> usize {
    let mut best = 0;
    for (i, &ti) in t.iter().enumerate() {
        if (ti - x).abs() < (t[best] - x).abs() {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_is_nice_and_makes_the_robot_visible() {
        // The default robot (rw + 2b ≈ 0.13 m) on a 5 m scene: 5/6/0.13 ≈ 6.4 → 5.
        let s = robot_scale(0.0331, 0.04867, 5.0);
        assert_eq!(s, 5.0);
        // Never shrinks the robot.
        assert_eq!(robot_scale(0.0331, 0.04867, 0.1), 1.0);
        for extent in [0.5, 2.0, 7.0, 40.0, 300.0] {
            let s = robot_scale(0.0331, 0.04867, extent);
            let visible = s * (0.0331 + 2.0 * 0.04867) / extent;
            assert!(s >= 1.0);
            // At most a sixth of the scene, and at least half of that (1, 2, 3, 5, 10 steps).
            assert!(
                visible <= 1.0 / 6.0 + 1e-12 || s == 1.0,
                "{extent}: {visible}"
            );
            assert!(visible >= 1.0 / 12.0 || s == 1.0, "{extent}: {visible}");
        }
    }

    #[test]
    fn minimal_plan_gives_a_page_with_notes_for_what_is_missing() {
        let html = plan_report(&tiny_plan(vec![0.0, 1.0]), &[]).unwrap();
        for id in [
            "fig-xy",
            "fig-controls",
            "fig-tilt",
            "fig-rates",
            "solve-table",
            "wip-data",
        ] {
            assert!(html.contains(&format!("id=\"{id}\"")), "missing {id}");
        }
        // No tracks: no tracking plots, a hint instead of the table.
        assert!(!html.contains("fig-position-error") && html.contains("No tracked runs given"));
        // The energy is the model's.
        assert!(html.contains("id=\"fig-energy\"") && !html.contains("energy cannot be computed"));
        // The embedded data parses back and holds both nodes.
        let start = html.find("id=\"wip-data\">").unwrap() + "id=\"wip-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(data["plan"]["frames"]["t"].as_array().unwrap().len(), 2);
        assert_eq!(data["plan"]["frames"]["q"][1][0], 1.0);
    }

    #[test]
    fn a_free_heading_shows_the_plans_heading_marked_free_and_no_nan() {
        let mut plan = tiny_plan(vec![0.0, 1.0]);
        plan.states[1][2] = 0.5;
        plan.waypoints.push(wip_format::NodePose {
            node: 1,
            t: 1.0,
            x: 1.0,
            y: 0.0,
            theta: None,
            tolerance: None,
        });
        plan.waypoints.push(wip_format::NodePose {
            node: 1,
            t: 1.0,
            x: 1.0,
            y: 0.0,
            theta: Some(0.5),
            tolerance: None,
        });
        let html = plan_report(&plan, &[]).unwrap();
        if let Some(i) = html.find("NaN") {
            panic!("NaN in the page: {}", &html[i.saturating_sub(300)..i + 20]);
        }
        // The table: the plan's heading at the node (0.5 rad = 28.6°), marked free.
        let table = &html[html.find("id=\"waypoint-table\"").unwrap()..];
        assert!(table.contains("<td>28.6 <span class=\"note\">(free: the plan's)</span></td>"));
        assert!(table.contains("<td>free</td>"));
        // The path plot labels it and draws it in the free group.
        assert!(html.contains("θ free") && html.contains("free heading (the plan"));
    }

    /// The section of the page of figure `id`: its SVG, or its chart's data.
    fn fig<'a>(html: &'a str, id: &str) -> &'a str {
        let start = html.find(&format!("id=\"{id}\"")).unwrap();
        let rest = &html[start..];
        let end = [rest.find("</svg>"), rest.find("</script>")]
            .into_iter()
            .flatten()
            .min()
            .unwrap();
        &rest[..end]
    }

    #[test]
    fn one_run_torques_fit_their_axis_violations_are_flagged_units_are_given() {
        let mut plan = tiny_plan(vec![0.0, 1.0]);
        plan.controls = vec![[0.0097, -0.0097]];
        let track: Track = serde_json::from_value(json!({
            "format": "wip-track/1", "controller": "tvlqr", "scenario": "push", "seed": 0,
            "h": 1.0, "plant_substeps": 1, "t": [0.0, 1.0],
            "states": [[0., 0., 0., 0., 0., 0., 0., 0., 0.], [1.0, 0., 0., 0., 0., 0., 0., 0., 0.]],
            "reference": [[0., 0., 0., 0., 0., 0., 0., 0., 0.], [1.0, 0., 0., 0., 0., 0., 0., 0., 0.]],
            "controls": [[0.105, 0.0]], "position_error": [0.0, 0.0], "heading_error": [0.0, 0.01],
            "metrics": { "max_position_error": 0.0, "final_position_error": 0.0,
                "final_heading_error": 0.01, "max_abs_alpha": 0.0, "fell": false,
                "fell_at": null, "control_effort": 0.011 }
        }))
        .unwrap();
        wip_format::Document::validate(&track).unwrap();
        let html = plan_report(&plan, &[track]).unwrap();
        // The planned torques (0.0097 N m) set the axis: τmax = 0.1 N m is off it, and said so.
        let controls = fig(&html, "fig-controls");
        assert!(
            controls.contains("+τmax = 0.1 N m (off the scale)"),
            "{controls}"
        );
        // The applied torque above τmax is flagged in the plot and in the table.
        let applied = fig(&html, "fig-applied");
        assert!(applied.contains("above τmax: #1 (0.105 N m)"));
        assert!(applied.contains("+τmax = 0.1 N m") && !applied.contains("+τmax = 0.1 N m (off"));
        assert!(html.contains("0.105 (above τmax = 0.1)"));
        // The track document's unit (rad) in the plot as in the table, units on the effort.
        assert!(fig(&html, "fig-heading-error").contains("Δθ [rad]"));
        assert!(html.contains("final heading error [rad]"));
        assert!(html.contains("control effort Σ h|τ|² [N² m² s]"));
    }

    /// The numbers of an SVG's `<text>` elements (its tick labels among them).
    fn numeric_texts(svg: &str) -> Vec<f64> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>').and_then(|(_, r)| r.split_once("</text>")))
            .filter_map(|(content, _)| content.trim().parse::<f64>().ok())
            .collect()
    }

    /// Solves of 1–4 ms in a histogram whose bins reach 100 ms, against a
    /// 50 ms period: the axis fits the solves, and the period is named off
    /// the scale. Within three times the slowest step it is drawn.
    #[test]
    fn the_solve_time_histogram_s_axis_fits_the_solves() {
        let plan = tiny_plan(vec![0.0, 1.0]);
        let track = |period: f64| -> Track {
            let edges: Vec<f64> = (0..=50).map(|i| i as f64 * 2e-3).collect();
            let mut counts = vec![0usize; 50];
            counts[0] = 7;
            counts[1] = 3;
            serde_json::from_value(json!({
                "format": "wip-track/1", "controller": "nmpc", "scenario": "push", "seed": 0,
                "h": 1.0, "plant_substeps": 1, "t": [0.0, 1.0],
                "states": [[0., 0., 0., 0., 0., 0., 0., 0., 0.], [1.0, 0., 0., 0., 0., 0., 0., 0., 0.]],
                "reference": [[0., 0., 0., 0., 0., 0., 0., 0., 0.], [1.0, 0., 0., 0., 0., 0., 0., 0., 0.]],
                "controls": [[0.0, 0.0]], "position_error": [0.0, 0.0], "heading_error": [0.0, 0.0],
                "metrics": { "max_position_error": 0.0, "final_position_error": 0.0,
                    "final_heading_error": 0.0, "max_abs_alpha": 0.0, "fell": false,
                    "fell_at": null, "control_effort": 0.0 },
                "timing": {
                    "step_solve_seconds": { "median": 1.5e-3, "p99": 3.5e-3, "max": 3.9e-3 },
                    "step_iterations": { "median": 3, "max": 5 },
                    "deadline_misses": 0, "fallback_steps": 0, "steps": 10,
                    "control_period": period,
                    "histogram": { "edges": edges, "counts": counts }
                }
            }))
            .unwrap()
        };
        let html = plan_report(&plan, &[track(0.05)]).unwrap();
        let svg = fig(&html, "fig-step-times");
        let largest = numeric_texts(svg).into_iter().fold(0.0, f64::max);
        assert!(
            largest < 10.0,
            "the axis reaches {largest} ms for solves of at most 4 ms"
        );
        assert!(svg.contains("control period 50.0 ms (the deadline; off the scale"));
        let html = plan_report(&plan, &[track(0.01)]).unwrap();
        let svg = fig(&html, "fig-step-times");
        assert!(
            svg.contains("control period 10.0 ms (the deadline)") && !svg.contains("off the scale")
        );
        assert!(numeric_texts(svg).into_iter().fold(0.0, f64::max) >= 10.0);
    }

    /// A run tracked on another plan (its reference elsewhere, another
    /// step, longer) is refused with its number and what differs: it was
    /// drawn over this plan's path without a word.
    #[test]
    fn a_run_of_another_plan_is_refused() {
        let mut path = vec![[0.0; NX]; 3];
        path[1][0] = 1.0;
        path[2][0] = 2.0;
        let mut plan: Plan = Plan::from_motion(
            "solved",
            wip_model::Params::default(),
            wip_format::Bounds::default(),
            1.0,
            path.clone(),
            vec![[0.0; 2]; 2],
        );
        plan.t = vec![0.0, 1.0, 2.0];
        let run = |h: f64, reference: Vec<[f64; NX]>| -> Track {
            let n = reference.len();
            let track: Track = serde_json::from_value(json!({
                "format": "wip-track/1", "controller": "tvlqr", "scenario": "push", "seed": 0,
                "h": h, "plant_substeps": 1, "t": (0..n).map(|k| k as f64 * h).collect::<Vec<_>>(),
                "states": reference, "reference": reference,
                "controls": vec![[0.0, 0.0]; n - 1], "position_error": vec![0.0; n],
                "heading_error": vec![0.0; n],
                "metrics": { "max_position_error": 0.0, "final_position_error": 0.0,
                    "final_heading_error": 0.0, "max_abs_alpha": 0.0, "fell": false,
                    "fell_at": null, "control_effort": 0.0 }
            }))
            .unwrap();
            wip_format::Document::validate(&track).unwrap();
            track
        };
        let mut elsewhere = path[1];
        elsewhere[1] = 0.5;
        // Its own plan's run, and one that fell after the second node, are fine.
        plan_report(&plan, &[run(1.0, path.clone())]).unwrap();
        plan_report(&plan, &[run(1.0, path[..2].to_vec())]).unwrap();
        let mut longer = path.clone();
        longer.push(path[2]);
        for (track, says) in [
            (
                run(1.0, vec![path[0], elsewhere]),
                "at t = 1 s its reference is at (1, 0.5), this plan at (1, 0)",
            ),
            (run(0.5, path.clone()), "its plan step is 0.5 s"),
            (run(1.0, longer), "more than this plan's 2 steps"),
        ] {
            let e = plan_report(&plan, &[run(1.0, path.clone()), track])
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("track 2 (") && e.contains("another plan") && e.contains(says),
                "{e}"
            );
        }
    }

    fn tiny_plan(t: Vec<f64>) -> Plan {
        let mut states = vec![[0.0; NX]; 2];
        states[1][0] = 1.0;
        let mut plan = Plan::from_motion(
            "solved",
            wip_model::Params::default(),
            wip_format::Bounds::default(),
            1.0,
            states,
            vec![[0.0; 2]],
        );
        plan.t = t;
        plan.waypoints = vec![wip_format::NodePose {
            node: 0,
            t: 0.0,
            x: 0.0,
            y: 0.0,
            theta: Some(std::f64::consts::FRAC_PI_2),
            tolerance: None,
        }];
        plan
    }

    #[test]
    fn obstacles_are_drawn_with_their_margin_and_the_active_clearance_marked() {
        let mut plan = tiny_plan(vec![0.0, 1.0]);
        // The path (0,0) -> (1,0) passes 0.3 m from a disc of 0.2 m: with a
        // robot radius of 0.1 m the clearance is 0 at the midpoint.
        plan.obstacles = vec![wip_format::Obstacle {
            x: 0.5,
            y: 0.3,
            radius: 0.2,
        }];
        plan.robot_radius = Some(0.1);
        let html = plan_report(&plan, &[]).unwrap();
        let xy = fig(&html, "fig-xy");
        assert!(xy.contains("\nobstacles\n"), "legend entry for the discs");
        assert!(
            xy.contains("obstacle + robot radius 0.1 m"),
            "legend entry for the margin"
        );
        assert!(xy.contains("clearance active"), "active clearance marked");
        let table = &html[html.find("id=\"solve-table\"").unwrap()..];
        assert!(
            table.contains("1 discs, robot radius 0.1"),
            "solve table row"
        );
        assert!(
            html.contains("\"obstacles\":[{"),
            "the 3D view gets the obstacles"
        );
        assert!(!table.contains("clearance rows"), "no screening recorded");
        assert!(!xy.contains("other starts"), "no multi-start recorded");
        let start = |path: Vec<[f64; 2]>| wip_format::SearchStart {
            guess: wip_format::StartGuess::Class,
            class: String::new(),
            reached_class: String::new(),
            status: wip_format::Termination::Solved,
            converged: true,
            objective: 0.0,
            iterations: 0,
            solve_seconds: 0.0,
            path,
        };
        let mut with_search = plan.clone();
        with_search.search = Some(wip_format::Search {
            starts: vec![
                start(vec![[0.0, 0.0], [1.0, 0.0]]),
                start(vec![[0.0, 0.0], [0.5, 0.7], [1.0, 0.0]]),
            ],
            winner: Some(0),
            wall_seconds: 0.1,
        });
        let searched = plan_report(&with_search, &[]).unwrap();
        let xy = fig(&searched, "fig-xy");
        assert!(
            xy.contains("answers of the other starts (1 of 2)"),
            "the losing start's path is drawn under the plan"
        );
        plan.screening = Some(wip_format::Screening {
            rows_solved: 12,
            rows_all: 321,
            rounds: 2,
            ..Default::default()
        });
        let html = plan_report(&plan, &[]).unwrap();
        let table = &html[html.find("id=\"solve-table\"").unwrap()..];
        assert!(
            table.contains(
                "IPOPT had 12 of the 321 clearance rows (those near the path), in 2 solve(s)"
            ),
            "screening in the solve table"
        );
        // A free final time shows its scale.
        assert!(!table.contains("time scale"));
        plan.time_scale = Some(0.5);
        let html = plan_report(&plan, &[]).unwrap();
        let table = &html[html.find("id=\"solve-table\"").unwrap()..];
        assert!(
            table.contains("s = 0.5000 (free final time)"),
            "time scale row"
        );
        // A waypoint's tolerance is listed with it.
        plan.waypoints[0].tolerance = Some(wip_format::Tolerance {
            position: Some(0.3),
            heading: Some(10f64.to_radians()),
        });
        let html = plan_report(&plan, &[]).unwrap();
        let table = &html[html.find("id=\"waypoint-table\"").unwrap()..];
        assert!(table.contains("0.3000 m, 10.0°"), "tolerance listed");
        // Without obstacles, none of it.
        let html = plan_report(&tiny_plan(vec![0.0, 1.0]), &[]).unwrap();
        assert!(!fig(&html, "fig-xy").contains("clearance active"));
    }
}
