//! The planner's NLP as a stage-wise OCP for the Riccati interior point of
//! `wip-ocp`: node `k`'s state and control are stage `k`'s `(u, x)`, step
//! `k`'s nine dynamics rows are stage `k`'s, the time scale of a free final
//! time is a parameter of every step (with a scale per segment, of its
//! segment's steps), and the distance rows fall to the stage
//! of their first node (a chord's midpoint row reaches into the next node).
//! Both solvers see the same functions: this is [`Transcription`]'s own
//! evaluation, the objective scaled as IPOPT's `obj_scaling_factor` scales it.

use crate::transcription::Transcription;
use wip_model::state::{NU, NX};
use wip_ocp::{FlatNlp, StageMap, VarRole};

/// The transcription with its objective scaled.
pub struct StagewiseNlp {
    /// The NLP.
    pub nlp: Transcription,
    /// The objective's factor.
    pub objective_scale: f64,
}

fn text(e: wip_model::StepError) -> String {
    e.to_string()
}

impl FlatNlp for StagewiseNlp {
    fn n_vars(&self) -> usize {
        self.nlp.n_vars()
    }
    fn n_rows(&self) -> usize {
        self.nlp.n_constraints()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.nlp.x_l);
        upper.copy_from_slice(&self.nlp.x_u);
    }
    fn row_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        ipopt::ConstrainedProblem::constraint_bounds(&self.nlp, lower, upper);
    }
    fn jacobian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (r, c) = self.nlp.jacobian_pattern();
        (r.to_vec(), c.to_vec())
    }
    fn hessian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (r, c) = self.nlp.hessian_pattern();
        (r.to_vec(), c.to_vec())
    }
    fn objective(&mut self, z: &[f64]) -> Result<f64, String> {
        Ok(self.objective_scale * self.nlp.objective_value(z))
    }
    fn gradient(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.nlp.objective_gradient(z, out);
        out.iter_mut().for_each(|g| *g *= self.objective_scale);
        Ok(())
    }
    fn rows(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.nlp.residuals(z, out).map_err(text)
    }
    fn jacobian(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        self.nlp.jacobian(z, out).map_err(text)
    }
    fn hessian(
        &mut self,
        z: &[f64],
        sigma: f64,
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        let s = sigma * self.objective_scale;
        self.nlp.hessian(z, s, lambda, out).map_err(text)
    }
}

/// Which stage each variable and dynamics row of `t` belongs to.
pub fn stage_map(t: &Transcription) -> StageMap {
    let n = t.n_steps;
    let l = &t.layout;
    let mut vars = vec![
        VarRole::Parameter {
            first: 0,
            last: n - 1
        };
        t.n_vars()
    ];
    for k in 0..=n {
        let nu = if k < n { NU } else { 0 };
        for j in 0..NX {
            vars[l.state(k, j)] = VarRole::Stage {
                stage: k,
                index: nu + j,
            };
        }
        for j in 0..nu {
            vars[l.control(k, j)] = VarRole::Stage { stage: k, index: j };
        }
    }
    // A time scale is a parameter of the steps it stretches: all of them,
    // or with a scale per segment those of its segment.
    let mut spans = std::collections::BTreeMap::<usize, (usize, usize)>::new();
    for k in 0..n {
        if let Some(v) = t.scale_of_step(k) {
            let span = spans.entry(v).or_insert((k, k));
            span.1 = k;
        }
    }
    for (v, (first, last)) in spans {
        vars[v] = VarRole::Parameter { first, last };
    }
    let mut dynamics_rows = vec![None; t.n_constraints()];
    for (r, row) in dynamics_rows
        .iter_mut()
        .take(t.n_dynamics_rows())
        .enumerate()
    {
        *row = Some(l.row_step(r));
    }
    StageMap {
        stages: (0..=n).map(|k| (if k < n { NU } else { 0 }, NX)).collect(),
        vars,
        dynamics_rows,
    }
}
