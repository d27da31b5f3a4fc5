//! Property test over random valid specs: random waypoints within reach and
//! random bounds. Every spec either solves or fails with a named reason, never
//! panics, never puts a NaN in its output, and every solved plan satisfies its
//! bounds and its dynamics to the tolerance.

use rand::{Rng, SeedableRng};
use std::path::Path;
use wip_plan::{PlanSettings, Spec};

/// A random spec: 1–3 waypoints, 1.5–3 s apart, each within half the speed the
/// wheel-rate bound allows from the previous pose; random bounds around the paper's.
fn random_spec(rng: &mut impl Rng) -> serde_json::Value {
    let h = [0.05, 0.04, 0.1][rng.gen_range(0..3)];
    let v_max: f64 = rng.gen_range(30.0..60.0);
    let tau_max: f64 = rng.gen_range(0.05..0.2);
    let alpha_max: f64 = rng.gen_range(0.3..0.8);
    let reach = 2.0 * 0.0331 * v_max; // m/s at the wheel-rate bound
    let (mut x, mut y, mut t) = (0.0f64, 0.0f64, 0.0f64);
    let mut theta: f64 = 0.0;
    let mut waypoints = Vec::new();
    let n = rng.gen_range(1..=3);
    for i in 0..=n {
        let dt = (rng.gen_range(1.5f64..3.0) / h).round() * h;
        let dist = rng.gen_range(0.0..0.5) * reach * dt;
        let dir: f64 = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
        x += dist * dir.cos();
        y += dist * dir.sin();
        t += dt;
        theta += rng.gen_range(-1.0..1.0);
        let pose = serde_json::json!({"t": t, "x": x, "y": y, "theta": theta});
        if i < n {
            waypoints.push(pose);
        } else {
            return serde_json::json!({
                "h": h,
                "start": {"x": 0.0, "y": 0.0, "theta": 0.0},
                "waypoints": waypoints,
                "goal": pose,
                "bounds": {"tau_max": tau_max, "v_max": v_max, "alpha_max": alpha_max},
                "solver": {"max_iter": 300},
            });
        }
    }
    unreachable!()
}

#[test]
fn random_specs_solve_or_fail_with_a_named_reason() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261212);
    let (mut solved, mut failed) = (0, 0);
    for case in 0..12 {
        let json = random_spec(&mut rng);
        let spec = match Spec::from_json_str(&json.to_string(), Path::new(".")) {
            Ok(s) => s,
            Err(e) => {
                // Rejected before solving: the reason names a field or a waypoint.
                let msg = e.to_string();
                assert!(
                    msg.contains("field") || msg.contains("unreachable"),
                    "case {case}: {msg}"
                );
                failed += 1;
                continue;
            }
        };
        let plan = wip_plan::solve(&spec, &PlanSettings::default(), None)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let text = serde_json::to_string(&plan).unwrap();
        // serde_json writes non-finite floats as null.
        assert!(
            !text.contains("null"),
            "case {case}: non-finite output: {}",
            &text[text.find("null").unwrap_or(0).saturating_sub(200)..][..300.min(text.len())]
        );
        if plan.converged {
            solved += 1;
            assert!(
                plan.max_dynamics_residual < 1e-6,
                "case {case}: residual {}",
                plan.max_dynamics_residual
            );
            assert!(
                plan.max_bound_violation < 1e-7,
                "case {case}: bound violation {}",
                plan.max_bound_violation
            );
            let b = plan.bounds;
            for (k, u) in plan.controls.iter().enumerate() {
                assert!(
                    u.iter().all(|t| t.abs() <= b.tau_max + 1e-7),
                    "case {case}: torque at node {k}"
                );
            }
            for (k, s) in plan.states.iter().enumerate() {
                assert!(
                    s[3].abs() <= b.alpha_max + 1e-7,
                    "case {case}: tilt at node {k}"
                );
                assert!(
                    s[6..].iter().all(|v| v.abs() <= b.v_max + 1e-7),
                    "case {case}: rates at node {k}"
                );
            }
        } else {
            failed += 1;
            assert!(
                !plan.message.is_empty(),
                "case {case}: a failed solve explains itself"
            );
            assert!(
                plan.message.contains("IPOPT stopped"),
                "case {case}: {}",
                plan.message
            );
        }
    }
    eprintln!("random specs: {solved} solved, {failed} failed with a reason");
    assert!(
        solved >= 6,
        "most random specs within reach should solve ({solved} of 12)"
    );
}
