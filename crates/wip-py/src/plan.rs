//! Planning: `wip.plan`, the `wip.Plan` it returns (the `wip-plan/1`
//! document with NumPy arrays), `wip.load_plan` and `wip.replay`.

use crate::arrays::{rows_array, rows_of, vector_array, vector_of};
use crate::detached::{self, Lines, OnInterrupt};
use crate::errors;
use crate::spec::{to_python, Spec};
use crate::{choices, status};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use wip_plan::{InitKind, PlanSettings};

/// A plan document as a solve made it (its spec typed) or as read from a
/// file (its spec kept as JSON, written back as read).
#[derive(Clone)]
pub enum Doc {
    Solved(Box<wip_plan::Plan>),
    Read(Box<wip_format::Plan>),
}

/// `$body` with `$d` bound to the document, whichever it is.
macro_rules! with_doc {
    ($doc:expr, $d:ident => $body:expr) => {
        match $doc {
            crate::plan::Doc::Solved($d) => $body,
            crate::plan::Doc::Read($d) => $body,
        }
    };
}
pub(crate) use with_doc;

/// A planned motion, converged or not: the `wip-plan/1` document of `wip
/// plan`, with its motion as NumPy arrays.
///
/// `states` (N+1, 9: x, y, θ, α, φ1, φ2, vα, vφ1, vφ2), `controls` (N, 2:
/// τ1, τ2) and `t` (N+1) are float64 arrays that hold the solve's own
/// buffers (moved into NumPy, not copied) and are read-only: `save`,
/// `wip.track`, `wip.replay` and `wip.report` use exactly these numbers.
/// Each access returns the same array.
///
/// >>> plan = wip.plan("examples/paper-4-waypoints.json")
/// >>> plan.status, plan.states.shape, plan.controls.shape
/// (<Status.SOLVED: 'solved'>, (161, 9), (160, 2))
/// >>> plan.save("out/plan.json")
#[pyclass(module = "wip", name = "Plan", frozen)]
pub struct Plan {
    /// The document, its motion and multipliers moved into the arrays.
    doc: Doc,
    t: Py<PyArray1<f64>>,
    states: Py<PyArray2<f64>>,
    controls: Py<PyArray2<f64>>,
    multipliers: Option<Py<Multipliers>>,
}

/// The multipliers of a solve (read-only float64 arrays, moved like the
/// plan's motion): `dynamics` (9N, one per dynamics row, of the scaled
/// constraints IPOPT saw), `bound_lower` and `bound_upper` (one per NLP
/// variable), `distance` (one per obstacle or tolerance row; empty without).
#[pyclass(module = "wip", name = "Multipliers", frozen, get_all)]
pub struct Multipliers {
    dynamics: Py<PyArray1<f64>>,
    bound_lower: Py<PyArray1<f64>>,
    bound_upper: Py<PyArray1<f64>>,
    distance: Py<PyArray1<f64>>,
}

impl Plan {
    /// The arrays of a document, its vectors moved out of it.
    pub fn new(py: Python<'_>, mut doc: Doc) -> PyResult<Plan> {
        let (t, states, controls, multipliers) = with_doc!(&mut doc, d => (
            std::mem::take(&mut d.t),
            std::mem::take(&mut d.states),
            std::mem::take(&mut d.controls),
            d.multipliers.as_mut().map(std::mem::take),
        ));
        let multipliers = match multipliers {
            Some(m) => Some(Py::new(
                py,
                Multipliers {
                    dynamics: vector_array(py, m.dynamics),
                    bound_lower: vector_array(py, m.bound_lower),
                    bound_upper: vector_array(py, m.bound_upper),
                    distance: vector_array(py, m.distance),
                },
            )?),
            None => None,
        };
        Ok(Plan {
            doc,
            t: vector_array(py, t),
            states: rows_array(py, states),
            controls: rows_array(py, controls),
            multipliers,
        })
    }

    /// The whole document again, its motion and multipliers from the arrays.
    pub fn document(&self, py: Python<'_>) -> PyResult<Doc> {
        let mut doc = self.doc.clone();
        let t = vector_of(self.t.bind(py))?;
        let states = rows_of::<9>(self.states.bind(py))?;
        let controls = rows_of::<2>(self.controls.bind(py))?;
        let multipliers = match &self.multipliers {
            Some(m) => {
                let m = m.get();
                Some(wip_format::Multipliers {
                    dynamics: vector_of(m.dynamics.bind(py))?,
                    bound_lower: vector_of(m.bound_lower.bind(py))?,
                    bound_upper: vector_of(m.bound_upper.bind(py))?,
                    distance: vector_of(m.distance.bind(py))?,
                })
            }
            None => None,
        };
        with_doc!(&mut doc, d => {
            d.t = t;
            d.states = states;
            d.controls = controls;
            d.multipliers = multipliers;
        });
        Ok(doc)
    }

    /// The document as JSON, as `wip plan` writes it.
    fn json(&self, py: Python<'_>) -> PyResult<String> {
        let doc = self.document(py)?;
        with_doc!(&doc, d => serde_json::to_string_pretty(d))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// A field of the document.
    fn field<T>(&self, f: impl Fn(&dyn PlanFields) -> T) -> T {
        with_doc!(&self.doc, d => f(d.as_ref()))
    }
}

/// The fields read from either kind of document.
pub trait PlanFields {
    fn base(&self) -> PlanBase<'_>;
}

/// The spec-independent fields of a plan document.
pub struct PlanBase<'a> {
    pub status: &'a wip_format::Termination,
    pub converged: bool,
    pub message: &'a str,
    pub objective: f64,
    pub iterations: usize,
    pub solve_seconds: f64,
    pub function_seconds: f64,
    pub model: wip_plan::Formulation,
    pub hessian: Option<wip_plan::HessianKind>,
    pub init: Option<&'a InitKind>,
    pub h: f64,
    pub time_scale: Option<f64>,
    pub n_steps: usize,
    pub max_dynamics_residual: f64,
    pub max_bound_violation: f64,
}

impl<S> PlanFields for wip_format::Plan<S> {
    fn base(&self) -> PlanBase<'_> {
        PlanBase {
            status: &self.status,
            converged: self.converged,
            message: &self.message,
            objective: self.objective,
            iterations: self.iterations,
            solve_seconds: self.solve_seconds,
            function_seconds: self.function_seconds,
            model: self.model,
            hessian: self.hessian,
            init: self.init.as_ref(),
            h: self.h,
            time_scale: self.time_scale,
            n_steps: self.n_steps,
            max_dynamics_residual: self.max_dynamics_residual,
            max_bound_violation: self.max_bound_violation,
        }
    }
}

#[pymethods]
impl Plan {
    /// Node times (N+1,), s.
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.t.clone_ref(py)
    }

    /// States (N+1, 9): x, y, θ, α, φ1, φ2, vα, vφ1, vφ2 (m, rad, rad/s).
    #[getter]
    fn states(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.states.clone_ref(py)
    }

    /// Wheel torques (N, 2): τ1, τ2 (N m), held over each step.
    #[getter]
    fn controls(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.controls.clone_ref(py)
    }

    /// The solve's multipliers, or `None` for a plan not made by a solve.
    #[getter]
    fn multipliers(&self, py: Python<'_>) -> Option<Py<Multipliers>> {
        self.multipliers.as_ref().map(|m| m.clone_ref(py))
    }

    /// How the solve ended, as a `wip.Status` (`status_text` in words).
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let name = status::status_name(self.field(|d| d.base().status.to_string()).as_str());
        py.import("wip._status")?.getattr("Status")?.get_item(name)
    }

    /// The status as the document says it ("solved", or why it stopped).
    #[getter]
    fn status_text(&self) -> String {
        self.field(|d| d.base().status.to_string())
    }

    /// Whether IPOPT converged (and every obstacle row holds).
    #[getter]
    fn converged(&self) -> bool {
        self.field(|d| d.base().converged)
    }

    /// A plain-language diagnosis of an unconverged solve (empty when solved).
    #[getter]
    fn message(&self) -> String {
        self.field(|d| d.base().message.to_string())
    }

    /// The objective (19) at the plan (N² m² s, or the weighted sum with a free final time).
    #[getter]
    fn objective(&self) -> f64 {
        self.field(|d| d.base().objective)
    }

    /// IPOPT iterations (over every screened solve).
    #[getter]
    fn iterations(&self) -> usize {
        self.field(|d| d.base().iterations)
    }

    /// Wall time of the solve (s).
    #[getter]
    fn solve_seconds(&self) -> f64 {
        self.field(|d| d.base().solve_seconds)
    }

    /// Time in the NLP's function evaluations (s).
    #[getter]
    fn function_seconds(&self) -> f64 {
        self.field(|d| d.base().function_seconds)
    }

    /// The model of the dynamics constraints: "explicit" or "implicit".
    #[getter]
    fn model(&self) -> &'static str {
        self.field(|d| d.base().model.name())
    }

    /// Second derivatives: "exact", "lbfgs", or `None` when not recorded.
    #[getter]
    fn hessian(&self) -> Option<&'static str> {
        self.field(|d| d.base().hessian.map(|h| h.name()))
    }

    /// The initial guess: "consistent", "interpolate", "plan:PATH", or `None`.
    #[getter]
    fn init(&self) -> Option<String> {
        self.field(|d| d.base().init.map(InitKind::to_text))
    }

    /// The time step (s): with a free final time, `time_scale` times the spec's.
    #[getter]
    fn h(&self) -> f64 {
        self.field(|d| d.base().h)
    }

    /// Number of steps N.
    #[getter]
    fn n_steps(&self) -> usize {
        self.field(|d| d.base().n_steps)
    }

    /// The duration N h (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.field(|d| d.base().n_steps as f64 * d.base().h)
    }

    /// The time scale a free final time chose, or `None` when the timing was fixed.
    #[getter]
    fn time_scale(&self) -> Option<f64> {
        self.field(|d| d.base().time_scale)
    }

    /// The largest dynamics residual at the plan (model units, unscaled).
    #[getter]
    fn max_dynamics_residual(&self) -> f64 {
        self.field(|d| d.base().max_dynamics_residual)
    }

    /// The largest violation of a variable bound.
    #[getter]
    fn max_bound_violation(&self) -> f64 {
        self.field(|d| d.base().max_bound_violation)
    }

    /// The robot's parameters (a dict of MODEL.md's names, and its kinematics).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.params))
    }

    /// The bounds: tau_max (N m), v_max (rad/s), alpha_max (rad).
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.bounds))
    }

    /// The pinned poses: the start, the waypoints, the goal (dicts with node, t, x, y, theta).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.waypoints))
    }

    /// The discs the robot kept out of (dicts with x, y, radius).
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.obstacles))
    }

    /// IPOPT's iterations: a dict of lists (iter, objective, inf_pr, inf_du, mu, restoration).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.history))
    }

    /// How the obstacle rows were screened (a dict: `rows_solved`,
    /// `rows_all`, `rounds`), `None` when the solve had them all.
    #[getter]
    fn screening<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.screening))
    }

    /// The IPOPT options of the solve, name to value.
    #[getter]
    fn options(&self) -> Vec<(String, String)> {
        with_doc!(&self.doc, d => d.options.clone())
    }

    /// The tool and IPOPT versions that made the plan.
    #[getter]
    fn versions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.versions))
    }

    /// The spec the plan was solved from, as written (a dict), if recorded.
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_doc!(&self.doc, d => to_python(py, &d.spec))
    }

    /// Write the plan as `wip plan` does (`wip-plan/1`, pretty JSON),
    /// atomically; missing folders are made.
    ///
    /// >>> plan.save("out/plan.json"); wip.load_plan("out/plan.json").objective == plan.objective
    /// True
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let text = self.json(py)?;
        write_file(py, &path, text.as_bytes())
    }

    /// The document as JSON text (what `save` writes).
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        self.json(py)
    }

    /// The plan as CSV, one row per node (`wip plan --csv`).
    fn to_csv(&self, py: Python<'_>) -> PyResult<String> {
        let doc = self.document(py)?;
        Ok(with_doc!(&doc, d => d.to_csv()))
    }

    fn __repr__(&self) -> String {
        self.field(|d| {
            let b = d.base();
            format!(
                "Plan({}: {} steps of {} s, {} model, objective {:.6e}, {} iterations)",
                b.status,
                b.n_steps,
                b.h,
                b.model.name(),
                b.objective,
                b.iterations
            )
        })
    }
}

/// Write a file atomically (as the command writes its outputs), making missing folders.
pub fn write_file(py: Python<'_>, path: &std::path::Path, bytes: &[u8]) -> PyResult<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| {
            errors::os_error(
                py,
                &e,
                format!("cannot make {}: {e}", parent.display()),
                parent,
            )
        })?;
    }
    wip_format::output::write_atomic(path, bytes).map_err(|e| errors::output_error(py, &e))
}

/// The initial guess a caller asked for: a choice, a plan file, or a plan.
enum Init {
    Kind(InitKind),
    Plan(Box<Doc>),
}

fn init_of(py: Python<'_>, init: &Bound<'_, PyAny>) -> PyResult<Init> {
    if let Ok(plan) = init.cast::<Plan>() {
        return Ok(Init::Plan(Box::new(plan.get().document(py)?)));
    }
    if let Ok(text) = init.extract::<String>() {
        return Ok(Init::Kind(InitKind::from_arg(&text)));
    }
    Ok(Init::Kind(InitKind::Plan(init.extract::<PathBuf>()?)))
}

/// The command's line after a solve (`wip plan` without `-q`).
fn summary_line(origin: &str, plan: &wip_plan::Plan) -> String {
    format!(
        "{origin}: {} ({} model, {} Hessian, init {}): objective {:.6e}, {} iterations, {:.3} s ({:.1} % in function evaluations), max dynamics residual {:.1e}",
        plan.status,
        plan.model,
        plan.hessian.map_or("?", wip_plan::HessianKind::name),
        plan.init.as_ref().map_or("?".into(), InitKind::to_text),
        plan.objective,
        plan.iterations,
        plan.solve_seconds,
        100.0 * plan.function_seconds / plan.solve_seconds.max(1e-12),
        plan.max_dynamics_residual
    )
}

/// Solve a spec's optimal control problem (19)-(20), as `wip plan` does.
///
/// `spec` is a `wip.Spec` or anything `wip.Spec(...)` takes. The keywords
/// override the spec, as the command's options do: `model` ("explicit",
/// "implicit"), `init` ("consistent", "interpolate", a plan file, or a
/// `wip.Plan` to warm-start from), `hessian` ("exact", "lbfgs"),
/// `linear_solver` ("builtin", "mumps"), `time_limit` (s of wall clock,
/// the set-up included), `starts` (initial guesses of distinct homotopy
/// classes solved in parallel, the best converged plan kept; the spec's
/// `search.starts`, 1 to 16). Returns the plan whether or not IPOPT converged
/// (see `converged`, `status`, `message`); errors are for problems that
/// never reached a solve (`wip.SpecError`, `wip.WarmStartError`,
/// `wip.SolverError`). The solve releases the GIL; Ctrl-C stops it within
/// milliseconds and raises `KeyboardInterrupt` (its `plan` attribute holds
/// the last iterate). Nothing is printed unless `verbose`: then each
/// iteration and the command's summary line go to `sys.stderr`.
///
/// >>> plan = wip.plan("examples/paper-4-waypoints.json", model="implicit")
/// >>> warm = wip.plan("examples/paper-4-waypoints.json", init=plan)
/// >>> warm.iterations < plan.iterations
/// True
#[pyfunction]
#[pyo3(signature = (spec, *, model=None, init=None, hessian=None, linear_solver=None, time_limit=None, starts=None, verbose=false))]
#[allow(clippy::too_many_arguments)]
pub fn plan(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    model: Option<&str>,
    init: Option<&Bound<'_, PyAny>>,
    hessian: Option<&str>,
    linear_solver: Option<&str>,
    time_limit: Option<f64>,
    starts: Option<usize>,
    verbose: bool,
) -> PyResult<Plan> {
    let spec = Spec::from_any(py, spec)?;
    if let Some(k) = starts {
        wip_plan::check_starts(k).map_err(|m| PyValueError::new_err(format!("starts {m}")))?;
    }
    if let Some(t) = time_limit {
        wip_plan::check_time_limit(t)
            .map_err(|m| PyValueError::new_err(format!("time_limit {m}")))?;
    }
    let (init_kind, warm) = match init.map(|i| init_of(py, i)).transpose()? {
        None => (None, None),
        Some(Init::Kind(k)) => (Some(k), None),
        Some(Init::Plan(doc)) => (None, Some(doc)),
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    let settings = PlanSettings {
        model: model.map(choices::formulation).transpose()?,
        hessian: hessian.map(choices::hessian).transpose()?,
        init: init_kind,
        print_level: Some(0),
        time_limit,
        linear_solver: linear_solver.map(choices::linear_solver).transpose()?,
        backend: None,
        interrupt: Some(interrupt.clone()),
        last_iterate: None,
        ipopt_log: None,
        starts,
        threads: None,
    };
    let origin = spec.origin();
    let defaulted = &spec.spec.params_defaulted;
    if verbose && !defaulted.is_empty() && defaulted.len() < 11 {
        crate::detached::say_now(
            py,
            &format!(
                "note: params: {} not given, the default robot's values are used (docs/MODEL.md)",
                defaulted.join(", ")
            ),
        )?;
    }
    let (file, located) = (spec.file.clone(), spec.located);
    let finished = detached::run(py, verbose, OnInterrupt::Stop(interrupt), move |lines| {
        solve(&spec.spec, &settings, warm.as_deref(), lines)
    })?;
    let Some(outcome) = finished.value else {
        return Err(finished
            .interrupted
            .unwrap_or_else(|| PyValueError::new_err("internal error: the solve did not end")));
    };
    match (outcome, finished.interrupted) {
        (Ok(plan), interrupted) => {
            if verbose {
                crate::detached::say_now(py, &summary_line(&origin, &plan))?;
            }
            let plan = Plan::new(py, Doc::Solved(Box::new(plan)))?;
            match interrupted {
                None => Ok(plan),
                Some(e) => {
                    e.value(py).setattr("plan", plan)?;
                    Err(e)
                }
            }
        }
        (Err(_), Some(e)) => Err(e),
        (Err(e), None) => Err(errors::plan_error(py, &e, file.as_deref(), located)),
    }
}

/// The solve, its progress said on `lines`.
fn solve(
    spec: &wip_plan::Spec,
    settings: &PlanSettings,
    warm: Option<&Doc>,
    lines: &Lines,
) -> Result<wip_plan::Plan, wip_plan::PlanError> {
    let mut progress = |info: &ipopt::IterationInfo| {
        lines.say(info.to_string());
        true
    };
    let progress: Option<&mut dyn FnMut(&ipopt::IterationInfo) -> bool> = if lines.verbose() {
        Some(&mut progress)
    } else {
        None
    };
    match warm {
        None => wip_plan::solve(spec, settings, progress),
        Some(doc) => {
            with_doc!(doc, d => wip_plan::solve_from(spec, settings, d.as_ref(), progress))
        }
    }
}

/// Read a plan file (`wip-plan/1`) through the command's reader.
///
/// Errors raise `wip.DocumentError` with the field path, line, column and file.
///
/// >>> plan = wip.load_plan("out/plan.json")
#[pyfunction]
pub fn load_plan(py: Python<'_>, path: PathBuf) -> PyResult<Plan> {
    let doc = wip_format::read_plan(&path).map_err(|e| errors::format_error(py, &e))?;
    Plan::new(py, Doc::Read(Box::new(doc)))
}

/// A plan from a `wip.Plan` or a plan file.
pub fn plan_doc(py: Python<'_>, plan: &Bound<'_, PyAny>) -> PyResult<Doc> {
    match plan.cast::<Plan>() {
        Ok(p) => p.get().document(py),
        Err(_) => {
            let path: PathBuf = plan.extract()?;
            let doc = wip_format::read_plan(&path).map_err(|e| errors::format_error(py, &e))?;
            Ok(Doc::Read(Box::new(doc)))
        }
    }
}

/// A plan's controls replayed open loop through the explicit model from its
/// start state (the paper's fig. 11; `wip replay`): the drift of an
/// open-loop unstable robot. Arrays are read-only float64, moved from the replay.
#[pyclass(module = "wip", name = "Replay", frozen, get_all)]
pub struct Replay {
    /// Node times of the replayed part (s).
    t: Py<PyArray1<f64>>,
    /// Replayed states (n, 9); fewer rows than the plan if a step failed.
    states: Py<PyArray2<f64>>,
    /// Position deviation from the plan at each node (m).
    position_deviation: Py<PyArray1<f64>>,
    /// Largest deviation of any state component at each node.
    state_deviation: Py<PyArray1<f64>>,
    /// Heading deviation at each node (rad).
    heading_deviation: Py<PyArray1<f64>>,
    /// First time the position deviation exceeds the threshold (s), if it does.
    first_exceeds: Option<f64>,
    /// The threshold (m).
    threshold: f64,
    /// The final position deviation (m).
    final_position_deviation: f64,
    /// Why the replay stopped early, if it did.
    failure: Option<String>,
}

#[pymethods]
impl Replay {
    fn __repr__(&self) -> String {
        format!(
            "Replay(final position deviation {:.3e} m, first exceeds {} m at {})",
            self.final_position_deviation,
            self.threshold,
            self.first_exceeds
                .map_or("never".into(), |t| format!("t = {t:.2} s"))
        )
    }
}

/// Replay a plan's controls through the explicit model (`wip replay`).
///
/// >>> r = wip.replay(plan)
/// >>> r.position_deviation[-1] > r.position_deviation[0]
/// True
#[pyfunction]
#[pyo3(signature = (plan, threshold=0.01))]
pub fn replay(py: Python<'_>, plan: &Bound<'_, PyAny>, threshold: f64) -> PyResult<Replay> {
    if threshold.is_nan() || threshold <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "threshold must be positive, got {threshold}"
        )));
    }
    let doc = plan_doc(py, plan)?;
    let r = with_doc!(&doc, d => wip_plan::replay(d.as_ref(), threshold))
        .map_err(|e| errors::model_error(py, &e, None))?;
    Ok(Replay {
        t: vector_array(py, r.t),
        states: rows_array(py, r.states),
        position_deviation: vector_array(py, r.position_deviation),
        state_deviation: vector_array(py, r.state_deviation),
        heading_deviation: vector_array(py, r.heading_deviation),
        first_exceeds: r.first_exceeds,
        threshold: r.threshold,
        final_position_deviation: r.final_position_deviation,
        failure: r.failure,
    })
}

/// Seconds of `repeats` solves of `spec` by the Rust library alone, one
/// after the other on this thread (the reference of the Python call's
/// overhead benchmark, crates/wip-py/benches/overhead.py).
#[pyfunction]
#[pyo3(signature = (spec, repeats=1))]
pub fn solve_seconds_in_rust(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let spec = Spec::from_any(py, spec)?;
    let settings = PlanSettings {
        print_level: Some(0),
        ..PlanSettings::default()
    };
    py.detach(|| {
        (0..repeats)
            .map(|_| {
                let started = std::time::Instant::now();
                wip_plan::solve(&spec.spec, &settings, None)
                    .map(|_| started.elapsed().as_secs_f64())
                    .map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<f64>, String>>()
    })
    .map_err(PyValueError::new_err)
}
