//! Interactive time charts: data and options for the uPlot charts of the
//! plan report (zoom into any time window, toggle runs on and off).
//!
//! A [`TimeChart`] is built like a [`crate::plot::LinePlot`] and written as a
//! figure card holding its data as JSON; `assets/charts.js` draws it with
//! [uPlot](https://github.com/leeoniya/uPlot) (MIT, `assets/vendor/`, about
//! 50 KB, embedded in the page: no network). uPlot needs one x array for all
//! series of a chart, so every line series is interpolated linearly onto the
//! union of the series' own times (what its straight segments show anyway),
//! and `null` outside its own span; at most [`MAX_CHART_POINTS`] times are
//! kept (evenly by index), plus every marker's own time.
//!
//! uPlot rather than a larger library or more of the SVG engine: it is small
//! and has no dependencies, draws 20 runs of 4000 points on a canvas without
//! lag, and has the zoom, cursor and series toggles built in (a static SVG
//! cannot be zoomed).
//!
//! In the page: drag across a chart to zoom every chart to that time window
//! (double-click resets), click a legend entry or use the run toggles above
//! the charts to show or hide a run in every chart; the y axis fits the shown
//! series in the shown window (a fallen run's spike does not set it while
//! another run stayed up).

use crate::html::esc;
use plotters::style::RGBColor;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// Times embedded per chart at most (zooming cannot show more than this).
pub const MAX_CHART_POINTS: usize = 4000;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Line,
    Points,
    /// A dashed horizontal bound line (`±τmax`).
    Bound,
}

#[derive(Debug, Clone)]
struct Series {
    label: String,
    kind: Kind,
    x: Vec<f64>,
    y: Vec<f64>,
    color: RGBColor,
    width: u32,
    dashed: bool,
    in_range: bool,
    on_top: bool,
    /// The tracked run it belongs to (toggled with it); `None` for the plan's.
    run: Option<usize>,
}

/// A time chart, built step by step and written with [`TimeChart::to_html`].
#[derive(Debug, Clone)]
pub struct TimeChart {
    id: String,
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    marks: Vec<(f64, f64, RGBColor)>,
    fit_data: bool,
}

/// The grey of bound lines.
const BOUND_COLOR: RGBColor = RGBColor(90, 90, 90);

fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// Six significant digits: what a chart can show, at half the JSON.
fn sig6(v: f64) -> Value {
    if !v.is_finite() {
        return Value::Null;
    }
    let s = format!("{v:.5e}");
    s.parse::<f64>().map_or(Value::Null, Value::from)
}

impl TimeChart {
    /// A new chart (figure id, title, axis labels with their units).
    pub fn new(id: &str, title: &str, x_label: &str, y_label: &str) -> Self {
        TimeChart {
            id: id.into(),
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            marks: Vec::new(),
            fit_data: false,
        }
    }

    fn push(mut self, label: &str, kind: Kind, x: &[f64], y: &[f64], color: RGBColor) -> Self {
        let n = x.len().min(y.len());
        self.series.push(Series {
            label: label.into(),
            kind,
            x: x[..n].to_vec(),
            y: y[..n].to_vec(),
            color,
            width: 2,
            dashed: false,
            in_range: true,
            on_top: false,
            run: None,
        });
        self
    }

    /// A line series in `color`.
    pub fn series(self, label: &str, x: &[f64], y: &[f64], color: RGBColor) -> Self {
        self.push(label, Kind::Line, x, y, color)
    }

    /// A series drawn as markers without a line.
    pub fn points(self, label: &str, x: &[f64], y: &[f64], color: RGBColor) -> Self {
        self.push(label, Kind::Points, x, y, color)
    }

    /// A dashed bound line at `y`; with [`TimeChart::fit_data`] it does not
    /// widen the axis, and its label says when it is off the data's scale.
    pub fn hline(self, y: f64, label: &str) -> Self {
        // Its one value is its level (its time is not used).
        self.push(label, Kind::Bound, &[0.0], &[y], BOUND_COLOR)
    }

    fn last(mut self, f: impl FnOnce(&mut Series)) -> Self {
        if let Some(s) = self.series.last_mut() {
            f(s);
        }
        self
    }

    /// The line width (px) of the series added last.
    pub fn line_width(self, px: u32) -> Self {
        self.last(|s| s.width = px.max(1))
    }

    /// Draw the series added last dashed.
    pub fn dashed(self) -> Self {
        self.last(|s| s.dashed = true)
    }

    /// Draw the series added last over the others (listed after them).
    pub fn on_top(self) -> Self {
        self.last(|s| s.on_top = true)
    }

    /// The series added last does not set the y axis while another series is shown.
    pub fn off_range(self) -> Self {
        self.last(|s| s.in_range = false)
    }

    /// The series added last belongs to tracked run `i` (shown and hidden with it).
    pub fn run(self, i: usize) -> Self {
        self.last(|s| s.run = Some(i))
    }

    /// A cross at `(x, y)` (a fall), its `y` held inside the axis.
    pub fn mark(mut self, x: f64, y: f64, color: RGBColor) -> Self {
        self.marks.push((x, y, color));
        self
    }

    /// Bound lines do not widen the y axis.
    pub fn fit_data(mut self) -> Self {
        self.fit_data = true;
        self
    }

    /// The times of the chart: the union of the line series' own, thinned
    /// evenly to [`MAX_CHART_POINTS`], plus every marker series' own.
    fn grid(&self) -> Vec<f64> {
        let mut xs: Vec<f64> = self
            .series
            .iter()
            .filter(|s| s.kind == Kind::Line)
            .flat_map(|s| s.x.iter().copied())
            .filter(|x| x.is_finite())
            .collect();
        sort_dedup(&mut xs);
        if xs.len() > MAX_CHART_POINTS {
            let last = *xs.last().expect("non-empty");
            let stride = xs.len().div_ceil(MAX_CHART_POINTS - 1);
            xs = xs.iter().copied().step_by(stride).collect();
            xs.push(last);
        }
        xs.extend(
            self.series
                .iter()
                .filter(|s| s.kind == Kind::Points)
                .flat_map(|s| s.x.iter().copied())
                .filter(|x| x.is_finite()),
        );
        sort_dedup(&mut xs);
        xs
    }

    /// The y range of the line series that set the axis (all when none does).
    fn data_range(&self) -> Option<(f64, f64)> {
        let ranged = |s: &&Series| s.kind != Kind::Bound && s.in_range;
        let any = self.series.iter().filter(ranged).any(|s| !s.y.is_empty());
        let values = self
            .series
            .iter()
            .filter(|s| s.kind != Kind::Bound && (s.in_range || !any))
            .flat_map(|s| s.y.iter().copied())
            .filter(|y| y.is_finite());
        values.fold(None, |r, y| match r {
            None => Some((y, y)),
            Some((lo, hi)) => Some((lo.min(y), hi.max(y))),
        })
    }

    /// The chart's data and options for `assets/charts.js`.
    pub fn spec(&self) -> Value {
        let grid = self.grid();
        let range = self.data_range();
        let mut order: Vec<&Series> = self.series.iter().collect();
        order.sort_by_key(|s| s.on_top);
        let series: Vec<Value> = order
            .iter()
            .map(|s| {
                let values: Vec<Value> = match s.kind {
                    Kind::Line => interpolate(&s.x, &s.y, &grid),
                    Kind::Points => at_own_times(&s.x, &s.y, &grid),
                    Kind::Bound => grid.iter().map(|_| sig6(s.y[0])).collect(),
                };
                let off_scale = s.kind == Kind::Bound
                    && self.fit_data
                    && range.is_some_and(|(lo, hi)| s.y[0] < lo || s.y[0] > hi);
                let label = if off_scale {
                    format!("{} (off the scale)", s.label)
                } else {
                    s.label.clone()
                };
                json!({
                    "label": label,
                    "kind": match s.kind { Kind::Line => "line", Kind::Points => "points", Kind::Bound => "bound" },
                    "color": hex(s.color),
                    "width": s.width,
                    "dash": s.dashed || s.kind == Kind::Bound,
                    "in_range": s.in_range && !(s.kind == Kind::Bound && self.fit_data),
                    "run": s.run,
                    "y": values,
                })
            })
            .collect();
        json!({
            "title": self.title,
            "x_label": self.x_label,
            "y_label": self.y_label,
            "x": grid.iter().map(|&x| sig6(x)).collect::<Vec<_>>(),
            "series": series,
            "marks": self.marks.iter().filter(|m| m.0.is_finite() && m.1.is_finite())
                .map(|&(x, y, c)| json!({ "x": sig6(x), "y": sig6(y), "color": hex(c) }))
                .collect::<Vec<_>>(),
        })
    }

    /// The figure card: the chart's host and its data (the title is drawn with the chart).
    pub fn to_html(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "<div class=\"card figure chart\" id=\"{}\"><div class=\"chart-host\"></div>\
             <script type=\"application/json\" class=\"chart-data\">{}</script></div>",
            esc(&self.id),
            crate::html::embed_json(&self.spec())
        );
        s
    }
}

/// Sort ascending and drop repeats (within 1e-12 relative).
fn sort_dedup(xs: &mut Vec<f64>) {
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0));
}

/// `y(x)` at each time of `grid`: linear between the two samples around it,
/// `null` outside the series' span or next to a non-finite sample.
fn interpolate(x: &[f64], y: &[f64], grid: &[f64]) -> Vec<Value> {
    let mut out = Vec::with_capacity(grid.len());
    let mut k = 0;
    for &g in grid {
        while k + 1 < x.len() && x[k + 1] < g {
            k += 1;
        }
        let value = match (x.get(k), x.get(k + 1)) {
            (Some(&a), _) if (a - g).abs() <= 1e-12 * g.abs().max(1.0) => y[k],
            (Some(&a), Some(&b)) if a <= g && g <= b => {
                if (b - g).abs() <= 1e-12 * g.abs().max(1.0) {
                    y[k + 1]
                } else {
                    y[k] + (y[k + 1] - y[k]) * (g - a) / (b - a)
                }
            }
            _ => f64::NAN,
        };
        out.push(sig6(value));
    }
    out
}

/// `y` at its own times, `null` at the grid's other times.
fn at_own_times(x: &[f64], y: &[f64], grid: &[f64]) -> Vec<Value> {
    let mut out = vec![Value::Null; grid.len()];
    for (&xi, &yi) in x.iter().zip(y) {
        if let Ok(j) = grid.binary_search_by(|g| g.total_cmp(&xi)) {
            out[j] = sig6(yi);
        } else if let Some(j) = grid
            .iter()
            .position(|g| (g - xi).abs() <= 1e-12 * xi.abs().max(1.0))
        {
            out[j] = sig6(yi);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_on_other_grids_are_interpolated_onto_the_union() {
        let chart = TimeChart::new("c", "t", "t [s]", "y")
            .series(
                "coarse",
                &[0.0, 1.0, 2.0],
                &[0.0, 10.0, 20.0],
                RGBColor(0, 0, 0),
            )
            .series("fine", &[0.5, 1.5], &[1.0, 3.0], RGBColor(1, 1, 1))
            .points("mark", &[0.25], &[7.0], RGBColor(2, 2, 2));
        let spec = chart.spec();
        let x: Vec<f64> = serde_json::from_value(spec["x"].clone()).unwrap();
        assert_eq!(x, vec![0.0, 0.25, 0.5, 1.0, 1.5, 2.0]);
        // The coarse line through every time; the fine one only inside its span.
        assert_eq!(
            spec["series"][0]["y"],
            json!([0.0, 2.5, 5.0, 10.0, 15.0, 20.0])
        );
        assert_eq!(
            spec["series"][1]["y"],
            json!([null, null, 1.0, 2.0, 3.0, null])
        );
        assert_eq!(
            spec["series"][2]["y"],
            json!([null, 7.0, null, null, null, null])
        );
    }

    #[test]
    fn long_runs_are_thinned_and_bounds_off_the_data_say_so() {
        let t: Vec<f64> = (0..20_001).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| 0.01 * t.sin()).collect();
        let spec = TimeChart::new("c", "t", "t [s]", "τ [N m]")
            .fit_data()
            .series("run", &t, &y, RGBColor(0, 0, 0))
            .hline(1.5, "+τmax = 1.5 N m")
            .spec();
        let x = spec["x"].as_array().unwrap();
        assert!(x.len() <= MAX_CHART_POINTS + 1 && x.len() > MAX_CHART_POINTS / 2);
        assert_eq!(x.last().unwrap().as_f64(), Some(20.0));
        assert_eq!(
            spec["series"][1]["label"],
            "+τmax = 1.5 N m (off the scale)"
        );
        assert_eq!(spec["series"][1]["in_range"], false);
    }
}
