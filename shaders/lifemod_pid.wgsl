// s3: lifemod closed-loop (pid) muscle (seed 004). twin of
// src/models/lifemod_pid.rs; the hill force is in shaders/lifemod_common.wgsl.
// state: x = (int e dt, l, v, 0) with the load's position and velocity.

// length error, positive when too long
fn lifemod_pid_error(l: f32, l_target: f32) -> f32 {
    return l - l_target;
}

// unclamped pid command
fn lifemod_pid_command(k_p: f32, k_i: f32, k_d: f32, e: f32, integral: f32, e_dot: f32) -> f32 {
    return k_p * e + k_i * integral + k_d * e_dot;
}

// rate of the integral: conditional integration while saturated
fn lifemod_pid_integral_rate(e: f32, u: f32, windup: f32) -> f32 {
    let pushing_out = (u > 1.0 && e > 0.0) || (u < 0.0 && e < 0.0);
    return select(e, windup * e, pushing_out);
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    // the given integral, else zero
    return vec4<f32>(select(0.0, given.x, has_given), 0.0, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    // error and command (derivative on the measurement)
    let e = lifemod_pid_error(inp.length, inp.drive);
    let u = lifemod_pid_command(p.k_p, p.k_i, p.k_d, e, x.x, inp.velocity);
    return vec4<f32>(lifemod_pid_integral_rate(e, u, p.windup), 0.0, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    // error, command and activation
    let e = lifemod_pid_error(inp.length, inp.drive);
    let u = lifemod_pid_command(p.k_p, p.k_i, p.k_d, e, x.x, inp.velocity);
    let a = clamp(u, 0.0, 1.0);
    // the hill force at a, limited by the hill force at a = 1
    let h = lifemod_hill_forces(p, inp.length, inp.velocity, a);
    let cap = lifemod_hill_forces(p, inp.length, inp.velocity, 1.0).force;
    let f = min(h.force, cap);
    var o: Outputs;
    o.force = f;
    o.ch = array<f32, MAX_CHANNELS>(f, a, e, x.x, u, cap, inp.drive, h.strain);
    o.state = vec4<f32>(x.x, 0.0, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    // f_max
    return lifemod_f_max(p.sigma_max, p.pcsa);
}
