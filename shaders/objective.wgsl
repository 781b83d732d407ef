// the session's objective pass: one invocation per candidate reduces that
// candidate's force trajectory (written by driver.wgsl into traj) or reads
// its summary, so only n numbers leave the device. twin of Resolved::reduce
// in src/session/objective.rs.

struct ObjConfig {
    n: u32,
    n_samples: u32,
    pad0: u32,
    pad1: u32,
}

override WG_SIZE: u32 = 64u;
// 0: weighted sse against the target, 1: peak force, 2: impulse, 3: final force
override OBJ_KIND: u32 = 0u;

@group(0) @binding(0) var<uniform> ocfg: ObjConfig;
@group(0) @binding(1) var<storage, read> traj: array<f32>;
@group(0) @binding(2) var<storage, read> summary: array<u32>;
@group(0) @binding(3) var<storage, read> tw: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    let n = ocfg.n;
    if (i >= n) {
        return;
    }
    // a diverged candidate scores +inf
    if (summary[8u * n + i] != STATUS_OK) {
        out[i] = bitcast<f32>(0x7f800000u);
        return;
    }
    if (OBJ_KIND == 0u) {
        // weighted sum of squared errors; tw[k] = (weight, target)
        var acc = 0.0;
        for (var k = 0u; k < ocfg.n_samples; k++) {
            let e = traj[k * n + i] - tw[k].y;
            acc = acc + tw[k].x * e * e;
        }
        out[i] = acc;
    } else if (OBJ_KIND == 1u) {
        // peak force
        out[i] = bitcast<f32>(summary[0u * n + i]);
    } else if (OBJ_KIND == 2u) {
        // impulse
        out[i] = bitcast<f32>(summary[3u * n + i]);
    } else {
        // final force
        out[i] = bitcast<f32>(summary[2u * n + i]);
    }
}
