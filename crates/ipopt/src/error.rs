//! Errors of a solve that did not produce an ordinary [`Solution`].

use crate::Solution;
use thiserror::Error;

/// Why [`solve`](crate::solve) returned no [`Solution`].
#[derive(Debug, Error)]
pub enum SolveError {
    /// The problem's sizes, structure, bounds or starting point are inconsistent;
    /// found before IPOPT was called.
    #[error("invalid problem definition: {reason}")]
    InvalidSizes {
        /// What is inconsistent, and where.
        reason: DefinitionError,
    },
    /// IPOPT rejected an option (unknown name, wrong type or out-of-range value).
    ///
    /// The session checks an option against IPOPT's registry before setting
    /// it, so IPOPT prints nothing of its own about it (its setters print
    /// their complaint and the option's description to stdout); `reason`
    /// says which check failed.
    #[error("IPOPT rejected option `{name}` = {value} ({reason})")]
    InvalidOption {
        /// The option's name.
        name: String,
        /// The value that was given.
        value: String,
        /// Why, as far as known.
        reason: &'static str,
    },
    /// The built-in linear solver could not be made available to IPOPT.
    #[error("the built-in linear solver is unavailable: {0} (choose MUMPS instead)")]
    LinearSolverUnavailable(#[from] ipopt_kkt::InstallError),
    /// The solve ran out of memory: the built-in linear solver could not
    /// allocate `what` (its buffer and size), or IPOPT itself reported
    /// `Insufficient_Memory`.
    #[error("out of memory: {what}")]
    OutOfMemory {
        /// What could not be allocated.
        what: String,
    },
    /// IPOPT's Pardiso loader could not be pointed at the built-in linear solver.
    #[error("IPOPT cannot be given the built-in linear solver: {0} (choose MUMPS instead)")]
    LinearSolverUnreachable(#[from] crate::RebindError),
    /// IPOPT could not set up its application (`CreateIpoptSession` returned NULL).
    #[error("IPOPT could not set up its application (CreateIpoptSession returned NULL)")]
    CreateFailed,
    /// A callback panicked; the panic was caught at the FFI boundary and the solve stopped.
    #[error("the {callback} callback panicked: {message}")]
    CallbackPanicked {
        /// IPOPT's name of the callback (`eval_f`, `eval_grad_f`, `eval_g`, `eval_jac_g`, `eval_h`, `intermediate`).
        callback: &'static str,
        /// The panic's message.
        message: String,
        /// What IPOPT returned after being stopped (the last iterate it reported).
        solution: Box<Solution>,
    },
}

/// An inconsistency in a problem definition (the reason of [`SolveError::InvalidSizes`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DefinitionError {
    /// `num_variables()` returned 0.
    #[error("the problem has no variables (IPOPT needs n >= 1)")]
    NoVariables,
    /// A size does not fit IPOPT's 32-bit index type.
    #[error("{what} = {value} exceeds IPOPT's index range (i32::MAX)")]
    TooLarge {
        /// Which size.
        what: &'static str,
        /// Its value.
        value: usize,
    },
    /// Constraints without Jacobian entries; IPOPT's C interface refuses them.
    #[error("{num_constraints} constraints but an empty Jacobian structure (num_constraint_jacobian_non_zeros = 0)")]
    EmptyJacobian {
        /// `num_constraints()`.
        num_constraints: usize,
    },
    /// Jacobian entries declared for a problem without constraints.
    #[error("no constraints but num_constraint_jacobian_non_zeros = {nnz}")]
    JacobianWithoutConstraints {
        /// `num_constraint_jacobian_non_zeros()`.
        nnz: usize,
    },
    /// A structure entry outside its matrix.
    #[error("{structure} structure entry {entry} is (row {row}, col {col}), outside the {num_rows} x {num_cols} matrix")]
    IndexOutOfRange {
        /// `"Jacobian"` or `"Hessian"`.
        structure: &'static str,
        /// Position in the structure arrays.
        entry: usize,
        /// Its row.
        row: i32,
        /// Its column.
        col: i32,
        /// Rows of the matrix.
        num_rows: usize,
        /// Columns of the matrix.
        num_cols: usize,
    },
    /// A Hessian entry above the diagonal (only the lower triangle is given).
    #[error("Hessian structure entry {entry} is (row {row}, col {col}), above the diagonal: give the lower triangle only (row >= col)")]
    NotLowerTriangular {
        /// Position in the structure arrays.
        entry: usize,
        /// Its row.
        row: i32,
        /// Its column.
        col: i32,
    },
    /// A set-up method returned `false`.
    #[error("{callback}() returned false: the problem did not provide it")]
    CallbackDeclined {
        /// The trait method.
        callback: &'static str,
    },
    /// A NaN in bounds, a non-finite starting point or multiplier.
    #[error("{what}[{index}] = {value} is not a valid number")]
    NonFinite {
        /// `"x_l"`, `"x_u"`, `"g_l"`, `"g_u"`, `"initial point"`, `"z_l"`, `"z_u"` or `"lambda"`.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A lower bound above its upper bound.
    #[error("{what} {index}: lower bound {lower} > upper bound {upper}")]
    InvertedBounds {
        /// `"variable"` or `"constraint"`.
        what: &'static str,
        /// Its index.
        index: usize,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
}

impl From<DefinitionError> for SolveError {
    fn from(reason: DefinitionError) -> Self {
        SolveError::InvalidSizes { reason }
    }
}
