//! Distance rows: the inequality rows of the NLP that keep the robot's
//! centre out of every obstacle disc inflated by the robot's radius, at every
//! node and at the midpoint of every step (so that no step cuts a corner of
//! a disc between two nodes that clear it), and within a waypoint's
//! position tolerance at its node.
//!
//! Each row is the squared distance `g = (px − cx)² + (py − cy)²` of a point
//! `p` (a node, or the mean of two consecutive nodes) from a centre `c`:
//! bounded below by `(radius + robot_radius)²` for an obstacle, above by
//! `tolerance²` for a waypoint; smooth everywhere, with constant second
//! derivatives. Rows come per obstacle (the N + 1 nodes, then the N
//! midpoints), then one per waypoint with a position tolerance
//! (docs/CONTRACTS.md, plan multipliers).
//!
//! A solve may use a subset of them ([`DistanceRows::near`]): most clearance
//! rows sit far from their disc and never bind, yet each adds a row and a
//! slack to every KKT system IPOPT factorises. The planner solves with the
//! rows near the initial path, checks every row at the answer and, while some
//! is violated, solves again with the rows near the answer added
//! (`crate::solve`); multipliers are reported for all rows
//! ([`DistanceRows::expand`]), zero for the rows left out.

use crate::spec::{Obstacle, Spec};
use crate::transcription::INF;
use wip_model::layout::Layout;
use wip_model::state::{X, Y};

/// The distance rows of a spec: obstacles' clearance, waypoints' tolerance.
#[derive(Debug, Clone)]
pub struct DistanceRows {
    obstacles: Vec<Obstacle>,
    /// The obstacles no motion comes near ([`Spec::discs_out_of_reach`]).
    out_of_reach: Vec<usize>,
    robot_radius: f64,
    layout: Layout,
    rows: Vec<DistanceRow>,
    /// Each row's index among all the spec's rows.
    index: Vec<usize>,
    /// Number of all the spec's rows.
    n_all: usize,
}

/// What a distance row keeps: out of an obstacle, or near a waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RowKind {
    /// Out of `obstacles[j]` inflated by the robot's radius.
    Obstacle(usize),
    /// Within the position tolerance of waypoint `i` (the index in the
    /// spec's `poses`, where 0 is the start: 1 is the first waypoint).
    Tolerance(usize),
}

/// One distance row: `lower ≤ |p − centre|² ≤ upper`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceRow {
    /// What the row is for.
    pub kind: RowKind,
    /// The point of the path.
    pub point: PathPoint,
    /// The centre the distance is from.
    pub centre: (f64, f64),
    /// Lower bound on the squared distance (−∞ for a tolerance).
    pub lower: f64,
    /// Upper bound on the squared distance (∞ for an obstacle).
    pub upper: f64,
    /// The factor IPOPT's row is multiplied by: `1 / max(1 m, d)²` for the
    /// row's distance `d` (the tolerance, or the disc's inflated radius), so
    /// that a row far larger than a metre is of order one at its bound
    /// (1 for every distance up to a metre).
    pub scale: f64,
    /// Whether no motion within the bounds can make the row bind (its
    /// disc or tolerance is out of reach, the module `reach`).
    pub out_of_reach: bool,
}

impl DistanceRow {
    /// The bounds of the row as IPOPT sees it (scaled; infinite ones stay so).
    pub fn scaled_bounds(&self) -> (f64, f64) {
        let scaled = |b: f64| if b.abs() >= INF { b } else { b * self.scale };
        (scaled(self.lower), scaled(self.upper))
    }
}

/// The scale of a row whose bound is the distance `d` (m).
fn row_scale(d: f64) -> f64 {
    1.0 / d.max(1.0).powi(2)
}

/// A point of the path as a weighted sum of nodes: a node (weight 1) or a
/// step's midpoint (two nodes, weight ½ each).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathPoint {
    /// Node k.
    Node(usize),
    /// The midpoint of step k (between nodes k and k + 1).
    Midpoint(usize),
}

impl PathPoint {
    fn nodes(self) -> ([usize; 2], [f64; 2], usize) {
        match self {
            PathPoint::Node(k) => ([k, k], [1.0, 0.0], 1),
            PathPoint::Midpoint(k) => ([k, k + 1], [0.5, 0.5], 2),
        }
    }

    /// Where it is in words: "node 12", "between nodes 12 and 13".
    pub fn describe(self) -> String {
        match self {
            PathPoint::Node(k) => format!("node {k}"),
            PathPoint::Midpoint(k) => format!("between nodes {k} and {}", k + 1),
        }
    }
}

/// The number of distance rows of `spec`: `2N + 1` per obstacle, one per
/// waypoint with a position tolerance.
pub(crate) fn row_count(spec: &Spec) -> usize {
    let tolerances = spec
        .poses
        .iter()
        .filter(|p| p.tolerance.and_then(|t| t.position).is_some())
        .count();
    spec.obstacles.len().saturating_mul(2 * spec.n_steps + 1) + tolerances
}

/// The diagonal of the bounding box of a spec's pinned positions (m).
fn pinned_extent(spec: &Spec) -> f64 {
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for p in &spec.poses {
        lo = (lo.0.min(p.x), lo.1.min(p.y));
        hi = (hi.0.max(p.x), hi.1.max(p.y));
    }
    (hi.0 - lo.0).hypot(hi.1 - lo.1)
}

impl DistanceRows {
    /// The rows of `spec`'s obstacles and waypoint tolerances (none without).
    pub fn new(spec: &Spec) -> DistanceRows {
        let n = spec.n_steps;
        let mut rows = Vec::new();
        for (j, o) in spec.obstacles.iter().enumerate() {
            let points = (0..=n)
                .map(PathPoint::Node)
                .chain((0..n).map(PathPoint::Midpoint));
            let reach = o.radius + spec.robot_radius;
            let out_of_reach = spec.discs_out_of_reach.contains(&j);
            for point in points {
                rows.push(DistanceRow {
                    kind: RowKind::Obstacle(j),
                    point,
                    centre: (o.x, o.y),
                    lower: reach.powi(2),
                    upper: INF,
                    scale: row_scale(reach),
                    out_of_reach,
                });
            }
        }
        for (i, p) in spec.poses.iter().enumerate() {
            if let Some(d) = p.tolerance.and_then(|t| t.position) {
                rows.push(DistanceRow {
                    kind: RowKind::Tolerance(i),
                    point: PathPoint::Node(p.node),
                    centre: (p.x, p.y),
                    lower: -INF,
                    upper: d * d,
                    scale: row_scale(d),
                    out_of_reach: spec.tolerances_out_of_reach.contains(&i),
                });
            }
        }
        let n_all = rows.len();
        DistanceRows {
            obstacles: spec.obstacles.clone(),
            out_of_reach: spec.discs_out_of_reach.clone(),
            robot_radius: spec.robot_radius,
            layout: spec.layout(),
            rows,
            index: (0..n_all).collect(),
            n_all,
        }
    }

    /// The rows of `spec` that a solve starting at `z` is likely to need:
    /// every tolerance row, every row `keep` names (indices among all the
    /// spec's rows), and each obstacle row whose point at `z` lies within
    /// `margin` times the inflated radius of the disc's edge (inside it
    /// included). `keep` may be shorter than the rows (the rest not named).
    ///
    /// The margin's length is capped at `margin` times the extent of the
    /// pinned positions (their bounding box's diagonal), so that a huge disc
    /// does not pull in every row within its radius. Rows out of reach are
    /// left out unless `keep` names them.
    pub fn near(spec: &Spec, z: &[f64], margin: f64, keep: &[bool]) -> DistanceRows {
        let all = DistanceRows::new(spec);
        let extent = pinned_extent(spec);
        let wanted: Vec<bool> = (0..all.n_rows())
            .map(|r| {
                let row = &all.rows[r];
                let length = row.lower.sqrt();
                let length = if extent > 0.0 {
                    length.min(extent)
                } else {
                    length
                };
                keep.get(r).copied().unwrap_or(false)
                    || (!row.out_of_reach
                        && match row.kind {
                            RowKind::Tolerance(_) => true,
                            RowKind::Obstacle(_) => all.distance(z, r) < margin * length,
                        })
            })
            .collect();
        all.subset(&wanted)
    }

    /// The rows of `spec` a solve needs: all but those out of reach.
    pub fn needed(spec: &Spec) -> DistanceRows {
        let all = DistanceRows::new(spec);
        let wanted: Vec<bool> = all.rows.iter().map(|r| !r.out_of_reach).collect();
        all.subset(&wanted)
    }

    /// These rows, only those `wanted` says (one flag per row here).
    fn subset(mut self, wanted: &[bool]) -> DistanceRows {
        self.rows = std::mem::take(&mut self.rows)
            .into_iter()
            .zip(wanted)
            .filter_map(|(row, &w)| w.then_some(row))
            .collect();
        self.index = self
            .index
            .iter()
            .zip(wanted)
            .filter_map(|(&r, &w)| w.then_some(r))
            .collect();
        self
    }

    /// Number of all the spec's rows (those left out included).
    pub fn n_all_rows(&self) -> usize {
        self.n_all
    }

    /// For each of all the spec's rows, whether it is one of these.
    pub fn membership(&self) -> Vec<bool> {
        let mut v = vec![false; self.n_all];
        for &r in &self.index {
            v[r] = true;
        }
        v
    }

    /// Values of these rows (multipliers) spread over all the spec's rows,
    /// zero on the rows left out.
    pub fn expand(&self, values: &[f64]) -> Vec<f64> {
        let mut all = vec![0.0; self.n_all];
        for (&r, &v) in self.index.iter().zip(values) {
            all[r] = v;
        }
        all
    }

    /// Values over all the spec's rows restricted to these rows.
    pub fn restrict(&self, all: &[f64]) -> Vec<f64> {
        self.index
            .iter()
            .map(|&r| all.get(r).copied().unwrap_or(0.0))
            .collect()
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &DistanceRow {
        &self.rows[r]
    }

    /// The rows.
    pub fn rows(&self) -> &[DistanceRow] {
        &self.rows
    }

    /// The point's position at `z`.
    fn position(&self, z: &[f64], point: PathPoint) -> (f64, f64) {
        let (nodes, w, count) = point.nodes();
        let (mut x, mut y) = (0.0, 0.0);
        for i in 0..count {
            x += w[i] * z[self.layout.state(nodes[i], X)];
            y += w[i] * z[self.layout.state(nodes[i], Y)];
        }
        (x, y)
    }

    /// The rows' values (squared distances, scaled by each row's
    /// [`DistanceRow::scale`]) at `z`.
    pub fn values(&self, z: &[f64], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&self.rows) {
            let (x, y) = self.position(z, row.point);
            *o = ((x - row.centre.0).powi(2) + (y - row.centre.1).powi(2)) * row.scale;
        }
    }

    /// How far row `r` is inside its bound (m; negative when violated): an
    /// obstacle row's clearance from its inflated disc, a tolerance row's
    /// distance left before the tolerance.
    pub fn distance(&self, z: &[f64], r: usize) -> f64 {
        let row = &self.rows[r];
        let (x, y) = self.position(z, row.point);
        let d = (x - row.centre.0).hypot(y - row.centre.1);
        match row.kind {
            RowKind::Obstacle(_) => d - row.lower.sqrt(),
            RowKind::Tolerance(_) => row.upper.sqrt() - d,
        }
    }

    /// The Jacobian's pattern, rows numbered from `first_row`: x then y of
    /// each node the point involves.
    pub fn jacobian_structure(&self, first_row: usize) -> (Vec<usize>, Vec<usize>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for r in 0..self.n_rows() {
            let (nodes, _, count) = self.rows[r].point.nodes();
            for &k in &nodes[..count] {
                for j in [X, Y] {
                    rows.push(first_row + r);
                    cols.push(self.layout.state(k, j));
                }
            }
        }
        (rows, cols)
    }

    /// The Jacobian's values in the order of [`DistanceRows::jacobian_structure`]:
    /// `∂g/∂x_k = 2 w_k (px − ox)`, likewise for y (times the row's scale).
    pub fn jacobian_values(&self, z: &[f64], vals: &mut [f64]) {
        let mut at = 0;
        for row in &self.rows {
            let (x, y) = self.position(z, row.point);
            let (_, w, count) = row.point.nodes();
            for wi in &w[..count] {
                vals[at] = 2.0 * wi * (x - row.centre.0) * row.scale;
                vals[at + 1] = 2.0 * wi * (y - row.centre.1) * row.scale;
                at += 2;
            }
        }
    }

    /// The second derivatives, constant: `(row r, variable a, variable b,
    /// coefficient)` with `a ≥ b`, so that the Lagrangian's Hessian gains
    /// `λ_r · coefficient` at `(a, b)`.
    pub fn hessian_terms(&self) -> Vec<(usize, usize, usize, f64)> {
        let mut terms = Vec::new();
        for (r, row) in self.rows.iter().enumerate() {
            let (nodes, w, count) = row.point.nodes();
            for j in [X, Y] {
                for a in 0..count {
                    for b in 0..=a {
                        let (va, vb) = (
                            self.layout.state(nodes[a], j),
                            self.layout.state(nodes[b], j),
                        );
                        let (hi, lo) = (va.max(vb), va.min(vb));
                        terms.push((r, hi, lo, 2.0 * w[a] * w[b] * row.scale));
                    }
                }
            }
        }
        terms
    }

    /// Moves every node of a path (`path[k]` is node k's `(x, y)`), except
    /// the pinned ones, that lies inside an inflated disc out to 1.3 times
    /// its inflated radius, along the ray from the centre (sideways of the
    /// path's direction when it sits on the centre); a few sweeps settle
    /// points pushed from one disc into another. Used on initial guesses, so
    /// that IPOPT does not start inside an obstacle.
    pub fn push_out(&self, path: &mut [(f64, f64)], pinned: &[usize]) {
        for _sweep in 0..4 {
            let mut moved = false;
            for k in 0..path.len() {
                if pinned.contains(&k) {
                    continue;
                }
                for (j, o) in self.obstacles.iter().enumerate() {
                    // A disc no motion comes near bends no guess.
                    if self.out_of_reach.contains(&j) {
                        continue;
                    }
                    let reach = o.radius + self.robot_radius;
                    let (dx, dy) = (path[k].0 - o.x, path[k].1 - o.y);
                    // Squares first: most nodes are far from most discs, and
                    // this runs 60 times per initial guess (`init::smooth_bends`).
                    let d2 = dx * dx + dy * dy;
                    if d2 >= reach * reach {
                        continue;
                    }
                    let d = d2.sqrt();
                    let (ux, uy) = if d > 1e-9 * reach {
                        (dx / d, dy / d)
                    } else {
                        // On the centre: sideways of the direction from the previous node.
                        let prev = path[k.saturating_sub(1)];
                        let (px, py) = (path[k].0 - prev.0, path[k].1 - prev.1);
                        let l = px.hypot(py);
                        if l > 0.0 {
                            (-py / l, px / l)
                        } else {
                            (0.0, 1.0)
                        }
                    };
                    path[k] = (o.x + 1.3 * reach * ux, o.y + 1.3 * reach * uy);
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
    }
}
