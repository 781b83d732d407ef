//! The per-muscle time loop and the integrators, generic over the float type:
//! the CPU twin of `shaders/driver.wgsl` (loop, summaries, divergence) and
//! `shaders/integrate.wgsl` (Euler, RK4).

use crate::model::{
    CurveSlot, Curves, Inputs, Model, Outputs, State, DIVERGENCE_FACTOR, MAX_CURVE_SLOTS,
    MAX_PARAMS, MAX_STATE,
};
use crate::paths::{eval_path, PackedPath};
use crate::plan::Plan;
use crate::protocol::Integrator;
use crate::real::Real;

/// Status code: ok.
pub const STATUS_OK: u32 = 0;
/// Status code: diverged.
pub const STATUS_DIVERGED: u32 = 1;
/// Status code: invalid input.
pub const STATUS_INVALID: u32 = 2;

/// Summary of one muscle's run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleSummary<T> {
    /// Peak force [N].
    pub peak_force: T,
    /// Time of peak [s].
    pub time_of_peak: T,
    /// Final force [N].
    pub final_force: T,
    /// Impulse [N s].
    pub impulse: T,
    /// Final public state.
    pub final_state: State<T>,
    /// `STATUS_*`.
    pub status: u32,
    /// Step of divergence (0 if none).
    pub step: u32,
}

/// The packed run narrowed to `T`, shared by all muscles.
pub struct PlanT<T> {
    /// Tables in `T`.
    pub tables: Vec<T>,
    /// Slots in `T`.
    pub slots: [CurveSlot<T>; MAX_CURVE_SLOTS],
    /// Length paths in `T`.
    pub length: Vec<PackedPath<T>>,
    /// Drive paths in `T`.
    pub drive: Vec<PackedPath<T>>,
}

impl<T: Real> PlanT<T> {
    /// Narrows a plan.
    pub fn new(plan: &Plan) -> Self {
        let slots = plan.slots.map(|s| CurveSlot {
            mode: s.mode,
            off: s.off,
            len: s.len,
            value: T::c(s.value),
        });
        PlanT {
            tables: plan.tables.cast(),
            slots,
            length: plan.length.iter().map(|p| p.cast()).collect(),
            drive: plan.drive.iter().map(|p| p.cast()).collect(),
        }
    }
}

/// Inputs at clock `s` (substeps since t = 0).
#[inline(always)]
fn inputs_at<T: Real>(
    lp: &PackedPath<T>,
    dp: &PackedPath<T>,
    tables: &[T],
    s: T,
    h: T,
    inv_h: T,
) -> Inputs<T> {
    let (length, velocity) = eval_path(lp, tables, s, inv_h);
    let (drive, _) = eval_path(dp, tables, s, inv_h);
    Inputs {
        t: s * h,
        length,
        velocity,
        drive,
    }
}

#[inline(always)]
fn axpy<T: Real>(x: &State<T>, a: T, k: &State<T>) -> State<T> {
    let mut r = *x;
    for j in 0..MAX_STATE {
        r[j] = x[j] + a * k[j];
    }
    r
}

/// One explicit Euler or RK4 substep of `h` from clock `s`.
/// Twin of `integrate_step` in `shaders/integrate.wgsl`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn integrate_step<T: Real, M: Model>(
    integrator: Integrator,
    p: &[T],
    cv: &Curves<T>,
    lp: &PackedPath<T>,
    dp: &PackedPath<T>,
    x: &State<T>,
    s: T,
    h: T,
    inv_h: T,
) -> State<T> {
    let half = T::c(0.5);
    let in0 = inputs_at(lp, dp, cv.tables, s, h, inv_h);
    let k1 = M::deriv(p, cv, &in0, x);
    if integrator == Integrator::Euler {
        // explicit euler
        return axpy(x, h, &k1);
    }
    // classical rk4
    let in_mid = inputs_at(lp, dp, cv.tables, s + half, h, inv_h);
    let k2 = M::deriv(p, cv, &in_mid, &axpy(x, half * h, &k1));
    let k3 = M::deriv(p, cv, &in_mid, &axpy(x, half * h, &k2));
    let in1 = inputs_at(lp, dp, cv.tables, s + T::one(), h, inv_h);
    let k4 = M::deriv(p, cv, &in1, &axpy(x, h, &k3));
    let mut r = *x;
    let sixth = h / T::c(6.0);
    for j in 0..MAX_STATE {
        r[j] = x[j] + sixth * (k1[j] + T::c(2.0) * (k2[j] + k3[j]) + k4[j]);
    }
    r
}

#[inline(always)]
fn diverged<T: Real>(x: &State<T>, o: &Outputs<T>, limit: T) -> bool {
    let bad_state = x.iter().any(|v| !v.is_finite());
    bad_state || !o.force.is_finite() || o.force.abs() > limit
}

/// Runs muscle `i` of the plan in precision `T`; writes its trajectory
/// `[record][channel]` into `traj` (length `n_records × channels`).
/// Twin of `main` in `shaders/driver.wgsl`.
pub fn run_muscle<T: Real, M: Model>(
    plan: &Plan,
    pt: &PlanT<T>,
    i: usize,
    traj: &mut [T],
) -> MuscleSummary<T> {
    // unpack this muscle's parameters
    let pop = plan.pop;
    let np = pop.params().len();
    let mut p = [T::zero(); MAX_PARAMS];
    for (k, col) in pop.params().iter().enumerate() {
        p[k] = T::c(col[i]);
    }
    let p = &p[..np.max(1)];
    let given = pop.muscle_init(i).map(|s| s.map(T::c));
    let lp = &pt.length[if pt.length.len() == 1 { 0 } else { i }];
    let dp = &pt.drive[if pt.drive.len() == 1 { 0 } else { i }];
    let cv = Curves {
        slots: pt.slots,
        tables: &pt.tables,
    };
    let h = T::c(plan.h);
    let inv_h = T::one() / h;
    let dt = T::c(plan.dt);
    let sub = plan.substeps;
    let nch = plan.channels.len();
    let limit = T::c(DIVERGENCE_FACTOR) * M::force_scale(p).abs();

    // initial state and outputs at t = 0
    let in0 = inputs_at(lp, dp, cv.tables, T::zero(), h, inv_h);
    let mut x = M::init(p, &cv, &in0, given.as_ref());
    let mut out = M::outputs(p, &cv, &in0, &x);
    let mut status = STATUS_OK;
    let mut div_step = 0u32;
    if diverged(&x, &out, limit) {
        // the start itself is not finite: flag and report zeros
        status = STATUS_DIVERGED;
        x = [T::zero(); MAX_STATE];
        out = Outputs {
            force: T::zero(),
            channels: [T::zero(); crate::model::MAX_CHANNELS],
            state: x,
        };
    }
    let mut peak = out.force;
    let mut t_peak = T::zero();
    let mut impulse = T::zero();
    let mut prev_f = out.force;
    let record = |traj: &mut [T], r: usize, o: &Outputs<T>| {
        for (c, &ch) in plan.channels.iter().enumerate() {
            traj[r * nch + c] = o.channels[ch];
        }
    };
    if plan.n_records > 0 {
        record(traj, 0, &out);
    }

    // time loop
    for k in 0..plan.steps {
        if status == STATUS_OK {
            let mut xn = x;
            for j in 0..sub {
                let s = T::c((k * sub + j) as f64);
                xn = integrate_step::<T, M>(plan.integrator, p, &cv, lp, dp, &xn, s, h, inv_h);
            }
            let in1 = inputs_at(lp, dp, cv.tables, T::c(((k + 1) * sub) as f64), h, inv_h);
            let on = M::outputs(p, &cv, &in1, &xn);
            if diverged(&xn, &on, limit) {
                // freeze at the last good step
                status = STATUS_DIVERGED;
                div_step = k + 1;
            } else {
                x = xn;
                out = on;
                // summaries
                impulse = impulse + T::c(0.5) * dt * (prev_f + out.force);
                if out.force > peak {
                    peak = out.force;
                    t_peak = T::c((k + 1) as f64) * dt;
                }
                prev_f = out.force;
            }
        }
        if plan.n_records > 0 && (k + 1) % plan.every == 0 {
            record(traj, ((k + 1) / plan.every) as usize, &out);
        }
    }
    MuscleSummary {
        peak_force: peak,
        time_of_peak: t_peak,
        final_force: prev_f,
        impulse,
        final_state: out.state,
        status,
        step: div_step,
    }
}
