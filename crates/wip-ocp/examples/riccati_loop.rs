//! Scratch: a loop for callgrind.
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use wip_ocp::{LqProblem, LqSolution, Riccati, StageDims};
fn paper_shaped(n_steps: usize) -> (LqProblem, DVector<f64>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut dims = vec![
        StageDims {
            nu: 2,
            nx: 9,
            n_eq: 0
        };
        n_steps + 1
    ];
    dims[n_steps].nu = 0;
    dims[n_steps].n_eq = 7;
    for q in 1..4 {
        dims[q * n_steps / 4].n_eq = 3;
    }
    let mut lq = LqProblem::zeros(&dims);
    for s in &mut lq.stages {
        let n = s.dims.n();
        let m = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-0.1..0.1));
        s.hessian = &m * m.transpose() + DMatrix::identity(n, n);
        s.gradient = DVector::from_fn(n, |_, _| rng.gen_range(-1.0..1.0));
        let nx1 = s.nx_next();
        // Near-identity dynamics, as a discretised system has.
        s.dynamics = DMatrix::from_fn(nx1, n, |i, j| {
            let d = if j >= s.dims.nu && j - s.dims.nu == i {
                1.0
            } else {
                0.0
            };
            d + rng.gen_range(-0.05..0.05)
        });
        s.dynamics_offset = DVector::from_fn(nx1, |_, _| rng.gen_range(-0.01..0.01));
        s.equality = DMatrix::from_fn(s.dims.n_eq, n, |i, j| {
            if j >= s.dims.nu && j - s.dims.nu == i {
                1.0
            } else {
                0.0
            }
        });
        s.equality_offset = DVector::from_fn(s.dims.n_eq, |_, _| rng.gen_range(-0.1..0.1));
    }
    (lq, DVector::zeros(9))
}
fn main() {
    let (lq, x0) = paper_shaped(160);
    let dims = lq.dims();
    let mut ric = Riccati::new(&dims);
    let mut sol = LqSolution::zeros(&dims);
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let t = std::time::Instant::now();
    for _ in 0..reps {
        ric.factor(&lq).unwrap();
        ric.solve(&lq, &x0, &mut sol);
    }
    let per = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{:.1} us per factor+solve, {:.0} ns per stage",
        per * 1e6,
        per * 1e9 / 161.0
    );
}
