//! S3: LifeMOD open-loop simple muscle (seed `004_cef439df26e1a474.txt`,
//! "Open Loop Simple Muscle Formula"; docs/models/lifemod.md §Simple muscle).
//!
//! `F = A(t) · F_max · tone + preload`, `F_max = σ_max · pCSA` (**choice**:
//! the seed's formula image is missing; this is the reading of its term
//! list). `A(t)` is the prescribed activation path, clamped to [0, 1]. The
//! force does not depend on the length; `l_rest` only scales "relative"
//! length paths. No states. WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::Real;

/// The model.
pub struct LifemodSimple;

crate::params! {
    PCSA pcsa = ("pCSA", "m^2", 5.0e-4, 1.0e-8, 1.0, true, "physiological cross-sectional area (choice: 5 cm^2)");
    SIGMA_MAX sigma_max = ("sigma_max", "Pa", 0.5e6, 0.0, 1.0e8, true, "maximum isometric stress; F_max = sigma_max pCSA (choice: 0.5 MPa)");
    TONE tone = ("tone", "1", 1.0, 0.0, 2.0, false, "output factor multiplying A F_max, in [0, 2] (seed 004)");
    PRELOAD preload = ("preload", "N", 0.0, 0.0, 1.0e9, false, "constant force added to A F_max tone (a pretension, >= 0)");
    L_REST l_rest = ("l_rest", "m", 0.1, 1.0e-6, 10.0, true, "rest length: scales relative length paths (the force ignores length)");
}
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    Vec::new()
}
/// The model's public state variables (none).
pub static STATES: &[NamedQuantity] = &[];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force A F_max tone + preload"),
    ("activation", "1", "activation A(t), clamped to [0, 1]"),
    ("f_max", "N", "F_max = sigma_max pCSA"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("force-activation", "activation A [1]", "F/F_max = A tone + preload/F_max [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "lifemod-simple",
    title: "LifeMOD open-loop simple muscle",
    source: "seed 004_cef439df26e1a474.txt, Open Loop Simple Muscle Formula; docs/models/lifemod.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Activation,
    length_param: "l_rest",
    force_param: "sigma_max",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The simple muscle's force `A F_max tone + preload` \[N\].
#[inline(always)]
pub(crate) fn lifemod_simple_force<T: Real>(a: T, f_max: T, tone: T, preload: T) -> T {
    a * f_max * tone + preload
}

/// The simple muscle at one instant: no state; the force of the
/// prescribed activation.
#[derive(Debug, Clone, Copy)]
pub struct LifemodSimpleEval<T> {
    /// Activation, clamped to [0, 1] \[1\].
    a: T,
    /// `F_max = σ_max pCSA` \[N\].
    f_max: T,
    /// The force \[N\].
    f: T,
}

impl<T: Real> Evaluation<T> for LifemodSimpleEval<T> {
    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let zero = T::zero();
        Outputs {
            force: self.f,
            channels: padded([self.f, self.a, self.f_max]),
            state: [zero; MAX_STATE],
        }
    }
}

impl Model for LifemodSimple {
    type Eval<'a, T: Real> = LifemodSimpleEval<T>;
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LifemodSimpleEval<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        // prescribed activation, f_max = sigma_max pcsa and the force
        let a = inp.drive.clampr(T::zero(), T::one());
        let f_max = p.sigma_max * p.pcsa;
        let f = lifemod_simple_force(a, f_max, p.tone, p.preload);
        LifemodSimpleEval { a, f_max, f }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        // f_max = sigma_max pcsa, plus the preload
        let p = Params::from_slice(p);
        p.sigma_max * p.pcsa + p.preload
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        let f_max = p.sigma_max * p.pcsa;
        match name {
            "force-activation" => {
                Some(lifemod_simple_force(x.clamp(0.0, 1.0), f_max, p.tone, p.preload) / f_max)
            }
            _ => None,
        }
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
