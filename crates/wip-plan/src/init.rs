//! Initial guesses for the NLP.
//!
//! - [`interpolate`]: the paper's. Poses interpolated linearly between the
//!   pinned poses, everything else zero.
//! - [`consistent`]: a smooth path through the pinned poses whose tangent follows
//!   their headings (the robot cannot slide sideways), wheel rates recovered from
//!   the path by inverting the group update (13) step by step, wheel angles
//!   integrated with (14), tilt zero and the torques that the wheel rows of (15)
//!   need. The guess satisfies the kinematic rows nearly exactly and leaves
//!   only the tilt balance for the solver to find.
//!
//! Both bend their path around the obstacles (nodes inside an inflated disc
//! are pushed out, [`DistanceRows::push_out`]), so IPOPT starts in free space;
//! `consistent` also smooths the bent path and turns the headings along it.

/// The pinned nodes of a spec (start, waypoints, goal): never moved.
fn pinned_nodes(spec: &Spec) -> Vec<usize> {
    spec.poses.iter().map(|p| p.node).collect()
}

use crate::classes::PlanarPath;
use crate::distance::DistanceRows;
use crate::spec::Spec;
use wip_model::state::State;
use wip_model::state::{ALPHA, NX, PHI1, PHI2, THETA, VPHI1, VPHI2, X, Y};
use wip_model::Model;

/// Headings of every pinned pose, free ones interpolated in time from their neighbours.
fn resolved_headings(spec: &Spec) -> Vec<f64> {
    let poses = &spec.poses;
    let mut out = Vec::with_capacity(poses.len());
    for (i, p) in poses.iter().enumerate() {
        out.push(p.theta.unwrap_or_else(|| {
            // The start and the goal always have a heading, so both neighbours exist.
            let prev = poses[..i]
                .iter()
                .rev()
                .find(|q| q.theta.is_some())
                .expect("start has a heading");
            let next = poses[i + 1..]
                .iter()
                .find(|q| q.theta.is_some())
                .expect("goal has a heading");
            let s = (p.t - prev.t) / (next.t - prev.t);
            prev.theta.unwrap() + s * (next.theta.unwrap() - prev.theta.unwrap())
        }));
    }
    out
}

/// The paper's guess: poses interpolated linearly between the pinned poses, other states and the controls zero.
pub fn interpolate(spec: &Spec) -> Vec<f64> {
    let l = spec.layout();
    let mut z = vec![0.0; l.n_vars()];
    let th = resolved_headings(spec);
    for (i, pair) in spec.poses.windows(2).enumerate() {
        let (a, b) = (pair[0], pair[1]);
        for k in a.node..=b.node {
            let s = (k - a.node) as f64 / (b.node - a.node) as f64;
            z[l.state(k, X)] = a.x + s * (b.x - a.x);
            z[l.state(k, Y)] = a.y + s * (b.y - a.y);
            z[l.state(k, THETA)] = th[i] + s * (th[i + 1] - th[i]);
        }
    }
    let mut path: Vec<(f64, f64)> = (0..=spec.n_steps)
        .map(|k| (z[l.state(k, X)], z[l.state(k, Y)]))
        .collect();
    DistanceRows::new(spec).push_out(&mut path, &pinned_nodes(spec));
    for (k, (x, y)) in path.into_iter().enumerate() {
        z[l.state(k, X)] = x;
        z[l.state(k, Y)] = y;
    }
    z[..NX].copy_from_slice(&spec.start_state);
    z
}

/// Per segment between pinned poses: chord length, duration, and direction of
/// travel (forwards when the chord runs along the mean heading, backwards
/// otherwise), from the resolved headings `th`.
fn segment_chords(spec: &Spec, th: &[f64]) -> Vec<(f64, f64, f64)> {
    spec.poses
        .windows(2)
        .enumerate()
        .map(|(i, pair)| {
            let (a, b) = (pair[0], pair[1]);
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let along = dx * (th[i].cos() + th[i + 1].cos()) + dy * (th[i].sin() + th[i + 1].sin());
            (
                dx.hypot(dy),
                b.t - a.t,
                if along < 0.0 { -1.0 } else { 1.0 },
            )
        })
        .collect()
}

/// Speed (m/s) through each interior pose: the mean of its two segments'
/// chord speeds `seg`, so that the path's velocity is continuous in time;
/// zero at a reversal. NaN at the start and goal, which are reached through
/// the time warp of [`smooth_poses`].
fn interior_speeds(spec: &Spec, seg: &[(f64, f64, f64)]) -> Vec<f64> {
    let segments = spec.poses.len() - 1;
    (0..spec.poses.len())
        .map(|i| {
            if i == 0 || i == segments {
                return f64::NAN;
            }
            let (l0, t0, s0) = seg[i - 1];
            let (l1, t1, s1) = seg[i];
            if s0 != s1 {
                0.0
            } else {
                0.5 * (l0 / t0 + l1 / t1)
            }
        })
        .collect()
}

/// Poses `(x, y, θ)` at every node along a smooth path through the pinned poses.
///
/// Each segment is a cubic Hermite curve whose end tangents point along the
/// poses' headings (backwards when the segment runs against them), with the
/// chord length as magnitude. The first and last segments are time-warped so
/// that the robot leaves the start and reaches the goal with zero speed.
/// Headings follow the tangent, unwrapped continuously and corrected linearly so
/// that they meet the pinned headings exactly (extra turns included).
fn smooth_poses(spec: &Spec) -> Vec<[f64; 3]> {
    let n = spec.n_steps;
    let th = resolved_headings(spec);
    let segments = spec.poses.len() - 1;
    let mut poses = vec![[0.0; 3]; n + 1];
    let seg = segment_chords(spec, &th);
    let speed = interior_speeds(spec, &seg);
    for (i, pair) in spec.poses.windows(2).enumerate() {
        let (a, b) = (pair[0], pair[1]);
        let (chord, duration, sigma) = seg[i];
        let (ta, tb) = (th[i], th[i + 1]);
        // Tangent magnitudes in curve units: speed × duration through interior
        // poses, the chord at the start and goal (where the warp sets the speed to zero).
        let mag = |j: usize| {
            if speed[j].is_nan() {
                chord
            } else {
                speed[j] * duration
            }
        };
        let (ma, mb) = (
            [sigma * mag(i) * ta.cos(), sigma * mag(i) * ta.sin()],
            [sigma * mag(i + 1) * tb.cos(), sigma * mag(i + 1) * tb.sin()],
        );
        let warp = |tau: f64| -> (f64, f64) {
            let first = i == 0;
            let last = i + 1 == segments;
            match (first, last) {
                (true, true) => (tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)),
                (true, false) => (tau * tau * (2.0 - tau), tau * (4.0 - 3.0 * tau)),
                (false, true) => {
                    let r = 1.0 - tau;
                    (1.0 - r * r * (2.0 - r), r * (4.0 - 3.0 * r))
                }
                (false, false) => (tau, 1.0),
            }
        };
        let mut prev_theta = ta;
        let mut raw = Vec::with_capacity(b.node - a.node + 1);
        for k in a.node..=b.node {
            let tau = (k - a.node) as f64 / (b.node - a.node) as f64;
            let (s, _) = warp(tau);
            let (h00, h10, h01, h11) = (
                2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                s.powi(3) - 2.0 * s * s + s,
                -2.0 * s.powi(3) + 3.0 * s * s,
                s.powi(3) - s * s,
            );
            let (d00, d10, d01, d11) = (
                6.0 * s * s - 6.0 * s,
                3.0 * s * s - 4.0 * s + 1.0,
                -6.0 * s * s + 6.0 * s,
                3.0 * s * s - 2.0 * s,
            );
            let x = h00 * a.x + h10 * ma[0] + h01 * b.x + h11 * mb[0];
            let y = h00 * a.y + h10 * ma[1] + h01 * b.y + h11 * mb[1];
            let tx = d00 * a.x + d10 * ma[0] + d01 * b.x + d11 * mb[0];
            let ty = d00 * a.y + d10 * ma[1] + d01 * b.y + d11 * mb[1];
            let theta = if tx.hypot(ty) > 1e-9 * (1.0 + chord) {
                let heading = (sigma * ty).atan2(sigma * tx);
                // Unwrap: the branch nearest the previous heading.
                let turns = ((prev_theta - heading) / std::f64::consts::TAU).round();
                heading + turns * std::f64::consts::TAU
            } else {
                ta + tau * (tb - ta)
            };
            prev_theta = theta;
            raw.push([x, y, theta]);
        }
        // Meet the pinned end headings exactly: spread the mismatch linearly.
        let m = raw.len() - 1;
        let (e0, e1) = (ta - raw[0][2], tb - raw[m][2]);
        for (j, p) in raw.iter_mut().enumerate() {
            let s = j as f64 / m as f64;
            p[2] += e0 + s * (e1 - e0);
        }
        for (j, p) in raw.into_iter().enumerate() {
            poses[a.node + j] = p;
        }
    }
    poses
}

/// Sweeps of [`smooth_bends`]: measured on six variants each of
/// `examples/obstacles-5.json` and `examples/obstacles-10.json` with every
/// disc moved by up to 0.25 m at random, both models (24 solves): 1009
/// IPOPT iterations in all, one failure and three worse local optima
/// without smoothing or steering; 859 with 20 sweeps, 793 with 60, 760 with
/// 60 and [`steer_along_bends`], never failing, both models at the same
/// optimum on every variant.
const SMOOTHING_SWEEPS: usize = 60;

/// Nodes pushed out of the discs sit on arcs with kinks where the path
/// enters and leaves them, and the accelerations of such a path are far
/// from any the robot can make (IPOPT's primal infeasibility at iteration 0
/// was 38.6 on `examples/obstacles-5.json`, against 6.2 on the paper's
/// task; 9.9 after smoothing). Each sweep moves every node that is not
/// pinned halfway to the mean of its neighbours, then pushes it out again.
fn smooth_bends(path: &mut [(f64, f64)], pinned: &[usize], rows: &DistanceRows) {
    if path.len() < 3 {
        return;
    }
    for _ in 0..SMOOTHING_SWEEPS {
        let prev = path.to_vec();
        for k in 1..path.len() - 1 {
            if pinned.contains(&k) {
                continue;
            }
            path[k].0 = 0.5 * prev[k].0 + 0.25 * (prev[k - 1].0 + prev[k + 1].0);
            path[k].1 = 0.5 * prev[k].1 + 0.25 * (prev[k - 1].1 + prev[k + 1].1);
        }
        rows.push_out(path, pinned);
    }
}

/// Nodes moved around an obstacle keep the heading of the path they were
/// moved off, which then points across the bend: the robot would have to
/// slide sideways, and the guess breaks the kinematic rows. Each moved
/// node and its neighbours within two nodes (not pinned) turn to the bent
/// path's tangent (central difference), the branch and the direction of
/// travel nearest their old heading. After [`smooth_bends`] nearly every
/// node has moved a little, so in practice every node but the pinned ones
/// turns, and on the unbent stretches that changes its heading little (it
/// already followed the path).
fn steer_along_bends(poses: &mut [[f64; 3]], moved: &[bool], pinned: &[usize]) {
    const REACH: usize = 2;
    let n = poses.len();
    if n < 3 || !moved.contains(&true) {
        return;
    }
    let old: Vec<[f64; 3]> = poses.to_vec();
    for k in 1..n - 1 {
        let near_moved = (k.saturating_sub(REACH)..=(k + REACH).min(n - 1)).any(|j| moved[j]);
        if !near_moved || pinned.contains(&k) {
            continue;
        }
        let (tx, ty) = (old[k + 1][0] - old[k - 1][0], old[k + 1][1] - old[k - 1][1]);
        if tx.hypot(ty) < 1e-9 {
            continue;
        }
        let theta = old[k][2];
        // Forwards or backwards: whichever is nearer the old heading.
        let (tx, ty) = if tx * theta.cos() + ty * theta.sin() < 0.0 {
            (-tx, -ty)
        } else {
            (tx, ty)
        };
        let heading = ty.atan2(tx);
        let turns = ((theta - heading) / std::f64::consts::TAU).round();
        poses[k][2] = heading + turns * std::f64::consts::TAU;
    }
}

/// The dynamically (almost) consistent guess.
pub fn consistent(spec: &Spec, model: &Model) -> Vec<f64> {
    let poses = smooth_poses(spec);
    let mut path: Vec<(f64, f64)> = poses.iter().map(|p| (p[0], p[1])).collect();
    let pinned = pinned_nodes(spec);
    let rows = DistanceRows::new(spec);
    let original = path.clone();
    rows.push_out(&mut path, &pinned);
    if path != original {
        smooth_bends(&mut path, &pinned, &rows);
    }
    let moved: Vec<bool> = poses
        .iter()
        .zip(&path)
        .map(|(p, q)| (p[0], p[1]) != *q)
        .collect();
    consistent_along(spec, model, poses, path, &moved)
}

/// The consistent guess along a planar path of another homotopy class
/// ([`crate::classes::shortest_classes`]): each node sits as far along the
/// path's leg, in arc length, as it sits along the smooth guess's segment
/// (so that the robot keeps that guess's speed profile, leaving the start
/// and reaching the goal at rest); then the path is smoothed and pushed out
/// of the discs as [`consistent`] does with its bends, and every node turns
/// along it.
pub fn along_class(spec: &Spec, model: &Model, planar: &PlanarPath) -> Vec<f64> {
    let poses = smooth_poses(spec);
    let mut path: Vec<(f64, f64)> = poses.iter().map(|p| (p[0], p[1])).collect();
    for (i, pair) in spec.poses.windows(2).enumerate() {
        let (a, b) = (pair[0].node, pair[1].node);
        let smooth = &path[a..=b];
        let fractions = arc_fractions(smooth);
        let leg = &planar.legs[i];
        let placed: Vec<(f64, f64)> = fractions.iter().map(|&f| point_at(leg, f)).collect();
        path[a..=b].copy_from_slice(&placed);
    }
    let pinned = pinned_nodes(spec);
    for &k in &pinned {
        path[k] = (poses[k][0], poses[k][1]);
    }
    let rows = DistanceRows::new(spec);
    rows.push_out(&mut path, &pinned);
    smooth_bends(&mut path, &pinned, &rows);
    let moved = vec![true; path.len()];
    consistent_along(spec, model, poses, path, &moved)
}

/// Each point's share of a polyline's arc length from its first point (evenly
/// spread when the polyline has no length).
fn arc_fractions(points: &[(f64, f64)]) -> Vec<f64> {
    let mut cumulative = vec![0.0];
    for w in points.windows(2) {
        let last = cumulative[cumulative.len() - 1];
        cumulative.push(last + (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1));
    }
    let total = cumulative[cumulative.len() - 1];
    let m = (points.len() - 1).max(1) as f64;
    cumulative
        .iter()
        .enumerate()
        .map(|(j, c)| if total > 0.0 { c / total } else { j as f64 / m })
        .collect()
}

/// The point a share `f` of the way along a polyline, in arc length.
fn point_at(polyline: &[(f64, f64)], f: f64) -> (f64, f64) {
    let lengths: Vec<f64> = polyline
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .collect();
    let mut rest = f.clamp(0.0, 1.0) * lengths.iter().sum::<f64>();
    for (w, l) in polyline.windows(2).zip(&lengths) {
        if rest <= *l && *l > 0.0 {
            let s = rest / l;
            return (
                w[0].0 + s * (w[1].0 - w[0].0),
                w[0].1 + s * (w[1].1 - w[0].1),
            );
        }
        rest -= l;
    }
    polyline[polyline.len() - 1]
}

/// The consistent guess on `poses` with their positions moved to `path`
/// (the nodes `moved` turn along it): wheel rates from the group update,
/// wheel angles integrated, torques from the wheel rows.
fn consistent_along(
    spec: &Spec,
    model: &Model,
    mut poses: Vec<[f64; 3]>,
    path: Vec<(f64, f64)>,
    moved: &[bool],
) -> Vec<f64> {
    let n = spec.n_steps;
    let h = spec.h;
    let p = model.params();
    let b = spec.bounds;
    let pinned = pinned_nodes(spec);
    for (p, (x, y)) in poses.iter_mut().zip(path) {
        (p[0], p[1]) = (x, y);
    }
    steer_along_bends(&mut poses, moved, &pinned);
    let l = spec.layout();
    let mut z = vec![0.0; l.n_vars()];
    let mut states: Vec<State> = vec![[0.0; NX]; n + 1];
    for (k, s) in states.iter_mut().enumerate() {
        s[X] = poses[k][0];
        s[Y] = poses[k][1];
        s[THETA] = poses[k][2];
    }
    // Invert the group update (13) on each step: heading increment w and forward
    // displacement u (least squares on the two position components).
    for k in 0..n {
        let (g0, g1) = (poses[k], poses[k + 1]);
        let w = g1[2] - g0[2];
        let (c, s) = (g0[2].cos(), g0[2].sin());
        let (dx, dy) = (g1[0] - g0[0], g1[1] - g0[1]);
        let (fx, fy) = (c * dx + s * dy, -s * dx + c * dy);
        let (sw, cw) = if w.abs() < 1e-6 {
            (1.0 - w * w / 6.0, w / 2.0 - w.powi(3) / 24.0)
        } else {
            (w.sin() / w, (1.0 - w.cos()) / w)
        };
        let u = (fx * sw + fy * cw) / (sw * sw + cw * cw);
        // u = h c_f (vφ1 + vφ2), w = −h c_y (vφ1 − vφ2), c_f / c_y = dw (docs/MODEL.md)
        let cf = p.kinematics.forward_gain(p);
        let sum = u / (h * cf);
        let diff = -w * p.dw / (h * cf);
        states[k][VPHI1] = (0.5 * (sum + diff)).clamp(-b.v_max, b.v_max);
        states[k][VPHI2] = (0.5 * (sum - diff)).clamp(-b.v_max, b.v_max);
        states[k + 1][PHI1] = states[k][PHI1] + h * states[k][VPHI1];
        states[k + 1][PHI2] = states[k][PHI2] + h * states[k][VPHI2];
    }
    states[0][ALPHA] = spec.start_state[ALPHA];
    for k in 0..n {
        // Torques that the wheel rows of (15) need: with τ = 0 the residual of
        // those rows is exactly h τ.
        let r = model.implicit_residual(h, &states[k], &[0.0, 0.0], &states[k + 1]);
        for j in 0..2 {
            let tau = r[7 + j] / h;
            z[l.control(k, j)] = if tau.is_finite() {
                tau.clamp(-b.tau_max, b.tau_max)
            } else {
                0.0
            };
        }
    }
    for (k, s) in states.iter().enumerate() {
        z[l.state(k, 0)..l.state(k, 0) + NX].copy_from_slice(s);
    }
    z[..NX].copy_from_slice(&spec.start_state);
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn example(name: &str) -> Spec {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name);
        Spec::from_file(&path).unwrap()
    }

    #[test]
    fn the_guess_around_obstacles_stays_out_keeps_its_pins_and_heads_along_its_path() {
        for name in ["obstacles-5.json", "obstacles-10.json"] {
            let spec = example(name);
            let model = Model::new(spec.params).unwrap();
            let z = consistent(&spec, &model);
            let l = spec.layout();
            let at = |k: usize, c: usize| z[l.state(k, c)];
            for k in 0..=spec.n_steps {
                for o in &spec.obstacles {
                    let d = (at(k, X) - o.x).hypot(at(k, Y) - o.y);
                    assert!(
                        d >= o.radius + spec.robot_radius,
                        "{name}: node {k} is {d} m from the disc at ({}, {})",
                        o.x,
                        o.y
                    );
                }
            }
            for p in &spec.poses {
                assert_eq!((at(p.node, X), at(p.node, Y)), (p.x, p.y), "{name}");
            }
            // Where the path bends round a disc the robot faces along it
            // (forwards or backwards): no sideways sliding.
            let mut worst: f64 = 0.0;
            for k in 1..spec.n_steps {
                let (tx, ty) = (at(k + 1, X) - at(k - 1, X), at(k + 1, Y) - at(k - 1, Y));
                let near = spec.obstacles.iter().any(|o| {
                    (at(k, X) - o.x).hypot(at(k, Y) - o.y) < 1.5 * (o.radius + spec.robot_radius)
                });
                if near && tx.hypot(ty) > 1e-6 {
                    let th = at(k, THETA);
                    let sideways = (tx * th.sin() - ty * th.cos()).abs() / tx.hypot(ty);
                    worst = worst.max(sideways);
                }
            }
            assert!(worst < 0.35, "{name}: sideways share {worst}");
        }
    }
}
