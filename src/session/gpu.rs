//! The GPU engine of a session. Built once: the driver pipeline (from the
//! context's cache), the objective pass (`shaders/objective.wgsl`), every
//! buffer and both bind groups; the gradient pipeline (the model's tangents
//! generated from its Rust, [`crate::trace::gradient`], under
//! `shaders/grad_driver.wgsl`) on the first gradient call with a set of
//! varied parameters. Each call
//! writes the candidates' parameters, runs the time loop in segments as a
//! run does ([`Kernel::run_segments`], [`segment_steps`]: the driver carries
//! its state and summary from one to the next, the gradient driver its
//! state, tangents and accumulators, [`GradWords`]), and reads back `batch`
//! numbers (`(1 + vary) × batch` with gradients) and the step each
//! candidate reached.

use super::objective::Resolved;
use super::GPU_MAX_GRAD;
use crate::backend::gpu::{
    check_reached, pack_inputs, segment_steps_cold, Buffers, GpuConfig, GpuContext, PipelineKey,
};
use crate::backend::kernel::{buffer, declarations, Kernel};
use crate::error::{Error, Result};
use crate::integrate::STATUS_OK;
use crate::model::ModelId;
use crate::plan::Plan;
use crate::shader::{summary, SUMMARY_WORDS, WORKGROUP_SIZE};
use crate::trace::gradient::GradWords;
use std::sync::Arc;

/// WGSL of the objective pass.
pub const OBJECTIVE_WGSL: &str = include_str!("../../shaders/objective.wgsl");
/// WGSL of the gradient driver (the time loop on the generated tangents).
pub const GRAD_DRIVER_WGSL: &str = include_str!("../../shaders/grad_driver.wgsl");

/// Words per candidate in the output buffer: the objective and up to
/// [`GPU_MAX_GRAD`] tangents.
const OUT_WORDS: usize = 1 + GPU_MAX_GRAD;

crate::wgsl_struct! {
    /// Uniform of the objective pass, declared once (`struct ObjConfig` of
    /// `shaders/objective.wgsl` is generated from it).
    struct ObjConfig as "ObjConfig" {
        /// Candidates.
        pub n: u32,
        /// Force samples per candidate.
        pub n_samples: u32,
        /// Padding.
        pub pad0: u32,
        /// Padding.
        pub pad1: u32,
    }
}
/// The objective pass's bindings: its uniform block, the driver's
/// trajectories and summaries, the weights and target, the objectives.
pub const OBJECTIVE_BINDINGS: &[crate::backend::kernel::Binding] = crate::bindings![
    uniform ocfg: "ObjConfig",
    read traj: "array<f32>",
    read summary: "array<u32>",
    read tw: "array<vec2<f32>>",
    read_write out: "array<f32>",
];
/// The gradient twin's bindings: the driver's inputs (the first five of
/// [`crate::shader::DRIVER_BINDINGS`]), the weights and target, the
/// objectives and their tangents, and the dual state and accumulators it
/// carries from one time segment to the next (`session::gpu::gstate`).
pub const GRAD_BINDINGS: &[crate::backend::kernel::Binding] = crate::bindings![
    uniform cfg: "Config",
    read params: "array<f32>",
    read init: "array<f32>",
    read paths: "array<u32>",
    read tables: "array<f32>",
    read tw: "array<vec2<f32>>",
    read_write out: "array<f32>",
    read_write gstate: "array<u32>",
];

/// Why the GPU cannot give gradients for these parameters (every model has
/// them, generated from its Rust).
pub(super) fn grad_support(vary: &[usize]) -> std::result::Result<(), String> {
    if vary.len() > GPU_MAX_GRAD {
        return Err(format!(
            "the GPU carries at most {GPU_MAX_GRAD} tangents, {} parameters are varied; use cpu-f64",
            vary.len()
        ));
    }
    Ok(())
}

/// The session's device state.
pub(super) struct GpuEngine {
    ctx: Arc<GpuContext>,
    batch: usize,
    n_samples: usize,
    kind: u32,
    key: PipelineKey,
    /// Time steps, and steps per dispatch ([`segment_steps`]).
    steps: u32,
    per: u32,
    /// The uniform block over the whole protocol (each segment sets its range).
    cfg: GpuConfig,
    driver: Kernel,
    objective: Kernel,
    /// The model, and whether the protocol has a load.
    model: ModelId,
    load: bool,
    /// The gradient kernel and its bind group, for the varied parameters.
    grad: Option<(Vec<usize>, Kernel, wgpu::BindGroup)>,
    /// What the gradient twin carries between segments ([`gstate`]), made
    /// with its kernel.
    gstate: Option<wgpu::Buffer>,
    driver_bind: wgpu::BindGroup,
    objective_bind: wgpu::BindGroup,
    /// The driver's buffers (its bind groups and the gradient's read them).
    bufs: Buffers,
    tw: wgpu::Buffer,
    out: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Scratch: parameters column-major in f32.
    upload: Vec<f32>,
}

/// Weights and target interleaved as `vec2<f32>` (one dummy pair for a summary).
fn tw_words(r: &Resolved, n: usize) -> Vec<f32> {
    let mut v = vec![0.0f32; 2 * n.max(1)];
    for k in 0..r.target.len() {
        v[2 * k] = r.weights[k] as f32;
        v[2 * k + 1] = r.target[k] as f32;
    }
    v
}

/// The WGSL module of the objective pass.
pub fn objective_source() -> String {
    [
        format!("const STATUS_OK: u32 = {STATUS_OK}u;\n").as_str(),
        &summary::wgsl("SUM_"),
        &ObjConfig::wgsl(),
        &declarations(OBJECTIVE_BINDINGS),
        OBJECTIVE_WGSL,
    ]
    .join("")
}

/// The WGSL module of the session's gradient for `model` with the varied
/// parameter slots `vary` (1 to [`GPU_MAX_GRAD`]), `load` when the
/// protocol has a mechanical load: the prelude, the
/// bindings, the tangent-sized helpers, the shared types, paths and
/// integrators (`Ctx`, `inputs_at`, `load_force`), the
/// model's generated values and tangents, and `shaders/grad_driver.wgsl`.
pub fn grad_source(model: ModelId, vary: &[usize], load: bool) -> String {
    let values = crate::trace::generated_wgsl(model);
    let tangents = crate::trace::gradient::gradient_wgsl(model, vary, load);
    [
        crate::shader::prelude(model).as_str(),
        declarations(GRAD_BINDINGS).as_str(),
        crate::trace::gradient::helpers(vary.len()).as_str(),
        crate::shader::TYPES_WGSL,
        crate::shader::PATHS_WGSL,
        crate::shader::INTEGRATE_WGSL,
        values.as_str(),
        tangents.as_str(),
        GRAD_DRIVER_WGSL,
    ]
    .join("\n")
}

impl GpuEngine {
    /// The engine for `batch` candidates of `plan`, at most `segment_limit`
    /// time steps per dispatch (see [`segment_steps`]).
    pub(super) fn new(
        ctx: Arc<GpuContext>,
        plan: &Plan,
        batch: usize,
        r: &Resolved,
        segment_limit: u32,
    ) -> Result<Self> {
        let d = ctx.device();
        let lim = d.limits();
        let max_wg = lim.max_compute_workgroups_per_dimension as usize;
        if batch.div_ceil(WORKGROUP_SIZE as usize) > max_wg {
            return Err(Error::TooLarge(format!(
                "a GPU session of {batch} candidates needs more than {max_wg} workgroups of {WORKGROUP_SIZE}"
            )));
        }
        // the time loop in segments within the loop budget, as a run's (the
        // gradient driver's evaluations start cold: their loops counted)
        let per = segment_steps_cold(plan, segment_limit);
        let nrec = plan.n_records as usize;
        let binding = lim.max_storage_buffer_binding_size.min(lim.max_buffer_size);
        let traj_bytes = (nrec * batch * 4) as u64;
        if traj_bytes > binding {
            return Err(Error::TooLarge(format!(
                "a GPU session of {batch} candidates x {nrec} force samples needs {traj_bytes} bytes in one \
                 buffer, more than this device's {binding}: use fewer candidates or fewer steps"
            )));
        }
        let np = plan.pop.params().len().max(1);
        let key = PipelineKey::of(plan);
        let driver = ctx.pipeline(key)?;
        // buffers, sized once
        use wgpu::BufferUsages as U;
        let storage =
            |label: &str, size: u64, usage: U| buffer(&ctx, label, size, U::STORAGE | usage);
        let q = ctx.queue();
        let mut words = Vec::new();
        let bases = pack_inputs(plan, 0, 1, &mut words);
        let tables: Vec<f32> = plan.tables.data.iter().map(|&v| v as f32).collect();
        let bufs = Buffers::new(
            &ctx,
            [
                (np * batch * 4) as u64,
                16,
                (words.len() * 4) as u64,
                (tables.len() * 4) as u64,
                (SUMMARY_WORDS * batch * 4) as u64,
                traj_bytes,
            ],
            false,
        );
        q.write_buffer(&bufs.paths, 0, bytemuck::cast_slice(&words));
        if !tables.is_empty() {
            q.write_buffer(&bufs.tables, 0, bytemuck::cast_slice(&tables));
        }
        let cfg = GpuConfig::for_plan(plan, batch, false, np, bases);
        q.write_buffer(&bufs.cfg, 0, bytemuck::bytes_of(&cfg));
        let tw_data = tw_words(r, nrec);
        let tw = storage("session target", (tw_data.len() * 4) as u64, U::COPY_DST);
        q.write_buffer(&tw, 0, bytemuck::cast_slice(&tw_data));
        let out_bytes = (OUT_WORDS * batch * 4) as u64;
        let out = storage("session out", out_bytes, U::COPY_SRC);
        // the step each candidate reached, then its objective (and tangents)
        let staging = buffer(
            &ctx,
            "session readback",
            (batch * 4) as u64 + out_bytes,
            U::MAP_READ | U::COPY_DST,
        );
        let ocfg = ObjConfig {
            n: batch as u32,
            n_samples: nrec as u32,
            pad0: 0,
            pad1: 0,
        };
        let ocfg_buf = buffer(
            &ctx,
            "session objective config",
            16,
            U::UNIFORM | U::COPY_DST,
        );
        q.write_buffer(&ocfg_buf, 0, bytemuck::bytes_of(&ocfg));
        let driver_bind = bufs.bind(&ctx, &driver)?;
        // the objective pass
        let kind = r.kind;
        let objective = Kernel::compile(
            &ctx,
            "session objective",
            OBJECTIVE_BINDINGS,
            &objective_source(),
            "main",
            &[
                ("WG_SIZE", WORKGROUP_SIZE as f64),
                ("OBJ_KIND", kind as f64),
            ],
            WORKGROUP_SIZE,
        )?;
        let objective_bind = objective.bind(
            &ctx,
            &[
                ("ocfg", &ocfg_buf),
                ("traj", &bufs.traj),
                ("summary", &bufs.summary),
                ("tw", &tw),
                ("out", &out),
            ],
        )?;
        Ok(GpuEngine {
            ctx: ctx.clone(),
            batch,
            n_samples: nrec,
            kind,
            key,
            model: plan.model,
            load: !plan.loads.is_empty(),
            steps: plan.steps,
            per,
            cfg,
            driver,
            objective,
            grad: None,
            gstate: None,
            driver_bind,
            objective_bind,
            bufs,
            tw,
            out,
            staging,
            upload: Vec::with_capacity(np * batch),
        })
    }

    /// Uploads a new target (same length).
    pub(super) fn set_target(&mut self, r: &Resolved) {
        let tw = tw_words(r, self.n_samples);
        self.ctx
            .queue()
            .write_buffer(&self.tw, 0, bytemuck::cast_slice(&tw));
    }

    /// Writes the parameters (row-major f64 → column-major f32).
    fn upload(&mut self, params: &[f64], np: usize) {
        let b = self.batch;
        self.upload.clear();
        self.upload.resize(np * b, 0.0);
        for j in 0..b {
            for k in 0..np {
                self.upload[k * b + j] = params[j * np + k] as f32;
            }
        }
        self.ctx
            .queue()
            .write_buffer(&self.bufs.params, 0, bytemuck::cast_slice(&self.upload));
    }

    /// Runs `kernel` over the protocol's time segments (each writes its step
    /// range into the uniform block), then `then` (the objective pass) after
    /// the last, and reads back `words` f32 per candidate from `out`; an
    /// error if a candidate did not reach the last step (`reached`: the
    /// buffer and byte offset of each candidate's step reached, a row of
    /// `batch` words).
    fn run(
        &self,
        (kernel, bind): (&Kernel, &wgpu::BindGroup),
        then: Option<(&Kernel, &wgpu::BindGroup)>,
        reached: (&wgpu::Buffer, u64),
        words: usize,
    ) -> Result<Vec<f32>> {
        let b = self.batch;
        let row = (b * 4) as u64;
        let bytes = (words * b * 4) as u64;
        let then = match then {
            Some((k, bind)) => Some((k, bind, k.groups(&self.ctx, b)?)),
            None => None,
        };
        kernel.run_segments(
            &self.ctx,
            bind,
            b,
            (self.steps, self.per),
            |k_begin, k_end| {
                let mut c = self.cfg;
                (c.k_begin, c.k_end) = (k_begin, k_end);
                self.ctx
                    .queue()
                    .write_buffer(&self.bufs.cfg, 0, bytemuck::bytes_of(&c));
            },
            |enc| {
                if let Some((k, bind, groups)) = then {
                    k.dispatch(enc, bind, [groups, 1, 1]);
                }
                enc.copy_buffer_to_buffer(reached.0, reached.1, &self.staging, 0, row);
                enc.copy_buffer_to_buffer(&self.out, 0, &self.staging, row, bytes);
            },
        )?;
        let v = self.ctx.read_buffer(&self.staging, row + bytes)?;
        check_reached(&v[..b], 0, self.steps)?;
        Ok(v[b..].iter().map(|&w| f32::from_bits(w)).collect())
    }

    pub(super) fn evaluate(&mut self, params: &[f64], np: usize) -> Result<Vec<f64>> {
        self.upload(params, np);
        let reached = (summary::REACHED * self.batch * 4) as u64;
        let v = self.run(
            (&self.driver, &self.driver_bind),
            Some((&self.objective, &self.objective_bind)),
            (&self.bufs.summary, reached),
            1,
        )?;
        Ok(v.into_iter().map(|x| x as f64).collect())
    }

    pub(super) fn evaluate_grad(
        &mut self,
        params: &[f64],
        np: usize,
        vary: &[usize],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let nv = vary.len();
        let words = GradWords { nt: nv };
        if self.grad.as_ref().map(|g| g.0.as_slice()) != Some(vary) {
            // specialised on the model, the varied parameters and the objective; built once
            let mut consts: Vec<(&str, f64)> = self.key.constants().to_vec();
            consts.push(("OBJ_KIND", self.kind as f64));
            let src = grad_source(self.model, vary, self.load);
            let k = Kernel::compile(
                &self.ctx,
                &format!("session gradient {}", self.model),
                GRAD_BINDINGS,
                &src,
                "main",
                &consts,
                WORKGROUP_SIZE,
            )?;
            let bytes = (words.count() * self.batch * 4) as u64;
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
            let gs = buffer(&self.ctx, "session gradient state", bytes, usage);
            let mut all = self.bufs.inputs().to_vec();
            all.extend([("tw", &self.tw), ("out", &self.out), ("gstate", &gs)]);
            let bind = k.bind(&self.ctx, &all)?;
            self.gstate = Some(gs);
            self.grad = Some((vary.to_vec(), k, bind));
        }
        self.upload(params, np);
        let (_, g, bind) = self.grad.as_ref().unwrap();
        let gs = self.gstate.as_ref().unwrap();
        let reached = (words.reached() * self.batch * 4) as u64;
        let stride = 1 + nv;
        let v = self.run((g, bind), None, (gs, reached), stride)?;
        let mut values = Vec::with_capacity(self.batch);
        let mut grads = Vec::with_capacity(self.batch * nv);
        for j in 0..self.batch {
            values.push(v[j * stride] as f64);
            for q in 0..nv {
                grads.push(v[j * stride + 1 + q] as f64);
            }
        }
        Ok((values, grads))
    }
}
