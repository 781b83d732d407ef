//! Assembles the WGSL module of a model: a prelude generated from the Rust
//! constants (so each constant has one home), then `shaders/paths.wgsl`,
//! `shaders/integrate.wgsl`, the model's own file and `shaders/driver.wgsl`;
//! and the driver's interface that the prelude emits: its bindings, its
//! uniform block ([`GpuConfig`]), its summary words and the override
//! constants of a pipeline ([`PipelineKey`]). Above the kernel runner
//! ([`crate::backend::kernel`]), below the driver ([`crate::backend::gpu`]).

use crate::backend::kernel::{declarations, override_declarations};
use crate::integrate::{STATUS_DIVERGED, STATUS_INVALID, STATUS_OK};
use crate::model::{
    ModelId, WgslConst, CURVE_CONSTANT, CURVE_EXPONENTIAL, CURVE_TABLE, CURVE_ZERO,
    DIVERGENCE_FACTOR, MAX_CHANNELS, MAX_CURVE_SLOTS, MAX_PARAMS, MAX_STATE,
};
use crate::paths::*;
use crate::plan::Plan;
use crate::protocol::Integrator;
// the text helpers live in the bottom layer (`crate::wgsl`)
pub use crate::wgsl::param_field_name;
use crate::wgsl::{f32_lit, u32_consts};

/// Shared WGSL: sampled tables, load-curve slots, input paths.
pub const PATHS_WGSL: &str = include_str!("../shaders/paths.wgsl");
/// Shared WGSL: integrators.
pub const INTEGRATE_WGSL: &str = include_str!("../shaders/integrate.wgsl");
/// Shared WGSL: the uniform block and the inputs/outputs types of every
/// time-loop shader.
pub const TYPES_WGSL: &str = include_str!("../shaders/types.wgsl");
/// Shared WGSL: bindings and the per-muscle time loop.
pub const DRIVER_WGSL: &str = include_str!("../shaders/driver.wgsl");
crate::word_layout! {
    /// The words of one muscle's summary (word `w` of muscle `j` of a
    /// dispatch of `m` at `w * m + j`), declared once: the Rust offsets here,
    /// the WGSL constants `SUM_*` in the prelude. The integrator state, the
    /// step reached and the compensation let the next time segment resume.
    pub mod summary {
        /// Peak force \[N\] (f32 bits).
        PEAK: 1,
        /// Time of the peak \[s\].
        T_PEAK: 1,
        /// Final force \[N\] (the force of the last good step).
        FINAL_FORCE: 1,
        /// Impulse \[N s\].
        IMPULSE: 1,
        /// Public state, 4 words.
        STATE: 4,
        /// Status (`STATUS_*`).
        STATUS: 1,
        /// Step of the divergence (0: none).
        DIV_STEP: 1,
        /// Integrator state, 4 words.
        X: 4,
        /// The step reached.
        REACHED: 1,
        /// Compensation of the state's sum (`compensated_add`), 4 words.
        COMP: 4,
        /// Steps whose state had the model's algebraic solve on a bound
        /// ([`crate::model::Model::clamped`]).
        CLAMPED: 1,
    }
}
/// Words per muscle in the summary buffer ([`summary`]).
pub const SUMMARY_WORDS: usize = summary::COUNT;
/// Loop iterations one dispatch may spend, for every time-loop engine (the
/// driver's segments, [`crate::backend::gpu::steps_per_segment`], and the
/// chain's, `chain::gpu`). llvmpipe ends every loop of an invocation after
/// 65 535 iterations in all (its loop limiter, `LP_MAX_TGSI_LOOP_ITERATIONS`),
/// so long runs are split into time segments within this budget. A quarter
/// of the limit: the per-step counts are estimates, and the loops they do
/// not count (a model's initialisation solve, the chain's set-up) need room.
pub const SEGMENT_LOOP_BUDGET: u64 = 16_384;
/// Workgroup size of every time-loop kernel (the driver, the session's
/// passes, the chain; reaches WGSL as the `WG_SIZE` override): 64 fills a
/// wavefront on AMD and two warps on NVIDIA, and is the size llvmpipe's
/// 8-wide (AVX2) / 16-wide (AVX-512) lanes split evenly.
pub const WORKGROUP_SIZE: u32 = 64;

/// The bindings of the driver (`shaders/driver.wgsl`), declared once: the
/// prelude emits their WGSL declarations, the backend binds by these names.
pub const DRIVER_BINDINGS: &[crate::backend::kernel::Binding] = crate::bindings![
    uniform cfg: "Config",
    read params: "array<f32>",
    read init: "array<f32>",
    read paths: "array<u32>",
    read tables: "array<f32>",
    read_write summary: "array<u32>",
    read_write traj: "array<f32>",
];
// the uniform block `GpuConfig` (its `for_plan` is the driver's, `backend::gpu`)
crate::wgsl_struct! {
    /// The uniform block of one dispatch, declared once: the WGSL `struct
    /// Config` of the prelude is generated from it (layout checked by a naga
    /// test, tests/all/shaders.rs).
    pub struct GpuConfig as "Config" {
        /// Muscles in this chunk.
        pub n: u32,
        /// Time steps.
        pub steps: u32,
        /// Substeps per step.
        pub substeps: u32,
        /// Record stride in steps.
        pub every: u32,
        /// Trajectory records.
        pub n_records: u32,
        /// Recorded channels.
        pub n_channels: u32,
        /// 1 if initial states are given.
        pub has_init: u32,
        /// Parameters of the model.
        pub n_params: u32,
        /// Word offset of the length paths in the path buffer.
        pub len_base: u32,
        /// Stride of the length paths (chunk size if per muscle, else 1).
        pub len_stride: u32,
        /// Word offset of the drive paths.
        pub drv_base: u32,
        /// Stride of the drive paths.
        pub drv_stride: u32,
        /// Substep \[s\].
        pub h: f32,
        /// 1/h [1/s].
        pub inv_h: f32,
        /// Time step \[s\].
        pub dt: f32,
        /// 1.0, read by the shader where a constant 1 would let its compiler
        /// cancel the compensation of `compensated_add` (see there).
        pub one: f32,
        /// Word offset of the loads in the path buffer.
        pub load_base: u32,
        /// Stride of the loads (chunk size if per muscle, else 1).
        pub load_stride: u32,
        /// First time step of this dispatch (0: start from the initial state).
        pub k_begin: u32,
        /// One past the last time step of this dispatch.
        pub k_end: u32,
        /// Recorded channel ids.
        pub channels: [[u32; 4]; 2],
        /// Load-curve slots: (mode, offset, length, constant's bits).
        pub slots: [[u32; 4]; crate::model::MAX_CURVE_SLOTS],
    }
}

/// What a pipeline is specialised on: model, integrator, and the path kinds
/// of the length and drive inputs (`PATH_ANY` when they differ by muscle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// The model.
    pub model: ModelId,
    /// Integrator code.
    pub integrator: u32,
    /// Length path kind hint.
    pub len_kind: u32,
    /// Drive path kind hint.
    pub drv_kind: u32,
    /// Mode of each load-curve slot (`CURVE_*`).
    pub slot_modes: [u32; crate::model::MAX_CURVE_SLOTS],
    /// 1 when the muscles carry a mechanical load.
    pub has_load: u32,
}

impl PipelineKey {
    /// The key for a model and integrator with unspecialised paths.
    pub fn generic(model: ModelId, integrator: Integrator) -> Self {
        PipelineKey {
            model,
            integrator: integrator.code(),
            len_kind: crate::paths::PATH_ANY,
            drv_kind: crate::paths::PATH_ANY,
            slot_modes: [crate::model::CURVE_ZERO; crate::model::MAX_CURVE_SLOTS],
            has_load: 0,
        }
    }
    /// The key of a plan.
    pub fn of(plan: &Plan) -> Self {
        PipelineKey {
            model: plan.model,
            integrator: plan.integrator.code(),
            len_kind: crate::paths::common_kind(&plan.length),
            drv_kind: crate::paths::common_kind(&plan.drive),
            slot_modes: plan.slots.map(|s| s.mode),
            has_load: (!plan.loads.is_empty()) as u32,
        }
    }
    /// Values of the shader's override constants.
    pub fn constants(&self) -> [(&'static str, f64); 9] {
        [
            ("WG_SIZE", WORKGROUP_SIZE as f64),
            ("INTEGRATOR", self.integrator as f64),
            ("LEN_KIND", self.len_kind as f64),
            ("DRV_KIND", self.drv_kind as f64),
            ("SLOT_MODE_0", self.slot_modes[0] as f64),
            ("SLOT_MODE_1", self.slot_modes[1] as f64),
            ("SLOT_MODE_2", self.slot_modes[2] as f64),
            ("SLOT_MODE_3", self.slot_modes[3] as f64),
            ("HAS_LOAD", self.has_load as f64),
        ]
    }
}

/// The layouts every time-loop shader shares, emitted from their Rust
/// declarations: the uniform block ([`GpuConfig`]),
/// the summary words ([`summary`], as `SUM_*`) and the load
/// ([`crate::plan::PackedLoad`], as `struct Load` and its loader `load_load`).
pub fn layouts() -> String {
    let mut s = GpuConfig::wgsl();
    s.push_str(&summary::wgsl("SUM_"));
    s.push_str(&crate::plan::load_wgsl());
    s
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
    s.push_str(&u32_consts(&crate::wgsl_consts! {
        MAX_STATE, MAX_CHANNELS, MAX_PARAMS, MAX_CURVE_SLOTS, PATH_PARAMS,
        PATH_CONSTANT, PATH_STEP, PATH_PULSE, PATH_PULSE_TRAIN, PATH_RAMP, PATH_SINE, PATH_TABLE,
        PATH_ANY, CURVE_CONSTANT, CURVE_TABLE, CURVE_EXPONENTIAL, CURVE_ZERO,
        STATUS_OK, STATUS_DIVERGED, STATUS_INVALID,
        INTEGRATOR_EULER = crate::Integrator::Euler.code(),
        INTEGRATOR_RK4 = crate::Integrator::Rk4.code(),
        INTEGRATOR_SEMI_IMPLICIT_EULER = crate::Integrator::SemiImplicitEuler.code(),
    }));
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
    s.push_str(&layouts());
    let key = PipelineKey::generic(model, Integrator::Rk4);
    s.push_str(&override_declarations(&key.constants()));
    s
}

/// The complete WGSL module of `model` (what the GPU backend compiles): the
/// prelude, the shared hand-written parts (`shaders/`: types, paths,
/// integrators, the driver) and the model's own part, generated from its
/// Rust ([`crate::trace::generated_wgsl`]).
pub fn module_source(model: ModelId) -> String {
    // a developer's hook: the model's part read from a file (shader work
    // without a rebuild; `docs/architecture.md`)
    if let Ok(v) = std::env::var(WGSL_OVERRIDE_ENV) {
        // `model=path` for one model, a bare path for every model
        let path = match v.split_once('=') {
            Some((id, path)) if id == model.id() => Some(path),
            Some(_) => None,
            None => Some(v.as_str()),
        };
        if let Some(text) = path.and_then(|p| std::fs::read_to_string(p).ok()) {
            return module_source_with(model, &text);
        }
    }
    module_source_with(model, &crate::trace::generated_wgsl(model))
}

/// `HILLBATCH_WGSL_MODEL_FILE=path`: the model's part of the module read
/// from `path` at run time instead of generated (to try an edit of the
/// generated text, `hillbatch shader MODEL`, without a rebuild): `MODEL=path` (`degroote2016=/tmp/d.wgsl`) for that model
/// only, a bare path for every model a process compiles.
pub const WGSL_OVERRIDE_ENV: &str = "HILLBATCH_WGSL_MODEL_FILE";

/// `HILLBATCH_WGSL_DIR=dir`: the shared parts `integrate.wgsl` and
/// `driver.wgsl` read from `dir` where it holds them (a developer's hook,
/// as [`WGSL_OVERRIDE_ENV`]).
pub const WGSL_DIR_ENV: &str = "HILLBATCH_WGSL_DIR";

// a shared part of the module: compiled in, or read from `HILLBATCH_WGSL_DIR`
fn shared_part(file: &str, built_in: &str) -> String {
    std::env::var(WGSL_DIR_ENV)
        .ok()
        .and_then(|dir| std::fs::read_to_string(std::path::Path::new(&dir).join(file)).ok())
        .unwrap_or_else(|| built_in.to_string())
}

/// The WGSL module of `model` with `model_wgsl` as the model's own part
/// (the generated one, or a file of [`WGSL_OVERRIDE_ENV`]).
pub fn module_source_with(model: ModelId, model_wgsl: &str) -> String {
    // a model without a clamped solve: never on a bound (Model::clamped's default)
    let clamped_default = if model_wgsl.contains("fn model_clamped(") {
        ""
    } else {
        "fn model_clamped(p: Params, inp: Inputs, x: vec4<f32>) -> bool {\n    return false;\n}\n"
    };
    // a model that holds nothing across its evaluations (millard2012 holds
    // its warm segments, Model::held_reset; the driver resets them before
    // every step's outputs)
    let reset_default = if model_wgsl.contains("fn model_reset(") {
        ""
    } else {
        "fn model_reset(p: Params) {\n}\n"
    };
    let integrate = shared_part("integrate.wgsl", INTEGRATE_WGSL);
    let driver = shared_part("driver.wgsl", DRIVER_WGSL);
    [
        prelude(model).as_str(),
        declarations(DRIVER_BINDINGS).as_str(),
        TYPES_WGSL,
        PATHS_WGSL,
        integrate.as_str(),
        model_wgsl,
        clamped_default,
        reset_default,
        driver.as_str(),
    ]
    .join("\n")
}
