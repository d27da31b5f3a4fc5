//! The extension module `wip._wip` of the Python package `wip`: thin
//! bindings over the libraries (`wip-plan`, `wip-track`, `wip-model`,
//! `wip-report`, `wip-batch`, `wip-format`), with NumPy arrays.
//!
//! Each file binds one concept: `spec.rs` (the spec and its errors), `plan.rs`
//! (solving, plans, replays), `track.rs` (closed-loop runs), `model.rs` (the
//! variational model for users' own NLPs), `lqr.rs`, `report.rs`, `batch.rs`.
//! `detached.rs` runs the long calls on a thread of their own with the GIL
//! released, answering Ctrl-C; `errors.rs` maps every library error to the
//! package's exceptions (python/wip/_errors.py); `arrays.rs` and `choices.rs`
//! convert arguments and results. The Python side (python/wip) adds the
//! status enum, the batch helper and the type stubs.
#![warn(clippy::too_many_lines)]
#![forbid(unsafe_code)]

mod arrays;
mod batch;
mod choices;
mod detached;
mod errors;
mod lqr;
mod model;
mod plan;
mod report;
mod spec;
mod status;
mod track;

use pyo3::prelude::*;

/// Large allocations get transparent huge pages, as in the `wip` command:
/// the same allocator under the same solves.
#[global_allocator]
static ALLOCATOR: ipopt_kkt::HugePageAllocator = ipopt_kkt::HugePageAllocator;

/// The extension module; `import wip` re-exports what users need.
#[pymodule]
fn _wip(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("IPOPT_VERSION", ipopt::ipopt_version())?;
    m.add_class::<spec::Spec>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<plan::Multipliers>()?;
    m.add_class::<plan::Replay>()?;
    m.add_class::<track::Track>()?;
    m.add_class::<model::Model>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::load_plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::replay, m)?)?;
    m.add_function(wrap_pyfunction!(plan::solve_seconds_in_rust, m)?)?;
    m.add_function(wrap_pyfunction!(track::track, m)?)?;
    m.add_function(wrap_pyfunction!(track::load_track, m)?)?;
    m.add_function(wrap_pyfunction!(model::pack, m)?)?;
    m.add_function(wrap_pyfunction!(model::unpack, m)?)?;
    m.add_function(wrap_pyfunction!(lqr::lqr_paper, m)?)?;
    m.add_function(wrap_pyfunction!(report::report, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::merge_batch, m)?)?;
    Ok(())
}
