//! S3: LifeMOD open-loop simple muscle (seed `004_cef439df26e1a474.txt`,
//! "Open Loop Simple Muscle Formula"; docs/models/lifemod.md §Simple muscle).
//!
//! `F = A(t) · F_max · tone + preload`, `F_max = σ_max · pCSA` (**choice**:
//! the seed's formula image is missing; this is the reading of its term
//! list). `A(t)` is the prescribed activation path, clamped to [0, 1]. The
//! force does not depend on the length; `l_rest` only scales "relative"
//! length paths. No states. WGSL twin: `shaders/lifemod_simple.wgsl`.

use crate::model::*;
use crate::real::Real;

/// The model.
pub struct LifemodSimple;

crate::model_card!("lifemod_simple");

/// The simple muscle's force `A F_max tone + preload` \[N\].
#[inline(always)]
pub fn lifemod_simple_force<T: Real>(a: T, f_max: T, tone: T, preload: T) -> T {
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
