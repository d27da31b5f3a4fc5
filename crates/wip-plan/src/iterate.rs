//! A solve's iterates outside the solve: the last accepted one shared with
//! another thread while IPOPT runs ([`LastIterate`]), and the plan of a
//! bare iterate ([`iterate_plan`]), which a second Ctrl-C saves without
//! waiting for the solver.

use crate::error::PlanError;
use crate::plan::{Plan, Versions, PLAN_FORMAT};
use crate::spec::Spec;

/// The last accepted iterate of a running solve (its iteration number and
/// the NLP vector `z`), shared with another thread.
#[derive(Debug, Clone, Default)]
pub struct LastIterate(std::sync::Arc<std::sync::Mutex<Option<Iterate>>>);

/// An iteration number and its NLP vector `z`.
type Iterate = (usize, Vec<f64>);

impl LastIterate {
    /// Nothing recorded yet.
    pub fn new() -> LastIterate {
        LastIterate::default()
    }

    /// The iteration number and `z` of the last accepted iterate, if any
    /// (`None` as well while the solver thread is writing it).
    pub fn get(&self) -> Option<(usize, Vec<f64>)> {
        self.0.try_lock().ok().and_then(|g| g.clone())
    }

    pub(crate) fn set(&self, iteration: usize, z: &[f64]) {
        if let Ok(mut g) = self.0.lock() {
            match g.as_mut() {
                Some((i, v)) => {
                    *i = iteration;
                    v.clear();
                    v.extend_from_slice(z);
                }
                None => *g = Some((iteration, z.to_vec())),
            }
        }
    }
}

/// The timing of a plan at the NLP point `z` of `spec`: its step, its
/// time scale (free final time) and the time of every node.
pub(crate) struct Grid {
    /// The true step (s): `s·h` with a free final time (the mean step with
    /// a time scale per segment).
    pub h: f64,
    /// The time scale, with a free final time (per segment: the final
    /// time's ratio to the spec's).
    pub time_scale: Option<f64>,
    /// The time of every node (s).
    pub t: Vec<f64>,
    /// With a time scale per segment: each segment's steps and scale.
    pub segments: Vec<wip_format::TimeSegment>,
}

impl Grid {
    /// The grid of `spec` at `z` (which holds the time scales after the
    /// states and controls when the final time is free).
    pub fn of(spec: &Spec, z: &[f64]) -> Grid {
        let first = spec.layout().n_vars();
        if spec.time_segments.len() > 1 {
            return Grid::of_segments(spec, &z[first..first + spec.time_segments.len()]);
        }
        let scale = spec.time_scale.map(|_| z[first]);
        let h = scale.map_or(spec.h, |s| spec.h * s);
        Grid {
            h,
            time_scale: scale,
            t: (0..=spec.n_steps).map(|k| k as f64 * h).collect(),
            segments: Vec::new(),
        }
    }

    /// The grid of segments of `scales[j]` times the spec's step each.
    fn of_segments(spec: &Spec, scales: &[f64]) -> Grid {
        let segments: Vec<wip_format::TimeSegment> = spec
            .time_segments
            .iter()
            .zip(scales)
            .map(|(r, &s)| wip_format::TimeSegment {
                steps: r.len(),
                time_scale: s,
                h: spec.h * s,
            })
            .collect();
        let mut t = Vec::with_capacity(spec.n_steps + 1);
        t.push(0.0);
        for s in &segments {
            for _ in 0..s.steps {
                t.push(t[t.len() - 1] + s.h);
            }
        }
        let duration = t[spec.n_steps];
        Grid {
            h: duration / spec.n_steps as f64,
            time_scale: Some(duration / (spec.n_steps as f64 * spec.h)),
            t,
            segments,
        }
    }

    /// The spec's pinned poses at their true times on this grid.
    pub fn waypoints(&self, spec: &Spec) -> Vec<crate::NodePose> {
        spec.poses
            .iter()
            .map(|p| crate::NodePose {
                t: if spec.time_scale.is_some() {
                    self.t[p.node]
                } else {
                    p.t
                },
                ..*p
            })
            .collect()
    }
}

/// The number of NLP variables of `spec`: the states, the controls and,
/// with a free final time, the time scale.
pub(crate) fn n_variables(spec: &Spec) -> usize {
    spec.layout().n_vars() + spec.time_segments.len()
}

/// The plan of the bare iterate `z` of IPOPT's iteration `iteration` of a
/// solve of `spec` (as [`LastIterate::get`] gives it): marked interrupted
/// and not converged, without multipliers or diagnosis, on the iterate's
/// own time grid (with a free final time, its time scale and the scaled
/// step). A `z` of another size is an error.
pub fn iterate_plan(spec: &Spec, iteration: usize, z: &[f64]) -> Result<Plan, PlanError> {
    let want = n_variables(spec);
    if z.len() != want {
        return Err(PlanError::IterateSize { got: z.len(), want });
    }
    let grid = Grid::of(spec, z);
    let (states, controls) = spec.layout().unpack(z);
    let mut plan = Plan::from_motion(
        "interrupted",
        spec.params,
        spec.bounds,
        grid.h,
        states,
        controls,
    );
    plan.format = PLAN_FORMAT.into();
    plan.converged = false;
    plan.message = format!(
        "interrupted twice: the iterate of IPOPT's iteration {iteration}, saved at once \
         without the solver's final record (no multipliers, no diagnosis)"
    );
    plan.iterations = iteration;
    plan.solve_seconds = f64::NAN;
    plan.function_seconds = f64::NAN;
    plan.model = spec.model;
    plan.hessian = Some(spec.hessian);
    plan.init = Some(spec.init.clone());
    plan.waypoints = grid.waypoints(spec);
    plan.time_scale = grid.time_scale;
    plan.t = grid.t;
    plan.segments = grid.segments;
    plan.obstacles = spec.obstacles.clone();
    plan.robot_radius = (!spec.obstacles.is_empty()).then_some(spec.robot_radius);
    plan.spec = Some(spec.raw.clone());
    plan.versions = Versions {
        wip: env!("CARGO_PKG_VERSION").into(),
        ipopt: ipopt::ipopt_version().into(),
    };
    Ok(plan)
}
