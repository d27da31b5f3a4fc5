//! The horizon's solves on the Riccati interior point of `wip-ocp`.
//!
//! The NLP is IPOPT's own (the transcription seen stage-wise through
//! [`crate::stage_map`]): the same functions, bounds and tracking terms, so
//! the two solvers differ only in how they step. A warm solve starts from
//! the previous solution shifted as the IPOPT path shifts it (the primal
//! point, [`Horizon::shift`]) and from the previous iterate's multipliers
//! moved one stage earlier ([`wip_ocp::Iterate::shift_stages`]). The budget
//! is the iteration count: nothing here reads a clock.

use super::{Horizon, HorizonSolve, Point, StepBudget};
use crate::stagewise::{stage_map, StagewiseNlp};
use crate::transcription::Transcription;
use std::time::Instant;
use wip_ocp::{FlatOcp, InteriorPoint, Iterate, Ocp, Outcome, Settings, Status};

/// The solver of a horizon's solves (`"ipopt"` or `"riccati"` in
/// documents): the planner's one choice of solver.
pub type HorizonSolver = crate::SolverBackend;

/// The stage-wise view of the horizon NLP and the solver's state.
pub(super) struct Session {
    ocp: FlatOcp<StagewiseNlp>,
    ip: InteriorPoint,
    it: Iterate,
    /// `it`'s multipliers are those of a previous solve (shifted when it shifted).
    has_multipliers: bool,
}

impl Session {
    fn new(nlp: Transcription) -> Result<Session, String> {
        let map = stage_map(&nlp);
        let ocp = FlatOcp::new(
            StagewiseNlp {
                nlp,
                objective_scale: 1.0,
            },
            map,
        )?;
        let shape = ocp.shape().clone();
        Ok(Session {
            ip: InteriorPoint::new(&shape, Settings::default())?,
            it: Iterate::zeros(&shape),
            ocp,
            has_multipliers: false,
        })
    }

    /// Solve the NLP the session holds from its `x0`, warm (the kept
    /// multipliers) or cold, within `budget.iterations`.
    fn solve(&mut self, warm: bool, budget: StepBudget, tol: f64, mu_init: f64) -> Outcome {
        if let Err(e) = self.ocp.refresh_bounds() {
            return invalid(e);
        }
        let warm = warm && self.has_multipliers;
        if !warm {
            self.it = Iterate::zeros(self.ocp.shape());
        }
        self.ocp.unflatten(&self.ocp.nlp().nlp.x0, &mut self.it.w);
        let mut settings = Settings {
            tol,
            max_iter: budget.iterations,
            ..Settings::default()
        };
        if warm {
            settings.warm_start = true;
            settings.mu_init = mu_init;
        }
        self.ip.set_settings(settings);
        self.ip.solve(&mut self.ocp, &mut self.it)
    }

    /// Whether every primal and dual value of the iterate is finite.
    fn finite(&self) -> bool {
        let it = &self.it;
        [
            &it.w,
            &it.s,
            &it.dynamics,
            &it.equality,
            &it.inequality,
            &it.z_lower,
            &it.z_upper,
            &it.v_lower,
            &it.v_upper,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.iter().all(|a| a.is_finite())))
    }
}

fn invalid(why: String) -> Outcome {
    Outcome {
        status: Status::InvalidStart(why),
        iterations: 0,
        objective: f64::NAN,
        primal_infeasibility: f64::INFINITY,
        dual_infeasibility: f64::INFINITY,
        mu: f64::NAN,
        factorisations: 0,
    }
}

impl Horizon {
    /// [`Horizon::solve_and_keep`]'s solve on the Riccati interior point,
    /// once the NLP holds the measurement, the reference and the initial
    /// point (`warm`: the previous solution shifted, if any).
    pub(super) fn solve_on_riccati(
        &mut self,
        warm: Option<Point>,
        budget: StepBudget,
        shift: bool,
        (started, cpu_started): (Instant, f64),
    ) -> HorizonSolve {
        let is_warm = warm.is_some();
        let mut session = match self.riccati.take() {
            Some(s) => s,
            None => match Session::new(self.nlp.clone()) {
                Ok(s) => s,
                Err(e) => {
                    self.warm = warm.map(|p| self.shift(&p));
                    self.advance_to(self.grid.start_period + 1);
                    return HorizonSolve {
                        converged: false,
                        status: wip_ocp::Termination::InvalidStart(e),
                        iterations: 0,
                        seconds: started.elapsed().as_secs_f64(),
                        cpu_seconds: ipopt::thread_cpu_seconds() - cpu_started,
                        warm: is_warm,
                        states: Vec::new(),
                        controls: Vec::new(),
                        infeasibility: f64::INFINITY,
                        clearance_shortfall: f64::INFINITY,
                    };
                }
            },
        };
        // The session's NLP is this solve's for the solve's duration.
        std::mem::swap(&mut self.nlp, &mut session.ocp.nlp_mut().nlp);
        let outcome = session.solve(is_warm, budget, self.spec.tol, self.spec.mu_init);
        std::mem::swap(&mut self.nlp, &mut session.ocp.nlp_mut().nlp);
        let mut z = vec![0.0; self.nlp.n_vars()];
        session.ocp.flatten(&session.it.w, &mut z);
        let converged = outcome.status == Status::Solved;
        let stepped = outcome.iterations > 0 && session.finite();
        let (infeasibility, clearance_shortfall) = if converged || stepped {
            let mut g = vec![0.0; self.g_l.len()];
            if ipopt::ConstrainedProblem::constraint(&mut self.nlp, &z, true, &mut g) {
                self.violations(&g)
            } else {
                (f64::INFINITY, f64::INFINITY)
            }
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let usable = converged || stepped;
        let (states, controls) = self.solution_parts(&z);
        self.warm = if usable {
            // The multipliers live in the session; the point's are unused.
            let point = Point {
                z_l: vec![0.0; z.len()],
                z_u: vec![0.0; z.len()],
                lambda: vec![0.0; self.g_l.len()],
                z,
            };
            Some(if shift { self.shift(&point) } else { point })
        } else {
            warm.map(|p| self.shift(&p))
        };
        session.has_multipliers = usable;
        if usable && shift {
            session.it.shift_stages();
        }
        self.riccati = Some(session);
        self.advance_to(self.grid.start_period + usize::from(shift || !usable));
        HorizonSolve {
            converged,
            status: outcome.status.clone().into(),
            iterations: outcome.iterations,
            seconds: started.elapsed().as_secs_f64(),
            cpu_seconds: ipopt::thread_cpu_seconds() - cpu_started,
            warm: is_warm,
            states: if usable { states } else { Vec::new() },
            controls: if usable { controls } else { Vec::new() },
            infeasibility,
            clearance_shortfall,
        }
    }
}
