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
//! ([`crate::montecarlo::stats::Moments::merge`]), so the f32 error is that
//! of a 4096-term shifted sum, about 1e-6 of the spread, not of N terms.
//! Histogram slots are found in f32 on the device; a value within f32
//! round-off of a bin edge may land in the neighbouring bin.

use super::gpu::GpuBackend;
use super::Backend;
use crate::error::{Error, Result};
use crate::montecarlo::stats::Moments;
use crate::plan::Plan;
use crate::population::Population;
use crate::protocol::Protocol;
use crate::results::{Results, Status};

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
    pipeline: Option<(usize, wgpu::ComputePipeline)>,
}

impl std::fmt::Debug for GpuReducer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuReducer").finish()
    }
}

/// WGSL prelude of the reduction: the number of bins.
pub fn prelude(bins: usize) -> String {
    format!(
        "const NB: u32 = {bins}u;\nconst NB_SLOTS: u32 = {}u;\n",
        bins + 2
    )
}

impl GpuReducer {
    /// Wraps a gpu backend.
    pub fn new(backend: GpuBackend) -> Self {
        GpuReducer {
            backend,
            pipeline: None,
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

    fn pipeline(&mut self, bins: usize) -> Result<wgpu::ComputePipeline> {
        if let Some((b, p)) = &self.pipeline {
            if *b == bins {
                return Ok(p.clone());
            }
        }
        let ctx = self.backend.context();
        ctx.check_lost()?;
        let d = ctx.device();
        let src = format!(
            "{}{}",
            prelude(bins),
            include_str!("../../shaders/reduce.wgsl")
        );
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("reduce"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let p = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("reduce"),
            layout: None,
            module: &module,
            entry_point: Some("reduce"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(format!("reduce: {e}")));
        }
        self.pipeline = Some((bins, p.clone()));
        Ok(p)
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
        let pipeline = self.pipeline(bins)?;
        let ctx = self.backend.context().clone();
        let d = ctx.device();
        let q = ctx.queue();
        let traj = self
            .backend
            .traj_buffer()
            .ok_or_else(|| Error::Device("no trajectory buffer after the run".into()))?;
        use wgpu::util::DeviceExt;
        let blocks = m.div_ceil(REDUCE_BLOCK);
        let mask: Vec<u32> = res
            .status
            .iter()
            .map(|s| (*s == Status::Ok) as u32)
            .collect();
        let cfg = [m as u32, rows as u32, blocks as u32, 0];
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
        };
        let st = wgpu::BufferUsages::STORAGE;
        let cfg_buf = init(
            "reduce cfg",
            bytemuck::cast_slice(&cfg),
            wgpu::BufferUsages::UNIFORM,
        );
        let mask_buf = init("reduce mask", bytemuck::cast_slice(&mask), st);
        let shift_buf = init("reduce shift", bytemuck::cast_slice(shift), st);
        let edge_buf = init("reduce edges", bytemuck::cast_slice(edges), st);
        let part_bytes = (rows * blocks * 5 * 4) as u64;
        let hist_bytes = (rows * (bins + 2) * 4) as u64;
        let out = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let cs = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let part_buf = out("reduce partials", part_bytes, st | cs);
        let hist_buf = out("reduce hist", hist_bytes, st | cs);
        let rb = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let part_rb = out("reduce partials readback", part_bytes, rb);
        let hist_rb = out("reduce hist readback", hist_bytes, rb);
        let layout = pipeline.get_bind_group_layout(0);
        let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("reduce"),
            layout: &layout,
            entries: &[
                cfg_buf.as_entire_binding(),
                traj.as_entire_binding(),
                mask_buf.as_entire_binding(),
                shift_buf.as_entire_binding(),
                edge_buf.as_entire_binding(),
                part_buf.as_entire_binding(),
                hist_buf.as_entire_binding(),
            ]
            .into_iter()
            .enumerate()
            .map(|(k, resource)| wgpu::BindGroupEntry {
                binding: k as u32,
                resource,
            })
            .collect::<Vec<_>>(),
        });
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("reduce"),
        });
        enc.clear_buffer(&hist_buf, 0, None);
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("reduce"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(blocks as u32, rows as u32, 1);
        }
        enc.copy_buffer_to_buffer(&part_buf, 0, &part_rb, 0, part_bytes);
        enc.copy_buffer_to_buffer(&hist_buf, 0, &hist_rb, 0, hist_bytes);
        q.submit(Some(enc.finish()));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(format!("reduce: {e}")));
        }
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
