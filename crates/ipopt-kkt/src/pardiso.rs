//! The Pardiso calling convention, as IPOPT 3.11's `PardisoSolverInterface`
//! uses it (the pardiso-project.org interface from version 4, with `DPARM`).
//!
//! IPOPT passes the upper triangle of its symmetric KKT matrix in 1-based
//! compressed rows (matrix type −2, real symmetric indefinite), then calls
//! - phase 11 (analysis) once per pattern, 22 (numeric factorisation) for every
//!   new matrix, 33 (solve, `nrhs` right-hand sides) as often as it needs, and
//!   −1 (release) when done;
//! - it reads the inertia from `iparm[21]` (positive eigenvalues) and
//!   `iparm[22]` (negative ones), a singular matrix from `error = −4`, and
//!   perturbed pivots from `iparm[13]` (always 0 here: pivots are never
//!   perturbed, a zero pivot is reported as singular instead).
//!
//! Other phases of the same family (12, 13, 23, 0) work too. The state of one
//! factorisation lives behind `pt[0]`; nothing is global but the per-thread
//! [`Statistics`]. Every entry point catches panics and reports
//! [`error::INTERNAL`]; no unwinding reaches the C caller.

use crate::{KktError, KktSolver, LowerPattern, Refinement};
use std::cell::{Cell, RefCell};
use std::os::raw::{c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// Pardiso's `error` codes that this solver returns.
pub mod error {
    use std::os::raw::c_int;
    /// No error.
    pub const NONE: c_int = 0;
    /// Input inconsistent: bad sizes, pattern, phase, matrix type or a NaN.
    pub const INPUT: c_int = -1;
    /// Not enough memory.
    pub const MEMORY: c_int = -2;
    /// Zero pivot: the matrix is singular (IPOPT then regularises it).
    pub const ZERO_PIVOT: c_int = -4;
    /// Unclassified (internal) error, e.g. a caught panic.
    pub const INTERNAL: c_int = -5;
}

/// Indices into `iparm` (0-based, as in C) that this solver reads or writes.
pub mod iparm {
    /// In: 1 = the solution overwrites `b` (IPOPT's choice), 0 = it goes to `x`.
    pub const OVERWRITE_RHS: usize = 5;
    /// Out: iterative refinement steps taken by the last solve.
    pub const REFINEMENT_STEPS: usize = 6;
    /// Out: perturbed pivots of the last factorisation (always 0).
    pub const PERTURBED_PIVOTS: usize = 13;
    /// Out: positive eigenvalues of the last factorisation.
    pub const POSITIVE_EIGENVALUES: usize = 21;
    /// Out: negative eigenvalues of the last factorisation.
    pub const NEGATIVE_EIGENVALUES: usize = 22;
    /// Length of the array.
    pub const LEN: usize = 64;
}

/// Length of Pardiso's handle array `pt` and of `dparm`.
const PT_LEN: usize = 64;
const DPARM_LEN: usize = 64;

/// What the Pardiso entry points did on one thread (IPOPT calls them on the
/// thread that runs the solve).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Statistics {
    /// Symbolic analyses (phase 1).
    pub analyses: usize,
    /// Numeric factorisations (phase 2).
    pub factorizations: usize,
    /// Solve calls (phase 3); each may carry several right-hand sides.
    pub solves: usize,
    /// Factorisations that found the matrix singular.
    pub singular: usize,
    /// Iterative refinement steps over all solves.
    pub refinement_steps: usize,
    /// Time in analyses.
    pub analysis_time: Duration,
    /// Time in factorisations.
    pub factorization_time: Duration,
    /// Time in solves.
    pub solve_time: Duration,
}

thread_local! {
    static STATISTICS: Cell<Statistics> = Cell::new(Statistics::default());
}

/// What a [`reusing_analyses`] scope keeps.
#[derive(Default)]
struct Kept {
    /// The analyses of the scope's patterns, most recent last.
    analyses: Vec<std::sync::Arc<crate::ldl::Analysis>>,
    /// Solvers released in the scope, without a factorisation: their
    /// storage serves the next solver on the same analysis.
    spares: Vec<KktSolver>,
}

thread_local! {
    /// What [`reusing_analyses`] keeps on this thread (`None` outside it).
    static REUSE: RefCell<Option<Kept>> = const { RefCell::new(None) };
}

/// Patterns of at most this many entries are analysed on the calling
/// thread: their analysis is over long before a stop must be honoured
/// (0.5 s; 2 ms for the paper task's 12862 entries on a slow day, about 20
/// ms at this size), and a worker thread that can be abandoned cost its
/// start and the values' copy on every solve.
const INLINE_ANALYSIS_ENTRIES: usize = 100_000;

/// Analyses kept per scope: a closed loop's horizon problems have one or two patterns.
const KEPT_ANALYSES: usize = 4;

/// Run `f` with the analyses of this thread's solves kept and reused: a
/// phase 11 whose pattern equals one analysed earlier in the scope takes that
/// analysis (ordering and supernodes) instead of analysing again.
///
/// For a sequence of solves of one problem shape, such as the horizon
/// problems of a receding-horizon controller (one IPOPT solve per control
/// step). The results stay a function of the sequence alone, since the
/// analysis reused is that of the scope's first matrix with the pattern
/// (the pairing of zero-diagonal rows uses its values): the same on any
/// thread, and for any other scopes running at the same time. Scopes nest;
/// the inner one starts empty.
pub fn reusing_analyses<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Kept>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let outer = self.0.take();
            REUSE.with(|r| *r.borrow_mut() = outer);
        }
    }
    let _restore = Restore(REUSE.with(|r| r.borrow_mut().replace(Kept::default())));
    f()
}

/// A solver on an analysis kept by the current scope whose pattern `is`,
/// if any (with the storage of one released earlier on it, if any).
fn reused_analysis(is: impl Fn(&LowerPattern) -> bool) -> Option<KktSolver> {
    REUSE.with(|r| {
        let mut kept = r.borrow_mut();
        let kept = kept.as_mut()?;
        let found = kept.analyses.iter().rev().find(|a| is(&a.pattern))?.clone();
        Some(match kept.spares.iter().position(|s| s.is_on(&found)) {
            Some(i) => kept.spares.swap_remove(i),
            None => KktSolver::from_analysis(found),
        })
    })
}

/// Keep `solver`'s analysis in the current scope, if there is one.
fn keep_analysis(solver: &KktSolver) {
    REUSE.with(|r| {
        if let Some(kept) = r.borrow_mut().as_mut() {
            if kept.analyses.len() == KEPT_ANALYSES {
                let dropped = kept.analyses.remove(0);
                kept.spares.retain(|s| !s.is_on(&dropped));
            }
            kept.analyses.push(solver.analysis());
        }
    });
}

/// Keep a released solver's storage in the current scope when its analysis
/// is kept there; otherwise it is freed. Never panics (it runs while
/// IPOPT frees its solver, and after this thread's locals are gone).
fn keep_spare(solver: KktSolver) {
    let _ = REUSE.try_with(|r| {
        if let Ok(mut kept) = r.try_borrow_mut() {
            if let Some(kept) = kept.as_mut() {
                if kept.analyses.iter().any(|a| solver.is_on(a))
                    && kept.spares.len() < KEPT_ANALYSES
                {
                    kept.spares.push(solver.recycled());
                }
            }
        }
    });
}

/// This thread's [`Statistics`] since the last [`reset_thread_statistics`].
pub fn thread_statistics() -> Statistics {
    STATISTICS.with(|s| s.get())
}

/// Resets this thread's [`Statistics`].
pub fn reset_thread_statistics() {
    STATISTICS.with(|s| s.set(Statistics::default()));
}

fn record(update: impl FnOnce(&mut Statistics)) {
    STATISTICS.with(|s| {
        let mut value = s.get();
        update(&mut value);
        s.set(value);
    });
}

/// The state behind `pt[0]`.
struct Handle {
    solver: KktSolver,
}

/// Pardiso's `pardisoinit`: clears the handle `pt` (64 pointers, which may be
/// uninitialised memory), `iparm` and `dparm`.
///
/// # Safety
/// `pt` points to 64 writable pointers, `iparm` to 64 writable ints and
/// `dparm` to 64 writable doubles (or is null); `error` is writable or null.
pub unsafe extern "C" fn pardisoinit(
    pt: *mut c_void,
    mtype: *const c_int,
    solver: *const c_int,
    iparm: *mut c_int,
    dparm: *mut f64,
    error: *mut c_int,
) {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if pt.is_null() || iparm.is_null() || mtype.is_null() {
            return error::INPUT;
        }
        // SAFETY: the caller provides 64 pointers at `pt`, 64 ints at `iparm`, 64 doubles at `dparm`.
        unsafe {
            std::ptr::write_bytes(pt.cast::<*mut c_void>(), 0, PT_LEN);
            std::ptr::write_bytes(iparm, 0, iparm::LEN);
            if !dparm.is_null() {
                std::ptr::write_bytes(dparm, 0, DPARM_LEN);
            }
            *iparm.add(iparm::OVERWRITE_RHS) = 1;
        }
        // SAFETY: checked non-null above.
        let mtype = unsafe { *mtype };
        // Only the direct solver (0) exists here, for real symmetric matrices.
        let direct = solver.is_null() || unsafe { *solver } == 0;
        if !matches!(mtype, -2 | 2) || !direct {
            return error::INPUT;
        }
        error::NONE
    }));
    if !error.is_null() {
        // SAFETY: non-null, writable by contract.
        unsafe { *error = outcome.unwrap_or(error::INTERNAL) };
    }
}

/// Pardiso's `pardiso` (see the module documentation for what is supported).
///
/// # Safety
/// The pointers follow Pardiso's contract: `pt` is the array cleared by
/// [`pardisoinit`] and not shared between threads during a call; `ia` has
/// `n + 1` entries and `ja`, `a` have `ia[n] − 1` each; `b` and `x` have
/// `n · nrhs` entries; `iparm` has 64. Pointers a phase does not use may be
/// null or dangling.
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn pardiso(
    pt: *mut *mut c_void,
    maxfct: *const c_int,
    mnum: *const c_int,
    mtype: *const c_int,
    phase: *const c_int,
    n: *const c_int,
    a: *const f64,
    ia: *const c_int,
    ja: *const c_int,
    _perm: *const c_int,
    nrhs: *const c_int,
    iparm: *mut c_int,
    msglvl: *const c_int,
    b: *mut f64,
    x: *mut f64,
    error: *mut c_int,
    _dparm: *mut f64,
) {
    let call = Call {
        pt,
        maxfct,
        mnum,
        mtype,
        phase,
        n,
        a,
        ia,
        ja,
        nrhs,
        iparm,
        msglvl,
        b,
        x,
    };
    // SAFETY: forwarded contract.
    let outcome = catch_unwind(AssertUnwindSafe(|| unsafe { call.run() }));
    let code = match outcome {
        Ok(Ok(())) => error::NONE,
        Ok(Err(code)) => code,
        Err(_) => error::INTERNAL,
    };
    if !error.is_null() {
        // SAFETY: non-null, writable by contract.
        unsafe { *error = code };
    }
}

/// The arguments of one `pardiso` call.
struct Call {
    pt: *mut *mut c_void,
    maxfct: *const c_int,
    mnum: *const c_int,
    mtype: *const c_int,
    phase: *const c_int,
    n: *const c_int,
    a: *const f64,
    ia: *const c_int,
    ja: *const c_int,
    nrhs: *const c_int,
    iparm: *mut c_int,
    msglvl: *const c_int,
    b: *mut f64,
    x: *mut f64,
}

/// Reads a scalar argument that must be present.
///
/// # Safety
/// `p` is null or readable.
unsafe fn read(p: *const c_int) -> Result<c_int, c_int> {
    if p.is_null() {
        Err(error::INPUT)
    } else {
        // SAFETY: non-null and readable by contract.
        Ok(unsafe { *p })
    }
}

thread_local! {
    /// What the last phase on this thread could not allocate, until taken.
    static OUT_OF_MEMORY: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// What a phase on this thread could not allocate since the last call (the
/// buffer and its size), if anything: Pardiso's error code −2 says only
/// "not enough memory" to IPOPT, which then ends the solve as an error in
/// the step computation. The `ipopt` crate takes it after every solve.
pub fn take_out_of_memory() -> Option<String> {
    OUT_OF_MEMORY
        .try_with(|m| m.borrow_mut().take())
        .ok()
        .flatten()
}

fn kkt_code(e: &KktError) -> c_int {
    match e {
        KktError::Pattern(_) | KktError::Values(_) | KktError::Order(_) => error::INPUT,
        KktError::OutOfMemory(what) => {
            let _ = OUT_OF_MEMORY.try_with(|m| *m.borrow_mut() = Some(what.clone()));
            error::MEMORY
        }
        KktError::Internal(_) | KktError::Interrupted => error::INTERNAL,
    }
}

impl Call {
    /// # Safety
    /// As for [`pardiso`].
    unsafe fn run(&self) -> Result<(), c_int> {
        // SAFETY: scalar pointers are null or readable by contract.
        let (maxfct, mnum, mtype, phase) = unsafe {
            (
                read(self.maxfct)?,
                read(self.mnum)?,
                read(self.mtype)?,
                read(self.phase)?,
            )
        };
        if self.pt.is_null() || self.iparm.is_null() {
            return Err(error::INPUT);
        }
        if maxfct != 1 || mnum != 1 || !matches!(mtype, -2 | 2) {
            return Err(error::INPUT);
        }
        // SAFETY: null or readable.
        let msglvl = if self.msglvl.is_null() {
            0
        } else {
            unsafe { *self.msglvl }
        };
        let verbose = msglvl > 0;
        match phase {
            -1 | 0 => {
                if verbose && phase == -1 {
                    let s = thread_statistics();
                    eprintln!(
                        "ipopt-kkt: this thread so far: {} analyses ({:.1} ms), {} factorisations ({:.1} ms), \
                         {} solves ({:.1} ms, {} refinement steps)",
                        s.analyses,
                        s.analysis_time.as_secs_f64() * 1e3,
                        s.factorizations,
                        s.factorization_time.as_secs_f64() * 1e3,
                        s.solves,
                        s.solve_time.as_secs_f64() * 1e3,
                        s.refinement_steps
                    );
                }
                // Phase 0 (release the numeric factor) keeps it: the next
                // phase 2 reuses its storage.
                if phase == -1 {
                    // SAFETY: pt[0] is null or a Box<Handle> leaked by an earlier analysis.
                    unsafe { self.release() };
                }
                return Ok(());
            }
            11 | 12 | 13 | 22 | 23 | 33 => {}
            _ => return Err(error::INPUT),
        }
        let (first, last) = (phase / 10, phase % 10);
        // SAFETY: scalar pointer, null or readable.
        let n = usize::try_from(unsafe { read(self.n)? }).map_err(|_| error::INPUT)?;
        if first == 1 {
            // A pattern a kept analysis has, as IPOPT passes it (each solve
            // of a receding horizon): no conversion, and no checks beyond
            // the comparison (a kept pattern passed them).
            if self.a.is_null() {
                return Err(error::INPUT);
            }
            // SAFETY: ia has n + 1 entries, ja ia[n] − 1 (contract).
            let as_is = unsafe { self.raw_pattern(n) }
                .and_then(|(ia, ja)| reused_analysis(|p| p.matches_one_based(ia, ja)));
            let solver = match as_is {
                Some(solver) => solver,
                // SAFETY: as above, and a as many entries as the pattern.
                None => unsafe { self.analyse(n)? },
            };
            if verbose {
                eprintln!(
                    "ipopt-kkt: analysis of order {n}, {} entries in L",
                    solver.factor_nnz()
                );
            }
            // SAFETY: as in `release`; then pt[0] owns the new handle.
            unsafe {
                self.release();
                *self.pt = Box::into_raw(Box::new(Handle { solver })).cast();
            }
        }
        // SAFETY: pt[0] is null or our live Box<Handle>, used by this thread only.
        let handle = unsafe { self.pt.read().cast::<Handle>().as_mut() }.ok_or(error::INPUT)?;
        if handle.solver.pattern().order() != n {
            return Err(error::INPUT);
        }
        if first <= 2 && last >= 2 {
            // SAFETY: a has as many entries as the analysed pattern (contract).
            unsafe { self.factorize(handle, msglvl)? };
        }
        if last == 3 {
            // SAFETY: b (and x) have n · nrhs entries (contract).
            unsafe { self.solve(handle, n)? };
        }
        Ok(())
    }

    /// Frees the handle behind `pt[0]`, if any.
    ///
    /// # Safety
    /// `pt[0]` is null or a `Box<Handle>` from [`Call::run`].
    unsafe fn release(&self) {
        // SAFETY: by contract pt[0] is null or ours; it is nulled so it is freed once.
        unsafe {
            let raw = self.pt.read().cast::<Handle>();
            if !raw.is_null() {
                keep_spare(Box::from_raw(raw).solver);
                *self.pt = std::ptr::null_mut();
            }
        }
    }

    /// Reads IPOPT's 1-based upper CSR (which is the 0-based lower CSC of the same matrix).
    ///
    /// # Safety
    /// `ia` has `n + 1` entries and `ja` `ia[n] − 1`.
    unsafe fn pattern(&self, n: usize) -> Result<LowerPattern, c_int> {
        if self.ia.is_null() || self.ja.is_null() {
            return Err(error::INPUT);
        }
        // SAFETY: n + 1 readable entries (contract).
        let ia = unsafe { std::slice::from_raw_parts(self.ia, n + 1) };
        let to_zero_based = |v: c_int| {
            usize::try_from(v)
                .ok()
                .and_then(|v| v.checked_sub(1))
                .ok_or(error::INPUT)
        };
        let col_ptr = ia
            .iter()
            .map(|&v| to_zero_based(v))
            .collect::<Result<Vec<_>, _>>()?;
        let nnz = col_ptr[n];
        if col_ptr.windows(2).any(|w| w[1] < w[0]) {
            return Err(error::INPUT);
        }
        // SAFETY: ia[n] − 1 readable entries (contract), non-negative as checked.
        let ja = unsafe { std::slice::from_raw_parts(self.ja, nnz) };
        let row_idx = ja
            .iter()
            .map(|&v| to_zero_based(v))
            .collect::<Result<Vec<_>, _>>()?;
        LowerPattern::new(n, col_ptr, row_idx).map_err(|e| kkt_code(&e))
    }

    /// IPOPT's `ia`, `ja` as they are, when readable.
    ///
    /// # Safety
    /// As for [`Call::pattern`].
    unsafe fn raw_pattern(&self, n: usize) -> Option<(&[c_int], &[c_int])> {
        if self.ia.is_null() || self.ja.is_null() {
            return None;
        }
        // SAFETY: n + 1 readable entries (contract).
        let ia = unsafe { std::slice::from_raw_parts(self.ia, n + 1) };
        let nnz = usize::try_from(ia[n]).ok()?.checked_sub(1)?;
        // SAFETY: ia[n] − 1 readable entries (contract).
        Some((ia, unsafe { std::slice::from_raw_parts(self.ja, nnz) }))
    }

    /// The analysis (phase 1) of IPOPT's pattern: a kept one of the same
    /// pattern, or a new one.
    ///
    /// # Safety
    /// As for [`Call::pattern`]; `a` has as many entries as the pattern.
    unsafe fn analyse(&self, n: usize) -> Result<KktSolver, c_int> {
        // SAFETY: ia has n + 1 entries, ja ia[n] − 1 (contract).
        let pattern = unsafe { self.pattern(n)? };
        if self.a.is_null() {
            return Err(error::INPUT);
        }
        // SAFETY: a has as many entries as the pattern (contract).
        let values = unsafe { std::slice::from_raw_parts(self.a, pattern.nnz()) };
        let start = Instant::now();
        let solver = match reused_analysis(|p| *p == pattern) {
            Some(solver) => solver,
            None => {
                let solver = if pattern.nnz() <= INLINE_ANALYSIS_ENTRIES {
                    KktSolver::analyse(pattern, values)
                } else {
                    let values = values.to_vec();
                    crate::interrupt::abandonable(move || KktSolver::analyse(pattern, &values))
                }
                .map_err(|e| kkt_code(&e))?;
                keep_analysis(&solver);
                record(|s| {
                    s.analyses += 1;
                    s.analysis_time += start.elapsed();
                });
                solver
            }
        };
        Ok(solver)
    }

    /// # Safety
    /// `a` has as many entries as the analysed pattern.
    unsafe fn factorize(&self, handle: &mut Handle, msglvl: c_int) -> Result<(), c_int> {
        let verbose = msglvl > 0;
        if self.a.is_null() {
            return Err(error::INPUT);
        }
        // SAFETY: nnz readable entries (contract).
        let values = unsafe { std::slice::from_raw_parts(self.a, handle.solver.pattern().nnz()) };
        if msglvl >= 2 {
            dump_matrix(handle.solver.pattern(), values);
        }
        let start = Instant::now();
        // IPOPT's solves are unrefined (it refines its own system).
        let result = handle.solver.factorize_for_unrefined_solves(values);
        let elapsed = start.elapsed();
        let inertia = result.map_err(|e| kkt_code(&e))?;
        let singular = inertia.zero > 0;
        record(|s| {
            s.factorizations += 1;
            s.factorization_time += elapsed;
            s.singular += usize::from(singular);
        });
        if verbose {
            eprintln!(
                "ipopt-kkt: factorisation: {} positive, {} negative, {} zero eigenvalues ({} delayed pivots, {:.3} ms)",
                inertia.positive,
                inertia.negative,
                inertia.zero,
                handle.solver.delayed_pivots(),
                elapsed.as_secs_f64() * 1e3
            );
        }
        let as_int = |v: usize| c_int::try_from(v).unwrap_or(c_int::MAX);
        // SAFETY: iparm has 64 writable entries (contract).
        unsafe {
            *self.iparm.add(iparm::POSITIVE_EIGENVALUES) = as_int(inertia.positive);
            *self.iparm.add(iparm::NEGATIVE_EIGENVALUES) = as_int(inertia.negative);
            *self.iparm.add(iparm::PERTURBED_PIVOTS) = 0;
        }
        if singular {
            Err(error::ZERO_PIVOT)
        } else {
            Ok(())
        }
    }

    /// # Safety
    /// `b` (and `x` unless the solution overwrites `b`) have `n · nrhs` entries.
    unsafe fn solve(&self, handle: &mut Handle, n: usize) -> Result<(), c_int> {
        // SAFETY: scalar pointer, null or readable.
        let nrhs = usize::try_from(unsafe { read(self.nrhs)? }).map_err(|_| error::INPUT)?;
        // SAFETY: iparm has 64 entries.
        let overwrite = unsafe { *self.iparm.add(iparm::OVERWRITE_RHS) } != 0;
        let len = n.checked_mul(nrhs).ok_or(error::INPUT)?;
        if len == 0 {
            return Ok(());
        }
        if self.b.is_null() || (!overwrite && self.x.is_null()) {
            return Err(error::INPUT);
        }
        // SAFETY: b has n · nrhs entries (contract).
        let b = unsafe { std::slice::from_raw_parts_mut(self.b, len) };
        let start = Instant::now();
        // IPOPT computes the residual of its full system after every solve
        // and refines it (`residual_ratio_max`): no second check here.
        let result = if overwrite {
            handle.solver.solve_in_place_with(b, Refinement::None)
        } else {
            // SAFETY: x has n · nrhs entries (contract) and does not overlap b.
            let x = unsafe { std::slice::from_raw_parts_mut(self.x, len) };
            x.copy_from_slice(b);
            handle.solver.solve_in_place_with(x, Refinement::None)
        };
        let elapsed = start.elapsed();
        let report = result.map_err(|e| kkt_code(&e))?;
        record(|s| {
            s.solves += 1;
            s.solve_time += elapsed;
            s.refinement_steps += report.refinement_steps;
        });
        // SAFETY: iparm has 64 entries.
        unsafe {
            *self.iparm.add(iparm::REFINEMENT_STEPS) =
                c_int::try_from(report.refinement_steps).unwrap_or(c_int::MAX);
        }
        Ok(())
    }
}

/// With `msglvl ≥ 2` (IPOPT's option `pardiso_msglvl`), every matrix to
/// factorise is written to `ipopt-kkt-<pid>-<count>.iajaa` in the working
/// directory, in the format of IPOPT's own `IPOPT_WRITE_MAT` dumps (which
/// `examples/kkt_dump.rs` reads), for offline diagnosis.
fn dump_matrix(pattern: &LowerPattern, values: &[f64]) {
    use std::io::Write;
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, Ordering::Relaxed);
    let name = format!("ipopt-kkt-{}-{k:04}.iajaa", std::process::id());
    let (col_ptr, row_idx) = pattern.arrays();
    let mut text = format!("{}\n{}\n", pattern.order(), pattern.nnz());
    for p in col_ptr {
        text += &format!("{}\n", p + 1);
    }
    for i in row_idx {
        text += &format!("{}\n", i + 1);
    }
    for v in values {
        text += &format!("{v:32.24e}\n");
    }
    // The right-hand side is unknown at factorisation time: zeros.
    for _ in 0..pattern.order() {
        text += "0\n";
    }
    match std::fs::File::create(&name).and_then(|mut f| f.write_all(text.as_bytes())) {
        Ok(()) => eprintln!("ipopt-kkt: matrix written to {name}"),
        Err(e) => eprintln!("ipopt-kkt: could not write {name}: {e}"),
    }
}
