//! closed_form tests: runs and curves checked against closed-form solutions
//! and values derived by hand from the equations of docs/models/ and the seeds
//! (never against the library's own output).

use crate::common::*;
use approx::assert_relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::hill::{hill_force, hill_product};
use hillbatch::models::lsdyna_mat15::lsdyna_fpe_exp;
use hillbatch::models::martins1998::{martins_fl, martins_fpe, martins_fse, martins_fv};
use hillbatch::{
    Integrator, ModelId, Path, PathSet, Population, Protocol, Record, Results, Status, Values,
};
use std::f64::consts::{E, PI};

/// One gram-force per centimetre in N/m (docs/design.md: 1 gf = 9.80665e-3 N).
const GF_PER_CM: f64 = 9.80665e-3 / 1.0e-2;
/// One gram-force in N.
const GF: f64 = 9.80665e-3;

/// (relative, absolute-in-units-of-scale) tolerance of a backend (the
/// linear-Hill relaxation against its exponential). Measured on AMD EPYC
/// at 907e87c, as the worst sample's share of the former bounds (1e-6,
/// 1e-9) and (1e-4, 2e-5): cpu-f64 7.2e-5 (1.4e-12 of the force), cpu-f32
/// and gpu 3.0e-3 (1.1e-7). cpu-f64 is held at 3x that, the f32 paths at
/// 5x (another CPU's lanes or GPU may round differently).
fn tol(backend: &str) -> (f64, f64) {
    if backend == "cpu-f64" {
        (2.2e-10, 2.2e-13)
    } else {
        (1.5e-6, 3e-7)
    }
}

/// Asserts `got ≈ want` (approx: within `epsilon` absolute or `max_relative`),
/// naming the case and both values on failure.
fn check(what: &str, got: f64, want: f64, max_relative: f64, epsilon: f64) {
    assert!(
        approx::relative_eq!(got, want, max_relative = max_relative, epsilon = epsilon),
        "{what}: got {got}, want {want} (max_relative {max_relative}, epsilon {epsilon})"
    );
}

/// Recorded channel `name` of muscle `i` at record `r`.
fn traj(res: &Results, name: &str, r: usize, i: usize) -> f64 {
    let t = res
        .trajectories
        .as_ref()
        .expect("trajectories were recorded");
    let c = t
        .channels
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("channel {name} not recorded"));
    t.get(c, r, i)
}

fn record_times(res: &Results) -> Vec<f64> {
    res.trajectories
        .as_ref()
        .expect("trajectories were recorded")
        .times
        .clone()
}

// ---------------------------------------------------------------- linear-hill

/// Seed 002 table 4.2 (g/cm, g s/cm, g): K_se, K_pe, p, A1.
const TABLE_4_2: [(f64, f64, f64, f64); 5] = [
    (136.0, 75.0, 50.0, 200.0),
    (90.9, -30.3, 13.93, 50.0),
    (45.45, 45.4509, 20.909, 174.0),
    (45.45, -90.89, -10.45, 100.0),
    (72.72, 24.24, 22.3, 130.0),
];

#[test]
fn linear_hill_presets_match_table_4_2_and_tau() {
    for (row, &(kse, kpe, p, a1)) in TABLE_4_2.iter().enumerate() {
        let name = format!("comsol-row-{}", row + 1);
        let pop = Population::builder(ModelId::LinearHill, 1)
            .preset(&name)
            .build()
            .unwrap();
        let got = |n: &str| pop.param(n).unwrap()[0];
        for (field, want) in [
            ("K_se", kse * GF_PER_CM),
            ("K_pe", kpe * GF_PER_CM),
            ("p", p * GF_PER_CM),
            ("A_max", a1 * GF),
        ] {
            check(&format!("{name} {field}"), got(field), want, 1e-12, 0.0);
        }
        // τ = p/(K_se + K_pe), unit-free in the table's units
        let tau = got("p") / (got("K_se") + got("K_pe"));
        let tau_table = p / (kse + kpe);
        check(&format!("{name} tau"), tau, tau_table, 1e-12, 0.0);
        // the seed quotes τ ≈ 0.23 s for all of them
        assert!(
            (0.225..0.240).contains(&tau),
            "{name}: tau = {tau} s, expected about 0.23 s"
        );
        if row == 0 {
            // docs/models/linear_hill.md: 0.237 s for the first row (50/211 = 0.23697)
            check("comsol-row-1 tau vs 0.237 s", tau, 0.237, 2e-4, 0.0);
        }
    }
}

#[test]
fn linear_hill_exponential_relaxation_all_presets() {
    let delta_l = 0.002; // m
    let act = 0.5;
    let f_init = [0.0, 1.0, -0.5]; // N
    let duration = 1.0;
    let dt = 1e-3;
    for row in 1..=5 {
        let name = format!("comsol-row-{row}");
        let pop = Population::builder(ModelId::LinearHill, f_init.len())
            .preset(&name)
            .initial_state(vec![Values::PerMuscle(f_init.to_vec())])
            .build()
            .unwrap();
        let g = |n: &str| pop.param(n).unwrap()[0];
        let (kse, kpe, p, l_rest, a_max) = (g("K_se"), g("K_pe"), g("p"), g("L_rest"), g("A_max"));
        let tau = p / (kse + kpe);
        let a_force = a_max * act;
        let f_inf = kse * (kpe * delta_l + a_force) / (kse + kpe);
        let exact = |t: f64, f0: f64| f_inf + (f0 - f_inf) * (-t / tau).exp();
        let mut proto = Protocol::new(
            duration,
            dt,
            Path::Constant {
                value: l_rest + delta_l,
            },
            Path::Constant { value: act },
        );
        proto.substeps = Some(1);
        proto.record = Record {
            channels: vec!["force".into()],
            every: 50,
        };
        let scale = f_inf.abs().max(1.0);
        each_backend(|bname, b| {
            let res = b.run(&pop, &proto).unwrap();
            let times = record_times(&res);
            assert_eq!(times.len(), 21, "{bname}");
            let (rtol, atol) = tol(bname);
            for (r, &t) in times.iter().enumerate() {
                check(
                    &format!("{name} {bname} record time {r}"),
                    t,
                    r as f64 * 0.05,
                    1e-12,
                    1e-12,
                );
                for (i, &f0) in f_init.iter().enumerate() {
                    let got = traj(&res, "force", r, i);
                    let want = exact(t, f0);
                    assert!(
                        approx::relative_eq!(
                            got,
                            want,
                            max_relative = rtol,
                            epsilon = atol * scale
                        ),
                        "{name} {bname}: muscle {i} record {r} (t = {t}): got {got}, want {want}"
                    );
                }
            }
            for (i, &f0) in f_init.iter().enumerate() {
                let want = exact(duration, f0);
                let got = res.summary.final_force[i];
                assert!(
                    approx::relative_eq!(got, want, max_relative = rtol, epsilon = atol * scale),
                    "{name} {bname}: muscle {i} final force: got {got}, want {want}"
                );
                assert_eq!(res.status[i], Status::Ok, "{name} {bname} muscle {i}");
            }
        });
    }
}

/// Analytic solution of `dF/dt = −λ F + c0 + cs sin ωt + cc cos ωt`, F(0) = f0.
fn forced_linear(t: f64, f0: f64, lam: f64, w: f64, c0: f64, cs: f64, cc: f64) -> f64 {
    let d = lam * lam + w * w;
    let alpha = (cs * lam + cc * w) / d;
    let beta = (cc * lam - cs * w) / d;
    let fp = |t: f64| c0 / lam + alpha * (w * t).sin() + beta * (w * t).cos();
    fp(t) + (f0 - fp(0.0)) * (-lam * t).exp()
}

/// Final-force error of linear-hill (row 1) under a sinusoidal length path,
/// against the analytic solution, for one integrator and step.
fn sine_error(integrator: Integrator, dt: f64) -> f64 {
    let f0 = 0.3; // N
    let pop = Population::builder(ModelId::LinearHill, 1)
        .preset("comsol-row-1")
        .initial_state(vec![Values::Scalar(f0)])
        .build()
        .unwrap();
    let g = |n: &str| pop.param(n).unwrap()[0];
    let (kse, kpe, p, l_rest, a_max) = (g("K_se"), g("K_pe"), g("p"), g("L_rest"), g("A_max"));
    let (d0, d1, freq, act, duration) = (0.001, 0.002, 2.0, 0.4, 0.8);
    let w = 2.0 * PI * freq;
    // ΔL = d0 + d1 sin ωt, dL/dt = d1 ω cos ωt; eq. 3.4 becomes
    // dF/dt = −λF + (K_se/p)(K_pe ΔL + A) + K_se dL/dt, λ = (K_se + K_pe)/p
    let lam = (kse + kpe) / p;
    let c0 = kse / p * (kpe * d0 + a_max * act);
    let cs = kse / p * kpe * d1;
    let cc = kse * d1 * w;
    let want = forced_linear(duration, f0, lam, w, c0, cs, cc);
    let mut proto = Protocol::new(
        duration,
        dt,
        Path::Sine {
            offset: l_rest + d0,
            amplitude: d1,
            frequency: freq,
            phase: 0.0,
        },
        Path::Constant { value: act },
    );
    proto.substeps = Some(1);
    proto.integrator = integrator;
    let res = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    assert_eq!(res.status[0], Status::Ok);
    (res.summary.final_force[0] - want).abs()
}

#[test]
fn rk4_is_fourth_order_on_linear_hill_with_sine_length() {
    let e: Vec<f64> = [0.01, 0.005, 0.0025]
        .iter()
        .map(|&dt| sine_error(Integrator::Rk4, dt))
        .collect();
    for k in 0..2 {
        let ratio = e[k] / e[k + 1];
        eprintln!("rk4 error ratio {k}: {} / {} = {ratio}", e[k], e[k + 1]);
        assert!(
            (12.0..20.0).contains(&ratio),
            "rk4: halving dt from step {k}: errors {} -> {}, ratio {ratio}, want ~16",
            e[k],
            e[k + 1]
        );
    }
    // the finest RK4 run is accurate in absolute terms too
    assert!(e[2] < 1e-9, "rk4 error at dt = 2.5 ms: {}", e[2]);
}

#[test]
fn euler_is_first_order_on_linear_hill_with_sine_length() {
    let e: Vec<f64> = [0.002, 0.001, 0.0005]
        .iter()
        .map(|&dt| sine_error(Integrator::Euler, dt))
        .collect();
    for k in 0..2 {
        let ratio = e[k] / e[k + 1];
        eprintln!("euler error ratio {k}: {} / {} = {ratio}", e[k], e[k + 1]);
        assert!(
            (1.7..2.3).contains(&ratio),
            "euler: halving dt from step {k}: errors {} -> {}, ratio {ratio}, want ~2",
            e[k],
            e[k + 1]
        );
    }
}

// ------------------------------------------------------------ Hill hyperbola
// Tolerances of the curve checks here and in the martins1998 and lsdyna-
// mat15 curve tests below are deliberate statements, not 3x a measurement:
// each compares the model's f64 function with its closed form or break
// points; measured on AMD EPYC at 907e87c they agree to a few ulps (at most
// 2.5e-2 of the bound; beside a break point (1e-10 at 1e-12 from it) 0.11).
// 1e-12 to 1e-15 relative says "the same formula to f64 round-off", with
// room for another libm's exp/pow (an ulp or more a call); the record-time
// check (1e-12) and the presets' table values (1e-12; tau vs the thesis's
// 0.237 s to 2e-4, its last digit) are statements too (measured 1e-4 and 0.7
// of them).

#[test]
fn hill_hyperbola_end_points_and_invariant() {
    for &k in &[0.1, 0.25, 0.5, 1.0] {
        check(&format!("k {k}: F(0)"), hill_force(0.0, k), 1.0, 1e-15, 0.0);
        check(
            &format!("k {k}: F(-1)"),
            hill_force(-1.0, k),
            0.0,
            0.0,
            1e-15,
        );
        // just inside the end points the curve is continuous
        check(
            &format!("k {k}: F(0-)"),
            hill_force(-1e-12, k),
            1.0,
            0.0,
            1e-10,
        );
        check(
            &format!("k {k}: F(-1+)"),
            hill_force(-1.0 + 1e-12, k),
            0.0,
            0.0,
            1e-10,
        );
        for &(f0, v0) in &[(1000.0, 1.0), (30.0, 0.15), (1.0, 10.0)] {
            let a = k * f0;
            let b = a * v0 / f0;
            let want = b * (f0 + a);
            for j in 0..=50 {
                // ṽ = −v/v0 from −1 to 0; Hill's shortening speed v = −ṽ v0
                let vt = -1.0 + j as f64 / 50.0;
                let f = f0 * hill_force(vt, k);
                let got = hill_product(-vt * v0, f, a, f0, v0);
                assert!(
                    approx::relative_eq!(got, want, max_relative = 1e-13),
                    "k {k} F0 {f0} v0 {v0} point {j} (v~ = {vt}): (v+b)(F+a) = {got}, b(F0+a) = {want}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- martins1998

#[test]
fn martins_curve_break_points() {
    let atan5 = 5.0f64.atan();
    // f_L (eq. 8, sign restored)
    assert_relative_eq!(martins_fl(0.5), 0.0, epsilon = 1e-15);
    assert_relative_eq!(martins_fl(1.0), 1.0, max_relative = 1e-15);
    assert_relative_eq!(martins_fl(1.5), 0.0, epsilon = 1e-15);
    assert_relative_eq!(martins_fl(0.75), 0.75, max_relative = 1e-15);
    assert_relative_eq!(martins_fl(0.3), 0.0, epsilon = 0.0);
    assert_relative_eq!(martins_fl(1.7), 0.0, epsilon = 0.0);
    // f_V (eq. 9)
    assert_relative_eq!(martins_fv(0.0), 1.0, max_relative = 1e-15);
    assert_relative_eq!(martins_fv(-10.0), 0.0, epsilon = 1e-15);
    assert_relative_eq!(martins_fv(-11.0), 0.0, epsilon = 0.0);
    let plateau = 1.0 + PI / (4.0 * atan5);
    assert_relative_eq!(martins_fv(2.0), plateau, max_relative = 1e-15);
    for &x in &[2.0 + 1e-9, 2.5, 3.0, 10.0, 1e6] {
        check(&format!("f_V({x})"), martins_fv(x), plateau, 1e-15, 0.0);
    }
    assert_relative_eq!(
        martins_fv(1.0),
        1.0 + 0.5f64.atan() / atan5,
        max_relative = 1e-15
    );
    // f_PE (eq. 6) with the default c = 4, A = 1/(4e): f_PE(1.5) = 1
    let pop = Population::builder(ModelId::Martins1998, 1)
        .build()
        .unwrap();
    let c = pop.param("c").unwrap()[0];
    let a = pop.param("A").unwrap()[0];
    assert_relative_eq!(c, 4.0, max_relative = 1e-15);
    assert_relative_eq!(a, 1.0 / (4.0 * E), max_relative = 1e-15);
    assert_relative_eq!(martins_fpe(1.5, c, a), 1.0, max_relative = 1e-14);
    assert_relative_eq!(martins_fpe(1.0, c, a), 0.0, epsilon = 0.0);
    assert_relative_eq!(martins_fpe(0.8, c, a), 0.0, epsilon = 0.0);
    assert_relative_eq!(
        martins_fpe(1.25, c, a),
        2.0 * c * a * 0.25 * (c * 0.0625f64).exp(),
        max_relative = 1e-14
    );
    // f_SE (eq. 7)
    assert_relative_eq!(martins_fse(0.0), 0.0, epsilon = 1e-15);
    assert_relative_eq!(martins_fse(-0.01), 0.0, epsilon = 0.0);
    assert_relative_eq!(martins_fse(0.01), 0.1 * (E - 1.0), max_relative = 1e-14);
}

/// Root of `f_SE(e) = a f_L(λ_f − e)` by bisection, from the equations.
fn martins_balance(lam_f: f64, a: f64) -> f64 {
    let fse = |e: f64| {
        if e >= 0.0 {
            0.1 * ((100.0 * e).exp() - 1.0)
        } else {
            0.0
        }
    };
    let fl = |l: f64| {
        if (0.5..=1.5).contains(&l) {
            1.0 - 4.0 * (l - 1.0).powi(2)
        } else {
            0.0
        }
    };
    let (mut lo, mut hi) = (0.0f64, 0.1f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if fse(mid) - a * fl(lam_f - mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn martins_isometric_tetanus_reaches_the_force_balance() {
    // muscles: (λ_f, u): optimal length and a stretched one at full
    // excitation, and one at half excitation
    let cases = [(1.0, 1.0), (1.2, 1.0), (1.0, 0.5)];
    let n = cases.len();
    let pop = Population::builder(ModelId::Martins1998, n)
        // a = a_min and l_CE = L: relaxed, slack SE
        .initial_state(vec![
            Values::Scalar(0.01),
            Values::PerMuscle(cases.iter().map(|&(lf, _)| lf * 0.1).collect()),
        ])
        .build()
        .unwrap();
    let g = |k: &str| pop.param(k).unwrap()[0];
    let (f0, l0, c, a_pe, tr, tf, amin) = (
        g("F0"),
        g("L0"),
        g("c"),
        g("A"),
        g("tau_rise"),
        g("tau_fall"),
        g("a_min"),
    );
    assert_eq!(l0, 0.1, "the initial l_CE above assumes L0 = 0.1 m");
    let mut proto = Protocol::new(
        0.5,
        1e-3,
        Path::Constant { value: l0 },
        Path::Constant { value: 1.0 },
    );
    proto.length = PathSet::PerMuscle(
        cases
            .iter()
            .map(|&(lf, _)| Path::Constant { value: lf * l0 })
            .collect(),
    );
    proto.drive = PathSet::PerMuscle(
        cases
            .iter()
            .map(|&(_, u)| Path::Constant { value: u })
            .collect(),
    );
    each_backend(|bname, b| {
        let res = b.run(&pop, &proto).unwrap();
        // measured on AMD EPYC at 907e87c (worst share of the former bounds
        // (1e-6, 1e-6) / (1e-4, 1e-4)): the balance cpu-f64 2.2e-8 (2.2e-14),
        // f32 paths 1.5e-2 (1.5e-6); a, l_CE and the force (its bound 10x)
        // cpu-f64 2.7e-8 (2.7e-14), f32 paths 3.0e-4 (3.0e-8). The f32 paths are held at 5x (another CPU's
        // lanes or GPU may round differently); cpu-f64 at 1e-13 (3x would
        // be a few ulps, where another libm or compiler could decide)
        let (tol_bal, tol_rel) = if bname == "cpu-f64" {
            (1e-13, 1e-13)
        } else {
            (7.4e-6, 1.5e-7)
        };
        for (i, &(lam_f, u)) in cases.iter().enumerate() {
            assert_eq!(res.status[i], Status::Ok, "{bname} muscle {i}");
            // steady activation of eq. 10: da/dt = 0
            let a_ss = (u / tr + amin * (1.0 - u) / tf) / (u / tr + (1.0 - u) / tf);
            if u == 1.0 {
                assert_relative_eq!(a_ss, 1.0, max_relative = 1e-15);
            }
            let a = res.summary.final_state[0][i];
            let l_ce = res.summary.final_state[1][i];
            assert!(
                approx::relative_eq!(a, a_ss, max_relative = tol_rel),
                "{bname} muscle {i}: a = {a}, steady {a_ss}"
            );
            // the force balance f_SE((L − l_CE)/L0) = a f_L(l_CE/L0), from the equations
            let l = lam_f * l0;
            let e = (l - l_ce) / l0;
            let fse = 0.1 * ((100.0 * e).exp() - 1.0);
            let lam_ce = l_ce / l0;
            let fl = 1.0 - 4.0 * (lam_ce - 1.0).powi(2);
            assert!(
                (fse - a_ss * fl).abs() < tol_bal,
                "{bname} muscle {i}: f_SE = {fse}, a f_L = {}",
                a_ss * fl
            );
            // l_CE at the balance point solved here by bisection
            let e_ref = martins_balance(lam_f, a_ss);
            let l_ce_ref = l - e_ref * l0;
            assert!(
                approx::relative_eq!(l_ce, l_ce_ref, max_relative = tol_rel),
                "{bname} muscle {i}: l_CE = {l_ce}, balance at {l_ce_ref}"
            );
            // force F = F0 (f_SE + f_PE(λ_f))
            let fse_ref = 0.1 * ((100.0 * e_ref).exp() - 1.0);
            let fpe_ref = if lam_f > 1.0 {
                2.0 * c * a_pe * (lam_f - 1.0) * (c * (lam_f - 1.0).powi(2)).exp()
            } else {
                0.0
            };
            let want = f0 * (fse_ref + fpe_ref);
            let got = res.summary.final_force[i];
            assert!(
                approx::relative_eq!(got, want, max_relative = 10.0 * tol_rel),
                "{bname} muscle {i}: final force {got}, balance force {want}"
            );
        }
    });
}

// --------------------------------------------------------------- lsdyna-mat15

#[test]
fn lsdyna_exponential_passive_curve() {
    for &lmax in &[0.1f64, 0.5, 1.0, 2.5] {
        for &ksh in &[0.5f64, 4.0, 10.0, 30.0] {
            let got = lsdyna_fpe_exp(1.0 + lmax, lmax, ksh);
            assert!(
                approx::relative_eq!(got, 1.0, max_relative = 1e-12),
                "LMAX {lmax} KSH {ksh}: f_PE(1 + LMAX) = {got}"
            );
            for &l in &[1.0, 0.999, 0.5, 0.0] {
                assert_eq!(
                    lsdyna_fpe_exp(l, lmax, ksh),
                    0.0,
                    "LMAX {lmax} KSH {ksh}: f_PE({l})"
                );
            }
            // halfway in strain: (exp(KSH/2) − 1)/(exp(KSH) − 1) = 1/(exp(KSH/2) + 1)
            let half = lsdyna_fpe_exp(1.0 + 0.5 * lmax, lmax, ksh);
            check(
                &format!("LMAX {lmax} KSH {ksh}: f_PE(1 + LMAX/2)"),
                half,
                1.0 / ((0.5 * ksh).exp() + 1.0),
                1e-12,
                0.0,
            );
        }
    }
}

#[test]
fn lsdyna_passive_run_at_one_plus_lmax_gives_fmax() {
    let lmax = vec![0.2, 0.5, 1.0, 1.5];
    let ksh = vec![1.0, 4.0, 8.0, 20.0];
    let fmax = vec![500.0, 1000.0, 2000.0, 30.0];
    let l0 = vec![0.1, 0.05, 0.2, 0.1];
    let n = lmax.len();
    let pop = Population::builder(ModelId::LsdynaMat15, n)
        .set_each("LMAX", lmax.clone())
        .set_each("KSH", ksh)
        .set_each("FMAX", fmax.clone())
        .set_each("L0", l0.clone())
        .build()
        .unwrap();
    let mut proto = Protocol::new(
        0.02,
        1e-3,
        Path::Constant { value: 0.1 },
        Path::Constant { value: 0.0 },
    );
    proto.length = PathSet::PerMuscle(
        (0..n)
            .map(|i| Path::Constant {
                value: l0[i] * (1.0 + lmax[i]),
            })
            .collect(),
    );
    proto.record = Record {
        channels: vec!["force".into(), "force_ce".into()],
        every: 5,
    };
    each_backend(|bname, b| {
        let res = b.run(&pop, &proto).unwrap();
        // measured on AMD EPYC at 907e87c (worst share of the former 1e-10 /
        // 1e-5): cpu-f64 3.6e-5 (9.1e-13 N of 1000 N), cpu-f32 4.9e-2
        // (4.9e-4 N). cpu-f64 at 3x; the f32 paths at 5x (another CPU's
        // lanes or GPU may round differently)
        let rtol = if bname == "cpu-f64" { 1.1e-14 } else { 2.5e-6 };
        for i in 0..n {
            assert_eq!(res.status[i], Status::Ok);
            for r in 0..record_times(&res).len() {
                let got = traj(&res, "force", r, i);
                assert!(
                    approx::relative_eq!(got, fmax[i], max_relative = rtol),
                    "{bname} muscle {i} record {r}: force {got}, FMAX {}",
                    fmax[i]
                );
                let ce = traj(&res, "force_ce", r, i);
                assert_eq!(
                    ce, 0.0,
                    "{bname} muscle {i} record {r}: CE force at zero activation"
                );
            }
            let got = res.summary.final_force[i];
            assert!(
                approx::relative_eq!(got, fmax[i], max_relative = rtol),
                "{bname} muscle {i}: final force {got}, FMAX {}",
                fmax[i]
            );
        }
    });
}

#[test]
fn lsdyna_full_activation_at_the_tl_peak() {
    // default TL peaks at 1.0 at L = 1.05 and default TV is 1 at V = 0
    let fmax = vec![1000.0, 250.0, 4000.0];
    let ksh = vec![4.0, 2.0, 10.0];
    let lmax = vec![0.5, 0.3, 1.0];
    let n = fmax.len();
    let pop = Population::builder(ModelId::LsdynaMat15, n)
        .set_each("FMAX", fmax.clone())
        .set_each("KSH", ksh.clone())
        .set_each("LMAX", lmax.clone())
        .build()
        .unwrap();
    let l0 = pop.param("L0").unwrap()[0];
    let proto = Protocol::new(
        0.01,
        1e-3,
        Path::Constant { value: 1.05 * l0 },
        Path::Constant { value: 1.0 },
    );
    each_backend(|bname, b| {
        let res = b.run(&pop, &proto).unwrap();
        // measured on AMD EPYC at 907e87c (worst share of the former 1e-10 /
        // 1e-5): cpu-f64 1.1e-6 (4.6e-13 N), the f32 paths 3.4e-3 (1.1e-4 N).
        // The f32 paths at 5x (another CPU's lanes or GPU may round
        // differently); cpu-f64 at 1e-14 (3x would be 3e-16, under an ulp)
        let rtol = if bname == "cpu-f64" { 1e-14 } else { 1.7e-7 };
        for i in 0..n {
            // F = FMAX·1·TL(1.05)·TV(0) + FMAX (exp(KSH·0.05/LMAX) − 1)/(exp(KSH) − 1)
            let passive = ((ksh[i] * 0.05 / lmax[i]).exp() - 1.0) / (ksh[i].exp() - 1.0);
            let want = fmax[i] * (1.0 + passive);
            for got in [res.summary.final_force[i], res.summary.peak_force[i]] {
                assert!(
                    approx::relative_eq!(got, want, max_relative = rtol),
                    "{bname} muscle {i}: force {got}, want {want}"
                );
            }
            // impulse of a constant force over 10 ms
            assert!(
                approx::relative_eq!(
                    res.summary.impulse[i],
                    want * 0.01,
                    max_relative = 10.0 * rtol
                ),
                "{bname} muscle {i}: impulse {}, want {}",
                res.summary.impulse[i],
                want * 0.01
            );
        }
    });
}
