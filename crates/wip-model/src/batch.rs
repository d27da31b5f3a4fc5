//! Batch evaluation of the dynamics constraints of an N-step trajectory, for
//! the planner's NLP (19)–(20): residuals, their Jacobian and the Hessian of
//! `Σ λ_i c_i(z)`, each in a sparsity pattern fixed at construction.
//!
//! Variable layout `z`: that of [`Layout`] (node `k` holds
//! `[state(9), control(2)]`, the final node a state only; constraint rows
//! `9k..9k+9` belong to step `k`):
//!
//! - [`Formulation::Explicit`]: `X_{k+1} − F(X_k, u_k)` with `F` the explicit
//!   step (13), (14), (16)–(18);
//! - [`Formulation::Implicit`]: the implicit rows of
//!   [`Model::implicit_residual`](crate::Model::implicit_residual): group (13),
//!   shape (14) and momentum (15) residuals.
//!
//! Derivatives are exact, through the model's one set of generic formulas:
//! forward-mode jets for the group and momentum blocks, reverse sweeps for the
//! explicit velocity Jacobian, and forward over reverse (jets through the
//! hand-written adjoints) for the Hessians; unit tests compare every route
//! with num-dual's dual numbers, integration tests with finite differences.
//! Each block is differentiated only with respect to the variables it depends
//! on, and only those entries are in the patterns:
//! `v'` of the explicit step depends on `α, vα, vφ1, vφ2, τ1, τ2`; the group
//! update on `θ, vφ1, vφ2` (plus unit slopes in `x, y, θ`); the momentum
//! `M(α) v` on `α, vα, vφ1, vφ2`. The Hessian is block diagonal by node:
//! every nonlinear term of a step involves one node only; the momentum blocks
//! leave out their structural zeros (`M(α) v` is linear in v, `C` has no `vα²`).
//!
//! Steps may have unequal lengths ([`BatchDynamics::set_step_factors`]: step
//! k lasts `f_k` nominal steps, for a receding horizon fine where it starts
//! and coarse after); the patterns do not depend on them.
//!
//! At N = 160 one [`BatchDynamics::residuals_and_jacobian_values`] of the
//! explicit model costs about 19 µs and one [`BatchDynamics::hessian_values`]
//! about 32 µs on the project's 2-core machine (`cargo bench -p wip-model`).

use crate::error::StepError;
use crate::kernels::{
    group_direction, group_rates, momentum, momentum_gradient, momentum_next, velocity_gradient,
    velocity_jacobian, Consts,
};
use crate::layout::Layout;
use crate::model::{explicit_next, implicit_rows};
use crate::scalar::{Jet, Jet2};
use crate::state::*;
use crate::Model;
use nalgebra::Const;
use num_dual::{Derivative, Dual2_64, Dual64, HyperDualVec64};
use std::collections::HashMap;

/// Which discretisation the dynamics constraints use: the model of a spec
/// and of a plan (`"explicit"`, `"implicit"`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// `X_{k+1} − F(X_k, u_k)`: the explicit step (16)–(18).
    #[default]
    Explicit,
    /// The implicit residuals (13)–(15), linear in the next momentum's torque term.
    Implicit,
}

crate::named_choice!(Formulation, "model", Explicit => "explicit", Implicit => "implicit");

/// Local column of the next node's state component `j` within a step's 20 columns.
const fn next(j: usize) -> usize {
    Layout::new(1).state(1, j)
}

/// Group block variables (node-local indices), ascending.
const GROUP_VARS: [usize; 3] = [THETA, VPHI1, VPHI2];
/// Explicit velocity block variables, ascending.
const VEL_VARS: [usize; 6] = [ALPHA, VALPHA, VPHI1, VPHI2, NX, NX + 1];
/// Momentum block variables, ascending.
const MOM_VARS: [usize; 4] = [ALPHA, VALPHA, VPHI1, VPHI2];
/// Which pairs of a block's Hessian are structurally non-zero.
#[derive(Clone, Copy)]
enum Keep {
    /// All pairs.
    All,
    /// `M(α) v` is linear in v: only pairs involving α.
    WithAlpha,
    /// `M(α') v' − h C(α', v')`: C has no `vα'²` term, so all but `(vα', vα')`.
    NotVAlphaSquared,
}

/// Lower-triangle pairs `(a, b)`, `a ≥ b`, of a block's variables that `keep` retains.
fn block_pairs(vars: &[usize], keep: Keep) -> impl Iterator<Item = (usize, usize)> + '_ {
    vars.iter()
        .enumerate()
        .flat_map(move |(a, &i)| vars[..=a].iter().map(move |&j| (i, j)))
        .filter(move |&(i, j)| match keep {
            Keep::All => true,
            Keep::WithAlpha => i == ALPHA || j == ALPHA,
            Keep::NotVAlphaSquared => (i, j) != (VALPHA, VALPHA),
        })
}

/// The Jacobian entries `(row, local column)` of one step, in the order the
/// value routines write them. Local columns 0..11 are node k, 11..20 node k+1.
/// With the motors' `reaction` on the body (rolling kinematics) the implicit
/// tilt row depends on both torques too.
fn step_template(f: Formulation, reaction: bool) -> Vec<(usize, usize)> {
    let mut t = vec![
        (0, next(X)),
        (0, X),
        (0, THETA),
        (0, VPHI1),
        (0, VPHI2),
        (1, next(Y)),
        (1, Y),
        (1, THETA),
        (1, VPHI1),
        (1, VPHI2),
        (2, next(THETA)),
        (2, THETA),
        (2, VPHI1),
        (2, VPHI2),
        (3, next(ALPHA)),
        (3, ALPHA),
        (3, VALPHA),
        (4, next(PHI1)),
        (4, PHI1),
        (4, VPHI1),
        (5, next(PHI2)),
        (5, PHI2),
        (5, VPHI2),
    ];
    match f {
        Formulation::Explicit => {
            for j in 0..3 {
                t.push((6 + j, next(VALPHA + j)));
                t.extend(VEL_VARS.iter().map(|&c| (6 + j, c)));
            }
        }
        Formulation::Implicit => {
            for j in 0..3 {
                t.extend(MOM_VARS.iter().map(|&c| (6 + j, next(c))));
                t.extend(MOM_VARS.iter().map(|&c| (6 + j, c)));
                if j > 0 {
                    t.push((6 + j, NX + j - 1)); // −h τ_j
                } else if reaction {
                    t.extend([(6, NX), (6, NX + 1)]); // +h (τ1 + τ2)
                }
            }
        }
    }
    t
}

/// Where each pair `(a ≥ b)` of a block's variables lands in a node's Hessian
/// segment (`usize::MAX` for a pair left out of the pattern).
fn pair_map<const M: usize, const P: usize>(
    vars: &[usize; M],
    pos: &HashMap<(usize, usize), usize>,
) -> [usize; P] {
    let mut out = [usize::MAX; P];
    let mut n = 0;
    for a in 0..M {
        for b in 0..=a {
            out[n] = pos.get(&(vars[a], vars[b])).copied().unwrap_or(usize::MAX);
            n += 1;
        }
    }
    debug_assert_eq!(n, P);
    out
}

/// Hessian positions of one node's blocks (offsets relative to the node's segment).
#[derive(Debug, Clone)]
struct NodeHessian {
    /// Segment start in the values array.
    offset: usize,
    /// Number of entries in the segment.
    len: usize,
    /// Group block (θ, vφ1, vφ2) pair positions, if node k < N.
    group: Option<[usize; 6]>,
    /// Explicit velocity block pair positions, if explicit and k < N.
    vel: Option<[usize; 21]>,
    /// Momentum block pair positions, if implicit (`usize::MAX` where the node's
    /// pattern has no such pair: that block's entry is structurally zero there).
    mom: Option<[usize; 10]>,
}

/// One kind of node's Hessian pattern: its local `(variable, variable)`
/// pairs, sorted, and where each block's pairs sit among them.
struct NodePattern {
    pairs: Vec<(usize, usize)>,
    group: Option<[usize; 6]>,
    vel: Option<[usize; 21]>,
    mom: Option<[usize; 10]>,
}

impl NodePattern {
    /// The pattern of a node that starts a step (`has_step`) and/or ends
    /// one (`ends_step`).
    fn new(formulation: Formulation, has_step: bool, ends_step: bool) -> NodePattern {
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        if has_step {
            pairs.extend(block_pairs(&GROUP_VARS, Keep::All));
        }
        match formulation {
            Formulation::Explicit if has_step => pairs.extend(block_pairs(&VEL_VARS, Keep::All)),
            Formulation::Explicit => {}
            Formulation::Implicit => {
                if has_step {
                    pairs.extend(block_pairs(&MOM_VARS, Keep::WithAlpha)); // M(α_k) v_k of step k
                }
                if ends_step {
                    // step k−1's next momentum
                    pairs.extend(block_pairs(&MOM_VARS, Keep::NotVAlphaSquared));
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let pos: HashMap<(usize, usize), usize> =
            pairs.iter().enumerate().map(|(n, &p)| (p, n)).collect();
        NodePattern {
            group: has_step.then(|| pair_map(&GROUP_VARS, &pos)),
            vel: (has_step && formulation == Formulation::Explicit)
                .then(|| pair_map(&VEL_VARS, &pos)),
            mom: (formulation == Formulation::Implicit).then(|| pair_map(&MOM_VARS, &pos)),
            pairs,
        }
    }
}

/// All dynamics constraints of an N-step trajectory with exact sparse derivatives.
///
/// See the [module documentation](self) for the variable and row layout.
#[derive(Debug, Clone)]
pub struct BatchDynamics {
    model: Model,
    formulation: Formulation,
    h: f64,
    n: usize,
    /// Whether `z` ends with a time scale `s` (step length `s·h`).
    scaled: bool,
    template: Vec<(usize, usize)>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    nodes: Vec<NodeHessian>,
    /// With a time scale: per step, the positions of `(s, z_j)` for the
    /// step's [`scale_vars`] in the Hessian values (the last segment).
    scale_cross: Vec<[usize; SCALE_VARS_MAX]>,
    /// With a time scale: the position of `(s, s)`.
    scale_diag: usize,
    /// Each step's length as a multiple of the nominal step (empty: all 1),
    /// for a grid of unequal steps ([`BatchDynamics::set_step_factors`]).
    step_factors: Vec<f64>,
}

/// Most variables of one step whose derivative depends on the step length.
const SCALE_VARS_MAX: usize = 10;

/// The step-local columns (0..11 node k, 11..20 node k+1) whose second
/// derivative with the step length `h` can be non-zero: the variables `h`
/// multiplies. Explicit: the group update (θ, vφ), the shape update (vα, vφ)
/// and the velocity update (α, vα, vφ, τ). Implicit: the group and shape
/// updates, the torque term `h τ`, and the next momentum's `h C(α', v')`.
fn scale_vars(f: Formulation) -> &'static [usize] {
    const EXPLICIT: [usize; 7] = [THETA, ALPHA, VALPHA, VPHI1, VPHI2, NX, NX + 1];
    const IMPLICIT: [usize; 10] = [
        THETA,
        VALPHA,
        VPHI1,
        VPHI2,
        NX,
        NX + 1,
        next(ALPHA),
        next(VALPHA),
        next(VPHI1),
        next(VPHI2),
    ];
    match f {
        Formulation::Explicit => &EXPLICIT,
        Formulation::Implicit => &IMPLICIT,
    }
}

/// The 9 residual rows of one step at step length `h`, any scalar types.
#[inline(always)]
fn step_rows<T, H>(
    c: &Consts,
    f: Formulation,
    h: H,
    x: &[T; NX],
    u: &[T; NU],
    xn: &[T; NX],
) -> Result<[T; NX], StepError>
where
    T: crate::scalar::Real + std::ops::Mul<H, Output = T>,
    H: crate::scalar::Real,
{
    Ok(match f {
        Formulation::Explicit => {
            let next = explicit_next(c, h, x, u)?;
            std::array::from_fn(|i| xn[i] - next[i])
        }
        Formulation::Implicit => implicit_rows(c, h, x, u, xn),
    })
}

impl BatchDynamics {
    /// [`BatchDynamics::new`] with one more variable after the final state:
    /// a time scale `s`, so that every step has length `s·h` (free final
    /// time). The patterns gain the column of `s` (every row depends on the
    /// step length) and the Hessian entries `(s, z_j)` and `(s, s)`.
    pub fn with_time_scale(model: Model, formulation: Formulation, h: f64, n_steps: usize) -> Self {
        let mut b = BatchDynamics::new(model, formulation, h, n_steps);
        b.scaled = true;
        let layout = Layout::new(n_steps);
        let s = layout.n_vars();
        // Jacobian: each step's 9 entries in column s follow its template entries.
        let per = b.template.len();
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for k in 0..n_steps {
            rows.extend_from_slice(&b.jac_rows[per * k..per * (k + 1)]);
            cols.extend_from_slice(&b.jac_cols[per * k..per * (k + 1)]);
            rows.extend((0..NX).map(|r| layout.row(k, r)));
            cols.extend([s; NX]);
        }
        (b.jac_rows, b.jac_cols) = (rows, cols);
        // Hessian: row s, after every node segment, columns ascending, (s, s) last.
        let vars = scale_vars(formulation);
        let mut columns: Vec<usize> = (0..n_steps)
            .flat_map(|k| vars.iter().map(move |&c| layout.state(k, c)))
            .collect();
        columns.sort_unstable();
        columns.dedup();
        let offset = b.hess_rows.len();
        let at: HashMap<usize, usize> = columns
            .iter()
            .enumerate()
            .map(|(i, &c)| (c, offset + i))
            .collect();
        b.hess_rows
            .extend(std::iter::repeat_n(s, columns.len() + 1));
        b.hess_cols.extend(&columns);
        b.hess_cols.push(s);
        b.scale_diag = b.hess_rows.len() - 1;
        b.scale_cross = (0..n_steps)
            .map(|k| {
                let mut p = [usize::MAX; SCALE_VARS_MAX];
                for (p, &c) in p.iter_mut().zip(vars) {
                    *p = at[&layout.state(k, c)];
                }
                p
            })
            .collect();
        b
    }

    /// Set up the evaluation of `n_steps` steps of size `h`; computes both sparsity patterns once.
    ///
    /// An invalid `h` (not positive and finite) is reported by every evaluation.
    pub fn new(model: Model, formulation: Formulation, h: f64, n_steps: usize) -> Self {
        let template = step_template(formulation, model.c.reaction);
        let layout = Layout::new(n_steps);
        let mut jac_rows = Vec::with_capacity(template.len() * n_steps);
        let mut jac_cols = Vec::with_capacity(template.len() * n_steps);
        for k in 0..n_steps {
            for &(r, c) in &template {
                jac_rows.push(layout.row(k, r));
                jac_cols.push(layout.state(k, c));
            }
        }
        let (mut hess_rows, mut hess_cols, mut nodes) = (Vec::new(), Vec::new(), Vec::new());
        // A node's Hessian pattern depends only on whether it starts a step
        // and whether it ends one: three kinds (first, inner, last), each
        // built once, not once per node (at N = 160 that was 1.7 % of a
        // paper-task solve's instructions, in hashing).
        let mut kinds: Vec<((bool, bool), NodePattern)> = Vec::with_capacity(3);
        for k in 0..=n_steps {
            let kind = (k < n_steps, k > 0);
            let at = match kinds.iter().position(|(key, _)| *key == kind) {
                Some(at) => at,
                None => {
                    kinds.push((kind, NodePattern::new(formulation, kind.0, kind.1)));
                    kinds.len() - 1
                }
            };
            let pattern = &kinds[at].1;
            let offset = hess_rows.len();
            for &(i, j) in &pattern.pairs {
                hess_rows.push(layout.state(k, i));
                hess_cols.push(layout.state(k, j));
            }
            nodes.push(NodeHessian {
                offset,
                len: pattern.pairs.len(),
                group: pattern.group,
                vel: pattern.vel,
                mom: pattern.mom,
            });
        }
        BatchDynamics {
            model,
            formulation,
            h,
            n: n_steps,
            template,
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
            nodes,
            scaled: false,
            scale_cross: Vec::new(),
            scale_diag: usize::MAX,
            step_factors: Vec::new(),
        }
    }

    /// Give step k the length `factors[k]` times the nominal one (`h`, or
    /// `s·h` with a time scale), from the next evaluation on: a grid of
    /// unequal steps, fine where a receding horizon starts and coarse
    /// after. The patterns do not change; an empty slice restores equal
    /// steps. A factor that is not positive and finite is reported by every
    /// evaluation (its step named), a wrong length here.
    pub fn set_step_factors(&mut self, factors: &[f64]) -> Result<(), StepError> {
        if !factors.is_empty() && factors.len() != self.n {
            return Err(StepError::Length {
                what: "step factors",
                expected: self.n,
                got: factors.len(),
            });
        }
        self.step_factors.clear();
        self.step_factors.extend_from_slice(factors);
        Ok(())
    }

    /// Step k's length as a multiple of the nominal step (1 unless
    /// [`BatchDynamics::set_step_factors`] said otherwise).
    #[inline(always)]
    pub fn step_factor(&self, k: usize) -> f64 {
        self.step_factors.get(k).copied().unwrap_or(1.0)
    }

    /// The model the constraints are built on.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Evaluate with another robot from now on. The patterns depend on the
    /// formulation, the horizon and the kinematics only, so they stay valid
    /// (an estimator updating the robot between receding-horizon solves). The
    /// kinematics stays this batch's: a model of other kinematics is
    /// evaluated with this batch's (its physical parameters taken).
    pub fn set_model(&mut self, model: Model) {
        let mut params = *model.params();
        params.kinematics = self.model.kinematics();
        self.model = if params == *model.params() {
            model
        } else {
            // Validated already: only the kinematics changed.
            Model::new(params).unwrap_or(model)
        };
    }

    /// The formulation of the constraints.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// Step size h (s): with a time scale, the nominal step (each step lasts `s·h`).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The index of the time scale `s` in `z`, when there is one.
    pub fn time_scale_index(&self) -> Option<usize> {
        self.scaled.then(|| self.layout().n_vars())
    }

    /// The nominal step length at `z`: `h`, or `s·h` with a time scale
    /// (step k lasts [`BatchDynamics::step_factor`] times it).
    pub fn step_length(&self, z: &[f64]) -> f64 {
        match self.time_scale_index() {
            Some(i) => self.h * z[i],
            None => self.h,
        }
    }

    /// Number of steps N.
    pub fn n_steps(&self) -> usize {
        self.n
    }

    /// The layout of `z`.
    pub fn layout(&self) -> Layout {
        Layout::new(self.n)
    }

    /// Number of NLP variables, `11N + 9` (plus one with a time scale).
    pub fn n_vars(&self) -> usize {
        self.layout().n_vars() + usize::from(self.scaled)
    }

    /// Number of dynamics constraint rows, `9N`.
    pub fn n_constraints(&self) -> usize {
        self.layout().n_rows()
    }

    fn check(
        &self,
        z: &[f64],
        other: Option<(&'static str, usize, usize)>,
    ) -> Result<(), StepError> {
        if z.len() != self.n_vars() {
            return Err(StepError::Length {
                what: "z",
                expected: self.n_vars(),
                got: z.len(),
            });
        }
        if let Some((what, expected, got)) = other {
            if expected != got {
                return Err(StepError::Length {
                    what,
                    expected,
                    got,
                });
            }
        }
        // One vectorisable pass (v·0 is NaN exactly for non-finite v); the
        // culprit is located only when there is one.
        if z.iter().fold(0.0, |a, &v| a + v * 0.0) != 0.0 {
            let i = z.iter().position(|v| !v.is_finite()).unwrap_or(0);
            if Some(i) == self.time_scale_index() {
                return Err(StepError::NonFinite {
                    step: None,
                    quantity: format!("z[{i}] (time scale)"),
                    value: z[i],
                });
            }
            let var = self.layout().variable(i);
            let (k, name) = (var.node(), var.name());
            return Err(StepError::NonFinite {
                step: Some(k.min(self.n.saturating_sub(1))),
                quantity: format!("z[{i}] (node {k} {name})"),
                value: z[i],
            });
        }
        let h = self.step_length(z);
        if !(h > 0.0 && h.is_finite()) {
            return Err(StepError::InvalidStepSize { step: None, h });
        }
        for (k, f) in self.step_factors.iter().enumerate() {
            let hk = h * f;
            if !(hk > 0.0 && hk.is_finite()) {
                return Err(StepError::InvalidStepSize {
                    step: Some(k),
                    h: hk,
                });
            }
        }
        Ok(())
    }

    /// The node-k state and control, and node k+1's state.
    #[inline(always)]
    fn step_vars(z: &[f64], k: usize) -> (&[f64; NX], &[f64; NU], &[f64; NX]) {
        // The layout's offsets do not depend on N.
        let l = Layout::new(k + 1);
        (l.state_of(z, k), l.control_of(z, k), l.state_of(z, k + 1))
    }

    /// All `9N` dynamics residuals at `z` into `out`.
    pub fn residuals(&self, z: &[f64], out: &mut [f64]) -> Result<(), StepError> {
        self.check(z, Some(("out", self.n_constraints(), out.len())))?;
        let (c, h0) = (&self.model.c, self.step_length(z));
        for (k, row) in out.chunks_exact_mut(NX).enumerate() {
            let (x, u, xn) = Self::step_vars(z, k);
            let h = h0 * self.step_factor(k);
            let r = step_rows(c, self.formulation, h, x, u, xn).map_err(|e| e.at_step(k))?;
            row.copy_from_slice(&r);
        }
        Ok(())
    }

    /// Jacobian sparsity pattern `(rows, cols)`, fixed for the lifetime of `self`.
    ///
    /// Entries of step k are contiguous and in the same order for every step.
    pub fn jacobian_structure(&self) -> (&[usize], &[usize]) {
        (&self.jac_rows, &self.jac_cols)
    }

    /// Jacobian values at `z`, in the order of [`BatchDynamics::jacobian_structure`].
    pub fn jacobian_values(&self, z: &[f64], vals: &mut [f64]) -> Result<(), StepError> {
        self.check(z, Some(("vals", self.jac_rows.len(), vals.len())))?;
        self.jacobian_pass(z, vals, None)
    }

    /// Residuals and Jacobian values in one pass (one set of trigonometric
    /// evaluations): what an NLP needs at a new point, about the cost of
    /// [`BatchDynamics::jacobian_values`] alone.
    pub fn residuals_and_jacobian_values(
        &self,
        z: &[f64],
        out: &mut [f64],
        vals: &mut [f64],
    ) -> Result<(), StepError> {
        self.check(z, Some(("vals", self.jac_rows.len(), vals.len())))?;
        if out.len() != self.n_constraints() {
            return Err(StepError::Length {
                what: "out",
                expected: self.n_constraints(),
                got: out.len(),
            });
        }
        self.jacobian_pass(z, vals, Some(out))
    }

    /// Jacobian values, and the residuals too when `out` is given (checked sizes).
    fn jacobian_pass(
        &self,
        z: &[f64],
        vals: &mut [f64],
        mut out: Option<&mut [f64]>,
    ) -> Result<(), StepError> {
        let (c, h0) = (&self.model.c, self.step_length(z));
        let per = self.template.len();
        let chunk = per + if self.scaled { NX } else { 0 };
        for (k, v) in vals.chunks_exact_mut(chunk).enumerate() {
            let (x, u, xn) = Self::step_vars(z, k);
            let h = h0 * self.step_factor(k);
            let (mut n, g) = group_jacobian(c, h, x, v);
            let mut r = [0.0; NX];
            match self.formulation {
                Formulation::Explicit => {
                    let p = [x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2], u[0], u[1]];
                    let (vel, jac) = velocity_jacobian(c, h, &p).map_err(|e| e.at_step(k))?;
                    for g in &jac {
                        v[n] = 1.0;
                        for i in 0..6 {
                            v[n + 1 + i] = -g[i];
                        }
                        n += 7;
                    }
                    for j in 0..3 {
                        r[VALPHA + j] = xn[VALPHA + j] - vel[j];
                    }
                }
                Formulation::Implicit => {
                    let q1 = Jet::vars([xn[ALPHA], xn[VALPHA], xn[VPHI1], xn[VPHI2]]);
                    let q0 = Jet::vars([x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2]]);
                    let m1 = momentum_next(c, h, &q1);
                    let m0 = momentum(c, &q0);
                    for j in 0..3 {
                        let (g1, g0) = (m1[j].d, m0[j].d);
                        for i in 0..4 {
                            v[n + i] = g1[i];
                            v[n + 4 + i] = -g0[i];
                        }
                        n += 8;
                        if j > 0 {
                            v[n] = -h;
                            n += 1;
                        } else if c.reaction {
                            v[n..n + 2].fill(h);
                            n += 2;
                        }
                    }
                    r[VALPHA] = m1[0].re - m0[0].re;
                    if c.reaction {
                        r[VALPHA] += (u[0] + u[1]) * h;
                    }
                    r[VPHI1] = m1[1].re - m0[1].re - u[0] * h;
                    r[VPHI2] = m1[2].re - m0[2].re - u[1] * h;
                }
            }
            debug_assert_eq!(n, per);
            if self.scaled {
                // ∂r/∂s = h ∂r/∂h at h = s·h_nominal: one pass in dual numbers along h.
                let (xd, ud, xnd) = (
                    x.map(Dual64::from),
                    u.map(Dual64::from),
                    xn.map(Dual64::from),
                );
                let hd = Dual64::new(h, 1.0);
                let rd =
                    step_rows(c, self.formulation, hd, &xd, &ud, &xnd).map_err(|e| e.at_step(k))?;
                let dh_ds = self.h * self.step_factor(k);
                for (dst, r) in v[per..].iter_mut().zip(&rd) {
                    *dst = r.eps * dh_ds;
                }
            }
            if let Some(out) = out.as_deref_mut() {
                r[X] = xn[X] - x[X] - g[0];
                r[Y] = xn[Y] - x[Y] - g[1];
                r[THETA] = xn[THETA] - x[THETA] - g[2];
                for j in 0..3 {
                    r[ALPHA + j] = xn[ALPHA + j] - x[ALPHA + j] - x[VALPHA + j] * h;
                }
                out[NX * k..NX * k + NX].copy_from_slice(&r);
            }
        }
        Ok(())
    }

    /// Hessian sparsity pattern `(rows, cols)` of `Σ λ_i c_i(z)`: lower triangle
    /// (`row ≥ col`), no duplicates, fixed for the lifetime of `self`.
    pub fn hessian_structure(&self) -> (&[usize], &[usize]) {
        (&self.hess_rows, &self.hess_cols)
    }

    /// Values of the Hessian of `Σ_i λ_i c_i(z)` at `z`, in the order of
    /// [`BatchDynamics::hessian_structure`]. Contributions of the two steps
    /// that share a node (implicit model) are summed.
    pub fn hessian_values(
        &self,
        z: &[f64],
        lambda: &[f64],
        vals: &mut [f64],
    ) -> Result<(), StepError> {
        self.check(z, Some(("vals", self.hess_rows.len(), vals.len())))?;
        if lambda.len() != self.n_constraints() {
            return Err(StepError::Length {
                what: "lambda",
                expected: self.n_constraints(),
                got: lambda.len(),
            });
        }
        if lambda.iter().fold(0.0, |a, &v| a + v * 0.0) != 0.0 {
            let i = lambda.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(StepError::NonFinite {
                step: Some(i / NX),
                quantity: format!(
                    "lambda[{i}] (multiplier of row {} of step {})",
                    i % NX,
                    i / NX
                ),
                value: lambda[i],
            });
        }
        let (c, h0) = (&self.model.c, self.step_length(z));
        vals.fill(0.0);
        for k in 0..self.n {
            let (x, u, xn) = Self::step_vars(z, k);
            let h = h0 * self.step_factor(k);
            let l: &[f64; NX] = lambda[NX * k..NX * k + NX].try_into().unwrap();
            let node = &self.nodes[k];
            let seg = &mut vals[node.offset..node.offset + node.len];
            // Rows are X' − (group update): −Σ λ_i ∇² g_i.
            add_packed(
                seg,
                node.group.as_ref().unwrap(),
                &group_hessian(c, h, x, [-l[0], -l[1]]),
            );
            match self.formulation {
                Formulation::Explicit => {
                    // Forward over reverse: the Jacobian of the gradient.
                    let p = Jet::vars([x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2], u[0], u[1]]);
                    let g = velocity_gradient(c, h, &p, [-l[6], -l[7], -l[8]])
                        .map_err(|e| e.at_step(k))?;
                    add_packed(seg, node.vel.as_ref().unwrap(), &pack::<6, 21>(&g));
                }
                Formulation::Implicit => {
                    // Forward over reverse; h = 0 gives M(α) v without C.
                    let q0 = Jet::vars([x[ALPHA], x[VALPHA], x[VPHI1], x[VPHI2]]);
                    let g0 = momentum_gradient(c, 0.0, &q0, [-l[6], -l[7], -l[8]]);
                    add_packed(seg, node.mom.as_ref().unwrap(), &pack(&g0));
                    let q1 = Jet::vars([xn[ALPHA], xn[VALPHA], xn[VPHI1], xn[VPHI2]]);
                    let g1 = momentum_gradient(c, h, &q1, [l[6], l[7], l[8]]);
                    let nn = &self.nodes[k + 1];
                    let seg1 = &mut vals[nn.offset..nn.offset + nn.len];
                    add_packed(seg1, nn.mom.as_ref().unwrap(), &pack(&g1));
                }
            }
            if self.scaled {
                self.add_scale_hessian(k, h, z, l, vals)?;
            }
        }
        Ok(())
    }

    /// Add step k's entries `(s, z_j)` and `(s, s)` of `Σ λ_i ∇² c_i` (time scale `s`).
    ///
    /// Forward over forward: a hyper-dual number along `h` (ε1) and the
    /// step's [`scale_vars`] (ε2) gives `∂²(λᵀr)/∂h∂z_j`; a second-order dual
    /// along `h` alone gives `∂²(λᵀr)/∂h²`. The chain rule through `h = s·h0`
    /// multiplies them by `h0` and `h0²`.
    fn add_scale_hessian(
        &self,
        k: usize,
        h: f64,
        z: &[f64],
        l: &[f64; NX],
        vals: &mut [f64],
    ) -> Result<(), StepError> {
        type Cross = HyperDualVec64<Const<1>, Const<SCALE_VARS_MAX>>;
        let c = &self.model.c;
        let (x, u, xn) = Self::step_vars(z, k);
        let vars = scale_vars(self.formulation);
        let mut local: [Cross; 2 * NX + NU] = std::array::from_fn(|i| {
            let v = if i < NX {
                x[i]
            } else if i < NX + NU {
                u[i - NX]
            } else {
                xn[i - NX - NU]
            };
            Cross::from_re(v)
        });
        for (j, &col) in vars.iter().enumerate() {
            local[col].eps2 =
                Derivative::some(nalgebra::SMatrix::<f64, 1, SCALE_VARS_MAX>::from_fn(
                    |_, i| f64::from(u8::from(i == j)),
                ));
        }
        let mut hd = Cross::from_re(h);
        hd.eps1 = Derivative::some(nalgebra::SMatrix::<f64, 1, 1>::new(1.0));
        let split = |a: &[Cross]| -> [Cross; NX] { std::array::from_fn(|i| a[i]) };
        let (xd, ud, xnd) = (
            split(&local[..NX]),
            [local[NX], local[NX + 1]],
            split(&local[NX + NU..]),
        );
        let r = step_rows(c, self.formulation, hd, &xd, &ud, &xnd).map_err(|e| e.at_step(k))?;
        let weighted = r
            .iter()
            .zip(l)
            .fold(Cross::from_re(0.0), |a, (r, &w)| a + *r * w);
        let cross = weighted
            .eps1eps2
            .unwrap_generic(Const::<1>, Const::<SCALE_VARS_MAX>);
        // The chain rule through step k's length `s · f_k · h0`.
        let dh_ds = self.h * self.step_factor(k);
        for (j, &pos) in self.scale_cross[k][..vars.len()].iter().enumerate() {
            vals[pos] += dh_ds * cross[(0, j)];
        }
        let (xd, ud, xnd) = (
            x.map(Dual2_64::from),
            u.map(Dual2_64::from),
            xn.map(Dual2_64::from),
        );
        let hd = Dual2_64::new(h, 1.0, 0.0);
        let r = step_rows(c, self.formulation, hd, &xd, &ud, &xnd).map_err(|e| e.at_step(k))?;
        let hh: f64 = r.iter().zip(l).map(|(r, &w)| r.v2 * w).sum();
        vals[self.scale_diag] += dh_ds * dh_ds * hh;
        Ok(())
    }
}

/// Packed Hessian, over `(θ, vφ1, vφ2)`, of `w0 (x' − x) + w1 (y' − y)` of the group update.
///
/// With `F(θ, w) = w0 f + w1 g` (`(f, g)` = [`group_direction`]) the weighted
/// increment is `u F`; its Hessian over `(θ, u, w)` is
/// `[[u F_θθ, F_θ, u F_θw], [F_θ, 0, F_w], [u F_θw, F_w, u F_ww]]`, mapped to
/// `(θ, vφ1, vφ2)` by `u = a (vφ1 + vφ2)`, `w = b (vφ1 − vφ2)`.
#[inline(always)]
fn group_hessian(c: &Consts, h: f64, x: &[f64; NX], wt: [f64; 2]) -> [f64; 6] {
    let (a, b) = group_rates(c, h);
    let u = (x[VPHI1] + x[VPHI2]) * a;
    let w = (x[VPHI1] - x[VPHI2]) * b;
    let d = Jet2::<2, 3>::vars([x[THETA], w]);
    let [f, g] = group_direction(d[0], d[1]);
    let ff = f * wt[0] + g * wt[1];
    let (fθ, fw, fθθ, fθw, fww) = (ff.d[0], ff.d[1], ff.h[0], ff.h[1], ff.h[2]);
    [
        u * fθθ,                             // (θ, θ)
        a * fθ + b * u * fθw,                // (vφ1, θ)
        2.0 * a * b * fw + b * b * u * fww,  // (vφ1, vφ1)
        a * fθ - b * u * fθw,                // (vφ2, θ)
        -b * b * u * fww,                    // (vφ2, vφ1)
        -2.0 * a * b * fw + b * b * u * fww, // (vφ2, vφ2)
    ]
}

/// The packed lower triangle (`(a, b)`, `a ≥ b`, row by row) of the Hessian
/// held in a forward-over-reverse gradient.
#[inline(always)]
fn pack<const N: usize, const P: usize>(g: &[Jet<N>; N]) -> [f64; P] {
    let mut packed = [0.0; P];
    let mut n = 0;
    for (a, ga) in g.iter().enumerate() {
        for b in 0..=a {
            packed[n] = ga.d[b];
            n += 1;
        }
    }
    packed
}

/// Add a packed lower-triangle block Hessian into a node segment at `map`'s
/// positions (`usize::MAX`: structurally zero there, skipped).
#[inline(always)]
fn add_packed<const P: usize>(seg: &mut [f64], map: &[usize; P], packed: &[f64; P]) {
    for (m, v) in map.iter().zip(packed) {
        if let Some(s) = seg.get_mut(*m) {
            *s += v;
        }
    }
}

/// Write the 23 group and shape entries of a step (rows 0–5) into `v`;
/// returns the count and the group increments `(x' − x, y' − y, θ' − θ)`.
#[inline(always)]
fn group_jacobian(c: &Consts, h: f64, x: &[f64; NX], v: &mut [f64]) -> (usize, [f64; 3]) {
    // Increments u·(f, g) with (f, g) = group_direction(θ, w): differentiate
    // (f, g) in (θ, w) only and apply the chain rule through u and w (linear in vφ).
    let (a, b) = group_rates(c, h);
    let u = (x[VPHI1] + x[VPHI2]) * a;
    let w = (x[VPHI1] - x[VPHI2]) * b;
    let d = Jet::vars([x[THETA], w]);
    let [f, g] = group_direction(d[0], d[1]);
    let partials = |f: &Jet<2>| {
        [
            u * f.d[0],
            a * f.re + u * b * f.d[1],
            a * f.re - u * b * f.d[1],
        ]
    };
    let (gx, gy, gθ) = (partials(&f), partials(&g), [0.0, b, -b]);
    let block = [
        1.0,
        -1.0,
        -gx[0],
        -gx[1],
        -gx[2], // x'
        1.0,
        -1.0,
        -gy[0],
        -gy[1],
        -gy[2], // y'
        1.0,
        -1.0 - gθ[0],
        -gθ[1],
        -gθ[2], // θ' (gθ[0] = 0: w does not depend on θ)
        1.0,
        -1.0,
        -h, // α'
        1.0,
        -1.0,
        -h, // φ1'
        1.0,
        -1.0,
        -h, // φ2'
    ];
    v[..23].copy_from_slice(&block);
    (23, [u * f.re, u * g.re, w])
}
