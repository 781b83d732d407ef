// s1: three-element hill model of martins et al. (1998), seed 000 eqs. 2-11.
// twin of src/models/martins1998.rs: same functions, names and guards.
// state: x = (a, e_se, 0, 0) with e_se = (L - l_ce)/L0.

// active force-length, zero outside [0.5, 1.5]
fn martins_fl(lam_ce: f32) -> f32 {
    let d = lam_ce - 1.0;
    // zero outside [0.5, 1.5]
    return select(0.0, 1.0 - 4.0 * d * d, lam_ce >= 0.5 && lam_ce <= 1.5);
}

// force-velocity, lengthening > 0
fn martins_fv(lam_dot: f32) -> f32 {
    // plateau above the fastest lengthening rate
    let hi = 1.0 + FRAC_PI_4 / ATAN5;
    let mid = 1.0 + atan(0.5 * lam_dot) / ATAN5;
    return select(select(mid, hi, lam_dot > LAMBDA_DOT_MAX), 0.0, lam_dot < LAMBDA_DOT_MIN);
}

// passive parallel element
fn martins_fpe(lam_f: f32, c: f32, a: f32) -> f32 {
    let d = lam_f - 1.0;
    return select(0.0, 2.0 * c * a * d * exp(c * d * d), lam_f > 1.0);
}

// series element of the stretch e_se = (L - l_ce)/L0
fn martins_fse(e_se: f32) -> f32 {
    return select(0.0, 0.1 * expm1(100.0 * e_se), e_se >= 0.0);
}

// ce strain rate from the ce-se force balance (f_v inverted)
fn martins_ce_rate(f_se: f32, af_l: f32, e_se: f32, lam_f_dot: f32) -> f32 {
    // y capped where f_v plateaus, so tan stays finite
    let y_max = 1.0 + FRAC_PI_4 / ATAN5;
    let y = clamp(f_se / max(af_l, ACTIVE_EPS), 0.0, y_max);
    let rate = clamp(2.0 * tan(ATAN5 * (y - 1.0)), LAMBDA_DOT_MIN, LAMBDA_DOT_MAX);
    // no active capacity: lengthen at the clamp if taut, else follow L
    let passive = select(lam_f_dot, LAMBDA_DOT_MAX, e_se > 0.0);
    return select(passive, rate, af_l > ACTIVE_EPS);
}

// pandy-zajac activation rate
fn martins_activation_rate(u: f32, a: f32, tau_rise: f32, tau_fall: f32, a_min: f32) -> f32 {
    return (1.0 - a) * u / tau_rise + (a_min - a) * (1.0 - u) / tau_fall;
}

// damper force k_d sign(l_dot) |l_dot|^alpha_d
fn martins_damper(l_dot: f32, k_d: f32, alpha_d: f32) -> f32 {
    let mag = k_d * pow(abs(l_dot), alpha_d);
    return select(select(0.0, -mag, l_dot < 0.0), mag, l_dot > 0.0);
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    if (has_given) {
        // given (a, l_ce): convert l_ce to the series stretch
        return vec4<f32>(given.x, (inp.length - given.y) / p.l0, 0.0, 0.0);
    }
    // steady activation for the excitation at t = 0
    let u = clamp(inp.drive, 0.0, 1.0);
    let num = u / p.tau_rise + p.a_min * (1.0 - u) / p.tau_fall;
    let den = u / p.tau_rise + (1.0 - u) / p.tau_fall;
    let a = num / den;
    // isometric equilibrium f_se(e) = a f_l(lam_f - e) by bisection on [0, e_hi]
    let lam_f = inp.length / p.l0;
    var lo = 0.0;
    var hi = log(1.0 + 10.0 * a) / 100.0;
    for (var it = 0u; it < INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let g = martins_fse(mid) - a * martins_fl(lam_f - mid);
        if (g > 0.0) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return vec4<f32>(a, 0.5 * (lo + hi), 0.0, 0.0);
}

// the ce-se force balance at length len, velocity vel, activation a and
// series stretch e_se: (lam_f, lam_ce, f_se(e_se), a f_l(lam_ce), lam_ce_dot)
fn martins_balance(p: Params, len: f32, vel: f32, a: f32, e_se: f32) -> array<f32, 5> {
    // strains
    let lam_f = len / p.l0;
    let lam_ce = lam_f - e_se;
    // ce rate from the ce-se force balance
    let f_se_n = martins_fse(e_se);
    let af_l = a * martins_fl(lam_ce);
    return array<f32, 5>(lam_f, lam_ce, f_se_n, af_l, martins_ce_rate(f_se_n, af_l, e_se, vel / p.l0));
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    let a = x.x;
    // activation dynamics
    let u = clamp(inp.drive, 0.0, 1.0);
    let a_dot = martins_activation_rate(u, a, p.tau_rise, p.tau_fall, p.a_min);
    // series stretch rate from the balance's ce rate
    let b = martins_balance(p, inp.length, inp.velocity, a, x.y);
    return vec4<f32>(a_dot, inp.velocity / p.l0 - b[4], 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let a = x.x;
    let b = martins_balance(p, inp.length, inp.velocity, a, x.y);
    let lam_ce_dot = b[4];
    // element forces
    let f_pe = p.f0 * martins_fpe(b[0], p.c, p.a);
    let f_se = p.f0 * b[2];
    let f_ce = p.f0 * b[3] * martins_fv(lam_ce_dot);
    let f_d = martins_damper(inp.velocity, p.k_d, p.alpha_d);
    // total force at the ends
    let force = f_pe + f_se + f_d;
    let l_ce = b[1] * p.l0;
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, a, l_ce, lam_ce_dot * p.l0, f_pe, f_se, f_ce, f_d);
    o.state = vec4<f32>(a, l_ce, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f0;
}
