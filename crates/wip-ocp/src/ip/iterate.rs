//! The primal-dual point of the interior point: every quantity per stage.

use crate::problem::OcpShape;
use nalgebra::DVector;

/// A primal-dual point of a stage-wise OCP.
///
/// Multipliers belong to the Lagrangian
/// `Σ ℓ_k + λ_kᵀ (dynamics rows of k) + ν_kᵀ e_k + η_kᵀ (g_k − s_k)`
/// with the dynamics rows `f_k(w_k) − x_{k+1}` (explicit) or `r_k`
/// (implicit); `z` are the bound multipliers of `w`, `v` of the slacks `s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// `w_k = (u_k, x_k)`; the `x_0` part of stage 0 is the initial state.
    pub w: Vec<DVector<f64>>,
    /// Slacks of the inequality rows.
    pub s: Vec<DVector<f64>>,
    /// Dynamics multipliers of stage `k` (`nx_{k+1}`; none for the last stage).
    pub dynamics: Vec<DVector<f64>>,
    /// Equality multipliers.
    pub equality: Vec<DVector<f64>>,
    /// Inequality multipliers.
    pub inequality: Vec<DVector<f64>>,
    /// Multipliers of `w`'s lower and upper bounds (0 where there is none).
    pub z_lower: Vec<DVector<f64>>,
    /// See `z_lower`.
    pub z_upper: Vec<DVector<f64>>,
    /// Multipliers of the slacks' lower and upper bounds.
    pub v_lower: Vec<DVector<f64>>,
    /// See `v_lower`.
    pub v_upper: Vec<DVector<f64>>,
}

impl Iterate {
    /// Zeros of `shape`'s sizes.
    pub fn zeros(shape: &OcpShape) -> Iterate {
        let per = |f: &dyn Fn(usize) -> usize| -> Vec<DVector<f64>> {
            (0..shape.len()).map(|k| DVector::zeros(f(k))).collect()
        };
        let st = &shape.stages;
        Iterate {
            w: per(&|k| st[k].n()),
            s: per(&|k| st[k].n_ineq),
            dynamics: (0..shape.len().saturating_sub(1))
                .map(|k| DVector::zeros(shape.nx_next(k)))
                .collect(),
            equality: per(&|k| st[k].n_eq),
            inequality: per(&|k| st[k].n_ineq),
            z_lower: per(&|k| st[k].n()),
            z_upper: per(&|k| st[k].n()),
            v_lower: per(&|k| st[k].n_ineq),
            v_upper: per(&|k| st[k].n_ineq),
        }
    }

    /// Whether its sizes are `shape`'s (compared without building an
    /// iterate of them: a warm solve allocates nothing).
    pub fn fits(&self, shape: &OcpShape) -> bool {
        let st = &shape.stages;
        let k_stages = shape.len();
        let sized = |v: &[DVector<f64>], count: usize, size: &dyn Fn(usize) -> usize| {
            v.len() == count && v.iter().enumerate().all(|(k, x)| x.len() == size(k))
        };
        let n = |k: usize| st[k].n();
        let n_ineq = |k: usize| st[k].n_ineq;
        sized(&self.w, k_stages, &n)
            && sized(&self.s, k_stages, &n_ineq)
            && sized(&self.dynamics, k_stages.saturating_sub(1), &|k| {
                shape.nx_next(k)
            })
            && sized(&self.equality, k_stages, &|k| st[k].n_eq)
            && sized(&self.inequality, k_stages, &n_ineq)
            && sized(&self.z_lower, k_stages, &n)
            && sized(&self.z_upper, k_stages, &n)
            && sized(&self.v_lower, k_stages, &n_ineq)
            && sized(&self.v_upper, k_stages, &n_ineq)
    }

    /// `self += α d` on the primal part (`w`, `s`).
    pub(crate) fn add_primal(&mut self, alpha: f64, d: &Iterate) {
        axpy_all(&mut self.w, alpha, &d.w);
        axpy_all(&mut self.s, alpha, &d.s);
    }

    /// `self += α d` on the constraint multipliers.
    pub(crate) fn add_multipliers(&mut self, alpha: f64, d: &Iterate) {
        axpy_all(&mut self.dynamics, alpha, &d.dynamics);
        axpy_all(&mut self.equality, alpha, &d.equality);
        axpy_all(&mut self.inequality, alpha, &d.inequality);
    }

    /// `self += α d` on the bound multipliers.
    pub(crate) fn add_bound_multipliers(&mut self, alpha: f64, d: &Iterate) {
        axpy_all(&mut self.z_lower, alpha, &d.z_lower);
        axpy_all(&mut self.z_upper, alpha, &d.z_upper);
        axpy_all(&mut self.v_lower, alpha, &d.v_lower);
        axpy_all(&mut self.v_upper, alpha, &d.v_upper);
    }

    /// Move every quantity one stage earlier, the last stage's kept: the
    /// warm start of a receding horizon whose stages all have one shape
    /// (the last stage's own shape is kept where it differs). Stages whose
    /// sizes differ from the next one's keep their values.
    pub fn shift_stages(&mut self) {
        for v in [
            &mut self.w,
            &mut self.s,
            &mut self.dynamics,
            &mut self.equality,
            &mut self.inequality,
            &mut self.z_lower,
            &mut self.z_upper,
            &mut self.v_lower,
            &mut self.v_upper,
        ] {
            shift_vectors(v);
        }
    }

    /// Copy `other`'s primal part (`w`, `s`) into `self`.
    pub(crate) fn copy_primal(&mut self, other: &Iterate) {
        for (a, b) in self.w.iter_mut().zip(&other.w) {
            a.copy_from(b);
        }
        for (a, b) in self.s.iter_mut().zip(&other.s) {
            a.copy_from(b);
        }
    }
}

/// `v[k] ← v[k + 1]` where the sizes agree; a shorter or longer next
/// vector (the last stage has no control) shares its common part.
fn shift_vectors(v: &mut [DVector<f64>]) {
    for k in 1..v.len() {
        let (head, tail) = v.split_at_mut(k);
        let (to, from) = (&mut head[k - 1], &tail[0]);
        if to.len() == from.len() {
            to.copy_from(from);
        } else {
            // (u, x) of a stage followed by the last stage's x alone: the
            // state moves, the controls stay.
            let (n_to, n_from) = (to.len(), from.len());
            if n_to > n_from {
                to.rows_mut(n_to - n_from, n_from).copy_from(from);
            }
        }
    }
}

fn axpy_all(y: &mut [DVector<f64>], alpha: f64, x: &[DVector<f64>]) {
    for (a, b) in y.iter_mut().zip(x) {
        a.axpy(alpha, b, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{DynamicsForm, StageShape};

    #[test]
    fn shifting_moves_each_stage_one_earlier_and_keeps_the_last() {
        let stage = |nu, nx| StageShape {
            nu,
            nx,
            n_eq: 1,
            n_ineq: 1,
        };
        let shape = OcpShape {
            stages: vec![stage(1, 2), stage(1, 2), stage(0, 2)],
            dynamics: DynamicsForm::Explicit,
        };
        let mut it = Iterate::zeros(&shape);
        for (k, w) in it.w.iter_mut().enumerate() {
            w.iter_mut()
                .enumerate()
                .for_each(|(i, v)| *v = (10 * k + i) as f64);
        }
        for (k, e) in it.equality.iter_mut().enumerate() {
            e[0] = k as f64;
        }
        it.shift_stages();
        assert_eq!(it.w[0].as_slice(), &[10.0, 11.0, 12.0]);
        // Stage 1 takes the last stage's state; its control stays.
        assert_eq!(it.w[1].as_slice(), &[10.0, 20.0, 21.0]);
        assert_eq!(it.w[2].as_slice(), &[20.0, 21.0]);
        let eq: Vec<f64> = it.equality.iter().map(|e| e[0]).collect();
        assert_eq!(eq, [1.0, 2.0, 2.0]);
    }

    #[test]
    fn an_iterate_fits_its_own_shape_and_no_other() {
        let stage = |nu, nx, n_ineq| StageShape {
            nu,
            nx,
            n_eq: 1,
            n_ineq,
        };
        let shape = OcpShape {
            stages: vec![stage(1, 2, 1), stage(1, 3, 0), stage(0, 2, 2)],
            dynamics: DynamicsForm::Explicit,
        };
        let it = Iterate::zeros(&shape);
        assert!(it.fits(&shape));
        let mut other = shape.clone();
        other.stages[2].n_ineq = 1;
        assert!(!it.fits(&other));
        let mut other = shape.clone();
        other.stages[1].nx = 2;
        assert!(!it.fits(&other));
        let mut short = it.clone();
        short.dynamics.pop();
        assert!(!short.fits(&shape));
    }
}
