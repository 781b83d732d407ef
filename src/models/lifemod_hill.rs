//! S3: LifeMOD open-loop Hill muscle (seed `004_cef439df26e1a474.txt`,
//! "Open Loop Hill Muscle Formula" and "In-depth Hill-Based Muscle
//! Formulation"; docs/models/lifemod.md §Open-loop Hill muscle).
//!
//! `F = tone (F_CE + F_PE)`, `F_CE = A(t) F_max f_H(v_r) f_L(l_r)`,
//! `F_PE = σ(ε) pCSA`, `F_max = σ_max pCSA`; the curves, the sarcomere
//! lengths and the Deng pole are described in [`super::lifemod_common`].
//! `A(t)` is the prescribed activation path (e.g. an EMG envelope table),
//! clamped to [0, 1]. No states: the force is algebraic in the inputs.
//! WGSL twin: `shaders/lifemod_hill.wgsl` (after `shaders/lifemod_common.wgsl`).

use super::lifemod_common::*;
use crate::model::*;
use crate::real::Real;

/// The model.
pub struct LifemodHill;

crate::model_card!("lifemod_hill");

/// The open-loop Hill muscle at one instant: no state; the force is the
/// Hill force at the prescribed activation.
#[derive(Debug, Clone, Copy)]
pub struct LifemodHillEval<T> {
    /// Activation, clamped to [0, 1] \[1\].
    a: T,
    /// The Hill forces.
    h: HillOut<T>,
}

impl<T: Real> Evaluation<T> for LifemodHillEval<T> {
    #[inline(always)]
    fn force(&self) -> T {
        self.h.force
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let (a, h) = (self.a, &self.h);
        Outputs {
            force: h.force,
            channels: [
                h.force, h.force_ce, h.force_pe, a, h.f_l, h.f_h, h.strain, h.v_r,
            ],
            state: [T::zero(); MAX_STATE],
        }
    }
}

impl Model for LifemodHill {
    type Eval<'a, T: Real> = LifemodHillEval<T>;
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LifemodHillEval<T> {
        let At { p, inp, .. } = at;
        // prescribed activation, then the hill forces
        let a = inp.drive.clampr(T::zero(), T::one());
        let h = lifemod_hill_forces(p, inp.length, inp.velocity, a);
        LifemodHillEval { a, h }
    }

    crate::lifemod_hill_model_items!();
}
