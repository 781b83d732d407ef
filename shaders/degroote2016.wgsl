// a1: degroote-fregly 2016 (opensim degrootefregly2016muscle), models.md a1.
// twin of src/models/degroote2016.rs: same functions, names and guards.
// state: x = (a, f_t, 0, 0), f_t the normalised tendon force (0 if rigid).

// one gaussian-like term of the active force-length curve
fn degroote_gauss(x: f32, b1: f32, b2: f32, b3: f32, b4: f32) -> f32 {
    let d = x - b2;
    let s = b3 + b4 * x;
    // squared width floored: a vanishing width gives exp(-inf) = 0
    let s2 = max(s * s, 1.0e-20);
    return b1 * exp(-0.5 * d * d / s2);
}

// active force-length, three gaussian-like terms at the width-scaled length
fn degroote_fl(l_norm: f32, width: f32) -> f32 {
    let x = (l_norm - 1.0) / width + 1.0;
    return degroote_gauss(x, DG_B11, DG_B21, DG_B31, DG_B41)
        + degroote_gauss(x, DG_B12, DG_B22, DG_B32, DG_B42)
        + degroote_gauss(x, DG_B13, DG_B23, DG_B33, DG_B43);
}

// force-velocity d1 asinh(d2 v + d3) + d4, lengthening > 0
fn degroote_fv(v_norm: f32) -> f32 {
    let t = DG_D2 * v_norm + DG_D3;
    let at = abs(t);
    // asinh(t) = sign(t) ln(|t| + sqrt(t^2 + 1))
    let ash = log(at + sqrt(at * at + 1.0));
    let sgn = select(-1.0, 1.0, t >= 0.0);
    return DG_D1 * sgn * ash + DG_D4;
}

// slope of the force-velocity curve (positive)
fn degroote_fv_slope(v_norm: f32) -> f32 {
    let t = DG_D2 * v_norm + DG_D3;
    // d1 d2 as the rust twin rounds it (the f64 product, once)
    return DG_D1D2 / sqrt(t * t + 1.0);
}

// inverse force-velocity
fn degroote_fv_inverse(fv: f32) -> f32 {
    return (sinh((fv - DG_D4) / DG_D1) - DG_D3) / DG_D2;
}

// passive force-length, zero at 0.2, written with expm1 (no overflow)
fn degroote_fpe(l_norm: f32, e0_m: f32) -> f32 {
    let offset = exp(DG_KPE * (DG_L_NORM_MIN - 1.0) / e0_m);
    let e = exp(DG_KPE * (l_norm - 1.0) / e0_m);
    let num = -e * expm1(-DG_KPE * (l_norm - DG_L_NORM_MIN) / e0_m);
    return num / (exp(DG_KPE) - offset);
}

// tendon stiffness kt
fn degroote_kt(e0_t: f32) -> f32 {
    return log((1.0 + DG_C3) / DG_C1) / (1.0 + e0_t - DG_C2);
}

// tendon force-length
fn degroote_ft(lt_norm: f32, kt: f32) -> f32 {
    return DG_C1 * exp(kt * (lt_norm - DG_C2)) - DG_C3;
}

// tendon strain at a normalised tendon force (inverse tendon curve minus one)
fn degroote_ft_inverse(ft: f32, kt: f32) -> f32 {
    return log((ft + DG_C3) / DG_C1) / kt + (DG_C2 - 1.0);
}

// tanh-smoothed activation rate
fn degroote_activation_rate(u: f32, a: f32, tau_act: f32, tau_deact: f32, b: f32) -> f32 {
    let z = 0.5 + 1.5 * clamp(a, 0.0, 1.0);
    // tanh argument bounded: tanh(20) = 1 in f32 and f64, and no inf/inf
    let f = 0.5 * tanh(clamp(b * (u - a), -DG_TANH_ARG_MAX, DG_TANH_ARG_MAX));
    return ((f + 0.5) / (tau_act * z) + (0.5 - f) * z / tau_deact) * (u - a);
}

// normalised fiber velocity in [-1, 1] from the fiber force balance
fn degroote_fiber_velocity(y: f32, afl: f32, beta: f32) -> f32 {
    let vm = DG_V_NORM_MAX;
    // undamped: closed-form inverse, the f_v target clamped to f_v([-1, 1])
    let fv_lo = degroote_fv(-vm);
    let fv_hi = degroote_fv(vm);
    let fv_target = clamp(y / max(afl, DG_ACTIVE_EPS), fv_lo, fv_hi);
    var v = clamp(degroote_fv_inverse(fv_target), -vm, vm);
    if (beta > 0.0) {
        // damped: bracketed newton on g(v) = a f_l f_v(v) + beta v - y
        var lo = -vm;
        var hi = vm;
        for (var it = 0u; it < DG_NEWTON_ITERS; it++) {
            let g = afl * degroote_fv(v) + beta * v - y;
            let dg = afl * degroote_fv_slope(v) + beta;
            lo = select(lo, v, g < 0.0);
            hi = select(hi, v, g > 0.0);
            let step = v - g / max(dg, DG_ACTIVE_EPS);
            v = select(0.5 * (lo + hi), step, step >= lo && step <= hi);
        }
        // root outside [-1, 1]: the bound
        let g_lo = afl * fv_lo - beta * vm - y;
        let g_hi = afl * fv_hi + beta * vm - y;
        v = select(v, -vm, g_lo >= 0.0);
        v = select(v, vm, g_hi <= 0.0);
    }
    return v;
}

// the balance has no root in [-1, 1]: the velocity is the bound
fn degroote_velocity_clamped(y: f32, afl: f32, beta: f32) -> bool {
    let vm = DG_V_NORM_MAX;
    let g_lo = afl * degroote_fv(-vm) - beta * vm - y;
    let g_hi = afl * degroote_fv(vm) + beta * vm - y;
    return g_lo > 0.0 || g_hi < 0.0;
}

// damping of the velocity solve: beta, floored so that the fiber-tendon
// relaxation is no faster than tau_relax_min (see the rust twin)
fn degroote_damping(beta: f32, afl: f32, ft_slope: f32, v_scale: f32, l_slack: f32, cos_a: f32) -> f32 {
    let d_min = ft_slope * v_scale * DG_TAU_RELAX_MIN / (l_slack * cos_a * cos_a);
    return max(beta, d_min - afl * DG_FV_SLOPE0);
}

struct DeGrooteEval {
    l_m: f32,
    cos_a: f32,
    alpha: f32,
    v_m: f32,
    f_act: f32,
    f_pas: f32,
    f_t: f32,
    f_t_dot: f32,
    clamped: bool,
}

// one evaluation of the muscle (normalised forces)
fn degroote_eval(p: Params, len: f32, len_dot: f32, a: f32, ft_state: f32, kin_v: bool) -> DeGrooteEval {
    let rigid = p.rigid_tendon >= 0.5;
    let kt = degroote_kt(p.e0_t);
    let v_scale = p.v_max * p.l_opt;
    // tendon: slack length if rigid, else from the clamped force state
    let ft_c = clamp(ft_state, DG_FT_MIN, DG_FT_MAX);
    let strain = select(degroote_ft_inverse(ft_c, kt), 0.0, rigid);
    // fiber at constant thickness h, cos(alpha) >= cos_alpha_min
    let h = p.l_opt * sin(p.alpha_opt);
    let l_m_min = max(DG_L_NORM_MIN * p.l_opt, h / DG_SIN_ALPHA_MAX);
    let l_along = max((len - p.l_slack) - p.l_slack * strain, 0.0);
    let l_m = max(sqrt(l_along * l_along + h * h), l_m_min);
    let s = h / l_m;
    let cos_a = sqrt(max(1.0 - s * s, 0.0));
    // curves at the clamped normalised length
    let l_norm = clamp(l_m / p.l_opt, DG_L_NORM_MIN, DG_L_NORM_MAX);
    let afl = a * degroote_fl(l_norm, p.fl_width);
    let fp = degroote_fpe(l_norm, p.e0_m);
    // fiber velocity: kinematic (tendon length fixed) or from the force balance
    // (compliant: the damping floored for the relaxation time, f_t' = kt (f_t + c3))
    let kin = kin_v || rigid;
    let ft_slope = kt * (ft_c + DG_C3);
    let beta_eff = select(degroote_damping(p.fiber_damping, afl, ft_slope, v_scale, p.l_slack, cos_a), p.fiber_damping, kin);
    let v_kin = cos_a * len_dot / v_scale;
    let y = ft_c / cos_a - fp;
    let v_eq = degroote_fiber_velocity(y, afl, beta_eff);
    let clamped = degroote_velocity_clamped(y, afl, beta_eff);
    let v_norm = select(v_eq, clamp(v_kin, -DG_V_NORM_MAX, DG_V_NORM_MAX), kin);
    // fiber forces along the fiber
    let f_act = afl * degroote_fv(v_norm);
    let f_pas = fp + beta_eff * v_norm;
    let f_t = select(ft_c, (f_act + f_pas) * cos_a, rigid);
    // tendon force rate from the tendon stretch rate
    let v_m = select(v_norm * v_scale, cos_a * len_dot, kin);
    let v_t = len_dot - v_m / cos_a;
    let f_t_dot = select(ft_slope * v_t / p.l_slack, 0.0, rigid);
    var ev: DeGrooteEval;
    ev.l_m = l_m;
    ev.cos_a = cos_a;
    ev.alpha = asin(s);
    ev.v_m = v_m;
    ev.f_act = f_act;
    ev.f_pas = f_pas;
    ev.f_t = f_t;
    ev.f_t_dot = f_t_dot;
    ev.clamped = clamped && !kin;
    return ev;
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    let rigid = p.rigid_tendon >= 0.5;
    if (has_given) {
        // given (a, f_t); the rigid tendon carries no force state
        let ft = select(clamp(given.y, DG_FT_MIN, DG_FT_MAX), 0.0, rigid);
        return vec4<f32>(clamp(given.x, 0.0, 1.0), ft, 0.0, 0.0);
    }
    // steady activation for the excitation at t = 0
    let a = clamp(inp.drive, p.a_min, 1.0);
    // equilibrium f_t = fiber force along the tendon, tendon rate zero: bisection on [0, 5]
    var lo = DG_FT_MIN;
    var hi = DG_FT_MAX;
    for (var it = 0u; it < DG_INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let ev = degroote_eval(p, inp.length, inp.velocity, a, mid, true);
        let r = mid - (ev.f_act + ev.f_pas) * ev.cos_a;
        lo = select(lo, mid, r <= 0.0);
        hi = select(hi, mid, r > 0.0);
    }
    let ft = select(0.5 * (lo + hi), 0.0, rigid);
    return vec4<f32>(a, ft, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    let a = x.x;
    // activation dynamics, excitation floored at a_min
    let u = clamp(inp.drive, p.a_min, 1.0);
    let a_dot = degroote_activation_rate(u, a, p.tau_act, p.tau_deact, p.b_act);
    // tendon force rate (zero for the rigid tendon)
    let ev = degroote_eval(p, inp.length, inp.velocity, clamp(a, 0.0, 1.0), x.y, false);
    return vec4<f32>(a_dot, ev.f_t_dot, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let a = x.x;
    let rigid = p.rigid_tendon >= 0.5;
    let ev = degroote_eval(p, inp.length, inp.velocity, clamp(a, 0.0, 1.0), x.y, false);
    // forces in newtons
    let force = p.f_max * ev.f_t;
    let ft_pub = select(x.y, ev.f_t, rigid);
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, a, ev.l_m, ev.v_m, p.f_max * ev.f_act, p.f_max * ev.f_pas, ev.alpha, ev.f_t);
    o.state = vec4<f32>(a, ft_pub, 0.0, 0.0);
    return o;
}

// the compliant fiber velocity solve on its +-v_max bound
fn model_clamped(p: Params, inp: Inputs, x: vec4<f32>) -> bool {
    let ev = degroote_eval(p, inp.length, inp.velocity, clamp(x.x, 0.0, 1.0), x.y, false);
    return ev.clamped;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f_max;
}
