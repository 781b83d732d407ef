//! The per-muscle time loop and the integrators, generic over the float type:
//! the CPU twin of `shaders/driver.wgsl` (loop, summaries, divergence) and
//! `shaders/integrate.wgsl` (Euler, RK4).

use crate::model::{
    CurveSlot, Curves, Inputs, Model, Outputs, State, DIVERGENCE_FACTOR, MAX_CHANNELS,
    MAX_CURVE_SLOTS, MAX_PARAMS, MAX_STATE,
};
use crate::paths::{eval_path, PackedPath, PATH_PULSE, PATH_PULSE_TRAIN, PATH_STEP};
use crate::plan::{PackedLoad, Plan};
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
    /// Peak force \[N\].
    pub peak_force: T,
    /// Time of peak \[s\].
    pub time_of_peak: T,
    /// Final force \[N\].
    pub final_force: T,
    /// Impulse [N s].
    pub impulse: T,
    /// Final public state.
    pub final_state: State<T>,
    /// `STATUS_*`.
    pub status: u32,
    /// Step of divergence (0 if none).
    pub step: u32,
    /// Steps whose state had the model's solve on a bound ([`Model::clamped`]).
    pub clamped_steps: u32,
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

/// What a muscle's stages read besides its parameters: its input paths, its
/// load, the substep. Twin of `struct Ctx` in `shaders/integrate.wgsl`.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a, T> {
    /// Length path.
    pub lp: &'a PackedPath<T>,
    /// Drive path.
    pub dp: &'a PackedPath<T>,
    /// Mechanical load (read only when `has_load`).
    pub ld: PackedLoad<T>,
    /// True when the length is the position of a load (the WGSL `HAS_LOAD` override).
    pub has_load: bool,
    /// Index of the load's position in the state (the model's state count, ≤ 2).
    pub ns: usize,
    /// Substep \[s\].
    pub h: T,
    /// 1/h [1/s].
    pub inv_h: T,
}

/// True for the path kinds with jumps (step, pulse, pulse train): they are
/// held at their value at the start of each substep (zero-order hold), so
/// an edge on a substep boundary acts from that boundary on and does not
/// leak into the RK4 stages of the substep before it.
#[inline(always)]
pub fn held_kind(kind: u32) -> bool {
    kind == PATH_STEP || kind == PATH_PULSE || kind == PATH_PULSE_TRAIN
}

/// Inputs at clock `s` (substeps since t = 0) of the substep that starts at
/// `s0`, in state `x`: the length and its rate come from the length path, or
/// from the load's position and velocity in the state.
#[inline(always)]
fn inputs_at<T: Real>(c: &Ctx<T>, tables: &[T], s: T, s0: T, x: &State<T>) -> Inputs<T> {
    let (lv, ldot) = eval_path(
        c.lp,
        tables,
        T::select(s, s0, held_kind(c.lp.kind)),
        c.inv_h,
    );
    let (drive, _) = eval_path(
        c.dp,
        tables,
        T::select(s, s0, held_kind(c.dp.kind)),
        c.inv_h,
    );
    let length = T::select(lv, x[c.ns], c.has_load);
    let velocity = T::select(ldot, x[c.ns + 1], c.has_load);
    Inputs {
        t: s * c.h,
        length,
        velocity,
        drive,
    }
}

/// External force on a load at clock `s`, position `x`, velocity `v` \[N\]
/// (positive stretching the muscle).
#[inline(always)]
pub fn load_force<T: Real>(ld: &PackedLoad<T>, s: T, x: T, v: T) -> T {
    let applied = T::select(ld.force, ld.force_after, s >= ld.t_step);
    applied + ld.mass * ld.gravity - ld.stiffness * (x - ld.rest) - ld.damping * v
}

/// Derivative of the whole state at clock `s`: the model's, and with a load
/// `dL/dt = v`, `m dv/dt = F_ext − F_muscle`.
#[inline(always)]
fn stage<T: Real, M: Model>(
    p: &[T],
    cv: &Curves<T>,
    c: &Ctx<T>,
    s: T,
    s0: T,
    x: &State<T>,
) -> State<T> {
    let inp = inputs_at(c, cv.tables, s, s0, x);
    let mut d = M::deriv(p, cv, &inp, x);
    if c.has_load {
        // the load: position, then velocity from the force balance on the mass
        let f = M::outputs(p, cv, &inp, x).force;
        d[c.ns] = x[c.ns + 1];
        d[c.ns + 1] = (load_force(&c.ld, s, x[c.ns], x[c.ns + 1]) - f) / c.ld.mass;
    }
    d
}

#[inline(always)]
fn axpy<T: Real>(x: &State<T>, a: T, k: &State<T>) -> State<T> {
    let mut r = *x;
    for j in 0..MAX_STATE {
        r[j] = x[j] + a * k[j];
    }
    r
}

/// The increment of one explicit Euler, semi-implicit Euler or RK4 substep
/// of `h` from clock `s` (the new state is `x` plus it). Twin of
/// `step_increment` in `shaders/integrate.wgsl`.
#[inline(always)]
pub fn step_increment<T: Real, M: Model>(
    integrator: Integrator,
    p: &[T],
    cv: &Curves<T>,
    c: &Ctx<T>,
    x: &State<T>,
    s: T,
) -> State<T> {
    let h = c.h;
    let half = T::c(0.5);
    let k1 = stage::<T, M>(p, cv, c, s, s, x);
    let mut d = [T::zero(); MAX_STATE];
    if integrator == Integrator::Euler {
        // explicit euler
        for j in 0..MAX_STATE {
            d[j] = h * k1[j];
        }
        return d;
    }
    if integrator == Integrator::SemiImplicitEuler {
        // semi-implicit euler: the load's velocity first, its position with the new velocity
        for j in 0..MAX_STATE {
            d[j] = h * k1[j];
        }
        if c.has_load {
            d[c.ns] = h * (x[c.ns + 1] + d[c.ns + 1]);
        }
        return d;
    }
    // classical rk4
    let k2 = stage::<T, M>(p, cv, c, s + half, s, &axpy(x, half * h, &k1));
    let k3 = stage::<T, M>(p, cv, c, s + half, s, &axpy(x, half * h, &k2));
    let k4 = stage::<T, M>(p, cv, c, s + T::one(), s, &axpy(x, h, &k3));
    let sixth = h / T::c(6.0);
    for j in 0..MAX_STATE {
        d[j] = sixth * (k1[j] + T::c(2.0) * (k2[j] + k3[j]) + k4[j]);
    }
    d
}

/// One explicit Euler, semi-implicit Euler or RK4 substep of `h` from
/// clock `s`: `x` plus [`step_increment`], rounded once (the time loop adds
/// the increment with [`compensated_add`] instead). Twin of
/// `integrate_step` in `shaders/integrate.wgsl`.
#[inline(always)]
pub fn integrate_step<T: Real, M: Model>(
    integrator: Integrator,
    p: &[T],
    cv: &Curves<T>,
    c: &Ctx<T>,
    x: &State<T>,
    s: T,
) -> State<T> {
    axpy(
        x,
        T::one(),
        &step_increment::<T, M>(integrator, p, cv, c, x, s),
    )
}

/// Compensated (Kahan) state update: `x + d` with the rounding error of every
/// earlier update carried in `comp` and fed back into the next, so that
/// increments far below the rounding of `x` still add up. Returns the new
/// state and the new compensation.
///
/// Why: in f32 a state near 1 has a spacing of 6e-8; an activation that
/// approaches 1 by `(1 − a) h/τ` per substep stops moving once that
/// increment is below half the spacing, and more substeps (smaller
/// increments) stop it earlier (issue 10: a(0.6 s) = 0.99977 at 256
/// substeps vs 0.99999996 in f64). With the compensation the sum of the
/// increments is kept to about one rounding of `x` whatever their size, for
/// every state of every model (activation, fiber or tendon states, a load),
/// at the cost of three additions per state entry and substep. The
/// alternatives fix one model at a time (integrating `1 − a`, an exact
/// exponential update of a first-order law) and none covers a state whose
/// target moves. Twin of `compensated_add` in `shaders/integrate.wgsl`.
#[inline(always)]
pub fn compensated_add<T: Real>(
    x: &State<T>,
    d: &State<T>,
    comp: &State<T>,
) -> (State<T>, State<T>) {
    let mut r = *x;
    let mut c = *comp;
    for j in 0..MAX_STATE {
        // the increment corrected by the error of the last update
        let y = d[j] - comp[j];
        let t = x[j] + y;
        // what the rounding of t lost of y (exactly representable)
        c[j] = (t - x[j]) - y;
        r[j] = t;
    }
    (r, c)
}

/// A recorded channel: the model's, or the engine's length and velocity.
/// Twin of `pick_channel` in `shaders/driver.wgsl`.
#[inline(always)]
fn pick_channel<T: Real>(o: &Outputs<T>, inp: &Inputs<T>, id: usize) -> T {
    match id {
        id if id < MAX_CHANNELS => o.channels[id],
        id if id == MAX_CHANNELS => inp.length,
        _ => inp.velocity,
    }
}

/// A muscle diverged: a non-finite state or force, a force beyond the limit,
/// or a load that dragged the length to zero or below.
#[inline(always)]
fn diverged<T: Real>(x: &State<T>, o: &Outputs<T>, limit: T, c: &Ctx<T>) -> bool {
    let bad_state = x.iter().any(|v| !v.is_finite());
    let collapsed = c.has_load && x[c.ns] <= T::zero();
    bad_state || collapsed || !o.force.is_finite() || o.force.abs() > limit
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
    run_muscle_with::<T, M>(plan, pt, i, &p[..np.max(1)], &|_, x| x, traj)
}

/// Hook applied to the initial state `M::init` returned, given the inputs
/// at t = 0 (the session's dual-number path fixes the tangents of iterative
/// initial solves with it).
pub type InitHook<'a, T> = &'a dyn Fn(&Inputs<T>, State<T>) -> State<T>;

/// As [`run_muscle`], with the parameters `p` given (in storage order)
/// instead of read from the plan's population, and a hook on the initial state.
pub fn run_muscle_with<T: Real, M: Model>(
    plan: &Plan,
    pt: &PlanT<T>,
    i: usize,
    p: &[T],
    init_hook: InitHook<T>,
    traj: &mut [T],
) -> MuscleSummary<T> {
    let pop = plan.pop;
    let given = pop.muscle_init(i).map(|s| s.map(T::c));
    let lp = &pt.length[if pt.length.len() == 1 { 0 } else { i }];
    let dp = &pt.drive[if pt.drive.len() == 1 { 0 } else { i }];
    let cv = Curves {
        slots: pt.slots,
        tables: &pt.tables,
    };
    let h = T::c(plan.h);
    let inv_h = T::one() / h;
    let ld = plan.load_of(i).map(|l| l.cast::<T>());
    let ns = plan.model.info().states.len().min(2);
    let zl = PackedLoad {
        mass: T::one(),
        x0: T::zero(),
        v0: T::zero(),
        force: T::zero(),
        force_after: T::zero(),
        t_step: T::zero(),
        gravity: T::zero(),
        stiffness: T::zero(),
        rest: T::zero(),
        damping: T::zero(),
    };
    let c = Ctx {
        lp,
        dp,
        ld: ld.unwrap_or(zl),
        has_load: ld.is_some(),
        ns,
        h,
        inv_h,
    };
    let dt = T::c(plan.dt);
    let sub = plan.substeps;
    let nch = plan.channels.len();
    let limit = T::c(DIVERGENCE_FACTOR) * M::force_scale(p).abs();

    // initial state and outputs at t = 0 (a load starts at x0, v0)
    let mut x0 = [T::zero(); MAX_STATE];
    x0[ns] = c.ld.x0;
    x0[ns + 1] = c.ld.v0;
    let in0 = inputs_at(&c, cv.tables, T::zero(), T::zero(), &x0);
    let mut x = init_hook(&in0, M::init(p, &cv, &in0, given.as_ref()));
    if c.has_load {
        x[ns] = c.ld.x0;
        x[ns + 1] = c.ld.v0;
    }
    let mut out = M::outputs(p, &cv, &in0, &x);
    let mut inp_out = in0;
    let mut status = STATUS_OK;
    let mut div_step = 0u32;
    if diverged(&x, &out, limit, &c) {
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
    let mut clamped_steps = 0u32;
    let record = |traj: &mut [T], r: usize, o: &Outputs<T>, inp: &Inputs<T>| {
        for (k, &ch) in plan.channels.iter().enumerate() {
            traj[r * nch + k] = pick_channel(o, inp, ch);
        }
    };
    if plan.n_records > 0 {
        record(traj, 0, &out, &inp_out);
    }

    // time loop; the state is updated with a compensated sum
    let mut comp = [T::zero(); MAX_STATE];
    for k in 0..plan.steps {
        if status == STATUS_OK {
            let mut xn = x;
            let mut cn = comp;
            for j in 0..sub {
                let s = T::c((k * sub + j) as f64);
                let d = step_increment::<T, M>(plan.integrator, p, &cv, &c, &xn, s);
                (xn, cn) = compensated_add(&xn, &d, &cn);
            }
            let s1 = T::c(((k + 1) * sub) as f64);
            let in1 = inputs_at(&c, cv.tables, s1, s1, &xn);
            let on = M::outputs(p, &cv, &in1, &xn);
            if diverged(&xn, &on, limit, &c) {
                // freeze at the last good step
                status = STATUS_DIVERGED;
                div_step = k + 1;
            } else {
                x = xn;
                comp = cn;
                out = on;
                inp_out = in1;
                // summaries
                impulse = impulse + T::c(0.5) * dt * (prev_f + out.force);
                if out.force > peak {
                    peak = out.force;
                    t_peak = T::c((k + 1) as f64) * dt;
                }
                prev_f = out.force;
                clamped_steps += M::clamped(p, &cv, &in1, &xn) as u32;
            }
        }
        if plan.n_records > 0 && (k + 1) % plan.every == 0 {
            record(traj, ((k + 1) / plan.every) as usize, &out, &inp_out);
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
        clamped_steps,
    }
}
