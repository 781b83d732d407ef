// the types every time-loop shader shares (driver.wgsl, grad_*.wgsl):
// the uniform block and one muscle's inputs and outputs.

// the uniform block; layout checked against GpuConfig in src/backend/gpu.rs
// by a naga test
struct Config {
    n: u32,
    steps: u32,
    substeps: u32,
    every: u32,
    n_records: u32,
    n_channels: u32,
    has_init: u32,
    n_params: u32,
    len_base: u32,
    len_stride: u32,
    drv_base: u32,
    drv_stride: u32,
    h: f32,
    inv_h: f32,
    dt: f32,
    // 1.0 (opaque to the shader compiler: see compensated_add)
    one: f32,
    load_base: u32,
    load_stride: u32,
    k_begin: u32,
    k_end: u32,
    channels: array<vec4<u32>, 2>,
    slots: array<vec4<u32>, MAX_CURVE_SLOTS>,
}

struct Inputs {
    t: f32,
    length: f32,
    velocity: f32,
    drive: f32,
}

struct Outputs {
    force: f32,
    ch: array<f32, MAX_CHANNELS>,
    state: vec4<f32>,
}
