//! A sparse symmetric indefinite (KKT) solver for IPOPT, in Rust.
//!
//! IPOPT's search direction comes from a symmetric indefinite system
//! `[W + Σ + δw I, Jᵀ; J, −δc I]`, whose inertia it needs exactly. This crate
//! factorises such systems as `P S A S Pᵀ = L B Lᵀ` (fill-reducing AMD
//! ordering, symmetric scaling, supernodal Bunch–Kaufman from
//! [faer](https://docs.rs/faer)), reports the inertia, and solves with
//! iterative refinement. It knows nothing about the problem it serves.
//!
//! Two ways in:
//! - **From Rust**: a [`LowerPattern`], then [`KktSolver::analyse`],
//!   [`KktSolver::factorize`] (which returns the [`Inertia`]) and
//!   [`KktSolver::solve_in_place`].
//! - **From IPOPT**: IPOPT's linear-solver loader (option `linear_solver
//!   pardiso`) opens a library called `libpardiso.so` and calls its
//!   `pardisoinit` and `pardiso` (the pardiso-project.org convention).
//!   [`install`] loads a small embedded shim, whose entry points forward to
//!   [`pardiso`] here, under its own name ([`SHIM_SONAME`], `RTLD_LOCAL`),
//!   and [`open_shim`] returns handles to it; the `ipopt` crate gives one to
//!   libipopt's `dlopen("libpardiso.so")` on a thread solving with this
//!   solver. Nothing is installed on disk, set in the environment or
//!   registered under another library's name. See [`pardiso`] for the
//!   phases and codes it implements.
//!
//! Programs that analyse long horizons can make [`HugePageAllocator`] their
//! global allocator (the `wip` binary does): the analysis allocates tens of
//! megabytes at once, and huge pages halve its page faults.
//!
//! Every factorisation owns its state (IPOPT keeps it behind Pardiso's `pt`
//! handle), so solves in different threads do not interfere. Panics never
//! cross the C boundary: each entry point catches them and reports
//! Pardiso's internal-error code.
//!
//! # Example
//!
//! ```
//! use ipopt_kkt::{KktSolver, LowerPattern};
//! // [[2, 1], [1, -3]]: one positive and one negative eigenvalue.
//! let pattern = LowerPattern::new(2, vec![0, 2, 3], vec![0, 1, 1]).unwrap();
//! let values = [2.0, 1.0, -3.0];
//! let mut solver = KktSolver::analyse(pattern, &values).unwrap();
//! let inertia = solver.factorize(&values).unwrap();
//! assert_eq!((inertia.positive, inertia.negative, inertia.zero), (1, 1, 0));
//! let mut b = [3.0, -2.0]; // A (1, 1) = (3, -2)
//! solver.solve_in_place(&mut b).unwrap();
//! assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
//! ```
#![warn(clippy::too_many_lines)]
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(clippy::missing_safety_doc)]

mod error;
mod huge_pages;
mod interrupt;
mod ldl;
mod loader;
mod ordering;
pub mod pardiso;
mod supernodal;

pub use error::{InstallError, KktError};
pub use huge_pages::{
    fallible, huge_page_advice, ExitOnOutOfMemory, HugePageAllocator, MIN_ADVISED,
};
pub use interrupt::interruptible;
pub use ldl::{
    AnalysisStatistics, Inertia, KktSolver, LowerPattern, Refinement, SolveReport,
    ZERO_PIVOT_TOLERANCE,
};
pub use loader::{install, is_installed, open_shim, SHIM_SONAME};
pub use pardiso::{reusing_analyses, take_out_of_memory, thread_statistics, Statistics};
