// s3: lifemod open-loop hill muscle (seed 004). twin of
// src/models/lifemod_hill.rs; the curves are in shaders/lifemod_common.wgsl.
// no states: x = (0, 0, 0, 0) (a load's position and velocity at x.x, x.y).

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    // prescribed activation, then the hill forces
    let a = clamp(inp.drive, 0.0, 1.0);
    let h = lifemod_hill_forces(p, inp.length, inp.velocity, a);
    var o: Outputs;
    o.force = h.force;
    o.ch = array<f32, MAX_CHANNELS>(h.force, h.force_ce, h.force_pe, a, h.f_l, h.f_h, h.strain, h.v_r);
    o.state = vec4<f32>(0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    // f_max
    return lifemod_f_max(p.sigma_max, p.pcsa);
}
