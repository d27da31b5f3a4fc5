//! A track job: its plan (a file, or its spec solved once per process), its
//! scenario and controller, and its seeds split into chunks that run on any
//! thread and are gathered in seed order.

use crate::inputs::{load_plan, load_scenario, load_spec, merge_json, LoadedPlan};
use crate::manifest::Job;
use crate::record::{failed_record, new_record};
use crate::run::{Ctx, Finished, Unit};
use std::ops::Range;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;
use wip_format::batch::{ManifestJob, TrackFigures, TrackJob, MAX_JOB_SEEDS};
use wip_format::Metrics;
use wip_track::{simulate, track_document, Controller, ControllerKind, Scenario};

/// A track job in progress: its set-up (shared by its chunks, dropped when
/// it ends) and its runs' metrics so far.
pub(crate) struct TrackState {
    chunks: usize,
    prepared: Mutex<Option<Arc<Result<PreparedTrack, String>>>>,
    progress: Mutex<TrackProgress>,
    started: OnceLock<Instant>,
}

#[derive(Default)]
struct TrackProgress {
    metrics: Vec<Option<Metrics>>,
    chunks_done: usize,
    error: Option<String>,
    finished: bool,
}

/// What the runs of a track job need: the reference, the scenario, the controller.
struct PreparedTrack {
    plan: Arc<LoadedPlan>,
    scenario: Scenario,
    controller: Controller,
    kind: ControllerKind,
    first_seed: u64,
    n: usize,
}

fn track_job(job: &Job) -> Option<&TrackJob> {
    match &job.spec {
        ManifestJob::Track(t) => Some(t),
        ManifestJob::Plan(_) => None,
    }
}

/// The number of seeds a track job runs (its `seeds`, else its scenario's
/// with the job's scenario overrides); `None` when the scenario cannot be read.
fn seed_count(ctx: &Ctx, t: &TrackJob) -> Option<usize> {
    if let Some(n) = t.seeds {
        return Some(n);
    }
    let mut v = crate::inputs::read_object(&ctx.manifest.base.join(&t.scenario)).ok()?;
    for (k, o) in t.scenario_overrides.iter().flatten() {
        merge_json(&mut v[k.as_str()], o);
    }
    let n = v["seeds"].as_u64().unwrap_or(1);
    Some((n as usize).clamp(1, MAX_JOB_SEEDS))
}

/// The units of a track job: chunks of about a share per thread, at most
/// 2048 seeds each; a scenario that cannot be read makes one chunk, whose
/// set-up fails the job.
pub(crate) fn track_units(ctx: &Ctx, slot: usize, job: &Job) -> Vec<Unit> {
    let Some(t) = track_job(job) else {
        return Vec::new();
    };
    let n = seed_count(ctx, t).unwrap_or(1);
    let chunk = n.div_ceil(ctx.settings.threads).clamp(1, 2048);
    let ranges: Vec<Range<usize>> = (0..n)
        .step_by(chunk)
        .map(|a| a..(a + chunk).min(n))
        .collect();
    let state = Arc::new(TrackState {
        chunks: ranges.len(),
        prepared: Mutex::new(None),
        progress: Mutex::new(TrackProgress::default()),
        started: OnceLock::new(),
    });
    ranges
        .into_iter()
        .map(|seeds| Unit::Seeds {
            job: slot,
            state: state.clone(),
            seeds,
        })
        .collect()
}

/// The plan a track job follows: its plan file, or its spec solved (once per process).
fn track_plan(ctx: &Ctx, t: &TrackJob) -> Result<Arc<LoadedPlan>, String> {
    let base = &ctx.manifest.base;
    if let Some(p) = &t.plan {
        return load_plan(&base.join(p))
            .map(Arc::new)
            .map_err(|e| e.to_string());
    }
    let Some(spec) = &t.spec else {
        return Err("the job has neither `plan` nor `spec`".into());
    };
    let path = base.join(spec);
    let key = serde_json::json!([path, t.overrides]).to_string();
    let cell = {
        let mut plans = ctx.plans.lock().unwrap_or_else(|e| e.into_inner());
        plans.entry(key).or_default().clone()
    };
    cell.get_or_init(|| {
        let spec = load_spec(&path, t.overrides.as_ref(), ctx.settings.linear_solver)
            .map_err(|e| e.to_string())?;
        let plan = crate::plan_job::solve(&spec, &ctx.settings.interrupt)
            .ok_or("interrupted")?
            .map_err(|e| e.to_string())?;
        LoadedPlan::of(&plan)
            .map(Arc::new)
            .map_err(|e| e.to_string())
    })
    .clone()
}

/// The set-up of a track job: its plan, scenario and controller.
fn prepare(ctx: &Ctx, job: &Job) -> Result<PreparedTrack, String> {
    let t = track_job(job).ok_or("not a track job")?;
    let plan = track_plan(ctx, t)?;
    let path = ctx.manifest.base.join(&t.scenario);
    let mut sc =
        load_scenario(&path, t.scenario_overrides.as_ref(), &plan).map_err(|e| e.to_string())?;
    if let Some(s) = t.seed {
        sc.run.seed = s;
    }
    let kind = t.controller.unwrap_or(sc.design.controller);
    let n = t.seeds.unwrap_or(sc.run.seeds);
    if n == 0 || n > MAX_JOB_SEEDS {
        return Err(format!("seeds: {n} must be between 1 and {MAX_JOB_SEEDS}"));
    }
    let controller = Controller::design(kind, &plan.reference, &sc)
        .map_err(|e| format!("designing {kind}: {e}"))?;
    Ok(PreparedTrack {
        first_seed: sc.run.seed,
        plan,
        scenario: sc,
        controller,
        kind,
        n,
    })
}

/// Simulate seeds `range` of a prepared job.
fn simulate_range(
    ctx: &Ctx,
    p: &PreparedTrack,
    range: Range<usize>,
) -> Result<Vec<Metrics>, String> {
    range
        .filter(|&i| i < p.n)
        .map(|i| {
            if ctx.interrupted() {
                return Err("interrupted".to_string());
            }
            let seed = p.first_seed.wrapping_add(i as u64);
            simulate(&p.plan.reference, &p.controller, &p.scenario, seed)
                .map(|r| r.metrics)
                .map_err(|e| format!("seed {seed}: {e}"))
        })
        .collect()
}

/// Run the seeds `range` of a track job; the chunk that completes the job
/// summarises it. `Some` from that chunk only.
pub(crate) fn run_chunk(
    ctx: &Ctx,
    job: &Job,
    state: &TrackState,
    range: Range<usize>,
) -> Option<Finished> {
    let started = *state.started.get_or_init(Instant::now);
    let prepared = {
        let mut slot = state.prepared.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert_with(|| Arc::new(prepare(ctx, job)))
            .clone()
    };
    let result = match prepared.as_ref() {
        Ok(p) => simulate_range(ctx, p, range.clone()),
        Err(e) => Err(e.clone()),
    };
    let (metrics, error) = {
        let mut pr = state.progress.lock().unwrap_or_else(|e| e.into_inner());
        if let Ok(p) = prepared.as_ref() {
            if pr.metrics.len() < p.n {
                pr.metrics.resize(p.n, None);
            }
        }
        match result {
            Ok(ms) => {
                for (i, m) in range.zip(ms) {
                    if let Some(slot) = pr.metrics.get_mut(i) {
                        *slot = Some(m);
                    }
                }
            }
            Err(e) => {
                pr.error.get_or_insert(e);
            }
        }
        pr.chunks_done += 1;
        if pr.chunks_done < state.chunks || pr.finished {
            return None;
        }
        pr.finished = true;
        (std::mem::take(&mut pr.metrics), pr.error.take())
    };
    // The last chunk: the set-up is no longer needed by anyone else.
    *state.prepared.lock().unwrap_or_else(|e| e.into_inner()) = None;
    if ctx.interrupted() {
        return None;
    }
    let fail = |reason: String| Some((failed_record(job, started, reason), None));
    match (error, prepared.as_ref()) {
        (Some(e), _) => fail(e),
        (None, Err(e)) => fail(e.clone()),
        (None, Ok(p)) => Some(summarise(job, started, p, metrics)),
    }
}

/// The record and document of a finished track job: the worst seed run
/// again for its series, with the summary over the seeds.
fn summarise(
    job: &Job,
    started: Instant,
    p: &PreparedTrack,
    metrics: Vec<Option<Metrics>>,
) -> Finished {
    let fail = |reason: String| (failed_record(job, started, reason), None);
    if metrics.len() != p.n || metrics.iter().any(Option::is_none) {
        return fail(
            "the scenario's number of seeds changed while the batch ran; run it again".into(),
        );
    }
    let metrics: Vec<Metrics> = metrics.into_iter().flatten().collect();
    let seeds: Vec<u64> = (0..p.n as u64)
        .map(|i| p.first_seed.wrapping_add(i))
        .collect();
    let Some(summary) = wip_track::metrics::summarise(&seeds, &metrics) else {
        return fail("no runs".into());
    };
    let worst = match simulate(
        &p.plan.reference,
        &p.controller,
        &p.scenario,
        summary.worst_seed,
    ) {
        Ok(r) => r,
        Err(e) => return fail(format!("seed {}: {e}", summary.worst_seed)),
    };
    let name = p.scenario.run.name.clone().unwrap_or_default();
    let doc = track_document(
        p.kind,
        &name,
        p.plan.reference.h,
        p.scenario.plant.substeps,
        &worst,
        (p.n > 1).then_some(&summary),
    );
    let bytes = match serde_json::to_string(&doc) {
        Ok(s) => s.into_bytes(),
        Err(e) => return fail(format!("writing the result: {e}")),
    };
    let mut r = new_record(job, started);
    r.track = Some(TrackFigures {
        scenario: name,
        controller: p.kind,
        first_seed: p.first_seed,
        final_position_errors: metrics.iter().map(|m| m.final_position_error).collect(),
        summary,
        actuator: Some(worst.actuator),
    });
    if !p.plan.converged {
        r.reason = Some("the plan did not converge; tracked anyway".into());
    }
    (r, Some(bytes))
}
