//! A solve's iterate history reaches the report: `plan_report` of a fresh
//! plan draws the convergence plot.

use wip_plan::{PlanSettings, Spec};

#[test]
fn the_report_plots_the_convergence_of_the_solve() {
    let spec = Spec::builder(0.1)
        .start(0.0, 0.0, 0.0)
        .goal(2.0, 0.5, 0.0, 0.0)
        .build()
        .unwrap();
    let plan = wip_plan::solve(&spec, &PlanSettings::default(), None).unwrap();
    assert!(plan.converged, "{}", plan.message);
    assert_eq!(plan.history.iter.len(), plan.iterations + 1);
    let html = wip_report::plan_report(&plan, &[]).unwrap();
    assert!(html.contains("Convergence of the solve"));
}
