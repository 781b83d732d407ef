//! Tests: Monte Carlo studies (sampling, statistics, shards, sensitivity,
//! device reduction, bad input).

use crate::common::{shared_gpu_context, with_gpu};
use hillbatch::backend::cpu::CpuBackend;
use hillbatch::backend::gpu::GpuBackend;
use hillbatch::backend::gpu_reduce::GpuReducer;
use hillbatch::backend::Backend;
use hillbatch::montecarlo::stats::Moments;
use hillbatch::montecarlo::{self, shard, Accum, Engine, RunOptions, Study};

/// Linear-hill study: isometric at L = 1.1 cm, activation 1; `extra` adds
/// [montecarlo] keys, `dists` the [distributions] lines.
fn lh_study(samples: u64, extra: &str, dists: &str, duration: f64, dt: f64) -> String {
    format!(
        r#"
model = "linear-hill"
preset = "comsol-row-1"
[params]
L_rest = 0.01
[protocol]
duration = {duration}
dt = {dt}
[protocol.length]
kind = "constant"
value = 0.011
[protocol.activation]
kind = "constant"
value = 1.0
[protocol.record]
channels = ["force"]
every = 10
[montecarlo]
samples = {samples}
seed = 7
{extra}
[distributions]
{dists}
"#
    )
}

pub(crate) fn cpu64() -> Engine {
    Engine::Host(Box::new(CpuBackend::<f64>::new()))
}

pub(crate) fn run_range(study: &Study, e: &mut Engine, range: Option<(u64, u64)>) -> Accum {
    montecarlo::run(
        study,
        e,
        &RunOptions {
            range,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn distribution_moments_converge_to_analytic() {
    // N = 200 000 draws per distribution: the mean within 5 standard errors
    // (sd/sqrt(N)), the variance within 3 % (its relative standard error is
    // sqrt((kurtosis - 1)/N) < 0.6 % for these shapes)
    let n = 200_000u64;
    let dists = r#"
K_se = { dist = "uniform", min = 10.0, max = 20.0 }
K_pe = { dist = "normal", mean = 70.0, sd = 5.0 }
p = { dist = "lognormal", median = 40.0, sigma = 0.3 }
L_rest = { dist = "truncnormal", mean = 0.01, sd = 0.002, min = 0.009, max = 0.016 }
A_max = { dist = "lognormal", median = 2.0, sigma = 0.5, min = 1.0, max = 4.0 }
"#;
    for design in ["random", "latin-hypercube", "sobol"] {
        let s = Study::from_toml_str(&lh_study(
            n,
            &format!("sampling = \"{design}\""),
            dists,
            0.1,
            0.01,
        ))
        .unwrap();
        let (cols, _) = s.sampler.block(0, n);
        for ((k, d), col) in s.sampler.dims.iter().zip(&cols) {
            let m = Moments::of(col.iter().copied());
            let (mu, var) = d.mean_var();
            let se = (var / n as f64).sqrt();
            assert!(
                (m.mean - mu).abs() <= 5.0 * se,
                "{design} param {k} {}: mean {} vs analytic {mu} (5 se = {})",
                d.describe(),
                m.mean,
                5.0 * se
            );
            assert!(
                (m.var() / var - 1.0).abs() < 0.03,
                "{design} param {k} {}: variance {} vs analytic {var}",
                d.describe(),
                m.var()
            );
            let (lo, hi) = d.support();
            assert!(
                col.iter().all(|&x| x >= lo && x <= hi),
                "{}: draw outside the support",
                d.describe()
            );
        }
    }
}

#[test]
fn latin_hypercube_fills_every_stratum_once() {
    let n = 5000u64;
    let s = Study::from_toml_str(&lh_study(
        n,
        "sampling = \"latin-hypercube\"",
        "A_max = { dist = \"uniform\", min = 0.0, max = 1.0 }\nK_pe = { dist = \"uniform\", min = 0.0, max = 1.0 }",
        0.1,
        0.01,
    ))
    .unwrap();
    let (cols, _) = s.sampler.block(0, n);
    for col in &cols {
        let mut seen = vec![false; n as usize];
        for &u in col {
            let k = (u * n as f64).floor() as usize;
            assert!(!seen[k], "stratum {k} twice");
            seen[k] = true;
        }
    }
}

/// Scrambled Sobol' points: with N = 2^12 every dimension holds one muscle
/// in each of the N strata (the (0, m, 1)-net property, kept by Owen
/// scrambling), the draws are a pure function of (seed, i) (blocks joined at
/// any cut equal the whole), and another seed gives other points.
#[test]
fn sobol_points_fill_every_stratum_once_and_split_anywhere() {
    let n = 4096u64;
    let spec = |seed: u64| {
        lh_study(
            n,
            "sampling = \"sobol\"",
            "A_max = { dist = \"uniform\", min = 0.0, max = 1.0 }\nK_pe = { dist = \"uniform\", min = 0.0, max = 1.0 }\nK_se = { dist = \"uniform\", min = 0.0, max = 1.0 }",
            0.1,
            0.01,
        )
        .replace("seed = 7", &format!("seed = {seed}"))
    };
    let s = Study::from_toml_str(&spec(7)).unwrap();
    let (cols, _) = s.sampler.block(0, n);
    for (d, col) in cols.iter().enumerate() {
        let mut seen = vec![false; n as usize];
        for &u in col {
            let k = (u * n as f64).floor() as usize;
            assert!(!seen[k], "dimension {d}: stratum {k} twice");
            seen[k] = true;
        }
    }
    for cut in [1u64, 1000, 4095] {
        let (a, _) = s.sampler.block(0, cut);
        let (b, _) = s.sampler.block(cut, n);
        for d in 0..cols.len() {
            let joined: Vec<u64> = a[d].iter().chain(&b[d]).map(|x| x.to_bits()).collect();
            let whole: Vec<u64> = cols[d].iter().map(|x| x.to_bits()).collect();
            assert_eq!(joined, whole, "dimension {d}, cut at {cut}");
        }
    }
    let other = Study::from_toml_str(&spec(8)).unwrap();
    let (cols8, _) = other.sampler.block(0, 16);
    assert_ne!(cols8[0][..16], cols[0][..16]);
}

#[test]
fn correlation_is_induced_by_the_copula() {
    // normal marginals: the Pearson correlation equals the copula's 0.6 within 0.01 at N = 100 000
    let n = 100_000u64;
    let s = Study::from_toml_str(&lh_study(
        n,
        "correlation = { params = [\"A_max\", \"K_pe\"], matrix = [[1.0, 0.6], [0.6, 1.0]] }",
        "A_max = { dist = \"normal\", mean = 2.0, sd = 0.1 }\nK_pe = { dist = \"normal\", mean = 70.0, sd = 5.0 }",
        0.1,
        0.01,
    ))
    .unwrap();
    let (cols, _) = s.sampler.block(0, n);
    let r = hillbatch::montecarlo::sensitivity::pearson(&cols[0], &cols[1]);
    assert!((r - 0.6).abs() < 0.01, "correlation {r}");
}

#[test]
fn same_seed_gives_identical_samples_whatever_the_split() {
    let n = 2000u64;
    let s = Study::from_toml_str(&lh_study(
        n,
        "sampling = \"latin-hypercube\"\nchunk = 300",
        "A_max = { dist = \"normal\", rel_sd = 0.1 }\nL_rest = { dist = \"uniform\", rel = 0.05 }",
        0.2,
        0.01,
    ))
    .unwrap();
    let (all, _) = s.sampler.block(0, n);
    // chunk sizes
    for cut in [1u64, 333, 1999] {
        let (a, _) = s.sampler.block(0, cut);
        let (b, _) = s.sampler.block(cut, n);
        for d in 0..all.len() {
            let joined: Vec<u64> = a[d].iter().chain(&b[d]).map(|x| x.to_bits()).collect();
            let whole: Vec<u64> = all[d].iter().map(|x| x.to_bits()).collect();
            assert_eq!(joined, whole, "dimension {d}, cut at {cut}");
        }
    }
    // thread counts
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (c, _) = pool.install(|| s.sampler.block(0, n));
        assert_eq!(c, all, "{threads} threads");
    }
    // backends, chunk sizes and shards: the checksum of every sample drawn
    let want = hillbatch::montecarlo::sample::checksum(0, &all);
    let single = run_range(&s, &mut cpu64(), None);
    assert_eq!(single.checksum, want);
    let mut f32e = Engine::Host(Box::new(CpuBackend::<f32>::new()));
    assert_eq!(run_range(&s, &mut f32e, None).checksum, want, "cpu-f32");
    let mut s2 = s.clone();
    s2.settings.chunk = Some(77);
    assert_eq!(
        run_range(&s2, &mut cpu64(), None).checksum,
        want,
        "chunk 77"
    );
    let shards: Vec<Accum> = (0..3)
        .map(|k| run_range(&s, &mut cpu64(), Some(shard::shard_range(k, 3, n))))
        .collect();
    assert_eq!(shard::merge_all(shards).unwrap().checksum, want, "3 shards");
    with_gpu(|_| {
        let mut g = Engine::Gpu(Box::new(GpuReducer::new(GpuBackend::with_context(
            shared_gpu_context(),
        ))));
        assert_eq!(run_range(&s, &mut g, None).checksum, want, "gpu");
    });
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn merged_shards_equal_one_run() {
    let n = 3000u64;
    let s = Study::from_toml_str(&lh_study(
        n,
        "chunk = 500\nsubsample = 1000",
        "A_max = { dist = \"normal\", rel_sd = 0.1 }\nL_rest = { dist = \"normal\", rel_sd = 0.05 }\np = { dist = \"uniform\", rel = 0.2 }",
        0.5,
        0.01,
    ))
    .unwrap();
    let one = run_range(&s, &mut cpu64(), None);
    // 4 uneven shards, merged in a shuffled order, written and read back as JSON
    let dir = tempfile::tempdir().unwrap();
    let mut accs = Vec::new();
    for k in [2u64, 0, 3, 1] {
        let a = run_range(&s, &mut cpu64(), Some(shard::shard_range(k, 4, n)));
        let f = dir.path().join(format!("s{k}.json"));
        shard::save_state(&f, &a).unwrap();
        accs.push(shard::load_state(&f).unwrap());
    }
    let merged = shard::merge_all(accs).unwrap();
    assert_eq!(merged.n_done(), n);
    assert_eq!(
        (merged.n_ok, merged.n_invalid, merged.n_diverged),
        (one.n_ok, one.n_invalid, one.n_diverged)
    );
    let close = |a: &Moments, b: &Moments, what: &str| {
        assert_eq!(a.n, b.n, "{what}: count");
        assert!(
            rel(a.mean, b.mean) < 1e-12,
            "{what}: mean {} vs {}",
            a.mean,
            b.mean
        );
        assert!(
            rel(a.m2, b.m2) < 1e-9 || (a.m2 - b.m2).abs() < 1e-20,
            "{what}: M2 {} vs {}",
            a.m2,
            b.m2
        );
        assert_eq!((a.min, a.max), (b.min, b.max), "{what}: extremes");
    };
    for (c, (ra, rb)) in merged.traj.iter().zip(&one.traj).enumerate() {
        for (r, (a, b)) in ra.iter().zip(rb).enumerate() {
            close(a, b, &format!("channel {c} record {r}"));
        }
    }
    for (a, b) in merged.summary.iter().zip(&one.summary) {
        close(a, b, "summary");
    }
    assert_eq!(merged.traj_hist, one.traj_hist, "histograms merge exactly");
    assert_eq!(merged.summary_hist, one.summary_hist);
    assert_eq!(merged.sub, one.sub, "the same Spearman subsample");
    assert!(!one.sub.is_empty() && one.sub.len() < n as usize);
    let (ra, rb) = (
        montecarlo::report::report(&merged),
        montecarlo::report::report(&one),
    );
    assert_eq!(
        ra.summaries,
        rb.summaries
            .iter()
            .map(|x| {
                let mut y = x.clone();
                // moments to round-off: take the merged means/sds, compare quantiles exactly
                y.mean = ra
                    .summaries
                    .iter()
                    .find(|z| z.name == x.name)
                    .unwrap()
                    .mean
                    .clone();
                y.sd = ra
                    .summaries
                    .iter()
                    .find(|z| z.name == x.name)
                    .unwrap()
                    .sd
                    .clone();
                y
            })
            .collect::<Vec<_>>()
    );
    for (a, b) in ra.src.iter().flatten().zip(rb.src.iter().flatten()) {
        // NaN where a summary has no spread (time_of_peak of a monotonic rise)
        assert!(
            (a - b).abs() < 1e-9 || (a.is_nan() && b.is_nan()),
            "src {a} vs {b}"
        );
    }
    let bits = |v: &Vec<Vec<f64>>| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&ra.spearman), bits(&rb.spearman));
    assert!(
        ra.src[3].iter().all(|x| x.is_finite()),
        "final force has finite SRCs"
    );
    // overlapping shards are refused
    let a = run_range(&s, &mut cpu64(), Some((0, 100)));
    let mut b = a.clone();
    assert!(b.merge(&a).unwrap_err().to_string().contains("overlap"));
}

#[test]
fn linear_hill_steady_force_variance_matches_the_analytic_one() {
    // F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe), ΔL = L − L_rest: linear in A_max and
    // L_rest, so Var F∞ = g² (K_pe² σ_L² + σ_A²) with g = K_se/(K_se + K_pe), and
    // SRC_A² = σ_A²/(K_pe² σ_L² + σ_A²). After 3 s (12.6 τ) the force has settled.
    // N = 20 000: the variance's relative standard error is 1 %, the check allows 4 %.
    let n = 20_000u64;
    let (sd_a, sd_l) = (0.3, 0.002);
    let s = Study::from_toml_str(&lh_study(
        n,
        "chunk = 4096",
        &format!("A_max = {{ dist = \"normal\", mean = 1.5, sd = {sd_a} }}\nL_rest = {{ dist = \"normal\", mean = 0.01, sd = {sd_l} }}"),
        3.0,
        0.01,
    ))
    .unwrap();
    let kse = s.sampler.nominal[0];
    let kpe = s.sampler.nominal[1];
    let g = kse / (kse + kpe);
    let var_in = kpe * kpe * sd_l * sd_l + sd_a * sd_a;
    let var_f = g * g * var_in;
    let mean_f = g * (kpe * (0.011 - 0.01) + 1.5);
    let acc = run_range(&s, &mut cpu64(), None);
    assert_eq!(acc.n_ok, n);
    let fin = &acc.summary[3];
    assert!(
        rel(fin.var(), var_f) < 0.04,
        "variance {} vs analytic {var_f}",
        fin.var()
    );
    assert!(
        (fin.mean - mean_f).abs() < 5.0 * (var_f / n as f64).sqrt(),
        "mean {} vs {mean_f}",
        fin.mean
    );
    let rep = montecarlo::report::report(&acc);
    let share_a = sd_a * sd_a / var_in;
    let ia = acc.params.iter().position(|p| p == "A_max").unwrap();
    let il = acc.params.iter().position(|p| p == "L_rest").unwrap();
    let src = &rep.src[3];
    assert!(
        (src[ia] * src[ia] - share_a).abs() < 0.02,
        "SRC_A² {} vs {share_a}",
        src[ia] * src[ia]
    );
    assert!(
        (src[il] * src[il] - (1.0 - share_a)).abs() < 0.02,
        "SRC_L² {}",
        src[il] * src[il]
    );
    assert!(src[il] < 0.0, "a longer rest length lowers the force");
    assert!(src[ia].abs() > src[il].abs(), "A_max dominates");
    assert!(rep.spearman[3][ia].abs() > rep.spearman[3][il].abs());
    // the last record of the force band is the same steady force
    let last = acc.traj[0].last().unwrap();
    assert!(rel(last.var(), var_f) < 0.04);
}

#[test]
fn gpu_reduced_moments_equal_host_moments_of_the_same_trajectories() {
    // one chunk on the gpu: moments reduced on the device vs the host's f64
    // moments of the read-back trajectories of the same run. Tolerance: mean
    // within 1e-5 (|mean| + sd), sd within 1e-4 relative (f32 shifted sums of
    // 4096 terms); histogram counts per row within 0.1 % of N (edge values).
    with_gpu(|_| {
        let n = 10_000u64;
        let s = Study::from_toml_str(&lh_study(
            n,
            "",
            "A_max = { dist = \"normal\", rel_sd = 0.1 }\nL_rest = { dist = \"normal\", rel_sd = 0.05 }",
            0.5,
            0.005,
        ))
        .unwrap();
        let (cols, _) = s.sampler.block(0, n);
        let (pop, proto) = s.chunk(&cols, n as usize).unwrap();
        let mut g = GpuBackend::with_context(shared_gpu_context());
        let full = g.run(&pop, &proto).unwrap();
        let t = full.trajectories.as_ref().unwrap();
        let nrec = t.times.len();
        let shift: Vec<f32> = (0..nrec)
            .map(|r| t.data[0][r * n as usize] as f32)
            .collect();
        let bins = 256;
        let edges: Vec<[f32; 2]> = (0..nrec).map(|_| [-1.0f32, bins as f32 / 6.0]).collect();
        let mut red = GpuReducer::new(GpuBackend::with_context(shared_gpu_context()));
        let (res, rows) = red.run_chunk(&pop, &proto, &shift, &edges, bins).unwrap();
        assert_eq!(res.status, full.status);
        assert!(res.trajectories.is_none());
        for r in 0..nrec {
            let row = &t.data[0][r * n as usize..(r + 1) * n as usize];
            let host = Moments::of(row.iter().copied());
            let dev = rows.moments[r];
            assert_eq!(dev.n, host.n, "record {r}");
            let sd = host.sd();
            assert!(
                (dev.mean - host.mean).abs() <= 1e-5 * (host.mean.abs() + sd),
                "record {r}: mean device {} host {}",
                dev.mean,
                host.mean
            );
            assert!(
                (dev.sd() - sd).abs() <= 1e-4 * sd + 1e-7,
                "record {r}: sd device {} host {sd}",
                dev.sd()
            );
            assert_eq!(
                (dev.min as f32, dev.max as f32),
                (host.min as f32, host.max as f32)
            );
            let mut h = hillbatch::montecarlo::stats::Hist::new(-1.0, 5.0, bins);
            row.iter().for_each(|&x| h.add(x));
            assert_eq!(rows.hist[r].iter().sum::<u64>(), n);
            let diff: u64 = h
                .counts
                .iter()
                .zip(&rows.hist[r])
                .map(|(a, b)| a.abs_diff(*b))
                .sum();
            assert!(
                diff <= n / 1000,
                "record {r}: {diff} histogram counts differ"
            );
        }
        // a whole study on the gpu engine agrees with cpu-f64 to f32 precision (1e-4 relative)
        let mut ge = Engine::Gpu(Box::new(red));
        let a = run_range(&s, &mut ge, None);
        let b = run_range(&s, &mut cpu64(), None);
        for (x, y) in a.traj[0].iter().zip(&b.traj[0]) {
            assert_eq!(x.n, y.n);
            assert!(
                (x.mean - y.mean).abs() <= 1e-4 * (y.mean.abs() + y.sd()) + 1e-9,
                "{} vs {}",
                x.mean,
                y.mean
            );
            assert!(
                (x.sd() - y.sd()).abs() <= 1e-3 * y.sd() + 1e-7,
                "{} vs {}",
                x.sd(),
                y.sd()
            );
        }
    });
}

#[test]
fn invalid_draw_policies() {
    // martins1998 L0 >= 1e-4 m: normal(0.1, 0.08) puts Φ(-1.25) ≈ 10.6 % below it
    let study = |policy: &str| {
        Study::from_toml_str(&format!(
            r#"
model = "martins1998"
[protocol]
duration = 0.05
dt = 0.001
[protocol.excitation]
kind = "constant"
value = 0.5
[montecarlo]
samples = 4000
invalid = "{policy}"
[distributions]
L0 = {{ dist = "normal", mean = 0.1, sd = 0.08 }}
"#
        ))
        .unwrap()
    };
    let flag = run_range(&study("flag"), &mut cpu64(), None);
    let frac = flag.n_invalid as f64 / 4000.0;
    assert!((frac - 0.1056).abs() < 0.02, "flagged fraction {frac}");
    assert_eq!(flag.n_ok + flag.n_invalid + flag.n_diverged, 4000);
    assert_eq!(
        flag.summary[0].n, flag.n_ok,
        "flagged muscles are not in the statistics"
    );
    assert!(flag.param_moments[0].min >= 1e-4);
    let tr = run_range(&study("truncate"), &mut cpu64(), None);
    assert_eq!(tr.n_invalid, 0);
    let rs = run_range(&study("resample"), &mut cpu64(), None);
    assert_eq!(rs.n_invalid, 0);
    assert!(rs.redraws > 200, "redraws {}", rs.redraws);
}

#[test]
fn bad_study_input_is_a_clear_error() {
    let err = |extra: &str, dists: &str| {
        Study::from_toml_str(&lh_study(100, extra, dists, 0.1, 0.01))
            .and_then(|s| s.validate().map(|_| s))
            .unwrap_err()
            .to_string()
    };
    let e = err("", "F0 = { dist = \"normal\", sd = 1.0 }");
    assert!(
        e.contains("distributions.F0") && e.contains("no parameter"),
        "{e}"
    );
    let e = err("", "A_max = { dist = \"normal\", sd = -1.0 }");
    assert!(
        e.contains("distributions.A_max") && e.contains("> 0"),
        "{e}"
    );
    let e = err(
        "",
        "A_max = { dist = \"truncnormal\", sd = 0.1, min = 3.0, max = 1.0 }",
    );
    assert!(e.contains("min < max"), "{e}");
    let e = err("", "A_max = { dist = \"uniform\", min = 3.0, max = 1.0 }");
    assert!(e.contains("min < max"), "{e}");
    let e = err(
        "correlation = { params = [\"A_max\", \"K_pe\", \"p\"], matrix = [[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]] }",
        "A_max = { dist = \"normal\", rel_sd = 0.1 }\nK_pe = { dist = \"normal\", rel_sd = 0.1 }\np = { dist = \"normal\", rel_sd = 0.1 }",
    );
    assert!(e.contains("not positive definite"), "{e}");
    let e = err(
        "correlation = { params = [\"A_max\", \"A_max\"], matrix = [[1.0, 0.5], [0.5, 1.0]] }",
        "A_max = { dist = \"normal\", rel_sd = 0.1 }",
    );
    assert!(
        e.contains("montecarlo.correlation.params") && e.contains("`A_max` is listed twice"),
        "{e}"
    );
    let e = err("", "A_max = { dist = \"gamma\", sd = 0.1 }");
    assert!(e.contains("unknown distribution"), "{e}");
    let e = err("", "A_max = { dist = \"uniform\", sd = 0.1 }");
    assert!(e.contains("does not apply"), "{e}");
    let e = err("quantiles = [0.5, 1.5]", "");
    assert!(e.contains("montecarlo.quantiles"), "{e}");
    let e = Study::from_toml_str(&lh_study(0, "", "", 0.1, 0.01))
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("montecarlo.samples"), "{e}");
    assert!(shard::parse_shard("4/4").is_err() && shard::parse_shard("1/4").is_ok());
}

#[test]
fn histogram_quantiles_lie_within_one_bin_of_the_exact_ones() {
    // exact: the sorted values of the same population from one full run;
    // a histogram quantile inside the edges is within one bin width of it
    let n = 3000u64;
    let s = Study::from_toml_str(&lh_study(
        n,
        "chunk = 700\nbins = 256\npilot = 200",
        "A_max = { dist = \"lognormal\", sigma = 0.3 }\nL_rest = { dist = \"normal\", rel_sd = 0.05 }",
        0.5,
        0.01,
    ))
    .unwrap();
    let acc = run_range(&s, &mut cpu64(), None);
    let rep = montecarlo::report::report(&acc);
    let (cols, _) = s.sampler.block(0, n);
    let (pop, proto) = s.chunk(&cols, n as usize).unwrap();
    let full = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    let exact = |v: &[f64], q: f64| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| a.total_cmp(b));
        v[((q * n as f64).ceil() as usize).clamp(1, n as usize) - 1]
    };
    let sums = [
        &full.summary.peak_force,
        &full.summary.time_of_peak,
        &full.summary.impulse,
        &full.summary.final_force,
    ];
    let mut checked = 0;
    for (k, v) in sums.iter().enumerate() {
        let se = &rep.summaries[k];
        let h = &acc.summary_hist[k];
        for (qi, &q) in rep.levels.iter().enumerate() {
            let (got, want) = (se.quantiles[qi][0], exact(v, q));
            if want >= h.lo && want < h.hi {
                assert!(
                    (got - want).abs() <= h.width() * 1.0001,
                    "{} q{q}: {got} vs exact {want} (bin {})",
                    se.name,
                    h.width()
                );
                checked += 1;
            }
        }
    }
    let t = full.trajectories.as_ref().unwrap();
    for r in 0..t.times.len() {
        let row = &t.data[0][r * n as usize..(r + 1) * n as usize];
        let h = &acc.traj_hist[0][r];
        for (qi, &q) in rep.levels.iter().enumerate() {
            let (got, want) = (rep.channels[0].quantiles[qi][r], exact(row, q));
            if want >= h.lo && want < h.hi {
                assert!(
                    (got - want).abs() <= h.width() * 1.0001,
                    "record {r} q{q}: {got} vs exact {want}"
                );
                checked += 1;
            }
        }
    }
    assert!(
        checked > 3 * t.times.len(),
        "only {checked} quantiles fell inside the edges"
    );
}

#[test]
fn cli_runs_shards_and_merges_them_into_one_run() {
    // hillbatch montecarlo (whole, and 2 shards) + hillbatch merge: the merged
    // state has the single run's counts, histograms and moments (1e-12)
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("study.toml");
    std::fs::write(
        &spec,
        lh_study(
            600,
            "chunk = 128",
            "A_max = { dist = \"normal\", rel_sd = 0.1 }\nK_pe = { dist = \"uniform\", rel = 0.2 }",
            0.3,
            0.01,
        ),
    )
    .unwrap();
    let exe = env!("CARGO_BIN_EXE_hillbatch");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(exe)
            .args(args)
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let d = |s: &str| dir.path().join(s).display().to_string();
    let spec_s = spec.display().to_string();
    let out = run(&[
        "montecarlo",
        &spec_s,
        "--backend",
        "cpu-f64",
        "--out",
        &d("one"),
    ]);
    assert!(out.contains("SRC") && out.contains("A_max"), "{out}");
    for k in 0..2 {
        run(&[
            "montecarlo",
            &spec_s,
            "--backend",
            "cpu-f64",
            "--shard",
            &format!("{k}/2"),
            "--out",
            &d(&format!("s{k}")),
        ]);
    }
    run(&["merge", &d("s0"), &d("s1"), "--out", &d("merged")]);
    for f in [
        "montecarlo.npz",
        "stats.csv",
        "sensitivity.csv",
        "state.bin",
        "band_force.png",
        "tornado.png",
    ] {
        assert!(
            dir.path().join("merged").join(f).is_file(),
            "merged/{f} missing"
        );
        assert!(dir.path().join("one").join(f).is_file(), "one/{f} missing");
    }
    let one = shard::load_state(&dir.path().join("one")).unwrap();
    let merged = shard::load_state(&dir.path().join("merged")).unwrap();
    assert_eq!((merged.n_done(), merged.n_ok), (one.n_done(), one.n_ok));
    assert_eq!(merged.traj_hist, one.traj_hist);
    assert_eq!(merged.checksum, one.checksum);
    for (a, b) in merged.summary.iter().zip(&one.summary) {
        assert!(rel(a.mean, b.mean) < 1e-12 && (rel(a.m2, b.m2) < 1e-9 || a.m2 == b.m2));
    }
    // a bad shard argument is refused with the expected form
    let o = std::process::Command::new(exe)
        .args(["montecarlo", &spec_s, "--shard", "2/2"])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("k/n"));
}
