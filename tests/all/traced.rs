//! The tracer (issue 25, item 1): `hillbatch::trace` records a model's Rust
//! on `Sym` and prints its WGSL entry points. Checked here: the graph
//! (hash-consing, folding, the loop combinator), f32 literals read back by
//! naga bit for bit, every generated module validates, and the generated
//! entry points (`model_init`, `model_deriv`, `model_outputs`,
//! `model_clamped`, `model_force_scale`) of every model in
//! [`ModelId::ALL`] agree point by point with the Rust they were traced from,
//! run at `T = f32` on the CPU: the GPU (llvmpipe here) runs the generated
//! module alone (`shader::module_source`, no hand-written model
//! file) over each model's grid of parameters, inputs and states, and each
//! result word is held within 3 times the distance measured on this commit
//! (ulp of the Rust value, or of the word's scale for a result near zero;
//! bools equal); the table, what it measured and why, is in the report the
//! test prints (`HILLBATCH_PARITY_MEASURE=1` prints the figures without
//! failing, `TRACED_WORST=1` the worst point of each result word). A
//! constant of the generated martins1998 changed by 1e-4 fails it.

use crate::common::with_gpu;
use crate::twins::{
    build_arg, dispatch, find_fn, flatten, param_sets, parse, points, prod, ulps, vals, width,
    Setup, Word,
};
use hillbatch::real::Real;
use hillbatch::shader::{module_source, DRIVER_BINDINGS};
use hillbatch::trace::graph::{Input, Op};
use hillbatch::trace::{f32_literal, trace, Sym};
use hillbatch::ModelId;
use std::fmt::Write as _;

// ---------------------------------------------------------------------------
// the graph, without a GPU

#[test]
fn trace_shares_subexpressions_and_folds_exact_constants() {
    let (g, (a, b, c)) = trace(|| {
        let l = Sym::input(Input::Length);
        // l*l twice is one node; 2*3 folds; x*1 and x-0 are x
        let a = l * l + l * l;
        let b = Sym::c(2.0) * Sym::c(3.0);
        let c = (l * Sym::one()) - Sym::zero();
        (a, b, c)
    });
    let muls = g
        .nodes
        .iter()
        .filter(|n| matches!(n, Op::Bin(hillbatch::trace::graph::Bin::Mul, ..)))
        .count();
    assert_eq!(muls, 1, "{:?}", g.nodes);
    assert_eq!(g.constant(b.0), Some(6.0));
    assert_eq!(g.nodes[c.0 as usize], Op::Input(Input::Length));
    assert!(matches!(g.nodes[a.0 as usize], Op::Bin(..)));
    // transcendental functions of constants do not fold (the GPU's differ)
    let (g, e) = trace(|| Sym::c(1.0).exp());
    assert_eq!(g.constant(e.0), None);
    // a constant mask selects at trace time
    let (g, s) = trace(|| {
        let l = Sym::input(Input::Length);
        Sym::select(l, Sym::c(7.0), Sym::c(1.0).cmp_lt(Sym::c(2.0)))
    });
    assert_eq!(g.constant(s.0), Some(7.0));
}

#[test]
fn repeat_runs_on_numbers_and_records_one_loop() {
    // numbers: the loop itself (f64, f32)
    let [x] = f64::repeat(10, [1.0], |[x]| [x * 0.5 + 1.0]);
    let mut y = 1.0f64;
    for _ in 0..10 {
        y = y * 0.5 + 1.0;
    }
    assert_eq!(x, y);
    let [a, b] = f32::repeat(3, [1.0, 2.0], |[a, b]| [b, a + b]);
    assert_eq!((a, b), (5.0, 8.0));
    // a trace: one loop, its invariant part hoisted
    let (g, r) = trace(|| {
        let l = Sym::input(Input::Length);
        Sym::repeat(48, [Sym::zero(), l], |[lo, hi]| {
            let k = l.exp(); // loop-invariant
            let mid = Sym::c(0.5) * (lo + hi);
            let up = (mid * k).cmp_gt(Sym::one());
            [Sym::select(mid, lo, up), Sym::select(hi, mid, up)]
        })
    });
    assert_eq!(g.loops.len(), 1);
    let exp = g
        .nodes
        .iter()
        .position(|n| matches!(n, Op::Un(hillbatch::trace::graph::Un::Exp, _)))
        .unwrap();
    assert_eq!(g.scope[exp], None, "exp(l) is hoisted out of the loop");
    let wgsl = hillbatch::trace::block(
        &g,
        &[],
        &hillbatch::trace::Ret::Vec4([r[0].0, r[1].0, r[0].0, r[1].0]),
        "",
        4,
    );
    assert_eq!(wgsl.matches("for (").count(), 1, "{wgsl}");
    let (before, inside) = wgsl.split_once("for (").unwrap();
    assert!(before.contains("exp(inp.length)"), "{wgsl}");
    assert!(!inside.contains("exp("), "{wgsl}");
}

#[test]
fn f32_literals_read_back_as_the_same_bits() {
    let mut vs: Vec<f32> = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.1,
        -0.1,
        1.0 / 3.0,
        0.5,
        100.0,
        1e-15,
        1e15,
        1e16,
        1e17,
        1e38,
        -1e38,
        16_777_216.0,
        16_777_218.0,
        f32::MAX,
        f32::MIN,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        f32::EPSILON,
        f32::from_bits(1), // the smallest subnormal
        f32::MIN_POSITIVE / 3.0,
        5.0f64.atan() as f32,
        std::f32::consts::FRAC_PI_4,
        std::f32::consts::PI,
        (1.0f64 / 6.0) as f32,
    ];
    // and 4000 finite bit patterns (splitmix64)
    let mut s: u64 = 25;
    while vs.len() < 4000 {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        let v = f32::from_bits((z ^ (z >> 31)) as u32);
        if v.is_finite() {
            vs.push(v);
        }
    }
    let src: String = vs
        .iter()
        .enumerate()
        .map(|(k, v)| format!("const c{k}: f32 = {};\n", f32_literal(*v)))
        .collect();
    let module = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("literals: {}", e.emit_to_string(&src)));
    let mut n = 0;
    for (_, c) in module.constants.iter() {
        let k: usize = c.name.as_deref().unwrap()[1..].parse().unwrap();
        let got = match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::F32(v)) => v,
            ref other => panic!(
                "c{k} = {}: not an f32 literal: {other:?}",
                f32_literal(vs[k])
            ),
        };
        assert_eq!(
            got.to_bits(),
            vs[k].to_bits(),
            "literal {} of {:e} ({:#010x}) reads back as {got:e} ({:#010x})",
            f32_literal(vs[k]),
            vs[k],
            vs[k].to_bits(),
            got.to_bits()
        );
        n += 1;
    }
    assert_eq!(n, vs.len());
    // the non-finite values are bitcasts, valid where a value is
    for v in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
        let src = format!("fn f() -> f32 {{ return {}; }}\n", f32_literal(v));
        parse(&src, "non-finite literal");
    }
}

#[test]
fn every_generated_module_validates() {
    for m in ModelId::ALL {
        let src = module_source(m);
        let module = parse(&src, &format!("{m} (generated)"));
        assert_eq!(module.entry_points.len(), 1, "{m}: one entry point");
        let text = hillbatch::trace::generated_wgsl(m);
        for f in [
            "model_init",
            "model_deriv",
            "model_outputs",
            "model_clamped",
            "model_force_scale",
        ] {
            assert!(text.contains(&format!("fn {f}(")), "{m}: no {f} in\n{text}");
        }
        eprintln!(
            "traced: {m}: {} lines, {} lets, {} loops",
            text.lines().count(),
            text.matches("let ").count(),
            text.matches("for (").count()
        );
    }
    // martins1998's initial bisection is one loop, not 48 unrolled halvings
    let text = hillbatch::trace::generated_wgsl(ModelId::Martins1998);
    assert_eq!(text.matches("for (").count(), 1, "{text}");
    assert!(text.contains("< 48u"), "{text}");
}

#[test]
fn shader_subcommand_prints_the_generated_wgsl() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(["shader", "martins1998"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text, hillbatch::trace::generated_wgsl(ModelId::Martins1998));
    // every model's generated part, and the whole module the GPU compiles
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(["shader", "millard2012", "--module"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        module_source(ModelId::Millard2012)
    );
}

// ---------------------------------------------------------------------------
// generated WGSL vs the model's Rust at f32, on the GPU

/// The entry points compared, and the argument grids of each.
const FNS: [&str; 5] = [
    "model_init",
    "model_deriv",
    "model_outputs",
    "model_clamped",
    "model_force_scale",
];

/// A model's grids: inputs `(t, L, L̇, drive)`, integrator states, given
/// public states.
fn grids(m: ModelId) -> (Vec<Vec<f32>>, Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let defaults = m.info().defaults();
    let lr = m.reference_length(&defaults) as f32;
    let t = vec![0.0, 0.25];
    let len: Vec<f32> = [1.0, 0.9, 1.1, 0.5, 1.5, 0.0, 2.0, 1.02]
        .iter()
        .map(|k| k * lr)
        .collect();
    let vel: Vec<f32> = [0.0, 0.1, -0.1, 1.0, -1.0, 5.0, -5.0, 1e-3]
        .iter()
        .map(|k| k * lr)
        .collect();
    let drive = if m.info().drive == hillbatch::model::DriveKind::TargetLength {
        // a target length near the length, so the command is not saturated
        [1.0, 0.99, 1.01, 0.995, 1.005, 0.9, 1.1]
            .iter()
            .map(|k| k * lr)
            .collect()
    } else {
        vec![0.5, 0.0, 1.0, 0.01, -0.5, 1.5, 0.3]
    };
    let inputs = prod(&[t, len, vel, drive]);
    let z = vec![0.0];
    let states = match m {
        ModelId::Martins1998 => prod(&[
            vec![0.5, 0.0, 1.0, 0.01, 0.3],
            vec![0.01, 0.0, 0.03, -0.01, 0.001, 0.1, 0.005],
            z.clone(),
            z.clone(),
        ]),
        ModelId::LinearHill => prod(&[
            vec![100.0, 0.0, -50.0, 1000.0, 1e4, 3.0],
            z.clone(),
            z.clone(),
            z.clone(),
        ]),
        ModelId::Mujoco => prod(&[
            vec![0.3, 0.0, 1.0, 0.01, 1.2, -0.1, 0.7],
            z.clone(),
            z.clone(),
            z.clone(),
        ]),
        ModelId::LifemodSimple | ModelId::LifemodHill => {
            // stateless; a load's position and velocity may sit in x.x, x.y
            prod(&[vec![0.0, 0.1], vec![0.0, -1.0], z.clone(), z.clone()])
        }
        // around the model's own initial state at the defaults
        _ => {
            let x0 = init_f64(m, &defaults, lr as f64);
            let n = m.info().states.len();
            let comps: Vec<Vec<f32>> = (0..4)
                .map(|k| {
                    if k < n {
                        [1.0, 0.9, 1.1, 0.5, 0.0, 1.5]
                            .iter()
                            .map(|f| f * x0[k] as f32)
                            .collect()
                    } else {
                        z.clone()
                    }
                })
                .collect();
            prod(&comps)
        }
    };
    let given = prod(&[vec![0.3, 1.0, 0.0], vec![0.5 * lr, 0.05, 0.0], z.clone(), z]);
    (inputs, states, given)
}

/// The f64 initial state of `m` at parameters `p`, length `len`, drive 0.5.
fn init_f64(m: ModelId, p: &[f64], len: f64) -> [f64; 4] {
    use hillbatch::model::{Inputs, Model};
    use hillbatch::models::*;
    let cv = zero_curves::<f64>();
    let inp = Inputs {
        t: 0.0,
        length: len,
        velocity: 0.0,
        drive: if m == ModelId::LifemodPid { len } else { 0.5 },
    };
    match m {
        ModelId::Thelen2003 => thelen2003::Thelen2003::init(p, &cv, &inp, None),
        ModelId::DeGroote2016 => degroote2016::DeGroote2016::init(p, &cv, &inp, None),
        ModelId::Haeufle2014 => haeufle2014::Haeufle2014::init(p, &cv, &inp, None),
        ModelId::Millard2012 => millard2012::Millard2012::init(p, &cv, &inp, None),
        // the integral starts at 0: a spread around a small one
        ModelId::LifemodPid => [1e-3, 0.0, 0.0, 0.0],
        // no state
        ModelId::LsdynaMat15 => [0.0; 4],
        other => panic!("{other}: no initial state here"),
    }
}

/// The load curves both sides read: every slot `CURVE_ZERO` (value 0), as
/// [`init_f64`]'s. The GPU's are the same: `Setup::default()` binds zero
/// slot words, and the generic pipeline's `SLOT_MODE_k` overrides
/// (`shader::prelude`) are `CURVE_ZERO`, so the generated `slot_eval` is 0
/// and `slot_mode(k) == mode` holds for `CURVE_ZERO` only.
fn zero_curves<T: Real>() -> hillbatch::model::Curves<'static, T> {
    use hillbatch::model::{CurveSlot, Curves, CURVE_ZERO, MAX_CURVE_SLOTS};
    Curves {
        slots: [CurveSlot {
            mode: CURVE_ZERO,
            off: 0,
            len: 0,
            value: T::zero(),
        }; MAX_CURVE_SLOTS],
        tables: &[],
    }
}

/// The Rust twin of the generated entry point `name` of model `M` at
/// `T = f32`, on the flat argument words `w` of one point (in the order
/// naga flattens the WGSL signature: the parameters, `Inputs` as `t, L,
/// L̇, drive`, then the state or the given state and `has_given`); the
/// result words in the order `flatten` lists the WGSL result's.
fn rust_f32<M: hillbatch::model::Model>(name: &str, w: &[f32]) -> Vec<f32> {
    use hillbatch::model::{At, Inputs, State};
    let np = M::info().params.len();
    let (p, rest) = w.split_at(np);
    if name == "model_force_scale" {
        assert!(rest.is_empty());
        return vec![M::force_scale(p)];
    }
    let cv = zero_curves::<f32>();
    let inp = Inputs {
        t: rest[0],
        length: rest[1],
        velocity: rest[2],
        drive: rest[3],
    };
    let x: State<f32> = [rest[4], rest[5], rest[6], rest[7]];
    let b2f = |b: bool| if b { 1.0 } else { 0.0 };
    match name {
        "model_init" => {
            assert_eq!(rest.len(), 9);
            let zero: State<f32> = [0.0; 4];
            let at = At {
                p,
                cv: &cv,
                inp: &inp,
                x: &zero,
            };
            M::init_at(at, (rest[8] != 0.0).then_some(&x)).to_vec()
        }
        "model_deriv" => M::deriv(p, &cv, &inp, &x).to_vec(),
        "model_outputs" => {
            let o = M::outputs(p, &cv, &inp, &x);
            std::iter::once(o.force)
                .chain(o.channels)
                .chain(o.state)
                .collect()
        }
        "model_clamped" => vec![b2f(M::clamped(p, &cv, &inp, &x))],
        other => panic!("no Rust twin for {other}"),
    }
}

/// [`rust_f32`], each evaluation from a cold start: a model that holds
/// values between its evaluations (millard2012's warm segments, in a
/// thread-local cache on the CPU while the parameter row is the same) is
/// evaluated in a thread of its own, as the GPU kernel calls `model_reset`
/// (`Model::held_reset`) before every call.
fn rust_cold<M: hillbatch::model::Model>(name: &str, w: &[f32]) -> Vec<f32> {
    let np = M::info().params.len();
    if name != "model_force_scale" && !M::held_reset(&w[..np]).is_empty() {
        std::thread::scope(|s| s.spawn(|| rust_f32::<M>(name, w)).join().unwrap())
    } else {
        rust_f32::<M>(name, w)
    }
}

/// The Rust twins of model `m`'s generated entry points.
fn rust_of(m: ModelId) -> fn(&str, &[f32]) -> Vec<f32> {
    use hillbatch::models::*;
    match m {
        ModelId::Martins1998 => rust_cold::<martins1998::Martins1998>,
        ModelId::LinearHill => rust_cold::<linear_hill::LinearHill>,
        ModelId::DeGroote2016 => rust_cold::<degroote2016::DeGroote2016>,
        ModelId::Mujoco => rust_cold::<mujoco::Mujoco>,
        ModelId::LifemodSimple => rust_cold::<lifemod_simple::LifemodSimple>,
        ModelId::LifemodHill => rust_cold::<lifemod_hill::LifemodHill>,
        ModelId::Thelen2003 => rust_cold::<thelen2003::Thelen2003>,
        ModelId::Haeufle2014 => rust_cold::<haeufle2014::Haeufle2014>,
        ModelId::LifemodPid => rust_cold::<lifemod_pid::LifemodPid>,
        ModelId::LsdynaMat15 => rust_cold::<lsdyna_mat15::LsdynaMat15>,
        ModelId::Millard2012 => rust_cold::<millard2012::Millard2012>,
    }
}

/// The flat words of one point, by argument: `p=[..] inp=[..] x=[..]`.
fn show_args(m: ModelId, name: &str, w: &[f32]) -> String {
    let np = m.info().params.len();
    let (p, rest) = w.split_at(np);
    match name {
        "model_force_scale" => format!("p={p:?}"),
        "model_init" => format!(
            "p={p:?} inp(t,L,Ldot,drive)={:?} given={:?} has_given={}",
            &rest[..4],
            &rest[4..8],
            rest[8] != 0.0
        ),
        _ => format!(
            "p={p:?} inp(t,L,Ldot,drive)={:?} x={:?}",
            &rest[..4],
            &rest[4..8]
        ),
    }
}

/// The scale of result word `label` of `name` (see [`distance`]): the
/// row's force scale (`Model::force_scale`, its F_max) for a word in
/// newtons (or N/s: the unit of its state, channel or derivative in the
/// model's declarations), else 1 (activations, normalised quantities, lengths and
/// velocities of muscles of about 0.1 m).
fn word_scale(m: ModelId, name: &str, label: &str, f_max: f32) -> f32 {
    let info = m.info();
    let comp = |c: &str| ["x", "y", "z", "w"].iter().position(|k| *k == c);
    let state_unit = |c: &str| comp(c).and_then(|k| info.states.get(k)).map(|s| s.unit);
    let unit = match name {
        "model_force_scale" => Some("N"),
        "model_init" | "model_deriv" => state_unit(label.trim_start_matches('.')),
        "model_outputs" => {
            if label == ".force" {
                Some("N")
            } else if let Some(c) = label.strip_prefix(".state.") {
                state_unit(c)
            } else {
                label
                    .strip_prefix(".ch[")
                    .and_then(|k| k.trim_end_matches(']').parse::<usize>().ok())
                    .and_then(|k| info.channels.get(k))
                    .map(|c| c.unit)
            }
        }
        _ => None,
    };
    if unit.is_some_and(|u| u.starts_with('N')) {
        f_max
    } else {
        1.0
    }
}

/// The distance of the GPU's `g` from Rust's `r`: units in the last place
/// of `r`, or of `scale` where that is fewer (a result near zero that
/// cancelled terms of the word's scale, e.g. a fiber velocity at an
/// equilibrium, a force that passes through zero: `|r − g| / (ε scale)`).
fn distance(r: f32, g: f32, scale: f32) -> u32 {
    let d = ulps(r, g);
    if scale > 0.0 && d > 0 && (r - g).is_finite() {
        let s = (f64::from((r - g).abs()) / (f64::from(f32::EPSILON) * f64::from(scale))).ceil();
        d.min(s.min(f64::from(u32::MAX - 1)) as u32)
    } else {
        d
    }
}

/// What one function's comparison found.
struct Cmp {
    model: ModelId,
    name: &'static str,
    points: usize,
    /// Worst distance of an f32 word ([`distance`]), and where.
    worst: u32,
    worst_at: String,
    /// Worst relative error `|r − g| / |r|` of a word at least its scale.
    worst_rel: f64,
    /// Per result word (by label): worst distance and where (diagnostics).
    per_word: Vec<(String, u32, String)>,
    /// Points where a bool differs, or an f32 word is finite on one side
    /// only.
    mismatched: usize,
    /// Result words that are neither 0 nor false (the grid is not trivial).
    nonzero: usize,
    words: usize,
    /// The measured figure held ([`MEASURED`]), `None` where there is none.
    measured: Option<u32>,
    allowed: u32,
    why: &'static str,
    failures: Vec<String>,
}

/// Runs the generated entry points of `m` (the generated text passed
/// through `edit`) over its grids in one dispatch, and compares every
/// result word with the model's Rust at f32 ([`rust_f32`]).
fn compare_model(m: ModelId, edit: &dyn Fn(String) -> String) -> Vec<Cmp> {
    // the module the GPU backend compiles for `m` (no hand-written model
    // file), its entry point renamed so the test's kernel can be `main`
    let gen = hillbatch::trace::generated_wgsl(m);
    let whole = module_source(m);
    assert_eq!(whole.matches(gen.as_str()).count(), 1, "{m}");
    let src = whole.replacen(gen.as_str(), &edit(gen.clone()), 1);
    assert_eq!(src.matches("fn main(").count(), 1);
    let src = src.replacen("fn main(", "fn driver_main(", 1);
    let module = parse(&src, &format!("{m}: generated"));
    let rust = rust_of(m);
    let np = m.info().params.len();
    let (inputs, states, given) = grids(m);
    let params = param_sets(m);
    let mut kernel = String::from(
        "\n// generated by tests/all/traced.rs: one generated entry point per invocation\n\
         @compute @workgroup_size(64)\n\
         fn main(@builtin(global_invocation_id) gid: vec3<u32>) {\n    let i = gid.x;\n",
    );
    let mut input: Vec<f32> = vec![];
    let (mut n_out, mut inv) = (0usize, 0u32);
    let mut plan = vec![];
    for (fi, name) in FNS.iter().enumerate() {
        let f = find_fn(&module, name);
        let args: Vec<Vec<Vec<f32>>> = match *name {
            "model_init" => vec![
                params.clone(),
                inputs.clone(),
                given.clone(),
                vals(&[1.0, 0.0]),
            ],
            "model_force_scale" => vec![params.clone()],
            _ => vec![params.clone(), inputs.clone(), states.clone()],
        };
        assert_eq!(f.arguments.len(), args.len(), "{m}::{name}: arguments");
        for (a, g) in f.arguments.iter().zip(&args) {
            assert_eq!(
                width(&module, a.ty),
                g[0].len(),
                "{m}::{name}: argument width"
            );
        }
        assert_eq!(
            module.types[f.arguments[0].ty].name.as_deref(),
            Some("Params"),
            "{m}::{name}: the parameters first"
        );
        let ret = f.result.as_ref().unwrap().ty;
        let mut words = vec![];
        flatten(&module, ret, "r", "", &mut words);
        let pts = points(&args);
        let n_in: usize = f.arguments.iter().map(|a| width(&module, a.ty)).sum();
        let n_pts = pts.len();
        let padded = n_pts.div_ceil(64) * 64;
        let (in0, out0, inv0) = (input.len(), n_out, inv);
        for p in 0..padded {
            input.extend_from_slice(&pts[p.min(n_pts - 1)]);
        }
        let per = words.len();
        n_out += padded * per;
        inv += padded as u32;
        let mut k = 0usize;
        let lets: String = f
            .arguments
            .iter()
            .enumerate()
            .map(|(j, a)| format!("        let a{j} = {};\n", build_arg(&module, a.ty, &mut k)))
            .collect();
        let call: Vec<String> = (0..f.arguments.len()).map(|j| format!("a{j}")).collect();
        // what the model holds between evaluations (millard2012's warm
        // segments) starts as the driver starts it, from Model::held_reset
        let _ = writeln!(
            kernel,
            "    {}if (i < {inv}u) {{\n        let b = (i - {inv0}u) * {n_in}u + {in0}u;\n{lets}        \
             model_reset(a0);\n        let r = {name}({});\n        \
             let o = (i - {inv0}u) * {per}u + {out0}u;",
            if fi == 0 { "" } else { "else " },
            call.join(", "),
        );
        for (j, (e, _, _)) in words.iter().enumerate() {
            let _ = writeln!(kernel, "        traj[o + {j}u] = {e};");
        }
        kernel.push_str("    }\n");
        plan.push((*name, pts, words, out0));
    }
    kernel.push_str("}\n");
    let full = format!("{src}{kernel}");
    let t0 = std::time::Instant::now();
    let gpu = dispatch(
        &full,
        &format!("traced {m}"),
        &Setup::default(),
        &input,
        n_out,
        inv,
        DRIVER_BINDINGS,
    );
    let t_gpu = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let mut found = vec![];
    for (name, pts, words, out0) in plan {
        let (measured, why) = match MEASURED.iter().find(|e| e.0 == m && e.1 == name) {
            Some(e) => (Some(e.2), e.3),
            None => (None, "(not measured)"),
        };
        let allowed = measured.map_or(0, |v| v.saturating_mul(3));
        let mut c = Cmp {
            model: m,
            name,
            points: pts.len(),
            worst: 0,
            worst_at: String::new(),
            worst_rel: 0.0,
            per_word: words
                .iter()
                .map(|(_, l, _)| (l.clone(), 0, String::new()))
                .collect(),
            mismatched: 0,
            nonzero: 0,
            words: 0,
            measured,
            allowed,
            why,
            failures: vec![],
        };
        let nw = words.len();
        for (p, x) in pts.iter().enumerate() {
            let r = rust(name, x);
            assert_eq!(r.len(), nw, "{m}::{name}: result words");
            let f_max = rust("model_force_scale", &x[..np])[0];
            let mut mismatch = false;
            for (j, (_, label, kind)) in words.iter().enumerate() {
                let (rv, g) = (r[j], gpu[out0 + p * nw + j]);
                c.words += 1;
                c.nonzero += usize::from(g != 0.0);
                let line = |what: &str| {
                    format!(
                        "{m}::{name}{label} at point {p} ({}): rust f32 {rv:e} ({:#010x}) vs \
                         wgsl {g:e} ({:#010x}), {what}",
                        show_args(m, name, x),
                        rv.to_bits(),
                        g.to_bits()
                    )
                };
                let one_sided = *kind == Word::F32 && rv.is_finite() != g.is_finite();
                if (*kind != Word::F32 && rv != g) || (one_sided && ulps(rv, g) > 0) {
                    mismatch = true;
                    if c.failures.len() < 8 {
                        c.failures.push(line("mismatch (must be equal)"));
                    }
                    continue;
                }
                if *kind != Word::F32 {
                    continue;
                }
                let scale = word_scale(m, name, label, f_max);
                let d = distance(rv, g, scale);
                if d > 0 && rv.abs() >= scale && (rv - g).is_finite() {
                    c.worst_rel = c
                        .worst_rel
                        .max(f64::from((rv - g).abs()) / f64::from(rv.abs()));
                }
                let what = |allowed: Option<u32>| {
                    format!(
                        "{d} ulp (of {}{}){}",
                        if d < ulps(rv, g) {
                            "scale "
                        } else {
                            "the value"
                        },
                        if d < ulps(rv, g) {
                            format!("{scale:e}")
                        } else {
                            String::new()
                        },
                        allowed.map_or(String::new(), |a| format!(", allowed {a}"))
                    )
                };
                let pw = &mut c.per_word[j];
                if d > pw.1 {
                    *pw = (pw.0.clone(), d, line(&what(None)));
                }
                if d > c.worst || c.worst_at.is_empty() {
                    c.worst = c.worst.max(d);
                    c.worst_at = line(&what(None));
                }
                if d > allowed && c.failures.len() < 8 {
                    c.failures.push(line(&what(Some(allowed))));
                }
            }
            c.mismatched += usize::from(mismatch);
        }
        found.push(c);
    }
    eprintln!(
        "traced: {m}: {inv} invocations, GPU {t_gpu:.2} s, Rust f32 {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    found
}

/// The worst distance ([`distance`]) of each generated function's result
/// words from the model's Rust at f32 over its grid, measured on this
/// commit (AMD EPYC, llvmpipe) with `HILLBATCH_PARITY_MEASURE=1`, and why;
/// the test allows 3 times each (0 stays bit-exact). Bools (`model_clamped`)
/// and which words are finite must agree at every point: no point of the
/// grids sits on a branch edge where they did not.
const MEASURED: &[(ModelId, &str, u32, &str)] = &[
    (ModelId::Martins1998, "model_init", 1, "a 48-step bisection of the isometric equilibrium (exp, ln): the same bracket, 1 ulp"),
    (ModelId::Martins1998, "model_deriv", 12, "f_V inverted as 2 tan(atan5 (y - 1)), f_SE's exp: llvmpipe's tan, exp"),
    (ModelId::Martins1998, "model_outputs", 21, "as model_deriv, and force_ce's f_V = 1 + atan(v/2)/atan5"),
    (ModelId::Martins1998, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::Martins1998, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::DeGroote2016, "model_init", 24, "bisection of the equilibrium f_T on [FT_MIN, FT_MAX]: its residual (exp, ln curves) is flat, the root moves by ulps"),
    (ModelId::DeGroote2016, "model_deriv", 949, "the tendon-force rate k_T (f_T + c3)(L' - v_M/cos a)/l_slack cancels terms of some 10/s; v_M from the inverse f_V's sinh (llvmpipe: of exp), f_V's asinh as ln"),
    (ModelId::DeGroote2016, "model_outputs", 1815, "the pennation angle asin(h/l_M): Mesa's asin is a polynomial approximation (2e-4 rad off at L = 0); the other words <= 61"),
    (ModelId::DeGroote2016, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::DeGroote2016, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::LinearHill, "model_init", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LinearHill, "model_deriv", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LinearHill, "model_outputs", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LinearHill, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::LinearHill, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::Mujoco, "model_init", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::Mujoco, "model_deriv", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::Mujoco, "model_outputs", 8, "IEEE ops only, yet not bit-exact in gain and bias: llvmpipe likely contracts mul-adds (fma) once the curves are inlined"),
    (ModelId::Mujoco, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::Mujoco, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::LifemodSimple, "model_init", 0, "stateless: zero"),
    (ModelId::LifemodSimple, "model_deriv", 0, "stateless: zero"),
    (ModelId::LifemodSimple, "model_outputs", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LifemodSimple, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::LifemodSimple, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::LifemodHill, "model_init", 0, "stateless: zero"),
    (ModelId::LifemodHill, "model_deriv", 0, "stateless: zero"),
    (ModelId::LifemodHill, "model_outputs", 3, "the Gaussian f_L = exp(-d^2): llvmpipe's exp"),
    (ModelId::LifemodHill, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::LifemodHill, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::Thelen2003, "model_init", 1, "bisection of the static equilibrium on the exp curves: 1 ulp (of 1) of the tendon stretch"),
    (ModelId::Thelen2003, "model_deriv", 115, "the inverse f_V at |L'| = 5 l_ref/s amplifies the exp curves' (f_L, f_PE, f_T) ulps"),
    (ModelId::Thelen2003, "model_outputs", 3252, "the pennation angle asin(sin a): Mesa's asin is a polynomial approximation (3.9e-4 rad off at 1.19 rad); the other words <= 112"),
    (ModelId::Thelen2003, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::Thelen2003, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::Haeufle2014, "model_init", 1, "bisection of the static equilibrium on powf (llvmpipe: exp2(y log2 x)): 1 ulp (of 1)"),
    (ModelId::Haeufle2014, "model_deriv", 11, "l_CE' as a root of the CE/SDE balance's quadratic, on powf and exp"),
    (ModelId::Haeufle2014, "model_outputs", 133, "the force f_SEE + f_SDE cancels a damper force of ~3 F_max (L' = 0.1 l_ref/s, full drive) on powf"),
    (ModelId::Haeufle2014, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::Haeufle2014, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::LifemodPid, "model_init", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LifemodPid, "model_deriv", 0, "IEEE ops only (+ - * / sqrt min max select): bit-exact"),
    (ModelId::LifemodPid, "model_outputs", 3, "the Gaussian f_L = exp(-d^2): llvmpipe's exp"),
    (ModelId::LifemodPid, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::LifemodPid, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::LsdynaMat15, "model_init", 0, "stateless: zero"),
    (ModelId::LsdynaMat15, "model_deriv", 0, "stateless: zero"),
    (ModelId::LsdynaMat15, "model_outputs", 0, "IEEE ops only (its curve slots zero here, the exponential passive curve off): bit-exact"),
    (ModelId::LsdynaMat15, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::LsdynaMat15, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
    (ModelId::Millard2012, "model_init", 1, "the static equilibrium's bisection on the Bezier curves: 1 ulp (of 1)"),
    (ModelId::Millard2012, "model_deriv", 365, "Newton on the Bezier curves' parameter stops at a step of 1e-5 in u (MIL_WARM_TOL): the two sides' rounding decides the last step (v_fiber 3e-5 relative)"),
    (ModelId::Millard2012, "model_outputs", 365, "as model_deriv (v_fiber)"),
    (ModelId::Millard2012, "model_clamped", 0, "the same comparisons on the same values: equal at every point"),
    (ModelId::Millard2012, "model_force_scale", 0, "the force scale from the parameters (IEEE ops): bit-exact"),
];

/// The report of [`compare_model`]'s findings, and their failures.
fn report(found: &[Cmp]) -> (String, Vec<String>) {
    let mut rep = String::from(
        "traced: generated WGSL (llvmpipe) vs the model's Rust at f32, per model and function: \
         points, % of result words nonzero, worst distance (ulp of the Rust value, or of the \
         word's scale (F_max for forces, else 1) where fewer), worst relative error of a word at \
         least its scale, points with a bool or finiteness mismatch, measured, allowed (3x), why\n",
    );
    let _ = writeln!(
        rep,
        "  {:<15} {:<18} {:>6} {:>5} {:>8} {:>9} {:>5} {:>8} {:>8}  why",
        "model", "function", "points", "nz%", "worst", "rel", "mism", "measured", "allowed"
    );
    let mut fails = vec![];
    for c in found {
        let _ = writeln!(
            rep,
            "  {:<15} {:<18} {:>6} {:>4.0}% {:>8} {:>9.2e} {:>5} {:>8} {:>8}  {}{}",
            c.model.id(),
            c.name,
            c.points,
            100.0 * c.nonzero as f64 / c.words.max(1) as f64,
            c.worst,
            c.worst_rel,
            c.mismatched,
            c.measured.map_or("-".to_string(), |v| v.to_string()),
            c.allowed,
            c.why,
            if c.failures.is_empty() {
                ""
            } else {
                "  FAILED"
            }
        );
        if crate::session::measuring() && c.worst > 0 {
            let _ = writeln!(rep, "      worst: {}", c.worst_at);
        }
        if std::env::var("TRACED_WORST").is_ok() {
            for (l, d, at) in &c.per_word {
                if *d > 0 {
                    let _ = writeln!(rep, "      {l}: {d}: {at}");
                }
            }
        }
        if c.measured.is_none() {
            fails.push(format!(
                "{}::{}: no measured figure in MEASURED (run with HILLBATCH_PARITY_MEASURE=1)",
                c.model, c.name
            ));
        }
        fails.extend(c.failures.iter().cloned());
    }
    (rep, fails)
}

/// Every generated entry point of every model against its Rust at f32,
/// word by word over the model's grid, within 3 times [`MEASURED`]; the
/// report names each function's worst distance, and a failure the model,
/// the function and word, the point (its index and arguments) and both
/// values.
#[test]
fn generated_wgsl_matches_the_rust_f32_functions() {
    with_gpu(|_| {
        let mut found = vec![];
        for m in ModelId::ALL {
            found.extend(compare_model(m, &|s| s));
        }
        let (rep, fails) = report(&found);
        eprintln!("{rep}");
        // the grids are not trivial: most functions return nonzero words
        for c in &found {
            let stateless = c.model.info().states.is_empty();
            let may_be_zero = c.name == "model_clamped"
                || (stateless && matches!(c.name, "model_init" | "model_deriv"));
            assert!(
                may_be_zero || c.nonzero > 0,
                "{}::{}: every result word is 0 over the grid",
                c.model,
                c.name
            );
        }
        let nonzero: usize = found.iter().map(|c| c.nonzero).sum();
        let words: usize = found.iter().map(|c| c.words).sum();
        assert!(
            nonzero * 4 > words,
            "{nonzero} of {words} result words nonzero"
        );
        // a clamp flag is raised somewhere (degroote2016's velocity clamp)
        assert!(found
            .iter()
            .any(|c| c.name == "model_clamped" && c.nonzero > 0));
        if crate::session::measuring() {
            eprintln!(
                "traced: HILLBATCH_PARITY_MEASURE=1: figures printed, not checked ({} over)",
                fails.len()
            );
            return;
        }
        assert!(fails.is_empty(), "{rep}\nmismatches:\n{}", fails.join("\n"));
    });
}

/// The comparison is sharp: a generated martins1998 with one constant
/// changed by 1e-4 (`1 - 4.0004 d^2` in f_L) fails against its Rust,
/// naming the function, the point and both values.
#[test]
fn a_changed_generated_constant_is_caught() {
    with_gpu(|_| {
        let found = compare_model(ModelId::Martins1998, &|s| {
            assert!(s.contains("4.0f *"), "{s}");
            s.replace("4.0f *", "4.0004f *")
        });
        let f = found.iter().find(|c| c.name == "model_deriv").unwrap();
        assert!(
            !f.failures.is_empty(),
            "the changed constant went unnoticed: worst {} (allowed {})",
            f.worst,
            f.allowed
        );
        let first = &f.failures[0];
        eprintln!("traced: the changed constant: {first}");
        assert!(
            first.contains("martins1998::model_deriv")
                && first.contains(" at point ")
                && first.contains("rust f32 ")
                && first.contains(" vs wgsl "),
            "{first}"
        );
        // force_scale reads no f_L: within its budget
        let fs = found
            .iter()
            .find(|c| c.name == "model_force_scale")
            .unwrap();
        assert!(fs.failures.is_empty(), "{:?}", fs.failures);
    });
}

// ---------------------------------------------------------------------------
// the compositions for what WGSL lacks, on the GPU against Rust's f32

/// The `Real` methods the tracer writes as compositions or by the bits
/// (no generated model uses them yet), each traced on `x.x`, run on
/// llvmpipe and compared with Rust's `f32` method: exact ones bit for bit,
/// the approximations within their stated budget.
#[test]
fn composed_methods_match_rust_f32_on_the_gpu() {
    type Op = (
        &'static str,
        fn(Sym) -> Sym,
        fn(f32) -> f32,
        u32,
        &'static str,
    );
    let ops: Vec<Op> = vec![
        ("round", |x| x.round(), f32::round, 0, "exact"),
        ("fract", |x| x.fract(), f32::fract, 0, "exact"),
        ("signum", |x| x.signum(), f32::signum, 0, "exact (by the sign bit)"),
        ("trunc", |x| x.trunc(), f32::trunc, 0, "exact"),
        ("recip", |x| x.recip(), |x| 1.0 / x, 0, "one division"),
        (
            "is_nan",
            |x| Sym::select(Sym::zero(), Sym::one(), x.is_nan()),
            |x| if x.is_nan() { 1.0 } else { 0.0 },
            0,
            "exact (by the bits)",
        ),
        (
            "is_finite",
            |x| Sym::select(Sym::zero(), Sym::one(), x.is_finite()),
            |x| if x.is_finite() { 1.0 } else { 0.0 },
            0,
            "exact (by the bits)",
        ),
        ("powi3", |x| x.powi(3), |x| x.powi(3), 1, "std's square-and-multiply"),
        ("powi-2", |x| x.powi(-2), |x| x.powi(-2), 2, "std's square-and-multiply, then 1/r"),
        (
            "exp_m1",
            |x| x.exp_m1(),
            f32::exp_m1,
            64,
            "the crate's expm1 (series below 0.1, exp − 1 above: ~3 bits cancel at 0.1), llvmpipe's exp",
        ),
        ("ln_1p", |x| x.ln_1p(), f32::ln_1p, 64, "a series below 0.1, llvmpipe's log above"),
        ("cbrt", |x| x.cbrt(), f32::cbrt, 64, "sign(x) |x|^(1/3) with llvmpipe's pow; ±0, ±inf, NaN as they are"),
    ];
    let xs: Vec<f32> = vec![
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.5,
        -1.5,
        2.5,
        -2.5,
        0.499_999_97,
        -0.499_999_97,
        1e-7,
        -1e-7,
        1e-3,
        -1e-3,
        0.09,
        0.099_999_99,
        0.1,
        0.100_000_01,
        -0.1,
        0.11,
        3.7,
        -3.7,
        8_388_609.0,
        -8_388_609.0,
        1e6,
        1e30,
        -1e30,
        1e-30,
        2.0,
        27.0,
        -8.0,
        -0.9,
        10.0,
        0.3,
        7.5,
        -7.5,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ];
    let mut fns = String::new();
    for (k, (_, f, ..)) in ops.iter().enumerate() {
        let (g, r) = trace(|| f(Sym::input(Input::State(0))).0);
        let _ = writeln!(
            fns,
            "fn traced_op{k}(x: vec4<f32>) -> f32 {{\n{}}}",
            hillbatch::trace::block(&g, &[], &hillbatch::trace::Ret::F32(r), "", 4)
        );
    }
    let mut kernel = format!(
        "\n@compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) gid: vec3<u32>) {{\n    \
         let i = gid.x;\n    if (i >= {n}u) {{ return; }}\n    let x = vec4<f32>(params[i], 0.0, 0.0, 0.0);\n",
        n = xs.len()
    );
    for k in 0..ops.len() {
        let _ = writeln!(
            kernel,
            "    traj[i * {}u + {k}u] = traced_op{k}(x);",
            ops.len()
        );
    }
    kernel.push_str("}\n");
    let hand = module_source(ModelId::Martins1998).replacen("fn main(", "fn driver_main(", 1);
    let src = format!("{hand}\n{fns}{kernel}");
    parse(&src, "composed methods");
    with_gpu(|_| {
        let gpu = dispatch(
            &src,
            "traced composed methods",
            &Setup::default(),
            &xs,
            xs.len() * ops.len(),
            xs.len() as u32,
            DRIVER_BINDINGS,
        );
        let mut rep = String::from("traced: composed methods vs Rust f32 on llvmpipe\n");
        let mut fails = vec![];
        for (k, (name, _, rust, allowed, why)) in ops.iter().enumerate() {
            let mut worst = 0u32;
            for (i, &x) in xs.iter().enumerate() {
                let (r, g) = (rust(x), gpu[i * ops.len() + k]);
                let d = ulps(r, g);
                worst = worst.max(d);
                if d > *allowed {
                    fails.push(format!(
                        "{name}({x:e}): rust {r:e} ({:#010x}) vs wgsl {g:e} ({:#010x}), {d} ulp (allowed {allowed})",
                        r.to_bits(),
                        g.to_bits()
                    ));
                }
            }
            let _ = writeln!(
                rep,
                "  {name:<10} worst {worst:>4} ulp  allowed {allowed:>3} ({why})"
            );
        }
        eprintln!("{rep}");
        assert!(fails.is_empty(), "{rep}\n{}", fails.join("\n"));
    });
}
