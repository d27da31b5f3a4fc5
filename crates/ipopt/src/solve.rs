//! One solve: validate, create the IPOPT problem, set the options, run, collect.

use crate::callbacks::{self, Intermediate, State};
use crate::definition::Definition;
use crate::options::{OptionValue, OUTPUT_FILE_PRINT_LEVEL};
use crate::{
    ConstrainedProblem, HessianApproximation, IterationInfo, Options, Solution, SolveError,
    SolveStatus,
};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr::NonNull;
use std::sync::Mutex;
use std::time::Instant;

/// Serialises solves with linear solvers that are not thread-safe: Debian's
/// sequential MUMPS has global state that makes concurrent solves crash (seen
/// as "PB allocation in DMUMPS_LOAD_INIT"). The built-in solver keeps its state
/// per factorisation and runs without it.
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

thread_local! {
    /// Set while this thread is inside `IpoptSolve`: a nested solve from a
    /// callback would deadlock on `IPOPT_LOCK` (and IPOPT is not reentrant).
    static IN_SOLVE: Cell<bool> = const { Cell::new(false) };
}

/// Clears `IN_SOLVE` however the solve ends.
struct InSolve;

impl InSolve {
    fn enter() -> InSolve {
        IN_SOLVE.with(|f| f.set(true));
        InSolve
    }
}

impl Drop for InSolve {
    fn drop(&mut self) {
        IN_SOLVE.with(|f| f.set(false));
    }
}

/// Owns an `IpoptProblem`; frees it exactly once.
struct ProblemHandle(NonNull<ipopt_sys::IpoptProblemInfo>);

impl Drop for ProblemHandle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from CreateIpoptProblem and is freed only here.
        unsafe { ipopt_sys::FreeIpoptProblem(self.0.as_ptr()) }
    }
}

impl ProblemHandle {
    fn raw(&self) -> ipopt_sys::IpoptProblem {
        self.0.as_ptr()
    }

    /// Sets one option; IPOPT answers `false` for an unknown name or a bad value.
    fn set(&self, name: &str, value: &OptionValue) -> Result<(), SolveError> {
        let invalid = |reason| SolveError::InvalidOption {
            name: name.to_string(),
            value: value.to_string(),
            reason,
        };
        let key = CString::new(name).map_err(|_| invalid("the name contains a NUL byte"))?;
        // SAFETY: the problem is live; IPOPT copies the strings and does not write to them.
        let ok = unsafe {
            match value {
                OptionValue::Str(s) => {
                    let val = CString::new(s.as_str())
                        .map_err(|_| invalid("the value contains a NUL byte"))?;
                    ipopt_sys::AddIpoptStrOption(
                        self.raw(),
                        key.as_ptr().cast_mut(),
                        val.as_ptr().cast_mut(),
                    )
                }
                OptionValue::Num(v) => {
                    ipopt_sys::AddIpoptNumOption(self.raw(), key.as_ptr().cast_mut(), *v)
                }
                OptionValue::Int(v) => {
                    ipopt_sys::AddIpoptIntOption(self.raw(), key.as_ptr().cast_mut(), *v)
                }
            }
        };
        if ok != 0 {
            Ok(())
        } else {
            Err(invalid("unknown name, wrong type or value out of range"))
        }
    }
}

/// Creates the IPOPT problem for `P` from its checked definition.
fn create_problem<P: ConstrainedProblem>(
    def: &mut Definition,
) -> Result<ProblemHandle, SolveError> {
    // In range: checked by Definition::read.
    let as_index = |v: usize| v as ipopt_sys::Index;
    // SAFETY: the bound arrays have lengths n and m (copied by IPOPT); the
    // callbacks are the generic functions of `callbacks` for this P.
    let raw = unsafe {
        ipopt_sys::CreateIpoptProblem(
            as_index(def.n),
            def.x_l.as_mut_ptr(),
            def.x_u.as_mut_ptr(),
            as_index(def.m),
            def.g_l.as_mut_ptr(),
            def.g_u.as_mut_ptr(),
            as_index(def.jac_rows.len()),
            as_index(def.hess_rows.len()),
            0, // C-style (zero-based) indices
            Some(callbacks::eval_f::<P>),
            Some(callbacks::eval_g::<P>),
            Some(callbacks::eval_grad_f::<P>),
            Some(callbacks::eval_jac_g::<P>),
            Some(callbacks::eval_h::<P>),
        )
    };
    Ok(ProblemHandle(
        NonNull::new(raw).ok_or(SolveError::CreateFailed)?,
    ))
}

impl ProblemHandle {
    /// Sets every option and opens the output file, if any.
    fn configure(&self, options: &Options) -> Result<(), SolveError> {
        for (name, value) in options.ipopt_options() {
            self.set(&name, &value)?;
        }
        if let Some(path) = options.output_path() {
            let shown = path.display().to_string();
            let invalid = |reason| SolveError::InvalidOption {
                name: "output_file".into(),
                value: shown.clone(),
                reason,
            };
            let c_path = path
                .to_str()
                .and_then(|s| CString::new(s).ok())
                .ok_or_else(|| invalid("the path is not UTF-8 or contains a NUL byte"))?;
            // SAFETY: live problem; IPOPT copies the name.
            let ok = unsafe {
                ipopt_sys::OpenIpoptOutputFile(
                    self.raw(),
                    c_path.as_ptr().cast_mut(),
                    OUTPUT_FILE_PRINT_LEVEL,
                )
            };
            if ok == 0 {
                return Err(invalid("IPOPT could not open the file"));
            }
        }
        Ok(())
    }
}

/// Solves `problem` with IPOPT.
///
/// `intermediate` is called once per iteration with the iteration's
/// [`IterationInfo`]; returning `false` stops the solve with
/// [`SolveStatus::UserRequestedStop`].
///
/// Sizes, bounds, the starting point and the sparsity structures are checked
/// before IPOPT is called ([`SolveError::InvalidSizes`]). A panic in any
/// callback is caught, stops the solve and gives [`SolveError::CallbackPanicked`].
/// An evaluation that returns `false` or a NaN/infinity is reported to IPOPT as
/// failed (it usually shortens the step) and recorded in
/// [`Solution::failed_callback`]. Any other outcome, converged or not, is an
/// `Ok(Solution)`: look at [`Solution::status`].
///
/// The problem's set-up methods (`bounds`, `initial_point`, the structures, ...)
/// are called before IPOPT starts, outside any FFI: a panic there propagates
/// to the caller as usual.
///
/// Solves with the built-in linear solver (the default) run in parallel when
/// called from several threads; solves with any other linear solver run one
/// after the other (MUMPS is not thread-safe).
///
/// # Panics
/// When called from inside one of its own callbacks (IPOPT is not reentrant);
/// that panic is caught like any other and ends the outer solve with
/// [`SolveError::CallbackPanicked`].
pub fn solve<P: ConstrainedProblem>(
    problem: &mut P,
    options: &Options,
    intermediate: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Solution, SolveError> {
    if IN_SOLVE.with(|f| f.get()) {
        panic!("ipopt::solve called from inside an IPOPT callback: IPOPT is not reentrant");
    }
    let exact_hessian = options.hessian() == HessianApproximation::Exact;
    let mut def = Definition::read(problem, exact_hessian)?;

    let linear_solver = options.linear_solver_choice();
    if linear_solver == crate::LinearSolver::Builtin {
        ipopt_kkt::install()?;
    }
    // No panic can happen while it is held (callbacks catch theirs), so poisoning is moot.
    let _serial = (!linear_solver.is_thread_safe()).then(|| {
        IPOPT_LOCK
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    });
    let _in_solve = InSolve::enter();

    let handle = create_problem::<P>(&mut def)?;
    handle.configure(options)?;
    // Always installed: it counts iterations and stops the solve after a panic.
    // SAFETY: live problem.
    unsafe { ipopt_sys::SetIntermediateCallback(handle.raw(), Some(callbacks::intermediate::<P>)) };

    let (n, m) = (def.n, def.m);
    let mut x = std::mem::take(&mut def.x0);
    let mut g = vec![0.0; m];
    let mut objective = f64::NAN;
    let mut lambda = std::mem::take(&mut def.lambda);
    let mut z_l = std::mem::take(&mut def.z_l);
    let mut z_u = std::mem::take(&mut def.z_u);
    let mut state = State {
        problem,
        intermediate: intermediate.map(|f| f as Intermediate<'_>),
        n,
        m,
        jac_rows: std::mem::take(&mut def.jac_rows),
        jac_cols: std::mem::take(&mut def.jac_cols),
        hess_rows: std::mem::take(&mut def.hess_rows),
        hess_cols: std::mem::take(&mut def.hess_cols),
        exact_hessian,
        function_time: Default::default(),
        iterations: 0,
        failure: None,
        failures: 0,
        panic: None,
    };

    let start = Instant::now();
    // SAFETY: x, z_l, z_u have length n, g and lambda length m; `state` outlives
    // the call and is only touched by the callbacks during it.
    let code = unsafe {
        ipopt_sys::IpoptSolve(
            handle.raw(),
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut objective,
            lambda.as_mut_ptr(),
            z_l.as_mut_ptr(),
            z_u.as_mut_ptr(),
            (&mut state as *mut State<'_, P>).cast(),
        )
    };
    let wall_time = start.elapsed();
    drop(handle);

    let failed_callback = state.failure.map(|mut f| {
        f.occurrences = state.failures;
        f
    });
    let solution = Solution {
        status: SolveStatus::from_code(code),
        x,
        z_l,
        z_u,
        lambda,
        g,
        objective,
        iterations: state.iterations,
        wall_time,
        function_time: state.function_time,
        failed_callback,
    };
    match state.panic {
        Some((callback, message)) => Err(SolveError::CallbackPanicked {
            callback,
            message,
            solution: Box::new(solution),
        }),
        None => Ok(solution),
    }
}
