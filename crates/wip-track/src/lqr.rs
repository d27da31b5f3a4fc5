//! Controller designs: the paper's continuous-time LQR on the linear model (21),
//! and discrete-time LQR on the variational model itself (stationary at upright
//! rest, and time-varying along a plan).
//!
//! # Reduced state at rest
//!
//! Linearised at upright rest, the explicit model has three directions that
//! the input cannot move and that must be left out of a stationary design:
//! the wheel angles φ1, φ2 (nothing depends on them) and the lateral position
//! `−sin θ x + cos θ y` (a wheeled robot cannot slide sideways; linearly, the
//! lateral mode is an uncontrollable eigenvalue 1). The rest design therefore
//! works on `z = (d, θ, α, vα, vφ1, vφ2)` with `d = cos θ x + sin θ y` the
//! position along the heading; [`rest_projection`] maps the full state to it,
//! and [`design_rest_lqr`] checks that the dropped directions do not feed the
//! kept ones before it solves the DARE.

use crate::error::TrackError;
use crate::linear::{discretise_zoh, paper_linear_model, spectral_radius, LinearModel};
use crate::reference::Reference;
use crate::riccati::{riccati_step, solve_care, solve_dare, RiccatiSettings};
use crate::scale::RobotScale;
use nalgebra::{Complex, DMatrix, SMatrix};
use serde::{Deserialize, Serialize};
use wip_model::state::{State, ALPHA, NU, NX, PHI1, PHI2, THETA, VALPHA, VPHI1, VPHI2, X, Y};
use wip_model::{Model, Params};

/// A 2×9 feedback gain on the variational state, `u = −K (x − x_ref)`.
pub type Gain = SMatrix<f64, NU, NX>;

/// The paper's state weights `Q = diag(1500, 350, 0.1, 0, 0, 1)` on `(d, α, θ, ḋ, α̇, θ̇)`.
pub const PAPER_Q: [f64; 6] = [1500.0, 350.0, 0.1, 0.0, 0.0, 1.0];

/// The paper's design: linear model, weights, CARE solution, gain and closed loop.
#[derive(Debug, Clone)]
pub struct PaperLqr {
    /// The linear model (21) it is designed on.
    pub model: LinearModel,
    /// Viscous damping used in the model.
    pub damping: f64,
    /// State weights (6×6).
    pub q: DMatrix<f64>,
    /// Input weights (2×2).
    pub r: DMatrix<f64>,
    /// CARE solution.
    pub p: DMatrix<f64>,
    /// Gain (2×6): rows τ1, τ2; columns d, α, θ, ḋ, α̇, θ̇; `u = −K x`.
    pub k: DMatrix<f64>,
    /// Relative residual of the CARE at `p`.
    pub riccati_residual: f64,
    /// Eigenvalues of `A − BK`.
    pub eigenvalues: Vec<Complex<f64>>,
}

/// Design the paper's LQR (section 6.2) for a robot: `K = R⁻¹BᵀP`, `Q` = [`PAPER_Q`], `R = I`.
pub fn design_paper_lqr(params: &Params, damping: f64) -> Result<PaperLqr, TrackError> {
    params.validate()?;
    check_damping(damping).map_err(|message| TrackError::Scenario {
        field: "damping".into(),
        message,
    })?;
    let model = paper_linear_model(params, damping);
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&PAPER_Q));
    let r = DMatrix::identity(2, 2);
    let sol = solve_care(
        &model.a,
        &model.b,
        &q,
        &r,
        &RiccatiSettings::default(),
        "the paper's linear model (21)",
    )?;
    let closed = &model.a - &model.b * &sol.k;
    let eigenvalues = crate::linear::eigenvalues(&closed)
        .ok_or_else(|| TrackError::Eigenvalues {
            context: "the paper's linear model (21)".into(),
            what: "the closed loop A − B K",
        })?
        .iter()
        .cloned()
        .collect();
    Ok(PaperLqr {
        model,
        damping,
        q,
        r,
        p: sol.p,
        k: sol.k,
        riccati_residual: sol.residual,
        eigenvalues,
    })
}

/// Whether a continuous-time gain still stabilises when applied at period `h`
/// with the torque held between samples (zero-order hold).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SampledCheck {
    /// The control period (s).
    pub h: f64,
    /// Spectral radius of `Φ − ΓK`.
    pub spectral_radius: f64,
    /// `spectral_radius < 1`.
    pub stable: bool,
}

/// Discretise `ẋ = Ax + Bu` with ZOH at `h` and close the loop with `u_k = −K x_k`.
pub fn sampled_stability(model: &LinearModel, k: &DMatrix<f64>, h: f64) -> SampledCheck {
    let (phi, gamma) = discretise_zoh(&model.a, &model.b, h);
    let rho = spectral_radius(&(phi - gamma * k));
    SampledCheck {
        h,
        spectral_radius: rho,
        stable: rho < 1.0,
    }
}

/// The largest control period at which the sampled loop is still stable:
/// bisection between `h_lo` (stable) and `h_hi`, which is doubled first
/// while the loop is stable there (up to 2^40 times `h_hi`: a loop stable at
/// every period returns that); `None` if `h_lo` is not stable. (Returning a
/// stable `h_hi` itself said 3e-4 s for the paper's gain, stable to 3.16e-4 s.)
pub fn largest_stable_period(
    model: &LinearModel,
    k: &DMatrix<f64>,
    mut h_lo: f64,
    mut h_hi: f64,
) -> Option<f64> {
    if !sampled_stability(model, k, h_lo).stable {
        return None;
    }
    let mut doublings = 0;
    while sampled_stability(model, k, h_hi).stable {
        if doublings == 40 {
            return Some(h_hi);
        }
        h_lo = h_hi;
        h_hi *= 2.0;
        doublings += 1;
    }
    for _ in 0..60 {
        let mid = 0.5 * (h_lo + h_hi);
        if sampled_stability(model, k, mid).stable {
            h_lo = mid;
        } else {
            h_hi = mid;
        }
    }
    Some(h_lo)
}

/// Whether `d` is a usable viscous damping `d_v` (N m s/rad): finite, ≥ 0 and
/// at most `wip_model::MAX_PARAM` (1e300 overflowed the design); the message
/// says why not. Scenarios and `wip lqr` check it up front, naming their field.
pub fn check_damping(d: f64) -> Result<(), String> {
    let d_text = wip_format::num::short(d);
    if !(d.is_finite() && d >= 0.0) {
        Err(format!("{d_text} must be finite and ≥ 0"))
    } else if d > wip_model::MAX_PARAM {
        Err(format!(
            "{d_text} must be at most {:e} N m s/rad",
            wip_model::MAX_PARAM
        ))
    } else {
        Ok(())
    }
}

/// The largest weight of a discrete design's cost.
pub const MAX_WEIGHT: f64 = 1e12;
/// The longest final phase of a time-varying design (s).
pub const MAX_PHASE_SECONDS: f64 = 1e6;
/// The smallest torque weight of a discrete design's cost.
pub const MIN_TORQUE_WEIGHT: f64 = 1e-12;

/// Diagonal weights of a discrete design on the variational model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// State weights in the state order `[x, y, θ, α, φ1, φ2, vα, vφ1, vφ2]`
    /// (per step; φ1, φ2 must be 0: the wheel angles are not stabilisable and
    /// do not matter). At rest, x and y act as the along-heading and lateral
    /// errors; keep them equal so that the cost does not depend on the heading.
    pub q: [f64; NX],
    /// Torque weights `[τ1, τ2]` (per step, positive).
    pub r: [f64; NU],
    /// Weights of the integrals of the along-heading position error (m s) and
    /// of the heading error (rad s): integral action against model mismatch.
    /// 0 (the default) leaves that integrator out.
    pub qi: [f64; NI],
    /// An optional final approach for `tvlqr`: over its last `duration` seconds
    /// the position weights are scaled and the integrators run (before it they
    /// are off, so that a push early on is not integrated as a model error).
    /// Without it the integrators (if any) run over the whole plan.
    pub final_phase: Option<FinalPhase>,
    /// Extra terminal cost on the final pose `(x, y, θ)` of `tvlqr`, added to
    /// the rest design's cost-to-go at the last node (default 0: none). Large
    /// values make the last steps reject the noise on the final pose.
    pub terminal_pose: [f64; 3],
}

/// The weights of a discrete design as a scenario gives them: `q` and `r`
/// left out (or `null`) are the defaults scaled to the plan's robot and
/// bounds by Bryson's rule ([`WeightSettings::resolve`], [`crate::scale`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct WeightSettings {
    /// State weights, as [`Weights::q`]; `None`: [`Weights::default`]'s scaled to the robot.
    pub q: Option<[f64; NX]>,
    /// Torque weights, as [`Weights::r`]; `None`: [`Weights::default`]'s.
    pub r: Option<[f64; NU]>,
    /// As [`Weights::qi`].
    pub qi: [f64; NI],
    /// As [`Weights::final_phase`].
    pub final_phase: Option<FinalPhase>,
    /// As [`Weights::terminal_pose`].
    pub terminal_pose: [f64; 3],
}

impl WeightSettings {
    /// The weights of a design for a robot of sizes `scale`: the given
    /// ones as they are, the others the paper robot's defaults scaled.
    pub fn resolve(&self, scale: &RobotScale) -> Weights {
        let d = Weights::default();
        Weights {
            q: self.q.unwrap_or_else(|| scale.state_weights(d.q)),
            r: self.r.unwrap_or(d.r),
            qi: self.qi,
            final_phase: self.final_phase,
            terminal_pose: self.terminal_pose,
        }
    }

    /// Check the given weights (as the paper robot's design would take them).
    pub fn validate(&self) -> Result<(), TrackError> {
        self.resolve(&RobotScale::paper()).validate()
    }
}

impl From<Weights> for WeightSettings {
    /// Every weight given.
    fn from(w: Weights) -> WeightSettings {
        WeightSettings {
            q: Some(w.q),
            r: Some(w.r),
            qi: w.qi,
            final_phase: w.final_phase,
            terminal_pose: w.terminal_pose,
        }
    }
}

/// The final approach of a time-varying design (see [`Weights::final_phase`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinalPhase {
    /// Length of the final phase (s).
    pub duration: f64,
    /// Factor on the x and y weights during it.
    pub position_scale: f64,
}

impl Default for Weights {
    /// The paper robot's weights (a scenario's defaults are these scaled to
    /// the plan's robot: [`WeightSettings::resolve`]).
    /// Tuned on the paper's task plan (see the crate docs for the figures):
    /// `q = (1e4, 1e4, 1e3, 1e3, 0, 0, 10, 1e-2, 1e-2)`, `r = (1, 1)`, no integral
    /// action. The tilt and its rate weigh heavily so that a 2 rad/s push near
    /// the plan's largest tilt (0.3 rad) does not carry the robot past 0.5 rad.
    fn default() -> Self {
        Weights {
            q: [1e4, 1e4, 1e3, 1e3, 0.0, 0.0, 10.0, 1e-2, 1e-2],
            r: [1.0, 1.0],
            qi: [0.0, 0.0],
            final_phase: None,
            terminal_pose: [0.0; 3],
        }
    }
}

impl Weights {
    /// Check signs, magnitudes and the zero φ weights; the error names the entry.
    pub fn validate(&self) -> Result<(), TrackError> {
        use wip_model::state::STATE_NAMES;
        let err = |field: String, message: String| TrackError::Scenario { field, message };
        // Nonnegative (or, for torques, positive) and within 1e-12..1e12 of
        // each other's scale: q = 1e300 overflowed the Riccati iteration,
        // which then blamed an uncontrollable mode.
        let check = |field: String, v: f64, positive: bool| {
            let low = if positive { MIN_TORQUE_WEIGHT } else { 0.0 };
            if v.is_finite() && (low..=MAX_WEIGHT).contains(&v) {
                Ok(())
            } else {
                let range = if positive {
                    format!("between {MIN_TORQUE_WEIGHT:e} and {MAX_WEIGHT:e}")
                } else {
                    format!("between 0 and {MAX_WEIGHT:e}")
                };
                Err(err(
                    field,
                    format!("{} must be {range}", wip_format::num::short(v)),
                ))
            }
        };
        for (i, &v) in self.q.iter().enumerate() {
            check(format!("weights.q[{i}] ({})", STATE_NAMES[i]), v, false)?;
        }
        for i in [PHI1, PHI2] {
            if self.q[i] != 0.0 {
                return Err(err(
                    format!("weights.q[{i}] ({})", STATE_NAMES[i]),
                    "must be 0: the wheel angles affect nothing and cannot be stabilised".into(),
                ));
            }
        }
        if let Some(f) = &self.final_phase {
            if !(f.duration.is_finite() && f.duration > 0.0 && f.duration <= MAX_PHASE_SECONDS) {
                return Err(err(
                    "weights.final_phase.duration".into(),
                    format!(
                        "{} must be > 0 and at most {MAX_PHASE_SECONDS:e} s",
                        wip_format::num::short(f.duration)
                    ),
                ));
            }
            // The scaled position weights are weights like the others: at
            // most MAX_WEIGHT (a scale of 1e300 gave a controller that fell).
            let largest = self.q[X].max(self.q[Y]);
            let scaled = f.position_scale * largest;
            if !(f.position_scale.is_finite()
                && f.position_scale > 0.0
                && f.position_scale <= MAX_WEIGHT
                && scaled <= MAX_WEIGHT)
            {
                return Err(err(
                    "weights.final_phase.position_scale".into(),
                    format!(
                        "{} must be > 0 and keep the scaled position weights at most {MAX_WEIGHT:e} (here {} × {} = {})",
                        wip_format::num::short(f.position_scale),
                        wip_format::num::short(f.position_scale),
                        wip_format::num::short(largest),
                        wip_format::num::short(scaled)
                    ),
                ));
            }
        }
        for (i, &v) in self.terminal_pose.iter().enumerate() {
            check(format!("weights.terminal_pose[{i}]"), v, false)?;
        }
        for (i, &v) in self.qi.iter().enumerate() {
            check(format!("weights.qi[{i}]"), v, false)?;
        }
        for (i, &v) in self.r.iter().enumerate() {
            check(format!("weights.r[{i}]"), v, true)?;
        }
        Ok(())
    }

    fn q_full(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&self.q))
    }

    fn r_mat(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&self.r))
    }
}

/// The 6×9 projection of the full state onto the rest design's reduced state
/// `(d, θ, α, vα, vφ1, vφ2)` at heading `θ` (orthonormal rows).
pub fn rest_projection(theta: f64) -> DMatrix<f64> {
    let mut t = DMatrix::<f64>::zeros(6, NX);
    t[(0, X)] = theta.cos();
    t[(0, Y)] = theta.sin();
    for (row, col) in [(1, THETA), (2, ALPHA), (3, VALPHA), (4, VPHI1), (5, VPHI2)] {
        t[(row, col)] = 1.0;
    }
    t
}

/// The 3×9 basis of the directions the rest design leaves out: lateral position, φ1, φ2.
fn rest_dropped(theta: f64) -> DMatrix<f64> {
    let mut n = DMatrix::<f64>::zeros(3, NX);
    n[(0, X)] = -theta.sin();
    n[(0, Y)] = theta.cos();
    n[(1, PHI1)] = 1.0;
    n[(2, PHI2)] = 1.0;
    n
}

/// Linearise `sub` explicit steps of `h / sub` from `x` under the held `u`
/// (one step when `sub = 1`): `(A, B)` of the composed map, by the chain rule.
fn jacobians(
    model: &Model,
    h: f64,
    sub: usize,
    x: &State,
    u: &[f64; NU],
    node: usize,
) -> Result<(DMatrix<f64>, DMatrix<f64>), TrackError> {
    let sub = sub.max(1);
    let hs = h / sub as f64;
    let mut xs = *x;
    let mut at = DMatrix::<f64>::identity(NX, NX);
    let mut bt = DMatrix::<f64>::zeros(NX, NU);
    for _ in 0..sub {
        let (xn, a, b) = model
            .explicit_step_jacobians(hs, &xs, u)
            .map_err(|source| TrackError::Linearise { node, source })?;
        let a = DMatrix::from_column_slice(NX, NX, a.as_slice());
        let b = DMatrix::from_column_slice(NX, NU, b.as_slice());
        at = &a * at;
        bt = &a * bt + b;
        xs = xn;
    }
    Ok((at, bt))
}

/// Number of integrator states of the augmented designs: `(ζ_d, ζ_θ)`.
pub const NI: usize = 2;
/// Size of the augmented state `(δx, ζ_d, ζ_θ)` of the time-varying design.
pub const NA: usize = NX + NI;
/// A 2×2 gain on the integrators `(ζ_d, ζ_θ)`.
pub type IntegralGain = SMatrix<f64, NU, NI>;

/// The stationary discrete LQR at upright rest, designed on the reduced state
/// `(d, θ, α, vα, vφ1, vφ2)`, augmented with the integrators whose weight
/// `qi` is positive (`ζ_d = Σ h e_d`, `ζ_θ = Σ h e_θ`).
#[derive(Debug, Clone)]
pub struct RestLqr {
    /// Step the design is for (s).
    pub h: f64,
    /// Which integrators are in the design (indices into `(ζ_d, ζ_θ)`).
    pub integrators: Vec<usize>,
    /// Gain on the reduced state then the integrators (2×(6 + integrators)).
    pub k_reduced: DMatrix<f64>,
    /// Cost-to-go on the same coordinates.
    pub p_reduced: DMatrix<f64>,
    /// Relative residual of the DARE.
    pub riccati_residual: f64,
    /// Spectral radius of the reduced closed loop.
    pub spectral_radius: f64,
}

impl RestLqr {
    /// `(6 + ni) × NA` map from the augmented full state to the design's coordinates at heading `θ`.
    fn embedding(&self, theta: f64) -> DMatrix<f64> {
        let ni = self.integrators.len();
        let mut t = DMatrix::<f64>::zeros(6 + ni, NA);
        t.view_mut((0, 0), (6, NX))
            .copy_from(&rest_projection(theta));
        for (j, &i) in self.integrators.iter().enumerate() {
            t[(6 + j, NX + i)] = 1.0;
        }
        t
    }

    /// The full-state gain at heading `θ`: `K_red T(θ)` (zero on the lateral and
    /// φ directions), and the gain on the integrators (zero when not designed).
    pub fn gain_at(&self, theta: f64) -> (Gain, IntegralGain) {
        let k = &self.k_reduced * self.embedding(theta);
        (
            Gain::from_fn(|i, j| k[(i, j)]),
            IntegralGain::from_fn(|i, j| k[(i, NX + j)]),
        )
    }

    /// The augmented cost-to-go at heading `θ`, `Tᵀ P_red T`, plus `q_lat` on the lateral direction.
    pub fn cost_to_go_at(&self, theta: f64, q_lat: f64) -> DMatrix<f64> {
        let t = self.embedding(theta);
        let mut p = t.transpose() * &self.p_reduced * &t;
        let n = rest_dropped(theta);
        for i in 0..NX {
            for j in 0..NX {
                p[(i, j)] += q_lat * n[(0, i)] * n[(0, j)];
            }
        }
        p
    }
}

/// The augmented linearisation `[[A, 0], [h C, I]]`, `[B; 0]` where `C` reads
/// `(e_d, e_θ)` at reference heading `θ*` (the integrators' inputs).
fn augment(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
    theta_ref: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut aa = DMatrix::<f64>::zeros(NA, NA);
    aa.view_mut((0, 0), (NX, NX)).copy_from(a);
    aa[(NX, X)] = h * theta_ref.cos();
    aa[(NX, Y)] = h * theta_ref.sin();
    aa[(NX + 1, THETA)] = h;
    aa[(NX, NX)] = 1.0;
    aa[(NX + 1, NX + 1)] = 1.0;
    let mut ba = DMatrix::<f64>::zeros(NA, NU);
    ba.view_mut((0, 0), (NX, NU)).copy_from(b);
    (aa, ba)
}

/// Design the stationary DARE gain of the explicit model at upright rest (step `h`).
///
/// Errors: the linearisation fails, the dropped directions feed the kept ones
/// (not a rest state), or the DARE has no stabilising solution.
pub fn design_rest_lqr(model: &Model, h: f64, weights: &Weights) -> Result<RestLqr, TrackError> {
    design_rest_lqr_on(model, h, 1, weights)
}

/// [`design_rest_lqr`] on the map of `model_substeps` explicit steps of
/// `h / model_substeps` with the torque held (the design model of a finer plant).
pub fn design_rest_lqr_on(
    model: &Model,
    h: f64,
    model_substeps: usize,
    weights: &Weights,
) -> Result<RestLqr, TrackError> {
    weights.validate()?;
    let (a, b) = jacobians(model, h, model_substeps, &[0.0; NX], &[0.0; NU], 0)?;
    let t = rest_projection(0.0);
    let n = rest_dropped(0.0);
    let leak = (&t * &a * n.transpose()).norm();
    if leak > 1e-9 * a.norm() {
        return Err(TrackError::BadSolution {
            solver: "rest LQR",
            context: "the variational model at upright rest".into(),
            what: format!(
                "lateral/wheel-angle directions feed the reduced state (coupling {leak:.2e})"
            ),
        });
    }
    let integrators: Vec<usize> = (0..NI).filter(|&i| weights.qi[i] > 0.0).collect();
    let ni = integrators.len();
    let mut ar = DMatrix::<f64>::identity(6 + ni, 6 + ni);
    ar.view_mut((0, 0), (6, 6))
        .copy_from(&(&t * &a * t.transpose()));
    let mut br = DMatrix::<f64>::zeros(6 + ni, NU);
    br.view_mut((0, 0), (6, NU)).copy_from(&(&t * &b));
    let mut qr = DMatrix::<f64>::zeros(6 + ni, 6 + ni);
    qr.view_mut((0, 0), (6, 6))
        .copy_from(&(&t * weights.q_full() * t.transpose()));
    for (j, &i) in integrators.iter().enumerate() {
        // ζ_d integrates d (reduced index 0), ζ_θ integrates θ (reduced index 1).
        ar[(6 + j, i)] = h;
        qr[(6 + j, 6 + j)] = weights.qi[i];
    }
    let sol = solve_dare(
        &ar,
        &br,
        &qr,
        &weights.r_mat(),
        &RiccatiSettings::default(),
        "the variational model at upright rest (reduced state)",
    )?;
    let rho = spectral_radius(&(&ar - &br * &sol.k));
    Ok(RestLqr {
        h,
        integrators,
        k_reduced: sol.k,
        p_reduced: sol.p,
        riccati_residual: sol.residual,
        spectral_radius: rho,
    })
}

/// Design a stationary DARE gain on the *full* 9-state rest linearisation: it
/// fails by construction (φ and the lateral position are uncontrollable
/// eigenvalues 1) and is kept so that the error path is exercised.
pub fn design_full_state_rest_lqr(
    model: &Model,
    h: f64,
    weights: &Weights,
) -> Result<DMatrix<f64>, TrackError> {
    let (a, b) = jacobians(model, h, 1, &[0.0; NX], &[0.0; NU], 0)?;
    let sol = solve_dare(
        &a,
        &b,
        &weights.q_full(),
        &weights.r_mat(),
        &RiccatiSettings::default(),
        "the variational model at rest (full 9-state)",
    )?;
    Ok(sol.k)
}

/// Time-varying LQR along a plan: one gain per step.
#[derive(Debug, Clone)]
pub struct Tvlqr {
    /// Gains `K_0 .. K_{N−1}`, `u_k = τ*_k − K_k (x_k − x*_k) − K^ζ_k ζ_k`.
    pub gains: Vec<Gain>,
    /// Gains on the integrators `(ζ_d, ζ_θ)` (zero without integral action).
    pub integral_gains: Vec<IntegralGain>,
    /// The stationary rest design used as terminal cost.
    pub terminal: RestLqr,
    /// First node at which the integrators run.
    pub integrate_from: usize,
}

/// Design the time-varying LQR along `reference`: linearise the explicit
/// model with the plan's robot at every `(x*_k, τ*_k)` and run the backward
/// Riccati recursion from the terminal cost `Tᵀ P_rest T` (the stationary DARE
/// solution at upright rest at the final pose, plus the lateral weight `q[y]`).
///
/// The state is augmented with the integrators `ζ_d' = ζ_d + h e_d`,
/// `ζ_θ' = ζ_θ + h e_θ` of the along-heading and heading errors (integral
/// action against model mismatch); with `qi = 0` their gains are zero and the
/// design is the plain TVLQR.
pub fn design_tvlqr(reference: &Reference, weights: &Weights) -> Result<Tvlqr, TrackError> {
    design_tvlqr_on(reference, 1, weights)
}

/// [`design_tvlqr`] on the map of `model_substeps` explicit steps of `h / model_substeps`
/// from each plan node with its torque held: the gains then fit a plant that
/// is `model_substeps` times finer than the plan while still acting once per plan step.
pub fn design_tvlqr_on(
    reference: &Reference,
    model_substeps: usize,
    weights: &Weights,
) -> Result<Tvlqr, TrackError> {
    reference.validate()?;
    weights.validate()?;
    let model = Model::new(reference.params)?;
    let terminal = design_rest_lqr_on(&model, reference.h, model_substeps, weights)?;
    let theta_n = reference.states[reference.n_steps()][THETA];
    let mut p = terminal.cost_to_go_at(theta_n, weights.q[Y]);
    for (i, &w) in [X, Y, THETA].iter().zip(&weights.terminal_pose) {
        p[(*i, *i)] += w;
    }
    let mut q = DMatrix::<f64>::zeros(NA, NA);
    q.view_mut((0, 0), (NX, NX)).copy_from(&weights.q_full());
    q[(NX, NX)] = weights.qi[0];
    q[(NX + 1, NX + 1)] = weights.qi[1];
    let r = weights.r_mat();
    let n = reference.n_steps();
    let mut gains = vec![Gain::zeros(); n];
    let mut integral_gains = vec![IntegralGain::zeros(); n];
    // The final phase starts at node k_final; without one, k_final = n (never).
    let (k_final, position_scale) = match &weights.final_phase {
        Some(f) => (
            n.saturating_sub((f.duration / reference.h).round() as usize),
            f.position_scale,
        ),
        None => (n, 1.0),
    };
    let integrate_from = if weights.final_phase.is_some() {
        k_final
    } else {
        0
    };
    for k in (0..n).rev() {
        let (a, b) = jacobians(
            &model,
            reference.h,
            model_substeps,
            &reference.states[k],
            &reference.controls[k],
            k,
        )?;
        let (mut a, b) = augment(&a, &b, reference.h, reference.states[k][THETA]);
        let mut qk = q.clone();
        if k < integrate_from {
            // Integrators off before the final phase: ζ stays 0 there.
            for j in 0..NX {
                a[(NX, j)] = 0.0;
                a[(NX + 1, j)] = 0.0;
            }
            qk[(NX, NX)] = 0.0;
            qk[(NX + 1, NX + 1)] = 0.0;
        }
        if k >= k_final {
            qk[(X, X)] *= position_scale;
            qk[(Y, Y)] *= position_scale;
        }
        let q = &qk;
        let (p_k, k_k) = riccati_step(&a, &b, q, &r, &p).ok_or_else(|| TrackError::Singular {
            solver: "TVLQR backward recursion",
            context: format!("node {k}"),
            what: "R + BᵀPB",
            hint: "the torque weights must be positive".into(),
        })?;
        if p_k.iter().any(|v| !v.is_finite()) {
            return Err(TrackError::BadSolution {
                solver: "TVLQR backward recursion",
                context: format!("node {k}"),
                what: "the cost-to-go is not finite".into(),
            });
        }
        gains[k] = Gain::from_fn(|i, j| k_k[(i, j)]);
        integral_gains[k] = IntegralGain::from_fn(|i, j| k_k[(i, NX + j)]);
        p = p_k;
    }
    Ok(Tvlqr {
        gains,
        integral_gains,
        terminal,
        integrate_from,
    })
}

/// Spectral radius of the paper's gain closing the loop around the *variational*
/// model linearised at upright rest with step `h` (the plant the simulations
/// use): measured rates from the model's kinematics, torques through
/// [`crate::guidance::linear_to_variational_torque`], on the reduced state of
/// [`rest_projection`]. Below 1 means the paper's design would hold the
/// variational robot upright at that control period.
pub fn paper_gain_on_variational(
    model: &Model,
    k: &DMatrix<f64>,
    h: f64,
) -> Result<f64, TrackError> {
    let p = model.params();
    let (a, b) = jacobians(model, h, 1, &[0.0; NX], &[0.0; NU], 0)?;
    let t = rest_projection(0.0);
    let ar = &t * &a * t.transpose();
    let br = &t * &b;
    // Linear-model error (d, α, θ, ḋ, α̇, θ̇) from the reduced state (d, θ, α, vα, vφ1, vφ2).
    let mut c = DMatrix::<f64>::zeros(6, 6);
    c[(0, 0)] = 1.0;
    c[(1, 2)] = 1.0;
    c[(2, 1)] = 1.0;
    let (cf, cy) = (p.kinematics.forward_gain(p), p.kinematics.yaw_gain(p));
    c[(3, 4)] = cf;
    c[(3, 5)] = cf;
    c[(4, 3)] = 1.0;
    c[(5, 4)] = -cy;
    c[(5, 5)] = cy;
    let [m0, m1] = crate::guidance::linear_to_variational_map(p.kinematics);
    let map = DMatrix::from_row_slice(2, 2, &[m0[0], m0[1], m1[0], m1[1]]);
    Ok(spectral_radius(&(&ar - &br * map * k * c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_design_has_small_residual_and_stable_closed_loop() {
        let d = design_paper_lqr(&Params::default(), 0.0).unwrap();
        assert!(d.riccati_residual < 1e-9, "{}", d.riccati_residual);
        assert!(d.eigenvalues.iter().all(|l| l.re < 0.0));
        // Independent check of the gain: the CARE residual recomputed here.
        let res = crate::riccati::care_residual(&d.model.a, &d.model.b, &d.q, &d.r, &d.p);
        assert!(res < 1e-9);
        // Symmetric torques for the symmetric modes, antisymmetric for the heading.
        assert!((d.k[(0, 0)] - d.k[(1, 0)]).abs() < 1e-8 * d.k[(0, 0)].abs());
        assert!((d.k[(0, 2)] + d.k[(1, 2)]).abs() < 1e-8 * d.k[(0, 2)].abs().max(1.0));
    }

    #[test]
    fn the_largest_stable_period_does_not_depend_on_where_the_search_starts() {
        // From an unstable period (0.05 s) bisection finds the boundary; from
        // a stable one (1e-4 s) the search must go up to it, not stop there.
        let d = design_paper_lqr(&Params::default(), 0.0).unwrap();
        let from_above = largest_stable_period(&d.model, &d.k, 1e-7, 0.05).unwrap();
        let from_below = largest_stable_period(&d.model, &d.k, 1e-7, 1e-4).unwrap();
        assert!(
            (from_above - from_below).abs() < 1e-9 * from_above,
            "{from_above} {from_below}"
        );
        assert!(sampled_stability(&d.model, &d.k, from_above).stable);
        assert!(!sampled_stability(&d.model, &d.k, from_above * (1.0 + 1e-6)).stable);
        // An overflowing period is unstable, not a hang in the eigenvalue
        // iteration (nalgebra's own never returns on a non-finite matrix).
        let huge = sampled_stability(&d.model, &d.k, 1e300);
        assert!(!huge.stable && huge.spectral_radius == f64::INFINITY);
    }

    #[test]
    fn sampled_check_agrees_with_a_fine_simulation_of_the_linear_loop() {
        // Integrate the sampled loop with many RK4 substeps and compare growth with ρ.
        let d = design_paper_lqr(&Params::default(), 0.0).unwrap();
        let h = 0.002;
        let chk = sampled_stability(&d.model, &d.k, h);
        let (phi, gamma) = discretise_zoh(&d.model.a, &d.model.b, h);
        // One sample period by RK4 with the held input.
        let x0 = nalgebra::DVector::from_row_slice(&[0.01, 0.02, 0.0, 0.0, 0.0, 0.0]);
        let u = -&d.k * &x0;
        let f = |x: &nalgebra::DVector<f64>| &d.model.a * x + &d.model.b * &u;
        let mut x = x0.clone();
        let m = 2000;
        let dt = h / m as f64;
        for _ in 0..m {
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (dt / 2.0)));
            let k3 = f(&(&x + &k2 * (dt / 2.0)));
            let k4 = f(&(&x + &k3 * dt));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        let x_zoh = &phi * &x0 + &gamma * &u;
        assert!(
            (&x - &x_zoh).norm() < 1e-9 * x0.norm(),
            "{}",
            (&x - &x_zoh).norm()
        );
        assert!(chk.spectral_radius.is_finite());
    }

    #[test]
    fn rest_design_on_the_variational_model() {
        let model = Model::new(Params::default()).unwrap();
        let d = design_rest_lqr(&model, 0.05, &Weights::default()).unwrap();
        assert!(d.riccati_residual < 1e-9);
        assert!(d.spectral_radius < 1.0);
        // The full-state design must refuse: φ and the lateral position are uncontrollable.
        let e = design_full_state_rest_lqr(&model, 0.05, &Weights::default()).unwrap_err();
        assert!(e.to_string().contains("not stabilisable"), "{e}");
    }

    /// The paper robot's weights scaled to a 5 N m plan (×2500 on every
    /// state weight, Bryson's rule): a nearly deadbeat design whose doubling
    /// ends 8e-8 off and failed its residual check; refined by Riccati steps
    /// it passes, and its gain is the fixed point of the Riccati step (an
    /// independent route: one more step changes the gain by rounding only).
    #[test]
    fn a_nearly_deadbeat_rest_design_is_refined_to_its_residual_check() {
        let model = Model::new(Params::default()).unwrap();
        let bounds = wip_format::Bounds {
            tau_max: 5.0,
            ..Default::default()
        };
        let w = WeightSettings::default().resolve(&RobotScale::of(&Params::default(), &bounds));
        assert_eq!(w.q[X], 2500.0 * Weights::default().q[X]);
        let d = design_rest_lqr(&model, 0.05, &w).unwrap();
        assert!(d.riccati_residual <= 1e-8, "{}", d.riccati_residual);
        assert!(d.spectral_radius < 1.0);
        let (a, b) = {
            let (a, b) = jacobians(&model, 0.05, 1, &[0.0; NX], &[0.0; NU], 0).unwrap();
            let t = rest_projection(0.0);
            (&t * a * t.transpose(), &t * b)
        };
        let q = rest_projection(0.0) * w.q_full() * rest_projection(0.0).transpose();
        let (_, k) = riccati_step(&a, &b, &q, &w.r_mat(), &d.p_reduced).unwrap();
        let change = (&k - &d.k_reduced).norm() / d.k_reduced.norm();
        assert!(change < 1e-6, "{change}");
    }

    #[test]
    fn weights_errors_name_the_entry() {
        let mut w = Weights::default();
        w.q[PHI1] = 1.0;
        assert!(w
            .validate()
            .unwrap_err()
            .to_string()
            .contains("weights.q[4] (φ1)"));
        let mut w = Weights::default();
        w.r[1] = 0.0;
        assert!(w
            .validate()
            .unwrap_err()
            .to_string()
            .contains("weights.r[1]"));
    }
}
