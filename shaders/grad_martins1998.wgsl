// dual-number twin of martins1998 for the session's gradients: the time loop
// of driver.wgsl and the functions of martins1998.wgsl on dual numbers
// (value + vec4 of tangents, one per varied parameter), with the objective
// and its gradient accumulated in the loop. twin of src/session/grad.rs
// running src/models/martins1998.rs on Dual<4>. prescribed length only.
// a dispatch runs time steps k_begin..k_end, as driver.wgsl does: the dual
// state, the last force, the accumulators, the status and the step reached
// are written to gstate at the end and read back by the next segment
// (GS_* words, session::gpu::gstate), so long protocols fit the loop limit.

// Config, Inputs and Outputs: shaders/types.wgsl (shared with driver.wgsl)

// the driver's overrides (PipelineKey::constants) come with the prelude
// 0: weighted sse, 1: peak force, 2: impulse, 3: final force
override OBJ_KIND: u32 = 0u;
// parameter index of tangent 0..3 (255: unused)
override GRAD_0: u32 = 255u;
override GRAD_1: u32 = 255u;
override GRAD_2: u32 = 255u;
override GRAD_3: u32 = 255u;

// the bindings (cfg, params, init, paths, tables, tw, out, gstate) are
// generated from session::gpu::GRAD_BINDINGS, the GS_* words from
// session::gpu::gstate

// a dual number: value and tangents
struct D {
    v: f32,
    d: vec4<f32>,
}

fn dc(v: f32) -> D {
    return D(v, vec4<f32>(0.0));
}
fn dadd(a: D, b: D) -> D {
    return D(a.v + b.v, a.d + b.d);
}
fn dsub(a: D, b: D) -> D {
    return D(a.v - b.v, a.d - b.d);
}
fn dmul(a: D, b: D) -> D {
    return D(a.v * b.v, a.d * b.v + b.d * a.v);
}
fn dscale(a: D, s: f32) -> D {
    return D(a.v * s, a.d * s);
}
// quotient; callers guard the denominator like the f32 code does
fn ddiv(a: D, b: D) -> D {
    let q = a.v / b.v;
    return D(q, (a.d - q * b.d) / b.v);
}
fn dexp(a: D) -> D {
    let e = exp(a.v);
    return D(e, e * a.d);
}
fn dlog(a: D) -> D {
    return D(log(a.v), a.d / a.v);
}
fn datan(a: D) -> D {
    return D(atan(a.v), a.d / (1.0 + a.v * a.v));
}
fn dtan(a: D) -> D {
    let t = tan(a.v);
    return D(t, (1.0 + t * t) * a.d);
}
// expm1 of paths.wgsl, derivative exp(x)
fn dexpm1(a: D) -> D {
    return D(expm1(a.v), exp(a.v) * a.d);
}
fn dselect(f: D, t: D, cond: bool) -> D {
    return D(select(f.v, t.v, cond), select(f.d, t.d, cond));
}
fn dclamp(a: D, lo: f32, hi: f32) -> D {
    return dselect(dselect(a, dc(hi), a.v > hi), dc(lo), a.v < lo);
}
fn dmaxc(a: D, lo: f32) -> D {
    return dselect(a, dc(lo), lo > a.v);
}

// the tangent seed of parameter k
fn seed(k: u32) -> vec4<f32> {
    return vec4<f32>(
        select(0.0, 1.0, GRAD_0 == k),
        select(0.0, 1.0, GRAD_1 == k),
        select(0.0, 1.0, GRAD_2 == k),
        select(0.0, 1.0, GRAD_3 == k),
    );
}

// the differentiated parameters (k_d, alpha_d stay f32)
struct DParams {
    f0: D,
    l0: D,
    c: D,
    a: D,
    tau_rise: D,
    tau_fall: D,
    a_min: D,
    k_d: f32,
    alpha_d: f32,
}

fn dual_params(p: Params) -> DParams {
    return DParams(
        D(p.f0, seed(0u)),
        D(p.l0, seed(1u)),
        D(p.c, seed(2u)),
        D(p.a, seed(3u)),
        D(p.tau_rise, seed(4u)),
        D(p.tau_fall, seed(5u)),
        D(p.a_min, seed(6u)),
        p.k_d,
        p.alpha_d,
    );
}

// active force-length, zero outside [0.5, 1.5]
fn martins_fl_d(lam_ce: D) -> D {
    let d = dsub(lam_ce, dc(1.0));
    // zero outside [0.5, 1.5]
    return dselect(dc(0.0), dsub(dc(1.0), dscale(dmul(d, d), 4.0)), lam_ce.v >= 0.5 && lam_ce.v <= 1.5);
}

// force-velocity, lengthening > 0
fn martins_fv_d(lam_dot: D) -> D {
    // plateau above the fastest lengthening rate
    let hi = 1.0 + FRAC_PI_4 / ATAN5;
    let mid = dadd(dc(1.0), dscale(datan(dscale(lam_dot, 0.5)), 1.0 / ATAN5));
    return dselect(dselect(mid, dc(hi), lam_dot.v > LAMBDA_DOT_MAX), dc(0.0), lam_dot.v < LAMBDA_DOT_MIN);
}

// passive parallel element
fn martins_fpe_d(lam_f: D, c: D, a: D) -> D {
    let d = dsub(lam_f, dc(1.0));
    let v = dscale(dmul(dmul(dmul(c, a), d), dexp(dmul(c, dmul(d, d)))), 2.0);
    return dselect(dc(0.0), v, lam_f.v > 1.0);
}

// series element of the stretch e_se = (L - l_ce)/L0
fn martins_fse_d(e_se: D) -> D {
    return dselect(dc(0.0), dscale(dexpm1(dscale(e_se, 100.0)), 0.1), e_se.v >= 0.0);
}

// ce strain rate from the ce-se force balance (f_v inverted)
fn martins_ce_rate_d(f_se: D, af_l: D, e_se: D, lam_f_dot: D) -> D {
    // y capped where f_v plateaus, so tan stays finite
    let y_max = 1.0 + FRAC_PI_4 / ATAN5;
    let y = dclamp(ddiv(f_se, dmaxc(af_l, ACTIVE_EPS)), 0.0, y_max);
    let rate = dclamp(dscale(dtan(dscale(dsub(y, dc(1.0)), ATAN5)), 2.0), LAMBDA_DOT_MIN, LAMBDA_DOT_MAX);
    // no active capacity: lengthen at the clamp if taut, else follow L
    let passive = dselect(lam_f_dot, dc(LAMBDA_DOT_MAX), e_se.v > 0.0);
    return dselect(passive, rate, af_l.v > ACTIVE_EPS);
}

// pandy-zajac activation rate
fn martins_activation_rate_d(u: f32, a: D, tau_rise: D, tau_fall: D, a_min: D) -> D {
    let rise = ddiv(dscale(dsub(dc(1.0), a), u), tau_rise);
    let fall = ddiv(dscale(dsub(a_min, a), 1.0 - u), tau_fall);
    return dadd(rise, fall);
}

// dual state: activation and series stretch
struct DState {
    a: D,
    e: D,
}

fn daxpy(x: DState, h: f32, k: DState) -> DState {
    return DState(dadd(x.a, dscale(k.a, h)), dadd(x.e, dscale(k.e, h)));
}

fn model_init_d(p: DParams, inp: Inputs) -> DState {
    // steady activation for the excitation at t = 0
    let u = clamp(inp.drive, 0.0, 1.0);
    let num = dadd(ddiv(dc(u), p.tau_rise), ddiv(dscale(p.a_min, 1.0 - u), p.tau_fall));
    let den = dadd(ddiv(dc(u), p.tau_rise), ddiv(dc(1.0 - u), p.tau_fall));
    let a = ddiv(num, den);
    // isometric equilibrium by bisection on the values, as model_init
    let lam_f = ddiv(dc(inp.length), p.l0);
    var lo = 0.0;
    var hi = log(1.0 + 10.0 * a.v) / 100.0;
    for (var it = 0u; it < INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let g = martins_fse(mid) - a.v * martins_fl(lam_f.v - mid);
        if (g > 0.0) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let e = 0.5 * (lo + hi);
    // tangents by the implicit function theorem: de = -g_p / g_e
    let g = dsub(martins_fse_d(dc(e)), dmul(a, martins_fl_d(dsub(lam_f, dc(e)))));
    let lam_ce = lam_f.v - e;
    let fl_slope = select(0.0, -8.0 * (lam_ce - 1.0), lam_ce >= 0.5 && lam_ce <= 1.5);
    let fse_slope = select(0.0, 10.0 * exp(100.0 * e), e >= 0.0);
    let g_e = fse_slope + a.v * fl_slope;
    let safe = select(g_e, 1.0, abs(g_e) < 1e-30);
    return DState(a, D(e, select(-g.d / safe, vec4<f32>(0.0), abs(g_e) < 1e-30)));
}

fn model_deriv_d(p: DParams, inp: Inputs, x: DState) -> DState {
    // activation dynamics
    let u = clamp(inp.drive, 0.0, 1.0);
    let a_dot = martins_activation_rate_d(u, x.a, p.tau_rise, p.tau_fall, p.a_min);
    // strains
    let lam_f = ddiv(dc(inp.length), p.l0);
    let lam_f_dot = ddiv(dc(inp.velocity), p.l0);
    let lam_ce = dsub(lam_f, x.e);
    // ce rate from the ce-se force balance
    let f_se = martins_fse_d(x.e);
    let af_l = dmul(x.a, martins_fl_d(lam_ce));
    let lam_ce_dot = martins_ce_rate_d(f_se, af_l, x.e, lam_f_dot);
    // series stretch rate
    return DState(a_dot, dsub(lam_f_dot, lam_ce_dot));
}

// total force at the ends (the force of model_outputs)
fn model_force_d(p: DParams, inp: Inputs, x: DState) -> D {
    let lam_f = ddiv(dc(inp.length), p.l0);
    let f_pe = dmul(p.f0, martins_fpe_d(lam_f, p.c, p.a));
    let f_se = dmul(p.f0, martins_fse_d(x.e));
    let f_d = martins_damper(inp.velocity, p.k_d, p.alpha_d);
    return dadd(dadd(f_pe, f_se), dc(f_d));
}

// step, pulse and pulse train are held at the start of each substep
fn held_kind(kind: u32) -> bool {
    return kind == PATH_STEP || kind == PATH_PULSE || kind == PATH_PULSE_TRAIN;
}

// inputs at clock s of the substep starting at s0 (prescribed length)
fn inputs_at(lp: PackedPath, dp: PackedPath, s: f32, s0: f32) -> Inputs {
    let lv = eval_path(lp, select(s, s0, held_kind(lp.kind)), s0 + 0.5, cfg.inv_h, LEN_KIND);
    let dv = eval_path(dp, select(s, s0, held_kind(dp.kind)), s0 + 0.5, cfg.inv_h, DRV_KIND);
    return Inputs(s * cfg.h, lv.x, lv.y, dv.x);
}

// one explicit euler or rk4 substep of h from clock s
fn integrate_step_d(p: DParams, lp: PackedPath, dp: PackedPath, x: DState, s: f32) -> DState {
    let h = cfg.h;
    let k1 = model_deriv_d(p, inputs_at(lp, dp, s, s), x);
    if (INTEGRATOR != INTEGRATOR_RK4) {
        // explicit euler (semi-implicit is the same without a load)
        return daxpy(x, h, k1);
    }
    // classical rk4
    let k2 = model_deriv_d(p, inputs_at(lp, dp, s + 0.5, s), daxpy(x, 0.5 * h, k1));
    let k3 = model_deriv_d(p, inputs_at(lp, dp, s + 0.5, s), daxpy(x, 0.5 * h, k2));
    let k4 = model_deriv_d(p, inputs_at(lp, dp, s + 1.0, s), daxpy(x, h, k3));
    let sixth = h / 6.0;
    let ka = dadd(dadd(k1.a, dscale(dadd(k2.a, k3.a), 2.0)), k4.a);
    let ke = dadd(dadd(k1.e, dscale(dadd(k2.e, k3.e), 2.0)), k4.e);
    return DState(dadd(x.a, dscale(ka, sixth)), dadd(x.e, dscale(ke, sixth)));
}

// the sse term of sample k
fn sse_term(acc: D, f: D, k: u32) -> D {
    let e = f.v - tw[k].y;
    let w = tw[k].x;
    return D(acc.v + w * e * e, acc.d + (2.0 * w * e) * f.d);
}

fn finite(v: f32) -> bool {
    return (v - v) == 0.0;
}

// dual number w..w+4 of candidate i of n in gstate (word w at w * n + i)
fn gs_get(w: u32, n: u32, i: u32) -> D {
    return D(
        bitcast<f32>(gstate[w * n + i]),
        bitcast<vec4<f32>>(vec4<u32>(
            gstate[(w + 1u) * n + i],
            gstate[(w + 2u) * n + i],
            gstate[(w + 3u) * n + i],
            gstate[(w + 4u) * n + i],
        )),
    );
}
fn gs_put(w: u32, n: u32, i: u32, v: D) {
    let b = bitcast<vec4<u32>>(v.d);
    gstate[w * n + i] = bitcast<u32>(v.v);
    gstate[(w + 1u) * n + i] = b.x;
    gstate[(w + 2u) * n + i] = b.y;
    gstate[(w + 3u) * n + i] = b.z;
    gstate[(w + 4u) * n + i] = b.w;
}

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = cfg.n;
    let i = gid.x;
    if (i >= n) {
        return;
    }
    // this candidate's parameters, seeded
    let p = dual_params(load_params(i, n));
    let lp = load_path(cfg.len_base, cfg.len_stride, 0u);
    let dp = load_path(cfg.drv_base, cfg.drv_stride, 0u);
    let dt = cfg.dt;
    let sub = cfg.substeps;
    let limit = DIVERGENCE_FACTOR * abs(p.f0.v);
    var x: DState;
    var f: D;
    var ok: bool;
    var acc: D;
    var peak: D;
    var impulse: D;
    var prev: D;
    if (cfg.k_begin == 0u) {
        // initial state and force at t = 0
        let in0 = inputs_at(lp, dp, 0.0, 0.0);
        x = model_init_d(p, in0);
        f = model_force_d(p, in0, x);
        ok = finite(x.a.v) && finite(x.e.v) && finite(f.v) && abs(f.v) <= limit;
        acc = sse_term(dc(0.0), f, 0u);
        peak = f;
        impulse = dc(0.0);
        prev = f;
    } else {
        // resume from the previous segment's dual state and accumulators
        if (gstate[GS_REACHED * n + i] != cfg.k_begin) {
            // the previous segment stopped early: the host sees the shortfall
            return;
        }
        x = DState(gs_get(GS_A, n, i), gs_get(GS_E, n, i));
        prev = gs_get(GS_PREV, n, i);
        acc = gs_get(GS_ACC, n, i);
        peak = gs_get(GS_PEAK, n, i);
        impulse = gs_get(GS_IMPULSE, n, i);
        ok = gstate[GS_OK * n + i] != 0u;
    }
    // time loop
    var reached = cfg.k_begin;
    for (var k = cfg.k_begin; k < cfg.k_end; k++) {
        if (ok) {
            for (var j = 0u; j < sub; j++) {
                x = integrate_step_d(p, lp, dp, x, f32(k * sub + j));
            }
            let s1 = f32((k + 1u) * sub);
            f = model_force_d(p, inputs_at(lp, dp, s1, s1), x);
            ok = finite(x.a.v) && finite(x.e.v) && finite(f.v) && abs(f.v) <= limit;
            // objective terms
            acc = sse_term(acc, f, k + 1u);
            impulse = dadd(impulse, dscale(dadd(prev, f), 0.5 * dt));
            peak = dselect(peak, f, f.v > peak.v);
            prev = f;
        }
        reached = k + 1u;
    }
    // what the next segment resumes from
    gs_put(GS_A, n, i, x.a);
    gs_put(GS_E, n, i, x.e);
    gs_put(GS_PREV, n, i, prev);
    gs_put(GS_ACC, n, i, acc);
    gs_put(GS_PEAK, n, i, peak);
    gs_put(GS_IMPULSE, n, i, impulse);
    gstate[GS_OK * n + i] = select(0u, 1u, ok);
    gstate[GS_REACHED * n + i] = reached;
    // the objective so far (the last segment's is the answer)
    var o = acc;
    if (OBJ_KIND == 1u) {
        o = peak;
    } else if (OBJ_KIND == 2u) {
        o = impulse;
    } else if (OBJ_KIND == 3u) {
        o = prev;
    }
    // a diverged candidate scores +inf, gradient 0
    if (!ok || !finite(o.v)) {
        o = D(bitcast<f32>(0x7f800000u), vec4<f32>(0.0));
    }
    out[i * 5u + 0u] = o.v;
    out[i * 5u + 1u] = o.d.x;
    out[i * 5u + 2u] = o.d.y;
    out[i * 5u + 3u] = o.d.z;
    out[i * 5u + 4u] = o.d.w;
}
