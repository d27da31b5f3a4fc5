//! Figures of merit of a closed-loop run, and their summary over seeds.

pub use wip_format::{Metrics, SeedSummary};

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn badness(m: &Metrics) -> (bool, f64) {
    (m.fell, m.final_position_error)
}

/// How run `a` compares with run `b`, worse being greater: a fall first, then
/// the final position error (the order of [`summarise`]'s worst run).
pub(crate) fn compare_badness(a: &Metrics, b: &Metrics) -> std::cmp::Ordering {
    let (fa, ea) = badness(a);
    let (fb, eb) = badness(b);
    fa.cmp(&fb).then(ea.total_cmp(&eb))
}

/// Summarise runs (`runs[i]` belongs to `seeds[i]`); `None` when there are none.
pub fn summarise(seeds: &[u64], runs: &[Metrics]) -> Option<SeedSummary> {
    if runs.is_empty() || seeds.len() != runs.len() {
        return None;
    }
    let col = |f: fn(&Metrics) -> f64| runs.iter().map(f).collect::<Vec<_>>();
    let max = |f: fn(&Metrics) -> f64| runs.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let n_fell = runs.iter().filter(|m| m.fell).count();
    let falls: Vec<f64> = runs.iter().filter_map(|m| m.fell_at).collect();
    let worst_i = (0..runs.len())
        .max_by(|&a, &b| compare_badness(&runs[a], &runs[b]))
        .unwrap_or(0);
    let counts = |f: fn(&Metrics) -> usize| {
        let mut v: Vec<usize> = runs.iter().map(f).collect();
        v.sort_unstable();
        v
    };
    let over = counts(|m| m.steps_over_torque_limit);
    // The cause of the earliest fall (the last run of equally early ones).
    let first_fall = runs
        .iter()
        .filter(|m| m.fell)
        .min_by(|a, b| {
            a.fell_at
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.fell_at.unwrap_or(f64::INFINITY))
        })
        .and_then(|m| m.fall_cause);
    let median_fell = 2 * n_fell > runs.len();
    Some(SeedSummary {
        n: runs.len(),
        n_fell,
        worst_seed: seeds[worst_i],
        median: Metrics {
            max_position_error: median(col(|m| m.max_position_error)),
            final_position_error: median(col(|m| m.final_position_error)),
            final_heading_error: median(col(|m| m.final_heading_error.abs())),
            max_abs_alpha: median(col(|m| m.max_abs_alpha)),
            fell: median_fell,
            fell_at: if falls.is_empty() {
                None
            } else {
                Some(median(falls.clone()))
            },
            control_effort: median(col(|m| m.control_effort)),
            max_abs_torque: median(col(|m| m.max_abs_torque)),
            // The lower middle count (a count, not an average of two).
            steps_over_torque_limit: over[(over.len() - 1) / 2],
            fall_cause: first_fall.filter(|_| median_fell),
        },
        worst: Metrics {
            max_position_error: max(|m| m.max_position_error),
            final_position_error: max(|m| m.final_position_error),
            final_heading_error: max(|m| m.final_heading_error.abs()),
            max_abs_alpha: max(|m| m.max_abs_alpha),
            fell: n_fell > 0,
            fell_at: falls.iter().cloned().reduce(f64::min),
            control_effort: max(|m| m.control_effort),
            max_abs_torque: max(|m| m.max_abs_torque),
            steps_over_torque_limit: over[over.len() - 1],
            fall_cause: first_fall,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(final_err: f64, fell: bool) -> Metrics {
        Metrics {
            max_position_error: 2.0 * final_err,
            final_position_error: final_err,
            final_heading_error: -final_err,
            max_abs_alpha: 0.1,
            fell,
            fell_at: fell.then_some(3.0),
            control_effort: 1.0,
            max_abs_torque: 10.0 * final_err,
            steps_over_torque_limit: (1000.0 * final_err).round() as usize,
            fall_cause: fell.then_some(wip_format::FallCause::Tilt),
        }
    }

    #[test]
    fn median_and_worst() {
        let runs = [
            m(0.01, false),
            m(0.03, false),
            m(0.02, false),
            m(0.001, true),
        ];
        let s = summarise(&[10, 11, 12, 13], &runs).unwrap();
        assert_eq!(s.n_fell, 1);
        assert_eq!(
            s.worst_seed, 13,
            "a fallen run is the worst whatever its error"
        );
        assert!((s.median.final_position_error - 0.015).abs() < 1e-15);
        assert!((s.worst.final_position_error - 0.03).abs() < 1e-15);
        assert!((s.worst.final_heading_error - 0.03).abs() < 1e-15);
        assert!(s.worst.fell && !s.median.fell);
        assert_eq!(s.worst.fall_cause, Some(wip_format::FallCause::Tilt));
        assert_eq!(s.median.fall_cause, None, "fewer than half fell");
        // Torques: the worst is the largest, the median of 0.1, 0.3, 0.2, 0.01.
        assert!((s.worst.max_abs_torque - 0.3).abs() < 1e-15);
        assert!((s.median.max_abs_torque - 0.15).abs() < 1e-15);
        // Steps over the limit 10, 30, 20, 1: worst 30, the lower middle 10.
        assert_eq!(s.worst.steps_over_torque_limit, 30);
        assert_eq!(s.median.steps_over_torque_limit, 10);
        assert!(summarise(&[], &[]).is_none());
    }
}
