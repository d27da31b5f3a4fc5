//! IPOPT's filter line search acceptance test (Wächter and Biegler, 2006,
//! section 2.3), with its constants.

/// Constants of the test, IPOPT's defaults.
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;

/// What kind of step was accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Armijo decrease of `φ` while nearly feasible: the filter is not augmented.
    Objective,
    /// Enough decrease of `θ` or `φ`: the filter is augmented with the current point.
    Feasibility,
}

/// The filter: pairs `(θ, φ)` no trial may dominate, and the limits on `θ`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
    theta_max: f64,
    theta_min: f64,
}

impl Filter {
    /// A filter for a solve whose start violates the constraints by `theta0`.
    pub fn new(theta0: f64) -> Filter {
        Filter {
            entries: Vec::new(),
            theta_max: 1e4 * theta0.max(1.0),
            theta_min: 1e-4 * theta0.max(1.0),
        }
    }

    /// Start again for a solve from `theta0`, keeping the entries' storage.
    pub fn restart(&mut self, theta0: f64) {
        let fresh = Filter::new(theta0);
        self.entries.clear();
        self.theta_max = fresh.theta_max;
        self.theta_min = fresh.theta_min;
    }

    /// Forget every entry (a new barrier parameter).
    pub fn reset(&mut self) {
        self.entries.clear();
    }

    /// Add the margin-shifted current point.
    pub fn add(&mut self, theta: f64, phi: f64) {
        let entry = ((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        self.entries
            .retain(|&(t, p)| !(t >= entry.0 && p >= entry.1));
        self.entries.push(entry);
    }

    fn blocks(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }

    /// Whether the trial `(theta, phi)` at step `alpha` from `(theta0, phi0)`
    /// with slope `slope` is accepted, and how.
    pub fn accepts(
        &self,
        theta0: f64,
        phi0: f64,
        slope: f64,
        alpha: f64,
        theta: f64,
        phi: f64,
    ) -> Option<Kind> {
        if !(theta.is_finite() && phi.is_finite()) || theta > self.theta_max {
            return None;
        }
        if self.blocks(theta, phi) {
            return None;
        }
        let switching = slope < 0.0
            && alpha * (-slope).powf(S_PHI) > DELTA * theta0.powf(S_THETA)
            && theta0 <= self.theta_min;
        if switching {
            return (phi <= phi0 + ETA_PHI * alpha * slope).then_some(Kind::Objective);
        }
        let enough = theta <= (1.0 - GAMMA_THETA) * theta0 || phi <= phi0 - GAMMA_PHI * theta0;
        enough.then_some(Kind::Feasibility)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_refused_and_progress_is_taken() {
        let mut f = Filter::new(1.0);
        f.add(1.0, 10.0);
        // Worse in both than the entry: refused.
        assert_eq!(f.accepts(2.0, 20.0, -1.0, 1.0, 1.5, 11.0), None);
        // Less infeasible than the current point: accepted, augmenting.
        assert_eq!(
            f.accepts(2.0, 20.0, -1.0, 1.0, 0.5, 11.0),
            Some(Kind::Feasibility)
        );
        // Nearly feasible, descent direction: Armijo decides.
        let g = Filter::new(1.0);
        assert_eq!(
            g.accepts(1e-6, 1.0, -1.0, 1.0, 1e-6, 0.5),
            Some(Kind::Objective)
        );
        assert_eq!(g.accepts(1e-6, 1.0, -1.0, 1.0, 1e-6, 1.0), None);
    }
}
