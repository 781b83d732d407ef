// the session's gradient driver: the time loop of driver.wgsl on the
// generated tangent functions of the model (model_init_t, model_deriv_t,
// model_force_t: src/trace/gradient.rs, one tangent per varied parameter),
// with the objective and its tangents accumulated in the loop. twin of
// src/session/grad.rs running the model on Dual numbers. under a load the
// length and velocity are the load's state, with its tangents. a dispatch runs time steps k_begin..k_end, as driver.wgsl
// does: the state and its tangents, the last force, the accumulators, the
// status and the step reached are written to gstate at the end and read
// back by the next segment (the GS_* words, trace::gradient::GradWords), so
// a protocol of any length fits llvmpipe's loop limit.

// Config, Inputs and Outputs: shaders/types.wgsl (shared with driver.wgsl);
// NT, DState, DF and their helpers: generated (trace::gradient::helpers)

// the driver's overrides (PipelineKey::constants) come with the prelude
// 0: weighted sse, 1: peak force, 2: impulse, 3: final force
override OBJ_KIND: u32 = 0u;

// Ctx, inputs_at (the length from the path or the load), NS and load_force:
// shaders/integrate.wgsl

// the slope of load-curve slot k at x: a table's segment slope, zero for
// the other modes (constant, exponential, zero); the forward mode's tangent
// of slot_eval (paths.wgsl)
fn slot_slope(k: u32, x: f32) -> f32 {
    let s = cfg.slots[k];
    if (slot_mode(k) == CURVE_TABLE) {
        return curve_lookup(s.y, s.z, x).y;
    }
    return 0.0;
}

// the force and its tangents at clock s in state x
fn force_t(p: Params, c: Ctx, s: f32, s0: f32, x: DState) -> DF {
    return model_force_t(p, inputs_at(c, s, s0, x.v), x.v, x.t, ds_lt(x));
}

// derivative of the whole state and its tangents: the model's, and the load's
fn stage_t(p: Params, c: Ctx, s: f32, s0: f32, x: DState) -> DState {
    let inp = inputs_at(c, s, s0, x.v);
    let lt = ds_lt(x);
    let d = model_deriv_t(p, inp, x.v, x.t, lt);
    if (HAS_LOAD == 0u) {
        return d;
    }
    return ds_load(d, x, model_force_t(p, inp, x.v, x.t, lt), c.ld, s);
}

// one explicit euler, semi-implicit euler or rk4 substep of h from clock s
fn integrate_step_t(p: Params, c: Ctx, x: DState, s: f32) -> DState {
    let h = c.h;
    let k1 = stage_t(p, c, s, s, x);
    if (INTEGRATOR == INTEGRATOR_EULER) {
        return ds_axpy(x, h, k1);
    }
    if (INTEGRATOR == INTEGRATOR_SEMI_IMPLICIT_EULER) {
        return ds_semi(x, h, k1);
    }
    let k2 = stage_t(p, c, s + 0.5, s, ds_axpy(x, 0.5 * h, k1));
    let k3 = stage_t(p, c, s + 0.5, s, ds_axpy(x, 0.5 * h, k2));
    let k4 = stage_t(p, c, s + 1.0, s, ds_axpy(x, h, k3));
    return ds_rk4(x, k1, k2, k3, k4, h / 6.0);
}

// the sse with sample k's term
fn sse_term(acc: DF, f: DF, k: u32) -> DF {
    let e = f.v - tw[k].y;
    let w = tw[k].x;
    return df_lin(acc.v + w * e * e, acc, 1.0, f, 2.0 * w * e);
}

fn finite(v: f32) -> bool {
    return (v - v) == 0.0;
}

fn finite4(v: vec4<f32>) -> bool {
    return all((v - v) == vec4<f32>(0.0));
}

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = cfg.n;
    let i = gid.x;
    if (i >= n) {
        return;
    }
    let p = load_params(i, n);
    let lp = load_path(cfg.len_base, cfg.len_stride, 0u);
    let dp = load_path(cfg.drv_base, cfg.drv_stride, 0u);
    var ld: Load;
    ld.mass = 1.0;
    if (HAS_LOAD != 0u) {
        ld = load_load(cfg.load_base, cfg.load_stride, 0u);
    }
    let c = Ctx(lp, dp, ld, cfg.h, cfg.inv_h);
    let dt = cfg.dt;
    let sub = cfg.substeps;
    let limit = DIVERGENCE_FACTOR * abs(model_force_scale(p));
    var x: DState;
    var f: DF;
    var ok: bool;
    var acc: DF;
    var peak: DF;
    var impulse: DF;
    var prev: DF;
    if (cfg.k_begin == 0u) {
        // initial state and force at t = 0 (a load starts at x0, v0, with
        // no tangent)
        var x0 = vec4<f32>(0.0);
        x0[NS] = ld.x0;
        x0[NS + 1u] = ld.v0;
        let in0 = inputs_at(c, 0.0, 0.0, x0);
        var given = vec4<f32>(0.0);
        if (cfg.has_init != 0u) {
            given = load_init(i, n);
        }
        x = model_init_t(p, in0, given, cfg.has_init != 0u);
        if (HAS_LOAD != 0u) {
            x.v[NS] = ld.x0;
            x.v[NS + 1u] = ld.v0;
        }
        f = force_t(p, c, 0.0, 0.0, x);
        ok = finite4(x.v) && finite(f.v) && abs(f.v) <= limit;
        var zero: DF;
        acc = sse_term(zero, f, 0u);
        peak = f;
        impulse = zero;
        prev = f;
    } else {
        // resume from the previous segment's state and accumulators
        if (gstate[GS_REACHED * n + i] != cfg.k_begin) {
            // the previous segment stopped early: the host sees the shortfall
            return;
        }
        x = gs_get_ds(n, i);
        prev = gs_get_df(GS_PREV, n, i);
        acc = gs_get_df(GS_ACC, n, i);
        peak = gs_get_df(GS_PEAK, n, i);
        impulse = gs_get_df(GS_IMPULSE, n, i);
        ok = gstate[GS_OK * n + i] != 0u;
    }
    // time loop
    var reached = cfg.k_begin;
    for (var k = cfg.k_begin; k < cfg.k_end; k++) {
        if (ok) {
            for (var j = 0u; j < sub; j++) {
                x = integrate_step_t(p, c, x, f32(k * sub + j));
            }
            let s1 = f32((k + 1u) * sub);
            f = force_t(p, c, s1, s1, x);
            ok = finite4(x.v) && finite(f.v) && abs(f.v) <= limit;
            // objective terms
            acc = sse_term(acc, f, k + 1u);
            impulse = df_lin(impulse.v + 0.5 * dt * (prev.v + f.v), impulse, 1.0, prev, 0.5 * dt);
            impulse = df_lin(impulse.v, impulse, 1.0, f, 0.5 * dt);
            if (f.v > peak.v) {
                peak = f;
            }
            prev = f;
        }
        reached = k + 1u;
    }
    // what the next segment resumes from
    gs_put_ds(n, i, x);
    gs_put_df(GS_PREV, n, i, prev);
    gs_put_df(GS_ACC, n, i, acc);
    gs_put_df(GS_PEAK, n, i, peak);
    gs_put_df(GS_IMPULSE, n, i, impulse);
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
        var inf: DF;
        inf.v = bitcast<f32>(0x7f800000u);
        o = inf;
    }
    out_put(i, o);
}
