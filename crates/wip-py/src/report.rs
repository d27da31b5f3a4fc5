//! `wip.report`: the self-contained HTML report of `wip report`.

use crate::errors;
use crate::plan::{plan_doc, with_doc, write_file};
use crate::track::track_doc;
use pyo3::prelude::*;
use std::path::PathBuf;

/// The HTML report of a plan and closed-loop runs over it (`wip report`):
/// the path, controls, tilt, rates, errors and energy plotted, a 3-D
/// animation, the solve's and the runs' figures; no network needed.
///
/// `plan` is a `wip.Plan` or a plan file, `tracks` `wip.Track`s or track
/// files (none by default). With `path` the page is written there (atomically, folders made)
/// and the path returned; without, the page's HTML is returned.
///
/// >>> wip.report(plan, [run], "out/report.html")
/// 'out/report.html'
#[pyfunction]
#[pyo3(signature = (plan, tracks=None, path=None))]
pub fn report(
    py: Python<'_>,
    plan: &Bound<'_, PyAny>,
    tracks: Option<Vec<Bound<'_, PyAny>>>,
    path: Option<PathBuf>,
) -> PyResult<String> {
    let doc = plan_doc(py, plan)?;
    let tracks = tracks
        .unwrap_or_default()
        .iter()
        .map(|t| track_doc(py, t))
        .collect::<PyResult<Vec<_>>>()?;
    let html = with_doc!(&doc, d => wip_report::plan_report(d.as_ref(), &tracks))
        .map_err(|e| errors::raise(py, "ReportError", e.to_string(), errors::At::default()))?;
    match path {
        None => Ok(html),
        Some(p) => {
            write_file(py, &p, html.as_bytes())?;
            Ok(p.display().to_string())
        }
    }
}
