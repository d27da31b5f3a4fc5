//! A flat NLP seen as a stage-wise OCP (`FlatOcp`) solves to the same point
//! as the stage-wise problem it was flattened from: the unicycle around a
//! disc (rows on two stages) flattened by the tests' `Flat`, with the
//! initial state prepended as pinned variables, mapped back and solved.
#![allow(clippy::needless_range_loop)] // index loops mirror the stage blocks

mod common;

use common::{ipopt_reference, straight_guess, Flat, Unicycle};
use wip_ocp::{
    DynamicsForm, FlatNlp, FlatOcp, InteriorPoint, Iterate, Ocp, Settings, StageMap, Status,
    VarRole,
};

/// `Flat` with `x_0` as its first, pinned, variables.
struct WithStart<'a, 'p> {
    flat: Flat<'a, Unicycle>,
    x0: Vec<f64>,
    _p: std::marker::PhantomData<&'p ()>,
}

impl WithStart<'_, '_> {
    fn shift(&self, z: &[f64]) -> Vec<f64> {
        z[self.x0.len()..].to_vec()
    }
}

impl FlatNlp for WithStart<'_, '_> {
    fn n_vars(&self) -> usize {
        self.x0.len() + self.flat.n_vars()
    }
    fn n_rows(&self) -> usize {
        self.flat.n_rows()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n0 = self.x0.len();
        lower[..n0].copy_from_slice(&self.x0);
        upper[..n0].copy_from_slice(&self.x0);
        self.flat
            .variable_bounds(&mut lower[n0..], &mut upper[n0..]);
    }
    fn row_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.flat.row_bounds(lower, upper);
    }
    fn jacobian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (r, c) = self.flat.jacobian_pattern();
        (r, c.iter().map(|v| v + self.x0.len()).collect())
    }
    fn hessian_pattern(&self) -> (Vec<usize>, Vec<usize>) {
        let (r, c) = self.flat.hessian_pattern();
        let n0 = self.x0.len();
        (
            r.iter().map(|v| v + n0).collect(),
            c.iter().map(|v| v + n0).collect(),
        )
    }
    fn objective(&mut self, z: &[f64]) -> Result<f64, String> {
        let z = self.shift(z);
        self.flat.objective(&z)
    }
    fn gradient(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        let n0 = self.x0.len();
        out[..n0].fill(0.0);
        let z = self.shift(z);
        self.flat.gradient(&z, &mut out[n0..])
    }
    fn rows(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        let z = self.shift(z);
        self.flat.rows(&z, out)
    }
    fn jacobian(&mut self, z: &[f64], out: &mut [f64]) -> Result<(), String> {
        let z = self.shift(z);
        self.flat.jacobian(&z, out)
    }
    fn hessian(&mut self, z: &[f64], s: f64, l: &[f64], out: &mut [f64]) -> Result<(), String> {
        let z = self.shift(z);
        self.flat.hessian(&z, s, l, out)
    }
}

/// The stage map of `Flat`'s layout: stage 0's controls, then every stage's (u, x).
fn map_of(p: &Unicycle) -> StageMap {
    let sh = p.shape.clone();
    let mut vars = Vec::new();
    for i in 0..sh.stages[0].nx {
        vars.push(VarRole::Stage {
            stage: 0,
            index: sh.stages[0].nu + i,
        });
    }
    for k in 0..sh.len() {
        let range = if k == 0 {
            0..sh.stages[0].nu
        } else {
            0..sh.stages[k].n()
        };
        for index in range {
            vars.push(VarRole::Stage { stage: k, index });
        }
    }
    let mut dynamics_rows = Vec::new();
    for k in 0..sh.len() {
        for i in 0..sh.nx_next(k) {
            dynamics_rows.push(Some((k, i)));
        }
        for _ in 0..sh.stages[k].n_eq + sh.stages[k].n_ineq {
            dynamics_rows.push(None);
        }
    }
    StageMap {
        stages: sh.stages.iter().map(|s| (s.nu, s.nx)).collect(),
        vars,
        dynamics_rows,
    }
}

#[test]
fn the_flat_view_of_a_stagewise_problem_solves_to_the_same_point() {
    for form in [DynamicsForm::Explicit, DynamicsForm::Implicit] {
        let mut p = Unicycle::new(40, form, Some(([1.5, 0.2], 0.5)));
        let guess = straight_guess(&p, 0.6);
        let map = map_of(&p);
        let (obj_ref, it_ref, _) = ipopt_reference(&mut p, &guess);
        let x0 = p.x0.clone();
        let mut ocp = FlatOcp::new(
            WithStart {
                flat: Flat::new(&mut p, guess.clone()),
                x0,
                _p: std::marker::PhantomData,
            },
            map,
        )
        .unwrap();
        let shape = ocp.shape().clone();
        // The goal's four pinned values became equality rows; the start is x_0.
        assert_eq!(shape.stages.last().unwrap().n_eq, 4);
        let settings = Settings {
            tol: 1e-10,
            ..Settings::default()
        };
        let mut ip = InteriorPoint::new(&shape, settings).unwrap();
        let mut it = Iterate::zeros(&shape);
        for (a, b) in it.w.iter_mut().zip(&guess.w) {
            a.copy_from(b);
        }
        let out = ip.solve(&mut ocp, &mut it);
        assert_eq!(out.status, Status::Solved, "{form:?}: {out:?}");
        let rel = (out.objective - obj_ref).abs() / obj_ref;
        assert!(
            rel < 1e-9,
            "{form:?}: objective {} against {obj_ref}",
            out.objective
        );
        let worst =
            it.w.iter()
                .zip(&it_ref.w)
                .map(|(a, b)| (a - b).amax())
                .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{form:?}: differs by {worst:e}");
    }
}

/// A flat OCP whose bounds were read again after its start moved solves as
/// one made afresh with that start (the same bits); a different set of
/// pinned variables is refused.
#[test]
fn refreshed_bounds_solve_as_a_fresh_adapter() {
    let disc = Some(([1.5, 0.2], 0.5));
    let mut p = Unicycle::new(40, DynamicsForm::Explicit, disc);
    let guess = straight_guess(&p, 0.6);
    let map = map_of(&p);
    let mut moved = p.x0.clone();
    moved[0] += 0.02;
    let solve = |ocp: &mut FlatOcp<WithStart>| {
        let shape = ocp.shape().clone();
        let mut ip = InteriorPoint::new(&shape, Settings::default()).unwrap();
        let mut it = Iterate::zeros(&shape);
        for (a, b) in it.w.iter_mut().zip(&guess.w) {
            a.copy_from(b);
        }
        let out = ip.solve(ocp, &mut it);
        (out, it)
    };
    let mut q = Unicycle::new(40, DynamicsForm::Explicit, disc);
    q.x0.clone_from(&moved);
    let fresh = {
        let mut ocp = FlatOcp::new(
            WithStart {
                flat: Flat::new(&mut q, guess.clone()),
                x0: moved.clone(),
                _p: std::marker::PhantomData,
            },
            map.clone(),
        )
        .unwrap();
        solve(&mut ocp)
    };
    let x0 = p.x0.clone();
    let mut ocp = FlatOcp::new(
        WithStart {
            flat: Flat::new(&mut p, guess.clone()),
            x0,
            _p: std::marker::PhantomData,
        },
        map,
    )
    .unwrap();
    // The wrapped problem's rows and the pinned variables move together.
    ocp.nlp_mut().x0.clone_from(&moved);
    ocp.nlp_mut().flat.p.x0.clone_from(&moved);
    ocp.refresh_bounds().unwrap();
    assert_eq!(ocp.initial_state(), moved.as_slice());
    let refreshed = solve(&mut ocp);
    assert_eq!(fresh.0.status, Status::Solved);
    assert_eq!(refreshed.0, fresh.0);
    assert_eq!(refreshed.1, fresh.1);
    // A start component set free changes what is pinned: refused.
    ocp.nlp_mut().x0[0] = f64::NAN;
    assert!(ocp.refresh_bounds().is_err());
}
