//! Pinned headings are angles: `theta_deg: -90` and `270` name the same
//! direction, yet as the continuous heading of the NLP they differ by a full
//! turn, and the plan for the wrong one turns the robot once more (5.3× the
//! effort on a lab route). By default each pinned heading after the start
//! takes the winding nearest the path's own heading there: the direction of
//! travel along the chord from the previous pose (forwards or backwards,
//! whichever is nearer the heading so far), unwrapped continuously from the
//! start, which stays as written. `"heading_winding": "exact"` keeps every
//! heading as written and warns where that adds full turns.

use crate::spec::{NodePose, RawPose, RawSpec};
use crate::warnings::SpecWarning;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// How pinned headings are wound (the spec's `heading_winding`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HeadingWinding {
    /// Each pinned heading in the winding nearest the path's own heading.
    #[default]
    Nearest,
    /// Every heading exactly as written (full turns included).
    Exact,
}

impl HeadingWinding {
    pub(crate) fn is_default(&self) -> bool {
        *self == HeadingWinding::Nearest
    }
}

/// `angle` plus the whole turns that bring it nearest `reference`; `angle`
/// itself when it is within half a turn (a tie keeps it).
fn nearest_winding(angle: f64, reference: f64) -> f64 {
    let off = angle - reference;
    if off.abs() <= PI * (1.0 + 1e-12) {
        return angle;
    }
    angle - TAU * (off / TAU).round()
}

/// The field a pose's heading was written in (`goal.theta_deg`).
fn heading_field(raw: &RawSpec, i: usize, n_poses: usize) -> String {
    let (name, pose): (String, &RawPose) = if i + 1 == n_poses {
        ("goal".into(), &raw.goal)
    } else {
        (format!("waypoints[{}]", i - 1), &raw.waypoints[i - 1])
    };
    let unit = if pose.theta_deg.is_some() {
        "theta_deg"
    } else {
        "theta"
    };
    format!("{name}.{unit}")
}

/// Wind the pinned headings of `poses` (the start first) as `winding` says,
/// with a warning for each heading rewound (nearest) or kept full turns
/// away from the nearest winding (exact).
pub(crate) fn wind(
    raw: &RawSpec,
    poses: &mut [NodePose],
    winding: HeadingWinding,
) -> Vec<SpecWarning> {
    let mut warnings = Vec::new();
    let Some(mut heading) = poses.first().and_then(|p| p.theta) else {
        return warnings;
    };
    for i in 1..poses.len() {
        let (a, b) = (poses[i - 1], poses[i]);
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let scale = 1.0 + a.x.abs().max(a.y.abs()).max(b.x.abs()).max(b.y.abs());
        // The direction of travel into this pose: along the chord, forwards
        // or backwards, nearest the heading so far (forwards on a tie).
        let travel = if dx.hypot(dy) > 1e-9 * scale {
            let forwards = nearest_winding(dy.atan2(dx), heading);
            let backwards = nearest_winding(forwards + PI, heading);
            if (backwards - heading).abs() < (forwards - heading).abs() - 1e-9 {
                backwards
            } else {
                forwards
            }
        } else {
            heading
        };
        heading = match b.theta {
            Some(given) => {
                let nearest = nearest_winding(given, travel);
                if nearest != given {
                    let field = heading_field(raw, i, poses.len());
                    match winding {
                        HeadingWinding::Nearest => {
                            poses[i].theta = Some(nearest);
                            warnings.push(SpecWarning::HeadingRewound {
                                field,
                                given,
                                used: nearest,
                            });
                        }
                        HeadingWinding::Exact => warnings.push(SpecWarning::ExtraTurns {
                            field,
                            given,
                            nearest,
                        }),
                    }
                }
                poses[i].theta.expect("a pinned heading")
            }
            None => travel,
        };
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_heading_within_half_a_turn_stays_and_another_moves_by_whole_turns() {
        assert_eq!(nearest_winding(PI, 0.0), PI, "a tie keeps the heading");
        assert_eq!(nearest_winding(-PI / 2.0, PI), -PI / 2.0 + TAU);
        assert_eq!(
            nearest_winding(5.0 * TAU + 0.1, 0.0),
            5.0 * TAU + 0.1 - 5.0 * TAU
        );
        assert_eq!(nearest_winding(0.3, 0.0), 0.3);
    }
}
