//! A safe layer over IPOPT's C interface (Debian's IPOPT 3.11).
//!
//! A problem implements [`BasicProblem`] and [`ConstrainedProblem`]; [`solve`]
//! checks its sizes and sparsity structures, runs IPOPT with [`Options`] and
//! returns an owned [`Solution`]. No panic crosses into IPOPT's C++: every
//! callback runs under `catch_unwind`, and a panic ends the solve with
//! [`SolveError::CallbackPanicked`]. IPOPT prints nothing unless
//! [`Options::print_level`] asks for it.
//!
//! - **Before IPOPT**: sizes, bounds (no NaN, lower <= upper), the starting
//!   point, warm-start multipliers and the sparsity structures (indices inside
//!   the matrix, Hessian lower triangle only) are checked; a problem is
//!   reported as [`SolveError::InvalidSizes`] naming the entry.
//! - **During**: an evaluation that returns `false` or writes a NaN/infinity
//!   is reported to IPOPT as failed and recorded in [`Solution::failed_callback`];
//!   time inside evaluations is measured ([`Solution::function_time`]); the
//!   optional intermediate callback sees every iteration and may stop the solve.
//! - **After**: the status ([`SolveStatus`], one variant per IPOPT 3.11 return
//!   code, with [`SolveStatus::describe`] in plain words), the iterate and all
//!   multipliers, owned.
//! - **Linear algebra**: IPOPT's KKT systems are solved by the built-in
//!   `ipopt-kkt` solver ([`LinearSolver::Builtin`], the default), which IPOPT
//!   loads through its Pardiso interface: on a thread solving with it,
//!   libipopt's `dlopen("libpardiso.so")` is answered with the privately
//!   loaded solver (`pardiso_route.rs`); any other `dlopen` of that name,
//!   and IPOPT's own with [`LinearSolver::Pardiso`], still finds a real
//!   Pardiso. MUMPS is one option away.
//! - **Threads**: solves with the built-in solver run in parallel; solves
//!   with MUMPS (or another solver) are serialised by a global lock, because
//!   Debian's sequential MUMPS is not thread-safe.
//! - **CPU clock**: a program that calls [`use_thread_cpu_clock`] makes
//!   IPOPT's CPU times (its timing statistics, `max_cpu_time`) those of the
//!   solving thread, at no system call per reading (IPOPT 3.11 reads it about
//!   8000 times in the paper task's solve, each system call about 1 µs, and
//!   has no option to stop). It changes libipopt's calls alone, never the
//!   program's `getrusage`; without it, IPOPT uses the C library's clock.
//! - **Process**: nothing of the program outside libipopt is changed (no
//!   symbol of the C library is defined, no library is registered under
//!   another's name): `imports.rs` is the one mechanism that rebinds
//!   libipopt's imports, each only as said above ([`RebindError`] when it
//!   cannot).
//! - **Solving again**: a [`Session`] keeps IPOPT's application and, for a
//!   problem of the previous solve's shape (sizes, patterns, kinds of
//!   bounds, options), its internal structures, so that a receding-horizon
//!   loop does not pay IPOPT's set-up at every step. [`solve`] is a session
//!   of one solve. IPOPT is driven through `ipopt-sys`'s small C++ session
//!   shim rather than the C interface, which rebuilds everything per solve.
//!
//! # Example: a small QP
//!
//! min (x0 - 1)² + (x1 - 2)²  subject to  x0 + x1 = 1, whose solution is
//! x = (0, 1) with multiplier λ = 2 (from ∇f + λ∇g = 0).
//!
//! ```
//! use ipopt::{BasicProblem, ConstrainedProblem, Options, SolveStatus};
//!
//! struct Qp;
//! impl BasicProblem for Qp {
//!     fn num_variables(&self) -> usize { 2 }
//!     fn bounds(&self, x_l: &mut [f64], x_u: &mut [f64]) -> bool {
//!         x_l.fill(f64::NEG_INFINITY);
//!         x_u.fill(f64::INFINITY);
//!         true
//!     }
//!     fn initial_point(&self, x: &mut [f64]) -> bool { x.fill(0.0); true }
//!     fn objective(&mut self, x: &[f64], _new_x: bool, obj: &mut f64) -> bool {
//!         *obj = (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2);
//!         true
//!     }
//!     fn objective_grad(&mut self, x: &[f64], _new_x: bool, grad: &mut [f64]) -> bool {
//!         grad[0] = 2.0 * (x[0] - 1.0);
//!         grad[1] = 2.0 * (x[1] - 2.0);
//!         true
//!     }
//! }
//! impl ConstrainedProblem for Qp {
//!     fn num_constraints(&self) -> usize { 1 }
//!     fn num_constraint_jacobian_non_zeros(&self) -> usize { 2 }
//!     fn constraint_bounds(&self, g_l: &mut [f64], g_u: &mut [f64]) -> bool {
//!         g_l[0] = 1.0;
//!         g_u[0] = 1.0;
//!         true
//!     }
//!     fn constraint(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
//!         g[0] = x[0] + x[1];
//!         true
//!     }
//!     fn constraint_jacobian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
//!         rows.copy_from_slice(&[0, 0]);
//!         cols.copy_from_slice(&[0, 1]);
//!         true
//!     }
//!     fn constraint_jacobian_values(&mut self, _x: &[f64], _new_x: bool, vals: &mut [f64]) -> bool {
//!         vals.copy_from_slice(&[1.0, 1.0]);
//!         true
//!     }
//!     fn num_hessian_non_zeros(&self) -> usize { 2 }
//!     fn hessian_indices(&self, rows: &mut [i32], cols: &mut [i32]) -> bool {
//!         rows.copy_from_slice(&[0, 1]);
//!         cols.copy_from_slice(&[0, 1]);
//!         true
//!     }
//!     fn hessian_values(&mut self, _x: &[f64], _new_x: bool, obj_factor: f64, _lambda: &[f64], vals: &mut [f64]) -> bool {
//!         vals.copy_from_slice(&[2.0 * obj_factor, 2.0 * obj_factor]);
//!         true
//!     }
//! }
//!
//! let mut iterations_seen = 0;
//! let mut progress = |info: &ipopt::IterationInfo| { iterations_seen = info.iter; true };
//! let sol = ipopt::solve(&mut Qp, &Options::new().tol(1e-10), Some(&mut progress)).unwrap();
//! assert_eq!(sol.status, SolveStatus::SolveSucceeded);
//! assert!((sol.x[0] - 0.0).abs() < 1e-8 && (sol.x[1] - 1.0).abs() < 1e-8);
//! assert!((sol.lambda[0] - 2.0).abs() < 1e-8);
//! assert_eq!(sol.iterations, iterations_seen);
//! ```
#![warn(clippy::too_many_lines)]
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(clippy::missing_safety_doc)]

mod callbacks;
mod cpu_time;
mod definition;
mod error;
mod hs071;
mod imports;
mod options;
mod pardiso_route;
mod problem;
mod solution;
mod solve;
mod status;

pub use cpu_time::{
    cpu_clock_is_per_thread, thread_cpu_clock_opt_in, thread_cpu_seconds, thread_getrusage,
    use_thread_cpu_clock,
};
pub use error::{DefinitionError, SolveError};
pub use hs071::Hs071;
pub use imports::RebindError;
pub use ipopt_kkt::{interruptible, reusing_analyses};
pub use options::{
    HessianApproximation, LinearSolver, MuStrategy, OptionValue, Options, OUTPUT_FILE_PRINT_LEVEL,
    WARM_START_PUSH,
};
pub use problem::{BasicProblem, ConstrainedProblem};
pub use solution::{CallbackFailure, FailureKind, IterationInfo, Solution};
pub use solve::{solve, Session};
pub use status::SolveStatus;

/// The IPOPT version this crate was built against (from pkg-config), e.g. `"3.11.9"`.
pub fn ipopt_version() -> &'static str {
    ipopt_sys::IPOPT_VERSION
}
