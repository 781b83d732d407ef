// s4: linear hill model, comsol gastrocnemius (seed 002, eq. 3.4).
// twin of src/models/linear_hill.rs: same functions, names and guards.
// state: x = (F, 0, 0, 0).

// steady force, 0 where k_se + k_pe = 0 (no steady state)
fn linear_steady_force(k_se: f32, k_pe: f32, delta_l: f32, a_force: f32) -> f32 {
    let den = k_se + k_pe;
    return select(0.0, k_se * (k_pe * delta_l + a_force) / den, den != 0.0);
}

// force rate of seed 002 eq. 3.4
fn linear_force_rate(k_se: f32, k_pe: f32, p: f32, delta_l: f32, l_dot: f32, f: f32, a_force: f32) -> f32 {
    return (k_se / p) * (k_pe * delta_l + p * l_dot - (1.0 + k_pe / k_se) * f + a_force);
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    if (has_given) {
        return vec4<f32>(given.x, 0.0, 0.0, 0.0);
    }
    // steady force for the inputs at t = 0
    let delta_l = inp.length - p.l_rest;
    return vec4<f32>(linear_steady_force(p.k_se, p.k_pe, delta_l, p.a_max * inp.drive), 0.0, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    // stretch and active force
    let delta_l = inp.length - p.l_rest;
    let a_force = p.a_max * inp.drive;
    // force rate (eq. 3.4)
    return vec4<f32>(linear_force_rate(p.k_se, p.k_pe, p.p, delta_l, inp.velocity, x.x, a_force), 0.0, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    // stretch and active force
    let delta_l = inp.length - p.l_rest;
    let a_force = p.a_max * inp.drive;
    let rate = linear_force_rate(p.k_se, p.k_pe, p.p, delta_l, inp.velocity, x.x, a_force);
    var o: Outputs;
    o.force = x.x;
    o.ch = array<f32, MAX_CHANNELS>(x.x, a_force, delta_l, rate, 0.0, 0.0, 0.0, 0.0);
    o.state = vec4<f32>(x.x, 0.0, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    // the largest of the active force and the two springs at one rest length
    return max(max(abs(p.a_max), abs(p.k_se * p.l_rest)), abs(p.k_pe * p.l_rest));
}
