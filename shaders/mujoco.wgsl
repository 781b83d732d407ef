// a3: mujoco's muscle, after src/engine/engine_util_misc.c (mju_muscle*).
// twin of src/models/mujoco.rs: same functions, names and guards.
// state: x = (act, 0, 0, 0); force = -(gain act + bias), tension positive.

// quintic smooth step on [0, 1] (mju_sigmoid)
fn mju_sigmoid(x: f32) -> f32 {
    // quintic, clamped to [0, 1] outside
    let poly = x * x * x * (3.0 * x * (2.0 * x - 5.0) + 10.0);
    return select(select(poly, 1.0, x >= 1.0), 0.0, x <= 0.0);
}

// active force-length, piecewise quadratic on [lmin, lmax] (mju_muscleGainLength)
fn mju_muscle_gain_length(length: f32, lmin: f32, lmax: f32) -> f32 {
    // mid-ranges (maximum is at 1.0)
    let a = 0.5 * (lmin + 1.0);
    let b = 0.5 * (1.0 + lmax);
    // the four half-quadratics
    let x1 = (length - lmin) / max(a - lmin, MJ_MINVAL);
    let x2 = (1.0 - length) / max(1.0 - a, MJ_MINVAL);
    let x3 = (length - 1.0) / max(b - 1.0, MJ_MINVAL);
    let x4 = (lmax - length) / max(lmax - b, MJ_MINVAL);
    let f1 = 0.5 * x1 * x1;
    let f2 = 1.0 - 0.5 * x2 * x2;
    let f3 = 1.0 - 0.5 * x3 * x3;
    let f4 = 0.5 * x4 * x4;
    // pick the piece, zero outside [lmin, lmax]
    let f = select(select(select(f4, f3, length <= b), f2, length <= 1.0), f1, length <= a);
    return select(0.0, f, lmin <= length && length <= lmax);
}

// force-velocity of mju_muscleGain
fn mju_muscle_gain_velocity(v: f32, fvmax: f32) -> f32 {
    let y = fvmax - 1.0;
    // shortening and lengthening parabolas
    let f_short = (v + 1.0) * (v + 1.0);
    let f_long = fvmax - (y - v) * (y - v) / max(y, MJ_MINVAL);
    return select(select(select(fvmax, f_long, v <= y), f_short, v <= 0.0), 0.0, v <= -1.0);
}

// passive force-length of mju_muscleBias, relative to the force
fn mju_muscle_bias_length(length: f32, lmax: f32, fpmax: f32) -> f32 {
    // half-quadratic to b, linear beyond
    let b = 0.5 * (1.0 + lmax);
    let den = max(b - 1.0, MJ_MINVAL);
    let xq = (length - 1.0) / den;
    let xl = (length - b) / den;
    let f = select(fpmax * (0.5 + xl), fpmax * 0.5 * xq * xq, length <= b);
    return select(f, 0.0, length <= 1.0);
}

// optimum length l0 [m]
fn mju_muscle_optimum_length(lr_lo: f32, lr_hi: f32, range_lo: f32, range_hi: f32) -> f32 {
    return (lr_hi - lr_lo) / max(range_hi - range_lo, MJ_MINVAL);
}

// normalised length
fn mju_muscle_norm_length(len: f32, lr_lo: f32, range_lo: f32, l0: f32) -> f32 {
    return range_lo + (len - lr_lo) / max(l0, MJ_MINVAL);
}

// normalised velocity
fn mju_muscle_norm_velocity(vel: f32, l0: f32, vmax: f32) -> f32 {
    return vel / max(l0 * vmax, MJ_MINVAL);
}

// mju_muscleGain: -force fl fv [N], gainprm = (range0, range1, force,
// scale, lmin, lmax, vmax, fpmax, fvmax), force resolved (scale not read)
fn mju_muscle_gain(len: f32, vel: f32, lengthrange: vec2<f32>, prm: array<f32, 9>) -> f32 {
    // unpack parameters
    let range = vec2<f32>(prm[0], prm[1]);
    let force = prm[2];
    let lmin = prm[4];
    let lmax = prm[5];
    let vmax = prm[6];
    let fvmax = prm[8];
    // optimum length
    let l0 = mju_muscle_optimum_length(lengthrange.x, lengthrange.y, range.x, range.y);
    // normalized length and velocity
    let l = mju_muscle_norm_length(len, lengthrange.x, range.x, l0);
    let v = mju_muscle_norm_velocity(vel, l0, vmax);
    // length and velocity curves
    let fl = mju_muscle_gain_length(l, lmin, lmax);
    let fv = mju_muscle_gain_velocity(v, fvmax);
    // compute fvl and scale, make it negative
    return -force * fl * fv;
}

// mju_muscleBias: -force fp [N], biasprm laid out as gainprm
fn mju_muscle_bias(len: f32, lengthrange: vec2<f32>, prm: array<f32, 9>) -> f32 {
    // unpack parameters
    let range = vec2<f32>(prm[0], prm[1]);
    let force = prm[2];
    let lmax = prm[5];
    let fpmax = prm[7];
    // optimum length
    let l0 = mju_muscle_optimum_length(lengthrange.x, lengthrange.y, range.x, range.y);
    // normalized length
    let l = mju_muscle_norm_length(len, lengthrange.x, range.x, l0);
    // half-quadratic to (1 + lmax)/2, linear beyond
    return -force * mju_muscle_bias_length(l, lmax, fpmax);
}

// mujoco's lengthrange [m] of the parameters
fn mju_muscle_lengthrange(p: Params) -> vec2<f32> {
    return vec2<f32>(p.lengthrange_lo, p.lengthrange_lo + p.lengthrange_span);
}

// mujoco's gainprm (= biasprm) of the parameters (scale 0: the force f0 is given)
fn mju_muscle_prm(p: Params) -> array<f32, 9> {
    let range_hi = p.range_lo + p.range_span;
    return array<f32, 9>(p.range_lo, range_hi, p.f0, 0.0, p.lmin, p.lmax, p.vmax, p.fpmax, p.fvmax);
}

// mju_muscleDynamicsTimescale: hard or quintic smooth switch
fn mju_muscle_dynamics_timescale(dctrl: f32, tau_act: f32, tau_deact: f32, smoothing_width: f32) -> f32 {
    // hard switching
    let tau_hard = select(tau_deact, tau_act, dctrl > 0.0);
    // smooth switching: scale by width, center around 0.5, rescale to bounds
    let s = mju_sigmoid(dctrl / max(smoothing_width, MJ_MINVAL) + 0.5);
    let tau_smooth = tau_deact + (tau_act - tau_deact) * s;
    return select(tau_smooth, tau_hard, smoothing_width < MJ_MINVAL);
}

// mju_muscleDynamics: act_dot = (ctrl - act)/tau
fn mju_muscle_dynamics(ctrl: f32, act: f32, tau_act: f32, tau_deact: f32, smoothing_width: f32) -> f32 {
    // clamp control and activation
    let ctrlclamp = clamp(ctrl, 0.0, 1.0);
    let actclamp = clamp(act, 0.0, 1.0);
    // timescales as in millard et al. (2013)
    let scale = 0.5 + 1.5 * actclamp;
    let tau_a = tau_act * scale;
    let tau_d = tau_deact / scale;
    let dctrl = ctrlclamp - act;
    let tau = mju_muscle_dynamics_timescale(dctrl, tau_a, tau_d, smoothing_width);
    // filter output
    return dctrl / max(tau, MJ_MINVAL);
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    // given act, as is; else steady activation for the control at t = 0
    let act = select(clamp(inp.drive, 0.0, 1.0), given.x, has_given);
    return vec4<f32>(act, 0.0, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    // activation dynamics
    let act_dot = mju_muscle_dynamics(inp.drive, x.x, p.tau_act, p.tau_deact, p.tausmooth);
    return vec4<f32>(act_dot, 0.0, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let act = x.x;
    // mujoco's lengthrange, gainprm = biasprm, gain and bias (negative)
    let lr = mju_muscle_lengthrange(p);
    let prm = mju_muscle_prm(p);
    let len = inp.length;
    let vel = inp.velocity;
    let gain = mju_muscle_gain(len, vel, lr, prm);
    let bias = mju_muscle_bias(len, lr, prm);
    // normalised length, velocity and curves for the channels
    let l0 = mju_muscle_optimum_length(lr.x, lr.y, prm[0], prm[1]);
    let l = mju_muscle_norm_length(len, lr.x, prm[0], l0);
    let v = mju_muscle_norm_velocity(vel, l0, p.vmax);
    let fl = mju_muscle_gain_length(l, p.lmin, p.lmax);
    let fv = mju_muscle_gain_velocity(v, p.fvmax);
    // tension positive
    let force = -(gain * act + bias);
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, act, l, v, -gain, -bias, fl, fv);
    o.state = vec4<f32>(act, 0.0, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f0;
}
