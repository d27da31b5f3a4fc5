//! The NLP (19)–(20): variables, bounds, objective and dynamics constraints,
//! handed to IPOPT through the safe layer's [`ipopt::ConstrainedProblem`].
//!
//! Variables follow [`Layout`]: node k holds the state (9) and the control
//! (2), the final node N a state only. The constraints are the dynamics (9
//! equality rows per step), then the distance rows (inequalities: the
//! obstacles' clearance and the waypoints' position tolerances, see
//! [`crate::distance`]), then the hold rows of the receding-horizon problem
//! (`τ_k = τ_{k−1}` where a torque is held over several model steps, see
//! [`crate::horizon`]; none in a plan). The torque, rate and tilt bounds, the pinned start,
//! waypoint and goal values and the heading tolerances are variable bounds
//! (lb = ub where pinned), which IPOPT treats as fixed parameters.
//!
//! With a free final time (`timing.free`) one more variable follows the final
//! state: the time scale `s`, bounded by `[min_scale, max_scale]`; every step
//! lasts `s·h` (the dynamics' derivatives along it are exact, see
//! [`BatchDynamics::with_time_scale`]). The objective is
//! `effort · Σ (s h)/2 |τ_k|² + time · s N h`.

use crate::distance::DistanceRows;
use crate::spec::Spec;
use std::collections::HashMap;
use wip_model::batch::{BatchDynamics, Formulation};
use wip_model::layout::Layout;
use wip_model::state::{ALPHA, NU, THETA, VALPHA, VPHI1, VPHI2, X, Y};
use wip_model::Model;

/// IPOPT reads bounds beyond ±1e19 as infinite.
pub const INF: f64 = 1e19;

/// Names of the 9 dynamics rows of one step, for each formulation.
pub fn row_name(model: Formulation, r: usize) -> &'static str {
    const EXPLICIT: [&str; 9] = [
        "x update",
        "y update",
        "θ update",
        "α update",
        "φ1 update",
        "φ2 update",
        "vα update",
        "vφ1 update",
        "vφ2 update",
    ];
    const IMPLICIT: [&str; 9] = [
        "group x (13)",
        "group y (13)",
        "group θ (13)",
        "shape α (14)",
        "shape φ1 (14)",
        "shape φ2 (14)",
        "tilt momentum (15)",
        "wheel-1 momentum (15)",
        "wheel-2 momentum (15)",
    ];
    match model {
        Formulation::Explicit => EXPLICIT[r % 9],
        Formulation::Implicit => IMPLICIT[r % 9],
    }
}

/// A failed evaluation inside a callback, kept for the diagnosis.
#[derive(Debug, Clone)]
pub struct EvalFailure {
    /// The function: "constraints", "constraint Jacobian", "Hessian".
    pub function: &'static str,
    /// The model's message (it names the step and the quantity).
    pub message: String,
}

/// The transcribed problem.
#[derive(Clone)]
pub struct Transcription {
    /// Number of steps N.
    pub n_steps: usize,
    /// Time step (the nominal one with a free final time: each step lasts `s·h`).
    pub h: f64,
    /// The objective's weights.
    pub objective: crate::spec::ObjectiveWeights,
    /// Which model the constraints use.
    pub model: Formulation,
    /// Where each variable sits in `z`.
    pub layout: Layout,
    dynamics: crate::segmented::Dynamics,
    /// The distance rows (obstacles, tolerances), after the dynamics rows.
    pub distance: DistanceRows,
    /// The hold rows' variables: row `i` is `z[a] − z[b] = 0` for `holds[i] = (a, b)`.
    holds: Vec<(usize, usize)>,
    /// The constraint Jacobian's pattern: the dynamics', the distance rows', the hold rows'.
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    /// Merged Hessian position of each distance-row second-derivative term,
    /// with its row and coefficient.
    distance_hess: Vec<(usize, usize, f64)>,
    /// Constant scale of each dynamics row (the implicit momentum rows are in
    /// units of angular momentum, about 1e-3 of the others; scaling them keeps
    /// `tol` meaningful in velocity terms).
    row_scale: Vec<f64>,
    /// Variable bounds.
    pub x_l: Vec<f64>,
    /// Variable bounds.
    pub x_u: Vec<f64>,
    /// Initial point.
    pub x0: Vec<f64>,
    /// Warm-start multipliers `(z_l, z_u, λ)`.
    pub warm: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    /// Position in the merged Hessian of each τ diagonal entry (objective term).
    tau_diag: Vec<usize>,
    /// With a time scale: the position of each `(s, τ)` entry (objective term).
    tau_scale: Vec<usize>,
    scaled_lambda: Vec<f64>,
    /// The dynamics' Hessian entries come first in the merged pattern.
    dyn_hess_len: usize,
    /// The first failed evaluation, if any.
    pub failure: Option<EvalFailure>,
    /// Where the last point the objective was evaluated at is kept, when
    /// asked for: after IPOPT accepts a step, its new iterate.
    pub(crate) last_point: Option<std::sync::Arc<std::sync::Mutex<Vec<f64>>>>,
    /// A tracking objective replacing (19), for the receding-horizon problem
    /// of [`crate::horizon`]; `None` for a plan.
    pub(crate) tracking: Option<crate::horizon::Tracking>,
}

impl Transcription {
    /// Build the NLP of a validated spec, with `x0` as initial point and all
    /// its distance rows.
    pub fn new(spec: &Spec, model: &Model, x0: Vec<f64>) -> Transcription {
        Transcription::new_stoppable(spec, model, x0, DistanceRows::new(spec), &|| false)
            .expect("never asked to stop")
    }

    /// [`Transcription::new`] with the distance rows given (all of the
    /// spec's or some, [`DistanceRows::near`]), asking `stop` between its
    /// steps (a long horizon takes seconds to set up); `None` when it said to stop.
    pub(crate) fn new_stoppable(
        spec: &Spec,
        model: &Model,
        x0: Vec<f64>,
        distance: DistanceRows,
        stop: &dyn Fn() -> bool,
    ) -> Option<Transcription> {
        let n = spec.n_steps;
        let layout = spec.layout();
        let dynamics = dynamics_of(spec, model);
        let mut x0 = x0;
        if let Some((lo, hi)) = spec.time_scale {
            // A guess for the states alone starts at the nominal timing.
            if x0.len() == layout.n_vars() {
                let scales = dynamics.time_scale_indices().len();
                x0.extend(std::iter::repeat_n(1.0_f64.clamp(lo, hi), scales));
            }
        }
        if stop() {
            return None;
        }
        let row_scale = row_scales(spec.model, model, n);
        let (x_l, x_u) = variable_bounds(spec);
        if stop() {
            return None;
        }

        // Merge the objective's diagonal τ entries into the dynamics Hessian pattern.
        let (dr, dc) = dynamics.hessian_structure();
        let (mut hess_rows, mut hess_cols) = (dr.to_vec(), dc.to_vec());
        let mut at: HashMap<(usize, usize), usize> = HashMap::with_capacity(dr.len());
        for (i, (&r, &c)) in dr.iter().zip(dc).enumerate() {
            // Millions of entries at the longest horizons: ask now and then.
            if i % (1 << 18) == 0 && stop() {
                return None;
            }
            at.insert((r, c), i);
        }
        if stop() {
            return None;
        }
        let mut entry = |r: usize, c: usize| {
            *at.entry((r, c)).or_insert_with(|| {
                hess_rows.push(r);
                hess_cols.push(c);
                hess_rows.len() - 1
            })
        };
        let mut tau_diag = Vec::with_capacity(n * NU);
        let mut tau_scale = Vec::new();
        for k in 0..n {
            for j in 0..NU {
                let c = layout.control(k, j);
                tau_diag.push(entry(c, c));
                if let Some(s) = dynamics.scale_of_step(k) {
                    tau_scale.push(entry(s, c)); // ∂²/∂s∂τ of the effort
                }
            }
        }
        let mut distance_hess = Vec::new();
        for (r, a, b, coefficient) in distance.hessian_terms() {
            distance_hess.push((entry(a, b), r, coefficient));
        }
        let m = dynamics.n_constraints();
        let (jr, jc) = dynamics.jacobian_structure();
        let (mut jac_rows, mut jac_cols) = (jr.to_vec(), jc.to_vec());
        let (cr, cc) = distance.jacobian_structure(m);
        jac_rows.extend(cr);
        jac_cols.extend(cc);
        let dyn_nnz = dr.len();
        Some(Transcription {
            n_steps: n,
            h: spec.h,
            objective: spec.objective,
            model: spec.model,
            layout,
            dynamics,
            distance,
            holds: Vec::new(),
            jac_rows,
            jac_cols,
            distance_hess,
            row_scale,
            x_l,
            x_u,
            x0,
            warm: None,
            hess_rows,
            hess_cols,
            tau_diag,
            tau_scale,
            scaled_lambda: vec![0.0; m],
            dyn_hess_len: dyn_nnz,
            failure: None,
            last_point: None,
            tracking: None,
        })
    }

    /// Moves the initial point inside the variable bounds.
    pub(crate) fn clamp_start(&mut self) {
        for i in 0..self.x0.len() {
            self.x0[i] = self.x0[i].clamp(self.x_l[i], self.x_u[i]);
        }
    }

    /// Number of variables.
    pub fn n_vars(&self) -> usize {
        self.dynamics.n_vars()
    }

    /// The index of the time scale `s` in `z` (free final time only; `None`
    /// as well with one scale per segment, [`Transcription::time_scale_indices`]).
    pub fn time_scale_index(&self) -> Option<usize> {
        self.dynamics.time_scale_index()
    }

    /// The indices of every time scale in `z`, in order (one per segment
    /// with per-segment timing; empty with a fixed final time).
    pub fn time_scale_indices(&self) -> std::ops::Range<usize> {
        self.dynamics.time_scale_indices()
    }

    /// The index in `z` of the time scale step `k`'s length depends on, if any.
    pub fn scale_of_step(&self, k: usize) -> Option<usize> {
        self.dynamics.scale_of_step(k)
    }

    /// The time scale at `z` (1 when the final time is fixed).
    pub fn time_scale(&self, z: &[f64]) -> f64 {
        self.time_scale_index().map_or(1.0, |i| z[i])
    }

    /// The length of every step at `z`: `h`, or `s·h` with a free final time.
    pub fn step_length(&self, z: &[f64]) -> f64 {
        self.dynamics.step_length(z)
    }

    /// Variable `i` in words: `vφ1 of node 7`, or `the time scale`.
    pub fn variable_name(&self, i: usize) -> String {
        let scales = self.time_scale_indices();
        if scales.contains(&i) {
            return if scales.len() == 1 {
                "the time scale".into()
            } else {
                format!("the time scale of segment {}", i - scales.start)
            };
        }
        let v = self.layout.variable(i);
        format!("{} of node {}", v.name(), v.node())
    }

    /// `Σ_k f_k`: the horizon's length in nominal steps (N for equal steps).
    fn total_steps(&self) -> f64 {
        (0..self.n_steps)
            .map(|k| self.dynamics.step_factor(k))
            .sum()
    }

    /// Number of constraints: the dynamics rows, the distance rows, the hold rows.
    pub fn n_constraints(&self) -> usize {
        self.n_dynamics_rows() + self.distance.n_rows() + self.holds.len()
    }

    /// Hold each torque over groups of `steps` consecutive steps among the
    /// first `over` steps (a control period of `steps` model steps, the
    /// receding horizon's): one linear row `τ_k − τ_{k−1} = 0` per torque
    /// and step that does not start a group, after all other rows, in the
    /// order of the steps.
    pub(crate) fn hold_torques(&mut self, steps: usize, over: usize) {
        let first = self.n_constraints();
        for k in (1..over.min(self.n_steps)).filter(|k| k % steps != 0) {
            for j in 0..NU {
                let r = first + self.holds.len();
                let (a, b) = (self.layout.control(k, j), self.layout.control(k - 1, j));
                self.holds.push((a, b));
                self.jac_rows.extend([r, r]);
                self.jac_cols.extend([a, b]);
            }
        }
    }

    /// Number of hold rows (the last constraints).
    pub fn n_hold_rows(&self) -> usize {
        self.holds.len()
    }

    /// The model step that hold row `i` (counted among the hold rows) holds
    /// the torque of.
    pub(crate) fn hold_step(&self, i: usize) -> usize {
        self.layout.variable(self.holds[i].0).node()
    }

    /// Number of dynamics rows (the first constraints).
    pub fn n_dynamics_rows(&self) -> usize {
        self.dynamics.n_constraints()
    }

    /// What constraint row `r` is, in words: `step 3 row x update` or
    /// `clearance from obstacles[1] at node 7`.
    pub fn row_label(&self, r: usize) -> String {
        let m = self.n_dynamics_rows();
        let holds = m + self.distance.n_rows();
        if r < m {
            let (k, i) = self.layout.row_step(r);
            format!("step {k} row {}", row_name(self.model, i))
        } else if r >= holds {
            let (a, _) = self.holds[r - holds];
            let v = self.layout.variable(a);
            format!(
                "{} of step {} held from step {}",
                v.name(),
                v.node(),
                v.node() - 1
            )
        } else {
            let row = self.distance.row(r - m);
            match row.kind {
                crate::distance::RowKind::Obstacle(j) => {
                    format!("clearance from obstacles[{j}] at {}", row.point.describe())
                }
                crate::distance::RowKind::Tolerance(i) => {
                    format!(
                        "position tolerance of waypoint {i} at {}",
                        row.point.describe()
                    )
                }
            }
        }
    }

    /// Give step k the length `factors[k]` times the nominal step (a grid
    /// of unequal steps; empty: equal steps), in the dynamics and the
    /// objective (19). The patterns do not change.
    pub(crate) fn set_step_factors(&mut self, factors: &[f64]) -> Result<(), wip_model::StepError> {
        self.dynamics.set_step_factors(factors)
    }

    /// `Σ_k f_k |τ_k|²` (`f_k` step k's length factor).
    fn torque_squares(&self, z: &[f64]) -> f64 {
        let mut s = 0.0;
        for k in 0..self.n_steps {
            let f = self.dynamics.step_factor(k);
            for j in 0..NU {
                let t = z[self.layout.control(k, j)];
                // With equal steps (f = 1) the sum of (19) as it always was.
                s += f * (t * t);
            }
        }
        s
    }

    /// The objective: `effort · Σ (s h)/2 |τ_k|² + time · s N h`; the
    /// paper's (19), `Σ h/2 |τ_k|²`, by default.
    pub fn objective_value(&self, z: &[f64]) -> f64 {
        if let Some(t) = &self.tracking {
            return t.value(z);
        }
        let w = self.objective;
        if self.per_segment() {
            // Σ_k (effort/2 |τ_k|² + time) h s_j(k).
            return (0..self.n_steps)
                .map(|k| {
                    let t2 = self.torque_square(z, k);
                    self.segment_step(z, k) * (w.effort * 0.5 * t2 + w.time)
                })
                .sum();
        }
        let mut f = w.effort * (0.5 * self.step_length(z) * self.torque_squares(z));
        if w.time != 0.0 {
            f += w.time * self.total_steps() * self.step_length(z);
        }
        f
    }

    /// Whether each segment has its own time scale.
    fn per_segment(&self) -> bool {
        matches!(self.dynamics, crate::segmented::Dynamics::Segments(_))
    }

    /// With a time scale per segment: step k's length `h s_j` at `z`.
    fn segment_step(&self, z: &[f64], k: usize) -> f64 {
        self.dynamics
            .scale_of_step(k)
            .map_or(self.h, |s| self.h * z[s])
    }

    /// `|τ_k|²`.
    fn torque_square(&self, z: &[f64], k: usize) -> f64 {
        (0..NU).map(|j| z[self.layout.control(k, j)].powi(2)).sum()
    }

    /// The time scales' lengths at `z`: step k lasts `lengths[k]` (s).
    pub fn step_lengths(&self, z: &[f64]) -> Vec<f64> {
        if self.per_segment() {
            (0..self.n_steps).map(|k| self.segment_step(z, k)).collect()
        } else {
            let h = self.step_length(z);
            (0..self.n_steps)
                .map(|k| h * self.dynamics.step_factor(k))
                .collect()
        }
    }

    /// The objective's gradient at `z` into `grad` (every entry written).
    pub fn objective_gradient(&self, z: &[f64], grad: &mut [f64]) {
        grad.fill(0.0);
        if let Some(t) = &self.tracking {
            t.gradient(z, grad);
            return;
        }
        let (w, h) = (self.objective, self.step_length(z));
        if self.per_segment() {
            for k in 0..self.n_steps {
                let hk = self.segment_step(z, k);
                for j in 0..NU {
                    let i = self.layout.control(k, j);
                    grad[i] = w.effort * hk * z[i];
                }
                let s = self.dynamics.scale_of_step(k).expect("a scale per segment");
                grad[s] += self.h * (w.effort * 0.5 * self.torque_square(z, k) + w.time);
            }
            return;
        }
        for k in 0..self.n_steps {
            let hk = h * self.dynamics.step_factor(k);
            for j in 0..NU {
                let i = self.layout.control(k, j);
                grad[i] = w.effort * hk * z[i];
            }
        }
        if let Some(s) = self.time_scale_index() {
            grad[s] = w.effort * 0.5 * self.h * self.torque_squares(z)
                + w.time * self.total_steps() * self.h;
        }
    }

    /// The constraint values at `z`: the scaled dynamics residuals, the
    /// distance rows' squared distances, the hold rows' torque differences.
    pub fn residuals(&self, z: &[f64], out: &mut [f64]) -> Result<(), wip_model::StepError> {
        let (dynamics, rest) = out.split_at_mut(self.n_dynamics_rows());
        let (distance, holds) = rest.split_at_mut(self.distance.n_rows());
        self.dynamics.residuals(z, dynamics)?;
        for (o, s) in dynamics.iter_mut().zip(&self.row_scale) {
            *o *= s;
        }
        self.distance.values(z, distance);
        for (o, &(a, b)) in holds.iter_mut().zip(&self.holds) {
            *o = z[a] - z[b];
        }
        Ok(())
    }

    /// Unscaled dynamics residuals at `z` (model units), for reports.
    pub fn raw_residuals(&self, z: &[f64]) -> Result<Vec<f64>, wip_model::StepError> {
        let mut out = vec![0.0; self.n_dynamics_rows()];
        self.dynamics.residuals(z, &mut out)?;
        Ok(out)
    }

    /// Evaluate the dynamics with another robot from now on (the receding
    /// horizon's estimated plant). The patterns stay; so do the rows' scales,
    /// those of the robot it was built with, so that multipliers kept from
    /// an earlier solve still fit the rows.
    pub fn set_model(&mut self, model: &Model) {
        self.dynamics.set_model(model);
    }

    /// The scale applied to each dynamics row.
    pub fn row_scale(&self) -> &[f64] {
        &self.row_scale
    }

    /// The merged Hessian pattern (lower triangle).
    pub fn hessian_pattern(&self) -> (&[usize], &[usize]) {
        (&self.hess_rows, &self.hess_cols)
    }

    /// The constraint Jacobian pattern (dynamics rows, distance rows, hold rows).
    pub fn jacobian_pattern(&self) -> (&[usize], &[usize]) {
        (&self.jac_rows, &self.jac_cols)
    }

    /// Jacobian values (the dynamics rows scaled).
    pub fn jacobian(&self, z: &[f64], vals: &mut [f64]) -> Result<(), wip_model::StepError> {
        let dyn_nnz = self.dynamics.jacobian_structure().0.len();
        let (dynamics, rest) = vals.split_at_mut(dyn_nnz);
        let (distance, holds) = rest.split_at_mut(rest.len() - 2 * self.holds.len());
        self.dynamics.jacobian_values(z, dynamics)?;
        for (v, &r) in dynamics.iter_mut().zip(&self.jac_rows) {
            *v *= self.row_scale[r];
        }
        self.distance.jacobian_values(z, distance);
        for pair in holds.chunks_exact_mut(2) {
            pair.copy_from_slice(&[1.0, -1.0]);
        }
        Ok(())
    }

    /// Hessian of `obj_factor·f + Σ λ_i c_i` (scaled constraints), merged pattern.
    pub fn hessian(
        &mut self,
        z: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), wip_model::StepError> {
        let m = self.n_dynamics_rows();
        for ((s, l), r) in self
            .scaled_lambda
            .iter_mut()
            .zip(&lambda[..m])
            .zip(&self.row_scale)
        {
            *s = l * r;
        }
        let (dynamics, objective_only) = vals.split_at_mut(self.dyn_hess_len);
        self.dynamics
            .hessian_values(z, &self.scaled_lambda, dynamics)?;
        objective_only.fill(0.0);
        match &self.tracking {
            Some(t) => t.add_hessian(obj_factor, vals),
            None => {
                let effort = obj_factor * self.objective.effort;
                let h = self.step_length(z);
                if self.per_segment() {
                    for (k, &i) in self.tau_diag.iter().enumerate() {
                        vals[i] += effort * self.segment_step(z, k / NU);
                    }
                } else {
                    for (k, &i) in self.tau_diag.iter().enumerate() {
                        vals[i] += effort * h * self.dynamics.step_factor(k / NU);
                    }
                }
                // ∂²/∂s∂τ_i of effort · s h/2 |τ|²; the time term is linear in s.
                for (k, &i) in self.tau_scale.iter().enumerate() {
                    let c = self.layout.control(k / NU, k % NU);
                    vals[i] += effort * self.h * self.dynamics.step_factor(k / NU) * z[c];
                }
            }
        }
        for &(i, r, coefficient) in &self.distance_hess {
            vals[i] += lambda[m + r] * coefficient;
        }
        Ok(())
    }

    /// The merged Hessian position of the diagonal entry of each variable in
    /// `vars`, appending the entries the pattern lacks (they come after all
    /// others, in the objective-only part of the values).
    pub(crate) fn diagonal_positions(&mut self, vars: &[usize]) -> Vec<usize> {
        let mut at: HashMap<usize, usize> = HashMap::new();
        for (i, (&r, &c)) in self.hess_rows.iter().zip(&self.hess_cols).enumerate() {
            if r == c {
                at.entry(r).or_insert(i);
            }
        }
        vars.iter()
            .map(|&v| {
                *at.entry(v).or_insert_with(|| {
                    self.hess_rows.push(v);
                    self.hess_cols.push(v);
                    self.hess_rows.len() - 1
                })
            })
            .collect()
    }

    fn fail(&mut self, function: &'static str, e: &wip_model::StepError) {
        if self.failure.is_none() {
            self.failure = Some(EvalFailure {
                function,
                message: e.to_string(),
            });
        }
    }
}

/// The dynamics rows of a spec: one evaluator, with a time scale when the
/// final time is free, or one per segment with `"per-segment"` timing.
fn dynamics_of(spec: &Spec, model: &Model) -> crate::segmented::Dynamics {
    use crate::segmented::{Dynamics, SegmentedDynamics};
    let (n, h, f) = (spec.n_steps, spec.h, spec.model);
    match spec.time_scale {
        Some(_) if spec.time_segments.len() > 1 => {
            Dynamics::Segments(SegmentedDynamics::new(model, f, h, n, &spec.time_segments))
        }
        Some(_) => Dynamics::One(Box::new(BatchDynamics::with_time_scale(
            model.clone(),
            f,
            h,
            n,
        ))),
        None => Dynamics::One(Box::new(BatchDynamics::new(model.clone(), f, h, n))),
    }
}

/// Row scales: 1 for the kinematic rows and the explicit model, `1/Ω` and `1/γ(0)`
/// for the implicit momentum rows (the diagonal of M at upright).
pub(crate) fn row_scales(kind: Formulation, model: &Model, n: usize) -> Vec<f64> {
    let mut per_step = [1.0; 9];
    if kind == Formulation::Implicit {
        let m = model.mass_matrix(0.0);
        for j in 0..3 {
            per_step[6 + j] = 1.0 / m[(j, j)];
        }
    }
    (0..n).flat_map(|_| per_step).collect()
}

/// The tilt, rate and torque bounds at every node, nothing pinned.
pub(crate) fn hard_bounds(l: &Layout, b: &crate::spec::Bounds) -> (Vec<f64>, Vec<f64>) {
    let n = l.n_steps();
    let mut lo = vec![-INF; l.n_vars()];
    let mut hi = vec![INF; l.n_vars()];
    for k in 0..=n {
        lo[l.state(k, ALPHA)] = -b.alpha_max;
        hi[l.state(k, ALPHA)] = b.alpha_max;
        for j in [VALPHA, VPHI1, VPHI2] {
            lo[l.state(k, j)] = -b.v_max;
            hi[l.state(k, j)] = b.v_max;
        }
        if k < n {
            for j in 0..NU {
                lo[l.control(k, j)] = -b.tau_max;
                hi[l.control(k, j)] = b.tau_max;
            }
        }
    }
    (lo, hi)
}

/// Bounds of every variable: rate, tilt and torque bounds everywhere, the start
/// fixed, the waypoints' poses fixed, the goal's pose, tilt and rates fixed.
fn variable_bounds(spec: &Spec) -> (Vec<f64>, Vec<f64>) {
    let n = spec.n_steps;
    let l = spec.layout();
    let (mut lo, mut hi) = hard_bounds(&l, &spec.bounds);
    let mut bound = |i: usize, l: f64, h: f64| {
        lo[i] = l;
        hi[i] = h;
    };
    for (j, &v) in spec.start_state.iter().enumerate() {
        bound(l.state(0, j), v, v);
    }
    for p in &spec.poses[1..] {
        // A position tolerance is a distance row (crate::distance).
        if p.tolerance.and_then(|t| t.position).is_none() {
            bound(l.state(p.node, X), p.x, p.x);
            bound(l.state(p.node, Y), p.y, p.y);
        }
        match (p.theta, p.tolerance.and_then(|t| t.heading)) {
            (Some(th), None) => bound(l.state(p.node, THETA), th, th),
            (Some(th), Some(d)) => bound(l.state(p.node, THETA), th - d, th + d),
            (None, _) => {}
        }
    }
    // The goal: upright, its tilt rate zero, its wheel rates those of its
    // `v`/`omega` (at rest by default); its wheel angles stay free (MODEL.md).
    // Waypoints with `v`/`omega` pin their wheel rates likewise.
    for j in [ALPHA, VALPHA] {
        bound(l.state(n, j), 0.0, 0.0);
    }
    for &(node, [r1, r2]) in &spec.pinned_rates {
        bound(l.state(node, VPHI1), r1, r1);
        bound(l.state(node, VPHI2), r2, r2);
    }
    if let Some((min, max)) = spec.time_scale {
        for _ in &spec.time_segments {
            lo.push(min);
            hi.push(max);
        }
    }
    (lo, hi)
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl ipopt::BasicProblem for Transcription {
    fn num_variables(&self) -> usize {
        self.n_vars()
    }
    fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
        x_l.copy_from_slice(&self.x_l);
        x_u.copy_from_slice(&self.x_u);
        true
    }
    fn initial_point(&self, x: &mut [f64]) -> bool {
        x.copy_from_slice(&self.x0);
        true
    }
    fn objective(&mut self, x: &[f64], _new_x: bool, obj: &mut f64) -> bool {
        if let Some(Ok(mut p)) = self.last_point.as_ref().map(|p| p.lock()) {
            p.clear();
            p.extend_from_slice(x);
        }
        *obj = self.objective_value(x);
        obj.is_finite()
    }
    fn objective_grad(&mut self, x: &[f64], _new_x: bool, grad: &mut [f64]) -> bool {
        self.objective_gradient(x, grad);
        grad.iter().all(|g| g.is_finite())
    }
    fn initial_bound_multipliers(&self, z_l: &mut [f64], z_u: &mut [f64]) -> bool {
        match &self.warm {
            Some((l, u, _)) => {
                z_l.copy_from_slice(l);
                z_u.copy_from_slice(u);
                true
            }
            None => false,
        }
    }
}

impl ipopt::ConstrainedProblem for Transcription {
    fn num_constraints(&self) -> usize {
        self.n_constraints()
    }
    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        self.jac_rows.len()
    }
    fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
        let m = self.n_dynamics_rows();
        g_l[..m].fill(0.0);
        g_u[..m].fill(0.0);
        for (r, row) in self.distance.rows().iter().enumerate() {
            (g_l[m + r], g_u[m + r]) = row.scaled_bounds();
        }
        let holds = m + self.distance.n_rows();
        g_l[holds..].fill(0.0);
        g_u[holds..].fill(0.0);
        true
    }
    fn constraint(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        match self.residuals(x, g) {
            Ok(()) => all_finite(g),
            Err(e) => {
                self.fail("constraints", &e);
                false
            }
        }
    }
    fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        for (dst, &src) in rows.iter_mut().zip(&self.jac_rows) {
            *dst = src as i32;
        }
        for (dst, &src) in cols.iter_mut().zip(&self.jac_cols) {
            *dst = src as i32;
        }
        true
    }
    fn constraint_jacobian_values(&mut self, x: &[f64], _new_x: bool, vals: &mut [f64]) -> bool {
        match self.jacobian(x, vals) {
            Ok(()) => true,
            Err(e) => {
                self.fail("constraint Jacobian", &e);
                false
            }
        }
    }
    fn num_hessian_non_zeros(&self) -> usize {
        self.hess_rows.len()
    }
    fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
        for (dst, &src) in rows.iter_mut().zip(&self.hess_rows) {
            *dst = src as i32;
        }
        for (dst, &src) in cols.iter_mut().zip(&self.hess_cols) {
            *dst = src as i32;
        }
        true
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        _new_x: bool,
        obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> bool {
        match self.hessian(x, obj_factor, lambda, vals) {
            Ok(()) => true,
            Err(e) => {
                self.fail("Hessian", &e);
                false
            }
        }
    }
    fn initial_constraint_multipliers(&self, lambda: &mut [f64]) -> bool {
        match &self.warm {
            Some((_, _, l)) => {
                lambda.copy_from_slice(l);
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn the_set_up_asks_to_stop_between_its_steps_and_stops_when_told() {
        let spec = Spec::from_json_str(
            r#"{"h": 0.05, "start": {"x": 0, "y": 0, "theta": 0},
                "goal": {"t": 4, "x": 1, "y": 0, "theta": 0}}"#,
            std::path::Path::new("."),
        )
        .unwrap();
        let model = Model::new(spec.params).unwrap();
        let x0 = vec![0.0; spec.layout().n_vars()];
        let build = |stop: &dyn Fn() -> bool| {
            Transcription::new_stoppable(&spec, &model, x0.clone(), DistanceRows::new(&spec), stop)
        };
        let asked = Cell::new(0);
        let nlp = build(&|| {
            asked.set(asked.get() + 1);
            false
        });
        assert!(nlp.is_some());
        let steps = asked.get();
        assert!(steps >= 3, "asked {steps} times");
        for stop_at in 1..=steps {
            let asked = Cell::new(0);
            let nlp = build(&|| {
                asked.set(asked.get() + 1);
                asked.get() >= stop_at
            });
            assert!(nlp.is_none(), "told to stop at question {stop_at}");
            assert_eq!(asked.get(), stop_at, "no question after the stop");
        }
    }
}
