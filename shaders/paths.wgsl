// sampled tables, load-curve slots and input paths.
// twin of src/curves.rs (curve_lookup), src/model.rs (Curves::eval) and
// src/paths.rs (table_segment, eval_path_table, eval_path); same names, same
// order, same guards.

// the seven numbers live in two vectors, not an array: llvmpipe keeps
// vectors in registers but may spill a by-value array to memory
// exp(x) - 1 without cancellation near 0 (twin of real::expm1)
fn expm1(x: f32) -> f32 {
    let series = x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0)))));
    return select(exp(x) - 1.0, series, abs(x) < 0.1);
}

struct PackedPath {
    kind: u32,
    a: vec4<f32>,
    b: vec4<f32>,
}

// the segment of x in the table at offset off with len >= 2 points,
// xs[0] <= x < xs[len - 1], by bisection: hi with xs[hi - 1] <= x < xs[hi]
fn curve_lookup_bisect(off: u32, len: u32, x: f32) -> u32 {
    var lo = 0u;
    var hi = len - 1u;
    loop {
        if (hi - lo <= 1u) {
            break;
        }
        let mid = (lo + hi) / 2u;
        if (tables[off + mid] <= x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return hi;
}

// value and slope dy/dx of the table at offset off with len points
fn curve_lookup(off: u32, len: u32, x: f32) -> vec2<f32> {
    // empty tables are rejected before a run; be safe anyway
    if (len == 0u) {
        return vec2<f32>(0.0, 0.0);
    }
    // held beyond the ends
    if (len == 1u || x <= tables[off]) {
        return vec2<f32>(tables[off + len], 0.0);
    }
    if (x >= tables[off + len - 1u]) {
        return vec2<f32>(tables[off + 2u * len - 1u], 0.0);
    }
    let hi = curve_lookup_bisect(off, len, x);
    let lo = hi - 1u;
    // linear interpolation, the segment width is > 0 by validation
    let dx = tables[off + hi] - tables[off + lo];
    let slope = (tables[off + len + hi] - tables[off + len + lo]) / dx;
    return vec2<f32>(tables[off + len + lo] + slope * (x - tables[off + lo]), slope);
}

// mode of load-curve slot k: the pipeline's SLOT_MODE_k override, so the
// compiler keeps only the branch each slot needs
fn slot_mode(k: u32) -> u32 {
    var m = SLOT_MODE_0;
    m = select(m, SLOT_MODE_1, k == 1u);
    m = select(m, SLOT_MODE_2, k == 2u);
    m = select(m, SLOT_MODE_3, k == 3u);
    return m;
}

// value of load-curve slot k at x (constant, table; zero for other modes)
fn slot_eval(k: u32, x: f32) -> f32 {
    let s = cfg.slots[k];
    let mode = slot_mode(k);
    var v = 0.0;
    if (mode == CURVE_CONSTANT) {
        v = bitcast<f32>(s.w);
    } else if (mode == CURVE_TABLE) {
        v = curve_lookup(s.y, s.z, x).x;
    }
    return v;
}

// one packed path: word w of the path of muscle idx is at base + w * stride + idx
fn load_path(base: u32, stride: u32, idx: u32) -> PackedPath {
    var pp: PackedPath;
    pp.kind = paths[base + idx];
    pp.a.x = bitcast<f32>(paths[base + 1u * stride + idx]);
    pp.a.y = bitcast<f32>(paths[base + 2u * stride + idx]);
    pp.a.z = bitcast<f32>(paths[base + 3u * stride + idx]);
    pp.a.w = bitcast<f32>(paths[base + 4u * stride + idx]);
    pp.b.x = bitcast<f32>(paths[base + 5u * stride + idx]);
    pp.b.y = bitcast<f32>(paths[base + 6u * stride + idx]);
    pp.b.z = bitcast<f32>(paths[base + 7u * stride + idx]);
    return pp;
}

// the segment of the table path at offset off with len points holding x:
// 0 before the first point, len at or after the last, else j with
// xs[j - 1] <= x < xs[j]
fn table_segment(off: u32, len: u32, x: f32) -> u32 {
    if (len == 1u || x < tables[off]) {
        return 0u;
    }
    if (x >= tables[off + len - 1u]) {
        return len;
    }
    return curve_lookup_bisect(off, len, x);
}

// value and slope dy/dx of a table path at x, in the segment holding mid
// when x lies in it (ends included), else in the segment of x; linear, or
// cubic hermite with the slopes stored after the values
fn eval_path_table(off: u32, len: u32, hermite: bool, x: f32, mid: f32) -> vec2<f32> {
    // empty tables are rejected before a run; be safe anyway
    if (len == 0u) {
        return vec2<f32>(0.0, 0.0);
    }
    // the midpoint's segment when x lies in it, else x's own
    let jm = table_segment(off, len, mid);
    var inside = false;
    if (jm == 0u) {
        inside = x <= tables[off];
    } else if (jm == len) {
        inside = x >= tables[off + len - 1u];
    } else {
        inside = tables[off + jm - 1u] <= x && x <= tables[off + jm];
    }
    var j = jm;
    if (!inside) {
        j = table_segment(off, len, x);
    }
    // held beyond the ends
    if (j == 0u) {
        return vec2<f32>(tables[off + len], 0.0);
    }
    if (j == len) {
        return vec2<f32>(tables[off + 2u * len - 1u], 0.0);
    }
    let x0 = tables[off + j - 1u];
    let y0 = tables[off + len + j - 1u];
    let y1 = tables[off + len + j];
    // the segment width is > 0 by validation
    let dx = tables[off + j] - x0;
    let del = (y1 - y0) / dx;
    let u = x - x0;
    if (!hermite) {
        // linear
        return vec2<f32>(y0 + del * u, del);
    }
    // cubic hermite with the stored slopes
    let m0 = tables[off + 2u * len + j - 1u];
    let m1 = tables[off + 2u * len + j];
    let t = u / dx;
    let c2 = 3.0 * del - 2.0 * m0 - m1;
    let c3 = m0 + m1 - 2.0 * del;
    return vec2<f32>(y0 + u * (m0 + t * (c2 + t * c3)), m0 + t * (2.0 * c2 + 3.0 * c3 * t));
}

// value and time derivative [unit/s] of a packed path at clock s; a table
// is read in the piece of the substep's midpoint mid (see eval_path_table).
// kind_hint is the pipeline's LEN_KIND/DRV_KIND override: when every muscle's
// path has the same kind it names it, and the compiler drops the other
// branches (a software rasteriser would otherwise run them all, masked).
fn eval_path(pp: PackedPath, s: f32, mid: f32, inv_h: f32, kind_hint: u32) -> vec2<f32> {
    let p0 = pp.a.x;
    let p1 = pp.a.y;
    let p2 = pp.a.z;
    let p3 = pp.a.w;
    let p4 = pp.b.x;
    let p5 = pp.b.y;
    let kind = select(pp.kind, kind_hint, kind_hint != PATH_ANY);
    // constant
    var r = vec2<f32>(p0, 0.0);
    if (kind == PATH_STEP) {
        // step at p2
        r = vec2<f32>(select(p0, p1, s >= p2), 0.0);
    } else if (kind == PATH_PULSE) {
        // single pulse on [p2, p3)
        r = vec2<f32>(select(p0, p1, s >= p2 && s < p3), 0.0);
    } else if (kind == PATH_PULSE_TRAIN) {
        // pulse train: start p2, period p3, width p4, count p5
        let d = s - p2;
        let k = floor(d / p3);
        var rem = d - k * p3;
        var kk = k;
        // exact remainder whatever the division rounded to
        if (rem >= p3) {
            rem = rem - p3;
            kk = kk + 1.0;
        }
        if (rem < 0.0) {
            rem = rem + p3;
            kk = kk - 1.0;
        }
        let counted = p5 <= 0.0 || kk < p5;
        r = vec2<f32>(select(p0, p1, d >= 0.0 && counted && rem < p4), 0.0);
    } else if (kind == PATH_RAMP) {
        // ramp from p2 to p3 at p1 per substep
        let sc = clamp(s, p2, p3);
        let v = p0 + p1 * (sc - p2);
        r = vec2<f32>(v, select(0.0, p1 * inv_h, s >= p2 && s < p3));
    } else if (kind == PATH_SINE) {
        // sinusoid with angular rate p2 per substep
        let arg = p2 * s + p3;
        r = vec2<f32>(p0 + p1 * sin(arg), p1 * p2 * inv_h * cos(arg));
    } else if (kind == PATH_TABLE) {
        // sampled table at offset p0, length p1, hermite if p2 (x in substeps)
        let t = eval_path_table(u32(p0), u32(p1), p2 > 0.5, s, mid);
        r = vec2<f32>(t.x, t.y * inv_h);
    }
    return r;
}
