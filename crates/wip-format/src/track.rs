//! The track result document `wip-track/1`: what `wip track` writes and
//! `wip report` reads (docs/CONTRACTS.md).

use crate::choices::ControllerKind;
use crate::num::csv;
use crate::plan::{Bounds, CSV_STATE_COLUMNS, CSV_TORQUE_COLUMNS};
use crate::read::{check_finite_rows, nan_if_null, nan_if_null_vec, Document, Problem};
use serde::{Deserialize, Serialize};
use wip_model::state::{Control, State, CONTROL_NAMES, STATE_NAMES};

/// The format tag of track result files.
pub const TRACK_FORMAT: &str = "wip-track/1";

/// The metrics of one run (the track result's `metrics` object).
///
/// When the robot fell, the run stops there and the "final" values are those at the fall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Largest distance between the plant's and the plan's position (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_position_error: f64,
    /// That distance at the end of the run (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub final_position_error: f64,
    /// `θ − θ_ref` at the end of the run (rad).
    #[serde(deserialize_with = "nan_if_null")]
    pub final_heading_error: f64,
    /// Largest `|α|` (rad).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_abs_alpha: f64,
    /// `|α|` passed the bound or a plant step failed.
    pub fell: bool,
    /// When it fell (s), if it did.
    pub fell_at: Option<f64>,
    /// `Σ h_plant |τ|²` of the commanded torques (N² m² s).
    #[serde(deserialize_with = "nan_if_null")]
    pub control_effort: f64,
    /// Largest `|τ|` of the commanded torques, either wheel (N m; after the
    /// clamp when the run saturates). NaN where a file has none.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_abs_torque: f64,
    /// Plant steps whose command exceeded the torque limit (the run's
    /// `actuator.tau_max`, by more than [`TORQUE_LIMIT_TOLERANCE`]): clamped
    /// to it when the run saturates, applied beyond it when it does not.
    /// 0 where a file has none.
    #[serde(default)]
    pub steps_over_torque_limit: usize,
    /// Why the run ended as a fall (absent when it did not fall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fall_cause: Option<FallCause>,
}

/// What ended a run as a fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FallCause {
    /// `|α|` passed the scenario's `alpha_fall`.
    Tilt,
    /// The plant's explicit step had no real solution from its state.
    NoStep,
    /// The plant's state stopped being finite (an overflow).
    NotFinite,
}

impl FallCause {
    /// The cause in words, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            FallCause::Tilt => "the tilt passed alpha_fall",
            FallCause::NoStep => "the plant's step has no real solution",
            FallCause::NotFinite => "the plant's state is not finite",
        }
    }
}

/// How far past `tau_max` (relative) a command may be and not count in
/// [`Metrics::steps_over_torque_limit`]: what a solver's bound tolerance
/// lets through (IPOPT relaxes bounds by 1e-8) is not a torque over the limit.
pub const TORQUE_LIMIT_TOLERANCE: f64 = 1e-6;

fn nan() -> f64 {
    f64::NAN
}

/// The actuators of a run: the torque limit and whether the commands were clamped to it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// The torque limit per wheel (N m): the scenario's `tau_max`, else the plan's.
    pub tau_max: f64,
    /// The commands were clamped to `±tau_max` (the scenario's `saturate`).
    pub saturate: bool,
}

/// The settings of an `nmpc` run that bound its solves (inputs of the run,
/// unlike the measured [`Timing`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NmpcRecord {
    /// What each step's solve may take.
    pub budget: BudgetRecord,
    /// The horizon problem's hard bounds (the actuator's torque and wheel
    /// rates where the scenario gives them, else the plan's bounds).
    pub bounds: Bounds,
    /// The horizon's bound on each wheel rate `|vφ1|, |vφ2|` (rad/s), when it
    /// differs from `bounds.v_max` (the scenario's `wheel_rate_max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_rate_max: Option<f64>,
}

/// What each step's solve of an `nmpc` run may take.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetRecord {
    /// IPOPT iterations.
    pub iterations: usize,
    /// A wall-clock limit (s): a real-time run, whose torques depend on the
    /// machine and its load. `None`: none, the run is deterministic.
    pub wall_clock_seconds: Option<f64>,
    /// How long (s) a solve whose first iteration is not done at
    /// `wall_clock_seconds` may go on to finish it (`None`: no longer).
    pub first_iteration_seconds: Option<f64>,
}

/// Median and worst metrics over several seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedSummary {
    /// Number of runs.
    pub n: usize,
    /// How many fell.
    pub n_fell: usize,
    /// The seed of the worst run (fallen runs first, then the largest final position error).
    pub worst_seed: u64,
    /// Per-field medians (`fell`: more than half fell; `fell_at`: median over the fallen runs).
    pub median: Metrics,
    /// Per-field worst values (largest errors, `fell` if any fell, earliest fall).
    pub worst: Metrics,
}

/// A closed-loop run over a plan (`wip-track/1`), with the seed summary when several seeds ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Always [`TRACK_FORMAT`].
    pub format: String,
    /// The controller.
    pub controller: ControllerKind,
    /// Scenario name.
    pub scenario: String,
    /// The seed of the run whose series are given.
    pub seed: u64,
    /// The plan's step (s).
    pub h: f64,
    /// Plant steps per plan step.
    pub plant_substeps: usize,
    /// Plant times (M+1, fewer when the robot fell).
    pub t: Vec<f64>,
    /// Plant states, one per time.
    pub states: Vec<State>,
    /// Reference (plan) states at the same times.
    pub reference: Vec<State>,
    /// Commanded torques (at most one per time).
    pub controls: Vec<Control>,
    /// Position error series (m).
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub position_error: Vec<f64>,
    /// Heading error series (rad).
    #[serde(deserialize_with = "nan_if_null_vec")]
    pub heading_error: Vec<f64>,
    /// Metrics of this run.
    pub metrics: Metrics,
    /// Median and worst over the seeds (absent for a single seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<SeedSummary>,
    /// The solve times of an `nmpc` run, over all its steps and seeds
    /// (absent for the other controllers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
    /// The torque limit and whether the run clamped to it (absent in files
    /// that do not record it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator: Option<Actuator>,
    /// The budget and bounds of an `nmpc` run's solves (absent for the
    /// other controllers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nmpc: Option<NmpcRecord>,
}

/// The step solves of an `nmpc` run (the track result's `timing` object),
/// aggregated over every control step of every seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Wall-clock time of one step's solve (s).
    pub step_solve_seconds: SolveSeconds,
    /// IPOPT iterations of one step's solve.
    pub step_iterations: StepIterations,
    /// Steps whose solve took longer than the control period.
    pub deadline_misses: usize,
    /// Of those, the steps whose solve used no more CPU time than the
    /// control period: the solving thread waited for a core (the machine was
    /// busy), the solver itself was in time. A file without it reads as 0.
    #[serde(default)]
    pub deadline_misses_waiting: usize,
    /// CPU time the solving thread spent in one step's solve (s): the
    /// solver's own cost, without the time it waited for a core. Optional
    /// when read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_cpu_seconds: Option<SolveSeconds>,
    /// Steps whose solve did not converge within its budget.
    pub fallback_steps: usize,
    /// Of those, the steps that applied the stopped solve's last iterate (it
    /// kept the dynamics closely enough: the real-time iteration); the
    /// others followed the shifted previous solution or `tvlqr`. A file
    /// without it reads as 0.
    #[serde(default)]
    pub approximate_steps: usize,
    /// Number of steps solved (all seeds).
    pub steps: usize,
    /// The control period (s): the deadline of a step.
    pub control_period: f64,
    /// The step solve times binned: `counts[i]` solves took between
    /// `edges[i]` and `edges[i + 1]` seconds (the last bin includes its right edge).
    pub histogram: Histogram,
}

/// How the step solves of one or more runs ended, counted: with the times,
/// the input of [`Timing::from_steps`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepCounts {
    /// Steps whose solve took longer than the control period.
    pub deadline_misses: usize,
    /// Of those, the steps whose solve's CPU time stayed within the period.
    pub deadline_misses_waiting: usize,
    /// Steps whose solve did not converge within its budget.
    pub fallback_steps: usize,
    /// Of those, the steps that applied the stopped solve's iterate.
    pub approximate_steps: usize,
}

impl StepCounts {
    /// Counts one step whose solve took `seconds` of wall-clock and
    /// `cpu_seconds` of its thread's CPU time, at control period `period`.
    pub fn count_solve_time(&mut self, seconds: f64, cpu_seconds: f64, period: f64) {
        if seconds > period {
            self.deadline_misses += 1;
            // NaN (no thread clock) is not counted as waiting.
            if cpu_seconds <= period {
                self.deadline_misses_waiting += 1;
            }
        }
    }
}

impl std::ops::AddAssign for StepCounts {
    fn add_assign(&mut self, o: StepCounts) {
        self.deadline_misses += o.deadline_misses;
        self.deadline_misses_waiting += o.deadline_misses_waiting;
        self.fallback_steps += o.fallback_steps;
        self.approximate_steps += o.approximate_steps;
    }
}

/// Median, 99th percentile and largest step solve time (s); the
/// percentiles are nearest-rank (an actual step's time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveSeconds {
    /// Median (nearest rank: the lower middle value for an even count).
    #[serde(deserialize_with = "nan_if_null")]
    pub median: f64,
    /// 99th percentile (nearest rank).
    #[serde(deserialize_with = "nan_if_null")]
    pub p99: f64,
    /// Largest.
    #[serde(deserialize_with = "nan_if_null")]
    pub max: f64,
}

/// Median and largest iteration count of a step's solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepIterations {
    /// Median (nearest rank).
    pub median: usize,
    /// Largest.
    pub max: usize,
}

/// A histogram: `edges.len() == counts.len() + 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin edges (s), increasing.
    pub edges: Vec<f64>,
    /// Solves per bin.
    pub counts: Vec<usize>,
}

/// The entry of rank `ceil(q n)` (1-based) of sorted values: `q = 0.5` the
/// median (lower middle), `q = 0.99` the 99th percentile. `None` when empty.
fn nearest_rank<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

/// Median, p99 and largest of `sorted` (increasing); `None` when empty.
fn percentiles(sorted: &[f64]) -> Option<SolveSeconds> {
    Some(SolveSeconds {
        median: nearest_rank(sorted, 0.5)?,
        p99: nearest_rank(sorted, 0.99)?,
        max: *sorted.last()?,
    })
}

impl Timing {
    /// The timing of step solves that took `seconds` of wall-clock,
    /// `cpu_seconds` of their thread's CPU time (empty when not measured)
    /// and `iterations` (one entry per step), with the steps' `counts`, at
    /// control period `period`; the histogram has `bins` bins from 0 to the
    /// slowest solve (the data's range: a deadline far beyond the solves
    /// would put them all in the first bin; the misses are counted apart).
    /// `None` without steps.
    pub fn from_steps(
        seconds: &[f64],
        cpu_seconds: &[f64],
        iterations: &[usize],
        counts: StepCounts,
        period: f64,
        bins: usize,
    ) -> Option<Timing> {
        let mut s: Vec<f64> = seconds.to_vec();
        s.sort_by(f64::total_cmp);
        let mut it = iterations.to_vec();
        it.sort_unstable();
        let max = *s.last()?;
        let bins = bins.max(1);
        // No solve takes 0 s; a clock that says so gets the period's range.
        let top = [max, period, 1.0]
            .into_iter()
            .find(|t| t.is_finite() && *t > 0.0)
            .unwrap_or(1.0);
        let edges: Vec<f64> = (0..=bins).map(|i| top * i as f64 / bins as f64).collect();
        let mut binned = vec![0; bins];
        for &v in &s {
            let b = ((v / top) * bins as f64).floor();
            let b = if b.is_finite() {
                (b.max(0.0) as usize).min(bins - 1)
            } else {
                bins - 1
            };
            binned[b] += 1;
        }
        Some(Timing {
            step_solve_seconds: percentiles(&s)?,
            step_iterations: StepIterations {
                median: nearest_rank(&it, 0.5).unwrap_or(0),
                max: it.last().copied().unwrap_or(0),
            },
            deadline_misses: counts.deadline_misses,
            deadline_misses_waiting: counts.deadline_misses_waiting,
            step_cpu_seconds: {
                let mut cpu = cpu_seconds.to_vec();
                cpu.sort_by(f64::total_cmp);
                percentiles(&cpu)
            },
            fallback_steps: counts.fallback_steps,
            approximate_steps: counts.approximate_steps,
            steps: s.len(),
            control_period: period,
            histogram: Histogram {
                edges,
                counts: binned,
            },
        })
    }
}

impl Track {
    /// A short name for legends: `"scenario (controller, seed N)"`.
    pub fn label(&self) -> String {
        let head = if self.scenario.is_empty() {
            "tracked run"
        } else {
            &self.scenario
        };
        format!("{head} ({}, seed {})", self.controller, self.seed)
    }

    /// The time series as CSV: one row per plant time with the plant state, the
    /// reference state, the commanded torques (empty on the last row) and the
    /// errors, each column's unit in its header (the heading error in rad,
    /// as everywhere).
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t [s]");
        for n in CSV_STATE_COLUMNS {
            out.push_str(&format!(",{n}"));
        }
        for n in CSV_STATE_COLUMNS {
            out.push_str(&format!(",ref_{n}"));
        }
        for n in CSV_TORQUE_COLUMNS {
            out.push_str(&format!(",{n}"));
        }
        out.push_str(",position_error [m],heading_error [rad]\n");
        for (k, t) in self.t.iter().enumerate() {
            out.push_str(&csv(*t));
            for v in self.states[k]
                .iter()
                .chain(self.reference.get(k).into_iter().flatten())
            {
                out.push(',');
                out.push_str(&csv(*v));
            }
            match self.controls.get(k) {
                Some(u) => out.push_str(&format!(",{},{}", csv(u[0]), csv(u[1]))),
                None => out.push_str(",,"),
            }
            let pe = self.position_error.get(k).copied().unwrap_or(f64::NAN);
            let he = self.heading_error.get(k).copied().unwrap_or(f64::NAN);
            out.push_str(&format!(",{},{}\n", csv(pe), csv(he)));
        }
        out
    }
}

impl Document for Track {
    const FORMAT: &'static str = TRACK_FORMAT;
    const KIND: &'static str = "track result";

    /// Format tag, a positive step and at least one plant step per plan step,
    /// at least two finite non-decreasing times, one state, reference state
    /// and error per time, one torque per time but the last (fewer when the
    /// robot fell), finite states.
    fn validate(&self) -> Result<(), Problem> {
        if self.format != TRACK_FORMAT {
            return Err(Problem::new(
                "format",
                format!("is {:?}, expected {TRACK_FORMAT:?}", self.format),
            ));
        }
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(Problem::new(
                "h",
                format!("must be a positive number of seconds, got {}", self.h),
            ));
        }
        if self.plant_substeps == 0 {
            return Err(Problem::new("plant_substeps", "must be at least 1"));
        }
        let m = self.t.len();
        if m < 2 {
            return Err(Problem::new(
                "t",
                format!("has {m} entries, need at least 2"),
            ));
        }
        for (i, w) in self.t.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite()) || w[1] < w[0] {
                return Err(Problem::new(
                    format!("t[{}]", i + 1),
                    format!(
                        "times must be finite and non-decreasing ({} then {})",
                        w[0], w[1]
                    ),
                ));
            }
        }
        for (name, len) in [
            ("states", self.states.len()),
            ("reference", self.reference.len()),
            ("position_error", self.position_error.len()),
            ("heading_error", self.heading_error.len()),
        ] {
            if len != m {
                return Err(Problem::new(
                    name,
                    format!("has {len} entries but `t` has {m}"),
                ));
            }
        }
        if self.controls.len() >= m {
            return Err(Problem::new(
                "controls",
                format!(
                    "has {} rows; {m} times have at most {} torques (none at the last time)",
                    self.controls.len(),
                    m - 1
                ),
            ));
        }
        check_finite_rows("states", &self.states, &STATE_NAMES)?;
        check_finite_rows("reference", &self.reference, &STATE_NAMES)?;
        check_finite_rows("controls", &self.controls, &CONTROL_NAMES)?;
        if let Some(a) = &self.actuator {
            if !(a.tau_max.is_finite() && a.tau_max > 0.0) {
                return Err(Problem::new(
                    "actuator.tau_max",
                    format!("must be a positive number of N m, got {}", a.tau_max),
                ));
            }
        }
        if let Some(n) = &self.nmpc {
            n.bounds
                .check()
                .map_err(|p| Problem::new(format!("nmpc.{}", p.field), p.message))?;
            if n.budget.iterations == 0 {
                return Err(Problem::new("nmpc.budget.iterations", "must be at least 1"));
            }
        }
        if let Some(t) = &self.timing {
            let h = &t.histogram;
            if h.edges.len() != h.counts.len() + 1 {
                return Err(Problem::new(
                    "timing.histogram",
                    format!(
                        "{} edges for {} bins: expected one edge more than bins",
                        h.edges.len(),
                        h.counts.len()
                    ),
                ));
            }
            if !(t.control_period.is_finite() && t.control_period > 0.0) {
                return Err(Problem::new(
                    "timing.control_period",
                    format!(
                        "must be a positive number of seconds, got {}",
                        t.control_period
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_percentiles_are_nearest_rank_and_every_step_is_binned() {
        // 1..=200 ms: the median is the 100th value, p99 the 198th.
        let seconds: Vec<f64> = (1..=200).rev().map(|i| i as f64 * 1e-3).collect();
        let iterations: Vec<usize> = (0..200).map(|i| 1 + i % 4).collect();
        let cpu: Vec<f64> = seconds.iter().map(|s| 0.5 * s).collect();
        let counts = StepCounts {
            deadline_misses: 3,
            deadline_misses_waiting: 2,
            fallback_steps: 2,
            approximate_steps: 1,
        };
        let t = Timing::from_steps(&seconds, &cpu, &iterations, counts, 0.05, 10).unwrap();
        assert_eq!(t.step_solve_seconds.median, 0.1);
        assert_eq!(t.step_solve_seconds.p99, 0.198);
        assert_eq!(t.step_solve_seconds.max, 0.2);
        assert_eq!(t.step_iterations.median, 2);
        assert_eq!(t.step_iterations.max, 4);
        assert_eq!(t.step_cpu_seconds.unwrap().p99, 0.099);
        assert_eq!(
            (
                t.deadline_misses,
                t.deadline_misses_waiting,
                t.fallback_steps,
                t.approximate_steps,
                t.steps
            ),
            (3, 2, 2, 1, 200)
        );
        assert_eq!(t.histogram.edges.len(), 11);
        assert_eq!(t.histogram.counts.iter().sum::<usize>(), 200);
        // The range is the solves', however far the deadline: 0.5-4 ms
        // solves against a 50 ms period spread over the bins.
        let none = StepCounts::default();
        let fast = [0.5e-3, 1.5e-3, 2.5e-3, 4e-3];
        let fast = Timing::from_steps(&fast, &[], &[1; 4], none, 0.05, 4).unwrap();
        assert_eq!(*fast.histogram.edges.last().unwrap(), 4e-3);
        assert_eq!(fast.histogram.counts, [1, 1, 1, 1]);
        assert_eq!(fast.step_cpu_seconds, None);
        assert!(Timing::from_steps(&[], &[], &[], none, 0.05, 4).is_none());
    }

    #[test]
    fn a_miss_counts_as_waiting_only_when_the_solve_s_cpu_time_was_in_time() {
        let mut c = StepCounts::default();
        c.count_solve_time(0.004, 0.004, 0.01); // in time
        c.count_solve_time(0.012, 0.003, 0.01); // waited for a core
        c.count_solve_time(0.012, 0.011, 0.01); // the solver was slow
        c.count_solve_time(0.012, f64::NAN, 0.01); // no thread clock
        assert_eq!((c.deadline_misses, c.deadline_misses_waiting), (3, 1));
        let mut sum = c;
        sum += c;
        assert_eq!((sum.deadline_misses, sum.deadline_misses_waiting), (6, 2));
    }

    /// A track written before `deadline_misses_waiting` and
    /// `step_cpu_seconds` existed still reads.
    #[test]
    fn timing_without_the_cpu_fields_reads_as_unmeasured() {
        let t = Timing::from_steps(&[1e-3], &[1e-3], &[1], StepCounts::default(), 0.05, 4).unwrap();
        let mut v = serde_json::to_value(&t).unwrap();
        let o = v.as_object_mut().unwrap();
        assert!(o.remove("step_cpu_seconds").is_some());
        assert!(o.remove("deadline_misses_waiting").is_some());
        let back: Timing = serde_json::from_value(v).unwrap();
        assert_eq!(
            (back.step_cpu_seconds, back.deadline_misses_waiting),
            (None, 0)
        );
    }
}
