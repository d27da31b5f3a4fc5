//! Cross-model polish (`"solver": {"cross_model": true}`): solve the spec
//! with both models and let the better converged plan seed the model asked for.
//!
//! Both formulations have the same optima (the explicit step zeroes the
//! implicit residual to rounding), and a plan of one warm-starts the other in
//! one or two iterations ([`crate::warm`]). From the same guess, though, they
//! take different paths and, on problems with several local optima (free
//! final time with stretched steps above all), stop at different ones: on the
//! paper task with `{"effort": 1, "time": 1e-4}` and the scale in [0.5, 3]
//! the implicit model reaches 1.71983e-3 and the explicit one 2.11066e-3;
//! with effort alone and the scale at most 1.5 it is the other way round
//! (1.41132e-3 and 1.16925e-3). The explicit step's domain is part of the
//! reason: once `s·h` and the rates grow, its quadratic for `vα'` loses its
//! real roots, and IPOPT cuts back its steps where it evaluates there.

use crate::error::PlanError;
use crate::plan::Plan;
use crate::solve::{solve_from, PlanSettings};
use crate::spec::{Formulation, Spec};
use ipopt::IterationInfo;

/// The other of the two models.
fn other(model: Formulation) -> Formulation {
    match model {
        Formulation::Explicit => Formulation::Implicit,
        Formulation::Implicit => Formulation::Explicit,
    }
}

/// How much lower (relative) the other plan's objective must be for it to
/// seed: the two models' plans of one optimum agree to about 1e-9 relative
/// (min-time.json: 5.68716801 both), and a seed that is not lower costs a
/// solve for nothing.
const LOWER_BY: f64 = 1e-6;

/// The better of two plans: converged before not, then an objective lower by
/// more than [`LOWER_BY`] (relative); `a` when they tie.
fn better<'a>(a: &'a Plan, b: &'a Plan) -> &'a Plan {
    match (a.converged, b.converged) {
        (true, false) => a,
        (false, true) => b,
        _ if b.objective < a.objective - LOWER_BY * a.objective.abs() => b,
        _ => a,
    }
}

/// Solve `spec` (its settings applied, `settings.model` included) with its
/// model and, on a second thread, with the other one, both from the spec's
/// guess; when the other model's plan is better (converged where this one is
/// not, or a lower objective), warm-start the spec's model from it. Returns
/// the spec's model's plan; a seeded plan's `init` names the seed
/// (`plan:(implicit model)`), and its `iterations` and seconds add up all the
/// solves. `progress` sees the spec's model's solves.
pub(crate) fn solve_cross_model(
    spec: &Spec,
    settings: &PlanSettings,
    mut progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<Plan, PlanError> {
    let mut spec = spec.clone();
    settings.apply(&mut spec);
    spec.solver.cross_model = false;
    let asked = spec.model;
    // The second solve saves no iterate and writes no IPOPT log: those are the first's.
    let seed_settings = PlanSettings {
        model: Some(other(asked)),
        last_iterate: None,
        ipopt_log: None,
        ..settings.clone()
    };
    let seed_spec = &spec;
    let mut forward = |info: &IterationInfo| progress.as_mut().is_none_or(|p| p(info));
    let (own, seed) = std::thread::scope(|scope| {
        let seed = scope.spawn(|| crate::solve::solve(seed_spec, &seed_settings, None));
        let own = crate::solve::solve(&spec, settings, Some(&mut forward));
        (own, seed.join())
    });
    let own = own?;
    let seed = match seed {
        Ok(Ok(plan)) => plan,
        // A seed that could not be solved leaves the model's own plan.
        Ok(Err(_)) => return Ok(own),
        Err(panic) => std::panic::resume_unwind(panic),
    };
    if std::ptr::eq(better(&own, &seed), &own) {
        return Ok(own);
    }
    let mut polished = solve_from(&spec, settings, &seed, Some(&mut forward))?;
    if !std::ptr::eq(better(&own, &polished), &polished) {
        return Ok(own);
    }
    polished.init = Some(crate::spec::InitKind::Plan(
        format!("({} model)", seed.model.name()).into(),
    ));
    for p in [&own, &seed] {
        polished.iterations += p.iterations;
        polished.solve_seconds += p.solve_seconds;
        polished.function_seconds += p.function_seconds;
    }
    Ok(polished)
}
