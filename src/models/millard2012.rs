//! A5: Millard et al. (2013) equilibrium muscle, as OpenSim 4.6 implements
//! it: `Millard2012EquilibriumMuscle` (opensim-core
//! `OpenSim/Actuators/Millard2012EquilibriumMuscle.cpp`), its curves
//! (`ActiveForceLengthCurve`, `ForceVelocityCurve`,
//! `ForceVelocityInverseCurve`, `FiberForceLengthCurve`,
//! `TendonForceLengthCurve`, built by `SmoothSegmentedFunctionFactory.cpp`
//! from `SegmentedQuinticBezierToolkit.cpp` corners),
//! `MuscleFixedWidthPennationModel.cpp` and
//! `MuscleFirstOrderActivationDynamicModel.cpp`. WGSL: generated from
//! this file (`crate::trace`).
//!
//! ## Curves
//!
//! Every curve is a chain of quintic Bézier "corners" through knots
//! `(x_k, y_k, dy/dx_k)`: the corner between two knots has the control
//! points `x0, x0m, x0m, x1m, x1m, x1` (and the same in y) with
//! `x0m = x0 + c (xC − x0)`, `x1m = x1 + c (xC − x1)`, `(xC, yC)` the
//! intersection of the two knots' tangents and `c = 0.1 + 0.8 curviness`
//! (`calcQuinticBezierCornerControlPoints`, `scaleCurviness`). Outside its
//! first and last knot a curve is continued linearly with the end slopes.
//! The knots are computed here from the curve parameters exactly as the
//! factory does ([`millard_afl_curve`], [`millard_fv_curve`],
//! [`millard_fpe_curve`], [`millard_tfl_curve`]); a curve is never stored as
//! control points (the GPU holds 32-odd numbers per muscle, not 60 control
//! points): each evaluation finds the segment, builds its corner in closed
//! form and inverts `x(u)` by a bracketed Newton iteration with a fixed
//! count ([`BEZIER_ITERS`]; OpenSim iterates to 2.2e-14 from a spline
//! guess: 8 iterations from the linear guess reach 1e-13 of OpenSim's
//! values on all four default curves). The inverse force-velocity curve is
//! the same corners with x and y exchanged (`createFiberForceVelocityInverseCurve`).
//!
//! **Built once, started warm** (issue 26). That slow path
//! ([`millard_curve_eval`], [`millard_damped_solve`]) serves the curves
//! `hillbatch curves` prints, the initial equilibrium and every fallback;
//! the time loop's evaluations ([`Model::eval`]) run [`millard_eval_warm`]:
//! - the curves' knots and the pennation geometry are built once per
//!   parameter row (a thread-local cache on the CPU, held while the row
//!   is the same: the CPU backends take one lane vector of muscles through
//!   all its steps), so a population whose muscles all have different
//!   curves is as fast as one that shares them; the GPU rebuilds them at
//!   each evaluation (the compiler hoists them out of the time loop; held
//!   copies measured slower) and holds only the warm segments, as private
//!   variables of the invocation that the driver sets anew before every
//!   step's outputs (`model_reset`: the values do not depend on where the
//!   GPU's time segments begin);
//! - each curve keeps the segment (its corner's control points) and the
//!   Bézier parameter `u` of its last evaluation ([`MillardWarm`]): a new
//!   abscissa in the same segment takes Newton steps from that `u`
//!   ([`millard_warm_eval`]: [`WARM_MIN`], then until every lane's step is
//!   within the tolerance, [`WARM_ITERS`] at most);
//! - the damped fiber velocity is solved by Newton in the force-velocity
//!   segment's own parameter `u` ([`millard_warm_damped`]): `x(u)` is the
//!   velocity and `y(u)` the force, so no step inverts the curve;
//! - a lane whose abscissa left its segment, whose root lies in another
//!   segment, or that did not converge takes the slow path (its vector on the
//!   CPU, its invocation on the GPU), which locates the segment anew. The
//!   values are the slow path's to its convergence (both solve the same
//!   equations; the warm ones to a step of [`WARM_TOL_F64`] in f64).
//!   llvmpipe runs an untaken branch masked on every lane and leaves a loop
//!   once all its lanes have, so the WGSL twin's slow paths leave their
//!   loops at a fixed point (the values of this file's fixed counts) and
//!   locate a segment by selects (docs/models/millard2012.md).
//!
//! Mode-dependent curve changes, as `extendFinalizeFromProperties` makes them:
//! - elastic tendon without damping (the "classic" model, `fiber_damping` <
//!   0.001): the active force-length minimum is raised to 0.1 and the
//!   force-velocity slopes at ±v_max to at least half the "near" slopes;
//!   requires `minimum_activation >= 0.01`;
//! - otherwise (damped, or rigid tendon): the active force-length minimum is
//!   0 and the force-velocity slopes at ±v_max are 0;
//! - the inverse force-velocity curve always has end slopes of half the near
//!   slopes.
//!
//! ## Dynamics
//!
//! - Activation (first-order): `ã = clamp(a, a_min, 1)`,
//!   `da/dt = (u − ã)/τ`, `τ = τ_act (0.5 + 1.5 ã)` if `u > ã` else
//!   `τ_deact/(0.5 + 1.5 ã)`. The state itself is not clamped (as in
//!   OpenSim: with `u = 0` it keeps falling below `a_min`); every use
//!   and the reported activation is `ã`. The excitation is clamped to [0, 1]
//!   (a no-op for valid drives; OpenSim does not clamp it).
//! - Fixed-width pennation: `h = l_opt sin α_opt`, `sin α = h/l_M`, α capped
//!   at `alpha_max`; the fiber length is clamped below at
//!   `l_min = max(afl_l_min l_opt, h/sin(alpha_max))` (OpenSim's
//!   `m_minimumFiberLength`; `0.01 l_opt` replaces the pennation term when
//!   `alpha_max` = 0); at `l_M <= l_min` while shortening the fiber velocity
//!   is 0 and `f_V = 1` (`isFiberStateClamped`).
//! - Elastic tendon, damped (`fiber_damping` β >= 0.001): the normalised
//!   fiber velocity ṽ solves `(ã f_L f_V(ṽ) + f_PE + β ṽ) cos α = f_T`
//!   (`calcDampedNormFiberVelocity`), by Newton from the inverse-curve
//!   guess, bracketed (the residual's slope is at least β cos α), with a
//!   fixed count ([`DAMPED_ITERS`]); undamped: `ṽ = f_V⁻¹((f_T/cos α −
//!   f_PE)/(ã f_L))`. The force is `F_max f_T(l_T/l_slack)`.
//! - Rigid tendon (`rigid_tendon` >= 0.5, OpenSim `ignore_tendon_compliance`):
//!   `l_T = l_slack`, `v_M = cos α dL/dt` (0 and `f_V = 1` while the clamped
//!   fiber leaves the tendon slack), the force
//!   `F_max max(ã f_L f_V + f_PE + β ṽ, 0) cos α`; a clamped fiber gives 0.
//! - Initial state unless given: `a = clamp(u(0), a_min, 1)` and OpenSim's
//!   static fiber equilibrium (`computeInitialFiberEquilibrium` →
//!   `estimateMuscleFiberState` with zero speed): `(ã f_L + f_PE) cos α =
//!   f_T` solved for `l_M` by bisection on `[l_min, l_M(l_T = l_slack)]`
//!   ([`INIT_ITERS`] halvings), `l_min` when the fiber force exceeds the
//!   tendon's even there (OpenSim's `Warning_FiberAtLowerBound`).
//!
//! The integrator carries `(a, d)` with `d = L − l_slack − l_M cos α`, the
//! tendon stretch \[m\] (zero for the rigid tendon), instead of OpenSim's
//! `l_M`: the same dynamics (`dd/dt = dL/dt − v_M/cos α`), written so that
//! f32 keeps the tendon strain without the cancellation of `L − l_M cos α`
//! (as thelen2003 does). Public state: `(a, l_fiber)`.
//!
//! ## Parameters
//!
//! OpenSim property names are given in each parameter's doc. **Choices**
//! forced by the engine (W1 spreads every parameter by ±20 %):
//! `fv_ecc_gain` is `max_eccentric_velocity_force_multiplier − 1`
//! (OpenSim requires `eccentric_slope_near_vmax < multiplier − 1`, which a
//! multiplicative spread of 1.4 breaks); `alpha_max` is accepted up to 2 and
//! acts as π/2 above it, and the curvinesses up to 1.25, acting as 1 above
//! 1 (0.9 × 1.2 > 1); `fpe_k_iso` = 0 and `tfl_k_iso` = 0 mean OpenSim's
//! fitted stiffness (`2/(e_iso − e_zero)`, `1.375/e_iso`), used when a file
//! leaves the optional curve properties empty. Every other constraint of the
//! factory functions is checked and reported with the parameter's name.
//!
//! `default_substeps` = 8 (**measured**, test `default_substeps_are_converged`):
//! the cheapest count whose cpu-f64 RK4 force stays within 1e-4 F_max of 64
//! substeps at every 1 ms record, on W1 (100 muscles, 600 steps) and on every
//! OpenSim protocol case. Worst |ΔF|/F_max at 1, 2, 4, 8, 16 substeps: W1
//! 2.4e-4, 1.3e-4, 5.1e-5, 3.2e-5, 5.5e-6; undamped sine 10 (unstable),
//! 10, 4.5e-3, 5.9e-5, 3.3e-6 (the undamped elastic model is the stiff one:
//! its fiber velocity is `f_V⁻¹(f_T/(a f_L))` with `a` near `a_min`); the
//! damped and rigid cases are below 1e-4 from 4 substeps. The remainder at
//! 4–8 substeps sits at the excitation pulse's edges.

use crate::model::*;
use crate::real::{Mask, Real};

crate::params! {
    F_MAX f_max = ("F_max", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force (max_isometric_force)");
    L_OPT l_opt = ("l_opt", "m", 0.1, 1.0e-4, 10.0, true, "optimal fiber length (optimal_fiber_length)");
    L_SLACK l_slack = ("l_slack", "m", 0.2, 1.0e-4, 10.0, true, "tendon slack length (tendon_slack_length)");
    ALPHA_OPT alpha_opt = ("alpha_opt", "rad", 0.0, 0.0, 1.5, false, "pennation angle at optimal fiber length (pennation_angle_at_optimal)");
    V_MAX v_max = ("v_max", "l_opt/s", 10.0, 0.0, 1000.0, true, "maximum contraction velocity (max_contraction_velocity)");
    TAU_ACT tau_act = ("tau_act", "s", 0.010, 1.0e-5, 10.0, true, "activation time constant (activation_time_constant)");
    TAU_DEACT tau_deact = ("tau_deact", "s", 0.040, 1.0e-5, 10.0, true, "deactivation time constant (deactivation_time_constant)");
    A_MIN a_min = ("a_min", "1", 0.01, 0.0, 0.99, false, "minimum activation (minimum_activation; >= 0.01 when undamped and elastic)");
    FIBER_DAMPING fiber_damping = ("fiber_damping", "1", 0.1, 0.0, 100.0, false, "fiber damping beta (fiber_damping; < 0.001: undamped model)");
    RIGID_TENDON rigid_tendon = ("rigid_tendon", "1", 0.0, 0.0, 2.0, false, "tendon flag: >= 0.5 rigid (ignore_tendon_compliance), else elastic");
    ALPHA_MAX alpha_max = ("alpha_max", "rad", 1.4706289056333368, 0.0, 2.0, false, "maximum pennation angle (maximum_pennation_angle; above pi/2 acts as pi/2)");
    AFL_L_MIN afl_l_min = ("afl_l_min", "1", 0.4441, 0.0, 10.0, false, "ActiveForceLengthCurve min_norm_active_fiber_length");
    AFL_L_TRANS afl_l_trans = ("afl_l_trans", "1", 0.73, 0.0, 10.0, false, "ActiveForceLengthCurve transition_norm_fiber_length");
    AFL_L_MAX afl_l_max = ("afl_l_max", "1", 1.8123, 0.0, 10.0, false, "ActiveForceLengthCurve max_norm_active_fiber_length");
    AFL_SLOPE afl_slope = ("afl_slope", "1", 0.8616, 0.0, 100.0, false, "ActiveForceLengthCurve shallow_ascending_slope");
    AFL_MIN afl_min = ("afl_min", "1", 0.1, 0.0, 1.0, false, "ActiveForceLengthCurve minimum_value (damped/rigid: 0; undamped: >= 0.1)");
    FV_CONC_SLOPE_VMAX fv_conc_slope_vmax = ("fv_conc_slope_vmax", "1", 0.0, 0.0, 1.0, false, "ForceVelocityCurve concentric_slope_at_vmax");
    FV_CONC_SLOPE_NEAR fv_conc_slope_near = ("fv_conc_slope_near", "1", 0.25, 0.0, 1.0, true, "ForceVelocityCurve concentric_slope_near_vmax");
    FV_ISO_SLOPE fv_iso_slope = ("fv_iso_slope", "1", 5.0, 0.0, 1000.0, true, "ForceVelocityCurve isometric_slope");
    FV_ECC_SLOPE_VMAX fv_ecc_slope_vmax = ("fv_ecc_slope_vmax", "1", 0.0, 0.0, 100.0, false, "ForceVelocityCurve eccentric_slope_at_vmax");
    FV_ECC_SLOPE_NEAR fv_ecc_slope_near = ("fv_ecc_slope_near", "1", 0.15, 0.0, 100.0, true, "ForceVelocityCurve eccentric_slope_near_vmax");
    FV_ECC_GAIN fv_ecc_gain = ("fv_ecc_gain", "1", 0.4, 0.0, 100.0, true, "ForceVelocityCurve max_eccentric_velocity_force_multiplier minus 1");
    FV_CONC_CURV fv_conc_curv = ("fv_conc_curv", "1", 0.6, 0.0, 1.25, false, "ForceVelocityCurve concentric_curviness");
    FV_ECC_CURV fv_ecc_curv = ("fv_ecc_curv", "1", 0.9, 0.0, 1.25, false, "ForceVelocityCurve eccentric_curviness");
    FPE_E_ZERO fpe_e_zero = ("fpe_e_zero", "1", 0.0, -0.9, 10.0, false, "FiberForceLengthCurve strain_at_zero_force");
    FPE_E_ISO fpe_e_iso = ("fpe_e_iso", "1", 0.7, -0.9, 10.0, false, "FiberForceLengthCurve strain_at_one_norm_force");
    FPE_K_LOW fpe_k_low = ("fpe_k_low", "1", 0.2, 0.0, 1000.0, true, "FiberForceLengthCurve stiffness_at_low_force");
    FPE_K_ISO fpe_k_iso = ("fpe_k_iso", "1", 0.0, 0.0, 1.0e4, false, "FiberForceLengthCurve stiffness_at_one_norm_force (0: fitted, 2/(e_iso - e_zero))");
    FPE_CURV fpe_curv = ("fpe_curv", "1", 0.75, 0.0, 1.25, false, "FiberForceLengthCurve curviness");
    TFL_E_ISO tfl_e_iso = ("tfl_e_iso", "1", 0.049, 1.0e-4, 10.0, true, "TendonForceLengthCurve strain_at_one_norm_force");
    TFL_K_ISO tfl_k_iso = ("tfl_k_iso", "1", 0.0, 0.0, 1.0e5, false, "TendonForceLengthCurve stiffness_at_one_norm_force (0: fitted, 1.375/e_iso)");
    TFL_F_TOE tfl_f_toe = ("tfl_f_toe", "1", 2.0 / 3.0, 0.0, 1.0, true, "TendonForceLengthCurve norm_force_at_toe_end");
    TFL_CURV tfl_curv = ("tfl_curv", "1", 0.5, 0.0, 1.25, false, "TendonForceLengthCurve curviness");
}
/// Damping below this is the undamped model (OpenSim `MIN_NONZERO_DAMPING_COEFFICIENT`).
pub const MIN_DAMPING: f64 = 0.001;
/// Smallest minimum activation of the undamped elastic model (OpenSim).
pub const A_MIN_CLASSIC: f64 = 0.01;
/// Smallest active FL minimum of the undamped elastic model (OpenSim).
pub const AFL_MIN_CLASSIC: f64 = 0.1;
/// `sqrt(eps)`: tangents closer than this are parallel (OpenSim's `rootEPS`).
pub const ROOT_EPS: f64 = 1.4901161193847656e-8;
/// SimTK's `SignificantReal` (eps^(7/8)) for f64.
pub const SIGNIFICANT_REAL: f64 = 1.7763568394002505e-15 * 10.0;
/// Floor of `max(a, .)`, `max(f_L, .)` and `max(cos α, .)` in the damped
/// solve's initial guess (OpenSim's 0.01).
pub const GUESS_FLOOR: f64 = 0.01;
/// Floor of cos α wherever it divides (**choice**: OpenSim errors at
/// `cos α <= SignificantReal`; `alpha_max` = π/2 would reach it).
pub const COS_MIN: f64 = 1.0e-3;
/// Newton iterations of the Bézier parameter `u(x)`.
pub const BEZIER_ITERS: u32 = 8;
/// Newton iterations of the damped fiber velocity.
pub const DAMPED_ITERS: u32 = 10;
/// Newton steps every warm solve takes before its convergence test (the
/// test is on the step just taken, whose square bounds the next error).
pub const WARM_MIN: u32 = 1;
/// Most Newton steps of a warm solve; a lane not converged by then takes
/// the slow path.
pub const WARM_ITERS: u32 = 6;
/// Convergence test of the warm solves in f64: a step in `u` of at most
/// this (the next error, quadratic, below 1e-16).
pub const WARM_TOL_F64: f64 = 1.0e-9;
/// Convergence test of the warm solves in f32: the next error near f32's
/// rounding; the rounding of a step itself reaches about 1e-6 in u at the
/// steepest corner (an ulp of x over x'(u) = 0.2), 10 times below.
pub const WARM_TOL_F32: f64 = 1.0e-5;
/// The warm solves also stop where the residual is at rounding: at most
/// this relative to the residual's terms, in f64 (one epsilon: 8 left the
/// damped equilibrium 2.7e-15 F_max off, above parity.rs's sum-of-parts
/// limit 2.4e-15; f64's step test stops it first anyway).
pub const WARM_RES_F64: f64 = f64::EPSILON;
/// The residual at rounding in f32 (a flat stretch of a curve makes f32's
/// steps there larger than the step test however long they go on); two
/// epsilons: eight left the damped equilibrium 1.8e-6 F_max off, above
/// parity.rs's sum-of-parts limit 1.5e-6.
pub const WARM_RES_F32: f64 = 2.0 * f32::EPSILON as f64;
/// How far past its segment's ends (in u) the damped solve's f32 Newton may
/// continue the corner's quintic: f32's rounding puts a resting fiber's
/// velocity on either side of the force-velocity knot at 0, and a hold
/// narrower than that noise sends every evaluation to the slow path. The
/// quintic and its neighbour agree to first order at the knot: 1e-3 in u
/// (2e-4 in velocity) is about 1e-6 of f_V off the neighbour (f64 holds
/// its step tolerance, 1e-9).
pub const WARM_HOLD_F32: f64 = 1.0e-3;
/// Bisection halvings of the initial fiber equilibrium.
pub const INIT_ITERS: u32 = 60;
/// Loop iterations of one curve location on the GPU: the Bézier inversion
/// (the segment search is selects there, no loop).
pub const LOOPS_PER_CURVE: u64 = BEZIER_ITERS as u64 + 1;
/// Loop iterations of one derivative on the GPU (for the driver's time
/// segments, which llvmpipe's loop limiter bounds), the worst case: the
/// five warm solves' steps (the three curves, the rigid or undamped
/// velocity, the damped one), the four curve locations of their slow
/// paths, and the damped slow path: the guess's location and its Newton
/// iterations, one location each.
pub const LOOPS_PER_DERIV: u64 = 5 * WARM_ITERS as u64 + 4 * LOOPS_PER_CURVE + LOOPS_PER_CURVE + (DAMPED_ITERS as u64 + 1) * (LOOPS_PER_CURVE + 1);
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        MIL_MIN_DAMPING = MIN_DAMPING,
        MIL_AFL_MIN_CLASSIC = AFL_MIN_CLASSIC,
        MIL_ROOT_EPS = ROOT_EPS,
        MIL_SIGNIFICANT_REAL = SIGNIFICANT_REAL,
        MIL_GUESS_FLOOR = GUESS_FLOOR,
        MIL_COS_MIN = COS_MIN,
        MIL_BEZIER_ITERS = BEZIER_ITERS,
        MIL_DAMPED_ITERS = DAMPED_ITERS,
        MIL_WARM_MIN = WARM_MIN,
        MIL_WARM_ITERS = WARM_ITERS,
        MIL_WARM_TOL = WARM_TOL_F32,
        MIL_WARM_RES = WARM_RES_F32,
        MIL_WARM_HOLD = WARM_HOLD_F32,
        MIL_INIT_ITERS = INIT_ITERS,
        MIL_HALF_PI = std::f64::consts::FRAC_PI_2,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("a", "1", "activation state (unclamped; used as clamp(a, a_min, 1))", 0.0, 1.0),
    ("l_fiber", "m", "fiber length (elastic tendon; rigid: from the kinematics, ignored when given)", 0.0, f64::INFINITY),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "tendon force (the actuator force)"),
    ("activation", "1", "activation clamp(a, a_min, 1)"),
    ("l_fiber", "m", "fiber length"),
    ("v_fiber", "m/s", "fiber velocity (lengthening > 0)"),
    ("force_active", "N", "active fiber force F_max a f_L f_V, along the fiber"),
    ("force_passive", "N", "passive fiber force F_max (f_PE + beta v), along the fiber"),
    ("pennation", "rad", "pennation angle"),
    ("norm_tendon_force", "1", "normalised tendon force F/F_max"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "l_M/l_opt [1]", "f_L [1]"),
    ("active-force-length-derivative", "l_M/l_opt [1]", "df_L/dx [1]"),
    ("force-velocity", "v_M/(v_max l_opt) [1], lengthening > 0", "f_V [1]"),
    ("force-velocity-derivative", "v_M/(v_max l_opt) [1]", "df_V/dx [1]"),
    ("force-velocity-inverse", "f_V [1]", "v_M/(v_max l_opt) [1]"),
    ("force-velocity-inverse-derivative", "f_V [1]", "dv/df_V [1]"),
    ("passive-force-length", "l_M/l_opt [1]", "f_PE [1]"),
    ("passive-force-length-derivative", "l_M/l_opt [1]", "df_PE/dx [1]"),
    ("tendon-force-length", "l_T/l_slack [1]", "f_T [1]"),
    ("tendon-force-length-derivative", "l_T/l_slack [1]", "df_T/dx [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "millard2012",
    title: "Millard 2012 equilibrium muscle (OpenSim Millard2012EquilibriumMuscle)",
    source: "opensim-core OpenSim/Actuators/Millard2012EquilibriumMuscle.cpp, OpenSim/Common/SmoothSegmentedFunctionFactory.cpp, SegmentedQuinticBezierToolkit.cpp",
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
pub struct Millard2012;

/// A smooth segmented curve as knots: up to six points `(x, y)` with slopes
/// `d`, the curviness `c` (already scaled) of each of the `n − 1` corners.
#[derive(Debug, Clone, Copy)]
pub struct MillardCurve<T> {
    /// Knot abscissae, increasing.
    pub x: [T; 6],
    /// Knot ordinates.
    pub y: [T; 6],
    /// Slopes dy/dx at the knots.
    pub d: [T; 6],
    /// Scaled curviness of each corner.
    pub c: [T; 5],
    /// Number of knots (2..=6).
    pub n: usize,
}

impl<T: Copy> MillardCurve<T> {
    /// The curve of the `N` knots `x`, `y`, `d` (2 ≤ N ≤ 6) and the corners'
    /// curviness `c`, the arrays padded with the last knot.
    #[inline(always)]
    pub fn knots<const N: usize>(x: [T; N], y: [T; N], d: [T; N], c: [T; 5]) -> Self {
        let pad = |v: [T; N]| std::array::from_fn(|k| v[k.min(N - 1)]);
        MillardCurve {
            x: pad(x),
            y: pad(y),
            d: pad(d),
            c,
            n: N,
        }
    }
}

/// The six control points of one quintic Bézier corner, in x and in y.
#[derive(Debug, Clone, Copy)]
pub struct MillardCorner<T> {
    /// x control points.
    pub px: [T; 6],
    /// y control points.
    pub py: [T; 6],
}

/// `0.1 + 0.8 curviness` (OpenSim `scaleCurviness`), curviness above 1
/// acting as 1 (**choice**, see the module docs).
#[inline(always)]
pub(crate) fn millard_scale_curviness<T: Real>(curviness: T) -> T {
    T::c(0.1) + T::c(0.8) * curviness.min(T::one())
}

/// Control points of the corner from `(x0, y0)` with slope `d0` to `(x1, y1)`
/// with slope `d1`, curviness `c` (`calcQuinticBezierCornerControlPoints`).
#[inline(always)]
pub(crate) fn millard_corner<T: Real>(x0: T, y0: T, d0: T, x1: T, y1: T, d1: T, c: T) -> MillardCorner<T> {
    // tangent intersection; parallel tangents meet at the midpoint
    let par = (d0 - d1).abs().cmp_le(T::c(ROOT_EPS));
    let den = T::select(d0 - d1, T::one(), par);
    let xc = T::select(
        (y1 - y0 - x1 * d1 + x0 * d0) / den,
        T::c(0.5) * (x1 + x0),
        par,
    );
    let yc = (xc - x1) * d1 + y1;
    let x0m = x0 + c * (xc - x0);
    let y0m = y0 + c * (yc - y0);
    let x1m = x1 + c * (xc - x1);
    let y1m = y1 + c * (yc - y1);
    MillardCorner {
        px: [x0, x0m, x0m, x1m, x1m, x1],
        py: [y0, y0m, y0m, y1m, y1m, y1],
    }
}

/// Quintic Bézier value at `u` in [0, 1] (Bernstein form).
#[inline(always)]
pub(crate) fn millard_bezier<T: Real>(u: T, p: &[T; 6]) -> T {
    let v = T::one() - u;
    let (u2, v2) = (u * u, v * v);
    let (u3, v3) = (u2 * u, v2 * v);
    p[0] * v2 * v3
        + T::c(5.0) * p[1] * u * v2 * v2
        + T::c(10.0) * p[2] * u2 * v3
        + T::c(10.0) * p[3] * u3 * v2
        + T::c(5.0) * p[4] * u2 * u2 * v
        + p[5] * u2 * u3
}

/// Quintic Bézier derivative d/du at `u`.
#[inline(always)]
pub(crate) fn millard_bezier_du<T: Real>(u: T, p: &[T; 6]) -> T {
    let v = T::one() - u;
    let (u2, v2) = (u * u, v * v);
    T::c(5.0)
        * ((p[1] - p[0]) * v2 * v2
            + T::c(4.0) * (p[2] - p[1]) * u * v2 * v
            + T::c(6.0) * (p[3] - p[2]) * u2 * v2
            + T::c(4.0) * (p[4] - p[3]) * u2 * u * v
            + (p[5] - p[4]) * u2 * u2)
}

/// The Bézier parameter `u` with `x(u) = x` (x(u) increasing): Newton from
/// the linear guess, bracketed in [0, 1] (a bisection step where Newton
/// leaves the bracket), [`BEZIER_ITERS`] iterations (OpenSim `calcU`).
#[inline(always)]
pub(crate) fn millard_bezier_u<T: Real>(x: T, px: &[T; 6]) -> T {
    let zero = T::zero();
    let one = T::one();
    let span = (px[5] - px[0]).max(T::c(1.0e-30));
    let u0 = ((x - px[0]) / span).clampr(zero, one);
    // a fixed point ends it: the iterations left would keep u, lo and hi
    let [u, _, _] = T::repeat_until(BEZIER_ITERS, 0, [u0, zero, one], |[u, lo, hi]| {
        let f = millard_bezier(u, px) - x;
        let lo = T::select(lo, u, f.cmp_lt(zero));
        let hi = T::select(hi, u, f.cmp_ge(zero));
        let df = millard_bezier_du(u, px);
        let step = u - f / T::select(df, one, df.cmp_le(zero));
        let ok = df.cmp_gt(zero) & step.cmp_ge(lo) & step.cmp_le(hi);
        let un = T::select(T::c(0.5) * (lo + hi), step, ok);
        ([un, lo, hi], un.cmp_eq(u))
    });
    // its tangents by the implicit function theorem on x(u) = x (not
    // through the iterations' comparisons)
    T::implicit(u, |u| millard_bezier(u, px) - x)
}

/// The Bernstein basis of a corner at `u`, whose control points repeat
/// (`p0, p1, p1, p3, p3, p5`): `[[b0, b1, b2, b3], [e0, e1, e2, 0]]` with
/// the value `Σ b_k q_k`, `q = (p0, p1, p3, p5)` ([`millard_corner_dot`]),
/// and the slope d/du `e0 (p1 − p0) + e1 (p3 − p1) + e2 (p5 − p3)`
/// ([`millard_corner_slope`], the differences first as in
/// [`millard_bezier_du`]: no cancellation). The same polynomials as
/// [`millard_bezier`] and [`millard_bezier_du`] on such points, in half
/// their products, and one basis serves the x and the y control points.
#[inline(always)]
pub(crate) fn millard_corner_basis<T: Real>(u: T) -> [[T; 4]; 2] {
    let v = T::one() - u;
    let (u2, v2) = (u * u, v * v);
    let (u4, v4) = (u2 * u2, v2 * v2);
    let five = T::c(5.0);
    let two = T::c(2.0);
    let uv = T::c(30.0) * u2 * v2;
    [
        [
            v4 * v,
            five * u * v2 * v * (v + two * u),
            five * u2 * u * v * (two * v + u),
            u4 * u,
        ],
        [five * v4, uv, five * u4, T::zero()],
    ]
}

/// `Σ b_k q_k` of the value row of [`millard_corner_basis`] and a corner's
/// control points `p` (`q = (p[0], p[1], p[3], p[5])`).
#[inline(always)]
pub(crate) fn millard_corner_dot<T: Real>(b: &[T; 4], p: &[T; 6]) -> T {
    b[0] * p[0] + b[1] * p[1] + b[2] * p[3] + b[3] * p[5]
}

/// The slope d/du of a corner from the slope row `e` of
/// [`millard_corner_basis`]: `e0 (p1 − p0) + e1 (p3 − p1) + e2 (p5 − p3)`.
#[inline(always)]
pub(crate) fn millard_corner_slope<T: Real>(e: &[T; 4], p: &[T; 6]) -> T {
    e[0] * (p[1] - p[0]) + e[1] * (p[3] - p[1]) + e[2] * (p[5] - p[3])
}

/// A curve's segment held between evaluations (issue 26): the corner's
/// control points in (abscissa, ordinate) order (x and y exchanged for the
/// inverse curve) and the Bézier parameter `u` of the last abscissa there.
/// Lanes: each lane holds its own segment.
#[derive(Debug, Clone, Copy)]
pub struct MillardWarm<T> {
    /// Abscissa control points.
    pub px: [T; 6],
    /// Ordinate control points.
    pub py: [T; 6],
    /// Bézier parameter of the last abscissa.
    pub u: T,
}

/// Numbers of one [`MillardWarm`] as words: `px`, `py`, `u`.
pub const WARM_WORDS: usize = 13;

impl<T: Real> MillardWarm<T> {
    /// The segment as words (`px`, `py`, `u`: what a branch carries and the
    /// GPU holds).
    #[inline(always)]
    pub fn words(&self) -> [T; WARM_WORDS] {
        std::array::from_fn(|i| match i {
            0..=5 => self.px[i],
            6..=11 => self.py[i - 6],
            _ => self.u,
        })
    }
    /// The segment of [`MillardWarm::words`].
    #[inline(always)]
    pub fn from_words(w: &[T]) -> Self {
        MillardWarm {
            px: std::array::from_fn(|i| w[i]),
            py: std::array::from_fn(|i| w[6 + i]),
            u: w[12],
        }
    }
    /// `b` in the lanes of `c`, else `self`, field by field.
    #[inline(always)]
    pub fn select(&self, b: &Self, c: T::Mask) -> Self {
        MillardWarm {
            px: std::array::from_fn(|i| T::select(self.px[i], b.px[i], c)),
            py: std::array::from_fn(|i| T::select(self.py[i], b.py[i], c)),
            u: T::select(self.u, b.u, c),
        }
    }
}

/// The curve `b` in the lanes of `c`, else `a`, knot by knot (both of the
/// same number of knots).
#[inline(always)]
pub(crate) fn millard_select_curve<T: Real>(a: &MillardCurve<T>, b: &MillardCurve<T>, c: T::Mask) -> MillardCurve<T> {
    assert_eq!(a.n, b.n, "curves of one knot count");
    MillardCurve {
        x: std::array::from_fn(|i| T::select(a.x[i], b.x[i], c)),
        y: std::array::from_fn(|i| T::select(a.y[i], b.y[i], c)),
        d: std::array::from_fn(|i| T::select(a.d[i], b.d[i], c)),
        c: std::array::from_fn(|i| T::select(a.c[i], b.c[i], c)),
        n: a.n,
    }
}

/// The segment of `k` holding `x` and its Bézier parameter (the slow path:
/// the segment's corner built from the knots, `u` by [`millard_bezier_u`]);
/// with `inverse` the curve with x and y exchanged. Outside the end knots
/// the end segment (its `u` clamped). Lanes: the segment's knots are picked
/// per lane by `select` (the last segment whose first knot is at or left of
/// `x`); `k.n` is the same in every lane, `inverse` per lane.
#[inline(never)]
pub(crate) fn millard_locate<T: Real>(k: &MillardCurve<T>, x: T, inverse: T::Mask) -> MillardWarm<T> {
    let n = k.n;
    let kx = |j: usize| T::select(k.x[j], k.y[j], inverse);
    // segment: the number of interior knots at or left of x (its knots
    // selected per lane)
    let (mut x0, mut y0, mut d0) = (k.x[0], k.y[0], k.d[0]);
    let (mut x1, mut y1, mut d1) = (k.x[1], k.y[1], k.d[1]);
    let mut ci = k.c[0];
    for j in 1..n - 1 {
        let right = x.cmp_ge(kx(j));
        x0 = T::select(x0, k.x[j], right);
        y0 = T::select(y0, k.y[j], right);
        d0 = T::select(d0, k.d[j], right);
        x1 = T::select(x1, k.x[j + 1], right);
        y1 = T::select(y1, k.y[j + 1], right);
        d1 = T::select(d1, k.d[j + 1], right);
        ci = T::select(ci, k.c[j], right);
    }
    let cn = millard_corner(x0, y0, d0, x1, y1, d1, ci);
    let px = std::array::from_fn(|i| T::select(cn.px[i], cn.py[i], inverse));
    let py = std::array::from_fn(|i| T::select(cn.py[i], cn.px[i], inverse));
    MillardWarm {
        px,
        py,
        u: millard_bezier_u(x, &px),
    }
}

/// Value and slope `[y, dy/dx]` at `x` of the curve `k` whose segment
/// holding `x` is `w` (`w.u` its Bézier parameter), linear outside the end
/// knots (`SmoothSegmentedFunction::calcValue`/`calcDerivative`).
#[inline(always)]
pub(crate) fn millard_segment_eval<T: Real>(
    k: &MillardCurve<T>,
    w: &MillardWarm<T>,
    x: T,
    inverse: T::Mask,
) -> [T; 2] {
    let n = k.n;
    let kx = |j: usize| T::select(k.x[j], k.y[j], inverse);
    let ky = |j: usize| T::select(k.y[j], k.x[j], inverse);
    let kd = |j: usize| T::select(k.d[j], T::one() / k.d[j], inverse);
    let b = millard_corner_basis(w.u);
    let y_in = millard_corner_dot(&b[0], &w.py);
    let dxdu = millard_corner_slope(&b[1], &w.px);
    let dy_in = millard_corner_slope(&b[1], &w.py) / T::select(dxdu, T::one(), dxdu.cmp_eq(T::zero()));
    // linear continuation outside the end knots
    let below = x.cmp_lt(kx(0));
    let above = x.cmp_gt(kx(n - 1));
    let y_lo = ky(0) + kd(0) * (x - kx(0));
    let y_hi = ky(n - 1) + kd(n - 1) * (x - kx(n - 1));
    let y = T::select(T::select(y_in, y_hi, above), y_lo, below);
    let dy = T::select(T::select(dy_in, kd(n - 1), above), kd(0), below);
    [y, dy]
}

/// Value and slope `[y, dy/dx]` of a curve at `x`; with `inverse` the curve
/// with x and y exchanged (the knots' y increasing), as
/// `SmoothSegmentedFunction::calcValue`/`calcDerivative`: linear outside
/// the end knots, else the corner of the segment holding `x`
/// ([`millard_locate`], then [`millard_segment_eval`]).
#[inline(always)]
pub(crate) fn millard_curve_eval<T: Real>(k: &MillardCurve<T>, x: T, inverse: T::Mask) -> [T; 2] {
    let w = millard_locate(k, x, inverse);
    millard_segment_eval(k, &w, x, inverse)
}

/// The convergence test of the warm solves: a Newton step of at most this
/// in `u` (f64: [`WARM_TOL_F64`], the next error below 1e-16 even at the
/// sharpest corner; f32: [`WARM_TOL_F32`], above f32's rounding of the
/// step).
#[inline(always)]
fn warm_tol<T: Real>() -> T {
    if std::mem::size_of::<T::Scalar>() >= 8 {
        T::c(WARM_TOL_F64)
    } else {
        T::c(WARM_TOL_F32)
    }
}

/// The residual at rounding, relative to its terms ([`WARM_RES_F64`],
/// [`WARM_RES_F32`]): a warm solve stops there too.
#[inline(always)]
fn warm_res<T: Real>() -> T {
    if std::mem::size_of::<T::Scalar>() >= 8 {
        T::c(WARM_RES_F64)
    } else {
        T::c(WARM_RES_F32)
    }
}

/// One Newton step of `x(u) = x` from `u` on the control points `px`:
/// `[u', |step|, |x(u) − x|]`, `u'` clamped to [0, 1] (the step unclamped).
#[inline(always)]
pub(crate) fn millard_polish<T: Real>(x: T, u: T, px: &[T; 6]) -> [T; 3] {
    let b = millard_corner_basis(u);
    let f = millard_corner_dot(&b[0], px) - x;
    let df = millard_corner_slope(&b[1], px);
    let step = f / T::select(df, T::one(), df.cmp_le(T::zero()));
    [(u - step).clampr(T::zero(), T::one()), step.abs(), f.abs()]
}

/// [`millard_curve_eval`] from the segment `w` of an earlier evaluation
/// (issue 26): while `x` lies in `w`'s span, Newton steps from `w.u`
/// ([`WARM_MIN`] of them, then until every lane's step is at most the
/// tolerance, at most [`WARM_ITERS`]); if a lane's `x` left the span, or a
/// lane did not converge, the segment is located anew ([`millard_locate`],
/// the slow path, for the whole vector). Lanes outside the end knots (the
/// linear continuation) and those in `skip` do not count. Returns the
/// segment for the next evaluation and `[y, dy/dx]`.
#[inline(always)]
pub(crate) fn millard_warm_eval<T: Real>(
    k: &MillardCurve<T>,
    w: &MillardWarm<T>,
    x: T,
    inverse: T::Mask,
    skip: T::Mask,
) -> (MillardWarm<T>, [T; 2]) {
    let n = k.n;
    let (zero, one) = (T::zero(), T::one());
    let kx = |j: usize| T::select(k.x[j], k.y[j], inverse);
    let free = skip | x.cmp_lt(kx(0)) | x.cmp_gt(kx(n - 1));
    let in_seg = x.cmp_ge(w.px[0]) & x.cmp_le(w.px[5]);
    // newton from w.u where every lane is in its segment (converged: 1)
    let [u, done] = T::when_all(
        in_seg | free,
        || {
            let tol = warm_tol::<T>();
            // x(u) at rounding: |x(u) - x| within the residual test of |x| (or 1)
            let at_rounding = warm_res::<T>() * x.abs().max(one);
            T::repeat_until(WARM_ITERS, WARM_MIN, [w.u, zero], |[u, _]| {
                let s = millard_polish(x, u, &w.px);
                let ok = s[1].cmp_le(tol) | s[2].cmp_le(at_rounding) | free;
                ([s[0], T::select(zero, one, ok)], ok)
            })
        },
        [w.u, zero],
    );
    // a lane out of its segment, or not converged: located anew
    let v = MillardWarm { u, ..*w };
    let v = MillardWarm::from_words(&T::when_any(
        !done.cmp_gt(zero),
        || millard_locate(k, x, inverse).words(),
        v.words(),
    ));
    (v, millard_segment_eval(k, &v, x, inverse))
}

/// Active force-length knots (`createFiberActiveForceLengthCurve` with
/// x2 = 1 and curviness 1), minimum value `ylow`.
#[inline(always)]
pub(crate) fn millard_afl_curve<T: Real>(x0: T, x1: T, x3: T, dydx: T, ylow: T) -> MillardCurve<T> {
    let one = T::one();
    let zero = T::zero();
    let half = T::c(0.5);
    let c = millard_scale_curviness(one);
    let x2 = one;
    let x_delta = T::c(0.05) * x2;
    let xs = x2 - x_delta;
    let y0 = zero;
    let y1 = one - dydx * (xs - x1);
    let dydx01 = T::c(1.25) * (y1 - y0) / (x1 - x0);
    let x01 = x0 + half * (x1 - x0);
    let y01 = y0 + half * (y1 - y0);
    let x1s = x1 + half * (xs - x1);
    let y1s = y1 + half * (one - y1);
    let y2 = one;
    let y3 = zero;
    let x23 = (x2 + x_delta) + half * (x3 - (x2 + x_delta));
    let y23 = y2 + half * (y3 - y2);
    let dydx23 = (y3 - y2) / ((x3 - x_delta) - (x2 + x_delta));
    MillardCurve::knots(
        [x0, x01, x1s, x2, x23, x3],
        [ylow, y01, y1s, y2, y23, ylow],
        [zero, dydx01, dydx, zero, dydx23, zero],
        [c; 5],
    )
}

/// Force-velocity knots (`createFiberForceVelocityCurve`; the same knots
/// serve the inverse curve): `fmax_e` the eccentric force multiplier.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn millard_fv_curve<T: Real>(
    fmax_e: T,
    dydx_c: T,
    dydx_near_c: T,
    dydx_iso: T,
    dydx_e: T,
    dydx_near_e: T,
    conc_curv: T,
    ecc_curv: T,
) -> MillardCurve<T> {
    let half = T::c(0.5);
    let cc = millard_scale_curviness(conc_curv);
    let ce = millard_scale_curviness(ecc_curv);
    let (xc, yc) = (-T::one(), T::zero());
    let x_near_c = T::c(-0.9);
    let y_near_c = yc + half * dydx_near_c * (x_near_c - xc) + half * dydx_c * (x_near_c - xc);
    let (xe, ye) = (T::one(), fmax_e);
    let x_near_e = T::c(0.9);
    let y_near_e = ye + half * dydx_near_e * (x_near_e - xe) + half * dydx_e * (x_near_e - xe);
    let z = T::zero();
    MillardCurve::knots(
        [xc, x_near_c, z, x_near_e, xe],
        [yc, y_near_c, T::one(), y_near_e, ye],
        [dydx_c, dydx_near_c, dydx_iso, dydx_near_e, dydx_e],
        [cc, cc, ce, ce, ce],
    )
}

/// Passive fiber force-length knots (`createFiberForceLengthCurve`).
#[inline(always)]
pub(crate) fn millard_fpe_curve<T: Real>(
    e_zero: T,
    e_iso: T,
    k_low: T,
    k_iso: T,
    curv: T,
) -> MillardCurve<T> {
    let one = T::one();
    let c = millard_scale_curviness(curv);
    let x_zero = one + e_zero;
    let x_iso = one + e_iso;
    let delta_x = (T::c(0.1) * (one / k_iso)).min(T::c(0.1) * (x_iso - x_zero));
    let x_low = x_zero + delta_x;
    let x_foot = x_zero + T::c(0.5) * (x_low - x_zero);
    let y_low = k_low * (x_low - x_foot);
    MillardCurve::knots(
        [x_zero, x_low, x_iso],
        [T::zero(), y_low, one],
        [T::zero(), k_low, k_iso],
        [c; 5],
    )
}

/// Tendon force-length knots in `l_T/l_slack` (`createTendonForceLengthCurve`).
#[inline(always)]
pub(crate) fn millard_tfl_curve<T: Real>(e_iso: T, k_iso: T, f_toe: T, curv: T) -> MillardCurve<T> {
    let one = T::one();
    let zero = T::zero();
    let c = millard_scale_curviness(curv);
    let x_iso = one + e_iso;
    let x_toe = (f_toe - one) / k_iso + x_iso;
    let x_foot = one + (x_toe - one) / T::c(10.0);
    let y_toe_mid = f_toe * T::c(0.5);
    let x_toe_mid = (y_toe_mid - one) / k_iso + x_iso;
    let dydx_toe_mid = y_toe_mid / (x_toe_mid - x_foot);
    let x_toe_ctrl = x_foot + T::c(0.5) * (x_toe_mid - x_foot);
    let y_toe_ctrl = dydx_toe_mid * (x_toe_ctrl - x_foot);
    MillardCurve::knots(
        [one, x_toe_ctrl, x_toe],
        [zero, y_toe_ctrl, f_toe],
        [zero, dydx_toe_mid, k_iso],
        [c; 5],
    )
}

/// The muscle's curves as its mode makes them.
#[derive(Debug, Clone, Copy)]
pub struct MillardCurves<T> {
    /// Active force-length.
    pub afl: MillardCurve<T>,
    /// Force-velocity.
    pub fv: MillardCurve<T>,
    /// The knots of the inverse force-velocity curve (evaluate with `inverse`).
    pub fvi: MillardCurve<T>,
    /// Passive fiber force-length.
    pub fpe: MillardCurve<T>,
    /// Tendon force-length.
    pub tfl: MillardCurve<T>,
}

/// True for the undamped elastic ("classic") model.
#[inline(always)]
pub(crate) fn millard_is_classic<T: Real>(p: &[T]) -> T::Mask {
    let p = Params::from_slice(p);
    p.rigid_tendon.cmp_lt(T::c(0.5)) & p.fiber_damping.cmp_lt(T::c(MIN_DAMPING))
}

/// The curves of a muscle with the mode changes of
/// `extendFinalizeFromProperties` (module docs) and the fitted stiffnesses.
#[inline(always)]
pub(crate) fn millard_curves<T: Real>(p: &[T]) -> MillardCurves<T> {
    let q = Params::from_slice(p);
    let zero = T::zero();
    let half = T::c(0.5);
    let classic = millard_is_classic(p);
    let ylow = T::select(zero, q.afl_min.max(T::c(AFL_MIN_CLASSIC)), classic);
    let afl = millard_afl_curve(
        q.afl_l_min,
        q.afl_l_trans,
        q.afl_l_max,
        q.afl_slope,
        ylow,
    );
    let (near_c, near_e) = (q.fv_conc_slope_near, q.fv_ecc_slope_near);
    let at_c = T::select(zero, q.fv_conc_slope_vmax.max(half * near_c), classic);
    let at_e = T::select(zero, q.fv_ecc_slope_vmax.max(half * near_e), classic);
    let fmax_e = T::one() + q.fv_ecc_gain;
    let (iso, cc, ce) = (q.fv_iso_slope, q.fv_conc_curv, q.fv_ecc_curv);
    let fv = millard_fv_curve(fmax_e, at_c, near_c, iso, at_e, near_e, cc, ce);
    let fvi = millard_fv_curve(
        fmax_e,
        half * near_c,
        near_c,
        iso,
        half * near_e,
        near_e,
        cc,
        ce,
    );
    let (e0, e1) = (q.fpe_e_zero, q.fpe_e_iso);
    let fpe_k = T::select(
        q.fpe_k_iso,
        T::c(2.0) / (e1 - e0),
        q.fpe_k_iso.cmp_le(zero),
    );
    let fpe = millard_fpe_curve(e0, e1, q.fpe_k_low, fpe_k, q.fpe_curv);
    let et = q.tfl_e_iso;
    let tfl_k = T::select(q.tfl_k_iso, T::c(1.375) / et, q.tfl_k_iso.cmp_le(zero));
    let tfl = millard_tfl_curve(et, tfl_k, q.tfl_f_toe, q.tfl_curv);
    MillardCurves {
        afl,
        fv,
        fvi,
        fpe,
        tfl,
    }
}

/// Activation rate of the first-order model (OpenSim
/// `MuscleFirstOrderActivationDynamicModel::calcDerivative`).
#[inline(always)]
pub(crate) fn millard_activation_rate<T: Real>(u: T, a: T, a_min: T, tau_act: T, tau_deact: T) -> T {
    let ac = a.clampr(a_min, T::one());
    let k = T::c(0.5) + T::c(1.5) * ac;
    let tau = T::select(tau_deact / k, tau_act * k, u.cmp_gt(ac));
    (u - ac) / tau
}

/// Pennation geometry: `[h, sin α_max, cos α_max, l_min, l_pen]`: the
/// parallelogram height, the cap, the fiber's lower bound
/// (`m_minimumFiberLength`) and the pennation model's own minimum
/// (`MuscleFixedWidthPennationModel::m_minimumFiberLength`).
#[inline(always)]
pub(crate) fn millard_geometry<T: Real>(p: &[T]) -> [T; 5] {
    let p = Params::from_slice(p);
    let l_opt = p.l_opt;
    let amax = p.alpha_max.min(T::c(std::f64::consts::FRAC_PI_2));
    let h = l_opt * p.alpha_opt.sin();
    let sin_max = amax.sin();
    let l_pen = T::select(
        T::c(0.01) * l_opt,
        h / sin_max.max(T::c(1.0e-30)),
        amax.cmp_gt(T::c(SIGNIFICANT_REAL)),
    );
    let l_min = (p.afl_l_min * l_opt)
        .max(l_pen)
        .max(T::c(SIGNIFICANT_REAL));
    [h, sin_max, amax.cos(), l_min, l_pen]
}

/// `[sin α, cos α, α]` at fiber length `l_m` (`calcPennationAngle`; `l_pen`
/// from [`millard_geometry`]).
#[inline(always)]
pub(crate) fn millard_pennation<T: Real>(p: &[T], l_m: T, h: T, sin_max: T, l_pen: T) -> [T; 3] {
    let p = Params::from_slice(p);
    let amax = p.alpha_max.min(T::c(std::f64::consts::FRAC_PI_2));
    let s = h / l_m;
    let capped = s.cmp_ge(sin_max) | l_m.cmp_le(l_pen);
    let penn = p.alpha_opt.cmp_gt(T::c(f64::EPSILON));
    // sin of the angle, and cos as sqrt(1 - sin^2) (= cos(asin): no
    // transcendental in the force path, llvmpipe's f32 ones are coarse)
    let sin_a = T::select(T::zero(), T::select(s.min(T::one()), sin_max, capped), penn);
    let cos_a = (T::one() - sin_a * sin_a).max(T::zero()).sqrt();
    // (the angle only for the outputs: its asin skipped when no lane is pennated)
    let alpha = if penn.any() {
        T::select(
            T::zero(),
            T::select(s.min(T::one()).asin(), amax, capped),
            penn,
        )
    } else {
        T::zero()
    };
    [sin_a, cos_a, alpha]
}

/// The damped fiber velocity `[ṽ, f_V(ṽ)]` solving
/// `(a f_L f_V(ṽ) + f_PE + β ṽ) cos α = f_T` (`calcDampedNormFiberVelocity`),
/// and the force-velocity segment of its root: Newton on ṽ from the
/// inverse-curve guess, each iterate's curve located and evaluated once
/// (the bracket from the guess's), a fixed point ending the iterations
/// (those left would keep `ṽ`, the bracket and the curve's value). The slow
/// path of [`millard_warm_damped`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn millard_damped_solve<T: Real>(
    a: T,
    fal: T,
    fpe: T,
    fse: T,
    beta: T,
    cos_a: T,
    cv: &MillardCurves<T>,
) -> (MillardWarm<T>, [T; 2]) {
    let g = T::c(GUESS_FLOOR);
    let one = T::one();
    let zero = T::zero();
    let (fwd, inv) = (T::Mask::splat(false), T::Mask::splat(true));
    // guess: the undamped solution with floored a, f_L, cos(alpha), clamped to [-1, 1]
    let fv_guess = (fse / cos_a.max(g) - fpe) / (a.max(g) * fal.max(g));
    let v0 = millard_curve_eval(&cv.fvi, fv_guess, inv)[0].clampr(-one, one);
    // the force-velocity curve at v0, its segment, and the bracket: the
    // residual rises at least at beta cos(alpha)
    let c = cos_a.max(T::c(COS_MIN));
    let w0 = millard_locate(&cv.fv, v0, fwd);
    let f0 = millard_segment_eval(&cv.fv, &w0, v0, fwd);
    let r0 = (a * fal * f0[0] + fpe + beta * v0) * c - fse;
    let w = r0 / (beta * c);
    let lo0 = T::select(v0, v0 - w, r0.cmp_gt(zero));
    let hi0 = T::select(v0 - w, v0, r0.cmp_gt(zero));
    // carried: v, lo, hi, f_V(v) and its slope, v's segment
    let carried = |head: [T; 5], w: &MillardWarm<T>| {
        let mut c = [zero; 5 + WARM_WORDS];
        c[..5].copy_from_slice(&head);
        c[5..].copy_from_slice(&w.words());
        c
    };
    let init = carried([v0, lo0, hi0, f0[0], f0[1]], &w0);
    let out = T::repeat_until(DAMPED_ITERS, 0, init, |s| {
        let (v, lo, hi, fv, dfv) = (s[0], s[1], s[2], s[3], s[4]);
        let r = (a * fal * fv + fpe + beta * v) * c - fse;
        let dr = (a * fal * dfv + beta) * c;
        let lo = T::select(lo, v, r.cmp_lt(zero));
        let hi = T::select(hi, v, r.cmp_ge(zero));
        let step = v - r / dr;
        let vn = T::select(
            T::c(0.5) * (lo + hi),
            step,
            step.cmp_ge(lo) & step.cmp_le(hi),
        );
        let wn = millard_locate(&cv.fv, vn, fwd);
        let fvn = millard_segment_eval(&cv.fv, &wn, vn, fwd);
        (carried([vn, lo, hi, fvn[0], fvn[1]], &wn), vn.cmp_eq(v))
    });
    (MillardWarm::from_words(&out[5..]), [out[0], out[3]])
}

/// [`millard_damped_solve`] from the force-velocity segment `w` of an
/// earlier evaluation (issue 26): Newton in the segment's Bézier parameter
/// `u` on `r(u) = (a f_L y(u) + f_PE + β x(u)) cos α − f_T`, no curve
/// inversion in the loop (`x(u)`, `y(u)` the segment's velocity and force;
/// `r` rises in `u`, at least at `β cos α x'(u)`). [`WARM_MIN`] steps, then
/// until every lane's step is at most the tolerance (at most
/// [`WARM_ITERS`]). A lane whose root left the segment (its `u` held at 0
/// or 1, the step not shrinking) or that did not converge sends the vector
/// to [`millard_damped_solve`], which locates its segment anew. Lanes in
/// `skip` do not count. Returns the segment and `[ṽ, f_V(ṽ)]`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn millard_warm_damped<T: Real>(
    a: T,
    fal: T,
    fpe: T,
    fse: T,
    beta: T,
    cos_a: T,
    cv: &MillardCurves<T>,
    w: &MillardWarm<T>,
    skip: T::Mask,
) -> (MillardWarm<T>, [T; 2]) {
    let (zero, one) = (T::zero(), T::one());
    let c = cos_a.max(T::c(COS_MIN));
    let af = a * fal;
    let tol = warm_tol::<T>();
    let res = warm_res::<T>();
    let hold = if std::mem::size_of::<T::Scalar>() >= 8 {
        tol
    } else {
        T::c(WARM_HOLD_F32)
    };
    let [u, done] = T::repeat_until(WARM_ITERS, WARM_MIN, [w.u, zero], |[u, _]| {
        let b = millard_corner_basis(u);
        let (xu, yu) = (millard_corner_dot(&b[0], &w.px), millard_corner_dot(&b[0], &w.py));
        let dxu = millard_corner_slope(&b[1], &w.px);
        let dyu = millard_corner_slope(&b[1], &w.py);
        let r = (af * yu + fpe + beta * xu) * c - fse;
        let dr = (af * dyu + beta * dxu) * c;
        let step = r / T::select(dr, one, dr.cmp_le(zero));
        // held within the tolerance of the segment: a root that close past
        // the end knot converges here (the quintic continued by at most the
        // tolerance in u, off the neighbour corner by its square), one
        // further past does not and takes the slow path
        let un = u - step;
        // converged: a residual at rounding (the step from it also kept), or
        // a small step that the hold did not cut
        let terms = (af * yu).abs() + fpe.abs() + (beta * xu).abs() + fse.abs();
        let flat = r.abs().cmp_le(res * terms);
        let u2 = T::select(un.clampr(-hold, one + hold), u, flat);
        let ok = flat | (step.abs().cmp_le(tol) & un.cmp_eq(u2)) | skip;
        ([u2, T::select(zero, one, ok)], ok)
    });
    // converged: the segment's velocity and force at u; else the slow path
    let v = MillardWarm { u, ..*w };
    let b = millard_corner_basis(u);
    let mut warm = [zero; WARM_WORDS + 2];
    warm[..WARM_WORDS].copy_from_slice(&v.words());
    warm[WARM_WORDS] = millard_corner_dot(&b[0], &v.px);
    warm[WARM_WORDS + 1] = millard_corner_dot(&b[0], &v.py);
    let out = T::when_any(
        !done.cmp_gt(zero),
        || {
            let (w, dv) = millard_damped_solve(a, fal, fpe, fse, beta, cos_a, cv);
            let mut o = [zero; WARM_WORDS + 2];
            o[..WARM_WORDS].copy_from_slice(&w.words());
            o[WARM_WORDS..].copy_from_slice(&dv);
            o
        },
        warm,
    );
    (
        MillardWarm::from_words(&out[..WARM_WORDS]),
        [out[WARM_WORDS], out[WARM_WORDS + 1]],
    )
}

/// The segments an evaluation leaves for the next one: active
/// force-length, passive force-length, tendon force-length, force-velocity
/// (damped solve), force-velocity (rigid tendon), inverse force-velocity
/// (undamped).
pub const MILLARD_WARM_SLOTS: usize = 6;

/// The warm segments of a muscle before its first evaluation: each curve's
/// segment at a typical abscissa (`l_M/l_opt` = 1, `l_T/l_slack` = 1, ṽ = 0,
/// f_V = 1); any other start gives the same values (the warm solves
/// relocate what does not fit).
#[inline(never)]
pub(crate) fn millard_warm_start<T: Real>(cv: &MillardCurves<T>) -> [MillardWarm<T>; MILLARD_WARM_SLOTS] {
    let (zero, one) = (T::zero(), T::one());
    let (fwd, inv) = (T::Mask::splat(false), T::Mask::splat(true));
    [
        millard_locate(&cv.afl, one, fwd),
        millard_locate(&cv.fpe, one, fwd),
        millard_locate(&cv.tfl, one, fwd),
        millard_locate(&cv.fv, zero, fwd),
        millard_locate(&cv.fv, zero, fwd),
        millard_locate(&cv.fvi, one, inv),
    ]
}

/// Everything one evaluation of the muscle produces (normalised forces).
#[derive(Debug, Clone, Copy)]
pub struct MillardEval<T> {
    /// Fiber length \[m\].
    pub l_m: T,
    /// Pennation angle \[rad\].
    pub alpha: T,
    /// cos α.
    pub cos_a: T,
    /// Fiber velocity [m/s].
    pub v_m: T,
    /// Active fiber force `a f_L f_V` \[1\].
    pub f_act: T,
    /// Passive fiber force `f_PE + β ṽ` \[1\].
    pub f_pas: T,
    /// Normalised tendon force (the actuator force over F_max) \[1\].
    pub f_t: T,
    /// Tendon stretch rate `dd/dt` [m/s] (0 for the rigid tendon).
    pub d_dot: T,
}

/// Evaluates the muscle at MT length `len`, rate `len_dot`, activation
/// state `a` and tendon stretch state `d` (`calcMuscleLengthInfo`,
/// `calcFiberVelocityInfo`, `calcMuscleDynamicsInfo`), with its curves `cv`
/// and geometry `geo` built beforehand and its curve inversions and damped
/// solve started from the segments `warm` of its previous evaluation, which it updates (issue 26:
/// the same values, converged from a nearer start).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn millard_eval_warm<T: Real>(
    p: &[T],
    cv: &MillardCurves<T>,
    geo: &[T; 5],
    warm: &mut [MillardWarm<T>; MILLARD_WARM_SLOTS],
    len: T,
    len_dot: T,
    a: T,
    d: T,
) -> MillardEval<T> {
    let q = Params::from_slice(p);
    let (l_opt, l_slack, v_max) = (q.l_opt, q.l_slack, q.v_max);
    let zero = T::zero();
    let one = T::one();
    let none = T::Mask::splat(false);
    let rigid = q.rigid_tendon.cmp_ge(T::c(0.5));
    let damped = q.fiber_damping.cmp_ge(T::c(MIN_DAMPING));
    let beta = T::select(zero, q.fiber_damping, damped);
    let ac = a.clampr(q.a_min, one);
    let (h, sin_max, cos_max, l_min, l_pen) = (geo[0], geo[1], geo[2], geo[3], geo[4]);
    // fiber length along the tendon: from the stretch state, or the slack tendon if rigid
    let stretch = T::select(d, zero, rigid);
    let l_at = len - l_slack - stretch;
    // below the pennation model's along-tendon minimum the fiber takes its minimum (calcFiberLength)
    let short = l_at.cmp_lt(l_pen * cos_max);
    let l_raw = T::select((h * h + l_at * l_at).sqrt(), l_pen, short);
    let l_m = l_raw.max(l_min);
    // on the bound the tendon takes the rest of the length (and is slack if rigid)
    let at_min = l_raw.cmp_lt(l_min) | short;
    let pen = millard_pennation(p, l_m, h, sin_max, l_pen);
    let (cos_a, alpha) = (pen[1], pen[2]);
    let cos_d = cos_a.max(T::c(COS_MIN));
    let strain = T::select(stretch, len - l_m * cos_a - l_slack, at_min) / l_slack;
    let l_norm = l_m / l_opt;
    let (w, fal) = millard_warm_eval(&cv.afl, &warm[0], l_norm, none, none);
    warm[0] = w;
    let (w, fpe) = millard_warm_eval(&cv.fpe, &warm[1], l_norm, none, none);
    warm[1] = w;
    let (w, fse) = millard_warm_eval(&cv.tfl, &warm[2], one + strain, none, none);
    warm[2] = w;
    let (fal, fpe, fse) = (fal[0], fpe[0], fse[0]);
    let v_scale = v_max * l_opt;
    // fiber velocity: damped equilibrium, or one curve evaluation for the
    // kinematic (rigid: f_V at the kinematic velocity) and the closed form
    // (undamped: the inverse curve at the force balance's f_V). Each branch
    // runs where a lane takes it (on the GPU only the invocation's own)
    let elastic_damped = !rigid & damped;
    let mut d_init = [zero; 2 + WARM_WORDS];
    d_init[0] = one;
    d_init[2..].copy_from_slice(&warm[3].words());
    let d_out = T::when_any(
        elastic_damped,
        || {
            let (w, dv) =
                millard_warm_damped(ac, fal, fpe, fse, beta, cos_a, cv, &warm[3], !elastic_damped);
            let mut o = [zero; 2 + WARM_WORDS];
            o[..2].copy_from_slice(&dv);
            o[2..].copy_from_slice(&w.words());
            o
        },
        d_init,
    );
    warm[3] = MillardWarm::from_words(&d_out[2..]);
    let mut s_init = [zero; 2 + 2 * WARM_WORDS];
    s_init[0] = one;
    s_init[2..2 + WARM_WORDS].copy_from_slice(&warm[4].words());
    s_init[2 + WARM_WORDS..].copy_from_slice(&warm[5].words());
    let s_out = T::when_any(
        !elastic_damped,
        || {
            let v_rigid = T::select(cos_a * len_dot / v_scale, zero, at_min);
            let fv_classic = (fse / cos_d - fpe) / (ac * fal).max(T::c(1.0e-30));
            let k = millard_select_curve(&cv.fvi, &cv.fv, rigid);
            let ws = warm[5].select(&warm[4], rigid);
            let (w, f) = millard_warm_eval(
                &k,
                &ws,
                T::select(fv_classic, v_rigid, rigid),
                !rigid,
                (rigid & at_min) | elastic_damped,
            );
            let mut o = [zero; 2 + 2 * WARM_WORDS];
            o[0] = T::select(f[0], v_rigid, rigid);
            o[1] = T::select(fv_classic, T::select(f[0], one, at_min), rigid);
            o[2..2 + WARM_WORDS].copy_from_slice(&warm[4].select(&w, rigid).words());
            o[2 + WARM_WORDS..].copy_from_slice(&warm[5].select(&w, !rigid).words());
            o
        },
        s_init,
    );
    warm[4] = MillardWarm::from_words(&s_out[2..2 + WARM_WORDS]);
    warm[5] = MillardWarm::from_words(&s_out[2 + WARM_WORDS..]);
    let mut v_norm = T::select(s_out[0], d_out[0], elastic_damped);
    let mut fv = T::select(s_out[1], d_out[1], elastic_damped);
    // fiber on its lower bound and shortening: clamped (isFiberStateClamped)
    let clamped = (l_m.cmp_le(l_min) & v_norm.cmp_le(zero)) | l_m.cmp_lt(l_min);
    v_norm = T::select(v_norm, zero, clamped);
    fv = T::select(fv, one, clamped);
    let f_act = T::select(ac * fal * fv, zero, clamped);
    let f_pas = T::select(fpe + beta * v_norm, zero, clamped);
    // rigid: a fiber force below zero is cut to zero
    let f_fiber = T::select(f_act + f_pas, (f_act + f_pas).max(zero), rigid);
    let f_t = T::select(fse, f_fiber * cos_a, rigid);
    let v_m = v_norm * v_scale;
    let d_dot = T::select(len_dot - v_m / cos_d, zero, rigid);
    MillardEval {
        l_m,
        alpha,
        cos_a,
        v_m,
        f_act,
        f_pas,
        f_t,
        d_dot,
    }
}

/// Tendon stretch `d = L − l_slack − l_M cos α` of fiber length `l_m`.
#[inline(always)]
pub(crate) fn millard_stretch_of<T: Real>(p: &[T], len: T, l_m: T) -> T {
    let q = Params::from_slice(p);
    let geo = millard_geometry(p);
    let l = l_m.max(geo[3]);
    let pen = millard_pennation(p, l, geo[0], geo[1], geo[4]);
    len - q.l_slack - l * pen[1]
}

/// OpenSim's static fiber equilibrium at activation `ac` (clamped): the
/// fiber length where `(ac f_L + f_PE) cos α = f_T`, by bisection.
#[inline(always)]
pub(crate) fn millard_equilibrium<T: Real>(p: &[T], len: T, ac: T) -> T {
    let q = Params::from_slice(p);
    let cv = millard_curves(p);
    let geo = millard_geometry(p);
    let (h, sin_max, l_min, l_pen) = (geo[0], geo[1], geo[3], geo[4]);
    let l_at = (len - q.l_slack).max(T::zero());
    let residual = |l_m: T| {
        let pen = millard_pennation(p, l_m, h, sin_max, l_pen);
        let l_norm = l_m / q.l_opt;
        let fwd = T::Mask::splat(false);
        let fal = millard_curve_eval(&cv.afl, l_norm, fwd)[0];
        let fpe = millard_curve_eval(&cv.fpe, l_norm, fwd)[0];
        let lt_norm = (len - l_m * pen[1]) / q.l_slack;
        let fse = millard_curve_eval(&cv.tfl, lt_norm, fwd)[0];
        (ac * fal + fpe) * pen[1] - fse
    };
    let lo = l_min;
    let hi = (h * h + l_at * l_at).sqrt().max(l_min);
    let [lo, hi] = T::repeat(INIT_ITERS, [lo, hi], |[lo, hi]| {
        let mid = T::c(0.5) * (lo + hi);
        let r = residual(mid);
        [
            T::select(lo, mid, r.cmp_lt(T::zero())),
            T::select(hi, mid, r.cmp_ge(T::zero())),
        ]
    });
    // its tangents by the implicit function theorem on the residual
    T::implicit(T::c(0.5) * (lo + hi), residual)
}

/// What [`Model::eval`] builds once per muscle (issue 26, lever 1): the
/// curves and geometry of the parameter row `key`, and the warm segments
/// its evaluations hand on.
struct Built<T: Real> {
    key: Vec<T>,
    cv: MillardCurves<T>,
    geo: [T; 5],
    warm: [MillardWarm<T>; MILLARD_WARM_SLOTS],
}

thread_local! {
    /// This thread's [`Built`], one per lane type (the CPU backends run a
    /// block of muscles, one lane vector at a time, through all its steps on
    /// one thread, so a row is built once before its time loop; a row that
    /// differs from the held one is built anew).
    static BUILT: std::cell::RefCell<Vec<Box<dyn std::any::Any>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Calls `f` with the [`Built`] of the parameter row `p`: the held one if
/// its row equals `p` in every lane, else built now.
#[inline(always)]
fn with_built<T: Real, R>(p: &[T], f: impl FnOnce(&mut Built<T>) -> R) -> R {
    if T::TRACED {
        // on a trace: the curves and geometry built here (the GPU's compiler
        // hoists them out of the time loop), the segments held by the
        // invocation (`model_held`, from `held_reset`) where the trace holds
        // any, else started as the first evaluation starts
        let cv = millard_curves(p);
        let warm = match T::held(MILLARD_WARM_SLOTS * WARM_WORDS) {
            Some(h) => std::array::from_fn(|j| MillardWarm::from_words(&h[j * WARM_WORDS..])),
            None => millard_warm_start(&cv),
        };
        let mut b = Built {
            key: Vec::new(),
            cv,
            geo: millard_geometry(p),
            warm,
        };
        let r = f(&mut b);
        let words: Vec<T> = b.warm.iter().flat_map(|w| w.words()).collect();
        T::held_store(&words);
        return r;
    }
    BUILT.with(|cell| {
        let mut held = cell.borrow_mut();
        let pos = held.iter().position(|b| b.is::<Built<T>>());
        let slot = match pos {
            Some(k) => k,
            None => {
                held.push(Box::new(build::<T>(p)));
                held.len() - 1
            }
        };
        let b = held[slot]
            .downcast_mut::<Built<T>>()
            .expect("slot of this type");
        let same = b.key.len() == p.len()
            && b.key.iter().zip(p).all(|(k, v)| k.cmp_eq(*v).all());
        if !same {
            *b = build(p);
        }
        f(b)
    })
}

/// The [`Built`] of the parameter row `p`.
#[inline(never)]
fn build<T: Real>(p: &[T]) -> Built<T> {
    let cv = millard_curves(p);
    Built {
        key: p.to_vec(),
        cv,
        geo: millard_geometry(p),
        warm: millard_warm_start(&cv),
    }
}

/// Millard2012 at one instant: the fiber equilibrium ([`millard_eval_warm`]),
/// which the derivative, the force and the outputs read.
pub struct MillardStage<T: Real> {
    /// `[F_max, a_min, tau_act, tau_deact]` (what the derivative and the
    /// outputs read of the parameters; not the whole row, which the
    /// out-of-line evaluation would copy into every stage).
    p: [T; 4],
    /// Excitation u \[1\].
    drive: T,
    x: State<T>,
    ev: MillardEval<T>,
}

impl<T: Real> Evaluation<T> for MillardStage<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let ([_, a_min, tau_act, tau_deact], x) = (self.p, &self.x);
        let zero = T::zero();
        let u = self.drive.clampr(zero, T::one());
        let a_dot = millard_activation_rate(u, x[0], a_min, tau_act, tau_deact);
        padded([a_dot, self.ev.d_dot])
    }

    /// The outputs (and so the force, the tendon's), at the activation
    /// clamped to `[a_min, 1]`.
    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let ([f_max, a_min, ..], x, ev) = (self.p, &self.x, &self.ev);
        let ac = x[0].clampr(a_min, T::one());
        let fiber = [ev.l_m, ev.v_m, ev.f_act, ev.f_pas, ev.alpha, ev.f_t];
        fiber_outputs(f_max, ac, fiber, [x[0], ev.l_m, T::zero(), T::zero()])
    }
}

impl Model for Millard2012 {
    type Eval<'a, T: Real> = MillardStage<T>;
    const GPU_LOOPS_PER_DERIV: u64 = LOOPS_PER_DERIV;
    // the six locations of millard_warm_start
    const GPU_LOOPS_COLD: u64 = MILLARD_WARM_SLOTS as u64 * LOOPS_PER_CURVE;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let q = Params::from_slice(p);
        // activations in [a_min, 1]
        let clamp_a = |a: T| a.clampr(q.a_min, T::one());
        if let Some(g) = given {
            // given (a, l_fiber), both clamped as OpenSim's setters do
            let d = unless_rigid(q.rigid_tendon, millard_stretch_of(p, inp.length, g[1]));
            return padded([clamp_a(g[0]), d]);
        }
        // activation steady for u(0), then the static fiber equilibrium
        let a = clamp_a(inp.drive);
        let l_m = millard_equilibrium(p, inp.length, a);
        let d = unless_rigid(q.rigid_tendon, millard_stretch_of(p, inp.length, l_m));
        padded([a, d])
    }
    fn eval<'a, T: Real>(at: At<'a, T>) -> MillardStage<T> {
        let At { p, inp, x, .. } = at;
        let ev = with_built(p, |b| {
            millard_eval_warm(
                p,
                &b.cv,
                &b.geo,
                &mut b.warm,
                inp.length,
                inp.velocity,
                x[0],
                x[1],
            )
        });
        let q = Params::from_slice(p);
        MillardStage {
            p: [q.f_max, q.a_min, q.tau_act, q.tau_deact],
            drive: inp.drive,
            x: *x,
            ev,
        }
    }

    fn held_reset<T: Real>(p: &[T]) -> Vec<T> {
        let cv = millard_curves(p);
        millard_warm_start(&cv).iter().flat_map(|w| w.words()).collect()
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        let p = Params::from_slice(p);
        p.f_max
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let cv = millard_curves(p);
        Some(match name {
            "active-force-length" => millard_curve_eval(&cv.afl, x, false)[0],
            "active-force-length-derivative" => millard_curve_eval(&cv.afl, x, false)[1],
            "force-velocity" => millard_curve_eval(&cv.fv, x, false)[0],
            "force-velocity-derivative" => millard_curve_eval(&cv.fv, x, false)[1],
            "force-velocity-inverse" => millard_curve_eval(&cv.fvi, x, true)[0],
            "force-velocity-inverse-derivative" => millard_curve_eval(&cv.fvi, x, true)[1],
            "passive-force-length" => millard_curve_eval(&cv.fpe, x, false)[0],
            "passive-force-length-derivative" => millard_curve_eval(&cv.fpe, x, false)[1],
            "tendon-force-length" => millard_curve_eval(&cv.tfl, x, false)[0],
            "tendon-force-length-derivative" => millard_curve_eval(&cv.tfl, x, false)[1],
            _ => return None,
        })
    }

    fn reference_length(p: &[f64]) -> f64 {
        opensim_reference_length(p[L_SLACK], p[L_OPT], p[ALPHA_OPT])
    }

    fn check(p: &[f64]) -> std::result::Result<(), (String, String)> {
        check_params(p)
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}

fn err(field: &str, msg: String) -> std::result::Result<(), (String, String)> {
    Err((field.to_string(), msg))
}

/// Every corner of a curve is C-shaped (the tangent intersection lies
/// between its knots: `calcQuinticBezierCornerControlPoints`' check).
fn check_corners(
    k: &MillardCurve<f64>,
    field: &str,
    curve: &str,
) -> std::result::Result<(), (String, String)> {
    for i in 0..k.n - 1 {
        let (x0, y0, d0, x1, y1, d1) = (k.x[i], k.y[i], k.d[i], k.x[i + 1], k.y[i + 1], k.d[i + 1]);
        let xc = if (d0 - d1).abs() > ROOT_EPS {
            (y1 - y0 - x1 * d1 + x0 * d0) / (d0 - d1)
        } else {
            0.5 * (x1 + x0)
        };
        let yc = (xc - x1) * d1 + y1;
        let a = (xc - x0).powi(2) + (yc - y0).powi(2);
        let b = (xc - x1).powi(2) + (yc - y1).powi(2);
        let c = (x1 - x0).powi(2) + (y1 - y0).powi(2);
        if !(c > a && c > b) || x1 <= x0 {
            return err(
                field,
                format!("the {curve} parameters give a corner {i} that is not C-shaped (OpenSim rejects them)"),
            );
        }
    }
    Ok(())
}

/// OpenSim's checks of the curve parameters (the factory functions'
/// `SimTK_ERRCHK`s and the muscle's), each naming its parameter.
pub(crate) fn check_params(p: &[f64]) -> std::result::Result<(), (String, String)> {
    let q = Params::from_slice(p);
    let re = ROOT_EPS;
    let (x0, x1, x3) = (q.afl_l_min, q.afl_l_trans, q.afl_l_max);
    if !(x1 > x0 + re) {
        return err(
            "afl_l_trans",
            format!("must exceed afl_l_min = {x0}, got {x1}"),
        );
    }
    if !(1.0 > x1 + re) {
        return err("afl_l_trans", format!("must be below 1, got {x1}"));
    }
    if !(x3 > 1.0 + re) {
        return err("afl_l_max", format!("must exceed 1, got {x3}"));
    }
    let ub = (1.0 - q.afl_min) / (1.0 - x1);
    if q.afl_slope >= ub {
        return err(
            "afl_slope",
            format!(
                "must be below (1 - afl_min)/(1 - afl_l_trans) = {ub}, got {}",
                q.afl_slope
            ),
        );
    }
    let (at_c, near_c) = (q.fv_conc_slope_vmax, q.fv_conc_slope_near);
    let (at_e, near_e, gain) = (q.fv_ecc_slope_vmax, q.fv_ecc_slope_near, q.fv_ecc_gain);
    if near_c <= at_c {
        return err(
            "fv_conc_slope_near",
            format!("must exceed fv_conc_slope_vmax = {at_c}, got {near_c}"),
        );
    }
    if q.fv_iso_slope <= 1.0 {
        return err(
            "fv_iso_slope",
            format!("must exceed 1, got {}", q.fv_iso_slope),
        );
    }
    if at_e >= gain {
        return err(
            "fv_ecc_slope_vmax",
            format!("must be below fv_ecc_gain = {gain}, got {at_e}"),
        );
    }
    if near_e < at_e || near_e >= gain {
        return err(
            "fv_ecc_slope_near",
            format!(
                "must lie in [fv_ecc_slope_vmax, fv_ecc_gain) = [{at_e}, {gain}), got {near_e}"
            ),
        );
    }
    if near_c < 1.49e-8 || near_e < 1.49e-8 {
        return err(
            "fv_conc_slope_near",
            "the slopes near v_max must be at least 1.49e-8".into(),
        );
    }
    let (e0, e1) = (q.fpe_e_zero, q.fpe_e_iso);
    if e1 <= e0 {
        return err(
            "fpe_e_iso",
            format!("must exceed fpe_e_zero = {e0}, got {e1}"),
        );
    }
    if q.fpe_k_iso > 0.0 && q.fpe_k_iso <= 1.0 / (e1 - e0) {
        return err(
            "fpe_k_iso",
            format!(
                "must exceed 1/(fpe_e_iso - fpe_e_zero) = {}, got {}",
                1.0 / (e1 - e0),
                q.fpe_k_iso
            ),
        );
    }
    if q.fpe_k_low >= 1.0 / (e1 - e0) {
        return err(
            "fpe_k_low",
            format!(
                "must be below 1/(fpe_e_iso - fpe_e_zero) = {}, got {}",
                1.0 / (e1 - e0),
                q.fpe_k_low
            ),
        );
    }
    if q.tfl_k_iso > 0.0 && q.tfl_k_iso <= 1.0 / q.tfl_e_iso {
        return err(
            "tfl_k_iso",
            format!(
                "must exceed 1/tfl_e_iso = {}, got {}",
                1.0 / q.tfl_e_iso,
                q.tfl_k_iso
            ),
        );
    }
    if q.tfl_f_toe >= 1.0 {
        return err(
            "tfl_f_toe",
            format!("must be below 1, got {}", q.tfl_f_toe),
        );
    }
    if millard_is_classic(p) && q.a_min < A_MIN_CLASSIC {
        return err(
            "a_min",
            format!("must be at least {A_MIN_CLASSIC} for the undamped model with an elastic tendon (OpenSim's singularity guard), got {}", q.a_min),
        );
    }
    if q.alpha_opt >= q.alpha_max.min(std::f64::consts::FRAC_PI_2) && q.alpha_opt > 0.0 {
        return err(
            "alpha_opt",
            format!(
                "must be below alpha_max = {}, got {}",
                q.alpha_max, q.alpha_opt
            ),
        );
    }
    let cv = millard_curves(p);
    check_corners(&cv.afl, "afl_l_min", "ActiveForceLengthCurve")?;
    check_corners(&cv.fv, "fv_iso_slope", "ForceVelocityCurve")?;
    check_corners(&cv.fvi, "fv_iso_slope", "ForceVelocityInverseCurve")?;
    check_corners(&cv.fpe, "fpe_k_low", "FiberForceLengthCurve")?;
    check_corners(&cv.tfl, "tfl_f_toe", "TendonForceLengthCurve")?;
    Ok(())
}
