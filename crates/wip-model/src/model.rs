//! The WIP model: single explicit steps, their Jacobians, the implicit residual, rollouts, energy.

use crate::error::{ModelError, StepError};
use crate::kernels::{group_increment, momentum, momentum_next, velocity_update, Consts};
use crate::params::Params;
use crate::scalar::{Jet, Real};
use crate::state::*;
use nalgebra::{Matrix3, SMatrix, Vector3};
use std::ops::Mul;

/// Validated parameters plus the constants derived from them once (Ω, δ, c_r, ...).
///
/// Cheap to clone (a few dozen `f64`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    params: Params,
    pub(crate) c: Consts,
}

/// Check that `h` is a positive finite number and every input is finite.
pub(crate) fn check_inputs(h: f64, x: &State, u: &Control) -> Result<(), StepError> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(StepError::InvalidStepSize { step: None, h });
    }
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(StepError::NonFinite {
                step: None,
                quantity: format!("state[{i}] ({})", STATE_NAMES[i]),
                value: v,
            });
        }
    }
    for (i, &v) in u.iter().enumerate() {
        if !v.is_finite() {
            return Err(StepError::NonFinite {
                step: None,
                quantity: format!("tau[{i}] ({})", CONTROL_NAMES[i]),
                value: v,
            });
        }
    }
    Ok(())
}

/// Check that a computed next state is finite (overflow on huge inputs).
fn check_output(x: &State) -> Result<(), StepError> {
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(StepError::NonFinite {
                step: None,
                quantity: format!("next {}", STATE_NAMES[i]),
                value: v,
            });
        }
    }
    Ok(())
}

/// `F(X, u)`: the explicit step (13), (14), (16)–(18), for any scalar type.
#[inline(always)]
pub(crate) fn explicit_next<T, H>(
    c: &Consts,
    h: H,
    x: &[T; NX],
    u: &[T; NU],
) -> Result<[T; NX], StepError>
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let g = group_increment(c, h, x[THETA], x[VPHI1], x[VPHI2]);
    let v = velocity_update(c, h, &[x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2], u[0], u[1]])?;
    Ok([
        x[X] + g[0],
        x[Y] + g[1],
        x[THETA] + g[2],
        x[ALPHA] + x[VALPHA] * h,
        x[PHI1] + x[VPHI1] * h,
        x[PHI2] + x[VPHI2] * h,
        v[0],
        v[1],
        v[2],
    ])
}

impl Model {
    /// Validate `params` and derive the model's constants.
    pub fn new(params: Params) -> Result<Model, ModelError> {
        params.validate()?;
        Ok(Model {
            c: Consts::new(&params),
            params,
        })
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The wheel kinematics of the model (its parameters').
    pub fn kinematics(&self) -> crate::Kinematics {
        self.params.kinematics
    }

    /// One step of the explicit variational model: eqs. (13), (14) and (16)–(18).
    ///
    /// `g' = g · exp(−h [A v]^)`, `s' = s + h v`, and `v'` from the root of
    /// `λ vα'² − ρ vα' + μ = 0` that stays finite as `λ → 0`. Errors (never NaN)
    /// when `h` is not positive and finite, an input is not finite, the
    /// quadratic has no real root, or the result overflows.
    pub fn explicit_step(&self, h: f64, x: &State, u: &Control) -> Result<State, StepError> {
        check_inputs(h, x, u)?;
        let next = explicit_next(&self.c, h, x, u)?;
        check_output(&next)?;
        Ok(next)
    }

    /// The explicit step with its exact Jacobians `∂x'/∂x` (9×9) and `∂x'/∂u` (9×2).
    ///
    /// Computed with forward-mode dual numbers through the same formulas as
    /// [`Model::explicit_step`]; the returned state is `explicit_step`'s.
    #[allow(clippy::type_complexity)]
    pub fn explicit_step_jacobians(
        &self,
        h: f64,
        x: &State,
        u: &Control,
    ) -> Result<(State, SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>), StepError> {
        // The value comes from the f64 path so that it equals `explicit_step`
        // bit for bit (dual arithmetic rounds differently, e.g. a/b as a·(1/b)).
        let value = self.explicit_step(h, x, u)?;
        let mut z = [0.0; NX + NU];
        z[..NX].copy_from_slice(x);
        z[NX..].copy_from_slice(u);
        let d = Jet::vars(z);
        let xd: [_; NX] = std::array::from_fn(|i| d[i]);
        let ud: [_; NU] = std::array::from_fn(|i| d[NX + i]);
        let next = explicit_next(&self.c, h, &xd, &ud)?;
        let mut jx = SMatrix::<f64, NX, NX>::zeros();
        let mut ju = SMatrix::<f64, NX, NU>::zeros();
        for (i, n) in next.iter().enumerate() {
            let g = n.d;
            for j in 0..NX {
                jx[(i, j)] = g[j];
            }
            for j in 0..NU {
                ju[(i, j)] = g[NX + j];
            }
        }
        Ok((value, jx, ju))
    }

    /// Residual of the implicit model for one step, 9 rows:
    ///
    /// - rows 0–2: `[x', y', θ'] − (group update (13) of x)`,
    /// - rows 3–5: `s' − s − h v` (shape update (14)),
    /// - rows 6–8: `M(α') v' − h C(α', v') − M(α) v − h Q` (eq. (15)), with
    ///   `Q = (0, τ1, τ2)` for the paper's kinematics and `(−τ1 − τ2, τ1, τ2)`
    ///   rolling (the motors' reaction on the body).
    ///
    /// Zero exactly when `x_next` is the implicit model's step from `x` under `u`.
    pub fn implicit_residual(&self, h: f64, x: &State, u: &Control, x_next: &State) -> [f64; NX] {
        implicit_rows(&self.c, h, x, u, x_next)
    }

    /// Roll the explicit model out from `x0` under `controls`: returns
    /// `controls.len() + 1` states starting with `x0`. The error carries the
    /// index of the failing step.
    pub fn rollout(
        &self,
        h: f64,
        x0: &State,
        controls: &[Control],
    ) -> Result<Vec<State>, StepError> {
        let mut states = Vec::with_capacity(controls.len() + 1);
        states.push(*x0);
        let mut x = *x0;
        for (k, u) in controls.iter().enumerate() {
            x = self.explicit_step(h, &x, u).map_err(|e| e.at_step(k))?;
            states.push(x);
        }
        Ok(states)
    }

    /// The mass matrix `M(α) = [[Ω, ψ, ψ], [ψ, γ, K], [ψ, K, γ]]` of eq. (15).
    pub fn mass_matrix(&self, α: f64) -> Matrix3<f64> {
        let m = |v: [f64; 3]| Vector3::from(momentum(&self.c, &[α, v[0], v[1], v[2]]));
        Matrix3::from_columns(&[m([1.0, 0.0, 0.0]), m([0.0, 1.0, 0.0]), m([0.0, 0.0, 1.0])])
    }

    /// Energy `½ vᵀ M(α) v + mb b g cos α` (kinetic plus potential of the body), for diagnostics.
    pub fn energy(&self, x: &State) -> f64 {
        let v = [x[VALPHA], x[VPHI1], x[VPHI2]];
        let mv = momentum(&self.c, &[x[ALPHA], v[0], v[1], v[2]]);
        0.5 * (v[0] * mv[0] + v[1] * mv[1] + v[2] * mv[2]) + self.c.mbbg * x[ALPHA].cos()
    }
}

/// The implicit rows of one step, any scalar type.
#[inline(always)]
pub(crate) fn implicit_rows<T, H>(
    c: &Consts,
    h: H,
    x: &[T; NX],
    u: &[T; NU],
    xn: &[T; NX],
) -> [T; NX]
where
    T: Real + Mul<H, Output = T>,
    H: Real,
{
    let g = group_increment(c, h, x[THETA], x[VPHI1], x[VPHI2]);
    let m0 = momentum(c, &[x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2]]);
    let m1 = momentum_next(c, h, &[xn[ALPHA], xn[VALPHA], xn[VPHI1], xn[VPHI2]]);
    let tilt = m1[0] - m0[0];
    // The motors' reaction on the body (rolling): M(α')v' − hC' = M(α)v + h(−τ1 − τ2, τ1, τ2).
    let tilt = if c.reaction {
        tilt + (u[0] + u[1]) * h
    } else {
        tilt
    };
    [
        xn[X] - x[X] - g[0],
        xn[Y] - x[Y] - g[1],
        xn[THETA] - x[THETA] - g[2],
        xn[ALPHA] - x[ALPHA] - x[VALPHA] * h,
        xn[PHI1] - x[PHI1] - x[VPHI1] * h,
        xn[PHI2] - x[PHI2] - x[VPHI2] * h,
        tilt,
        m1[1] - m0[1] - u[0] * h,
        m1[2] - m0[2] - u[1] * h,
    ]
}
