//! Backends: `cpu-f64` (reference), `cpu-f32` (rayon), `gpu` (wgpu), behind
//! one trait with the same inputs and the same results type.

pub mod context;
pub mod cpu;
pub mod gpu;
pub mod gpu_reduce;
pub mod kernel;

use crate::error::Result;
use crate::plan::Plan;
use crate::population::Population;
use crate::protocol::Protocol;
use crate::results::Results;
use std::sync::Arc;

/// Progress callback: `(muscles done, muscles total)`.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// A way to run a population through a protocol.
pub trait Backend {
    /// Backend name: `cpu-f64`, `cpu-f32` or `gpu`.
    fn name(&self) -> &'static str;
    /// Adapter or CPU description.
    fn device(&self) -> String;
    /// Runs every muscle; invalid input is an error before any work starts.
    fn run(&mut self, pop: &Population, proto: &Protocol) -> Result<Results> {
        self.run_with_progress(pop, proto, &|_, _| {})
    }
    /// As [`Backend::run`], reporting progress; `seconds` is timed from the
    /// packing of the run ([`Plan::new`]) to the assembled results.
    fn run_with_progress(
        &mut self,
        pop: &Population,
        proto: &Protocol,
        progress: Progress,
    ) -> Result<Results> {
        let t0 = std::time::Instant::now();
        let plan = Plan::new(pop, proto)?;
        let mut r = self.run_plan(&plan, progress)?;
        r.seconds = t0.elapsed().as_secs_f64();
        Ok(r)
    }
    /// Runs a packed, validated run: what each backend implements.
    fn run_plan(&mut self, plan: &Plan, progress: Progress) -> Result<Results>;
}

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// A hardware GPU if there is one, else the software adapter, else the CPU (f32).
    Auto,
    /// Scalar f64 reference.
    CpuF64,
    /// Multi-threaded f32.
    CpuF32,
    /// wgpu compute (any adapter, software included).
    Gpu,
}

impl std::str::FromStr for BackendKind {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "auto" => BackendKind::Auto,
            "cpu-f64" => BackendKind::CpuF64,
            "cpu-f32" => BackendKind::CpuF32,
            "gpu" => BackendKind::Gpu,
            _ => {
                return Err(crate::error::Error::setting(
                    "backend",
                    format!("unknown backend `{s}` (use auto, cpu-f64, cpu-f32 or gpu)"),
                ))
            }
        })
    }
}

/// What [`open`] opened: the backend, the kind it resolved to (never
/// `Auto`), the GPU context when it is the GPU, and why it was chosen. The
/// context serves the whole command: the chain's GPU path, Monte Carlo's
/// device reduction and sessions take it instead of opening a second one.
pub struct Opened {
    /// The resolved kind: `CpuF64`, `CpuF32` or `Gpu`.
    pub kind: BackendKind,
    /// The muscle-model backend on it.
    pub backend: Box<dyn Backend>,
    /// The GPU context, when `kind` is `Gpu`.
    pub gpu: Option<Arc<gpu::GpuContext>>,
    /// Why it was chosen (for the terminal).
    pub why: String,
}

impl std::fmt::Debug for Opened {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Opened")
            .field("kind", &self.kind)
            .field("backend", &self.backend.name())
            .field("gpu", &self.gpu)
            .field("why", &self.why)
            .finish()
    }
}

impl Opened {
    /// The backend and why it was chosen.
    pub fn into_parts(self) -> (Box<dyn Backend>, String) {
        (self.backend, self.why)
    }
    /// A CPU backend of the resolved kind, without GPU.
    fn cpu(kind: BackendKind, why: String) -> Opened {
        Opened {
            kind,
            backend: cpu::boxed(kind == BackendKind::CpuF64, true),
            gpu: None,
            why,
        }
    }
    /// The GPU backend on an open context.
    pub fn gpu(ctx: Arc<gpu::GpuContext>, why: String) -> Opened {
        Opened {
            kind: BackendKind::Gpu,
            backend: Box::new(gpu::GpuBackend::with_context(ctx.clone())),
            gpu: Some(ctx),
            why,
        }
    }
}

/// Opens a backend, asking for at most one GPU adapter. `Auto` prefers a
/// hardware GPU, then the software adapter, then `cpu-f32`, and decides on
/// the context it then returns.
pub fn open(kind: BackendKind) -> Result<Opened> {
    match kind {
        BackendKind::CpuF64 => Ok(Opened::cpu(kind, "cpu-f64 as asked".into())),
        BackendKind::CpuF32 => Ok(Opened::cpu(kind, "cpu-f32 as asked".into())),
        BackendKind::Gpu => {
            let ctx = Arc::new(gpu::GpuContext::new()?);
            let why = format!("gpu as asked ({})", ctx.adapter_summary());
            Ok(Opened::gpu(ctx, why))
        }
        BackendKind::Auto => match gpu::GpuContext::new() {
            Ok(ctx) => {
                let why = if ctx.is_software() {
                    format!(
                        "no hardware GPU found; using the software adapter ({})",
                        ctx.adapter_summary()
                    )
                } else {
                    format!("hardware GPU ({})", ctx.adapter_summary())
                };
                Ok(Opened::gpu(Arc::new(ctx), why))
            }
            Err(e) => Ok(Opened::cpu(
                BackendKind::CpuF32,
                format!("no GPU adapter ({e}); using cpu-f32"),
            )),
        },
    }
}
