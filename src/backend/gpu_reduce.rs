//! Device-side reduction of a chunk's trajectories for Monte Carlo studies
//! ([`crate::montecarlo`]): the trajectories of a chunk stay in the GPU
//! backend's trajectory buffer, `shaders/reduce.wgsl` reduces every
//! recorded (record, channel) row over the chunk's valid muscles, and only
//! per-workgroup partials and per-row histograms come back.
//!
//! **Accuracy.** Each workgroup of 256 threads covers 4096 muscles of one
//! row; a thread sums its 16 values as *shifted* sums `Σ(x − s)` and
//! `Σ(x − s)²` in f32, with `s` the row's pilot mean, so the sums stay
//! small next to the mean (no catastrophic cancellation in the variance);
//! the 256 thread sums are then added in a tree (error growth log₂ 256).
//! The host turns each (row, workgroup) partial into exact-in-f64 moments
//! (`mean = s + S₁/n`, `M₂ = S₂ − S₁²/n`) and merges them pairwise in f64
//! ([`crate::stats::Moments::merge`]), so the f32 error is that
//! of a 4096-term shifted sum, about 1e-6 of the spread, not of N terms.
//! Histogram slots are found in f32 on the device; a value within f32
//! round-off of a bin edge may land in the neighbouring bin.

use super::gpu::GpuBackend;
use super::kernel::{buffer, declarations, Kernel};
use super::Backend;
use crate::error::{Error, Result};
use crate::plan::Plan;
use crate::population::Population;
use crate::protocol::Protocol;
use crate::results::{Results, Status};
use crate::stats::Moments;

/// Muscles per workgroup of the reduction (256 threads × 16).
pub const REDUCE_BLOCK: usize = 256 * 16;
/// Most histogram bins the reduction supports (workgroup memory).
pub const MAX_BINS: usize = 2048;

/// The reduced statistics of one chunk, per (record, channel) row
/// (row = record × n_channels + channel).
#[derive(Debug, Clone)]
pub struct RowPartials {
    /// Moments of each row over the chunk's valid muscles.
    pub moments: Vec<Moments>,
    /// Histogram counts of each row (bins + 2 slots).
    pub hist: Vec<Vec<u64>>,
}

/// The gpu backend plus the reduction pipeline.
pub struct GpuReducer {
    backend: GpuBackend,
    kernel: Option<(usize, Kernel)>,
}

impl std::fmt::Debug for GpuReducer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuReducer").finish()
    }
}

crate::wgsl_struct! {
    /// The reduction's uniform block, declared once (`struct ReduceCfg` of
    /// `shaders/reduce.wgsl` is generated from it).
    struct ReduceCfg as "ReduceCfg" {
        /// Muscles in the chunk.
        pub m: u32,
        /// (record, channel) rows.
        pub rows: u32,
        /// Blocks of `REDUCE_BLOCK` muscles.
        pub blocks: u32,
        /// Padding.
        pub pad: u32,
    }
}
/// The reduction's bindings: its uniform block, the backend's trajectory
/// buffer, the valid-muscle mask, the shifts, the histogram edges, the
/// per-(row, workgroup) partials and the per-row histogram counts.
pub const REDUCE_BINDINGS: &[crate::backend::kernel::Binding] = crate::bindings![
    uniform rcfg: "ReduceCfg",
    read traj: "array<f32>",
    read mask: "array<u32>",
    read shift: "array<f32>",
    read edges: "array<vec2<f32>>",
    read_write partials: "array<f32>",
    read_write hist: "array<atomic<u32>>",
];

/// WGSL prelude of the reduction: the number of bins, the uniform block and
/// the bindings.
pub fn prelude(bins: usize) -> String {
    format!(
        "const NB: u32 = {bins}u;\nconst NB_SLOTS: u32 = {}u;\n{}{}",
        bins + 2,
        ReduceCfg::wgsl(),
        declarations(REDUCE_BINDINGS)
    )
}

impl GpuReducer {
    /// Wraps a gpu backend.
    pub fn new(backend: GpuBackend) -> Self {
        GpuReducer {
            backend,
            kernel: None,
        }
    }
    /// The backend (for full-trajectory runs, e.g. a pilot).
    pub fn backend_mut(&mut self) -> &mut GpuBackend {
        &mut self.backend
    }
    /// Largest chunk one call of [`GpuReducer::run_chunk`] takes for this
    /// population's plan (one dispatch of the backend).
    pub fn max_chunk(&self, pop: &Population, proto: &Protocol) -> Result<usize> {
        let plan = Plan::new(pop, proto)?;
        Ok(self
            .backend
            .context()
            .max_chunk(&plan)?
            .min(self.backend.chunk_limit)
            .max(1))
    }

    fn kernel(&mut self, bins: usize) -> Result<Kernel> {
        if let Some((b, k)) = &self.kernel {
            if *b == bins {
                return Ok(k.clone());
            }
        }
        let src = format!(
            "{}{}",
            prelude(bins),
            include_str!("../../shaders/reduce.wgsl")
        );
        let k = Kernel::compile(
            self.backend.context(),
            "reduce",
            REDUCE_BINDINGS,
            &src,
            "reduce",
            &[],
            256,
        )?;
        self.kernel = Some((bins, k.clone()));
        Ok(k)
    }

    /// Runs one chunk (at most [`GpuReducer::max_chunk`] muscles) and
    /// reduces its trajectories on the device. `shift[row]` is the shift of
    /// the sums (a pilot mean), `edges[row] = (lo, bins/(hi − lo))` the
    /// histogram. The results carry the summaries and status, no trajectories.
    pub fn run_chunk(
        &mut self,
        pop: &Population,
        proto: &Protocol,
        shift: &[f32],
        edges: &[[f32; 2]],
        bins: usize,
    ) -> Result<(Results, RowPartials)> {
        let m = pop.len();
        if m > self.max_chunk(pop, proto)? {
            return Err(Error::TooLarge(format!(
                "a reduced chunk of {m} muscles is more than one dispatch"
            )));
        }
        if !(1..=MAX_BINS).contains(&bins) {
            return Err(Error::setting(
                "montecarlo.bins",
                format!("must lie in [1, {MAX_BINS}] on the gpu backend, got {bins}"),
            ));
        }
        self.backend.keep_traj_on_device = true;
        let res = self.backend.run(pop, proto);
        self.backend.keep_traj_on_device = false;
        let res = res?;
        let rows = shift.len();
        if rows == 0 {
            return Ok((
                res,
                RowPartials {
                    moments: vec![],
                    hist: vec![],
                },
            ));
        }
        if rows > 65535 {
            return Err(Error::TooLarge(format!(
                "{rows} (record, channel) rows: at most 65535 (record fewer or use a larger `every`)"
            )));
        }
        let kernel = self.kernel(bins)?;
        let ctx = self.backend.context().clone();
        let traj = self
            .backend
            .traj_buffer()
            .ok_or_else(|| Error::Device("no trajectory buffer after the run".into()))?;
        use wgpu::util::DeviceExt;
        use wgpu::BufferUsages as U;
        let blocks = m.div_ceil(REDUCE_BLOCK);
        let mask: Vec<u32> = res
            .status
            .iter()
            .map(|s| (*s == Status::Ok) as u32)
            .collect();
        let cfg = ReduceCfg {
            m: m as u32,
            rows: rows as u32,
            blocks: blocks as u32,
            pad: 0,
        };
        let init = |label: &str, bytes: &[u8], usage: U| {
            ctx.device()
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage,
                })
        };
        let cfg_buf = init("reduce cfg", bytemuck::bytes_of(&cfg), U::UNIFORM);
        let mask_buf = init("reduce mask", bytemuck::cast_slice(&mask), U::STORAGE);
        let shift_buf = init("reduce shift", bytemuck::cast_slice(shift), U::STORAGE);
        let edge_buf = init("reduce edges", bytemuck::cast_slice(edges), U::STORAGE);
        let part_bytes = (rows * blocks * 5 * 4) as u64;
        let hist_bytes = (rows * (bins + 2) * 4) as u64;
        let out = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let part_buf = buffer(&ctx, "reduce partials", part_bytes, out);
        let hist_buf = buffer(&ctx, "reduce hist", hist_bytes, out);
        let rb = U::MAP_READ | U::COPY_DST;
        let part_rb = buffer(&ctx, "reduce partials readback", part_bytes, rb);
        let hist_rb = buffer(&ctx, "reduce hist readback", hist_bytes, rb);
        let bind = kernel.bind(
            &ctx,
            &[
                ("rcfg", &cfg_buf),
                ("traj", traj),
                ("mask", &mask_buf),
                ("shift", &shift_buf),
                ("edges", &edge_buf),
                ("partials", &part_buf),
                ("hist", &hist_buf),
            ],
        )?;
        // one workgroup per (block, row): rows <= 65535 (checked above)
        Kernel::run_passes(
            &ctx,
            &[(&kernel, &bind, [blocks as u32, rows as u32, 1])],
            |enc| {
                enc.copy_buffer_to_buffer(&part_buf, 0, &part_rb, 0, part_bytes);
                enc.copy_buffer_to_buffer(&hist_buf, 0, &hist_rb, 0, hist_bytes);
            },
        )?;
        let part = self.backend.read(&part_rb, part_bytes)?;
        let hist = self.backend.read(&hist_rb, hist_bytes)?;
        let f = |k: usize| f32::from_bits(part[k]) as f64;
        let mut moments = Vec::with_capacity(rows);
        let mut hists = Vec::with_capacity(rows);
        for r in 0..rows {
            let mut acc = Moments::default();
            for b in 0..blocks {
                let o = (r * blocks + b) * 5;
                let n = f(o) as u64;
                acc.merge(&Moments::from_shifted(
                    n,
                    shift[r] as f64,
                    f(o + 1),
                    f(o + 2),
                    f(o + 3),
                    f(o + 4),
                ));
            }
            moments.push(acc);
            hists.push(
                hist[r * (bins + 2)..(r + 1) * (bins + 2)]
                    .iter()
                    .map(|&c| c as u64)
                    .collect(),
            );
        }
        Ok((
            res,
            RowPartials {
                moments,
                hist: hists,
            },
        ))
    }
}
