//! The Newton step of a stage-wise OCP by a Riccati recursion, with equality
//! rows at any stage (the generalised recursion of FATROP's KKT solver).
//!
//! Backward, from the last stage: the cost-to-go of stage `k + 1` is a
//! quadratic `½ xᵀ P x + pᵀ x` valid on the affine set `C x + c = 0` (the
//! *constraint-to-go*: equality rows of later stages that their own controls
//! could not satisfy). At stage `k` the dynamics carry both back:
//!
//! ```text
//! H̃ = H + Fᵀ P F,   g̃ = g + Fᵀ (P f + p)
//! D w + d = 0  with  D = [E; C F],  d = [e; C f + c]
//! ```
//!
//! A rank-revealing elimination of `D`'s control columns (complete pivoting,
//! rows equilibrated first) splits the rows: `ρ` of them fix `ρ` controls
//! `u_a` as an affine function of the others `u_b` and of `x`; the rest only
//! involve `x` and become stage `k`'s constraint-to-go. Substituting `u_a`
//! leaves a quadratic in `(u_b, x)`; `nb` steps of a Cholesky factorisation
//! of it factor its `u_b` block `R̂` and leave the Schur complement, the
//! next `P`, in the trailing block; the gain is `u_b = K x + k`. The reduced
//! Hessian of the whole problem is positive definite on the null space of
//! the constraints exactly when every `R̂` is, so the recursion checks the
//! inertia an interior point needs (IPOPT asks its linear solver for it).
//! Rows left over at stage 0 would constrain the given `x_0` alone: the
//! constraints are then linearly dependent ([`KktError::RankDeficient`]).
//!
//! Forward, from `x_0`: `u_b`, `u_a`, then `x_{k+1} = F w + f`. The
//! multipliers follow from stationarity: the eliminated rows' from the `u_a`
//! equations (`σ = −U⁻ᵀ ∇_{u_a}`), the constraint-to-go rows' from the
//! previous stage, both mapped back through the elimination to the original
//! rows, and `λ_{k+1} = P x_{k+1} + p + Cᵀ μ_{k+1}` (the gradient of the
//! constrained cost-to-go).
//!
//! Memory is allocated once, in [`Riccati::new`]; factorising and solving
//! allocate nothing.

mod resolve;

use crate::dense::{axpy, dot, load, mul_cols, padding_for, Col};
use crate::lq::{LqProblem, LqSolution, LqStage, StageDims};
use nalgebra::DVector;

/// Why the recursion could not produce a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum KktError {
    /// The reduced Hessian is not positive definite at this stage: the
    /// Newton matrix has the wrong inertia (regularise the Hessian).
    #[error("the reduced Hessian is not positive definite at stage {stage}")]
    NotPositiveDefinite {
        /// The stage whose reduced control block failed its Cholesky factorisation.
        stage: usize,
    },
    /// The equality rows and the dynamics are linearly dependent: rows
    /// remain that no control before them can satisfy.
    #[error("the equality constraints are linearly dependent (found at stage {stage})")]
    RankDeficient {
        /// The stage where the dependent rows were found.
        stage: usize,
    },
    /// The problem's shape differs from the one the solver was made for.
    #[error("the problem's stage sizes differ from the solver's")]
    ShapeMismatch,
}

/// Pivots smaller than this (after the rows are scaled to a largest entry
/// of 1) count as zero in the elimination of the constraint rows.
const RANK_TOLERANCE: f64 = 1e-10;

/// What the forward pass needs of one stage, stored compactly.
#[derive(Debug, Clone)]
struct Factor {
    dims: StageDims,
    nx_next: usize,
    /// The stage's own equality rows among the stacked ones (0 when they are penalised),
    /// and the penalty's `δ` (0 when they are not).
    own_rows: usize,
    delta: f64,
    /// Stacked rows `γ`, eliminated `ρ`.
    gamma: usize,
    rho: usize,
    /// `order[j]`: the original control behind permuted control `j`.
    order: Vec<usize>,
    /// Row swaps of the elimination, in order (`ρ`), and each row's scale (`γ`).
    row_swaps: Vec<usize>,
    row_scale: Vec<f64>,
    /// `U₁₁` (`ρ × ρ`, row-major) and the elimination's multipliers (`γ × ρ`, row-major).
    u11: Vec<f64>,
    lmul: Vec<f64>,
    /// `[M_b | M_x | m₀]` (`ρ` rows of `nu + nx + 1`, only `nb + nx + 1` used).
    m: Vec<f64>,
    /// `K` (`nb` rows of `nx`) and `k`.
    gain: Vec<f64>,
    ff: Vec<f64>,
    /// `P` (`nx × nx`, column-major) and `p`.
    p: Vec<f64>,
    pv: Vec<f64>,
    /// The constraint-to-go: `C` (`γ − ρ` rows of `nx`) and `c`.
    c: Vec<f64>,
    cv: Vec<f64>,
    /// For new right-hand sides ([`Riccati::resolve`]): `R̂`'s Cholesky
    /// factor `L` (`nb × nb`, row-major, lower), `L⁻¹Ŝ` (`nb` rows of `nx`),
    /// and `H̃`'s columns of the eliminated controls (`ρ` columns of `n`).
    chol: Vec<f64>,
    ly: Vec<f64>,
    h_elim: Vec<f64>,
}

impl Factor {
    fn new(dims: StageDims, nx_next: usize) -> Factor {
        let (nu, nx) = (dims.nu, dims.nx);
        let gamma_max = dims.n_eq + nx_next;
        Factor {
            dims,
            nx_next,
            own_rows: dims.n_eq,
            delta: 0.0,
            gamma: 0,
            rho: 0,
            order: (0..nu).collect(),
            row_swaps: vec![0; nu],
            row_scale: vec![0.0; gamma_max],
            u11: vec![0.0; nu * nu],
            lmul: vec![0.0; gamma_max * nu],
            m: vec![0.0; nu * (nu + nx + 1)],
            gain: vec![0.0; nu * nx],
            ff: vec![0.0; nu],
            p: vec![0.0; nx * nx],
            pv: vec![0.0; nx],
            c: vec![0.0; gamma_max.min(nx) * nx],
            cv: vec![0.0; gamma_max.min(nx)],
            chol: vec![0.0; nu * nu],
            ly: vec![0.0; nu * nx],
            h_elim: vec![0.0; (nu + nx) * nu],
        }
    }

    fn nb(&self) -> usize {
        self.dims.nu - self.rho
    }

    fn n_left(&self) -> usize {
        self.gamma - self.rho
    }
}

/// Scratch shared by all stages, in padded columns.
#[derive(Debug, Clone)]
struct Scratch<const P: usize> {
    /// `F`'s rows (columns of `Fᵀ`) and `f`.
    ft: Vec<Col<P>>,
    f_off: Col<P>,
    /// `P_{k+1}`'s columns and `P f + p`.
    p_next: Vec<Col<P>>,
    pfp: Col<P>,
    /// `H̃`'s columns and `g̃`.
    h: Vec<Col<P>>,
    g: Col<P>,
    /// The stacked rows `[D | d]` (row-major) and the elimination's multipliers.
    rows: Vec<Col<P>>,
    lmul: Vec<Col<P>>,
    /// `E`, `H̃ E`, the reduced matrix (columns) and its gradient, a row buffer.
    e: Vec<Col<P>>,
    e0: Col<P>,
    he: Vec<Col<P>>,
    red: Vec<Col<P>>,
    red_g: Col<P>,
    tmp: Col<P>,
    /// Multipliers in the forward pass: this stage's stacked rows, and `μ` for the next.
    theta: Vec<f64>,
    mu: Vec<f64>,
    grad: Vec<f64>,
    v: Vec<f64>,
}

impl<const P: usize> Scratch<P> {
    fn new(max_n: usize, max_rows: usize, max_nx: usize) -> Scratch<P> {
        let cols = |n: usize| vec![[0.0; P]; n];
        Scratch {
            ft: cols(max_nx),
            f_off: [0.0; P],
            p_next: cols(max_nx),
            pfp: [0.0; P],
            h: cols(max_n),
            g: [0.0; P],
            rows: cols(max_rows),
            lmul: cols(max_rows),
            e: cols(max_n),
            e0: [0.0; P],
            he: cols(max_n),
            red: cols(max_n),
            red_g: [0.0; P],
            tmp: [0.0; P],
            theta: vec![0.0; max_rows],
            mu: vec![0.0; max_rows],
            grad: vec![0.0; max_n],
            v: vec![0.0; max_nx],
        }
    }
}

/// The recursion with blocks padded to `P`.
#[derive(Debug, Clone)]
struct Recursion<const P: usize> {
    factors: Vec<Factor>,
    s: Scratch<P>,
}

/// The Riccati factorisation of an [`LqProblem`] of one shape, reusable
/// for any problem of that shape.
#[derive(Debug, Clone)]
pub struct Riccati {
    imp: Imp,
}

#[derive(Debug, Clone)]
enum Imp {
    P8(Box<Recursion<8>>),
    P12(Box<Recursion<12>>),
    P16(Box<Recursion<16>>),
    P24(Box<Recursion<24>>),
    P32(Box<Recursion<32>>),
    P64(Box<Recursion<64>>),
}

macro_rules! dispatch {
    ($imp:expr, $r:ident => $body:expr) => {
        match $imp {
            Imp::P8($r) => $body,
            Imp::P12($r) => $body,
            Imp::P16($r) => $body,
            Imp::P24($r) => $body,
            Imp::P32($r) => $body,
            Imp::P64($r) => $body,
        }
    };
}

/// The largest stage the recursion handles: `nu + nx + 1` and `nx` at most this.
pub const MAX_STAGE_SIZE: usize = 64;

impl Riccati {
    /// Storage for problems with these stage sizes. Panics if a stage has
    /// more than [`MAX_STAGE_SIZE`] `− 1` variables (see [`Riccati::try_new`]).
    pub fn new(dims: &[StageDims]) -> Riccati {
        Riccati::try_new(dims).expect("stage sizes within MAX_STAGE_SIZE")
    }

    /// Storage for problems with these stage sizes, or `None` when a stage
    /// is larger than [`MAX_STAGE_SIZE`] allows.
    pub fn try_new(dims: &[StageDims]) -> Option<Riccati> {
        let need = dims
            .iter()
            .map(|d| (d.n() + 1).max(d.nx))
            .max()
            .unwrap_or(1);
        let factors: Vec<Factor> = (0..dims.len())
            .map(|k| Factor::new(dims[k], dims.get(k + 1).map_or(0, |d| d.nx)))
            .collect();
        let max_n = dims.iter().map(|d| d.n()).max().unwrap_or(0);
        let max_nx = dims.iter().map(|d| d.nx).max().unwrap_or(0);
        let max_rows = factors
            .iter()
            .map(|f| f.dims.n_eq + f.nx_next)
            .max()
            .unwrap_or(0);
        let s = (max_n, max_rows, max_nx);
        let imp = match padding_for(need)? {
            8 => Imp::P8(Box::new(Recursion::new(factors, s))),
            12 => Imp::P12(Box::new(Recursion::new(factors, s))),
            16 => Imp::P16(Box::new(Recursion::new(factors, s))),
            24 => Imp::P24(Box::new(Recursion::new(factors, s))),
            32 => Imp::P32(Box::new(Recursion::new(factors, s))),
            _ => Imp::P64(Box::new(Recursion::new(factors, s))),
        };
        Some(Riccati { imp })
    }

    /// The backward recursion: factorise `lq`. On success the reduced
    /// Hessian is positive definite and the constraints have full rank.
    pub fn factor(&mut self, lq: &LqProblem) -> Result<(), KktError> {
        dispatch!(&mut self.imp, r => r.factor(lq))
    }

    /// [`Riccati::solve`] for new vectors (`gradient`, `dynamics_offset`,
    /// `equality_offset`) of the problem last factorised, whose matrices
    /// must not have changed: the backward recursion's vector part only,
    /// about a tenth of [`Riccati::factor`]'s work, then the forward one.
    pub fn resolve(&mut self, lq: &LqProblem, x0: &DVector<f64>, sol: &mut LqSolution) {
        dispatch!(&mut self.imp, r => {
            for k in (0..r.factors.len()).rev() {
                let (head, tail) = r.factors.split_at_mut(k + 1);
                resolve::backward_vectors(&mut head[k], &lq.stages[k], tail.first(), lq.equality_regularisation);
            }
            r.solve(lq, x0, sol);
        })
    }

    /// [`Riccati::factor`] and [`Riccati::solve`] compiled for the baseline
    /// instruction set whatever the processor, for the test that both give
    /// the same bits.
    #[doc(hidden)]
    pub fn factor_and_solve_baseline(
        &mut self,
        lq: &LqProblem,
        x0: &DVector<f64>,
        sol: &mut LqSolution,
    ) -> Result<(), KktError> {
        use pulp::Simd;
        dispatch!(&mut self.imp, r => {
            pulp::Scalar::new().vectorize(FactorOp { rec: r, lq })?;
            pulp::Scalar::new().vectorize(SolveOp { rec: r, lq, x0, sol });
            Ok(())
        })
    }

    /// The forward recursion after [`Riccati::factor`]: the step from `x0`
    /// and every multiplier, written into `sol`.
    pub fn solve(&mut self, lq: &LqProblem, x0: &DVector<f64>, sol: &mut LqSolution) {
        dispatch!(&mut self.imp, r => r.solve(lq, x0, sol))
    }
}

impl<const P: usize> Recursion<P> {
    fn new(factors: Vec<Factor>, (max_n, max_rows, max_nx): (usize, usize, usize)) -> Self {
        Recursion {
            factors,
            s: Scratch::new(max_n, max_rows, max_nx),
        }
    }

    fn factor(&mut self, lq: &LqProblem) -> Result<(), KktError> {
        // Compiled once per instruction set, chosen at run time (AVX2 where
        // the processor has it); only plain multiplies and adds, so every
        // instruction set gives the same bits.
        pulp::Arch::new().dispatch(FactorOp { rec: self, lq })
    }

    #[inline(always)]
    fn factor_inlined(&mut self, lq: &LqProblem) -> Result<(), KktError> {
        if lq.stages.len() != self.factors.len()
            || lq
                .stages
                .iter()
                .zip(&self.factors)
                .any(|(s, f)| s.dims != f.dims || s.nx_next() != f.nx_next)
        {
            return Err(KktError::ShapeMismatch);
        }
        for k in (0..self.factors.len()).rev() {
            let (head, tail) = self.factors.split_at_mut(k + 1);
            let delta = lq.equality_regularisation;
            backward(
                &mut self.s,
                &mut head[k],
                &lq.stages[k],
                tail.first(),
                k,
                delta,
            )?;
        }
        if self.factors[0].n_left() > 0 {
            return Err(KktError::RankDeficient { stage: 0 });
        }
        Ok(())
    }

    fn solve(&mut self, lq: &LqProblem, x0: &DVector<f64>, sol: &mut LqSolution) {
        pulp::Arch::new().dispatch(SolveOp {
            rec: self,
            lq,
            x0,
            sol,
        })
    }

    #[inline(always)]
    fn solve_inlined(&mut self, lq: &LqProblem, x0: &DVector<f64>, sol: &mut LqSolution) {
        sol.x[0].copy_from(x0);
        let n_stages = self.factors.len();
        for k in 0..n_stages {
            let f = &self.factors[k];
            let stage = &lq.stages[k];
            let (xs_head, xs_tail) = sol.x.split_at_mut(k + 1);
            let x = xs_head[k].as_slice();
            controls(f, x, sol.u[k].as_mut_slice());
            let next = self.factors.get(k + 1);
            if let Some(nf) = next {
                let x_next = xs_tail[0].as_mut_slice();
                step_state(stage, sol.u[k].as_slice(), x, x_next);
                // v = P x_{k+1} + p: the cost-to-go's gradient.
                let v = &mut self.s.v[..nf.dims.nx];
                v.copy_from_slice(&nf.pv);
                for (j, &xj) in x_next.iter().enumerate() {
                    let col = &nf.p[j * nf.dims.nx..(j + 1) * nf.dims.nx];
                    for (vi, pij) in v.iter_mut().zip(col) {
                        *vi += pij * xj;
                    }
                }
            }
            multipliers(&mut self.s, f, stage, next, sol, k);
        }
    }
}

/// The factorisation as pulp's operation: its body is inlined into a
/// function compiled for the processor's instruction set.
struct FactorOp<'a, const P: usize> {
    rec: &'a mut Recursion<P>,
    lq: &'a LqProblem,
}

impl<const P: usize> pulp::WithSimd for FactorOp<'_, P> {
    type Output = Result<(), KktError>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.rec.factor_inlined(self.lq)
    }
}

/// The forward recursion as pulp's operation (see [`FactorOp`]).
struct SolveOp<'a, const P: usize> {
    rec: &'a mut Recursion<P>,
    lq: &'a LqProblem,
    x0: &'a DVector<f64>,
    sol: &'a mut LqSolution,
}

impl<const P: usize> pulp::WithSimd for SolveOp<'_, P> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.rec.solve_inlined(self.lq, self.x0, self.sol)
    }
}

/// Stage `k` of the backward recursion.
#[inline(always)]
fn backward<const P: usize>(
    s: &mut Scratch<P>,
    f: &mut Factor,
    stage: &LqStage,
    next: Option<&Factor>,
    k: usize,
    delta: f64,
) -> Result<(), KktError> {
    let (nu, nx) = (f.dims.nu, f.dims.nx);
    let n = nu + nx;
    for j in 0..n {
        load(&mut s.h[j], stage.hessian.column(j).as_slice());
    }
    load(&mut s.g, stage.gradient.as_slice());
    let n_eq = if delta > 0.0 {
        penalise_equalities(s, stage, n, delta);
        0
    } else {
        f.dims.n_eq
    };
    f.own_rows = n_eq;
    f.delta = delta;
    f.gamma = n_eq;
    for r in 0..n_eq {
        let row = &mut s.rows[r];
        *row = [0.0; P];
        for j in 0..n {
            row[j] = stage.equality[(r, j)];
        }
        row[n] = stage.equality_offset[r];
    }
    if let Some(nf) = next {
        carry_back(s, stage, nf, n, n_eq);
        f.gamma += nf.n_left();
    }
    eliminate(s, f);
    if f.n_left() > nx {
        return Err(KktError::RankDeficient { stage: k });
    }
    if f.gamma > 0 {
        store_elimination(s, f);
    }
    reduce(s, f);
    schur(s, f, k)
}

/// The relaxed equality rows as a penalty: `H += Eᵀ E / δ`, `g += Eᵀ e / δ`.
#[inline(always)]
fn penalise_equalities<const P: usize>(s: &mut Scratch<P>, stage: &LqStage, n: usize, delta: f64) {
    let e = &stage.equality;
    for r in 0..e.nrows() {
        let er = stage.equality_offset[r] / delta;
        for j in 0..n {
            let a = e[(r, j)] / delta;
            if a != 0.0 {
                for i in 0..n {
                    s.h[j][i] += a * e[(r, i)];
                }
            }
            s.g[j] += e[(r, j)] * er;
        }
    }
}

/// `H̃ = H + Fᵀ P F`, `g̃ = g + Fᵀ (P f + p)`, and the next stage's
/// constraint-to-go carried to this stage's rows: `C F w + C f + c`.
#[inline(always)]
fn carry_back<const P: usize>(
    s: &mut Scratch<P>,
    stage: &LqStage,
    nf: &Factor,
    n: usize,
    n_eq: usize,
) {
    let nx1 = nf.dims.nx;
    let fdata = stage.dynamics.as_slice();
    // F's rows as padded columns (Fᵀ), for column updates of H̃ and g̃.
    for r in 0..nx1 {
        let row = &mut s.ft[r];
        *row = [0.0; P];
        for j in 0..n {
            row[j] = fdata[j * nx1 + r];
        }
    }
    load(&mut s.f_off, stage.dynamics_offset.as_slice());
    for l in 0..nx1 {
        load(&mut s.p_next[l], &nf.p[l * nx1..(l + 1) * nx1]);
    }
    // (P F)'s columns, then H̃'s columns += Fᵀ (P F)'s.
    for j in 0..n {
        // Locals, so that the compiler keeps both columns in registers.
        let fj = &fdata[j * nx1..(j + 1) * nx1];
        let mut acc = [0.0; P];
        for (pl, &c) in s.p_next[..nx1].iter().zip(fj) {
            axpy(&mut acc, pl, c);
        }
        let mut h = s.h[j];
        for (fr, &c) in s.ft[..nx1].iter().zip(&acc) {
            axpy(&mut h, fr, c);
        }
        s.h[j] = h;
    }
    // g̃ += Fᵀ (P f + p).
    load(&mut s.pfp, &nf.pv);
    for l in 0..nx1 {
        let (fl, pl) = (s.f_off[l], s.p_next[l]);
        axpy(&mut s.pfp, &pl, fl);
    }
    for r in 0..nx1 {
        let (fr, pr) = (s.ft[r], s.pfp[r]);
        axpy(&mut s.g, &fr, pr);
    }
    // The constraint-to-go carried back: rows C F, offsets C f + c.
    for r in 0..nf.n_left() {
        let c = &nf.c[r * nx1..(r + 1) * nx1];
        let mut row = [0.0; P];
        let mut off = nf.cv[r];
        for (l, &cl) in c.iter().enumerate() {
            axpy(&mut row, &s.ft[l], cl);
            off += cl * s.f_off[l];
        }
        row[n] = off;
        s.rows[n_eq + r] = row;
    }
}

/// Equilibrate the stacked rows and eliminate the control columns with
/// complete pivoting; sets `ρ`, the swaps, `U₁₁`, the multipliers, `M`
/// and the constraint-to-go.
#[inline(always)]
fn eliminate<const P: usize>(s: &mut Scratch<P>, f: &mut Factor) {
    let (nu, nx, gamma) = (f.dims.nu, f.dims.nx, f.gamma);
    let n = nu + nx;
    for (j, o) in f.order.iter_mut().enumerate() {
        *o = j;
    }
    f.rho = 0;
    if gamma == 0 {
        return;
    }
    for i in 0..gamma {
        let big = s.rows[i][..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let sc = if big > 0.0 { 1.0 / big } else { 1.0 };
        f.row_scale[i] = sc;
        s.rows[i].iter_mut().for_each(|v| *v *= sc);
        s.lmul[i] = [0.0; P];
    }
    let mut rho = 0;
    while rho < nu.min(gamma) {
        let (mut bi, mut bj, mut big) = (rho, rho, 0.0f64);
        for (i, row) in s.rows[rho..gamma].iter().enumerate() {
            for (j, v) in row[rho..nu].iter().enumerate() {
                if v.abs() > big {
                    (bi, bj, big) = (rho + i, rho + j, v.abs());
                }
            }
        }
        if big <= RANK_TOLERANCE {
            break;
        }
        s.rows.swap(rho, bi);
        s.lmul.swap(rho, bi);
        for row in &mut s.rows[..gamma] {
            row.swap(rho, bj);
        }
        f.order.swap(rho, bj);
        f.row_swaps[rho] = bi;
        let pivot_row = s.rows[rho];
        for i in rho + 1..gamma {
            let l = s.rows[i][rho] / pivot_row[rho];
            s.lmul[i][rho] = l;
            axpy(&mut s.rows[i], &pivot_row, -l);
            s.rows[i][rho] = 0.0;
        }
        rho += 1;
    }
    f.rho = rho;
}

/// Keep what the forward pass needs of the elimination: `U₁₁`, the
/// multipliers, `M = −U₁₁⁻¹ [U₁₂ | (TD_x)₁ | (Td)₁]` and the rows left over.
#[inline(always)]
fn store_elimination<const P: usize>(s: &mut Scratch<P>, f: &mut Factor) {
    let (nu, nx, gamma, rho) = (f.dims.nu, f.dims.nx, f.gamma, f.rho);
    let n = nu + nx;
    for i in 0..rho {
        f.u11[i * rho..(i + 1) * rho].copy_from_slice(&s.rows[i][..rho]);
    }
    for i in 0..gamma {
        f.lmul[i * rho..(i + 1) * rho].copy_from_slice(&s.lmul[i][..rho]);
    }
    // Rows of M by back substitution: y_i = (r_i − Σ_{l>i} U_il y_l) / U_ii, M = −y.
    let width = n + 1 - rho;
    let stride = nu + nx + 1;
    for i in (0..rho).rev() {
        s.tmp = [0.0; P];
        s.tmp[..width].copy_from_slice(&s.rows[i][rho..=n]);
        for l in i + 1..rho {
            let uil = s.rows[i][l];
            for (t, m) in s.tmp[..width]
                .iter_mut()
                .zip(&f.m[l * stride..l * stride + width])
            {
                *t += uil * m;
            }
        }
        let d = s.rows[i][i];
        for (m, t) in f.m[i * stride..i * stride + width]
            .iter_mut()
            .zip(&s.tmp[..width])
        {
            *m = -t / d;
        }
    }
    for i in 0..gamma - rho {
        f.c[i * nx..(i + 1) * nx].copy_from_slice(&s.rows[rho + i][nu..n]);
        f.cv[i] = s.rows[rho + i][n];
    }
}

/// The reduced matrix and gradient over `(u_b, x)`: `Eᵀ H̃ E`, `Eᵀ (H̃ e₀ + g̃)`.
#[inline(always)]
fn reduce<const P: usize>(s: &mut Scratch<P>, f: &mut Factor) {
    let (nu, nx, rho) = (f.dims.nu, f.dims.nx, f.rho);
    let n = nu + nx;
    let nb = nu - rho;
    let nr = nb + nx;
    if rho == 0 {
        s.red[..n].copy_from_slice(&s.h[..n]);
        s.red_g = s.g;
        return;
    }
    let stride = nu + nx + 1;
    for a in 0..rho {
        f.h_elim[a * n..(a + 1) * n].copy_from_slice(&s.h[f.order[a]][..n]);
    }
    s.e0 = [0.0; P];
    for col in &mut s.e[..nr] {
        *col = [0.0; P];
    }
    for a in 0..rho {
        let row = f.order[a];
        for j in 0..nr {
            s.e[j][row] = f.m[a * stride + j];
        }
        s.e0[row] = f.m[a * stride + nr];
    }
    for b in 0..nb {
        s.e[b][f.order[rho + b]] = 1.0;
    }
    for j in 0..nx {
        s.e[nb + j][nu + j] = 1.0;
    }
    mul_cols(&mut s.he[..nr], &s.h[..n], &s.e[..nr], n);
    for j in 0..nr {
        for i in j..nr {
            let v = dot(&s.e[i], &s.he[j]);
            s.red[j][i] = v;
            s.red[i][j] = v;
        }
    }
    for col in &mut s.red[..nr] {
        col[nr..].fill(0.0);
    }
    s.tmp = s.g;
    for l in 0..n {
        let (e0l, hl) = (s.e0[l], s.h[l]);
        axpy(&mut s.tmp, &hl, e0l);
    }
    s.red_g = [0.0; P];
    for i in 0..nr {
        s.red_g[i] = dot(&s.e[i], &s.tmp);
    }
}

/// `nb` steps of a Cholesky factorisation of the reduced matrix: its
/// leading block's factor `L`, `Y = Ŝᵀ L⁻ᵀ` below it, and in the trailing
/// block the Schur complement `P`; then `K = −L⁻ᵀ Yᵀ`, `k`, `p`.
#[inline(always)]
fn schur<const P: usize>(s: &mut Scratch<P>, f: &mut Factor, k: usize) -> Result<(), KktError> {
    let (nx, nb) = (f.dims.nx, f.nb());
    let nr = nb + nx;
    for j in 0..nb {
        let d = s.red[j][j];
        if !(d > 0.0 && d.is_finite()) {
            return Err(KktError::NotPositiveDefinite { stage: k });
        }
        let d = d.sqrt();
        // Column j becomes L's column: zero above the diagonal, scaled below.
        s.red[j][..j].fill(0.0);
        s.red[j][j] = d;
        for v in &mut s.red[j][j + 1..nr] {
            *v /= d;
        }
        let lj = s.red[j];
        for c in j + 1..nr {
            axpy(&mut s.red[c], &lj, -lj[c]);
        }
    }
    // L and L⁻¹Ŝ, for new right-hand sides.
    for b in 0..nb {
        for l in 0..=b {
            f.chol[b * nb + l] = s.red[l][b];
        }
        for i in 0..nx {
            f.ly[b * nx + i] = s.red[b][nb + i];
        }
    }
    // P from the trailing block (its lower triangle), made symmetric.
    for jj in 0..nx {
        for ii in jj..nx {
            let v = s.red[nb + jj][nb + ii];
            f.p[jj * nx + ii] = v;
            f.p[ii * nx + jj] = v;
        }
    }
    // t = L⁻¹ r̂ and p = q̂ − Y t.
    let mut t = [0.0f64; 64];
    for b in 0..nb {
        let mut v = s.red_g[b];
        for l in 0..b {
            v -= s.red[l][b] * t[l];
        }
        t[b] = v / s.red[b][b];
    }
    for i in 0..nx {
        let mut v = s.red_g[nb + i];
        for (b, tb) in t.iter().enumerate().take(nb) {
            v -= s.red[b][nb + i] * tb;
        }
        f.pv[i] = v;
    }
    // K = −L⁻ᵀ Yᵀ and k = −L⁻ᵀ t, by back substitution (rows of K of length nx).
    for b in (0..nb).rev() {
        let lbb = s.red[b][b];
        for i in 0..nx {
            let mut v = s.red[b][nb + i];
            for l in b + 1..nb {
                v -= s.red[b][l] * f.gain[l * nx + i];
            }
            f.gain[b * nx + i] = v / lbb;
        }
        let mut v = t[b];
        for l in b + 1..nb {
            v -= s.red[b][l] * f.ff[l];
        }
        f.ff[b] = v / lbb;
    }
    // Both back substitutions solved for −K and −k.
    f.gain[..nb * nx].iter_mut().for_each(|v| *v = -*v);
    f.ff[..nb].iter_mut().for_each(|v| *v = -*v);
    Ok(())
}

/// `u` from `x` at one stage: `u_b = K x + k`, `u_a = M_b u_b + M_x x + m₀`.
#[inline(always)]
fn controls(f: &Factor, x: &[f64], u: &mut [f64]) {
    let (nu, nx, rho) = (f.dims.nu, f.dims.nx, f.rho);
    let nb = nu - rho;
    for b in 0..nb {
        let row = &f.gain[b * nx..(b + 1) * nx];
        let v: f64 = row.iter().zip(x).map(|(g, x)| g * x).sum();
        u[f.order[rho + b]] = f.ff[b] + v;
    }
    let stride = nu + nx + 1;
    for a in 0..rho {
        let m = &f.m[a * stride..a * stride + nb + nx + 1];
        let mut v = m[nb + nx];
        for b in 0..nb {
            v += m[b] * u[f.order[rho + b]];
        }
        for c in 0..nx {
            v += m[nb + c] * x[c];
        }
        u[f.order[a]] = v;
    }
}

/// `x_{k+1} = F w + f`.
#[inline(always)]
fn step_state(stage: &LqStage, u: &[f64], x: &[f64], x_next: &mut [f64]) {
    x_next.copy_from_slice(stage.dynamics_offset.as_slice());
    for (j, wj) in u.iter().chain(x).enumerate() {
        let col = &stage.dynamics.as_slice()[j * x_next.len()..(j + 1) * x_next.len()];
        for (xi, fij) in x_next.iter_mut().zip(col) {
            *xi += fij * wj;
        }
    }
}

/// Stage `k`'s multipliers from stationarity: `ν_k`, `λ_{k+1}`, and `μ_{k+1}`
/// (in `s.mu`) for the next stage. `s.mu` holds `μ_k` on entry and `s.v`
/// the next stage's `P x + p`.
#[inline(always)]
fn multipliers<const P: usize>(
    s: &mut Scratch<P>,
    f: &Factor,
    stage: &LqStage,
    next: Option<&Factor>,
    sol: &mut LqSolution,
    k: usize,
) {
    let (nu, nx, n_eq, rho, gamma) = (f.dims.nu, f.dims.nx, f.own_rows, f.rho, f.gamma);
    let n = nu + nx;
    if f.delta > 0.0 {
        // Relaxed rows: ν = (E w + e) / δ.
        let nu_k = sol.equality[k].as_mut_slice();
        nu_k.copy_from_slice(stage.equality_offset.as_slice());
        for (j, wj) in sol.u[k].iter().chain(sol.x[k].iter()).enumerate() {
            for (v, e) in nu_k.iter_mut().zip(stage.equality.column(j).iter()) {
                *v += e * wj;
            }
        }
        nu_k.iter_mut().for_each(|v| *v /= f.delta);
    }
    if gamma > 0 {
        // θ = (σ; μ_k): σ = −U₁₁⁻ᵀ ∇_{u_a} Z with ∇Z = H w + g + Fᵀ (P x⁺ + p).
        if rho > 0 {
            gradient_z(s, stage, next, sol, k, n);
        }
        let theta = &mut s.theta[..gamma];
        theta[rho..].copy_from_slice(&s.mu[..gamma - rho]);
        for i in 0..rho {
            let mut v = -s.grad[f.order[i]];
            for l in 0..i {
                v -= f.u11[l * rho + i] * theta[l];
            }
            theta[i] = v / f.u11[i * rho + i];
        }
        // π = S Pᵀ L̃⁻ᵀ θ: undo the elimination, the row swaps, the scaling.
        for sx in (0..rho).rev() {
            let mut t = theta[sx];
            for i in sx + 1..gamma {
                t -= f.lmul[i * rho + sx] * theta[i];
            }
            theta[sx] = t;
        }
        for sx in (0..rho).rev() {
            theta.swap(sx, f.row_swaps[sx]);
        }
        for (t, sc) in theta.iter_mut().zip(&f.row_scale) {
            *t *= sc;
        }
        sol.equality[k].copy_from_slice(&theta[..n_eq]);
    }
    if let Some(nf) = next {
        let left = nf.n_left();
        let nx1 = nf.dims.nx;
        s.mu[..left].copy_from_slice(&s.theta[n_eq..n_eq + left]);
        let lam = sol.dynamics[k].as_mut_slice();
        lam.copy_from_slice(&s.v[..nx1]);
        for r in 0..left {
            let mu = s.mu[r];
            for (li, ci) in lam.iter_mut().zip(&nf.c[r * nx1..(r + 1) * nx1]) {
                *li += ci * mu;
            }
        }
    }
}

/// `∇Z = H w + g + Fᵀ (P x⁺ + p)` at stage `k`'s step, into `s.grad`.
#[inline(always)]
fn gradient_z<const P: usize>(
    s: &mut Scratch<P>,
    stage: &LqStage,
    next: Option<&Factor>,
    sol: &LqSolution,
    k: usize,
    n: usize,
) {
    let grad = &mut s.grad[..n];
    grad.copy_from_slice(stage.gradient.as_slice());
    let w = sol.u[k].iter().chain(sol.x[k].iter());
    for (j, wj) in w.enumerate() {
        for (gi, hij) in grad.iter_mut().zip(stage.hessian.column(j).iter()) {
            *gi += hij * wj;
        }
    }
    if let Some(nf) = next {
        let v = &s.v[..nf.dims.nx];
        for (j, gj) in grad.iter_mut().enumerate() {
            let col = stage.dynamics.column(j);
            *gj += col.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        }
    }
}
