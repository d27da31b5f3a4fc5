//! Gaps between obstacles too narrow for the robot, found before the solve.
//!
//! Two discs whose edges are closer than the robot is wide (twice its
//! radius) close the passage between them. When the straight way from one
//! pinned pose to the next runs between such a pair, the solve has to find
//! a way around; if none fits in the time it gets, IPOPT ends infeasible
//! after hundreds of iterations with advice about bounds. Said up front, it
//! names the two discs, the gap against the robot's width, and whether a way
//! around the discs (the connected group of discs the robot cannot pass
//! between) fits the time.

use crate::spec::{NodePose, Obstacle};

/// A gap too narrow for the robot across the way between two pinned poses.
#[derive(Debug, Clone, PartialEq)]
pub struct NarrowGap {
    /// The two obstacles (indices).
    pub discs: (usize, usize),
    /// The free space between their edges (m; negative when they overlap).
    pub gap: f64,
    /// The robot's width, twice its footprint radius (m).
    pub width: f64,
    /// The poses (indices in the spec's poses) the way runs between.
    pub between: (usize, usize),
    /// Whether the second pose is the goal.
    pub last: bool,
    /// The length of the shortest way around the group of discs the robot
    /// cannot pass between (m), and the most the robot covers in the time
    /// between the two poses (m).
    pub around: Option<(f64, f64)>,
}

impl std::fmt::Display for NarrowGap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use wip_format::num::short;
        let pose = |i: usize| match i {
            0 => "the start".to_string(),
            i if i == self.between.1 && self.last => "the goal".to_string(),
            i => format!("waypoints[{}]", i - 1),
        };
        let gap = self.gap.max(0.0);
        write!(
            f,
            "obstacles[{}] and obstacles[{}] leave {} m between their edges, {} m less than \
             the robot's width of {} m (twice robot_radius): the way from {} to {} runs \
             between them",
            self.discs.0,
            self.discs.1,
            short(gap),
            short(self.width - gap),
            short(self.width),
            pose(self.between.0),
            pose(self.between.1)
        )?;
        match self.around {
            Some((length, reach)) if length <= reach => write!(
                f,
                "; a way around them exists (about {} m, within the {} m the robot covers \
                 in that time)",
                short(length),
                short(reach)
            ),
            Some((length, reach)) => write!(
                f,
                "; the way around them (about {} m) is longer than the {} m the robot \
                 covers in that time: give it more time or move a waypoint",
                short(length),
                short(reach)
            ),
            None => f.write_str("; the plan must find a way around them"),
        }
    }
}

/// Whether segments `p1 p2` and `q1 q2` cross.
fn crosses(p1: (f64, f64), p2: (f64, f64), q1: (f64, f64), q2: (f64, f64)) -> bool {
    let side = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let (d1, d2) = (side(q1, q2, p1), side(q1, q2, p2));
    let (d3, d4) = (side(p1, p2, q1), side(p1, p2, q2));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The shortest way from `a` to `b` around the circle of centre `c` and
/// radius `r` (both points outside it); `None` when one lies inside.
fn way_around(a: (f64, f64), b: (f64, f64), c: (f64, f64), r: f64) -> Option<f64> {
    let (da, db) = ((a.0 - c.0).hypot(a.1 - c.1), (b.0 - c.0).hypot(b.1 - c.1));
    if da <= r || db <= r {
        return None;
    }
    let (ta, tb) = ((da * da - r * r).sqrt(), (db * db - r * r).sqrt());
    let between = ((a.0 - c.0) * (b.0 - c.0) + (a.1 - c.1) * (b.1 - c.1)) / (da * db);
    let arc = between.clamp(-1.0, 1.0).acos() - (r / da).acos() - (r / db).acos();
    Some(if arc > 0.0 {
        ta + tb + r * arc
    } else {
        (a.0 - b.0).hypot(a.1 - b.1)
    })
}

/// The discs connected to `start` by gaps narrower than `width`.
fn group(obstacles: &[Obstacle], width: f64, start: usize) -> Vec<usize> {
    let closed = |i: usize, j: usize| {
        let (a, b) = (&obstacles[i], &obstacles[j]);
        (a.x - b.x).hypot(a.y - b.y) - a.radius - b.radius < width
    };
    let mut members = vec![start];
    let mut next = 0;
    while next < members.len() {
        let i = members[next];
        for j in 0..obstacles.len() {
            if !members.contains(&j) && closed(i, j) {
                members.push(j);
            }
        }
        next += 1;
    }
    members
}

/// The narrow gaps the straight ways between consecutive `poses` run
/// through, with the way around each group when one can be bounded;
/// `max_speed` (m/s) and `stretch` (the largest time scale, 1 for a fixed
/// final time) bound the distance the robot covers.
pub(crate) fn narrow_gaps(
    obstacles: &[Obstacle],
    robot_radius: f64,
    poses: &[NodePose],
    max_speed: f64,
    stretch: f64,
) -> Vec<NarrowGap> {
    let width = 2.0 * robot_radius;
    let mut found = Vec::new();
    for (k, pair) in poses.windows(2).enumerate() {
        let (a, b) = ((pair[0].x, pair[0].y), (pair[1].x, pair[1].y));
        for i in 0..obstacles.len() {
            for j in i + 1..obstacles.len() {
                let (p, q) = (&obstacles[i], &obstacles[j]);
                let gap = (p.x - q.x).hypot(p.y - q.y) - p.radius - q.radius;
                if gap >= width || !crosses(a, b, (p.x, p.y), (q.x, q.y)) {
                    continue;
                }
                // The way around the group: around its enclosing circle.
                let members = group(obstacles, width, i);
                let n = members.len() as f64;
                let c = members.iter().fold((0.0, 0.0), |s, &m| {
                    (s.0 + obstacles[m].x / n, s.1 + obstacles[m].y / n)
                });
                let r = members
                    .iter()
                    .map(|&m| {
                        let o = &obstacles[m];
                        (o.x - c.0).hypot(o.y - c.1) + o.radius + robot_radius
                    })
                    .fold(0.0, f64::max);
                let time = (pair[1].t - pair[0].t) * stretch;
                let around = way_around(a, b, c, r).map(|l| (l, max_speed * time));
                found.push(NarrowGap {
                    discs: (i, j),
                    gap,
                    width,
                    between: (k, k + 1),
                    last: k + 2 == poses.len(),
                    around,
                });
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_way_around_a_circle_is_tangent_arc_tangent_and_straight_when_clear() {
        // From (-2, 0) to (2, 0) around the unit circle: 2 tangents of √3 and an arc of π/3.
        let l = way_around((-2.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0).unwrap();
        let want = 2.0 * 3f64.sqrt() + std::f64::consts::PI / 3.0;
        assert!((l - want).abs() < 1e-12, "{l} {want}");
        // A chord that misses the circle is the way.
        let l = way_around((-2.0, 3.0), (2.0, 3.0), (0.0, 0.0), 1.0).unwrap();
        assert!((l - 4.0).abs() < 1e-12);
        assert!(way_around((0.5, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0).is_none());
        assert!(crosses((0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)));
        assert!(!crosses((0.0, 0.5), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)));
    }
}
