// DeGroote-Fregly 2016: stub. twin of src/models/degroote2016.rs.

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    return vec4<f32>(0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    var o: Outputs;
    o.force = p.f_max * inp.drive;
    o.ch = array<f32, MAX_CHANNELS>(o.force, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    o.state = vec4<f32>(0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f_max;
}
