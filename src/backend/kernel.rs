//! One small GPU kernel runner, used by every engine that dispatches a
//! compute shader (the driver in [`super::gpu`], the session's passes, the
//! Monte Carlo reduction, the Günther chain, the twin tests).
//!
//! A [`Kernel`] is a compiled pipeline with *its own* bind-group layout,
//! built from a declared list of [`Binding`]s. The same list emits the
//! shader's `@group(0) @binding(k) var …` declarations
//! ([`declarations`]), so a binding's number, access and WGSL type have one
//! home, and buffers are bound by name ([`Kernel::bind`]), never by number.
//! [`Kernel::run_segments`] is the dispatch every time-loop engine shares:
//! at most [`max_groups`] workgroups per dimension, and the time loop split
//! into segments of at most a given number of steps (see
//! [`crate::shader::SEGMENT_LOOP_BUDGET`] for why).
//!
//! [`wgsl_struct!`](crate::wgsl_struct) declares a uniform block once and
//! emits both the Rust `#[repr(C)]` struct and its WGSL twin; the
//! [`WgslType`] of each field gives its WGSL spelling.

use super::context::GpuContext;
use crate::error::{Error, Result};

/// How a shader accesses a binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`.
    Read,
    /// `var<storage, read_write>`.
    ReadWrite,
}

/// One binding of a kernel: its name in WGSL (and in [`Kernel::bind`]),
/// access and WGSL type. Its number is its position in the list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// The WGSL variable name.
    pub name: &'static str,
    /// Uniform, read-only or read-write storage.
    pub access: Access,
    /// The WGSL type (`Config`, `array<f32>`, …).
    pub ty: &'static str,
}

impl Binding {
    /// A uniform block.
    pub const fn uniform(name: &'static str, ty: &'static str) -> Self {
        Binding {
            name,
            access: Access::Uniform,
            ty,
        }
    }
    /// A read-only storage buffer.
    pub const fn read(name: &'static str, ty: &'static str) -> Self {
        Binding {
            name,
            access: Access::Read,
            ty,
        }
    }
    /// A read-write storage buffer.
    pub const fn read_write(name: &'static str, ty: &'static str) -> Self {
        Binding {
            name,
            access: Access::ReadWrite,
            ty,
        }
    }
    fn wgpu_type(&self) -> wgpu::BufferBindingType {
        match self.access {
            Access::Uniform => wgpu::BufferBindingType::Uniform,
            Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
            Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
        }
    }
}

/// The WGSL declarations of a binding list, binding `k` at position `k`.
pub fn declarations(bindings: &[Binding]) -> String {
    let mut s = String::new();
    for (k, b) in bindings.iter().enumerate() {
        let space = match b.access {
            Access::Uniform => "uniform",
            Access::Read => "storage, read",
            Access::ReadWrite => "storage, read_write",
        };
        s.push_str(&format!(
            "@group(0) @binding({k}) var<{space}> {}: {};\n",
            b.name, b.ty
        ));
    }
    s
}

/// A binding list, one `access name: "wgsl type"` per binding (`uniform`,
/// `read` or `read_write`), binding `k` at position `k`:
/// `bindings![uniform cfg: "Config", read params: "array<f32>"]`.
#[macro_export]
#[doc(hidden)]
macro_rules! bindings {
    (@access uniform) => { $crate::backend::kernel::Access::Uniform };
    (@access read) => { $crate::backend::kernel::Access::Read };
    (@access read_write) => { $crate::backend::kernel::Access::ReadWrite };
    ($($access:ident $name:ident : $ty:literal),* $(,)?) => {
        &[$($crate::backend::kernel::Binding {
            name: stringify!($name),
            access: $crate::bindings!(@access $access),
            ty: $ty,
        }),*]
    };
}

/// WGSL `override` declarations, `u32` with the given default values.
pub fn override_declarations(constants: &[(&str, f64)]) -> String {
    constants
        .iter()
        .map(|(n, v)| format!("override {n}: u32 = {}u;\n", *v as u32))
        .collect()
}

/// The WGSL spelling of a field type of a [`wgsl_struct!`](crate::wgsl_struct).
pub trait WgslType {
    /// The WGSL type.
    fn wgsl() -> String;
}
impl WgslType for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}
impl WgslType for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}
impl<const N: usize> WgslType for [[u32; 4]; N] {
    fn wgsl() -> String {
        format!("array<vec4<u32>, {N}>")
    }
}

/// Declares a uniform block once: the `#[repr(C)]`, `Pod` Rust struct and
/// its WGSL twin (`wgsl()`, emitted into the shader's prelude, with the
/// fields' doc comments as WGSL comments), plus `wgsl_offsets()`, the Rust
/// byte offset of every field in order (a naga test compares them with the
/// WGSL layout). Fields are `u32`, `f32` or `[[u32; 4]; N]` (see
/// [`WgslType`]); the struct must have the same layout under WGSL's uniform
/// rules, which the test checks.
#[macro_export]
#[doc(hidden)]
macro_rules! wgsl_struct {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident as $wgsl:literal {
            $( $(#[doc = $doc:literal])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }
        impl $name {
            /// The WGSL twin of this struct (generated: do not copy it into a shader).
            pub fn wgsl() -> String {
                let mut s = format!("struct {} {{\n", $wgsl);
                $(
                    $( s.push_str(&format!("    // {}\n", $doc.trim())); )*
                    s.push_str(&format!(
                        "    {}: {},\n",
                        stringify!($field),
                        <$ty as $crate::backend::kernel::WgslType>::wgsl()
                    ));
                )*
                s.push_str("}\n");
                s
            }
            /// (field, Rust byte offset) in declaration order.
            #[allow(dead_code)]
            pub fn wgsl_offsets() -> Vec<(&'static str, usize)> {
                vec![$( (stringify!($field), std::mem::offset_of!($name, $field)) ),*]
            }
        }
    };
}

/// Declares the words of a per-invocation record (a summary) once: a module
/// of `usize` offsets (each word after the previous one's width), `COUNT`
/// the total, and `wgsl(prefix)`, the same offsets as WGSL `u32` constants
/// named `{prefix}{NAME}`. Word `w` of invocation `i` of `n` is at `w * n + i`.
#[macro_export]
#[doc(hidden)]
macro_rules! word_layout {
    (
        $(#[$meta:meta])*
        $vis:vis mod $name:ident {
            $( $(#[doc = $doc:literal])* $word:ident : $width:literal, )*
        }
    ) => {
        $(#[$meta])*
        #[allow(missing_docs)]
        $vis mod $name {
            $crate::word_layout!(@offsets 0usize; $( $(#[doc = $doc])* $word : $width, )*);
            /// Words in all.
            pub const COUNT: usize = 0 $( + $width )*;
            /// (name, offset, width) of every word, in order.
            pub const WORDS: &[(&str, usize, usize)] = &[$( (stringify!($word), $word, $width) ),*];
            /// The offsets as WGSL constants, `const {prefix}{NAME}: u32`.
            pub fn wgsl(prefix: &str) -> String {
                let mut s = String::new();
                for (n, o, _) in WORDS {
                    s.push_str(&format!("const {prefix}{n}: u32 = {o}u;\n"));
                }
                s.push_str(&format!("const {prefix}WORDS: u32 = {COUNT}u;\n"));
                s
            }
        }
    };
    (@offsets $at:expr; ) => {};
    (@offsets $at:expr; $(#[doc = $doc:literal])* $word:ident : $width:literal, $($rest:tt)*) => {
        $(#[doc = $doc])*
        pub const $word: usize = $at;
        $crate::word_layout!(@offsets $at + $width; $($rest)*);
    };
}

/// Largest workgroup count of one dispatch dimension on this device
/// (65 535 on most, llvmpipe included).
pub fn max_groups(ctx: &GpuContext) -> u32 {
    ctx.device().limits().max_compute_workgroups_per_dimension
}

/// Time segments `(k0, k1)` of at most `per` steps covering `0..steps`;
/// one empty segment `(0, 0)` when `steps` is 0 (the kernel still writes
/// its initial record).
pub fn segments(steps: u32, per: u32) -> impl Iterator<Item = (u32, u32)> {
    let per = per.max(1);
    let n = steps.div_ceil(per).max(1);
    (0..n).map(move |s| {
        let k0 = s * per;
        (k0, k0.saturating_add(per).min(steps))
    })
}

/// A compiled compute pipeline with its own bind-group layout.
#[derive(Debug, Clone)]
pub struct Kernel {
    label: String,
    bindings: Vec<Binding>,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    workgroup_size: u32,
}

impl Kernel {
    /// Compiles entry point `entry` of the complete WGSL module `src`
    /// against the layout of `bindings`, with values for its override
    /// constants; `workgroup_size` is the x size its entry point declares
    /// (used by [`Kernel::groups`]). A shader the device rejects is an
    /// [`Error::GpuValidation`] naming `label`, never a panic.
    pub fn compile(
        ctx: &GpuContext,
        label: &str,
        bindings: &[Binding],
        src: &str,
        entry: &str,
        constants: &[(&str, f64)],
        workgroup_size: u32,
    ) -> Result<Self> {
        ctx.check_lost()?;
        let d = ctx.device();
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let entries: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(k, b)| wgpu::BindGroupLayoutEntry {
                binding: k as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: b.wgpu_type(),
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        let pipeline_layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(format!("{label}: {e}")));
        }
        Ok(Kernel {
            label: label.to_string(),
            bindings: bindings.to_vec(),
            layout,
            pipeline,
            workgroup_size,
        })
    }

    /// The kernel's label.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// A bind group holding `buffers`, each named by its binding's name;
    /// every binding must be given exactly once.
    pub fn bind(
        &self,
        ctx: &GpuContext,
        buffers: &[(&str, &wgpu::Buffer)],
    ) -> Result<wgpu::BindGroup> {
        let mut entries = Vec::with_capacity(self.bindings.len());
        for (k, b) in self.bindings.iter().enumerate() {
            let mut given = buffers.iter().filter(|(n, _)| *n == b.name);
            let (Some((_, buf)), None) = (given.next(), given.next()) else {
                return Err(Error::Device(format!(
                    "{}: binding `{}` must be given exactly once",
                    self.label, b.name
                )));
            };
            entries.push(wgpu::BindGroupEntry {
                binding: k as u32,
                resource: buf.as_entire_binding(),
            });
        }
        if let Some((n, _)) = buffers
            .iter()
            .find(|(n, _)| !self.bindings.iter().any(|b| b.name == *n))
        {
            return Err(Error::Device(format!(
                "{}: no binding named `{n}`",
                self.label
            )));
        }
        Ok(ctx.device().create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&self.label),
            layout: &self.layout,
            entries: &entries,
        }))
    }

    /// Workgroups covering `n` invocations along x; an error beyond the
    /// device's [`max_groups`].
    pub fn groups(&self, ctx: &GpuContext, n: usize) -> Result<u32> {
        let g = n.div_ceil(self.workgroup_size as usize);
        let max = max_groups(ctx) as usize;
        if g > max {
            return Err(Error::TooLarge(format!(
                "{}: {n} invocations need {g} workgroups of {}, more than this device's {max} per dispatch",
                self.label, self.workgroup_size
            )));
        }
        Ok(g as u32)
    }

    /// Records one dispatch of `groups` workgroups into `enc`.
    pub fn dispatch(
        &self,
        enc: &mut wgpu::CommandEncoder,
        bind: &wgpu::BindGroup,
        groups: [u32; 3],
    ) {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&self.label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
    }

    /// Runs `n` invocations over the time [`segments`] of at most `per`
    /// of `steps` steps, one submission per segment: before each,
    /// `before(k0, k1)` writes what changes (the uniform block's step
    /// range); `finish` appends commands (readback copies) to the last
    /// segment's encoder. In a validation error scope: a rejected dispatch
    /// is an [`Error::GpuValidation`].
    pub fn run_segments(
        &self,
        ctx: &GpuContext,
        bind: &wgpu::BindGroup,
        n: usize,
        (steps, per): (u32, u32),
        mut before: impl FnMut(u32, u32),
        finish: impl FnOnce(&mut wgpu::CommandEncoder),
    ) -> Result<()> {
        let groups = self.groups(ctx, n)?;
        let d = ctx.device();
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut finish = Some(finish);
        let mut segs = segments(steps, per).peekable();
        while let Some((k0, k1)) = segs.next() {
            before(k0, k1);
            let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some(&self.label),
            });
            self.dispatch(&mut enc, bind, [groups, 1, 1]);
            if segs.peek().is_none() {
                if let Some(f) = finish.take() {
                    f(&mut enc);
                }
            }
            ctx.queue().submit(Some(enc.finish()));
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(format!("{}: {e}", self.label)));
        }
        ctx.check_lost()
    }

    /// Runs passes one after the other in one submission (each with its
    /// bind group and workgroup counts), then `finish` (readback copies).
    pub fn run_passes(
        ctx: &GpuContext,
        passes: &[(&Kernel, &wgpu::BindGroup, [u32; 3])],
        finish: impl FnOnce(&mut wgpu::CommandEncoder),
    ) -> Result<()> {
        let d = ctx.device();
        let scope = d.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: passes.first().map(|p| p.0.label.as_str()),
        });
        for (k, bind, groups) in passes {
            k.dispatch(&mut enc, bind, *groups);
        }
        finish(&mut enc);
        ctx.queue().submit(Some(enc.finish()));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::GpuValidation(e.to_string()));
        }
        ctx.check_lost()
    }
}

/// Whether a kept set of buffers of capacities `cap` (bytes, one per
/// buffer) serves a run that needs `need`: no buffer too small.
pub(crate) fn fits<const K: usize>(cap: &[u64; K], need: &[u64; K]) -> bool {
    cap.iter().zip(need).all(|(c, n)| c >= n)
}

/// The capacities of the set that replaces `old` (if any) for a run that
/// needs `need`: each the larger of the two, so that runs of alternating
/// shapes settle on one set instead of replacing it in turn.
pub(crate) fn grown<const K: usize>(old: Option<&[u64; K]>, need: [u64; K]) -> [u64; K] {
    match old {
        Some(old) => std::array::from_fn(|k| need[k].max(old[k])),
        None => need,
    }
}

/// A buffer of `size` bytes (at least 16, a multiple of 16) with `usage`.
pub fn buffer(ctx: &GpuContext, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16).next_multiple_of(16),
        usage,
        mapped_at_creation: false,
    })
}
