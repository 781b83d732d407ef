// a4: haeufle et al. 2014 (guenther group), as in the authors' matlab release
// mtc_model_matlab.m rev 1.23, with hatze activation dynamics.
// twin of src/models/haeufle2014.rs: same functions, names and guards.
// state: x = (l_ce, gamma, 0, 0).

// x with its magnitude floored at tiny, sign kept (0 counts as +)
fn haeufle_guard(x: f32) -> f32 {
    return select(x, select(TINY, -TINY, x < 0.0), abs(x) < TINY);
}

// isometric force-length, descending parameters for l_rel >= 1
fn haeufle_f_isom(l_rel: f32, dw_asc: f32, dw_des: f32, nu_asc: f32, nu_des: f32) -> f32 {
    let des = l_rel >= 1.0;
    let dw = select(dw_asc, dw_des, des);
    let nu = select(nu_asc, nu_des, des);
    // |x|^nu with x floored (pow(0, nu) is undefined in wgsl)
    let r = max(abs(l_rel - 1.0) / dw, TINY);
    return exp(-pow(r, nu));
}

// concentric hill constants (a_rel, b_rel) at activation q
fn haeufle_arel_brel(l_rel: f32, f_isom: f32, q: f32, a_rel0: f32, b_rel0: f32) -> vec2<f32> {
    // length factor: 1 on the ascending limb, f_isom on the descending
    let l_arel = select(f_isom, 1.0, l_rel < 1.0);
    let a_rel = l_arel * a_rel0 * (1.0 + 3.0 * q) / 4.0;
    let b_rel = b_rel0 * (3.0 + 4.0 * q) / 7.0;
    return vec2<f32>(a_rel, b_rel);
}

// eccentric hill constants (a_rel, b_rel) from the concentric ones
fn haeufle_ecc_arel_brel(q_fisom: f32, a_rel: f32, b_rel: f32, s_ecc: f32, f_ecc: f32) -> vec2<f32> {
    let b_ecc = q_fisom * (1.0 - f_ecc) / haeufle_guard(q_fisom + a_rel) * b_rel / s_ecc;
    let a_ecc = -f_ecc * q_fisom;
    return vec2<f32>(a_ecc, b_ecc);
}

// parallel elastic force, power law above l_pee0 l_opt
fn haeufle_f_pee(l_ce: f32, l_opt: f32, f_max: f32, l_pee0: f32, nu_pee: f32, f_pee: f32, dw_des: f32) -> f32 {
    let dl = l_ce - l_pee0 * l_opt;
    let span = haeufle_guard(l_opt * (dw_des + 1.0 - l_pee0));
    // power law above the rest length
    let r = max(dl / span, TINY);
    return select(0.0, f_pee * f_max * pow(r, nu_pee), dl >= 0.0);
}

// serial elastic force: slack, power law, then linear
fn haeufle_f_see(l_see: f32, l_see0: f32, du_nll: f32, du_l: f32, df_see0: f32) -> f32 {
    let e = l_see - l_see0;
    let e_nll = du_nll * l_see0;
    let nu_see = du_nll / du_l;
    // nonlinear part below l_nll, linear above
    let nl = df_see0 * pow(max(e / e_nll, TINY), nu_see);
    let lin = df_see0 * (1.0 + (e - e_nll) / (du_l * l_see0));
    return select(select(0.0, nl, e > 0.0), lin, e >= e_nll);
}

// maximum sde damping d_semax
fn haeufle_d_semax(f_max: f32, l_opt: f32, a_rel0: f32, b_rel0: f32, d_se: f32) -> f32 {
    return d_se * f_max * a_rel0 / (l_opt * b_rel0);
}

// root (-c1 + s sqrt(disc))/(2 c2) without cancellation; 0 if disc < 0
fn haeufle_quad_root(c2: f32, c1: f32, c0: f32, s: f32) -> f32 {
    let disc = c1 * c1 - 4.0 * c2 * c0;
    let sq = sqrt(max(disc, 0.0));
    // like signs add in -c1 + s sq: divide by 2 c2, else use 2 c0/(-c1 - s sq)
    let direct = (-c1 + s * sq) / (2.0 * haeufle_guard(c2));
    let other = 2.0 * c0 / haeufle_guard(-c1 - s * sq);
    let root = select(other, direct, s * (-c1) > 0.0);
    return select(root, 0.0, disc < 0.0);
}

// ce velocity of one hyperbola (s = -1 concentric, +1 eccentric)
fn haeufle_branch_velocity(f_see: f32, f_pee: f32, q_fisom: f32, a_rel: f32, b_rel: f32, l_opt: f32, f_max: f32, d_semax: f32, r_se: f32, v_m: f32, s: f32) -> f32 {
    // quadratic coefficients, as in the release
    let d0 = l_opt * b_rel * d_semax * (r_se + (1.0 - r_se) * (q_fisom + f_pee / f_max));
    let c2 = d_semax * (r_se - (a_rel - f_pee / f_max) * (1.0 - r_se));
    let c1 = -c2 * v_m - d0 - f_see + f_pee - f_max * a_rel;
    let c0 = d0 * v_m + l_opt * b_rel * (f_see - f_pee - f_max * q_fisom);
    return haeufle_quad_root(c2, c1, c0, s);
}

// ce velocity and the hill constants it was found with: (v_ce, a_rel, b_rel)
// for the hill constants ab of the activation and length
fn haeufle_ce_velocity(p: Params, f_see: f32, f_pee: f32, q_fisom: f32, ab: vec2<f32>, v_m: f32) -> vec3<f32> {
    let d_semax = haeufle_d_semax(p.f_max, p.l_opt, p.a_rel0, p.b_rel0, p.d_se);
    // concentric hyperbola, -sqrt root
    let v_con = haeufle_branch_velocity(f_see, f_pee, q_fisom, ab.x, ab.y, p.l_opt, p.f_max, d_semax, p.r_se, v_m, -1.0);
    // eccentric hyperbola, +sqrt root
    let ab_ecc = haeufle_ecc_arel_brel(q_fisom, ab.x, ab.y, p.s_ecc, p.f_ecc);
    let v_ecc = haeufle_branch_velocity(f_see, f_pee, q_fisom, ab_ecc.x, ab_ecc.y, p.l_opt, p.f_max, d_semax, p.r_se, v_m, 1.0);
    let ecc = v_con > 0.0;
    return vec3<f32>(select(v_con, v_ecc, ecc), select(ab, ab_ecc, ecc));
}

// ce force from the hyperbola, multiplied out
fn haeufle_f_ce(q_fisom: f32, a_rel: f32, b_rel: f32, l_opt: f32, f_max: f32, v_ce: f32) -> f32 {
    let lb = l_opt * b_rel;
    return f_max * ((q_fisom + a_rel) * lb / haeufle_guard(lb - v_ce) - a_rel);
}

// serial damping force
fn haeufle_f_sde(d_semax: f32, r_se: f32, f_ce: f32, f_pee: f32, f_max: f32, v_m: f32, v_ce: f32) -> f32 {
    return d_semax * ((1.0 - r_se) * (f_ce + f_pee) / f_max + r_se) * (v_m - v_ce);
}

// hatze activation q of gamma and the relative ce length
fn haeufle_hatze_q(gamma: f32, l_rel: f32, c: f32, eta: f32, k: f32, q0: f32, nu: f32) -> f32 {
    // l_rel kept below the pole of rho at k
    let l = clamp(l_rel, 0.0, HATZE_LREL_MAX * k);
    let rho = c * eta * (k - 1.0) * l / (k - l);
    let rg = pow(max(rho * gamma, TINY), nu);
    return (q0 + rg) / (1.0 + rg);
}

// hatze calcium dynamics
fn haeufle_hatze_rate(u: f32, gamma: f32, m: f32) -> f32 {
    return m * (u - gamma);
}

// every element at one instant
struct HaeufleMech {
    q: f32,
    v_ce: f32,
    f_ce: f32,
    f_pee: f32,
    f_see: f32,
    f_sde: f32,
}

// all element forces and the ce velocity
fn haeufle_mechanics(p: Params, l_ce: f32, gamma: f32, l_mtu: f32, v_m: f32) -> HaeufleMech {
    // activation and force-length
    let l_rel = l_ce / p.l_opt;
    let q = haeufle_hatze_q(gamma, l_rel, p.hatze_c, p.hatze_eta, p.hatze_k, p.hatze_q0, p.hatze_nu);
    let f_isom = haeufle_f_isom(l_rel, p.dw_asc, p.dw_des, p.nu_asc, p.nu_des);
    let q_fisom = q * f_isom;
    // elastic elements
    let f_pee = haeufle_f_pee(l_ce, p.l_opt, p.f_max, p.l_pee0, p.nu_pee, p.f_pee, p.dw_des);
    let f_see = haeufle_f_see(abs(l_mtu - l_ce), p.l_see0, p.du_seenll, p.du_seel, p.df_see0);
    // ce velocity from the force balance
    let ab = haeufle_arel_brel(l_rel, f_isom, q, p.a_rel0, p.b_rel0);
    let vab = haeufle_ce_velocity(p, f_see, f_pee, q_fisom, ab, v_m);
    let v_ce = vab.x;
    // ce and damper forces
    let d_semax = haeufle_d_semax(p.f_max, p.l_opt, p.a_rel0, p.b_rel0, p.d_se);
    let f_ce = haeufle_f_ce(q_fisom, vab.y, vab.z, p.l_opt, p.f_max, v_ce);
    let f_sde = haeufle_f_sde(d_semax, p.r_se, f_ce, f_pee, p.f_max, v_m, v_ce);
    return HaeufleMech(q, v_ce, f_ce, f_pee, f_see, f_sde);
}

// static residual f_see - q f_max f_isom - f_pee
fn haeufle_static_residual(p: Params, l_ce: f32, gamma: f32, l_mtu: f32) -> f32 {
    let l_rel = l_ce / p.l_opt;
    let q = haeufle_hatze_q(gamma, l_rel, p.hatze_c, p.hatze_eta, p.hatze_k, p.hatze_q0, p.hatze_nu);
    let f_isom = haeufle_f_isom(l_rel, p.dw_asc, p.dw_des, p.nu_asc, p.nu_des);
    let f_pee = haeufle_f_pee(l_ce, p.l_opt, p.f_max, p.l_pee0, p.nu_pee, p.f_pee, p.dw_des);
    let f_see = haeufle_f_see(abs(l_mtu - l_ce), p.l_see0, p.du_seenll, p.du_seel, p.df_see0);
    return f_see - p.f_max * q * f_isom - f_pee;
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    if (has_given) {
        // given (l_ce, gamma): the integrator state itself
        return vec4<f32>(given.x, given.y, 0.0, 0.0);
    }
    // steady hatze state for the excitation at t = 0
    let gamma = clamp(inp.drive, 0.0, 1.0);
    // static equilibrium by bisection on [0, L - l_see0]
    var lo = 0.0;
    var hi = max(inp.length - p.l_see0, 0.0);
    for (var it = 0u; it < INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let g = haeufle_static_residual(p, mid, gamma, inp.length);
        if (g > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return vec4<f32>(0.5 * (lo + hi), gamma, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    let l_ce = x.x;
    let gamma = x.y;
    // hatze calcium dynamics
    let u = clamp(inp.drive, 0.0, 1.0);
    let gamma_dot = haeufle_hatze_rate(u, gamma, p.hatze_m);
    // ce velocity from the force balance
    let m = haeufle_mechanics(p, l_ce, gamma, inp.length, inp.velocity);
    return vec4<f32>(m.v_ce, gamma_dot, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let l_ce = x.x;
    let gamma = x.y;
    let m = haeufle_mechanics(p, l_ce, gamma, inp.length, inp.velocity);
    // force at the ends: tendon and its damper
    let force = m.f_see + m.f_sde;
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, m.q, l_ce, m.v_ce, m.f_ce, m.f_pee, m.f_see, m.f_sde);
    o.state = vec4<f32>(l_ce, gamma, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f_max;
}
