//! The GPU backend: wgpu compute, f32, the whole time loop inside one
//! dispatch per chunk.
//!
//! A [`GpuContext`] holds the device, the queue, the bind-group layout and a
//! pipeline cache keyed by (model, integrator); build it once (or from your
//! own `Device` and `Queue` with [`GpuContext::from_device`]) and reuse it.
//! A [`GpuBackend`] adds reusable buffers: each run only writes the inputs,
//! dispatches and reads back. Populations larger than one storage binding or
//! one dispatch dimension are split into chunks transparently.

use super::kernel::{Binding, Kernel};
use super::{Backend, Progress};
use crate::error::{Error, Result};
use crate::integrate::MuscleSummary;
use crate::model::MAX_STATE;
use crate::paths::{PackedPath, PATH_WORDS};
use crate::plan::Plan;
use crate::protocol::Integrator;
use crate::shader::{
    module_source, summary as sw, DRIVER_BINDINGS, SEGMENT_LOOP_BUDGET, SUMMARY_WORDS,
    WORKGROUP_SIZE,
};
use std::collections::HashMap;
use std::sync::Arc;

/// Number of bindings of the driver ([`DRIVER_BINDINGS`]).
pub const N_BINDINGS: u32 = DRIVER_BINDINGS.len() as u32;

pub use super::context::{adapter_requests, list_adapters, AdapterSummary, GpuContext};
pub use crate::shader::{GpuConfig, PipelineKey};

/// A kernel of another engine: its label and override constants (name, f64 bits).
type NamedKey = (String, Vec<(String, u64)>);

// the driver's part of the context (its kernels, its chunk size)
impl GpuContext {
    /// The driver kernel for a key (compiled once, then cached).
    pub fn pipeline(&self, key: PipelineKey) -> Result<Kernel> {
        type Pipelines = HashMap<PipelineKey, Kernel>;
        if let Some(p) = self.with_cache(|c: &mut Pipelines| c.get(&key).cloned()) {
            return Ok(p);
        }
        let kernel =
            self.compile_wgsl(key.model.id(), &module_source(key.model), &key.constants())?;
        self.with_cache(|c: &mut Pipelines| c.insert(key, kernel.clone()));
        Ok(kernel)
    }

    /// A kernel built once per context: a module whose source depends only
    /// on `label` is compiled on the first call (entry point `main`,
    /// workgroup size [`WORKGROUP_SIZE`]) and reused after that (for
    /// engines outside the driver, such as the Günther chain).
    pub fn cached_wgsl(
        &self,
        label: &str,
        bindings: &[Binding],
        src: impl FnOnce() -> String,
        constants: &[(&str, f64)],
    ) -> Result<Kernel> {
        let key = (
            label.to_string(),
            constants
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_bits()))
                .collect::<Vec<_>>(),
        );
        type Named = HashMap<NamedKey, Kernel>;
        if let Some(p) = self.with_cache(|c: &mut Named| c.get(&key).cloned()) {
            return Ok(p);
        }
        let kernel = Kernel::compile(
            self,
            label,
            bindings,
            &src(),
            "main",
            constants,
            WORKGROUP_SIZE,
        )?;
        self.with_cache(|c: &mut Named| c.insert(key, kernel.clone()));
        Ok(kernel)
    }

    /// Compiles a complete WGSL module with the driver's bindings
    /// ([`DRIVER_BINDINGS`]) into a kernel, with values for its override
    /// constants; a shader the device rejects is an [`Error::GpuValidation`],
    /// never a panic.
    pub fn compile_wgsl(
        &self,
        label: &str,
        src: &str,
        constants: &[(&str, f64)],
    ) -> Result<Kernel> {
        Kernel::compile(
            self,
            label,
            DRIVER_BINDINGS,
            src,
            "main",
            constants,
            WORKGROUP_SIZE,
        )
    }

    /// Largest chunk (muscles per dispatch) for a plan, from the device's
    /// binding, buffer and dispatch limits.
    pub fn max_chunk(&self, plan: &Plan) -> Result<usize> {
        let lim = self.device().limits();
        let binding = lim.max_storage_buffer_binding_size.min(lim.max_buffer_size);
        let per_muscle = per_muscle_bytes(plan);
        let largest = per_muscle.iter().copied().max().unwrap_or(4);
        if largest > binding {
            return Err(Error::TooLarge(format!(
                "one muscle needs {largest} bytes in one buffer (trajectories: {} records x {} channels), \
                 more than this device's storage binding limit of {binding} bytes: record fewer channels or a larger `every`",
                plan.n_records,
                plan.channels.len()
            )));
        }
        let by_binding = (binding / largest) as usize;
        let by_dispatch =
            lim.max_compute_workgroups_per_dimension as usize * WORKGROUP_SIZE as usize;
        Ok(by_binding.min(by_dispatch).max(1))
    }
}

/// Bytes per muscle of each per-muscle buffer (params, init, paths, summary, trajectories).
fn per_muscle_bytes(plan: &Plan) -> [u64; 5] {
    let np = plan.pop.params().len().max(1) as u64;
    let ns = plan.model.info().states.len().max(1) as u64;
    let paths = 2 * PATH_WORDS as u64
        + if plan.loads.is_empty() {
            0
        } else {
            crate::plan::LOAD_WORDS as u64
        };
    let traj = plan.n_records as u64 * plan.channels.len() as u64;
    [
        np * 4,
        ns * 4,
        paths * 4,
        SUMMARY_WORDS as u64 * 4,
        traj * 4,
    ]
}

/// The driver's device buffers, named as its bindings are (the backend's,
/// reused across runs, and a session's).
pub(crate) struct Buffers {
    /// Capacities in bytes: params, init, paths, tables, summary, traj.
    cap: [u64; 6],
    pub(crate) cfg: wgpu::Buffer,
    pub(crate) params: wgpu::Buffer,
    pub(crate) init: wgpu::Buffer,
    pub(crate) paths: wgpu::Buffer,
    pub(crate) tables: wgpu::Buffer,
    pub(crate) summary: wgpu::Buffer,
    pub(crate) traj: wgpu::Buffer,
    staging_summary: wgpu::Buffer,
    staging_traj: wgpu::Buffer,
}

impl Buffers {
    /// Buffers of capacities `cap` (bytes: params, init, paths, tables,
    /// summary, traj), with readback buffers for the summary and
    /// trajectories when `readback`.
    pub(crate) fn new(ctx: &GpuContext, cap: [u64; 6], readback: bool) -> Self {
        use wgpu::BufferUsages as U;
        let storage = |label: &str, size: u64, extra: U| {
            super::kernel::buffer(ctx, label, size, U::STORAGE | extra)
        };
        let staging = |label: &str, size: u64| {
            super::kernel::buffer(ctx, label, size, U::MAP_READ | U::COPY_DST)
        };
        Buffers {
            cap,
            cfg: super::kernel::buffer(
                ctx,
                "config",
                std::mem::size_of::<GpuConfig>() as u64,
                U::UNIFORM | U::COPY_DST,
            ),
            params: storage("params", cap[0], U::COPY_DST),
            init: storage("init", cap[1], U::COPY_DST),
            paths: storage("paths", cap[2], U::COPY_DST),
            tables: storage("tables", cap[3], U::COPY_DST),
            summary: storage("summary", cap[4], U::COPY_SRC),
            traj: storage("traj", cap[5], U::COPY_SRC),
            staging_summary: staging("summary readback", readback as u64 * cap[4]),
            staging_traj: staging("traj readback", readback as u64 * cap[5]),
        }
    }

    /// The driver's inputs: (binding name, buffer) of the uniform block,
    /// parameters, initial states, paths and tables.
    pub(crate) fn inputs(&self) -> [(&'static str, &wgpu::Buffer); 5] {
        [
            ("cfg", &self.cfg),
            ("params", &self.params),
            ("init", &self.init),
            ("paths", &self.paths),
            ("tables", &self.tables),
        ]
    }

    /// The driver's bind group over these buffers.
    pub(crate) fn bind(&self, ctx: &GpuContext, kernel: &Kernel) -> Result<wgpu::BindGroup> {
        let mut all = self.inputs().to_vec();
        all.extend([("summary", &self.summary), ("traj", &self.traj)]);
        kernel.bind(ctx, &all)
    }
}

/// The `gpu` backend.
pub struct GpuBackend {
    ctx: Arc<GpuContext>,
    buffers: Option<Buffers>,
    /// Upper bound on muscles per dispatch (smaller chunks give finer progress).
    pub chunk_limit: usize,
    /// Upper bound on time steps per dispatch, below [`steps_per_segment`]
    /// (default `u32::MAX`: that alone; see [`segment_steps`]).
    pub segment_limit: u32,
    /// Hook for `gpu_reduce`: leave the last chunk's trajectories in the
    /// device buffer (no copy, no readback; results carry no trajectories).
    pub(crate) keep_traj_on_device: bool,
}

impl std::fmt::Debug for GpuBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuBackend")
            .field("ctx", &self.ctx)
            .finish()
    }
}

/// Default upper bound on muscles per dispatch.
pub const DEFAULT_CHUNK_LIMIT: usize = 1 << 18;

impl GpuBackend {
    /// Opens the best adapter (see [`GpuContext::new`]).
    pub fn new() -> Result<Self> {
        Ok(Self::with_context(Arc::new(GpuContext::new()?)))
    }
    /// Uses an existing context (shared device, pipelines).
    pub fn with_context(ctx: Arc<GpuContext>) -> Self {
        GpuBackend {
            ctx,
            buffers: None,
            chunk_limit: DEFAULT_CHUNK_LIMIT,
            segment_limit: u32::MAX,
            keep_traj_on_device: false,
        }
    }
    /// The context.
    pub fn context(&self) -> &Arc<GpuContext> {
        &self.ctx
    }

    fn ensure_buffers(&mut self, need: [u64; 6]) -> &Buffers {
        let old = self.buffers.as_ref().map(|b| &b.cap);
        if !old.is_some_and(|cap| super::kernel::fits(cap, &need)) {
            let cap = super::kernel::grown(old, need).map(|c| c.max(16).next_multiple_of(16));
            self.buffers = Some(Buffers::new(&self.ctx, cap, true));
        }
        self.buffers.as_ref().unwrap()
    }

    /// The trajectory buffer (layout `[(record * n_channels + channel) * m + j]`
    /// for the last chunk of `m` muscles), once a run has allocated it.
    pub(crate) fn traj_buffer(&self) -> Option<&wgpu::Buffer> {
        self.buffers.as_ref().map(|b| &b.traj)
    }

    pub(crate) fn read(&self, buf: &wgpu::Buffer, bytes: u64) -> Result<Vec<u32>> {
        self.ctx.read_buffer(buf, bytes)
    }
}

impl GpuConfig {
    /// The uniform block of a dispatch of `m` muscles over the whole run
    /// (`k_begin = 0`, `k_end = steps`), with the (base, stride) of the
    /// length, drive and load words in the path buffer.
    pub(crate) fn for_plan(
        plan: &Plan,
        m: usize,
        has_init: bool,
        n_params: usize,
        [(len_base, len_stride), (drv_base, drv_stride), (load_base, load_stride)]: [(u32, u32); 3],
    ) -> Self {
        let mut channels = [[0u32; 4]; 2];
        for (c, &id) in plan.channels.iter().enumerate() {
            channels[c / 4][c % 4] = id as u32;
        }
        let mut slots = [[0u32; 4]; crate::model::MAX_CURVE_SLOTS];
        for (k, s) in plan.slots.iter().enumerate() {
            slots[k] = [
                s.mode,
                s.off as u32,
                s.len as u32,
                (s.value as f32).to_bits(),
            ];
        }
        GpuConfig {
            n: m as u32,
            steps: plan.steps,
            substeps: plan.substeps,
            every: plan.every,
            n_records: plan.n_records,
            n_channels: plan.channels.len() as u32,
            has_init: has_init as u32,
            n_params: n_params as u32,
            len_base,
            len_stride,
            drv_base,
            drv_stride,
            h: plan.h as f32,
            inv_h: (1.0 / plan.h) as f32,
            dt: plan.dt as f32,
            one: 1.0,
            load_base,
            load_stride,
            k_begin: 0,
            k_end: plan.steps,
            channels,
            slots,
        }
    }
}

/// Time steps per dispatch for a plan: a run is split into segments whose
/// loop iterations (time steps, substeps, RK4 stages, table bisections and
/// the models' own iterations) stay within [`SEGMENT_LOOP_BUDGET`].
pub fn steps_per_segment(plan: &Plan) -> u32 {
    steps_per_segment_of(plan, false)
}

/// [`steps_per_segment`]; with `cold`, for evaluations that start from
/// [`crate::model::Model::held_reset`] every time (the gradient driver),
/// each derivative's loops counted with [`crate::model::Model::GPU_LOOPS_COLD`].
pub fn steps_per_segment_of(plan: &Plan, cold: bool) -> u32 {
    let stages: u64 = match plan.integrator {
        Integrator::Rk4 => 4,
        _ => 1,
    };
    // bisection steps of one table lookup, and lookups per derivative
    let points = (plan.tables.data.len() / 2).max(1) as u64;
    let bisect = if plan.tables.data.is_empty() {
        0
    } else {
        (64 - points.leading_zeros()) as u64 + 2
    };
    let lookups = 2 + crate::model::MAX_CURVE_SLOTS as u64;
    // a model's own loops per derivative (Model::GPU_LOOPS_PER_DERIV)
    use crate::model::Model;
    let own: u64 = crate::models::with_model!(plan.model, M => M::GPU_LOOPS_PER_DERIV);
    let own = own
        + if cold {
            crate::models::with_model!(plan.model, M => M::GPU_LOOPS_COLD)
        } else {
            0
        };
    let per_step = 4
        + plan.channels.len() as u64
        + plan.substeps as u64 * (2 + stages * (own + lookups * bisect));
    (SEGMENT_LOOP_BUDGET / per_step.max(1)).clamp(1, plan.steps.max(1) as u64) as u32
}

/// Time steps per dispatch of every engine that runs a plan's time loop
/// (a run's chunks, a session's driver and gradient twin): those of
/// [`steps_per_segment`], at most `limit` (a knob: `u32::MAX` leaves the
/// loop budget alone; a small one forces segment boundaries, as tests do).
/// State, compensation and accumulators carry from one segment to the next
/// as f32 bits, so a smaller limit changes no result, bit for bit
/// (millard2012's warm Newton starts, which no segment carries, are set
/// anew before every step's outputs, `model_reset`, so they do not depend
/// on where a segment begins either).
pub fn segment_steps(plan: &Plan, limit: u32) -> u32 {
    steps_per_segment(plan).min(limit.max(1))
}

/// [`segment_steps`] for an engine that also runs the gradient driver,
/// whose evaluations start cold ([`steps_per_segment_of`]).
pub fn segment_steps_cold(plan: &Plan, limit: u32) -> u32 {
    steps_per_segment_of(plan, true).min(limit.max(1))
}

/// Appends rows of `W` words to `out` for muscles `lo..hi`: one row when
/// the set is shared (stride 1), else structure-of-arrays, word `w` of row
/// `j` at `base + w * m + j` (stride `m`). Returns (base, stride) as the
/// shader's `load_path` / `load_load` read them. An empty set writes nothing.
pub(crate) fn pack_soa<const W: usize>(
    count: usize,
    row: impl Fn(usize) -> [u32; W],
    lo: usize,
    hi: usize,
    out: &mut Vec<u32>,
) -> (u32, u32) {
    let base = out.len() as u32;
    match count {
        0 => (base, 1),
        1 => {
            out.extend(row(0));
            (base, 1)
        }
        _ => {
            let m = hi - lo;
            let start = out.len();
            out.resize(start + W * m, 0);
            for j in 0..m {
                for (w, v) in row(lo + j).into_iter().enumerate() {
                    out[start + w * m + j] = v;
                }
            }
            (base, m as u32)
        }
    }
}

/// A packed path as its words: the kind, then the f32 bits of its numbers.
pub(crate) fn path_words(pp: &PackedPath<f64>) -> [u32; PATH_WORDS] {
    let p = pp.cast::<f32>();
    let mut w = [p.kind; PATH_WORDS];
    for k in 0..PATH_WORDS - 1 {
        w[k + 1] = p.p[k].to_bits();
    }
    w
}

/// A packed load as its words: the f32 bits of its numbers.
pub(crate) fn load_words(l: &crate::plan::PackedLoad<f64>) -> [u32; crate::plan::LOAD_WORDS] {
    l.words().map(|v| (v as f32).to_bits())
}

/// Packs the length paths, drive paths and loads of muscles `lo..hi` into
/// `words` (see [`pack_soa`]) and returns their (base, stride) in that order,
/// as [`GpuConfig::for_plan`] takes them.
pub(crate) fn pack_inputs(
    plan: &Plan,
    lo: usize,
    hi: usize,
    words: &mut Vec<u32>,
) -> [(u32, u32); 3] {
    let mut paths =
        |set: &[PackedPath<f64>]| pack_soa(set.len(), |i| path_words(&set[i]), lo, hi, &mut *words);
    let (len, drv) = (paths(&plan.length), paths(&plan.drive));
    let load = pack_soa(
        plan.loads.len(),
        |i| load_words(&plan.loads[i]),
        lo,
        hi,
        words,
    );
    [len, drv, load]
}

/// Columns `lo..hi` of each column, concatenated, in f32.
fn columns_f32(cols: &[Vec<f64>], lo: usize, hi: usize) -> Vec<f32> {
    cols.iter()
        .flat_map(|c| c[lo..hi].iter().map(|&v| v as f32))
        .collect()
}

/// One muscle's summary and trajectory from the words read back for a
/// chunk of `m` muscles (`traj` empty when trajectories stay on the device).
fn unpack_muscle(
    sum: &[u32],
    traj: &[u32],
    m: usize,
    j: usize,
    (nrec, nch): (usize, usize),
) -> (MuscleSummary<f32>, Vec<f32>) {
    let u = |k: usize| sum[k * m + j];
    let w = |k: usize| f32::from_bits(u(k));
    let s = MuscleSummary {
        peak_force: w(sw::PEAK),
        time_of_peak: w(sw::T_PEAK),
        final_force: w(sw::FINAL_FORCE),
        impulse: w(sw::IMPULSE),
        final_state: std::array::from_fn::<f32, MAX_STATE, _>(|q| w(sw::STATE + q)),
        status: u(sw::STATUS),
        step: u(sw::DIV_STEP),
        clamped_steps: u(sw::CLAMPED),
    };
    let tj = if traj.is_empty() {
        Vec::new()
    } else {
        (0..nrec * nch)
            .map(|rc| f32::from_bits(traj[rc * m + j]))
            .collect()
    };
    (s, tj)
}

impl GpuBackend {
    /// Allocates (or reuses) the buffers for chunks of `chunk` muscles and
    /// uploads the plan's tables.
    fn prepare(&mut self, plan: &Plan, chunk: usize) {
        let per = per_muscle_bytes(plan);
        let m0 = chunk.min(plan.n) as u64;
        let tables: Vec<f32> = plan.tables.data.iter().map(|&v| v as f32).collect();
        let shared_paths = (plan.length.len() == 1) as u64 + (plan.drive.len() == 1) as u64;
        let paths_bytes =
            m0 * per[2] + shared_paths * PATH_WORDS as u64 * 4 + crate::plan::LOAD_WORDS as u64 * 4;
        let ctx = self.ctx.clone();
        let b = self.ensure_buffers([
            m0 * per[0],
            m0 * per[1],
            paths_bytes,
            (tables.len().max(1) * 4) as u64,
            m0 * per[3],
            m0 * per[4],
        ]);
        if !tables.is_empty() {
            ctx.queue()
                .write_buffer(&b.tables, 0, bytemuck::cast_slice(&tables));
        }
    }

    /// Uploads the parameters, initial states, paths and loads of muscles
    /// `lo..hi` and returns their uniform block.
    fn upload_chunk(&self, plan: &Plan, lo: usize, hi: usize) -> GpuConfig {
        let (b, q, pop) = (self.buffers.as_ref().unwrap(), self.ctx.queue(), plan.pop);
        let prm = columns_f32(pop.params(), lo, hi);
        q.write_buffer(&b.params, 0, bytemuck::cast_slice(&prm));
        if let Some(cols) = pop.initial_state() {
            let init = columns_f32(cols, lo, hi);
            if !init.is_empty() {
                q.write_buffer(&b.init, 0, bytemuck::cast_slice(&init));
            }
        }
        let mut words = Vec::new();
        let bases = pack_inputs(plan, lo, hi, &mut words);
        q.write_buffer(&b.paths, 0, bytemuck::cast_slice(&words));
        let has_init = pop.initial_state().is_some();
        GpuConfig::for_plan(plan, hi - lo, has_init, pop.params().len(), bases)
    }

    /// Runs one uploaded chunk of `m` muscles over its time segments and
    /// reads back the summary words and (unless they stay on the device)
    /// the trajectory words.
    fn run_chunk(
        &self,
        plan: &Plan,
        kernel: &Kernel,
        bind: &wgpu::BindGroup,
        cfg: GpuConfig,
    ) -> Result<(Vec<u32>, Vec<u32>)> {
        let b = self.buffers.as_ref().unwrap();
        let m = cfg.n as usize;
        let sum_bytes = (SUMMARY_WORDS * m * 4) as u64;
        let traj_bytes = if self.keep_traj_on_device {
            0
        } else {
            (plan.n_records as usize * plan.channels.len() * m * 4) as u64
        };
        // one submission per time segment (the uniform block changes
        // between them), the copies after the last
        kernel.run_segments(
            &self.ctx,
            bind,
            m,
            (plan.steps, segment_steps(plan, self.segment_limit)),
            |k_begin, k_end| {
                let mut c = cfg;
                (c.k_begin, c.k_end) = (k_begin, k_end);
                self.ctx
                    .queue()
                    .write_buffer(&b.cfg, 0, bytemuck::bytes_of(&c));
            },
            |enc| {
                enc.copy_buffer_to_buffer(&b.summary, 0, &b.staging_summary, 0, sum_bytes);
                if traj_bytes > 0 {
                    enc.copy_buffer_to_buffer(&b.traj, 0, &b.staging_traj, 0, traj_bytes);
                }
            },
        )?;
        let sum = self.read(&b.staging_summary, sum_bytes)?;
        let traj = if traj_bytes > 0 {
            self.read(&b.staging_traj, traj_bytes)?
        } else {
            Vec::new()
        };
        Ok((sum, traj))
    }
}

/// Every muscle of a chunk starting at `lo` must have reached the last
/// step (`reached`: the summary's word `REACHED` of each, or what another
/// engine carries between segments): an adapter that cut the time loop
/// short (a loop limit) must not pass for a result.
pub(crate) fn check_reached(reached: &[u32], lo: usize, steps: u32) -> Result<()> {
    match (0..reached.len()).find(|&j| reached[j] != steps) {
        None => Ok(()),
        Some(j) => Err(Error::Device(format!(
            "muscle {}: the GPU stopped the time loop at step {} of {steps} \
             (the adapter's loop limit?); run on a CPU backend or report this",
            lo + j,
            reached[j],
        ))),
    }
}

impl Backend for GpuBackend {
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn device(&self) -> String {
        self.ctx.adapter_summary()
    }
    fn run_plan(&mut self, plan: &Plan, progress: Progress) -> Result<Results> {
        let kernel = self.ctx.pipeline(PipelineKey::of(plan))?;
        let chunk = self.ctx.max_chunk(plan)?.min(self.chunk_limit).max(1);
        self.prepare(plan, chunk);
        let bind = self.buffers.as_ref().unwrap().bind(&self.ctx, &kernel)?;
        let shape = (plan.n_records as usize, plan.channels.len());
        let mut out: Vec<(MuscleSummary<f32>, Vec<f32>)> = Vec::with_capacity(plan.n);
        for lo in (0..plan.n).step_by(chunk) {
            let hi = (lo + chunk).min(plan.n);
            let cfg = self.upload_chunk(plan, lo, hi);
            let (sum, traj) = self.run_chunk(plan, &kernel, &bind, cfg)?;
            let m = hi - lo;
            check_reached(&sum[sw::REACHED * m..(sw::REACHED + 1) * m], lo, plan.steps)?;
            out.extend((0..hi - lo).map(|j| unpack_muscle(&sum, &traj, hi - lo, j, shape)));
            progress(hi, plan.n);
        }
        let mut p = plan.clone();
        if self.keep_traj_on_device {
            // trajectories stayed on the device (gpu_reduce)
            p.channels.clear();
        }
        Ok(super::cpu::assemble_results(&p, out, "gpu", self.device()))
    }
}

use crate::results::Results;
