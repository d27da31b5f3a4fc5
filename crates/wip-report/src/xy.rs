//! The XY path figure, written as SVG directly: equal axes, the plan and the
//! tracked paths, waypoints with heading arrows (fixed-size arrowheads),
//! start and goal, and a legend *below* the axes so it never hides the path.

use crate::html::esc;
use crate::plot::PALETTE;
use std::fmt::Write as _;

/// Colours shared with the 3-D view.
pub const START: &str = "#2f855a";
pub const GOAL: &str = "#c53030";
pub const WAYPOINT: &str = "#6b46c1";

/// A path: name, colour (CSS), points, stroke width, dashed.
pub struct Path {
    pub name: String,
    pub color: String,
    pub pts: Vec<(f64, f64)>,
    pub width: f64,
    pub dashed: bool,
}

/// A marked pose: colour, position, heading, and a short text beside it.
pub struct Pose {
    pub color: &'static str,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub text: String,
}

/// The colour of palette entry `i` as CSS.
pub fn palette(i: usize) -> String {
    let c = PALETTE[i % PALETTE.len()];
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

fn nice_step(x: f64) -> f64 {
    let d = 10f64.powf(x.log10().floor());
    let m = x / d;
    (if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }) * d
}

/// Render the figure: `width` x `height` px of axes area plus title, labels
/// and legend rows (the SVG grows downwards for the legend).
pub fn xy_svg(title: &str, paths: &[Path], poses: &[Pose], width: u32, height: u32) -> String {
    let (w, h) = (width as f64, height as f64);
    let (left, right, top, bottom) = (62.0, 14.0, 34.0, 48.0);
    let (pw, ph) = (w - left - right, h - top - bottom);

    // Data box with padding, then equal scales, centred.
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
    paths
        .iter()
        .flat_map(|p| &p.pts)
        .for_each(|&(x, y)| add(x, y));
    poses.iter().for_each(|p| add(p.x, p.y));
    if !b.0.is_finite() {
        b = (0.0, 1.0, 0.0, 1.0);
    }
    let span = (b.1 - b.0).max(b.3 - b.2).max(1e-6);
    let pad = 0.08 * span;
    let (x0, x1, y0, y1) = (b.0 - pad, b.1 + pad, b.2 - pad, b.3 + pad);
    let scale = (pw / (x1 - x0)).min(ph / (y1 - y0));
    let (cxd, cyd) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (cxp, cyp) = (left + 0.5 * pw, top + 0.5 * ph);
    let px = |x: f64| cxp + (x - cxd) * scale;
    let py = |y: f64| cyp - (y - cyd) * scale;
    // Visible data range of the whole axes area.
    let (vx0, vx1) = (cxd - 0.5 * pw / scale, cxd + 0.5 * pw / scale);
    let (vy0, vy1) = (cyd - 0.5 * ph / scale, cyd + 0.5 * ph / scale);

    // Legend rows below the axes: entries laid out left to right.
    let mut entries: Vec<(String, String, &str)> = paths
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                p.color.clone(),
                if p.dashed { "dash" } else { "line" },
            )
        })
        .collect();
    entries.push(("waypoint, heading".into(), WAYPOINT.into(), "arrow"));
    entries.push(("start".into(), START.into(), "arrow"));
    entries.push(("goal".into(), GOAL.into(), "arrow"));
    let mut rows: Vec<Vec<(f64, usize)>> = vec![Vec::new()];
    let mut cursor = 0.0;
    for (i, e) in entries.iter().enumerate() {
        let ew = 34.0 + 7.0 * e.0.chars().count() as f64 + 16.0;
        if cursor + ew > w - 20.0 && cursor > 0.0 {
            rows.push(Vec::new());
            cursor = 0.0;
        }
        rows.last_mut().unwrap().push((cursor, i));
        cursor += ew;
    }
    let legend_h = rows.len() as f64 * 20.0 + 8.0;
    let total_h = h + legend_h;

    let mut s = String::new();
    let _ = write!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{th}\" viewBox=\"0 0 {width} {th}\" font-family=\"sans-serif\">\
         <rect width=\"100%\" height=\"100%\" fill=\"#FFFFFF\"/>\
         <text x=\"{tx}\" y=\"22\" font-size=\"20\" text-anchor=\"middle\">{title}</text>",
        th = total_h.round(),
        tx = w / 2.0,
        title = esc(title)
    );
    // Grid and tick labels: the same step on both axes.
    let step = nice_step((vx1 - vx0).max(vy1 - vy0) / 7.0);
    let decimals = (-(step.log10().floor() as i32)).max(0) as usize;
    let _ = write!(s, "<g stroke=\"#E6E6E6\" stroke-width=\"1\">");
    let mut gx = (vx0 / step).ceil() * step;
    let mut xticks = Vec::new();
    while gx <= vx1 + 1e-12 {
        let _ = write!(
            s,
            "<line x1=\"{0:.1}\" y1=\"{top}\" x2=\"{0:.1}\" y2=\"{1:.1}\"/>",
            px(gx),
            top + ph
        );
        xticks.push(gx);
        gx += step;
    }
    let mut gy = (vy0 / step).ceil() * step;
    let mut yticks = Vec::new();
    while gy <= vy1 + 1e-12 {
        let _ = write!(
            s,
            "<line x1=\"{left}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\"/>",
            py(gy),
            left + pw
        );
        yticks.push(gy);
        gy += step;
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#333\"/>"
    );
    let _ = write!(s, "<g font-size=\"13\" fill=\"#222\">");
    for &x in &xticks {
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{:.*}</text>",
            px(x),
            top + ph + 17.0,
            decimals,
            x + 0.0
        );
    }
    for &y in &yticks {
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{:.*}</text>",
            left - 6.0,
            py(y) + 4.0,
            decimals,
            y + 0.0
        );
    }
    let _ = write!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"15\" text-anchor=\"middle\">x [m]</text>\
         <text x=\"16\" y=\"{:.1}\" font-size=\"15\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.1})\">y [m]</text></g>",
        left + 0.5 * pw,
        top + ph + 38.0,
        top + 0.5 * ph,
        top + 0.5 * ph
    );
    // Paths, clipped to the axes.
    let _ = write!(
        s,
        "<clipPath id=\"xyclip\"><rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\"/></clipPath><g clip-path=\"url(#xyclip)\" fill=\"none\">"
    );
    for p in paths {
        let mut d = String::new();
        let mut pen_up = true;
        for &(x, y) in &p.pts {
            if !(x.is_finite() && y.is_finite()) {
                pen_up = true;
                continue;
            }
            let _ = write!(
                d,
                "{}{:.1},{:.1}",
                if pen_up { "M" } else { "L" },
                px(x),
                py(y)
            );
            pen_up = false;
        }
        let _ = write!(
            s,
            "<path d=\"{d}\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"{}/>",
            p.color,
            p.width,
            if p.dashed {
                " stroke-dasharray=\"6 4\""
            } else {
                ""
            }
        );
    }
    // Poses: heading arrows of fixed pixel length and a dot (clipped) ...
    let mut labels = String::new();
    let mut placed: Vec<(f64, f64)> = Vec::new();
    for p in poses {
        let (x, y) = (px(p.x), py(p.y));
        let (sn, cs) = p.theta.sin_cos();
        let len = 30.0;
        let (tx, ty) = (x + len * cs, y - len * sn);
        let head = |turn: f64| {
            let a = p.theta + std::f64::consts::PI + turn;
            (tx + 9.0 * a.cos(), ty - 9.0 * a.sin())
        };
        let (l, r) = (head(0.45), head(-0.45));
        let _ = write!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{y:.1}\" x2=\"{tx:.1}\" y2=\"{ty:.1}\" stroke=\"{c}\" stroke-width=\"2.2\"/>\
             <path d=\"M{tx:.1},{ty:.1}L{:.1},{:.1}L{:.1},{:.1}Z\" fill=\"{c}\"/>\
             <circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4.5\" fill=\"{c}\" stroke=\"#fff\" stroke-width=\"1\"/>",
            l.0,
            l.1,
            r.0,
            r.1,
            c = p.color
        );
        // ... and a label (not clipped), kept inside the figure and stacked
        // below an earlier one at the same spot (start = goal is common).
        let text_w = 6.8 * p.text.chars().count() as f64;
        let (mut lx, mut ly) = (x + 7.0, y + 16.0);
        let mut anchor = "start";
        if lx + text_w > w - 4.0 {
            lx = x - 7.0;
            anchor = "end";
        }
        while placed
            .iter()
            .any(|&(px0, py0)| (px0 - lx).abs() < 60.0 && (py0 - ly).abs() < 13.0)
        {
            ly += 14.0;
        }
        placed.push((lx, ly));
        let _ = write!(
            labels,
            "<text x=\"{lx:.1}\" y=\"{ly:.1}\" font-size=\"12\" fill=\"{}\" text-anchor=\"{anchor}\" \
             stroke=\"#fff\" stroke-width=\"3\" paint-order=\"stroke\">{}</text>",
            p.color,
            esc(&p.text)
        );
    }
    s.push_str("</g>");
    s.push_str(&labels);
    // Legend.
    let _ = write!(s, "<g font-size=\"13\" fill=\"#222\">");
    for (ri, row) in rows.iter().enumerate() {
        let y = h + 6.0 + ri as f64 * 20.0;
        for &(x0, i) in row {
            let (name, color, kind) = &entries[i];
            let x = 12.0 + x0;
            match *kind {
                "arrow" => {
                    let _ = write!(
                        s,
                        "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{color}\"/><line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{color}\" stroke-width=\"2\"/><path d=\"M{:.1},{y:.1}l-7,-4v8z\" fill=\"{color}\"/>",
                        x + 4.0,
                        x + 4.0,
                        x + 26.0,
                        x + 28.0
                    );
                }
                k => {
                    let _ = write!(
                        s,
                        "<line x1=\"{x:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{color}\" stroke-width=\"2.5\"{}/>",
                        x + 28.0,
                        if k == "dash" { " stroke-dasharray=\"6 4\"" } else { "" }
                    );
                }
            }
            let _ = write!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
                x + 34.0,
                y + 4.5,
                esc(name)
            );
        }
    }
    s.push_str("</g></svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_are_equal_and_everything_is_drawn() {
        let paths = [Path {
            name: "plan".into(),
            color: palette(0),
            pts: vec![(0.0, 0.0), (4.0, 1.0), (f64::NAN, f64::NAN), (4.0, 2.0)],
            width: 2.0,
            dashed: false,
        }];
        let poses = [Pose {
            color: START,
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            text: "start <0 s>".into(),
        }];
        let svg = xy_svg("Path", &paths, &poses, 400, 400);
        assert!(svg.contains("start &lt;0 s&gt;"));
        assert!(!svg.contains("NaN"));
        // The NaN breaks the path into two sub-paths.
        let d = svg.split("<path d=\"").nth(1).unwrap();
        assert_eq!(d.split('"').next().unwrap().matches('M').count(), 2);
        // Equal scales: the grid lines (same step in data units on both axes)
        // are equally far apart in pixels horizontally and vertically.
        let grid = svg.split("stroke-width=\"1\">").nth(1).unwrap();
        let grid = grid.split("</g>").next().unwrap();
        let (mut vx, mut hy) = (Vec::new(), Vec::new());
        for l in grid.split("<line ").skip(1) {
            let num = |k: &str| -> f64 {
                let a = l.find(&format!("{k}=\"")).unwrap() + k.len() + 2;
                l[a..].split('"').next().unwrap().parse().unwrap()
            };
            if num("x1") == num("x2") {
                vx.push(num("x1"));
            } else {
                hy.push(num("y1"));
            }
        }
        assert!(vx.len() >= 3 && hy.len() >= 3, "{vx:?} {hy:?}");
        let dx = vx[1] - vx[0];
        let dy = hy[1] - hy[0];
        assert!(
            (dx.abs() - dy.abs()).abs() < 0.2,
            "grid spacing {dx} vs {dy}"
        );
        assert!(svg.contains(">x [m]<") && svg.contains(">y [m]<"));
        assert!(svg.contains(">plan<") && svg.contains(">goal<"));
    }
}
