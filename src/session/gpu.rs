//! The GPU engine of a session. Built once: the driver pipeline (from the
//! context's cache), the objective pass (`shaders/objective.wgsl`), every
//! buffer and both bind groups; the gradient pipeline
//! (`shaders/grad_martins1998.wgsl`) on the first gradient call. Each call
//! writes the candidates' parameters, dispatches, and reads back `batch`
//! numbers (`5 × batch` with gradients).

use super::objective::Resolved;
use super::{GPU_GRAD_PARAMS_MARTINS1998, GPU_MAX_GRAD};
use crate::backend::gpu::{load_words, pack_soa, path_words, GpuConfig, GpuContext, PipelineKey};
use crate::error::{Error, Result};
use crate::integrate::STATUS_OK;
use crate::model::ModelId;
use crate::plan::Plan;
use crate::protocol::Protocol;
use crate::shader::{SUMMARY_WORDS, WORKGROUP_SIZE};
use std::sync::Arc;

/// WGSL of the objective pass.
pub const OBJECTIVE_WGSL: &str = include_str!("../../shaders/objective.wgsl");
/// WGSL of martins1998's dual-number twin (time loop, objective, gradient).
pub const GRAD_MARTINS1998_WGSL: &str = include_str!("../../shaders/grad_martins1998.wgsl");

/// Words per candidate in the output buffer: the objective and 4 tangents.
const OUT_WORDS: usize = 1 + GPU_MAX_GRAD;

/// Uniform of the objective pass; mirrors `struct ObjConfig` in `shaders/objective.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjConfig {
    n: u32,
    n_samples: u32,
    pad0: u32,
    pad1: u32,
}

/// Why the GPU cannot give gradients for this model, parameters and protocol.
pub(super) fn grad_support(
    model: ModelId,
    vary: &[usize],
    proto: &Protocol,
) -> std::result::Result<(), String> {
    if model != ModelId::Martins1998 {
        return Err(format!(
            "the GPU has gradients for martins1998 only, not `{model}`; use cpu-f64 (every model)"
        ));
    }
    let info = model.info();
    if vary.len() > GPU_MAX_GRAD {
        return Err(format!(
            "the GPU carries at most {GPU_MAX_GRAD} tangents, {} parameters are varied; use cpu-f64",
            vary.len()
        ));
    }
    for &k in vary {
        let name = info.params[k].name;
        if !GPU_GRAD_PARAMS_MARTINS1998.contains(&name) {
            return Err(format!(
                "the GPU twin does not differentiate `{name}` (it does: {}); use cpu-f64",
                GPU_GRAD_PARAMS_MARTINS1998.join(", ")
            ));
        }
    }
    if proto.load.is_some() {
        return Err("the GPU gradient twin has no mechanical load; use cpu-f64".into());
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
    driver: wgpu::ComputePipeline,
    objective: wgpu::ComputePipeline,
    grad: Option<(Vec<usize>, wgpu::ComputePipeline)>,
    driver_bind: wgpu::BindGroup,
    objective_bind: wgpu::BindGroup,
    grad_layout: wgpu::BindGroupLayout,
    grad_bind: wgpu::BindGroup,
    /// Kept with the session (the bind groups read it).
    _cfg_buf: wgpu::Buffer,
    params: wgpu::Buffer,
    tw: wgpu::Buffer,
    out: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Scratch: parameters column-major in f32.
    upload: Vec<f32>,
}

fn layout_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn bind(
    d: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    label: &str,
    bufs: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &bufs
            .iter()
            .enumerate()
            .map(|(k, b)| wgpu::BindGroupEntry {
                binding: k as u32,
                resource: b.as_entire_binding(),
            })
            .collect::<Vec<_>>(),
    })
}

/// Compiles `src` against `layout`; a rejected shader is an error, not a panic.
fn compile(
    ctx: &GpuContext,
    layout: &wgpu::BindGroupLayout,
    label: &str,
    src: &str,
    constants: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline> {
    ctx.check_lost()?;
    let d = ctx.device();
    let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
    let pl = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let p = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&pl),
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    });
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::GpuValidation(format!("{label}: {e}")));
    }
    Ok(p)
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
    format!("const STATUS_OK: u32 = {STATUS_OK}u;\n{OBJECTIVE_WGSL}")
}

/// The WGSL module of martins1998's gradient twin.
pub fn grad_source() -> String {
    [
        crate::shader::prelude(ModelId::Martins1998).as_str(),
        crate::shader::TYPES_WGSL,
        crate::shader::PATHS_WGSL,
        ModelId::Martins1998.info().shader,
        GRAD_MARTINS1998_WGSL,
    ]
    .join("\n")
}

impl GpuEngine {
    pub(super) fn new(
        ctx: Arc<GpuContext>,
        plan: &Plan,
        batch: usize,
        r: &Resolved,
    ) -> Result<Self> {
        let d = ctx.device();
        let lim = d.limits();
        let max_wg = lim.max_compute_workgroups_per_dimension as usize;
        if batch.div_ceil(WORKGROUP_SIZE as usize) > max_wg {
            return Err(Error::TooLarge(format!(
                "a GPU session of {batch} candidates needs more than {max_wg} workgroups of {WORKGROUP_SIZE}"
            )));
        }
        // a session runs its protocol in one dispatch: it must fit the loop
        // budget that long runs are otherwise split by
        let seg = crate::backend::gpu::steps_per_segment(plan);
        if seg < plan.steps {
            return Err(Error::TooLarge(format!(
                "a GPU session runs its {} steps in one dispatch, but this protocol allows {seg} \
                 per dispatch (the loop limit of software adapters): use fewer steps or cpu-f64",
                plan.steps
            )));
        }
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
        let storage = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16).next_multiple_of(16),
                usage: wgpu::BufferUsages::STORAGE | usage,
                mapped_at_creation: false,
            })
        };
        let cd = wgpu::BufferUsages::COPY_DST;
        let cs = wgpu::BufferUsages::COPY_SRC;
        let q = ctx.queue();
        let params = storage("session params", (np * batch * 4) as u64, cd);
        let init = storage("session init", 16, cd);
        let mut words = Vec::new();
        let (len_base, len_stride) = pack_soa(
            plan.length.len(),
            |i| path_words(&plan.length[i]),
            0,
            1,
            &mut words,
        );
        let (drv_base, drv_stride) = pack_soa(
            plan.drive.len(),
            |i| path_words(&plan.drive[i]),
            0,
            1,
            &mut words,
        );
        let (load_base, load_stride) = pack_soa(
            plan.loads.len(),
            |i| load_words(&plan.loads[i]),
            0,
            1,
            &mut words,
        );
        let paths = storage("session paths", (words.len() * 4) as u64, cd);
        q.write_buffer(&paths, 0, bytemuck::cast_slice(&words));
        let tables: Vec<f32> = plan.tables.data.iter().map(|&v| v as f32).collect();
        let tables_buf = storage("session tables", (tables.len() * 4) as u64, cd);
        if !tables.is_empty() {
            q.write_buffer(&tables_buf, 0, bytemuck::cast_slice(&tables));
        }
        let summary = storage("session summary", (SUMMARY_WORDS * batch * 4) as u64, cd);
        let traj = storage("session traj", traj_bytes, cd);
        let tw_data = tw_words(r, nrec);
        let tw = storage("session target", (tw_data.len() * 4) as u64, cd);
        q.write_buffer(&tw, 0, bytemuck::cast_slice(&tw_data));
        let out = storage("session out", (OUT_WORDS * batch * 4) as u64, cs);
        let staging = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("session readback"),
            size: ((OUT_WORDS * batch * 4) as u64).next_multiple_of(16),
            usage: wgpu::BufferUsages::MAP_READ | cd,
            mapped_at_creation: false,
        });
        let cfg = GpuConfig::for_plan(
            plan,
            batch,
            false,
            np,
            [
                (len_base, len_stride),
                (drv_base, drv_stride),
                (load_base, load_stride),
            ],
        );
        let cfg_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("session config"),
            size: std::mem::size_of::<GpuConfig>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | cd,
            mapped_at_creation: false,
        });
        q.write_buffer(&cfg_buf, 0, bytemuck::bytes_of(&cfg));
        let ocfg = ObjConfig {
            n: batch as u32,
            n_samples: nrec as u32,
            pad0: 0,
            pad1: 0,
        };
        let ocfg_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("session objective config"),
            size: std::mem::size_of::<ObjConfig>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | cd,
            mapped_at_creation: false,
        });
        q.write_buffer(&ocfg_buf, 0, bytemuck::bytes_of(&ocfg));
        // the driver pass, on the context's layout
        let driver_bind = bind(
            d,
            ctx.bind_group_layout(),
            "session driver",
            &[
                &cfg_buf,
                &params,
                &init,
                &paths,
                &tables_buf,
                &summary,
                &traj,
            ],
        );
        // the objective pass
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        let rw = wgpu::BufferBindingType::Storage { read_only: false };
        let uni = wgpu::BufferBindingType::Uniform;
        let obj_layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("session objective layout"),
            entries: &[
                layout_entry(0, uni),
                layout_entry(1, ro),
                layout_entry(2, ro),
                layout_entry(3, ro),
                layout_entry(4, rw),
            ],
        });
        let kind = r.kind;
        let objective = compile(
            &ctx,
            &obj_layout,
            "session objective",
            &objective_source(),
            &[
                ("WG_SIZE", WORKGROUP_SIZE as f64),
                ("OBJ_KIND", kind as f64),
            ],
        )?;
        let objective_bind = bind(
            d,
            &obj_layout,
            "session objective",
            &[&ocfg_buf, &traj, &summary, &tw, &out],
        );
        // the gradient pass's layout and bind group (its pipeline comes on first use)
        let grad_layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("session gradient layout"),
            entries: &[
                layout_entry(0, uni),
                layout_entry(1, ro),
                layout_entry(2, ro),
                layout_entry(3, ro),
                layout_entry(4, ro),
                layout_entry(5, ro),
                layout_entry(6, rw),
            ],
        });
        let grad_bind = bind(
            d,
            &grad_layout,
            "session gradient",
            &[&cfg_buf, &params, &init, &paths, &tables_buf, &tw, &out],
        );
        Ok(GpuEngine {
            ctx: ctx.clone(),
            batch,
            n_samples: nrec,
            kind,
            key,
            driver,
            objective,
            grad: None,
            driver_bind,
            objective_bind,
            grad_layout,
            grad_bind,
            _cfg_buf: cfg_buf,
            params,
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
            .write_buffer(&self.params, 0, bytemuck::cast_slice(&self.upload));
    }

    /// Runs the passes and reads back `words` f32 per candidate.
    fn submit(
        &self,
        passes: &[(&wgpu::ComputePipeline, &wgpu::BindGroup)],
        words: usize,
    ) -> Result<Vec<f32>> {
        let d = self.ctx.device();
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("session evaluate"),
        });
        let groups = (self.batch as u32).div_ceil(WORKGROUP_SIZE);
        for (p, bg) in passes {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("session"),
                timestamp_writes: None,
            });
            pass.set_pipeline(p);
            pass.set_bind_group(0, *bg, &[]);
            pass.dispatch_workgroups(groups, 1, 1);
        }
        let bytes = (words * self.batch * 4) as u64;
        enc.copy_buffer_to_buffer(&self.out, 0, &self.staging, 0, bytes);
        self.ctx.queue().submit(Some(enc.finish()));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(e.to_string()));
        }
        self.ctx.check_lost()?;
        let v = self.ctx.read_buffer(&self.staging, bytes)?;
        let v = v.into_iter().map(f32::from_bits).collect();
        Ok(v)
    }

    pub(super) fn evaluate(&mut self, params: &[f64], np: usize) -> Result<Vec<f64>> {
        self.upload(params, np);
        let v = self.submit(
            &[
                (&self.driver, &self.driver_bind),
                (&self.objective, &self.objective_bind),
            ],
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
        if self.grad.as_ref().map(|g| g.0.as_slice()) != Some(vary) {
            // specialised on the varied parameters and the objective; built once
            let mut consts: Vec<(&str, f64)> = self
                .key
                .constants()
                .into_iter()
                .filter(|(n, _)| *n != "HAS_LOAD")
                .collect();
            consts.push(("OBJ_KIND", self.kind as f64));
            for (q, name) in ["GRAD_0", "GRAD_1", "GRAD_2", "GRAD_3"].iter().enumerate() {
                consts.push((name, vary.get(q).map_or(255.0, |&k| k as f64)));
            }
            let p = compile(
                &self.ctx,
                &self.grad_layout,
                "session gradient martins1998",
                &grad_source(),
                &consts,
            )?;
            self.grad = Some((vary.to_vec(), p));
        }
        self.upload(params, np);
        let g = &self.grad.as_ref().unwrap().1;
        let v = self.submit(&[(g, &self.grad_bind)], OUT_WORDS)?;
        let nv = vary.len();
        let mut values = Vec::with_capacity(self.batch);
        let mut grads = Vec::with_capacity(self.batch * nv);
        for j in 0..self.batch {
            values.push(v[j * OUT_WORDS] as f64);
            for q in 0..nv {
                grads.push(v[j * OUT_WORDS + 1 + q] as f64);
            }
        }
        Ok((values, grads))
    }
}
