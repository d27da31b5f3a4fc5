//! Real-time iterations: one Newton step of the barrier problem per
//! control step, split so that little happens between the measurement and
//! the control (acados' preparation and feedback phases).
//!
//! - [`RealTime::prepare`], between samples: evaluate the problem along the
//!   current guess (its `x_0` the state predicted for the next sample),
//!   build the condensed Newton system and factorise it. This is where
//!   nearly all the work is; nothing in it depends on the measurement.
//! - [`RealTime::feedback`], at the sample: the measured state's deviation
//!   from the prediction enters the forward recursion only, which gives the
//!   first control (`u₀ + K₀ Δx₀ + k₀`, kept within its bounds).
//! - [`RealTime::finish`]: the rest of the step, taken as far as the
//!   fraction-to-the-boundary rule allows, multipliers too; the caller then
//!   shifts the guess by one stage for the next sample.
//!
//! The barrier parameter is fixed: iterating over samples converges to the
//! barrier problem's solution for it (bounds are kept strictly). No call
//! allocates, and none reads a clock: the same inputs give the same bits.

use super::{Bounds, InteriorPoint, Iterate, Settings, Status};
use crate::problem::{Ocp, OcpShape};

/// The real-time iteration of one shape of problem.
#[derive(Debug)]
pub struct RealTime {
    ip: InteriorPoint,
    mu: f64,
    prepared: bool,
}

impl RealTime {
    /// A real-time iteration for problems of this shape, with barrier parameter `mu`.
    pub fn new(shape: &OcpShape, settings: Settings, mu: f64) -> Result<RealTime, String> {
        Ok(RealTime {
            ip: InteriorPoint::new(shape, settings)?,
            mu,
            prepared: false,
        })
    }

    /// The fixed barrier parameter.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Read the bounds and move `it` inside them (slacks and bound
    /// multipliers set as an interior point starts), once before the loop.
    pub fn start(&mut self, problem: &mut impl Ocp, it: &mut Iterate) -> Result<(), Status> {
        self.ip.initialise(problem, it)
    }

    /// Linearise along `it` and factorise: everything but the measurement.
    pub fn prepare(&mut self, problem: &mut impl Ocp, it: &Iterate) -> Result<(), Status> {
        self.prepared = false;
        self.ip
            .evaluate(problem, it, true)
            .map_err(Status::EvaluationFailed)?;
        self.ip.factorise(problem, it, self.mu)?;
        self.prepared = true;
        Ok(())
    }

    /// The first control for the measured state `x0`, into `u0`: the
    /// prepared step's forward recursion from `x0 − x₀(guess)`, the control
    /// clipped to its bounds. Panics if [`RealTime::prepare`] did not succeed.
    pub fn feedback(&mut self, x0: &[f64], it: &Iterate, u0: &mut [f64]) {
        assert!(self.prepared, "feedback without a prepared step");
        let nu = self.ip.shape.stages[0].nu;
        for (i, d) in self.ip.dx0.iter_mut().enumerate() {
            *d = x0[i] - it.w[0][nu + i];
        }
        self.ip.direction(it, self.mu);
        let b: &Bounds = &self.ip.bounds;
        for i in 0..nu {
            let u = it.w[0][i] + self.ip.step.w[0][i];
            u0[i] = u.max(b.wl[0][i]).min(b.wu[0][i]);
        }
    }

    /// Take the prepared step from `it` (after [`RealTime::feedback`]):
    /// primal and dual, each as far as the fraction to the boundary allows.
    /// Returns the primal step length.
    pub fn finish(&mut self, it: &mut Iterate) -> f64 {
        let ip = &mut self.ip;
        let tau = ip.settings.tau_min.max(1.0 - self.mu);
        let alpha = super::fraction_to_boundary(&ip.shape, &ip.bounds, it, &ip.step, tau);
        let alpha_z = super::dual_fraction_to_boundary(&ip.shape, it, &ip.step, tau);
        it.add_primal(alpha, &ip.step);
        // The initial state is the measurement, whatever the step length.
        let nu = ip.shape.stages[0].nu;
        for i in 0..ip.dx0.len() {
            it.w[0][nu + i] += (1.0 - alpha) * ip.step.w[0][nu + i];
        }
        it.add_multipliers(alpha, &ip.step);
        it.add_bound_multipliers(alpha_z, &ip.step);
        super::safeguard_bound_multipliers(
            &ip.shape,
            &ip.bounds,
            it,
            self.mu,
            ip.settings.kappa_sigma,
        );
        self.prepared = false;
        alpha
    }
}
