//! The Günther et al. 2012 CE chain (seed 003, docs/models/gunther2012_chain.md): the seed's
//! closed form (appendix A), the seed's figures 2 and 3 as stated in its
//! section 3, parity of cpu-f64 / cpu-f32 / gpu, bad input, and the CLI
//! (`run`, `plot`).

use crate::common::{shared_gpu_context, with_gpu};
use hillbatch::chain::{
    self, chain_ce_force, ChainConsts, ChainPopulation, ChainProtocol, ChainResults, CHANNELS,
    N_PARAMS, PARAMS,
};
use hillbatch::Error;
use proptest::prelude::*;
use std::process::Command;

const SIX: [f64; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

fn population(preset: &str, i_m: &[f64]) -> ChainPopulation {
    let mut p = ChainPopulation::with_preset(i_m.len(), preset).unwrap();
    p.set("I_M", i_m).unwrap();
    p
}

fn ch(r: &ChainResults, name: &str, i: usize) -> Vec<f64> {
    r.channel(name, i).unwrap()
}

/// First record time at which `pred` holds.
fn first_time(t: &[f64], y: &[f64], pred: impl Fn(f64) -> bool) -> Option<f64> {
    t.iter().zip(y).find(|(_, v)| pred(**v)).map(|(t, _)| *t)
}

/// (1) Seed eqs. A.1–A.6: one CE with the force–velocity relation
/// linearised at v = 0 driving one mass m = M/2 (I_M = 1: the fixed mass
/// does not move) has `v(t) = (F0/(m γ))(exp(−γ t) − 1)`, `γ = (F0 + A)/(m B)`.
/// The force–length relation is made flat (ΔW_asc = 1000) so that F0 stays
/// F_max, as the closed form assumes. Tolerance 1e-6 relative (to |v_end|).
#[test]
fn closed_form_linearised_one_ce() {
    let mut pop = population("small", &[1.0]);
    pop.set("fv_linear", &[1.0]).unwrap();
    pop.set("dW_asc", &[1000.0]).unwrap();
    let (big_m, f0, l) = (0.0065, 30.0, 0.015);
    let (a, b) = (0.1 * f0, 1.0 * l);
    let m = big_m / 2.0;
    let gamma = (f0 + a) / (m * b);
    let v_end = -f0 / (m * gamma);
    let tau = 1.0 / gamma;
    let mut proto = ChainProtocol::new(20.0 * tau, tau / 20.0).record(&["v_free", "f_fixed"], 1);
    proto.rtol = 1e-11;
    proto.atol = 1e-12;
    let r = chain::run_reference(&pop, &proto).unwrap();
    let v = ch(&r, "v_free", 0);
    let mut worst = 0.0f64;
    for (k, t) in r.times().iter().enumerate() {
        let exact = f0 / (m * gamma) * ((-gamma * t).exp() - 1.0);
        let e = (v[k] - exact).abs() / v_end.abs();
        worst = worst.max(e);
        // 1e-6 is docs/validation.md's stated bound for this closed form, not 3x the
        // measured 2.7e-11 (AMD EPYC, 907e87c; adaptive ROS2 at rtol 1e-11)
        assert!(
            e <= 1e-6,
            "record {k}, t = {t:e}: v = {:e}, closed form {exact:e}, rel err {e:e}",
            v[k]
        );
    }
    // the fixed-end force follows F_lin(v(t)) = F0 exp(−γt) for I_M = 1
    let f = ch(&r, "f_fixed", 0);
    for (k, t) in r.times().iter().enumerate() {
        let exact = f0 * (-gamma * t).exp();
        // as v: the stated 1e-6, measured 2.7e-11 F0
        assert!(
            (f[k] - exact).abs() <= 1e-6 * f0,
            "record {k}: F = {}, closed form {exact}",
            f[k]
        );
    }
    eprintln!(
        "closed form: worst rel err {worst:e} over {} records",
        v.len()
    );
}

/// The seed's appendix A time constants from the parameters:
/// τ(v=0) = 3.0e-6 s and τ(v=−v_max) = 3.6e-4 s for the small muscle (2 %).
/// Why not 3x measured: the seed paper prints these to two digits, so 2 % is
/// the precision of the published value; the seed figures' checks below
/// (small_muscle_figure_2, big_muscle_figure_3) likewise read their bounds
/// off the paper's figures, and "exactly" (1e-9) is an algebraic identity.
#[test]
fn appendix_a_time_constants() {
    let p = population("small", &[1.0]);
    let (t0, t1) = chain::time_constants(p.params(0));
    assert!((t0 / 3.0e-6 - 1.0).abs() < 0.02, "τ(v=0) = {t0:e}");
    assert!((t1 / 3.6e-4 - 1.0).abs() < 0.02, "τ(v=-vmax) = {t1:e}");
    let big = population("big", &[1.0]);
    let (b0, b1) = chain::time_constants(big.params(0));
    assert!((b0 / t0 - 100.0).abs() < 1e-9 && (b1 / t1 - 100.0).abs() < 1e-9);
}

fn small_run() -> ChainResults {
    let proto = ChainProtocol::new(1e-3, 1e-6).record(&["v_free", "f_fixed", "mu_eff"], 1);
    chain::run_reference(&population("small", &SIX), &proto).unwrap()
}

/// (2) Seed section 3.1 and figure 2 (small muscle, M = 6.5 g, F_max = 30 N,
/// l_M_opt = 0.015 m, v_M_max = 0.15 m/s), for I_M = 1 … 32:
/// - the fixed-end force has dropped to about zero by 0.2 ms: below 2 % of
///   F_max at 0.2 ms, and still above 10 % at 0.02 ms (it is a decay, not a jump);
/// - the free end reaches v_max by about 0.5 ms: |v_free(0.5 ms)| ≥ 0.95 v_M_max,
///   and never more than v_M_max (+0.1 %);
/// - μ_eff = M/2 exactly (1e-9) for I_M = 1 while the free end accelerates;
/// - for I_M > 1, μ_eff(0) = M/(I_M + 1) (only the free mass is unbalanced),
///   and at 0.2–0.3 ms it lies a little above M/2: in [0.5 M, 0.65 M].
#[test]
fn small_muscle_figure_2() {
    let r = small_run();
    let t = r.times().to_vec();
    let (big_m, f_max, vmax) = (0.0065, 30.0, 0.15);
    let at = |x: f64| t.iter().position(|&s| (s - x).abs() < 1e-9).unwrap();
    for (i, &im) in SIX.iter().enumerate() {
        assert_eq!(r.status[i], hillbatch::Status::Ok, "I_M = {im}");
        let f = ch(&r, "f_fixed", i);
        let v = ch(&r, "v_free", i);
        let mu = ch(&r, "mu_eff", i);
        assert!((f[0] - f_max).abs() < 1e-12 * f_max, "F(0) = {}", f[0]);
        assert!(
            f[at(2e-4)] < 0.02 * f_max,
            "I_M = {im}: F(0.2 ms) = {} N",
            f[at(2e-4)]
        );
        assert!(
            f[at(2e-5)] > 0.10 * f_max,
            "I_M = {im}: F(0.02 ms) = {} N",
            f[at(2e-5)]
        );
        assert!(
            -v[at(5e-4)] >= 0.95 * vmax,
            "I_M = {im}: v(0.5 ms) = {}",
            v[at(5e-4)]
        );
        let vmin = v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(-vmin <= vmax * 1.001, "I_M = {im}: |v| max = {}", -vmin);
        if im == 1.0 {
            for (k, m) in mu.iter().enumerate().take(400) {
                assert!(
                    (m - big_m / 2.0).abs() <= 1e-9 * big_m,
                    "record {k}: μ_eff = {m}"
                );
            }
        } else {
            let m0 = big_m / (im + 1.0);
            assert!(
                (mu[0] - m0).abs() <= 1e-12 * big_m,
                "I_M = {im}: μ_eff(0) = {}",
                mu[0]
            );
            for x in [2e-4, 2.5e-4, 3e-4] {
                let m = mu[at(x)];
                assert!(
                    (0.5 * big_m..=0.65 * big_m).contains(&m),
                    "I_M = {im}: μ_eff({x}) = {m} (M/2 = {})",
                    big_m / 2.0
                );
            }
        }
        eprintln!(
            "small I_M = {im:>2}: F(0.1 ms) = {:.4} N, F(0.2 ms) = {:.5} N, v(0.5 ms) = {:.5} m/s, v(1 ms) = {:.5}, μ_eff(0.25 ms) = {:.4} g",
            f[at(1e-4)],
            f[at(2e-4)],
            v[at(5e-4)],
            v[v.len() - 1],
            mu[at(2.5e-4)] * 1e3
        );
    }
    // the mass distribution converges: I_M = 16 and 32 differ by < 1 % of v_max
    let (v16, v32) = (ch(&r, "v_free", 4), ch(&r, "v_free", 5));
    let d = v16
        .iter()
        .zip(&v32)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 0.01 * vmax, "|v16 - v32| max = {d}");
}

/// (2) Seed section 3.3 and figure 3 (big muscle: 650 g, 300 N, 0.15 m):
/// - the time scale is ~100×: the time the fixed-end force takes to drop to
///   10 % of F_max is 50–200 × the small muscle's;
/// - the free end never reaches its theoretical v_M_max = 1.5 m/s: its
///   largest speed lies in [0.85, 0.99] v_M_max (the seed: 0.93);
/// - the free-end acceleration reaches zero (the pole of μ_eff) between
///   20 and 45 ms (the seed: ~35 ms for I_M = 1, ~30 ms for I_M = 32).
#[test]
fn big_muscle_figure_3() {
    let im = [1.0, 32.0];
    let proto = ChainProtocol::new(0.06, 1e-4).record(&["v_free", "f_fixed", "a_free"], 1);
    let r = chain::run_reference(&population("big", &im), &proto).unwrap();
    let small = small_run();
    let t = r.times().to_vec();
    for (i, &n) in im.iter().enumerate() {
        let f = ch(&r, "f_fixed", i);
        let v = ch(&r, "v_free", i);
        let a = ch(&r, "a_free", i);
        let j = if n == 1.0 { 0 } else { 5 };
        let t_small = first_time(small.times(), &ch(&small, "f_fixed", j), |x| x < 3.0).unwrap();
        let t_big = first_time(&t, &f, |x| x < 30.0).unwrap();
        let ratio = t_big / t_small;
        assert!(
            (50.0..=200.0).contains(&ratio),
            "I_M = {n}: time-scale ratio {ratio}"
        );
        let vpeak = -v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            (0.85 * 1.5..=0.99 * 1.5).contains(&vpeak),
            "I_M = {n}: peak speed {vpeak} m/s"
        );
        let t_pole = first_time(&t, &a, |x| x >= 0.0).unwrap();
        assert!(
            (0.020..=0.045).contains(&t_pole),
            "I_M = {n}: a_free = 0 at {t_pole} s"
        );
        eprintln!(
            "big I_M = {n:>2}: F < 10 % at {t_big:.5} s (small: {t_small:.3e} s, ratio {ratio:.1}), peak |v| = {vpeak:.4} m/s = {:.3} v_max, a_free = 0 at {t_pole:.4} s",
            vpeak / 1.5
        );
    }
}

/// Largest |a − b| over records and muscles, scaled by `scale`, for one channel.
fn max_dev(a: &ChainResults, b: &ChainResults, name: &str, scale: f64, from: f64) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for i in 0..a.n {
        let (x, y) = (ch(a, name, i), ch(b, name, i));
        for (k, t) in a.times().iter().enumerate() {
            if *t < from {
                continue;
            }
            let e = (x[k] - y[k]).abs() / scale;
            if e > worst.0 {
                worst = (
                    e,
                    format!("muscle {i}, record {k} (t = {t:e}): {} vs {}", x[k], y[k]),
                );
            }
        }
    }
    worst
}

/// The measured error of the fixed-step scheme (8 ROS2 steps per 1 µs
/// output step, h = 125 ns, small muscle): fixed-step f64 vs the adaptive
/// reference (discretisation), cpu-f32 vs fixed-step f64 (round-off).
/// Stated tolerances: v_free within 5e-3 v_M_max and f_fixed within
/// 5e-3 F_max from t = 0 on (the initial µs-scale layer included) for the
/// discretisation; 1e-4 for the round-off.
#[test]
fn fixed_step_error_vs_reference() {
    let pop = population("small", &SIX);
    let proto = ChainProtocol::new(1e-3, 1e-6).record(&["v_free", "f_fixed"], 1);
    let rf = chain::run_reference(&pop, &proto).unwrap();
    let fx = chain::run_fixed::<f64>(&pop, &proto).unwrap();
    let f32r = chain::run_fixed::<f32>(&pop, &proto).unwrap();
    // measured on AMD EPYC at 907e87c (docs/validation.md's table): discretisation
    // v_free 2.5e-3, f_fixed 4.6e-3 (5e-3 holds both, at most 2x); f32
    // round-off 1.6e-5 and 1.9e-6, held at 8e-5 (5x the larger: another
    // CPU's f32 lanes may round differently)
    for (name, scale, tol) in [("v_free", 0.15, 5e-3), ("f_fixed", 30.0, 5e-3)] {
        let (e, at) = max_dev(&fx, &rf, name, scale, 0.0);
        eprintln!("fixed f64 vs reference, {name}: {e:e} of scale ({at})");
        assert!(e <= tol, "{name}: fixed-step error {e:e} > {tol:e}: {at}");
        let (e, at) = max_dev(&f32r, &fx, name, scale, 0.0);
        eprintln!("cpu-f32 vs fixed f64, {name}: {e:e} of scale ({at})");
        assert!(e <= 8e-5, "{name}: f32 round-off {e:e}: {at}");
    }
}

/// (3) Parity: one body (small muscle, six chains, 1 ms; big muscle,
/// I_M = 1 and 8, 60 ms) on cpu-f64 (adaptive reference), cpu-f32 and gpu
/// (fixed-step ROS2, 8 steps per output step). Stated tolerances (docs/validation.md's
/// table), measured on AMD EPYC at 907e87c: gpu vs cpu-f32 within 2e-6 of
/// scale (v_M_max, F_max, l_M_opt; measured 4.0e-7, held at 5x: same
/// scheme, f32 transcendental functions differ between devices), each vs
/// cpu-f64 within 5e-3 of scale for v_free and f_fixed (the discretisation
/// error of [`fixed_step_error_vs_reference`], measured 4.6e-3) and 7.5e-5
/// for l_m (measured 1.5e-5, 5x); the gpu's impulses within 2e-3 of
/// cpu-f64's (measured 1.2e-3).
#[test]
fn parity_cpu_f64_f32_gpu() {
    let cases = [
        (
            population("small", &SIX),
            ChainProtocol::new(1e-3, 1e-6),
            0.15,
            30.0,
        ),
        (
            population("big", &[1.0, 8.0]),
            ChainProtocol::new(0.06, 1e-4),
            1.5,
            300.0,
        ),
    ];
    for (pop, proto, vs, fs) in cases {
        let proto = proto.record(&["v_free", "f_fixed", "l_m"], 1);
        let r64 = chain::run_reference(&pop, &proto).unwrap();
        let r32 = chain::run_fixed::<f32>(&pop, &proto).unwrap();
        let gpu = with_gpu(|_| chain::gpu::run_gpu(&shared_gpu_context(), &pop, &proto).unwrap());
        let lm = pop.params(0)[chain::P_L_M_OPT];
        for (name, scale, tol) in [
            ("v_free", vs, 5e-3),
            ("f_fixed", fs, 5e-3),
            ("l_m", lm, 7.5e-5),
        ] {
            let (e, at) = max_dev(&r32, &r64, name, scale, 0.0);
            eprintln!("cpu-f32 vs cpu-f64 {name}: {e:e} ({at})");
            assert!(
                e <= tol,
                "cpu-f32 vs cpu-f64, {name}: {e:e} > {tol:e} at {at}"
            );
            if let Some(g) = &gpu {
                assert!(g.status.iter().all(|s| *s == hillbatch::Status::Ok));
                let (e, at) = max_dev(g, &r32, name, scale, 0.0);
                eprintln!("gpu vs cpu-f32 {name}: {e:e} ({at})");
                assert!(e <= 2e-6, "gpu vs cpu-f32, {name}: {e:e} > 2e-6 at {at}");
                let (e, at) = max_dev(g, &r64, name, scale, 0.0);
                eprintln!("gpu vs cpu-f64 {name}: {e:e} ({at})");
                assert!(e <= tol, "gpu vs cpu-f64, {name}: {e:e} > {tol:e} at {at}");
            }
        }
        // summaries agree too
        if let Some(g) = &gpu {
            for i in 0..pop.len() {
                let (a, b) = (g.summary.impulse[i], r64.summary.impulse[i]);
                assert!(
                    (a - b).abs() <= 2e-3 * b.abs(),
                    "muscle {i}: impulse gpu {a} vs cpu-f64 {b}"
                );
            }
        }
    }
}

/// Repeated GPU runs on one context reuse the buffers it keeps (a session's
/// evaluations, a study's chunks): a new set only when the kept one is too
/// small. A run on reused buffers gives bit for bit what
/// a fresh context gives, after a run whose chains were all fine as after
/// one with a diverged chain (whose later records were never written).
#[test]
fn gpu_runs_reuse_the_context_buffers() {
    use hillbatch::backend::gpu::GpuContext;
    with_gpu(|_| {
        // the second chain of `div` diverges (as in divergence_is_flagged_per_muscle)
        let mut div = population("small", &[1.0, 1.0]);
        div.set_muscle(1, "fv_linear", 1.0).unwrap();
        div.set_muscle(1, "dW_asc", 1000.0).unwrap();
        div.set_muscle(1, "B_rel", 1000.0).unwrap();
        let ok = population("small", &[1.0, 2.0]);
        let mut proto = ChainProtocol::new(2.0, 1e-3).record(&["v_free", "f_fixed"], 1);
        proto.substeps = 1;
        let bits = |r: &ChainResults| {
            let t = r.trajectories.as_ref().unwrap();
            let words = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
            let s = &r.summary;
            (
                r.status.clone(),
                s.scalars().map(|(_, c)| words(c)),
                s.final_state.iter().map(|c| words(c)).collect::<Vec<_>>(),
                t.data.iter().map(|c| words(c)).collect::<Vec<_>>(),
            )
        };
        let fresh = |pop: &ChainPopulation, proto: &ChainProtocol| {
            bits(&chain::gpu::run_gpu(&GpuContext::new().unwrap(), pop, proto).unwrap())
        };
        let ctx = GpuContext::new().unwrap();
        let run = |pop: &ChainPopulation, proto: &ChainProtocol| {
            chain::gpu::run_gpu(&ctx, pop, proto).unwrap()
        };
        let a = run(&div, &proto);
        assert_eq!(ctx.scratch_made(), 1);
        eprintln!("gpu status of the diverging pair: {:?}", a.status);
        assert!(
            matches!(a.status[1], hillbatch::Status::Diverged { .. }),
            "the coarse linearised chain diverges on the gpu too: {:?}",
            a.status
        );
        let b = run(&ok, &proto);
        assert_eq!(ctx.scratch_made(), 1, "same shape: the kept buffers");
        assert_eq!(
            bits(&b),
            fresh(&ok, &proto),
            "after a run with a diverged chain"
        );
        let c = run(&div, &proto);
        assert_eq!(ctx.scratch_made(), 1);
        assert_eq!(bits(&c), bits(&a), "the same run again");
        assert_eq!(
            bits(&c),
            fresh(&div, &proto),
            "after a run of chains all fine"
        );
        // more chains than the kept set holds: a new, larger set, kept for
        // the smaller runs after it
        let four = population("small", &[1.0, 2.0, 4.0, 8.0]);
        run(&four, &proto);
        assert_eq!(ctx.scratch_made(), 2, "four chains need a larger set");
        let d = run(&ok, &proto);
        assert_eq!(ctx.scratch_made(), 2, "two chains fit in the set of four");
        assert_eq!(bits(&d), bits(&b));
        // fewer channels fit; more need a larger set
        let one = run(&ok, &proto.clone().record(&["v_free"], 1));
        assert_eq!(ctx.scratch_made(), 2, "one channel instead of two");
        let three = proto.clone().record(&["v_free", "f_fixed", "l_m"], 1);
        let e = run(&ok, &three);
        assert_eq!(ctx.scratch_made(), 3, "three channels instead of two");
        assert_eq!(bits(&e), fresh(&ok, &three));
        assert_eq!(
            bits(&one),
            fresh(&ok, &proto.clone().record(&["v_free"], 1))
        );
    });
}

/// Per-CE channels expand to one column per CE; muscles with fewer CEs get NaN.
#[test]
fn per_ce_channels() {
    let pop = population("small", &[1.0, 4.0]);
    let proto = ChainProtocol::new(1e-4, 1e-6).record(&["l_ce", "f_ce", "l_m"], 10);
    let r = chain::run_fixed::<f64>(&pop, &proto).unwrap();
    let tr = r.trajectories.as_ref().unwrap();
    assert_eq!(tr.channels.len(), 4 + 4 + 1, "{:?}", tr.channels);
    assert!(ch(&r, "l_ce_2", 0).iter().all(|x| x.is_nan()));
    // the CE lengths add up to the muscle length, each starts at l_M_opt/I_M
    let lm = ch(&r, "l_m", 1);
    for k in 0..lm.len() {
        let s: f64 = (1..=4).map(|j| ch(&r, &format!("l_ce_{j}"), 1)[k]).sum();
        assert!(
            (s - lm[k]).abs() < 1e-12,
            "record {k}: Σ l_ce = {s}, l_m = {}",
            lm[k]
        );
    }
    assert!((ch(&r, "l_ce_3", 1)[0] - 0.015 / 4.0).abs() < 1e-15);
    // the free-end CE force falls first (it alone is unbalanced at t = 0)
    let (f1, f4) = (ch(&r, "f_ce_1", 1), ch(&r, "f_ce_4", 1));
    assert!(f4[1] < f1[1], "f_ce_4 {} vs f_ce_1 {}", f4[1], f1[1]);
}

fn consts(row: [f64; N_PARAMS]) -> ChainConsts<f64> {
    ChainConsts::from_row(&row)
}

proptest! {
    /// Invariants of the CE force law: F(l_opt, 0) = q F_max; F increases
    /// with v on both branches and is continuous at v = 0; the concentric
    /// branch stays above −A_rel F_max, the eccentric below F_ecc q F_max;
    /// the analytic dF/dv matches a central difference.
    #[test]
    fn ce_force_law(v in -5.0f64..5.0, dl in -0.3f64..0.3, q in 0.05f64..1.0) {
        let mut row = chain::defaults();
        row[chain::P_Q] = q;
        let c = consts(row);
        let l = 0.015;
        let f0 = chain_ce_force(&c, 0.0, 0.0);
        prop_assert!((f0[0] - q * 30.0).abs() < 1e-12);
        let vv = v * 0.015;
        let d = dl * l;
        let r = chain_ce_force(&c, d, vv);
        let h = 1e-7;
        let (lo, hi) = (chain_ce_force(&c, d, vv - h), chain_ce_force(&c, d, vv + h));
        prop_assert!(hi[0] > lo[0]);
        if vv.abs() > 2.0 * h {
            let fd = (hi[0] - lo[0]) / (2.0 * h);
            prop_assert!((fd - r[2]).abs() <= 1e-5 * r[2].abs(), "dF/dv {} vs {}", r[2], fd);
        }
        prop_assert!(r[0] > -0.1 * 30.0 - 1e-9 && r[0] < 1.5 * q * 30.0);
        let (a, b) = (chain_ce_force(&c, d, -1e-12), chain_ce_force(&c, d, 1e-12));
        prop_assert!((a[0] - b[0]).abs() < 1e-6);
    }
}

/// (4) Bad input for every field: NaN, out of range, zero where not
/// allowed, non-integers; each error names the muscle and the field.
#[test]
fn bad_input_every_field() {
    for (k, p) in PARAMS.iter().enumerate() {
        let mut bad = vec![f64::NAN, f64::INFINITY, p.min - 1.0, p.max * 2.0 + 1.0];
        if p.nonzero {
            bad.push(0.0);
        }
        if k == chain::P_I_M || k == chain::P_FV_LINEAR {
            bad.push(0.5);
        }
        if k == chain::P_F_ECC {
            bad.push(1.0);
        }
        for v in bad {
            let mut pop = ChainPopulation::new(3);
            pop.set_muscle(2, p.name, v).unwrap();
            match pop.validate() {
                Err(Error::InvalidField {
                    muscle,
                    field,
                    reason,
                }) => {
                    assert_eq!(muscle, 2, "{}", p.name);
                    assert_eq!(field, p.name, "{reason}");
                }
                other => panic!(
                    "{} = {v}: expected an invalid-field error, got {other:?}",
                    p.name
                ),
            }
            // and the run refuses before any work
            let e = chain::run_reference(&pop, &ChainProtocol::new(1e-5, 1e-6)).unwrap_err();
            assert!(
                e.to_string().contains(p.name) && e.to_string().contains("muscle 2"),
                "{e}"
            );
        }
    }
    assert!(matches!(
        ChainPopulation::new(0).validate(),
        Err(Error::EmptyPopulation)
    ));
    let ok = ChainPopulation::new(1);
    let mut bad_protos = vec![];
    for v in [f64::NAN, 0.0, -1.0] {
        let mut p = ChainProtocol::new(1e-3, 1e-6);
        p.duration = v;
        bad_protos.push((p, "protocol.duration"));
        let mut p = ChainProtocol::new(1e-3, 1e-6);
        p.dt = v;
        bad_protos.push((p, "protocol.dt"));
        let mut p = ChainProtocol::new(1e-3, 1e-6);
        p.rtol = v;
        bad_protos.push((p, "protocol.rtol"));
        let mut p = ChainProtocol::new(1e-3, 1e-6);
        p.atol = v;
        bad_protos.push((p, "protocol.atol"));
    }
    let mut p = ChainProtocol::new(1e-3, 1e-6);
    p.substeps = 0;
    bad_protos.push((p, "protocol.substeps"));
    bad_protos.push((
        ChainProtocol::new(1e-3, 1e-6).record(&["v_free"], 0),
        "protocol.record.every",
    ));
    bad_protos.push((
        ChainProtocol::new(1e-3, 1e-6).record(&["force"], 1),
        "force",
    ));
    bad_protos.push((
        ChainProtocol::new(1e-3, 1e-6).record(&["l_ce_33"], 1),
        "l_ce_33",
    ));
    bad_protos.push((ChainProtocol::new(1e-6, 1e-3), "protocol.dt"));
    for (p, field) in bad_protos {
        let e = chain::run_reference(&ok, &p).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    // spec files: unknown keys, wrong lengths, unknown presets
    for (text, needle) in [
        ("model = \"gunther2012-chain\"\n[protocol]\nduration = 1e-3\ndt = 1e-6\nfoo = 1\n", "protocol.foo"),
        ("model = \"gunther2012-chain\"\nmuscles = 2\n[params]\nI_M = [1, 2, 3]\n[protocol]\nduration = 1e-3\ndt = 1e-6\n", "params.I_M"),
        ("model = \"gunther2012-chain\"\npreset = \"huge\"\n[protocol]\nduration = 1e-3\ndt = 1e-6\n", "huge"),
        ("model = \"gunther2012-chain\"\n[params]\nM = -1.0\n[protocol]\nduration = 1e-3\ndt = 1e-6\n", "field `M`"),
        ("model = \"gunther2012-chain\"\n[params]\nXYZ = 1.0\n[protocol]\nduration = 1e-3\ndt = 1e-6\n", "XYZ"),
        ("model = \"gunther2012-chain\"\n", "protocol"),
    ] {
        let e = chain::spec::from_str(text).unwrap_err().to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}

/// A diverging chain is flagged with its step, the others keep going.
#[test]
fn divergence_is_flagged_per_muscle() {
    // one fixed step per 1 ms output step is far too coarse for the
    // linearised law, whose force is unbounded: the CE shortens past zero
    let mut pop = population("small", &[1.0, 1.0]);
    pop.set_muscle(1, "fv_linear", 1.0).unwrap();
    pop.set_muscle(1, "dW_asc", 1000.0).unwrap();
    pop.set_muscle(1, "B_rel", 1000.0).unwrap();
    let mut proto = ChainProtocol::new(2.0, 1e-3).record(&["v_free"], 1);
    proto.substeps = 1;
    for r in [
        chain::run_fixed::<f64>(&pop, &proto).unwrap(),
        chain::run_reference(&pop, &proto).unwrap(),
    ] {
        assert_eq!(r.status[0], hillbatch::Status::Ok, "{}", r.backend);
        assert!(
            matches!(r.status[1], hillbatch::Status::Diverged { .. }),
            "{}: {:?}",
            r.backend,
            r.status[1]
        );
        assert!(r.summary.final_force[1].is_finite() && r.summary.final_state[1][1].is_finite());
    }
}

fn xdg() -> std::path::PathBuf {
    let d = std::env::temp_dir().join("hillbatch-chain-test-xdg");
    std::fs::create_dir_all(&d).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    d
}

fn bin(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("XDG_RUNTIME_DIR", xdg())
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `hillbatch plot` writes a PNG for the chain example and for an ordinary
/// model's spec; `hillbatch run` runs a chain spec and writes `.npz`/`.csv`;
/// `hillbatch models` lists the chain.
#[test]
fn cli_plot_run_models() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("fig2a.png");
    let (ok, out, err) = bin(&[
        "plot",
        "examples/gunther_small.toml",
        "--channel",
        "v_free,f_fixed",
        "--backend",
        "cpu-f64",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "plot failed:\n{out}\n{err}");
    // two channels: one PNG each, FIG-<channel>.png
    for c in ["v_free", "f_fixed"] {
        let bytes = std::fs::read(dir.path().join(format!("fig2a-{c}.png"))).unwrap();
        assert!(
            bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{} bytes",
            bytes.len()
        );
    }
    let png2 = dir.path().join("twitch.png");
    let (ok, out, err) = bin(&[
        "plot",
        "examples/twitch.toml",
        "--channel",
        "force",
        "--backend",
        "cpu-f64",
        "--out",
        png2.to_str().unwrap(),
    ]);
    assert!(ok, "plot of an ordinary spec failed:\n{out}\n{err}");
    assert!(std::fs::read(&png2).unwrap().starts_with(b"\x89PNG"));
    let (ok, _, err) = bin(&[
        "plot",
        "examples/gunther_small.toml",
        "--channel",
        "nope",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("nope"), "{err}");
    let npz = dir.path().join("small.npz");
    let (ok, out, err) = bin(&[
        "run",
        "examples/gunther_small.toml",
        "--backend",
        "cpu-f32",
        "--out",
        npz.to_str().unwrap(),
    ]);
    assert!(ok, "run failed:\n{out}\n{err}");
    assert!(out.contains("gunther2012-chain") && npz.exists(), "{out}");
    let csv = dir.path().join("small.csv");
    let (ok, _, err) = bin(&[
        "run",
        "examples/gunther_big.toml",
        "--backend",
        "cpu-f32",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 7, "{text}");
    assert!(dir.path().join("small_traj.csv").exists());
    let (ok, out, _) = bin(&["models"]);
    assert!(ok && out.contains("gunther2012-chain"), "{out}");
    let (ok, out, _) = bin(&["models", "gunther2012-chain"]);
    assert!(
        ok && out.contains("l_M_opt") && out.contains("big"),
        "{out}"
    );
    let _ = CHANNELS;
}
