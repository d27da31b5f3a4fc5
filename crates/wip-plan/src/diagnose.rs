//! A failed solve explained in the user's terms: which dynamics rows and nodes
//! are most violated, the nearest waypoint, which bounds are active where,
//! which obstacles are entered or touched where, and for a non-finite
//! number, which function, node and variable produced it.

use crate::plan::Plan;
use crate::spec::Spec;
use crate::transcription::{row_name, Transcription};
use std::fmt::Write;

/// Group sorted node indices into ranges: `[3,4,5,9]` → "3–5, 9".
pub fn node_ranges(nodes: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < nodes.len() {
        let start = nodes[i];
        let mut end = start;
        while i + 1 < nodes.len() && nodes[i + 1] == end + 1 {
            i += 1;
            end = nodes[i];
        }
        parts.push(if start == end {
            format!("{start}")
        } else {
            format!("{start}–{end}")
        });
        i += 1;
    }
    parts.join(", ")
}

/// The pinned pose nearest in time to node `k`.
fn nearest_pose(spec: &Spec, k: usize) -> String {
    let (i, _) = spec
        .poses
        .iter()
        .enumerate()
        .min_by_key(|(_, p)| p.node.abs_diff(k))
        .expect("a spec has a start and a goal");
    spec.pose_name(i)
}

/// Active bounds of a plan: one line per kind, with the node ranges, and
/// the names of the bounds active (`tau_max`, `alpha_max`, `v_max`).
pub fn active_bounds(plan: &Plan) -> (Vec<String>, Vec<&'static str>) {
    let b = plan.bounds;
    let near = |v: f64, bound: f64| v.abs() >= bound * (1.0 - 1e-4);
    let mut lines = Vec::new();
    let mut names = Vec::new();
    let mut report = |name: &'static str, what: String, nodes: Vec<usize>| {
        if !nodes.is_empty() {
            lines.push(format!("{what} active on nodes {}", node_ranges(&nodes)));
            if !names.contains(&name) {
                names.push(name);
            }
        }
    };
    for j in 0..2 {
        let nodes = (0..plan.controls.len())
            .filter(|&k| near(plan.controls[k][j], b.tau_max))
            .collect();
        report(
            "tau_max",
            format!("torque bound |τ{}| ≤ {} N m", j + 1, b.tau_max),
            nodes,
        );
    }
    // The goal's tilt and rates are pinned to zero, not bounds: leave it out.
    let last = plan.states.len().saturating_sub(1);
    let nodes = (1..last)
        .filter(|&k| near(plan.states[k][3], b.alpha_max))
        .collect();
    report(
        "alpha_max",
        format!("tilt bound |α| ≤ {} rad", b.alpha_max),
        nodes,
    );
    for (j, name) in [(6, "vα"), (7, "vφ1"), (8, "vφ2")] {
        let nodes = (1..last)
            .filter(|&k| near(plan.states[k][j], b.v_max))
            .collect();
        report(
            "v_max",
            format!("rate bound |{name}| ≤ {} rad/s", b.v_max),
            nodes,
        );
    }
    (lines, names)
}

/// Explain a failed solve.
pub fn explain(
    spec: &Spec,
    nlp: &Transcription,
    plan: &Plan,
    residuals: &[f64],
    solution: &ipopt::Solution,
) -> String {
    let mut out = String::new();
    // The plan's status says it in plain words ("time limit of 2 s reached",
    // "interrupted", or IPOPT's status described); its iterations count
    // every solve of a screened plan.
    let _ = writeln!(
        out,
        "IPOPT stopped after {}: {}.",
        wip_format::num::count(plan.iterations, "iteration"),
        plan.status
    );
    if let Some(f) = &nlp.failure {
        let _ = writeln!(
            out,
            "At one trial point the model could not evaluate the {} (IPOPT then shortened its step): {}.",
            f.function, f.message
        );
    }
    if let Some(cf) = &solution.failed_callback {
        let _ = writeln!(out, "{}", describe_callback_failure(cf, nlp));
    }
    if residuals.iter().all(|r| r.is_finite()) {
        // Worst steps by their largest row.
        let mut worst: Vec<(usize, usize, f64)> = (0..nlp.n_steps)
            .map(|k| {
                let (r, v) = (0..9)
                    .map(|r| (r, residuals[nlp.layout.row(k, r)].abs()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                (k, r, v)
            })
            .collect();
        worst.sort_by(|a, b| b.2.total_cmp(&a.2));
        let tol = spec.solver.tol.max(1e-6);
        let violated: Vec<_> = worst.iter().filter(|w| w.2 > tol).take(3).collect();
        if violated.is_empty() {
            let _ = writeln!(
                out,
                "The dynamics are satisfied (largest residual {:.1e}).",
                plan.max_dynamics_residual
            );
        } else {
            let _ = writeln!(out, "Most violated dynamics:");
            for &&(k, r, v) in &violated {
                let _ = writeln!(
                    out,
                    "  step {k} (t = {:.3} s, near {}): {} off by {v:.2e}",
                    plan.t[k],
                    nearest_pose(spec, k),
                    row_name(spec.model, r)
                );
            }
        }
    }
    // All the spec's rows: a screened solve had only some of them.
    let obstacles = obstacle_lines(&crate::distance::DistanceRows::new(spec), &solution.x);
    if !obstacles.is_empty() {
        let _ = writeln!(out, "Obstacles and tolerances:");
        for line in obstacles {
            let _ = writeln!(out, "  {line}");
        }
    }
    let (active, names) = active_bounds(plan);
    if !active.is_empty() {
        let _ = writeln!(out, "Bounds at their limit:");
        for line in active {
            let _ = writeln!(out, "  {line}");
        }
        let _ = writeln!(
            out,
            "If a waypoint cannot be reached in time, move it, give it more time, or relax the active bounds."
        );
    }
    warning_hints(spec, &names, &mut out);
    out.trim_end().to_string()
}

/// What the spec's warnings add to a failed solve's diagnosis: a gap too
/// narrow for the robot, an active bound that is the default robot's.
fn warning_hints(spec: &Spec, names: &[&str], out: &mut String) {
    for w in &spec.warnings {
        if let crate::SpecWarning::NarrowGap(_) = w {
            let _ = writeln!(out, "A gap too narrow for the robot: {w}.");
        }
        if let crate::SpecWarning::DefaultBounds { defaulted, .. } = w {
            let default_active: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| defaulted.contains(n))
                .collect();
            if !default_active.is_empty() {
                let _ = writeln!(
                    out,
                    "The active {} {} the default 0.3 kg robot's (the spec gives its own robot but not \
                     these bounds): give `bounds` that fit this robot.",
                    default_active
                        .iter()
                        .map(|n| format!("`bounds.{n}`"))
                        .collect::<Vec<_>>()
                        .join(" and "),
                    if default_active.len() == 1 { "is" } else { "are" }
                );
            }
        }
    }
}

/// The distance rows `c` at the path `z` in the user's terms: one line per
/// obstacle that it enters (by how much, on which nodes; a step's midpoint
/// counts for its first node) or touches (within 1e-6 m).
pub fn obstacle_lines(c: &crate::distance::DistanceRows, z: &[f64]) -> Vec<String> {
    use crate::distance::RowKind;
    let mut lines = Vec::new();
    // The rows of one obstacle or tolerance are consecutive.
    let mut first = 0;
    for group in c.rows().chunk_by(|a, b| a.kind == b.kind) {
        let kind = group[0].kind;
        let rows = first..first + group.len();
        first = rows.end;
        let (mut inside, mut touching, mut deepest) = (Vec::new(), Vec::new(), 0.0f64);
        for (r, row) in rows.zip(group) {
            let node = match row.point {
                crate::distance::PathPoint::Node(k) | crate::distance::PathPoint::Midpoint(k) => k,
            };
            let d = c.distance(z, r);
            if d < -1e-6 {
                inside.push(node);
                deepest = deepest.min(d);
            } else if d <= 1e-6 {
                touching.push(node);
            }
        }
        for list in [&mut inside, &mut touching] {
            list.sort_unstable();
            list.dedup();
        }
        match kind {
            RowKind::Obstacle(j) => {
                let o = c.obstacles()[j];
                let name = format!(
                    "obstacles[{j}] (centre ({}, {}), radius {} m)",
                    o.x, o.y, o.radius
                );
                if !inside.is_empty() {
                    lines.push(format!(
                        "the path enters {name} by up to {:.3} m on nodes {}",
                        -deepest,
                        node_ranges(&inside)
                    ));
                } else if !touching.is_empty() {
                    lines.push(format!(
                        "the path touches {name} (the clearance binds) on nodes {}",
                        node_ranges(&touching)
                    ));
                }
            }
            RowKind::Tolerance(i) => {
                if !inside.is_empty() {
                    lines.push(format!(
                        "the plan misses waypoint {i}'s position tolerance by {:.3} m (node {})",
                        -deepest,
                        node_ranges(&inside)
                    ));
                } else if !touching.is_empty() {
                    lines.push(format!(
                        "the plan passes at the edge of waypoint {i}'s position tolerance (it binds; node {})",
                        node_ranges(&touching)
                    ));
                }
            }
        }
    }
    lines
}

/// Name the function, node and variable (or row) of a non-finite callback output.
fn describe_callback_failure(cf: &ipopt::CallbackFailure, nlp: &Transcription) -> String {
    let index = match cf.kind {
        ipopt::FailureKind::NonFinite { index, .. } => Some(index),
        ipopt::FailureKind::ReturnedFalse => None,
    };
    let at = match (cf.callback, index) {
        ("eval_g", Some(i)) => format!(" at {}", nlp.row_label(i)),
        ("eval_grad_f" | "eval_x", Some(i)) => format!(" at {}", nlp.variable_name(i)),
        ("eval_jac_g", Some(i)) => {
            let (rows, cols) = nlp.jacobian_pattern();
            format!(
                " at {}, derivative by {}",
                nlp.row_label(rows[i]),
                nlp.variable_name(cols[i])
            )
        }
        ("eval_h", Some(i)) => {
            let (rows, cols) = nlp.hessian_pattern();
            format!(
                " at the entry ({}, {})",
                nlp.variable_name(rows[i]),
                nlp.variable_name(cols[i])
            )
        }
        _ => String::new(),
    };
    format!("Evaluation failure: {cf}{at}.")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;

    fn nlp() -> Transcription {
        let text = include_str!("../../../examples/straight-run.json");
        let spec = Spec::from_json_str(text, std::path::Path::new(".")).unwrap();
        crate::transcribe(&spec).unwrap()
    }

    fn failure(callback: &'static str, index: usize) -> ipopt::CallbackFailure {
        ipopt::CallbackFailure {
            callback,
            kind: ipopt::FailureKind::NonFinite {
                index,
                value: f64::NAN,
            },
            iteration: 3,
            occurrences: 1,
        }
    }

    #[test]
    fn a_non_finite_constraint_names_the_step_and_the_row() {
        let msg = describe_callback_failure(&failure("eval_g", 9 * 7 + 6), &nlp());
        assert!(msg.contains("step 7") && msg.contains("vα update"), "{msg}");
    }

    #[test]
    fn a_non_finite_jacobian_entry_names_the_row_and_the_variable() {
        let nlp = nlp();
        let (rows, cols) = nlp.jacobian_pattern();
        let i = rows.iter().position(|&r| r == 9 * 5 + 7).unwrap();
        let v = nlp.layout.variable(cols[i]);
        let (node, var) = (v.node(), v.name());
        let msg = describe_callback_failure(&failure("eval_jac_g", i), &nlp);
        assert!(
            msg.contains("step 5") && msg.contains("vφ1 update"),
            "{msg}"
        );
        assert!(msg.contains(&format!("by {var} of node {node}")), "{msg}");
    }

    #[test]
    fn node_ranges_are_compact() {
        assert_eq!(node_ranges(&[1, 2, 3, 7, 9, 10]), "1–3, 7, 9–10");
        assert_eq!(node_ranges(&[]), "");
    }

    #[test]
    fn obstacles_entered_or_touched_are_named_with_their_nodes() {
        let spec = Spec::builder(0.05)
            .start(0.0, 0.0, 0.0)
            .goal(4.0, 3.0, 0.0, 0.0)
            .obstacle(1.5, 0.5, 0.3)
            .obstacle(2.5, -0.5, 0.2)
            .build()
            .unwrap();
        let nlp = crate::transcribe(&spec).unwrap();
        let mut z = nlp.x0.clone();
        assert!(
            obstacle_lines(&nlp.distance, &z).is_empty(),
            "the guess is clear"
        );
        let (x, y) = (
            nlp.layout.state(30, wip_model::state::X),
            nlp.layout.state(30, wip_model::state::Y),
        );
        // Node 30 on obstacle 0's centre; node 50 exactly on obstacle 1's inflated rim.
        z[x] = 1.5;
        z[y] = 0.5;
        let reach = 0.2 + spec.robot_radius;
        z[nlp.layout.state(50, wip_model::state::X)] = 2.5;
        z[nlp.layout.state(50, wip_model::state::Y)] = -0.5 + reach;
        z[nlp.layout.state(49, wip_model::state::Y)] = 1.0;
        z[nlp.layout.state(51, wip_model::state::Y)] = 1.0;
        let lines = obstacle_lines(&nlp.distance, &z);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines[0].contains("enters obstacles[0]") && lines[0].ends_with("on nodes 30"),
            "{lines:?}"
        );
        assert!(
            lines[1].contains("touches obstacles[1]") && lines[1].ends_with("on nodes 50"),
            "{lines:?}"
        );
    }
}
