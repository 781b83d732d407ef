//! A3: MuJoCo's muscle actuator, function for function after MuJoCo's
//! `src/engine/engine_util_misc.c` (`mju_muscleGainLength`, `mju_muscleGain`,
//! `mju_muscleBias`, `mju_muscleDynamicsTimescale`, `mju_muscleDynamics`,
//! `mju_sigmoid`) and docs/models/mujoco.md. WGSL: generated from this file (`crate::trace`).
//!
//! **Normalisation** (as in the C): the optimal length is
//! `L0 = (lengthrange_hi − lengthrange_lo)/(range_hi − range_lo)`, the
//! normalised length `L = range_lo + (len − lengthrange_lo)/L0` (1 = optimal)
//! and the normalised velocity `V = vel/(L0 vmax)`; `len`, `vel` are the
//! inputs' length and velocity (positive when lengthening).
//!
//! **Curves** (C): active force-length `FL(L)` piecewise quadratic on
//! `[lmin, lmax]` through `a = (lmin + 1)/2` and `b = (1 + lmax)/2`
//! (`FL(a) = FL(b) = 1/2`, `FL(1) = 1`), zero outside; force-velocity
//! `FV = 0` for `V ≤ −1`, `(V + 1)²` on `(−1, 0]`, `fvmax − (y − V)²/y` on
//! `(0, y]` with `y = fvmax − 1`, `fvmax` above; passive
//! `FP = fpmax · x²/2` with `x = (L − 1)/(b − 1)` on `(1, b]`,
//! `fpmax (1/2 + (L − b)/(b − 1))` beyond (linear, unbounded), 0 for `L ≤ 1`.
//!
//! **Sign** (choice, documented): MuJoCo's `gain = −F0 FL FV` and
//! `bias = −F0 FP` are negative (the actuator force `gain·act + bias` pulls);
//! this crate reports tensions positive, so
//! `force = −(gain·act + bias) = F0 (FL FV act + FP)`, and the `gain` and
//! `bias` channels are `−gain` and `−bias` (N, ≥ 0).
//!
//! **Activation** (C): `act_dot = (ctrl − act)/τ`, `ctrl = clip(drive, 0, 1)`,
//! `τ_act' = tau_act (0.5 + 1.5 â)`, `τ_deact' = tau_deact/(0.5 + 1.5 â)`,
//! `â = clip(act, 0, 1)` (Millard et al. 2013); `τ = τ_act'` if
//! `ctrl − act > 0` else `τ_deact'` when `tausmooth < mjMINVAL`, else the
//! quintic smooth switch `τ = τ_deact' + (τ_act' − τ_deact') s(dctrl/tausmooth + 1/2)`,
//! `s(x) = 6x⁵ − 15x⁴ + 10x³` on [0, 1] (`mju_sigmoid`). As in MuJoCo the
//! state `act` itself is not clamped (the filter keeps it in [0, 1] for
//! ctrl in [0, 1]; MuJoCo's optional `actlimited` is not modelled).
//! MuJoCo integrates `act` with its own integrator (Euler by default); here
//! the engine's RK4/Euler integrates it like every other state.
//!
//! **Guards**: every division is guarded by `max(mjMINVAL, ·)` exactly where
//! the C guards it (`mjMINVAL = 1e-15`), plus the smoothing division in the
//! timescale (the C divides only on the smooth branch; WGSL's `select`
//! evaluates both arms, so the twin divides by `max(mjMINVAL, tausmooth)`:
//! identical for every `tausmooth ≥ mjMINVAL`). FL, FV and FP are bounded
//! for every finite input except FP's linear branch, which grows linearly
//! with the length (as in MuJoCo); no input gives NaN.
//!
//! **Parameters, and where they differ from MJCF** (choices):
//! - `F0` \[N\] is MuJoCo's `force`, required > 0: MuJoCo's `force = −1`
//!   (the force taken as `scale/acc0`, from the body's acceleration at
//!   `qpos0`) needs a body and is out of scope here; `scale` is therefore
//!   not a parameter.
//! - MuJoCo's `lengthrange = [lo, hi]` and `range = [lo, hi]` are given as
//!   `lengthrange_lo`, `lengthrange_span = hi − lo` and `range_lo`,
//!   `range_span = hi − lo`: W1 (and the parity tests) scale every parameter
//!   independently by U(0.8, 1.2), which would cross the MJCF defaults
//!   `range = 0.75–1.05` and `lengthrange = 0.25–0.35` (1.2·0.75 > 0.8·1.05)
//!   in about 3 % of the muscles and give MuJoCo's compiler error
//!   `range[0]<range[1]`; a span > 0 cannot cross. From an MJCF muscle:
//!   `range_span = range[1] − range[0]`,
//!   `lengthrange_span = lengthrange[1] − lengthrange[0]`.
//! - The other checks of MuJoCo's compiler (`lmin < 1 < lmax`;
//!   `vmax, fpmax, fvmax > 0`) are the parameter ranges; `fvmax < 1` is
//!   allowed as in MuJoCo (FV then jumps from 1 to `fvmax` at V = 0).
//! - `fpmax`: MuJoCo's documentation calls it the passive force at `lmax`;
//!   the C (followed here) gives `FP(b) = fpmax/2` and `FP(lmax) = 1.5 fpmax`.
//!
//! Defaults: the W-mujoco muscle of docs/workloads.md (`F0` = 1000 N,
//! lengthrange 0.25–0.35 m, MJCF defaults otherwise).
//!
//! **Reference length** (choice): the musculotendon length at which `L = 1`,
//! `lengthrange_lo + (1 − range_lo) L0` (0.3333 m by default), so that W1's
//! lengths `[0.9, 1.1] ×` reference give `L = 1 ± 0.1 · ref/L0`
//! (`[0.9, 1.1]` by default, within `[0.82, 1.18]` over W1's ±20 % spread),
//! well inside `[lmin, lmax]`.
//!
//! **Substeps**: `default_substeps = 2` (measured, issue 10's rule: the
//! cheapest count within 1e-4 F0 of RK4 × 512 on W1 and on the OpenSim
//! protocol; `examples/work_precision.rs` measured 4.2e-4 / 1.9e-4 F0 at 1
//! substep, 2.5e-5 / 1.1e-5 at 2, BENCHMARKS.md; W-mujoco sets its own
//! semi-implicit Euler at 1 substep, as MuJoCo steps). The only state is
//! `act`, with time constants at least `0.5 tau_act` = 5 ms (4 ms at
//! −20 %), so RK4 at h = 1 ms has `h/τ ≤ 0.25`, far inside its stability
//! interval. On W1 (300 muscles, 1 s, cpu-f64) substeps 1 vs 4 differ by
//! 6.5e-7 F0 in peak force and 1.1e-4 in impulse (relative); with a smooth
//! (5 Hz sine) drive by at most 5.4e-5 F0 at any sample. W1's largest
//! sample difference, 3.1e-2 F0, is the pulse-edge sample at t = 0.1 s: the
//! engine's RK4 reads the drive at the step's end in its last stage, so a
//! 0 → 1 edge leaks `h/6 · 1/(0.5 tau_act)` of activation into the step
//! before it; that is first order in h for any substep count (4 vs 16:
//! 7.8e-3 F0) and not a reason for more substeps. Checked by
//! `mujoco_default_substeps_are_accurate` in `tests/all/mujoco.rs`.

use crate::model::*;
use crate::real::Real;

crate::params! {
    F0 f0 = ("F0", "N", 1000.0, 0.0, 1.0e7, true, "peak active force (MuJoCo `force`; its -1 = scale/acc0 needs a body: not supported)");
    LENGTHRANGE_LO lengthrange_lo = ("lengthrange_lo", "m", 0.25, 0.0, 100.0, false, "lengthrange[0]: actuator length mapped to range_lo");
    LENGTHRANGE_SPAN lengthrange_span = ("lengthrange_span", "m", 0.1, 1.0e-6, 100.0, true, "lengthrange[1] - lengthrange[0]");
    RANGE_LO range_lo = ("range_lo", "1", 0.75, 0.0, 10.0, false, "range[0]: normalised length at lengthrange[0]");
    RANGE_SPAN range_span = ("range_span", "1", 0.3, 1.0e-6, 10.0, true, "range[1] - range[0] (MJCF default range 0.75-1.05)");
    LMIN lmin = ("lmin", "1", 0.5, 0.0, 0.999, false, "lower end of the active force-length support (lmin < 1)");
    LMAX lmax = ("lmax", "1", 1.6, 1.001, 100.0, false, "upper end of the active force-length support (lmax > 1)");
    VMAX vmax = ("vmax", "L0/s", 1.5, 0.0, 1.0e3, true, "shortening velocity at which FV = 0, in optimal lengths per second");
    FPMAX fpmax = ("fpmax", "1", 1.3, 0.0, 100.0, true, "passive scale: FP = fpmax/2 at (1 + lmax)/2 and 1.5 fpmax at lmax (per the C; MuJoCo's docs say fpmax at lmax)");
    FVMAX fvmax = ("fvmax", "1", 1.2, 0.0, 100.0, true, "active force at saturating lengthening velocity, relative to F0");
    TAU_ACT tau_act = ("tau_act", "s", 0.01, 1.0e-5, 10.0, true, "activation time constant (timeconst[0])");
    TAU_DEACT tau_deact = ("tau_deact", "s", 0.04, 1.0e-5, 10.0, true, "deactivation time constant (timeconst[1])");
    TAUSMOOTH tausmooth = ("tausmooth", "1", 0.0, 0.0, 10.0, false, "width in ctrl - act of the smooth tau switch (0 = hard switch)");
}
/// MuJoCo's `mjMINVAL`: the floor of every guarded denominator.
pub const MJ_MINVAL: f64 = 1.0e-15;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        MJ_MINVAL,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("act", "1", "activation (MuJoCo act)", 0.0, 1.0),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "tension -(gain act + bias) = F0 (FL FV act + FP)"),
    ("activation", "1", "activation act"),
    ("length_norm", "1", "normalised length L (1 = optimal)"),
    ("velocity_norm", "1", "normalised velocity V = vel/(L0 vmax), lengthening > 0"),
    ("gain", "N", "active force at full activation F0 FL FV (MuJoCo's gain, negated)"),
    ("bias", "N", "passive force F0 FP (MuJoCo's bias, negated)"),
    ("fl", "1", "active force-length factor FL(L)"),
    ("fv", "1", "force-velocity factor FV(V)"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "L = normalised length [1] (1 = optimal)", "FL [1]"),
    ("force-velocity", "V = vel/(L0 vmax) [1], lengthening > 0", "FV [1]"),
    ("passive-force-length", "L = normalised length [1]", "FP = -bias/F0 [1]"),
    ("sigmoid", "x [1]", "mju_sigmoid(x) [1], quintic smooth step on [0, 1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "mujoco",
    title: "MuJoCo muscle (mju_muscleGain, mju_muscleBias, mju_muscleDynamics)",
    source: "MuJoCo src/engine/engine_util_misc.c; docs/models/mujoco.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "lengthrange_lo",
    force_param: "F0",
    default_substeps: 2,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct Mujoco;

/// `mju_sigmoid`: quintic smooth step `6x⁵ − 15x⁴ + 10x³` on [0, 1], 0 below,
/// 1 above.
#[inline(always)]
pub fn mju_sigmoid<T: Real>(x: T) -> T {
    // quintic, clamped to [0, 1] outside
    let poly = x * x * x * (T::c(3.0) * x * (T::c(2.0) * x - T::c(5.0)) + T::c(10.0));
    T::select(
        T::select(poly, T::one(), x.cmp_ge(T::one())),
        T::zero(),
        x.cmp_le(T::zero()),
    )
}

/// `mju_muscleGainLength`: normalised active force-length `FL(L)`,
/// piecewise quadratic on `[lmin, lmax]`, 0 outside.
#[inline(always)]
pub fn mju_muscle_gain_length<T: Real>(length: T, lmin: T, lmax: T) -> T {
    let minval = T::c(MJ_MINVAL);
    let half = T::c(0.5);
    // mid-ranges (maximum is at 1.0)
    let a = half * (lmin + T::one());
    let b = half * (T::one() + lmax);
    // the four half-quadratics
    let x1 = (length - lmin) / (a - lmin).max(minval);
    let x2 = (T::one() - length) / (T::one() - a).max(minval);
    let x3 = (length - T::one()) / (b - T::one()).max(minval);
    let x4 = (lmax - length) / (lmax - b).max(minval);
    let f1 = half * x1 * x1;
    let f2 = T::one() - half * x2 * x2;
    let f3 = T::one() - half * x3 * x3;
    let f4 = half * x4 * x4;
    // pick the piece, zero outside [lmin, lmax]
    let f = T::select(
        T::select(
            T::select(f4, f3, length.cmp_le(b)),
            f2,
            length.cmp_le(T::one()),
        ),
        f1,
        length.cmp_le(a),
    );
    T::select(T::zero(), f, lmin.cmp_le(length) & length.cmp_le(lmax))
}

/// Force-velocity `FV(V)` of `mju_muscleGain` (the C computes it inline):
/// 0 for `V ≤ −1`, `(V + 1)²` to 0, `fvmax − (y − V)²/y` to `y = fvmax − 1`,
/// `fvmax` above.
#[inline(always)]
pub fn mju_muscle_gain_velocity<T: Real>(v: T, fvmax: T) -> T {
    let y = fvmax - T::one();
    // shortening and lengthening parabolas
    let f_short = (v + T::one()) * (v + T::one());
    let f_long = fvmax - (y - v) * (y - v) / y.max(T::c(MJ_MINVAL));
    T::select(
        T::select(
            T::select(fvmax, f_long, v.cmp_le(y)),
            f_short,
            v.cmp_le(T::zero()),
        ),
        T::zero(),
        v.cmp_le(-T::one()),
    )
}

/// Passive force-length `FP(L)` of `mju_muscleBias`, relative to the force
/// (the C computes `−force·FP` inline): 0 to 1, `fpmax x²/2` to
/// `b = (1 + lmax)/2`, linear beyond.
#[inline(always)]
pub fn mju_muscle_bias_length<T: Real>(length: T, lmax: T, fpmax: T) -> T {
    let half = T::c(0.5);
    // half-quadratic to b, linear beyond
    let b = half * (T::one() + lmax);
    let den = (b - T::one()).max(T::c(MJ_MINVAL));
    let xq = (length - T::one()) / den;
    let xl = (length - b) / den;
    let f = T::select(
        fpmax * (half + xl),
        fpmax * half * xq * xq,
        length.cmp_le(b),
    );
    T::select(f, T::zero(), length.cmp_le(T::one()))
}

/// Optimum length `L0 = (lengthrange_hi − lengthrange_lo)/(range_hi − range_lo)` \[m\].
#[inline(always)]
pub(crate) fn mju_muscle_optimum_length<T: Real>(lr_lo: T, lr_hi: T, range_lo: T, range_hi: T) -> T {
    (lr_hi - lr_lo) / (range_hi - range_lo).max(T::c(MJ_MINVAL))
}

/// Normalised length `L = range_lo + (len − lengthrange_lo)/L0` \[1\].
#[inline(always)]
pub(crate) fn mju_muscle_norm_length<T: Real>(len: T, lr_lo: T, range_lo: T, l0: T) -> T {
    range_lo + (len - lr_lo) / l0.max(T::c(MJ_MINVAL))
}

/// Normalised velocity `V = vel/(L0 vmax)` \[1\].
#[inline(always)]
pub(crate) fn mju_muscle_norm_velocity<T: Real>(vel: T, l0: T, vmax: T) -> T {
    vel / (l0 * vmax).max(T::c(MJ_MINVAL))
}

/// `mju_muscleGain`: `−force FL(L) FV(V)` \[N\] (negative: MuJoCo's sign)
/// at length `len` \[m\] and velocity `vel` [m/s], with MuJoCo's
/// `lengthrange` \[m\] and `gainprm` layout `prm = [range0, range1, force,
/// scale, lmin, lmax, vmax, fpmax, fvmax]` (`force` resolved here: `scale`
/// is not read).
#[inline(always)]
pub fn mju_muscle_gain<T: Real>(len: T, vel: T, lengthrange: [T; 2], prm: [T; 9]) -> T {
    // unpack parameters
    let range = [prm[0], prm[1]];
    let force = prm[2];
    let lmin = prm[4];
    let lmax = prm[5];
    let vmax = prm[6];
    let fvmax = prm[8];
    // optimum length
    let l0 = mju_muscle_optimum_length(lengthrange[0], lengthrange[1], range[0], range[1]);
    // normalized length and velocity
    let l = mju_muscle_norm_length(len, lengthrange[0], range[0], l0);
    let v = mju_muscle_norm_velocity(vel, l0, vmax);
    // length and velocity curves
    let fl = mju_muscle_gain_length(l, lmin, lmax);
    let fv = mju_muscle_gain_velocity(v, fvmax);
    // compute FVL and scale, make it negative
    -force * fl * fv
}

/// `mju_muscleBias`: `−force FP(L)` \[N\] (negative: MuJoCo's sign), with
/// `biasprm` in the layout of [`mju_muscle_gain`]'s `prm`.
#[inline(always)]
pub fn mju_muscle_bias<T: Real>(len: T, lengthrange: [T; 2], prm: [T; 9]) -> T {
    // unpack parameters
    let range = [prm[0], prm[1]];
    let force = prm[2];
    let lmax = prm[5];
    let fpmax = prm[7];
    // optimum length
    let l0 = mju_muscle_optimum_length(lengthrange[0], lengthrange[1], range[0], range[1]);
    // normalized length
    let l = mju_muscle_norm_length(len, lengthrange[0], range[0], l0);
    // half-quadratic to (1 + lmax)/2, linear beyond
    -force * mju_muscle_bias_length(l, lmax, fpmax)
}

/// MuJoCo's `lengthrange` \[m\] of the parameters.
#[inline(always)]
pub(crate) fn mju_muscle_lengthrange<T: Real>(p: &Params<T>) -> [T; 2] {
    [p.lengthrange_lo, p.lengthrange_lo + p.lengthrange_span]
}

/// MuJoCo's `gainprm` (= `biasprm`) of the parameters (`scale` 0: the
/// force `F0` is given).
#[inline(always)]
pub(crate) fn mju_muscle_prm<T: Real>(p: &Params<T>) -> [T; 9] {
    let range_hi = p.range_lo + p.range_span;
    [p.range_lo, range_hi, p.f0, T::zero(), p.lmin, p.lmax, p.vmax, p.fpmax, p.fvmax]
}

/// `mju_muscleDynamicsTimescale`: `tau_act` if `dctrl > 0` else
/// `tau_deact` (hard switch, `smoothing_width < mjMINVAL`), else
/// `tau_deact + (tau_act − tau_deact) s(dctrl/width + 1/2)`.
#[inline(always)]
pub fn mju_muscle_dynamics_timescale<T: Real>(
    dctrl: T,
    tau_act: T,
    tau_deact: T,
    smoothing_width: T,
) -> T {
    let minval = T::c(MJ_MINVAL);
    // hard switching
    let tau_hard = T::select(tau_deact, tau_act, dctrl.cmp_gt(T::zero()));
    // smooth switching: scale by width, center around 0.5, rescale to bounds
    let s = mju_sigmoid(dctrl / smoothing_width.max(minval) + T::c(0.5));
    let tau_smooth = tau_deact + (tau_act - tau_deact) * s;
    T::select(tau_smooth, tau_hard, smoothing_width.cmp_lt(minval))
}

/// `mju_muscleDynamics`: `act_dot = (ctrl − act)/τ` [1/s] with
/// `ctrl = clip(ctrl, 0, 1)` and the Millard (2013) time constants.
#[inline(always)]
pub fn mju_muscle_dynamics<T: Real>(
    ctrl: T,
    act: T,
    tau_act: T,
    tau_deact: T,
    smoothing_width: T,
) -> T {
    // clamp control and activation
    let ctrlclamp = ctrl.clampr(T::zero(), T::one());
    let actclamp = act.clampr(T::zero(), T::one());
    // timescales as in Millard et al. (2013)
    let scale = T::c(0.5) + T::c(1.5) * actclamp;
    let tau_a = tau_act * scale;
    let tau_d = tau_deact / scale;
    let dctrl = ctrlclamp - act;
    let tau = mju_muscle_dynamics_timescale(dctrl, tau_a, tau_d, smoothing_width);
    // filter output
    dctrl / tau.max(T::c(MJ_MINVAL))
}

/// MuJoCo's muscle at one instant. The derivative (activation dynamics)
/// and the force (gain and bias) share nothing but the activation, so the
/// evaluation holds the parameters and computes each on demand.
#[derive(Debug, Clone, Copy)]
pub struct MujocoEval<T> {
    p: Params<T>,
    inp: Inputs<T>,
    /// Activation act \[1\].
    act: T,
}

impl<T: Real> MujocoEval<T> {
    /// MuJoCo's gain and bias (both negative in tension) at the length and
    /// velocity.
    #[inline(always)]
    fn gain_bias(&self) -> (T, T) {
        let (lengthrange, prm) = (mju_muscle_lengthrange(&self.p), mju_muscle_prm(&self.p));
        let (len, vel) = (self.inp.length, self.inp.velocity);
        let gain = mju_muscle_gain(len, vel, lengthrange, prm);
        let bias = mju_muscle_bias(len, lengthrange, prm);
        (gain, bias)
    }
}

impl<T: Real> Evaluation<T> for MujocoEval<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let p = &self.p;
        // activation dynamics
        let act_dot =
            mju_muscle_dynamics(self.inp.drive, self.act, p.tau_act, p.tau_deact, p.tausmooth);
        padded([act_dot])
    }

    /// The force alone, `−(gain act + bias)` (without the channels' curves).
    #[inline(always)]
    fn force(&self) -> T {
        let (gain, bias) = self.gain_bias();
        -(gain * self.act + bias)
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let p = &self.p;
        let act = self.act;
        // mujoco's gain and bias (negative)
        let (gain, bias) = self.gain_bias();
        // normalised length, velocity and curves for the channels
        let (lr, prm) = (mju_muscle_lengthrange(p), mju_muscle_prm(p));
        let l0 = mju_muscle_optimum_length(lr[0], lr[1], prm[0], prm[1]);
        let l = mju_muscle_norm_length(self.inp.length, lr[0], prm[0], l0);
        let v = mju_muscle_norm_velocity(self.inp.velocity, l0, p.vmax);
        let fl = mju_muscle_gain_length(l, p.lmin, p.lmax);
        let fv = mju_muscle_gain_velocity(v, p.fvmax);
        // tension positive
        let force = -(gain * act + bias);
        Outputs {
            force,
            channels: [force, act, l, v, -gain, -bias, fl, fv],
            state: padded([act]),
        }
    }
}

impl Model for Mujoco {
    type Eval<'a, T: Real> = MujocoEval<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { inp, .. } = at;
        let zero = T::zero();
        if let Some(g) = given {
            // given act, as is
            return padded([g[0]]);
        }
        // steady activation for the control at t = 0
        padded([inp.drive.clampr(zero, T::one())])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> MujocoEval<T> {
        let At { p, inp, x, .. } = at;
        MujocoEval {
            p: Params::from_slice(p),
            inp: *inp,
            act: x[0],
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        Params::from_slice(p).f0
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "active-force-length" => mju_muscle_gain_length(x, p.lmin, p.lmax),
            "force-velocity" => mju_muscle_gain_velocity(x, p.fvmax),
            "passive-force-length" => mju_muscle_bias_length(x, p.lmax, p.fpmax),
            "sigmoid" => mju_sigmoid(x),
            _ => return None,
        })
    }

    /// The musculotendon length at `L = 1`: `lengthrange_lo + (1 − range_lo) L0`.
    fn reference_length(p: &[f64]) -> f64 {
        let p = Params::from_slice(p);
        let l0 = mju_muscle_optimum_length(p.lengthrange_lo, p.lengthrange_lo + p.lengthrange_span, p.range_lo, p.range_lo + p.range_span);
        p.lengthrange_lo + (1.0 - p.range_lo) * l0
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
