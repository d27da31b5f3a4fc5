//! A plan job: its spec (with the job's overrides) solved into a plan, in a
//! thread or, for MUMPS beside other threads, in a worker process.

use crate::inputs::{load_spec, merge_json};
use crate::manifest::Job;
use crate::record::{failed_record, new_record};
use crate::run::{Ctx, Finished};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use wip_format::batch::{JobStatus, ManifestJob, PlanFigures};
use wip_plan::{LinearSolverKind, PlanSettings, Spec};

/// Solve `spec` with the batch's interrupt flag; `None` when interrupted.
pub(crate) fn solve(
    spec: &Spec,
    interrupt: &std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Option<Result<wip_plan::Plan, wip_plan::PlanError>> {
    let settings = PlanSettings {
        print_level: Some(0),
        interrupt: Some(interrupt.clone()),
        // The batch runs its jobs in parallel already: a job's multi-start
        // takes its starts one after the other (the plan is the same).
        threads: Some(1),
        ..Default::default()
    };
    let result = wip_plan::solve(spec, &settings, None);
    (!interrupt.load(std::sync::atomic::Ordering::SeqCst)).then_some(result)
}

/// The record and the plan document of a solve.
pub(crate) fn plan_result(job: &Job, started: Instant, plan: &wip_plan::Plan) -> Finished {
    let mut r = new_record(job, started);
    if !plan.converged {
        r.status = JobStatus::NotConverged;
        r.reason = Some(plan.message.clone());
    }
    r.plan = Some(PlanFigures {
        status: plan.status.clone(),
        iterations: plan.iterations,
        objective: plan.objective,
        solve_seconds: plan.solve_seconds,
        max_dynamics_residual: plan.max_dynamics_residual,
    });
    match serde_json::to_string_pretty(plan) {
        Ok(s) => (r, Some(s.into_bytes())),
        Err(e) => (
            failed_record(job, started, format!("writing the plan: {e}")),
            None,
        ),
    }
}

/// Run a plan job in this thread, or (MUMPS with other threads about, when
/// `may_spawn` and a worker command is set) in a worker process. `None`
/// when interrupted (nothing is written).
pub(crate) fn run_plan(ctx: &Ctx, job: &Job, may_spawn: bool) -> Option<Finished> {
    let started = Instant::now();
    let ManifestJob::Plan(p) = &job.spec else {
        return None;
    };
    let path = ctx.manifest.base.join(&p.spec);
    let settings = ctx.settings;
    let spec = match load_spec(&path, p.overrides.as_ref(), settings.linear_solver) {
        Ok(s) => s,
        Err(e) => return Some((failed_record(job, started, e.to_string()), None)),
    };
    if let (true, true, LinearSolverKind::Mumps, Some(worker)) = (
        may_spawn,
        settings.threads > 1,
        spec.solver.linear_solver,
        &settings.worker,
    ) {
        return crate::worker::run_in_worker(ctx, job, worker, started);
    }
    Some(match solve(&spec, &settings.interrupt)? {
        Ok(plan) => plan_result(job, started, &plan),
        Err(e) => (failed_record(job, started, e.to_string()), None),
    })
}

/// A rough cost of a plan job for the schedule: its nodes times one plus its
/// distance rows per node (obstacles, waypoint tolerances), from the spec's
/// JSON with the overrides (each spec file read once); 0 when it cannot be read.
pub(crate) fn plan_cost(
    base: &Path,
    job: &Job,
    texts: &mut HashMap<PathBuf, Option<serde_json::Value>>,
) -> f64 {
    let ManifestJob::Plan(p) = &job.spec else {
        return 0.0;
    };
    let path = base.join(&p.spec);
    let Some(mut v) = texts
        .entry(path.clone())
        .or_insert_with(|| crate::inputs::read_object(&path).ok())
        .clone()
    else {
        return 0.0;
    };
    for (k, o) in p.overrides.iter().flatten() {
        merge_json(&mut v[k.as_str()], o);
    }
    let h = v["h"].as_f64().filter(|h| *h > 0.0).unwrap_or(1.0);
    let nodes = (v["goal"]["t"].as_f64().unwrap_or(0.0) / h).clamp(0.0, 1e7);
    let obstacles = v["obstacles"].as_array().map_or(0, Vec::len);
    let tolerances = v["waypoints"].as_array().map_or(0, |w| {
        w.iter().filter(|p| p.get("tolerance").is_some()).count()
    });
    nodes * (1 + obstacles + tolerances) as f64
}
