//! Closed-loop runs: `wip.track`, the `wip.Track` it returns (the
//! `wip-track/1` document of `wip track`, with NumPy arrays) and `wip.load_track`.

use crate::arrays::{rows_array, rows_of, vector_array, vector_of};
use crate::detached::{self, OnInterrupt};
use crate::errors::{self, Located};
use crate::plan::{plan_doc, with_doc, write_file};
use crate::spec::{dict_json, to_python};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use wip_batch::inputs::LoadedPlan;
use wip_track::{Controller, Scenario};

/// A closed-loop run over a plan: the `wip-track/1` document `wip track -o`
/// writes (the worst seed's run when several ran, with their summary).
///
/// `t` (M+1,), `states` and `reference` (M+1, 9), `controls` (M, 2),
/// `position_error` and `heading_error` (M+1,) are read-only float64 arrays
/// holding the run's own buffers (moved, not copied; the same array at
/// each access). `metrics` is a dict (final and largest errors, `fell`,
/// effort, saturation, ...), `seeds` the summary over several seeds,
/// `timing` the step solves of `nmpc` (wall and CPU time percentiles,
/// iterations, deadline misses).
///
/// >>> run = wip.track(plan, "examples/scenarios/push.json", controller="tvlqr")
/// >>> run.fell, run.states.shape
/// (False, (161, 9))
#[pyclass(module = "wip", name = "Track", frozen)]
pub struct Track {
    doc: wip_format::Track,
    t: Py<PyArray1<f64>>,
    states: Py<PyArray2<f64>>,
    reference: Py<PyArray2<f64>>,
    controls: Py<PyArray2<f64>>,
    position_error: Py<PyArray1<f64>>,
    heading_error: Py<PyArray1<f64>>,
    /// Every seed's metrics, in seed order (runs made here, not read).
    seed_metrics: Option<Vec<wip_format::Metrics>>,
}

impl Track {
    fn new(
        py: Python<'_>,
        mut doc: wip_format::Track,
        seed_metrics: Option<Vec<wip_format::Metrics>>,
    ) -> Track {
        Track {
            t: vector_array(py, std::mem::take(&mut doc.t)),
            states: rows_array(py, std::mem::take(&mut doc.states)),
            reference: rows_array(py, std::mem::take(&mut doc.reference)),
            controls: rows_array(py, std::mem::take(&mut doc.controls)),
            position_error: vector_array(py, std::mem::take(&mut doc.position_error)),
            heading_error: vector_array(py, std::mem::take(&mut doc.heading_error)),
            doc,
            seed_metrics,
        }
    }

    /// The whole document again, its series from the arrays.
    pub fn document(&self, py: Python<'_>) -> PyResult<wip_format::Track> {
        let mut doc = self.doc.clone();
        doc.t = vector_of(self.t.bind(py))?;
        doc.states = rows_of::<9>(self.states.bind(py))?;
        doc.reference = rows_of::<9>(self.reference.bind(py))?;
        doc.controls = rows_of::<2>(self.controls.bind(py))?;
        doc.position_error = vector_of(self.position_error.bind(py))?;
        doc.heading_error = vector_of(self.heading_error.bind(py))?;
        Ok(doc)
    }
}

#[pymethods]
impl Track {
    /// Plant times (M+1,), s.
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.t.clone_ref(py)
    }

    /// Plant states (M+1, 9).
    #[getter]
    fn states(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.states.clone_ref(py)
    }

    /// The plan's states at the plant's times (M+1, 9).
    #[getter]
    fn reference(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.reference.clone_ref(py)
    }

    /// The torques applied (M, 2), N m.
    #[getter]
    fn controls(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.controls.clone_ref(py)
    }

    /// Distance from the reference position (M+1,), m.
    #[getter]
    fn position_error(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.position_error.clone_ref(py)
    }

    /// Heading error (M+1,), rad.
    #[getter]
    fn heading_error(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.heading_error.clone_ref(py)
    }

    /// The run's figures of merit (a dict).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.doc.metrics)
    }

    /// Whether the robot fell.
    #[getter]
    fn fell(&self) -> bool {
        self.doc.metrics.fell
    }

    /// The final distance from the plan's goal position (m).
    #[getter]
    fn final_position_error(&self) -> f64 {
        self.doc.metrics.final_position_error
    }

    /// The summary over seeds (median and worst figures), `None` for one seed.
    #[getter]
    fn seeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.doc.seeds)
    }

    /// Every seed's metrics (a list of dicts in seed order); `None` for a track read from a file.
    #[getter]
    fn seed_metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.seed_metrics)
    }

    /// The step solves of `nmpc` over every seed (a dict), `None` for the other controllers.
    #[getter]
    fn timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.doc.timing)
    }

    /// The actuator's limits the plant applied (a dict), if recorded.
    #[getter]
    fn actuator<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.doc.actuator)
    }

    /// `nmpc`'s budget and bounds (a dict), `None` for the other controllers.
    #[getter]
    fn nmpc<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.doc.nmpc)
    }

    /// The controller ("tvlqr", "nmpc", ...).
    #[getter]
    fn controller(&self) -> &'static str {
        self.doc.controller.name()
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.doc.scenario.clone()
    }

    /// The seed of this run.
    #[getter]
    fn seed(&self) -> u64 {
        self.doc.seed
    }

    /// The plan's (control) step, s.
    #[getter]
    fn h(&self) -> f64 {
        self.doc.h
    }

    /// Plant steps per control step.
    #[getter]
    fn plant_substeps(&self) -> usize {
        self.doc.plant_substeps
    }

    /// Write the run as `wip track -o` does (`wip-track/1`), atomically; missing folders are made.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let text = self.to_json(py)?;
        write_file(py, &path, text.as_bytes())
    }

    /// The document as JSON text (what `save` writes).
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        serde_json::to_string(&self.document(py)?).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The run's time series as CSV (`wip track --csv`).
    fn to_csv(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.document(py)?.to_csv())
    }

    fn __repr__(&self) -> String {
        let m = &self.doc.metrics;
        format!(
            "Track({} on {}, seed {}: {}, final position error {:.3e} m)",
            self.doc.controller.name(),
            self.doc.scenario,
            self.doc.seed,
            if m.fell { "fell" } else { "upright" },
            m.final_position_error
        )
    }
}

/// A scenario from a path (as `wip track --scenario` reads it), a dict or JSON text.
fn scenario_of(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    plan: &LoadedPlan,
) -> PyResult<Scenario> {
    let (text, located) = if let Ok(text) = scenario.extract::<String>() {
        if !text.trim_start().starts_with('{') {
            return path_scenario(py, PathBuf::from(text), plan);
        }
        (text, Located::Text)
    } else if scenario.hasattr("__fspath__")? {
        return path_scenario(py, scenario.extract()?, plan);
    } else if scenario.hasattr("keys")? {
        (dict_json(py, scenario, "ScenarioError")?, Located::Dict)
    } else {
        return Err(PyTypeError::new_err(format!(
            "a scenario is a dict, a JSON string or a path, not {}",
            scenario.get_type().name()?
        )));
    };
    let failed = |e: wip_track::TrackError| errors::track_error(py, &e, None, located);
    // As the command's reader does for a file: a name, the plan's torque
    // bound by default, checked against the plan.
    let mut sc = Scenario::from_json_str(&text).map_err(failed)?;
    sc.run.name.get_or_insert_with(|| "scenario".into());
    sc.plant.tau_max.get_or_insert(plan.tau_max);
    sc.check_against(plan.reference.duration())
        .map_err(failed)?;
    wip_track::plant_steps(&plan.reference, &sc).map_err(failed)?;
    Ok(sc)
}

fn path_scenario(py: Python<'_>, path: PathBuf, plan: &LoadedPlan) -> PyResult<Scenario> {
    wip_batch::inputs::load_scenario(&path, None, plan).map_err(|e| errors::input_error(py, &e))
}

/// Track a plan in closed loop under a scenario's disturbances (`wip track`).
///
/// `plan` is a `wip.Plan` or a plan file; `scenario` a scenario file, a
/// dict or JSON text (examples/scenarios/). `controller` overrides the
/// scenario's ("open-loop", "paper-lqr", "lqr-rest", "tvlqr", "tvlqr-dob",
/// "nmpc"), `seeds` its number of seeds (1 to 100000); the seeds run on
/// `threads` threads (default: one per core) with the same result as on
/// one, bit for bit. The run releases the GIL; Ctrl-C raises
/// `KeyboardInterrupt` at once, and the seeds not yet started are not run
/// (each thread ends after its run under way). Nothing is printed unless
/// `verbose`.
///
/// >>> run = wip.track(plan, {"disturbances": {"pushes": [{"t": 1.0, "d_valpha": 2.0}]}})
/// >>> run.metrics["final_position_error"] < 0.01
/// True
#[pyfunction]
#[pyo3(signature = (plan, scenario, *, controller=None, seeds=None, threads=None, verbose=false))]
pub fn track(
    py: Python<'_>,
    plan: &Bound<'_, PyAny>,
    scenario: &Bound<'_, PyAny>,
    controller: Option<&str>,
    seeds: Option<usize>,
    threads: Option<usize>,
    verbose: bool,
) -> PyResult<Track> {
    let doc = plan_doc(py, plan)?;
    let loaded = with_doc!(&doc, d => LoadedPlan::of(d.as_ref()))
        .map_err(|e| errors::track_error(py, &e, None, Located::Text))?;
    let sc = scenario_of(py, scenario, &loaded)?;
    let kind = controller
        .map(crate::choices::controller)
        .transpose()?
        .unwrap_or(sc.design.controller);
    let n = seeds.unwrap_or(sc.run.seeds);
    if n == 0 || n > wip_track::MAX_SEEDS {
        return Err(PyValueError::new_err(format!(
            "seeds {n}: must be between 1 and {}",
            wip_track::MAX_SEEDS
        )));
    }
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let stop = Arc::new(AtomicBool::new(false));
    let seen = Some(stop.clone());
    let finished = detached::run(py, verbose, OnInterrupt::Abandon(seen), move |lines| {
        let controller = Controller::design(kind, &loaded.reference, &sc)?;
        let runs =
            wip_track::run_seeds_until(&loaded.reference, &controller, &sc, n, threads, &stop)?;
        let name = sc.run.name.clone().unwrap_or_default();
        let summary = (n > 1).then_some(&runs.summary);
        let mut doc = wip_track::track_document(
            kind,
            &name,
            loaded.reference.h,
            sc.plant.substeps,
            &runs.worst,
            summary,
        );
        doc.timing = runs.timing.clone();
        lines.say(format!(
            "{kind} on {name}: {} of {n} run(s) fell, worst final position error {:.3e} m",
            runs.summary.n_fell, runs.worst.metrics.final_position_error
        ));
        Ok::<_, wip_track::TrackError>((doc, runs.metrics))
    })?;
    match (finished.value, finished.interrupted) {
        (_, Some(e)) => Err(e),
        (Some(Ok((doc, metrics))), None) => Ok(Track::new(py, doc, Some(metrics))),
        (Some(Err(e)), None) => Err(errors::track_error(py, &e, None, Located::Text)),
        (None, None) => Err(PyValueError::new_err("internal error: the run did not end")),
    }
}

/// Read a track result file (`wip-track/1`) through the command's reader.
#[pyfunction]
pub fn load_track(py: Python<'_>, path: PathBuf) -> PyResult<Track> {
    let doc = wip_format::read_track(&path).map_err(|e| errors::format_error(py, &e))?;
    Ok(Track::new(py, doc, None))
}

/// A track document from a `wip.Track` or a track file.
pub fn track_doc(py: Python<'_>, track: &Bound<'_, PyAny>) -> PyResult<wip_format::Track> {
    match track.cast::<Track>() {
        Ok(t) => t.get().document(py),
        Err(_) => {
            let path: PathBuf = track.extract()?;
            wip_format::read_track(&path).map_err(|e| errors::format_error(py, &e))
        }
    }
}
