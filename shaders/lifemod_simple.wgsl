// s3: lifemod open-loop simple muscle (seed 004). twin of
// src/models/lifemod_simple.rs.
// no states: x = (0, 0, 0, 0) (a load's position and velocity at x.x, x.y).

// the simple muscle's force
fn lifemod_simple_force(a: f32, f_max: f32, tone: f32, preload: f32) -> f32 {
    return a * f_max * tone + preload;
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    // prescribed activation, f_max = sigma_max pcsa and the force
    let a = clamp(inp.drive, 0.0, 1.0);
    let f_max = p.sigma_max * p.pcsa;
    let f = lifemod_simple_force(a, f_max, p.tone, p.preload);
    var o: Outputs;
    o.force = f;
    o.ch = array<f32, MAX_CHANNELS>(f, a, f_max, 0.0, 0.0, 0.0, 0.0, 0.0);
    o.state = vec4<f32>(0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    // f_max = sigma_max pcsa, plus the preload
    return p.sigma_max * p.pcsa + p.preload;
}
