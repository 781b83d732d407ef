// a5: millard 2012 equilibrium muscle (opensim millard2012equilibriummuscle).
// twin of src/models/millard2012.rs: same functions, names and guards.
// state: x = (a, d, 0, 0), d = l - l_slack - l_m cos(alpha) the tendon stretch (0 if rigid).

// a smooth segmented curve as knots (x, y, slope d), scaled curviness per corner
struct MillardCurve {
    x: array<f32, 6>,
    y: array<f32, 6>,
    d: array<f32, 6>,
    c: array<f32, 5>,
    n: u32,
}

// the six control points of one quintic bezier corner
struct MillardCorner {
    px: array<f32, 6>,
    py: array<f32, 6>,
}

// 0.1 + 0.8 curviness (opensim scalecurviness), curviness above 1 acting as 1
fn millard_scale_curviness(curviness: f32) -> f32 {
    return 0.1 + 0.8 * min(curviness, 1.0);
}

// control points of the corner between two knots (calcquinticbeziercornercontrolpoints)
fn millard_corner(x0: f32, y0: f32, d0: f32, x1: f32, y1: f32, d1: f32, c: f32) -> MillardCorner {
    // tangent intersection; parallel tangents meet at the midpoint
    let par = abs(d0 - d1) <= MIL_ROOT_EPS;
    let den = select(d0 - d1, 1.0, par);
    let xc = select((y1 - y0 - x1 * d1 + x0 * d0) / den, 0.5 * (x1 + x0), par);
    let yc = (xc - x1) * d1 + y1;
    let x0m = x0 + c * (xc - x0);
    let y0m = y0 + c * (yc - y0);
    let x1m = x1 + c * (xc - x1);
    let y1m = y1 + c * (yc - y1);
    var cn: MillardCorner;
    cn.px = array<f32, 6>(x0, x0m, x0m, x1m, x1m, x1);
    cn.py = array<f32, 6>(y0, y0m, y0m, y1m, y1m, y1);
    return cn;
}

// quintic bezier value at u (bernstein form)
fn millard_bezier(u: f32, p: array<f32, 6>) -> f32 {
    let v = 1.0 - u;
    let u2 = u * u;
    let v2 = v * v;
    let u3 = u2 * u;
    let v3 = v2 * v;
    return p[0] * v2 * v3 + 5.0 * p[1] * u * v2 * v2 + 10.0 * p[2] * u2 * v3 + 10.0 * p[3] * u3 * v2
        + 5.0 * p[4] * u2 * u2 * v + p[5] * u2 * u3;
}

// quintic bezier derivative d/du
fn millard_bezier_du(u: f32, p: array<f32, 6>) -> f32 {
    let v = 1.0 - u;
    let u2 = u * u;
    let v2 = v * v;
    return 5.0 * ((p[1] - p[0]) * v2 * v2 + 4.0 * (p[2] - p[1]) * u * v2 * v + 6.0 * (p[3] - p[2]) * u2 * v2
        + 4.0 * (p[4] - p[3]) * u2 * u * v + (p[5] - p[4]) * u2 * u2);
}

// the bezier parameter u with x(u) = x: bracketed newton, at most mil_bezier_iters steps (opensim calcu)
fn millard_bezier_u(x: f32, px: array<f32, 6>) -> f32 {
    let span = max(px[5] - px[0], 1.0e-30);
    var u = clamp((x - px[0]) / span, 0.0, 1.0);
    var lo = 0.0;
    var hi = 1.0;
    for (var it = 0u; it < MIL_BEZIER_ITERS; it++) {
        let f = millard_bezier(u, px) - x;
        lo = select(lo, u, f < 0.0);
        hi = select(hi, u, f >= 0.0);
        let df = millard_bezier_du(u, px);
        let step = u - f / select(df, 1.0, df <= 0.0);
        let ok = df > 0.0 && step >= lo && step <= hi;
        let un = select(0.5 * (lo + hi), step, ok);
        // a fixed point: the iterations left would keep u (on llvmpipe the
        // loop ends once every lane is at one, and a lane that did not enter
        // it leaves at once)
        if (un == u) {
            break;
        }
        u = un;
    }
    return u;
}

// the bernstein basis of a corner (control points p0, p1, p1, p3, p3, p5) at u: values, then the
// slopes' weights of the differences p1 - p0, p3 - p1, p5 - p3
fn millard_corner_basis(u: f32) -> array<vec4<f32>, 2> {
    let v = 1.0 - u;
    let u2 = u * u;
    let v2 = v * v;
    let u4 = u2 * u2;
    let v4 = v2 * v2;
    let uv = 30.0 * u2 * v2;
    return array<vec4<f32>, 2>(
        vec4<f32>(v4 * v, 5.0 * u * v2 * v * (v + 2.0 * u), 5.0 * u2 * u * v * (2.0 * v + u), u4 * u),
        vec4<f32>(5.0 * v4, uv, 5.0 * u4, 0.0),
    );
}

// sum of the value row and the corner's control points p[0], p[1], p[3], p[5]
fn millard_corner_dot(b: vec4<f32>, p: array<f32, 6>) -> f32 {
    return b.x * p[0] + b.y * p[1] + b.z * p[3] + b.w * p[5];
}

// slope d/du of a corner from the slope row: e0 (p1 - p0) + e1 (p3 - p1) + e2 (p5 - p3)
fn millard_corner_slope(e: vec4<f32>, p: array<f32, 6>) -> f32 {
    return e.x * (p[1] - p[0]) + e.y * (p[3] - p[1]) + e.z * (p[5] - p[3]);
}

// a curve's segment held between evaluations (issue 26): the corner's control points in
// (abscissa, ordinate) order (exchanged for the inverse curve) and the last u there
struct MillardWarm {
    px: array<f32, 6>,
    py: array<f32, 6>,
    u: f32,
}

// what millard_warm_eval and millard_warm_damped return: the segment for the next evaluation, and values
struct MillardWarmOut {
    w: MillardWarm,
    val: vec2<f32>,
}

// a[i] of a knot array by selects (no per-lane memory on llvmpipe)
fn mil_pick(a: array<f32, 6>, i: u32) -> f32 {
    return select(select(select(select(select(a[0], a[1], i == 1u), a[2], i == 2u), a[3], i == 3u), a[4], i == 4u), a[5], i == 5u);
}

// a[i] of a curviness array by selects
fn mil_pick5(a: array<f32, 5>, i: u32) -> f32 {
    return select(select(select(select(a[0], a[1], i == 1u), a[2], i == 2u), a[3], i == 3u), a[4], i == 4u);
}

// the segment of a curve holding x and its bezier parameter (the slow path); outside the end knots
// the end segment (u clamped)
fn millard_locate(k: MillardCurve, x: f32, inverse: bool) -> MillardWarm {
    let n = k.n;
    var kxs = k.x;
    var kys = k.y;
    var kds = k.d;
    var kcs = k.c;
    // segment: the number of interior knots at or left of x (the knots past
    // n - 1 not taken); constant indices and selects only (an array indexed
    // by a lane's value is per-lane memory on llvmpipe)
    var i = 0u;
    i = select(i, 1u, x >= select(k.x[1], k.y[1], inverse) && 1u < n - 1u);
    i = select(i, 2u, x >= select(k.x[2], k.y[2], inverse) && 2u < n - 1u);
    i = select(i, 3u, x >= select(k.x[3], k.y[3], inverse) && 3u < n - 1u);
    i = select(i, 4u, x >= select(k.x[4], k.y[4], inverse) && 4u < n - 1u);
    let cn = millard_corner(mil_pick(k.x, i), mil_pick(k.y, i), mil_pick(k.d, i), mil_pick(k.x, i + 1u), mil_pick(k.y, i + 1u), mil_pick(k.d, i + 1u), mil_pick5(k.c, i));
    var w: MillardWarm;
    w.px = cn.px;
    w.py = cn.py;
    if (inverse) {
        w.px = cn.py;
        w.py = cn.px;
    }
    w.u = millard_bezier_u(x, w.px);
    return w;
}

// value and slope at x of the curve whose segment holding x is w, linear outside the end knots
fn millard_segment_eval(k: MillardCurve, w: MillardWarm, x: f32, inverse: bool) -> vec2<f32> {
    // the last knot at index 5 (the knots are padded with it): constant indices
    let b = millard_corner_basis(w.u);
    let y_in = millard_corner_dot(b[0], w.py);
    let dxdu = millard_corner_slope(b[1], w.px);
    let dy_in = millard_corner_slope(b[1], w.py) / select(dxdu, 1.0, dxdu == 0.0);
    // linear continuation outside the end knots
    let x_first = select(k.x[0], k.y[0], inverse);
    let y_first = select(k.y[0], k.x[0], inverse);
    let d_first = select(k.d[0], 1.0 / k.d[0], inverse);
    let x_last = select(k.x[5], k.y[5], inverse);
    let y_last = select(k.y[5], k.x[5], inverse);
    let d_last = select(k.d[5], 1.0 / k.d[5], inverse);
    let below = x < x_first;
    let above = x > x_last;
    let y_lo = y_first + d_first * (x - x_first);
    let y_hi = y_last + d_last * (x - x_last);
    let y = select(select(y_in, y_hi, above), y_lo, below);
    let dy = select(select(dy_in, d_last, above), d_first, below);
    return vec2<f32>(y, dy);
}

// value and slope of a curve at x (inverse: x and y exchanged), linear outside the end knots
fn millard_curve_eval(k: MillardCurve, x: f32, inverse: bool) -> vec2<f32> {
    let w = millard_locate(k, x, inverse);
    return millard_segment_eval(k, w, x, inverse);
}

// one newton step of x(u) = x from u: (u' clamped to [0, 1], |step| unclamped, |x(u) - x|)
fn millard_polish(x: f32, u: f32, px: array<f32, 6>) -> vec3<f32> {
    let b = millard_corner_basis(u);
    let f = millard_corner_dot(b[0], px) - x;
    let df = millard_corner_slope(b[1], px);
    let step = f / select(df, 1.0, df <= 0.0);
    return vec3<f32>(clamp(u - step, 0.0, 1.0), abs(step), abs(f));
}

// millard_curve_eval from the segment w of an earlier evaluation: newton from w.u while x is in
// w's span (mil_warm_min steps, then until converged, at most mil_warm_iters), else or if not
// converged located anew (the slow path); outside the end knots and with skip nothing to converge
fn millard_warm_eval(k: MillardCurve, w: MillardWarm, x: f32, inverse: bool, skip: bool) -> MillardWarmOut {
    // the last knot at index 5 (the knots are padded with it): constant indices
    let x_first = select(k.x[0], k.y[0], inverse);
    let x_last = select(k.x[5], k.y[5], inverse);
    let free = skip || x < x_first || x > x_last;
    var ok = free || (x >= w.px[0] && x <= w.px[5]);
    var v = w;
    if (ok) {
        // x(u) at rounding: |x(u) - x| within the residual test of |x| (or 1)
        let at_rounding = MIL_WARM_RES * max(abs(x), 1.0);
        for (var it = 0u; it < MIL_WARM_ITERS; it++) {
            let s = millard_polish(x, v.u, v.px);
            v.u = s.x;
            ok = s.y <= MIL_WARM_TOL || s.z <= at_rounding || free;
            if (it + 1u >= MIL_WARM_MIN && ok) {
                break;
            }
        }
    }
    if (!ok) {
        v = millard_locate(k, x, inverse);
    }
    var o: MillardWarmOut;
    o.w = v;
    o.val = millard_segment_eval(k, v, x, inverse);
    return o;
}

// active force-length knots (createfiberactiveforcelengthcurve, x2 = 1, curviness 1)
fn millard_afl_curve(x0: f32, x1: f32, x3: f32, dydx: f32, ylow: f32) -> MillardCurve {
    let c = millard_scale_curviness(1.0);
    let x2 = 1.0;
    let x_delta = 0.05 * x2;
    let xs = x2 - x_delta;
    let y0 = 0.0;
    let y1 = 1.0 - dydx * (xs - x1);
    let dydx01 = 1.25 * (y1 - y0) / (x1 - x0);
    let x01 = x0 + 0.5 * (x1 - x0);
    let y01 = y0 + 0.5 * (y1 - y0);
    let x1s = x1 + 0.5 * (xs - x1);
    let y1s = y1 + 0.5 * (1.0 - y1);
    let y2 = 1.0;
    let y3 = 0.0;
    let x23 = (x2 + x_delta) + 0.5 * (x3 - (x2 + x_delta));
    let y23 = y2 + 0.5 * (y3 - y2);
    let dydx23 = (y3 - y2) / ((x3 - x_delta) - (x2 + x_delta));
    var k: MillardCurve;
    k.x = array<f32, 6>(x0, x01, x1s, x2, x23, x3);
    k.y = array<f32, 6>(ylow, y01, y1s, y2, y23, ylow);
    k.d = array<f32, 6>(0.0, dydx01, dydx, 0.0, dydx23, 0.0);
    k.c = array<f32, 5>(c, c, c, c, c);
    k.n = 6u;
    return k;
}

// force-velocity knots (createfiberforcevelocitycurve; the inverse curve uses the same knots)
fn millard_fv_curve(fmax_e: f32, dydx_c: f32, dydx_near_c: f32, dydx_iso: f32, dydx_e: f32, dydx_near_e: f32, conc_curv: f32, ecc_curv: f32) -> MillardCurve {
    let cc = millard_scale_curviness(conc_curv);
    let ce = millard_scale_curviness(ecc_curv);
    let xc = -1.0;
    let yc = 0.0;
    let x_near_c = -0.9;
    let y_near_c = yc + 0.5 * dydx_near_c * (x_near_c - xc) + 0.5 * dydx_c * (x_near_c - xc);
    let xe = 1.0;
    let ye = fmax_e;
    let x_near_e = 0.9;
    let y_near_e = ye + 0.5 * dydx_near_e * (x_near_e - xe) + 0.5 * dydx_e * (x_near_e - xe);
    var k: MillardCurve;
    k.x = array<f32, 6>(xc, x_near_c, 0.0, x_near_e, xe, xe);
    k.y = array<f32, 6>(yc, y_near_c, 1.0, y_near_e, ye, ye);
    k.d = array<f32, 6>(dydx_c, dydx_near_c, dydx_iso, dydx_near_e, dydx_e, dydx_e);
    k.c = array<f32, 5>(cc, cc, ce, ce, ce);
    k.n = 5u;
    return k;
}

// passive fiber force-length knots (createfiberforcelengthcurve)
fn millard_fpe_curve(e_zero: f32, e_iso: f32, k_low: f32, k_iso: f32, curv: f32) -> MillardCurve {
    let c = millard_scale_curviness(curv);
    let x_zero = 1.0 + e_zero;
    let x_iso = 1.0 + e_iso;
    let delta_x = min(0.1 * (1.0 / k_iso), 0.1 * (x_iso - x_zero));
    let x_low = x_zero + delta_x;
    let x_foot = x_zero + 0.5 * (x_low - x_zero);
    let y_low = k_low * (x_low - x_foot);
    var k: MillardCurve;
    k.x = array<f32, 6>(x_zero, x_low, x_iso, x_iso, x_iso, x_iso);
    k.y = array<f32, 6>(0.0, y_low, 1.0, 1.0, 1.0, 1.0);
    k.d = array<f32, 6>(0.0, k_low, k_iso, k_iso, k_iso, k_iso);
    k.c = array<f32, 5>(c, c, c, c, c);
    k.n = 3u;
    return k;
}

// tendon force-length knots in l_t/l_slack (createtendonforcelengthcurve)
fn millard_tfl_curve(e_iso: f32, k_iso: f32, f_toe: f32, curv: f32) -> MillardCurve {
    let c = millard_scale_curviness(curv);
    let x_iso = 1.0 + e_iso;
    let x_toe = (f_toe - 1.0) / k_iso + x_iso;
    let x_foot = 1.0 + (x_toe - 1.0) / 10.0;
    let y_toe_mid = f_toe * 0.5;
    let x_toe_mid = (y_toe_mid - 1.0) / k_iso + x_iso;
    let dydx_toe_mid = y_toe_mid / (x_toe_mid - x_foot);
    let x_toe_ctrl = x_foot + 0.5 * (x_toe_mid - x_foot);
    let y_toe_ctrl = dydx_toe_mid * (x_toe_ctrl - x_foot);
    var k: MillardCurve;
    k.x = array<f32, 6>(1.0, x_toe_ctrl, x_toe, x_toe, x_toe, x_toe);
    k.y = array<f32, 6>(0.0, y_toe_ctrl, f_toe, f_toe, f_toe, f_toe);
    k.d = array<f32, 6>(0.0, dydx_toe_mid, k_iso, k_iso, k_iso, k_iso);
    k.c = array<f32, 5>(c, c, c, c, c);
    k.n = 3u;
    return k;
}

// the muscle's curves as its mode makes them
struct MillardCurves {
    afl: MillardCurve,
    fv: MillardCurve,
    fvi: MillardCurve,
    fpe: MillardCurve,
    tfl: MillardCurve,
}

// true for the undamped elastic ("classic") model
fn millard_is_classic(p: Params) -> bool {
    return p.rigid_tendon < 0.5 && p.fiber_damping < MIL_MIN_DAMPING;
}

// the curves with the mode changes of extendfinalizefromproperties and the fitted stiffnesses
fn millard_curves(p: Params) -> MillardCurves {
    let classic = millard_is_classic(p);
    let ylow = select(0.0, max(p.afl_min, MIL_AFL_MIN_CLASSIC), classic);
    var cv: MillardCurves;
    cv.afl = millard_afl_curve(p.afl_l_min, p.afl_l_trans, p.afl_l_max, p.afl_slope, ylow);
    let at_c = select(0.0, max(p.fv_conc_slope_vmax, 0.5 * p.fv_conc_slope_near), classic);
    let at_e = select(0.0, max(p.fv_ecc_slope_vmax, 0.5 * p.fv_ecc_slope_near), classic);
    let fmax_e = 1.0 + p.fv_ecc_gain;
    cv.fv = millard_fv_curve(fmax_e, at_c, p.fv_conc_slope_near, p.fv_iso_slope, at_e, p.fv_ecc_slope_near, p.fv_conc_curv, p.fv_ecc_curv);
    cv.fvi = millard_fv_curve(fmax_e, 0.5 * p.fv_conc_slope_near, p.fv_conc_slope_near, p.fv_iso_slope, 0.5 * p.fv_ecc_slope_near, p.fv_ecc_slope_near, p.fv_conc_curv, p.fv_ecc_curv);
    let fpe_k = select(p.fpe_k_iso, 2.0 / (p.fpe_e_iso - p.fpe_e_zero), p.fpe_k_iso <= 0.0);
    cv.fpe = millard_fpe_curve(p.fpe_e_zero, p.fpe_e_iso, p.fpe_k_low, fpe_k, p.fpe_curv);
    let tfl_k = select(p.tfl_k_iso, 1.375 / p.tfl_e_iso, p.tfl_k_iso <= 0.0);
    cv.tfl = millard_tfl_curve(p.tfl_e_iso, tfl_k, p.tfl_f_toe, p.tfl_curv);
    return cv;
}

// activation rate of the first-order model (musclefirstorderactivationdynamicmodel)
fn millard_activation_rate(u: f32, a: f32, a_min: f32, tau_act: f32, tau_deact: f32) -> f32 {
    let ac = clamp(a, a_min, 1.0);
    let k = 0.5 + 1.5 * ac;
    let tau = select(tau_deact / k, tau_act * k, u > ac);
    return (u - ac) / tau;
}

// pennation geometry: (h, sin alpha_max, cos alpha_max, l_min, l_pen)
struct MillardGeometry {
    h: f32,
    sin_max: f32,
    cos_max: f32,
    l_min: f32,
    l_pen: f32,
}

fn millard_geometry(p: Params) -> MillardGeometry {
    let amax = min(p.alpha_max, MIL_HALF_PI);
    var g: MillardGeometry;
    g.h = p.l_opt * sin(p.alpha_opt);
    g.sin_max = sin(amax);
    g.cos_max = cos(amax);
    g.l_pen = select(0.01 * p.l_opt, g.h / max(g.sin_max, 1.0e-30), amax > MIL_SIGNIFICANT_REAL);
    g.l_min = max(max(p.afl_l_min * p.l_opt, g.l_pen), MIL_SIGNIFICANT_REAL);
    return g;
}

// (sin alpha, cos alpha, alpha) at fiber length l_m (calcpennationangle)
fn millard_pennation(p: Params, l_m: f32, h: f32, sin_max: f32, l_pen: f32) -> vec3<f32> {
    let amax = min(p.alpha_max, MIL_HALF_PI);
    let s = h / l_m;
    let capped = s >= sin_max || l_m <= l_pen;
    let penn = p.alpha_opt > 1.1920929e-7;
    // sin of the angle, and cos as sqrt(1 - sin^2) (= cos(asin): no
    // transcendental in the force path, llvmpipe's f32 ones are coarse)
    let sin_a = select(0.0, select(min(s, 1.0), sin_max, capped), penn);
    let cos_a = sqrt(max(1.0 - sin_a * sin_a, 0.0));
    // (the angle only for the outputs: its asin skipped when not pennated)
    var alpha = 0.0;
    if (penn) {
        alpha = select(asin(min(s, 1.0)), amax, capped);
    }
    return vec3<f32>(sin_a, cos_a, alpha);
}

// the damped fiber velocity (v, f_v(v)): (a f_l f_v(v) + f_pe + beta v) cos = f_t (calcdampednormfibervelocity):
// newton on v from the inverse-curve guess (the slow path of millard_warm_damped)
fn millard_damped_velocity(a: f32, fal: f32, fpe: f32, fse: f32, beta: f32, cos_a: f32, cv: MillardCurves) -> vec2<f32> {
    return mil_damped_solve(a, fal, fpe, fse, beta, cos_a, cv).val;
}

// millard_damped_velocity with the force-velocity segment of its root: the rust twin's arithmetic,
// the curve located and evaluated once per iterate at the loop's top (the bracket from the first),
// the loop left at a fixed point, where the iterations left would keep v, lo and hi (on llvmpipe a
// loop's body runs once on lanes that need none of it: one location there, not three)
fn mil_damped_solve(a: f32, fal: f32, fpe: f32, fse: f32, beta: f32, cos_a: f32, cv: MillardCurves) -> MillardWarmOut {
    let g = MIL_GUESS_FLOOR;
    // guess: the undamped solution with floored a, f_l, cos(alpha), clamped to [-1, 1]
    let fv_guess = (fse / max(cos_a, g) - fpe) / (max(a, g) * max(fal, g));
    var v = clamp(millard_curve_eval(cv.fvi, fv_guess, true).x, -1.0, 1.0);
    let c = max(cos_a, MIL_COS_MIN);
    var lo = v;
    var hi = v;
    var wl: MillardWarm;
    var fv = vec2<f32>(0.0);
    for (var it = 0u; it <= MIL_DAMPED_ITERS; it++) {
        // the force-velocity curve at v, and the segment holding v
        wl = millard_locate(cv.fv, v, false);
        fv = millard_segment_eval(cv.fv, wl, v, false);
        let r = (a * fal * fv.x + fpe + beta * v) * c - fse;
        if (it == 0u) {
            // the residual rises at least at beta cos(alpha): bracket from the guess
            let w = r / (beta * c);
            lo = select(v, v - w, r > 0.0);
            hi = select(v - w, v, r > 0.0);
        }
        if (it == MIL_DAMPED_ITERS) {
            break;
        }
        let dr = (a * fal * fv.y + beta) * c;
        lo = select(lo, v, r < 0.0);
        hi = select(hi, v, r >= 0.0);
        let step = v - r / dr;
        let vn = select(0.5 * (lo + hi), step, step >= lo && step <= hi);
        // a fixed point (see millard_bezier_u): f_v is already at v
        if (vn == v) {
            break;
        }
        v = vn;
    }
    var o: MillardWarmOut;
    o.w = wl;
    o.val = vec2<f32>(v, fv.x);
    return o;
}

// millard_damped_velocity from the force-velocity segment w of an earlier evaluation: newton in the
// segment's u on r(u) = (a f_l y(u) + f_pe + beta x(u)) cos - f_t (no inversion in the loop); a lane
// whose root left the segment or that did not converge takes the slow path and locates its segment
fn millard_warm_damped(a: f32, fal: f32, fpe: f32, fse: f32, beta: f32, cos_a: f32, cv: MillardCurves, w: MillardWarm, skip: bool) -> MillardWarmOut {
    let c = max(cos_a, MIL_COS_MIN);
    let af = a * fal;
    var v = w;
    var ok = skip;
    for (var it = 0u; it < MIL_WARM_ITERS; it++) {
        let b = millard_corner_basis(v.u);
        let xu = millard_corner_dot(b[0], v.px);
        let yu = millard_corner_dot(b[0], v.py);
        let dxu = millard_corner_slope(b[1], v.px);
        let dyu = millard_corner_slope(b[1], v.py);
        let r = (af * yu + fpe + beta * xu) * c - fse;
        let dr = (af * dyu + beta * dxu) * c;
        let step = r / select(dr, 1.0, dr <= 0.0);
        // held within the tolerance of the segment (a root that close past the end knot converges here)
        let un = v.u - step;
        // converged: a residual at rounding (the step from it also kept), or a small step that the
        // hold did not cut
        let terms = abs(af * yu) + abs(fpe) + abs(beta * xu) + abs(fse);
        let flat = abs(r) <= MIL_WARM_RES * terms;
        v.u = select(clamp(un, -MIL_WARM_HOLD, 1.0 + MIL_WARM_HOLD), v.u, flat);
        ok = flat || (abs(step) <= MIL_WARM_TOL && un == v.u) || skip;
        if (it + 1u >= MIL_WARM_MIN && ok) {
            break;
        }
    }
    var o: MillardWarmOut;
    if (ok) {
        o.w = v;
        let b = millard_corner_basis(v.u);
        o.val = vec2<f32>(millard_corner_dot(b[0], v.px), millard_corner_dot(b[0], v.py));
    } else {
        o = mil_damped_solve(a, fal, fpe, fse, beta, cos_a, cv);
    }
    return o;
}

// a curve picked field by field: b where c, else a (wgsl selects no structs)
fn mil_select_curve(a: MillardCurve, b: MillardCurve, c: bool) -> MillardCurve {
    var k: MillardCurve;
    k.x = array<f32, 6>(select(a.x[0], b.x[0], c), select(a.x[1], b.x[1], c), select(a.x[2], b.x[2], c), select(a.x[3], b.x[3], c), select(a.x[4], b.x[4], c), select(a.x[5], b.x[5], c));
    k.y = array<f32, 6>(select(a.y[0], b.y[0], c), select(a.y[1], b.y[1], c), select(a.y[2], b.y[2], c), select(a.y[3], b.y[3], c), select(a.y[4], b.y[4], c), select(a.y[5], b.y[5], c));
    k.d = array<f32, 6>(select(a.d[0], b.d[0], c), select(a.d[1], b.d[1], c), select(a.d[2], b.d[2], c), select(a.d[3], b.d[3], c), select(a.d[4], b.d[4], c), select(a.d[5], b.d[5], c));
    k.c = array<f32, 5>(select(a.c[0], b.c[0], c), select(a.c[1], b.c[1], c), select(a.c[2], b.c[2], c), select(a.c[3], b.c[3], c), select(a.c[4], b.c[4], c));
    k.n = select(a.n, b.n, c);
    return k;
}

// a warm segment picked field by field: b where c, else a
fn mil_select_warm(a: MillardWarm, b: MillardWarm, c: bool) -> MillardWarm {
    var w: MillardWarm;
    w.px = array<f32, 6>(select(a.px[0], b.px[0], c), select(a.px[1], b.px[1], c), select(a.px[2], b.px[2], c), select(a.px[3], b.px[3], c), select(a.px[4], b.px[4], c), select(a.px[5], b.px[5], c));
    w.py = array<f32, 6>(select(a.py[0], b.py[0], c), select(a.py[1], b.py[1], c), select(a.py[2], b.py[2], c), select(a.py[3], b.py[3], c), select(a.py[4], b.py[4], c), select(a.py[5], b.py[5], c));
    w.u = select(a.u, b.u, c);
    return w;
}

// the warm segments of a muscle before its first evaluation: afl, fpe, tfl at 1, fv (damped, rigid)
// at 0, fvi at 1
fn millard_warm_start(cv: MillardCurves) -> array<MillardWarm, 6> {
    return array<MillardWarm, 6>(
        millard_locate(cv.afl, 1.0, false),
        millard_locate(cv.fpe, 1.0, false),
        millard_locate(cv.tfl, 1.0, false),
        millard_locate(cv.fv, 0.0, false),
        millard_locate(cv.fv, 0.0, false),
        millard_locate(cv.fvi, 1.0, true),
    );
}

// the warm segments the evaluations of this invocation hand on (issue 26), set by model_reset
// before each step's outputs (a first-evaluation test inside the evaluation would run its six locations
// at every evaluation on llvmpipe, which runs an untaken branch masked). only starting points (any
// start gives the same values), so a caller that changes the parameters within an invocation
// needs no reset. the curves and the geometry are rebuilt at each evaluation (loop-invariant, the
// compiler hoists them; held copies across the time loop measured slower)
var<private> mil_warm: array<MillardWarm, 6>;

// everything one evaluation of the muscle produces (normalised forces)
struct MillardEval {
    l_m: f32,
    alpha: f32,
    cos_a: f32,
    v_m: f32,
    f_act: f32,
    f_pas: f32,
    f_t: f32,
    d_dot: f32,
}

// the muscle at mt length len, rate len_dot, activation state a, stretch state d: its curves,
// geometry and warm segments built for p, then millard_eval_warm
fn millard_eval(p: Params, len: f32, len_dot: f32, a: f32, d: f32) -> MillardEval {
    let cv = millard_curves(p);
    let geo = millard_geometry(p);
    mil_warm = millard_warm_start(cv);
    return millard_eval_warm(p, cv, geo, len, len_dot, a, d);
}

// millard_eval from the warm segments the invocation holds (model_reset, then each evaluation)
fn mil_eval_held(p: Params, len: f32, len_dot: f32, a: f32, d: f32) -> MillardEval {
    return millard_eval_warm(p, millard_curves(p), millard_geometry(p), len, len_dot, a, d);
}

// millard_eval with the curves cv and geometry geo built, from the warm segments mil_warm (updated)
fn millard_eval_warm(p: Params, cv: MillardCurves, geo: MillardGeometry, len: f32, len_dot: f32, a: f32, d: f32) -> MillardEval {
    let rigid = p.rigid_tendon >= 0.5;
    let damped = p.fiber_damping >= MIL_MIN_DAMPING;
    let beta = select(0.0, p.fiber_damping, damped);
    let ac = clamp(a, p.a_min, 1.0);
    let h = geo.h;
    // fiber length along the tendon: from the stretch state, or the slack tendon if rigid
    let stretch = select(d, 0.0, rigid);
    let l_at = len - p.l_slack - stretch;
    // below the pennation model's along-tendon minimum the fiber takes its minimum (calcfiberlength)
    let short = l_at < geo.l_pen * geo.cos_max;
    let l_raw = select(sqrt(h * h + l_at * l_at), geo.l_pen, short);
    let l_m = max(l_raw, geo.l_min);
    // on the bound the tendon takes the rest of the length (and is slack if rigid)
    let at_min = l_raw < geo.l_min || short;
    let pen = millard_pennation(p, l_m, h, geo.sin_max, geo.l_pen);
    let cos_a = pen.y;
    let alpha = pen.z;
    let cos_d = max(cos_a, MIL_COS_MIN);
    let strain = select(stretch, len - l_m * cos_a - p.l_slack, at_min) / p.l_slack;
    let l_norm = l_m / p.l_opt;
    let wa = millard_warm_eval(cv.afl, mil_warm[0], l_norm, false, false);
    mil_warm[0] = wa.w;
    let wp = millard_warm_eval(cv.fpe, mil_warm[1], l_norm, false, false);
    mil_warm[1] = wp.w;
    let wt = millard_warm_eval(cv.tfl, mil_warm[2], 1.0 + strain, false, false);
    mil_warm[2] = wt.w;
    let fal = wa.val.x;
    let fpe = wp.val.x;
    let fse = wt.val.x;
    let v_scale = p.v_max * p.l_opt;
    // fiber velocity: kinematic (rigid), closed form (undamped) or damped equilibrium. the rigid and
    // the undamped lanes share one curve evaluation (f_v at the kinematic velocity, or the inverse
    // curve at the force balance's f_v): on llvmpipe every branch runs, masked, on every lane
    var v_norm: f32;
    var fv: f32;
    if (damped && !rigid) {
        let wd = millard_warm_damped(ac, fal, fpe, fse, beta, cos_a, cv, mil_warm[3], false);
        mil_warm[3] = wd.w;
        v_norm = wd.val.x;
        fv = wd.val.y;
    } else {
        let v_rigid = select(cos_a * len_dot / v_scale, 0.0, at_min);
        let fv_classic = (fse / cos_d - fpe) / max(ac * fal, 1.0e-30);
        let k = mil_select_curve(cv.fvi, cv.fv, rigid);
        let ws = mil_select_warm(mil_warm[5], mil_warm[4], rigid);
        let wr = millard_warm_eval(k, ws, select(fv_classic, v_rigid, rigid), !rigid, rigid && at_min);
        mil_warm[4] = mil_select_warm(mil_warm[4], wr.w, rigid);
        mil_warm[5] = mil_select_warm(mil_warm[5], wr.w, !rigid);
        v_norm = select(wr.val.x, v_rigid, rigid);
        fv = select(fv_classic, select(wr.val.x, 1.0, at_min), rigid);
    }
    // fiber on its lower bound and shortening: clamped (isfiberstateclamped)
    let clamped = (l_m <= geo.l_min && v_norm <= 0.0) || l_m < geo.l_min;
    v_norm = select(v_norm, 0.0, clamped);
    fv = select(fv, 1.0, clamped);
    let f_act = select(ac * fal * fv, 0.0, clamped);
    let f_pas = select(fpe + beta * v_norm, 0.0, clamped);
    // rigid: a fiber force below zero is cut to zero
    let f_fiber = select(f_act + f_pas, max(f_act + f_pas, 0.0), rigid);
    var ev: MillardEval;
    ev.l_m = l_m;
    ev.alpha = alpha;
    ev.cos_a = cos_a;
    ev.v_m = v_norm * v_scale;
    ev.f_act = f_act;
    ev.f_pas = f_pas;
    ev.f_t = select(fse, f_fiber * cos_a, rigid);
    ev.d_dot = select(len_dot - ev.v_m / cos_d, 0.0, rigid);
    return ev;
}

// tendon stretch d = l - l_slack - l_m cos(alpha) of fiber length l_m
fn millard_stretch_of(p: Params, len: f32, l_m: f32) -> f32 {
    let geo = millard_geometry(p);
    let l = max(l_m, geo.l_min);
    let pen = millard_pennation(p, l, geo.h, geo.sin_max, geo.l_pen);
    return len - p.l_slack - l * pen.y;
}

// opensim's static fiber equilibrium at activation ac: (ac f_l + f_pe) cos = f_t, by bisection
fn millard_equilibrium(p: Params, len: f32, ac: f32) -> f32 {
    let cv = millard_curves(p);
    let geo = millard_geometry(p);
    let h = geo.h;
    let l_at = max(len - p.l_slack, 0.0);
    var lo = geo.l_min;
    var hi = max(sqrt(h * h + l_at * l_at), geo.l_min);
    for (var it = 0u; it < MIL_INIT_ITERS; it++) {
        let mid = 0.5 * (lo + hi);
        let pen = millard_pennation(p, mid, h, geo.sin_max, geo.l_pen);
        let l_norm = mid / p.l_opt;
        let fal = millard_curve_eval(cv.afl, l_norm, false).x;
        let fpe = millard_curve_eval(cv.fpe, l_norm, false).x;
        let lt_norm = (len - mid * pen.y) / p.l_slack;
        let fse = millard_curve_eval(cv.tfl, lt_norm, false).x;
        let r = (ac * fal + fpe) * pen.y - fse;
        lo = select(lo, mid, r < 0.0);
        hi = select(hi, mid, r >= 0.0);
    }
    return 0.5 * (lo + hi);
}

// the warm segments of p's curves, set anew by the driver before every step's outputs (so that a
// run's values do not depend on where its time segments, the dispatches, begin: each step's warm
// starts come from its own outputs' evaluation)
fn model_reset(p: Params) {
    mil_warm = millard_warm_start(millard_curves(p));
}

fn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {
    let rigid = p.rigid_tendon >= 0.5;
    if (has_given) {
        // given (a, l_fiber), both clamped as opensim's setters do
        let a = clamp(given.x, p.a_min, 1.0);
        let d = select(millard_stretch_of(p, inp.length, given.y), 0.0, rigid);
        return vec4<f32>(a, d, 0.0, 0.0);
    }
    // activation steady for u(0), then the static fiber equilibrium
    let a = clamp(inp.drive, p.a_min, 1.0);
    let l_m = millard_equilibrium(p, inp.length, a);
    let d = select(millard_stretch_of(p, inp.length, l_m), 0.0, rigid);
    return vec4<f32>(a, d, 0.0, 0.0);
}

fn model_deriv(p: Params, inp: Inputs, x: vec4<f32>) -> vec4<f32> {
    let u = clamp(inp.drive, 0.0, 1.0);
    let a_dot = millard_activation_rate(u, x.x, p.a_min, p.tau_act, p.tau_deact);
    let ev = mil_eval_held(p, inp.length, inp.velocity, x.x, x.y);
    return vec4<f32>(a_dot, ev.d_dot, 0.0, 0.0);
}

fn model_outputs(p: Params, inp: Inputs, x: vec4<f32>) -> Outputs {
    let ac = clamp(x.x, p.a_min, 1.0);
    let ev = mil_eval_held(p, inp.length, inp.velocity, x.x, x.y);
    // forces in newtons
    let force = p.f_max * ev.f_t;
    var o: Outputs;
    o.force = force;
    o.ch = array<f32, MAX_CHANNELS>(force, ac, ev.l_m, ev.v_m, p.f_max * ev.f_act, p.f_max * ev.f_pas, ev.alpha, ev.f_t);
    o.state = vec4<f32>(x.x, ev.l_m, 0.0, 0.0);
    return o;
}

fn model_force_scale(p: Params) -> f32 {
    return p.f_max;
}
