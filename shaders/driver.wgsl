// the per-muscle time loop: twin of run_muscle in src/integrate.rs.
// one invocation = one muscle; a dispatch runs time steps k_begin..k_end
// with the state in registers; summaries accumulate in registers and are
// written at the end of the dispatch, together with the integrator state,
// so the next dispatch resumes where this one stopped (the host splits long
// runs into such segments: llvmpipe ends every loop of an invocation after
// 65 535 iterations in all); trajectories are written at the recording
// stride only.

// Config, Inputs and Outputs: shaders/types.wgsl

// the overrides (PipelineKey::constants), the bindings (shader::DRIVER_BINDINGS),
// the summary words SUM_* and load_load are generated into the prelude

fn all_finite(x: vec4<f32>) -> bool {
    // x - x is 0 for finite x and nan otherwise
    let d = x - x;
    return all(d == vec4<f32>(0.0));
}

// non-finite state or force, force beyond the limit, or a load that
// dragged the length to zero or below
fn diverged(x: vec4<f32>, o: Outputs, limit: f32) -> bool {
    let f = o.force;
    let collapsed = HAS_LOAD != 0u && x[NS] <= 0.0;
    return !all_finite(x) || collapsed || !((f - f) == 0.0) || abs(f) > limit;
}

// a recorded channel: the model's, or the engine's length and velocity,
// by selects over constant indices so the outputs stay in registers
// (a dynamic index would spill them to memory)
fn pick_channel(o: Outputs, inp: Inputs, id: u32) -> f32 {
    var v = o.ch[0];
    for (var c = 1u; c < MAX_CHANNELS; c++) {
        v = select(v, o.ch[c], id == c);
    }
    v = select(v, inp.length, id == MAX_CHANNELS);
    v = select(v, inp.velocity, id == MAX_CHANNELS + 1u);
    return v;
}

fn record(r: u32, o: Outputs, inp: Inputs, i: u32) {
    for (var c = 0u; c < cfg.n_channels; c++) {
        let id = cfg.channels[c / 4u][c % 4u];
        traj[(r * cfg.n_channels + c) * cfg.n + i] = pick_channel(o, inp, id);
    }
}

// summary words of muscle i of n (word w at w * n + i)
fn sum_get(w: u32, n: u32, i: u32) -> u32 {
    return summary[w * n + i];
}
fn sum_get4(w: u32, n: u32, i: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(vec4<u32>(
        summary[w * n + i],
        summary[(w + 1u) * n + i],
        summary[(w + 2u) * n + i],
        summary[(w + 3u) * n + i],
    ));
}
fn sum_put(w: u32, n: u32, i: u32, v: u32) {
    summary[w * n + i] = v;
}
fn sum_put4(w: u32, n: u32, i: u32, v: vec4<f32>) {
    let b = bitcast<vec4<u32>>(v);
    summary[w * n + i] = b.x;
    summary[(w + 1u) * n + i] = b.y;
    summary[(w + 2u) * n + i] = b.z;
    summary[(w + 3u) * n + i] = b.w;
}

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    let n = cfg.n;
    if (i >= n) {
        return;
    }
    // unpack this muscle's parameters (generated with constant indices: p stays in registers)
    let p = load_params(i, n);
    let lp = load_path(cfg.len_base, cfg.len_stride, select(0u, i, cfg.len_stride > 1u));
    let dp = load_path(cfg.drv_base, cfg.drv_stride, select(0u, i, cfg.drv_stride > 1u));
    var ld: Load;
    ld.mass = 1.0;
    if (HAS_LOAD != 0u) {
        ld = load_load(cfg.load_base, cfg.load_stride, select(0u, i, cfg.load_stride > 1u));
    }
    let c = Ctx(lp, dp, ld, cfg.h, cfg.inv_h);
    let dt = cfg.dt;
    let sub = cfg.substeps;
    let limit = DIVERGENCE_FACTOR * abs(model_force_scale(p));

    var x = vec4<f32>(0.0);
    // compensation of the state's sum (compensated_add), carried across segments
    var comp = vec4<f32>(0.0);
    var out: Outputs;
    var inp_out: Inputs;
    var status = STATUS_OK;
    var div_step = 0u;
    var peak = 0.0;
    var t_peak = 0.0;
    var impulse = 0.0;
    var prev_f = 0.0;
    var reached = 0u;
    // steps whose state has the model's algebraic solve on a bound (model_clamped)
    var clamped_steps = 0u;
    if (cfg.k_begin == 0u) {
        // initial state and outputs at t = 0 (a load starts at x0, v0)
        var x0 = vec4<f32>(0.0);
        x0[NS] = c.ld.x0;
        x0[NS + 1u] = c.ld.v0;
        let in0 = inputs_at(c, 0.0, 0.0, x0);
        var given = vec4<f32>(0.0);
        if (cfg.has_init != 0u) {
            given = load_init(i, n);
        }
        x = model_init(p, in0, given, cfg.has_init != 0u);
        if (HAS_LOAD != 0u) {
            x[NS] = c.ld.x0;
            x[NS + 1u] = c.ld.v0;
        }
        model_reset(p);
        out = model_outputs(p, in0, x);
        inp_out = in0;
        if (diverged(x, out, limit)) {
            // the start itself is not finite: flag and report zeros
            status = STATUS_DIVERGED;
            x = vec4<f32>(0.0);
            out.force = 0.0;
            out.ch = array<f32, MAX_CHANNELS>();
            out.state = x;
        }
        peak = out.force;
        prev_f = out.force;
        if (cfg.n_records > 0u) {
            record(0u, out, inp_out, i);
        }
    } else {
        // resume from the previous segment's summary and integrator state
        peak = bitcast<f32>(sum_get(SUM_PEAK, n, i));
        t_peak = bitcast<f32>(sum_get(SUM_T_PEAK, n, i));
        prev_f = bitcast<f32>(sum_get(SUM_FINAL_FORCE, n, i));
        impulse = bitcast<f32>(sum_get(SUM_IMPULSE, n, i));
        status = sum_get(SUM_STATUS, n, i);
        div_step = sum_get(SUM_DIV_STEP, n, i);
        x = sum_get4(SUM_X, n, i);
        reached = sum_get(SUM_REACHED, n, i);
        comp = sum_get4(SUM_COMP, n, i);
        clamped_steps = sum_get(SUM_CLAMPED, n, i);
        if (reached != cfg.k_begin) {
            // the previous segment stopped early: leave everything as it is,
            // the host sees the shortfall and reports it
            return;
        }
        // outputs at the last good step, exactly as that step computed them
        var k_last = cfg.k_begin;
        if (status != STATUS_OK) {
            k_last = max(div_step, 1u) - 1u;
        }
        let sl = f32(k_last * sub);
        inp_out = inputs_at(c, sl, sl, x);
        model_reset(p);
        out = model_outputs(p, inp_out, x);
        if (status != STATUS_OK && div_step == 0u) {
            out.force = 0.0;
            out.ch = array<f32, MAX_CHANNELS>();
            out.state = x;
        }
    }

    // time loop; the state is updated with a compensated sum
    for (var k = cfg.k_begin; k < cfg.k_end; k++) {
        if (status == STATUS_OK) {
            var xn = x;
            var cn = comp;
            for (var j = 0u; j < sub; j++) {
                let s = f32(k * sub + j);
                let r = compensated_add(xn, step_increment(p, c, xn, s), cn, cfg.one);
                xn = r.x;
                cn = r.c;
            }
            let s1 = f32((k + 1u) * sub);
            let in1 = inputs_at(c, s1, s1, xn);
            // the model's held scratch (millard2012's warm starts) set anew before every step's
            // outputs: the step after them starts from what they leave, so the values of a run
            // are the same however its time segments fall (a resumed segment sets it here too)
            model_reset(p);
            let on = model_outputs(p, in1, xn);
            if (diverged(xn, on, limit)) {
                // freeze at the last good step
                status = STATUS_DIVERGED;
                div_step = k + 1u;
            } else {
                x = xn;
                comp = cn;
                out = on;
                inp_out = in1;
                // summaries
                impulse = impulse + 0.5 * dt * (prev_f + out.force);
                if (out.force > peak) {
                    peak = out.force;
                    t_peak = f32(k + 1u) * dt;
                }
                prev_f = out.force;
                clamped_steps += select(0u, 1u, model_clamped(p, in1, xn));
            }
        }
        if (cfg.n_records > 0u && (k + 1u) % cfg.every == 0u) {
            record((k + 1u) / cfg.every, out, inp_out, i);
        }
        reached = k + 1u;
    }

    // write the summary and the state the next segment resumes from
    sum_put(SUM_PEAK, n, i, bitcast<u32>(peak));
    sum_put(SUM_T_PEAK, n, i, bitcast<u32>(t_peak));
    sum_put(SUM_FINAL_FORCE, n, i, bitcast<u32>(prev_f));
    sum_put(SUM_IMPULSE, n, i, bitcast<u32>(impulse));
    sum_put4(SUM_STATE, n, i, out.state);
    sum_put(SUM_STATUS, n, i, status);
    sum_put(SUM_DIV_STEP, n, i, div_step);
    sum_put4(SUM_X, n, i, x);
    sum_put(SUM_REACHED, n, i, reached);
    sum_put4(SUM_COMP, n, i, comp);
    sum_put(SUM_CLAMPED, n, i, clamped_steps);
}
