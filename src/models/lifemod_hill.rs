//! S3: LifeMOD open-loop Hill muscle (seed `004_cef439df26e1a474.txt`,
//! "Open Loop Hill Muscle Formula" and "In-depth Hill-Based Muscle
//! Formulation"; docs/models/lifemod.md §Open-loop Hill muscle).
//!
//! `F = tone (F_CE + F_PE)`, `F_CE = A(t) F_max f_H(v_r) f_L(l_r)`,
//! `F_PE = σ(ε) pCSA`, `F_max = σ_max pCSA`; the curves, the sarcomere
//! lengths and the Deng pole are described in [`super::lifemod_common`].
//! `A(t)` is the prescribed activation path (e.g. an EMG envelope table),
//! clamped to [0, 1]. No states: the force is algebraic in the inputs.
//! WGSL: generated from this file (`crate::trace`).

use super::lifemod_common::*;
use crate::model::*;
use crate::real::Real;

/// The model.
pub struct LifemodHill;

// the Hill parameters of src/models/lifemod_common.rs come first
crate::lifemod_hill_params! {
}
/// The model's public state variables (none).
pub static STATES: &[NamedQuantity] = &[];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force tone (F_CE + F_PE)"),
    ("force_ce", "N", "tone F_CE = tone A F_max f_H f_L"),
    ("force_pe", "N", "tone F_PE = tone sigma pCSA"),
    ("activation", "1", "activation A(t), clamped to [0, 1]"),
    ("f_l", "1", "active force-length factor f_L(l_r)"),
    ("f_h", "1", "force-velocity factor f_H(v_r)"),
    ("strain", "1", "passive strain (l - l_free)/l_free"),
    ("v_r", "1", "relative velocity v/V_max, lengthening > 0"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[
    Preset {
        name: "figure-5",
        doc: "seed 004 figure 5 force-velocity curve: CE_sh = 0.5, CE_shl = 0.075, CE_ml = 1.5",
        values: FIGURE_5,
    },
];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "lifemod-hill",
    title: "LifeMOD open-loop Hill muscle",
    source: "seed 004_cef439df26e1a474.txt, Open Loop Hill Muscle Formula, In-depth Hill-Based Muscle Formulation; docs/models/lifemod.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: super::lifemod_common::CURVES,
    curve_slots: &[],
    drive: DriveKind::Activation,
    length_param: "l_rest",
    force_param: "sigma_max",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: hill_wgsl_consts,
};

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
