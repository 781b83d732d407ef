// integrators, written once over model_deriv: twin of src/integrate.rs
// (inputs_at, integrate_step).

// inputs at clock s (substeps since t = 0)
fn inputs_at(lp: PackedPath, dp: PackedPath, s: f32, h: f32, inv_h: f32) -> Inputs {
    let lv = eval_path(lp, s, inv_h, LEN_KIND);
    let dv = eval_path(dp, s, inv_h, DRV_KIND);
    return Inputs(s * h, lv.x, lv.y, dv.x);
}

// one explicit euler or rk4 substep of h from clock s
fn integrate_step(p: Params, lp: PackedPath, dp: PackedPath, x: vec4<f32>, s: f32, h: f32, inv_h: f32) -> vec4<f32> {
    let in0 = inputs_at(lp, dp, s, h, inv_h);
    let k1 = model_deriv(p, in0, x);
    if (INTEGRATOR == INTEGRATOR_EULER) {
        // explicit euler
        return x + h * k1;
    }
    // classical rk4
    let in_mid = inputs_at(lp, dp, s + 0.5, h, inv_h);
    let k2 = model_deriv(p, in_mid, x + (0.5 * h) * k1);
    let k3 = model_deriv(p, in_mid, x + (0.5 * h) * k2);
    let in1 = inputs_at(lp, dp, s + 1.0, h, inv_h);
    let k4 = model_deriv(p, in1, x + h * k3);
    let sixth = h / 6.0;
    return x + sixth * (k1 + 2.0 * (k2 + k3) + k4);
}
