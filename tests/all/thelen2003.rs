//! Thelen 2003: reference, parity and bad-input tests.
//!
//! Reference values are worked out by hand from docs/models/thelen2003.md and
//! OpenSim's `Thelen2003Muscle.cpp` (calcfal, calcfpe, calcfse, calcdlceN,
//! MuscleFirstOrderActivationDynamicModel::calcDerivative), never taken from
//! the library's output.

use crate::common::*;
use approx::assert_relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::model::{Curves, Inputs, Model, MAX_CURVE_SLOTS};
use hillbatch::models::thelen2003::*;
use hillbatch::{
    workload, Error, Integrator, ModelId, Path, PathSet, Population, Protocol, Record, Results,
    Status, Values,
};
use proptest::prelude::*;
use std::f64::consts::E;

const M: ModelId = ModelId::Thelen2003;

fn defaults() -> Vec<f64> {
    M.info().defaults()
}

fn no_curves<T: hillbatch::real::Real>() -> Curves<'static, T> {
    Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: hillbatch::model::CURVE_ZERO,
            off: 0,
            len: 0,
            value: T::zero(),
        }; MAX_CURVE_SLOTS],
        tables: &[],
    }
}

fn check(what: &str, got: f64, want: f64, rel: f64, abs: f64) {
    assert!(
        approx::relative_eq!(got, want, max_relative = rel, epsilon = abs),
        "{what}: got {got}, want {want} (max_relative {rel}, epsilon {abs})"
    );
}

// ------------------------------------------------------------------ curves
// Tolerances of the curve checks below are deliberate statements, not 3x a
// measurement: each compares the model's f64 function with key values of
// Thelen (2003) / OpenSim or an independent copy of the formula; measured on
// AMD EPYC at 907e87c they agree to a few ulps (not instrumented here; the
// matching degroote2016 and mujoco checks use at most 1e-2 of theirs). 1e-12
// to 1e-15 relative says "the same formula to f64 round-off", with room for
// another libm's exp/pow (an ulp or more a call); values beside a break
// point or from a finite difference (1e-9, 1e-6, 1e-3 for the published
// 0.609) are held to that step's or digit's own resolution.

#[test]
fn active_force_length_reference_values() {
    // exp(-(l - 1)^2/0.45)
    assert_relative_eq!(thelen_fl(1.0, 0.45), 1.0, max_relative = 1e-15);
    let w = 0.45f64.sqrt();
    assert_relative_eq!(thelen_fl(1.0 + w, 0.45), 1.0 / E, max_relative = 1e-12);
    assert_relative_eq!(thelen_fl(1.0 - w, 0.45), 1.0 / E, max_relative = 1e-12);
    // l = 0.5: exp(-0.25/0.45) = exp(-5/9)
    assert_relative_eq!(
        thelen_fl(0.5, 0.45),
        (-5.0f64 / 9.0).exp(),
        max_relative = 1e-12
    );
}

#[test]
fn passive_force_length_reference_values() {
    // (exp(5 (l - 1)/0.6) - 1)/(exp(5) - 1) above 1, else 0
    assert_eq!(thelen_fpe(0.8, 0.6, 5.0), 0.0);
    assert_eq!(thelen_fpe(1.0, 0.6, 5.0), 0.0);
    assert_relative_eq!(thelen_fpe(1.6, 0.6, 5.0), 1.0, max_relative = 1e-12);
    let want = (2.5f64.exp() - 1.0) / (5.0f64.exp() - 1.0);
    assert_relative_eq!(thelen_fpe(1.3, 0.6, 5.0), want, max_relative = 1e-12);
    // just above 1: the slope k/(e0 (e^k - 1))
    let d = 1e-7;
    let slope = 5.0 / (0.6 * (5.0f64.exp() - 1.0));
    assert_relative_eq!(
        thelen_fpe(1.0 + d, 0.6, 5.0) / d,
        slope,
        max_relative = 1e-6
    );
}

#[test]
fn tendon_force_length_reference_values() {
    let e0 = 0.04;
    // eps_toe = 99 e0 e^3/(166 e^3 - 67) (Thelen: 0.609 e0)
    let e3 = 3.0f64.exp();
    let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
    assert_relative_eq!(e_toe / e0, 0.609, max_relative = 1e-3);
    let k_lin = 0.67 / (e0 - e_toe);
    assert_eq!(thelen_ft(-0.01, e0), 0.0);
    assert_eq!(thelen_ft(0.0, e0), 0.0);
    // F_toe at the end of the toe region, from both sides
    assert_relative_eq!(thelen_ft(e_toe, e0), 0.33, max_relative = 1e-12);
    assert_relative_eq!(
        thelen_ft(e_toe * (1.0 + 1e-12), e0),
        0.33,
        max_relative = 1e-9
    );
    // f_T(e0_T) = 1: the strain at F_max
    assert_relative_eq!(thelen_ft(e0, e0), 1.0, max_relative = 1e-12);
    // the toe: 0.33/(e^3 - 1) (exp(3 x/eps_toe) - 1)
    let x = 0.5 * e_toe;
    let want = 0.33 / (e3 - 1.0) * ((1.5f64).exp() - 1.0);
    assert_relative_eq!(thelen_ft(x, e0), want, max_relative = 1e-12);
    // linear beyond
    assert_relative_eq!(
        thelen_ft(0.06, e0),
        k_lin * (0.06 - e_toe) + 0.33,
        max_relative = 1e-12
    );
    // slopes match at eps_toe (Thelen's toe is C1): 0.33 * 3/(eps_toe (1 - e^-3))
    let toe_slope = 0.33 * 3.0 / (e_toe * (1.0 - (-3.0f64).exp()));
    assert_relative_eq!(toe_slope, k_lin, max_relative = 1e-12);
}

#[test]
fn inverse_force_velocity_reference_values() {
    // defaults: A_f 0.25, F_len 1.4, threshold 0.95; a = 1 (k = 1), a f_L = 1
    let (af, flen, thr) = (0.25, 1.4, 0.95);
    let v = |a: f64, afl: f64, fm: f64| thelen_fv_inverse(a, afl, fm, af, flen, thr);
    // isometric
    assert_relative_eq!(v(1.0, 1.0, 1.0), 0.0, epsilon = 1e-15);
    assert_relative_eq!(v(0.3, 0.7, 0.7), 0.0, epsilon = 1e-15);
    // concentric: (F - 1)/(1 + F/A_f); F = 0.5: -0.5/3
    assert_relative_eq!(v(1.0, 1.0, 0.5), -1.0 / 6.0, max_relative = 1e-12);
    // zero force: -(0.25 + 0.75 a), the activation-dependent maximum speed
    assert_relative_eq!(v(1.0, 1.0, 0.0), -1.0, max_relative = 1e-12);
    assert_relative_eq!(v(0.2, 0.5, 0.0), -(0.25 + 0.75 * 0.2), max_relative = 1e-12);
    // eccentric at the threshold F0 = 0.95 * 1.4 = 1.33:
    // b = (2 + 2/A_f)(1.4 - 1.33)/(1.4 - 1) = 10 * 0.07/0.4 = 1.75; v = 0.33/1.75
    let v0 = 0.33 / 1.75;
    assert_relative_eq!(v(1.0, 1.0, 1.33), v0, max_relative = 1e-9);
    // eccentric inside: F = 1.2: b = 10 * 0.2/0.4 = 5; v = 0.2/5
    assert_relative_eq!(v(1.0, 1.0, 1.2), 0.04, max_relative = 1e-12);
    // extrapolated beyond: slope 1/b + (F0 - 1)/b^2 * 25 at F0
    let slope = 1.0 / 1.75 + 0.33 / (1.75 * 1.75) * 25.0;
    assert_relative_eq!(v(1.0, 1.0, 1.4), v0 + slope * 0.07, max_relative = 1e-9);
    assert_relative_eq!(v(1.0, 1.0, 2.0), v0 + slope * 0.67, max_relative = 1e-9);
    // extrapolated below zero force: slope 1/b + 1/b^2/A_f at F = 0 (b = 1): 5
    assert_relative_eq!(v(1.0, 1.0, -0.1), -1.5, max_relative = 1e-12);
    // scaling: v(a, afl, F) = k(a) g(F/afl)
    let k = 0.25 + 0.75 * 0.4;
    assert_relative_eq!(
        v(0.4, 0.3, 0.3 * 0.5),
        k * (-1.0 / 6.0),
        max_relative = 1e-12
    );
}

#[test]
fn fv_threshold_guard() {
    // clamped to [1/F_len, 0.99]
    assert_relative_eq!(thelen_fv_threshold(1.4, 0.95), 0.95, max_relative = 1e-15);
    assert_relative_eq!(
        thelen_fv_threshold(1.4, 1.14),
        FV_LINEAR_MAX,
        max_relative = 1e-15
    );
    assert_relative_eq!(
        thelen_fv_threshold(1.12, 0.76),
        1.0 / 1.12,
        max_relative = 1e-15
    );
    // fv_linear >= 1 stays finite and increasing
    let mut prev = f64::NEG_INFINITY;
    for k in 0..200 {
        let fm = -0.5 + k as f64 * 0.015;
        let v = thelen_fv_inverse(1.0, 1.0, fm, 0.25, 1.4, 1.14);
        assert!(v.is_finite() && v > prev, "fm {fm}: v {v} after {prev}");
        prev = v;
    }
}

#[test]
fn forward_force_velocity_reference_values() {
    let (af, flen, thr) = (0.25, 1.4, 0.95);
    let f = |v: f64| thelen_fv(1.0, v, af, flen, thr);
    assert_relative_eq!(f(0.0), 1.0, max_relative = 1e-12);
    assert_relative_eq!(f(-1.0), 0.0, epsilon = 1e-12);
    // Hill's hyperbola with k = A_f: (1 + v)/(1 - v/A_f); v = -0.5: 0.5/3
    assert_relative_eq!(f(-0.5), 1.0 / 6.0, max_relative = 1e-12);
    assert_relative_eq!(f(0.04), 1.2, max_relative = 1e-12);
    assert_relative_eq!(f(-1.5), -0.1, max_relative = 1e-9);
    // curve() names
    let p = defaults();
    let cv = no_curves::<f64>();
    for c in M.info().curves {
        assert!(
            M.curve(c.name, 0.9, &p, &cv).unwrap().is_finite(),
            "{}",
            c.name
        );
    }
    assert_relative_eq!(
        M.curve("force-velocity-inverse", 0.5, &p, &cv).unwrap(),
        -1.0 / 6.0,
        max_relative = 1e-12
    );
    assert!(M.curve("no-such-curve", 1.0, &p, &cv).is_err());
}

#[test]
fn activation_rate_reference_values() {
    // u > a: (u - a)/(tau_act (0.5 + 1.5 a))
    let r = thelen_activation_rate(1.0, 0.2, 0.015, 0.05);
    assert_relative_eq!(r, 0.8 / (0.015 * 0.8), max_relative = 1e-12);
    // u < a: (u - a)(0.5 + 1.5 a)/tau_deact
    let r = thelen_activation_rate(0.01, 0.6, 0.015, 0.05);
    assert_relative_eq!(r, -0.59 * 1.4 / 0.05, max_relative = 1e-12);
    assert_eq!(thelen_activation_rate(0.3, 0.3, 0.015, 0.05), 0.0);
}

#[test]
fn pennation_reference_values() {
    let (l_opt, alpha) = (0.1f64, 0.3f64);
    let h = l_opt * alpha.sin();
    // constant thickness: cos at l_opt is cos(alpha_opt)
    let (cmin, smax) = (COS_PENNATION_MIN, (1.0f64 - 0.01).sqrt());
    assert_relative_eq!(
        thelen_cos_pennation(l_opt, h, cmin),
        alpha.cos(),
        max_relative = 1e-12
    );
    // minimum fiber length: h/sin(acos 0.1), with cos there 0.1
    let l_min = thelen_min_fiber_length(l_opt, h, smax);
    assert_relative_eq!(l_min, h / (1.0f64 - 0.01).sqrt(), max_relative = 1e-12);
    assert_relative_eq!(
        thelen_cos_pennation(l_min, h, cmin),
        0.1,
        max_relative = 1e-9
    );
    assert_relative_eq!(
        thelen_cos_pennation(0.5 * l_min, h, cmin),
        0.1,
        max_relative = 1e-12
    );
    // unpennated: 1 % of l_opt
    assert_relative_eq!(
        thelen_min_fiber_length(l_opt, 0.0, smax),
        0.001,
        max_relative = 1e-12
    );
}

// ------------------------------------------------------------------ properties

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn fl_peaks_at_one(d in -1.5f64..1.5, k in 0.1f64..2.0) {
        let f = thelen_fl(1.0 + d, k);
        prop_assert!(f > 0.0 && f <= thelen_fl(1.0, k) && thelen_fl(1.0, k) == 1.0);
    }

    #[test]
    fn fv_inverse_monotone_and_continuous(
        a in 0.01f64..1.0, fal in 0.05f64..1.0, af in 0.1f64..0.5,
        flen in 1.1f64..1.8, thr in 0.5f64..1.2, f1 in -0.5f64..2.5, f2 in -0.5f64..2.5,
    ) {
        let afl = a * fal;
        let v = |f: f64| thelen_fv_inverse(a, afl, f * afl, af, flen, thr);
        let (lo, hi) = if f1 < f2 { (f1, f2) } else { (f2, f1) };
        prop_assume!(hi - lo > 1e-9);
        prop_assert!(v(lo) < v(hi), "not increasing: v({lo}) = {} >= v({hi}) = {}", v(lo), v(hi));
        // continuity at the breakpoints: 0, a f_L, the eccentric threshold
        let t = thelen_fv_threshold(flen, thr) * flen;
        for x in [0.0, 1.0, t] {
            let e = 1e-9;
            let (l, r) = (v(x - e), v(x + e));
            prop_assert!((l - r).abs() < 1e-5 * (1.0 + l.abs()), "jump at {x}: {l} vs {r}");
        }
        prop_assert!(v(1.0).abs() < 1e-12);
    }

    #[test]
    fn fv_forward_inverts_fv_inverse(a in 0.01f64..1.0, af in 0.1f64..0.5,
        flen in 1.1f64..1.8, thr in 0.5f64..1.2, f in -0.3f64..2.0) {
        let v = thelen_fv_inverse(a, 1.0, f, af, flen, thr);
        let back = thelen_fv(a, v, af, flen, thr);
        prop_assert!((back - f).abs() < 1e-9 * (1.0 + f.abs()), "f {f} -> v {v} -> {back}");
    }

    #[test]
    fn ft_monotone_and_continuous(e0 in 0.01f64..0.1, x1 in -0.05f64..0.2, x2 in -0.05f64..0.2) {
        let (lo, hi) = if x1 < x2 { (x1, x2) } else { (x2, x1) };
        prop_assert!(thelen_ft(lo, e0) <= thelen_ft(hi, e0));
        let e_toe = 99.0 * e0 * 3f64.exp() / (166.0 * 3f64.exp() - 67.0);
        let (l, r) = (thelen_ft(e_toe - 1e-12, e0), thelen_ft(e_toe + 1e-12, e0));
        prop_assert!((l - r).abs() < 1e-8);
    }

    #[test]
    fn model_never_returns_nan(a in -0.5f64..1.5, lm in -0.1f64..0.6, len in 0.0f64..0.6,
        vel in -2.0f64..2.0, u in -0.5f64..1.5) {
        let p = defaults();
        let inp = Inputs { t: 0.0, length: len, velocity: vel, drive: u };
        let x = [a, lm, 0.0, 0.0];
        let cv = no_curves::<f64>();
        let d = Thelen2003::deriv(&p, &cv, &inp, &x);
        let o = Thelen2003::outputs(&p, &cv, &inp, &x);
        prop_assert!(d.iter().all(|v| v.is_finite()), "deriv {d:?}");
        prop_assert!(o.force.is_finite() && o.channels.iter().all(|v| v.is_finite()), "{o:?}");
        // f32 too
        let p32: Vec<f32> = p.iter().map(|v| *v as f32).collect();
        let inp32 = Inputs { t: 0.0f32, length: len as f32, velocity: vel as f32, drive: u as f32 };
        let x32 = [a as f32, lm as f32, 0.0, 0.0];
        let cv32 = no_curves::<f32>();
        let d = Thelen2003::deriv(&p32, &cv32, &inp32, &x32);
        let o = Thelen2003::outputs(&p32, &cv32, &inp32, &x32);
        prop_assert!(d.iter().all(|v| v.is_finite()), "f32 deriv {d:?}");
        prop_assert!(o.channels.iter().all(|v| v.is_finite()), "f32 {o:?}");
    }
}

// ------------------------------------------------------------------ runs

fn run_one(
    b: &mut dyn Backend,
    pop: &Population,
    length: f64,
    u: f64,
    duration: f64,
    channels: &[&str],
) -> Results {
    let proto = Protocol {
        duration,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Constant { value: length }),
        drive: PathSet::Shared(Path::Constant { value: u }),
        record: Record {
            channels: channels.iter().map(|s| s.to_string()).collect(),
            every: 10,
        },
        load: None,
    };
    b.run(pop, &proto).unwrap()
}

/// The MT length at which a fully active fiber at l_opt balances the tendon:
/// f_T(eps) = cos(alpha_opt) (linear region), L = l_slack (1 + eps) + l_opt cos(alpha_opt).
fn optimal_length(p: &[f64]) -> f64 {
    let (l_opt, l_slack, alpha, e0) = (p[L_OPT], p[L_SLACK], p[ALPHA_OPT], p[E0_T]);
    let e3 = 3.0f64.exp();
    let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
    let k_lin = 0.67 / (e0 - e_toe);
    let eps = e_toe + (alpha.cos() - 0.33) / k_lin;
    l_slack * (1.0 + eps) + l_opt * alpha.cos()
}

#[test]
fn static_equilibrium_init_at_optimal_length() {
    let p = defaults();
    let len = optimal_length(&p);
    let inp = Inputs {
        t: 0.0,
        length: len,
        velocity: 0.0,
        drive: 1.0,
    };
    let cv = no_curves::<f64>();
    let x = Thelen2003::init(&p, &cv, &inp, None);
    let o = Thelen2003::outputs(&p, &cv, &inp, &x);
    assert_relative_eq!(o.state[0], 1.0, max_relative = 1e-15);
    // why not 3x measured: 1e-9 is the stated tolerance of the static
    // equilibrium's solve (the init's root finder), not a measured error; the
    // residual of the solve is what this checks
    assert_relative_eq!(o.state[1], p[L_OPT], max_relative = 1e-9);
    assert_relative_eq!(o.force, p[F_MAX] * p[ALPHA_OPT].cos(), max_relative = 1e-9);
    // in equilibrium the fiber does not move
    assert!(o.channels[3].abs() < 1e-9, "v_fiber {}", o.channels[3]);
    // steady activation of a sub-minimum excitation is a_min
    let inp0 = Inputs { drive: 0.0, ..inp };
    let x0 = Thelen2003::init(&p, &cv, &inp0, None);
    let o0 = Thelen2003::outputs(&p, &cv, &inp0, &x0);
    assert_eq!(o0.state[0], p[A_MIN]);
    // the passive fiber at a_min balances: cos(a)(a_min f_L + f_PE) = f_T
    let l_m = o0.state[1];
    let h = p[L_OPT] * p[ALPHA_OPT].sin();
    let c = thelen_cos_pennation(l_m, h, p[ALPHA_MAX].cos());
    let ln = l_m / p[L_OPT];
    let d = thelen_tendon_stretch(len, p[L_SLACK], l_m, c);
    let ft = thelen_ft(d / p[L_SLACK], p[E0_T]);
    let fm = p[A_MIN] * thelen_fl(ln, p[K_ACTIVE]) + thelen_fpe(ln, p[E0_M], p[K_PASSIVE]);
    // measured 1.7e-15 (AMD EPYC, 907e87c); 1e-12 relative, 1e-15: a few
    // ulps being all there is, not 3x (another libm's exp could decide)
    check("passive balance", c * fm, ft, 1e-12, 1e-15);
    // a given state round-trips through the public state
    let g = [0.3, 0.095, 0.0, 0.0];
    let xg = Thelen2003::init(&p, &cv, &inp, Some(&g));
    let og = Thelen2003::outputs(&p, &cv, &inp, &xg);
    assert_relative_eq!(og.state[0], 0.3, max_relative = 1e-15);
    assert_relative_eq!(og.state[1], 0.095, max_relative = 1e-12);
}

/// Isometric tetanus at the optimal MT length: the force is F_max cos(alpha_opt)
/// and the fiber stays at l_opt; from a shorter given fiber it converges there.
#[test]
fn isometric_tetanus_balances_fmax_cos_alpha() {
    let p = defaults();
    let len = optimal_length(&p);
    let want = p[F_MAX] * p[ALPHA_OPT].cos();
    let pop = Population::builder(M, 1).build().unwrap();
    let pop_given = Population::builder(M, 1)
        .initial_state(vec![Values::Scalar(0.01), Values::Scalar(0.9 * p[L_OPT])])
        .build()
        .unwrap();
    // Tolerances measured on AMD EPYC at 907e87c (worst share of the former
    // bounds: (1e-7, 1e-9) / (2e-4, 1e-4) from l_opt, (1e-4, 1e-3) and
    // (1e-4, 1e-7) from 0.9 l_opt, (1e-4, 1e-4) for a). cpu-f32 and gpu:
    // 6.9e-4 from l_opt (1.4e-4 N), 1.4e-3 from 0.9 l_opt; held at 5x
    // (another CPU's lanes or GPU may round differently). cpu-f64: 0 from
    // l_opt (the equilibrium is exact), 7e-11 (6.9e-12 N) and 2.8e-12 from
    // 0.9 l_opt, a 1 - 1.6e-15: 3x of that is a few ulps or nothing, so
    // cpu-f64 has a floor of 1e-13 (another libm or compiler could decide).
    let f64_tol = |name: &str, f32_tol: (f64, f64)| {
        if name == "cpu-f64" {
            (1e-13, 1e-13 * f32_tol.1 / f32_tol.0)
        } else {
            f32_tol
        }
    };
    each_backend(|name, b| {
        let (rel, abs) = f64_tol(name, (6.9e-7, 3.4e-7));
        let r = run_one(b, &pop, len, 1.0, 0.2, &["force", "l_fiber"]);
        assert_eq!(r.status[0], Status::Ok);
        check(
            &format!("{name} force"),
            r.summary.final_force[0],
            want,
            rel,
            abs,
        );
        check(
            &format!("{name} l_fiber"),
            r.summary.final_state[1][0],
            p[L_OPT],
            rel,
            abs * 1e-4,
        );
        let r = run_one(b, &pop_given, len, 1.0, 1.0, &["force"]);
        assert_eq!(r.status[0], Status::Ok);
        check(
            &format!("{name} force (from 0.9 l_opt)"),
            r.summary.final_force[0],
            want,
            f64_tol(name, (6.9e-7, 6.9e-6)).0,
            f64_tol(name, (6.9e-7, 6.9e-6)).1,
        );
        let (rel, abs) = f64_tol(name, (6.7e-7, 6.7e-10));
        check(
            &format!("{name} l_fiber (from 0.9 l_opt)"),
            r.summary.final_state[1][0],
            p[L_OPT],
            rel,
            abs,
        );
        // f32 stalls where h (1 - a)/tau drops below half an ulp of 1: the
        // f32 paths reach 1 exactly (measured); two f32 ulps below 1 allowed
        let (rel, abs) = f64_tol(name, (1.2e-7, 1.2e-7));
        check(
            &format!("{name} a"),
            r.summary.final_state[0][0],
            1.0,
            rel,
            abs,
        );
    });
}

/// The channels agree with each other: force = cos(alpha)(active + passive)
/// in equilibrium, the strain gives the force, pennation from thickness.
#[test]
fn channels_are_consistent() {
    let (pop, mut proto) = workload::w1(M, 20, 400, 5).unwrap();
    let ch = [
        "force",
        "activation",
        "l_fiber",
        "v_fiber",
        "force_active",
        "force_passive",
        "pennation",
        "tendon_strain",
    ];
    proto.record = Record {
        channels: ch.iter().map(|s| s.to_string()).collect(),
        every: 7,
    };
    let r = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    let t = r.trajectories.as_ref().unwrap();
    // identities between f64 channels: measured on AMD EPYC at 907e87c to
    // 2.8e-17 (sin), 5.7e-14 N (f_T) and 4.6e-13 N (the balance), a few ulps;
    // held at 1e-12 relative (abs 1e-15, 1e-12, 1e-9 N), not 3x: another
    // libm's exp or pow may move them by as much
    let rel = 1e-12;
    for i in 0..r.n {
        let p = pop.muscle_params(i);
        let h = p[L_OPT] * p[ALPHA_OPT].sin();
        for k in 0..t.times.len() {
            let g = |c: usize| t.get(c, k, i);
            let (f, a, lm, fa, fp, alpha, eps) = (g(0), g(1), g(2), g(4), g(5), g(6), g(7));
            assert!((p[A_MIN]..=1.0).contains(&a), "muscle {i}: a = {a}");
            check(
                &format!("muscle {i} sin(alpha)"),
                alpha.sin(),
                h / lm,
                rel,
                1e-15,
            );
            check(
                &format!("muscle {i} f_T(eps)"),
                f,
                p[F_MAX] * thelen_ft(eps, p[E0_T]),
                rel,
                1e-12,
            );
            check(
                &format!("muscle {i} record {k} balance"),
                f,
                alpha.cos() * (fa + fp),
                rel,
                1e-9,
            );
        }
    }
}

/// A fiber pushed to its minimum length (MT shorter than the tendon) holds
/// there with no fiber force and no shortening velocity.
#[test]
fn minimum_fiber_length_guard() {
    let p = defaults();
    let pop = Population::builder(M, 1).build().unwrap();
    let r = run_one(
        &mut CpuBackend::<f64>::new(),
        &pop,
        0.5 * p[L_SLACK],
        1.0,
        0.3,
        &["l_fiber", "v_fiber", "force_active", "force"],
    );
    assert_eq!(r.status[0], Status::Ok);
    let l_min =
        thelen_min_fiber_length(p[L_OPT], p[L_OPT] * p[ALPHA_OPT].sin(), p[ALPHA_MAX].sin());
    let last = r.trajectories.as_ref().unwrap().times.len() - 1;
    let t = r.trajectories.as_ref().unwrap();
    // why not 3x measured: the guard clamps to l_min, so the value is exact up
    // to the rounding of l_min's own formula; 1e-12 relative is that rounding
    check("l_fiber", t.get(0, last, 0), l_min, 1e-12, 1e-15);
    assert_eq!(t.get(1, last, 0), 0.0);
    assert_eq!(t.get(2, last, 0), 0.0);
    assert_eq!(t.get(3, last, 0), 0.0);
}

/// default_substeps: RK4 at 1 ms with the default substeps matches 4x the
/// substeps on cpu-f64 over W1 (the measurement behind the module doc).
#[test]
fn substeps_converge_on_w1() {
    let (pop, proto) = workload::w1(M, 300, 600, 11).unwrap();
    let sub = M.info().default_substeps;
    let mut fine = proto.clone();
    fine.substeps = Some(4 * sub);
    let mut b = CpuBackend::<f64>::new();
    let r = b.run(&pop, &proto).unwrap();
    let rf = b.run(&pop, &fine).unwrap();
    let fmax = pop.param("F_max").unwrap();
    let mut worst = 0.0f64;
    for i in 0..r.n {
        assert_eq!(r.status[i], Status::Ok, "muscle {i}");
        for (what, x, y) in [
            ("peak", r.summary.peak_force[i], rf.summary.peak_force[i]),
            ("final", r.summary.final_force[i], rf.summary.final_force[i]),
        ] {
            let e = (x - y).abs() / fmax[i];
            worst = worst.max(e);
            assert!(
                // why not 3x measured: 1e-4 F_max is the rule default_substeps is chosen
                // by (issue 10, BENCHMARKS.md work-precision tables), a design bound
                e < 1e-4,
                "muscle {i} {what}: {x} vs {y} (substeps {sub} vs {})",
                4 * sub
            );
        }
    }
    eprintln!(
        "thelen2003: substeps {sub} vs {}: worst |diff|/F_max = {worst:e}",
        4 * sub
    );
}

#[test]
fn parity_thelen2003() {
    crate::parity::parity_body(
        M,
        &[
            "force",
            "activation",
            "l_fiber",
            "v_fiber",
            "force_active",
            "force_passive",
            "pennation",
            "tendon_strain",
        ],
    );
}

// ------------------------------------------------------------------ bad input

#[test]
fn bad_parameters_name_muscle_and_field() {
    let n = 6;
    let bad = 4;
    let cases: &[(&str, f64)] = &[
        ("F_max", 0.0),
        ("F_max", -1.0),
        ("l_opt", 0.0),
        ("l_slack", -0.1),
        ("alpha_opt", -0.1),
        ("alpha_opt", 1.5),
        ("v_max", 0.0),
        ("tau_act", 0.0),
        ("tau_deact", -1.0),
        ("e0_T", 0.0),
        ("e0_M", 0.0),
        ("k_active", 0.0),
        ("k_passive", 0.0),
        ("k_passive", 100.0),
        ("A_f", 0.0),
        ("F_len", 1.0),
        ("a_min", 0.0),
        ("a_min", 1.0),
        ("fv_linear", 0.0),
        ("alpha_max", 0.0),
        ("alpha_max", 2.1),
        ("fv_linear", f64::NAN),
        ("e0_T", f64::INFINITY),
    ];
    for &(field, value) in cases {
        let spec = M.info().params[M.info().param_index(field).unwrap()];
        let mut v = vec![spec.default; n];
        v[bad] = value;
        let r = Population::builder(M, n).set_each(field, v).build();
        match r {
            Err(Error::InvalidField {
                muscle, field: f, ..
            }) => {
                assert_eq!(muscle, bad, "{field} = {value}");
                assert_eq!(f, field, "{field} = {value}");
            }
            other => panic!("{field} = {value}: expected InvalidField, got {other:?}"),
        }
    }
    // a non-finite initial state names the state
    let r = Population::builder(M, n)
        .initial_state(vec![
            Values::Scalar(0.5),
            Values::PerMuscle(
                (0..n)
                    .map(|i| if i == bad { f64::NAN } else { 0.1 })
                    .collect(),
            ),
        ])
        .build();
    match r {
        Err(e @ Error::InvalidField { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("muscle 4") && msg.contains("l_fiber"), "{msg}");
        }
        other => panic!("expected InvalidField, got {other:?}"),
    }
}
