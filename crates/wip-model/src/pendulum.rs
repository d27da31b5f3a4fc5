//! The pendulum study of the paper, section 3: a planar pendulum written in
//! R² coordinates, integrated by forward Euler (9), RK4 on (8), the
//! variational integrator (10), and a Lie-group variational integrator on
//! SO(2) (the "go-beyond": it keeps `|q| = L` to rounding).
//!
//! # Model and conventions
//!
//! The bob is at `q ∈ R²` with `|q| = L`, gravity acts along `−e2`, so the
//! potential is `V(q) = m g e2ᵀq` and the equation of motion (8) reads, in
//! physical coordinates,
//!
//! ```text
//! q̈ = −(|q̇|²/L²) q − g (I − q qᵀ/L²) e2 .
//! ```
//!
//! The paper prints (8)–(10) for the unit vector `u = q/L` (its `q` has unit
//! length: `mL²ü + mL²|u̇|²u + mgL(I − uuᵀ)e2 = 0`); for `L = 1` the two
//! coincide. Here every scheme is written for the physical `q` with the
//! factors of `L` restored, which is the same map as the paper's on `u`.
//!
//! The start is at rest at `q0 = L (cos θ0, sin θ0)`, by default `θ0 = 0`,
//! i.e. `q0 = (L, 0)`: horizontal, total energy `E = m g e2ᵀ q0 = 0`. The
//! two-step schemes need a previous point; "at rest" is `q_{−1} = q0` (zero
//! discrete velocity), so their discrete energy starts exactly at `V(q0)`.
//!
//! # Energy
//!
//! - discrete schemes (FEM, VI, Lie): `E_k = ½ m |(q_k − q_{k−1})/h|² + m g e2ᵀ(q_k + q_{k−1})/2`
//!   (the paper's `½m|Δq/h|² + mgL e2ᵀ(q_k+q_{k−1})/2` in unit coordinates);
//! - RK4 (which carries the velocity): `E = ½ m |q̇|² + m g e2ᵀq`.
//!
//! The energy error is `E − m g e2ᵀq0` (the exact, conserved value), the
//! constraint error `| |q| − L |`.
//!
//! # The schemes
//!
//! **Forward Euler (9)** as printed is exactly forward Euler on `(q, q̇)`:
//! with `v_k = (q_{k+1} − q_k)/h`, `v_{k+1} = v_k + h a(q_k, v_k)` becomes
//! `q_{k+1} = 2q_k − q_{k−1} + h² a(q_{k−1}, (q_k − q_{k−1})/h)`, and
//! `h²|v|² = q_kᵀq_k − 2q_kᵀq_{k−1} + q_{k−1}ᵀq_{k−1}`: the printed formula,
//! no typo (the test suite checks the two forms agree).
//!
//! **The variational integrator (10).** Take
//! `L_d(q_k, q_{k+1}) = h [½ m |(q_{k+1} − q_k)/h|² − m g e2ᵀ(q_k + q_{k+1})/2]`
//! and a constraint force along `q_k`. The discrete Euler–Lagrange equations
//! `D2 L_d(q_{k−1}, q_k) + D1 L_d(q_k, q_{k+1}) + λ_k q_k = 0` give
//!
//! ```text
//! q_{k+1} = 2 q_k − q_{k−1} − h² g e2 + μ_k q_k        (μ_k = h λ_k / m).
//! ```
//!
//! Multiplying by `(S q_k)ᵀ` (`S` the 90° rotation, `S q_k ⟂ q_k`) removes
//! `μ_k`: `q_{k+1}ᵀ S q_k = q_kᵀ S q_{k−1} − h² g e2ᵀ S q_k`, the first entry
//! of (10). The second entry of (10), `q_{k+1}ᵀ q_k = L²` (the paper's "1"),
//! fixes `μ_k`: it is the constraint `|q| = L` *linearised* between two
//! neighbouring nodes, not `|q_{k+1}| = L` itself. Together:
//! `q_{k+1}ᵀ [S q_k, q_k] = [q_kᵀ S q_{k−1} − h² g e2ᵀ S q_k, L²]`, a 2x2 linear
//! system with determinant `−|q_k|²` (the sign of `S` cancels).
//!
//! Two consequences, both checked by the tests:
//! - the discrete energy is conserved *exactly* (to rounding): with
//!   `a = q_{k+1} − q_k`, `b = q_k − q_{k−1}`,
//!   `E_{k+1} − E_k = (m/2h²)(a − b)ᵀ(a + b) + (mg/2) e2ᵀ(q_{k+1} − q_{k−1})
//!   = (m μ_k / 2h²) q_kᵀ(q_{k+1} − q_{k−1}) = 0`, because
//!   `q_kᵀq_{k+1} = q_kᵀq_{k−1} = L²`;
//! - `|q|` is kept only approximately: `|q_{k+1}| = sqrt(L⁴ + c_k²)/|q_k|`
//!   with `c_k` the first right-hand side, so `|q|` wobbles at `O((hω)²)`.
//!
//! **The Lie-group variant** uses the same `L_d` on the circle itself:
//! `q_{k+1} = R(Δθ_k) q_k` with `R ∈ SO(2)`. On the circle the kinetic term is
//! `(mL²/h)(1 − cos Δθ_k)`, and the discrete Euler–Lagrange equation in the
//! angle increment is
//!
//! ```text
//! sin Δθ_k = sin Δθ_{k−1} − (h² g / L) cos θ_k ,    cos θ_k = e2ᵀ S q_k / L,
//! ```
//!
//! i.e. the first row of (10) with the exact constraint `|q_{k+1}| = L`. The
//! increment is taken on the branch `cos Δθ_k > 0` (the one continuous as
//! `h → 0`); when `|sin Δθ_k| > 1` there is no real solution and the run is
//! reported as diverged. `|q|` stays `L` to rounding; the price is that the
//! discrete energy is no longer exact but oscillates boundedly at `O(h²)`
//! (the work term `q_kᵀ(q_{k+1} − q_{k−1})` above no longer vanishes), with no drift.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The largest number of steps one simulation may take (memory and time guard).
pub const MAX_STEPS: usize = 100_000_000;

/// Why a pendulum simulation could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PendulumError {
    /// The time step is not a positive finite number.
    #[error("pendulum: time step h = {h} must be a positive finite number of seconds")]
    InvalidStep {
        /// The rejected step.
        h: f64,
    },
    /// The duration is not a positive finite number.
    #[error("pendulum: duration t = {t} must be a positive finite number of seconds")]
    InvalidDuration {
        /// The rejected duration.
        t: f64,
    },
    /// A physical parameter is out of range.
    #[error("pendulum: parameter {name} = {value} is invalid: {reason}")]
    InvalidParam {
        /// Field name (`m`, `l`, `g`, `theta0`).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// `t / h` steps would exceed [`MAX_STEPS`].
    #[error("pendulum: t / h = {steps} steps exceeds the limit of {max}; raise h or shorten t")]
    TooManySteps {
        /// Steps requested.
        steps: f64,
        /// The limit.
        max: usize,
    },
    /// An unknown method name.
    #[error("pendulum: unknown method {0:?} (expected fem, rk4, vi or lie)")]
    UnknownMethod(String),
}

/// Physical parameters and initial angle of the pendulum (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PendulumParams {
    /// Bob mass `m` (kg).
    pub m: f64,
    /// Rod length `L` (m).
    pub l: f64,
    /// Gravitational acceleration `g` (m/s²), acting along `−e2`.
    pub g: f64,
    /// Initial angle `θ0` (rad) from the `+x` axis (counter-clockwise); the
    /// start is at rest at `L (cos θ0, sin θ0)`. `0` is the paper's `(L, 0)`,
    /// `−π/2 + ε` a small swing about the bottom.
    pub theta0: f64,
}

impl Default for PendulumParams {
    /// The paper's pendulum: `m = L = 1`, `g = 9.81`, start at `(L, 0)`.
    fn default() -> Self {
        PendulumParams {
            m: 1.0,
            l: 1.0,
            g: 9.81,
            theta0: 0.0,
        }
    }
}

impl PendulumParams {
    /// Check that every field is finite and `m`, `L`, `g` are positive.
    pub fn validate(&self) -> Result<(), PendulumError> {
        let positive = [("m", self.m), ("l", self.l), ("g", self.g)];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(PendulumError::InvalidParam {
                    name,
                    value,
                    reason: "must be a positive finite number",
                });
            }
        }
        if !self.theta0.is_finite() {
            return Err(PendulumError::InvalidParam {
                name: "theta0",
                value: self.theta0,
                reason: "must be finite",
            });
        }
        Ok(())
    }

    /// Initial position `q0 = L (cos θ0, sin θ0)`.
    pub fn q0(&self) -> [f64; 2] {
        [self.l * self.theta0.cos(), self.l * self.theta0.sin()]
    }

    /// The exact (conserved) energy of the start at rest: `m g e2ᵀq0`.
    pub fn energy_reference(&self) -> f64 {
        self.m * self.g * self.q0()[1]
    }

    /// Small-amplitude period `2π sqrt(L/g)` (s).
    pub fn small_amplitude_period(&self) -> f64 {
        2.0 * std::f64::consts::PI * (self.l / self.g).sqrt()
    }
}

/// The integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Forward Euler, the paper's (9).
    Fem,
    /// Classical 4th-order Runge–Kutta on (8), state `(q, q̇)`.
    Rk4,
    /// The paper's variational integrator (10).
    Vi,
    /// Lie-group variational integrator on SO(2): `q_{k+1} = R(Δθ_k) q_k`.
    Lie,
}

impl Method {
    /// All methods, in the order of the paper (plus the Lie variant last).
    pub const ALL: [Method; 4] = [Method::Fem, Method::Rk4, Method::Vi, Method::Lie];

    /// Short lowercase name (`fem`, `rk4`, `vi`, `lie`), as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Fem => "fem",
            Method::Rk4 => "rk4",
            Method::Vi => "vi",
            Method::Lie => "lie",
        }
    }

    /// A descriptive label for plots and tables.
    pub fn label(self) -> &'static str {
        match self {
            Method::Fem => "forward Euler (9)",
            Method::Rk4 => "RK4 on (8)",
            Method::Vi => "variational integrator (10)",
            Method::Lie => "Lie-group VI on SO(2)",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = PendulumError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "fem" | "euler" => Ok(Method::Fem),
            "rk4" => Ok(Method::Rk4),
            "vi" => Ok(Method::Vi),
            "lie" => Ok(Method::Lie),
            _ => Err(PendulumError::UnknownMethod(s.to_string())),
        }
    }
}

/// Figures of one simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PendulumSummary {
    /// The scheme.
    pub method: Method,
    /// Time step (s).
    pub h: f64,
    /// Requested duration (s).
    pub t: f64,
    /// Steps taken (fewer than planned when the run diverged).
    pub steps: usize,
    /// Steps planned: `t / h` rounded (up unless `t / h` is an integer to 1e-9).
    pub planned_steps: usize,
    /// The exact energy `m g e2ᵀ q0` (J) errors are measured from.
    pub energy_reference: f64,
    /// `max_k |E_k − E_ref|` over all finite steps (J).
    pub max_abs_energy_error: f64,
    /// `E − E_ref` at the last finite step (J).
    pub final_energy_error: f64,
    /// Least-squares slope of `E − E_ref` against `t` [J/s] (a secular drift; ≈ 0 for bounded oscillation).
    pub energy_drift_rate: f64,
    /// `max_k | |q_k| − L |` (m).
    pub max_constraint_error: f64,
    /// `| |q| − L |` at the last finite step (m).
    pub final_constraint_error: f64,
    /// True when the state became non-finite, left `|q| ≤ 10 L`, or (Lie) had no real update.
    pub diverged: bool,
    /// Time (s) of the first step that diverged.
    pub diverged_at: Option<f64>,
    /// Why the run diverged, in words.
    pub divergence_reason: Option<String>,
    /// The parameters used.
    pub params: PendulumParams,
}

/// A simulation: recorded samples and the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct PendulumRun {
    /// Sample times (s), starting at 0.
    pub t: Vec<f64>,
    /// Positions `q` (m).
    pub q: Vec<[f64; 2]>,
    /// Energy `E` (J) (discrete energy for FEM/VI/Lie, continuous for RK4).
    pub energy: Vec<f64>,
    /// Constraint error `| |q| − L |` (m).
    pub constraint_error: Vec<f64>,
    /// Figures over all steps (recorded or not).
    pub summary: PendulumSummary,
}

/// One integrator state. Two-step schemes carry `(q_{k−1}, q_k)`.
enum Stepper {
    Fem {
        prev: [f64; 2],
        cur: [f64; 2],
    },
    Vi {
        prev: [f64; 2],
        cur: [f64; 2],
    },
    Lie {
        prev: [f64; 2],
        cur: [f64; 2],
        sin_prev: f64,
    },
    Rk4 {
        q: [f64; 2],
        v: [f64; 2],
    },
}

#[inline]
fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// Acceleration of (8) in physical coordinates: `−(|v|²/L²) q − g (e2 − q q_y / L²)`.
#[inline]
fn accel(p: &PendulumParams, q: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    let il2 = 1.0 / (p.l * p.l);
    let v2 = v[0] * v[0] + v[1] * v[1];
    let gy = p.g * q[1] * il2;
    [
        -v2 * il2 * q[0] + gy * q[0],
        -v2 * il2 * q[1] - p.g + gy * q[1],
    ]
}

/// Forward Euler (9): `q_{k+1} = 2q_k − q_{k−1} − (|q_k − q_{k−1}|²/L²) q_{k−1} − g h² (I − q_{k−1}q_{k−1}ᵀ/L²) e2`.
pub fn fem_step(p: &PendulumParams, h: f64, prev: [f64; 2], cur: [f64; 2]) -> [f64; 2] {
    let il2 = 1.0 / (p.l * p.l);
    // q_kᵀq_k − 2q_kᵀq_{k−1} + q_{k−1}ᵀq_{k−1} = |q_k − q_{k−1}|², computed as the
    // difference (same value, less cancellation).
    let (dx, dy) = (cur[0] - prev[0], cur[1] - prev[1]);
    let d2 = dx * dx + dy * dy;
    let gh2 = p.g * h * h;
    [
        2.0 * cur[0] - prev[0] - d2 * il2 * prev[0] + gh2 * prev[0] * prev[1] * il2,
        2.0 * cur[1] - prev[1] - d2 * il2 * prev[1] - gh2 * (1.0 - prev[1] * prev[1] * il2),
    ]
}

/// The variational integrator (10): solve `q_{k+1}ᵀ [S q_k, q_k] = [q_kᵀ S q_{k−1} − h² g e2ᵀ S q_k, L²]`
/// with `S = [[0, −1], [1, 0]]`. `None` when `q_k = 0` (singular system).
pub fn vi_step(p: &PendulumParams, h: f64, prev: [f64; 2], cur: [f64; 2]) -> Option<[f64; 2]> {
    // S q = (−q_y, q_x); q_kᵀ S q_{k−1} = −q_kx q_{k−1,y} + q_ky q_{k−1,x}; e2ᵀ S q_k = q_kx.
    let c = -cur[0] * prev[1] + cur[1] * prev[0] - h * h * p.g * cur[0];
    let l2 = p.l * p.l;
    // Transposed system Mᵀ q_{k+1} = (c, L²), rows (S q_k)ᵀ = (−q_y, q_x) and q_kᵀ; Cramer's rule.
    let (a11, a12, a21, a22) = (-cur[1], cur[0], cur[0], cur[1]);
    let det = a11 * a22 - a12 * a21; // = −|q_k|²
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some([(c * a22 - a12 * l2) / det, (a11 * l2 - a21 * c) / det])
}

/// The Lie-group step: from `sin Δθ_{k−1}` and `q_k`, return `(q_{k+1}, sin Δθ_k)` with
/// `sin Δθ_k = sin Δθ_{k−1} − (h² g / L) q_kx / L` and `q_{k+1} = R(Δθ_k) q_k`, or `None`
/// when `|sin Δθ_k| > 1` (no real increment: the step is too large for the swing).
pub fn lie_step(
    p: &PendulumParams,
    h: f64,
    sin_prev: f64,
    cur: [f64; 2],
) -> Option<([f64; 2], f64)> {
    let s = sin_prev - h * h * p.g / p.l * (cur[0] / p.l);
    if s.is_nan() || s.abs() > 1.0 {
        return None;
    }
    let c = (1.0 - s * s).sqrt();
    let next = [c * cur[0] - s * cur[1], s * cur[0] + c * cur[1]];
    Some((next, s))
}

/// One classical RK4 step on (8) with state `(q, q̇)`.
pub fn rk4_step(p: &PendulumParams, h: f64, q: [f64; 2], v: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let k1q = v;
    let k1v = accel(p, q, v);
    let k2q = add(v, k1v, 0.5 * h);
    let k2v = accel(p, add(q, k1q, 0.5 * h), k2q);
    let k3q = add(v, k2v, 0.5 * h);
    let k3v = accel(p, add(q, k2q, 0.5 * h), k3q);
    let k4q = add(v, k3v, h);
    let k4v = accel(p, add(q, k3q, h), k4q);
    let w = h / 6.0;
    (
        [
            q[0] + w * (k1q[0] + 2.0 * k2q[0] + 2.0 * k3q[0] + k4q[0]),
            q[1] + w * (k1q[1] + 2.0 * k2q[1] + 2.0 * k3q[1] + k4q[1]),
        ],
        [
            v[0] + w * (k1v[0] + 2.0 * k2v[0] + 2.0 * k3v[0] + k4v[0]),
            v[1] + w * (k1v[1] + 2.0 * k2v[1] + 2.0 * k3v[1] + k4v[1]),
        ],
    )
}

/// Discrete energy `½ m |(q_k − q_{k−1})/h|² + m g e2ᵀ(q_k + q_{k−1})/2`.
pub fn discrete_energy(p: &PendulumParams, h: f64, prev: [f64; 2], cur: [f64; 2]) -> f64 {
    let dx = (cur[0] - prev[0]) / h;
    let dy = (cur[1] - prev[1]) / h;
    0.5 * p.m * (dx * dx + dy * dy) + p.m * p.g * 0.5 * (cur[1] + prev[1])
}

/// Continuous energy `½ m |q̇|² + m g e2ᵀq`.
pub fn continuous_energy(p: &PendulumParams, q: [f64; 2], v: [f64; 2]) -> f64 {
    0.5 * p.m * (v[0] * v[0] + v[1] * v[1]) + p.m * p.g * q[1]
}

impl Stepper {
    fn new(method: Method, q0: [f64; 2]) -> Self {
        match method {
            Method::Fem => Stepper::Fem { prev: q0, cur: q0 },
            Method::Vi => Stepper::Vi { prev: q0, cur: q0 },
            Method::Lie => Stepper::Lie {
                prev: q0,
                cur: q0,
                sin_prev: 0.0,
            },
            Method::Rk4 => Stepper::Rk4 { q: q0, v: [0.0; 2] },
        }
    }

    fn q(&self) -> [f64; 2] {
        match *self {
            Stepper::Fem { cur, .. } | Stepper::Vi { cur, .. } | Stepper::Lie { cur, .. } => cur,
            Stepper::Rk4 { q, .. } => q,
        }
    }

    fn energy(&self, p: &PendulumParams, h: f64) -> f64 {
        match *self {
            Stepper::Fem { prev, cur }
            | Stepper::Vi { prev, cur }
            | Stepper::Lie { prev, cur, .. } => discrete_energy(p, h, prev, cur),
            Stepper::Rk4 { q, v } => continuous_energy(p, q, v),
        }
    }

    /// Advance one step; `Err` names why no next state exists.
    fn step(&mut self, p: &PendulumParams, h: f64) -> Result<(), &'static str> {
        match self {
            Stepper::Fem { prev, cur } => {
                let next = fem_step(p, h, *prev, *cur);
                *prev = *cur;
                *cur = next;
            }
            Stepper::Vi { prev, cur } => {
                let next = vi_step(p, h, *prev, *cur)
                    .ok_or("the 2x2 system of (10) is singular (q_k = 0)")?;
                *prev = *cur;
                *cur = next;
            }
            Stepper::Lie {
                prev,
                cur,
                sin_prev,
            } => {
                let (next, s) = lie_step(p, h, *sin_prev, *cur)
                    .ok_or("no real angle increment: |sin Δθ| > 1 (step too large)")?;
                *prev = *cur;
                *cur = next;
                *sin_prev = s;
            }
            Stepper::Rk4 { q, v } => {
                let (qn, vn) = rk4_step(p, h, *q, *v);
                *q = qn;
                *v = vn;
            }
        }
        Ok(())
    }

    fn finite(&self) -> bool {
        match *self {
            Stepper::Rk4 { q, v } => q.iter().chain(&v).all(|x| x.is_finite()),
            _ => self.q().iter().all(|x| x.is_finite()),
        }
    }
}

/// Number of steps for duration `t` at step `h`: `t/h` if it is an integer to 1e-9 relative, else rounded up.
fn planned_steps(h: f64, t: f64) -> Result<usize, PendulumError> {
    let r = t / h;
    if r.is_nan() || r > MAX_STEPS as f64 {
        return Err(PendulumError::TooManySteps {
            steps: r,
            max: MAX_STEPS,
        });
    }
    let n = if (r - r.round()).abs() <= 1e-9 * r.max(1.0) {
        r.round()
    } else {
        r.ceil()
    };
    Ok((n as usize).max(1))
}

/// Simulate `method` with step `h` for `t_end` seconds, recording every step.
pub fn simulate(
    method: Method,
    h: f64,
    t_end: f64,
    params: &PendulumParams,
) -> Result<PendulumRun, PendulumError> {
    simulate_strided(method, h, t_end, params, 1)
}

/// Like [`simulate`] but record only every `stride`-th step (and the last one);
/// the summary still covers every step. `stride = 0` is treated as 1.
pub fn simulate_strided(
    method: Method,
    h: f64,
    t_end: f64,
    params: &PendulumParams,
    stride: usize,
) -> Result<PendulumRun, PendulumError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(PendulumError::InvalidStep { h });
    }
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(PendulumError::InvalidDuration { t: t_end });
    }
    params.validate()?;
    let stride = stride.max(1);
    let n = planned_steps(h, t_end)?;
    let p = *params;
    let e_ref = p.energy_reference();
    let cap = n / stride + 2;
    let mut run = PendulumRun {
        t: Vec::with_capacity(cap),
        q: Vec::with_capacity(cap),
        energy: Vec::with_capacity(cap),
        constraint_error: Vec::with_capacity(cap),
        summary: PendulumSummary {
            method,
            h,
            t: t_end,
            steps: 0,
            planned_steps: n,
            energy_reference: e_ref,
            max_abs_energy_error: 0.0,
            final_energy_error: 0.0,
            energy_drift_rate: 0.0,
            max_constraint_error: 0.0,
            final_constraint_error: 0.0,
            diverged: false,
            diverged_at: None,
            divergence_reason: None,
            params: p,
        },
    };
    let mut st = Stepper::new(method, p.q0());
    // Running sums for the least-squares drift slope of e(t) = E − E_ref.
    let (mut s_t, mut s_e, mut s_tt, mut s_te) = (0.0, 0.0, 0.0, 0.0);
    let mut count = 0.0;
    let mut record = |k: usize, st: &Stepper, run: &mut PendulumRun, force: bool| {
        let t = k as f64 * h;
        let q = st.q();
        let e = st.energy(&p, h);
        let c = (norm(q) - p.l).abs();
        let de = e - e_ref;
        let sm = &mut run.summary;
        sm.max_abs_energy_error = sm.max_abs_energy_error.max(de.abs());
        sm.max_constraint_error = sm.max_constraint_error.max(c);
        sm.final_energy_error = de;
        sm.final_constraint_error = c;
        s_t += t;
        s_e += de;
        s_tt += t * t;
        s_te += t * de;
        count += 1.0;
        // `is_multiple_of` needs Rust 1.87; the workspace supports 1.80.
        #[allow(clippy::manual_is_multiple_of)]
        let due = k % stride == 0;
        if force || due {
            run.t.push(t);
            run.q.push(q);
            run.energy.push(e);
            run.constraint_error.push(c);
        }
    };
    record(0, &st, &mut run, true);
    for k in 1..=n {
        let failed = match st.step(&p, h) {
            Err(why) => Some(why.to_string()),
            Ok(()) if !st.finite() => Some("the state became non-finite".to_string()),
            Ok(()) if norm(st.q()) > 10.0 * p.l => Some(format!(
                "|q| = {:.3e} m left the sane range |q| <= 10 L",
                norm(st.q())
            )),
            Ok(()) => None,
        };
        if let Some(why) = failed {
            run.summary.diverged = true;
            run.summary.diverged_at = Some(k as f64 * h);
            run.summary.divergence_reason = Some(why);
            break;
        }
        run.summary.steps = k;
        record(k, &st, &mut run, k == n);
    }
    let denom = count * s_tt - s_t * s_t;
    run.summary.energy_drift_rate = if count >= 2.0 && denom > 0.0 {
        (count * s_te - s_t * s_e) / denom
    } else {
        0.0
    };
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
            assert_eq!(
                serde_json::to_string(&m).unwrap(),
                format!("\"{}\"", m.name())
            );
        }
        assert!("rk5".parse::<Method>().is_err());
    }

    #[test]
    fn bad_inputs_are_named() {
        let p = PendulumParams::default();
        let e = simulate(Method::Vi, 0.0, 1.0, &p).unwrap_err();
        assert!(e.to_string().contains("h = 0"), "{e}");
        let e = simulate(Method::Vi, 0.1, f64::NAN, &p).unwrap_err();
        assert!(matches!(e, PendulumError::InvalidDuration { .. }));
        let bad = PendulumParams { l: -1.0, ..p };
        let e = simulate(Method::Vi, 0.1, 1.0, &bad).unwrap_err();
        assert!(e.to_string().contains("parameter l"), "{e}");
        let e = simulate(Method::Vi, 1e-12, 1e3, &p).unwrap_err();
        assert!(matches!(e, PendulumError::TooManySteps { .. }));
    }

    #[test]
    fn step_counts() {
        assert_eq!(planned_steps(0.1, 10.0).unwrap(), 100);
        assert_eq!(planned_steps(0.001, 10.0).unwrap(), 10_000);
        assert_eq!(planned_steps(0.3, 1.0).unwrap(), 4);
    }
}
