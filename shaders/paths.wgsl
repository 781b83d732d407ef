// sampled tables, load-curve slots and input paths.
// twin of src/curves.rs (curve_lookup), src/model.rs (Curves::eval) and
// src/paths.rs (eval_path); same names, same order, same guards.

struct PackedPath {
    kind: u32,
    p: array<f32, PATH_PARAMS>,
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
    // bisection: xs[lo] <= x < xs[hi]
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
    // linear interpolation, the segment width is > 0 by validation
    let dx = tables[off + hi] - tables[off + lo];
    let slope = (tables[off + len + hi] - tables[off + len + lo]) / dx;
    return vec2<f32>(tables[off + len + lo] + slope * (x - tables[off + lo]), slope);
}

// mode of load-curve slot k
fn slot_mode(k: u32) -> u32 {
    return cfg.slots[k].x;
}

// value of load-curve slot k at x (constant, table; zero for other modes)
fn slot_eval(k: u32, x: f32) -> f32 {
    let s = cfg.slots[k];
    if (s.x == CURVE_CONSTANT) {
        return bitcast<f32>(s.w);
    }
    if (s.x == CURVE_TABLE) {
        return curve_lookup(s.y, s.z, x).x;
    }
    return 0.0;
}

// one packed path: word w of the path of muscle idx is at base + w * stride + idx
fn load_path(base: u32, stride: u32, idx: u32) -> PackedPath {
    var pp: PackedPath;
    pp.kind = paths[base + idx];
    for (var w = 0u; w < PATH_PARAMS; w++) {
        pp.p[w] = bitcast<f32>(paths[base + (w + 1u) * stride + idx]);
    }
    return pp;
}

// value and time derivative [unit/s] of a packed path at clock s
fn eval_path(pp: PackedPath, s: f32, inv_h: f32) -> vec2<f32> {
    let p = pp.p;
    switch (pp.kind) {
        // constant
        case PATH_CONSTANT: {
            return vec2<f32>(p[0], 0.0);
        }
        // step at p2
        case PATH_STEP: {
            return vec2<f32>(select(p[0], p[1], s >= p[2]), 0.0);
        }
        // single pulse on [p2, p3)
        case PATH_PULSE: {
            return vec2<f32>(select(p[0], p[1], s >= p[2] && s < p[3]), 0.0);
        }
        // pulse train: start p2, period p3, width p4, count p5
        case PATH_PULSE_TRAIN: {
            let r = s - p[2];
            let k = floor(r / p[3]);
            var rem = r - k * p[3];
            var kk = k;
            // exact remainder whatever the division rounded to
            if (rem >= p[3]) {
                rem = rem - p[3];
                kk = kk + 1.0;
            }
            if (rem < 0.0) {
                rem = rem + p[3];
                kk = kk - 1.0;
            }
            let counted = p[5] <= 0.0 || kk < p[5];
            return vec2<f32>(select(p[0], p[1], r >= 0.0 && counted && rem < p[4]), 0.0);
        }
        // ramp from p2 to p3 at p1 per substep
        case PATH_RAMP: {
            let sc = clamp(s, p[2], p[3]);
            let v = p[0] + p[1] * (sc - p[2]);
            return vec2<f32>(v, select(0.0, p[1] * inv_h, s >= p[2] && s < p[3]));
        }
        // sinusoid with angular rate p2 per substep
        case PATH_SINE: {
            let arg = p[2] * s + p[3];
            return vec2<f32>(p[0] + p[1] * sin(arg), p[1] * p[2] * inv_h * cos(arg));
        }
        // sampled table at offset p0, length p1 (x in substeps)
        default: {
            let off = u32(p[0]);
            let len = u32(p[1]);
            let r = curve_lookup(off, len, s);
            return vec2<f32>(r.x, r.y * inv_h);
        }
    }
}
