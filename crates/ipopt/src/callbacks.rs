//! The `extern "C"` callbacks IPOPT calls, and the state they share.
//!
//! Every call into user code runs under `catch_unwind`: a panic is recorded
//! and reported to IPOPT as a failed evaluation, after which no user code is
//! called again and the intermediate callback stops the solve. Nothing can
//! unwind into IPOPT's C++.

use crate::solution::{CallbackFailure, FailureKind, IterationInfo};
use crate::ConstrainedProblem;
use ipopt_sys::{Bool, Index, Number, UserDataPtr};
use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

const TRUE: Bool = 1;
const FALSE: Bool = 0;

/// The user's intermediate callback.
pub(crate) type Intermediate<'a> = &'a mut dyn FnMut(&IterationInfo) -> bool;

/// What the callbacks share during one solve; IPOPT hands it back as `user_data`.
pub(crate) struct State<'a, P> {
    pub problem: &'a mut P,
    pub intermediate: Option<Intermediate<'a>>,
    pub n: usize,
    pub m: usize,
    pub jac_rows: Vec<i32>,
    pub jac_cols: Vec<i32>,
    pub hess_rows: Vec<i32>,
    pub hess_cols: Vec<i32>,
    pub exact_hessian: bool,
    pub function_time: Duration,
    pub iterations: usize,
    pub failure: Option<CallbackFailure>,
    pub failures: usize,
    /// The first panic: the callback's name and the payload's message.
    pub panic: Option<(&'static str, String)>,
}

/// The message of a panic payload (`&str` or `String`, as `panic!` makes them).
fn payload_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

/// Drops a panic payload without letting a panicking `Drop` escape.
fn drop_payload(payload: Box<dyn Any + Send>) {
    if let Err(again) = catch_unwind(AssertUnwindSafe(move || drop(payload))) {
        std::mem::forget(again);
    }
}

/// The first non-finite entry.
fn first_non_finite(v: &[f64]) -> Result<(), FailureKind> {
    // One branch-free pass (an or of compares, in vector registers) in the
    // usual case, not a compare and branch per entry: every callback's
    // output is checked.
    if !v.iter().fold(false, |any, x| any | !x.is_finite()) {
        return Ok(());
    }
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(FailureKind::NonFinite {
            index,
            value: v[index],
        }),
    }
}

fn returned(ok: bool) -> Result<(), FailureKind> {
    if ok {
        Ok(())
    } else {
        Err(FailureKind::ReturnedFalse)
    }
}

/// A slice from IPOPT's pointer; empty when `len` is 0 (IPOPT may pass NULL then).
///
/// # Safety
/// For `len > 0`, `ptr` must be valid for `len` reads for the returned lifetime.
unsafe fn input<'s>(ptr: *const Number, len: usize) -> &'s [f64] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: the caller's promise: `ptr` is valid for `len` reads.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// Like [`input`], writable.
///
/// # Safety
/// For `len > 0`, `ptr` must be valid for `len` writes and not aliased.
unsafe fn output<'s, T>(ptr: *mut T, len: usize) -> &'s mut [T] {
    if len == 0 || ptr.is_null() {
        &mut []
    } else {
        // SAFETY: the caller's promise: `ptr` is valid for `len` writes, unaliased.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }
}

impl<P: ConstrainedProblem> State<'_, P> {
    /// Runs one evaluation of user code, timed, under `catch_unwind`.
    fn evaluate(
        &mut self,
        callback: &'static str,
        body: impl FnOnce(&mut P) -> Result<(), FailureKind>,
    ) -> Bool {
        if self.panic.is_some() {
            // The problem may be half-updated: never call into it again.
            return FALSE;
        }
        let start = Instant::now();
        let problem = &mut *self.problem;
        let outcome = catch_unwind(AssertUnwindSafe(move || body(problem)));
        self.function_time += start.elapsed();
        match outcome {
            Ok(Ok(())) => TRUE,
            Ok(Err(kind)) => {
                self.failures += 1;
                if self.failure.is_none() {
                    self.failure = Some(CallbackFailure {
                        callback,
                        kind,
                        iteration: self.iterations,
                        occurrences: 0,
                    });
                }
                FALSE
            }
            Err(payload) => {
                self.panic = Some((callback, payload_message(&*payload)));
                drop_payload(payload);
                FALSE
            }
        }
    }
}

/// # Safety
/// `user_data` must be the `State<P>` that [`crate::solve`] passed to `IpoptSolve`.
unsafe fn state<'s, P>(user_data: UserDataPtr) -> &'s mut State<'s, P> {
    // SAFETY: the caller's promise: `user_data` points at a live `State<P>`.
    unsafe { &mut *(user_data as *mut State<'s, P>) }
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
pub(crate) unsafe extern "C" fn eval_f<P: ConstrainedProblem>(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_value: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    // SAFETY: IPOPT's arrays have the lengths `solve` gave it (n, m, the nonzeros).
    let x = unsafe { input(x, s.n) };
    let obj = unsafe { output(obj_value, 1) };
    s.evaluate("eval_f", |p| {
        returned(p.objective(x, new_x != 0, &mut obj[0]))?;
        first_non_finite(obj)
    })
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
pub(crate) unsafe extern "C" fn eval_grad_f<P: ConstrainedProblem>(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    grad_f: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    // SAFETY: IPOPT's arrays have the lengths `solve` gave it (n, m, the nonzeros).
    let x = unsafe { input(x, s.n) };
    let grad = unsafe { output(grad_f, s.n) };
    s.evaluate("eval_grad_f", |p| {
        returned(p.objective_grad(x, new_x != 0, grad))?;
        first_non_finite(grad)
    })
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
pub(crate) unsafe extern "C" fn eval_g<P: ConstrainedProblem>(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    _m: Index,
    g: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    // SAFETY: IPOPT's arrays have the lengths `solve` gave it (n, m, the nonzeros).
    let x = unsafe { input(x, s.n) };
    let g = unsafe { output(g, s.m) };
    s.evaluate("eval_g", |p| {
        returned(p.constraint(x, new_x != 0, g))?;
        first_non_finite(g)
    })
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
pub(crate) unsafe extern "C" fn eval_jac_g<P: ConstrainedProblem>(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    _m: Index,
    _nele_jac: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    let nnz = s.jac_rows.len();
    if values.is_null() {
        // Structure: the copy validated before the solve.
        // SAFETY: IPOPT's arrays have the lengths `solve` gave it (n, m, the nonzeros).
        unsafe { output(i_row, nnz) }.copy_from_slice(&s.jac_rows);
        unsafe { output(j_col, nnz) }.copy_from_slice(&s.jac_cols);
        return TRUE;
    }
    let x = unsafe { input(x, s.n) };
    let vals = unsafe { output(values, nnz) };
    s.evaluate("eval_jac_g", |p| {
        returned(p.constraint_jacobian_values(x, new_x != 0, vals))?;
        first_non_finite(vals)
    })
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
pub(crate) unsafe extern "C" fn eval_h<P: ConstrainedProblem>(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_factor: Number,
    _m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    _nele_hess: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    if !s.exact_hessian {
        // IPOPT approximates the Hessian; it has no business here.
        return FALSE;
    }
    let nnz = s.hess_rows.len();
    if values.is_null() {
        // SAFETY: IPOPT's arrays have the lengths `solve` gave it (n, m, the nonzeros).
        unsafe { output(i_row, nnz) }.copy_from_slice(&s.hess_rows);
        unsafe { output(j_col, nnz) }.copy_from_slice(&s.hess_cols);
        return TRUE;
    }
    let x = unsafe { input(x, s.n) };
    let lambda = unsafe { input(lambda, s.m) };
    let vals = unsafe { output(values, nnz) };
    s.evaluate("eval_h", |p| {
        returned(p.hessian_values(x, new_x != 0, obj_factor, lambda, vals))?;
        first_non_finite(vals)
    })
}

/// # Safety
/// Called by IPOPT alone, with the user data [`crate::solve`] gave it and
/// arrays of the lengths it was given.
#[allow(clippy::too_many_arguments)] // IPOPT's signature
pub(crate) unsafe extern "C" fn intermediate<P: ConstrainedProblem>(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    mu: Number,
    d_norm: Number,
    _regularization_size: Number,
    alpha_du: Number,
    alpha_pr: Number,
    ls_trials: Index,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: IPOPT passes back the user data `solve` gave it: this solve's `State<P>`.
    let s = unsafe { state::<P>(user_data) };
    let iter = usize::try_from(iter_count).unwrap_or(0);
    s.iterations = s.iterations.max(iter);
    if s.panic.is_some() {
        // Stop after a panic: IPOPT then reports the last iterate.
        return FALSE;
    }
    let Some(callback) = s.intermediate.as_mut() else {
        return TRUE;
    };
    let info = IterationInfo {
        iter,
        objective: obj_value,
        inf_pr,
        inf_du,
        mu,
        d_norm,
        alpha_du,
        alpha_pr,
        ls_trials: usize::try_from(ls_trials).unwrap_or(0),
        restoration: alg_mod == ipopt_sys::RestorationPhaseMode as Index,
    };
    match catch_unwind(AssertUnwindSafe(|| callback(&info))) {
        Ok(true) => TRUE,
        Ok(false) => FALSE,
        Err(payload) => {
            s.panic = Some(("intermediate", payload_message(&*payload)));
            drop_payload(payload);
            FALSE
        }
    }
}
