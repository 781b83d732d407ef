//! The GPU context: the adapter, device and queue, opened once per process
//! and shared by every engine that dispatches (the driver, the session, the
//! Monte Carlo reduction, the chain), with the buffer sets and kernel caches
//! those engines keep on it. Below the kernel runner ([`super::kernel`]) and
//! the driver ([`super::gpu`], which re-exports it).

use crate::error::{Error, Result};
use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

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

/// Adapter requests of this process ([`GpuContext::new`] calls).
static ADAPTER_REQUESTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How many times this process has asked wgpu for an adapter
/// ([`GpuContext::new`]); a command should do it at most once
/// (`HILLBATCH_ADAPTER_REQUESTS=1 hillbatch …` prints it on exit).
#[doc(hidden)]
pub fn adapter_requests() -> usize {
    ADAPTER_REQUESTS.load(std::sync::atomic::Ordering::SeqCst)
}

/// Device, queue and kernel cache, built once per process.
pub struct GpuContext {
    info: wgpu::AdapterInfo,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// Caches of the layers above, one per type ([`GpuContext::with_cache`]):
    /// the driver's kernels by `PipelineKey`, other engines' by label and
    /// override constants (`backend::gpu`).
    caches: Mutex<HashMap<TypeId, Box<dyn Any + Send>>>,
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
            caches: Mutex::new(HashMap::new()),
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

    /// Runs `f` on this context's cache of type `C` (made empty on its first
    /// use), under the caches' lock: the kernel caches of the layers above
    /// (`backend::gpu`) live here without this file naming their types.
    pub(crate) fn with_cache<C: Default + Any + Send, R>(&self, f: impl FnOnce(&mut C) -> R) -> R {
        let mut caches = self.caches.lock().unwrap();
        let c = caches
            .entry(TypeId::of::<C>())
            .or_insert_with(|| Box::new(C::default()));
        f(c.downcast_mut::<C>().expect("a cache is keyed by its type"))
    }
}
