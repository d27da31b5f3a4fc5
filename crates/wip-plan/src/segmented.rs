//! The dynamics rows with one time scale per segment between pinned poses
//! (`"timing": {"free": "per-segment"}`): segment j's steps last `s_j · h`.
//!
//! Each segment is a [`BatchDynamics::with_time_scale`] of its own steps,
//! whose exact derivatives along its scale the model crate provides; here
//! they are laid side by side. A segment's variables are a contiguous slice
//! of the NLP's (node a's state to node b's, as the layout keeps nodes in
//! order) followed by its scale, so each evaluation copies that slice and
//! the scale into a buffer, and its rows, Jacobian and Hessian entries map
//! back by offsets. The Hessian entries of the node two segments share are
//! summed.

use std::collections::HashMap;
use wip_model::batch::{BatchDynamics, Formulation};
use wip_model::layout::Layout;
use wip_model::state::NX;
use wip_model::{Model, StepError};

/// One segment: its first step and its dynamics.
#[derive(Debug, Clone)]
struct Part {
    first: usize,
    dynamics: BatchDynamics,
}

/// The dynamics of every segment, each with its time scale.
#[derive(Debug, Clone)]
pub(crate) struct SegmentedDynamics {
    parts: Vec<Part>,
    n: usize,
    h: f64,
    /// The index of the first segment's scale (after the final state).
    scale0: usize,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    /// Each part's Hessian entries' positions in the merged pattern.
    hess_at: Vec<Vec<usize>>,
}

impl SegmentedDynamics {
    /// The dynamics of `segments` (step ranges covering `0..n` in order).
    pub fn new(
        model: &Model,
        formulation: Formulation,
        h: f64,
        n: usize,
        segments: &[std::ops::Range<usize>],
    ) -> SegmentedDynamics {
        let scale0 = Layout::new(n).n_vars();
        let parts: Vec<Part> = segments
            .iter()
            .map(|r| Part {
                first: r.start,
                dynamics: BatchDynamics::with_time_scale(model.clone(), formulation, h, r.len()),
            })
            .collect();
        let mut d = SegmentedDynamics {
            parts,
            n,
            h,
            scale0,
            jac_rows: Vec::new(),
            jac_cols: Vec::new(),
            hess_rows: Vec::new(),
            hess_cols: Vec::new(),
            hess_at: Vec::new(),
        };
        let mut at: HashMap<(usize, usize), usize> = HashMap::new();
        for j in 0..d.parts.len() {
            let (rows, cols) = d.parts[j].dynamics.jacobian_structure();
            let (rows, cols) = (rows.to_vec(), cols.to_vec());
            for (&r, &c) in rows.iter().zip(&cols) {
                d.jac_rows.push(d.global_row(j, r));
                d.jac_cols.push(d.global_var(j, c));
            }
            let (rows, cols) = d.parts[j].dynamics.hessian_structure();
            let (rows, cols) = (rows.to_vec(), cols.to_vec());
            let mut positions = Vec::with_capacity(rows.len());
            for (&r, &c) in rows.iter().zip(&cols) {
                let key = (d.global_var(j, r), d.global_var(j, c));
                let p = *at.entry(key).or_insert_with(|| {
                    d.hess_rows.push(key.0);
                    d.hess_cols.push(key.1);
                    d.hess_rows.len() - 1
                });
                positions.push(p);
            }
            d.hess_at.push(positions);
        }
        d
    }

    /// Segment j's local variable `i` in the NLP's numbering.
    fn global_var(&self, j: usize, i: usize) -> usize {
        let part = &self.parts[j];
        let local = part.dynamics.layout().n_vars();
        if i < local {
            Layout::new(self.n).state(part.first, 0) + i
        } else {
            self.scale0 + j
        }
    }

    /// Segment j's local row `r` in the NLP's numbering.
    fn global_row(&self, j: usize, r: usize) -> usize {
        NX * self.parts[j].first + r
    }

    /// Segment j's variables: its slice of `z`, then its scale.
    fn local_z(&self, j: usize, z: &[f64]) -> Vec<f64> {
        let part = &self.parts[j];
        let start = Layout::new(self.n).state(part.first, 0);
        let len = part.dynamics.layout().n_vars();
        let mut local = Vec::with_capacity(len + 1);
        local.extend_from_slice(&z[start..start + len]);
        local.push(z[self.scale0 + j]);
        local
    }

    /// Number of variables: the states and controls, then one scale per segment.
    pub fn n_vars(&self) -> usize {
        self.scale0 + self.parts.len()
    }

    /// The index of segment j's scale.
    pub fn scale_index(&self, j: usize) -> usize {
        self.scale0 + j
    }

    /// Number of segments.
    pub fn n_segments(&self) -> usize {
        self.parts.len()
    }

    /// The segment of step k.
    pub fn segment_of(&self, k: usize) -> usize {
        self.parts.partition_point(|p| p.first <= k) - 1
    }

    /// The nominal step (each of segment j's steps lasts `s_j` times it).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of dynamics rows, `9N`.
    pub fn n_constraints(&self) -> usize {
        NX * self.n
    }

    /// The Jacobian's pattern: each segment's entries in turn.
    pub fn jacobian_structure(&self) -> (&[usize], &[usize]) {
        (&self.jac_rows, &self.jac_cols)
    }

    /// The merged Hessian pattern (lower triangle).
    pub fn hessian_structure(&self) -> (&[usize], &[usize]) {
        (&self.hess_rows, &self.hess_cols)
    }

    /// Evaluate with another robot.
    pub fn set_model(&mut self, model: &Model) {
        for p in &mut self.parts {
            p.dynamics.set_model(model.clone());
        }
    }

    /// The residuals at `z`.
    pub fn residuals(&self, z: &[f64], out: &mut [f64]) -> Result<(), StepError> {
        for (j, p) in self.parts.iter().enumerate() {
            let rows = NX * p.dynamics.n_steps();
            let at = NX * p.first;
            p.dynamics
                .residuals(&self.local_z(j, z), &mut out[at..at + rows])
                .map_err(|e| e.at_step_offset(p.first))?;
        }
        Ok(())
    }

    /// The Jacobian's values at `z`, in the order of the pattern.
    pub fn jacobian_values(&self, z: &[f64], vals: &mut [f64]) -> Result<(), StepError> {
        let mut at = 0;
        for (j, p) in self.parts.iter().enumerate() {
            let len = p.dynamics.jacobian_structure().0.len();
            p.dynamics
                .jacobian_values(&self.local_z(j, z), &mut vals[at..at + len])
                .map_err(|e| e.at_step_offset(p.first))?;
            at += len;
        }
        Ok(())
    }

    /// The Hessian of `Σ λ_i c_i` at `z`, merged.
    pub fn hessian_values(
        &self,
        z: &[f64],
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), StepError> {
        vals.fill(0.0);
        let mut local = Vec::new();
        for (j, p) in self.parts.iter().enumerate() {
            let rows = NX * p.dynamics.n_steps();
            let at = NX * p.first;
            local.clear();
            local.resize(p.dynamics.hessian_structure().0.len(), 0.0);
            p.dynamics
                .hessian_values(&self.local_z(j, z), &lambda[at..at + rows], &mut local)
                .map_err(|e| e.at_step_offset(p.first))?;
            for (&pos, v) in self.hess_at[j].iter().zip(&local) {
                vals[pos] += v;
            }
        }
        Ok(())
    }
}

/// A step error of a segment, renumbered to the horizon's steps.
trait AtStepOffset {
    fn at_step_offset(self, first: usize) -> StepError;
}

impl AtStepOffset for StepError {
    fn at_step_offset(self, first: usize) -> StepError {
        match self.step() {
            Some(k) => self.at_step(k + first),
            None => self,
        }
    }
}

/// The dynamics rows of a transcription: one evaluator (with at most one
/// time scale, and step factors for a receding horizon's grid), or one per
/// segment with its own time scale.
#[derive(Debug, Clone)]
pub(crate) enum Dynamics {
    /// Every step with the nominal step, or all scaled by one time scale.
    One(Box<BatchDynamics>),
    /// Each segment's steps scaled by its own time scale.
    Segments(SegmentedDynamics),
}

impl Dynamics {
    /// Number of variables.
    pub fn n_vars(&self) -> usize {
        match self {
            Dynamics::One(d) => d.n_vars(),
            Dynamics::Segments(d) => d.n_vars(),
        }
    }

    /// Number of rows, `9N`.
    pub fn n_constraints(&self) -> usize {
        match self {
            Dynamics::One(d) => d.n_constraints(),
            Dynamics::Segments(d) => d.n_constraints(),
        }
    }

    /// The index of the one time scale (`None` without, or with one per segment).
    pub fn time_scale_index(&self) -> Option<usize> {
        match self {
            Dynamics::One(d) => d.time_scale_index(),
            Dynamics::Segments(_) => None,
        }
    }

    /// The indices of every time scale, in order (empty without).
    pub fn time_scale_indices(&self) -> std::ops::Range<usize> {
        match self {
            Dynamics::One(d) => match d.time_scale_index() {
                Some(i) => i..i + 1,
                None => 0..0,
            },
            Dynamics::Segments(d) => d.scale_index(0)..d.scale_index(0) + d.n_segments(),
        }
    }

    /// The time scale step k's length depends on, if any.
    pub fn scale_of_step(&self, k: usize) -> Option<usize> {
        match self {
            Dynamics::One(d) => d.time_scale_index(),
            Dynamics::Segments(d) => Some(d.scale_index(d.segment_of(k))),
        }
    }

    /// Step k's length factor (a receding horizon's grid; 1 otherwise).
    pub fn step_factor(&self, k: usize) -> f64 {
        match self {
            Dynamics::One(d) => d.step_factor(k),
            Dynamics::Segments(_) => 1.0,
        }
    }

    /// The nominal step at `z`: `h`, or `s·h` with one time scale (per
    /// segment: `h`, each segment's steps last `s_j` times it).
    pub fn step_length(&self, z: &[f64]) -> f64 {
        match self {
            Dynamics::One(d) => d.step_length(z),
            Dynamics::Segments(d) => d.h(),
        }
    }

    /// Step factors for a grid of unequal steps (one evaluator only).
    pub fn set_step_factors(&mut self, factors: &[f64]) -> Result<(), StepError> {
        match self {
            Dynamics::One(d) => d.set_step_factors(factors),
            Dynamics::Segments(_) if factors.is_empty() => Ok(()),
            Dynamics::Segments(_) => Err(StepError::Length {
                what: "step factors (the segments' steps follow their time scales)",
                expected: 0,
                got: factors.len(),
            }),
        }
    }

    /// Evaluate with another robot.
    pub fn set_model(&mut self, model: &Model) {
        match self {
            Dynamics::One(d) => d.set_model(model.clone()),
            Dynamics::Segments(d) => d.set_model(model),
        }
    }

    /// The Jacobian's pattern.
    pub fn jacobian_structure(&self) -> (&[usize], &[usize]) {
        match self {
            Dynamics::One(d) => d.jacobian_structure(),
            Dynamics::Segments(d) => d.jacobian_structure(),
        }
    }

    /// The Hessian's pattern.
    pub fn hessian_structure(&self) -> (&[usize], &[usize]) {
        match self {
            Dynamics::One(d) => d.hessian_structure(),
            Dynamics::Segments(d) => d.hessian_structure(),
        }
    }

    /// The residuals at `z`.
    pub fn residuals(&self, z: &[f64], out: &mut [f64]) -> Result<(), StepError> {
        match self {
            Dynamics::One(d) => d.residuals(z, out),
            Dynamics::Segments(d) => d.residuals(z, out),
        }
    }

    /// The Jacobian's values at `z`.
    pub fn jacobian_values(&self, z: &[f64], vals: &mut [f64]) -> Result<(), StepError> {
        match self {
            Dynamics::One(d) => d.jacobian_values(z, vals),
            Dynamics::Segments(d) => d.jacobian_values(z, vals),
        }
    }

    /// The Hessian of `Σ λ_i c_i` at `z`.
    pub fn hessian_values(
        &self,
        z: &[f64],
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), StepError> {
        match self {
            Dynamics::One(d) => d.hessian_values(z, lambda, vals),
            Dynamics::Segments(d) => d.hessian_values(z, lambda, vals),
        }
    }
}
