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
use crate::model::{ModelId, MAX_STATE};
use crate::paths::{PackedPath, PATH_WORDS};
use crate::plan::Plan;
use crate::protocol::Integrator;
use crate::shader::{
    module_source, summary as sw, DRIVER_BINDINGS, SEGMENT_LOOP_BUDGET, SUMMARY_WORDS,
    WORKGROUP_SIZE,
};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

crate::gpu_layout!("gpu");

/// Number of bindings of the driver ([`DRIVER_BINDINGS`]).
pub const N_BINDINGS: u32 = DRIVER_BINDINGS.len() as u32;

/// Describes one wgpu adapter.
#[derive(Debug, Clone)]
pub struct AdapterSummary {
    /// Adapter name.
    pub name: String,
    /// Graphics API backend (Vulkan, Metal, …).
    pub backend: String,
    /// Device type (DiscreteGpu, IntegratedGpu, Cpu, …).
    pub device_type: String,
    /// Driver name and version.
    pub driver: String,
}

impl From<&wgpu::AdapterInfo> for AdapterSummary {
    fn from(i: &wgpu::AdapterInfo) -> Self {
        AdapterSummary {
            name: i.name.clone(),
            backend: format!("{:?}", i.backend),
            device_type: format!("{:?}", i.device_type),
            driver: format!("{} {}", i.driver, i.driver_info).trim().to_string(),
        }
    }
}

/// Lists the adapters wgpu can see.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    adapters
        .iter()
        .map(|a| AdapterSummary::from(&a.get_info()))
        .collect()
}

fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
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

/// Adapter requests of this process ([`GpuContext::new`] calls).
static ADAPTER_REQUESTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How many times this process has asked wgpu for an adapter
/// ([`GpuContext::new`]); a command should do it at most once
/// (`HILLBATCH_ADAPTER_REQUESTS=1 hillbatch …` prints it on exit).
#[doc(hidden)]
pub fn adapter_requests() -> usize {
    ADAPTER_REQUESTS.load(std::sync::atomic::Ordering::SeqCst)
}

/// A kernel of another engine: its label and override constants (name, f64 bits).
type NamedKey = (String, Vec<(String, u64)>);

/// Device, queue and kernel cache, built once per process.
pub struct GpuContext {
    info: wgpu::AdapterInfo,
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Mutex<HashMap<PipelineKey, Kernel>>,
    /// Kernels of other engines' modules, by label and override constants.
    named: Mutex<HashMap<NamedKey, Kernel>>,
    lost: Arc<Mutex<Option<String>>>,
    uncaptured: Arc<Mutex<Option<String>>>,
    /// Buffer sets other engines keep between their runs, by label
    /// ([`GpuContext::scratch`]).
    scratch: Mutex<HashMap<&'static str, Box<dyn std::any::Any + Send>>>,
    /// Buffer sets made by [`GpuContext::scratch`] on this context.
    scratch_made: std::sync::atomic::AtomicUsize,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.info.name)
            .finish()
    }
}

impl GpuContext {
    /// Opens the best adapter: a hardware GPU if any, else a software one
    /// (llvmpipe, WARP), with the adapter's own limits.
    pub fn new() -> Result<Self> {
        ADAPTER_REQUESTS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        adapters.retain(|a| {
            a.get_downlevel_capabilities()
                .flags
                .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        });
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let adapter = adapters.into_iter().next().ok_or_else(|| {
            Error::NoAdapter(
                "wgpu found no adapter with compute shaders; install a GPU driver, or Mesa's software \
                 Vulkan driver (`apt-get install mesa-vulkan-drivers libvulkan1`), or use --backend cpu-f32"
                    .into(),
            )
        })?;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hillbatch"),
            required_features: wgpu::Features::empty(),
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Device(format!("request_device failed: {e}")))?;
        Self::from_device(adapter.get_info(), device, queue)
    }

    /// Builds a context from a caller's own device and queue.
    pub fn from_device(
        info: wgpu::AdapterInfo,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Result<Self> {
        let lost = Arc::new(Mutex::new(None));
        let lost2 = lost.clone();
        device.set_device_lost_callback(move |reason, msg| {
            *lost2.lock().unwrap() = Some(format!("{reason:?}: {msg}"));
        });
        // errors outside an error scope become a returned error, not a panic
        let uncaptured = Arc::new(Mutex::new(None));
        let unc2 = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut g = unc2.lock().unwrap();
            if g.is_none() {
                *g = Some(e.to_string());
            }
        }));
        Ok(GpuContext {
            info,
            device,
            queue,
            pipelines: Mutex::new(HashMap::new()),
            named: Mutex::new(HashMap::new()),
            lost,
            uncaptured,
            scratch: Mutex::new(HashMap::new()),
            scratch_made: std::sync::atomic::AtomicUsize::new(0),
        })
    }

    /// The buffer set that an engine kept on this context under `label`
    /// if `fits` accepts it, else a new one from `make` (given the kept set
    /// it replaces, if any, to size the new one by): taken out for one run
    /// (a run beside it on another thread makes its own) and given back by
    /// [`GpuContext::keep_scratch`], so that repeated runs of the same size
    /// (a session's evaluations, a study's chunks) allocate nothing.
    pub fn scratch<S: std::any::Any + Send>(
        &self,
        label: &'static str,
        fits: impl FnOnce(&S) -> bool,
        make: impl FnOnce(Option<&S>) -> Result<S>,
    ) -> Result<S> {
        let kept = self.scratch.lock().unwrap().remove(label);
        match kept.and_then(|b| b.downcast::<S>().ok()) {
            Some(s) if fits(&s) => Ok(*s),
            old => {
                self.scratch_made
                    .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                make(old.as_deref())
            }
        }
    }

    /// Gives a buffer set back to the context for the next run under `label`.
    pub fn keep_scratch<S: std::any::Any + Send>(&self, label: &'static str, s: S) {
        self.scratch.lock().unwrap().insert(label, Box::new(s));
    }

    /// Buffer sets [`GpuContext::scratch`] has made on this context (a new
    /// one only where none was kept or `fits` refused the kept one).
    pub fn scratch_made(&self) -> usize {
        self.scratch_made.load(std::sync::atomic::Ordering::SeqCst)
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }
    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }
    /// The adapter's description.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }
    /// True for a software adapter (llvmpipe, WARP, SwiftShader).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }
    /// "name (backend, device type)".
    pub fn adapter_summary(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// Maps the first `bytes` of a MAP_READ buffer after the queue's work
    /// and returns them as words (waits for the device; errors if it is lost).
    pub(crate) fn read_buffer(&self, buf: &wgpu::Buffer, bytes: u64) -> Result<Vec<u32>> {
        let slice = buf.slice(..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(Duration::from_secs(3600)),
            })
            .map_err(|e| Error::Device(format!("waiting for the GPU failed: {e}")))?;
        self.check_lost()?;
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(Error::Device(format!("readback failed: {e}"))),
            Err(_) => return Err(Error::Device("readback never completed".into())),
        }
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Device(format!("readback mapping failed: {e:?}")))?;
        let v = bytemuck::cast_slice::<u8, u32>(&view).to_vec();
        drop(view);
        buf.unmap();
        Ok(v)
    }

    pub(crate) fn check_lost(&self) -> Result<()> {
        if let Some(m) = self.lost.lock().unwrap().as_ref() {
            return Err(Error::Device(format!("device lost: {m}")));
        }
        if let Some(m) = self.uncaptured.lock().unwrap().take() {
            return Err(Error::GpuValidation(m));
        }
        Ok(())
    }

    /// The driver kernel for a key (compiled once, then cached).
    pub fn pipeline(&self, key: PipelineKey) -> Result<Kernel> {
        if let Some(p) = self.pipelines.lock().unwrap().get(&key) {
            return Ok(p.clone());
        }
        let kernel =
            self.compile_wgsl(key.model.id(), &module_source(key.model), &key.constants())?;
        self.pipelines.lock().unwrap().insert(key, kernel.clone());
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
        if let Some(p) = self.named.lock().unwrap().get(&key) {
            return Ok(p.clone());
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
        self.named.lock().unwrap().insert(key, kernel.clone());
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
        let lim = self.device.limits();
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
/// (millard2012's warm Newton starts restart with each dispatch, but its
/// budget already gives it one step per dispatch).
pub fn segment_steps(plan: &Plan, limit: u32) -> u32 {
    steps_per_segment(plan).min(limit.max(1))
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
            ctx.queue
                .write_buffer(&b.tables, 0, bytemuck::cast_slice(&tables));
        }
    }

    /// Uploads the parameters, initial states, paths and loads of muscles
    /// `lo..hi` and returns their uniform block.
    fn upload_chunk(&self, plan: &Plan, lo: usize, hi: usize) -> GpuConfig {
        let (b, q, pop) = (self.buffers.as_ref().unwrap(), &self.ctx.queue, plan.pop);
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
                    .queue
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
