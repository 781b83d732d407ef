//! A4: the Günther-group muscle of Haeufle, Günther, Bayer & Schmitt (2014),
//! "Hill-type muscle model with serial damping and eccentric force–velocity
//! relation", J. Biomech. 47, 1531–1536, as in the authors' public MATLAB
//! release (`mtc_model_matlab.m`, revision 1.23; parameters of
//! `muscle_param_mus01.m`), with Hatze's activation dynamics as in the
//! release's Simulink library (`Library_mtu_simulink_actdyn_standard_parameters.m`,
//! `init_muscle_force_equilib_with_Hatze_ActDyn.m`). docs/models/haeufle2014.md.
//!
//! Elements: contractile element (CE) in parallel with a parallel elastic
//! element (PEE), both in series with a serial elastic element (SEE) and a
//! serial damping element (SDE) in parallel with it. The input length is the
//! whole musculotendon length `L(t)` (CE + SEE), `v_M = dL/dt`.
//!
//! - `F_isom(l̃) = exp(−|(l̃ − 1)/ΔW|^ν)`, `l̃ = l_CE/l_opt`, with the
//!   descending parameters for `l̃ >= 1`, the ascending ones below.
//! - `A_rel = L_Arel A_rel0 (1 + 3q)/4` (`L_Arel = 1` below `l_opt`, else
//!   `F_isom`), `B_rel = B_rel0 (3 + 4q)/7`.
//! - `F_PEE = F_PEE F_max ((l_CE − L_PEE0 l_opt)/(l_opt (ΔW_des + 1 − L_PEE0)))^ν_PEE`
//!   above `L_PEE0 l_opt`, else 0 (the release's `K_PEE (l_CE − l_PEE0)^ν_PEE`
//!   written normalised, which keeps `K_PEE ≈ 8e6` out of f32).
//! - `F_SEE` of `l_SEE = |L − l_CE|`: 0 up to `l_SEE0`, `ΔF_SEE0 (e/(ΔU_nll l_SEE0))^ν_SEE`
//!   (`e = l_SEE − l_SEE0`, `ν_SEE = ΔU_nll/ΔU_l`) up to `l_nll = (1 + ΔU_nll) l_SEE0`,
//!   then linear, `ΔF_SEE0 (1 + (e − ΔU_nll l_SEE0)/(ΔU_l l_SEE0))` (the
//!   release's `K_nl`, `K_l` written normalised; C¹ at `l_nll`).
//! - `d_SEmax = D_SE F_max A_rel0/(l_opt B_rel0)`,
//!   `F_SDE = d_SEmax ((1 − R_SE)(F_CE + F_PEE)/F_max + R_SE)(v_M − v_CE)`.
//! - The CE velocity `v_CE = dl_CE/dt` makes `F_CE + F_PEE = F_SEE + F_SDE`:
//!   the root of `C2 v² + C1 v + C0 = 0` (D0, C2, C1, C0 as in the release),
//!   the `−√` root with the concentric hyperbola; where that root is > 0 the
//!   eccentric hyperbola (`B_rel := q F_isom (1 − F_ecc)/(q F_isom + A_rel) B_rel/S_ecc`,
//!   `A_rel := −F_ecc q F_isom`) and its `+√` root.
//! - `F_CE = F_max ((q F_isom + A_rel) l_opt B_rel/(l_opt B_rel − v_CE) − A_rel)`,
//!   the release's `(q F_isom + A_rel)/(1 − v_CE/(l_opt B_rel))` multiplied out
//!   so that `B_rel = 0` (no activity, eccentric) divides by nothing.
//! - Hatze: `dγ/dt = m (u − γ)`, `ρ = c η (k − 1) l̃/(k − l̃)`,
//!   `q = (q0 + (ρ γ)^ν)/(1 + (ρ γ)^ν)`. The muscle force is `F_SEE + F_SDE`.
//!
//! Guards (**choices**, documented as ours): the quadratic's roots are taken
//! in the cancellation-free form (`(−C1 ∓ √D)/(2 C2)` or, algebraically the
//! same, `2 C0/(−C1 ± √D)`, whichever adds like signs), so `C2 → 0` (which
//! happens for a passive CE near `l_opt`, where `A_rel ≈ F_PEE/F_max`) gives
//! the linear root `−C0/C1` instead of 0/0; a negative discriminant sets
//! `v_CE = 0`, as the release does; divisions by `C2`, by `l_opt B_rel − v_CE`
//! and by `q F_isom + A_rel` use a sign-keeping floor of [`TINY`]; powers take
//! `max(x, TINY)` (WGSL's `pow(0, y)` is undefined); Hatze's `l̃` is clamped to
//! `[0, HATZE_LREL_MAX k]` (ρ has a pole at `l̃ = k`) and `γ` to `>= 0`.
//!
//! Reference length ([`Model::reference_length`]): `l_opt + l_SEE0`, the
//! musculotendon length with the CE at its optimum and the SEE just slack,
//! so W1's `L = U(0.9, 1.1) × (l_opt + l_SEE0)`.
//!
//! Default initial state: `γ = u(0)` (steady Hatze state), and `l_CE` from
//! the static equilibrium `F_SEE(L − l_CE) = q F_max F_isom + F_PEE` (the
//! release's `init_muscle_force_equilib_with_Hatze_ActDyn`, `fzero` on
//! `[0, L]`), here by [`INIT_ITERS`] bisection steps on `[0, L − l_SEE0]`,
//! where the residual changes sign (the SEE is taut at 0, slack at the top).
//!
//! Integrator state and public state: `(l_CE, γ)`. Channels: force, activation
//! `q`, `l_CE`, `v_CE` and the four element forces.
//!
//! Substeps: 1 per 1 ms step (RK4). The CE–SEE loop relaxes at
//! `λ ≈ −(k_SEE + k_PEE)/(∂F_CE/∂v + d_SE)`, from about −20 /s (tetanised,
//! linear SEE) to a few 100 /s (passive CE at long lengths, where
//! `∂F_CE/∂v ∝ A_rel ∝ F_isom` is small but the PEE loads the SDE), well
//! inside RK4's stability limit `|λ h| < 2.8` at `h = 0.5 ms`. Measured on
//! W1 (300 muscles, ±20 % spread, cpu-f64) with a smooth excitation
//! (the pulse's edges cost every model an O(h) error, see the tests):
//! largest force deviation from 64 substeps over the trajectories is
//! 2.6e-6 F_max at 1 substep, 9.2e-7 at 2, 2.4e-7 at 4 (the order is about
//! 2, not 4, because F_CE(v) has a kink at v = 0, where the concentric and
//! eccentric hyperbolas meet with slopes 1 : S_ecc); f32 round-off is
//! 3.5e-5 F_max. Default: 1 (issue 10's rule, the cheapest count within
//! 1e-4 F_max of a converged reference): `examples/work_precision.rs` on W1
//! (pulse drive, N = 20) and on the OpenSim protocol measured 9.7e-7 and
//! 1.0e-7 F_max at 1 substep against RK4 × 512 (BENCHMARKS.md); the
//! earlier 2 kept a factor 2 of stability margin on the stiffest muscles,
//! which 1 still has (|λ h| ≤ a few 0.1 at h = 1 ms).
//! WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::Real;

crate::params! {
    F_MAX f_max = ("F_max", "N", 1420.0, 0.0, 1.0e7, true, "maximum isometric force");
    L_OPT l_opt = ("l_opt", "m", 0.092, 1.0e-4, 10.0, true, "optimal CE length");
    DW_ASC dw_asc = ("dW_asc", "1", 0.35, 0.0, 10.0, true, "width of the ascending limb of F_isom");
    DW_DES dw_des = ("dW_des", "1", 0.35, 0.0, 10.0, true, "width of the descending limb of F_isom");
    NU_ASC nu_asc = ("nu_asc", "1", 3.0, 0.0, 20.0, true, "exponent of the ascending limb of F_isom");
    NU_DES nu_des = ("nu_des", "1", 1.5, 0.0, 20.0, true, "exponent of the descending limb of F_isom");
    A_REL0 a_rel0 = ("A_rel0", "1", 0.25, 0.0, 10.0, true, "Hill constant A_rel at full activation, l_CE < l_opt");
    B_REL0 b_rel0 = ("B_rel0", "1/s", 2.25, 0.0, 1.0e3, true, "Hill constant B_rel at full activation");
    S_ECC s_ecc = ("S_ecc", "1", 2.0, 0.0, 100.0, true, "ratio of the eccentric to concentric F(v) slope at v = 0");
    F_ECC f_ecc = ("F_ecc", "1", 1.5, 1.0, 100.0, true, "eccentric force asymptote over q F_isom F_max (must exceed 1)");
    L_PEE0 l_pee0 = ("L_PEE0", "1", 0.9, 0.0, 10.0, false, "PEE rest length over l_opt");
    NU_PEE nu_pee = ("nu_PEE", "1", 2.5, 0.0, 20.0, true, "exponent of F_PEE");
    F_PEE f_pee = ("F_PEE", "1", 2.0, 0.0, 1.0e3, false, "F_PEE over F_max at l_CE = (1 + dW_des) l_opt");
    D_SE d_se = ("D_SE", "1", 0.3, 0.0, 100.0, true, "SDE damping scale: d_SEmax = D_SE F_max A_rel0/(l_opt B_rel0)");
    R_SE r_se = ("R_SE", "1", 0.01, 0.0, 1.0, true, "minimum SDE damping over d_SEmax");
    L_SEE0 l_see0 = ("l_SEE0", "m", 0.172, 1.0e-4, 10.0, true, "SEE rest (slack) length");
    DU_SEENLL du_seenll = ("dU_SEEnll", "1", 0.0425, 0.0, 1.0, true, "SEE strain at the nonlinear-linear transition");
    DU_SEEL du_seel = ("dU_SEEl", "1", 0.017, 0.0, 1.0, true, "SEE strain of the linear part per dF_SEE0");
    DF_SEE0 df_see0 = ("dF_SEE0", "N", 568.0, 0.0, 1.0e7, true, "SEE force at the transition");
    HATZE_M hatze_m = ("hatze_m", "1/s", 11.3, 0.0, 1.0e4, true, "Hatze rate constant m");
    HATZE_C hatze_c = ("hatze_c", "mol/l", 1.37e-4, 0.0, 1.0, true, "Hatze c");
    HATZE_ETA hatze_eta = ("hatze_eta", "l/mol", 5.27e4, 0.0, 1.0e9, true, "Hatze eta");
    HATZE_K hatze_k = ("hatze_k", "1", 2.9, 1.0, 100.0, true, "Hatze k (must exceed 1)");
    HATZE_Q0 hatze_q0 = ("hatze_q0", "1", 0.005, 0.0, 0.99, false, "Hatze resting activation q0");
    HATZE_NU hatze_nu = ("hatze_nu", "1", 3.0, 0.0, 20.0, true, "Hatze exponent nu");
}
/// Floor of the guarded divisions and powers (**choice**; a normal f32).
pub const TINY: f64 = 1.0e-30;
/// Hatze's `l̃` is clamped to at most this fraction of `k` (**choice**).
pub const HATZE_LREL_MAX: f64 = 0.95;
/// Bisection iterations for the initial static equilibrium.
pub const INIT_ITERS: u32 = 60;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        TINY,
        HATZE_LREL_MAX,
        INIT_ITERS,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("l_ce", "m", "contractile element length", 0.0, f64::INFINITY),
    ("gamma", "1", "Hatze's free calcium concentration over its maximum", 0.0, 1.0),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "musculotendon force F_SEE + F_SDE"),
    ("activation", "1", "Hatze activation q"),
    ("l_ce", "m", "contractile element length"),
    ("v_ce", "m/s", "contractile element velocity (lengthening > 0)"),
    ("force_ce", "N", "contractile element force"),
    ("force_pee", "N", "parallel elastic element force"),
    ("force_see", "N", "serial elastic element force"),
    ("force_sde", "N", "serial damping element force"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "l_CE/l_opt [1]", "F_isom [1]"),
    ("force-velocity", "v_CE/l_opt [1/s], lengthening > 0 (q = 1, l_CE = l_opt)", "F_CE/F_max [1]"),
    ("force-velocity-inverse", "F_CE/F_max [1] in (-A_rel0, F_ecc) (q = 1, l_CE = l_opt)", "v_CE/l_opt [1/s], lengthening > 0 (NaN outside the range)"),
    ("passive-force-length", "l_CE/l_opt [1]", "F_PEE/F_max [1]"),
    ("tendon-force-length", "l_SEE/l_SEE0 [1]", "F_SEE/F_max [1]"),
    ("hatze-activation", "gamma [1] (l_CE = l_opt)", "q [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "haeufle2014",
    title: "Haeufle et al. 2014 (Günther group): CE, PEE, SEE, SDE, Hatze activation",
    source: "Haeufle et al. 2014 J Biomech 47:1531, MATLAB release mtc_model_matlab.m rev 1.23; docs/models/haeufle2014.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "l_opt",
    force_param: "F_max",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct Haeufle2014;

/// `x` with its magnitude floored at [`TINY`], sign kept (0 counts as +).
#[inline(always)]
pub(crate) fn haeufle_guard<T: Real>(x: T) -> T {
    let tiny = T::c(TINY);
    T::select(
        x,
        T::select(tiny, -tiny, x.cmp_lt(T::zero())),
        x.abs().cmp_lt(tiny),
    )
}

/// Isometric force-length `F_isom(l̃) = exp(−|(l̃ − 1)/ΔW|^ν)` \[1\], the
/// descending parameters for `l̃ >= 1`.
#[inline(always)]
pub fn haeufle_f_isom<T: Real>(l_rel: T, dw_asc: T, dw_des: T, nu_asc: T, nu_des: T) -> T {
    let des = l_rel.cmp_ge(T::one());
    let dw = T::select(dw_asc, dw_des, des);
    let nu = T::select(nu_asc, nu_des, des);
    // |x|^nu with x floored (pow(0, nu) is undefined in wgsl)
    let r = ((l_rel - T::one()).abs() / dw).max(T::c(TINY));
    (-r.powf(nu)).exp()
}

/// Concentric Hill constants `(A_rel [1], B_rel [1/s])` at activation `q`.
#[inline(always)]
pub(crate) fn haeufle_arel_brel<T: Real>(l_rel: T, f_isom: T, q: T, a_rel0: T, b_rel0: T) -> (T, T) {
    // length factor: 1 on the ascending limb, f_isom on the descending
    let l_arel = T::select(f_isom, T::one(), l_rel.cmp_lt(T::one()));
    let a_rel = l_arel * a_rel0 * (T::one() + T::c(3.0) * q) / T::c(4.0);
    let b_rel = b_rel0 * (T::c(3.0) + T::c(4.0) * q) / T::c(7.0);
    (a_rel, b_rel)
}

/// Eccentric Hill constants `(A_rel, B_rel)` from the concentric ones:
/// `B := q F_isom (1 − F_ecc)/(q F_isom + A) B/S_ecc`, `A := −F_ecc q F_isom`.
#[inline(always)]
pub(crate) fn haeufle_ecc_arel_brel<T: Real>(
    q_fisom: T,
    a_rel: T,
    b_rel: T,
    s_ecc: T,
    f_ecc: T,
) -> (T, T) {
    let b_ecc = q_fisom * (T::one() - f_ecc) / haeufle_guard(q_fisom + a_rel) * b_rel / s_ecc;
    let a_ecc = -f_ecc * q_fisom;
    (a_ecc, b_ecc)
}

/// Parallel elastic force \[N\]: `F_PEE F_max (Δl/(l_opt (ΔW_des + 1 − L_PEE0)))^ν_PEE`
/// for `Δl = l_CE − L_PEE0 l_opt >= 0`, else 0.
#[inline(always)]
pub fn haeufle_f_pee<T: Real>(
    l_ce: T,
    l_opt: T,
    f_max: T,
    l_pee0: T,
    nu_pee: T,
    f_pee: T,
    dw_des: T,
) -> T {
    let dl = l_ce - l_pee0 * l_opt;
    let span = haeufle_guard(l_opt * (dw_des + T::one() - l_pee0));
    // power law above the rest length
    let r = (dl / span).max(T::c(TINY));
    T::select(
        T::zero(),
        f_pee * f_max * r.powf(nu_pee),
        dl.cmp_ge(T::zero()),
    )
}

/// Serial elastic force \[N\] of `l_SEE`: slack, power law, then linear.
#[inline(always)]
pub fn haeufle_f_see<T: Real>(l_see: T, l_see0: T, du_nll: T, du_l: T, df_see0: T) -> T {
    let e = l_see - l_see0;
    let e_nll = du_nll * l_see0;
    let nu_see = du_nll / du_l;
    // nonlinear part below l_nll, linear above
    let nl = df_see0 * (e / e_nll).max(T::c(TINY)).powf(nu_see);
    let lin = df_see0 * (T::one() + (e - e_nll) / (du_l * l_see0));
    T::select(
        T::select(T::zero(), nl, e.cmp_gt(T::zero())),
        lin,
        e.cmp_ge(e_nll),
    )
}

/// Maximum SDE damping `d_SEmax = D_SE F_max A_rel0/(l_opt B_rel0)` [N s/m].
#[inline(always)]
pub(crate) fn haeufle_d_semax<T: Real>(f_max: T, l_opt: T, a_rel0: T, b_rel0: T, d_se: T) -> T {
    d_se * f_max * a_rel0 / (l_opt * b_rel0)
}

/// Root `(−c1 + s √(c1² − 4 c2 c0))/(2 c2)` (`s = ±1`) in the form without
/// cancellation; 0 when the discriminant is negative (as the release does).
#[inline(always)]
pub fn haeufle_quad_root<T: Real>(c2: T, c1: T, c0: T, s: T) -> T {
    let disc = c1 * c1 - T::c(4.0) * c2 * c0;
    let sq = disc.max(T::zero()).sqrt();
    // like signs add in -c1 + s sq: divide by 2 c2, else use 2 c0/(-c1 - s sq)
    let direct = (-c1 + s * sq) / (T::c(2.0) * haeufle_guard(c2));
    let other = T::c(2.0) * c0 / haeufle_guard(-c1 - s * sq);
    let root = T::select(other, direct, (s * (-c1)).cmp_gt(T::zero()));
    T::select(root, T::zero(), disc.cmp_lt(T::zero()))
}

/// CE velocity [m/s] of one hyperbola (`s = −1` concentric, `+1` eccentric):
/// the root of the force balance `F_CE + F_PEE = F_SEE + F_SDE`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn haeufle_branch_velocity<T: Real>(
    f_see: T,
    f_pee: T,
    q_fisom: T,
    a_rel: T,
    b_rel: T,
    l_opt: T,
    f_max: T,
    d_semax: T,
    r_se: T,
    v_m: T,
    s: T,
) -> T {
    // quadratic coefficients, as in the release
    let d0 = l_opt * b_rel * d_semax * (r_se + (T::one() - r_se) * (q_fisom + f_pee / f_max));
    let c2 = d_semax * (r_se - (a_rel - f_pee / f_max) * (T::one() - r_se));
    let c1 = -c2 * v_m - d0 - f_see + f_pee - f_max * a_rel;
    let c0 = d0 * v_m + l_opt * b_rel * (f_see - f_pee - f_max * q_fisom);
    haeufle_quad_root(c2, c1, c0, s)
}

/// CE velocity `v_CE` [m/s] and the Hill constants `(A_rel, B_rel)` it was
/// found with: the concentric root, and the eccentric one where that is > 0,
/// for the Hill constants `ab` of the activation and length.
#[inline(always)]
pub(crate) fn haeufle_ce_velocity<T: Real>(
    p: &Params<T>,
    f_see: T,
    f_pee: T,
    q_fisom: T,
    ab: (T, T),
    v_m: T,
) -> (T, T, T) {
    let one = T::one();
    let (a_rel, b_rel) = ab;
    let d_semax = haeufle_d_semax(p.f_max, p.l_opt, p.a_rel0, p.b_rel0, p.d_se);
    let root = |a: T, b: T, s: T| {
        haeufle_branch_velocity(f_see, f_pee, q_fisom, a, b, p.l_opt, p.f_max, d_semax, p.r_se, v_m, s)
    };
    // concentric hyperbola, -sqrt root
    let v_con = root(a_rel, b_rel, -one);
    // eccentric hyperbola, +sqrt root
    let (a_ecc, b_ecc) = haeufle_ecc_arel_brel(q_fisom, a_rel, b_rel, p.s_ecc, p.f_ecc);
    let v_ecc = root(a_ecc, b_ecc, one);
    let ecc = v_con.cmp_gt(T::zero());
    (
        T::select(v_con, v_ecc, ecc),
        T::select(a_rel, a_ecc, ecc),
        T::select(b_rel, b_ecc, ecc),
    )
}

/// CE force \[N\] `F_max ((q F_isom + A_rel) l_opt B_rel/(l_opt B_rel − v_CE) − A_rel)`.
#[inline(always)]
pub fn haeufle_f_ce<T: Real>(q_fisom: T, a_rel: T, b_rel: T, l_opt: T, f_max: T, v_ce: T) -> T {
    let lb = l_opt * b_rel;
    f_max * ((q_fisom + a_rel) * lb / haeufle_guard(lb - v_ce) - a_rel)
}

/// Serial damping force \[N\] `d_SEmax ((1 − R_SE)(F_CE + F_PEE)/F_max + R_SE)(v_M − v_CE)`.
#[inline(always)]
pub fn haeufle_f_sde<T: Real>(
    d_semax: T,
    r_se: T,
    f_ce: T,
    f_pee: T,
    f_max: T,
    v_m: T,
    v_ce: T,
) -> T {
    d_semax * ((T::one() - r_se) * (f_ce + f_pee) / f_max + r_se) * (v_m - v_ce)
}

/// Hatze's activation `q = (q0 + (ρ γ)^ν)/(1 + (ρ γ)^ν)`,
/// `ρ = c η (k − 1) l̃/(k − l̃)` \[1\].
#[inline(always)]
pub fn haeufle_hatze_q<T: Real>(gamma: T, l_rel: T, c: T, eta: T, k: T, q0: T, nu: T) -> T {
    // l_rel kept below the pole of rho at k
    let l = l_rel.clampr(T::zero(), T::c(HATZE_LREL_MAX) * k);
    let rho = c * eta * (k - T::one()) * l / (k - l);
    let rg = (rho * gamma).max(T::c(TINY)).powf(nu);
    (q0 + rg) / (T::one() + rg)
}

/// Hatze's calcium dynamics `dγ/dt = m (u − γ)` [1/s].
#[inline(always)]
pub fn haeufle_hatze_rate<T: Real>(u: T, gamma: T, m: T) -> T {
    m * (u - gamma)
}

/// Every element at one instant (the twin of WGSL's `HaeufleMech`).
#[derive(Debug, Clone, Copy)]
pub struct HaeufleMech<T> {
    /// Activation q \[1\].
    pub q: T,
    /// CE velocity [m/s].
    pub v_ce: T,
    /// CE force \[N\].
    pub f_ce: T,
    /// PEE force \[N\].
    pub f_pee: T,
    /// SEE force \[N\].
    pub f_see: T,
    /// SDE force \[N\].
    pub f_sde: T,
}

/// All element forces and the CE velocity at CE length `l_ce`, Hatze state
/// `gamma`, musculotendon length `l_mtu` and rate `v_m`.
#[inline(always)]
pub fn haeufle_mechanics<T: Real>(p: &[T], l_ce: T, gamma: T, l_mtu: T, v_m: T) -> HaeufleMech<T> {
    let p = Params::from_slice(p);
    // activation, force-length and the elastic elements
    let (l_rel, q, f_isom, f_pee, f_see) = static_forces(&p, l_ce, gamma, l_mtu);
    let q_fisom = q * f_isom;
    // ce velocity from the force balance
    let ab = haeufle_arel_brel(l_rel, f_isom, q, p.a_rel0, p.b_rel0);
    let (v_ce, a_used, b_used) = haeufle_ce_velocity(&p, f_see, f_pee, q_fisom, ab, v_m);
    // ce and damper forces
    let d_semax = haeufle_d_semax(p.f_max, p.l_opt, p.a_rel0, p.b_rel0, p.d_se);
    let f_ce = haeufle_f_ce(q_fisom, a_used, b_used, p.l_opt, p.f_max, v_ce);
    let f_sde = haeufle_f_sde(d_semax, p.r_se, f_ce, f_pee, p.f_max, v_m, v_ce);
    HaeufleMech {
        q,
        v_ce,
        f_ce,
        f_pee,
        f_see,
        f_sde,
    }
}

/// Static residual `F_SEE − q F_max F_isom − F_PEE` \[N\] at CE length `l_ce`
/// (the release's `init_muscle_force_equilib_with_Hatze_ActDyn`).
#[inline(always)]
pub(crate) fn haeufle_static_residual<T: Real>(p: &[T], l_ce: T, gamma: T, l_mtu: T) -> T {
    let p = Params::from_slice(p);
    let (_, q, f_isom, f_pee, f_see) = static_forces(&p, l_ce, gamma, l_mtu);
    f_see - p.f_max * q * f_isom - f_pee
}

/// What [`haeufle_mechanics`] and [`haeufle_static_residual`] share at CE
/// length `l_ce`: `(l_rel, q, F_isom, F_PEE [N], F_SEE [N])` (in WGSL each
/// of the two computes them inline).
#[inline(always)]
fn static_forces<T: Real>(p: &Params<T>, l_ce: T, gamma: T, l_mtu: T) -> (T, T, T, T, T) {
    let l_rel = l_ce / p.l_opt;
    let q = haeufle_hatze_q(
        gamma,
        l_rel,
        p.hatze_c,
        p.hatze_eta,
        p.hatze_k,
        p.hatze_q0,
        p.hatze_nu,
    );
    let f_isom = haeufle_f_isom(l_rel, p.dw_asc, p.dw_des, p.nu_asc, p.nu_des);
    let f_pee = haeufle_f_pee(l_ce, p.l_opt, p.f_max, p.l_pee0, p.nu_pee, p.f_pee, p.dw_des);
    let f_see = haeufle_f_see((l_mtu - l_ce).abs(), p.l_see0, p.du_seenll, p.du_seel, p.df_see0);
    (l_rel, q, f_isom, f_pee, f_see)
}

/// Haeufle2014 at one instant: the force balance ([`haeufle_mechanics`]),
/// which the derivative (its CE velocity) and the force (tendon and damper)
/// both read.
#[derive(Debug, Clone, Copy)]
pub struct HaeufleStage<T> {
    /// Hatze rate constant m [1/s].
    hatze_m: T,
    /// Excitation u \[1\].
    drive: T,
    /// CE length \[m\].
    l_ce: T,
    /// Hatze calcium γ \[1\].
    gamma: T,
    /// The force balance.
    m: HaeufleMech<T>,
}

impl<T: Real> Evaluation<T> for HaeufleStage<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let zero = T::zero();
        // hatze calcium dynamics
        let u = self.drive.clampr(zero, T::one());
        let gamma_dot = haeufle_hatze_rate(u, self.gamma, self.hatze_m);
        // ce velocity from the force balance
        padded([self.m.v_ce, gamma_dot])
    }

    /// Force at the ends: tendon and its damper.
    #[inline(always)]
    fn force(&self) -> T {
        self.m.f_see + self.m.f_sde
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let (m, l_ce) = (&self.m, self.l_ce);
        // force at the ends: tendon and its damper
        let force = m.f_see + m.f_sde;
        Outputs {
            force,
            channels: [force, m.q, l_ce, m.v_ce, m.f_ce, m.f_pee, m.f_see, m.f_sde],
            state: padded([l_ce, self.gamma]),
        }
    }
}

impl Model for Haeufle2014 {
    type Eval<'a, T: Real> = HaeufleStage<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let q = Params::from_slice(p);
        let l_see0 = q.l_see0;
        let zero = T::zero();
        if let Some(g) = given {
            // given (l_ce, gamma): the integrator state itself
            return padded([g[0], g[1]]);
        }
        // steady hatze state for the excitation at t = 0
        let gamma = inp.drive.clampr(zero, T::one());
        // static equilibrium by bisection on [0, L - l_see0]
        let hi = (inp.length - l_see0).max(zero);
        let residual = |l: T| haeufle_static_residual(p, l, gamma, inp.length);
        let l_ce = bisect(zero, hi, INIT_ITERS, |mid| !residual(mid).cmp_gt(zero));
        // its tangents by the implicit function theorem on the residual
        let l_ce = T::implicit(l_ce, residual);
        padded([l_ce, gamma])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> HaeufleStage<T> {
        let At { p, inp, x, .. } = at;
        // the force balance (its CE velocity) at the state
        let m = haeufle_mechanics(p, x[0], x[1], inp.length, inp.velocity);
        HaeufleStage {
            hatze_m: Params::from_slice(p).hatze_m,
            drive: inp.drive,
            l_ce: x[0],
            gamma: x[1],
            m,
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        let p = Params::from_slice(p);
        p.f_max
    }

    fn reference_length(p: &[f64]) -> f64 {
        let p = Params::from_slice(p);
        p.l_opt + p.l_see0
    }

    fn check(p: &[f64]) -> std::result::Result<(), (String, String)> {
        let p = Params::from_slice(p);
        if p.f_ecc <= 1.0 {
            return Err(("F_ecc".into(), format!("must exceed 1, got {}", p.f_ecc)));
        }
        if p.dw_des + 1.0 - p.l_pee0 <= 0.0 {
            return Err((
                "L_PEE0".into(),
                format!(
                    "must be below 1 + dW_des = {}, got {}",
                    1.0 + p.dw_des,
                    p.l_pee0
                ),
            ));
        }
        if p.hatze_k <= 1.0 {
            return Err((
                "hatze_k".into(),
                format!("must exceed 1, got {}", p.hatze_k),
            ));
        }
        Ok(())
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "active-force-length" => haeufle_f_isom(x, p.dw_asc, p.dw_des, p.nu_asc, p.nu_des),
            "force-velocity" => {
                // q = 1 at l_opt: A_rel = A_rel0, B_rel = B_rel0
                let (a, b) = if x > 0.0 {
                    haeufle_ecc_arel_brel(1.0, p.a_rel0, p.b_rel0, p.s_ecc, p.f_ecc)
                } else {
                    (p.a_rel0, p.b_rel0)
                };
                haeufle_f_ce(1.0, a, b, 1.0, 1.0, x)
            }
            "force-velocity-inverse" => fv_inverse(x, p.a_rel0, p.b_rel0, p.s_ecc, p.f_ecc),
            "passive-force-length" => {
                haeufle_f_pee(x, 1.0, 1.0, p.l_pee0, p.nu_pee, p.f_pee, p.dw_des)
            }
            "tendon-force-length" => {
                // the normalised law is scale-free: l_SEE0 = 1
                haeufle_f_see(x, 1.0, p.du_seenll, p.du_seel, p.df_see0) / p.f_max
            }
            "hatze-activation" => haeufle_hatze_q(
                x,
                1.0,
                p.hatze_c,
                p.hatze_eta,
                p.hatze_k,
                p.hatze_q0,
                p.hatze_nu,
            ),
            _ => return None,
        })
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}

/// The normalised hyperbola solved for the velocity (q = 1, l_opt):
/// `v/l_opt = B (f − 1)/(f + A)` with the branch's constants.
fn fv_inverse(f: f64, a0: f64, b0: f64, s_ecc: f64, f_ecc: f64) -> f64 {
    if f <= -a0 || f >= f_ecc {
        return f64::NAN;
    }
    let (a, b) = if f > 1.0 {
        haeufle_ecc_arel_brel(1.0, a0, b0, s_ecc, f_ecc)
    } else {
        (a0, b0)
    };
    b * (f - 1.0) / (f + a)
}
