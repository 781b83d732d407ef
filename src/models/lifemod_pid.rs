//! S3: LifeMOD closed-loop (PID) muscle (seed `004_cef439df26e1a474.txt`,
//! "Closed Loop Muscle Formulas"; docs/models/lifemod.md §Closed-loop (PID) muscle).
//!
//! The activation is computed, not given:
//! `A = clamp(u, 0, 1)`, `u = K_p e + K_i ∫e dt + K_d de/dt`, with
//! `e = l_curr − l_target(t)` (positive when the muscle is too long, so it
//! pulls; **choice of sign**). The force is the open-loop Hill force
//! ([`super::lifemod_common`]) at that activation; since `A ≤ 1` it never
//! exceeds the Hill force at `A = 1`, which is recorded as `force_cap`
//! (the seed's "limited by the muscle strength conditioning formulas with
//! A(t) = 1").
//!
//! **Target**: the protocol's drive path is `l_target(t)` in metres
//! ([`DriveKind::TargetLength`]); the muscle needs a mechanical load
//! (`protocol.load`) so that its length responds to its force.
//!
//! **Derivative** (choice): on the measurement, `de/dt ≈ dL/dt` (the load's
//! velocity); a step in the target then gives no derivative kick.
//!
//! **Anti-windup** (choice): conditional integration. While the command is
//! saturated and the error drives it further out (`u > 1` and `e > 0`, or
//! `u < 0` and `e < 0`) the integral grows at `windup · e` instead of `e`:
//! `windup = 0` (default) stops it (anti-windup on), `windup = 1` is a plain
//! integral (no anti-windup). State: `∫e dt` [m s].
//! WGSL: generated from this file (`crate::trace`).

use super::lifemod_common::*;
use crate::model::*;
use crate::real::Real;

/// The model.
pub struct LifemodPid;

// the Hill parameters of src/models/lifemod_common.rs come first
crate::lifemod_hill_params! {
    K_P k_p = ("K_p", "1/m", 100.0, 0.0, 1.0e9, false, "proportional gain: activation per metre of length error");
    K_I k_i = ("K_i", "1/(m s)", 200.0, 0.0, 1.0e9, false, "integral gain: activation per metre-second of integrated error");
    K_D k_d = ("K_d", "s/m", 5.0, 0.0, 1.0e9, false, "derivative gain: activation per m/s of lengthening (on the measurement)");
    WINDUP windup = ("windup", "1", 0.0, 0.0, 1.0, false, "integration kept while saturated: 0 = anti-windup (conditional integration), 1 = none");
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("integral", "m s", "integrated length error, int e dt"),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force: the Hill force at the computed activation"),
    ("activation", "1", "computed activation A = clamp(u, 0, 1)"),
    ("error", "m", "length error e = l_curr - l_target (too long > 0)"),
    ("integral", "m s", "integrated error int e dt"),
    ("command", "1", "unclamped PID output u = K_p e + K_i int e + K_d dL/dt"),
    ("force_cap", "N", "open-loop Hill force at A = 1 (the force limit)"),
    ("target", "m", "target length l_target(t) (the drive path)"),
    ("strain", "1", "passive strain (l - l_free)/l_free"),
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
    id: "lifemod-pid",
    title: "LifeMOD closed-loop (PID) muscle",
    source: "seed 004_cef439df26e1a474.txt, Closed Loop Muscle Formulas and the Hill formulation; docs/models/lifemod.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: super::lifemod_common::CURVES,
    curve_slots: &[],
    drive: DriveKind::TargetLength,
    length_param: "l_rest",
    force_param: "sigma_max",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: hill_wgsl_consts,
};

/// Length error `e = l − l_target` \[m\], positive when too long.
#[inline(always)]
pub(crate) fn lifemod_pid_error<T: Real>(l: T, l_target: T) -> T {
    l - l_target
}

/// Unclamped PID command `u = K_p e + K_i ∫e + K_d de/dt` \[1\].
#[inline(always)]
pub(crate) fn lifemod_pid_command<T: Real>(k_p: T, k_i: T, k_d: T, e: T, integral: T, e_dot: T) -> T {
    k_p * e + k_i * integral + k_d * e_dot
}

/// Rate of the integral \[m\]: `e`, or `windup · e` while the command is
/// saturated and `e` drives it further out (conditional integration).
#[inline(always)]
pub(crate) fn lifemod_pid_integral_rate<T: Real>(e: T, u: T, windup: T) -> T {
    let pushing_out =
        (u.cmp_gt(T::one()) & e.cmp_gt(T::zero())) | (u.cmp_lt(T::zero()) & e.cmp_lt(T::zero()));
    T::select(e, windup * e, pushing_out)
}

/// The PID muscle at one instant: the error, the command and the
/// integral (what the derivative and the outputs share); the Hill forces
/// are computed by the force and the outputs alone.
#[derive(Debug, Clone, Copy)]
pub struct LifemodPidEval<'a, T> {
    p: &'a [T],
    inp: Inputs<T>,
    /// Integral of the error ∫e dt [m s].
    integral: T,
    /// Length error e \[m\].
    e: T,
    /// Command u \[1\].
    u: T,
}

impl<T: Real> LifemodPidEval<'_, T> {
    /// Activation, the Hill forces at it and the force cap (the Hill
    /// force at `a = 1`).
    #[inline(always)]
    fn hill(&self) -> (T, HillOut<T>, T) {
        let inp = &self.inp;
        let a = self.u.clampr(T::zero(), T::one());
        // the hill force at a, limited by the hill force at a = 1
        let h = lifemod_hill_forces(self.p, inp.length, inp.velocity, a);
        let cap = lifemod_hill_forces(self.p, inp.length, inp.velocity, T::one()).force;
        (a, h, cap)
    }
}

impl<T: Real> Evaluation<T> for LifemodPidEval<'_, T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let windup = Params::from_slice(self.p).windup;
        padded([lifemod_pid_integral_rate(self.e, self.u, windup)])
    }

    #[inline(always)]
    fn force(&self) -> T {
        let (_, h, cap) = self.hill();
        h.force.min(cap)
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let (a, h, cap) = self.hill();
        let f = h.force.min(cap);
        let (e, u, i) = (self.e, self.u, self.integral);
        Outputs {
            force: f,
            channels: [f, a, e, i, u, cap, self.inp.drive, h.strain],
            state: padded([i]),
        }
    }
}

impl Model for LifemodPid {
    type Eval<'a, T: Real> = LifemodPidEval<'a, T>;

    fn init_at<T: Real>(_at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let zero = T::zero();
        // the given integral, else zero
        padded([given.map(|g| g[0]).unwrap_or(zero)])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LifemodPidEval<'a, T> {
        let At { p, inp, x, .. } = at;
        let q = Params::from_slice(p);
        // error and command (derivative on the measurement)
        let e = lifemod_pid_error(inp.length, inp.drive);
        let u = lifemod_pid_command(q.k_p, q.k_i, q.k_d, e, x[0], inp.velocity);
        LifemodPidEval {
            p,
            inp: *inp,
            integral: x[0],
            e,
            u,
        }
    }

    crate::lifemod_hill_model_items!();
}
