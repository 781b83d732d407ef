// the types every time-loop shader shares (driver.wgsl, grad_*.wgsl):
// the uniform block and one muscle's inputs and outputs.

// the uniform block `Config`, the summary words `SUM_*` and `struct Load`
// are generated into the prelude from their Rust declarations
// (GpuConfig in src/backend/gpu.rs, shader::summary, plan::PackedLoad).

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
