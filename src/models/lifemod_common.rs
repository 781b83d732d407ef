//! S3: the parts the LifeMOD muscles share (seed `004_cef439df26e1a474.txt`,
//! "Muscle Formulation"; docs/models/lifemod.md): `F_max = σ_max · pCSA`, the
//! Hill curves and the Deng (1987) passive law. Its WGSL is
//! generated with the Hill and PID muscles' (`crate::trace`).
//!
//! - Lengths from sarcomere lengths: `l_free = l_rest S_free/S_rest`,
//!   `l_ref = l_rest S_ref/S_rest`.
//! - Active force-length: `f_L(l_r) = exp(−((l_r − 1)/S_k)²)`, `l_r = l/l_ref`.
//! - Force-velocity (Delp 1990 / van der Horst 2002 form, **choice**: the
//!   seed's formula image is missing), `v_r = v/V_max`, lengthening > 0:
//!   `f_H = 0` for `v_r < −1`, `(1 + v_r)/(1 − v_r/CE_sh)` on `[−1, 0]`,
//!   `(1 + v_r CE_ml/CE_shl)/(1 + v_r/CE_shl)` for `v_r > 0`: continuous at 0
//!   (`f_H(0) = 1`), tends to `CE_ml` for fast lengthening; its slope jumps
//!   at 0 from `1 + 1/CE_sh` to `(CE_ml − 1)/CE_shl`.
//! - Passive (Deng 1987): `F_PE = σ pCSA`, `σ = k ε/(1 − ε/asym)` for
//!   `0 ≤ ε < asym`, 0 for `ε < 0`, `ε = (l − l_free)/l_free`. At
//!   `ε ≥ asym` the law has a pole: the muscle's force becomes
//!   [`LIFEMOD_POLE_FACTOR`] × `F_max`, beyond the engine's divergence limit,
//!   so the muscle is flagged `diverged` at that step and its outputs stay at
//!   the last good step (never inf or NaN); the other muscles run on.
//! - Total (open loop): `F = tone (F_CE + F_PE)`, `F_CE = A F_max f_H f_L`.

use crate::model::DIVERGENCE_FACTOR;
use crate::real::Real;

/// Force of a muscle at the Deng pole (`ε ≥ asym`), as a multiple of
/// `F_max`: four times the engine's divergence limit, so the muscle is
/// flagged diverged (the sign of a state outside the law's domain).
pub const LIFEMOD_POLE_FACTOR: f64 = 4.0 * DIVERGENCE_FACTOR;

// the Hill parameters, for the functions here and the Hill and PID muscles
/// Declares the parameters of a LifeMOD Hill muscle with [`crate::params!`]:
/// the Hill parameters here, then the muscle's own (the PID gains).
#[doc(hidden)]
#[macro_export]
macro_rules! lifemod_hill_params {
    ($($own:tt)*) => {
        $crate::params! {
            PCSA pcsa = ("pCSA", "m^2", 5.0e-4, 1.0e-8, 1.0, true, "physiological cross-sectional area (choice: 5 cm^2)");
            SIGMA_MAX sigma_max = ("sigma_max", "Pa", 0.5e6, 0.0, 1.0e8, true, "maximum isometric stress; F_max = sigma_max pCSA (choice: 0.5 MPa)");
            TONE tone = ("tone", "1", 1.0, 0.0, 2.0, false, "output factor multiplying the force, in [0, 2] (seed 004)");
            L_REST l_rest = ("l_rest", "m", 0.1, 1.0e-6, 10.0, true, "muscle length at its initial position in the body (relative length paths scale by l_ref = l_rest S_ref/S_rest)");
            S_FREE s_free = ("S_free", "m", 2.4e-6, 1.0e-7, 1.0e-4, true, "mean sarcomere length of the free muscle (choice: 2.4 um); l_free = l_rest S_free/S_rest");
            S_REST s_rest = ("S_rest", "m", 2.6e-6, 1.0e-7, 1.0e-4, true, "sarcomere length at rest (choice: 2.6 um)");
            S_REF s_ref = ("S_ref", "m", 2.7e-6, 1.0e-7, 1.0e-4, true, "sarcomere length at optimal length (choice: 2.7 um); l_ref = l_rest S_ref/S_rest");
            S_K s_k = ("S_k", "1", 0.5, 1.0e-3, 10.0, true, "width of f_L = exp(-((l_r - 1)/S_k)^2) (choice: 0.5)");
            V_MAX v_max = ("V_max", "m/s", 1.0, 1.0e-6, 1.0e3, true, "maximum shortening velocity; v_r = v/V_max (choice: 1 m/s, ~10 l_ref/s)");
            CE_SH ce_sh = ("CE_sh", "1", 0.5, 1.0e-3, 100.0, true, "force-velocity shape, shortening (seed fig. 5: 0.5)");
            CE_SHL ce_shl = ("CE_shl", "1", 0.075, 1.0e-4, 100.0, true, "force-velocity shape, lengthening (seed fig. 5: 0.075)");
            CE_ML ce_ml = ("CE_ml", "1", 1.5, 1.0, 100.0, true, "maximum lengthening force / F_max (seed fig. 5: 1.5)");
            K_PASS k = ("k", "Pa", 1.0e5, 0.0, 1.0e9, false, "passive stiffness of sigma = k eps/(1 - eps/asym) (Deng 1987; choice: 0.1 MPa)");
            ASYM asym = ("asym", "1", 1.5, 1.0e-3, 100.0, true, "strain asymptote (pole) of the passive law (choice: 1.5)");
            $($own)*
        }
    };
}
crate::lifemod_hill_params! {}
/// The model's shared curves: (name, x axis, y axis).
pub static CURVES: &[crate::model::CurveInfo] = &crate::curves![
    ("active-force-length", "l_r = l/l_ref [1]", "f_L [1]"),
    (
        "force-velocity",
        "v_r = v/V_max [1], lengthening > 0",
        "f_H [1]"
    ),
    (
        "passive-force-length",
        "l_r = l/l_ref [1]",
        "F_PE/F_max [1] (NaN at and beyond the pole)"
    ),
    (
        "passive-stress-strain",
        "strain eps = (l - l_free)/l_free [1]",
        "sigma [Pa] (NaN at and beyond the pole)"
    ),
];

/// Number of Hill parameters (the PID muscle appends its gains).
pub const N_HILL_PARAMS: usize = N_PARAMS;

/// The seed's figure-5 force-velocity values, as a preset.
pub const FIGURE_5: &[(&str, f64)] = &[("CE_sh", 0.5), ("CE_shl", 0.075), ("CE_ml", 1.5)];

/// `F_max = σ_max · pCSA` \[N\].
#[inline(always)]
pub(crate) fn lifemod_f_max<T: Real>(sigma_max: T, pcsa: T) -> T {
    sigma_max * pcsa
}

/// A length from a sarcomere length: `l_rest · s/S_rest` \[m\] (`S_rest > 0`
/// by its range).
#[inline(always)]
pub(crate) fn lifemod_sarcomere_length<T: Real>(l_rest: T, s: T, s_rest: T) -> T {
    l_rest * s / s_rest
}

/// Active force-length `f_L(l_r) = exp(−((l_r − 1)/S_k)²)` \[1\] (`S_k > 0`
/// by its range).
#[inline(always)]
pub fn lifemod_f_l<T: Real>(l_r: T, s_k: T) -> T {
    let d = (l_r - T::one()) / s_k;
    (-(d * d)).exp()
}

/// Force-velocity `f_H(v_r)` \[1\], `v_r` lengthening > 0 (see the module doc).
#[inline(always)]
pub fn lifemod_f_h<T: Real>(v_r: T, ce_sh: T, ce_shl: T, ce_ml: T) -> T {
    let one = T::one();
    // shortening branch: denominator 1 − v/CE_sh ≥ 1 on [−1, 0]
    let vs = v_r.clampr(-one, T::zero());
    let short = (one + vs) / (one - vs / ce_sh);
    // lengthening branch: denominator 1 + v/CE_shl > 1 for v > 0
    let vl = v_r.max(T::zero());
    let long = (one + vl * ce_ml / ce_shl) / (one + vl / ce_shl);
    T::select(short, long, v_r.cmp_gt(T::zero()))
}

/// Strain `ε = (l − l_free)/l_free` \[1\] (`l_free > 0` by the ranges).
#[inline(always)]
pub(crate) fn lifemod_strain<T: Real>(l: T, l_free: T) -> T {
    (l - l_free) / l_free
}

/// True at or beyond the Deng pole, `ε ≥ asym`.
#[inline(always)]
pub(crate) fn lifemod_in_pole<T: Real>(eps: T, asym: T) -> T::Mask {
    eps.cmp_ge(asym)
}

/// Deng (1987) passive stress `σ = k ε/(1 − ε/asym)` \[Pa\] for
/// `0 < ε < asym`; 0 for `ε ≤ 0` and (flagged by the caller) at the pole.
#[inline(always)]
pub fn lifemod_passive_stress<T: Real>(eps: T, k: T, asym: T) -> T {
    // denominator guarded: used only where it is > 0
    let den = T::one() - eps / asym;
    let safe = den.max(T::c(1.0e-30));
    T::select(
        T::zero(),
        k * eps / safe,
        eps.cmp_gt(T::zero()) & den.cmp_gt(T::zero()),
    )
}

/// The open-loop Hill muscle at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HillOut<T> {
    /// Total force `tone (F_CE + F_PE)` \[N\], or the pole force.
    pub force: T,
    /// `tone · F_CE` \[N\].
    pub force_ce: T,
    /// `tone · F_PE` \[N\].
    pub force_pe: T,
    /// `f_L(l_r)` \[1\].
    pub f_l: T,
    /// `f_H(v_r)` \[1\].
    pub f_h: T,
    /// Passive strain ε \[1\].
    pub strain: T,
    /// Relative velocity `v_r = v/V_max` \[1\].
    pub v_r: T,
    /// 1 at or beyond the Deng pole, else 0.
    pub pole: T,
}

/// The contractile element at length `l` \[m\], velocity `v` [m/s] and
/// activation `a` \[1\] of a muscle of maximum force `f_max` \[N\], at full
/// tone: `(F_CE [N], f_L, f_H, v_r)`.
#[inline(always)]
pub(crate) fn lifemod_ce_force<T: Real>(p: &Params<T>, f_max: T, l: T, v: T, a: T) -> (T, T, T, T) {
    let l_ref = lifemod_sarcomere_length(p.l_rest, p.s_ref, p.s_rest);
    let v_r = v / p.v_max;
    let f_l = lifemod_f_l(l / l_ref, p.s_k);
    let f_h = lifemod_f_h(v_r, p.ce_sh, p.ce_shl, p.ce_ml);
    (a * f_max * f_h * f_l, f_l, f_h, v_r)
}

/// The passive element at length `l` \[m\], at full tone:
/// `(F_PE [N], strain ε [1])`.
#[inline(always)]
pub(crate) fn lifemod_pe_force<T: Real>(p: &Params<T>, l: T) -> (T, T) {
    let l_free = lifemod_sarcomere_length(p.l_rest, p.s_free, p.s_rest);
    let strain = lifemod_strain(l, l_free);
    (lifemod_passive_stress(strain, p.k, p.asym) * p.pcsa, strain)
}

/// The open-loop Hill muscle (parameters in the order of the Hill
/// parameters of [`lifemod_hill_params!`](crate::lifemod_hill_params)) at length `l`
/// \[m\], velocity `v` [m/s] and activation `a` \[1\]: the elements scaled
/// by the tone, the force held at the pole.
#[inline(always)]
pub(crate) fn lifemod_hill_forces<T: Real>(p: &[T], l: T, v: T, a: T) -> HillOut<T> {
    let p = Params::from_slice(p);
    let f_max = lifemod_f_max(p.sigma_max, p.pcsa);
    // contractile and passive elements, with the pole flagged
    let (f_ce, f_l, f_h, v_r) = lifemod_ce_force(&p, f_max, l, v, a);
    let (f_pe, strain) = lifemod_pe_force(&p, l);
    let pole = lifemod_in_pole(strain, p.asym);
    let tone = p.tone;
    let force = T::select(
        tone * (f_ce + f_pe),
        T::c(LIFEMOD_POLE_FACTOR) * f_max,
        pole,
    );
    HillOut {
        force,
        force_ce: tone * f_ce,
        force_pe: tone * f_pe,
        f_l,
        f_h,
        strain,
        v_r,
        pole: T::select(T::zero(), T::one(), pole),
    }
}

/// The normalised curves of the Hill and PID muscles (f64, for
/// `hillbatch curves`); NaN outside the passive law's domain (`ε ≥ asym`).
pub(crate) fn hill_curve(name: &str, x: f64, p: &[f64]) -> Option<f64> {
    let p = Params::from_slice(p);
    let f_max = lifemod_f_max(p.sigma_max, p.pcsa);
    let l_free = lifemod_sarcomere_length(p.l_rest, p.s_free, p.s_rest);
    let l_ref = lifemod_sarcomere_length(p.l_rest, p.s_ref, p.s_rest);
    let passive = |eps: f64| {
        if lifemod_in_pole(eps, p.asym) {
            f64::NAN
        } else {
            lifemod_passive_stress(eps, p.k, p.asym)
        }
    };
    Some(match name {
        "active-force-length" => lifemod_f_l(x, p.s_k),
        "force-velocity" => lifemod_f_h(x, p.ce_sh, p.ce_shl, p.ce_ml),
        "passive-force-length" => passive(lifemod_strain(x * l_ref, l_free)) * p.pcsa / f_max,
        "passive-stress-strain" => passive(x),
        _ => return None,
    })
}

/// The `Model` items the Hill and PID muscles share (inside their `impl
/// Model`): the force scale `F_max = sigma_max pcsa`, the reference length
/// [`l_ref_of`], the curves [`hill_curve`] and the description `INFO`.
#[doc(hidden)]
#[macro_export]
macro_rules! lifemod_hill_model_items {
    () => {
        fn force_scale<T: Real>(p: &[T]) -> T {
            // F_max
            let p = Params::from_slice(p);
            lifemod_f_max(p.sigma_max, p.pcsa)
        }

        fn reference_length(p: &[f64]) -> f64 {
            l_ref_of(p)
        }

        fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
            hill_curve(name, x, p)
        }

        fn info() -> &'static ModelInfo {
            &INFO
        }
    };
}

/// Optimal length `l_ref = l_rest S_ref/S_rest` \[m\] (f64).
pub(crate) fn l_ref_of(p: &[f64]) -> f64 {
    let p = Params::from_slice(p);
    lifemod_sarcomere_length(p.l_rest, p.s_ref, p.s_rest)
}

/// The WGSL constants of the Hill and PID muscles.
pub(crate) fn hill_wgsl_consts() -> Vec<(&'static str, crate::model::WgslConst)> {
    vec![(
        "LIFEMOD_POLE_FACTOR",
        crate::model::WgslConst::F32(LIFEMOD_POLE_FACTOR),
    )]
}
