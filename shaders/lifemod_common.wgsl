// s3: the parts the lifemod muscles share (seed 004): f_max, the hill curves
// and the deng passive law. twin of src/models/lifemod_common.rs.
// prepended to shaders/lifemod_hill.wgsl and shaders/lifemod_pid.wgsl.

// f_max = sigma_max pcsa
fn lifemod_f_max(sigma_max: f32, pcsa: f32) -> f32 {
    return sigma_max * pcsa;
}

// a length from a sarcomere length (s_rest > 0 by its range)
fn lifemod_sarcomere_length(l_rest: f32, s: f32, s_rest: f32) -> f32 {
    return l_rest * s / s_rest;
}

// active force-length (s_k > 0 by its range)
fn lifemod_f_l(l_r: f32, s_k: f32) -> f32 {
    let d = (l_r - 1.0) / s_k;
    return exp(-(d * d));
}

// force-velocity, lengthening > 0
fn lifemod_f_h(v_r: f32, ce_sh: f32, ce_shl: f32, ce_ml: f32) -> f32 {
    // shortening branch: denominator 1 - v/ce_sh >= 1 on [-1, 0]
    let vs = clamp(v_r, -1.0, 0.0);
    let short = (1.0 + vs) / (1.0 - vs / ce_sh);
    // lengthening branch: denominator 1 + v/ce_shl > 1 for v > 0
    let vl = max(v_r, 0.0);
    let long = (1.0 + vl * ce_ml / ce_shl) / (1.0 + vl / ce_shl);
    return select(short, long, v_r > 0.0);
}

// strain relative to the free length (l_free > 0 by the ranges)
fn lifemod_strain(l: f32, l_free: f32) -> f32 {
    return (l - l_free) / l_free;
}

// true at or beyond the deng pole
fn lifemod_in_pole(eps: f32, asym: f32) -> bool {
    return eps >= asym;
}

// deng passive stress, 0 for eps <= 0 and at the pole
fn lifemod_passive_stress(eps: f32, k: f32, asym: f32) -> f32 {
    // denominator guarded: used only where it is > 0
    let den = 1.0 - eps / asym;
    let safe = max(den, 1.0e-30);
    return select(0.0, k * eps / safe, eps > 0.0 && den > 0.0);
}

// the open-loop hill muscle at one instant
struct HillOut {
    force: f32,
    force_ce: f32,
    force_pe: f32,
    f_l: f32,
    f_h: f32,
    strain: f32,
    v_r: f32,
    pole: f32,
}

// the contractile element at full tone: (f_ce [N], f_l, f_h, v_r)
fn lifemod_ce_force(p: Params, f_max: f32, l: f32, v: f32, a: f32) -> vec4<f32> {
    let l_ref = lifemod_sarcomere_length(p.l_rest, p.s_ref, p.s_rest);
    let v_r = v / p.v_max;
    let f_l = lifemod_f_l(l / l_ref, p.s_k);
    let f_h = lifemod_f_h(v_r, p.ce_sh, p.ce_shl, p.ce_ml);
    return vec4<f32>(a * f_max * f_h * f_l, f_l, f_h, v_r);
}

// the passive element at full tone: (f_pe [N], strain)
fn lifemod_pe_force(p: Params, l: f32) -> vec2<f32> {
    let l_free = lifemod_sarcomere_length(p.l_rest, p.s_free, p.s_rest);
    let strain = lifemod_strain(l, l_free);
    return vec2<f32>(lifemod_passive_stress(strain, p.k, p.asym) * p.pcsa, strain);
}

// the open-loop hill muscle at length l, velocity v and activation a: the
// elements scaled by the tone, the force held at the pole
fn lifemod_hill_forces(p: Params, l: f32, v: f32, a: f32) -> HillOut {
    let f_max = lifemod_f_max(p.sigma_max, p.pcsa);
    // contractile and passive elements, with the pole flagged
    let ce = lifemod_ce_force(p, f_max, l, v, a);
    let pe = lifemod_pe_force(p, l);
    let pole = lifemod_in_pole(pe.y, p.asym);
    let force = select(p.tone * (ce.x + pe.x), LIFEMOD_POLE_FACTOR * f_max, pole);
    return HillOut(force, p.tone * ce.x, p.tone * pe.x, ce.y, ce.z, pe.y, ce.w, select(0.0, 1.0, pole));
}
