//! The chain on the GPU: `shaders/gunther2012_chain.wgsl`, one invocation
//! per chain, fixed-step ROS2 in f32 (the twin of [`super::run_fixed`] in
//! f32), the whole time loop in one dispatch per chunk.

use super::{
    assemble, prepare, ChainPopulation, ChainProtocol, ChainResults, MuscleRun, CHANNELS, MAX_CE,
    N_PARAMS, P_A_REL, P_B_REL, P_DW_ASC, P_DW_DES, P_FV_LINEAR, P_F_ECC, P_F_MAX, P_I_M,
    P_L_M_OPT, P_M, P_NU_ASC, P_NU_DES, P_Q, P_S_ECC, ROS2_GAMMA, TINY,
};
use crate::backend::gpu::GpuContext;
use crate::backend::kernel::{buffer, declarations, override_declarations};
use crate::error::{Error, Result};
use crate::integrate::{STATUS_DIVERGED, STATUS_OK};
use crate::model::DIVERGENCE_FACTOR;
use crate::results::Status;
use crate::shader::{SEGMENT_LOOP_BUDGET as LOOP_BUDGET, WORKGROUP_SIZE};
use crate::wgsl::{f32_consts, u32_consts};
use std::time::Instant;

/// The chain's WGSL file.
pub const CHAIN_WGSL: &str = include_str!("../../shaders/gunther2012_chain.wgsl");
/// Words per chain in the summary buffer: 9 summary words, then the state
/// (d, w) carried from one dispatch to the next.
pub const SUMMARY_WORDS: usize = 9 + 2 * MAX_CE;
crate::wgsl_struct! {
    /// The uniform block, declared once: the chain shader's `struct Config` is
    /// generated from it into the prelude.
    pub struct ChainGpuConfig as "Config" {
        /// Chains in this chunk.
        pub n: u32,
        /// Output steps.
        pub steps: u32,
        /// ROS2 steps per output step.
        pub substeps: u32,
        /// Record stride in output steps.
        pub every: u32,
        /// Records.
        pub n_records: u32,
        /// Recorded channels.
        pub n_channels: u32,
        /// First output step of this dispatch.
        pub k0: u32,
        /// End (exclusive) of this dispatch's output steps.
        pub k1: u32,
        /// ROS2 step \[s\].
        pub h: f32,
        /// Output step \[s\].
        pub dt: f32,
        /// Padding.
        pub pad2: f32,
        /// Padding.
        pub pad3: f32,
    }
}
/// The chain kernel's bindings, declared once (the prelude emits their
/// WGSL declarations; the host binds by these names): the uniform block;
/// the parameters `[chain * N_PARAMS + k]`; the recorded channel codes; the
/// summaries and the state between dispatches `[chain * SUMMARY_WORDS + k]`;
/// the trajectories `[(chain * n_records + record) * n_channels + channel]`.
pub const CHAIN_BINDINGS: &[crate::backend::kernel::Binding] = crate::bindings![
    uniform cfg: "Config",
    read params: "array<f32>",
    read chan: "array<u32>",
    read_write summary: "array<u32>",
    read_write traj: "array<f32>",
];

/// The generated prelude: every constant from its Rust home.
pub fn prelude() -> String {
    let mut s =
        String::from("// generated from the Rust constants by src/chain/gpu.rs: do not edit\n");
    s.push_str(&override_declarations(&[(
        "WG_SIZE",
        WORKGROUP_SIZE as f64,
    )]));
    s.push_str(&ChainGpuConfig::wgsl());
    s.push_str(&declarations(CHAIN_BINDINGS));
    s.push_str(&u32_consts(&crate::wgsl_consts! {
        MAX_CE, N_PARAMS, SUMMARY_WORDS, N_BASE_CHANNELS = CHANNELS.len(), STATUS_OK, STATUS_DIVERGED,
        P_M, P_F_MAX, P_L_M_OPT, P_A_REL, P_B_REL, P_DW_ASC, P_NU_ASC, P_DW_DES, P_NU_DES, P_Q,
        P_S_ECC, P_F_ECC, P_I_M, P_FV_LINEAR,
    }));
    s.push_str(&f32_consts(&[
        ("TINY", TINY),
        ("ROS2_GAMMA", ROS2_GAMMA),
        ("DIVERGENCE_FACTOR", DIVERGENCE_FACTOR),
    ]));
    s
}

/// The complete WGSL module of the chain.
pub fn module_source() -> String {
    format!("{}\n{}", prelude(), CHAIN_WGSL)
}

/// The buffers of a chain run and their bind group, kept on the context
/// between runs ([`GpuContext::scratch`]), with their capacities in bytes
/// (params, channel codes, summary, trajectories): the kernel reads and
/// writes only the first `cfg.n` chains' words, so a larger set serves.
struct ChainBuffers {
    cap: [u64; 4],
    cfg: wgpu::Buffer,
    prm: wgpu::Buffer,
    chan: wgpu::Buffer,
    sum: wgpu::Buffer,
    traj: wgpu::Buffer,
    sum_stage: wgpu::Buffer,
    traj_stage: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

impl ChainBuffers {
    /// Capacities for `chunk` chains of `nch` channels and `per_traj`
    /// trajectory bytes each.
    fn need(chunk: usize, nch: usize, per_traj: u64) -> [u64; 4] {
        [
            (chunk * N_PARAMS * 4) as u64,
            (nch.max(1) * 4) as u64,
            (chunk * SUMMARY_WORDS * 4) as u64,
            chunk as u64 * per_traj,
        ]
    }

    fn new(
        ctx: &GpuContext,
        kernel: &crate::backend::kernel::Kernel,
        cap: [u64; 4],
    ) -> Result<Self> {
        let [prm_bytes, chan_bytes, sum_bytes, traj_bytes] = cap;
        use wgpu::BufferUsages as U;
        let (s_in, s_out) = (U::STORAGE | U::COPY_DST, U::STORAGE | U::COPY_SRC);
        let cfg_bytes = std::mem::size_of::<ChainGpuConfig>() as u64;
        let rd = U::MAP_READ | U::COPY_DST;
        let cfg = buffer(ctx, "chain config", cfg_bytes, U::UNIFORM | U::COPY_DST);
        let prm = buffer(ctx, "chain params", prm_bytes, s_in);
        let chan = buffer(ctx, "chain channels", chan_bytes, s_in);
        let sum = buffer(ctx, "chain summary", sum_bytes, s_out);
        let traj = buffer(ctx, "chain traj", traj_bytes, s_out);
        let bind = kernel.bind(
            ctx,
            &[
                ("cfg", &cfg),
                ("params", &prm),
                ("chan", &chan),
                ("summary", &sum),
                ("traj", &traj),
            ],
        )?;
        Ok(ChainBuffers {
            cap,
            cfg,
            prm,
            chan,
            sum,
            traj,
            sum_stage: buffer(ctx, "chain summary readback", sum_bytes, rd),
            traj_stage: buffer(ctx, "chain traj readback", traj_bytes, rd),
            bind,
        })
    }
}

/// Runs every chain on the GPU of `ctx` (f32, fixed-step ROS2 with the
/// protocol's `substeps`); chunks to the device's binding and dispatch limits.
pub fn run_gpu(
    ctx: &GpuContext,
    pop: &ChainPopulation,
    proto: &ChainProtocol,
) -> Result<ChainResults> {
    let t0 = Instant::now();
    let (names, codes) = prepare(pop, proto)?;
    let kernel = ctx.cached_wgsl(
        super::CHAIN_ID,
        CHAIN_BINDINGS,
        module_source,
        &[("WG_SIZE", WORKGROUP_SIZE as f64)],
    )?;
    let dev = ctx.device();
    let q = ctx.queue();
    let n = pop.len();
    let nch = codes.len();
    let nrec = proto.n_records();
    let lim = dev.limits();
    let binding = lim.max_storage_buffer_binding_size.min(lim.max_buffer_size);
    let per_traj = (nrec * nch * 4) as u64;
    let per = per_traj
        .max((N_PARAMS * 4) as u64)
        .max(SUMMARY_WORDS as u64 * 4);
    if per > binding {
        return Err(Error::TooLarge(format!(
            "one chain needs {per} bytes of trajectories ({nrec} records x {nch} channels), more than \
             this device's storage binding limit of {binding} bytes: record fewer channels or a larger `every`"
        )));
    }
    let by_dispatch = lim.max_compute_workgroups_per_dimension as usize * WORKGROUP_SIZE as usize;
    let chunk = ((binding / per) as usize).min(by_dispatch).min(n).max(1);
    // the buffers of the last run on this context when they fit (a
    // session's evaluations, a study's chunks), else new ones with room
    // for both (the driver backend's rule)
    use crate::backend::kernel::{fits, grown};
    let need = ChainBuffers::need(chunk, nch, per_traj);
    let bufs = ctx.scratch(
        super::CHAIN_ID,
        |b: &ChainBuffers| fits(&b.cap, &need),
        |old| ChainBuffers::new(ctx, &kernel, grown(old.map(|b| &b.cap), need)),
    )?;
    let ChainBuffers {
        cfg: cfg_buf,
        prm: prm_buf,
        chan: chan_buf,
        sum: sum_buf,
        traj: traj_buf,
        sum_stage,
        traj_stage,
        bind,
        ..
    } = &bufs;
    if nch > 0 {
        q.write_buffer(chan_buf, 0, bytemuck::cast_slice(&codes));
    }
    let mut runs = Vec::with_capacity(n);
    let mut lo = 0;
    while lo < n {
        let hi = (lo + chunk).min(n);
        let m = hi - lo;
        let prm: Vec<f32> = (lo..hi)
            .flat_map(|i| pop.params(i).iter().map(|&v| v as f32))
            .collect();
        q.write_buffer(prm_buf, 0, bytemuck::cast_slice(&prm));
        // output steps per dispatch within the loop budget of one invocation
        let n_ce = (lo..hi).map(|i| pop.n_ce(i)).max().unwrap_or(1) as u64;
        let per_step = proto.substeps as u64 * (20 * n_ce + 1) + 4 * n_ce + nch as u64 + 1;
        let fixed = MAX_CE as u64 + 4 * n_ce + nch as u64 + 2 * n_ce;
        let k_per = (LOOP_BUDGET.saturating_sub(fixed) / per_step).max(1) as u32;
        if per_step + fixed > LOOP_BUDGET && ctx.is_software() {
            return Err(Error::TooLarge(format!(
                "one output step of a chain with I_M = {n_ce} and {} substeps needs ~{per_step} loop \
                 iterations, more than the software adapter runs in one invocation (65535): use fewer substeps \
                 (at most {}) or a smaller dt",
                proto.substeps,
                (LOOP_BUDGET - fixed) / (20 * n_ce + 1)
            )));
        }
        let steps = proto.steps();
        let sb = (m * SUMMARY_WORDS * 4) as u64;
        let tb = m as u64 * per_traj;
        kernel.run_segments(
            ctx,
            bind,
            m,
            (steps, k_per),
            |k0, k1| {
                let cfg = ChainGpuConfig {
                    n: m as u32,
                    steps,
                    substeps: proto.substeps,
                    every: proto.every,
                    n_records: nrec as u32,
                    n_channels: nch as u32,
                    k0,
                    k1,
                    h: (proto.dt / proto.substeps as f64) as f32,
                    dt: proto.dt as f32,
                    pad2: 0.0,
                    pad3: 0.0,
                };
                q.write_buffer(cfg_buf, 0, bytemuck::bytes_of(&cfg));
            },
            |enc| {
                enc.copy_buffer_to_buffer(sum_buf, 0, sum_stage, 0, sb);
                if tb > 0 {
                    enc.copy_buffer_to_buffer(traj_buf, 0, traj_stage, 0, tb);
                }
            },
        )?;
        let sum = ctx.read_buffer(sum_stage, sb)?;
        let traj = if tb > 0 {
            ctx.read_buffer(traj_stage, tb)?
        } else {
            vec![]
        };
        for j in 0..m {
            let w = |k: usize| f32::from_bits(sum[j * SUMMARY_WORDS + k]) as f64;
            let status = match sum[j * SUMMARY_WORDS + 6] {
                STATUS_OK => Status::Ok,
                _ => Status::Diverged {
                    step: sum[j * SUMMARY_WORDS + 7],
                },
            };
            let mut records: Vec<f64> = traj[j * nrec * nch..(j + 1) * nrec * nch]
                .iter()
                .map(|&b| f32::from_bits(b) as f64)
                .collect();
            if let Status::Diverged { step } = status {
                // records after the divergence were never written
                let first = step.div_ceil(proto.every) as usize;
                for v in records.iter_mut().skip(first * nch) {
                    *v = f64::NAN;
                }
            }
            runs.push(MuscleRun {
                summary: [w(0), w(1), w(2), w(3), w(4), w(5)],
                status,
                records,
                steps: proto.steps() as u64 * proto.substeps as u64,
            });
        }
        lo = hi;
    }
    ctx.keep_scratch(super::CHAIN_ID, bufs);
    Ok(assemble(
        runs,
        pop,
        proto,
        names,
        "gpu",
        ctx.adapter_summary(),
        t0.elapsed().as_secs_f64(),
    ))
}
