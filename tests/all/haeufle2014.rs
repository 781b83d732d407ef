//! Haeufle et al. 2014: reference, parity and bad-input tests.
//!
//! Reference values come from the equations of docs/models/haeufle2014.md and of the
//! authors' MATLAB release (`mtc_model_matlab.m` rev 1.23, parameters of
//! `muscle_param_mus01.m`), re-derived here independently of the crate's
//! code: the release's `K_PEE`, `KSEEnl`, `KSEEl` forms and its plain
//! `(−C1 ∓ √D)/(2 C2)` roots.

use approx::assert_relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::model::Model;
use hillbatch::models::haeufle2014::*;
use hillbatch::{
    workload, Error, Integrator, ModelId, Path, PathSet, Population, Protocol, Record, Status,
    Values,
};
use proptest::prelude::*;

const M: ModelId = ModelId::Haeufle2014;

fn defaults() -> Vec<f64> {
    M.info().defaults()
}

// ------------------------------------------------------------ the release, re-derived

/// Parameters as the release's `muscle_param_mus01` builds them.
struct Release {
    f_max: f64,
    l_opt: f64,
    dw_des: f64,
    dw_asc: f64,
    nu_des: f64,
    nu_asc: f64,
    a_rel0: f64,
    b_rel0: f64,
    s_ecc: f64,
    f_ecc: f64,
    l_pee0: f64,
    nu_pee: f64,
    k_pee: f64,
    r_se: f64,
    d_semax: f64,
    l_see0: f64,
    l_seenll: f64,
    nu_see: f64,
    k_see_nl: f64,
    k_see_l: f64,
    df_see0: f64,
}

fn release() -> Release {
    let (f_max, l_opt) = (1420.0, 0.092);
    let (l_pee0_rel, nu_pee, f_pee) = (0.9, 2.5, 2.0);
    let dw_des = 0.35;
    let (d_se, a_rel0, b_rel0) = (0.3, 0.25, 2.25);
    let (l_see0, du_nll, du_l, df0) = (0.172, 0.0425, 0.017, 568.0);
    let nu_see: f64 = du_nll / du_l;
    Release {
        f_max,
        l_opt,
        dw_des,
        dw_asc: 0.35,
        nu_des: 1.5,
        nu_asc: 3.0,
        a_rel0,
        b_rel0,
        s_ecc: 2.0,
        f_ecc: 1.5,
        l_pee0: l_pee0_rel * l_opt,
        nu_pee,
        k_pee: f_pee * (f_max / (l_opt * (dw_des + 1.0 - l_pee0_rel)).powf(nu_pee)),
        r_se: 0.01,
        d_semax: d_se * (f_max * a_rel0) / (l_opt * b_rel0),
        l_see0,
        l_seenll: (1.0 + du_nll) * l_see0,
        nu_see,
        k_see_nl: df0 / (du_nll * l_see0).powf(nu_see),
        k_see_l: df0 / (du_l * l_see0),
        df_see0: df0,
    }
}

/// Element forces of the release: (F_isom, F_PEE, F_SEE).
fn release_elastic(r: &Release, l_ce: f64, l_mtc: f64) -> (f64, f64, f64) {
    let x = l_ce / r.l_opt - 1.0;
    let f_isom = if l_ce >= r.l_opt {
        (-(x / r.dw_des).abs().powf(r.nu_des)).exp()
    } else {
        (-(x / r.dw_asc).abs().powf(r.nu_asc)).exp()
    };
    let f_pee = if l_ce >= r.l_pee0 {
        r.k_pee * (l_ce - r.l_pee0).powf(r.nu_pee)
    } else {
        0.0
    };
    let l_see = (l_mtc - l_ce).abs();
    let f_see = if l_see > r.l_see0 && l_see < r.l_seenll {
        r.k_see_nl * (l_see - r.l_see0).powf(r.nu_see)
    } else if l_see >= r.l_seenll {
        r.df_see0 + r.k_see_l * (l_see - r.l_seenll)
    } else {
        0.0
    };
    (f_isom, f_pee, f_see)
}

/// The release's whole model: (F_MTC, dl_CE/dt, F_CE, F_SDE, C2 of the branch taken).
fn release_mtc(r: &Release, l_ce: f64, l_mtc: f64, v_mtc: f64, q: f64) -> [f64; 5] {
    let (f_isom, f_pee, f_see) = release_elastic(r, l_ce, l_mtc);
    let mut a_rel = if l_ce < r.l_opt { 1.0 } else { f_isom };
    a_rel *= r.a_rel0 * 0.25 * (1.0 + 3.0 * q);
    let mut b_rel = r.b_rel0 * (3.0 + 4.0 * q) / 7.0;
    let coeffs = |a_rel: f64, b_rel: f64| {
        let d0 = r.l_opt
            * b_rel
            * r.d_semax
            * (r.r_se + (1.0 - r.r_se) * (q * f_isom + f_pee / r.f_max));
        let c2 = r.d_semax * (r.r_se - (a_rel - f_pee / r.f_max) * (1.0 - r.r_se));
        let c1 = -c2 * v_mtc - d0 - f_see + f_pee - r.f_max * a_rel;
        let c0 = d0 * v_mtc + r.l_opt * b_rel * (f_see - f_pee - r.f_max * q * f_isom);
        (c2, c1, c0)
    };
    let (mut c2, c1, c0) = coeffs(a_rel, b_rel);
    let disc = c1 * c1 - 4.0 * c2 * c0;
    let mut v = if disc < 0.0 {
        0.0
    } else {
        (-c1 - disc.sqrt()) / (2.0 * c2)
    };
    if v > 0.0 {
        b_rel = q * f_isom * (1.0 - r.f_ecc) / (q * f_isom + a_rel) * b_rel / r.s_ecc;
        a_rel = -r.f_ecc * q * f_isom;
        let (e2, e1, e0) = coeffs(a_rel, b_rel);
        c2 = e2;
        let disc = e1 * e1 - 4.0 * e2 * e0;
        v = if disc < 0.0 {
            0.0
        } else {
            (-e1 + disc.sqrt()) / (2.0 * e2)
        };
    }
    let f_ce = r.f_max * ((q * f_isom + a_rel) / (1.0 - v / (r.l_opt * b_rel)) - a_rel);
    let f_sde = r.d_semax * ((1.0 - r.r_se) * ((f_ce + f_pee) / r.f_max) + r.r_se) * (v_mtc - v);
    [f_see + f_sde, v, f_ce, f_sde, c2]
}

/// The crate's model at a state, with the activation `q` given through γ
/// (γ is found by inverting Hatze's q at this length).
fn crate_at(p: &[f64], l_ce: f64, l_mtc: f64, v_mtc: f64, q: f64) -> HaeufleMech<f64> {
    let gamma = gamma_for_q(p, q, l_ce / p[L_OPT]);
    haeufle_mechanics(p, l_ce, gamma, l_mtc, v_mtc)
}

/// γ with `q(γ, l̃) = q` from Hatze's formula solved: `(ργ)^ν = (q − q0)/(1 − q)`.
fn gamma_for_q(p: &[f64], q: f64, l_rel: f64) -> f64 {
    let (c, eta, k, q0, nu) = (
        p[HATZE_C],
        p[HATZE_ETA],
        p[HATZE_K],
        p[HATZE_Q0],
        p[HATZE_NU],
    );
    let rho = c * eta * (k - 1.0) * l_rel / (k - l_rel);
    ((q - q0) / (1.0 - q)).powf(1.0 / nu) / rho
}

// ------------------------------------------------------------------ curves

#[test]
fn f_isom_breakpoints() {
    let (asc, des) = (0.35, 0.35);
    assert_relative_eq!(
        haeufle_f_isom(1.0, asc, des, 3.0, 1.5),
        1.0,
        epsilon = 1e-15
    );
    let e1 = (-1.0f64).exp();
    assert_relative_eq!(
        haeufle_f_isom(1.0 - asc, asc, des, 3.0, 1.5),
        e1,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        haeufle_f_isom(1.0 + des, asc, des, 3.0, 1.5),
        e1,
        max_relative = 1e-12
    );
    // half widths: exp(-0.5^3) ascending, exp(-0.5^1.5) descending
    assert_relative_eq!(
        haeufle_f_isom(1.0 - 0.5 * asc, asc, des, 3.0, 1.5),
        (-0.125f64).exp(),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        haeufle_f_isom(1.0 + 0.5 * des, asc, des, 3.0, 1.5),
        (-(0.5f64.powf(1.5))).exp(),
        max_relative = 1e-12
    );
    // asymmetric widths pick their own limb
    assert_relative_eq!(
        haeufle_f_isom(0.8, 0.2, 0.5, 3.0, 1.5),
        e1,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        haeufle_f_isom(1.5, 0.2, 0.5, 3.0, 1.5),
        e1,
        max_relative = 1e-12
    );
}

#[test]
fn f_pee_matches_release() {
    let p = defaults();
    let r = release();
    let f = |l: f64| {
        haeufle_f_pee(
            l, p[L_OPT], p[F_MAX], p[L_PEE0], p[NU_PEE], p[F_PEE], p[DW_DES],
        )
    };
    // zero below L_PEE0 l_opt
    for l_rel in [0.0, 0.5, 0.85, 0.899_999] {
        assert_eq!(f(l_rel * 0.092), 0.0, "F_PEE at {l_rel} l_opt");
    }
    assert_relative_eq!(f(0.9 * 0.092), 0.0, epsilon = 1e-9);
    // F_PEE F_max at l_opt (1 + dW_des)
    assert_relative_eq!(f(1.35 * 0.092), 2.0 * 1420.0, max_relative = 1e-12);
    for l_rel in [0.95, 1.0, 1.1, 1.3, 1.6] {
        let l = l_rel * 0.092;
        let want = release_elastic(&r, l, 0.0).1;
        assert_relative_eq!(f(l), want, max_relative = 1e-12);
    }
}

#[test]
fn f_see_matches_release_and_is_c1_at_l_nll() {
    let p = defaults();
    let r = release();
    let f = |l: f64| haeufle_f_see(l, p[L_SEE0], p[DU_SEENLL], p[DU_SEEL], p[DF_SEE0]);
    let l_nll = 1.0425 * 0.172;
    // slack at and below l_SEE0
    assert_eq!(f(0.172), 0.0);
    assert_eq!(f(0.1), 0.0);
    // the transition force
    assert_relative_eq!(f(l_nll), 568.0, max_relative = 1e-12);
    // one dU_SEEl further: 2 dF_SEE0
    assert_relative_eq!(f(l_nll + 0.017 * 0.172), 2.0 * 568.0, max_relative = 1e-12);
    // continuity of value and slope at l_nll
    let h = 1e-9;
    assert_relative_eq!(f(l_nll - h), f(l_nll + h), max_relative = 1e-6);
    let k_l = 568.0 / (0.017 * 0.172);
    let slope_below = (f(l_nll - h) - f(l_nll - 2.0 * h)) / h;
    assert_relative_eq!(slope_below, k_l, max_relative = 1e-3);
    for l_rel in [1.001, 1.01, 1.03, 1.05, 1.2] {
        let l = l_rel * 0.172;
        let want = release_elastic(&r, 0.0, l).2;
        assert_relative_eq!(f(l), want, max_relative = 1e-12);
    }
}

#[test]
fn force_velocity_curve() {
    let p = defaults();
    let cv = hillbatch::model::Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: 3,
            off: 0,
            len: 0,
            value: 0.0,
        }; 4],
        tables: &[],
    };
    let fv = |x: f64| M.curve("force-velocity", x, &p, &cv).unwrap();
    let inv = |f: f64| M.curve("force-velocity-inverse", f, &p, &cv).unwrap();
    assert_relative_eq!(fv(0.0), 1.0, epsilon = 1e-12);
    // zero at v = -B_rel0/A_rel0 l_opt (q = 1): x = -9 /s
    assert_relative_eq!(fv(-9.0), 0.0, epsilon = 1e-12);
    // eccentric asymptote F_ecc
    assert_relative_eq!(fv(1e7), 1.5, max_relative = 1e-5);
    // slope at 0: eccentric = S_ecc x concentric = S_ecc (1 + A)/B
    let h = 1e-7;
    let conc = (fv(0.0) - fv(-h)) / h;
    let ecc = (fv(h) - fv(0.0)) / h;
    assert_relative_eq!(conc, 1.25 / 2.25, max_relative = 1e-5);
    assert_relative_eq!(ecc, 2.0 * conc, max_relative = 1e-5);
    // the inverse undoes the curve
    for x in [-8.0, -3.0, -0.5, 0.0, 0.3, 2.0, 20.0] {
        assert_relative_eq!(inv(fv(x)), x, epsilon = 1e-9, max_relative = 1e-9);
    }
    assert!(inv(1.6).is_nan() && inv(-0.3).is_nan());
}

#[test]
fn hatze_q_properties() {
    let p = defaults();
    let (c, eta, k, q0, nu) = (
        p[HATZE_C],
        p[HATZE_ETA],
        p[HATZE_K],
        p[HATZE_Q0],
        p[HATZE_NU],
    );
    assert_relative_eq!(
        haeufle_hatze_q(0.0, 1.0, c, eta, k, q0, nu),
        0.005,
        max_relative = 1e-12
    );
    // at l_opt, rho = c eta: q(1) = (q0 + (c eta)^3)/(1 + (c eta)^3)
    let rg = (1.37e-4f64 * 5.27e4).powi(3);
    assert_relative_eq!(
        haeufle_hatze_q(1.0, 1.0, c, eta, k, q0, nu),
        (0.005 + rg) / (1.0 + rg),
        max_relative = 1e-12
    );
    // rho at l_rel = 0.5: c eta (k - 1) 0.5/(k - 0.5)
    let rho = 1.37e-4 * 5.27e4 * 1.9 * 0.5 / 2.4;
    let g = 0.3;
    let want = (0.005 + (rho * g as f64).powi(3)) / (1.0 + (rho * g as f64).powi(3));
    assert_relative_eq!(
        haeufle_hatze_q(g, 0.5, c, eta, k, q0, nu),
        want,
        max_relative = 1e-12
    );
    assert_relative_eq!(
        haeufle_hatze_rate(1.0, 0.25, 11.3),
        11.3 * 0.75,
        max_relative = 1e-15
    );
    // finite at and beyond the pole of rho (clamped l_rel)
    for l in [-1.0, 0.0, 2.9, 5.0] {
        let q = haeufle_hatze_q(1.0, l, c, eta, k, q0, nu);
        assert!(
            q.is_finite() && (0.0..=1.0).contains(&q),
            "q at l_rel {l}: {q}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn hatze_q_increases_in_gamma_and_length(g in 0.0f64..1.0, dg in 1e-3f64..0.5, l in 0.3f64..1.8) {
        let p = defaults();
        let (c, eta, k, q0, nu) = (p[HATZE_C], p[HATZE_ETA], p[HATZE_K], p[HATZE_Q0], p[HATZE_NU]);
        let q = haeufle_hatze_q(g, l, c, eta, k, q0, nu);
        prop_assert!(q >= q0 - 1e-15 && q < 1.0);
        prop_assert!(haeufle_hatze_q(g + dg, l, c, eta, k, q0, nu) > q || q > 1.0 - 1e-12);
        prop_assert!(haeufle_hatze_q(g, l + 0.1, c, eta, k, q0, nu) >= q);
    }

    #[test]
    fn f_isom_peaks_at_l_opt_and_is_unimodal(x in 0.2f64..2.0, d in 1e-4f64..0.1) {
        let f = |l: f64| haeufle_f_isom(l, 0.35, 0.35, 3.0, 1.5);
        prop_assert!(f(x) <= 1.0 && f(x) > 0.0);
        if x + d <= 1.0 { prop_assert!(f(x + d) >= f(x)); }
        if x >= 1.0 { prop_assert!(f(x + d) <= f(x)); }
    }

    #[test]
    fn f_see_is_monotone(l in 0.15f64..0.2, d in 1e-6f64..0.01) {
        let f = |l: f64| haeufle_f_see(l, 0.172, 0.0425, 0.017, 568.0);
        prop_assert!(f(l + d) >= f(l));
    }

    #[test]
    fn force_velocity_is_monotone(x in -20.0f64..20.0, d in 1e-4f64..1.0) {
        let p = defaults();
        let cv = hillbatch::model::Curves {
            slots: [hillbatch::model::CurveSlot { mode: 3, off: 0, len: 0, value: 0.0 }; 4],
            tables: &[],
        };
        let fv = |x: f64| M.curve("force-velocity", x, &p, &cv).unwrap();
        prop_assert!(fv(x + d) > fv(x));
    }

    /// The returned dl_CE/dt closes the force balance F_CE + F_PEE = F_SEE + F_SDE,
    /// and agrees with the release's plain roots wherever C2 is not near 0.
    #[test]
    fn ce_velocity_closes_the_force_balance(
        l_rel in 0.6f64..1.4,
        see_strain in -0.01f64..0.08,
        v_m in -0.5f64..0.5,
        q in 0.006f64..0.99,
    ) {
        let p = defaults();
        let r = release();
        let l_ce = l_rel * 0.092;
        let l_mtc = l_ce + 0.172 * (1.0 + see_strain);
        let m = crate_at(&p, l_ce, l_mtc, v_m, q);
        assert_relative_eq!(m.q, q, max_relative = 1e-9);
        let lhs = m.f_ce + m.f_pee;
        let rhs = m.f_see + m.f_sde;
        let scale = 1420.0f64.max(lhs.abs()).max(rhs.abs());
        prop_assert!((lhs - rhs).abs() <= 1e-9 * scale,
            "balance: F_CE + F_PEE = {lhs}, F_SEE + F_SDE = {rhs}, v_ce {}", m.v_ce);
        let want = release_mtc(&r, l_ce, l_mtc, v_m, q);
        if want[4].abs() > 1e-3 * r.d_semax {
            prop_assert!((m.v_ce - want[1]).abs() <= 1e-9 * want[1].abs().max(1e-3),
                "v_ce {} vs release {}", m.v_ce, want[1]);
            prop_assert!((m.f_see + m.f_sde - want[0]).abs() <= 1e-9 * scale,
                "force {} vs release {}", m.f_see + m.f_sde, want[0]);
            prop_assert!((m.f_ce - want[2]).abs() <= 1e-9 * scale);
        }
    }
}

#[test]
fn quadratic_guards() {
    // negative discriminant: v = 0, as the release does
    assert_eq!(haeufle_quad_root(1.0, 0.0, 1.0, -1.0), 0.0);
    assert_eq!(haeufle_quad_root(1.0, 0.0, 1.0, 1.0), 0.0);
    // c2 = 0 exactly: the linear root -c0/c1 (c1 < 0)
    assert_relative_eq!(
        haeufle_quad_root(0.0, -2.0, 3.0, -1.0),
        1.5,
        max_relative = 1e-15
    );
    // both forms agree where neither cancels
    for (c2, c1, c0) in [(-3.0, -5.0, 1.0), (2.0, 7.0, -1.0), (1.5, -4.0, 0.5)] {
        let d: f64 = c1 * c1 - 4.0 * c2 * c0;
        for s in [-1.0, 1.0] {
            let plain = (-c1 + s * d.sqrt()) / (2.0 * c2);
            assert_relative_eq!(
                haeufle_quad_root(c2, c1, c0, s),
                plain,
                max_relative = 1e-12
            );
        }
    }
    // a passive CE where C2 = 0: the balance still closes (f64 and f32)
    let p = defaults();
    let (r_se, d): (f64, f64) = (0.01, 0.3 * 1420.0 * 0.25 / (0.092 * 2.25));
    let (a_rel, b_rel, q_fisom): (f64, f64, f64) = (0.1, 1.0, 0.004);
    let f_pee = 1420.0 * (a_rel - r_se / (1.0 - r_se));
    for f_see in [f_pee + 3.0, f_pee - 3.0] {
        for v_m in [0.0, 0.05] {
            let v = haeufle_branch_velocity(
                f_see, f_pee, q_fisom, a_rel, b_rel, 0.092, 1420.0, d, r_se, v_m, -1.0,
            );
            let f_ce = haeufle_f_ce(q_fisom, a_rel, b_rel, 0.092, 1420.0, v);
            let f_sde = haeufle_f_sde(d, r_se, f_ce, f_pee, 1420.0, v_m, v);
            assert!(v.is_finite());
            assert_relative_eq!(f_ce + f_pee, f_see + f_sde, epsilon = 1e-8 * 1420.0);
            let v32 = haeufle_branch_velocity(
                f_see as f32,
                f_pee as f32,
                q_fisom as f32,
                a_rel as f32,
                b_rel as f32,
                0.092f32,
                1420.0f32,
                d as f32,
                r_se as f32,
                v_m as f32,
                -1.0f32,
            );
            assert_relative_eq!(v32 as f64, v, epsilon = 1e-6, max_relative = 1e-3);
        }
    }
    let _ = p;
}

// ------------------------------------------------------------------ runs

fn run_isometric(l_mtc: f64, u: f64, steps: u32, substeps: Option<u32>) -> hillbatch::Results {
    let pop = Population::builder(M, 1).build().unwrap();
    let proto = Protocol {
        duration: steps as f64 * 1e-3,
        dt: 1e-3,
        substeps,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Constant { value: l_mtc }),
        drive: PathSet::Shared(Path::Constant { value: u }),
        record: Record {
            channels: M
                .info()
                .channels
                .iter()
                .map(|c| c.name.to_string())
                .collect(),
            every: steps,
        },
        load: None,
    };
    CpuBackend::<f64>::new().run(&pop, &proto).unwrap()
}

/// Static equilibrium of the release's elements for activation q, by
/// bisection on l_CE (this test's own, from the equations).
fn release_equilibrium(r: &Release, l_mtc: f64, q_of: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0, l_mtc - r.l_see0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let (fi, fp, fs) = release_elastic(r, mid, l_mtc);
        if fs - r.f_max * q_of(mid) * fi - fp > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn default_initial_state_is_the_static_equilibrium() {
    let p = defaults();
    let r = release();
    for (l_mtc, u) in [(0.264, 0.0), (0.27, 1.0), (0.25, 0.5), (0.29, 0.0)] {
        let inp = hillbatch::model::Inputs {
            t: 0.0,
            length: l_mtc,
            velocity: 0.0,
            drive: u,
        };
        let cv = hillbatch::model::Curves {
            slots: [hillbatch::model::CurveSlot {
                mode: 3,
                off: 0,
                len: 0,
                value: 0.0,
            }; 4],
            tables: &[],
        };
        let x = <Haeufle2014 as Model>::init(&p, &cv, &inp, None);
        assert_eq!(x[1], u, "gamma(0) = u(0)");
        let q_of = |l: f64| haeufle_hatze_q(u, l / 0.092, 1.37e-4, 5.27e4, 2.9, 0.005, 3.0);
        let want = release_equilibrium(&r, l_mtc, q_of);
        assert_relative_eq!(x[0], want, max_relative = 1e-10);
        // and the model is at rest there
        let m = haeufle_mechanics(&p, x[0], u, l_mtc, 0.0);
        assert!(m.v_ce.abs() < 1e-9, "v_ce at the initial state {}", m.v_ce);
    }
}

/// Isometric tetanus at the reference length: after 1 s at u = 1 the CE is at
/// rest, the damper idle, and the tendon force balances q F_max F_isom + F_PEE
/// at the reached CE length, which is the release's static equilibrium.
#[test]
fn isometric_tetanus_balance() {
    let r = release();
    for l_mtc in [0.264, 0.275] {
        let res = run_isometric(l_mtc, 1.0, 1000, None);
        assert_eq!(res.status[0], Status::Ok);
        let t = res.trajectories.as_ref().unwrap();
        let ch = |name: &str| t.get(t.channels.iter().position(|c| c == name).unwrap(), 1, 0);
        let (force, q, l_ce, v_ce) = (ch("force"), ch("activation"), ch("l_ce"), ch("v_ce"));
        let (f_see, f_sde) = (ch("force_see"), ch("force_sde"));
        assert!(v_ce.abs() < 1e-6, "v_ce {v_ce}");
        assert!(f_sde.abs() < 1e-3, "F_SDE {f_sde}");
        assert_relative_eq!(force, f_see + f_sde, max_relative = 1e-12);
        // gamma -> 1 after 11 time constants: q = q(1, l_rel)
        let q_want = haeufle_hatze_q(1.0, l_ce / 0.092, 1.37e-4, 5.27e4, 2.9, 0.005, 3.0);
        assert_relative_eq!(q, q_want, max_relative = 1e-4);
        let (fi, fp, fs) = release_elastic(&r, l_ce, l_mtc);
        assert_relative_eq!(fs, f_see, max_relative = 1e-9);
        assert_relative_eq!(force, 1420.0 * q * fi + fp, max_relative = 1e-5);
        let l_eq = release_equilibrium(&r, l_mtc, |l| {
            haeufle_hatze_q(1.0, l / 0.092, 1.37e-4, 5.27e4, 2.9, 0.005, 3.0)
        });
        assert_relative_eq!(l_ce, l_eq, max_relative = 1e-5);
        // a tetanised muscle near l_opt pulls with most of F_max
        assert!(
            force > 0.9 * 1420.0 && force < 1.1 * 1420.0,
            "force {force}"
        );
    }
}

/// W1 with a smooth excitation `u = (1 − cos 4πt)/2` instead of the pulse: a
/// step of u at a step boundary costs every model an O(h) error (RK4's last
/// stage of the step ending at the edge already sees the new input), which
/// would hide the model's own time-step error.
fn w1_smooth(n: usize) -> (Population, Protocol) {
    let (pop, mut proto) = workload::w1(M, n, 600, 11).unwrap();
    proto.drive = PathSet::Shared(Path::Sine {
        offset: 0.5,
        amplitude: 0.5,
        frequency: 2.0,
        phase: -std::f64::consts::FRAC_PI_2,
    });
    proto.record = Record {
        channels: vec!["force".into()],
        every: 5,
    };
    (pop, proto)
}

/// The default substeps are accurate on W1 (smooth drive): 4x as many
/// change the force trajectories by less than 1e-5 of F_max (cpu-f64;
/// measured 9e-7 at 2 substeps, 2.6e-6 at 1, against 64).
#[test]
fn substeps_are_enough() {
    let (pop, mut proto) = w1_smooth(300);
    let sub = M.info().default_substeps;
    let a = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    proto.substeps = Some(4 * sub);
    let b = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    let fmax = pop.param("F_max").unwrap();
    let (ta, tb) = (a.trajectories.unwrap(), b.trajectories.unwrap());
    for i in 0..pop.len() {
        assert_eq!(a.status[i], Status::Ok, "muscle {i}");
        for k in 0..ta.times.len() {
            let (x, y) = (ta.get(0, k, i), tb.get(0, k, i));
            assert!(
                (x - y).abs() <= 1e-5 * fmax[i],
                "muscle {i} t = {}: {sub} substeps {x}, {} substeps {y}",
                ta.times[k],
                4 * sub
            );
        }
    }
}

/// Parity on the three backends (W1), every channel but v_ce, which is
/// checked on its own below.
#[test]
fn parity_haeufle2014() {
    crate::parity::parity_body(
        M,
        &[
            "force",
            "activation",
            "l_ce",
            "force_ce",
            "force_pee",
            "force_see",
            "force_sde",
        ],
    );
}

/// v_CE is a force residual at f32 resolution divided by the CE's damping
/// (`∂F_CE/∂v + d_SE`, down to about `F_max A_rel/(l_opt B_rel)`), so near
/// isometric equilibria f32 resolves it only to about 1e-4 `l_opt B_rel0`
/// (measured: 1.4e-5 m/s on cpu-f32 and the GPU, W1 defaults 0.2 m/s).
/// Tolerance: `2e-4 l_opt B_rel0 + 1e-3 |v_CE|`.
#[test]
fn parity_v_ce() {
    let (pop, mut proto) = workload::w1(M, 300, 600, 11).unwrap();
    proto.record = Record {
        channels: vec!["v_ce".into()],
        every: 5,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    let t64 = reference.trajectories.as_ref().unwrap();
    let (l_opt, b_rel0) = (pop.param("l_opt").unwrap(), pop.param("B_rel0").unwrap());
    crate::common::each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        // held at 3x the figures measured per backend against the scalar
        // cpu-f64 path (parity::PARITY_MEASURED; the cpu-f64 leg checks the
        // lanes path); the checks below keep this body's own bounds
        crate::parity::compare_measured("haeufle2014 v_ce", name, &pop, &r, &reference);
        let t = r.trajectories.as_ref().unwrap();
        let mut worst = 0.0f64;
        for i in 0..pop.len() {
            let atol = 2e-4 * l_opt[i] * b_rel0[i];
            for k in 0..t.times.len() {
                let (got, want) = (t.get(0, k, i), t64.get(0, k, i));
                worst = worst.max((got - want).abs());
                assert!(
                    (got - want).abs() <= atol + 1e-3 * want.abs(),
                    "{name}: v_ce of muscle {i} at t = {}: got {got}, cpu-f64 {want}",
                    t.times[k]
                );
            }
        }
        println!("{name}: largest |v_ce - v_ce(f64)| = {worst:e} m/s");
    });
}

// ------------------------------------------------------------------ bad input

#[test]
fn cross_field_checks_name_muscle_and_field() {
    let n = 6;
    for (name, bad) in [
        ("F_ecc", 1.0),
        ("F_ecc", 0.5),
        ("L_PEE0", 1.35),
        ("L_PEE0", 2.0),
        ("hatze_k", 1.0),
    ] {
        let info = M.info();
        let def = info.params[info.param_index(name).unwrap()].default;
        let mut v = vec![def; n];
        v[4] = bad;
        let r = Population::builder(M, n).set_each(name, v).build();
        match r {
            Err(Error::InvalidField { muscle, field, .. }) => {
                assert_eq!((muscle, field.as_str()), (4, name), "{name} = {bad}");
            }
            other => panic!("{name} = {bad}: expected InvalidField, got {other:?}"),
        }
    }
    for name in [
        "F_ecc", "L_PEE0", "hatze_k", "D_SE", "R_SE", "dU_SEEl", "hatze_nu",
    ] {
        for bad in [f64::NAN, -1.0e9] {
            let r = Population::builder(M, n)
                .values(name, Values::PerMuscle(vec![bad; n]))
                .build();
            assert!(
                matches!(&r, Err(Error::InvalidField { muscle: 0, field, .. }) if field == name),
                "{name} = {bad}: {r:?}"
            );
        }
    }
}

/// Never NaN: extreme but valid states give finite forces and velocities.
#[test]
fn extreme_states_stay_finite() {
    let p = defaults();
    for l_ce in [-0.05, 0.0, 1e-6, 0.02, 0.092, 0.2, 0.3] {
        for l_mtc in [0.0, 0.1, 0.264, 0.4] {
            for v_m in [-5.0, 0.0, 5.0] {
                for gamma in [0.0, 0.5, 1.0] {
                    let m = haeufle_mechanics(&p, l_ce, gamma, l_mtc, v_m);
                    let m32 = haeufle_mechanics(
                        &p.iter().map(|&x| x as f32).collect::<Vec<_>>(),
                        l_ce as f32,
                        gamma as f32,
                        l_mtc as f32,
                        v_m as f32,
                    );
                    for (what, x) in [
                        ("q", m.q),
                        ("v_ce", m.v_ce),
                        ("f_ce", m.f_ce),
                        ("f_pee", m.f_pee),
                        ("f_see", m.f_see),
                        ("f_sde", m.f_sde),
                        ("v_ce f32", m32.v_ce as f64),
                        ("f_sde f32", m32.f_sde as f64),
                    ] {
                        assert!(
                            x.is_finite(),
                            "{what} at l_ce {l_ce}, L {l_mtc}, v {v_m}, gamma {gamma}: {x}"
                        );
                    }
                }
            }
        }
    }
}
