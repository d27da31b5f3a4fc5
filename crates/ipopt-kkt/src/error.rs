//! Errors of the solver and of its installation into IPOPT.

/// Why a factorisation or solve could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KktError {
    /// The sparsity pattern is malformed (sizes, order, outside the triangle).
    #[error("invalid sparsity pattern: {0}")]
    Pattern(String),
    /// The numbers do not fit the pattern, or one is NaN or infinite.
    #[error("invalid matrix or right-hand side: {0}")]
    Values(String),
    /// A workspace could not be allocated.
    #[error("out of memory: {0}")]
    OutOfMemory(String),
    /// A phase was called out of order (e.g. a solve before a factorisation).
    #[error("called out of order: {0}")]
    Order(String),
    /// The predicate of [`crate::interruptible`] asked to stop.
    #[error("interrupted")]
    Interrupted,
    /// A bug in this crate or in faer (a caught panic).
    #[error("internal error: {0}")]
    Internal(String),
}

/// Why the solver could not be made available to IPOPT.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InstallError {
    /// The embedded shim could not be written or loaded.
    #[error("could not load the built-in solver's shim library: {0}")]
    Load(String),
}
