//! A flat NLP (one vector of variables, one of rows, sparse derivatives:
//! what IPOPT takes) seen as a stage-wise OCP, through a map that says which
//! stage each variable and each dynamics row belongs to.
//!
//! - A variable with equal bounds is *pinned*: in stage 0's state it is the
//!   initial state `x_0`; elsewhere it becomes an equality row of its stage
//!   (`w_i − value = 0`), since the recursion eliminates equality rows but
//!   takes no fixed variables.
//! - A *parameter* (a scalar used by the rows of a range of stages, such as
//!   a free final time's scale) becomes a control of the range's first stage
//!   and a state copy in the later stages of the range, joined by rows
//!   `copy⁺ − copy = 0`. The copies stay equal at every iterate, so the
//!   parameter's curvature can be booked once, on the control.
//! - Every other row is an equality (equal bounds) or an inequality row of
//!   the stage of its first variable; it may reach into the next stage's
//!   state, not further.
//! - The dynamics rows of stage `k` are given as `r_k(w_k, x_{k+1}) = 0`
//!   (implicit form; an explicit model's rows `x⁺ − f(w)` have `∂r/∂x⁺ = I`).
//!
//! The objective is booked on stage 0 (only its sum matters).

mod scatter;

use crate::problem::{DynamicsForm, EvalError, Ocp, OcpShape, StageEval, StageHessian, StageShape};
use crate::Iterate;
use nalgebra::DVector;
use scatter::Scatter;

/// A flat NLP: IPOPT's view of a problem. Every method writes every entry
/// of its output; an `Err` is a point where the functions cannot be evaluated.
pub trait FlatNlp {
    /// Variables.
    fn n_vars(&self) -> usize;
    /// Rows.
    fn n_rows(&self) -> usize;
    /// Variable bounds (`±∞` or beyond `±1e19` for none).
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Row bounds.
    fn row_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// The Jacobian's pattern `(rows, cols)`.
    fn jacobian_pattern(&self) -> (Vec<usize>, Vec<usize>);
    /// The Hessian's pattern `(rows, cols)`, lower triangle.
    fn hessian_pattern(&self) -> (Vec<usize>, Vec<usize>);
    /// The objective.
    fn objective(&mut self, z: &[f64]) -> Result<f64, String>;
    /// Its gradient.
    fn gradient(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String>;
    /// The rows' values.
    fn rows(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String>;
    /// The Jacobian's values, in the pattern's order.
    fn jacobian(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String>;
    /// The Hessian of `σ f + λᵀ c`, in the pattern's order.
    fn hessian(
        &mut self,
        z: &[f64],
        sigma: f64,
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), String>;
}

/// Where a flat variable belongs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarRole {
    /// `w_k[index]` of stage `stage` (controls first, then the state).
    Stage {
        /// The stage.
        stage: usize,
        /// Its place in the stage's `(u, x)`.
        index: usize,
    },
    /// A parameter used by the rows of stages `first..=last`.
    Parameter {
        /// The first stage that uses it.
        first: usize,
        /// The last stage that uses it.
        last: usize,
    },
}

/// The stage map of a flat NLP.
#[derive(Debug, Clone)]
pub struct StageMap {
    /// Each stage's controls and state, without parameter copies.
    pub stages: Vec<(usize, usize)>,
    /// Each flat variable's role.
    pub vars: Vec<VarRole>,
    /// Each flat row: `Some((stage, i))` for the `i`-th dynamics row of a stage.
    pub dynamics_rows: Vec<Option<(usize, usize)>>,
}

/// Where a derivative entry goes.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Target {
    Skip,
    DynW { stage: usize, r: usize, c: usize },
    DynNext { stage: usize, r: usize, c: usize },
    Eq { stage: usize, r: usize, c: usize },
    IneqW { stage: usize, r: usize, c: usize },
    IneqNext { stage: usize, r: usize, c: usize },
    Ww { stage: usize, i: usize, j: usize },
    Wx { stage: usize, i: usize, j: usize },
}

/// A flat row's place.
#[derive(Debug, Clone, Copy)]
enum RowPlace {
    Dynamics { stage: usize, i: usize },
    Equality { stage: usize, i: usize, value: f64 },
    Inequality { stage: usize, i: usize },
}

/// A parameter's places.
#[derive(Debug, Clone, Copy)]
struct Param {
    var: usize,
    first: usize,
    last: usize,
    /// Its index among stage `first`'s controls.
    control: usize,
}

/// A flat NLP as an [`Ocp`].
pub struct FlatOcp<N: FlatNlp> {
    nlp: N,
    shape: OcpShape,
    x0: Vec<f64>,
    base: Vec<(usize, usize)>,
    vars: Vec<VarRole>,
    params: Vec<Param>,
    rows: Vec<RowPlace>,
    /// Pinned variables outside `x_0`: (stage, index in w, value, equality row).
    pinned: Vec<(usize, usize, f64, usize)>,
    wl: Vec<DVector<f64>>,
    wu: Vec<DVector<f64>>,
    gl: Vec<DVector<f64>>,
    gu: Vec<DVector<f64>>,
    jac: Scatter,
    hess: Scatter,
    /// Each flat variable's stage and index in `w` (a parameter's at its first stage).
    var_slot: Vec<(usize, usize)>,
    /// Where each flat variable's gradient goes (`None`: the given initial state).
    grad_slot: Vec<Option<(usize, usize)>>,
    /// The flat bounds, read again by [`FlatOcp::refresh_bounds`].
    flat_bounds: [Vec<f64>; 4],
    z: Vec<f64>,
    grad: Vec<f64>,
    c: Vec<f64>,
    jac_vals: Vec<f64>,
    hess_vals: Vec<f64>,
    lambda: Vec<f64>,
}

/// Bounds beyond this are infinite (IPOPT's convention).
const INF: f64 = 1e19;

fn finite_or_inf(v: f64) -> f64 {
    if v >= INF {
        f64::INFINITY
    } else if v <= -INF {
        f64::NEG_INFINITY
    } else {
        v
    }
}

impl<N: FlatNlp> FlatOcp<N> {
    /// The OCP of `nlp` under `map`, or why the map does not fit it.
    pub fn new(nlp: N, map: StageMap) -> Result<FlatOcp<N>, String> {
        let (n, m) = (nlp.n_vars(), nlp.n_rows());
        if map.vars.len() != n || map.dynamics_rows.len() != m {
            return Err(format!(
                "the map has {} variables and {} rows, the NLP {n} and {m}",
                map.vars.len(),
                map.dynamics_rows.len()
            ));
        }
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut xl, &mut xu);
        let (mut rl, mut ru) = (vec![0.0; m], vec![0.0; m]);
        nlp.row_bounds(&mut rl, &mut ru);
        let mut me = FlatOcp::skeleton(nlp, &map)?;
        me.place_variables(&xl, &xu)?;
        me.place_rows(&map, &rl, &ru)?;
        me.build_shape();
        me.fill_bounds(&xl, &xu, &rl, &ru);
        me.jac = Scatter::new(&me.jacobian_targets()?, &me.shape);
        me.hess = Scatter::new(&me.hessian_targets()?, &me.shape);
        me.var_slot = (0..n).map(|v| me.slot_of(v)).collect();
        me.grad_slot = (0..n).map(|v| me.hess_place(v)).collect();
        me.flat_bounds = [xl, xu, rl, ru];
        Ok(me)
    }

    fn skeleton(nlp: N, map: &StageMap) -> Result<FlatOcp<N>, String> {
        let k_stages = map.stages.len();
        let mut params = Vec::new();
        for (v, role) in map.vars.iter().enumerate() {
            if let VarRole::Parameter { first, last } = *role {
                if first > last || last >= k_stages {
                    return Err(format!("parameter {v} spans stages {first}..={last}"));
                }
                params.push(Param {
                    var: v,
                    first,
                    last,
                    control: 0,
                });
            }
        }
        // Each parameter's control slot at its first stage.
        for p in 0..params.len() {
            let first = params[p].first;
            let before = params[..p].iter().filter(|q| q.first == first).count();
            params[p].control = map.stages[first].0 + before;
        }
        let (n, m) = (nlp.n_vars(), nlp.n_rows());
        Ok(FlatOcp {
            shape: OcpShape {
                stages: Vec::new(),
                dynamics: DynamicsForm::Implicit,
            },
            x0: vec![0.0; map.stages.first().map_or(0, |s| s.1)],
            base: map.stages.clone(),
            vars: map.vars.clone(),
            params,
            rows: Vec::with_capacity(m),
            pinned: Vec::new(),
            wl: Vec::new(),
            wu: Vec::new(),
            gl: Vec::new(),
            gu: Vec::new(),
            jac: Scatter::default(),
            hess: Scatter::default(),
            var_slot: Vec::new(),
            grad_slot: Vec::new(),
            flat_bounds: Default::default(),
            z: vec![0.0; n],
            grad: vec![0.0; n],
            c: vec![0.0; m],
            jac_vals: Vec::new(),
            hess_vals: Vec::new(),
            lambda: vec![0.0; m],
            nlp,
        })
    }

    /// Parameter controls at stage `k`.
    fn param_controls(&self, k: usize) -> usize {
        self.params.iter().filter(|p| p.first == k).count()
    }

    /// The parameters with a copy in stage `k`'s state, in order.
    fn copies_in(&self, k: usize) -> impl Iterator<Item = usize> + '_ {
        self.params
            .iter()
            .enumerate()
            .filter(move |(_, p)| p.first < k && k <= p.last)
            .map(|(i, _)| i)
    }

    /// Augmented `(nu, nx)` of stage `k`.
    fn sizes(&self, k: usize) -> (usize, usize) {
        let (nu, nx) = self.base[k];
        (nu + self.param_controls(k), nx + self.copies_in(k).count())
    }

    /// Where parameter `p` sits in stage `k`'s `w`, if it is there.
    fn param_slot(&self, p: usize, k: usize) -> Option<usize> {
        let q = &self.params[p];
        if q.first == k {
            return Some(q.control);
        }
        let rank = self.copies_in(k).position(|i| i == p)?;
        let (nu, _) = self.sizes(k);
        Some(nu + self.base[k].1 + rank)
    }

    /// A base index of stage `k` in the augmented `w`.
    fn augmented(&self, k: usize, index: usize) -> usize {
        let nu = self.base[k].0;
        if index < nu {
            index
        } else {
            index + self.param_controls(k)
        }
    }

    /// Whether a base index of stage `k` is a state (not a control).
    fn is_state(&self, k: usize, index: usize) -> bool {
        index >= self.base[k].0
    }

    fn place_variables(&mut self, xl: &[f64], xu: &[f64]) -> Result<(), String> {
        let mut eq_count = vec![0usize; self.base.len()];
        let mut x0_set = vec![false; self.x0.len()];
        for (v, role) in self.vars.clone().iter().enumerate() {
            let pinned = xl[v] == xu[v];
            match *role {
                VarRole::Stage { stage: 0, index } if self.is_state(0, index) => {
                    if !pinned {
                        return Err(format!("variable {v}: the initial state must be pinned"));
                    }
                    let i = index - self.base[0].0;
                    self.x0[i] = xl[v];
                    x0_set[i] = true;
                }
                VarRole::Stage { stage, index } if pinned => {
                    let w = self.augmented(stage, index);
                    self.pinned.push((stage, w, xl[v], eq_count[stage]));
                    eq_count[stage] += 1;
                }
                VarRole::Parameter { first, .. } if pinned => {
                    let p = self.params.iter().position(|q| q.var == v).expect("listed");
                    let w = self.params[p].control;
                    self.pinned.push((first, w, xl[v], eq_count[first]));
                    eq_count[first] += 1;
                }
                _ => {}
            }
        }
        if x0_set.iter().any(|s| !s) {
            return Err("some initial state component has no variable".into());
        }
        Ok(())
    }

    /// The stage of row `r`'s first variable (a parameter counts as its first stage).
    fn row_stage(&self, cols: &[usize]) -> Option<usize> {
        cols.iter()
            .map(|&c| match self.vars[c] {
                VarRole::Stage { stage, .. } => stage,
                VarRole::Parameter { first, .. } => first,
            })
            .min()
    }

    fn place_rows(&mut self, map: &StageMap, rl: &[f64], ru: &[f64]) -> Result<(), String> {
        let (jr, jc) = self.nlp.jacobian_pattern();
        let mut cols_of: Vec<Vec<usize>> = vec![Vec::new(); rl.len()];
        for (&r, &c) in jr.iter().zip(&jc) {
            cols_of[r].push(c);
        }
        let mut eq = vec![0usize; self.base.len()];
        for &(stage, ..) in &self.pinned {
            eq[stage] += 1;
        }
        let mut ineq = vec![0usize; self.base.len()];
        for r in 0..rl.len() {
            let place = match map.dynamics_rows[r] {
                Some((stage, i)) => RowPlace::Dynamics { stage, i },
                None => {
                    let stage = self
                        .row_stage(&cols_of[r])
                        .ok_or_else(|| format!("row {r} has no variables"))?;
                    if rl[r] == ru[r] {
                        eq[stage] += 1;
                        RowPlace::Equality {
                            stage,
                            i: eq[stage] - 1,
                            value: rl[r],
                        }
                    } else {
                        ineq[stage] += 1;
                        RowPlace::Inequality {
                            stage,
                            i: ineq[stage] - 1,
                        }
                    }
                }
            };
            self.rows.push(place);
        }
        for k in 0..self.base.len().saturating_sub(1) {
            let got = map
                .dynamics_rows
                .iter()
                .flatten()
                .filter(|(s, _)| *s == k)
                .count();
            if got != self.base[k + 1].1 {
                return Err(format!(
                    "stage {k} has {got} dynamics rows for a next state of {}",
                    self.base[k + 1].1
                ));
            }
        }
        self.shape.stages = (0..self.base.len())
            .map(|k| StageShape {
                nu: 0,
                nx: 0,
                n_eq: eq[k],
                n_ineq: ineq[k],
            })
            .collect();
        Ok(())
    }

    fn build_shape(&mut self) {
        for k in 0..self.base.len() {
            let (nu, nx) = self.sizes(k);
            self.shape.stages[k].nu = nu;
            self.shape.stages[k].nx = nx;
        }
    }

    fn fill_bounds(&mut self, xl: &[f64], xu: &[f64], rl: &[f64], ru: &[f64]) {
        let sh = &self.shape;
        self.wl = sh.stages.iter().map(|s| DVector::zeros(s.n())).collect();
        self.wu = sh.stages.iter().map(|s| DVector::zeros(s.n())).collect();
        self.gl = sh.stages.iter().map(|s| DVector::zeros(s.n_ineq)).collect();
        self.gu = sh.stages.iter().map(|s| DVector::zeros(s.n_ineq)).collect();
        self.write_bounds(xl, xu, rl, ru);
    }

    /// The bounds of the stages from the flat ones, into the existing vectors.
    fn write_bounds(&mut self, xl: &[f64], xu: &[f64], rl: &[f64], ru: &[f64]) {
        for (l, u) in self.wl.iter_mut().zip(self.wu.iter_mut()) {
            l.fill(f64::NEG_INFINITY);
            u.fill(f64::INFINITY);
        }
        for (v, role) in self.vars.iter().enumerate() {
            if xl[v] == xu[v] {
                continue;
            }
            let (stage, w) = match *role {
                VarRole::Stage { stage, index } => (stage, self.augmented(stage, index)),
                VarRole::Parameter { first, .. } => {
                    let p = self.params.iter().position(|q| q.var == v).expect("listed");
                    (first, self.params[p].control)
                }
            };
            self.wl[stage][w] = finite_or_inf(xl[v]);
            self.wu[stage][w] = finite_or_inf(xu[v]);
        }
        for (r, place) in self.rows.iter().enumerate() {
            if let RowPlace::Inequality { stage, i } = *place {
                self.gl[stage][i] = finite_or_inf(rl[r]);
                self.gu[stage][i] = finite_or_inf(ru[r]);
            }
        }
    }
}

/// Where a flat column lands relative to a row of stage `k`.
enum ColPlace {
    /// Stage `k`'s `w` at this index.
    Own(usize),
    /// Stage `k + 1`'s state at this index.
    NextState(usize),
    /// The given initial state: no derivative to keep.
    Given,
}

impl<N: FlatNlp> FlatOcp<N> {
    /// Column `c` seen from a row of stage `k`.
    fn col_place(&self, k: usize, c: usize) -> Result<ColPlace, String> {
        match self.vars[c] {
            VarRole::Stage { stage, index } => {
                if stage == 0 && self.is_state(0, index) && k == 0 {
                    Ok(ColPlace::Given)
                } else if stage == k {
                    Ok(ColPlace::Own(self.augmented(k, index)))
                } else if stage == k + 1 && self.is_state(stage, index) {
                    let (nu, _) = self.sizes(stage);
                    Ok(ColPlace::NextState(self.augmented(stage, index) - nu))
                } else {
                    Err(format!(
                        "a row of stage {k} reaches variable {c} of stage {stage}"
                    ))
                }
            }
            VarRole::Parameter { .. } => {
                let p = self.params.iter().position(|q| q.var == c).expect("listed");
                self.param_slot(p, k).map(ColPlace::Own).ok_or_else(|| {
                    format!("a row of stage {k} uses parameter {c} outside its range")
                })
            }
        }
    }

    fn jacobian_targets(&self) -> Result<Vec<Target>, String> {
        let (jr, jc) = self.nlp.jacobian_pattern();
        let mut out = Vec::with_capacity(jr.len());
        for (&r, &c) in jr.iter().zip(&jc) {
            let (stage, row, dynamics, inequality) = match self.rows[r] {
                RowPlace::Dynamics { stage, i } => (stage, i, true, false),
                RowPlace::Equality { stage, i, .. } => (stage, i, false, false),
                RowPlace::Inequality { stage, i } => (stage, i, false, true),
            };
            let t = match (self.col_place(stage, c)?, dynamics, inequality) {
                (ColPlace::Given, ..) => Target::Skip,
                (ColPlace::Own(c), true, _) => Target::DynW { stage, r: row, c },
                (ColPlace::NextState(c), true, _) => Target::DynNext { stage, r: row, c },
                (ColPlace::Own(c), false, true) => Target::IneqW { stage, r: row, c },
                (ColPlace::NextState(c), false, true) => Target::IneqNext { stage, r: row, c },
                (ColPlace::Own(c), false, false) => Target::Eq { stage, r: row, c },
                (ColPlace::NextState(_), false, false) => {
                    return Err(format!("equality row {r} reaches the next stage"))
                }
            };
            out.push(t);
        }
        Ok(out)
    }

    /// The stage and index in `w` of variable `v` as the Hessian sees it
    /// (`None` for the initial state); a parameter at its first stage.
    fn hess_place(&self, v: usize) -> Option<(usize, usize)> {
        match self.vars[v] {
            VarRole::Stage { stage: 0, index } if self.is_state(0, index) => None,
            VarRole::Stage { stage, index } => Some((stage, self.augmented(stage, index))),
            VarRole::Parameter { first, .. } => {
                let p = self.params.iter().position(|q| q.var == v).expect("listed");
                Some((first, self.params[p].control))
            }
        }
    }

    fn hessian_targets(&self) -> Result<Vec<Target>, String> {
        let (hr, hc) = self.nlp.hessian_pattern();
        let mut out = Vec::with_capacity(hr.len());
        for (&a, &b) in hr.iter().zip(&hc) {
            out.push(self.hessian_target(a, b)?);
        }
        Ok(out)
    }

    fn hessian_target(&self, a: usize, b: usize) -> Result<Target, String> {
        let param = |v: usize| matches!(self.vars[v], VarRole::Parameter { .. });
        let (Some(pa), Some(pb)) = (self.hess_place(a), self.hess_place(b)) else {
            return Ok(Target::Skip);
        };
        if param(a) != param(b) {
            // A parameter against a stage variable: in that stage if the parameter is
            // there, else through the cross block of the stage before.
            let (p, (k, i)) = if param(a) { (a, pb) } else { (b, pa) };
            let q = self.params.iter().position(|x| x.var == p).expect("listed");
            if let Some(slot) = self.param_slot(q, k) {
                return Ok(Target::Ww {
                    stage: k,
                    i: slot,
                    j: i,
                });
            }
            let (nu, _) = self.sizes(k);
            if k > 0 && i >= nu {
                if let Some(slot) = self.param_slot(q, k - 1) {
                    return Ok(Target::Wx {
                        stage: k - 1,
                        i: slot,
                        j: i - nu,
                    });
                }
            }
            return Err(format!("the Hessian couples parameter {p} with stage {k}"));
        }
        let ((ka, ia), (kb, ib)) = (pa, pb);
        if ka == kb {
            return Ok(Target::Ww {
                stage: ka,
                i: ia,
                j: ib,
            });
        }
        let ((lo, il), (hi, ih)) = if ka < kb {
            ((ka, ia), (kb, ib))
        } else {
            ((kb, ib), (ka, ia))
        };
        let (nu_hi, _) = self.sizes(hi);
        if hi == lo + 1 && ih >= nu_hi {
            return Ok(Target::Wx {
                stage: lo,
                i: il,
                j: ih - nu_hi,
            });
        }
        Err(format!(
            "the Hessian couples variables {a} and {b} of stages {lo} and {hi}"
        ))
    }
}

impl<N: FlatNlp> FlatOcp<N> {
    /// The flat NLP.
    pub fn nlp(&self) -> &N {
        &self.nlp
    }

    /// The flat NLP, mutably (to change its data between solves).
    pub fn nlp_mut(&mut self) -> &mut N {
        &mut self.nlp
    }

    /// The flat point of a trajectory.
    pub fn flatten(&self, w: &[DVector<f64>], z: &mut [f64]) {
        for (zv, &(stage, i)) in z.iter_mut().zip(&self.var_slot) {
            *zv = w[stage][i];
        }
    }

    /// Variable `v`'s stage and index in `w` (a parameter's at its first stage).
    fn slot_of(&self, v: usize) -> (usize, usize) {
        match self.vars[v] {
            VarRole::Stage { stage, index } => (stage, self.augmented(stage, index)),
            VarRole::Parameter { first, .. } => {
                let p = self.params.iter().position(|q| q.var == v).expect("listed");
                (first, self.params[p].control)
            }
        }
    }

    /// Read the NLP's bounds again (a receding horizon's measured start,
    /// its widened bounds): the same variables must be pinned as when the
    /// OCP was made (the shape depends on them), their values may change.
    /// Allocates nothing.
    pub fn refresh_bounds(&mut self) -> Result<(), String> {
        let [mut xl, mut xu, mut rl, mut ru] = std::mem::take(&mut self.flat_bounds);
        self.nlp.variable_bounds(&mut xl, &mut xu);
        self.nlp.row_bounds(&mut rl, &mut ru);
        let refreshed = self.refresh_from(&xl, &xu, &rl, &ru);
        self.flat_bounds = [xl, xu, rl, ru];
        refreshed
    }

    /// [`FlatOcp::refresh_bounds`] from the flat bounds just read.
    fn refresh_from(
        &mut self,
        xl: &[f64],
        xu: &[f64],
        rl: &[f64],
        ru: &[f64],
    ) -> Result<(), String> {
        let n = xl.len();
        let pinned_now = (0..n).filter(|&v| xl[v] == xu[v]).count();
        if pinned_now != self.pinned.len() + self.x0.len() {
            return Err(format!(
                "{pinned_now} variables are pinned, the OCP was made with {}",
                self.pinned.len() + self.x0.len()
            ));
        }
        let mut next = 0;
        for v in 0..n {
            if xl[v] != xu[v] {
                continue;
            }
            match self.vars[v] {
                VarRole::Stage { stage: 0, index } if index >= self.base[0].0 => {
                    self.x0[index - self.base[0].0] = xl[v];
                }
                VarRole::Stage { stage, index } => {
                    let w = self.augmented(stage, index);
                    self.repin(next, v, (stage, w), xl[v])?;
                    next += 1;
                }
                VarRole::Parameter { first, .. } => {
                    let p = self.params.iter().position(|q| q.var == v).expect("listed");
                    let w = self.params[p].control;
                    self.repin(next, v, (first, w), xl[v])?;
                    next += 1;
                }
            }
        }
        self.write_bounds(xl, xu, rl, ru);
        Ok(())
    }

    /// The `i`-th pinned variable's new value, if `v` (at `place`) is the one pinned there.
    fn repin(
        &mut self,
        i: usize,
        v: usize,
        place: (usize, usize),
        value: f64,
    ) -> Result<(), String> {
        match self.pinned.get_mut(i) {
            Some(p) if (p.0, p.1) == place => {
                p.2 = value;
                Ok(())
            }
            _ => Err(format!("variable {v} is pinned, it was not")),
        }
    }

    /// The flat NLP's multipliers of an iterate, in IPOPT's convention
    /// (`∇f + Jᵀλ − z_l + z_u = 0`, `z ≥ 0`): `lambda` per flat row,
    /// `z_lower`/`z_upper` per flat variable. Pinned variables (the initial
    /// state among them) have none: their bound multipliers are zero.
    pub fn flat_multipliers(
        &self,
        it: &Iterate,
        lambda: &mut [f64],
        z_lower: &mut [f64],
        z_upper: &mut [f64],
    ) {
        for (r, place) in self.rows.iter().enumerate() {
            lambda[r] = match *place {
                RowPlace::Dynamics { stage, i } => it.dynamics[stage][i],
                RowPlace::Equality { stage, i, .. } => it.equality[stage][i],
                RowPlace::Inequality { stage, i } => it.inequality[stage][i],
            };
        }
        for v in 0..self.vars.len() {
            let (l, u) = match self.bound_slot(v) {
                Some((k, w)) => (it.z_lower[k][w], it.z_upper[k][w]),
                None => (0.0, 0.0),
            };
            z_lower[v] = l;
            z_upper[v] = u;
        }
    }

    /// [`FlatOcp::flat_multipliers`] the other way: an iterate's
    /// multipliers from flat ones (those of the rows the OCP adds, parameter
    /// copies and pinned variables, zero).
    pub fn set_multipliers(
        &self,
        lambda: &[f64],
        z_lower: &[f64],
        z_upper: &[f64],
        it: &mut Iterate,
    ) {
        for v in [
            &mut it.dynamics,
            &mut it.equality,
            &mut it.inequality,
            &mut it.z_lower,
            &mut it.z_upper,
        ] {
            v.iter_mut().for_each(|x| x.fill(0.0));
        }
        for (r, place) in self.rows.iter().enumerate() {
            match *place {
                RowPlace::Dynamics { stage, i } => it.dynamics[stage][i] = lambda[r],
                RowPlace::Equality { stage, i, .. } => it.equality[stage][i] = lambda[r],
                RowPlace::Inequality { stage, i } => it.inequality[stage][i] = lambda[r],
            }
        }
        for v in 0..self.vars.len() {
            if let Some((k, w)) = self.bound_slot(v) {
                it.z_lower[k][w] = z_lower[v];
                it.z_upper[k][w] = z_upper[v];
            }
        }
    }

    /// Where flat variable `v`'s bounds live in the stages (none when pinned).
    fn bound_slot(&self, v: usize) -> Option<(usize, usize)> {
        if self.is_pinned(v) {
            return None;
        }
        Some(match self.vars[v] {
            VarRole::Stage { stage, index } => (stage, self.augmented(stage, index)),
            VarRole::Parameter { first, .. } => {
                let p = self.params.iter().position(|q| q.var == v).expect("listed");
                (first, self.params[p].control)
            }
        })
    }

    /// Whether flat variable `v` is pinned (the initial state or an equality row).
    fn is_pinned(&self, v: usize) -> bool {
        match self.vars[v] {
            VarRole::Stage { stage: 0, index } if self.is_state(0, index) => true,
            VarRole::Stage { stage, index } => {
                let w = self.augmented(stage, index);
                self.pinned.iter().any(|p| (p.0, p.1) == (stage, w))
            }
            VarRole::Parameter { first, .. } => {
                let p = self.params.iter().position(|q| q.var == v).expect("listed");
                let w = self.params[p].control;
                self.pinned.iter().any(|q| (q.0, q.1) == (first, w))
            }
        }
    }

    /// The trajectory of a flat point (parameter copies included).
    pub fn unflatten(&self, z: &[f64], w: &mut [DVector<f64>]) {
        for (v, role) in self.vars.iter().enumerate() {
            match *role {
                VarRole::Stage { stage, index } => w[stage][self.augmented(stage, index)] = z[v],
                VarRole::Parameter { first, last } => {
                    let p = self.params.iter().position(|q| q.var == v).expect("listed");
                    for k in first..=last {
                        if let Some(slot) = self.param_slot(p, k) {
                            w[k][slot] = z[v];
                        }
                    }
                }
            }
        }
    }

    fn point(&mut self, w: &[DVector<f64>]) {
        let mut z = std::mem::take(&mut self.z);
        self.flatten(w, &mut z);
        self.z = z;
    }

    /// Values of the parameter-copy rows and the pinned rows, and the flat rows placed.
    fn place_values(&self, w: &[DVector<f64>], out: &mut [StageEval]) {
        for (r, place) in self.rows.iter().enumerate() {
            match *place {
                RowPlace::Dynamics { stage, i } => out[stage].dynamics[i] = self.c[r],
                RowPlace::Equality { stage, i, value } => {
                    out[stage].equality[i] = self.c[r] - value
                }
                RowPlace::Inequality { stage, i } => out[stage].inequality[i] = self.c[r],
            }
        }
        for &(stage, wi, value, row) in &self.pinned {
            out[stage].equality[row] = w[stage][wi] - value;
        }
        for k in 0..self.base.len().saturating_sub(1) {
            let base_rows = self.base[k + 1].1;
            let (nu1, _) = self.sizes(k + 1);
            for (rank, p) in self.copies_in(k + 1).enumerate() {
                let here = self
                    .param_slot(p, k)
                    .expect("a copy continues from stage k");
                let there = nu1 + base_rows + rank;
                out[k].dynamics[base_rows + rank] = w[k + 1][there] - w[k][here];
            }
        }
    }

    fn err(e: String) -> EvalError {
        EvalError {
            stage: 0,
            message: e,
        }
    }
}

impl<N: FlatNlp> Ocp for FlatOcp<N> {
    fn shape(&self) -> &OcpShape {
        &self.shape
    }

    fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    fn variable_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(self.wl[k].as_slice());
        upper.copy_from_slice(self.wu[k].as_slice());
    }

    fn inequality_bounds(&self, k: usize, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(self.gl[k].as_slice());
        upper.copy_from_slice(self.gu[k].as_slice());
    }

    fn values(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        self.point(w);
        let f = self.nlp.objective(&self.z).map_err(Self::err)?;
        let mut c = std::mem::take(&mut self.c);
        let rows = self.nlp.rows(&self.z, &mut c);
        self.c = c;
        rows.map_err(Self::err)?;
        for e in out.iter_mut() {
            e.cost = 0.0;
        }
        out[0].cost = f;
        self.place_values(w, out);
        Ok(())
    }

    fn derivatives(&mut self, w: &[DVector<f64>], out: &mut [StageEval]) -> Result<(), EvalError> {
        self.values(w, out)?;
        let mut grad = std::mem::take(&mut self.grad);
        let g = self.nlp.gradient(&self.z, &mut grad);
        self.grad = grad;
        g.map_err(Self::err)?;
        self.jac_vals.resize(self.jac.len(), 0.0);
        let mut jv = std::mem::take(&mut self.jac_vals);
        let j = self.nlp.jacobian(&self.z, &mut jv);
        self.jac_vals = jv;
        j.map_err(Self::err)?;
        for e in out.iter_mut() {
            e.cost_gradient.as_mut_slice().fill(0.0);
            e.dynamics_jacobian.as_mut_slice().fill(0.0);
            e.dynamics_jacobian_next.as_mut_slice().fill(0.0);
            e.equality_jacobian.as_mut_slice().fill(0.0);
            e.inequality_jacobian.as_mut_slice().fill(0.0);
            e.inequality_jacobian_next.as_mut_slice().fill(0.0);
        }
        for (&g, place) in self.grad.iter().zip(&self.grad_slot) {
            if let Some((stage, i)) = *place {
                out[stage].cost_gradient[i] += g;
            }
        }
        self.jac.jacobian(&self.jac_vals, out);
        for &(stage, wi, _, row) in &self.pinned {
            out[stage].equality_jacobian[(row, wi)] = 1.0;
        }
        for k in 0..self.base.len().saturating_sub(1) {
            let base_rows = self.base[k + 1].1;
            for (rank, p) in self.copies_in(k + 1).enumerate() {
                let here = self
                    .param_slot(p, k)
                    .expect("a copy continues from stage k");
                out[k].dynamics_jacobian[(base_rows + rank, here)] = -1.0;
                out[k].dynamics_jacobian_next[(base_rows + rank, base_rows + rank)] = 1.0;
            }
        }
        Ok(())
    }

    fn hessians(
        &mut self,
        w: &[DVector<f64>],
        sigma: f64,
        y: &Iterate,
        out: &mut [StageHessian],
    ) -> Result<(), EvalError> {
        self.point(w);
        for (r, place) in self.rows.iter().enumerate() {
            self.lambda[r] = match *place {
                RowPlace::Dynamics { stage, i } => y.dynamics[stage][i],
                RowPlace::Equality { stage, i, .. } => y.equality[stage][i],
                RowPlace::Inequality { stage, i } => y.inequality[stage][i],
            };
        }
        self.hess_vals.resize(self.hess.len(), 0.0);
        let mut hv = std::mem::take(&mut self.hess_vals);
        let h = self.nlp.hessian(&self.z, sigma, &self.lambda, &mut hv);
        self.hess_vals = hv;
        h.map_err(Self::err)?;
        for o in out.iter_mut() {
            o.ww.as_mut_slice().fill(0.0);
            o.wx.as_mut_slice().fill(0.0);
        }
        self.hess.hessian(&self.hess_vals, out);
        Ok(())
    }
}
