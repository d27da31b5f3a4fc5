//! How IPOPT reaches the built-in linear solver without a `libpardiso.so`
//! registered for the whole process.
//!
//! IPOPT 3.11.9 has no option naming its Pardiso library: each solve with
//! `linear_solver pardiso` calls `dlopen("libpardiso.so", RTLD_NOW)` from
//! libipopt (`LSL_loadPardisoLib(NULL, …)`). The first solve with
//! [`LinearSolver::Builtin`] points libipopt's import of `dlopen` at
//! [`ipopt_dlopen`] (see [`crate::imports`]), which answers that one name on
//! a thread inside a built-in solve with [`ipopt_kkt::open_shim`], and passes
//! every other call to the C library's `dlopen` unchanged. So a
//! `dlopen("libpardiso.so")` anywhere else in the program, and IPOPT's own
//! in a solve with [`LinearSolver::Pardiso`], finds the real Pardiso.
//!
//! IPOPT keeps the loaded Pardiso's entry points in process-wide variables,
//! set at the start of each solve: a real Pardiso solve therefore excludes
//! the built-in solves ([`PardisoGuard`]), which may run in parallel with
//! each other.

use crate::imports;
use crate::{LinearSolver, SolveError};
use std::cell::Cell;
use std::ffi::{c_void, CStr};
use std::os::raw::{c_char, c_int};
use std::sync::{OnceLock, RwLock, RwLockReadGuard, RwLockWriteGuard};

/// The name IPOPT 3.11's loader asks for (`PARDISOLIBNAME`).
const PARDISO_NAME: &CStr = c"libpardiso.so";

thread_local! {
    /// Set while this thread runs a solve with the built-in solver.
    static BUILTIN: Cell<bool> = const { Cell::new(false) };
}

/// Built-in solves share it; a real Pardiso solve holds it alone.
static PARDISO_SLOT: RwLock<()> = RwLock::new(());

/// The outcome of pointing libipopt's `dlopen` at [`ipopt_dlopen`] (once).
static ROUTED: OnceLock<Result<(), imports::RebindError>> = OnceLock::new();

/// `dlopen` as libipopt calls it once a built-in solve has run.
///
/// # Safety
///
/// As for `dlopen(3)`: `name` is null or a NUL-terminated string.
unsafe extern "C" fn ipopt_dlopen(name: *const c_char, flags: c_int) -> *mut c_void {
    let builtin = BUILTIN.try_with(Cell::get).unwrap_or(false);
    // SAFETY: non-null and NUL-terminated, as dlopen's contract says.
    if builtin && !name.is_null() && unsafe { CStr::from_ptr(name) } == PARDISO_NAME {
        // A failure makes IPOPT report the library as unavailable, as a
        // missing libpardiso.so would (install succeeded before the solve).
        return ipopt_kkt::open_shim().unwrap_or(std::ptr::null_mut());
    }
    // SAFETY: the caller's arguments, passed on unchanged.
    unsafe { libc::dlopen(name, flags) }
}

/// What a solve holds for the Pardiso slot of IPOPT (see the module docs).
pub(crate) enum PardisoGuard {
    /// A built-in solve: shared, and this thread's `dlopen` answered with the shim.
    Builtin {
        _shared: RwLockReadGuard<'static, ()>,
    },
    /// A real Pardiso solve: alone.
    Pardiso {
        _alone: RwLockWriteGuard<'static, ()>,
    },
    /// Another linear solver: nothing.
    Other,
}

impl PardisoGuard {
    /// Prepares IPOPT's loader for a solve with `solver` on this thread.
    pub(crate) fn enter(solver: LinearSolver) -> Result<PardisoGuard, SolveError> {
        // No panic can happen while it is held (callbacks catch theirs), so poisoning is moot.
        match solver {
            LinearSolver::Builtin => {
                ipopt_kkt::install()?;
                ROUTED
                    .get_or_init(|| {
                        let ours: unsafe extern "C" fn(*const c_char, c_int) -> *mut c_void =
                            ipopt_dlopen;
                        // SAFETY: `ipopt_dlopen` has dlopen's signature and
                        // contract and lives as long as the program.
                        unsafe { imports::rebind(c"dlopen", ours as usize) }
                    })
                    .clone()?;
                let shared = PARDISO_SLOT.read().unwrap_or_else(|p| p.into_inner());
                BUILTIN.with(|f| f.set(true));
                Ok(PardisoGuard::Builtin { _shared: shared })
            }
            LinearSolver::Pardiso => Ok(PardisoGuard::Pardiso {
                _alone: PARDISO_SLOT.write().unwrap_or_else(|p| p.into_inner()),
            }),
            _ => Ok(PardisoGuard::Other),
        }
    }
}

impl Drop for PardisoGuard {
    fn drop(&mut self) {
        if matches!(self, PardisoGuard::Builtin { .. }) {
            BUILTIN.with(|f| f.set(false));
        }
    }
}
