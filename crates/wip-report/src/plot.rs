//! Line plots rendered to SVG: the report's one plotting engine.
//!
//! A small builder over plotters' SVG backend: a title, axis labels (put the
//! unit in the label, e.g. `"t (s)"`), a grid, a legend (in the emptiest
//! corner, or in rows below the axes), any number of line or marker series,
//! dashed horizontal bound lines, and marked poses (a dot, a heading arrow
//! and a label each) for the XY path, which uses equal axes.
//!
//! ```
//! use wip_report::plot::LinePlot;
//! let t = [0.0, 1.0, 2.0];
//! let svg = LinePlot::new("Energy", "t (s)", "E (J)")
//!     .series("VI", &t, &[0.0, 1e-12, -1e-12])
//!     .hline(0.0, "exact")
//!     .to_svg()
//!     .unwrap();
//! assert!(svg.contains("Energy"));
//! ```
//!
//! Robustness rules, so callers can pass raw simulation output:
//! - non-finite points are skipped; a line is broken at them (it is not
//!   joined across the gap);
//! - with [`LinePlot::log_y`], non-positive `y` values are skipped likewise;
//! - empty series are allowed (they still get a legend entry);
//! - constant data (or a single point) gets a padded range;
//! - series longer than [`LinePlot::max_points`] are thinned to a subsequence
//!   that keeps each bucket's minimum and maximum, so the envelope of e.g. an
//!   energy oscillation survives while the SVG stays small.
//!
//! Text is written as SVG `<text>` elements; plotters is built without its
//! `ttf` feature, so no font library is needed (text sizes for layout are
//! estimated).

use crate::labels::{LabelPlacer, PixelBox, KEEP_OFF, LINE, MARK};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A series was given `x` and `y` slices of different lengths.
    #[error("plot {plot:?}: series {series:?} has {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// Title of the plot.
        plot: String,
        /// Name of the series.
        series: String,
        /// Number of x values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// The requested picture size is unusable.
    #[error("plot {plot:?}: size {width}x{height} px is too small (need at least 120x90)")]
    InvalidSize {
        /// Title of the plot.
        plot: String,
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// plotters failed while drawing.
    #[error("plot {plot:?}: drawing failed: {message}")]
    Render {
        /// Title of the plot.
        plot: String,
        /// plotters' error, in words.
        message: String,
    },
}

/// The fixed palette series are coloured from, in order: Tableau 10, then
/// ten darker or more saturated hues that stay apart from those on white, so
/// that 20 runs get 20 different colours.
pub const PALETTE: [RGBColor; 20] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 117),
    RGBColor(128, 0, 0),
    RGBColor(0, 110, 100),
    RGBColor(200, 0, 200),
    RGBColor(90, 120, 0),
    RGBColor(190, 140, 0),
    RGBColor(75, 0, 130),
    RGBColor(240, 90, 120),
    RGBColor(110, 70, 0),
    RGBColor(70, 180, 120),
];

/// Colour of the dashed bound lines.
const HLINE_COLOR: RGBColor = RGBColor(90, 90, 90);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Line,
    Points,
}

#[derive(Debug, Clone)]
struct Series {
    name: String,
    kind: Kind,
    x: Vec<f64>,
    y: Vec<f64>,
    /// Line width (px).
    width: u32,
    /// Its colour (default: the palette's, by position).
    color: Option<RGBColor>,
    /// Drawn dashed.
    dashed: bool,
    /// Whether its points set the axis ranges; when not, its points outside
    /// the others' range are not drawn (the line is broken there).
    in_range: bool,
    /// Drawn after the other series (over them).
    on_top: bool,
    /// Pose labels keep off it (an obstacle's outline and margin).
    keep_labels_off: bool,
}

/// A cross marking a point of interest (a fall), in a series' colour. Its
/// `y` is clamped into the plot's range, so it is visible even when the
/// value itself is off the scale.
#[derive(Debug, Clone, Copy)]
struct Mark {
    x: f64,
    y: f64,
    color: RGBColor,
}

/// A pose marked on a plot: a dot at `(x, y)`, an arrow of fixed pixel length
/// along the heading `theta` (rad; none when it is NaN), and a label beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Position x (data units).
    pub x: f64,
    /// Position y (data units).
    pub y: f64,
    /// Heading (rad), counter-clockwise from +x.
    pub theta: f64,
    /// Text beside the dot.
    pub label: String,
}

#[derive(Debug, Clone)]
struct PoseGroup {
    name: String,
    color: RGBColor,
    poses: Vec<Pose>,
}

#[derive(Debug, Clone)]
struct HLine {
    y: f64,
    label: String,
}

/// A 2-D line plot, built step by step and rendered with [`LinePlot::to_svg`].
#[derive(Debug, Clone)]
pub struct LinePlot {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    hlines: Vec<HLine>,
    equal_aspect: bool,
    log_y: bool,
    width: u32,
    height: u32,
    max_points: usize,
    pose_groups: Vec<PoseGroup>,
    legend_below: bool,
    /// Bound lines do not widen the y range (they are drawn only when the data reach them).
    fit_data: bool,
    marks: Vec<Mark>,
}

/// Pixel layout constants (margins and label areas) shared by layout maths.
const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 75;

impl LinePlot {
    /// A new, empty plot: 800x480 px, linear axes, at most 4000 points per series.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LinePlot {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series: Vec::new(),
            hlines: Vec::new(),
            equal_aspect: false,
            log_y: false,
            width: 800,
            height: 480,
            max_points: 4000,
            pose_groups: Vec::new(),
            legend_below: false,
            fit_data: false,
            marks: Vec::new(),
        }
    }

    /// Add a line series; its colour is the next one of [`PALETTE`].
    /// Length mismatches are reported by [`LinePlot::to_svg`].
    pub fn series(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_string(),
            kind: Kind::Line,
            x: x.to_vec(),
            y: y.to_vec(),
            width: 2,
            color: None,
            dashed: false,
            in_range: true,
            on_top: false,
            keep_labels_off: false,
        });
        self
    }

    /// Add a series drawn as markers (small circles) without a line.
    pub fn points(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_string(),
            kind: Kind::Points,
            x: x.to_vec(),
            y: y.to_vec(),
            width: 2,
            color: None,
            dashed: false,
            in_range: true,
            on_top: false,
            keep_labels_off: false,
        });
        self
    }

    /// Add a dashed horizontal line at `y` (e.g. a bound `±tau_max`), listed in the legend as `label`.
    pub fn hline(mut self, y: f64, label: &str) -> Self {
        self.hlines.push(HLine {
            y,
            label: label.to_string(),
        });
        self
    }

    /// `self` with `change` made to the series added last (none: unchanged).
    fn with_last(mut self, change: impl FnOnce(&mut Series)) -> Self {
        if let Some(s) = self.series.last_mut() {
            change(s);
        }
        self
    }

    /// The line width (px, default 2) of the series added last.
    pub fn line_width(self, px: u32) -> Self {
        self.with_last(|s| s.width = px.max(1))
    }

    /// The colour of the series added last (default: the palette's, by position).
    pub fn color(self, color: RGBColor) -> Self {
        self.with_last(|s| s.color = Some(color))
    }

    /// Draw the series added last dashed.
    pub fn dashed(self) -> Self {
        self.with_last(|s| s.dashed = true)
    }

    /// Draw the series added last over the others (it keeps its place in the legend).
    pub fn on_top(self) -> Self {
        self.with_last(|s| s.on_top = true)
    }

    /// Pose labels keep off the series added last (an obstacle or its
    /// margin): they go anywhere near their pose before they cross it.
    pub fn keep_labels_off(self) -> Self {
        self.with_last(|s| s.keep_labels_off = true)
    }

    /// The series added last does not set the axis ranges: where it leaves
    /// the range of the others it is cut off (a fallen run's spike must not
    /// squash every other curve). Ignored when no other series has data.
    pub fn off_range(self) -> Self {
        self.with_last(|s| s.in_range = false)
    }

    /// A cross at `(x, y)` in `color` (its `y` clamped into the plot's range).
    pub fn mark(mut self, x: f64, y: f64, color: RGBColor) -> Self {
        self.marks.push(Mark { x, y, color });
        self
    }

    /// The bound lines do not widen the y axis: the axis fits the data, and a
    /// bound off the scale is listed in the legend as such instead of drawn.
    pub fn fit_data(mut self) -> Self {
        self.fit_data = true;
        self
    }

    /// Mark poses (dot, heading arrow, label) in `color`, listed in the legend as `name`.
    pub fn poses(mut self, name: &str, color: RGBColor, poses: Vec<Pose>) -> Self {
        self.pose_groups.push(PoseGroup {
            name: name.to_string(),
            color,
            poses,
        });
        self
    }

    /// Put the legend in rows below the axes (the picture grows downwards)
    /// instead of over them, so that it never hides data.
    pub fn legend_below(mut self) -> Self {
        self.legend_below = true;
        self
    }

    /// Use the same scale (units per pixel) on both axes, for XY paths and phase portraits.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// Logarithmic y axis (for error plots); non-positive values are skipped.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Picture size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// Maximum number of points drawn per series (min/max thinning beyond it); at least 16.
    pub fn max_points(mut self, n: usize) -> Self {
        self.max_points = n.max(16);
        self
    }

    /// Whether a point can be drawn on this plot's axes.
    fn usable(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_y || y > 0.0)
    }

    /// A picture large enough for its axes, and series of equal lengths.
    fn check_shape(&self) -> Result<(), PlotError> {
        if self.width < 120 || self.height < 90 {
            return Err(PlotError::InvalidSize {
                plot: self.title.clone(),
                width: self.width,
                height: self.height,
            });
        }
        for s in &self.series {
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch {
                    plot: self.title.clone(),
                    series: s.name.clone(),
                    x_len: s.x.len(),
                    y_len: s.y.len(),
                });
            }
        }
        Ok(())
    }

    /// The drawable pieces of each series: split at unusable points, then
    /// thinned to the point budget.
    fn drawable_pieces(&self) -> Vec<Pieces> {
        self.series
            .iter()
            .map(|s| {
                let segs = split_segments(&s.x, &s.y, |x, y| self.usable(x, y));
                let total: usize = segs.iter().map(Vec::len).sum();
                if total > self.max_points {
                    // Share the point budget between segments by length.
                    segs.into_iter()
                        .map(|seg| {
                            let budget = (self.max_points * seg.len() / total).max(2);
                            thin_min_max(&seg, budget)
                        })
                        .collect()
                } else {
                    segs
                }
            })
            .collect()
    }

    /// The pieces with the series that do not set the ranges cut where they
    /// leave `y_range`.
    fn cut_to_range(&self, pieces: Vec<Pieces>, y_range: (f64, f64)) -> Vec<Pieces> {
        self.series
            .iter()
            .zip(pieces)
            .map(|(s, segs)| {
                if s.in_range || !self.has_ranged_data(&self.series) {
                    return segs;
                }
                let inside = |_: f64, y: f64| y >= y_range.0 && y <= y_range.1;
                segs.into_iter()
                    .flat_map(|seg| {
                        let (xs, ys): (Vec<f64>, Vec<f64>) = seg.into_iter().unzip();
                        split_segments(&xs, &ys, inside)
                    })
                    .collect()
            })
            .collect()
    }

    /// Render to an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.check_shape()?;
        let pieces = self.drawable_pieces();
        let (x_range, y_range) = self.ranges(&pieces);
        let pieces = self.cut_to_range(pieces, y_range);
        let mut svg = String::new();
        let plot_area;
        {
            let rows = if self.legend_below {
                self.legend_rows(y_range)
            } else {
                Vec::new()
            };
            let legend_h = if rows.is_empty() {
                0
            } else {
                rows.len() as u32 * LEGEND_ROW + 8
            };
            let root = SVGBackend::with_string(&mut svg, (self.width, self.height + legend_h))
                .into_drawing_area();
            let render = |e: &dyn std::fmt::Display| PlotError::Render {
                plot: self.title.clone(),
                message: e.to_string(),
            };
            root.fill(&WHITE).map_err(|e| render(&e))?;
            let (top, bottom) = root.split_vertically(self.height);
            if !rows.is_empty() {
                self.draw_legend_below(&bottom, &rows)
                    .map_err(|e| render(&e))?;
            }
            let area = top
                .titled(&self.title, ("sans-serif", 20))
                .map_err(|e| render(&e))?;
            let (x_range, y_range) = if self.equal_aspect {
                let (aw, ah) = area.dim_in_pixel();
                let pw = aw.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1) as f64;
                let ph = ah.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1) as f64;
                equalize(x_range, y_range, pw, ph)
            } else {
                (x_range, y_range)
            };
            let (x_range, y_range) = (plottable(x_range, false), plottable(y_range, self.log_y));
            let mut builder = ChartBuilder::on(&area);
            builder
                .margin(MARGIN)
                .x_label_area_size(X_LABEL_AREA)
                .y_label_area_size(Y_LABEL_AREA);
            if self.log_y {
                let chart = builder
                    .build_cartesian_2d(x_range.0..x_range.1, (y_range.0..y_range.1).log_scale())
                    .map_err(|e| render(&e))?;
                plot_area = chart.plotting_area().get_pixel_range();
                self.draw(chart, &pieces).map_err(|e| render(&e))?;
            } else {
                let chart = builder
                    .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
                    .map_err(|e| render(&e))?;
                plot_area = chart.plotting_area().get_pixel_range();
                self.draw(chart, &pieces).map_err(|e| render(&e))?;
            }
            root.present().map_err(|e| render(&e))?;
        }
        // The plotting area, for layout checks (an invisible rectangle).
        if let ((xr, yr), Some(end)) = (plot_area, svg.rfind("</svg>")) {
            svg.insert_str(
                end,
                &format!(
                    "<rect data-plot-area=\"1\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"none\"/>\n",
                    xr.start,
                    yr.start,
                    xr.end - xr.start,
                    yr.end - yr.start
                ),
            );
        }
        Ok(svg)
    }

    /// Whether some series that sets the ranges has data.
    fn has_ranged_data(&self, series: &[Series]) -> bool {
        series
            .iter()
            .any(|s| s.in_range && s.x.iter().zip(&s.y).any(|(&x, &y)| self.usable(x, y)))
    }

    /// The colour of series `i`.
    fn series_color(&self, i: usize) -> RGBColor {
        self.series[i].color.unwrap_or(PALETTE[i % PALETTE.len()])
    }

    /// Whether bound line `h` is drawn (with [`LinePlot::fit_data`], only inside the data's range).
    fn hline_shown(&self, h: &HLine, y_range: (f64, f64)) -> bool {
        self.usable(0.0, h.y) && (!self.fit_data || (h.y >= y_range.0 && h.y <= y_range.1))
    }

    /// The corner of the plot where the legend hides the fewest data points:
    /// each corner box spans 40 % of the width and 35 % of the height.
    fn legend_corner(
        &self,
        pieces: &[Vec<Vec<(f64, f64)>>],
        xr: (f64, f64),
        yr: (f64, f64),
    ) -> SeriesLabelPosition {
        let ty = |y: f64| {
            if self.log_y {
                y.max(f64::MIN_POSITIVE).log10()
            } else {
                y
            }
        };
        let (y0, y1) = (ty(yr.0), ty(yr.1));
        let (wx, wy) = (
            (xr.1 - xr.0).max(f64::MIN_POSITIVE),
            (y1 - y0).max(f64::MIN_POSITIVE),
        );
        let mut counts = [0usize; 4]; // upper right, upper left, lower right, lower left
        for &(x, y) in pieces.iter().flatten().flatten() {
            let (fx, fy) = ((x - xr.0) / wx, (ty(y) - y0) / wy);
            let (right, left, upper, lower) = (fx > 0.6, fx < 0.4, fy > 0.65, fy < 0.35);
            counts[0] += usize::from(right && upper);
            counts[1] += usize::from(left && upper);
            counts[2] += usize::from(right && lower);
            counts[3] += usize::from(left && lower);
        }
        let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
        match best {
            1 => SeriesLabelPosition::UpperLeft,
            2 => SeriesLabelPosition::LowerRight,
            3 => SeriesLabelPosition::LowerLeft,
            _ => SeriesLabelPosition::UpperRight,
        }
    }

    /// Axis ranges of the drawable data and bound lines, padded.
    fn ranges(&self, pieces: &[Vec<Vec<(f64, f64)>>]) -> ((f64, f64), (f64, f64)) {
        let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
        let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
        let marks = self.pose_groups.iter().flat_map(|g| &g.poses);
        let mut any_mark = false;
        for p in marks.filter(|p| self.usable(p.x, p.y)) {
            xs = (xs.0.min(p.x), xs.1.max(p.x));
            ys = (ys.0.min(p.y), ys.1.max(p.y));
            any_mark = true;
        }
        if any_mark && !self.log_y {
            // Room for the heading arrows of poses on the edge of the data.
            let span = (xs.1 - xs.0).max(ys.1 - ys.0);
            let room = 0.07 * span;
            xs = (xs.0 - room, xs.1 + room);
            ys = (ys.0 - room, ys.1 + room);
        }
        let all = !self.has_ranged_data(&self.series);
        for (s, segs) in self.series.iter().zip(pieces) {
            for &(x, y) in segs.iter().flatten() {
                // x always; y only from the series that set the range.
                xs = (xs.0.min(x), xs.1.max(x));
                if s.in_range || all {
                    ys = (ys.0.min(y), ys.1.max(y));
                }
            }
        }
        for h in &self.hlines {
            if self.usable(0.0, h.y) && !self.fit_data {
                ys = (ys.0.min(h.y), ys.1.max(h.y));
            }
        }
        let x_range = pad_linear(xs);
        let y_range = if self.log_y {
            pad_log(ys)
        } else {
            pad_linear(ys)
        };
        (x_range, y_range)
    }

    /// Draw grid, series, bound lines and legend on a built chart.
    fn draw<'a, 'b: 'a, Y>(
        &self,
        mut chart: ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
        pieces: &[Vec<Vec<(f64, f64)>>],
    ) -> Result<(), DrawingAreaErrorKind<<SVGBackend<'b> as DrawingBackend>::ErrorType>>
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let xr = chart.x_range();
        let yr = chart.y_range();
        let x_fmt = tick_formatter(xr.start, xr.end, false);
        let y_fmt = tick_formatter(yr.start, yr.end, self.log_y);
        chart
            .configure_mesh()
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .max_light_lines(4)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(205, 205, 205))
            .draw()?;
        self.draw_all_series(&mut chart, pieces)?;
        self.draw_marks_and_lines(&mut chart)?;
        self.draw_poses(&mut chart, pieces)?;
        if !self.legend_below
            && (!self.series.is_empty() || !self.hlines.is_empty() || !self.pose_groups.is_empty())
        {
            chart
                .configure_series_labels()
                .position(self.legend_corner(pieces, (xr.start, xr.end), (yr.start, yr.end)))
                .label_font(("sans-serif", 13))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()?;
        }
        Ok(())
    }

    /// Every series (those `on_top` last), each with its legend entry.
    fn draw_all_series<'a, 'b: 'a, Y>(
        &self,
        chart: &mut ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
        pieces: &[Vec<Vec<(f64, f64)>>],
    ) -> Result<(), DrawingAreaErrorKind<<SVGBackend<'b> as DrawingBackend>::ErrorType>>
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let mut order: Vec<usize> = (0..self.series.len()).collect();
        order.sort_by_key(|&i| self.series[i].on_top);
        for i in order {
            let (s, segs) = (&self.series[i], &pieces[i]);
            let color = self.series_color(i);
            match s.kind {
                Kind::Line if s.dashed => {
                    let style = color.stroke_width(s.width);
                    let first = segs.first().cloned().unwrap_or_default();
                    chart
                        .draw_series(DashedLineSeries::new(first, 7, 4, style))?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    for seg in segs.iter().skip(1) {
                        chart.draw_series(DashedLineSeries::new(
                            seg.iter().copied(),
                            7,
                            4,
                            style,
                        ))?;
                    }
                }
                Kind::Line => {
                    let style = color.stroke_width(s.width);
                    // The first segment carries the legend entry (an empty series gets
                    // an empty one so that it is still listed).
                    let first = segs.first().cloned().unwrap_or_default();
                    chart
                        .draw_series(LineSeries::new(first, style))?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    for seg in segs.iter().skip(1) {
                        chart.draw_series(LineSeries::new(seg.iter().copied(), style))?;
                    }
                }
                Kind::Points => {
                    let style = color.filled();
                    chart
                        .draw_series(
                            segs.iter()
                                .flatten()
                                .map(|&(x, y)| Circle::new((x, y), 3, style)),
                        )?
                        .label(s.name.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
                }
            }
        }
        Ok(())
    }

    /// The marks (a cross, its y held inside the plot) and the horizontal
    /// bound lines shown at this scale.
    fn draw_marks_and_lines<'a, 'b: 'a, Y>(
        &self,
        chart: &mut ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
    ) -> Result<(), DrawingAreaErrorKind<<SVGBackend<'b> as DrawingBackend>::ErrorType>>
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let x_span = chart.x_range();
        let y_span = chart.y_range();
        let (lo, hi) = (y_span.start.min(y_span.end), y_span.start.max(y_span.end));
        for m in &self.marks {
            if !(m.x.is_finite() && m.y.is_finite()) {
                continue;
            }
            let y = m.y.clamp(lo, hi);
            let c = m.color;
            chart.draw_series(std::iter::once(
                EmptyElement::at((m.x, y))
                    + PathElement::new(vec![(-6, -6), (6, 6)], c.stroke_width(3))
                    + PathElement::new(vec![(-6, 6), (6, -6)], c.stroke_width(3)),
            ))?;
        }
        for h in &self.hlines {
            if !self.hline_shown(h, (lo, hi)) {
                continue;
            }
            let style = HLINE_COLOR.stroke_width(1);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x_span.start, h.y), (x_span.end, h.y)],
                    6,
                    4,
                    style,
                ))?
                .label(h.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], style));
        }
        Ok(())
    }
}

/// Height of a legend row below the axes (px).
const LEGEND_ROW: u32 = 20;
/// Length of a pose's heading arrow (px).
const ARROW: f64 = 30.0;

/// What a legend entry shows beside its name.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    /// No sample: the continuation of a wrapped name.
    Blank,
    Line(RGBColor, u32),
    DashedLine(RGBColor, u32),
    Marker(RGBColor),
    Dashed,
    Arrow(RGBColor),
}

/// A pose's heading arrow (shaft end and the two barbs), relative to its dot, in pixels.
fn arrow(theta: f64, len: f64) -> ((i32, i32), [(i32, i32); 3]) {
    let (sn, cs) = theta.sin_cos();
    let tip = (len * cs, -len * sn);
    let barb = |turn: f64| {
        let a = theta + std::f64::consts::PI + turn;
        (
            (tip.0 + 9.0 * a.cos()) as i32,
            (tip.1 - 9.0 * a.sin()) as i32,
        )
    };
    let t = (tip.0 as i32, tip.1 as i32);
    (t, [t, barb(0.45), barb(-0.45)])
}

impl LinePlot {
    /// The legend's entries in order: series, bound lines, pose groups.
    fn legend_entries(&self, y_range: (f64, f64)) -> Vec<(String, Swatch)> {
        let mut out: Vec<(String, Swatch)> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let c = self.series_color(i);
                let sw = match s.kind {
                    Kind::Line if s.dashed => Swatch::DashedLine(c, s.width),
                    Kind::Line => Swatch::Line(c, s.width),
                    Kind::Points => Swatch::Marker(c),
                };
                (s.name.clone(), sw)
            })
            .collect();
        out.extend(self.hlines.iter().map(|h| {
            if self.hline_shown(h, y_range) {
                (h.label.clone(), Swatch::Dashed)
            } else {
                (format!("{} (off the scale)", h.label), Swatch::Dashed)
            }
        }));
        out.extend(
            self.pose_groups
                .iter()
                .map(|g| (g.name.clone(), Swatch::Arrow(g.color))),
        );
        out
    }

    /// The legend below the axes in rows that fit the width: (x offset, entry) per row.
    fn legend_rows(&self, y_range: (f64, f64)) -> Vec<Vec<(i32, String, Swatch)>> {
        /// Estimated width of a character of the legend's 13 px font (generous).
        const CHAR_W: f64 = 7.6;
        let mut rows: Vec<Vec<(i32, String, Swatch)>> = Vec::new();
        let mut cursor = 0.0;
        let room = self.width as f64 - 20.0;
        // A name too long for one row is wrapped at spaces onto the next rows.
        let max_chars = (((room - 50.0) / CHAR_W).floor() as usize).max(8);
        for (name, sw) in self.legend_entries(y_range) {
            let lines = wrap(&name, max_chars);
            if lines.len() > 1 {
                // A wrapped name: one row per line, the sample on the first.
                for (k, line) in lines.into_iter().enumerate() {
                    let swatch = if k == 0 { sw } else { Swatch::Blank };
                    rows.push(vec![(0, line, swatch)]);
                }
                cursor = room + 1.0;
                continue;
            }
            let w = 34.0 + CHAR_W * name.chars().count() as f64 + 16.0;
            if rows.is_empty() || cursor + w > room {
                rows.push(Vec::new());
                cursor = 0.0;
            }
            rows.last_mut()
                .expect("a row")
                .push((cursor as i32, name, sw));
            cursor += w;
        }
        rows
    }

    fn draw_legend_below(
        &self,
        area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
        rows: &[Vec<(i32, String, Swatch)>],
    ) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
        let font = ("sans-serif", 13).into_font().color(&RGBColor(34, 34, 34));
        for (ri, row) in rows.iter().enumerate() {
            let y = 6 + ri as i32 * LEGEND_ROW as i32;
            for (x0, name, sw) in row {
                let x = 12 + x0;
                match *sw {
                    Swatch::Blank => {}
                    Swatch::Line(c, w) => area.draw(&PathElement::new(
                        vec![(x, y), (x + 28, y)],
                        c.stroke_width(w),
                    ))?,
                    Swatch::DashedLine(c, w) => {
                        area.draw(&plotters::element::DashedPathElement::new(
                            vec![(x, y), (x + 28, y)],
                            7,
                            4,
                            c.stroke_width(w),
                        ))?
                    }
                    Swatch::Marker(c) => area.draw(&Circle::new((x + 14, y), 3, c.filled()))?,
                    Swatch::Dashed => area.draw(&plotters::element::DashedPathElement::new(
                        vec![(x, y), (x + 28, y)],
                        6,
                        4,
                        HLINE_COLOR.stroke_width(1),
                    ))?,
                    Swatch::Arrow(c) => {
                        let (tip, head) = arrow(0.0, 24.0);
                        area.draw(
                            &(EmptyElement::at((x + 4, y))
                                + Circle::new((0, 0), 4, c.filled())
                                + PathElement::new(vec![(0, 0), tip], c.stroke_width(2))
                                + Polygon::new(head.to_vec(), c.filled())),
                        )?
                    }
                }
                area.draw(&Text::new(name.clone(), (x + 34, y - 7), font.clone()))?;
            }
        }
        Ok(())
    }

    /// The pose groups: dot, heading arrow and label of each pose. Labels
    /// are placed clear of the drawn lines (above all those kept off, an
    /// obstacle's margin), the marks and each other (see [`crate::labels`]);
    /// one moved out from its dot gets a thin leader line to it.
    fn draw_poses<'a, 'b: 'a, Y>(
        &self,
        chart: &mut ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
        pieces: &[Vec<Vec<(f64, f64)>>],
    ) -> Result<(), DrawingAreaErrorKind<<SVGBackend<'b> as DrawingBackend>::ErrorType>>
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let mut placer = self.label_placer(chart, pieces);
        for g in &self.pose_groups {
            let c = g.color;
            let mut marks = Vec::new();
            for p in g.poses.iter().filter(|p| self.usable(p.x, p.y)) {
                let at = chart.backend_coord(&(p.x, p.y));
                let text_w = LABEL_CHAR_W * p.label.chars().count() as f64;
                let from = (f64::from(at.0), f64::from(at.1));
                let (b, far) = placer.place(from, text_w, LABEL_H);
                let (l, t) = (b.l as i32 - at.0, b.t as i32 - at.1);
                let (tip, head) = if p.theta.is_finite() {
                    arrow(p.theta, ARROW)
                } else {
                    ((0, 0), [(0, 0); 3])
                };
                // A label moved out from its dot points back at it.
                let leader = if far {
                    let end = b.nearest(from);
                    vec![(0, 0), (end.0 as i32 - at.0, end.1 as i32 - at.1)]
                } else {
                    Vec::new()
                };
                marks.push(
                    EmptyElement::at((p.x, p.y))
                        + PathElement::new(leader, c.mix(0.6).stroke_width(1))
                        + PathElement::new(vec![(0, 0), tip], c.stroke_width(2))
                        + Polygon::new(head.to_vec(), c.filled())
                        + Circle::new((0, 0), 4, c.filled())
                        + Text::new(
                            p.label.clone(),
                            (l, t),
                            ("sans-serif", 12).into_font().color(&c),
                        ),
                );
            }
            let drawn = chart.draw_series(marks)?;
            if !self.legend_below {
                drawn.label(g.name.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
        Ok(())
    }

    /// What the pose labels keep clear of, in pixels: every drawn line
    /// (each piece of each line series), the marker points and crosses, the
    /// poses' dots and heading arrows.
    fn label_placer<'a, 'b: 'a, Y>(
        &self,
        chart: &ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
        pieces: &[Vec<Vec<(f64, f64)>>],
    ) -> LabelPlacer
    where
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let px = |x: f64, y: f64| {
            let (a, b) = chart.backend_coord(&(x, y));
            (f64::from(a), f64::from(b))
        };
        let square = |(x, y): (f64, f64), r: f64| PixelBox::at(x - r, y - r, 2.0 * r, 2.0 * r);
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let area = PixelBox::at(
            xr.start.into(),
            yr.start.into(),
            (xr.end - xr.start).into(),
            (yr.end - yr.start).into(),
        );
        let mut placer = LabelPlacer::new(area);
        for (s, segs) in self.series.iter().zip(pieces) {
            for seg in segs {
                match s.kind {
                    Kind::Line => {
                        let weight = if s.keep_labels_off { KEEP_OFF } else { LINE };
                        let line: Vec<(f64, f64)> = seg.iter().map(|&(x, y)| px(x, y)).collect();
                        placer.add_line(&line, weight);
                    }
                    Kind::Points => seg
                        .iter()
                        .for_each(|&(x, y)| placer.add_mark(square(px(x, y), 3.0))),
                }
            }
        }
        for m in self.marks.iter().filter(|m| self.usable(m.x, m.y)) {
            placer.add_mark(square(px(m.x, m.y), 6.0));
        }
        for p in self.pose_groups.iter().flat_map(|g| &g.poses) {
            if !self.usable(p.x, p.y) {
                continue;
            }
            let at = px(p.x, p.y);
            placer.add_mark(square(at, 4.0));
            if p.theta.is_finite() {
                let (tip, _) = arrow(p.theta, ARROW);
                let end = (at.0 + f64::from(tip.0), at.1 + f64::from(tip.1));
                placer.add_line(&[at, end], MARK);
            }
        }
        placer
    }
}

/// Height of a pose label's box (px): its 12-unit text is 9.7 px high (plotters
/// writes font sizes divided by 1.24).
const LABEL_H: f64 = 12.0;
/// Width of a pose label per character (px), a little over what Chromium's
/// sans-serif measures (4.3 px a character of the labels at 9.7 px).
const LABEL_CHAR_W: f64 = 5.0;

/// Tick labels that stay short and exact enough for any range: fixed decimals
/// matched to the tick spacing, switching to scientific notation for tiny or
/// huge values (so `1e-12`-sized energy errors do not all read "0.0").
fn tick_formatter(lo: f64, hi: f64, log: bool) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let mag = lo.abs().max(hi.abs());
    move |&v: &f64| {
        if log {
            return if (1e-3..1e5).contains(&v) {
                trim_float(&format!("{v:.3}"))
            } else {
                trim_exp(&format!("{v:.1e}"))
            };
        }
        let step = if span > 0.0 && span.is_finite() {
            span / 10.0
        } else {
            1.0
        };
        if v.abs() < step * 1e-6 {
            return "0".to_string();
        }
        let step_exp = step.log10().floor() as i32;
        let decimals = (-step_exp).max(0) as usize;
        if mag >= 1e5 || decimals > 4 {
            let digits = (mag.log10().floor() as i32 - step_exp).clamp(0, 6) as usize;
            trim_exp(&format!("{v:.digits$e}"))
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// `"1.500"` -> `"1.5"`, `"2.000"` -> `"2"`.
fn trim_float(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// `"1.0e-12"` -> `"1e-12"`, `"2.50e3"` -> `"2.5e3"`.
fn trim_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim_float(m)),
        None => s.to_string(),
    }
}

/// `text` in lines of at most `max` characters, broken at spaces (a word
/// longer than a line is broken inside).
fn wrap(text: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let mut word: Vec<char> = word.chars().collect();
        while word.len() > max {
            if !cur.is_empty() {
                lines.push(std::mem::take(&mut cur));
            }
            lines.push(word.drain(..max).collect());
        }
        let word: String = word.into_iter().collect();
        if cur.is_empty() {
            cur = word;
        } else if cur.chars().count() + 1 + word.chars().count() <= max {
            cur.push(' ');
            cur.push_str(&word);
        } else {
            lines.push(std::mem::replace(&mut cur, word));
        }
    }
    if !cur.is_empty() || lines.is_empty() {
        lines.push(cur);
    }
    lines
}

/// One series as drawable pieces: runs of usable points.
type Pieces = Vec<Vec<(f64, f64)>>;

/// Split `(x, y)` into maximal runs of points accepted by `ok`.
fn split_segments(x: &[f64], y: &[f64], ok: impl Fn(f64, f64) -> bool) -> Vec<Vec<(f64, f64)>> {
    let mut segs = Vec::new();
    let mut cur = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if ok(a, b) {
            cur.push((a, b));
        } else if !cur.is_empty() {
            segs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        segs.push(cur);
    }
    segs
}

/// Thin a polyline to about `budget` points: split it into buckets by index and
/// keep, in their original order, the first and last point and each bucket's
/// points of smallest and largest `y`. The result is a subsequence of the input.
pub fn thin_min_max(points: &[(f64, f64)], budget: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= budget.max(4) {
        return points.to_vec();
    }
    let buckets = (budget.max(4) / 2).max(1);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).min(n);
        if lo >= hi {
            continue;
        }
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if points[i].1 < points[imin].1 {
                imin = i;
            }
            if points[i].1 > points[imax].1 {
                imax = i;
            }
        }
        keep[imin] = true;
        keep[imax] = true;
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

/// A padded linear range; `(inf, -inf)` (no data) becomes `0..1`.
fn pad_linear((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span > 1e-300 * lo.abs().max(hi.abs()).max(1.0) && span.is_finite() {
        let pad = 0.04 * span;
        (lo - pad, hi + pad)
    } else {
        // Constant data: open a window around it that scales with its size.
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    }
}

/// A padded logarithmic range of positive values; no data becomes `1e-16..1`.
fn pad_log((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0) {
        return (1e-16, 1.0);
    }
    if hi / lo < 1.0 + 1e-9 {
        (lo / 10.0, hi * 10.0)
    } else {
        let f = (hi / lo).powf(0.04);
        (lo / f, hi * f)
    }
}

/// The largest magnitude of an axis end: the span of `±AXIS_LIMIT` is still finite.
const AXIS_LIMIT: f64 = 1e300;

/// An axis range plotters can put ticks on. Its tick search loops forever on
/// an infinite span (data of ±1e308), on a span below the ends' rounding
/// (1e6 + 1e-12) and on NaN; such ranges come only from hostile or broken
/// files, so they are clamped to `±AXIS_LIMIT` and widened to a span of at
/// least 1e-9 of their magnitude (log axes: to positive ends and a ratio of
/// at least 1 + 1e-9) instead.
fn plottable((lo, hi): (f64, f64), log: bool) -> (f64, f64) {
    if log {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo {
            (lo, hi)
        } else {
            (1e-16, 1.0)
        };
        let (lo, hi) = (
            lo.clamp(1.0 / AXIS_LIMIT, AXIS_LIMIT),
            hi.clamp(1.0 / AXIS_LIMIT, AXIS_LIMIT),
        );
        if hi / lo < 1.0 + 1e-9 {
            (lo / 10.0, hi * 10.0)
        } else {
            // Its count of decades must stay finite too (plotters loops
            // over them): at most 300, the upper ones kept.
            (lo.max(hi / AXIS_LIMIT), hi)
        }
    } else {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi >= lo {
            (
                lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
                hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
            )
        } else {
            (0.0, 1.0)
        };
        let least = 1e-9 * lo.abs().max(hi.abs()).max(1e-290);
        if hi - lo < least {
            let mid = 0.5 * lo + 0.5 * hi;
            (mid - least, mid + least)
        } else {
            (lo, hi)
        }
    }
}

/// Widen one of the ranges so that both axes have the same units per pixel
/// on a plotting area of `pw` x `ph` pixels.
fn equalize(x: (f64, f64), y: (f64, f64), pw: f64, ph: f64) -> ((f64, f64), (f64, f64)) {
    let sx = (x.1 - x.0) / pw;
    let sy = (y.1 - y.0) / ph;
    if sx > sy {
        let half = 0.5 * sx * ph;
        let c = 0.5 * (y.0 + y.1);
        (x, (c - half, c + half))
    } else {
        let half = 0.5 * sy * pw;
        let c = 0.5 * (x.0 + x.1);
        ((c - half, c + half), y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(hay: &str, needle: &str) -> usize {
        hay.matches(needle).count()
    }

    /// Data whose axis ranges sent plotters' tick search into an endless
    /// loop (a tampered track file made `wip report` hang): spans that
    /// overflow, spans below the ends' rounding, both on linear, log and
    /// equal-aspect axes. Each plot renders, on ranges with a finite span
    /// of at least 1e-9 of their magnitude.
    #[test]
    fn ranges_plotters_cannot_tick_are_made_plottable() {
        let cases: [(&str, Vec<f64>); 5] = [
            ("overflowing span", vec![-1e308, 0.0, 1e308]),
            ("below rounding", vec![1e6, 1e6 + 1e-12, 1e6]),
            ("tiny and huge", vec![1e-320, 1e308]),
            ("one huge value", vec![f64::MAX, f64::MAX]),
            // Found by the `plot` fuzz target: 1e-299 to 0.9 on a log axis,
            // whose ends were within ±1e300 but their ratio overflowed.
            ("six hundred decades", vec![1e-299, 0.9, 1e299]),
        ];
        for (what, y) in cases {
            let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
            for plot in [
                LinePlot::new(what, "x", "y").series("s", &x, &y),
                LinePlot::new(what, "x", "y").series("s", &x, &y).log_y(),
                LinePlot::new(what, "x", "y")
                    .series("s", &y, &y)
                    .equal_aspect(),
            ] {
                assert!(plot.to_svg().is_ok(), "{what}");
            }
        }
        for (range, log) in [
            ((-1e308, 1e308), false),
            ((f64::MAX, f64::MAX), false),
            ((1e6, 1e6 + 1e-12), false),
            ((0.0, 0.0), false),
            ((f64::NAN, 1.0), false),
            ((1e-320, 1e308), true),
            ((1e-299, 1e299), true),
            ((3.0, 3.0), true),
            ((-1.0, 1.0), true),
        ] {
            let (lo, hi) = plottable(range, log);
            assert!(
                lo.is_finite() && hi.is_finite() && (hi - lo).is_finite(),
                "{range:?}"
            );
            assert!(
                hi - lo >= 1e-9 * lo.abs().max(hi.abs()),
                "{range:?}: {lo} {hi}"
            );
            if log {
                assert!(lo > 0.0 && hi / lo >= 1.0 + 1e-9, "{range:?}: {lo} {hi}");
                assert!((hi / lo).is_finite(), "{range:?}: {lo} {hi}");
            }
        }
    }

    #[test]
    fn the_legend_goes_to_the_emptiest_corner() {
        let p = LinePlot::new("t", "x", "y");
        // A rising line fills the lower left and the upper right.
        let x: Vec<f64> = (0..=100).map(f64::from).collect();
        let pieces = vec![vec![x.iter().map(|&v| (v, v)).collect::<Vec<_>>()]];
        let corner = p.legend_corner(&pieces, (0.0, 100.0), (0.0, 100.0));
        assert!(matches!(
            corner,
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
        ));
        // Data only in the upper right: any other corner.
        let pieces = vec![vec![vec![(90.0, 90.0); 10]]];
        let corner = p.legend_corner(&pieces, (0.0, 100.0), (0.0, 100.0));
        assert!(!matches!(corner, SeriesLabelPosition::UpperRight));
    }

    #[test]
    fn contains_title_labels_legend_and_one_path_per_series() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let a: Vec<f64> = x.iter().map(|t| t.sin()).collect();
        let b: Vec<f64> = x.iter().map(|t| t.cos()).collect();
        let svg = LinePlot::new("Pendulum energy", "t [s]", "E [J]")
            .series("alpha-series", &x, &a)
            .series("beta-series", &x, &b)
            .to_svg()
            .unwrap();
        assert!(svg.starts_with("<svg") || svg.contains("<svg"));
        for s in [
            "Pendulum energy",
            "t [s]",
            "E [J]",
            "alpha-series",
            "beta-series",
        ] {
            assert!(svg.contains(s), "missing {s:?}");
        }
        // Data lines are <polyline>s in the series colours: one per series, plus
        // one legend sample each (legend samples are PathElements = polylines too).
        for c in [PALETTE[0], PALETTE[1]] {
            let rgb = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert_eq!(
                count(
                    &svg,
                    &format!("polyline fill=\"none\" opacity=\"1\" stroke=\"{rgb}\"")
                ),
                2,
                "colour {rgb}"
            );
        }
    }

    #[test]
    fn non_finite_points_are_skipped_and_lines_broken() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.0, 1.0, f64::NAN, 3.0, f64::INFINITY, 5.0];
        let svg = LinePlot::new("gaps", "x", "y")
            .series("s", &x, &y)
            .points("p", &[f64::NAN, 1.0], &[1.0, f64::NEG_INFINITY])
            .to_svg()
            .unwrap();
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
        // Three finite runs -> three data polylines, plus the legend sample.
        let rgb = format!(
            "#{:02X}{:02X}{:02X}",
            PALETTE[0].0, PALETTE[0].1, PALETTE[0].2
        );
        assert_eq!(count(&svg, &format!("stroke=\"{rgb}\"")), 4);
    }

    #[test]
    fn empty_constant_and_log_data_render() {
        let empty = LinePlot::new("empty", "x", "y")
            .series("none", &[], &[])
            .to_svg()
            .unwrap();
        assert!(empty.contains("none"));
        let constant = LinePlot::new("const", "x", "y")
            .series("c", &[0.0, 1.0], &[2.0, 2.0])
            .hline(2.0, "bound")
            .to_svg()
            .unwrap();
        assert!(constant.contains("bound") && !constant.contains("NaN"));
        let log = LinePlot::new("log", "h [s]", "error")
            .log_y()
            .series("e", &[1.0, 2.0, 3.0], &[1e-12, 0.0, -1.0])
            .to_svg()
            .unwrap();
        assert!(!log.contains("NaN") && !log.contains("inf"));
        let eq = LinePlot::new("xy", "x [m]", "y [m]")
            .equal_aspect()
            .series("path", &[0.0, 10.0], &[0.0, 1.0])
            .to_svg()
            .unwrap();
        assert!(!eq.contains("NaN"));
    }

    #[test]
    fn length_mismatch_and_bad_size_are_errors() {
        let e = LinePlot::new("t", "x", "y")
            .series("bad", &[1.0], &[])
            .to_svg()
            .unwrap_err();
        assert!(e.to_string().contains("bad"), "{e}");
        let e = LinePlot::new("t", "x", "y")
            .size(10, 10)
            .to_svg()
            .unwrap_err();
        assert!(matches!(e, PlotError::InvalidSize { .. }));
    }

    #[test]
    fn thinning_keeps_extremes_and_order() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, ((i as f64) * 0.01).sin()))
            .collect();
        let thin = thin_min_max(&pts, 1000);
        assert!(thin.len() <= 1002 && thin.len() > 500);
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0));
        let max = thin.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = thin.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!(max > 0.9999 && min < -0.9999);
    }

    #[test]
    fn tick_labels_are_short_and_distinct() {
        let f = tick_formatter(-2e-12, 2e-12, false);
        assert_eq!(f(&1e-12), "1e-12");
        assert_eq!(f(&0.0), "0");
        assert_ne!(f(&1e-12), f(&2e-12));
        let f = tick_formatter(0.0, 100.0, false);
        assert_eq!(f(&20.0), "20");
        let f = tick_formatter(-1.0, 1.0, false);
        assert_eq!(f(&-0.4), "-0.4");
        let f = tick_formatter(1e-15, 1.0, true);
        assert_eq!(f(&1e-12), "1e-12");
        assert_eq!(f(&0.01), "0.01");
    }

    #[test]
    fn poses_get_a_dot_an_arrow_and_a_label_and_the_legend_can_go_below() {
        let pose = |x: f64, theta: f64, label: &str| Pose {
            x,
            y: 0.5,
            theta,
            label: label.into(),
        };
        let base = LinePlot::new("Path", "x [m]", "y [m]")
            .size(400, 300)
            .equal_aspect()
            .series("plan", &[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0])
            .line_width(3)
            .poses(
                "waypoint, heading",
                RGBColor(1, 2, 3),
                vec![pose(0.0, 0.0, "start <0 s>"), pose(2.0, f64::NAN, "free")],
            );
        let over = base.clone().to_svg().unwrap();
        let below = base.legend_below().to_svg().unwrap();
        for svg in [&over, &below] {
            assert!(
                svg.contains("start &lt;0 s&gt;") && svg.contains("\nfree\n"),
                "{svg}"
            );
            assert!(svg.contains("\nwaypoint, heading\n") && svg.contains("\nplan\n"));
            assert!(!svg.contains("NaN"));
            // The pose's colour is used (dots, arrows, labels).
            assert!(count(svg, "#010203") >= 3);
        }
        // The legend rows below the axes make the picture taller.
        assert!(over.contains("height=\"300\""));
        assert!(below.contains("height=\"328\""), "{below}");
        assert!(
            count(&below, "stroke-width=\"3\"") >= 2,
            "the wide line and its swatch"
        );
    }

    #[test]
    fn equal_aspect_gives_equal_scales() {
        let (x, y) = equalize((0.0, 10.0), (0.0, 1.0), 500.0, 250.0);
        let sx = (x.1 - x.0) / 500.0;
        let sy = (y.1 - y.0) / 250.0;
        assert!((sx - sy).abs() < 1e-12 && x == (0.0, 10.0));
    }
}
