//! Can any torque program catch the push of
//! `examples/scenarios/mismatch-push2-noise-delay.json` (mb × 1.2, b × 1.1,
//! 2 rad/s on vα at 1 s, 20 Hz) once the one-step delay has let the plant
//! run 50 ms on the command computed before the push? `nmpc` falls there in
//! every seed. Two routes, on the plant's own robot without noise:
//!
//! 1. a beam search over torque sequences (both wheels alike, nine levels
//!    in ±τmax, 40 steps of 50 ms, the 3000 states of least `|α| + w |vα|`
//!    kept after each step), with and without the plan's bound on the
//!    wheel rates;
//! 2. the simplest feedback, a saturated PD on the tilt
//!    (`τ = clamp(0.2 α + 0.02 vα, ±τmax)` on both wheels);
//! 3. the horizon problem of `nmpc` (2 s) solved by IPOPT with up to 3000
//!    iterations from the plan, and from the catches found.
//!
//! `cargo run --release -p wip-track --example delayed_push_catch`
use wip_model::state::{Control, State, ALPHA, VALPHA, VPHI1, VPHI2};
use wip_model::Model;
use wip_plan::{Horizon, HorizonSpec, StepBudget};
use wip_track::{Reference, Scenario};

/// Steps of 50 ms searched (2 s).
const STEPS: usize = 40;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let plan = wip_format::read_plan(&root.join("crates/wip-track/tests/data/paper-plan.json"))?;
    let reference = Reference::from_plan(&plan)?;
    let scenario = Scenario::from_json_str(&std::fs::read_to_string(
        root.join("examples/scenarios/mismatch-push2-noise-delay.json"),
    )?)?;
    let params = scenario.plant_params(&reference.params)?;
    let plant = Model::new(params)?;
    let (h, bounds) = (reference.h, plan.bounds);
    // The push lands at node 20 (t = 1 s); the plant then runs one step on
    // the plan's torque, what the delayed controller sends.
    let k0 = 20;
    let mut pushed = reference.states[k0];
    pushed[VALPHA] += 2.0;
    let start = plant.explicit_step(h, &pushed, &reference.controls[k0])?;
    println!(
        "after the delay: α {:.3} rad, vα {:.3} rad/s, wheel rates {:.1} rad/s",
        start[ALPHA], start[VALPHA], start[VPHI1]
    );

    let mut caught = None;
    for v_max in [bounds.v_max, f64::INFINITY] {
        match beam_search(&plant, h, &start, bounds.tau_max, bounds.alpha_max, v_max) {
            Some((end, torques, fastest)) => {
                println!(
                    "beam, wheel rates ≤ {v_max}: caught, |α| ≤ {} for 2 s; at the end α {:.3} rad, vα {:.3} rad/s; \
                     fastest wheel {fastest:.1} rad/s",
                    bounds.alpha_max, end[ALPHA], end[VALPHA]
                );
                caught.get_or_insert(torques);
            }
            None => println!(
                "beam, wheel rates ≤ {v_max}: no sequence keeps |α| ≤ {}",
                bounds.alpha_max
            ),
        }
    }

    // The saturated PD: its rollout on the plant.
    let mut x = start;
    let (mut pd_torques, mut pd_alpha, mut pd_wheels) = (Vec::new(), 0.0f64, 0.0f64);
    for _ in 0..STEPS {
        let t = (0.2 * x[ALPHA] + 0.02 * x[VALPHA]).clamp(-bounds.tau_max, bounds.tau_max);
        x = plant.explicit_step(h, &x, &[t, t])?;
        pd_torques.push(t);
        pd_alpha = pd_alpha.max(x[ALPHA].abs());
        pd_wheels = pd_wheels.max(x[VPHI1].abs().max(x[VPHI2].abs()));
    }
    println!(
        "saturated PD: max |α| {pd_alpha:.3} rad; at the end α {:.3} rad, vα {:.3} rad/s; fastest wheel {pd_wheels:.1} rad/s",
        x[ALPHA], x[VALPHA]
    );

    // The horizon problem from the plan (as nmpc starts it), and from the
    // catches, with the rate bound, a little above it and without (1e3 rad/s).
    let plan_states: Vec<State> = (0..=STEPS)
        .map(|j| reference.states[(k0 + 1 + j).min(reference.n_steps())])
        .collect();
    let plan_controls: Vec<Control> = (0..STEPS)
        .map(|j| {
            reference
                .controls
                .get(k0 + 1 + j)
                .copied()
                .unwrap_or([0.0; 2])
        })
        .collect();
    let rollout = |torques: &[f64]| -> Result<(Vec<State>, Vec<Control>), wip_model::StepError> {
        let mut x = start;
        let mut states = vec![x];
        for t in torques {
            x = plant.explicit_step(h, &x, &[*t, *t])?;
            states.push(x);
        }
        Ok((states, torques.iter().map(|&t| [t, t]).collect()))
    };
    let mut guesses = vec![("the plan", plan_states, plan_controls)];
    let (states, controls) = rollout(&pd_torques)?;
    guesses.push(("the PD's catch", states, controls));
    if let Some(torques) = caught {
        let (states, controls) = rollout(&torques)?;
        guesses.push(("the beam's catch", states, controls));
    }
    for (name, states, controls) in &guesses {
        for v_max in [bounds.v_max, 1.1 * bounds.v_max, 1e3] {
            let mut spec = HorizonSpec::new(params, h, STEPS);
            spec.bounds = bounds;
            spec.bounds.v_max = v_max;
            let mut horizon = Horizon::new(spec)?;
            // Cold: IPOPT starts at the reference given, which it also tracks.
            let out = horizon.solve(
                &start,
                states,
                controls,
                StepBudget {
                    iterations: 3000,
                    seconds: None,
                    first_iteration_deadline: None,
                },
            );
            println!(
                "horizon from {name}, wheel rates ≤ {v_max:.0}: {} ({} iterations, dynamics residual {:.1e})",
                out.status, out.iterations, out.infeasibility
            );
        }
    }
    Ok(())
}

/// A torque sequence from `start` that keeps `|α| ≤ alpha_max` and the wheel
/// rates within `v_max` for [`STEPS`] steps, if the beam finds one: the end
/// state, the torques and the fastest wheel rate on the way.
fn beam_search(
    plant: &Model,
    h: f64,
    start: &State,
    tau_max: f64,
    alpha_max: f64,
    v_max: f64,
) -> Option<(State, Vec<f64>, f64)> {
    let levels: Vec<f64> = (0..=8).map(|i| tau_max * (i as f64 / 4.0 - 1.0)).collect();
    let score = |x: &State| x[ALPHA].abs() + 0.1 * x[VALPHA].abs();
    let mut beam: Vec<(State, Vec<f64>, f64)> = vec![(*start, Vec::new(), 0.0)];
    for _ in 0..STEPS {
        let mut next = Vec::new();
        for (x, torques, fastest) in &beam {
            for &t in &levels {
                let Ok(n) = plant.explicit_step(h, x, &[t, t]) else {
                    continue;
                };
                let wheels = n[VPHI1].abs().max(n[VPHI2].abs());
                if n[ALPHA].abs() <= alpha_max && wheels <= v_max {
                    let mut seq = torques.clone();
                    seq.push(t);
                    next.push((n, seq, fastest.max(wheels)));
                }
            }
        }
        if next.is_empty() {
            return None;
        }
        next.sort_by(|a, b| score(&a.0).total_cmp(&score(&b.0)));
        next.truncate(3000);
        beam = next;
    }
    beam.into_iter().next()
}
