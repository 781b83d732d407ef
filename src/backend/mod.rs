//! Backends: `cpu-f64` (reference), `cpu-f32` (rayon), `gpu` (wgpu), behind
//! one trait with the same inputs and the same results type.

pub mod cpu;
pub mod gpu;
pub mod gpu_reduce;

use crate::error::Result;
use crate::population::Population;
use crate::protocol::Protocol;
use crate::results::Results;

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
    /// As [`Backend::run`], reporting progress.
    fn run_with_progress(
        &mut self,
        pop: &Population,
        proto: &Protocol,
        progress: Progress,
    ) -> Result<Results>;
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

/// Opens a backend. `Auto` prefers a hardware GPU, then the software
/// adapter, then `cpu-f32`; the second value says why it was chosen.
pub fn open(kind: BackendKind) -> Result<(Box<dyn Backend>, String)> {
    match kind {
        BackendKind::CpuF64 => Ok((
            Box::new(cpu::CpuBackend::<f64>::new()),
            "cpu-f64 as asked".into(),
        )),
        BackendKind::CpuF32 => Ok((
            Box::new(cpu::CpuBackend::<f32>::new()),
            "cpu-f32 as asked".into(),
        )),
        BackendKind::Gpu => {
            let g = gpu::GpuBackend::new()?;
            let why = format!("gpu as asked ({})", g.context().adapter_summary());
            Ok((Box::new(g), why))
        }
        BackendKind::Auto => match gpu::GpuBackend::new() {
            Ok(g) => {
                let why = if g.context().is_software() {
                    format!(
                        "no hardware GPU found; using the software adapter ({})",
                        g.context().adapter_summary()
                    )
                } else {
                    format!("hardware GPU ({})", g.context().adapter_summary())
                };
                Ok((Box::new(g), why))
            }
            Err(e) => Ok((
                Box::new(cpu::CpuBackend::<f32>::new()),
                format!("no GPU adapter ({e}); using cpu-f32"),
            )),
        },
    }
}
