//! Twins checked function by function (issue 14, item 3): the engine's
//! hand-written WGSL against its Rust. (The models have no hand-written
//! WGSL: theirs is generated from their Rust, issue 25, and
//! `tests/all/traced.rs` checks it against the Rust point by point.)
//!
//! Every function that the engine's Rust files (curves, paths, integrators)
//! and their WGSL files share by name (and those of the gunther2012-chain
//! engine, `src/chain/mod.rs` and `shaders/gunther2012_chain.wgsl`, run in
//! the chain's own module) is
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

/// The comparison is sharp: a Rust twin changed by 4e-4 (`expm1` scaled
/// by 1.0004) fails, and the failure names the function, its inputs and
/// both values.
#[test]
fn a_changed_constant_is_caught() {
    with_gpu(|_| {
        let mut u = paths();
        let t = u.batches[0]
            .twins
            .iter_mut()
            .find(|t| t.name == "expm1")
            .expect("expm1 in the table");
        t.rust = rf!(|a| vec![hillbatch::real::expm1(a.f()) * 1.0004]);
        let found = run_unit(&u);
        let f = found.iter().find(|f| f.name == "expm1").unwrap();
        assert!(
            !f.failures.is_empty(),
            "the changed constant went unnoticed"
        );
        assert!(
            f.failures[0].contains("paths::expm1") && f.failures[0].contains("rust"),
            "{}",
            f.failures[0]
        );
        // and the unchanged functions of the same dispatch still pass
        assert!(found
            .iter()
            .filter(|f| f.name != "expm1")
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
    assert!(n >= 10, "only {n} shared functions found");
    // drop one function from a unit's table: the check names it
    let mut u = paths();
    u.batches[0].twins.retain(|t| t.name != "curve_lookup");
    let (src, range) = unit_module(&u);
    let module = parse(&src, u.name);
    let e = table_check(&u, &module, &range).expect_err("a missing twin is caught");
    assert!(e.contains("\"curve_lookup\""), "{e}");
}

// ---------------------------------------------------------------------------
// the table: each unit's twin functions, once

const fn tol(ulp: u32, scale: f32, why: &'static str) -> Tol {
    Tol { ulp, scale, why }
}

fn units() -> Vec<Unit> {
    vec![paths(), integrate(), gunther2012_chain()]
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
