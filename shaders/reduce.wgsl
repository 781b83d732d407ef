// per-chunk reduction of the trajectory buffer (gpu_reduce.rs):
// one workgroup per (block of BLOCK muscles, record row); each writes its
// shifted partial sums and adds its histogram to the row's counts.
// the host prepends `const NB: u32` (bins) from gpu_reduce::prelude.

const WG: u32 = 256u;
const PER: u32 = 16u;

struct ReduceCfg {
    m: u32,
    rows: u32,
    blocks: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> rcfg: ReduceCfg;
@group(0) @binding(1) var<storage, read> traj: array<f32>;
@group(0) @binding(2) var<storage, read> mask: array<u32>;
@group(0) @binding(3) var<storage, read> shift: array<f32>;
@group(0) @binding(4) var<storage, read> edges: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> partials: array<f32>;
@group(0) @binding(6) var<storage, read_write> hist: array<atomic<u32>>;

var<workgroup> wh: array<atomic<u32>, NB_SLOTS>;
var<workgroup> wn: array<f32, WG>;
var<workgroup> ws1: array<f32, WG>;
var<workgroup> ws2: array<f32, WG>;
var<workgroup> wmin: array<f32, WG>;
var<workgroup> wmax: array<f32, WG>;

// histogram slot of x: 0 below, 1..NB inside, NB + 1 at or above the top
fn hist_slot(x: f32, e: vec2<f32>) -> u32 {
    let t = (x - e.x) * e.y;
    return select(select(1u + min(u32(t), NB - 1u), NB + 1u, t >= f32(NB)), 0u, t < 0.0);
}

@compute @workgroup_size(256)
fn reduce(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let row = wg.y;
    let blk = wg.x;
    // clear the workgroup histogram
    for (var b = lid; b < NB_SLOTS; b += WG) {
        atomicStore(&wh[b], 0u);
    }
    workgroupBarrier();
    // shifted sums over this thread's muscles (masked: valid only)
    let sh = shift[row];
    let e = edges[row];
    var n = 0.0;
    var s1 = 0.0;
    var s2 = 0.0;
    var mn = 3.0e38;
    var mx = -3.0e38;
    let base = blk * WG * PER;
    for (var k = 0u; k < PER; k++) {
        let j = base + k * WG + lid;
        if (j < rcfg.m) {
            if (mask[j] != 0u) {
                let x = traj[row * rcfg.m + j];
                let d = x - sh;
                n += 1.0;
                s1 += d;
                s2 += d * d;
                mn = min(mn, x);
                mx = max(mx, x);
                atomicAdd(&wh[hist_slot(x, e)], 1u);
            }
        }
    }
    wn[lid] = n;
    ws1[lid] = s1;
    ws2[lid] = s2;
    wmin[lid] = mn;
    wmax[lid] = mx;
    workgroupBarrier();
    // tree reduction in workgroup memory
    for (var st = WG / 2u; st > 0u; st = st / 2u) {
        if (lid < st) {
            wn[lid] += wn[lid + st];
            ws1[lid] += ws1[lid + st];
            ws2[lid] += ws2[lid + st];
            wmin[lid] = min(wmin[lid], wmin[lid + st]);
            wmax[lid] = max(wmax[lid], wmax[lid + st]);
        }
        workgroupBarrier();
    }
    // one partial per (row, block)
    if (lid == 0u) {
        let o = (row * rcfg.blocks + blk) * 5u;
        partials[o] = wn[0];
        partials[o + 1u] = ws1[0];
        partials[o + 2u] = ws2[0];
        partials[o + 3u] = wmin[0];
        partials[o + 4u] = wmax[0];
    }
    // add the workgroup histogram to the row's
    for (var b = lid; b < NB_SLOTS; b += WG) {
        let c = atomicLoad(&wh[b]);
        if (c > 0u) {
            atomicAdd(&hist[row * NB_SLOTS + b], c);
        }
    }
}
