//! Twins checked function by function (issue 14, item 3).
//!
//! Every function that a model's Rust file and its WGSL file share by name
//! (and those of the gunther2012-chain engine, `src/chain/mod.rs` and
//! `shaders/gunther2012_chain.wgsl`, run in the chain's own module) is
//! listed here once, with the Rust `f32` function as a closure over flat
//! argument words and a grid for each argument (breakpoints of the piecewise
//! curves and ±1 ulp around them, clamp edges, extremes, values from the
//! defaults' neighbourhood). naga reads each function's WGSL signature; the
//! test generates a one-line call per function into a kernel appended to the
//! model's module (`hillbatch::shader::module_source`), runs every function
//! of a unit in one dispatch on the adapter (llvmpipe here), and compares each
//! result word with the Rust one within the function's stated tolerance.
//!
//! The list is checked against the source: the set of functions defined in
//! both the Rust file(s) and the WGSL file of a unit must equal the covered
//! functions plus those listed as "whole-run parity only" (with the reason),
//! so a new shared function without a grid fails here with its name.
//!
//! Style after MuJoCo Warp's `util_misc_test.py` (one small kernel per
//! function against a reference).

use crate::common::{shared_gpu_context, with_gpu};
use hillbatch::backend::kernel::Kernel;
use hillbatch::shader::{module_source, DRIVER_BINDINGS};
use hillbatch::ModelId;
use naga::{ArraySize, Handle, Module, Scalar, ScalarKind, Type, TypeInner, VectorSize};
use std::collections::BTreeSet;
use std::fmt::Write as _;

// ---------------------------------------------------------------------------
// the table's vocabulary

/// A Rust twin at `f32`: flat argument words in, flat result words out, in the
/// order naga flattens the WGSL signature (struct members in declaration
/// order, vector components x..w, array elements; `u32` and `bool` as 0/1
/// numbers).
type RustFn = Box<dyn Fn(&[f32]) -> Vec<f32>>;

/// Tolerance of one function's f32 result words: a word passes if it is
/// within `ulp` units in the last place of the Rust value, or within `ulp`
/// units in the last place of `scale` (the magnitude of the terms that a
/// near-zero result cancelled from: 1 for normalised curves, F_max for
/// forces; 0 for none); `u32` and `bool` words must be equal.
#[derive(Clone, Copy)]
struct Tol {
    ulp: u32,
    scale: f32,
    why: &'static str,
}

impl Tol {
    /// The distance of `g` from `r` this tolerance counts: ulp of `r`, or
    /// ulp of `scale` where that is fewer.
    fn measure(&self, r: f32, g: f32) -> u32 {
        let d = ulps(r, g);
        if self.scale > 0.0 && d > 0 && (r - g).is_finite() {
            let s = ((r - g).abs() / (f32::EPSILON * self.scale)).ceil();
            d.min(s.min(u32::MAX as f32 - 1.0) as u32)
        } else {
            d
        }
    }
}

/// Same operations, correctly rounded on both sides (+, −, ×, ÷, sqrt,
/// min/max/clamp/select): bit-for-bit.
const EXACT: Tol = Tol {
    ulp: 0,
    scale: 0.0,
    why: "IEEE ops only (+ - * / sqrt min max select): bit-exact",
};

/// One function of a unit.
struct Twin {
    name: &'static str,
    rust: RustFn,
    /// Per argument, its values (each the argument's flat words).
    args: Vec<Vec<Vec<f32>>>,
    /// Whole points (flat words of every argument) besides the grid's, for
    /// arguments that only make sense together (the knots of one curve).
    extra: Vec<Vec<f32>>,
    tol: Tol,
    /// Result words (by label, e.g. `.alpha`) with their own tolerance.
    words: Vec<(&'static str, Tol)>,
}

impl Twin {
    fn with(mut self, pts: Vec<Vec<f32>>) -> Twin {
        self.extra.extend(pts);
        self
    }
    fn word(mut self, label: &'static str, tol: Tol) -> Twin {
        self.words.push((label, tol));
        self
    }
}

/// What the kernel's bindings hold besides the inputs: pipeline override
/// constants (e.g. `SLOT_MODE_k`), the uniform block's load-curve slots and
/// the sampled tables.
#[derive(Default, Clone)]
pub(crate) struct Setup {
    label: &'static str,
    constants: Vec<(&'static str, f64)>,
    slots: [[u32; 4]; 4],
    tables: Vec<f32>,
}

/// Functions run in one dispatch under one setup.
struct Batch {
    setup: Setup,
    twins: Vec<Twin>,
}

/// A WGSL file and its Rust twin(s).
struct Unit {
    name: &'static str,
    /// The assembled module that holds the WGSL file.
    module: Engine,
    rust: &'static [&'static str],
    wgsl: &'static str,
    batches: Vec<Batch>,
    /// Shared functions not called one by one here, with the reason.
    parity_only: Vec<(&'static str, &'static str)>,
}

/// Whose module a unit's WGSL file is assembled into, and bound as.
#[derive(Clone, Copy, Debug)]
enum Engine {
    /// A model's module (`hillbatch::shader::module_source`, the driver's
    /// bindings).
    Model(ModelId),
    /// The gunther2012-chain engine's own module and bindings (not a
    /// `ModelId`).
    Chain,
}

impl Engine {
    fn source(self) -> String {
        match self {
            Engine::Model(m) => module_source(m),
            Engine::Chain => hillbatch::chain::gpu::module_source(),
        }
    }
    fn bindings(self) -> &'static [hillbatch::backend::kernel::Binding] {
        match self {
            Engine::Model(_) => DRIVER_BINDINGS,
            Engine::Chain => hillbatch::chain::gpu::CHAIN_BINDINGS,
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Engine::Model(m) => write!(f, "{m}"),
            Engine::Chain => f.write_str("gunther2012-chain"),
        }
    }
}

/// A cursor over a point's flat argument words.
struct A<'a> {
    w: &'a [f32],
    k: usize,
}

impl A<'_> {
    fn f(&mut self) -> f32 {
        self.k += 1;
        self.w[self.k - 1]
    }
    fn u(&mut self) -> u32 {
        self.f() as u32
    }
    fn b(&mut self) -> bool {
        self.f() != 0.0
    }
    fn take(&mut self, n: usize) -> &[f32] {
        self.k += n;
        &self.w[self.k - n..self.k]
    }
    fn arr<const N: usize>(&mut self) -> [f32; N] {
        let mut r = [0.0; N];
        for v in r.iter_mut() {
            *v = self.f();
        }
        r
    }
}

/// A closure over the cursor `a`.
macro_rules! rf {
    (|$a:ident| $body:expr) => {
        Box::new(move |w: &[f32]| {
            let mut cur = A { w, k: 0 };
            let $a = &mut cur;
            $body
        }) as RustFn
    };
}

fn twin(name: &'static str, rust: RustFn, args: Vec<Vec<Vec<f32>>>, tol: Tol) -> Twin {
    Twin {
        name,
        rust,
        args,
        extra: vec![],
        tol,
        words: vec![],
    }
}

fn b2f(b: bool) -> f32 {
    if b {
        1.0
    } else {
        0.0
    }
}

// ---------------------------------------------------------------------------
// grids

/// Scalar values, as given.
pub(crate) fn vals(xs: &[f32]) -> Vec<Vec<f32>> {
    xs.iter().map(|&x| vec![x]).collect()
}

/// `first` as given (its first value is the nominal one), then each
/// breakpoint with its neighbours one ulp below and above.
pub(crate) fn bp(first: &[f32], breaks: &[f32]) -> Vec<Vec<f32>> {
    let mut v: Vec<f32> = first.to_vec();
    // llvmpipe flushes subnormals (WGSL allows it): the neighbours of 0
    // are the smallest normal numbers
    let normal = |x: f32| {
        if x != 0.0 && x.abs() < f32::MIN_POSITIVE {
            f32::MIN_POSITIVE.copysign(x)
        } else {
            x
        }
    };
    for &b in breaks {
        v.extend([normal(b.next_down()), b, normal(b.next_up())]);
    }
    vals(&v)
}

/// Extremes every scalar grid may add: zeros, tiny, large and negative.
const EXT: &[f32] = &[
    0.0, -0.0, 1e-30, -1e-30, 1e-6, -1e-6, 1e6, -1e6, 1e30, -1e30,
];

/// `nominal`, a spread around it and the extremes.
fn around(nominal: f32) -> Vec<Vec<f32>> {
    let mut v = vec![
        nominal,
        0.5 * nominal,
        0.9 * nominal,
        1.1 * nominal,
        2.0 * nominal,
    ];
    v.extend_from_slice(EXT);
    vals(&v)
}

/// Vector values: every combination of the components' values (each
/// component's first value its nominal one).
pub(crate) fn prod(components: &[Vec<f32>]) -> Vec<Vec<f32>> {
    components.iter().fold(vec![vec![]], |acc, c| {
        acc.iter()
            .flat_map(|v| {
                c.iter().map(move |&x| {
                    let mut w = v.clone();
                    w.push(x);
                    w
                })
            })
            .collect()
    })
}

/// A range `lo..=hi` in `n` steps (both ends included).
pub(crate) fn lin(lo: f32, hi: f32, n: usize) -> Vec<f32> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f32 / (n - 1) as f32)
        .collect()
}

/// Parameter vectors of `m`: the defaults, each preset, and a spread
/// population (valid by the model's checks).
pub(crate) fn param_sets(m: ModelId) -> Vec<Vec<f32>> {
    let info = m.info();
    let mut sets = vec![info.params.iter().map(|p| p.default as f32).collect()];
    let mut pops = vec![];
    for pr in info.presets {
        if let Ok(p) = hillbatch::Population::builder(m, 1).preset(pr.name).build() {
            pops.push(p);
        }
    }
    for (k, frac) in [0.1, 0.3].iter().enumerate() {
        if let Ok(p) = hillbatch::Population::builder(m, 6)
            .spread(*frac, 40 + k as u64)
            .build()
        {
            pops.push(p);
        }
    }
    for p in pops {
        for i in 0..p.len() {
            sets.push(p.muscle_params(i).iter().map(|&v| v as f32).collect());
        }
    }
    sets
}

/// Named default of `m` (as f32).
fn def(m: ModelId, name: &str) -> f32 {
    m.info()
        .params
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{m}: no parameter {name}"))
        .default as f32
}

/// The points of a function's grid: the whole product when it is small,
/// else every argument swept with the others at their nominal (first) value
/// plus a deterministic sample of the product.
pub(crate) fn points(args: &[Vec<Vec<f32>>]) -> Vec<Vec<f32>> {
    const MAX: usize = 4096;
    let flat = |idx: &[usize]| -> Vec<f32> {
        idx.iter()
            .zip(args)
            .flat_map(|(&i, a)| a[i].iter().copied())
            .collect()
    };
    let total = args
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.len()));
    let mut out = vec![];
    match total {
        Some(t) if t <= MAX => {
            let mut idx = vec![0usize; args.len()];
            for _ in 0..t {
                out.push(flat(&idx));
                for (d, a) in idx.iter_mut().zip(args).rev() {
                    *d += 1;
                    if *d < a.len() {
                        break;
                    }
                    *d = 0;
                }
            }
        }
        _ => {
            for (d, a) in args.iter().enumerate() {
                for i in 0..a.len() {
                    let mut idx = vec![0usize; args.len()];
                    idx[d] = i;
                    out.push(flat(&idx));
                }
            }
            // splitmix64
            let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
            let mut next = || {
                s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                z ^ (z >> 31)
            };
            while out.len() < MAX {
                let idx: Vec<usize> = args
                    .iter()
                    .map(|a| (next() % a.len() as u64) as usize)
                    .collect();
                out.push(flat(&idx));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------
// naga: signatures, flattening, the generated kernel

#[derive(Clone, Copy, PartialEq, Debug)]
pub(crate) enum Word {
    F32,
    U32,
    Bool,
}

fn scalar_name(s: &Scalar) -> &'static str {
    match (s.kind, s.width) {
        (ScalarKind::Float, 4) => "f32",
        (ScalarKind::Uint, 4) => "u32",
        (ScalarKind::Sint, 4) => "i32",
        (ScalarKind::Bool, _) => "bool",
        other => panic!("unsupported scalar {other:?}"),
    }
}

fn vec_len(v: VectorSize) -> usize {
    match v {
        VectorSize::Bi => 2,
        VectorSize::Tri => 3,
        VectorSize::Quad => 4,
    }
}

fn comp(k: usize) -> &'static str {
    ["x", "y", "z", "w"][k]
}

fn array_len(size: &ArraySize) -> usize {
    match size {
        ArraySize::Constant(n) => n.get() as usize,
        other => panic!("unsupported array size {other:?}"),
    }
}

fn ty_name(m: &Module, h: Handle<Type>) -> String {
    let t = &m.types[h];
    match &t.inner {
        TypeInner::Scalar(s) => scalar_name(s).into(),
        TypeInner::Vector { size, scalar } => {
            format!("vec{}<{}>", vec_len(*size), scalar_name(scalar))
        }
        TypeInner::Array { base, size, .. } => {
            format!("array<{}, {}>", ty_name(m, *base), array_len(size))
        }
        TypeInner::Struct { .. } => t.name.clone().expect("named struct"),
        other => panic!("unsupported type {other:?}"),
    }
}

fn scalar_word(s: &Scalar) -> Word {
    match s.kind {
        ScalarKind::Float => Word::F32,
        ScalarKind::Bool => Word::Bool,
        _ => Word::U32,
    }
}

/// A WGSL expression of type `h` built from consecutive input words
/// `params[b + k]` (`k` advancing).
pub(crate) fn build_arg(m: &Module, h: Handle<Type>, k: &mut usize) -> String {
    let mut word = |s: &Scalar| {
        let e = format!("params[b + {}u]", *k);
        *k += 1;
        match scalar_word(s) {
            Word::F32 => e,
            Word::Bool => format!("({e} != 0.0)"),
            Word::U32 => format!("{}({e})", scalar_name(s)),
        }
    };
    match &m.types[h].inner {
        TypeInner::Scalar(s) => word(s),
        TypeInner::Vector { size, scalar } => {
            let parts: Vec<String> = (0..vec_len(*size)).map(|_| word(scalar)).collect();
            format!("{}({})", ty_name(m, h), parts.join(", "))
        }
        TypeInner::Array { base, size, .. } => {
            let parts: Vec<String> = (0..array_len(size))
                .map(|_| build_arg(m, *base, k))
                .collect();
            format!("{}({})", ty_name(m, h), parts.join(", "))
        }
        TypeInner::Struct { members, .. } => {
            let parts: Vec<String> = members.iter().map(|mb| build_arg(m, mb.ty, k)).collect();
            format!("{}({})", ty_name(m, h), parts.join(", "))
        }
        other => panic!("unsupported argument type {other:?}"),
    }
}

/// The words of a value `e` of type `h`: (f32 expression, label, kind).
pub(crate) fn flatten(
    m: &Module,
    h: Handle<Type>,
    e: &str,
    label: &str,
    out: &mut Vec<(String, String, Word)>,
) {
    match &m.types[h].inner {
        TypeInner::Scalar(s) => {
            let w = scalar_word(s);
            let x = match w {
                Word::F32 => e.to_string(),
                Word::Bool => format!("select(0.0, 1.0, {e})"),
                Word::U32 => format!("f32({e})"),
            };
            out.push((x, label.to_string(), w));
        }
        TypeInner::Vector { size, scalar } => {
            for c in 0..vec_len(*size) {
                let ce = format!("{e}.{}", comp(c));
                let w = scalar_word(scalar);
                let x = match w {
                    Word::F32 => ce,
                    Word::Bool => format!("select(0.0, 1.0, {ce})"),
                    Word::U32 => format!("f32({ce})"),
                };
                out.push((x, format!("{label}.{}", comp(c)), w));
            }
        }
        TypeInner::Array { base, size, .. } => {
            for j in 0..array_len(size) {
                flatten(
                    m,
                    *base,
                    &format!("{e}[{j}]"),
                    &format!("{label}[{j}]"),
                    out,
                );
            }
        }
        TypeInner::Struct { members, .. } => {
            for mb in members {
                let n = mb.name.as_deref().unwrap();
                flatten(m, mb.ty, &format!("{e}.{n}"), &format!("{label}.{n}"), out);
            }
        }
        other => panic!("unsupported result type {other:?}"),
    }
}

pub(crate) fn width(m: &Module, h: Handle<Type>) -> usize {
    match &m.types[h].inner {
        TypeInner::Scalar(_) => 1,
        TypeInner::Vector { size, .. } => vec_len(*size),
        TypeInner::Array { base, size, .. } => array_len(size) * width(m, *base),
        TypeInner::Struct { members, .. } => members.iter().map(|mb| width(m, mb.ty)).sum(),
        other => panic!("unsupported type {other:?}"),
    }
}

pub(crate) fn parse(src: &str, what: &str) -> Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{what}: WGSL parse error:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{what}: WGSL validation error:\n{}", e.emit_to_string(src)));
    module
}

/// Functions defined by `fn name` (any visibility) in Rust source.
fn rust_fn_names(src: &str) -> BTreeSet<String> {
    src.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l
                .strip_prefix("pub(crate) ")
                .or_else(|| l.strip_prefix("pub "))
                .unwrap_or(l);
            let rest = l.strip_prefix("fn ")?;
            Some(
                rest.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect(),
            )
        })
        .collect()
}

/// The module source of a unit with the driver's entry point renamed, so
/// the generated kernel can be `main`, and the byte range of the unit's file.
fn unit_module(u: &Unit) -> (String, std::ops::Range<usize>) {
    let src = u.module.source();
    assert_eq!(
        src.matches("fn main(").count(),
        1,
        "{}: one `fn main(` in the module",
        u.name
    );
    let at = src.find(u.wgsl).unwrap_or_else(|| {
        panic!(
            "{}: its WGSL file is not in the module of {}",
            u.name, u.module
        )
    });
    // the entry point may be in the unit's own file (the chain's): the
    // range grows by the renaming
    let main_at = src.find("fn main(").expect("fn main(");
    let grown = if (at..at + u.wgsl.len()).contains(&main_at) {
        "driver_".len()
    } else {
        0
    };
    let src = src.replacen("fn main(", "fn driver_main(", 1);
    (src, at..at + u.wgsl.len() + grown)
}

/// WGSL functions defined inside `range` of the module source (naga spans).
fn wgsl_fn_names(m: &Module, range: &std::ops::Range<usize>) -> BTreeSet<String> {
    m.functions
        .iter()
        .filter(|(h, _)| {
            let r = m
                .functions
                .get_span(*h)
                .to_range()
                .expect("naga keeps spans");
            range.contains(&r.start)
        })
        .filter_map(|(_, f)| f.name.clone())
        .collect()
}

pub(crate) fn find_fn<'m>(m: &'m Module, name: &str) -> &'m naga::Function {
    m.functions
        .iter()
        .find(|(_, f)| f.name.as_deref() == Some(name))
        .map(|(_, f)| f)
        .unwrap_or_else(|| panic!("no WGSL function {name}"))
}

// ---------------------------------------------------------------------------
// the GPU side

/// One dispatch: `input` in binding 1 (`params`), results from binding 6
/// (`traj`); the uniform block holds the setup's slots, binding 4 its tables.
pub(crate) fn dispatch(
    module_src: &str,
    label: &str,
    setup: &Setup,
    input: &[f32],
    n_out: usize,
    n_inv: u32,
    bindings: &[hillbatch::backend::kernel::Binding],
) -> Vec<f32> {
    use wgpu::util::DeviceExt;
    let ctx = shared_gpu_context();
    let dev = ctx.device();
    let module = parse(module_src, label);
    // the uniform block's size and the offset of its `slots` from naga
    // (the chain's uniform block has no slots)
    let (cfg_size, slots_off) = module
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), TypeInner::Struct { members, span }) if n == "Config" => Some((
                *span as usize,
                members
                    .iter()
                    .find(|mb| mb.name.as_deref() == Some("slots"))
                    .map(|mb| mb.offset as usize),
            )),
            _ => None,
        })
        .expect("struct Config");
    let mut cfg = vec![0u8; cfg_size];
    if let Some(off) = slots_off {
        cfg[off..off + 64].copy_from_slice(bytemuck::cast_slice(&setup.slots));
    }
    let storage = |what: &str, data: &[u8], rw: bool| {
        let mut d = data.to_vec();
        d.resize(d.len().max(16), 0);
        dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(what),
            contents: &d,
            usage: if rw {
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC
            } else {
                wgpu::BufferUsages::STORAGE
            },
        })
    };
    let ubuf = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("twins cfg"),
        contents: &cfg,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let inb = storage("twins in", bytemuck::cast_slice(input), false);
    let dummy = storage("twins dummy", &[], false);
    let tables = storage("twins tables", bytemuck::cast_slice(&setup.tables), false);
    let dummy_rw = storage("twins dummy rw", &[], true);
    let out_bytes = (n_out.max(4) * 4) as u64;
    let outb = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("twins out"),
        size: out_bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readb = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("twins read"),
        size: out_bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    // the driver's kernel runner: its declared bindings, bound by name
    let kernel = Kernel::compile(
        &ctx,
        label,
        bindings,
        module_src,
        "main",
        &setup.constants,
        64,
    )
    .unwrap_or_else(|e| panic!("{label}: pipeline error: {e}"));
    let all: [(&str, &wgpu::Buffer); 8] = [
        ("cfg", &ubuf),
        ("params", &inb),
        ("init", &dummy),
        ("paths", &dummy),
        ("tables", &tables),
        ("chan", &dummy),
        ("summary", &dummy_rw),
        ("traj", &outb),
    ];
    let bound: Vec<(&str, &wgpu::Buffer)> = all
        .into_iter()
        .filter(|(n, _)| bindings.iter().any(|b| b.name == *n))
        .collect();
    let bg = kernel.bind(&ctx, &bound).expect("twins bind group");
    Kernel::run_passes(&ctx, &[(&kernel, &bg, [n_inv.div_ceil(64), 1, 1])], |enc| {
        enc.copy_buffer_to_buffer(&outb, 0, &readb, 0, out_bytes)
    })
    .unwrap_or_else(|e| panic!("{label}: dispatch error: {e}"));
    let slice = readb.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    dev.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: Some(std::time::Duration::from_secs(600)),
    })
    .expect("GPU wait");
    rx.recv().unwrap().expect("readback");
    let v =
        bytemuck::cast_slice::<u8, f32>(&slice.get_mapped_range().expect("mapped range")).to_vec();
    readb.unmap();
    v[..n_out].to_vec()
}

// ---------------------------------------------------------------------------
// comparison

/// Distance in units in the last place between two f32 (0 for equal values,
/// both NaN, or both subnormal-or-zero of the same sign class: llvmpipe
/// flushes subnormals); `u32::MAX` where one is NaN or infinite and the other
/// is not the same.
pub(crate) fn ulps(a: f32, b: f32) -> u32 {
    if a == b || (a.is_nan() && b.is_nan()) {
        return 0;
    }
    if !a.is_finite() || !b.is_finite() {
        return u32::MAX;
    }
    let tiny = f32::MIN_POSITIVE;
    if a.abs() < tiny && b.abs() < tiny {
        return 0;
    }
    let key = |x: f32| {
        let i = x.to_bits() as i32;
        if i < 0 {
            i64::from(i32::MIN) - i64::from(i)
        } else {
            i64::from(i)
        }
    };
    (key(a) - key(b)).unsigned_abs().min(u32::MAX as u64 - 1) as u32
}

/// What one function's comparison found.
struct Found {
    unit: &'static str,
    name: &'static str,
    setup: &'static str,
    points: usize,
    /// Worst distance as the tolerance counts it, relative to that word's
    /// allowance (`measured / allowed`, the largest), and where.
    worst: u32,
    worst_at: String,
    tol: Tol,
    words: Vec<(&'static str, Tol)>,
    /// Worst distance of each result word (label, ulp), for `TWINS_WORST=1`.
    per_word: Vec<(String, u32)>,
    failures: Vec<String>,
}

/// The unit's table against its sources: the functions defined in both its
/// Rust file(s) and its WGSL file (naga) must be exactly those it lists
/// (called one by one, or whole-run parity only). Returns the shared set.
fn table_check(
    u: &Unit,
    module: &Module,
    range: &std::ops::Range<usize>,
) -> Result<BTreeSet<String>, String> {
    let rust: BTreeSet<String> = u.rust.iter().flat_map(|s| rust_fn_names(s)).collect();
    let wgsl = wgsl_fn_names(module, range);
    if wgsl.is_empty() {
        return Err(format!(
            "{}: naga found no function in its WGSL file",
            u.name
        ));
    }
    let shared: BTreeSet<String> = rust.intersection(&wgsl).cloned().collect();
    let listed: BTreeSet<String> = u
        .batches
        .iter()
        .flat_map(|b| b.twins.iter().map(|t| t.name))
        .chain(u.parity_only.iter().map(|p| p.0))
        .map(str::to_string)
        .collect();
    let missing: Vec<_> = shared.difference(&listed).collect();
    let stale: Vec<_> = listed.difference(&shared).collect();
    if missing.is_empty() && stale.is_empty() {
        Ok(shared)
    } else {
        Err(format!(
            "{}: twin table out of date: shared by Rust and WGSL but without a grid: {missing:?}; \
             listed but not shared: {stale:?}",
            u.name
        ))
    }
}

fn run_unit(u: &Unit) -> Vec<Found> {
    let (src, range) = unit_module(u);
    let module = parse(&src, u.name);
    table_check(u, &module, &range).unwrap_or_else(|e| panic!("{e}"));
    let mut found = vec![];
    for (bi, batch) in u.batches.iter().enumerate() {
        if batch.twins.is_empty() {
            continue;
        }
        let mut kernel = String::from(
            "\n// generated by tests/all/twins.rs: one call per function\n\
             @compute @workgroup_size(64)\n\
             fn main(@builtin(global_invocation_id) gid: vec3<u32>) {\n    let i = gid.x;\n",
        );
        let mut input: Vec<f32> = vec![];
        let mut n_out = 0usize;
        let mut inv = 0u32;
        let mut plan = vec![];
        for (ti, t) in batch.twins.iter().enumerate() {
            let f = find_fn(&module, t.name);
            assert_eq!(
                f.arguments.len(),
                t.args.len(),
                "{}::{}: WGSL takes {} arguments, the grid has {}",
                u.name,
                t.name,
                f.arguments.len(),
                t.args.len()
            );
            let n_words: usize = f.arguments.iter().map(|a| width(&module, a.ty)).sum();
            for x in &t.extra {
                assert_eq!(
                    x.len(),
                    n_words,
                    "{}::{}: an extra point has {} words, WGSL takes {n_words}",
                    u.name,
                    t.name,
                    x.len()
                );
            }
            for (j, (arg, g)) in f.arguments.iter().zip(&t.args).enumerate() {
                let w = width(&module, arg.ty);
                for v in g {
                    assert_eq!(
                        v.len(),
                        w,
                        "{}::{}: argument {j} `{}` has {w} words, a grid value {}",
                        u.name,
                        t.name,
                        arg.name.as_deref().unwrap_or("?"),
                        v.len()
                    );
                }
            }
            let ret = f.result.as_ref().expect("function returns a value").ty;
            let mut words = vec![];
            flatten(&module, ret, "r", "", &mut words);
            let mut pts = points(&t.args);
            pts.extend(t.extra.iter().cloned());
            let n_in: usize = f.arguments.iter().map(|a| width(&module, a.ty)).sum();
            // pad to whole workgroups so each workgroup runs one function
            let n_pts = pts.len();
            let padded = n_pts.div_ceil(64) * 64;
            let (in0, out0, inv0) = (input.len(), n_out, inv);
            for p in 0..padded {
                input.extend_from_slice(&pts[p.min(n_pts - 1)]);
            }
            n_out += padded * words.len();
            inv += padded as u32;
            let mut k = 0usize;
            let call_args: Vec<String> = f
                .arguments
                .iter()
                .map(|a| build_arg(&module, a.ty, &mut k))
                .collect();
            let _ = writeln!(
                kernel,
                "    {}if (i < {inv}u) {{\n        let b = (i - {inv0}u) * {n_in}u + {in0}u;\n        \
                 let r = {}({});\n        let o = (i - {inv0}u) * {}u + {out0}u;",
                if ti == 0 { "" } else { "else " },
                t.name,
                call_args.join(", "),
                words.len()
            );
            for (j, (e, _, _)) in words.iter().enumerate() {
                let _ = writeln!(kernel, "        traj[o + {j}u] = {e};");
            }
            kernel.push_str("    }\n");
            plan.push((t, pts, words, out0));
        }
        kernel.push_str("}\n");
        let full = format!("{src}{kernel}");
        let label = format!("twins {} {}", u.name, batch.setup.label);
        let t0 = std::time::Instant::now();
        let bindings = u.module.bindings();
        let gpu = dispatch(&full, &label, &batch.setup, &input, n_out, inv, bindings);
        eprintln!(
            "twins: {} batch {bi} ({}): {} functions, {inv} invocations, {:.2} s",
            u.name,
            batch.setup.label,
            batch.twins.len(),
            t0.elapsed().as_secs_f64()
        );
        for (t, pts, words, out0) in plan {
            let mut fd = Found {
                unit: u.name,
                name: t.name,
                setup: batch.setup.label,
                points: pts.len(),
                worst: 0,
                worst_at: String::new(),
                tol: t.tol,
                words: t.words.clone(),
                per_word: words.iter().map(|w| (w.1.clone(), 0)).collect(),
                failures: vec![],
            };
            let mut worst_ratio = -1.0f64;
            for (p, x) in pts.iter().enumerate() {
                let want = (t.rust)(x);
                assert_eq!(
                    want.len(),
                    words.len(),
                    "{}::{}: the Rust closure gives {} words, WGSL {}",
                    u.name,
                    t.name,
                    want.len(),
                    words.len()
                );
                for (j, (_, label, kind)) in words.iter().enumerate() {
                    let g = gpu[out0 + p * words.len() + j];
                    let r = want[j];
                    let tol = t
                        .words
                        .iter()
                        .find(|(l, _)| l == label)
                        .map(|w| w.1)
                        .unwrap_or(t.tol);
                    let d = match kind {
                        Word::F32 => tol.measure(r, g),
                        _ => {
                            if r == g {
                                0
                            } else {
                                u32::MAX
                            }
                        }
                    };
                    let line = format!(
                        "{}::{}{label} at point {p} args {x:?}: rust {r:e} ({:#010x}) vs wgsl {g:e} ({:#010x}), {d} ulp (allowed {})",
                        u.name,
                        t.name,
                        r.to_bits(),
                        g.to_bits(),
                        tol.ulp
                    );
                    fd.per_word[j].1 = fd.per_word[j].1.max(d);
                    let ratio = d as f64 / f64::from(tol.ulp.max(1));
                    if ratio > worst_ratio {
                        worst_ratio = ratio;
                        fd.worst = d;
                        fd.worst_at = line.clone();
                    }
                    if d > tol.ulp && fd.failures.len() < 8 {
                        fd.failures.push(line);
                    }
                }
            }
            found.push(fd);
        }
    }
    found
}

fn report(found: &[Found], units: &[Unit]) -> String {
    let mut s = String::from(
        "twins: function, points, worst distance (ulp, as its tolerance counts), allowed (why)\n",
    );
    for u in units {
        let _ = writeln!(s, "[{}]", u.name);
        for f in found.iter().filter(|f| f.unit == u.name) {
            let scale = |t: &Tol| {
                if t.scale > 0.0 {
                    format!(" of max(|r|, {:e})", t.scale)
                } else {
                    String::new()
                }
            };
            let shown = |d: u32| {
                if d == u32::MAX {
                    "inf".to_string()
                } else {
                    d.to_string()
                }
            };
            // the function's own tolerance covers the words without one of their own
            let own = f
                .per_word
                .iter()
                .filter(|(l, _)| !f.words.iter().any(|(w, _)| w == l))
                .map(|w| w.1)
                .max()
                .unwrap_or(0);
            let name = if f.setup == "plain" || f.setup.is_empty() {
                f.name.to_string()
            } else {
                format!("{} [{}]", f.name, f.setup)
            };
            let _ = writeln!(
                s,
                "  {name:<30} {:>5} pts  worst {:>5}  allowed {:>4} ulp{} ({}){}",
                f.points,
                shown(own),
                f.tol.ulp,
                scale(&f.tol),
                f.tol.why,
                if f.failures.is_empty() {
                    ""
                } else {
                    "  FAILED"
                }
            );
            for (l, t) in &f.words {
                let d = f
                    .per_word
                    .iter()
                    .find(|w| w.0 == *l)
                    .map(|w| w.1)
                    .unwrap_or(0);
                let _ = writeln!(
                    s,
                    "      word {l:<22} worst {:>5}  allowed {:>4} ulp{} ({})",
                    shown(d),
                    t.ulp,
                    scale(t),
                    t.why
                );
            }
            if f.worst > 0 && std::env::var("TWINS_WORST").is_ok() {
                let _ = writeln!(s, "      worst: {}", f.worst_at);
                if f.per_word.len() > 1 {
                    let w: Vec<String> = f
                        .per_word
                        .iter()
                        .filter(|w| w.1 > 0)
                        .map(|w| format!("{} {}", w.0, w.1))
                        .collect();
                    let _ = writeln!(s, "      per word: {}", w.join(", "));
                }
            }
        }
        for (n, why) in &u.parity_only {
            let _ = writeln!(s, "  {n:<30} whole-run parity only: {why}");
        }
    }
    s
}

// ---------------------------------------------------------------------------
// the test

#[test]
fn wgsl_twins_match_rust_function_by_function() {
    with_gpu(|_| {
        let units = units();
        let mut found = vec![];
        for u in &units {
            found.extend(run_unit(u));
        }
        let rep = report(&found, &units);
        eprintln!("{rep}");
        let fails: Vec<&String> = found.iter().flat_map(|f| &f.failures).collect();
        assert!(
            fails.is_empty(),
            "{rep}\ntwin mismatches:\n{}",
            fails
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("\n")
        );
    });
}

/// The comparison is sharp: a Rust twin with one constant changed by 1e-4
/// (`1 - 4.0004 d^2` for martins_fl) fails, and the failure names the
/// function, its inputs and both values.
#[test]
fn a_changed_constant_is_caught() {
    with_gpu(|_| {
        let mut u = martins1998();
        let t = u.batches[0]
            .twins
            .iter_mut()
            .find(|t| t.name == "martins_fl")
            .expect("martins_fl in the table");
        t.rust = rf!(|a| {
            let x = a.f();
            let d = x - 1.0;
            let f = if (0.5..=1.5).contains(&x) {
                1.0 - 4.0004 * d * d
            } else {
                0.0
            };
            vec![f]
        });
        let found = run_unit(&u);
        let f = found.iter().find(|f| f.name == "martins_fl").unwrap();
        assert!(
            !f.failures.is_empty(),
            "the changed constant went unnoticed"
        );
        assert!(
            f.failures[0].contains("martins1998::martins_fl") && f.failures[0].contains("rust"),
            "{}",
            f.failures[0]
        );
        // and the unchanged functions of the same dispatch still pass
        assert!(found
            .iter()
            .filter(|f| f.name != "martins_fl")
            .all(|f| f.failures.is_empty()));
    });
}

/// Without a GPU too: every unit's table names exactly the functions its
/// Rust and WGSL files share, and a shared function without a grid is
/// caught by name.
#[test]
fn twin_table_lists_every_shared_function() {
    let mut n = 0;
    for u in units() {
        let (src, range) = unit_module(&u);
        let module = parse(&src, u.name);
        n += table_check(&u, &module, &range)
            .unwrap_or_else(|e| panic!("{e}"))
            .len();
    }
    assert!(n >= 100, "only {n} shared functions found");
    // drop one function from a unit's table: the check names it
    let mut u = martins1998();
    u.batches[0].twins.retain(|t| t.name != "martins_fse");
    let (src, range) = unit_module(&u);
    let module = parse(&src, u.name);
    let e = table_check(&u, &module, &range).expect_err("a missing twin is caught");
    assert!(e.contains("\"martins_fse\""), "{e}");
}

// ---------------------------------------------------------------------------
// the table: each unit's twin functions, once

const fn tol(ulp: u32, scale: f32, why: &'static str) -> Tol {
    Tol { ulp, scale, why }
}

fn units() -> Vec<Unit> {
    vec![
        martins1998(),
        lsdyna_mat15(),
        linear_hill(),
        degroote2016(),
        thelen2003(),
        mujoco(),
        haeufle2014(),
        millard2012(),
        lifemod_common(),
        lifemod_simple(),
        lifemod_hill(),
        lifemod_pid(),
        paths(),
        integrate(),
        gunther2012_chain(),
    ]
}

fn one(twins: Vec<Twin>) -> Vec<Batch> {
    vec![Batch {
        setup: Setup {
            label: "plain",
            ..Default::default()
        },
        twins,
    }]
}

fn martins1998() -> Unit {
    use hillbatch::models::martins1998::*;
    let m = ModelId::Martins1998;
    let np = m.info().params.len();
    Unit {
        name: "martins1998",
        module: Engine::Model(ModelId::Martins1998),
        rust: &[include_str!("../../src/models/martins1998.rs")],
        wgsl: include_str!("../../shaders/martins1998.wgsl"),
        batches: one(vec![
            twin(
                "martins_fl",
                rf!(|a| vec![martins_fl(a.f())]),
                vec![bp(&[1.0, 0.7, 1.2, -1.0, 3.0, 0.0], &[0.5, 1.0, 1.5])], EXACT, ),
            twin(
                "martins_fv",
                rf!(|a| vec![martins_fv(a.f())]),
                vec![bp(&lin(-12.0, 4.0, 65), &[-10.0, 0.0, 2.0])], tol(32, 1.0, "atan: WGSL allows 4096 ulp, llvmpipe's is ~20 ulp of 1 off; near lam_dot = -10 the result cancels 1 + atan/ATAN5"), ),
            twin(
                "martins_fpe",
                rf!(|a| vec![martins_fpe(a.f(), a.f(), a.f())]),
                vec![
                    bp(&[1.2, 0.8, 1.5, 2.0, 1.01, 3.0], &[1.0]),
                    vals(&[4.0, 0.0, 1.0, 10.0, 0.1]),
                    vals(&[0.091_969_86, 0.0, 1.0, 50.0]),
                ], tol(8, 0.0, "one exp"), ),
            twin(
                "martins_fse",
                rf!(|a| vec![martins_fse(a.f())]),
                vec![bp(&lin(-0.01, 0.1, 45), &[0.0, 0.001, -0.001, 0.5, 1e-7])], tol(64, 0.0, "expm1(100 e_se) with arguments up to 50: llvmpipe's exp loses about |x| ulp"), ),
            twin(
                "martins_ce_rate",
                rf!(|a| vec![martins_ce_rate(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 0.2, 1.0, 1.5, 1.7, 2.0, 1e-10, 10.0]),
                    bp(&[0.8, 1.0, 0.3, 0.0], &[1.0e-9]),
                    bp(&[0.01, 0.1, -0.01], &[0.0]),
                    vals(&[0.0, 1.0, -1.0, 5.0, -20.0]),
                ], tol(4, 0.0, "one tan"), ),
            twin(
                "martins_balance",
                rf!(|a| {
                    let p = Params::from_slice(a.take(np));
                    martins_balance(&p, a.f(), a.f(), a.f(), a.f()).to_vec()
                }),
                vec![
                    param_sets(m),
                    vals(&[0.1, 0.08, 0.12, 0.05, 0.2]),
                    vals(&[0.0, 0.1, -0.1, 1.0, -2.0]),
                    vals(&[0.5, 0.0, 1.0, 0.01]),
                    bp(&[0.01, 0.03, -0.01], &[0.0]),
                ],
                tol(
                    128,
                    0.0,
                    "chained: λ̇_CE inverts f_V (tan) at f_SE (expm1, up to ~50 ulp on llvmpipe) over a f_L",
                ),
            ),
            twin(
                "martins_activation_rate",
                rf!(|a| vec![martins_activation_rate(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.01]),
                    vals(&[0.3, 0.0, 0.01, 1.0]),
                    around(0.01),
                    vals(&[0.04, 0.1, 1e-5]),
                    vals(&[0.01, 0.0, 0.5]),
                ], EXACT, ),
            twin(
                "martins_damper",
                rf!(|a| vec![martins_damper(a.f(), a.f(), a.f())]),
                vec![
                    bp(&[0.1, -0.1, 1.0, -1.0, 10.0, -3.0], &[0.0]),
                    vals(&[10.0, 0.0, 1.0, 1e4]),
                    vals(&[1.0, 0.5, 2.0, 0.0, 3.3]),
                ], tol(8, 0.0, "one pow"), ),
        ]),
        parity_only: vec![],
    }
}

fn lsdyna_mat15() -> Unit {
    use hillbatch::model::{
        CurveSlot, Curves, CURVE_CONSTANT, CURVE_EXPONENTIAL, CURVE_TABLE, CURVE_ZERO,
    };
    use hillbatch::models::lsdyna_mat15::*;
    let l = || bp(&lin(0.0, 2.0, 41), &[1.0]);
    let strain = || bp(&lin(-0.5, 1.0, 31), &[0.0, 0.1]);
    let lmax = || vals(&[0.5, 0.2, 1.0, 2.0]);
    let ksh = || vals(&[4.0, 1.0, 0.1, 10.0, 1e-3]);
    // the fpe slot in each mode: exponential, a table, a constant, zero
    let (tx, ty) = ([0.9f32, 1.0, 1.2, 1.6], [0.0f32, 0.05, 0.4, 1.0]);
    let mut batches = one(vec![
        twin(
            "lsdyna_fpe_exp",
            rf!(|a| vec![lsdyna_fpe_exp(a.f(), a.f(), a.f())]),
            vec![l(), lmax(), ksh()],
            tol(48, 0.0, "a ratio of expm1 with arguments up to ~25"),
        ),
        twin(
            "lsdyna_fpe_strain",
            rf!(|a| vec![lsdyna_fpe_strain(a.f(), a.f(), a.f())]),
            vec![strain(), lmax(), ksh()],
            tol(48, 0.0, "a ratio of expm1 with arguments up to ~25"),
        ),
    ]);
    for (label, mode, value) in [
        ("fpe exponential", CURVE_EXPONENTIAL, 0.0f32),
        ("fpe table", CURVE_TABLE, 0.0),
        ("fpe constant", CURVE_CONSTANT, 0.25),
        ("fpe zero", CURVE_ZERO, 0.0),
    ] {
        let tables: Vec<f32> = tx.iter().chain(ty.iter()).copied().collect();
        let mut slots = [[CURVE_ZERO, 0, 0, 0]; 4];
        slots[SLOT_FPE] = [mode, 0, 4, value.to_bits()];
        let setup = Setup {
            label,
            constants: vec![
                ("SLOT_MODE_0", CURVE_ZERO as f64),
                ("SLOT_MODE_1", CURVE_ZERO as f64),
                ("SLOT_MODE_2", CURVE_ZERO as f64),
                ("SLOT_MODE_3", CURVE_ZERO as f64),
            ]
            .into_iter()
            .map(|(n, v)| {
                if n == "SLOT_MODE_3" {
                    (n, mode as f64)
                } else {
                    (n, v)
                }
            })
            .collect(),
            slots,
            tables: tables.clone(),
        };
        let mut lg = bp(&lin(0.5, 2.0, 31), &[1.0]);
        lg.extend(bp(&[], &tx));
        batches.push(Batch {
            setup,
            twins: vec![twin(
                "lsdyna_fpe",
                rf!(|a| {
                    let zero = CurveSlot {
                        mode: CURVE_ZERO,
                        off: 0,
                        len: 0,
                        value: 0.0f32,
                    };
                    let mut cs = [zero; 4];
                    cs[SLOT_FPE] = CurveSlot {
                        mode,
                        off: 0,
                        len: 4,
                        value,
                    };
                    let cv = Curves {
                        slots: cs,
                        tables: &tables,
                    };
                    vec![lsdyna_fpe(&cv, a.f(), a.f(), a.f(), a.f())]
                }),
                vec![lg, strain(), lmax(), ksh()], tol(48, 0.0, "a ratio of expm1 with arguments up to ~25 (exponential mode); table and constant modes exact"), )],
        });
    }
    Unit {
        name: "lsdyna_mat15",
        module: Engine::Model(ModelId::LsdynaMat15),
        rust: &[include_str!("../../src/models/lsdyna_mat15.rs")],
        wgsl: include_str!("../../shaders/lsdyna_mat15.wgsl"),
        batches,
        parity_only: vec![],
    }
}

fn linear_hill() -> Unit {
    use hillbatch::models::linear_hill::*;
    let m = ModelId::LinearHill;
    let (kse, kpe, pd, amax) = (def(m, "K_se"), def(m, "K_pe"), def(m, "p"), def(m, "A_max"));
    Unit {
        name: "linear_hill",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/linear_hill.rs")],
        wgsl: include_str!("../../shaders/linear_hill.wgsl"),
        batches: one(vec![
            twin(
                "linear_steady_force",
                rf!(|a| vec![linear_steady_force(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[kse, 0.0, 1.0, 2.0 * kse]),
                    vals(&[kpe, 0.0, -kse, 1.0]),
                    vals(&[0.001, 0.0, -0.002, 0.01, 1e-6]),
                    vals(&[amax, 0.0, 0.5 * amax]),
                ],
                EXACT,
            ),
            twin(
                "linear_force_rate",
                rf!(|a| vec![linear_force_rate(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    around(kse),
                    vals(&[kpe, 0.0, 2.0 * kpe]),
                    vals(&[pd, 0.5 * pd, 1e-3]),
                    vals(&[0.001, 0.0, -0.002, 0.01]),
                    vals(&[0.0, 0.01, -0.05, 1.0]),
                    vals(&[1.0, 0.0, 0.5 * amax, amax]),
                    vals(&[amax, 0.0]),
                ],
                EXACT,
            ),
        ]),
        parity_only: vec![],
    }
}

fn degroote2016() -> Unit {
    use hillbatch::models::degroote2016::*;
    let m = ModelId::DeGroote2016;
    let np = m.info().params.len();
    // f_v(v) has t = d2 v + d3 = 0 at v = -d3/d2 (the sign switch of asinh)
    let v0 = (-D3 / D2) as f32;
    let vgrid = || bp(&lin(-1.5, 1.5, 61), &[-1.0, 0.0, v0, 1.0]);
    let dev = |e: DeGrooteEval<f32>| {
        vec![
            e.l_m,
            e.cos_a,
            e.alpha,
            e.v_m,
            e.f_act,
            e.f_pas,
            e.f_t,
            e.f_t_dot,
            b2f(e.clamped),
        ]
    };
    let (lopt, lslack) = (def(m, "l_opt"), def(m, "l_slack"));
    Unit {
        name: "degroote2016",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/degroote2016.rs")],
        wgsl: include_str!("../../shaders/degroote2016.wgsl"),
        batches: one(vec![
            twin(
                "degroote_gauss",
                rf!(|a| vec![degroote_gauss(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&lin(-0.5, 2.5, 31)),
                    vals(&[B11 as f32, B12 as f32, 1.0]),
                    vals(&[B21 as f32, B22 as f32, B23 as f32]),
                    vals(&[B31 as f32, B32 as f32, B33 as f32, 0.0, 1e-12]),
                    vals(&[B41 as f32, B42 as f32, 0.0, -1.0]),
                ], tol(64, 0.0, "exp of -d^2/(2 s^2) down to about -70"), ),
            twin(
                "degroote_fl",
                rf!(|a| vec![degroote_fl(a.f(), a.f())]),
                vec![
                    bp(&lin(0.0, 2.5, 51), &[L_NORM_MIN as f32, 1.0, L_NORM_MAX as f32]),
                    vals(&[1.0, 0.5, 1.5, 2.0]),
                ], tol(16, 0.0, "three exp terms"), ),
            twin("degroote_fv", rf!(|a| vec![degroote_fv(a.f())]), vec![vgrid()], tol(8, 1.0, "log and sqrt (asinh); near t = 0 and f_v = 0 the sum cancels"), ),
            twin(
                "degroote_fv_slope",
                rf!(|a| vec![degroote_fv_slope(a.f())]),
                vec![vgrid()], tol(2, 0.0, "division by a sqrt"), ),
            twin(
                "degroote_fv_inverse",
                rf!(|a| vec![degroote_fv_inverse(a.f())]),
                vec![bp(&lin(0.0, 1.8, 37), &[D4 as f32])], tol(8, 1.0, "sinh; the result cancels to 0 near f_v = d4"), ),
            twin(
                "degroote_fpe",
                rf!(|a| vec![degroote_fpe(a.f(), a.f())]),
                vec![
                    bp(&lin(0.0, 2.0, 41), &[L_NORM_MIN as f32, 1.0]),
                    vals(&[0.6, 0.3, 1.0, 0.05]),
                ], tol(64, 1.0, "a ratio of exp/expm1 with exponents to ~50"), ),
            twin(
                "degroote_kt",
                rf!(|a| vec![degroote_kt(a.f())]),
                vec![vals(&[0.049, 0.01, 0.02, 0.1, 0.2, 0.0])], tol(16, 0.0, "one log"), ),
            twin(
                "degroote_ft",
                rf!(|a| vec![degroote_ft(a.f(), a.f())]),
                vec![
                    bp(&lin(0.95, 1.1, 31), &[1.0]),
                    vals(&[35.0, 10.0, 80.0]),
                ], tol(8, 1.0, "one exp; the -c3 cancels near l_t = 1"), ),
            twin(
                "degroote_ft_inverse",
                rf!(|a| vec![degroote_ft_inverse(a.f(), a.f())]),
                vec![
                    bp(&lin(-0.1, 5.0, 52), &[0.0]),
                    vals(&[35.0, 10.0, 80.0]),
                ], tol(4, 0.0, "one log"), ),
            twin(
                "degroote_activation_rate",
                rf!(|a| vec![degroote_activation_rate(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.3]),
                    bp(&[0.2, 0.5, 1.2, -0.1], &[0.0, 1.0]),
                    vals(&[0.015, 0.001]),
                    vals(&[0.06, 0.01]),
                    vals(&[0.1, 10.0, 1e3, 1e6]),
                ], tol(32, 0.0, "tanh"), ),
            twin(
                "degroote_fiber_velocity",
                rf!(|a| vec![degroote_fiber_velocity(a.f(), a.f(), a.f())]),
                vec![
                    vals(&lin(-0.2, 2.0, 23)),
                    bp(&[0.8, 1.0, 0.1, 0.0], &[ACTIVE_EPS as f32]),
                    vals(&[0.0, 0.01, 0.1, 1.0]),
                ], tol(16, 1.0, "an 8-step Newton on f_v (log, sqrt) in [-1, 1]"), ),
            twin(
                "degroote_velocity_clamped",
                rf!(|a| vec![b2f(degroote_velocity_clamped(a.f(), a.f(), a.f()))]),
                vec![
                    vals(&lin(-0.2, 2.0, 23)),
                    vals(&[0.8, 1.0, 0.1, 0.0]),
                    vals(&[0.0, 0.01, 0.1, 1.0]),
                ], EXACT, ),
            twin(
                "degroote_damping",
                rf!(|a| vec![degroote_damping(a.f(), a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.0, 0.01, 0.1]),
                    vals(&[1.0, 0.0, 0.5]),
                    vals(&[35.0, 0.0, 100.0, 1e4]),
                    vals(&[1.0, 10.0 * lopt]),
                    vals(&[lslack, 0.01]),
                    vals(&[1.0, 0.9, 0.1]),
                ], EXACT, ),
            twin(
                "degroote_eval",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    dev(degroote_eval(&p, a.f(), a.f(), a.f(), a.f(), a.b()))
                }),
                vec![
                    param_sets(m),
                    vals(&[lslack + lopt, lslack + 0.8 * lopt, lslack + 1.3 * lopt, lslack]),
                    vals(&[0.0, 0.1, -0.3]),
                    vals(&[0.5, 0.01, 1.0]),
                    vals(&[0.2, 0.0, 1.0, 3.0]),
                    vals(&[0.0, 1.0]),
                ], tol(32, 1.0, "the whole evaluation: sin, f_l (exp), f_pe (exp), the f_v Newton (log) and the tendon curve chained"), )
            .word(".alpha", tol(4096, 1.0, "asin: WGSL allows atan2 4096 ulp; llvmpipe's is ~1800 ulp (2e-4 rad) off near 0.57 rad"))
            .word(".f_t_dot", tol(384, 1.0, "kt (f_t + c3) v_t / l_slack: v_t = dL/dt - v_M/cos(alpha) cancels and kt/l_slack ~ 200 amplifies it")),
        ]),
        parity_only: vec![],
    }
}

fn thelen2003() -> Unit {
    use hillbatch::models::thelen2003::*;
    let m = ModelId::Thelen2003;
    Unit {
        name: "thelen2003",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/thelen2003.rs")],
        wgsl: include_str!("../../shaders/thelen2003.wgsl"),
        batches: one(vec![
            twin(
                "thelen_fl",
                rf!(|a| vec![thelen_fl(a.f(), a.f())]),
                vec![bp(&lin(0.0, 2.0, 41), &[1.0]), vals(&[0.45, 0.1, 1.0])], tol(16, 0.0, "one exp"), ),
            twin(
                "thelen_fpe",
                rf!(|a| vec![thelen_fpe(a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(0.5, 2.0, 31), &[1.0, 1.01]),
                    vals(&[0.6, 0.3, 1.0]),
                    vals(&[5.0, 1.0, 0.05, 10.0]),
                ], tol(32, 0.0, "a ratio of expm1"), ),
            twin(
                "thelen_ft",
                rf!(|a| {
                    let (s, e0) = (a.f(), a.f());
                    vec![thelen_ft(s, e0)]
                }),
                vec![
                    bp(&lin(-0.01, 0.1, 45), &[0.0, 0.0204, 0.04]),
                    vals(&[0.04, 0.033, 0.1]),
                ], tol(16, 0.0, "one expm1"), ),
            twin(
                "thelen_fv_threshold",
                rf!(|a| vec![thelen_fv_threshold(a.f(), a.f())]),
                vec![
                    vals(&[1.4, 1.8, 1.05, 2.0]),
                    bp(&[0.95, 0.5, 1.0, 0.0], &[0.95, 1.0 / 1.4]),
                ],
                EXACT,
            ),
            twin(
                "thelen_fv_inverse",
                rf!(|a| vec![thelen_fv_inverse(a.f(), a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.01]),
                    bp(&[1.0, 0.5, 0.0], &[1e-6]),
                    bp(&lin(-0.2, 1.6, 19), &[0.0, 1.0, 0.95 * 1.4]),
                    vals(&[0.25, 0.1, 0.5]),
                    vals(&[1.4, 1.8]),
                    vals(&[0.95, 0.8]),
                ],
                EXACT,
            ),
            twin(
                "thelen_fv",
                rf!(|a| vec![thelen_fv(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.01]),
                    bp(&lin(-1.5, 1.5, 31), &[0.0, -0.625, -0.25, -1.0]),
                    vals(&[0.25, 0.1, 0.5]),
                    vals(&[1.4, 1.8]),
                    vals(&[0.95, 0.8]),
                ],
                EXACT,
            ),
            twin(
                "thelen_activation_rate",
                rf!(|a| vec![thelen_activation_rate(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.3]),
                    bp(&[0.2, 0.01, 1.0], &[0.3, 0.5]),
                    vals(&[0.015, 0.001]),
                    vals(&[0.05, 0.01]),
                ],
                EXACT,
            ),
            twin(
                "thelen_min_fiber_length",
                rf!(|a| vec![thelen_min_fiber_length(a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.1, 0.05, 0.3]),
                    vals(&[0.00998, 0.0, 0.001, 1e-5]),
                    vals(&[0.99999, 0.5, 0.1]),
                ],
                EXACT,
            ),
            twin(
                "thelen_cos_pennation",
                rf!(|a| vec![thelen_cos_pennation(a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.1, 0.05, 0.01, 0.2, 0.00998]),
                    vals(&[0.00998, 0.0, 0.05]),
                    vals(&[0.1, 0.0, 0.5]),
                ],
                EXACT,
            ),
            twin(
                "thelen_tendon_stretch",
                rf!(|a| vec![thelen_tendon_stretch(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.3, 0.29, 0.31, 0.2]),
                    vals(&[0.2, 0.25]),
                    vals(&[0.1, 0.08, 0.12]),
                    vals(&[0.995, 1.0, 0.5]),
                ],
                EXACT,
            ),
            twin(
                "thelen_min_fiber_along",
                rf!(|a| vec![thelen_min_fiber_along(a.f(), a.f())]),
                vec![
                    vals(&[0.01, 0.001, 0.1, 0.00998]),
                    bp(&[0.00998, 0.0, 0.05], &[0.01]),
                ],
                EXACT,
            ),
        ]),
        parity_only: vec![(
            "eval_thelen",
            "private in the Rust model (the evaluation behind deriv and outputs); whole-run parity in tests/all/thelen2003.rs",
        )],
    }
}

fn mujoco() -> Unit {
    use hillbatch::models::mujoco::*;
    let m = ModelId::Mujoco;
    let np = m.info().params.len();
    let f0 = def(m, "F0");
    let lr = def(m, "lengthrange_lo");
    let lrs = def(m, "lengthrange_span");
    let rl = def(m, "range_lo");
    let rs = def(m, "range_span");
    Unit {
        name: "mujoco",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/mujoco.rs")],
        wgsl: include_str!("../../shaders/mujoco.wgsl"),
        batches: one(vec![
            twin(
                "mju_sigmoid",
                rf!(|a| vec![mju_sigmoid(a.f())]),
                vec![bp(&lin(-0.5, 1.5, 41), &[0.0, 1.0, 0.5])],
                EXACT,
            ),
            twin(
                "mju_muscle_gain_length",
                rf!(|a| vec![mju_muscle_gain_length(a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(0.0, 2.0, 41), &[0.5, 0.75, 1.0, 1.3, 1.6]),
                    vals(&[0.5, 0.9, 1.0]),
                    vals(&[1.6, 1.1, 1.0]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_gain_velocity",
                rf!(|a| vec![mju_muscle_gain_velocity(a.f(), a.f())]),
                vec![
                    bp(&lin(-2.0, 1.0, 31), &[-1.0, 0.0, 0.2, 0.4]),
                    vals(&[1.2, 1.4, 1.0, 2.0]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_bias_length",
                rf!(|a| vec![mju_muscle_bias_length(a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(0.0, 2.5, 51), &[1.0, 1.3, 1.05]),
                    vals(&[1.6, 1.1, 1.0]),
                    vals(&[1.3, 0.0, 2.0]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_optimum_length",
                rf!(|a| vec![mju_muscle_optimum_length(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[lr, 0.0, 0.3]),
                    vals(&[lr + lrs, lr, 0.5]),
                    vals(&[rl, 0.5, 1.0]),
                    vals(&[rl + rs, rl, 1.5]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_norm_length",
                rf!(|a| vec![mju_muscle_norm_length(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.3, lr, lr + lrs, 0.0, 1.0]),
                    vals(&[lr, 0.0]),
                    vals(&[rl, 0.5]),
                    vals(&[lrs / rs, 0.0, 1e-16, 1.0]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_norm_velocity",
                rf!(|a| vec![mju_muscle_norm_velocity(a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.1, 0.0, -0.5, 1.0]),
                    vals(&[lrs / rs, 0.0, 1.0]),
                    vals(&[1.5, 0.0, 10.0]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_gain",
                rf!(|a| vec![mju_muscle_gain(a.f(), a.f(), a.arr(), a.arr())]),
                vec![
                    vals(&lin(lr - 0.05, lr + lrs + 0.05, 21)),
                    vals(&[0.0, -0.3, 0.1, -1.0, 1.0]),
                    prod(&[vec![lr, 0.2], vec![lr + lrs, 0.4]]),
                    prod(&[
                        vec![rl, 0.5],
                        vec![rl + rs, 1.2],
                        vec![f0, 1.0],
                        vec![0.0],
                        vec![0.5, 0.7],
                        vec![1.6, 1.3],
                        vec![1.5, 3.0],
                        vec![1.3],
                        vec![1.2, 1.5],
                    ]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_bias",
                rf!(|a| vec![mju_muscle_bias(a.f(), a.arr(), a.arr())]),
                vec![
                    vals(&lin(lr - 0.05, lr + lrs + 0.1, 31)),
                    prod(&[vec![lr, 0.2], vec![lr + lrs, 0.4]]),
                    prod(&[
                        vec![rl, 0.5],
                        vec![rl + rs, 1.2],
                        vec![f0, 1.0],
                        vec![0.0],
                        vec![0.5],
                        vec![1.6, 1.3],
                        vec![1.5],
                        vec![1.3, 0.5],
                        vec![1.2],
                    ]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_lengthrange",
                rf!(|a| mju_muscle_lengthrange(&Params::from_slice(a.take(np))).to_vec()),
                vec![param_sets(m)],
                EXACT,
            ),
            twin(
                "mju_muscle_prm",
                rf!(|a| mju_muscle_prm(&Params::from_slice(a.take(np))).to_vec()),
                vec![param_sets(m)],
                EXACT,
            ),
            twin(
                "mju_muscle_dynamics_timescale",
                rf!(|a| vec![mju_muscle_dynamics_timescale(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(-1.0, 1.0, 21), &[0.0]),
                    vals(&[0.01, 0.02]),
                    vals(&[0.04, 0.08]),
                    bp(&[0.0, 0.1, 1.0, 0.5], &[MJ_MINVAL as f32]),
                ],
                EXACT,
            ),
            twin(
                "mju_muscle_dynamics",
                rf!(|a| vec![mju_muscle_dynamics(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    bp(&[0.5, 0.2, 1.5, -0.5], &[0.0, 1.0]),
                    bp(&[0.3, 0.5, 1.2, -0.1], &[0.0, 1.0]),
                    vals(&[0.01, 0.0, 1e-3]),
                    vals(&[0.04, 0.0]),
                    vals(&[0.0, 0.1, 1.0]),
                ],
                EXACT,
            ),
        ]),
        parity_only: vec![],
    }
}

fn haeufle2014() -> Unit {
    use hillbatch::models::haeufle2014::*;
    let m = ModelId::Haeufle2014;
    let np = m.info().params.len();
    let d = param_sets(m)[0].clone();
    let (fm, lo) = (d[F_MAX], d[L_OPT]);
    let tiny = TINY as f32;
    let hm = |h: HaeufleMech<f32>| vec![h.q, h.v_ce, h.f_ce, h.f_pee, h.f_see, h.f_sde];
    let lce = || vals(&[lo, 0.6 * lo, 0.9 * lo, 1.1 * lo, 1.4 * lo, 1.8 * lo]);
    let lmtu = d[L_SEE0] + lo;
    Unit {
        name: "haeufle2014",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/haeufle2014.rs")],
        wgsl: include_str!("../../shaders/haeufle2014.wgsl"),
        batches: one(vec![
            twin(
                "haeufle_guard",
                rf!(|a| vec![haeufle_guard(a.f())]),
                vec![bp(&[1.0, -1.0, 0.0, -0.0, 1e6, -1e-6], &[tiny, -tiny])],
                EXACT,
            ),
            twin(
                "haeufle_f_isom",
                rf!(|a| vec![haeufle_f_isom(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(0.0, 2.5, 51), &[1.0]),
                    vals(&[d[DW_ASC], 0.3]),
                    vals(&[d[DW_DES], 0.2]),
                    vals(&[d[NU_ASC], 1.0, 4.0]),
                    vals(&[d[NU_DES], 1.0, 2.0]),
                ],
                tol(
                    8,
                    1.0,
                    "exp(-pow(r, nu)) (normalised: tiny values count against 1)",
                ),
            ),
            twin(
                "haeufle_arel_brel",
                rf!(|a| {
                    let (x, y) = haeufle_arel_brel(a.f(), a.f(), a.f(), a.f(), a.f());
                    vec![x, y]
                }),
                vec![
                    bp(&[0.8, 1.2], &[1.0]),
                    vals(&[0.9, 0.0, 1.0]),
                    vals(&[0.5, 0.0, 1.0, 0.005]),
                    vals(&[d[A_REL0], 0.1]),
                    vals(&[d[B_REL0], 1.0]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_ecc_arel_brel",
                rf!(|a| {
                    let (x, y) = haeufle_ecc_arel_brel(a.f(), a.f(), a.f(), a.f(), a.f());
                    vec![x, y]
                }),
                vec![
                    vals(&[0.5, 0.0, 1.0, 1e-31]),
                    vals(&[d[A_REL0], 0.0, 0.2]),
                    vals(&[d[B_REL0], 1.0]),
                    vals(&[d[S_ECC], 1.0]),
                    vals(&[d[F_ECC], 1.8]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_f_pee",
                rf!(|a| vec![haeufle_f_pee(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    bp(&lin(0.5 * lo, 2.0 * lo, 31), &[d[L_PEE0] * lo]),
                    vals(&[lo, 0.05]),
                    vals(&[fm, 1.0]),
                    vals(&[d[L_PEE0], 0.9]),
                    vals(&[d[NU_PEE], 1.0, 3.0]),
                    vals(&[d[F_PEE], 1.0]),
                    vals(&[d[DW_DES], 0.2]),
                ],
                tol(64, 0.0, "one pow"),
            ),
            twin(
                "haeufle_f_see",
                rf!(|a| vec![haeufle_f_see(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    bp(
                        &lin(0.95 * d[L_SEE0], 1.1 * d[L_SEE0], 31),
                        &[d[L_SEE0], d[L_SEE0] * (1.0 + d[DU_SEENLL])],
                    ),
                    vals(&[d[L_SEE0], 0.1]),
                    vals(&[d[DU_SEENLL], 0.03]),
                    vals(&[d[DU_SEEL], 0.02]),
                    vals(&[d[DF_SEE0], 100.0]),
                ],
                tol(32, 0.0, "one pow"),
            ),
            twin(
                "haeufle_d_semax",
                rf!(|a| vec![haeufle_d_semax(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    around(fm),
                    vals(&[lo, 0.05]),
                    vals(&[d[A_REL0], 0.1]),
                    vals(&[d[B_REL0], 1.0]),
                    vals(&[d[D_SE], 0.0, 0.5]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_quad_root",
                rf!(|a| vec![haeufle_quad_root(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[1.0, -1.0, 0.0, 1e-31, 1e-3, -2.0]),
                    vals(&[-3.0, 3.0, 0.0, 1e3, -1e-3]),
                    vals(&[1.0, -1.0, 0.0, 2.25, 2.0]),
                    vals(&[-1.0, 1.0]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_branch_velocity",
                rf!(|a| vec![haeufle_branch_velocity(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    vals(&[0.5 * fm, 0.0, fm, 1.5 * fm]),
                    vals(&[0.0, 0.1 * fm]),
                    vals(&[0.8, 0.0, 1.0, 0.3]),
                    vals(&[d[A_REL0], 0.2]),
                    vals(&[d[B_REL0], 1.0]),
                    vals(&[lo]),
                    vals(&[fm]),
                    vals(&[fm * d[A_REL0] * d[D_SE] / (lo * d[B_REL0]), 0.0]),
                    vals(&[d[R_SE], 0.0, 1.0]),
                    vals(&[0.0, -0.5, 0.5]),
                    vals(&[-1.0, 1.0]),
                ],
                tol(
                    4,
                    0.0,
                    "a quadratic root from sums of products (sqrt, divisions)",
                ),
            ),
            twin(
                "haeufle_ce_velocity",
                rf!(|a| {
                    let p = Params::from_slice(a.take(np));
                    let (f_see, f_pee, q_fisom) = (a.f(), a.f(), a.f());
                    let (x, y, z) = haeufle_ce_velocity(&p, f_see, f_pee, q_fisom, (a.f(), a.f()), a.f());
                    vec![x, y, z]
                }),
                vec![
                    param_sets(m),
                    vals(&[0.5 * fm, 0.0, fm, 1.5 * fm]),
                    vals(&[0.0, 0.1 * fm]),
                    vals(&[0.8, 0.0, 1.0, 0.3]),
                    prod(&[vec![d[A_REL0], 0.2], vec![d[B_REL0], 1.0]]),
                    vals(&[0.0, -0.5, 0.5]),
                ],
                tol(
                    32,
                    0.0,
                    "two quadratic roots from sums of products (sqrt, divisions), over the spread parameter sets",
                ),
            ),
            twin(
                "haeufle_f_ce",
                rf!(|a| vec![haeufle_f_ce(a.f(), a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.8, 0.0, 1.0]),
                    vals(&[d[A_REL0], 0.2]),
                    vals(&[d[B_REL0], 1.0]),
                    vals(&[lo]),
                    vals(&[fm, 1.0]),
                    bp(&[0.0, -0.5, 0.3, -2.0], &[lo * d[B_REL0]]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_f_sde",
                rf!(|a| vec![haeufle_f_sde(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    vals(&[fm * d[A_REL0] * d[D_SE] / (lo * d[B_REL0]), 0.0]),
                    vals(&[d[R_SE], 0.0, 1.0]),
                    vals(&[0.5 * fm, 0.0, fm]),
                    vals(&[0.0, 0.1 * fm]),
                    vals(&[fm]),
                    vals(&[0.0, -0.5, 0.5]),
                    vals(&[0.0, -0.3, 0.2]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_hatze_q",
                rf!(|a| vec![haeufle_hatze_q(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    vals(&[1e-4, 0.0, 1e-3, 0.01, 0.1, 1.0]),
                    bp(
                        &[1.0, 0.5, 1.5, -0.1, 3.0],
                        &[0.0, HATZE_LREL_MAX as f32 * d[HATZE_K]],
                    ),
                    vals(&[d[HATZE_C]]),
                    vals(&[d[HATZE_ETA]]),
                    vals(&[d[HATZE_K], 2.0]),
                    vals(&[d[HATZE_Q0], 0.0]),
                    vals(&[d[HATZE_NU], 2.0]),
                ],
                tol(32, 0.0, "one pow"),
            ),
            twin(
                "haeufle_hatze_rate",
                rf!(|a| vec![haeufle_hatze_rate(a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0]),
                    vals(&[1e-4, 0.5, 1.0]),
                    vals(&[d[HATZE_M], 1.0]),
                ],
                EXACT,
            ),
            twin(
                "haeufle_mechanics",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    hm(haeufle_mechanics(&p, a.f(), a.f(), a.f(), a.f()))
                }),
                vec![
                    param_sets(m),
                    lce(),
                    vals(&[0.01, 1e-4, 0.5, 1.0]),
                    vals(&[lmtu, lmtu + 0.01, lmtu - 0.01, lmtu + 0.05]),
                    vals(&[0.0, -0.3, 0.3]),
                ],
                tol(32, 1.0, "Hatze q (pow), f_isom (exp, pow), the elastic forces (pow) and the quadratic root for v_ce"),
            )
            .word(".f_ce", tol(4, fm, "the hyperbola's terms [N] cancel: counted against F_max"))
            .word(".f_sde", tol(16, fm, "the damper force [N] from the cancelling CE force (and its pow-based f_pee): counted against F_max")),
            twin(
                "haeufle_static_residual",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    vec![haeufle_static_residual(&p, a.f(), a.f(), a.f())]
                }),
                vec![
                    param_sets(m),
                    lce(),
                    vals(&[0.01, 1e-4, 0.5, 1.0]),
                    vals(&[lmtu, lmtu + 0.01, lmtu - 0.01, lmtu + 0.05]),
                ],
                tol(16, fm, "a residual of forces [N] (pow-based f_see up to ~3e3 N) that cancel: counted against F_max"),
            ),
        ]),
        parity_only: vec![],
    }
}

/// A Millard curve's words in the WGSL struct's order (x, y, d, c, n).
fn mil_curve_words(k: &hillbatch::models::millard2012::MillardCurve<f32>) -> Vec<f32> {
    let mut v = vec![];
    v.extend_from_slice(&k.x);
    v.extend_from_slice(&k.y);
    v.extend_from_slice(&k.d);
    v.extend_from_slice(&k.c);
    v.push(k.n as f32);
    v
}

fn mil_curve_read(a: &mut A) -> hillbatch::models::millard2012::MillardCurve<f32> {
    hillbatch::models::millard2012::MillardCurve {
        x: a.arr(),
        y: a.arr(),
        d: a.arr(),
        c: a.arr(),
        n: a.u() as usize,
    }
}

fn mil_curves_words(cv: &hillbatch::models::millard2012::MillardCurves<f32>) -> Vec<f32> {
    [&cv.afl, &cv.fv, &cv.fvi, &cv.fpe, &cv.tfl]
        .iter()
        .flat_map(|k| mil_curve_words(k))
        .collect()
}

/// A warm segment's words in the WGSL struct's order (px, py, u).
fn mil_warm_words(w: &hillbatch::models::millard2012::MillardWarm<f32>) -> Vec<f32> {
    let mut v = w.px.to_vec();
    v.extend_from_slice(&w.py);
    v.push(w.u);
    v
}

fn mil_warm_read(a: &mut A) -> hillbatch::models::millard2012::MillardWarm<f32> {
    hillbatch::models::millard2012::MillardWarm {
        px: a.arr(),
        py: a.arr(),
        u: a.f(),
    }
}

/// What `millard_warm_eval` and `millard_warm_damped` return, as words
/// (the WGSL `MillardWarmOut`: the segment, then the two values).
fn mil_warm_out(o: (hillbatch::models::millard2012::MillardWarm<f32>, [f32; 2])) -> Vec<f32> {
    let mut v = mil_warm_words(&o.0);
    v.extend_from_slice(&o.1);
    v
}

fn millard2012() -> Unit {
    use hillbatch::models::millard2012::*;
    let m = ModelId::Millard2012;
    let np = m.info().params.len();
    let sets = param_sets(m);
    // the param sets in both modes (classic: rigid_tendon 0, no damping)
    let mut both = sets.clone();
    for s in &sets {
        let mut c = s.clone();
        c[FIBER_DAMPING] = if s[FIBER_DAMPING] < MIN_DAMPING as f32 {
            0.1
        } else {
            0.0
        };
        both.push(c);
        let mut r = s.clone();
        r[RIGID_TENDON] = 1.0 - s[RIGID_TENDON].round();
        both.push(r);
    }
    let d = sets[0].clone();
    let all_curves: Vec<MillardCurves<f32>> =
        both.iter().take(8).map(|p| millard_curves(p)).collect();
    let curves: Vec<&MillardCurve<f32>> = all_curves
        .iter()
        .flat_map(|cv| [&cv.afl, &cv.fv, &cv.fvi, &cv.fpe, &cv.tfl])
        .collect();
    // every corner of those curves, as (knot, knot, curviness) points and as
    // control points
    let mut corner_pts = vec![];
    let mut ctrl = vec![];
    let mut knots = vec![];
    for k in &curves {
        for i in 0..k.n - 1 {
            corner_pts.push(vec![
                k.x[i],
                k.y[i],
                k.d[i],
                k.x[i + 1],
                k.y[i + 1],
                k.d[i + 1],
                k.c[i],
            ]);
            let cn = millard_corner(
                k.x[i],
                k.y[i],
                k.d[i],
                k.x[i + 1],
                k.y[i + 1],
                k.d[i + 1],
                k.c[i],
            );
            ctrl.push(cn.px.to_vec());
            ctrl.push(cn.py.to_vec());
        }
        for j in 0..k.n {
            knots.push(k.x[j]);
            knots.push(k.y[j]);
        }
    }
    knots.sort_by(f32::total_cmp);
    knots.dedup();
    let mut xg = lin(-1.5, 2.5, 41);
    xg.extend(lin(-0.01, 0.1, 12));
    let ctrl_x: Vec<Vec<f32>> = ctrl.iter().step_by(2).cloned().collect();
    let mut bx = lin(-0.1, 2.0, 43);
    for p in &ctrl_x {
        bx.extend([p[0], 0.5 * (p[0] + p[5]), p[5]]);
    }
    let cv_words: Vec<Vec<f32>> = all_curves.iter().map(mil_curves_words).collect();
    // warm segments: each curve's segments located at its knots' midpoints
    // (a warm segment is only a start: any pairing with a curve is valid)
    let mut warms = vec![];
    for k in curves.iter().take(10) {
        for i in 0..k.n - 1 {
            for inv in [false, true] {
                let (a, b) = if inv {
                    (k.y[i], k.y[i + 1])
                } else {
                    (k.x[i], k.x[i + 1])
                };
                warms.push(mil_warm_words(&millard_locate(k, 0.5 * (a + b), inv)));
            }
        }
    }
    let fv_warms: Vec<Vec<f32>> = all_curves
        .iter()
        .take(2)
        .flat_map(|cv| {
            [-0.95f32, -0.5, 0.0, 0.5, 0.95]
                .map(|v| mil_warm_words(&millard_locate(&cv.fv, v, false)))
        })
        .collect();
    let lo = d[L_OPT];
    let ls = d[L_SLACK];
    let len = ls + lo * d[ALPHA_OPT].cos();
    let me = |e: MillardEval<f32>| {
        vec![
            e.l_m, e.alpha, e.cos_a, e.v_m, e.f_act, e.f_pas, e.f_t, e.d_dot,
        ]
    };
    Unit {
        name: "millard2012",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/millard2012.rs")],
        wgsl: include_str!("../../shaders/millard2012.wgsl"),
        batches: one(vec![
            twin(
                "millard_scale_curviness",
                rf!(|a| vec![millard_scale_curviness(a.f())]),
                vec![bp(&[0.5, 0.0, 2.0, -1.0], &[1.0])],
                EXACT,
            ),
            twin(
                "millard_corner",
                rf!(|a| {
                    let c = millard_corner(a.f(), a.f(), a.f(), a.f(), a.f(), a.f(), a.f());
                    c.px.iter().chain(c.py.iter()).copied().collect()
                }),
                vec![
                    vals(&[0.5, 0.0]),
                    vals(&[0.0, 0.1]),
                    vals(&[0.0, 1.0, 2.0]),
                    vals(&[1.0, 1.5]),
                    vals(&[1.0, 0.5]),
                    bp(&[0.0, 1.0, -1.0], &[2.0]),
                    vals(&[0.5, 0.1, 0.9]),
                ],
                tol(
                    2,
                    0.0,
                    "the tangents' intersection (sums of products, a division)",
                ),
            )
            .with(corner_pts),
            twin(
                "millard_bezier",
                rf!(|a| {
                    let u = a.f();
                    vec![millard_bezier(u, &a.arr())]
                }),
                vec![bp(&lin(0.0, 1.0, 21), &[0.0, 1.0]), ctrl.clone()],
                EXACT,
            ),
            twin(
                "millard_bezier_du",
                rf!(|a| {
                    let u = a.f();
                    vec![millard_bezier_du(u, &a.arr())]
                }),
                vec![bp(&lin(0.0, 1.0, 21), &[0.0, 1.0]), ctrl.clone()],
                EXACT,
            ),
            twin(
                "millard_bezier_u",
                rf!(|a| {
                    let x = a.f();
                    vec![millard_bezier_u(x, &a.arr())]
                }),
                vec![vals(&bx), ctrl_x.clone()],
                EXACT,
            ),
            twin(
                "millard_curve_eval",
                rf!(|a| {
                    let k = mil_curve_read(a);
                    let (x, inv) = (a.f(), a.b());
                    millard_curve_eval(&k, x, inv).to_vec()
                }),
                vec![
                    curves.iter().map(|k| mil_curve_words(k)).collect(),
                    bp(&xg, &knots),
                    vals(&[0.0, 1.0]),
                ],
                tol(
                    48,
                    1.0,
                    "8 bracketed Newton steps on a quintic, then its value and slope",
                ),
            ),
            twin(
                "millard_corner_basis",
                rf!(|a| millard_corner_basis(a.f()).concat()),
                vec![bp(&lin(-0.01, 1.01, 23), &[0.0, 1.0])],
                tol(2, 1.0, "products of u and 1 - u"),
            ),
            twin(
                "millard_corner_dot",
                rf!(|a| {
                    let b: [f32; 4] = a.arr();
                    vec![millard_corner_dot(&b, &a.arr())]
                }),
                vec![
                    lin(0.0, 1.0, 6)
                        .into_iter()
                        .map(|u| millard_corner_basis(u)[0].to_vec())
                        .chain([vec![-5.0, 5.0, -1.0, 1.0]])
                        .collect(),
                    ctrl.clone(),
                ],
                tol(2, 1.0, "four products summed"),
            ),
            twin(
                "millard_corner_slope",
                rf!(|a| {
                    let e: [f32; 4] = a.arr();
                    vec![millard_corner_slope(&e, &a.arr())]
                }),
                vec![
                    lin(0.0, 1.0, 6)
                        .into_iter()
                        .map(|u| millard_corner_basis(u)[1].to_vec())
                        .collect(),
                    ctrl.clone(),
                ],
                tol(2, 1.0, "three products of differences summed"),
            ),
            twin(
                "millard_locate",
                rf!(|a| {
                    let k = mil_curve_read(a);
                    let (x, inv) = (a.f(), a.b());
                    mil_warm_words(&millard_locate(&k, x, inv))
                }),
                vec![
                    curves.iter().map(|k| mil_curve_words(k)).collect(),
                    bp(&xg, &knots),
                    vals(&[0.0, 1.0]),
                ],
                tol(
                    48,
                    1.0,
                    "a corner's control points, then 8 bracketed Newton steps on a quintic",
                ),
            ),
            twin(
                "millard_segment_eval",
                rf!(|a| {
                    let k = mil_curve_read(a);
                    let w = mil_warm_read(a);
                    let (x, inv) = (a.f(), a.b());
                    millard_segment_eval(&k, &w, x, inv).to_vec()
                }),
                vec![
                    curves.iter().map(|k| mil_curve_words(k)).collect(),
                    warms.clone(),
                    bp(&xg, &knots),
                    vals(&[0.0, 1.0]),
                ],
                tol(8, 1.0, "two quintics and a quotient of slopes"),
            ),
            twin(
                "millard_polish",
                rf!(|a| {
                    let (x, u) = (a.f(), a.f());
                    millard_polish(x, u, &a.arr()).to_vec()
                }),
                vec![vals(&bx), vals(&lin(0.0, 1.0, 11)), ctrl_x.clone()],
                tol(4, 1.0, "a quintic, its slope and their quotient"),
            ),
            twin(
                "millard_warm_eval",
                rf!(|a| {
                    let k = mil_curve_read(a);
                    let w = mil_warm_read(a);
                    let (x, inv, skip) = (a.f(), a.b(), a.b());
                    mil_warm_out(millard_warm_eval(&k, &w, x, inv, skip))
                }),
                vec![
                    curves.iter().map(|k| mil_curve_words(k)).collect(),
                    warms.clone(),
                    bp(&xg, &knots),
                    vals(&[0.0, 1.0]),
                    vals(&[0.0, 1.0]),
                ],
                tol(
                    210,
                    1.0,
                    "Newton steps on a quintic to a tolerance (or the slow path), then its value and slope: a step near the f32 test (1e-5 in u) may stop one side a step before the other (measured 70 ulp; 3x)",
                ),
            ),
            twin(
                "millard_afl_curve",
                rf!(|a| mil_curve_words(&millard_afl_curve(a.f(), a.f(), a.f(), a.f(), a.f()))),
                vec![
                    vals(&[d[AFL_L_MIN], 0.3]),
                    vals(&[d[AFL_L_TRANS], 0.6]),
                    vals(&[d[AFL_L_MAX], 2.0]),
                    vals(&[d[AFL_SLOPE], 0.5]),
                    vals(&[0.0, 0.1]),
                ],
                EXACT,
            ),
            twin(
                "millard_fv_curve",
                rf!(|a| mil_curve_words(&millard_fv_curve(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                ))),
                vec![
                    vals(&[1.0 + d[FV_ECC_GAIN], 1.5]),
                    vals(&[d[FV_CONC_SLOPE_VMAX], 0.0]),
                    vals(&[d[FV_CONC_SLOPE_NEAR], 0.5]),
                    vals(&[d[FV_ISO_SLOPE], 3.0]),
                    vals(&[d[FV_ECC_SLOPE_VMAX], 0.0]),
                    vals(&[d[FV_ECC_SLOPE_NEAR], 0.3]),
                    vals(&[d[FV_CONC_CURV], 0.1, 1.0]),
                    vals(&[d[FV_ECC_CURV], 0.1, 1.0]),
                ],
                EXACT,
            ),
            twin(
                "millard_fpe_curve",
                rf!(|a| mil_curve_words(&millard_fpe_curve(a.f(), a.f(), a.f(), a.f(), a.f()))),
                vec![
                    vals(&[d[FPE_E_ZERO], 0.1]),
                    vals(&[d[FPE_E_ISO], 0.5]),
                    vals(&[d[FPE_K_LOW], 0.1]),
                    vals(&[d[FPE_K_ISO].max(2.0 / 0.7), 5.0]),
                    vals(&[d[FPE_CURV], 0.1, 1.0]),
                ],
                tol(4, 1.0, "knots from differences of lengths near 1"),
            ),
            twin(
                "millard_tfl_curve",
                rf!(|a| mil_curve_words(&millard_tfl_curve(a.f(), a.f(), a.f(), a.f()))),
                vec![
                    vals(&[d[TFL_E_ISO], 0.033, 0.1]),
                    vals(&[d[TFL_K_ISO].max(1.375 / 0.049), 45.0]),
                    vals(&[d[TFL_F_TOE], 0.5]),
                    vals(&[d[TFL_CURV], 0.1, 1.0]),
                ],
                tol(
                    32,
                    1.0,
                    "knots from differences of lengths near 1, a slope over one such difference",
                ),
            ),
            twin(
                "millard_is_classic",
                rf!(|a| vec![b2f(millard_is_classic(a.take(np)))]),
                vec![both.clone()],
                EXACT,
            ),
            twin(
                "millard_curves",
                rf!(|a| mil_curves_words(&millard_curves(a.take(np)))),
                vec![both.clone()],
                tol(
                    32,
                    1.0,
                    "the knots of all five curves (differences of lengths near 1)",
                ),
            ),
            twin(
                "millard_activation_rate",
                rf!(|a| vec![millard_activation_rate(a.f(), a.f(), a.f(), a.f(), a.f())]),
                vec![
                    vals(&[0.5, 0.0, 1.0, 0.3]),
                    bp(&[0.2, 0.5, 1.2, 0.0], &[0.01, 0.3, 1.0]),
                    vals(&[0.01, 0.0]),
                    vals(&[0.01, 0.001]),
                    vals(&[0.04, 0.01]),
                ],
                EXACT,
            ),
            twin(
                "millard_geometry",
                rf!(|a| millard_geometry(a.take(np)).to_vec()),
                vec![both.clone()],
                tol(4, 0.0, "sin and cos"),
            ),
            twin(
                "millard_pennation",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    millard_pennation(&p, a.f(), a.f(), a.f(), a.f()).to_vec()
                }),
                vec![
                    both.clone(),
                    vals(&[lo, 0.5 * lo, 1.5 * lo, 0.01 * lo, 1e-4]),
                    vals(&[lo * d[ALPHA_OPT].sin(), 0.0]),
                    vals(&[d[ALPHA_MAX].min(std::f32::consts::FRAC_PI_2).sin(), 0.5]),
                    vals(&[0.01 * lo, 0.5 * lo]),
                ],
                tol(4, 0.0, "asin/sin/cos of the capped angle"),
            ),
            twin(
                "millard_damped_velocity",
                rf!(|a| {
                    let (ac, fal, fpe, fse, beta, cos_a) =
                        (a.f(), a.f(), a.f(), a.f(), a.f(), a.f());
                    let cv = MillardCurves {
                        afl: mil_curve_read(a),
                        fv: mil_curve_read(a),
                        fvi: mil_curve_read(a),
                        fpe: mil_curve_read(a),
                        tfl: mil_curve_read(a),
                    };
                    millard_damped_velocity(ac, fal, fpe, fse, beta, cos_a, &cv).to_vec()
                }),
                vec![
                    vals(&[0.5, 0.01, 1.0]),
                    vals(&[1.0, 0.5, 0.0]),
                    vals(&[0.0, 0.2]),
                    vals(&[0.5, 0.0, 1.2]),
                    vals(&[0.1, 0.01, 1.0]),
                    vals(&[0.995, 0.7]),
                    cv_words.clone(),
                ],
                tol(16, 1.0, "a Newton on f_v with curve inversions"),
            ),
            twin(
                "millard_warm_damped",
                rf!(|a| {
                    let (ac, fal, fpe, fse, beta, cos_a) =
                        (a.f(), a.f(), a.f(), a.f(), a.f(), a.f());
                    let cv = MillardCurves {
                        afl: mil_curve_read(a),
                        fv: mil_curve_read(a),
                        fvi: mil_curve_read(a),
                        fpe: mil_curve_read(a),
                        tfl: mil_curve_read(a),
                    };
                    let w = mil_warm_read(a);
                    let skip = a.b();
                    mil_warm_out(millard_warm_damped(
                        ac, fal, fpe, fse, beta, cos_a, &cv, &w, skip,
                    ))
                }),
                vec![
                    vals(&[0.5, 0.01, 1.0]),
                    vals(&[1.0, 0.5, 0.0]),
                    vals(&[0.0, 0.2]),
                    vals(&[0.5, 0.0, 1.2]),
                    vals(&[0.1, 0.01, 1.0]),
                    vals(&[0.995, 0.7]),
                    cv_words.iter().take(2).cloned().collect(),
                    fv_warms.clone(),
                    vals(&[0.0, 1.0]),
                ],
                tol(
                    16,
                    1.0,
                    "Newton in a segment's u to a tolerance, or the slow path's Newton on f_v",
                ),
            ),
            twin(
                "millard_warm_start",
                rf!(|a| {
                    let cv = MillardCurves {
                        afl: mil_curve_read(a),
                        fv: mil_curve_read(a),
                        fvi: mil_curve_read(a),
                        fpe: mil_curve_read(a),
                        tfl: mil_curve_read(a),
                    };
                    millard_warm_start(&cv)
                        .iter()
                        .flat_map(mil_warm_words)
                        .collect()
                }),
                vec![cv_words.clone()],
                tol(
                    48,
                    1.0,
                    "six segments located (control points, 8 bracketed Newton steps)",
                ),
            ),
            twin(
                "millard_eval",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    me(millard_eval(&p, a.f(), a.f(), a.f(), a.f()))
                }),
                vec![
                    both.clone(),
                    vals(&[len, len - 0.2 * lo, len + 0.2 * lo, ls]),
                    vals(&[0.0, 0.2, -0.5]),
                    vals(&[0.5, 0.01, 1.0]),
                    vals(&[0.0, 0.01 * ls, 0.04 * ls]),
                ],
                tol(16, 1.0, "curves (Bezier inversions), pennation (asin/cos) chained"),
            )
            .word(".v_m", tol(3360, 1.0, "the fiber velocity from the inverse force-velocity curve near its flat end: ill-conditioned, a few ulp of force give hundreds of velocity; the warm solves stop within their f32 test, 1e-5 in u, so the sides may differ by a step (measured 1120 ulp; 3x)"))
            .word(".d_dot", tol(3360, 1.0, "dL/dt - v_M/cos(alpha): carries v_M's error")),
            twin(
                "millard_stretch_of",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    vec![millard_stretch_of(&p, a.f(), a.f())]
                }),
                vec![
                    both.clone(),
                    vals(&[len, len - 0.2 * lo, len + 0.2 * lo]),
                    vals(&[lo, 0.8 * lo, 1.2 * lo, 1e-4]),
                ],
                tol(4, 0.0, "sin/cos"),
            ),
            twin(
                "millard_equilibrium",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    vec![millard_equilibrium(&p, a.f(), a.f())]
                }),
                vec![
                    both.clone(),
                    vals(&[len, len - 0.2 * lo, len + 0.2 * lo, ls]),
                    vals(&[0.5, 0.01, 1.0]),
                ],
                tol(16, 0.0, "a bisection on the curves"),
            ),
        ]),
        parity_only: vec![(
            "millard_eval_warm",
            "WGSL reads and updates the invocation's warm segments (the private mil_warm) that the Rust twin takes as an argument; millard_eval, which sets them and calls it, is compared here",
        )],
    }
}

fn lifemod_common() -> Unit {
    use hillbatch::models::lifemod_common::*;
    let m = ModelId::LifemodHill;
    let np = m.info().params.len();
    let d = param_sets(m)[0].clone();
    let l_ref = lifemod_sarcomere_length(d[L_REST], d[S_REF], d[S_REST]);
    let l_free = lifemod_sarcomere_length(d[L_REST], d[S_FREE], d[S_REST]);
    let ho = |h: HillOut<f32>| {
        vec![
            h.force, h.force_ce, h.force_pe, h.f_l, h.f_h, h.strain, h.v_r, h.pole,
        ]
    };
    Unit {
        name: "lifemod_common",
        module: Engine::Model(m),
        rust: &[include_str!("../../src/models/lifemod_common.rs")],
        wgsl: include_str!("../../shaders/lifemod_common.wgsl"),
        batches: one(vec![
            twin(
                "lifemod_f_max",
                rf!(|a| vec![lifemod_f_max(a.f(), a.f())]),
                vec![around(d[SIGMA_MAX]), around(d[PCSA])],
                EXACT,
            ),
            twin(
                "lifemod_sarcomere_length",
                rf!(|a| vec![lifemod_sarcomere_length(a.f(), a.f(), a.f())]),
                vec![
                    around(d[L_REST]),
                    vals(&[d[S_REF], d[S_FREE], 0.0]),
                    vals(&[d[S_REST], 1.0]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_f_l",
                rf!(|a| vec![lifemod_f_l(a.f(), a.f())]),
                vec![bp(&lin(0.0, 2.0, 41), &[1.0]), vals(&[d[S_K], 0.1, 1.0])],
                tol(8, 1.0, "one exp (normalised: tiny values count against 1)"),
            ),
            twin(
                "lifemod_f_h",
                rf!(|a| vec![lifemod_f_h(a.f(), a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(-1.5, 1.5, 31), &[-1.0, 0.0]),
                    vals(&[d[CE_SH], 0.5]),
                    vals(&[d[CE_SHL], 0.075]),
                    vals(&[d[CE_ML], 1.8]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_strain",
                rf!(|a| vec![lifemod_strain(a.f(), a.f())]),
                vec![
                    vals(&lin(0.5 * l_free, 2.0 * l_free, 16)),
                    vals(&[l_free, 0.1]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_in_pole",
                rf!(|a| vec![b2f(lifemod_in_pole(a.f(), a.f()))]),
                vec![bp(&[0.0, 0.5, 2.0], &[d[ASYM]]), vals(&[d[ASYM], 0.5])],
                EXACT,
            ),
            twin(
                "lifemod_passive_stress",
                rf!(|a| vec![lifemod_passive_stress(a.f(), a.f(), a.f())]),
                vec![
                    bp(&lin(-0.1, 1.2 * d[ASYM], 25), &[0.0, d[ASYM]]),
                    vals(&[d[K_PASS], 1.0]),
                    vals(&[d[ASYM], 0.5]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_ce_force",
                rf!(|a| {
                    let p = Params::from_slice(a.take(np));
                    let (f, f_l, f_h, v_r) = lifemod_ce_force(&p, a.f(), a.f(), a.f(), a.f());
                    vec![f, f_l, f_h, v_r]
                }),
                vec![
                    param_sets(m),
                    around(lifemod_f_max(d[SIGMA_MAX], d[PCSA])),
                    vals(&[l_ref, 0.7 * l_ref, 1.3 * l_ref, 0.0, 2.0 * l_ref]),
                    bp(&[0.0, 0.3 * d[V_MAX], -2.0 * d[V_MAX]], &[-d[V_MAX]]),
                    vals(&[0.5, 0.0, 1.0]),
                ],
                tol(16, 0.0, "one exp, of arguments up to ~10 where the spread parameter sets put l far from their l_ref (llvmpipe's exp loses about |x| ulp)"),
            ),
            twin(
                "lifemod_pe_force",
                rf!(|a| {
                    let p = Params::from_slice(a.take(np));
                    let (f, e) = lifemod_pe_force(&p, a.f());
                    vec![f, e]
                }),
                vec![
                    param_sets(m),
                    vals(&[l_free, 0.5 * l_free, 1.2 * l_free, 2.0 * l_free, 0.0]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_hill_forces",
                rf!(|a| {
                    let p = a.take(np).to_vec();
                    ho(lifemod_hill_forces(&p, a.f(), a.f(), a.f()))
                }),
                vec![
                    param_sets(m),
                    vals(&[l_ref, 0.7 * l_ref, 1.3 * l_ref, l_free, 2.0 * l_free]),
                    vals(&[0.0, -0.5 * d[V_MAX], 0.3 * d[V_MAX], -2.0 * d[V_MAX]]),
                    vals(&[0.5, 0.0, 1.0]),
                ],
                tol(8, 0.0, "one exp"),
            ),
        ]),
        parity_only: vec![],
    }
}

fn lifemod_simple() -> Unit {
    use hillbatch::models::lifemod_simple::*;
    Unit {
        name: "lifemod_simple",
        module: Engine::Model(ModelId::LifemodSimple),
        rust: &[include_str!("../../src/models/lifemod_simple.rs")],
        wgsl: include_str!("../../shaders/lifemod_simple.wgsl"),
        batches: one(vec![twin(
            "lifemod_simple_force",
            rf!(|a| vec![lifemod_simple_force(a.f(), a.f(), a.f(), a.f())]),
            vec![
                vals(&[0.5, 0.0, 1.0]),
                around(250.0),
                vals(&[1.0, 0.5, 0.0]),
                vals(&[0.0, 10.0, -5.0]),
            ],
            EXACT,
        )]),
        parity_only: vec![],
    }
}

fn lifemod_hill() -> Unit {
    // the open-loop Hill muscle is all lifemod_common's: no function of its own
    Unit {
        name: "lifemod_hill",
        module: Engine::Model(ModelId::LifemodHill),
        rust: &[include_str!("../../src/models/lifemod_hill.rs")],
        wgsl: include_str!("../../shaders/lifemod_hill.wgsl"),
        batches: vec![],
        parity_only: vec![],
    }
}

fn lifemod_pid() -> Unit {
    use hillbatch::models::lifemod_pid::*;
    Unit {
        name: "lifemod_pid",
        module: Engine::Model(ModelId::LifemodPid),
        rust: &[include_str!("../../src/models/lifemod_pid.rs")],
        wgsl: include_str!("../../shaders/lifemod_pid.wgsl"),
        batches: one(vec![
            twin(
                "lifemod_pid_error",
                rf!(|a| vec![lifemod_pid_error(a.f(), a.f())]),
                vec![vals(&[0.1, 0.09, 0.11, 0.0]), vals(&[0.1, 0.095])],
                EXACT,
            ),
            twin(
                "lifemod_pid_command",
                rf!(|a| vec![lifemod_pid_command(
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f(),
                    a.f()
                )]),
                vec![
                    vals(&[100.0, 0.0]),
                    vals(&[200.0, 0.0]),
                    vals(&[5.0, 0.0]),
                    vals(&[0.01, -0.01, 0.0]),
                    vals(&[0.001, -0.002]),
                    vals(&[0.1, -0.3]),
                ],
                EXACT,
            ),
            twin(
                "lifemod_pid_integral_rate",
                rf!(|a| vec![lifemod_pid_integral_rate(a.f(), a.f(), a.f())]),
                vec![
                    bp(&[0.01, -0.01, 0.3], &[0.0]),
                    bp(&[0.5, 2.0, -1.0], &[0.0, 1.0]),
                    vals(&[0.0, 0.5, 1.0]),
                ],
                EXACT,
            ),
        ]),
        parity_only: vec![],
    }
}

/// A cubic Hermite segment on the twin tables' arbitrary words: slopes of
/// ~10 against secants of ~1 make its value and rate cancel terms up to
/// ~64, and llvmpipe may contract the mul-add chain into fma.
const HERMITE: Tol = Tol {
    ulp: 4,
    scale: 64.0,
    why: "cubic hermite: terms up to ~64 cancel on these arbitrary words; llvmpipe may fuse its mul-adds",
};

fn paths() -> Unit {
    use hillbatch::curves::{curve_lookup, curve_lookup_bisect};
    use hillbatch::paths::*;
    // strictly increasing words: any (offset, length) reads a valid table
    let tables: Vec<f32> = (0..40)
        .map(|j| 0.5 * j as f32 + 0.1 * (j as f32).sin())
        .collect();
    let t1 = tables.clone();
    let t2 = tables.clone();
    let t3 = tables.clone();
    let t4 = tables.clone();
    let t5 = tables.clone();
    let t6 = tables.clone();
    let mut xs = lin(-1.0, 20.0, 43);
    xs.extend(tables.iter().take(20));
    let pk = |kind: u32, p: &[f32]| {
        let mut v = vec![kind as f32];
        v.extend_from_slice(p);
        v.resize(9, 0.0);
        v
    };
    let path_vals = vec![
        pk(PATH_CONSTANT, &[0.7]),
        pk(PATH_STEP, &[0.1, 0.9, 5.0]),
        pk(PATH_PULSE, &[0.0, 1.0, 2.0, 7.0]),
        pk(PATH_PULSE_TRAIN, &[0.0, 1.0, 1.0, 4.0, 1.5, 3.0]),
        pk(PATH_PULSE_TRAIN, &[0.2, 0.8, 0.0, 3.0, 3.0, 0.0]),
        pk(PATH_PULSE_TRAIN, &[0.0, 1.0, 0.5, 0.1, 0.05, 0.0]),
        pk(PATH_RAMP, &[0.1, 0.002, 2.0, 12.0]),
        pk(PATH_SINE, &[0.1, 0.01, 0.3, 0.5]),
        pk(PATH_TABLE, &[0.0, 8.0]),
        pk(PATH_TABLE, &[3.0, 1.0]),
        pk(PATH_TABLE, &[2.0, 5.0]),
    ];
    // hermite tables (slopes read from the words after the values)
    let hermite_vals = vec![
        pk(PATH_TABLE, &[0.0, 8.0, 1.0]),
        pk(PATH_TABLE, &[2.0, 5.0, 1.0]),
        pk(PATH_TABLE, &[10.0, 3.0, 1.0]),
    ];
    let svals = bp(&lin(-2.0, 30.0, 65), &[0.0, 2.0, 5.0, 7.0, 12.0, 1.0, 4.0]);
    let svals2 = svals.clone();
    let setup = Setup {
        label: "tables",
        tables,
        ..Default::default()
    };
    Unit {
        name: "paths",
        module: Engine::Model(ModelId::LinearHill),
        rust: &[
            include_str!("../../src/curves.rs"),
            include_str!("../../src/paths.rs"),
            include_str!("../../src/real.rs"),
        ],
        wgsl: hillbatch::shader::PATHS_WGSL,
        batches: vec![Batch {
            setup,
            twins: vec![
                twin(
                    "expm1",
                    rf!(|a| vec![hillbatch::real::expm1(a.f())]),
                    vec![bp(
                        &lin(-2.0, 2.0, 81),
                        &[0.1, -0.1, 0.0, 1e-6, 88.0, -88.0],
                    )],
                    tol(
                        32,
                        0.0,
                        "exp(x) - 1 for |x| up to 88: llvmpipe's exp loses about |x| ulp",
                    ),
                ),
                twin(
                    "curve_lookup",
                    rf!(|a| {
                        let (off, len, x) = (a.u() as usize, a.u() as usize, a.f());
                        let (y, dy) = curve_lookup(&t1, off, len, x);
                        vec![y, dy]
                    }),
                    vec![
                        vals(&[0.0, 3.0, 10.0]),
                        vals(&[4.0, 0.0, 1.0, 2.0, 9.0]),
                        bp(&xs, &[]),
                    ],
                    EXACT,
                ),
                twin(
                    "curve_lookup_bisect",
                    rf!(|a| {
                        let (off, len, x) = (a.u() as usize, a.u() as usize, a.f());
                        // outside the table it gives the end segments (its callers hold the ends)
                        vec![curve_lookup_bisect(&t6[off..off + len], x) as f32]
                    }),
                    vec![
                        vals(&[0.0, 3.0, 10.0]),
                        vals(&[2.0, 5.0, 9.0]),
                        bp(&xs, &[]),
                    ],
                    EXACT,
                ),
                twin(
                    "table_segment",
                    rf!(|a| {
                        let (off, len, x) = (a.u() as usize, a.u() as usize, a.f());
                        let j = table_segment(&t3[off..off + len], x);
                        vec![j as f32]
                    }),
                    vec![
                        vals(&[0.0, 3.0, 10.0]),
                        vals(&[1.0, 2.0, 9.0]),
                        bp(&xs, &[]),
                    ],
                    EXACT,
                ),
                twin(
                    "eval_path_table",
                    rf!(|a| {
                        let (off, len) = (a.u() as usize, a.u() as usize);
                        let hermite = a.b();
                        let (x, mid) = (a.f(), a.f());
                        let (y, dy) = eval_path_table(&t4, off, len, hermite, x, mid);
                        vec![y, dy]
                    }),
                    vec![
                        vals(&[0.0, 3.0, 10.0]),
                        vals(&[1.0, 2.0, 7.0]),
                        vals(&[0.0, 1.0]),
                        bp(&xs, &[]),
                        vals(&[-1.0, 0.5, 2.6, 4.0, 9.3]),
                    ],
                    HERMITE,
                ),
                twin(
                    "eval_path",
                    rf!(|a| {
                        let kind = a.u();
                        let p: [f32; 7] = a.arr();
                        let _ = a.f();
                        let pp = PackedPath { kind, p };
                        let (s, mid, inv_h) = (a.f(), a.f(), a.f());
                        let _hint = a.u();
                        let (v, dv) = eval_path(&pp, &t2, s, mid, inv_h);
                        vec![v, dv]
                    }),
                    vec![
                        path_vals,
                        svals,
                        vals(&[-0.5, 2.5, 5.5, 7.0]),
                        vals(&[1000.0, 1.0, 4000.0]),
                        vals(&[PATH_ANY as f32]),
                    ],
                    tol(4, 0.0, "sin and cos"),
                ),
                // the hermite branch at inv_h = 1 (the rate's one product
                // with inv_h is an IEEE op, covered above)
                twin(
                    "eval_path",
                    rf!(|a| {
                        let kind = a.u();
                        let p: [f32; 7] = a.arr();
                        let _ = a.f();
                        let pp = PackedPath { kind, p };
                        let (s, mid, inv_h) = (a.f(), a.f(), a.f());
                        let _hint = a.u();
                        let (v, dv) = eval_path(&pp, &t5, s, mid, inv_h);
                        vec![v, dv]
                    }),
                    vec![
                        hermite_vals,
                        svals2,
                        vals(&[-0.5, 2.5, 5.5, 7.0]),
                        vals(&[1.0]),
                        vals(&[PATH_ANY as f32]),
                    ],
                    HERMITE,
                ),
            ],
        }],
        parity_only: vec![],
    }
}

/// A chain's constants in the WGSL struct's order (`n` as a u32 word).
fn chain_consts_words(c: &hillbatch::chain::ChainConsts<f32>) -> Vec<f32> {
    vec![
        c.n as f32,
        c.m,
        c.f_max,
        c.l_opt,
        c.a_rel,
        c.b_rel,
        c.dw_asc,
        c.nu_asc,
        c.dw_des,
        c.nu_des,
        c.q,
        c.s_ecc,
        c.f_ecc,
        c.fv_linear,
    ]
}

fn chain_consts_read(a: &mut A) -> hillbatch::chain::ChainConsts<f32> {
    hillbatch::chain::ChainConsts {
        n: a.u() as usize,
        m: a.f(),
        f_max: a.f(),
        l_opt: a.f(),
        a_rel: a.f(),
        b_rel: a.f(),
        dw_asc: a.f(),
        nu_asc: a.f(),
        dw_des: a.f(),
        nu_des: a.f(),
        q: a.f(),
        s_ecc: a.f(),
        f_ecc: a.f(),
        fv_linear: a.f(),
    }
}

fn gunther2012_chain() -> Unit {
    use hillbatch::chain::*;
    // the defaults (preset `small`) and one parameter changed at a time
    let d: [f64; N_PARAMS] = std::array::from_fn(|k| PARAMS[k].default);
    let mut rows = vec![d];
    for (k, v) in [
        (P_FV_LINEAR, 1.0),
        (P_I_M, 4.0),
        (P_F_ECC, 1.8),
        (P_S_ECC, 1.0),
        (P_Q, 0.3),
        (P_A_REL, 0.25),
        (P_B_REL, 3.0),
    ] {
        let mut r = d;
        r[k] = v;
        rows.push(r);
    }
    let consts: Vec<Vec<f32>> = rows
        .iter()
        .map(|r| chain_consts_words(&ChainConsts::<f32>::from_row(r)))
        .collect();
    let fm = d[P_F_MAX] as f32;
    let lo = d[P_L_M_OPT] as f32;
    let tiny = TINY as f32;
    let v = || bp(&[0.0, 0.05, -0.05, 0.2, -0.2, 1.0], &[0.0]);
    let qf = || vals(&[1.0, 0.5, 0.0, 0.9, 1e-6]);
    let dqf = || vals(&[0.0, 10.0 / lo, -10.0 / lo]);
    let three = |r: [f32; 3]| r.to_vec();
    let two = |r: (f32, f32)| vec![r.0, r.1];
    let on_arrays = "reads and writes the module's per-chain work arrays (ChainWork in Rust, private arrays in WGSL); covered by the chain's whole-run parity (tests/all/chain.rs)";
    Unit {
        name: "gunther2012_chain",
        module: Engine::Chain,
        rust: &[include_str!("../../src/chain/mod.rs")],
        wgsl: hillbatch::chain::gpu::CHAIN_WGSL,
        batches: one(vec![
            twin(
                "chain_guard",
                rf!(|a| vec![chain_guard(a.f())]),
                vec![bp(&[1.0, -1.0, 0.0, -0.0, 1e6, -1e-6], &[tiny, -tiny])],
                EXACT,
            ),
            twin(
                "chain_f_isom",
                rf!(|a| two(chain_f_isom(a.f(), a.f(), a.f(), a.f(), a.f()))),
                vec![
                    bp(&lin(0.3, 1.8, 31), &[1.0]),
                    vals(&[d[P_DW_ASC] as f32, 0.45]),
                    vals(&[d[P_NU_ASC] as f32, 1.5]),
                    vals(&[d[P_DW_DES] as f32, 0.45]),
                    vals(&[d[P_NU_DES] as f32, 2.0]),
                ],
                tol(8, 1.0, "exp(-pow(z, nu)) and its slope (normalised: tiny values count against 1)"),
            ),
            twin(
                "chain_hill_consts",
                rf!(|a| {
                    let c = chain_consts_read(a);
                    two(chain_hill_consts(&c, a.f(), a.f()))
                }),
                vec![consts.clone(), qf(), v()],
                EXACT,
            ),
            twin(
                "chain_hyperbola",
                rf!(|a| {
                    let c = chain_consts_read(a);
                    three(chain_hyperbola(&c, a.f(), a.f(), a.f()))
                }),
                vec![consts.clone(), qf(), dqf(), v()],
                EXACT,
            ),
            twin(
                "chain_linearised",
                rf!(|a| {
                    let c = chain_consts_read(a);
                    three(chain_linearised(&c, a.f(), a.f(), a.f()))
                }),
                vec![consts.clone(), qf(), dqf(), v()],
                EXACT,
            ),
            twin(
                "chain_ce_force",
                rf!(|a| {
                    let c = chain_consts_read(a);
                    three(chain_ce_force(&c, a.f(), a.f()))
                }),
                vec![
                    consts.clone(),
                    bp(&[0.0, 0.2 * lo, -0.2 * lo, 0.5 * lo, -0.5 * lo], &[0.0]),
                    v(),
                ],
                tol(16, fm, "f_isom (exp of pow) through the hyperbola (forces: tiny values count against F_max)"),
            ),
            twin(
                "chain_step_scales",
                rf!(|a| {
                    let c = chain_consts_read(a);
                    two(chain_step_scales(&c, a.f()))
                }),
                vec![consts.clone(), vals(&[1e-4, 1e-3, 1e-5, 0.0])],
                EXACT,
            ),
        ]),
        parity_only: vec![
            ("chain_eval", on_arrays),
            ("chain_factor", on_arrays),
            ("chain_solve", on_arrays),
            ("chain_ros2_step", on_arrays),
            ("chain_state_ok", on_arrays),
            ("chain_outputs", on_arrays),
            ("chain_channel", on_arrays),
        ],
    }
}

fn integrate() -> Unit {
    use hillbatch::integrate::*;
    use hillbatch::paths::*;
    let four = |v: &[[f32; 4]]| v.iter().map(|x| x.to_vec()).collect::<Vec<_>>();
    let generic = "generic over the model (Rust `M: Model`, WGSL the module's model_* functions) and fed by the run's Ctx; covered by the whole-run parity of every model (tests/all/parity.rs)";
    Unit {
        name: "integrate",
        module: Engine::Model(ModelId::Martins1998),
        rust: &[include_str!("../../src/integrate.rs")],
        wgsl: hillbatch::shader::INTEGRATE_WGSL,
        batches: one(vec![
            twin(
                "held_kind",
                rf!(|a| vec![b2f(held_kind(a.u()))]),
                vec![vals(&[
                    PATH_CONSTANT as f32,
                    PATH_STEP as f32,
                    PATH_PULSE as f32,
                    PATH_PULSE_TRAIN as f32,
                    PATH_RAMP as f32,
                    PATH_SINE as f32,
                    PATH_TABLE as f32,
                    PATH_ANY as f32,
                ])],
                EXACT,
            ),
            twin(
                "load_force",
                rf!(|a| {
                    let ld = hillbatch::plan::PackedLoad {
                        mass: a.f(),
                        x0: a.f(),
                        v0: a.f(),
                        force: a.f(),
                        force_after: a.f(),
                        t_step: a.f(),
                        gravity: a.f(),
                        stiffness: a.f(),
                        rest: a.f(),
                        damping: a.f(),
                    };
                    vec![load_force(&ld, a.f(), a.f(), a.f())]
                }),
                vec![
                    vec![
                        vec![1.0, 0.1, 0.0, 10.0, 20.0, 50.0, -9.81, 100.0, 0.1, 2.0],
                        vec![0.5, 0.2, 0.1, 0.0, -5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                        vec![2.0, 0.1, 0.0, 1e3, 1e3, 1e9, 9.81, 1e4, 0.12, 50.0],
                    ],
                    bp(&[0.0, 10.0, 100.0], &[50.0]),
                    vals(&[0.1, 0.12, 0.0]),
                    vals(&[0.0, 0.3, -1.0]),
                ],
                EXACT,
            ),
            twin(
                "compensated_add",
                rf!(|a| {
                    let (x, d, c): ([f32; 4], [f32; 4], [f32; 4]) = (a.arr(), a.arr(), a.arr());
                    let _one = a.f();
                    let (r, cc) = compensated_add(&x, &d, &c);
                    r.iter().chain(cc.iter()).copied().collect()
                }),
                vec![
                    four(&[[1.0, 0.1, -3.0, 1e6], [0.5, 1e-8, 0.0, -1.0]]),
                    four(&[[1e-8, 3e-9, 1e-3, 0.1], [-1e-7, 0.5, 1e-12, 7.0]]),
                    four(&[[0.0; 4], [1e-9, -2e-9, 3e-17, -1e-3]]),
                    vals(&[1.0]),
                ],
                tol(
                    0,
                    0.0,
                    "Kahan summation: bit-exact (the `one` keeps the compiler from folding it)",
                ),
            ),
        ]),
        parity_only: vec![
            ("inputs_at", generic),
            ("stage", generic),
            ("step_increment", generic),
        ],
    }
}
