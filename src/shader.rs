//! Assembles the WGSL module of a model: a prelude generated from the Rust
//! constants (so each constant has one home), then `shaders/paths.wgsl`,
//! `shaders/integrate.wgsl`, the model's own file and `shaders/driver.wgsl`.

use crate::integrate::{STATUS_DIVERGED, STATUS_INVALID, STATUS_OK};
use crate::model::{
    ModelId, WgslConst, CURVE_CONSTANT, CURVE_EXPONENTIAL, CURVE_TABLE, CURVE_ZERO,
    DIVERGENCE_FACTOR, MAX_CHANNELS, MAX_CURVE_SLOTS, MAX_PARAMS, MAX_STATE,
};
use crate::paths::*;

/// Shared WGSL: sampled tables, load-curve slots, input paths.
pub const PATHS_WGSL: &str = include_str!("../shaders/paths.wgsl");
/// Shared WGSL: integrators.
pub const INTEGRATE_WGSL: &str = include_str!("../shaders/integrate.wgsl");
/// Shared WGSL: the uniform block and the inputs/outputs types of every
/// time-loop shader.
pub const TYPES_WGSL: &str = include_str!("../shaders/types.wgsl");
/// Shared WGSL: bindings and the per-muscle time loop.
pub const DRIVER_WGSL: &str = include_str!("../shaders/driver.wgsl");
/// Words per muscle in the summary buffer: peak, time of peak, final force,
/// impulse, public state (4), status, divergence step, integrator state (4),
/// the step reached and the compensation of the state's sum (4) (the
/// integrator state, the step and the compensation let the next time
/// segment resume), and the count of steps whose state had the model's
/// algebraic solve on a bound ([`crate::model::Model::clamped`]).
pub const SUMMARY_WORDS: usize = 20;
/// Loop iterations one dispatch may spend on its time steps. llvmpipe ends
/// every loop of an invocation after 65 535 iterations in all (its loop
/// limiter), so long runs are split into time segments within this budget,
/// which leaves room for the models' own loops (initialisation, Newton).
pub const SEGMENT_LOOP_BUDGET: u64 = 16_384;
/// Workgroup size (reaches WGSL as the `WG_SIZE` override).
pub const WORKGROUP_SIZE: u32 = 64;

/// WGSL field name of a parameter in the generated `Params` struct: the
/// lower-case name (`K_se` → `k_se`).
pub fn param_field_name(name: &str) -> String {
    name.to_ascii_lowercase()
}

fn f32_lit(v: f64) -> String {
    let s = format!("{:?}", v as f32);
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// The generated prelude for `model`.
pub fn prelude(model: ModelId) -> String {
    let info = model.info();
    let mut s =
        String::from("// generated from the Rust constants by src/shader.rs: do not edit\n");
    let u =
        |s: &mut String, name: &str, v: u32| s.push_str(&format!("const {name}: u32 = {v}u;\n"));
    let f = |s: &mut String, name: &str, v: f64| {
        s.push_str(&format!("const {name}: f32 = {};\n", f32_lit(v)))
    };
    u(&mut s, "MAX_STATE", MAX_STATE as u32);
    u(&mut s, "MAX_CHANNELS", MAX_CHANNELS as u32);
    u(&mut s, "MAX_PARAMS", MAX_PARAMS as u32);
    u(&mut s, "MAX_CURVE_SLOTS", MAX_CURVE_SLOTS as u32);
    u(&mut s, "PATH_PARAMS", PATH_PARAMS as u32);
    for (n, v) in [
        ("PATH_CONSTANT", PATH_CONSTANT),
        ("PATH_STEP", PATH_STEP),
        ("PATH_PULSE", PATH_PULSE),
        ("PATH_PULSE_TRAIN", PATH_PULSE_TRAIN),
        ("PATH_RAMP", PATH_RAMP),
        ("PATH_SINE", PATH_SINE),
        ("PATH_TABLE", PATH_TABLE),
        ("PATH_ANY", PATH_ANY),
        ("CURVE_CONSTANT", CURVE_CONSTANT),
        ("CURVE_TABLE", CURVE_TABLE),
        ("CURVE_EXPONENTIAL", CURVE_EXPONENTIAL),
        ("CURVE_ZERO", CURVE_ZERO),
        ("STATUS_OK", STATUS_OK),
        ("STATUS_DIVERGED", STATUS_DIVERGED),
        ("STATUS_INVALID", STATUS_INVALID),
        ("INTEGRATOR_EULER", crate::Integrator::Euler.code()),
        ("INTEGRATOR_RK4", crate::Integrator::Rk4.code()),
        (
            "INTEGRATOR_SEMI_IMPLICIT_EULER",
            crate::Integrator::SemiImplicitEuler.code(),
        ),
    ] {
        u(&mut s, n, v);
    }
    f(&mut s, "DIVERGENCE_FACTOR", DIVERGENCE_FACTOR);
    u(&mut s, "N_STATES", info.states.len() as u32);
    u(&mut s, "N_PARAMS", info.params.len() as u32);
    s.push_str(&format!("// model {}\n", info.id));
    for (name, c) in (info.wgsl_consts)() {
        match c {
            WgslConst::F32(v) => f(&mut s, name, v),
            WgslConst::U32(v) => u(&mut s, name, v),
        }
    }
    // the parameters as a struct of named scalars (llvmpipe keeps those in
    // registers; a by-value array may live in memory), and its loader
    s.push_str("struct Params {\n");
    for p in info.params {
        s.push_str(&format!("    {}: f32,\n", param_field_name(p.name)));
    }
    s.push_str("}\n");
    s.push_str("fn load_params(i: u32, n: u32) -> Params {\n    var p: Params;\n");
    for (k, p) in info.params.iter().enumerate() {
        s.push_str(&format!(
            "    p.{} = params[{k}u * n + i];\n",
            param_field_name(p.name)
        ));
    }
    s.push_str("    return p;\n}\n");
    s.push_str("fn load_init(i: u32, n: u32) -> vec4<f32> {\n    var x = vec4<f32>(0.0);\n");
    for (q, c) in ["x", "y", "z", "w"]
        .iter()
        .enumerate()
        .take(info.states.len())
    {
        s.push_str(&format!("    x.{c} = init[{q}u * n + i];\n"));
    }
    s.push_str("    return x;\n}\n");
    s
}

/// The complete WGSL module of `model`.
pub fn module_source(model: ModelId) -> String {
    let info = model.info();
    // a model without a clamped solve: never on a bound (Model::clamped's default)
    let clamped_default = if info.shader.contains("fn model_clamped(") {
        ""
    } else {
        "fn model_clamped(p: Params, inp: Inputs, x: vec4<f32>) -> bool {\n    return false;\n}\n"
    };
    [
        prelude(model).as_str(),
        TYPES_WGSL,
        PATHS_WGSL,
        INTEGRATE_WGSL,
        info.shader,
        clamped_default,
        DRIVER_WGSL,
    ]
    .join("\n")
}
