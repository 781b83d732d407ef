// a2: thelen (2003) compliant-tendon muscle, opensim thelen2003muscle.
// twin of src/models/thelen2003.rs: same functions, names and guards.
// state: x = (a, d, 0, 0), d = l_t - l_slack the tendon stretch [m].

// active force-length exp(-(l - 1)^2 / k_active)
fn thelen_fl(l_norm: f32, k_active: f32) -> f32 {
    let d = l_norm - 1.0;
    return exp(-(d * d) * (1.0 / k_active));
}

// passive force-length, expm1 form
fn thelen_fpe(l_norm: f32, e0_m: f32, k_passive: f32) -> f32 {
    let d = l_norm - 1.0;
    // zero at and below l_opt
    return select(0.0, expm1(d * (k_passive / e0_m)) * (1.0 / expm1(k_passive)), d > 0.0);
}

// tendon force-length of the strain: zero, toe, linear
fn thelen_ft(strain: f32, e0_t: f32) -> f32 {
    let e_toe = TOE_RATIO * e0_t;
    let k_lin = (1.0 - F_TOE) / (e0_t - e_toe);
    // toe and linear regions
    let toe = F_TOE / EXPM1_K_TOE * expm1(strain * (K_TOE / e_toe));
    let lin = k_lin * (strain - e_toe) + F_TOE;
    return select(select(0.0, toe, strain > 0.0), lin, strain > e_toe);
}

// eccentric extrapolation threshold, clamped to [1/f_len, fv_linear_max]
fn thelen_fv_threshold(f_len: f32, fv_linear: f32) -> f32 {
    return clamp(fv_linear, 1.0 / f_len, FV_LINEAR_MAX);
}

// inverse force-velocity: normalised fiber velocity holding fm
fn thelen_fv_inverse(a: f32, afl_in: f32, fm: f32, a_f: f32, f_len: f32, fv_linear: f32) -> f32 {
    let k = 0.25 + 0.75 * a;
    let afl = max(afl_in, AFL_MIN);
    let c_ecc = (2.0 + 2.0 / a_f) / (f_len - 1.0);
    let fm_ecc = thelen_fv_threshold(f_len, fv_linear) * afl * f_len;
    // the curve, at fm clamped into its valid range
    let fc = clamp(fm, 0.0, fm_ecc);
    let b = select(c_ecc * (afl * f_len - fc), afl + fc * (1.0 / a_f), fc <= afl);
    let curve = k * (fc - afl) / b;
    // the tangent at the end of the range that fm lies beyond
    let con = fm <= 0.0;
    let fm0 = select(fm_ecc, 0.0, con);
    let b0 = select(c_ecc * (afl * f_len - fm0), afl + fm0 * (1.0 / a_f), con);
    let db0 = select(-c_ecc, 1.0 / a_f, con);
    let v0 = k * (fm0 - afl) / b0;
    let slope = k / b0 - k * (fm0 - afl) / (b0 * b0) * db0;
    let ext = v0 + slope * (fm - fm0);
    return select(curve, ext, con || fm >= fm_ecc);
}

// forward force-velocity (a f_l = 1), closed form per branch
fn thelen_fv(a: f32, v_norm: f32, a_f: f32, f_len: f32, fv_linear: f32) -> f32 {
    let k = 0.25 + 0.75 * a;
    let c = 2.0 + 2.0 / a_f;
    let fm_ecc = thelen_fv_threshold(f_len, fv_linear) * f_len;
    // velocities at the ends of the valid range
    let v_con = -k;
    let v_ecc = thelen_fv_inverse(a, 1.0, fm_ecc, a_f, f_len, fv_linear);
    let vc = clamp(v_norm, v_con, v_ecc);
    let con = (k + vc) / (k - vc / a_f);
    let ecc = (vc * c * f_len + k * (f_len - 1.0)) / (vc * c + k * (f_len - 1.0));
    let curve = select(ecc, con, vc <= 0.0);
    // beyond the range: invert the tangent of the inverse curve
    let lo = v_norm < v_con;
    let f0 = select(fm_ecc, 0.0, lo);
    let v0 = select(v_ecc, v_con, lo);
    let b0 = select(c / (f_len - 1.0) * (f_len - f0), 1.0 + f0 / a_f, lo);
    let db0 = select(-c / (f_len - 1.0), 1.0 / a_f, lo);
    let slope = k / b0 - k * (f0 - 1.0) / (b0 * b0) * db0;
    let ext = f0 + (v_norm - v0) / slope;
    return select(curve, ext, lo || v_norm > v_ecc);
}

// first-order activation rate (opensim calcderivative), a the clamped activation
fn thelen_activation_rate(u: f32, a: f32, tau_act: f32, tau_deact: f32) -> f32 {
    let s = 0.5 + 1.5 * a;
    // 1/tau: s/tau_deact or 1/(tau_act s)
    let inv_tau = select(s * (1.0 / tau_deact), 1.0 / (tau_act * s), u > a);
    return (u - a) * inv_tau;
}

// smallest fiber length (sin_max = sin alpha_max)
fn thelen_min_fiber_length(l_opt: f32, h: f32, sin_max: f32) -> f32 {
    return max(h / sin_max, MIN_FIBER_FRAC * l_opt);
}

// cosine of the pennation angle at constant thickness h, at least cos_min
fn thelen_cos_pennation(l_m: f32, h: f32, cos_min: f32) -> f32 {
    let s = h / l_m;
    return sqrt(max(1.0 - s * s, cos_min * cos_min));
}

// tendon stretch l_t - l_slack, l - l_slack first
fn thelen_tendon_stretch(length: f32, l_slack: f32, l_m: f32, cos_a: f32) -> f32 {
    return (length - l_slack) - l_m * cos_a;
}

// smallest fiber length along the tendon
fn thelen_min_fiber_along(l_min: f32, h: f32) -> f32 {
    return sqrt(max(l_min * l_min - h * h, 0.0));
}

// everything the derivative and the outputs share
struct ThelenEval {
    a: f32,
    l_m: f32,
    v_m: f32,
    d_dot: f32,
    fpe: f32,
    ft: f32,
    fm: f32,
    sin_a: f32,
    strain: f32,
    clamped: bool,
}

fn eval_thelen(p: Params, inp: Inputs, x: vec4<f32>) -> ThelenEval {
    let alpha_max = min(p.alpha_max, ALPHA_MAX_LIMIT);
    let cos_min = cos(alpha_max);
    let sin_max = sin(alpha_max);
    // clamped activation
    let a = clamp(x.x, p.a_min, 1.0);
    // fiber along the tendon from the tendon stretch, clamped to its minimum
    let h = p.l_opt * sin(p.alpha_opt);
    let l_min = thelen_min_fiber_length(p.l_opt, h, sin_max);
    let at_min = thelen_min_fiber_along(l_min, h);
    let l_at_raw = (inp.length - p.l_slack) - x.y;
    let at_limit = l_at_raw <= at_min;
    let l_at = max(l_at_raw, at_min);
    // fiber length and pennation at constant thickness
    let l_m = max(sqrt(h * h + l_at * l_at), l_min);
    let inv_l_m = 1.0 / l_m;
    let cos_a = max(l_at * inv_l_m, cos_min);
    let sin_a = h * inv_l_m;
    // tendon: the state itself unless the fiber is at its minimum
    let d = select(x.y, (inp.length - p.l_slack) - at_min, at_limit);
    let strain = d * (1.0 / p.l_slack);
    let ft = thelen_ft(strain, p.e0_t);
    // fiber multipliers
    let l_norm = l_m * (1.0 / p.l_opt);
    let fal = thelen_fl(l_norm, p.k_active);
    let fpe = thelen_fpe(l_norm, p.e0_m, p.k_passive);
    // equilibrium fiber force and velocity
    let inv_cos_a = 1.0 / cos_a;
    let fm = ft * inv_cos_a - fpe;
    let v_norm = thelen_fv_inverse(a, a * fal, fm, p.a_f, p.f_len, p.fv_linear);
    // fiber at its minimum length and shortening: held there
    let clamped = at_limit && v_norm <= 0.0;
    let v_m = select(v_norm * p.v_max * p.l_opt, 0.0, clamped);
    // tendon stretch rate: l' minus the fiber's rate along the tendon v_m/cos
    let d_dot = inp.velocity - v_m * inv_cos_a;
    return ThelenEval(a, l_m, v_m, d_dot, fpe, ft, fm, sin_a, strain, clamped);
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    let alpha_max = min(p.alpha_max, ALPHA_MAX_LIMIT);
    let cos_min = cos(alpha_max);
    let sin_max = sin(alpha_max);
    let h = p.l_opt * sin(p.alpha_opt);
    if (has_given) {
        // given (a, l_fiber): activation clamped, fiber length to the tendon stretch
        let cos_a = thelen_cos_pennation(given.y, h, cos_min);
        let d = thelen_tendon_stretch(inp.length, p.l_slack, given.y, cos_a);
        return vec4<f32>(clamp(given.x, p.a_min, 1.0), d, 0.0, 0.0);
    }
    // steady activation for the excitation at t = 0
    let a = clamp(inp.drive, p.a_min, 1.0);
    // static equilibrium cos(alpha) (a f_l + f_pe) = f_t by bisection on the
    // tendon stretch in [0, d_hi], d_hi where the fiber is at its minimum
    let l_min = thelen_min_fiber_length(p.l_opt, h, sin_max);
    let at_min = thelen_min_fiber_along(l_min, h);
    var lo = 0.0;
    var hi = max((inp.length - p.l_slack) - at_min, 0.0);
    for (var it = 0u; it < INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let l_at = (inp.length - p.l_slack) - mid;
        let l_m = max(sqrt(h * h + l_at * l_at), l_min);
        let cos_a = max(l_at / l_m, cos_min);
        let ft = thelen_ft(mid / p.l_slack, p.e0_t);
        let l_norm = l_m / p.l_opt;
        let fm = a * thelen_fl(l_norm, p.k_active) + thelen_fpe(l_norm, p.e0_m, p.k_passive);
        if (cos_a * fm - ft > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return vec4<f32>(a, 0.5 * (lo + hi), 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    // activation dynamics (opensim's): excitation in [0, 1], the rate at
    // the clamped activation e.a, the state itself unclamped
    let u = clamp(inp.drive, 0.0, 1.0);
    let e = eval_thelen(p, inp, x);
    let a_dot = thelen_activation_rate(u, e.a, p.tau_act, p.tau_deact);
    // tendon stretch rate from the fiber velocity of the equilibrium
    return vec4<f32>(a_dot, e.d_dot, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let e = eval_thelen(p, inp, x);
    // forces: the tendon's at the ends, the fiber's zero when clamped
    let force = p.f_max * e.ft;
    let f_active = select(p.f_max * e.fm, 0.0, e.clamped);
    let f_passive = select(p.f_max * e.fpe, 0.0, e.clamped);
    let alpha = asin(min(e.sin_a, 1.0));
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, e.a, e.l_m, e.v_m, f_active, f_passive, alpha, e.strain);
    o.state = vec4<f32>(e.a, e.l_m, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f_max;
}
