// s2: ls-dyna *mat_spring_muscle, material type 15 (seed 001).
// twin of src/models/lsdyna_mat15.rs: same functions, names and guards.
// no state: the force is algebraic in L, V and the prescribed a(t).

// exponential passive law, 0 for L <= 1
fn lsdyna_fpe_exp(l: f32, lmax: f32, ksh: f32) -> f32 {
    return lsdyna_fpe_strain(l - 1.0, lmax, ksh);
}

// the exponential passive law of the strain L - 1, with expm1
fn lsdyna_fpe_strain(strain: f32, lmax: f32, ksh: f32) -> f32 {
    let num = expm1(ksh * strain / lmax);
    let den = expm1(ksh);
    return select(0.0, num / den, strain > 0.0);
}

// f_pe of the fpe slot at normalised length l and strain l - 1
fn lsdyna_fpe(l: f32, strain: f32, lmax: f32, ksh: f32) -> f32 {
    let mode = slot_mode(SLOT_FPE);
    if (mode == CURVE_EXPONENTIAL) {
        return lsdyna_fpe_strain(strain, lmax, ksh);
    }
    return slot_eval(SLOT_FPE, l);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    // prescribed activation
    let a = inp.drive;
    // normalised length (the strain from the exact difference L_M - L0) and velocity
    let strain = (inp.length - p.l0) / p.l0;
    let l = 1.0 + strain;
    let v_scale = max(p.vmax * slot_eval(SLOT_SV, a), VSCALE_EPS);
    let v = inp.velocity / v_scale;
    // contractile and passive forces
    let f_ce = a * p.fmax * slot_eval(SLOT_TL, l) * slot_eval(SLOT_TV, v);
    let f_pe = p.fmax * lsdyna_fpe(l, strain, p.lmax, p.ksh);
    let force = f_pe + f_ce;
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, a, f_ce, f_pe, l, v, 0.0, 0.0);
    o.state = vec4<f32>(0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.fmax;
}
