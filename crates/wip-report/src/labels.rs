//! Placing text labels beside points of a plot, clear of what is drawn.
//!
//! What is drawn is rasterised onto a grid of [`CELL`]-pixel cells, each
//! holding the weight of the ink on it: a line series' (heavier for one the
//! labels must keep off, such as an obstacle's margin), a mark's (dots,
//! arrows, crosses). Lines on the same pixels (runs that follow the plan)
//! cover the same cells, so a bundle costs what one line costs. A label is
//! tried at candidate places around its point, nearest first: right below,
//! right above, left below, left above, above, below, then the same further
//! out. A place costs the weights of the cells under it plus a little per
//! step out; a place over an earlier label or outside the plotting area is
//! taken only when none other is left. The cheapest place wins.

/// An axis-aligned box in pixels (`l < r`, `t < b`, y downwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PixelBox {
    pub l: f64,
    pub t: f64,
    pub r: f64,
    pub b: f64,
}

impl PixelBox {
    /// The box of `w`×`h` pixels with its top-left corner at `(l, t)`.
    pub fn at(l: f64, t: f64, w: f64, h: f64) -> PixelBox {
        PixelBox {
            l,
            t,
            r: l + w,
            b: t + h,
        }
    }

    pub fn overlaps(&self, o: &PixelBox) -> bool {
        self.l < o.r && o.l < self.r && self.t < o.b && o.t < self.b
    }

    fn within(&self, o: &PixelBox) -> bool {
        self.l >= o.l && self.r <= o.r && self.t >= o.t && self.b <= o.b
    }

    fn grown(&self, by: f64) -> PixelBox {
        PixelBox {
            l: self.l - by,
            t: self.t - by,
            r: self.r + by,
            b: self.b + by,
        }
    }

    /// The point of the box nearest to `p`.
    pub fn nearest(&self, p: (f64, f64)) -> (f64, f64) {
        (p.0.clamp(self.l, self.r), p.1.clamp(self.t, self.b))
    }
}

/// Side of a grid cell (px).
const CELL: f64 = 2.0;
/// Weight of a cell under a line.
pub(crate) const LINE: u8 = 1;
/// Weight of a cell under a line labels keep off (an obstacle, its margin).
pub(crate) const KEEP_OFF: u8 = 12;
/// Weight of a cell under a mark (a dot, an arrow, a cross).
pub(crate) const MARK: u8 = 3;
/// Cost per step out (px of [`RING`]): a step is worth covering a third of a
/// line across the label (a line across a 14 px label covers 7 cells).
const RING_COST: f64 = 2.5;
/// Distance between rings of candidate places (px).
const RING: f64 = 10.0;
/// Rings of candidate places.
const RINGS: usize = 5;
/// Gap between a point and its label at the first ring (px).
const GAP: f64 = 7.0;
/// Cost of a place over an earlier label or outside the plotting area.
const UNUSABLE: f64 = 1e9;

/// What labels keep clear of, and the labels placed so far.
#[derive(Debug, Clone)]
pub(crate) struct LabelPlacer {
    area: PixelBox,
    cols: usize,
    rows: usize,
    ink: Vec<u8>,
    placed: Vec<PixelBox>,
}

impl LabelPlacer {
    /// Labels go inside `area` (the plotting area).
    pub fn new(area: PixelBox) -> LabelPlacer {
        let cols = ((area.r - area.l) / CELL).ceil().max(1.0) as usize;
        let rows = ((area.b - area.t) / CELL).ceil().max(1.0) as usize;
        LabelPlacer {
            area,
            cols,
            rows,
            ink: vec![0; cols * rows],
            placed: Vec::new(),
        }
    }

    /// The cell of pixel `p`, if inside the area.
    fn cell(&self, p: (f64, f64)) -> Option<usize> {
        let (c, r) = ((p.0 - self.area.l) / CELL, (p.1 - self.area.t) / CELL);
        let inside = c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows;
        inside.then(|| r as usize * self.cols + c as usize)
    }

    fn ink_at(&mut self, p: (f64, f64), weight: u8) {
        if let Some(i) = self.cell(p) {
            self.ink[i] = self.ink[i].max(weight);
        }
    }

    /// A drawn polyline (pixels) of `weight` ([`LINE`], [`KEEP_OFF`] or [`MARK`]).
    pub fn add_line(&mut self, points: &[(f64, f64)], weight: u8) {
        if let [p] = points {
            self.ink_at(*p, weight);
        }
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) / (0.5 * CELL))
                .ceil()
                .min(1e5) as usize;
            for k in 0..=steps {
                let s = k as f64 / steps.max(1) as f64;
                self.ink_at((a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1)), weight);
            }
        }
    }

    /// A drawn mark covering `b`.
    pub fn add_mark(&mut self, b: PixelBox) {
        let mut y = b.t;
        while y <= b.b {
            let mut x = b.l;
            while x <= b.r {
                self.ink_at((x, y), MARK);
                x += 0.5 * CELL;
            }
            y += 0.5 * CELL;
        }
    }

    /// The summed weights of the cells under `b`.
    pub fn ink_under(&self, b: &PixelBox) -> u32 {
        let Some(b) = self.clip(b) else { return 0 };
        let (c0, c1) = (b.0 .0, b.1 .0);
        (b.0 .1..=b.1 .1)
            .map(|r| {
                self.ink[r * self.cols + c0..=r * self.cols + c1]
                    .iter()
                    .map(|&w| u32::from(w))
                    .sum::<u32>()
            })
            .sum()
    }

    /// The first and last (column, row) of the cells under `b`, if any.
    fn clip(&self, b: &PixelBox) -> Option<((usize, usize), (usize, usize))> {
        let col = |x: f64| ((x - self.area.l) / CELL).floor();
        let row = |y: f64| ((y - self.area.t) / CELL).floor();
        let (c0, c1) = (col(b.l).max(0.0), col(b.r).min(self.cols as f64 - 1.0));
        let (r0, r1) = (row(b.t).max(0.0), row(b.b).min(self.rows as f64 - 1.0));
        (c0 <= c1 && r0 <= r1).then_some(((c0 as usize, r0 as usize), (c1 as usize, r1 as usize)))
    }

    fn cost(&self, b: &PixelBox, ring: usize) -> f64 {
        let unusable = !b.within(&self.area) || self.placed.iter().any(|p| p.overlaps(b));
        f64::from(u8::from(unusable)) * UNUSABLE
            + f64::from(self.ink_under(b))
            + RING_COST * ring as f64
    }

    /// The place of a `w`×`h` label beside `at`, now taken (see the module
    /// docs), and whether it is off the first ring (far enough from its
    /// point to want a leader line).
    pub fn place(&mut self, at: (f64, f64), w: f64, h: f64) -> (PixelBox, bool) {
        let mut best: Option<(f64, PixelBox, usize)> = None;
        for ring in 0..RINGS {
            let d = GAP + RING * ring as f64;
            let (x, y) = at;
            for (l, t) in [
                (x + d, y + d - 2.0),
                (x + d, y - d + 2.0 - h),
                (x - d - w, y + d - 2.0),
                (x - d - w, y - d + 2.0 - h),
                (x - 0.5 * w, y - d - 4.0 - h),
                (x - 0.5 * w, y + d + 4.0),
            ] {
                let b = PixelBox::at(l, t, w, h);
                let c = self.cost(&b, ring);
                if best.is_none_or(|(bc, _, _)| c < bc) {
                    best = Some((c, b, ring));
                }
            }
        }
        let (_, b, ring) = best.expect("candidates are tried");
        // The next labels keep off this one (and its leader line).
        self.placed.push(b.grown(1.0));
        if ring > 0 {
            self.add_line(&[at, b.nearest(at)], MARK);
        }
        (b, ring > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
        (0..=72)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / 72.0;
                (cx + r * a.cos(), cy + r * a.sin())
            })
            .collect()
    }

    /// A point just left of a circle kept off, whose rim runs through the
    /// usual place, with a bundle of path lines through the point: the
    /// label goes off the rim, and a second label at the same point does
    /// not go over the first.
    #[test]
    fn labels_keep_off_margins_and_each_other() {
        let area = PixelBox::at(0.0, 0.0, 400.0, 300.0);
        let mut placer = LabelPlacer::new(area);
        let rim = circle(240.0, 150.0, 60.0);
        placer.add_line(&rim, KEEP_OFF);
        let at = (175.0, 150.0);
        for k in 0..6 {
            let dy = f64::from(k) * 0.3;
            placer.add_line(&[(175.0, 0.0 + dy), (175.0, 300.0 + dy)], LINE);
        }
        let rim_only = {
            let mut p = LabelPlacer::new(area);
            p.add_line(&rim, KEEP_OFF);
            p
        };
        let usual = PixelBox::at(at.0 + GAP, at.1 + 5.0, 80.0, 14.0);
        assert!(
            rim_only.ink_under(&usual) > 0,
            "the set-up puts the rim there"
        );
        let (first, _) = placer.place(at, 80.0, 14.0);
        assert_eq!(rim_only.ink_under(&first), 0, "{first:?} is on the rim");
        let (second, _) = placer.place(at, 80.0, 14.0);
        assert!(!second.overlaps(&first), "{second:?} over {first:?}");
        assert_eq!(rim_only.ink_under(&second), 0, "{second:?} is on the rim");
        assert!(second.within(&area));
    }

    /// Nothing in the way: the usual place, right below the point.
    #[test]
    fn a_free_label_sits_right_below_its_point() {
        let mut placer = LabelPlacer::new(PixelBox::at(0.0, 0.0, 400.0, 300.0));
        let (b, far) = placer.place((100.0, 100.0), 50.0, 14.0);
        assert!(!far);
        assert_eq!((b.l, b.t), (107.0, 105.0));
    }

    /// A bundle of lines on the same pixels covers what one line covers.
    #[test]
    fn lines_on_the_same_pixels_count_once() {
        let area = PixelBox::at(0.0, 0.0, 100.0, 100.0);
        let (mut one, mut six) = (LabelPlacer::new(area), LabelPlacer::new(area));
        one.add_line(&[(0.0, 50.0), (100.0, 50.0)], LINE);
        for _ in 0..6 {
            six.add_line(&[(0.0, 50.0), (100.0, 50.0)], LINE);
        }
        let b = PixelBox::at(20.0, 40.0, 30.0, 20.0);
        assert!(one.ink_under(&b) > 0);
        assert_eq!(one.ink_under(&b), six.ink_under(&b));
    }
}
