//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong while designing a controller or simulating a run.
#[derive(Debug, Error)]
pub enum TrackError {
    /// A matrix or vector has the wrong shape for the operation.
    #[error("{what}: expected {expected}, got {got}")]
    Dimension {
        /// Which argument is wrong.
        what: String,
        /// The shape it should have.
        expected: String,
        /// The shape it has.
        got: String,
    },
    /// A mode that must be stabilised cannot be reached by the input.
    #[error(
        "{context} is not stabilisable: the mode with eigenvalue {re:.6} {sign} {im_abs:.6}i \
         ({criterion}) is not controllable (PBH test, relative singular value {sigma:.2e}); {hint}"
    )]
    NotStabilisable {
        /// Which design this is (e.g. "the paper's linear model").
        context: String,
        /// Real part of the offending eigenvalue.
        re: f64,
        /// "+" or "-" for printing.
        sign: &'static str,
        /// |imaginary part|.
        im_abs: f64,
        /// Why the mode needs stabilising ("Re λ ≥ 0" or "|λ| ≥ 1").
        criterion: &'static str,
        /// The smallest singular value of [A − λI, B] relative to its scale.
        sigma: f64,
        /// What to do about it.
        hint: String,
    },
    /// An iterative Riccati solver did not converge.
    #[error("{solver} did not converge for {context} after {} (last relative change {change:.2e}): {hint}", wip_format::num::count(*iterations, "iteration"))]
    NoConvergence {
        /// Which solver.
        solver: &'static str,
        /// Which design this is.
        context: String,
        /// Iterations done.
        iterations: usize,
        /// Last relative change of the iterate.
        change: f64,
        /// Likely reason.
        hint: String,
    },
    /// A solver produced a matrix it had to invert but that is singular.
    #[error("{solver} for {context}: {what} is singular ({hint})")]
    Singular {
        /// Which solver.
        solver: &'static str,
        /// Which design this is.
        context: String,
        /// Which matrix.
        what: &'static str,
        /// Likely reason.
        hint: String,
    },
    /// A Riccati solution failed its own check (residual, definiteness or closed-loop stability).
    #[error("{solver} for {context}: the solution fails its check: {what}")]
    BadSolution {
        /// Which solver.
        solver: &'static str,
        /// Which design this is.
        context: String,
        /// What failed.
        what: String,
    },
    /// The reference (plan) is unusable.
    #[error("reference: {0}")]
    Reference(String),
    /// A step of the reference cannot be taken by the model.
    #[error("reference: {context}: {source}")]
    ReferenceStep {
        /// Which step of what.
        context: String,
        /// The model's error.
        #[source]
        source: wip_model::StepError,
    },
    /// The scenario is unusable (names the field).
    #[error("scenario: {field}: {message}")]
    Scenario {
        /// The offending field, as written in the scenario file.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The NMPC horizon problem could not be built from the scenario's
    /// `nmpc` settings (a setting's own error is a [`TrackError::Scenario`]).
    #[error("scenario: nmpc: {source}")]
    NmpcHorizon {
        /// The planner's error, boxed (so `source()` is a `Box<PlanError>`).
        #[source]
        source: Box<wip_plan::PlanError>,
    },
    /// The caller's stop flag was set: the seeds not yet run were left out.
    #[error("interrupted before all {seeds} runs had finished")]
    Interrupted {
        /// Runs asked for.
        seeds: usize,
    },
    /// A run of more plant steps than one run may hold (plan steps × substeps).
    #[error(
        "scenario: substeps: {plan_steps} plan steps × {substeps} substeps = {} plant steps, \
         more than the {max} a run may have (its series would take {} MB); use fewer substeps \
         or a shorter plan",
        (*plan_steps as u128) * (*substeps as u128),
        (*bytes / 1e6).round()
    )]
    TooManyPlantSteps {
        /// The plan's steps.
        plan_steps: usize,
        /// The scenario's plant substeps.
        substeps: usize,
        /// [`crate::simulate::MAX_PLANT_STEPS`].
        max: usize,
        /// The memory the run's series would take (bytes).
        bytes: f64,
    },
    /// The scenario's text is not valid JSON for the scenario schema
    /// (malformed, an unknown field, a value of the wrong type, text after
    /// the object), and where: the field path, the line and the column.
    #[error("scenario file: {0}")]
    ScenarioJson(wip_format::json::Located),
    /// The model rejected its parameters.
    #[error("model: {0}")]
    Model(#[from] wip_model::ModelError),
    /// A design's eigenvalues could not be computed (a non-finite matrix
    /// entry, or the QR iteration did not converge).
    #[error("{context}: the eigenvalues of {what} could not be computed (a non-finite entry, or no convergence)")]
    Eigenvalues {
        /// Which design this is.
        context: String,
        /// Which matrix.
        what: &'static str,
    },
    /// A model step failed while designing a controller (linearising along the reference).
    #[error("linearising the variational model at node {node}: {source}")]
    Linearise {
        /// The reference node.
        node: usize,
        /// The model's error.
        source: wip_model::StepError,
    },
}
