//! The layout of the NLP vector `z` of an N-step trajectory, in one place:
//! node `k` (0..N−1) holds `[state(9), control(2)]`, the final node `N` a
//! state only, so `n_vars = 11N + 9`; the dynamics rows `9k..9k+9` belong to
//! step `k`. The planner's transcription, its solve, the plan writer, warm
//! starts and [`BatchDynamics`](crate::batch::BatchDynamics) all pack and
//! unpack `z` through [`Layout`]. (A later variable, such as a time scale,
//! goes after the final state: [`Layout::n_vars`] grows and nothing moves.)
//!
//! ```
//! use wip_model::layout::{Layout, Variable};
//! use wip_model::state::{ALPHA, NX};
//!
//! let layout = Layout::new(2);
//! let states = vec![[1.0; NX], [2.0; NX], [3.0; NX]];
//! let controls = vec![[0.1, 0.2], [0.3, 0.4]];
//! let z = layout.pack(&states, &controls);
//! assert_eq!(z.len(), layout.n_vars());
//! assert_eq!(z[layout.control(1, 1)], 0.4);
//! assert_eq!(layout.unpack(&z), (states, controls));
//! assert_eq!(layout.variable(layout.state(2, ALPHA)), Variable::State { node: 2, component: ALPHA });
//! assert_eq!(layout.variable(layout.state(2, ALPHA)).name(), "α");
//! ```

use crate::state::{Control, State, CONTROL_NAMES, NU, NX, STATE_NAMES};

/// Variables per non-final node: the state, then the control.
pub(crate) const STRIDE: usize = NX + NU;

/// The layout of the NLP vector of `n_steps` steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    n_steps: usize,
}

/// What one entry of `z` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variable {
    /// State component `component` (see [`crate::state`]) of node `node`.
    State {
        /// Node k.
        node: usize,
        /// Index into the state.
        component: usize,
    },
    /// Torque `component` (0: τ1, 1: τ2) of node `node`.
    Control {
        /// Node k.
        node: usize,
        /// Index into the control.
        component: usize,
    },
}

impl Variable {
    /// The node the variable belongs to.
    pub fn node(&self) -> usize {
        match *self {
            Variable::State { node, .. } | Variable::Control { node, .. } => node,
        }
    }

    /// Its name in messages: "x", …, "vφ2", "τ1", "τ2".
    pub fn name(&self) -> &'static str {
        match *self {
            Variable::State { component, .. } => STATE_NAMES[component],
            Variable::Control { component, .. } => CONTROL_NAMES[component],
        }
    }
}

impl Layout {
    /// The layout of `n_steps` steps.
    pub const fn new(n_steps: usize) -> Layout {
        Layout { n_steps }
    }

    /// Number of steps N.
    pub const fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// Number of variables, `11N + 9`.
    pub const fn n_vars(&self) -> usize {
        STRIDE * self.n_steps + NX
    }

    /// Number of dynamics rows, `9N`.
    pub const fn n_rows(&self) -> usize {
        NX * self.n_steps
    }

    /// Index of state component `j` of node `k` (0..=N).
    #[inline(always)]
    pub const fn state(&self, k: usize, j: usize) -> usize {
        STRIDE * k + j
    }

    /// Index of torque `j` (0 or 1) of node `k` (0..N).
    #[inline(always)]
    pub const fn control(&self, k: usize, j: usize) -> usize {
        STRIDE * k + NX + j
    }

    /// Row of dynamics equation `i` (0..9) of step `k`.
    #[inline(always)]
    pub const fn row(&self, k: usize, i: usize) -> usize {
        NX * k + i
    }

    /// The step and the equation of dynamics row `r`.
    pub const fn row_step(&self, r: usize) -> (usize, usize) {
        (r / NX, r % NX)
    }

    /// What variable `i` is.
    pub fn variable(&self, i: usize) -> Variable {
        let (node, j) = (i / STRIDE, i % STRIDE);
        if j < NX {
            Variable::State { node, component: j }
        } else {
            Variable::Control {
                node,
                component: j - NX,
            }
        }
    }

    /// The state of node `k` in `z`.
    #[inline(always)]
    pub fn state_of<'a>(&self, z: &'a [f64], k: usize) -> &'a State {
        let o = self.state(k, 0);
        z[o..o + NX].try_into().expect("NX entries")
    }

    /// The control of node `k` in `z`.
    #[inline(always)]
    pub fn control_of<'a>(&self, z: &'a [f64], k: usize) -> &'a Control {
        let o = self.control(k, 0);
        z[o..o + NU].try_into().expect("NU entries")
    }

    /// `z` from `N + 1` states and `N` controls.
    pub fn pack(&self, states: &[State], controls: &[Control]) -> Vec<f64> {
        let mut z = Vec::with_capacity(self.n_vars());
        for k in 0..self.n_steps {
            z.extend_from_slice(&states[k]);
            z.extend_from_slice(&controls[k]);
        }
        z.extend_from_slice(&states[self.n_steps]);
        z
    }

    /// The `N + 1` states and `N` controls of `z`.
    pub fn unpack(&self, z: &[f64]) -> (Vec<State>, Vec<Control>) {
        let states = (0..=self.n_steps).map(|k| *self.state_of(z, k)).collect();
        let controls = (0..self.n_steps).map(|k| *self.control_of(z, k)).collect();
        (states, controls)
    }
}
