//! Where the robot can be at each node, bounded from the pinned positions:
//! a step moves the robot's centre by at most its kinematics' top speed
//! `c_f · 2 v_max` times its length (the displacement along the heading is
//! `h c_f (vφ1 + vφ2)` with every wheel rate within `v_max`; `c_f` is `rw`
//! with the paper's kinematics, `rw/2` rolling: `Params::body_velocity`),
//! so at node k the robot lies within `2 c_f v_max h_max |k − j|` of a
//! position pinned at node j, where `h_max` is the longest a step may last
//! (`h`, or `h · max_scale` with a free final time).
//!
//! Distance rows that cannot bind anywhere in that region change nothing
//! but the solve's cost: a huge disc far from every reachable point would
//! pull all its rows into a screened solve (many more iterations, and a
//! worse point), and a position tolerance larger than any distance the
//! robot can be from its waypoint leaves IPOPT a row with nothing to
//! converge on. The planner leaves them out of every solve and still
//! checks them at the answer.

use crate::spec::{NodePose, Obstacle};
use wip_model::Params;

/// A pinned position: the robot is within `slack` of `(x, y)` at `node`.
#[derive(Debug, Clone, Copy)]
struct Anchor {
    node: usize,
    x: f64,
    y: f64,
    slack: f64,
}

/// The region the robot can reach at every node.
#[derive(Debug, Clone)]
pub(crate) struct Reach {
    anchors: Vec<(usize, Anchor)>,
    /// The most one step moves the robot's centre (m), with a margin.
    step: f64,
    n_steps: usize,
}

/// What is left to the rounding and to IPOPT's tolerance on the dynamics:
/// a row counts as out of reach only beyond the bound by this share of it
/// plus [`ABSOLUTE_MARGIN`].
const RELATIVE_MARGIN: f64 = 1e-3;
const ABSOLUTE_MARGIN: f64 = 1e-3;

impl Reach {
    /// The reach of a spec's pinned poses (`poses[i]`, the waypoints'
    /// position tolerances as slack) at steps of at most `h_max`.
    pub fn new(
        params: &Params,
        v_max: f64,
        poses: &[NodePose],
        h_max: f64,
        n_steps: usize,
    ) -> Reach {
        let anchors = poses
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let slack = p.tolerance.and_then(|t| t.position).unwrap_or(0.0);
                let anchor = Anchor {
                    node: p.node,
                    x: p.x,
                    y: p.y,
                    slack,
                };
                (i, anchor)
            })
            .collect();
        Reach {
            anchors,
            step: params.body_velocity(v_max, v_max).0 * h_max * (1.0 + RELATIVE_MARGIN),
            n_steps,
        }
    }

    /// How far the robot can be from `anchor` at node `k` (m).
    fn radius(&self, a: &Anchor, k: f64) -> f64 {
        a.slack + self.step * (k - a.node as f64).abs() + ABSOLUTE_MARGIN
    }

    /// Whether the robot's centre, at every node and step midpoint, stays
    /// farther than `radius` (the disc's plus the robot's) from the centre
    /// `(x, y)`, whatever the motion within the bounds.
    ///
    /// Each pinned position keeps the robot away on an interval of nodes
    /// around its own (where its reach falls short of the disc); the disc
    /// is out of reach when those intervals cover the horizon's every node
    /// and midpoint (half nodes `0, ½, …, N`, counted in halves here).
    pub fn never_within(&self, x: f64, y: f64, radius: f64) -> bool {
        let mut covered: Vec<(i64, i64)> = self
            .anchors
            .iter()
            .filter_map(|(_, a)| {
                let gap = (x - a.x).hypot(y - a.y)
                    - a.slack
                    - ABSOLUTE_MARGIN
                    - radius * (1.0 + RELATIVE_MARGIN);
                // Apart at node k while |k − node| < gap / step.
                let w = gap / self.step;
                let w = w.min(1e15);
                (w > 0.0).then(|| {
                    let (lo, hi) = (2.0 * (a.node as f64 - w), 2.0 * (a.node as f64 + w));
                    (lo.floor() as i64 + 1, hi.ceil() as i64 - 1)
                })
            })
            .filter(|(lo, hi)| lo <= hi)
            .collect();
        covered.sort_unstable();
        let mut next = 0i64;
        for (lo, hi) in covered {
            if lo > next {
                break;
            }
            next = next.max(hi + 1);
        }
        next > 2 * self.n_steps as i64
    }

    /// The disc `o` inflated by `robot_radius` is out of reach.
    pub fn disc_out_of_reach(&self, o: &Obstacle, robot_radius: f64) -> bool {
        self.never_within(o.x, o.y, o.radius + robot_radius)
    }

    /// The farthest the robot can be from pose `i`'s position at its node
    /// (m; infinite when nothing bounds it), from the other poses.
    pub fn farthest_from(&self, i: usize) -> f64 {
        let (_, me) = self.anchors[i];
        self.anchors
            .iter()
            .filter(|(j, _)| *j != i)
            .map(|(_, a)| (me.x - a.x).hypot(me.y - a.y) + self.radius(a, me.node as f64))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(node: usize, x: f64) -> NodePose {
        NodePose {
            node,
            t: node as f64,
            x,
            y: 0.0,
            theta: Some(0.0),
            tolerance: None,
        }
    }

    #[test]
    fn the_reach_grows_with_the_distance_in_steps_from_a_pinned_pose() {
        let p = Params::default();
        // 10 steps of 0.1 s: a step moves at most 2 · 0.0331 · 50 · 0.1 = 0.331 m.
        let reach = Reach::new(&p, 50.0, &[pose(0, 0.0), pose(10, 1.0)], 0.1, 10);
        // A disc 10 m away is out of reach, one across the path is not.
        assert!(reach.disc_out_of_reach(
            &Obstacle {
                x: 10.0,
                y: 10.0,
                radius: 1.0
            },
            0.1
        ));
        assert!(!reach.disc_out_of_reach(
            &Obstacle {
                x: 0.5,
                y: 0.3,
                radius: 0.1
            },
            0.1
        ));
        // At node 5, 0.5 m from either pose: 5 steps reach 1.655 m, so a
        // disc whose edge is 1.5 m from the line at x = 0.5 can be touched.
        assert!(!reach.disc_out_of_reach(
            &Obstacle {
                x: 0.5,
                y: 2.0,
                radius: 0.5
            },
            0.0
        ));
        assert!(reach.disc_out_of_reach(
            &Obstacle {
                x: 0.5,
                y: 2.5,
                radius: 0.5
            },
            0.0
        ));
        // From the end pose, 1 m away and 10 steps off: 1 + 3.31 m and margins.
        let far = reach.farthest_from(0);
        assert!((4.31..4.32).contains(&far), "{far}");
    }

    #[test]
    fn rolling_wheels_reach_half_as_far_as_the_papers_kinematics() {
        let poses = [pose(0, 0.0), pose(10, 1.0)];
        let rolling = Params {
            kinematics: wip_model::Kinematics::Rolling,
            ..Params::default()
        };
        let (paper, half) = (
            Reach::new(&Params::default(), 50.0, &poses, 0.1, 10),
            Reach::new(&rolling, 50.0, &poses, 0.1, 10),
        );
        // From the end pose, 1 m away and 10 steps off: 1 + 3.31 m with the
        // paper's kinematics, 1 + 1.655 m rolling (margins aside).
        let (far, near) = (paper.farthest_from(0), half.farthest_from(0));
        assert!((2.655..2.665).contains(&near), "{near}");
        assert!(
            (far - 1.0 - 2.0 * (near - 1.0)).abs() < 0.02,
            "{far} {near}"
        );
        // A disc whose edge is 1.2 m off the path at x = 0.5 is within the
        // paper's reach at node 5 (1.655 m) and out of the rolling one's (0.83 m).
        let disc = Obstacle {
            x: 0.5,
            y: 1.7,
            radius: 0.5,
        };
        assert!(!paper.disc_out_of_reach(&disc, 0.0));
        assert!(half.disc_out_of_reach(&disc, 0.0));
    }
}
