//! The flat NLP's sparse derivative entries scattered into the stage
//! blocks by an index map computed once per structure: each entry's block,
//! stage and column-major offset in it (and, for an off-diagonal entry of a
//! stage's own Hessian block, the offset of its mirror). An evaluation then
//! adds each value at its offset: no index arithmetic, no search.

use super::Target;
use crate::problem::{OcpShape, StageEval, StageHessian};

/// The block an entry lands in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Block {
    Skip,
    DynW,
    DynNext,
    Eq,
    IneqW,
    IneqNext,
    Ww,
    Wx,
}

/// One entry's place.
#[derive(Debug, Clone, Copy)]
struct Slot {
    block: Block,
    stage: u32,
    at: u32,
    /// The transposed offset of an off-diagonal `Ww` entry, else [`NO_MIRROR`].
    mirror: u32,
}

const NO_MIRROR: u32 = u32::MAX;

/// The index map of one derivative's pattern (the Jacobian's or the Hessian's).
#[derive(Debug, Clone, Default)]
pub(super) struct Scatter {
    slots: Vec<Slot>,
}

impl Scatter {
    /// The map of `targets` (one per pattern entry) in the blocks of `shape`.
    pub fn new(targets: &[Target], shape: &OcpShape) -> Scatter {
        let slot = |t: &Target| {
            let (block, stage, r, c, rows) = match *t {
                Target::Skip => (Block::Skip, 0, 0, 0, 0),
                Target::DynW { stage, r, c } => (Block::DynW, stage, r, c, shape.nx_next(stage)),
                Target::DynNext { stage, r, c } => {
                    (Block::DynNext, stage, r, c, shape.nx_next(stage))
                }
                Target::Eq { stage, r, c } => (Block::Eq, stage, r, c, shape.stages[stage].n_eq),
                Target::IneqW { stage, r, c } => {
                    (Block::IneqW, stage, r, c, shape.stages[stage].n_ineq)
                }
                Target::IneqNext { stage, r, c } => {
                    (Block::IneqNext, stage, r, c, shape.stages[stage].n_ineq)
                }
                Target::Ww { stage, i, j } => (Block::Ww, stage, i, j, shape.stages[stage].n()),
                Target::Wx { stage, i, j } => (Block::Wx, stage, i, j, shape.stages[stage].n()),
            };
            let mirror = if block == Block::Ww && r != c {
                c + r * rows
            } else {
                NO_MIRROR as usize
            };
            Slot {
                block,
                stage: stage as u32,
                at: (r + c * rows) as u32,
                mirror: mirror as u32,
            }
        };
        Scatter {
            slots: targets.iter().map(slot).collect(),
        }
    }

    /// Entries of the pattern.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Add the Jacobian's values `vals` into the stages' blocks.
    pub fn jacobian(&self, vals: &[f64], out: &mut [StageEval]) {
        for (s, &v) in self.slots.iter().zip(vals) {
            let e = &mut out[s.stage as usize];
            let block = match s.block {
                Block::DynW => &mut e.dynamics_jacobian,
                Block::DynNext => &mut e.dynamics_jacobian_next,
                Block::Eq => &mut e.equality_jacobian,
                Block::IneqW => &mut e.inequality_jacobian,
                Block::IneqNext => &mut e.inequality_jacobian_next,
                _ => continue,
            };
            block.as_mut_slice()[s.at as usize] += v;
        }
    }

    /// Add the Hessian's values `vals` (one triangle) into the stages' blocks (both triangles).
    pub fn hessian(&self, vals: &[f64], out: &mut [StageHessian]) {
        for (s, &v) in self.slots.iter().zip(vals) {
            let h = &mut out[s.stage as usize];
            match s.block {
                Block::Ww => {
                    let ww = h.ww.as_mut_slice();
                    ww[s.at as usize] += v;
                    if s.mirror != NO_MIRROR {
                        ww[s.mirror as usize] += v;
                    }
                }
                Block::Wx => h.wx.as_mut_slice()[s.at as usize] += v,
                _ => {}
            }
        }
    }
}
