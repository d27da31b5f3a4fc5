//! Solves: validate, set the options, run, collect; a [`Session`] keeps
//! IPOPT's application and structures across solves.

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

/// Owns an `IpoptSession`; frees it exactly once.
struct SessionHandle(NonNull<ipopt_sys::IpoptSessionInfo>);

impl Drop for SessionHandle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from CreateIpoptSession and is freed only here.
        unsafe { ipopt_sys::FreeIpoptSession(self.0.as_ptr()) }
    }
}

impl SessionHandle {
    fn new() -> Result<SessionHandle, SolveError> {
        // SAFETY: no arguments; NULL on failure.
        let raw = unsafe { ipopt_sys::CreateIpoptSession() };
        Ok(SessionHandle(
            NonNull::new(raw).ok_or(SolveError::CreateFailed)?,
        ))
    }

    fn raw(&self) -> ipopt_sys::IpoptSession {
        self.0.as_ptr()
    }

    /// Sets one option; IPOPT answers `false` for an unknown name or a bad value.
    fn set(&self, name: &str, value: &OptionValue) -> Result<(), SolveError> {
        let invalid = |reason| SolveError::InvalidOption {
            name: name.to_string(),
            // For a message: plain where that is short (`3`, not `3e0`).
            value: match value {
                OptionValue::Num(v) if *v == 0.0 || (1e-4..1e15).contains(&v.abs()) => {
                    v.to_string()
                }
                v => v.to_string(),
            },
            reason,
        };
        let key = CString::new(name).map_err(|_| invalid("the name contains a NUL byte"))?;
        // SAFETY: the session is live; IPOPT copies the strings and does not write to them.
        let ok = unsafe {
            match value {
                OptionValue::Str(s) => {
                    let val = CString::new(s.as_str())
                        .map_err(|_| invalid("the value contains a NUL byte"))?;
                    ipopt_sys::AddIpoptSessionStrOption(self.raw(), key.as_ptr(), val.as_ptr())
                }
                OptionValue::Num(v) => {
                    ipopt_sys::AddIpoptSessionNumOption(self.raw(), key.as_ptr(), *v)
                }
                OptionValue::Int(v) => {
                    ipopt_sys::AddIpoptSessionIntOption(self.raw(), key.as_ptr(), *v)
                }
            }
        };
        match ok {
            1 => Ok(()),
            ipopt_sys::IPOPT_SESSION_OPTION_UNKNOWN => {
                Err(invalid("IPOPT has no option of that name"))
            }
            ipopt_sys::IPOPT_SESSION_OPTION_WRONG_TYPE => Err(invalid(match value {
                OptionValue::Str(_) => "it does not take a text",
                OptionValue::Num(_) => "it does not take a number",
                OptionValue::Int(_) => "it does not take an integer",
            })),
            ipopt_sys::IPOPT_SESSION_OPTION_INVALID_VALUE => Err(invalid(match value {
                OptionValue::Str(_) => "not one of its values",
                _ => "out of its range",
            })),
            _ => Err(invalid("unknown name, wrong type or value out of range")),
        }
    }

    /// Replaces every option by `options` and opens the output file, if any.
    fn configure(&self, options: &Options) -> Result<(), SolveError> {
        // SAFETY: live session.
        unsafe { ipopt_sys::ClearIpoptSessionOptions(self.raw()) };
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
            // SAFETY: live session; IPOPT copies the name.
            let ok = unsafe {
                ipopt_sys::OpenIpoptSessionOutputFile(
                    self.raw(),
                    c_path.as_ptr(),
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

/// Options IPOPT reads again on every re-optimisation (in the strategies'
/// `InitializeImpl`, IPOPT 3.11.9): a solve that changes only these keeps
/// the previous solve's structures. Every other option (the linear solver,
/// the barrier strategy, the warm start's initializer, ...) is read when
/// IPOPT builds its algorithm, so a change there sets the solve up afresh.
const RE_READ_OPTIONS: &[&str] = &["max_iter", "mu_init", "max_cpu_time"];

/// What a solve must share with the previous one to re-optimise it:
/// sizes, sparsity patterns, which bounds are finite or fixed (IPOPT keeps
/// its spaces of bounded variables and constraints), and the options that
/// shape the algorithm.
#[derive(PartialEq)]
struct Shape {
    n: usize,
    m: usize,
    jac: (Vec<i32>, Vec<i32>),
    hess: (Vec<i32>, Vec<i32>),
    variable_bounds: Vec<u8>,
    constraint_bounds: Vec<u8>,
    options: Vec<(String, OptionValue)>,
    output_file: Option<std::path::PathBuf>,
}

/// The kind of a bound pair as IPOPT classifies it: bit 0 a lower bound
/// (above `lower_inf`), bit 1 an upper bound (below `upper_inf`), bit 2 the
/// two equal (a fixed variable, an equality).
fn bound_kind(lower: f64, upper: f64, (lower_inf, upper_inf): (f64, f64)) -> u8 {
    u8::from(lower > lower_inf) | u8::from(upper < upper_inf) << 1 | u8::from(lower == upper) << 2
}

/// IPOPT's `nlp_lower_bound_inf` and `nlp_upper_bound_inf` under `options`.
fn bound_infinities(options: &[(String, OptionValue)]) -> (f64, f64) {
    let value = |name: &str, default: f64| {
        options
            .iter()
            .rev()
            .find_map(|(n, v)| match v {
                OptionValue::Num(x) if n == name => Some(*x),
                _ => None,
            })
            .unwrap_or(default)
    };
    (
        value("nlp_lower_bound_inf", -1e19),
        value("nlp_upper_bound_inf", 1e19),
    )
}

impl Shape {
    fn of(def: &Definition, options: &Options) -> Shape {
        let all = options.ipopt_options();
        let infinities = bound_infinities(&all);
        let kinds = |l: &[f64], u: &[f64]| {
            l.iter()
                .zip(u)
                .map(|(&a, &b)| bound_kind(a, b, infinities))
                .collect()
        };
        Shape {
            n: def.n,
            m: def.m,
            jac: (def.jac_rows.clone(), def.jac_cols.clone()),
            hess: (def.hess_rows.clone(), def.hess_cols.clone()),
            variable_bounds: kinds(&def.x_l, &def.x_u),
            constraint_bounds: kinds(&def.g_l, &def.g_u),
            options: all
                .into_iter()
                .filter(|(name, _)| !RE_READ_OPTIONS.contains(&name.as_str()))
                .collect(),
            output_file: options.output_path().map(|p| p.to_path_buf()),
        }
    }
}

/// The options of a `configure`: IPOPT's, and the output file.
type Configured = (Vec<(String, OptionValue)>, Option<std::path::PathBuf>);

/// One IPOPT application kept across solves, for problems solved again and
/// again with new data (a receding horizon, a parameter sweep).
///
/// IPOPT's C interface builds a new application, its options registry and
/// every internal structure for each solve. A session keeps them: a solve
/// with the previous solve's sizes, sparsity patterns, kinds of bounds and
/// options (only `max_iter`, `mu_init` and `max_cpu_time` may change) is
/// re-optimised with IPOPT's `warm_start_same_structure`, keeping the
/// problem's spaces, the KKT matrix's conversion to compressed rows and the
/// linear solver's analysis; the bound values, the starting point and the
/// multipliers are the new problem's. Any other solve is set up afresh, as
/// [`solve`] does. The results are a fresh solve's, with one exception:
/// IPOPT determines its NLP scaling (`nlp_scaling_method`, gradient-based
/// by default) when it sets a problem up, so a re-optimised solve keeps the
/// scaling of the solve that set it up. Where that matters, scale the
/// problem yourself and set `nlp_scaling_method` to `none` (as `wip-plan`'s
/// receding horizon does).
///
/// A session is used by one thread at a time (`&mut self`); it may move
/// between threads.
///
/// # Example: the same problem with moving data
///
/// ```
/// use ipopt::{Hs071, Options, Session};
///
/// let mut session = Session::new()?;
/// let options = Options::new();
/// for _ in 0..3 {
///     let solution = session.solve(&mut Hs071, &options, None)?;
///     assert!(solution.status.is_success());
///     assert!((solution.objective - Hs071::F_STAR).abs() < 1e-6);
/// }
/// // The second and third solves re-optimised the first one's structures.
/// assert!(session.reused_last_structure());
/// # Ok::<(), ipopt::SolveError>(())
/// ```
pub struct Session {
    /// Always `Some` but in `drop`.
    handle: Option<SessionHandle>,
    previous: Option<Shape>,
    reused: bool,
    /// The options IPOPT's application holds (set by the last successful
    /// `configure`): a solve with the same ones does not set them again
    /// (about 2 % of a warm 100 Hz horizon step).
    configured: Option<Configured>,
    /// A solve used a linear solver that is not thread-safe (MUMPS): the
    /// application holds its instance, which is freed under the lock too.
    serial: bool,
}

impl Drop for Session {
    fn drop(&mut self) {
        // Freeing IPOPT's application frees its MUMPS instance, a MUMPS
        // call that must not run beside another thread's MUMPS solve.
        let _serial = self.serial.then(|| {
            IPOPT_LOCK
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
        });
        drop(self.handle.take());
    }
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("reused_last_structure", &self.reused)
            .finish_non_exhaustive()
    }
}

// SAFETY: IPOPT's objects have no thread affinity (no thread-local state in
// IPOPT 3.11; the built-in linear solver keeps its state in the handle IPOPT
// passes it), and `&mut self` keeps a session to one thread at a time.
unsafe impl Send for Session {}

impl Session {
    /// A new session (IPOPT's application with its options registered).
    pub fn new() -> Result<Session, SolveError> {
        Ok(Session {
            handle: Some(SessionHandle::new()?),
            previous: None,
            reused: false,
            configured: None,
            serial: false,
        })
    }

    /// Whether the last solve re-optimised the previous solve's structures.
    pub fn reused_last_structure(&self) -> bool {
        self.reused
    }

    /// Solves `problem` as [`solve`] does (same checks, same errors, same
    /// callbacks), re-optimising when the problem's shape and options allow
    /// (see [`Session`]).
    pub fn solve<P: ConstrainedProblem>(
        &mut self,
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
        let _pardiso = crate::pardiso_route::PardisoGuard::enter(linear_solver)?;
        // No panic can happen while it is held (callbacks catch theirs), so poisoning is moot.
        let _serial = (!linear_solver.is_thread_safe()).then(|| {
            self.serial = true;
            IPOPT_LOCK
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
        });
        let _in_solve = InSolve::enter();
        let _thread_clock = crate::cpu_time::ThreadClock::enter();
        let shape = Shape::of(&def, options);
        let same = self.prepare(&shape, options)?;
        let handle = self.handle.as_ref().ok_or(SolveError::CreateFailed)?;

        let (n, m) = (def.n, def.m);
        let raw_problem = raw_problem::<P>(&def);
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

        // What the built-in solver could not allocate, from this solve on.
        let _ = ipopt_kkt::take_out_of_memory();
        let start = Instant::now();
        // SAFETY: the bound arrays (in `def`) have lengths n and m and live
        // through the call; x, z_l, z_u have length n, g and lambda length m;
        // `state` outlives the call and is only touched by the callbacks
        // during it.
        let code = unsafe {
            ipopt_sys::IpoptSessionSolve(
                handle.raw(),
                &raw_problem,
                ipopt_sys::Bool::from(same),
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
        // A run of the algorithm (a code above -10) leaves structures the
        // next solve of this shape can reuse; a panic in a callback does not
        // count (its solve stopped at an arbitrary point), nor a solve that
        // ended at iteration 0: it factorised nothing, and IPOPT 3.11 then
        // refuses to re-optimise (INVALID_WARMSTART, "augmented system is
        // not initialized").
        if code > -10 && state.panic.is_none() && state.iterations > 0 {
            self.previous = Some(shape);
            self.reused = same;
        }

        let failed_callback = state.failure.map(|mut f| {
            f.occurrences = state.failures;
            f
        });
        let panic = state.panic;
        outcome(
            Solution {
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
            },
            panic,
        )
    }

    /// Set the session up for a solve of `shape`: whether it re-optimises
    /// the previous solve's structures, and IPOPT's options set anew when
    /// they changed.
    fn prepare(&mut self, shape: &Shape, options: &Options) -> Result<bool, SolveError> {
        let handle = self.handle.as_ref().ok_or(SolveError::CreateFailed)?;
        let same = self.previous.as_ref() == Some(shape);
        // Until this solve ends well, the next one starts afresh.
        self.previous = None;
        self.reused = false;
        let wanted = (
            options.ipopt_options(),
            options.output_path().map(|p| p.to_path_buf()),
        );
        if self.configured.as_ref() != Some(&wanted) {
            self.configured = None;
            handle.configure(options)?;
            self.configured = Some(wanted);
        }
        Ok(same)
    }
}

/// The problem as the session shim takes it: `def`'s bounds (borrowed: `def`
/// must outlive the solve) and the callbacks of `P`.
fn raw_problem<P: ConstrainedProblem>(def: &Definition) -> ipopt_sys::IpoptSessionProblem {
    // In range: checked by Definition::read.
    let as_index = |v: usize| v as ipopt_sys::Index;
    ipopt_sys::IpoptSessionProblem {
        n: as_index(def.n),
        m: as_index(def.m),
        x_l: def.x_l.as_ptr(),
        x_u: def.x_u.as_ptr(),
        g_l: def.g_l.as_ptr(),
        g_u: def.g_u.as_ptr(),
        nele_jac: as_index(def.jac_rows.len()),
        nele_hess: as_index(def.hess_rows.len()),
        eval_f: Some(callbacks::eval_f::<P>),
        eval_g: Some(callbacks::eval_g::<P>),
        eval_grad_f: Some(callbacks::eval_grad_f::<P>),
        eval_jac_g: Some(callbacks::eval_jac_g::<P>),
        eval_h: Some(callbacks::eval_h::<P>),
        // Always installed: it counts iterations and stops the solve after a panic.
        intermediate: Some(callbacks::intermediate::<P>),
    }
}

/// What a finished solve gives: its solution, or the error of a callback's
/// panic (with the solution) or of memory that ran out.
fn outcome(
    solution: Solution,
    panic: Option<(&'static str, String)>,
) -> Result<Solution, SolveError> {
    if let Some((callback, message)) = panic {
        return Err(SolveError::CallbackPanicked {
            callback,
            message,
            solution: Box::new(solution),
        });
    }
    // IPOPT ends a solve whose linear solver ran out of memory as an
    // error in the step computation: say what it was.
    if let Some(what) = ipopt_kkt::take_out_of_memory() {
        return Err(SolveError::OutOfMemory {
            what: format!("the built-in linear solver's {what}"),
        });
    }
    if solution.status == SolveStatus::InsufficientMemory {
        return Err(SolveError::OutOfMemory {
            what: "IPOPT's own data (it reported Insufficient_Memory)".into(),
        });
    }
    Ok(solution)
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
    Session::new()?.solve(problem, options, intermediate)
}
