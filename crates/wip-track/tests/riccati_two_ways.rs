//! One Riccati recursion written twice, two ways, must agree: the gain the
//! stage-wise KKT solver of `wip-ocp` applies at the first stage of an
//! unconstrained time-invariant LQ problem whose terminal cost is the DARE
//! solution, against the DARE gain of `wip_track::riccati` (structured
//! doubling), to 1e-10; and with the terminal cost `Q` over a long horizon
//! the first gain converges to the same.

use nalgebra::{DMatrix, DVector};
use wip_model::Params;
use wip_ocp::{LqProblem, LqSolution, Riccati, StageDims};
use wip_track::linear::{discretise_zoh, paper_linear_model};
use wip_track::riccati::{solve_dare, RiccatiSettings};

/// The paper's linearised robot sampled at 100 Hz, its weights (section 6.2).
fn system() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let m = paper_linear_model(&Params::default(), 0.0);
    let (a, b) = discretise_zoh(&m.a, &m.b, 0.01);
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![1500.0, 350.0, 0.1, 0.0, 0.0, 1.0]));
    let r = DMatrix::identity(2, 2);
    (a, b, q, r)
}

/// The first stage's gain `u₀ = K x₀` of the LQ problem over `n` steps with
/// terminal cost `terminal`, column by column from unit initial states.
fn first_gain(n: usize, terminal: &DMatrix<f64>) -> DMatrix<f64> {
    let (a, b, q, r) = system();
    let (nx, nu) = (a.nrows(), b.ncols());
    let mut dims = vec![StageDims { nu, nx, n_eq: 0 }; n + 1];
    dims[n].nu = 0;
    let mut lq = LqProblem::zeros(&dims);
    for s in &mut lq.stages[..n] {
        s.hessian.view_mut((0, 0), (nu, nu)).copy_from(&r);
        s.hessian.view_mut((nu, nu), (nx, nx)).copy_from(&q);
        s.dynamics.columns_mut(0, nu).copy_from(&b);
        s.dynamics.columns_mut(nu, nx).copy_from(&a);
    }
    lq.stages[n].hessian.copy_from(terminal);
    let mut ric = Riccati::new(&dims);
    ric.factor(&lq).unwrap();
    let mut sol = LqSolution::zeros(&dims);
    let mut k = DMatrix::zeros(nu, nx);
    for i in 0..nx {
        let mut x0 = DVector::zeros(nx);
        x0[i] = 1.0;
        ric.solve(&lq, &x0, &mut sol);
        k.column_mut(i).copy_from(&sol.u[0]);
    }
    k
}

#[test]
fn the_stagewise_recursion_applies_the_dare_gain() {
    let (a, b, q, r) = system();
    let dare = solve_dare(&a, &b, &q, &r, &RiccatiSettings::default(), "test").unwrap();
    // u = −K x in the DARE's convention, u = K x in the recursion's.
    let want = -&dare.k;
    let exact = first_gain(5, &dare.p);
    let err = (&exact - &want).amax() / want.amax();
    assert!(
        err < 1e-10,
        "terminal P: the gains differ by {err:e}\n{exact}\n{want}"
    );
    let long = first_gain(2000, &q);
    let err = (&long - &want).amax() / want.amax();
    assert!(
        err < 1e-8,
        "terminal Q, 2000 steps: the gains differ by {err:e}"
    );
}
