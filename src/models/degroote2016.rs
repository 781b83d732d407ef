//! A1: DeGroote–Fregly 2016, as OpenSim implements it
//! (`OpenSim/Actuators/DeGrooteFregly2016Muscle.{h,cpp}`, opensim-core) and
//! docs/models/degroote2016.md. WGSL: generated from this file (`crate::trace`).
//!
//! Curves (normalised; `l̃ = l_M/l_opt`, `ṽ = v_M/(v_max l_opt)`):
//! - active FL: three Gaussian-like terms `b1 exp(−½ (x − b2)²/(b3 + b4 x)²)`,
//!   `x = (l̃ − 1)/fl_width + 1` (OpenSim's `active_force_width_scale`);
//! - FV: `f_V = d1 asinh(d2 ṽ + d3) + d4` (OpenSim writes the asinh as
//!   `log(t + sqrt(t² + 1))`; we use the odd form `sign(t) log(|t| + …)`,
//!   the same function without the cancellation at t ≪ 0), inverse
//!   `ṽ = (sinh((f_V − d4)/d1) − d3)/d2`;
//! - passive: `(exp(kPE (l̃ − 1)/e0_M) − o)/(exp(kPE) − o)`,
//!   `o = exp(kPE (0.2 − 1)/e0_M)`, written `o expm1(kPE (l̃ − 0.2)/e0_M)/(…)`;
//! - tendon: `f_T = c1 exp(kT (l̃_T − c2)) − c3`, `kT = ln((1 + c3)/c1)/e0_T`.
//!
//! Two tendons, chosen per muscle by the numeric flag `rigid_tendon`
//! (≥ 0.5 = rigid; a number so that it lives in the parameter table and WGSL
//! selects on it):
//! - **rigid** (OpenSim `ignore_tendon_compliance`): `l_T = l_slack`, the fiber
//!   follows `L` through the pennation geometry, `v_M = cos α · dL/dt`; the
//!   force is `F_max (a f_L f_V + f_P + β ṽ) cos α`. State: `a`.
//! - **compliant** (OpenSim's explicit mode): the integrator carries the
//!   normalised tendon force `f̃_T` (OpenSim's state). `l̃_T` comes from the
//!   inverse tendon curve, the fiber length from `L − l_T` at constant
//!   thickness, and the fiber velocity from the force equilibrium
//!   `f̃_T/cos α = a f_L f_V(ṽ) + f_P + β_eff ṽ` solved for `ṽ`: in closed
//!   form (the inverse FV) when β_eff = 0 (as OpenSim does), else by a
//!   bracketed Newton iteration on [−1, 1] with a fixed count
//!   ([`NEWTON_ITERS`]). (OpenSim's explicit mode leaves the damping out of
//!   this inversion; we include it so the equilibrium the tendon sees is the
//!   one the force reports: **choice**.) `β_eff` is `fiber_damping` β,
//!   raised at low activation so that the fiber–tendon relaxation is no
//!   faster than [`TAU_RELAX_MIN`] ([`degroote_damping`]: OpenSim's step
//!   control shrinks its step like `a` instead; **choice**, issue 10 item 4).
//!   Where the balance has no root in [−1, 1], ṽ is the bound and the step
//!   is counted in the results' `clamped_steps` ([`degroote_velocity_clamped`]).
//!   Then
//!   `df̃_T/dt = f_T'(l̃_T) (dL/dt − v_M/cos α)/l_slack`, with
//!   `f_T' = kT (f̃_T + c3)`. The force is `F_max f̃_T`.
//!
//! Public state: `(a, norm_tendon_force)`; for the rigid tendon the second
//! entry reports `F/F_max` (what OpenSim's `getNormalizedTendonForce` returns
//! there) and is ignored when given.
//!
//! Activation (OpenSim): `f = ½ tanh(b (u − a))`, `z = ½ + 3a/2`,
//! `da/dt = ((f + ½)/(τ_act z) + (½ − f) z/τ_deact)(u − a)`.
//! `b_act` defaults to **0.1**: OpenSim's default for `DeGrooteFregly2016Muscle`
//! (`tanhSteepness = 0.1` hard-coded before 4.5.1, then the property
//! `activation_dynamics_smoothing` whose default "is 0.1 to match the
//! originally published model"; OpenSim recommends 10 for speeds closer to
//! the time constants). An imported model without the property therefore
//! behaves as in OpenSim.
//!
//! Minimum activation: OpenSim's DeGroote muscle has none (it only requires
//! `default_activation > 0`). Its explicit tendon dynamics divides by
//! `a f_L`, which is singular at `a = 0`: with β = 0 the fiber velocity is
//! then undefined, and below a ≈ 1e-3 the relaxation is too fast for an
//! explicit substep (the velocity used to chatter between ±v_max). The
//! damping floor of the velocity solve ([`degroote_damping`]) makes `a → 0`
//! well posed: with `a_min = 0` (what the importer sets, as OpenSim) the
//! model follows OpenSim's trajectory to 1.7e-4 F_max at the default 4
//! substeps (test `degroote2016_zero_rest_matches_opensim_with_a_min_0`).
//! `a_min` (default 0.01 for hand-built populations, the
//! `minimum_activation` of OpenSim's Thelen and Millard muscles) floors the
//! excitation, `u ← clamp(u, a_min, 1)` (Thelen does the same with
//! `setMinControl(minimum_activation)`), so `a` rests at `a_min`.
//!
//! Bounds (each from OpenSim unless marked):
//! - `f̃_T` is read clamped to [0, 5] (`m_min/maxNormTendonForce`,
//!   `getMin/MaxNormalizedTendonForce`); so `l̃_T ∈ [1, 1 + ln 26/kT]`, well
//!   inside the [0.2, 1.8] range of docs/models/degroote2016.md §Choices and bounds (that range is OpenSim's
//!   `m_min/maxNormFiberLength`, a *fiber* bound).
//! - the normalised fiber length that the curves see is clamped to
//!   [0.2, 1.8] (`m_min/maxNormFiberLength`; OpenSim only reports them as
//!   bounds for solvers: **choice** to enforce them), and the fiber length is
//!   bounded below by `max(0.2 l_opt, h/sin α_max)` with `cos α_max = 0.1`
//!   (`maximum_pennation_angle = acos(0.1)` of OpenSim's
//!   `MuscleFixedWidthPennationModel`; DeGroote's own code has no clamp), so
//!   `cos α ≥ 0.1` and the pennation geometry never divides by zero.
//! - `ṽ` is clamped to [−1, 1], the FV domain OpenSim documents ("Domain:
//!   [−1, 1]", the inverse "returns the normalized fiber velocity (in
//!   [−1, 1])"; OpenSim only logs when it is exceeded: **choice** to clamp),
//!   for the rigid tendon too, so `f_V ∈ [0, f_V(1)]`.
//! - `a f_L` is floored at [`ACTIVE_EPS`] in the closed-form inversion.
//!
//! Initial state, unless given: `a` steady for `u(0)`, i.e.
//! `clamp(u(0), a_min, 1)`; `f̃_T` from OpenSim's
//! `computeInitialFiberEquilibrium`: bisection on [0, 5] for
//! `f̃_T = (a f_L f_V + f_P + β ṽ) cos α` with the tendon length rate zero
//! (`v_M = cos α dL/dt`; for an isometric start the static equilibrium at
//! v = 0), [`INIT_ITERS`] halvings.
//!
//! Parameters (OpenSim XML name): `F_max` (max_isometric_force),
//! `l_opt` (optimal_fiber_length), `l_slack` (tendon_slack_length),
//! `alpha_opt` (pennation_angle_at_optimal), `v_max` [l_opt/s]
//! (max_contraction_velocity), `tau_act`, `tau_deact`, `e0_T`
//! (tendon_strain_at_one_norm_force), `e0_M`
//! (passive_fiber_strain_at_one_norm_force), `fl_width`
//! (active_force_width_scale; OpenSim requires ≥ 1, we accept ≥ 0.5 so that
//! W1's ±20 % spread stays valid: **choice**), `fiber_damping`, `b_act`
//! (activation_dynamics_smoothing), `rigid_tendon` (ignore_tendon_compliance),
//! `a_min` (none in OpenSim, see above).
//!
//! Substeps: `default_substeps` = 4. The stiff mode is the compliant
//! tendon at rest: its rate is `f_T'/l_slack · v_max l_opt/(cos²α a f_L f_V')`,
//! ≈ 2–6·10³ /s at `a = a_min` (≈ 90 /s at full activation), so one RK4
//! step of 1 ms (λh ≈ 3–6 > 2.8) is unstable. Measured on W1 (300 muscles,
//! 1000 steps, cpu-f64) against 32 substeps, worst |Δ| of peak, final force
//! and impulse over F_max: 1 substep 3.5e-2, 2: 1.7e-2, 3: 8.3e-6,
//! 4: 6.0e-6, 8: 2.6e-6. 4 is the first count with a margin past the
//! stability edge (test `substeps_are_converged` keeps it below 1e-5).
//!
//! Parameter ranges that keep f32 finite (**choice**): `e0_M ≥ 0.1`
//! (`exp(kPE (l̃ − 1)/e0_M)` at l̃ = 1.8 stays below 1e14), `e0_T ≥ 0.005`.

use crate::model::*;
use crate::real::{Mask, Real};

crate::params! {
    F_MAX f_max = ("F_max", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force (max_isometric_force)");
    L_OPT l_opt = ("l_opt", "m", 0.1, 1.0e-4, 10.0, true, "optimal fiber length (optimal_fiber_length)");
    L_SLACK l_slack = ("l_slack", "m", 0.2, 1.0e-4, 10.0, true, "tendon slack length (tendon_slack_length)");
    ALPHA_OPT alpha_opt = ("alpha_opt", "rad", 0.1, 0.0, 1.5, false, "pennation angle at optimal fiber length (pennation_angle_at_optimal)");
    V_MAX v_max = ("v_max", "l_opt/s", 10.0, 0.0, 1000.0, true, "maximum contraction velocity in optimal lengths per second");
    TAU_ACT tau_act = ("tau_act", "s", 0.015, 1.0e-5, 10.0, true, "activation time constant");
    TAU_DEACT tau_deact = ("tau_deact", "s", 0.060, 1.0e-5, 10.0, true, "deactivation time constant");
    E0_T e0_t = ("e0_T", "1", 0.049, 5.0e-3, 1.0, true, "tendon strain at one normalised force (tendon_strain_at_one_norm_force)");
    E0_M e0_m = ("e0_M", "1", 0.6, 0.1, 10.0, true, "passive fiber strain at one normalised force");
    FL_WIDTH fl_width = ("fl_width", "1", 1.0, 0.5, 10.0, true, "active force-length width scale (OpenSim: >= 1; choice: >= 0.5)");
    FIBER_DAMPING fiber_damping = ("fiber_damping", "1", 0.0, 0.0, 100.0, false, "fiber damping: normalised force per normalised fiber velocity");
    B_ACT b_act = ("b_act", "1", 0.1, 1.0e-3, 1000.0, true, "activation smoothing b (OpenSim default 0.1; 10 recommended)");
    RIGID_TENDON rigid_tendon = ("rigid_tendon", "1", 0.0, 0.0, 2.0, false, "tendon flag: >= 0.5 rigid (state a), else compliant (state a, f_T)");
    A_MIN a_min = ("a_min", "1", 0.01, 0.0, 0.99, false, "minimum activation: floor of the excitation (choice; OpenSim has none)");
}
/// Active FL, first Gaussian-like term (OpenSim `b11`, modified so f_L(1) = 1).
pub const B11: f64 = 0.8150671134243542;
/// Active FL, first term centre.
pub const B21: f64 = 1.055033428970575;
/// Active FL, first term width offset.
pub const B31: f64 = 0.162384573599574;
/// Active FL, first term width slope.
pub const B41: f64 = 0.063303448465465;
/// Active FL, second term height.
pub const B12: f64 = 0.433004984392647;
/// Active FL, second term centre.
pub const B22: f64 = 0.716775413397760;
/// Active FL, second term width offset.
pub const B32: f64 = -0.029947116970696;
/// Active FL, second term width slope.
pub const B42: f64 = 0.200356847296188;
/// Active FL, third term height.
pub const B13: f64 = 0.1;
/// Active FL, third term centre.
pub const B23: f64 = 1.0;
/// Active FL, third term width offset (0.5 sqrt(0.5)).
pub const B33: f64 = 0.353553390593274;
/// Active FL, third term width slope.
pub const B43: f64 = 0.0;
/// FV constant d1 (OpenSim, solved so f_V(−1) = 0 and f_V(0) = 1).
pub const D1: f64 = -0.3211346127989808;
/// FV constant d2.
pub const D2: f64 = -8.149;
/// FV constant d3.
pub const D3: f64 = -0.374;
/// FV constant d4.
pub const D4: f64 = 0.8825327733249912;
/// Passive exponential shape factor kPE.
pub const KPE: f64 = 4.0;
/// Tendon curve c1.
pub const C1: f64 = 0.2;
/// Tendon curve c2.
pub const C2: f64 = 1.0;
/// Tendon curve c3.
pub const C3: f64 = 0.2;
/// Smallest normalised fiber length (OpenSim `m_minNormFiberLength`).
pub const L_NORM_MIN: f64 = 0.2;
/// Largest normalised fiber length (OpenSim `m_maxNormFiberLength`).
pub const L_NORM_MAX: f64 = 1.8;
/// Smallest normalised tendon force (OpenSim `m_minNormTendonForce`).
pub const FT_MIN: f64 = 0.0;
/// Largest normalised tendon force (OpenSim `m_maxNormTendonForce`).
pub const FT_MAX: f64 = 5.0;
/// Largest |ṽ| (the FV domain OpenSim documents).
pub const V_NORM_MAX: f64 = 1.0;
/// Smallest cos α (OpenSim `maximum_pennation_angle = acos(0.1)`).
pub const COS_ALPHA_MIN: f64 = 0.1;
/// Floor of `a f_L` in the closed-form FV inversion, and of the Newton slope.
pub const ACTIVE_EPS: f64 = 1.0e-9;
/// Bound of the tanh argument of the activation switch.
pub const TANH_ARG_MAX: f64 = 20.0;
/// Bisection halvings of the initial equilibrium on [0, 5].
pub const INIT_ITERS: u32 = 40;
/// Newton iterations of the damped fiber velocity.
pub const NEWTON_ITERS: u32 = 8;
/// Shortest fiber–tendon relaxation time the velocity solve allows \[s\]
/// ([`degroote_damping`]; one default substep, 1 ms/4).
pub const TAU_RELAX_MIN: f64 = 2.5e-4;
/// `d1 d2`, the numerator of the force-velocity slope, rounded once from
/// the f64 product (both twins read it).
pub const D1D2: f64 = D1 * D2;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        DG_B11 = B11,
        DG_B21 = B21,
        DG_B31 = B31,
        DG_B41 = B41,
        DG_B12 = B12,
        DG_B22 = B22,
        DG_B32 = B32,
        DG_B42 = B42,
        DG_B13 = B13,
        DG_B23 = B23,
        DG_B33 = B33,
        DG_B43 = B43,
        DG_D1 = D1,
        DG_D2 = D2,
        DG_D3 = D3,
        DG_D4 = D4,
        DG_KPE = KPE,
        DG_C1 = C1,
        DG_C2 = C2,
        DG_C3 = C3,
        DG_L_NORM_MIN = L_NORM_MIN,
        DG_L_NORM_MAX = L_NORM_MAX,
        DG_FT_MIN = FT_MIN,
        DG_FT_MAX = FT_MAX,
        DG_V_NORM_MAX = V_NORM_MAX,
        DG_ACTIVE_EPS = ACTIVE_EPS,
        DG_TANH_ARG_MAX = TANH_ARG_MAX,
        DG_INIT_ITERS = INIT_ITERS,
        DG_NEWTON_ITERS = NEWTON_ITERS,
        DG_TAU_RELAX_MIN = TAU_RELAX_MIN,
        DG_SIN_ALPHA_MAX = (1.0 - COS_ALPHA_MIN * COS_ALPHA_MIN).sqrt(),
        DG_FV_SLOPE0 = D1 * D2 / (1.0 + D3 * D3).sqrt(),
        DG_D1D2 = D1D2,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("a", "1", "activation", 0.0, 1.0),
    ("norm_tendon_force", "1", "normalised tendon force (compliant tendon; rigid: F/F_max, ignored when given)"),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "tendon force F_max f_T"),
    ("activation", "1", "activation a"),
    ("l_fiber", "m", "fiber length"),
    ("v_fiber", "m/s", "fiber velocity (lengthening > 0)"),
    ("force_active", "N", "active fiber force F_max a f_L f_V, along the fiber"),
    ("force_passive", "N", "passive fiber force F_max (f_P + beta_eff v), along the fiber (beta_eff: the damping floor)"),
    ("pennation", "rad", "pennation angle"),
    ("norm_tendon_force", "1", "normalised tendon force F/F_max"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "l_M/l_opt [1]", "f_L [1]"),
    ("force-velocity", "v_M/(v_max l_opt) [1], lengthening > 0", "f_V [1]"),
    ("force-velocity-inverse", "f_V [1]", "v_M/(v_max l_opt) [1]"),
    ("passive-force-length", "l_M/l_opt [1]", "f_P [1]"),
    ("tendon-force-length", "l_T/l_slack [1]", "f_T [1]"),
    ("tendon-force-length-inverse", "f_T [1]", "l_T/l_slack [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "degroote2016",
    title: "DeGroote-Fregly 2016 (OpenSim DeGrooteFregly2016Muscle)",
    source: "docs/models/degroote2016.md; opensim-core OpenSim/Actuators/DeGrooteFregly2016Muscle.{h,cpp}",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "l_opt",
    force_param: "F_max",
    default_substeps: 4,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct DeGroote2016;

/// One Gaussian-like term `b1 exp(−½ (x − b2)²/(b3 + b4 x)²)` of the active
/// FL (OpenSim `calcGaussianLikeCurve`); the squared width is floored so a
/// vanishing width gives 0, not 0/0.
#[inline(always)]
pub(crate) fn degroote_gauss<T: Real>(x: T, b1: T, b2: T, b3: T, b4: T) -> T {
    let d = x - b2;
    let s = b3 + b4 * x;
    // squared width floored: a vanishing width gives exp(-inf) = 0
    let s2 = (s * s).max(T::c(1.0e-20));
    b1 * (T::c(-0.5) * d * d / s2).exp()
}

/// Active force-length `f_L(l̃)`, the sum of three Gaussian-like terms at
/// `x = (l̃ − 1)/width + 1` (OpenSim `calcActiveForceLengthMultiplier`).
#[inline(always)]
pub fn degroote_fl<T: Real>(l_norm: T, width: T) -> T {
    let x = (l_norm - T::one()) / width + T::one();
    degroote_gauss(x, T::c(B11), T::c(B21), T::c(B31), T::c(B41))
        + degroote_gauss(x, T::c(B12), T::c(B22), T::c(B32), T::c(B42))
        + degroote_gauss(x, T::c(B13), T::c(B23), T::c(B33), T::c(B43))
}

/// Force-velocity `f_V(ṽ) = d1 asinh(d2 ṽ + d3) + d4`, ṽ lengthening > 0
/// (OpenSim `calcForceVelocityMultiplier`, asinh in its odd, cancellation-free
/// form).
#[inline(always)]
pub fn degroote_fv<T: Real>(v_norm: T) -> T {
    let t = T::c(D2) * v_norm + T::c(D3);
    let at = t.abs();
    // asinh(t) = sign(t) ln(|t| + sqrt(t^2 + 1))
    let ash = (at + (at * at + T::one()).sqrt()).ln();
    let sgn = T::select(-T::one(), T::one(), t.cmp_ge(T::zero()));
    T::c(D1) * sgn * ash + T::c(D4)
}

/// Slope `df_V/dṽ = d1 d2/sqrt((d2 ṽ + d3)² + 1)` (positive).
#[inline(always)]
pub fn degroote_fv_slope<T: Real>(v_norm: T) -> T {
    let t = T::c(D2) * v_norm + T::c(D3);
    T::c(D1D2) / (t * t + T::one()).sqrt()
}

/// Inverse force-velocity `ṽ = (sinh((f_V − d4)/d1) − d3)/d2`
/// (OpenSim `calcForceVelocityInverseCurve`).
#[inline(always)]
pub fn degroote_fv_inverse<T: Real>(fv: T) -> T {
    (((fv - T::c(D4)) / T::c(D1)).sinh() - T::c(D3)) / T::c(D2)
}

/// Passive force-length `f_P(l̃)` (OpenSim `calcPassiveForceMultiplier`),
/// zero at l̃ = 0.2 and one at `1 + e0_M`; the numerator
/// `exp(kPE(l̃−1)/e0) − exp(kPE(0.2−1)/e0)` is written as
/// `−exp(kPE(l̃−1)/e0) expm1(−kPE (l̃ − 0.2)/e0)`: exact near 0.2 in f32 and
/// no larger than the first exponential (`e0_M ≥ 0.1` keeps it finite).
#[inline(always)]
pub fn degroote_fpe<T: Real>(l_norm: T, e0_m: T) -> T {
    let kpe = T::c(KPE);
    let offset = (kpe * (T::c(L_NORM_MIN) - T::one()) / e0_m).exp();
    let e = (kpe * (l_norm - T::one()) / e0_m).exp();
    let num = -e * crate::real::expm1(-kpe * (l_norm - T::c(L_NORM_MIN)) / e0_m);
    num / (kpe.exp() - offset)
}

/// Tendon stiffness `kT = ln((1 + c3)/c1)/(1 + e0_T − c2)` \[1\].
#[inline(always)]
pub fn degroote_kt<T: Real>(e0_t: T) -> T {
    (T::c((1.0 + C3) / C1)).ln() / (T::one() + e0_t - T::c(C2))
}

/// Tendon force-length `f_T(l̃_T) = c1 exp(kT (l̃_T − c2)) − c3`
/// (OpenSim `calcTendonForceMultiplier`).
#[inline(always)]
pub fn degroote_ft<T: Real>(lt_norm: T, kt: T) -> T {
    T::c(C1) * (kt * (lt_norm - T::c(C2))).exp() - T::c(C3)
}

/// Tendon strain `l̃_T − 1` at normalised tendon force `f_T`: the inverse
/// tendon curve `ln((f_T + c3)/c1)/kT + c2 − 1` (OpenSim
/// `calcTendonForceLengthInverseCurve` minus one, kept as a strain for f32).
#[inline(always)]
pub fn degroote_ft_inverse<T: Real>(ft: T, kt: T) -> T {
    ((ft + T::c(C3)) / T::c(C1)).ln() / kt + T::c(C2 - 1.0)
}

/// Activation rate (OpenSim `computeStateVariableDerivatives`):
/// `f = ½ tanh(b(u − a))`, `z = ½ + 3a/2`,
/// `da/dt = ((f + ½)/(τ_act z) + (½ − f) z/τ_deact)(u − a)`.
#[inline(always)]
pub fn degroote_activation_rate<T: Real>(u: T, a: T, tau_act: T, tau_deact: T, b: T) -> T {
    let half = T::c(0.5);
    let z = half + T::c(1.5) * a.clampr(T::zero(), T::one());
    // tanh argument bounded: tanh(20) = 1 in f32 and f64, and no inf/inf
    let f = half
        * (b * (u - a))
            .clampr(-T::c(TANH_ARG_MAX), T::c(TANH_ARG_MAX))
            .tanh();
    ((f + half) / (tau_act * z) + (half - f) * z / tau_deact) * (u - a)
}

/// Normalised fiber velocity ṽ ∈ [−1, 1] that balances the fiber force
/// `y = f̃_T/cos α − f_P` with `a f_L f_V(ṽ) + β ṽ`: the inverse FV in closed
/// form (exact when β = 0), then for β > 0 a bracketed Newton iteration on
/// [−1, 1] (a bisection step where Newton leaves the closed bracket; closed,
/// so a converged iterate that lands on a bracket end stays), and the bound
/// where the root lies outside [−1, 1] ([`degroote_velocity_clamped`]).
/// Lanes: the Newton iteration runs when any lane has β > 0 and is taken
/// only in those lanes (`select`), as WGSL's `if (beta > 0.0)` per muscle.
#[inline(always)]
pub fn degroote_fiber_velocity<T: Real>(y: T, afl: T, beta: T) -> T {
    let vm = T::c(V_NORM_MAX);
    // undamped: closed-form inverse, the f_v target clamped to f_v([-1, 1])
    let fv_lo = degroote_fv(-vm);
    let fv_hi = degroote_fv(vm);
    let fv_target = (y / afl.max(T::c(ACTIVE_EPS))).clampr(fv_lo, fv_hi);
    let mut v = degroote_fv_inverse(fv_target).clampr(-vm, vm);
    let damped = beta.cmp_gt(T::zero());
    if damped.any() {
        // damped: bracketed newton on g(v) = a f_l f_v(v) + beta v - y
        // (a loop of NEWTON_ITERS steps, one WGSL loop when traced)
        let [mut w, _, _] = T::repeat(NEWTON_ITERS, [v, -vm, vm], |[w, lo, hi]| {
            let g = afl * degroote_fv(w) + beta * w - y;
            let dg = afl * degroote_fv_slope(w) + beta;
            let lo = T::select(lo, w, g.cmp_lt(T::zero()));
            let hi = T::select(hi, w, g.cmp_gt(T::zero()));
            let step = w - g / dg.max(T::c(ACTIVE_EPS));
            let w = T::select(
                T::c(0.5) * (lo + hi),
                step,
                step.cmp_ge(lo) & step.cmp_le(hi),
            );
            [w, lo, hi]
        });
        // root outside [-1, 1]: the bound
        let g_lo = afl * fv_lo - beta * vm - y;
        let g_hi = afl * fv_hi + beta * vm - y;
        w = T::select(w, -vm, g_lo.cmp_ge(T::zero()));
        w = T::select(w, vm, g_hi.cmp_le(T::zero()));
        v = T::select(v, w, damped);
    }
    v
}

/// True when the balance `a f_L f_V(ṽ) + β ṽ = y` of
/// [`degroote_fiber_velocity`] has no root in [−1, 1], so that the velocity
/// returned is the bound ±1 (the muscle's velocity solve is on its clamp).
#[inline(always)]
pub(crate) fn degroote_velocity_clamped<T: Real>(y: T, afl: T, beta: T) -> T::Mask {
    let vm = T::c(V_NORM_MAX);
    let g_lo = afl * degroote_fv(-vm) - beta * vm - y;
    let g_hi = afl * degroote_fv(vm) + beta * vm - y;
    g_lo.cmp_gt(T::zero()) | g_hi.cmp_lt(T::zero())
}

/// Damping the fiber-velocity solve uses: the fiber's own β, raised where
/// the fiber–tendon relaxation would be faster than [`TAU_RELAX_MIN`]
/// (**choice**, issue 10 item 4). Linearised at ṽ = 0, the compliant
/// tendon's force relaxes at the rate
/// `λ = f_T'(l̃_T) v_max l_opt/(l_slack cos²α (a f_L f_V'(0) + β))`,
/// which grows like 1/a: at a = 1e-4 it is ≈ 10⁶ /s and no explicit step of
/// 0.25 ms is stable (the velocity then flips between ±v_max every step).
/// The slope `a f_L f_V'(0) + β` is therefore floored at
/// `d_min = f_T' v_max l_opt τ_min/(l_slack cos²α)`, i.e.
/// `β_eff = max(β, d_min − a f_L f_V'(0))`, so λ ≤ 1/τ_min. Where the
/// muscle's own rate is slower (a ≳ 5e-3 at the defaults, every active
/// state) `β_eff = β` and nothing changes; where it applies the fiber is
/// within τ_min of its passive equilibrium, ṽ ≈ 0, and the extra damping
/// force `(β_eff − β) ṽ` stays below 1e-4 (OpenSim's own answer to the
/// same stiffness is RungeKuttaMerson's step shrinking like a).
#[inline(always)]
pub(crate) fn degroote_damping<T: Real>(
    beta: T,
    afl: T,
    ft_slope: T,
    v_scale: T,
    l_slack: T,
    cos_a: T,
) -> T {
    let d_min = ft_slope * v_scale * T::c(TAU_RELAX_MIN) / (l_slack * cos_a * cos_a);
    // (the WGSL reads this as DG_FV_SLOPE0, the same f64 expression: not a
    // Rust const, f64::sqrt is not const)
    let slope0 = T::c(D1 * D2 / (1.0 + D3 * D3).sqrt());
    beta.max(d_min - afl * slope0)
}

/// Everything one evaluation of the muscle produces (normalised forces).
#[derive(Debug, Clone, Copy)]
pub struct DeGrooteEval<T: Real> {
    /// Fiber length \[m\].
    pub l_m: T,
    /// cos of the pennation angle.
    pub cos_a: T,
    /// Pennation angle \[rad\].
    pub alpha: T,
    /// Fiber velocity [m/s].
    pub v_m: T,
    /// Active fiber force `a f_L f_V` \[1\].
    pub f_act: T,
    /// Passive fiber force `f_P + β ṽ` \[1\].
    pub f_pas: T,
    /// Normalised tendon force \[1\].
    pub f_t: T,
    /// Rate of the normalised tendon force [1/s] (compliant; 0 if rigid).
    pub f_t_dot: T,
    /// The velocity solve has no root in [−1, 1]: ṽ is the bound (a mask
    /// per lane).
    pub clamped: T::Mask,
}

/// Evaluates the muscle at MT length `len`, rate `len_dot`, activation `a`
/// and tendon-force state `ft_state`; `kin_v` takes the fiber velocity from
/// the kinematics with the tendon length fixed (`v_M = cos α dL/dt`, the
/// rigid tendon and the initial equilibrium) instead of the force balance.
#[inline(always)]
pub(crate) fn degroote_eval<T: Real>(
    p: &[T],
    len: T,
    len_dot: T,
    a: T,
    ft_state: T,
    kin_v: bool,
) -> DeGrooteEval<T> {
    let p = Params::from_slice(p);
    let zero = T::zero();
    let one = T::one();
    let rigid = p.rigid_tendon.cmp_ge(T::c(0.5));
    let kt = degroote_kt(p.e0_t);
    let v_scale = p.v_max * p.l_opt;
    // tendon: slack length if rigid, else from the clamped force state
    let ft_c = ft_state.clampr(T::c(FT_MIN), T::c(FT_MAX));
    let strain = T::select(degroote_ft_inverse(ft_c, kt), zero, rigid);
    // fiber at constant thickness h, cos(alpha) >= COS_ALPHA_MIN
    let h = p.l_opt * p.alpha_opt.sin();
    let sin_max = T::c((1.0 - COS_ALPHA_MIN * COS_ALPHA_MIN).sqrt());
    let l_m_min = (T::c(L_NORM_MIN) * p.l_opt).max(h / sin_max);
    let l_along = ((len - p.l_slack) - p.l_slack * strain).max(zero);
    let l_m = (l_along * l_along + h * h).sqrt().max(l_m_min);
    let s = h / l_m;
    let cos_a = (one - s * s).max(zero).sqrt();
    // curves at the clamped normalised length
    let l_norm = (l_m / p.l_opt).clampr(T::c(L_NORM_MIN), T::c(L_NORM_MAX));
    let afl = a * degroote_fl(l_norm, p.fl_width);
    let fp = degroote_fpe(l_norm, p.e0_m);
    // fiber velocity: kinematic (tendon length fixed) or from the force balance
    // (compliant: the damping floored for the relaxation time, f_t' = kt (f_t + c3))
    let kin = <T::Mask as Mask>::splat(kin_v) | rigid;
    let ft_slope = kt * (ft_c + T::c(C3));
    let beta_eff = T::select(
        degroote_damping(p.fiber_damping, afl, ft_slope, v_scale, p.l_slack, cos_a),
        p.fiber_damping,
        kin,
    );
    let v_kin = cos_a * len_dot / v_scale;
    let y = ft_c / cos_a - fp;
    // (skipped where every lane is kinematic: v_eq and clamped are unused there)
    let (v_eq, clamped) = if kin.all() {
        (zero, <T::Mask as Mask>::splat(false))
    } else {
        (
            degroote_fiber_velocity(y, afl, beta_eff),
            degroote_velocity_clamped(y, afl, beta_eff),
        )
    };
    let v_norm = T::select(v_eq, v_kin.clampr(-T::c(V_NORM_MAX), T::c(V_NORM_MAX)), kin);
    // fiber forces along the fiber
    let f_act = afl * degroote_fv(v_norm);
    let f_pas = fp + beta_eff * v_norm;
    let f_t = T::select(ft_c, (f_act + f_pas) * cos_a, rigid);
    // tendon force rate from the tendon stretch rate
    let v_m = T::select(v_norm * v_scale, cos_a * len_dot, kin);
    let v_t = len_dot - v_m / cos_a;
    let f_t_dot = T::select(ft_slope * v_t / p.l_slack, zero, rigid);
    DeGrooteEval {
        l_m,
        cos_a,
        alpha: s.asin(),
        v_m,
        f_act,
        f_pas,
        f_t,
        f_t_dot,
        clamped: clamped & !kin,
    }
}

/// DeGroote2016 at one instant: the fiber solve ([`degroote_eval`] at the
/// state's activation and tendon force), which the derivative, the force,
/// the outputs and the clamp flag all read.
#[derive(Debug, Clone, Copy)]
pub struct DeGrooteStage<T: Real> {
    p: Params<T>,
    inp: Inputs<T>,
    x: State<T>,
    /// The fiber solve.
    ev: DeGrooteEval<T>,
}

impl<T: Real> Evaluation<T> for DeGrooteStage<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let p = &self.p;
        let a = self.x[0];
        // activation dynamics, excitation floored at a_min
        let u = self.inp.drive.clampr(p.a_min, T::one());
        let a_dot = degroote_activation_rate(u, a, p.tau_act, p.tau_deact, p.b_act);
        // tendon force rate (zero for the rigid tendon)
        padded([a_dot, self.ev.f_t_dot])
    }

    /// The outputs (and so the force): the compliant tendon's force is its
    /// clamped state (the fiber solve's `f_t` there), the rigid tendon's the
    /// fiber force along it.
    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let (p, ev, x) = (&self.p, &self.ev, &self.x);
        let rigid = p.rigid_tendon.cmp_ge(T::c(0.5));
        let ft_pub = T::select(x[1], ev.f_t, rigid);
        let fiber = [ev.l_m, ev.v_m, ev.f_act, ev.f_pas, ev.alpha, ev.f_t];
        fiber_outputs(p.f_max, x[0], fiber, [x[0], ft_pub, T::zero(), T::zero()])
    }

    /// The compliant fiber velocity solve on its ±v_max bound.
    #[inline(always)]
    fn clamped(&self) -> T::Mask {
        self.ev.clamped
    }
}

impl Model for DeGroote2016 {
    type Eval<'a, T: Real> = DeGrooteStage<T>;
    const GPU_LOOPS_PER_DERIV: u64 = NEWTON_ITERS as u64 + 1;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let q = Params::from_slice(p);
        let zero = T::zero();
        let one = T::one();
        if let Some(g) = given {
            // given (a, f_t); the rigid tendon carries no force state
            let ft = unless_rigid(q.rigid_tendon, g[1].clampr(T::c(FT_MIN), T::c(FT_MAX)));
            return padded([g[0].clampr(zero, one), ft]);
        }
        // steady activation for the excitation at t = 0
        let a = inp.drive.clampr(q.a_min, one);
        // equilibrium f_t = fiber force along the tendon, tendon rate zero: bisection on [0, 5]
        let residual = |ft: T| {
            let ev = degroote_eval(p, inp.length, inp.velocity, a, ft, true);
            ft - (ev.f_act + ev.f_pas) * ev.cos_a
        };
        let [lo, hi] = T::repeat(INIT_ITERS, [T::c(FT_MIN), T::c(FT_MAX)], |[lo, hi]| {
            let mid = T::c(0.5) * (lo + hi);
            let r = residual(mid);
            [
                T::select(lo, mid, r.cmp_le(zero)),
                T::select(hi, mid, r.cmp_gt(zero)),
            ]
        });
        // its tangents by the implicit function theorem on the residual
        let ft = T::implicit(T::c(0.5) * (lo + hi), residual);
        padded([a, unless_rigid(q.rigid_tendon, ft)])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> DeGrooteStage<T> {
        let At { p, inp, x, .. } = at;
        // the fiber solve at the clamped activation and the force state
        let a = x[0].clampr(T::zero(), T::one());
        let ev = degroote_eval(p, inp.length, inp.velocity, a, x[1], false);
        DeGrooteStage {
            p: Params::from_slice(p),
            inp: *inp,
            x: *x,
            ev,
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        Params::from_slice(p).f_max
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        let kt = degroote_kt(p.e0_t);
        Some(match name {
            "active-force-length" => degroote_fl(x, p.fl_width),
            "force-velocity" => degroote_fv(x),
            "force-velocity-inverse" => degroote_fv_inverse(x),
            "passive-force-length" => degroote_fpe(x, p.e0_m),
            "tendon-force-length" => degroote_ft(x, kt),
            "tendon-force-length-inverse" => 1.0 + degroote_ft_inverse(x, kt),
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
