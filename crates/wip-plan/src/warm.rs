//! Warm starts across the two formulations.
//!
//! The explicit and implicit NLPs share their variables, bounds and the six
//! kinematic rows of every step; only the three velocity rows differ: the
//! explicit ones are `E = v' − F_v(X, u)`, the implicit ones the momentum
//! balance `G(X, u, α', v') = 0` of (15). Writing `α' = α + h vα + c_α` (the
//! tilt shape row) and `v' = F_v + E`, and using `G(X, u, α + h vα, F_v) ≡ 0`:
//!
//! ```text
//! G ≈ P·E + q·c_α,   P = ∂G/∂v' (3×3),   q = ∂G/∂α' (3×1)
//! ```
//!
//! so `μᵀG ≈ (Pᵀμ)ᵀE + (qᵀμ) c_α`: the multipliers of one formulation map to
//! the other's exactly at first order, which makes the Lagrangians (and so the
//! KKT conditions) agree. A plan solved with one model then warm-starts the
//! other in a few iterations.

use crate::transcription::row_scales;
use wip_model::batch::{BatchDynamics, Formulation};
use wip_model::layout::Layout;
use wip_model::state::{ALPHA, VALPHA};
use wip_model::Model;

/// `P = ∂G/∂v'` and `q = ∂G/∂α'` of one step.
type MomentumBlock = ([[f64; 3]; 3], [f64; 3]);

/// `P` (rows: momentum rows 0..3, cols: vα', vφ1', vφ2') and `q` of every step, from
/// the implicit formulation's Jacobian at `z`, each step `k` of length `steps[k]`
/// (the plan's true steps: unequal when its segments were timed apart).
fn momentum_blocks(
    model: &Model,
    steps: &[f64],
    z: &[f64],
) -> Result<Vec<MomentumBlock>, wip_model::StepError> {
    let n = steps.len();
    let h = steps.first().copied().unwrap_or(1.0);
    let mut batch = BatchDynamics::new(model.clone(), Formulation::Implicit, h, n);
    if steps.iter().any(|&s| s != h) {
        let factors: Vec<f64> = steps.iter().map(|s| s / h).collect();
        batch.set_step_factors(&factors)?;
    }
    let (rows, cols) = batch.jacobian_structure();
    let mut vals = vec![0.0; rows.len()];
    batch.jacobian_values(z, &mut vals)?;
    let mut out = vec![([[0.0; 3]; 3], [0.0; 3]); n];
    let l = Layout::new(n);
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(&vals) {
        let (k, i) = l.row_step(r);
        if i < 6 {
            continue;
        }
        if c == l.state(k + 1, ALPHA) {
            out[k].1[i - 6] += v;
        } else if (l.state(k + 1, VALPHA)..l.state(k + 1, VALPHA) + 3).contains(&c) {
            out[k].0[i - 6][c - l.state(k + 1, VALPHA)] += v;
        }
    }
    Ok(out)
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let x = m.lu().solve(&nalgebra::Vector3::from(b))?;
    Some([x[0], x[1], x[2]])
}

/// Map the dynamics multipliers of a plan solved with `from` (as IPOPT saw them,
/// i.e. for the scaled rows) to those of the `to` formulation at the same point `z`
/// (states and controls only), whose step `k` lasts `steps[k]` seconds.
pub fn convert_multipliers(
    model: &Model,
    steps: &[f64],
    z: &[f64],
    lambda: &[f64],
    from: Formulation,
    to: Formulation,
) -> Result<Vec<f64>, String> {
    if from == to {
        return Ok(lambda.to_vec());
    }
    let n = steps.len();
    let s_from = row_scales(from, model, n);
    let s_to = row_scales(to, model, n);
    // Multipliers of the unscaled rows.
    let mu: Vec<f64> = lambda.iter().zip(&s_from).map(|(l, s)| l * s).collect();
    let blocks = momentum_blocks(model, steps, z).map_err(|e| e.to_string())?;
    let mut out = mu.clone();
    let l = Layout::new(n);
    for (k, (p, q)) in blocks.iter().enumerate() {
        let base = l.row(k, 0);
        match (from, to) {
            (Formulation::Implicit, Formulation::Explicit) => {
                let g = [mu[base + 6], mu[base + 7], mu[base + 8]];
                for j in 0..3 {
                    out[base + 6 + j] = (0..3).map(|i| p[i][j] * g[i]).sum();
                }
                out[base + 3] = mu[base + 3] + (0..3).map(|i| q[i] * g[i]).sum::<f64>();
            }
            (Formulation::Explicit, Formulation::Implicit) => {
                let e = [mu[base + 6], mu[base + 7], mu[base + 8]];
                let pt = [
                    [p[0][0], p[1][0], p[2][0]],
                    [p[0][1], p[1][1], p[2][1]],
                    [p[0][2], p[1][2], p[2][2]],
                ];
                let g = solve3(pt, e)
                    .ok_or_else(|| format!("the momentum Jacobian of step {k} is singular"))?;
                out[base + 6..base + 9].copy_from_slice(&g);
                out[base + 3] = mu[base + 3] - (0..3).map(|i| q[i] * g[i]).sum::<f64>();
            }
            _ => unreachable!("from != to"),
        }
    }
    Ok(out.iter().zip(&s_to).map(|(m, s)| m / s).collect())
}
