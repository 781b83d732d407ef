//! A2: Thelen (2003) muscle with a compliant tendon, as implemented in
//! OpenSim's `Thelen2003Muscle` (opensim-core `OpenSim/Actuators/
//! Thelen2003Muscle.cpp`, `MuscleFixedWidthPennationModel.cpp`,
//! `MuscleFirstOrderActivationDynamicModel.cpp`) and docs/models/thelen2003.md.
//!
//! Public state `(a, l_fiber)`: activation and fiber length l_M \[m\]. The
//! musculotendon length is `L = l_M cos α + l_T`. The integrator carries
//! `(a, d)` with `d = l_T − l_slack` the tendon stretch \[m\], which is l_M
//! written so that f32 keeps the precision of the stiff tendon force (as
//! martins1998 carries its SE stretch): with l_M itself, one f32 ulp of
//! l_M ≈ 0.1 m moves the equilibrium fiber velocity at low activation by
//! more than the parity tolerance. `l_M cos α = (L − l_slack) − d`, and
//! `dd/dt = dL/dt − v_M/cos α` (constant thickness: the fiber's rate along
//! the tendon is `v_M/cos α`).
//!
//! - Pennation at constant thickness: `h = l_opt sin(α_opt)`, `sin α = h/l_M`.
//! - Tendon strain `ε_T = (L − l_slack − l_M cos α)/l_slack`, force `f_T(ε_T)`
//!   (toe `F_toe/(e³ − 1)(exp(3ε/ε_toe) − 1)`, then linear, 0 when slack).
//! - Active FL `f_L = exp(−(l̃ − 1)²/k_active)`, passive
//!   `f_PE = (exp(k_passive (l̃ − 1)/e0_M) − 1)/(exp(k_passive) − 1)` for l̃ > 1.
//! - Equilibrium: the fiber force that balances the tendon is
//!   `F_m = f_T/cos α − f_PE` (over F_max); the fiber velocity is Thelen's
//!   inverse force–velocity at that `F_m` (eqs. 6–7), with the activation
//!   dependent maximum velocity `(0.25 + 0.75 a) v_max l_opt` and OpenSim's
//!   linear extrapolation for `F_m <= 0` and `F_m >= fv_linear a f_L F_len`.
//! - Activation, exactly as OpenSim (`Thelen2003Muscle::calcActivationRate`,
//!   `MuscleFirstOrderActivationDynamicModel::calcDerivative`): the state `a`
//!   is free; the rate uses `â = clamp(a, a_min, 1)`:
//!   `da/dt = (u − â)/τ`, `τ = τ_act (0.5 + 1.5 â)` if u > â else
//!   `τ_deact/(0.5 + 1.5 â)`, with the excitation `u` clamped to `[0, 1]`
//!   only; the activation reported and used by the fiber is `â`. At rest
//!   (u = 0) the state therefore falls below `a_min` at the constant rate
//!   `−a_min (0.5 + 1.5 a_min)/τ_deact` while `â` stays at `a_min`, and a
//!   new excitation first has to bring it back up to `a_min`: OpenSim's
//!   behaviour. (Earlier versions clamped the excitation to `[a_min, 1]`,
//!   which makes `a_min` a steady state that the activation approaches only
//!   exponentially: 0.0142 instead of OpenSim's 0.0100 at 0.4 s after a
//!   tetanus.)
//!
//! Guards (OpenSim's unless marked **choice**), so that no valid input gives
//! a NaN:
//! - activation is clamped to `[a_min, 1]` wherever it is used
//!   (`clampActivation`); the excitation to `[0, 1]` (OpenSim's
//!   `min_control = minimum_activation` only bounds optimisers, it does not
//!   clamp a controller's excitation; `[0, 1]` is the **choice** that keeps
//!   `u > 1` finite); a given initial activation is clamped to `[a_min, 1]`.
//! - fiber length is clamped to `l_min = max(h/sin(α_max), MIN_FIBER_FRAC
//!   l_opt)` (`clampFiberLength`; OpenSim uses the first term for pennated and
//!   `0.01 l_opt` for unpennated fibers, the max of both is the **choice**),
//!   with the maximum pennation `α_max` the parameter `alpha_max` (OpenSim's
//!   `maximum_pennation_angle`, default `acos(0.1)`), so `cos α >= cos α_max`.
//! - at `l_M <= l_min` while the fiber would shorten, the fiber velocity and
//!   the fiber forces are zero (`isFiberStateClamped`); the tendon force stays.
//! - `a f_L` is floored at `AFL_MIN` (**choice**: f32 underflows `f_L` far
//!   from l_opt; OpenSim has no floor, `f_L > 0` in f64).
//! - the eccentric extrapolation threshold is clamped to
//!   `[1/F_len, FV_LINEAR_MAX = 0.95]` (**choice**: OpenSim rejects
//!   `fv_linear <= 1/F_len` and has no upper bound, but `fv_linear >= 1`
//!   makes Thelen's eq. 7 singular and the tangent beyond the threshold
//!   grows like `1/(1 − fv_linear)²`, too stiff for fixed-step RK4 above
//!   OpenSim's default 0.95; W1's ±20 % spread produces both cases, so
//!   values above 0.95 act as 0.95 and below 1/F_len as 1/F_len).
//!
//! `default_substeps` = 8 (**measured**): the fiber equation is stiff at
//! low activation and beyond the eccentric threshold: its rate constant is
//! about `v_max l_opt k (F_len − 1)/(c a f_L F_len² (1 − thr)²)` times the
//! tendon stiffness (`k = 0.25 + 0.75 a`, `c = 2 + 2/A_f`), ≈ 9e3 /s for a
//! passive default muscle being stretched (it lives in the extrapolation,
//! since its curve cannot lengthen faster than ≈ 0.05 m/s), up to about
//! twice that over W1's spread; RK4 is stable for λh < 2.78, so h = 1/8 ms.
//! Measured: on W1 (300 muscles, 600 steps) 8 substeps match 32 to 5e-6
//! F_max in peak and final force (`substeps_converge_on_w1`); 4 substeps also
//! pass W1 and `parity_moving_inputs` but sit at the stability edge; with a
//! threshold cap of 0.99 instead of 0.95 even 16 substeps were not enough in
//! `parity_moving_inputs` (f32 and f64 apart by 1.6e-3 in force while
//! passive), which is why the cap is 0.95 (OpenSim's default).
//! Issue 10's work-precision table (`examples/work_precision.rs`,
//! BENCHMARKS.md) finds 2 substeps within 1e-4 F_max of RK4 × 512 on W1
//! (N = 100: 7.3e-5) and on the OpenSim protocol (3.0e-5); both are
//! isometric, so the stability limit above, not that table, sets the
//! default.
//! WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::{expm1, Mask, Real};

crate::params! {
    F_MAX f_max = ("F_max", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force (max_isometric_force)");
    L_OPT l_opt = ("l_opt", "m", 0.1, 1.0e-4, 10.0, true, "optimal fiber length (optimal_fiber_length)");
    L_SLACK l_slack = ("l_slack", "m", 0.2, 1.0e-4, 10.0, true, "tendon slack length (tendon_slack_length)");
    ALPHA_OPT alpha_opt = ("alpha_opt", "rad", 0.1, 0.0, 1.4, false, "pennation angle at optimal fiber length (pennation_angle_at_optimal)");
    V_MAX v_max = ("v_max", "l_opt/s", 10.0, 0.01, 100.0, true, "maximum contraction velocity (max_contraction_velocity)");
    TAU_ACT tau_act = ("tau_act", "s", 0.015, 1.0e-4, 10.0, true, "activation time constant (activation_time_constant)");
    TAU_DEACT tau_deact = ("tau_deact", "s", 0.050, 1.0e-4, 10.0, true, "deactivation time constant (deactivation_time_constant)");
    E0_T e0_t = ("e0_T", "1", 0.04, 1.0e-3, 1.0, true, "tendon strain at F_max (FmaxTendonStrain)");
    E0_M e0_m = ("e0_M", "1", 0.6, 1.0e-2, 10.0, true, "passive fiber strain at F_max (FmaxMuscleStrain)");
    K_ACTIVE k_active = ("k_active", "1", 0.45, 1.0e-2, 10.0, true, "active force-length shape (KshapeActive)");
    K_PASSIVE k_passive = ("k_passive", "1", 5.0, 1.0e-2, 50.0, true, "passive force-length shape (KshapePassive)");
    A_F a_f = ("A_f", "1", 0.25, 1.0e-2, 10.0, true, "force-velocity shape (Af)");
    F_LEN f_len = ("F_len", "1", 1.4, 1.05, 10.0, true, "maximum lengthening force over isometric (Flen), > 1");
    A_MIN a_min = ("a_min", "1", 0.01, 1.0e-3, 0.5, true, "minimum activation (minimum_activation; OpenSim requires >= 0.01)");
    FV_LINEAR fv_linear = ("fv_linear", "1", 0.95, 0.1, 2.0, true, "FV linear extrapolation threshold (fv_linear_extrap_threshold), used clamped to [1/F_len, 0.95]");
    ALPHA_MAX alpha_max = ("alpha_max", "rad", 1.470_628_905_633_336_8, 0.1, 2.0, true, "maximum pennation angle (maximum_pennation_angle; default acos(0.1)), used clamped to at most acos(0.01)");
}
/// Toe-region shape of the tendon curve (Thelen 2003: k_toe = 3).
pub const K_TOE: f64 = 3.0;
/// Tendon force at the end of the toe region over F_max (F_toe = 0.33).
pub const F_TOE: f64 = 0.33;
/// Cosine of OpenSim's default `maximum_pennation_angle = acos(0.1)` (the
/// default of the parameter `alpha_max`).
pub const COS_PENNATION_MIN: f64 = 0.1;
/// Largest maximum pennation angle used, acos(0.01) \[rad\] (**choice**: W1's
/// ±20 % spread takes the default acos(0.1) beyond π/2; larger values act
/// as this one, so `cos α >= 0.01` and the geometry stays finite).
pub const ALPHA_MAX_LIMIT: f64 = 1.560_796_660_108_231;
/// Smallest fiber length over l_opt, for unpennated fibers (OpenSim: 0.01).
pub const MIN_FIBER_FRAC: f64 = 0.01;
/// Floor of `a f_L` in the inverse force-velocity (**choice**).
pub const AFL_MIN: f64 = 1.0e-6;
/// Largest eccentric extrapolation threshold used (**choice**: OpenSim's default; see the module doc).
pub const FV_LINEAR_MAX: f64 = 0.95;
/// Bisection iterations for the initial static equilibrium.
pub const INIT_ITERS: u32 = 48;
/// `ε_toe/e0_T = 99 e³/(166 e³ − 67)` (OpenSim's exact form of Thelen's
/// 0.609), written out: `exp` is not evaluated at compile time, and the
/// time loop must not call it (the unit test below checks the digits).
pub const TOE_RATIO: f64 = 0.6086155378758797;
/// `e^k_toe − 1` for `k_toe = 3`, written out for the same reason (a libm
/// `expm1` call per stage was 8 % of the lane backends' time).
pub const EXPM1_K_TOE: f64 = 19.085536923187668;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        K_TOE,
        F_TOE,
        ALPHA_MAX_LIMIT,
        MIN_FIBER_FRAC,
        AFL_MIN,
        FV_LINEAR_MAX,
        INIT_ITERS,
        TOE_RATIO,
        EXPM1_K_TOE,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("a", "1", "activation, in [a_min, 1]", 0.0, 1.0),
    ("l_fiber", "m", "fiber length l_M", 0.0, f64::INFINITY),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "tendon force F_max f_T (the force at the ends)"),
    ("activation", "1", "activation a (clamped to [a_min, 1])"),
    ("l_fiber", "m", "fiber length l_M (clamped to its minimum)"),
    ("v_fiber", "m/s", "fiber velocity dl_M/dt (lengthening > 0)"),
    ("force_active", "N", "active fiber force F_max a f_L f_V, along the fiber"),
    ("force_passive", "N", "passive fiber force F_max f_PE, along the fiber"),
    ("pennation", "rad", "pennation angle alpha"),
    ("tendon_strain", "1", "tendon strain (l_T - l_slack)/l_slack"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "l_M/l_opt [1]", "f_L [1]"),
    ("force-velocity", "v_M/(v_max l_opt) [1], lengthening > 0, at a = 1", "f_V [1]"),
    ("force-velocity-inverse", "f_V = F_m/(a f_L) [1], at a = 1", "v_M/(v_max l_opt) [1], lengthening > 0"),
    ("passive-force-length", "l_M/l_opt [1]", "f_PE [1]"),
    ("tendon-force-length", "l_T/l_slack [1]", "f_T [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "thelen2003",
    title: "Thelen 2003 compliant-tendon muscle (OpenSim Thelen2003Muscle)",
    source: "docs/models/thelen2003.md; OpenSim Thelen2003Muscle.cpp, MuscleFixedWidthPennationModel.cpp, MuscleFirstOrderActivationDynamicModel.cpp",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "l_opt",
    force_param: "F_max",
    default_substeps: 8,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct Thelen2003;

#[cfg(test)]
mod constants {
    use super::*;

    #[test]
    fn written_out_constants_are_the_formulas() {
        let k = std::hint::black_box(K_TOE);
        let e3 = k.exp();
        assert_eq!(TOE_RATIO, 99.0 * e3 / (166.0 * e3 - 67.0));
        assert_eq!(EXPM1_K_TOE, k.exp_m1());
    }
}

/// Active force-length `f_L(l̃) = exp(−(l̃ − 1)²/k_active)`.
#[inline(always)]
pub fn thelen_fl<T: Real>(l_norm: T, k_active: T) -> T {
    let d = l_norm - T::one();
    (-(d * d) * (T::one() / k_active)).exp()
}

/// Passive force-length `f_PE(l̃) = (exp(k (l̃ − 1)/e0_M) − 1)/(exp(k) − 1)`
/// for l̃ > 1, else 0 (written with expm1 for f32).
#[inline(always)]
pub fn thelen_fpe<T: Real>(l_norm: T, e0_m: T, k_passive: T) -> T {
    let d = l_norm - T::one();
    // zero at and below l_opt (and not computed when no lane is above it)
    let stretched = d.cmp_gt(T::zero());
    if !stretched.any() {
        return T::zero();
    }
    T::select(
        T::zero(),
        expm1(d * (k_passive / e0_m)) * (T::one() / expm1(k_passive)),
        stretched,
    )
}

/// Tendon force-length `f_T(ε)`, ε the tendon strain: 0 for ε <= 0, toe
/// `F_toe/(e^k_toe − 1)(exp(k_toe ε/ε_toe) − 1)` up to ε_toe, then linear
/// `k_lin (ε − ε_toe) + F_toe`; `ε_toe = 99 e0_T e³/(166 e³ − 67)`,
/// `k_lin = 0.67/(e0_T − ε_toe)`.
#[inline(always)]
pub fn thelen_ft<T: Real>(strain: T, e0_t: T) -> T {
    let e_toe = T::c(TOE_RATIO) * e0_t;
    let k_lin = (T::one() - T::c(F_TOE)) / (e0_t - e_toe);
    // toe and linear regions
    let toe = T::c(F_TOE) / T::c(EXPM1_K_TOE) * expm1(strain * (T::c(K_TOE) / e_toe));
    let lin = k_lin * (strain - e_toe) + T::c(F_TOE);
    T::select(
        T::select(T::zero(), toe, strain.cmp_gt(T::zero())),
        lin,
        strain.cmp_gt(e_toe),
    )
}

/// The eccentric extrapolation threshold in use: `fv_linear` clamped to
/// `[1/F_len, FV_LINEAR_MAX]` (see the module doc).
#[inline(always)]
pub fn thelen_fv_threshold<T: Real>(f_len: T, fv_linear: T) -> T {
    fv_linear.clampr(T::one() / f_len, T::c(FV_LINEAR_MAX))
}

/// Thelen's inverse force-velocity (eqs. 6–7, OpenSim `calcdlceN`): the
/// normalised fiber velocity `v_M/(v_max l_opt)` at which the fiber with
/// activation `a` and capacity `afl = a f_L` holds the force `fm`
/// (`= a f_L f_V`, over F_max). Linear extrapolation (the curve's tangent)
/// for `fm <= 0` and `fm >= thr a f_L F_len`.
#[inline(always)]
pub fn thelen_fv_inverse<T: Real>(a: T, afl: T, fm: T, a_f: T, f_len: T, fv_linear: T) -> T {
    let k = T::c(0.25) + T::c(0.75) * a;
    let afl = afl.max(T::c(AFL_MIN));
    let c_ecc = (T::c(2.0) + T::c(2.0) / a_f) / (f_len - T::one());
    let fm_ecc = thelen_fv_threshold(f_len, fv_linear) * afl * f_len;
    // the curve, at fm clamped into its valid range
    let fc = fm.clampr(T::zero(), fm_ecc);
    let b = T::select(c_ecc * (afl * f_len - fc), afl + fc * (T::one() / a_f), fc.cmp_le(afl));
    let curve = k * (fc - afl) / b;
    // the tangent at the end of the range that fm lies beyond (not computed
    // when every lane is inside the range: five divisions a stage)
    let con = fm.cmp_le(T::zero());
    let beyond = con | fm.cmp_ge(fm_ecc);
    if !beyond.any() {
        return curve;
    }
    let fm0 = T::select(fm_ecc, T::zero(), con);
    let b0 = T::select(c_ecc * (afl * f_len - fm0), afl + fm0 * (T::one() / a_f), con);
    let db0 = T::select(-c_ecc, T::one() / a_f, con);
    let v0 = k * (fm0 - afl) / b0;
    let slope = k / b0 - k * (fm0 - afl) / (b0 * b0) * db0;
    let ext = v0 + slope * (fm - fm0);
    T::select(curve, ext, beyond)
}

/// Forward force-velocity `f_V(ṽ)` (for curves): the inverse of
/// [`thelen_fv_inverse`] with `a f_L = 1`, in closed form on each branch:
/// `(k + ṽ)/(k − ṽ/A_f)` shortening, `(ṽ c F_len + k (F_len − 1))/(ṽ c +
/// k (F_len − 1))` lengthening (`c = 2 + 2/A_f`), linear beyond the
/// thresholds, `k = 0.25 + 0.75 a`.
#[inline(always)]
pub fn thelen_fv<T: Real>(a: T, v_norm: T, a_f: T, f_len: T, fv_linear: T) -> T {
    let one = T::one();
    let k = T::c(0.25) + T::c(0.75) * a;
    let c = T::c(2.0) + T::c(2.0) / a_f;
    let fm_ecc = thelen_fv_threshold(f_len, fv_linear) * f_len;
    // velocities at the ends of the valid range
    let v_con = -k;
    let v_ecc = thelen_fv_inverse(a, one, fm_ecc, a_f, f_len, fv_linear);
    let vc = v_norm.clampr(v_con, v_ecc);
    let con = (k + vc) / (k - vc / a_f);
    let ecc = (vc * c * f_len + k * (f_len - one)) / (vc * c + k * (f_len - one));
    let curve = T::select(ecc, con, vc.cmp_le(T::zero()));
    // beyond the range: invert the tangent of the inverse curve
    let lo = v_norm.cmp_lt(v_con);
    let f0 = T::select(fm_ecc, T::zero(), lo);
    let v0 = T::select(v_ecc, v_con, lo);
    let b0 = T::select(c / (f_len - one) * (f_len - f0), one + f0 / a_f, lo);
    let db0 = T::select(-c / (f_len - one), one / a_f, lo);
    let slope = k / b0 - k * (f0 - one) / (b0 * b0) * db0;
    let ext = f0 + (v_norm - v0) / slope;
    T::select(curve, ext, lo | v_norm.cmp_gt(v_ecc))
}

/// First-order activation rate (OpenSim `MuscleFirstOrderActivationDynamicModel::calcDerivative`):
/// `(u − a)/τ`, `τ = τ_act (0.5 + 1.5 a)` if u > a, else `τ_deact/(0.5 + 1.5 a)`;
/// `a` is the clamped activation `clamp(state, a_min, 1)`, `u` the excitation.
#[inline(always)]
pub fn thelen_activation_rate<T: Real>(u: T, a: T, tau_act: T, tau_deact: T) -> T {
    let s = T::c(0.5) + T::c(1.5) * a;
    // 1/τ: s/τ_deact or 1/(τ_act s) (the parameter reciprocal hoisted out of the time loop)
    let inv_tau = T::select(s * (T::one() / tau_deact), T::one() / (tau_act * s), u.cmp_gt(a));
    (u - a) * inv_tau
}

/// Smallest fiber length \[m\]: `max(h/sin(α_max), MIN_FIBER_FRAC l_opt)`
/// (`sin_max = sin α_max`).
#[inline(always)]
pub fn thelen_min_fiber_length<T: Real>(l_opt: T, h: T, sin_max: T) -> T {
    (h / sin_max).max(T::c(MIN_FIBER_FRAC) * l_opt)
}

/// Cosine of the pennation angle at fiber length `l_m` (constant thickness
/// `h`), at least `cos_min = cos α_max`.
#[inline(always)]
pub fn thelen_cos_pennation<T: Real>(l_m: T, h: T, cos_min: T) -> T {
    let s = h / l_m;
    (T::one() - s * s).max(cos_min * cos_min).sqrt()
}

/// Tendon stretch `l_T − l_slack = (L − l_slack) − l_M cos α` \[m\] (the
/// difference `L − l_slack` first, for f32).
#[inline(always)]
pub fn thelen_tendon_stretch<T: Real>(length: T, l_slack: T, l_m: T, cos_a: T) -> T {
    (length - l_slack) - l_m * cos_a
}

/// Smallest fiber length along the tendon \[m\], `sqrt(l_min² − h²)`.
#[inline(always)]
pub(crate) fn thelen_min_fiber_along<T: Real>(l_min: T, h: T) -> T {
    (l_min * l_min - h * h).max(T::zero()).sqrt()
}

/// Everything the derivative and the outputs share, at one instant.
struct ThelenEval<T: Real> {
    a: T,
    l_m: T,
    v_m: T,
    d_dot: T,
    fpe: T,
    ft: T,
    fm: T,
    sin_a: T,
    strain: T,
    clamped: T::Mask,
}

#[inline(always)]
fn eval_thelen<T: Real>(p: &[T], inp: &Inputs<T>, x: &State<T>) -> ThelenEval<T> {
    let p = Params::from_slice(p);
    let alpha_max = p.alpha_max.min(T::c(ALPHA_MAX_LIMIT));
    let (cos_min, sin_max) = (alpha_max.cos(), alpha_max.sin());
    // clamped activation
    let a = x[0].clampr(p.a_min, T::one());
    // fiber along the tendon from the tendon stretch, clamped to its minimum
    let h = p.l_opt * p.alpha_opt.sin();
    let l_min = thelen_min_fiber_length(p.l_opt, h, sin_max);
    let at_min = thelen_min_fiber_along(l_min, h);
    let l_at_raw = (inp.length - p.l_slack) - x[1];
    let at_limit = l_at_raw.cmp_le(at_min);
    let l_at = l_at_raw.max(at_min);
    // fiber length and pennation at constant thickness
    let l_m = (h * h + l_at * l_at).sqrt().max(l_min);
    let inv_l_m = T::one() / l_m;
    let cos_a = (l_at * inv_l_m).max(cos_min);
    let sin_a = h * inv_l_m;
    // tendon: the state itself unless the fiber is at its minimum
    let d = T::select(x[1], (inp.length - p.l_slack) - at_min, at_limit);
    let strain = d * (T::one() / p.l_slack);
    let ft = thelen_ft(strain, p.e0_t);
    // fiber multipliers
    let l_norm = l_m * (T::one() / p.l_opt);
    let fal = thelen_fl(l_norm, p.k_active);
    let fpe = thelen_fpe(l_norm, p.e0_m, p.k_passive);
    // equilibrium fiber force and velocity
    let inv_cos_a = T::one() / cos_a;
    let fm = ft * inv_cos_a - fpe;
    let v_norm = thelen_fv_inverse(a, a * fal, fm, p.a_f, p.f_len, p.fv_linear);
    // fiber at its minimum length and shortening: held there
    let clamped = at_limit & v_norm.cmp_le(T::zero());
    let v_m = T::select(v_norm * p.v_max * p.l_opt, T::zero(), clamped);
    // tendon stretch rate: L' minus the fiber's rate along the tendon v_M/cos α
    let d_dot = inp.velocity - v_m * inv_cos_a;
    ThelenEval {
        a,
        l_m,
        v_m,
        d_dot,
        fpe,
        ft,
        fm,
        sin_a,
        strain,
        clamped,
    }
}

/// Thelen2003 at one instant: the fiber equilibrium (`eval_thelen`), which
/// the derivative, the force and the outputs read.
pub struct ThelenStage<T: Real> {
    p: Params<T>,
    /// Excitation u \[1\].
    drive: T,
    e: ThelenEval<T>,
}

impl<T: Real> Evaluation<T> for ThelenStage<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let (p, e) = (&self.p, &self.e);
        // activation dynamics (OpenSim's): excitation in [0, 1], the rate at
        // the clamped activation e.a, the state itself unclamped
        let u = self.drive.clampr(T::zero(), T::one());
        let a_dot = thelen_activation_rate(u, e.a, p.tau_act, p.tau_deact);
        // tendon stretch rate from the fiber velocity of the equilibrium
        padded([a_dot, e.d_dot])
    }

    /// The tendon force.
    #[inline(always)]
    fn force(&self) -> T {
        self.p.f_max * self.e.ft
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let (f_max, e) = (self.p.f_max, &self.e);
        let zero = T::zero();
        // forces: the tendon's at the ends, the fiber's zero when clamped
        let force = f_max * e.ft;
        let f_active = T::select(f_max * e.fm, zero, e.clamped);
        let f_passive = T::select(f_max * e.fpe, zero, e.clamped);
        let alpha = e.sin_a.min(T::one()).asin();
        Outputs {
            force,
            channels: [
                force, e.a, e.l_m, e.v_m, f_active, f_passive, alpha, e.strain,
            ],
            state: padded([e.a, e.l_m]),
        }
    }
}

impl Model for Thelen2003 {
    type Eval<'a, T: Real> = ThelenStage<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        let zero = T::zero();
        let alpha_max = p.alpha_max.min(T::c(ALPHA_MAX_LIMIT));
        let (cos_min, sin_max) = (alpha_max.cos(), alpha_max.sin());
        let h = p.l_opt * p.alpha_opt.sin();
        if let Some(g) = given {
            // given (a, l_fiber): activation clamped, fiber length to the tendon stretch
            let cos_a = thelen_cos_pennation(g[1], h, cos_min);
            let d = thelen_tendon_stretch(inp.length, p.l_slack, g[1], cos_a);
            return padded([g[0].clampr(p.a_min, T::one()), d]);
        }
        // steady activation for the excitation at t = 0
        let a = inp.drive.clampr(p.a_min, T::one());
        // static equilibrium cos α (a f_L + f_PE) = f_T by bisection on the
        // tendon stretch in [0, d_hi], d_hi where the fiber is at its minimum
        let l_min = thelen_min_fiber_length(p.l_opt, h, sin_max);
        let at_min = thelen_min_fiber_along(l_min, h);
        let hi = ((inp.length - p.l_slack) - at_min).max(zero);
        let residual = |mid: T| {
            let l_at = (inp.length - p.l_slack) - mid;
            let l_m = (h * h + l_at * l_at).sqrt().max(l_min);
            let cos_a = (l_at / l_m).max(cos_min);
            let ft = thelen_ft(mid / p.l_slack, p.e0_t);
            let l_norm = l_m / p.l_opt;
            let fm = a * thelen_fl(l_norm, p.k_active) + thelen_fpe(l_norm, p.e0_m, p.k_passive);
            cos_a * fm - ft
        };
        // the fiber pulls harder than the tendon: the root is further out
        let d = bisect(zero, hi, INIT_ITERS, |mid| !residual(mid).cmp_gt(zero));
        // its tangents by the implicit function theorem on the residual
        let d = T::implicit(d, residual);
        padded([a, d])
    }
    // inlined into the time loop (as every model's but millard2012's: with
    // it too the library's build ran past 13 minutes), so
    // that what depends on the parameters alone (the sines and cosines of
    // the pennation angles, expm1(k_passive), the reciprocals the curves
    // multiply by) is computed once per run, not per stage (BENCHMARKS.md)
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> ThelenStage<T> {
        let At { p, inp, x, .. } = at;
        ThelenStage {
            p: Params::from_slice(p),
            drive: inp.drive,
            e: eval_thelen(p, inp, x),
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        let p = Params::from_slice(p);
        p.f_max
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "active-force-length" => thelen_fl(x, p.k_active),
            "force-velocity" => thelen_fv(1.0, x, p.a_f, p.f_len, p.fv_linear),
            "force-velocity-inverse" => {
                thelen_fv_inverse(1.0, 1.0, x, p.a_f, p.f_len, p.fv_linear)
            }
            "passive-force-length" => thelen_fpe(x, p.e0_m, p.k_passive),
            "tendon-force-length" => thelen_ft(x - 1.0, p.e0_t),
            _ => return None,
        })
    }

    fn reference_length(p: &[f64]) -> f64 {
        opensim_reference_length(p[L_SLACK], p[L_OPT], p[ALPHA_OPT])
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
