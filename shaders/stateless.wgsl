// the entry points of a model without states (rust: the Model trait's
// default init_at and deriv): x = (0, 0, 0, 0), a load's position and
// velocity aside (x.x, x.y, integrated by the driver). the model's own file
// gives model_outputs and model_force_scale; its INFO appends this file.

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    return vec4<f32>(0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    // no state: the force is an algebraic function of the inputs
    return vec4<f32>(0.0);
}
