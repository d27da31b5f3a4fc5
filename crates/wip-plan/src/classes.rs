//! Homotopy classes of paths among the obstacle discs, and a cheap planar
//! search for the shortest paths of distinct classes (the multi-start's
//! initial guesses, [`crate::multistart`]).
//!
//! A path from the start through the waypoints to the goal passes each disc
//! on one side: its [`Signature`] says how, one character per disc, against
//! the straight chords between the pinned poses (the reference route): `=`
//! when the path winds round the disc's centre as the chords do, `+` when
//! it winds once more counter-clockwise (it passes the disc on the other
//! side, keeping the disc to its left), `-` once more clockwise, `>` and `<`
//! for more turns either way. All these paths share their ends, so their
//! winding angles differ by whole turns: paths of distinct signatures cannot
//! be deformed into one another without crossing a disc, and each class has
//! its own local optimum.
//!
//! The search runs on a visibility graph: points sampled round every
//! inflated disc, the pinned poses, and the straight edges between them that
//! keep out of every disc. Its states are (leg, vertex, crossings): the leg
//! between two consecutive pinned poses, and how often the path so far has
//! crossed each disc's branch cut (the ray from its centre towards −x), the
//! discrete part of its winding angle. A best-first search over these states
//! pops the goal once per crossing vector, shortest first: the k shortest
//! paths of distinct classes.

use crate::spec::Spec;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::{PI, TAU};

/// Points sampled round each inflated disc for the visibility graph.
const SAMPLES_PER_DISC: usize = 12;

/// The search considers at most this many discs (those nearest the pinned
/// poses' chords); the others are left to the guess's push-out.
pub const MAX_SEARCH_DISCS: usize = 16;

/// The search stops after this many popped states, with the paths found so far.
const MAX_POPS: usize = 50_000;

/// How a path passes each disc, one character per disc in the spec's order
/// (see the module's doc): `=`, `+`, `-`, `>` or `<`.
pub type Signature = String;

/// The signature of a path (`path[k]` is node k's `(x, y)`, from the start
/// to the goal) among the spec's discs.
pub fn signature(spec: &Spec, path: &[(f64, f64)]) -> Signature {
    let chords: Vec<(f64, f64)> = spec.poses.iter().map(|p| (p.x, p.y)).collect();
    spec.obstacles
        .iter()
        .map(|o| {
            // A chord may run through the centre, where its winding angle
            // jumps by a half turn: the angles are taken round a point a
            // hair beside it (inside the disc, so the path's class is the same).
            let c = (o.x + 1e-7 * o.radius * 0.6, o.y + 1e-7 * o.radius * 0.8);
            let turns = ((winding_angle(path, c) - winding_angle(&chords, c)) / TAU).round();
            match turns as i64 {
                0 => '=',
                1 => '+',
                -1 => '-',
                n if n > 1 => '>',
                _ => '<',
            }
        })
        .collect()
}

/// The angle a path winds round `centre` (rad, counter-clockwise positive):
/// the sum of each step's angle increment, wrapped to (−π, π].
fn winding_angle(path: &[(f64, f64)], centre: (f64, f64)) -> f64 {
    path.windows(2)
        .map(|w| wrap(angle(w[1], centre) - angle(w[0], centre)))
        .sum()
}

fn angle(p: (f64, f64), c: (f64, f64)) -> f64 {
    (p.1 - c.1).atan2(p.0 - c.0)
}

/// An angle difference wrapped to (−π, π].
fn wrap(d: f64) -> f64 {
    let w = d - TAU * (d / TAU).round();
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// A planar path found by [`shortest_classes`]: one polyline per leg
/// between consecutive pinned poses (each from its pose to the next).
#[derive(Debug, Clone)]
pub struct PlanarPath {
    /// `legs[i]` runs from pinned pose i to pinned pose i + 1.
    pub legs: Vec<Vec<(f64, f64)>>,
}

/// A disc as the search sees it: centre and inflated radius.
type Disc = ((f64, f64), f64);

/// An edge of the visibility graph: the vertex it leads to, its length and
/// the branch cuts it crosses, as (disc, ±1).
type Edge = (usize, f64, Vec<(usize, i8)>);

/// The visibility graph of a spec's discs and pinned poses.
struct Graph {
    points: Vec<(f64, f64)>,
    /// Per vertex: (neighbour, length, branch-cut crossings as (disc, ±1)).
    edges: Vec<Vec<Edge>>,
    /// The vertex of each pinned pose.
    poses: Vec<usize>,
}

/// The discs the search considers: not out of reach, the nearest
/// [`MAX_SEARCH_DISCS`] to the chords between the pinned poses, as
/// (centre, inflated radius).
fn search_discs(spec: &Spec) -> Vec<Disc> {
    let chord_distance = |c: (f64, f64)| {
        spec.poses
            .windows(2)
            .map(|w| segment_distance((w[0].x, w[0].y), (w[1].x, w[1].y), c))
            .fold(f64::INFINITY, f64::min)
    };
    let mut discs: Vec<(f64, Disc)> = spec
        .obstacles
        .iter()
        .enumerate()
        .filter(|(j, _)| !spec.discs_out_of_reach.contains(j))
        .map(|(_, o)| {
            let r = o.radius + spec.robot_radius;
            (chord_distance((o.x, o.y)) - r, ((o.x, o.y), r))
        })
        .collect();
    discs.sort_by(|a, b| a.0.total_cmp(&b.0));
    discs.truncate(MAX_SEARCH_DISCS);
    discs.into_iter().map(|(_, d)| d).collect()
}

/// The distance from `c` to the segment `a`–`b`.
fn segment_distance(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let s = if l2 > 0.0 {
        (((c.0 - a.0) * dx + (c.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + s * dx - c.0).hypot(a.1 + s * dy - c.1)
}

impl Graph {
    fn new(spec: &Spec, discs: &[Disc]) -> Graph {
        let mut points: Vec<(f64, f64)> = spec.poses.iter().map(|p| (p.x, p.y)).collect();
        let poses = (0..points.len()).collect();
        // On a circle a little outside the inflated one, far enough out that
        // the chord between neighbouring samples keeps out of the disc.
        let out = 1.02 / (PI / SAMPLES_PER_DISC as f64).cos();
        for &(c, r) in discs {
            for i in 0..SAMPLES_PER_DISC {
                let a = TAU * (i as f64 + 0.5) / SAMPLES_PER_DISC as f64;
                let p = (c.0 + out * r * a.cos(), c.1 + out * r * a.sin());
                // A sample inside another disc is of no use.
                if discs
                    .iter()
                    .all(|&(d, s)| (p.0 - d.0).hypot(p.1 - d.1) >= s)
                {
                    points.push(p);
                }
            }
        }
        let n = points.len();
        let mut edges = vec![Vec::new(); n];
        for a in 0..n {
            for b in a + 1..n {
                let (p, q) = (points[a], points[b]);
                if discs.iter().any(|&(c, r)| segment_distance(p, q, c) < r) {
                    continue;
                }
                let crossings: Vec<(usize, i8)> = discs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, &(c, _))| {
                        let raw = angle(q, c) - angle(p, c);
                        let turns = ((wrap(raw) - raw) / TAU).round() as i8;
                        (turns != 0).then_some((j, turns))
                    })
                    .collect();
                let length = (q.0 - p.0).hypot(q.1 - p.1);
                let back = crossings.iter().map(|&(j, t)| (j, -t)).collect();
                edges[a].push((b, length, crossings));
                edges[b].push((a, length, back));
            }
        }
        Graph {
            points,
            edges,
            poses,
        }
    }
}

/// A search state: the leg, the vertex, the branch-cut crossings so far.
type State = (usize, usize, Vec<i8>);

/// A state's estimated total length (its length so far plus the straight
/// distance left) and order of insertion (ties go to the earlier).
#[derive(PartialEq)]
struct Entry {
    estimate: f64,
    seq: usize,
    state: usize,
}

impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // BinaryHeap is a max-heap: the lowest cost first, then the earliest.
        other
            .estimate
            .total_cmp(&self.estimate)
            .then(other.seq.cmp(&self.seq))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The search's states, their best costs and parents, and its open list.
#[derive(Default)]
struct Frontier {
    states: Vec<State>,
    parent: Vec<Option<usize>>,
    best: Vec<f64>,
    done: Vec<bool>,
    index: HashMap<State, usize>,
    heap: BinaryHeap<Entry>,
    seq: usize,
}

impl Frontier {
    /// Reach `s` at length `cost` from state `from`, if that is shorter
    /// than before; `left` is a lower bound on the length still to go.
    fn push(&mut self, s: State, cost: f64, left: f64, from: Option<usize>) {
        let i = match self.index.get(&s) {
            Some(&i) => i,
            None => {
                self.index.insert(s.clone(), self.states.len());
                self.states.push(s);
                self.parent.push(None);
                self.best.push(f64::INFINITY);
                self.done.push(false);
                self.states.len() - 1
            }
        };
        if !self.done[i] && cost < self.best[i] {
            self.best[i] = cost;
            self.parent[i] = from;
            self.seq += 1;
            self.heap.push(Entry {
                estimate: cost + left,
                seq: self.seq,
                state: i,
            });
        }
    }
}

/// Up to `k` shortest planar paths through the pinned poses in order, of
/// distinct branch-cut crossings (hence distinct homotopy classes), shortest
/// first; none when the poses cannot be joined outside the discs. Paths that
/// cross a cut more than once either way (loops round a disc) are not searched.
///
/// An A* search: states are taken in order of their length so far plus the
/// straight distance left through the remaining poses, a lower bound that
/// never decreases along an edge, so the goal's states still come out
/// shortest first while the search looks at few of the many classes of
/// paths to the vertices on the way.
pub fn shortest_classes(spec: &Spec, k: usize) -> Vec<PlanarPath> {
    let discs = search_discs(spec);
    let graph = Graph::new(spec, &discs);
    let legs = graph.poses.len() - 1;
    let goal = graph.poses[legs];
    let point = |v: usize| graph.points[v];
    let distance = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0).hypot(b.1 - a.1);
    // The straight length from pose i + 1 on to the goal, through the poses.
    let mut after: Vec<f64> = vec![0.0; legs];
    for i in (0..legs.saturating_sub(1)).rev() {
        after[i] = after[i + 1] + distance(point(graph.poses[i + 1]), point(graph.poses[i + 2]));
    }
    let left = |leg: usize, v: usize| distance(point(v), point(graph.poses[leg + 1])) + after[leg];
    let mut f = Frontier::default();
    f.push(
        (0, graph.poses[0], vec![0; discs.len()]),
        0.0,
        left(0, graph.poses[0]),
        None,
    );
    let mut found = Vec::new();
    let mut pops = 0;
    while let Some(Entry { state, .. }) = f.heap.pop() {
        if f.done[state] {
            continue;
        }
        let cost = f.best[state];
        f.done[state] = true;
        pops += 1;
        if pops > MAX_POPS {
            break;
        }
        let (leg, v, crossings) = f.states[state].clone();
        if leg + 1 == legs && v == goal {
            found.push(trace(&graph, &f.states, &f.parent, state));
            if found.len() == k {
                break;
            }
            continue;
        }
        // At the leg's end: on to the next leg from the same point.
        if leg + 1 < legs && v == graph.poses[leg + 1] {
            f.push(
                (leg + 1, v, crossings.clone()),
                cost,
                left(leg + 1, v),
                Some(state),
            );
        }
        for (w, length, cuts) in &graph.edges[v] {
            let mut next = crossings.clone();
            let mut looped = false;
            for &(j, t) in cuts {
                next[j] += t;
                looped |= next[j].abs() > 1;
            }
            if !looped {
                f.push((leg, *w, next), cost + length, left(leg, *w), Some(state));
            }
        }
    }
    found
}

/// The path to a popped goal state, split into its legs.
fn trace(
    graph: &Graph,
    states: &[State],
    parent: &[Option<usize>],
    mut state: usize,
) -> PlanarPath {
    let mut chain = vec![state];
    while let Some(p) = parent[state] {
        chain.push(p);
        state = p;
    }
    chain.reverse();
    let mut legs: Vec<Vec<(f64, f64)>> = vec![Vec::new(); graph.poses.len() - 1];
    for &s in &chain {
        let (leg, v, _) = &states[s];
        let p = graph.points[*v];
        if legs[*leg].last() != Some(&p) {
            legs[*leg].push(p);
        }
    }
    // A leg whose pose repeats the previous one (a turn on the spot) holds only that point.
    for (i, leg) in legs.iter_mut().enumerate() {
        if leg.is_empty() {
            leg.push(graph.points[graph.poses[i]]);
        }
    }
    PlanarPath { legs }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_above_a_disc_has_it_on_its_right_and_below_on_its_left() {
        let above = [(-1.0, 0.0), (0.0, 1.0), (1.0, 0.0)];
        let below = [(-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)];
        assert!(winding_angle(&above, (0.0, 0.0)) < 0.0);
        assert!(winding_angle(&below, (0.0, 0.0)) > 0.0);
        // Both sides together wind once round the centre.
        let round: Vec<(f64, f64)> = above.iter().chain(below.iter().rev()).copied().collect();
        assert!((winding_angle(&round, (0.0, 0.0)).abs() - TAU).abs() < 1e-12);
    }

    #[test]
    fn the_two_shortest_classes_past_one_disc_go_round_either_side_at_the_tangent_length() {
        // One disc on the straight line from the start to the goal: the
        // shortest path on either side is two tangents and an arc.
        let text = r#"{
            "h": 0.05,
            "start": { "x": 0, "y": 0, "theta_deg": 0 },
            "goal": { "t": 4, "x": 4, "y": 0, "theta_deg": 0 },
            "obstacles": [ { "x": 2, "y": 0, "radius": 0.5 } ],
            "robot_radius": 0.1
        }"#;
        let spec = Spec::from_json_str(text, std::path::Path::new("")).unwrap();
        let paths = shortest_classes(&spec, 2);
        assert_eq!(paths.len(), 2);
        let polyline = |p: &PlanarPath| -> Vec<(f64, f64)> { p.legs.concat() };
        let classes: Vec<Signature> = paths
            .iter()
            .map(|p| signature(&spec, &polyline(p)))
            .collect();
        assert_ne!(classes[0], classes[1]);
        let r: f64 = 0.6;
        let d: f64 = 2.0;
        let tangent = (d * d - r * r).sqrt();
        let exact = 2.0 * tangent + r * (PI - 2.0 * (r / d).acos());
        for p in &paths {
            let length: f64 = polyline(p)
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum();
            // The sampled circle lies 2 % outside the disc and cuts corners.
            assert!(
                length > exact && length < exact * 1.02,
                "{length} against {exact}"
            );
        }
    }
}
