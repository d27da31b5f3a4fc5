//! Error types: invalid parameters ([`ModelError`]) and failed steps ([`StepError`]).

use std::fmt;

/// Invalid model parameters or parameter JSON.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter is out of its admissible range.
    #[error("parameter `{field}` = {} is invalid: it must be {requirement}", Compact(*.value))]
    InvalidParam {
        /// JSON name of the parameter (e.g. `IWyy`).
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy, in words.
        requirement: &'static str,
    },
    /// The parameter JSON could not be parsed (syntax, unknown or missing field, wrong type).
    #[error("parameter JSON: {0}")]
    Json(#[source] JsonError),
}

/// A number in a message: plain within 1e-4..1e6, else in exponent form
/// (`1e300`, not three hundred digits).
struct Compact(f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e6).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// The parser's error, shared so that [`ModelError`] stays `Clone` and
/// `PartialEq` (compared by message) while keeping the `serde_json::Error`
/// as its source.
#[derive(Debug, Clone)]
pub struct JsonError(std::sync::Arc<serde_json::Error>);

impl JsonError {
    /// The parser's error.
    pub fn inner(&self) -> &serde_json::Error {
        &self.0
    }
}

impl From<serde_json::Error> for JsonError {
    fn from(e: serde_json::Error) -> Self {
        JsonError(std::sync::Arc::new(e))
    }
}

impl PartialEq for JsonError {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_string() == other.0.to_string()
    }
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for JsonError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&*self.0)
    }
}

/// Where a step failed: `Some(k)` for step `k` of a rollout or batch, `None` for a single step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepIndex(pub Option<usize>);

impl fmt::Display for StepIndex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "step {k}: "),
            None => Ok(()),
        }
    }
}

/// A step of the model could not be taken (explicit step, rollout, or batch evaluation).
///
/// Every variant carries the step index (`None` for a single step) and the
/// numbers that made it fail, so no NaN is ever passed on silently.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The quadratic `λ vα'² − ρ vα' + μ = 0` of the explicit step (16)–(18) has no real root.
    #[error("{}no real solution for vα': discriminant ρ² − 4λμ = {discriminant:.4e} < 0 (ρ = {rho:.4e}, λ = {lambda:.4e}, μ = {mu:.4e})", StepIndex(*.step))]
    NoRealRoot {
        /// Step index, if part of a sequence.
        step: Option<usize>,
        /// `ρ² − 4λμ`.
        discriminant: f64,
        /// ρ of MODEL.md.
        rho: f64,
        /// λ of MODEL.md.
        lambda: f64,
        /// μ of MODEL.md.
        mu: f64,
    },
    /// A denominator of the explicit step vanished.
    #[error("{}denominator {quantity} = {value:.4e} is zero: the explicit step has no solution", StepIndex(*.step))]
    ZeroDenominator {
        /// Step index, if part of a sequence.
        step: Option<usize>,
        /// Which denominator (e.g. `ρ + sqrt(ρ² − 4λμ)`).
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input or a computed quantity is NaN or infinite.
    #[error("{}{quantity} = {value} is not finite", StepIndex(*.step))]
    NonFinite {
        /// Step index, if part of a sequence.
        step: Option<usize>,
        /// Which quantity (e.g. `state[3] (α)`, `τ2`, `vα'`).
        quantity: String,
        /// Its value.
        value: f64,
    },
    /// The step size is not a positive finite number.
    #[error("{}step size h = {h} must be positive and finite", StepIndex(*.step))]
    InvalidStepSize {
        /// Step index, if part of a sequence.
        step: Option<usize>,
        /// The offending step size.
        h: f64,
    },
    /// A slice passed to a batch evaluation has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// Which slice (e.g. `z`, `lambda`, `vals`).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}

impl StepError {
    /// The step index the error belongs to, if any.
    pub fn step(&self) -> Option<usize> {
        match self {
            StepError::NoRealRoot { step, .. }
            | StepError::ZeroDenominator { step, .. }
            | StepError::NonFinite { step, .. }
            | StepError::InvalidStepSize { step, .. } => *step,
            StepError::Length { .. } => None,
        }
    }

    /// The same error, attributed to step `k`.
    pub fn at_step(mut self, k: usize) -> Self {
        match &mut self {
            StepError::NoRealRoot { step, .. }
            | StepError::ZeroDenominator { step, .. }
            | StepError::NonFinite { step, .. }
            | StepError::InvalidStepSize { step, .. } => *step = Some(k),
            StepError::Length { .. } => {}
        }
        self
    }
}
