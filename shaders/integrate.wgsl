// integrators, written once over model_deriv: twin of src/integrate.rs
// (Ctx, inputs_at, load_force, stage, step_increment, compensated_add).

// the load `Load` (twin of PackedLoad in src/plan.rs) is generated into the prelude

// what a muscle's stages read besides its parameters
struct Ctx {
    lp: PackedPath,
    dp: PackedPath,
    ld: Load,
    h: f32,
    inv_h: f32,
}

// index of the load's position in the state (the model's state count, <= 2)
const NS: u32 = min(N_STATES, 2u);

// step, pulse and pulse train are held at the start of each substep
fn held_kind(kind: u32) -> bool {
    return kind == PATH_STEP || kind == PATH_PULSE || kind == PATH_PULSE_TRAIN;
}

// inputs at clock s of the substep starting at s0, in state x: the length
// from the path, or from the load
fn inputs_at(c: Ctx, s: f32, s0: f32, x: vec4<f32>) -> Inputs {
    let lv = eval_path(c.lp, select(s, s0, held_kind(c.lp.kind)), s0 + 0.5, c.inv_h, LEN_KIND);
    let dv = eval_path(c.dp, select(s, s0, held_kind(c.dp.kind)), s0 + 0.5, c.inv_h, DRV_KIND);
    let has_load = HAS_LOAD != 0u;
    let length = select(lv.x, x[NS], has_load);
    let velocity = select(lv.y, x[NS + 1u], has_load);
    return Inputs(s * c.h, length, velocity, dv.x);
}

// external force on a load (positive stretching the muscle)
fn load_force(ld: Load, s: f32, x: f32, v: f32) -> f32 {
    let applied = select(ld.force, ld.force_after, s >= ld.t_step);
    return applied + ld.mass * ld.gravity - ld.stiffness * (x - ld.rest) - ld.damping * v;
}

// derivative of the whole state: the model's, and the load's
fn stage(p: Params, c: Ctx, s: f32, s0: f32, x: vec4<f32>) -> vec4<f32> {
    let inp = inputs_at(c, s, s0, x);
    var d = model_deriv(p, inp, x);
    if (HAS_LOAD != 0u) {
        // the load: position, then velocity from the force balance on the mass
        let f = model_outputs(p, inp, x).force;
        d[NS] = x[NS + 1u];
        d[NS + 1u] = (load_force(c.ld, s, x[NS], x[NS + 1u]) - f) / c.ld.mass;
    }
    return d;
}

// the increment of one explicit euler, semi-implicit euler or rk4 substep
// of h from clock s
fn step_increment(p: Params, c: Ctx, x: vec4<f32>, s: f32) -> vec4<f32> {
    let h = c.h;
    let k1 = stage(p, c, s, s, x);
    if (INTEGRATOR == INTEGRATOR_EULER) {
        // explicit euler
        return h * k1;
    }
    if (INTEGRATOR == INTEGRATOR_SEMI_IMPLICIT_EULER) {
        // semi-implicit euler: the load's velocity first, its position with the new velocity
        var d = h * k1;
        if (HAS_LOAD != 0u) {
            d[NS] = h * (x[NS + 1u] + d[NS + 1u]);
        }
        return d;
    }
    // classical rk4
    let k2 = stage(p, c, s + 0.5, s, x + (0.5 * h) * k1);
    let k3 = stage(p, c, s + 0.5, s, x + (0.5 * h) * k2);
    let k4 = stage(p, c, s + 1.0, s, x + h * k3);
    let sixth = h / 6.0;
    return sixth * (k1 + 2.0 * (k2 + k3) + k4);
}

// a state and the compensation of its sum
struct Compensated {
    x: vec4<f32>,
    c: vec4<f32>,
}

// compensated (kahan) state update: x + d with the rounding error of the
// earlier updates fed back (see compensated_add in src/integrate.rs).
// one = 1.0 from the uniform block: multiplying by it is exact, and since
// the compiler cannot see that it is 1 it cannot simplify (t - x) - y to 0
// (llvmpipe does, with a literal: the activation then stalls as without it)
fn compensated_add(x: vec4<f32>, d: vec4<f32>, comp: vec4<f32>, one: f32) -> Compensated {
    // the increment corrected by the error of the last update
    let y = d - comp;
    let t = (x + y) * one;
    // what the rounding of t lost of y (exactly representable)
    let c = (t - x) - y;
    return Compensated(t, c);
}
