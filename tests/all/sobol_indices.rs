//! Tests: Sobol' sensitivity indices (`[montecarlo.sobol]`, Saltelli's
//! design): closed-form indices, the design's layout, shards and chunks,
//! state round trip, the backends, bad input. The comparison with SALib on
//! the same outputs is `python/tests/test_sobol_salib.py`.

use crate::common::shared_gpu_context;
use crate::montecarlo::{cpu64, run_range as run};
use hillbatch::backend::cpu::CpuBackend;
use hillbatch::backend::gpu::GpuBackend;
use hillbatch::backend::gpu_reduce::GpuReducer;
use hillbatch::montecarlo::{self, report, saltelli, state, Accum, Engine, RunOptions, Study};

/// lifemod-simple, activation held at 1: every output is
/// `F = sigma_max pCSA tone + preload`.
fn lifemod_study(base: u64, seed: u64, extra: &str) -> String {
    format!(
        r#"
model = "lifemod-simple"
[params]
pCSA = 5.0e-4
[protocol]
duration = 0.005
dt = 0.001
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.activation]
kind = "constant"
value = 1.0
[protocol.record]
channels = ["force"]
every = 1
[montecarlo]
samples = {base}
seed = {seed}
{extra}
[montecarlo.sobol]
bootstrap = 300
[distributions]
sigma_max = {{ dist = "uniform", min = 0.4e6, max = 0.6e6 }}
tone = {{ dist = "uniform", min = 0.5, max = 1.5 }}
preload = {{ dist = "uniform", min = 0.0, max = 100.0 }}
"#
    )
}

/// The exact indices of `Y = c X1 X2 + X3` with independent uniform
/// `X1 = sigma_max ~ U(0.4e6, 0.6e6)`, `X2 = tone ~ U(0.5, 1.5)`,
/// `X3 = preload ~ U(0, 100)` and `c = pCSA = 5e-4` (activation 1).
///
/// With `E_i`, `V_i` the mean and variance of `X_i`, the ANOVA terms are
/// - `V_1 = Var(E[Y|X1]) = Var(c X1 E_2) = c² E_2² V_1`,
/// - `V_2 = c² E_1² V_2`,
/// - `V_12 = Var(c X1 X2) − V_1 − V_2 = c² V_1 V_2` (since
///   `Var(X1 X2) = E[X1²]E[X2²] − E_1²E_2² = V_1V_2 + E_1²V_2 + E_2²V_1`),
/// - `V_3 = Var X3`, and no other term (X3 is added),
///
/// so with `V = V_1 + V_2 + V_12 + V_3`: `S_1 = V_1/V`, `S_2 = V_2/V`,
/// `S_3 = V_3/V`, `S_T1 = (V_1 + V_12)/V`, `S_T2 = (V_2 + V_12)/V`,
/// `S_T3 = S_3`. A uniform on `[a, b]` has mean `(a + b)/2` and variance
/// `(b − a)²/12`. Returned per parameter name.
fn exact_lifemod(name: &str) -> (f64, f64) {
    let c = 5.0e-4;
    let (e1, v1) = (0.5e6, (0.2e6f64).powi(2) / 12.0);
    let (e2, v2) = (1.0, 1.0 / 12.0);
    let v3 = 100.0f64.powi(2) / 12.0;
    let t1 = c * c * e2 * e2 * v1;
    let t2 = c * c * e1 * e1 * v2;
    let t12 = c * c * v1 * v2;
    let v = t1 + t2 + t12 + v3;
    match name {
        "sigma_max" => (t1 / v, (t1 + t12) / v),
        "tone" => (t2 / v, (t2 + t12) / v),
        "preload" => (v3 / v, v3 / v),
        _ => panic!("no parameter {name}"),
    }
}

#[test]
fn closed_form_indices_lie_in_their_intervals_and_the_intervals_shrink_with_n() {
    let mut widths = Vec::new();
    for base in [1024u64, 16384] {
        let s = Study::from_toml_str(&lifemod_study(base, 11, "")).unwrap();
        assert_eq!(s.settings.samples, base * 5, "N (d + 2) muscles");
        let acc = run(&s, &mut cpu64(), None);
        let r = report::report(&acc);
        let so = r.sobol.as_ref().unwrap();
        assert_eq!(so.groups_used, base);
        // final_force, and the force channel at the last record: the same output
        let last = so.channels[0].len() - 1;
        for (what, ix) in [
            ("final_force", &so.summaries[3]),
            ("force at the last record", &so.channels[0][last]),
        ] {
            for i in 0..3 {
                let (s1x, stx) = exact_lifemod(&r.params[i]);
                for (k, est, conf, exact) in [
                    ("S1", ix.s1[i], ix.s1_conf[i], s1x),
                    ("ST", ix.st[i], ix.st_conf[i], stx),
                ] {
                    assert!(
                        (est - exact).abs() <= conf,
                        "N {base}, {what}, {k} of {}: {est} ± {conf}, exact {exact}",
                        r.params[i]
                    );
                }
            }
        }
        widths.push(so.summaries[3].s1_conf.clone());
        widths.push(so.summaries[3].st_conf.clone());
    }
    // 16 × the base samples: the bootstrap's intervals narrow as 1/√N, by 4
    for k in 0..2 {
        for i in 0..3 {
            let ratio = widths[k][i] / widths[k + 2][i];
            assert!(
                (2.5..6.4).contains(&ratio),
                "{} of parameter {i}: width {} at N = 1024, {} at N = 16384 (ratio {ratio})",
                ["S1", "ST"][k],
                widths[k][i],
                widths[k + 2][i]
            );
        }
    }
}

#[test]
fn the_groups_follow_salibs_order() {
    // A, A_B^(1..d), (B_A^(1..d),) B per base sample
    for second in [false, true] {
        let extra = if second {
            "[montecarlo.sobol]\nsecond_order = true\n"
        } else {
            ""
        };
        let text = lifemod_study(64, 3, "").replace(
            "[montecarlo.sobol]\nbootstrap = 300\n",
            if second {
                extra
            } else {
                "[montecarlo.sobol]\n"
            },
        );
        let s = Study::from_toml_str(&text).unwrap();
        let d = 3;
        let g = if second { 2 * d + 2 } else { d + 2 };
        assert_eq!(s.group(), g as u64);
        let (cols, _) = s.sampler.block(0, 64 * g as u64);
        let x = |i: usize, p: usize| cols[p][i];
        for j in 0..64 {
            let (a, b) = (j * g, j * g + g - 1);
            for p in 0..d {
                assert_ne!(x(a, p), x(b, p), "A and B differ");
                for i in 0..d {
                    let ab = j * g + 1 + i;
                    let want = if p == i { x(b, p) } else { x(a, p) };
                    assert_eq!(x(ab, p), want, "A_B^({i}) of base {j}, parameter {p}");
                    if second {
                        let ba = j * g + 1 + d + i;
                        let want = if p == i { x(a, p) } else { x(b, p) };
                        assert_eq!(x(ba, p), want, "B_A^({i}) of base {j}, parameter {p}");
                    }
                }
            }
        }
        // each parameter's A column fills every stratum of 64 once (Sobol' points)
        for p in 0..d {
            let (lo, width) = match s.param_names[p].as_str() {
                "sigma_max" => (0.4e6, 0.2e6),
                "tone" => (0.5, 1.0),
                _ => (0.0, 100.0),
            };
            let mut seen = [false; 64];
            for j in 0..64 {
                let u = (x(j * g, p) - lo) / width;
                let k = (u * 64.0).floor() as usize;
                assert!(!seen[k], "parameter {p}: stratum {k} twice");
                seen[k] = true;
            }
        }
    }
}

fn martins_study(base: u64, second: bool, chunk: &str) -> Study {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/sobol_w1.toml"
    ))
    .unwrap()
    .replace("samples = 4096", &format!("samples = {base}\n{chunk}"))
    .replace("duration = 1.0", "duration = 0.4")
    .replace("# second_order = true", &format!("second_order = {second}"));
    Study::from_toml_str(&text).unwrap()
}

/// Every index and interval of two runs within `tol` (the summaries
/// `skip` left out), NaN where both are.
fn assert_same_indices(a: &Accum, b: &Accum, tol: f64, what: &str, skip: &[usize]) {
    let (ra, rb) = (report::report(a), report::report(b));
    let (sa, sb) = (ra.sobol.unwrap(), rb.sobol.unwrap());
    let all = |s: &saltelli::SobolReport| -> Vec<f64> {
        s.summaries
            .iter()
            .enumerate()
            .filter(|(k, _)| !skip.contains(k))
            .map(|(_, x)| x)
            .chain(s.channels.iter().flatten())
            .flat_map(|x| {
                x.s1.iter()
                    .chain(&x.st)
                    .chain(&x.s2)
                    .chain(&x.s1_conf)
                    .chain(&x.st_conf)
                    .copied()
                    .collect::<Vec<f64>>()
            })
            .collect()
    };
    let (xa, xb) = (all(&sa), all(&sb));
    assert_eq!(xa.len(), xb.len());
    let mut worst = 0.0f64;
    for (k, (x, y)) in xa.iter().zip(&xb).enumerate() {
        if x.is_nan() && y.is_nan() {
            continue;
        }
        let e = (x - y).abs();
        worst = worst.max(e);
        assert!(e <= tol, "{what}: index {k}: {x} vs {y}");
    }
    eprintln!("{what}: largest difference {worst:.2e} (tolerance {tol:.0e})");
}

#[test]
fn shards_chunks_and_the_state_give_one_runs_indices() {
    // martins1998 on W1 (0.4 s), 4 parameters, second-order indices
    let s = martins_study(256, true, "");
    assert_eq!(s.group(), 10);
    let whole = run(&s, &mut cpu64(), None);
    // two shards split the base samples, never a group; merged, then
    // through the state file: the same integer sums, so the same indices
    // and intervals to the bit (tolerance 0)
    let (lo0, hi0) = s.shard_range(0, 2);
    let (lo1, hi1) = s.shard_range(1, 2);
    assert_eq!((lo0, hi1, hi0 % 10), (0, 2560, 0));
    let mut a = run(&s, &mut cpu64(), Some((lo0, hi0)));
    let b = run(&s, &mut cpu64(), Some((lo1, hi1)));
    a.merge(&b).unwrap();
    let back = state::decode(&state::encode(&a)).unwrap();
    assert_eq!(back, a, "the state reads back exactly");
    assert_eq!(
        back.sobol.as_ref().unwrap().sums,
        whole.sobol.as_ref().unwrap().sums,
        "merged sums equal one run's"
    );
    assert_same_indices(&whole, &back, 0.0, "two merged shards vs one run", &[]);
    // a chunk that is not a multiple of the group is rounded down to one
    let c = martins_study(256, true, "chunk = 37");
    let chunked = run(&c, &mut cpu64(), None);
    assert_same_indices(&whole, &chunked, 0.0, "chunks of 30 vs the default", &[]);
    // a range that splits a group is refused, naming the group
    let e = montecarlo::run(
        &s,
        &mut cpu64(),
        &RunOptions {
            range: Some((0, 15)),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("Saltelli group of 10"), "{e}");
}

#[test]
fn cpu_f32_and_gpu_indices_agree_with_cpu_f64() {
    // the same study on the three backends: the outputs differ by f32
    // round-off (1e-5 relative, docs/accuracy.md), so the indices differ by
    // about that over the index's scale; measured 9.7e-7 on cpu-f32 and on
    // llvmpipe; tolerance 3e-6 (absolute, indices are in [0, 1]). Left
    // out: time_of_peak, a discrete output (the record of the peak), where
    // one muscle peaking a step earlier in f32 changes the indices wholesale
    // (or makes a constant output vary)
    let s = martins_study(512, false, "");
    let f64r = run(&s, &mut cpu64(), None);
    let mut f32e = Engine::Host(Box::new(CpuBackend::<f32>::new()));
    let f32r = run(&s, &mut f32e, None);
    assert_same_indices(&f64r, &f32r, 3e-6, "cpu-f32 vs cpu-f64", &[1]);
    if crate::common::with_gpu(|_| ()).is_some() {
        let mut g = Engine::Gpu(Box::new(GpuReducer::new(GpuBackend::with_context(
            shared_gpu_context(),
        ))));
        let gr = run(&s, &mut g, None);
        assert_same_indices(&f64r, &gr, 3e-6, "gpu vs cpu-f64", &[1]);
    }
}

#[test]
fn bad_sobol_studies_are_clear_errors() {
    let base = lifemod_study(64, 1, "");
    let cases = [
        (
            base.replace("[montecarlo.sobol]\n", "invalid = \"resample\"\n[montecarlo.sobol]\n"),
            "resample",
        ),
        (
            base.replace(
                "[montecarlo.sobol]\n",
                "correlation = { params = [\"tone\", \"preload\"], matrix = [[1.0, 0.2], [0.2, 1.0]] }\n[montecarlo.sobol]\n",
            ),
            "correlation",
        ),
        (base.replace("bootstrap = 300", "bootstrap = 1"), "montecarlo.sobol.bootstrap"),
        (base.replace("bootstrap = 300", "confidence = 1.5"), "montecarlo.sobol.confidence"),
        (base.replace("bootstrap = 300", "bootstrap = 10\nfoo = 1"), "foo"),
        (
            base.replace(
                "[distributions]\n",
                "[distributions]\n",
            )
            .replace(
                "sigma_max = { dist = \"uniform\", min = 0.4e6, max = 0.6e6 }\ntone = { dist = \"uniform\", min = 0.5, max = 1.5 }\npreload = { dist = \"uniform\", min = 0.0, max = 100.0 }\n",
                "",
            ),
            "at least one uncertain parameter",
        ),
    ];
    for (text, want) in cases {
        let e = Study::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains(want), "want `{want}` in: {e}");
    }
}

#[test]
fn the_chain_runs_a_sobol_study_and_its_shards_merge_exactly() {
    // gunther2012-chain (examples/gunther_mc.toml, shortened): the design
    // and the sums are the engine's outputs like any model's
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/gunther_mc.toml"
    ))
    .unwrap()
    .replace("samples = 2000", "samples = 8")
    .replace("sampling = \"latin-hypercube\"", "")
    .replace("duration = 2e-4", "duration = 4e-5")
    .replace(
        "pilot = 200",
        "pilot = 12\n[montecarlo.sobol]\nbootstrap = 20",
    );
    let s = Study::from_toml_str(&text).unwrap();
    let d = s.param_names.len();
    assert_eq!(s.settings.samples, 8 * (d as u64 + 2));
    let whole = run(&s, &mut cpu64(), None);
    let so = report::report(&whole).sobol.unwrap();
    assert_eq!(so.groups_used, 8);
    // f_fixed varies at every record after the first: finite indices there
    let last = &so.channels[1][so.channels[1].len() - 1];
    assert!(
        last.st.iter().all(|v| v.is_finite() && *v >= 0.0),
        "{last:?}"
    );
    let mut a = run(&s, &mut cpu64(), Some(s.shard_range(0, 3)));
    for k in 1..3 {
        a.merge(&run(&s, &mut cpu64(), Some(s.shard_range(k, 3))))
            .unwrap();
    }
    assert_eq!(a.sobol.unwrap().sums, whole.sobol.unwrap().sums);
}
