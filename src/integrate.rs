//! The per-muscle time loop and the integrators, generic over the number
//! type: the CPU twin of `shaders/driver.wgsl` (loop, summaries, divergence)
//! and `shaders/integrate.wgsl` (Euler, RK4). One loop serves a single muscle
//! (`f64`, `f32`, dual numbers) and a block of [`Real::LANES`] muscles in SIMD
//! lanes (`f64x4`, `f32x8`, …): per-lane status, divergence and summaries,
//! a diverged lane frozen by `select` while the others go on.

use crate::model::{
    At, CurveSlot, Curves, Evaluation, Inputs, Model, Outputs, State, DIVERGENCE_FACTOR,
    MAX_CHANNELS, MAX_CURVE_SLOTS, MAX_PARAMS, MAX_STATE,
};
use crate::paths::{
    path_lanes_eval, PackedPath, PathLanes, PATH_PULSE, PATH_PULSE_TRAIN, PATH_STEP,
};
use crate::plan::{PackedLoad, Plan};
use crate::protocol::Integrator;
use crate::real::{Mask, Real, RealScalar, MAX_LANES};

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

/// What a muscle's (or a block of lanes') stages read besides its
/// parameters: its input paths, its load, the substep. Twin of `struct Ctx`
/// in `shaders/integrate.wgsl`.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<T: Real> {
    /// Length path (of each lane).
    pub lp: PathLanes<T>,
    /// Drive path (of each lane).
    pub dp: PathLanes<T>,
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
fn inputs_at<T: Real>(c: &Ctx<T>, tables: &[T::Scalar], s: T, s0: T, x: &State<T>) -> Inputs<T> {
    // a table reads the piece of the substep's midpoint (paths::eval_path_table)
    let mid = s0 + T::c(0.5);
    let (lv, ldot) = path_lanes_eval(&c.lp, tables, T::select(s, s0, c.lp.held), mid, c.inv_h);
    let (drive, _) = path_lanes_eval(&c.dp, tables, T::select(s, s0, c.dp.held), mid, c.inv_h);
    let (length, velocity) = if c.has_load {
        (x[c.ns], x[c.ns + 1])
    } else {
        (lv, ldot)
    };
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
    let applied = T::select(ld.force, ld.force_after, s.cmp_ge(ld.t_step));
    applied + ld.mass * ld.gravity - ld.stiffness * (x - ld.rest) - ld.damping * v
}

/// Derivative of the whole state at clock `s`: the model's, and with a load
/// `dL/dt = v`, `m dv/dt = F_ext − F_muscle` (the model's force alone,
/// [`Model::force`]).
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
    // one evaluation for the derivative and the force
    let e = M::eval(At {
        p,
        cv,
        inp: &inp,
        x,
    });
    let mut d = e.deriv();
    if c.has_load {
        // the load: position, then velocity from the force balance on the mass
        let f = e.force();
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

/// Explicit Euler ([`Scheme::integrator`]).
pub const SCHEME_EULER: u8 = 0;
/// Classical RK4 ([`Scheme::integrator`]).
pub const SCHEME_RK4: u8 = 1;
/// Semi-implicit Euler with a load ([`Scheme::integrator`]; without a load
/// it is explicit Euler).
pub const SCHEME_SEMI_IMPLICIT: u8 = 2;

/// The integrator and the load of a run, resolved once before its time loop
/// (as the WGSL driver has them as its `INTEGRATOR` and `HAS_LOAD` override
/// constants). The stages branch on this loop-invariant value; compiling a
/// time loop per combination (const generics) was tried and multiplied the
/// library's build time, for a branch the CPU predicts perfectly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scheme {
    /// `SCHEME_*` code.
    pub integrator: u8,
    /// A mechanical load is integrated with the muscle.
    pub load: bool,
}

impl Scheme {
    /// The scheme of an integrator with or without a load (semi-implicit
    /// Euler without a load is explicit Euler).
    pub fn new(integrator: Integrator, load: bool) -> Self {
        let integrator = match integrator {
            Integrator::Euler => SCHEME_EULER,
            Integrator::Rk4 => SCHEME_RK4,
            Integrator::SemiImplicitEuler if load => SCHEME_SEMI_IMPLICIT,
            Integrator::SemiImplicitEuler => SCHEME_EULER,
        };
        Scheme { integrator, load }
    }
}

/// The increment of one explicit Euler, semi-implicit Euler or RK4 substep
/// of `h` from clock `s` (the new state is `x` plus it), for the run's
/// [`Scheme`]. Twin of `step_increment` in `shaders/integrate.wgsl`.
#[inline(always)]
pub fn step_increment<T: Real, M: Model>(
    scheme: Scheme,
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
    if scheme.integrator == SCHEME_EULER {
        // explicit euler
        for j in 0..MAX_STATE {
            d[j] = h * k1[j];
        }
        return d;
    }
    if scheme.integrator == SCHEME_SEMI_IMPLICIT {
        // semi-implicit euler: the load's velocity first, its position with the new velocity
        for j in 0..MAX_STATE {
            d[j] = h * k1[j];
        }
        if scheme.load {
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

/// The lanes that diverged: a non-finite state or force, a force beyond the
/// limit, or a load that dragged the length to zero or below.
#[inline(always)]
fn diverged<T: Real>(x: &State<T>, o: &Outputs<T>, limit: T, c: &Ctx<T>) -> T::Mask {
    let mut bad_state = !x[0].is_finite();
    for v in &x[1..] {
        bad_state = bad_state | !v.is_finite();
    }
    let collapsed = <T::Mask as Mask>::splat(c.has_load) & x[c.ns].cmp_le(T::zero());
    bad_state | collapsed | !o.force.is_finite() | o.force.abs().cmp_gt(limit)
}

/// Selects a whole state lane by lane.
#[inline(always)]
fn select_state<T: Real>(f: &State<T>, t: &State<T>, m: T::Mask) -> State<T> {
    std::array::from_fn(|j| T::select(f[j], t[j], m))
}

/// Selects whole outputs lane by lane.
#[inline(always)]
fn select_outputs<T: Real>(f: &Outputs<T>, t: &Outputs<T>, m: T::Mask) -> Outputs<T> {
    Outputs {
        force: T::select(f.force, t.force, m),
        channels: std::array::from_fn(|j| T::select(f.channels[j], t.channels[j], m)),
        state: select_state(&f.state, &t.state, m),
    }
}

/// Selects whole inputs lane by lane.
#[inline(always)]
fn select_inputs<T: Real>(f: &Inputs<T>, t: &Inputs<T>, m: T::Mask) -> Inputs<T> {
    Inputs {
        t: T::select(f.t, t.t, m),
        length: T::select(f.length, t.length, m),
        velocity: T::select(f.velocity, t.velocity, m),
        drive: T::select(f.drive, t.drive, m),
    }
}

/// Runs muscle `i` of the plan in precision `T`; writes its trajectory
/// `[record][channel]` into `traj` (length `n_records × channels`).
/// Twin of `main` in `shaders/driver.wgsl`.
pub fn run_muscle<T: RealScalar, M: Model>(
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
    run_muscle_with::<T, M>(plan, pt, i, &p[..np.max(1)], traj)
}

/// As [`run_muscle`], with the parameters `p` given (in storage order)
/// instead of read from the plan's population.
pub fn run_muscle_with<T: RealScalar, M: Model>(
    plan: &Plan,
    pt: &PlanT<T>,
    i: usize,
    p: &[T],
    traj: &mut [T],
) -> MuscleSummary<T> {
    let mut out = [MuscleSummary::<T>::zeroed(); 1];
    run_lanes::<T, M>(plan, pt, &[i], p, traj, &mut out);
    out[0]
}

/// Runs the muscles `idx` (`1 ..= T::LANES` of them) of the plan at once, one
/// per lane of `T` (a short block is padded with copies of its last
/// muscle, whose results are discarded); writes muscle `idx[l]`'s summary
/// to `out[l]` and its trajectory `[record][channel]` to
/// `traj[l * per .. (l + 1) * per]`, `per = n_records × channels`.
pub fn run_block<T: Real, M: Model>(
    plan: &Plan,
    pt: &PlanT<T::Scalar>,
    idx: &[usize],
    traj: &mut [T::Scalar],
    out: &mut [MuscleSummary<T::Scalar>],
) {
    let pop = plan.pop;
    let np = pop.params().len();
    let lanes = lane_indices::<T>(idx);
    let mut p = [T::zero(); MAX_PARAMS];
    for (k, col) in pop.params().iter().enumerate() {
        p[k] = T::from_fn(|l| <T::Scalar as Real>::c(col[lanes[l]]));
    }
    run_lanes::<T, M>(plan, pt, idx, &p[..np.max(1)], traj, out);
}

/// The muscle of each lane: `idx`, padded with its last entry.
#[inline(always)]
fn lane_indices<T: Real>(idx: &[usize]) -> [usize; MAX_LANES] {
    debug_assert!(!idx.is_empty() && idx.len() <= T::LANES);
    std::array::from_fn(|l| idx[l.min(idx.len() - 1)])
}

impl<T: RealScalar> MuscleSummary<T> {
    /// A zero summary (filled in by the time loop).
    pub fn zeroed() -> Self {
        MuscleSummary {
            peak_force: T::zero(),
            time_of_peak: T::zero(),
            final_force: T::zero(),
            impulse: T::zero(),
            final_state: [T::zero(); MAX_STATE],
            status: STATUS_OK,
            step: 0,
            clamped_steps: 0,
        }
    }
}

/// The time loop for the muscles `idx` in the lanes of `T`, with parameters
/// `p` (lane-packed, storage order), the run's [`Scheme`] resolved once.
/// See [`run_block`] for the layout of `traj` and `out`.
#[allow(clippy::too_many_arguments)]
fn run_lanes<T: Real, M: Model>(
    plan: &Plan,
    pt: &PlanT<T::Scalar>,
    idx: &[usize],
    p: &[T],
    traj: &mut [T::Scalar],
    out_sum: &mut [MuscleSummary<T::Scalar>],
) {
    let pop = plan.pop;
    let nl = idx.len();
    let lanes = lane_indices::<T>(idx);
    let lane_of = |l: usize| lanes[l];
    let given_lanes: [Option<State<f64>>; MAX_LANES] = std::array::from_fn(|l| {
        if l < T::LANES {
            pop.muscle_init(lane_of(l))
        } else {
            None
        }
    });
    let given = given_lanes[0].map(|_| {
        std::array::from_fn(|q| {
            T::from_fn(|l| <T::Scalar as Real>::c(given_lanes[l].map_or(0.0, |g| g[q])))
        })
    });
    let lps: [&PackedPath<f64>; MAX_LANES] = std::array::from_fn(|l| plan.length_of(lane_of(l)));
    let dps: [&PackedPath<f64>; MAX_LANES] = std::array::from_fn(|l| plan.drive_of(lane_of(l)));
    let lp = PathLanes::<T>::pack(&lps[..T::LANES], held_kind);
    let dp = PathLanes::<T>::pack(&dps[..T::LANES], held_kind);
    let cv = Curves {
        slots: pt.slots.map(|s| CurveSlot {
            mode: s.mode,
            off: s.off,
            len: s.len,
            value: T::splat(s.value),
        }),
        tables: &pt.tables,
    };
    let h = T::c(plan.h);
    let inv_h = T::one() / h;
    let has_load = plan.load_of(0).is_some();
    let scheme = Scheme::new(plan.integrator, has_load);
    let field = |f: fn(&PackedLoad<f64>) -> f64, dflt: f64| {
        T::from_fn(|l| <T::Scalar as Real>::c(plan.load_of(lane_of(l)).map_or(dflt, f)))
    };
    let ld = PackedLoad {
        mass: field(|l| l.mass, 1.0),
        x0: field(|l| l.x0, 0.0),
        v0: field(|l| l.v0, 0.0),
        force: field(|l| l.force, 0.0),
        force_after: field(|l| l.force_after, 0.0),
        t_step: field(|l| l.t_step, 0.0),
        gravity: field(|l| l.gravity, 0.0),
        stiffness: field(|l| l.stiffness, 0.0),
        rest: field(|l| l.rest, 0.0),
        damping: field(|l| l.damping, 0.0),
    };
    let ns = plan.model.info().states.len().min(2);
    let c = Ctx {
        lp,
        dp,
        ld,
        has_load,
        ns,
        h,
        inv_h,
    };
    let dt = T::c(plan.dt);
    let sub = plan.substeps;
    let nch = plan.channels.len();
    let per = plan.n_records as usize * nch;
    let limit = T::c(DIVERGENCE_FACTOR) * M::force_scale(p).abs();

    // initial state and outputs at t = 0 (a load starts at x0, v0)
    let mut x0 = [T::zero(); MAX_STATE];
    x0[ns] = c.ld.x0;
    x0[ns + 1] = c.ld.v0;
    let in0 = inputs_at(&c, cv.tables, T::zero(), T::zero(), &x0);
    let mut x = M::init(p, &cv, &in0, given.as_ref());
    if c.has_load {
        x[ns] = c.ld.x0;
        x[ns + 1] = c.ld.v0;
    }
    let mut out = M::outputs(p, &cv, &in0, &x);
    let mut inp_out = in0;
    let mut status = [STATUS_OK; MAX_LANES];
    let mut div_step = [0u32; MAX_LANES];
    // the lanes still running
    let mut ok = <T::Mask as Mask>::splat(true);
    let bad0 = diverged(&x, &out, limit, &c);
    if bad0.any() {
        // the start itself is not finite: flag and report zeros
        for (l, st) in status.iter_mut().enumerate().take(T::LANES) {
            if bad0.lane(l) {
                *st = STATUS_DIVERGED;
            }
        }
        let zero_out = Outputs {
            force: T::zero(),
            channels: [T::zero(); MAX_CHANNELS],
            state: [T::zero(); MAX_STATE],
        };
        x = select_state(&x, &[T::zero(); MAX_STATE], bad0);
        out = select_outputs(&out, &zero_out, bad0);
        ok = !bad0;
    }
    let mut peak = out.force;
    let mut t_peak = T::zero();
    let mut impulse = T::zero();
    let mut prev_f = out.force;
    let mut clamped_steps = [0u32; MAX_LANES];
    let record = |traj: &mut [T::Scalar], r: usize, o: &Outputs<T>, inp: &Inputs<T>| {
        for (k, &ch) in plan.channels.iter().enumerate() {
            let v = pick_channel(o, inp, ch);
            for l in 0..nl {
                traj[l * per + r * nch + k] = v.extract(l);
            }
        }
    };
    if plan.n_records > 0 {
        record(traj, 0, &out, &inp_out);
    }

    // time loop; the state is updated with a compensated sum (a model
    // without states and without a load has nothing to integrate: its
    // substeps would only evaluate the inputs and a zero derivative)
    let integrated = has_load || !M::info().states.is_empty();
    let mut comp = [T::zero(); MAX_STATE];
    for k in 0..plan.steps {
        if ok.any() {
            let mut xn = x;
            let mut cn = comp;
            for j in 0..if integrated { sub } else { 0 } {
                let s = T::c((k * sub + j) as f64);
                let d = step_increment::<T, M>(scheme, p, &cv, &c, &xn, s);
                (xn, cn) = compensated_add(&xn, &d, &cn);
            }
            let s1 = T::c(((k + 1) * sub) as f64);
            let in1 = inputs_at(&c, cv.tables, s1, s1, &xn);
            let en = M::eval(At {
                p,
                cv: &cv,
                inp: &in1,
                x: &xn,
            });
            let on = en.outputs();
            let bad = diverged(&xn, &on, limit, &c) & ok;
            if bad.any() {
                // freeze these lanes at their last good step
                for l in 0..T::LANES {
                    if bad.lane(l) {
                        status[l] = STATUS_DIVERGED;
                        div_step[l] = k + 1;
                    }
                }
                ok = ok & !bad;
            }
            x = select_state(&x, &xn, ok);
            comp = select_state(&comp, &cn, ok);
            out = select_outputs(&out, &on, ok);
            inp_out = select_inputs(&inp_out, &in1, ok);
            // summaries
            impulse = T::select(impulse, impulse + T::c(0.5) * dt * (prev_f + out.force), ok);
            let new_peak = ok & out.force.cmp_gt(peak);
            peak = T::select(peak, out.force, new_peak);
            t_peak = T::select(t_peak, T::c((k + 1) as f64) * dt, new_peak);
            prev_f = T::select(prev_f, out.force, ok);
            let cl = en.clamped() & ok;
            if cl.any() {
                for (l, n) in clamped_steps.iter_mut().enumerate().take(T::LANES) {
                    *n += cl.lane(l) as u32;
                }
            }
        }
        if plan.n_records > 0 && (k + 1) % plan.every == 0 {
            record(traj, ((k + 1) / plan.every) as usize, &out, &inp_out);
        }
    }
    for (l, o) in out_sum.iter_mut().enumerate().take(nl) {
        *o = MuscleSummary {
            peak_force: peak.extract(l),
            time_of_peak: t_peak.extract(l),
            final_force: prev_f.extract(l),
            impulse: impulse.extract(l),
            final_state: out.state.map(|v| v.extract(l)),
            status: status[l],
            step: div_step[l],
            clamped_steps: clamped_steps[l],
        };
    }
}
