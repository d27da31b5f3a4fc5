//! The receding-horizon problem solved by IPOPT and by the Riccati interior
//! point of `wip-ocp`, side by side over closed loops: both solvers see the
//! same NLP, so every solve must reach the same torques (to the solvers'
//! tolerance) in the same number of iterations or close to it.
use wip_model::{Model, Params};
use wip_plan::{Bounds, Formulation, Horizon, HorizonSolver, HorizonSpec, Obstacle, StepBudget};

const N: usize = 30;
const H: f64 = 0.05;

fn spec(solver: HorizonSolver, model: Formulation, obstacles: Vec<Obstacle>) -> HorizonSpec {
    let mut s = HorizonSpec::new(Params::default(), H, N);
    s.bounds = Bounds {
        tau_max: 0.1,
        v_max: 30.0,
        alpha_max: 0.5,
    };
    s.q = [10.0, 10.0, 1.0, 5.0, 0.0, 0.0, 0.1, 0.01, 0.01];
    s.r = [100.0, 100.0];
    s.q_terminal = [50.0, 50.0, 5.0, 20.0, 0.0, 0.0, 1.0, 0.1, 0.1];
    s.model = model;
    s.obstacles = obstacles;
    s.solver = solver;
    s
}

/// A closed loop of `steps` control periods from a pushed start towards
/// rest at the origin, the plant the model itself: each solve's first torque
/// and iteration count.
fn closed_loop(spec: HorizonSpec, steps: usize) -> Vec<([f64; 2], usize, bool)> {
    let model = Model::new(spec.params).unwrap();
    let mut h = Horizon::new(spec).unwrap();
    let rest = vec![[0.0; 9]; N + 1];
    let zero = vec![[0.0; 2]; N];
    let mut x = [0.0; 9];
    x[6] = 0.8; // tilt rate: a push
    x[7] = 3.0; // rolling forwards
    x[8] = 3.0;
    let budget = StepBudget::default();
    (0..steps)
        .map(|_| {
            let out = h.solve(&x, &rest, &zero, budget);
            let u = out.controls[0];
            x = model.explicit_step(H, &x, &u).unwrap();
            (u, out.iterations, out.converged)
        })
        .collect()
}

fn compare(model: Formulation, obstacles: Vec<Obstacle>) {
    let steps = 25;
    let ipopt = closed_loop(spec(HorizonSolver::Ipopt, model, obstacles.clone()), steps);
    let riccati = closed_loop(spec(HorizonSolver::Riccati, model, obstacles), steps);
    for (k, (a, b)) in ipopt.iter().zip(&riccati).enumerate() {
        assert!(
            a.2 && b.2,
            "step {k}: IPOPT converged {}, Riccati {}",
            a.2,
            b.2
        );
        let d = (a.0[0] - b.0[0]).abs().max((a.0[1] - b.0[1]).abs());
        assert!(d < 1e-7, "step {k}: torques {:?} and {:?}", a.0, b.0);
        assert!(
            b.1 <= a.1 + 2,
            "step {k}: {} Riccati iterations, IPOPT {}",
            b.1,
            a.1
        );
    }
}

#[test]
fn riccati_horizon_matches_ipopt_explicit() {
    compare(Formulation::Explicit, Vec::new());
}

#[test]
fn riccati_horizon_matches_ipopt_implicit() {
    compare(Formulation::Implicit, Vec::new());
}

#[test]
fn riccati_horizon_matches_ipopt_beside_an_obstacle() {
    // The robot rolls towards a disc just off its line: the node and
    // chord-midpoint clearance rows become active.
    let disc = Obstacle {
        x: 0.45,
        y: 0.12,
        radius: 0.05,
    };
    compare(Formulation::Explicit, vec![disc]);
}

#[test]
fn riccati_horizon_refuses_held_torques_with_a_reason() {
    let mut s = spec(HorizonSolver::Riccati, Formulation::Explicit, Vec::new());
    s.substeps = 2;
    let mut h = Horizon::new(s).unwrap();
    let out = h.solve(
        &[0.0; 9],
        &vec![[0.0; 9]; 2 * N + 1],
        &vec![[0.0; 2]; N],
        StepBudget::default(),
    );
    assert!(!out.converged);
    assert_eq!(out.iterations, 0);
    assert!(out.controls.is_empty());
}
