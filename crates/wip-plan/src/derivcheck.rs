//! `wip plan --check-derivatives`: the exact Jacobian and Hessian of the NLP
//! compared with central finite differences at the initial point.

use crate::transcription::Transcription;
use serde::Serialize;

/// The worst entry of one derivative check.
#[derive(Debug, Clone, Serialize)]
pub struct WorstEntry {
    /// What was checked: "constraint Jacobian" or "Lagrangian Hessian".
    pub what: &'static str,
    /// Row (constraint index, or variable index for the Hessian).
    pub row: usize,
    /// Column (variable index).
    pub col: usize,
    /// Human-readable location.
    pub location: String,
    /// The exact value.
    pub exact: f64,
    /// The finite-difference value.
    pub finite_difference: f64,
    /// `|exact − fd| / max(1, |fd|)`.
    pub error: f64,
    /// Whether a non-zero finite difference fell outside the sparsity pattern.
    pub outside_pattern: bool,
}

/// Result of the derivative check.
#[derive(Debug, Clone, Serialize)]
pub struct DerivativeCheck {
    /// Worst Jacobian entry.
    pub jacobian: WorstEntry,
    /// Worst Hessian entry (with random multipliers).
    pub hessian: WorstEntry,
}

fn dense_from(
    rows: &[usize],
    cols: &[usize],
    vals: &[f64],
    n_rows: usize,
    n_cols: usize,
) -> Vec<f64> {
    let mut d = vec![0.0; n_rows * n_cols];
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(vals) {
        d[r * n_cols + c] += v;
    }
    d
}

fn worst(
    what: &'static str,
    exact: &[f64],
    fd: &[f64],
    in_pattern: &[bool],
    n_cols: usize,
    name: impl Fn(usize, usize) -> String,
) -> WorstEntry {
    let mut best = (0usize, 0.0f64);
    for i in 0..exact.len() {
        let e = (exact[i] - fd[i]).abs() / fd[i].abs().max(1.0);
        if e > best.1 {
            best = (i, e);
        }
    }
    let i = best.0;
    let outside = (0..fd.len()).any(|j| !in_pattern[j] && fd[j].abs() > 1e-6);
    WorstEntry {
        what,
        row: i / n_cols,
        col: i % n_cols,
        location: name(i / n_cols, i % n_cols),
        exact: exact[i],
        finite_difference: fd[i],
        error: best.1,
        outside_pattern: outside,
    }
}

/// Compare the exact derivatives with central finite differences at `z`.
/// Costs 2 n residual and 2 n Jacobian evaluations (n variables).
pub fn check(nlp: &mut Transcription, z: &[f64]) -> Result<DerivativeCheck, wip_model::StepError> {
    let n = nlp.n_vars();
    let m = nlp.n_constraints();
    let (jr, jc) = {
        let (r, c) = nlp.jacobian_pattern();
        (r.to_vec(), c.to_vec())
    };
    let mut jv = vec![0.0; jr.len()];
    nlp.jacobian(z, &mut jv)?;
    let j_exact = dense_from(&jr, &jc, &jv, m, n);
    let mut j_mask = vec![false; m * n];
    for (&r, &c) in jr.iter().zip(&jc) {
        j_mask[r * n + c] = true;
    }
    let mut j_fd = vec![0.0; m * n];
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    let mut zp = z.to_vec();
    for c in 0..n {
        let step = 1e-6 * z[c].abs().max(1.0);
        zp[c] = z[c] + step;
        nlp.residuals(&zp, &mut gp)?;
        zp[c] = z[c] - step;
        nlp.residuals(&zp, &mut gm)?;
        zp[c] = z[c];
        for r in 0..m {
            j_fd[r * n + c] = (gp[r] - gm[r]) / (2.0 * step);
        }
    }
    let jacobian = worst(
        "constraint Jacobian",
        &j_exact,
        &j_fd,
        &j_mask,
        n,
        |r, c| format!("{} by {}", nlp.row_label(r), nlp.variable_name(c)),
    );

    // Hessian of the Lagrangian with deterministic pseudo-random multipliers.
    let lambda: Vec<f64> = (0..m)
        .map(|i| ((i as f64 * 0.754_877_666).fract() - 0.5) * 2.0)
        .collect();
    let (hr, hc) = {
        let (r, c) = nlp.hessian_pattern();
        (r.to_vec(), c.to_vec())
    };
    let mut hv = vec![0.0; hr.len()];
    nlp.hessian(z, 1.0, &lambda, &mut hv)?;
    let mut h_exact = dense_from(&hr, &hc, &hv, n, n);
    let mut h_mask = vec![false; n * n];
    for (&r, &c) in hr.iter().zip(&hc) {
        h_mask[r * n + c] = true;
        h_mask[c * n + r] = true;
    }
    for r in 0..n {
        for c in 0..r {
            h_exact[c * n + r] = h_exact[r * n + c];
        }
    }
    // Gradient of the Lagrangian: ∇f + Jᵀλ, differentiated column by column.
    let grad_lagrangian = |nlp: &Transcription,
                           z: &[f64],
                           jv: &mut [f64]|
     -> Result<Vec<f64>, wip_model::StepError> {
        nlp.jacobian(z, jv)?;
        let mut g = vec![0.0; n];
        nlp.objective_gradient(z, &mut g);
        for ((&r, &c), &v) in jr.iter().zip(&jc).zip(jv.iter()) {
            g[c] += lambda[r] * v;
        }
        Ok(g)
    };
    let mut h_fd = vec![0.0; n * n];
    for c in 0..n {
        let step = 1e-6 * z[c].abs().max(1.0);
        zp[c] = z[c] + step;
        let gp = grad_lagrangian(nlp, &zp, &mut jv)?;
        zp[c] = z[c] - step;
        let gm = grad_lagrangian(nlp, &zp, &mut jv)?;
        zp[c] = z[c];
        for r in 0..n {
            h_fd[r * n + c] = (gp[r] - gm[r]) / (2.0 * step);
        }
    }
    let hessian = worst("Lagrangian Hessian", &h_exact, &h_fd, &h_mask, n, |r, c| {
        format!("({}, {})", nlp.variable_name(r), nlp.variable_name(c))
    });
    Ok(DerivativeCheck { jacobian, hessian })
}
