//! The report computes the energy from the plan file's parameters on its own;
//! this checks it against `wip_model::Model::energy` (an independent
//! implementation through the model's momentum map), and that the model's
//! serialised `Params` are read by the plan loader under the same names.

use wip_model::{Model, Params};
use wip_report::energy::EnergyParams;
use wip_report::PlanData;

#[test]
fn report_energy_matches_wip_model() {
    let params = Params::default();
    let model = Model::new(params).unwrap();
    let plan_text = serde_json::json!({
        "status": "solved", "objective": 0.0, "iterations": 0, "solve_seconds": 0.0,
        "function_seconds": 0.0, "model": "explicit", "h": 0.05,
        "params": serde_json::to_value(params).unwrap(),
        "bounds": { "tau_max": 0.1, "v_max": 50, "alpha_max": 0.5 },
        "t": [0.0, 0.05], "states": vec![[0.0f64; 9]; 2], "controls": [[0.0, 0.0]],
        "waypoints": [], "max_dynamics_residual": 0.0, "versions": {}
    })
    .to_string();
    let plan = PlanData::from_json_str(&plan_text).unwrap();
    let ep = EnergyParams::from_params(&plan.params).expect("all parameters read");
    // A spread of tilts and rates (deterministic), including large wheel rates.
    let mut worst: f64 = 0.0;
    for i in 0..200 {
        let s = i as f64;
        let x = [
            0.3 * s.sin(),
            -0.2 * s.cos(),
            0.01 * s,
            0.7 * (0.37 * s).sin(),
            0.5 * s,
            -0.4 * s,
            3.0 * (0.11 * s).cos(),
            40.0 * (0.23 * s).sin(),
            -35.0 * (0.19 * s).cos(),
        ];
        let a = ep.energy(&x);
        let b = model.energy(&x);
        worst = worst.max((a - b).abs() / b.abs().max(1e-3));
    }
    assert!(worst < 1e-12, "relative difference {worst:e}");
}
