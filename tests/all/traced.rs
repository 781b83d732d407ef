//! The tracer (issue 25, item 1): `hillbatch::trace` records a model's Rust
//! on `Sym` and prints its WGSL entry points. Checked here: the graph
//! (hash-consing, folding, the loop combinator), f32 literals read back by
//! naga bit for bit, every generated module validates, and the generated
//! functions agree with the hand-written ones on llvmpipe point by point
//! (both run in one kernel over each model's grid; the per-word budgets
//! and what they measured are in the report the test prints).

use crate::common::with_gpu;
use crate::twins::{
    build_arg, dispatch, find_fn, flatten, param_sets, parse, points, prod, ulps, vals, width,
    Setup, Word,
};
use hillbatch::real::Real;
use hillbatch::shader::{module_source, DRIVER_BINDINGS};
use hillbatch::trace::graph::{Input, Op};
use hillbatch::trace::{f32_literal, trace, Sym, GENERATED};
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
    for m in GENERATED {
        let src = hillbatch::shader::generated_module_source(m).expect("generated");
        let module = parse(&src, &format!("{m} (generated)"));
        assert_eq!(module.entry_points.len(), 1, "{m}: one entry point");
        let text = hillbatch::trace::generated_wgsl(m).unwrap();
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
    let text = hillbatch::trace::generated_wgsl(ModelId::Martins1998).unwrap();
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
    assert_eq!(
        text,
        hillbatch::trace::generated_wgsl(ModelId::Martins1998).unwrap()
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(["shader", "millard2012"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not generated") && err.contains("martins1998"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------
// generated vs hand-written, on the GPU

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
    use hillbatch::model::{CurveSlot, Curves, Inputs, Model, CURVE_ZERO};
    use hillbatch::models::*;
    let cv = Curves::<f64> {
        slots: [CurveSlot {
            mode: CURVE_ZERO,
            off: 0,
            len: 0,
            value: 0.0,
        }; 4],
        tables: &[],
    };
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

/// Budget of one model's comparison, in ulp of the hand-written value.
fn budget(_m: ModelId, _f: &str) -> (u32, &'static str) {
    (
        0,
        "the same operations in the same order on the same device: bit-exact",
    )
}

struct Cmp {
    model: ModelId,
    name: &'static str,
    points: usize,
    worst_ulp: u32,
    worst_rel: f64,
    worst_at: String,
    /// Result words that are neither 0 nor false (the grid is not trivial).
    nonzero: usize,
    words: usize,
    allowed: u32,
    why: &'static str,
    failures: Vec<String>,
}

/// Runs the hand-written and the generated entry points of `m` (the
/// generated text passed through `edit`) over its grids in one dispatch.
fn compare_model(m: ModelId, edit: &dyn Fn(String) -> String) -> Vec<Cmp> {
    let hand = module_source(m);
    assert_eq!(hand.matches("fn main(").count(), 1);
    let hand = hand.replacen("fn main(", "fn driver_main(", 1);
    let gen =
        edit(hillbatch::trace::generated_wgsl(m).unwrap()).replace("fn model_", "fn gen_model_");
    let src = format!("{hand}\n{gen}");
    let module = parse(&src, &format!("{m}: hand-written + generated"));
    let (inputs, states, given) = grids(m);
    let params = param_sets(m);
    let mut kernel = String::from(
        "\n// generated by tests/all/traced.rs: hand-written vs generated, one call each\n\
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
        let ret = f.result.as_ref().unwrap().ty;
        let mut words = vec![];
        flatten(&module, ret, "r", "", &mut words);
        let mut words_g = vec![];
        flatten(&module, ret, "q", "", &mut words_g);
        let pts = points(&args);
        let n_in: usize = f.arguments.iter().map(|a| width(&module, a.ty)).sum();
        let n_pts = pts.len();
        let padded = n_pts.div_ceil(64) * 64;
        let (in0, out0, inv0) = (input.len(), n_out, inv);
        for p in 0..padded {
            input.extend_from_slice(&pts[p.min(n_pts - 1)]);
        }
        let per = 2 * words.len();
        n_out += padded * per;
        inv += padded as u32;
        let mut k = 0usize;
        let call: Vec<String> = f
            .arguments
            .iter()
            .map(|a| build_arg(&module, a.ty, &mut k))
            .collect();
        let call = call.join(", ");
        let _ = writeln!(
            kernel,
            "    {}if (i < {inv}u) {{\n        let b = (i - {inv0}u) * {n_in}u + {in0}u;\n        \
             let r = {name}({call});\n        let q = gen_{name}({call});\n        \
             let o = (i - {inv0}u) * {per}u + {out0}u;",
            if fi == 0 { "" } else { "else " },
        );
        for (j, (e, _, _)) in words.iter().chain(&words_g).enumerate() {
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
    eprintln!(
        "traced: {m}: {inv} invocations, {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let mut found = vec![];
    for (name, pts, words, out0) in plan {
        let (allowed, why) = budget(m, name);
        let mut c = Cmp {
            model: m,
            name,
            points: pts.len(),
            worst_ulp: 0,
            worst_rel: 0.0,
            worst_at: String::new(),
            nonzero: 0,
            words: 0,
            allowed,
            why,
            failures: vec![],
        };
        let nw = words.len();
        for (p, x) in pts.iter().enumerate() {
            for (j, (_, label, kind)) in words.iter().enumerate() {
                let h = gpu[out0 + p * 2 * nw + j];
                let g = gpu[out0 + p * 2 * nw + nw + j];
                c.words += 1;
                c.nonzero += usize::from(h != 0.0);
                let d = match kind {
                    Word::F32 => ulps(h, g),
                    _ => u32::from(h != g) * u32::MAX,
                };
                let rel = if h == g || (h.is_nan() && g.is_nan()) {
                    0.0
                } else {
                    f64::from((h - g).abs()) / f64::from(h.abs().max(f32::MIN_POSITIVE))
                };
                let line = format!(
                    "{m}::{name}{label} at point {p} args {x:?}: hand-written {h:e} ({:#010x}) vs \
                     generated {g:e} ({:#010x}), {d} ulp, relative {rel:.3e} (allowed {allowed} ulp)",
                    h.to_bits(),
                    g.to_bits()
                );
                if d > c.worst_ulp || c.worst_at.is_empty() {
                    c.worst_ulp = c.worst_ulp.max(d);
                    c.worst_at = line.clone();
                }
                if rel.is_finite() {
                    c.worst_rel = c.worst_rel.max(rel);
                } else {
                    c.worst_rel = f64::INFINITY;
                }
                if d > allowed && c.failures.len() < 8 {
                    c.failures.push(line);
                }
            }
        }
        found.push(c);
    }
    found
}

#[test]
fn generated_wgsl_matches_the_hand_written_functions() {
    with_gpu(|_| {
        let mut found = vec![];
        for m in GENERATED {
            found.extend(compare_model(m, &|s| s));
        }
        let mut rep = String::from(
            "traced: model, function, points, worst ulp and relative error (generated vs hand-written), allowed\n",
        );
        for c in &found {
            let _ =
                writeln!(
                rep,
                "  {:<15} {:<18} {:>5} pts ({:>3.0}% of words nonzero)  worst {:>4} ulp  rel {:.2e}  allowed {:>3} ulp ({}){}",
                c.model.id(),
                c.name,
                c.points,
                100.0 * c.nonzero as f64 / c.words.max(1) as f64,
                if c.worst_ulp == u32::MAX {
                    "inf".to_string()
                } else {
                    c.worst_ulp.to_string()
                },
                c.worst_rel,
                c.allowed,
                c.why,
                if c.failures.is_empty() { "" } else { "  FAILED" }
            );
            if c.worst_ulp > 0 && std::env::var("TRACED_WORST").is_ok() {
                let _ = writeln!(rep, "      worst: {}", c.worst_at);
            }
        }
        eprintln!("{rep}");
        let fails: Vec<&String> = found.iter().flat_map(|c| &c.failures).collect();
        assert!(
            fails.is_empty(),
            "{rep}\nmismatches:\n{}",
            fails
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("\n")
        );
    });
}

/// The comparison is sharp: a generated martins1998 with one constant
/// changed by 1e-4 (`1 - 4.0004 d^2` in f_L) fails, naming the function,
/// the point and both values.
#[test]
fn a_changed_generated_constant_is_caught() {
    with_gpu(|_| {
        let found = compare_model(ModelId::Martins1998, &|s| s.replace("4.0f *", "4.0004f *"));
        let f = found.iter().find(|c| c.name == "model_deriv").unwrap();
        assert!(
            !f.failures.is_empty(),
            "the changed constant went unnoticed"
        );
        assert!(
            f.failures[0].contains("martins1998::model_deriv")
                && f.failures[0].contains("hand-written")
                && f.failures[0].contains("generated"),
            "{}",
            f.failures[0]
        );
        // force_scale reads no f_L: unchanged, still bit-exact
        let fs = found
            .iter()
            .find(|c| c.name == "model_force_scale")
            .unwrap();
        assert!(fs.failures.is_empty());
    });
}

// ---------------------------------------------------------------------------
// whole runs: the GPU backend on the generated modules

/// The numeric arrays of an `.npz`, each as the bits of its values.
fn npz_bits(path: &std::path::Path) -> Vec<(String, Vec<u64>)> {
    let mut z = npyz::npz::NpzArchive::open(path).unwrap();
    // by name: the archive's order varies from run to run
    let mut names: Vec<String> = z.array_names().map(str::to_string).collect();
    names.sort();
    let mut out = vec![];
    for n in names {
        macro_rules! a {
            () => {
                z.by_name(&n).unwrap().unwrap()
            };
        }
        let bits: Vec<u64> = if let Ok(v) = a!().into_vec::<f64>() {
            v.iter().map(|v| v.to_bits()).collect()
        } else if let Ok(v) = a!().into_vec::<f32>() {
            v.iter().map(|v| u64::from(v.to_bits())).collect()
        } else if let Ok(v) = a!().into_vec::<u32>() {
            v.iter().map(|&v| u64::from(v)).collect()
        } else if let Ok(v) = a!().into_vec::<u64>() {
            v
        } else if let Ok(v) = a!().into_vec::<i64>() {
            v.iter().map(|&v| v as u64).collect()
        } else if let Ok(v) = a!().into_vec::<i32>() {
            v.iter().map(|&v| v as u64).collect()
        } else if let Ok(v) = a!().into_vec::<u8>() {
            v.iter().map(|&v| u64::from(v)).collect()
        } else {
            // a text array (the channel names): not a result
            continue;
        };
        out.push((n, bits));
    }
    out
}

#[test]
fn gpu_runs_on_the_generated_modules_match_the_hand_written_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let xdg = dir.path().join("xdg");
    std::fs::create_dir_all(&xdg).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&xdg, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    let hb = |args: &[&str], generated: bool| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_hillbatch"));
        c.args(args).env("XDG_RUNTIME_DIR", &xdg);
        if generated {
            c.env(hillbatch::trace::WGSL_ENV, "generated");
        } else {
            c.env_remove(hillbatch::trace::WGSL_ENV);
        }
        c.output().unwrap()
    };
    for m in GENERATED {
        let info = m.info();
        if info.drive == hillbatch::model::DriveKind::TargetLength {
            // lifemod-pid needs a load: its entry points are compared above
            continue;
        }
        // the switch reaches the module the GPU backend compiles
        let active = |generated| {
            String::from_utf8(hb(&["shader", m.id(), "--active"], generated).stdout).unwrap()
        };
        assert!(active(true).contains("generated from src/models/"), "{m}");
        assert!(!active(false).contains("generated from src/models/"), "{m}");
        assert_eq!(
            active(true),
            hillbatch::shader::generated_module_source(m).unwrap()
        );
        let drive = match info.drive {
            hillbatch::model::DriveKind::Activation => "activation",
            _ => "excitation",
        };
        let channels: Vec<String> = info
            .channels
            .iter()
            .map(|c| format!("{:?}", c.name))
            .collect();
        let spec = format!(
            "model = {id:?}\nmuscles = 2000\nseed = 11\n\n[spread]\nfraction = 0.2\n\n\
             [protocol]\nduration = 0.3\ndt = 0.001\nintegrator = \"rk4\"\n\n\
             [protocol.length]\nkind = \"sine\"\noffset = 1.0\namplitude = 0.05\nfrequency = 5.0\nrelative = true\n\n\
             [protocol.{drive}]\nkind = \"pulse\"\nlow = 0.0\nhigh = 1.0\nt_on = 0.05\nt_off = 0.15\n\n\
             [protocol.record]\nchannels = [{ch}]\nevery = 5\n",
            id = m.id(),
            ch = channels.join(", ")
        );
        let spec_path = dir.path().join(format!("{}.toml", m.id()));
        std::fs::write(&spec_path, &spec).unwrap();
        let mut results = vec![];
        for generated in [false, true] {
            let out = dir.path().join(format!("{}-{generated}.npz", m.id()));
            let o = hb(
                &[
                    "run",
                    spec_path.to_str().unwrap(),
                    "--backend",
                    "gpu",
                    "--out",
                    out.to_str().unwrap(),
                ],
                generated,
            );
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            if !o.status.success() {
                if crate::common::may_skip_gpu(&err) {
                    crate::common::record_gpu_leg(false, " (traced whole runs)");
                    return;
                }
                panic!(
                    "{m}: run --backend gpu (generated: {generated}) failed:\n{err}\nspec:\n{spec}"
                );
            }
            results.push(npz_bits(&out));
        }
        crate::common::record_gpu_leg(true, " (traced whole runs)");
        let (hand, gen) = (&results[0], &results[1]);
        assert_eq!(
            hand.iter().map(|a| &a.0).collect::<Vec<_>>(),
            gen.iter().map(|a| &a.0).collect::<Vec<_>>(),
            "{m}: arrays"
        );
        let mut words = 0;
        for ((name, h), (_, g)) in hand.iter().zip(gen) {
            assert_eq!(h.len(), g.len(), "{m}: {name} length");
            if let Some(k) = (0..h.len()).find(|&k| h[k] != g[k]) {
                panic!(
                    "{m}: {name}[{k}]: hand-written {:#x} vs generated {:#x} (bits)",
                    h[k], g[k]
                );
            }
            words += h.len();
        }
        eprintln!(
            "traced: {m}: whole GPU run, {} arrays, {words} values, bit-identical",
            hand.len()
        );
    }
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
