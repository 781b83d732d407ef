//! DeGroote-Fregly 2016: reference, parity and bad-input tests.
//!
//! Reference values come from the equations as OpenSim writes them
//! (`DeGrooteFregly2016Muscle.h`: `calcGaussianLikeCurve`, the `log(t +
//! sqrt(t² + 1))` force-velocity, the passive and tendon curves), typed out
//! again here independently of the library, and from the key points OpenSim
//! documents (f_L(1) = 1, f_V(−1) = 0, f_V(0) = 1, f_P(1 + e0) = 1,
//! f_T(1 + e0_T) = 1).

use crate::common::*;
use approx::relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::model::{Curves, Inputs, Model, MAX_CURVE_SLOTS};
use hillbatch::models::degroote2016::*;
use hillbatch::{
    workload, Error, ModelId, Path, PathSet, Population, Protocol, Record, Results, Status, Values,
};
use proptest::prelude::*;

const M: ModelId = ModelId::DeGroote2016;

/// Asserts `got ≈ want` (approx: within `eps` absolute or `rel` relative).
fn check(what: &str, got: f64, want: f64, rel: f64, eps: f64) {
    assert!(
        relative_eq!(got, want, max_relative = rel, epsilon = eps),
        "{what}: got {got}, want {want} (max_relative {rel}, epsilon {eps})"
    );
}

// ------------------------------------------------------ independent formulas

/// OpenSim `calcGaussianLikeCurve`.
fn gauss_ref(x: f64, b1: f64, b2: f64, b3: f64, b4: f64) -> f64 {
    b1 * (-0.5 * (x - b2).powi(2) / (b3 + b4 * x).powi(2)).exp()
}

/// OpenSim `calcActiveForceLengthMultiplier` with the constants of
/// docs/models/degroote2016.md §Curves.
fn fl_ref(l: f64, scale: f64) -> f64 {
    let x = (l - 1.0) / scale + 1.0;
    gauss_ref(
        x,
        0.8150671134243542,
        1.055033428970575,
        0.162384573599574,
        0.063303448465465,
    ) + gauss_ref(
        x,
        0.433004984392647,
        0.716775413397760,
        -0.029947116970696,
        0.200356847296188,
    ) + gauss_ref(x, 0.1, 1.0, 0.353553390593274, 0.0)
}

const D1R: f64 = -0.3211346127989808;
const D2R: f64 = -8.149;
const D3R: f64 = -0.374;
const D4R: f64 = 0.8825327733249912;

/// OpenSim `calcForceVelocityMultiplier`, its own log form.
fn fv_ref(v: f64) -> f64 {
    let t = D2R * v + D3R;
    D1R * (t + (t * t + 1.0).sqrt()).ln() + D4R
}

/// OpenSim `calcPassiveForceMultiplier`.
fn fp_ref(l: f64, e0: f64) -> f64 {
    let off = (4.0 * (0.2 - 1.0) / e0).exp();
    ((4.0 * (l - 1.0) / e0).exp() - off) / (4.0f64.exp() - off)
}

/// OpenSim `calcTendonForceMultiplier` with `kT = ln(6)/e0_T`.
fn ft_ref(lt: f64, e0_t: f64) -> f64 {
    let kt = (1.2f64 / 0.2).ln() / e0_t;
    0.2 * (kt * (lt - 1.0)).exp() - 0.2
}

/// Default parameters, by name.
fn defaults() -> Vec<f64> {
    M.info().defaults()
}

fn idx(name: &str) -> usize {
    M.info().param_index(name).unwrap()
}

fn no_curves() -> Curves<'static, f64> {
    Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: 3,
            off: 0,
            len: 0,
            value: 0.0,
        }; MAX_CURVE_SLOTS],
        tables: &[],
    }
}

fn traj(res: &Results, name: &str, r: usize, i: usize) -> f64 {
    let t = res.trajectories.as_ref().expect("trajectories recorded");
    let c = t
        .channels
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("channel {name} not recorded"));
    t.get(c, r, i)
}

/// (relative, absolute) tolerance of a backend's run against a hand value
/// (the isometric, compliant and ramp checks below scale it). Measured on
/// AMD EPYC at 907e87c, as the worst check's share of the former bounds
/// (1e-6, 1e-9) and (2e-4, 1e-5): cpu-f64 1.6e-5 (the isometric final
/// force, 1.7e-8 N of 1000 N), cpu-f32 and gpu 2.6e-3 (the ramp's force,
/// 2.1e-4 N). cpu-f64 is held at 3x that, the f32 paths at 5x (another
/// CPU's lanes or GPU may round differently).
fn tol(backend: &str) -> (f64, f64) {
    if backend == "cpu-f64" {
        (5e-11, 5e-14)
    } else {
        (2.6e-6, 1.3e-7)
    }
}

const ALL_CHANNELS: [&str; 8] = [
    "force",
    "activation",
    "l_fiber",
    "v_fiber",
    "force_active",
    "force_passive",
    "pennation",
    "norm_tendon_force",
];

// --------------------------------------------------------------------- curves
// Tolerances of the curve checks below are deliberate statements, not 3x a
// measurement: each compares the model's f64 function with OpenSim's key
// values or the independent formulas above; measured on AMD EPYC at 907e87c
// they agree to a few ulps (at most 1.1e-2 of the bound, 1.8e-14 absolute).
// 1e-12 to 1e-15 relative says "the same formula to f64 round-off", with
// room for another libm's exp/pow (an ulp or more a call); published figures
// given to a few digits (f_V(1) = 1.794 to 5e-4, kT = 36.56652 to 1e-6) are
// held to their last digit, finite differences and round trips (1e-9, 1e-6)
// to their own resolution.

#[test]
fn curves_match_opensim_key_points_and_formulas() {
    // active force-length: peak 1 at l = 1 (OpenSim modified b11 for it)
    check("f_L(1)", degroote_fl(1.0, 1.0), 1.0, 1e-9, 1e-9);
    for &l in &[0.2, 0.4, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.8] {
        check(
            &format!("f_L({l})"),
            degroote_fl(l, 1.0),
            fl_ref(l, 1.0),
            1e-12,
            1e-15,
        );
        check(
            &format!("f_L({l}, width 1.5)"),
            degroote_fl(l, 1.5),
            fl_ref(l, 1.5),
            1e-12,
            1e-15,
        );
    }
    // force-velocity: through (-1, 0) and (0, 1) (OpenSim solved d1, d4 for it)
    check("f_V(-1)", degroote_fv(-1.0), 0.0, 0.0, 1e-9);
    check("f_V(0)", degroote_fv(0.0), 1.0, 1e-9, 1e-9);
    // OpenSim documents the range [0, 1.794] on the domain [-1, 1]
    check("f_V(1)", degroote_fv(1.0), 1.794, 0.0, 5e-4);
    for &v in &[-1.0, -0.7, -0.3, -0.1, -0.02, 0.0, 0.05, 0.2, 0.5, 1.0] {
        check(
            &format!("f_V({v})"),
            degroote_fv(v),
            fv_ref(v),
            1e-12,
            1e-12,
        );
        // the inverse of docs/models/degroote2016.md §Curves
        let f = fv_ref(v);
        let back = ((1.0 / D1R * (f - D4R)).sinh() - D3R) / D2R;
        check(
            &format!("f_V^-1(f_V({v}))"),
            degroote_fv_inverse(f),
            back,
            1e-12,
            1e-12,
        );
        check(&format!("round trip {v}"), back, v, 1e-9, 1e-9);
    }
    // passive: 0 at the minimum fiber length 0.2, 1 at 1 + e0
    for &e0 in &[0.6, 0.5, 0.7] {
        check("f_P(0.2)", degroote_fpe(0.2, e0), 0.0, 0.0, 1e-15);
        check("f_P(1 + e0)", degroote_fpe(1.0 + e0, e0), 1.0, 1e-12, 1e-12);
        for &l in &[0.25, 0.5, 1.0, 1.2, 1.5, 1.8] {
            check(
                &format!("f_P({l}, {e0})"),
                degroote_fpe(l, e0),
                fp_ref(l, e0),
                1e-10,
                1e-14,
            );
        }
    }
    // tendon: kT = ln(6)/e0_T, f_T(1) = 0, f_T(1 + e0_T) = 1
    check("kT", degroote_kt(0.049), 6f64.ln() / 0.049, 1e-12, 0.0);
    check("kT value", degroote_kt(0.049), 36.56652, 1e-6, 0.0);
    let kt = degroote_kt(0.049);
    check("f_T(1)", degroote_ft(1.0, kt), 0.0, 0.0, 1e-15);
    check("f_T(1.049)", degroote_ft(1.049, kt), 1.0, 1e-12, 1e-12);
    for &lt in &[0.99, 1.0, 1.01, 1.03, 1.06, 1.08] {
        check(
            &format!("f_T({lt})"),
            degroote_ft(lt, kt),
            ft_ref(lt, 0.049),
            1e-12,
            1e-14,
        );
    }
    for &f in &[0.0, 0.1, 0.5, 1.0, 2.0, 5.0] {
        let strain = degroote_ft_inverse(f, kt);
        check(
            &format!("f_T(1 + strain({f}))"),
            ft_ref(1.0 + strain, 0.049),
            f,
            1e-12,
            1e-14,
        );
    }
    check(
        "strain at one norm force",
        degroote_ft_inverse(1.0, kt),
        0.049,
        1e-12,
        0.0,
    );
}

#[test]
fn curve_names_are_served() {
    let p = defaults();
    let cv = no_curves();
    for c in M.info().curves {
        let y = M.curve(c.name, 1.0, &p, &cv).unwrap();
        assert!(y.is_finite(), "{}: {y}", c.name);
    }
    check(
        "curve active-force-length(1)",
        M.curve("active-force-length", 1.0, &p, &cv).unwrap(),
        1.0,
        1e-9,
        1e-9,
    );
    check(
        "curve force-velocity-inverse(1)",
        M.curve("force-velocity-inverse", 1.0, &p, &cv).unwrap(),
        0.0,
        0.0,
        1e-9,
    );
    check(
        "curve tendon-force-length-inverse(1)",
        M.curve("tendon-force-length-inverse", 1.0, &p, &cv)
            .unwrap(),
        1.049,
        1e-12,
        0.0,
    );
    assert!(M.curve("no-such-curve", 1.0, &p, &cv).is_err());
}

#[test]
fn activation_rate_matches_the_published_form() {
    let (ta, td) = (0.015, 0.060);
    for &b in &[0.1f64, 10.0] {
        for &(u, a) in &[
            (1.0f64, 0.0f64),
            (0.0, 1.0),
            (0.3, 0.7),
            (0.8, 0.2),
            (0.5, 0.5),
        ] {
            let f: f64 = 0.5 * (b * (u - a)).tanh();
            let z = 0.5 + 1.5 * a;
            let want = ((f + 0.5) / (ta * z) + (0.5 - f) * z / td) * (u - a);
            check(
                &format!("da/dt(u {u}, a {a}, b {b})"),
                degroote_activation_rate(u, a, ta, td, b),
                want,
                1e-12,
                1e-12,
            );
        }
    }
    // b = 10 approaches the switch 1/(tau_a z) on rise and z/tau_d on fall
    check(
        "rise from 0, b = 10",
        degroote_activation_rate(1.0, 0.0, ta, td, 10.0),
        1.0 / (ta * 0.5),
        1e-6,
        0.0,
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn fl_peaks_at_one_for_any_width(w in 0.5f64..5.0, d in -0.8f64..0.8) {
        prop_assert!(relative_eq!(degroote_fl(1.0, w), 1.0, epsilon = 1e-9));
        let f = degroote_fl(1.0 + d, w);
        // the curve peaks a little above 1 (about 1.001 just right of 1)
        prop_assert!(f > 0.0 && f <= 1.002, "f_L({}, {w}) = {f}", 1.0 + d);
        // the width scales the abscissa around 1
        let g = degroote_fl(1.0 + d / w, 1.0);
        prop_assert!(relative_eq!(f, g, epsilon = 1e-12, max_relative = 1e-10), "{f} vs {g}");
    }

    #[test]
    fn fv_is_monotone_and_inverts(v in -1.0f64..1.0, dv in 1e-6f64..0.5) {
        let f = degroote_fv(v);
        prop_assert!(degroote_fv((v + dv).min(1.0)) >= f);
        prop_assert!(degroote_fv_slope(v) > 0.0);
        let back = degroote_fv_inverse(f);
        prop_assert!((back - v).abs() < 1e-9, "inverse({f}) = {back}, want {v}");
        // the slope is the derivative
        let h = 1e-6;
        let num = (degroote_fv(v + h) - degroote_fv(v - h)) / (2.0 * h);
        prop_assert!(relative_eq!(degroote_fv_slope(v), num, max_relative = 1e-6));
    }

    #[test]
    fn passive_and_tendon_curves_are_monotone(l in 0.2f64..1.8, dl in 1e-6f64..0.2, e0 in 0.3f64..1.0) {
        prop_assert!(degroote_fpe(l + dl, e0) > degroote_fpe(l, e0));
        prop_assert!(degroote_fpe(l, e0) >= 0.0);
        let kt = degroote_kt(0.049);
        prop_assert!(degroote_ft(1.0 + l / 20.0 + dl, kt) > degroote_ft(1.0 + l / 20.0, kt));
    }

    #[test]
    fn fiber_velocity_balances_the_fiber_force(
        v in -0.99f64..0.99, afl in 0.0f64..1.5, beta in 0.0f64..1.0, fp in 0.0f64..0.5,
    ) {
        prop_assume!(afl > 1e-3 || beta > 1e-3);
        // the y that velocity v needs, then the solver must find v again
        let y = afl * degroote_fv(v) + beta * v + fp - fp;
        let got = degroote_fiber_velocity(y, afl, beta);
        let resid = afl * degroote_fv(got) + beta * got - y;
        prop_assert!(resid.abs() < 1e-9, "v {v}, afl {afl}, beta {beta}: got {got}, residual {resid}");
        prop_assert!((got - v).abs() < 1e-6 / (afl + beta), "v {v}: got {got}");
    }

    #[test]
    fn fiber_velocity_saturates_at_the_fv_domain(y in -3.0f64..5.0, afl in 0.0f64..1.0, beta in 0.0f64..1.0) {
        let v = degroote_fiber_velocity(y, afl, beta);
        prop_assert!((-1.0..=1.0).contains(&v), "{v}");
        // beyond the reach of the fiber, the bound
        if afl * degroote_fv(1.0) + beta < y - 1e-9 {
            prop_assert!((v - 1.0).abs() < 1e-9, "y {y}, afl {afl}, beta {beta}: {v}");
        }
        if -beta > y + 1e-9 {
            prop_assert!((v + 1.0).abs() < 1e-9, "y {y}, afl {afl}, beta {beta}: {v}");
        }
        // continuous in beta at 0: the damped solve tends to the closed form
        if afl > 0.05 {
            let v0 = degroote_fiber_velocity(y, afl, 0.0);
            let v1 = degroote_fiber_velocity(y, afl, 1e-9);
            prop_assert!((v0 - v1).abs() < 1e-6, "{v0} vs {v1}");
        }
    }
}

// ----------------------------------------------------------------------- runs

/// Optimal-length MT length for a compliant tendon carrying `ft`.
fn l_mt_at_optimum(p: &[f64], ft: f64) -> f64 {
    let e0_t = p[idx("e0_T")];
    let kt = 6f64.ln() / e0_t;
    let lt = 1.0 + ((ft + 0.2) / 0.2).ln() / kt;
    p[idx("l_slack")] * lt + p[idx("l_opt")] * p[idx("alpha_opt")].cos()
}

/// Isometric tetanus at optimal fiber length: the force converges to the
/// fiber force at l̃ = 1, v = 0, projected on the tendon:
/// `F_max (1 + f_P(1)) cos α_opt` (f_V(0) = 1), for both tendons.
#[test]
fn isometric_tetanus_at_optimal_length() {
    for rigid in [1.0, 0.0] {
        let pop = Population::builder(M, 2)
            .set("rigid_tendon", rigid)
            .set_each("alpha_opt", vec![0.0, 0.3])
            .build()
            .unwrap();
        let p0 = pop.muscle_params(0);
        let mut lengths = vec![];
        let mut want = vec![];
        for i in 0..2 {
            let p = pop.muscle_params(i);
            let ft = (1.0 + fp_ref(1.0, 0.6)) * p[idx("alpha_opt")].cos();
            want.push(p[idx("F_max")] * ft);
            lengths.push(Path::Constant {
                value: if rigid > 0.5 {
                    p[idx("l_slack")] + p[idx("l_opt")] * p[idx("alpha_opt")].cos()
                } else {
                    l_mt_at_optimum(&p, ft)
                },
            });
        }
        let mut proto = Protocol::new(
            0.8,
            1e-3,
            Path::Constant { value: 0.3 },
            Path::Step {
                before: 0.0,
                after: 1.0,
                t0: 0.05,
            },
        );
        proto.length = PathSet::PerMuscle(lengths);
        proto.record = Record {
            channels: ALL_CHANNELS.iter().map(|s| s.to_string()).collect(),
            every: 100,
        };
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            let (rel, eps) = tol(name);
            let last = r.trajectories.as_ref().unwrap().times.len() - 1;
            for i in 0..2 {
                let what = |s: &str| format!("{name} rigid {rigid} muscle {i}: {s}");
                assert_eq!(r.status[i], Status::Ok, "{}", what("status"));
                let fmax = p0[idx("F_max")];
                check(
                    &what("final force"),
                    r.summary.final_force[i],
                    want[i],
                    rel,
                    eps * fmax,
                );
                check(
                    &what("activation"),
                    traj(&r, "activation", last, i),
                    1.0,
                    rel,
                    eps,
                );
                check(
                    &what("l_fiber"),
                    traj(&r, "l_fiber", last, i),
                    0.1,
                    rel,
                    eps * 0.1,
                );
                // measured on AMD EPYC at 907e87c: 2.5e-12 (cpu-f64), 4.4e-8
                // (f32 paths); 3x and 5x (another CPU's lanes may round
                // differently)
                check(
                    &what("v_fiber"),
                    traj(&r, "v_fiber", last, i),
                    0.0,
                    0.0,
                    if name == "cpu-f64" { 7.5e-12 } else { 2.2e-7 },
                );
                check(
                    &what("pennation"),
                    traj(&r, "pennation", last, i),
                    [0.0, 0.3][i],
                    rel,
                    eps,
                );
                check(
                    &what("force_active"),
                    traj(&r, "force_active", last, i),
                    fmax,
                    rel,
                    eps * fmax,
                );
                check(
                    &what("force_passive"),
                    traj(&r, "force_passive", last, i),
                    fmax * fp_ref(1.0, 0.6),
                    rel,
                    eps * fmax,
                );
                check(
                    &what("norm_tendon_force"),
                    traj(&r, "norm_tendon_force", last, i),
                    want[i] / fmax,
                    rel,
                    eps,
                );
            }
        });
    }
}

/// The compliant tendon keeps the force balance `F = (F_act + F_pas) cos α`
/// at every record while the fiber velocity stays inside (−1, 1), with and
/// without fiber damping, on a moving muscle; the rigid tendon has it by
/// construction.
#[test]
fn compliant_tendon_keeps_the_force_balance() {
    let n = 4;
    let pop = Population::builder(M, n)
        .set_each("fiber_damping", vec![0.0, 0.0, 0.1, 1.0])
        .set_each("rigid_tendon", vec![0.0, 1.0, 0.0, 0.0])
        .build()
        .unwrap();
    let lref = pop.reference_lengths();
    let mut proto = Protocol::new(
        0.5,
        1e-3,
        Path::Constant { value: 0.3 },
        Path::PulseTrain {
            low: 0.0,
            high: 1.0,
            start: 0.05,
            period: 0.2,
            width: 0.1,
            count: 2,
        },
    );
    proto.length = PathSet::PerMuscle(
        (0..n)
            .map(|i| Path::Sine {
                offset: lref[i],
                amplitude: 0.03 * lref[i],
                frequency: 3.0,
                phase: 0.0,
            })
            .collect(),
    );
    proto.record = Record {
        channels: ALL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        every: 1,
    };
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let times = r.trajectories.as_ref().unwrap().times.len();
        // absolute, in N (F_max = 1000 N): measured on AMD EPYC at 907e87c
        // 4.6e-13 N on cpu-f64 (a few ulps of the force; held at 1e-11 N,
        // 1e-14 F_max, as 3x would be a dozen ulps, where another libm or
        // compiler could decide), 2.6e-4 N on the f32 paths (held at 5x:
        // another CPU's lanes or GPU may round differently)
        let eps = if name == "cpu-f64" { 1e-11 } else { 1.3e-3 };
        let mut checked = 0;
        for i in 0..n {
            assert_eq!(r.status[i], Status::Ok, "{name} muscle {i}");
            for k in 0..times {
                let v = traj(&r, "v_fiber", k, i) / 1.0; // v_max l_opt = 1 m/s
                if v.abs() > 0.999 {
                    continue;
                }
                let f = traj(&r, "force", k, i);
                let parts = (traj(&r, "force_active", k, i) + traj(&r, "force_passive", k, i))
                    * traj(&r, "pennation", k, i).cos();
                check(
                    &format!("{name} muscle {i} record {k}: force vs fiber force"),
                    f,
                    parts,
                    0.0,
                    eps,
                );
                checked += 1;
            }
        }
        assert!(
            checked > 3 * times,
            "{name}: only {checked} records inside (-1, 1)"
        );
    });
}

/// The initial equilibrium: at t = 0 the compliant tendon's force rate is
/// zero (the fiber holds the tendon force at v = 0), on W1's lengths.
#[test]
fn initial_state_is_a_static_equilibrium() {
    let (pop, _) = workload::w1(M, 50, 10, 3).unwrap();
    let lref = pop.reference_lengths();
    let cv = no_curves();
    for i in 0..pop.len() {
        let p = pop.muscle_params(i);
        for (k, &(frac, u)) in [(0.9, 0.0), (1.0, 1.0), (1.1, 0.5)].iter().enumerate() {
            let inp = Inputs {
                t: 0.0,
                length: lref[i] * frac,
                velocity: 0.0,
                drive: u,
            };
            let x = DeGroote2016::init(&p, &cv, &inp, None);
            let a_want = f64::max(u, p[idx("a_min")]);
            check(&format!("muscle {i} case {k}: a"), x[0], a_want, 1e-12, 0.0);
            let d = DeGroote2016::deriv(&p, &cv, &inp, &x);
            assert!(
                // why not 3x measured: the init's equilibrium solve stops at its own
                // tolerance; 1e-6 /s and the 1e-8 below are that solve's stated tolerance
                d[1].abs() < 1e-6,
                "muscle {i} case {k}: df_T/dt = {} at the initial state {x:?}",
                d[1]
            );
            // and the tendon force equals the fiber force along the tendon
            let o = DeGroote2016::outputs(&p, &cv, &inp, &x);
            let fiber = (o.channels[4] + o.channels[5]) * o.channels[6].cos();
            check(
                &format!("muscle {i} case {k}: equilibrium"),
                o.force,
                fiber,
                1e-8,
                1e-6,
            );
        }
    }
}

/// A given initial state is used as given: (a, f_T) round-trips through the
/// public state, and the rigid tendon ignores the second entry.
#[test]
fn given_initial_state_round_trips() {
    for rigid in [0.0, 1.0] {
        let pop = Population::builder(M, 1)
            .set("rigid_tendon", rigid)
            .initial_state(vec![Values::Scalar(0.4), Values::Scalar(0.7)])
            .build()
            .unwrap();
        let lref = pop.reference_lengths()[0];
        let mut proto = Protocol::new(
            0.001,
            1e-3,
            Path::Constant { value: lref },
            Path::Constant { value: 0.4 },
        );
        proto.record = Record {
            channels: vec!["activation".into(), "norm_tendon_force".into()],
            every: 1,
        };
        // one f32 rounding of the given value (2^-24 relative, 6e-8): a
        // statement, not 3x the measured (AMD EPYC, 907e87c: 0 on cpu-f64;
        // 1.5e-8 and 1.7e-8 relative on the f32 paths, which round to nearest)
        let one_rounding = 6e-8;
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            check(
                &format!("{name} rigid {rigid}: a(0)"),
                traj(&r, "activation", 0, 0),
                0.4,
                one_rounding,
                0.0,
            );
            let ft0 = traj(&r, "norm_tendon_force", 0, 0);
            if rigid < 0.5 {
                check(&format!("{name}: f_T(0)"), ft0, 0.7, one_rounding, 0.0);
            } else {
                assert!(
                    (ft0 - 0.7).abs() > 0.05,
                    "{name}: the rigid tendon took the given f_T {ft0}"
                );
            }
        });
    }
}

/// Concentric contraction of a rigid-tendon, unpennated muscle at constant
/// speed: the force is `F_max (a f_L(l̃) f_V(ṽ) + f_P(l̃))` with the fiber
/// length and velocity of the ramp.
#[test]
fn rigid_concentric_ramp_follows_the_curves() {
    let pop = Population::builder(M, 1)
        .set("rigid_tendon", 1.0)
        .set("alpha_opt", 0.0)
        .build()
        .unwrap();
    // fiber from 1.2 l_opt, shortening at 0.3 v_max l_opt = 0.3 m/s
    let rate = -0.3;
    let mut proto = Protocol::new(
        0.5,
        1e-3,
        Path::Ramp {
            start_value: 0.2 + 0.12,
            rate,
            t0: 0.4,
            t1: 0.5,
        },
        Path::Constant { value: 1.0 },
    );
    proto.record = Record {
        channels: vec!["force".into(), "l_fiber".into(), "v_fiber".into()],
        every: 10,
    };
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let (rel, eps) = tol(name);
        let times = r.trajectories.as_ref().unwrap().times.clone();
        for (k, &t) in times.iter().enumerate() {
            if !(t > 0.405 && t < 0.495) {
                continue;
            }
            let l = (0.12 + rate * (t - 0.4)) / 0.1;
            let v = rate / 1.0;
            let want = 1000.0 * (fl_ref(l, 1.0) * fv_ref(v) + fp_ref(l, 0.6));
            check(
                &format!("{name} t {t}: force"),
                traj(&r, "force", k, 0),
                want,
                rel,
                eps * 1000.0,
            );
            check(
                &format!("{name} t {t}: v_fiber"),
                traj(&r, "v_fiber", k, 0),
                rate,
                0.0,
                // measured on AMD EPYC at 907e87c: 0 (cpu-f64; held at
                // 1e-13, 3x of 0 being no bound), 1.8e-8 (f32 paths, 5x)
                if name == "cpu-f64" { 1e-13 } else { 9e-8 },
            );
        }
    });
}

// --------------------------------------------------------------------- parity

/// W1 parity through the shared body, every channel but `v_fiber`, which
/// [`parity_v_fiber`] checks against its own velocity scale.
#[test]
fn parity_degroote2016() {
    let channels: Vec<&str> = ALL_CHANNELS
        .iter()
        .copied()
        .filter(|c| *c != "v_fiber")
        .collect();
    crate::parity::parity_body(M, &channels);
}

/// `v_fiber` of the compliant tendon on W1, cpu-f32 and GPU against cpu-f64,
/// with the absolute part scaled by the muscle's velocity scale `v_max l_opt`
/// (1e-4 of it) rather than by the run's largest velocity: at rest
/// (`a = a_min`) the fiber velocity is `(f_T/cos α − f_P)/(a f_L f_V')`, so an
/// f32 rounding of 1e-7 in that force balance moves it by up to
/// `1e-7/(a_min f_L f_V') ≈ 1e-5 v_max l_opt` (measured: 1.3e-5 on cpu-f32),
/// more than 1e-5 of the run's largest velocity.
#[test]
fn parity_v_fiber() {
    let (pop, mut proto) = workload::w1(M, 300, 600, 11).unwrap();
    proto.record = Record {
        channels: vec!["v_fiber".into()],
        every: 5,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    let vscale: Vec<f64> = (0..pop.len())
        .map(|i| pop.param("v_max").unwrap()[i] * pop.param("l_opt").unwrap()[i])
        .collect();
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        // held at 3x the figures measured per backend against the scalar
        // cpu-f64 path (parity::PARITY_MEASURED; the cpu-f64 leg checks the
        // lanes path); the checks below keep this body's own bounds
        crate::parity::compare_measured("degroote2016 v_fiber", name, &pop, &r, &reference);
        // not 3x: a backstop with a physical scale (see above) behind the 3x
        // bound of compare_measured; measured on AMD EPYC at 907e87c at 0.11
        // of it on the f32 paths (1.1e-5 v_max l_opt), 2.3e-10 on cpu-f64
        let (t, t64) = (
            r.trajectories.as_ref().unwrap(),
            reference.trajectories.as_ref().unwrap(),
        );
        let mut worst: f64 = 0.0;
        for i in 0..pop.len() {
            for k in 0..t.times.len() {
                let (got, want) = (t.get(0, k, i), t64.get(0, k, i));
                worst = worst.max((got - want).abs() / vscale[i]);
                check(
                    &format!("{name} muscle {i} v_fiber[t={:.3}]", t.times[k]),
                    got,
                    want,
                    1e-3,
                    1e-4 * vscale[i],
                );
            }
        }
        eprintln!("degroote2016 v_fiber on {name}: worst |dv|/(v_max l_opt) = {worst:e}");
    });
}

/// The rigid tendon on W1 (the shared parity body runs the default, compliant
/// tendon): cpu-f32 and the GPU against cpu-f64.
#[test]
fn parity_degroote2016_rigid_tendon() {
    let (pop0, mut proto) = workload::w1(M, 200, 600, 12).unwrap();
    // the same spread population with the flag set
    let mut b = Population::builder(M, pop0.len());
    for (k, spec) in M.info().params.iter().enumerate() {
        b = b.set_each(spec.name, pop0.params()[k].clone());
    }
    let pop = b.set("rigid_tendon", 1.0).build().unwrap();
    proto.record = Record {
        channels: ALL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        every: 10,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        // held at 3x the figures measured per backend against the scalar
        // cpu-f64 path (parity::PARITY_MEASURED; the cpu-f64 leg checks the
        // lanes path); the checks below keep this body's own bounds
        crate::parity::compare_measured("degroote2016 rigid", name, &pop, &r, &reference);
        // not 3x: backstops behind the 3x bound of compare_measured; measured
        // on AMD EPYC at 907e87c: peak force at 2.1e-2 of its bound (f32
        // paths; cpu-f64 4e-12), trajectories at 2.3e-3 (cpu-f64 5e-13)
        let t = r.trajectories.as_ref().unwrap();
        let t64 = reference.trajectories.as_ref().unwrap();
        for i in 0..pop.len() {
            assert_eq!(r.status[i], Status::Ok, "{name} muscle {i}");
            let fmax = pop.param("F_max").unwrap()[i];
            check(
                &format!("{name} muscle {i}: peak force"),
                r.summary.peak_force[i],
                reference.summary.peak_force[i],
                1e-4,
                1e-6 * fmax,
            );
            for (c, ch) in t.channels.iter().enumerate() {
                // channels in newtons are scaled by at least F_max (as parity.rs does)
                let floor = if ch.starts_with("force") { fmax } else { 1e-12 };
                let scale = (0..t.times.len())
                    .map(|k| t64.get(c, k, i).abs())
                    .fold(floor, f64::max);
                for k in 0..t.times.len() {
                    check(
                        &format!("{name} muscle {i} {ch}[{k}]"),
                        t.get(c, k, i),
                        t64.get(c, k, i),
                        1e-3,
                        1e-5 * scale,
                    );
                }
            }
        }
    });
}

/// `default_substeps` is converged on W1: cpu-f64 at the default against 4×
/// the default (peak force, impulse and final force).
#[test]
fn substeps_are_converged() {
    let (pop, mut proto) = workload::w1(M, 100, 600, 7).unwrap();
    let d = M.info().default_substeps;
    let base = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    proto.substeps = Some(4 * d);
    let fine = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..pop.len() {
        let fmax = pop.param("F_max").unwrap()[i];
        for (what, a, b) in [
            (
                "peak",
                base.summary.peak_force[i],
                fine.summary.peak_force[i],
            ),
            (
                "final",
                base.summary.final_force[i],
                fine.summary.final_force[i],
            ),
        ] {
            let e = (a - b).abs() / fmax;
            worst = worst.max(e);
            assert!(
                // why not 3x measured: the default-substeps design rule (issue 10), not
                // a measured figure
                e < 1e-5,
                "muscle {i} {what}: {a} at {d} substeps vs {b} at {}",
                4 * d
            );
        }
    }
    eprintln!(
        "degroote2016: worst |F(substeps {d}) - F({})|/F_max = {worst:e}",
        4 * d
    );
}

// ------------------------------------------------------------------ bad input

#[test]
fn bad_parameters_name_muscle_and_field() {
    let n = 6;
    let bad = 4;
    let cases: &[(&str, f64)] = &[
        ("l_slack", 0.0),
        ("l_slack", -0.2),
        ("alpha_opt", -0.1),
        ("alpha_opt", 1.6),
        ("v_max", 0.0),
        ("tau_act", 0.0),
        ("tau_deact", -1.0),
        ("e0_T", 0.0),
        ("e0_M", 0.0),
        ("fl_width", 0.4),
        ("fiber_damping", -0.1),
        ("b_act", 0.0),
        ("rigid_tendon", -1.0),
        ("rigid_tendon", 2.5),
        ("a_min", 1.0),
        ("a_min", -0.01),
    ];
    let info = M.info();
    let mut all: Vec<(&str, f64)> = cases.to_vec();
    for spec in info.params {
        all.push((spec.name, f64::NAN));
        all.push((spec.name, f64::INFINITY));
    }
    for (name, value) in all {
        let spec = &info.params[idx(name)];
        let mut v = vec![spec.default; n];
        v[bad] = value;
        let r = Population::builder(M, n).set_each(name, v).build();
        match r {
            Err(Error::InvalidField { muscle, field, .. }) => {
                assert_eq!(muscle, bad, "{name} = {value}");
                assert_eq!(field, name, "{name} = {value}");
            }
            other => panic!("{name} = {value}: expected InvalidField, got {other:?}"),
        }
    }
    // and a bad initial state names the state
    let r = Population::builder(M, n)
        .initial_state(vec![
            Values::Scalar(0.1),
            Values::PerMuscle({
                let mut v = vec![0.2; n];
                v[bad] = f64::NAN;
                v
            }),
        ])
        .build();
    match r {
        Err(Error::InvalidField { muscle, field, .. }) => {
            assert_eq!(muscle, bad);
            assert_eq!(field, "initial_state.norm_tendon_force");
        }
        other => panic!("initial state NaN: expected InvalidField, got {other:?}"),
    }
}

/// Lengths far outside the working range (slack MT, fiber beyond 1.8 l_opt,
/// fast stretch) and zero minimum activation stay finite: the bounds hold.
#[test]
fn extreme_inputs_stay_finite() {
    let n = 6;
    let pop = Population::builder(M, n)
        .set_each("a_min", vec![0.0, 0.01, 0.0, 0.01, 0.01, 0.0])
        .set_each("rigid_tendon", vec![0.0, 0.0, 1.0, 0.0, 1.0, 0.0])
        .set_each("alpha_opt", vec![0.1, 1.4, 0.1, 0.1, 1.4, 0.0])
        .build()
        .unwrap();
    let lengths = vec![
        Path::Constant { value: 0.05 },
        Path::Constant { value: 0.21 },
        Path::Constant { value: 0.6 },
        Path::Sine {
            offset: 0.3,
            amplitude: 0.08,
            frequency: 20.0,
            phase: 0.0,
        },
        Path::Constant { value: 0.201 },
        Path::Constant { value: 0.5 },
    ];
    let mut proto = Protocol::new(
        0.3,
        1e-3,
        Path::Constant { value: 0.3 },
        Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.05,
            t_off: 0.15,
        },
    );
    proto.length = PathSet::PerMuscle(lengths);
    proto.record = Record {
        channels: ALL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        every: 5,
    };
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        for i in 0..n {
            assert_eq!(r.status[i], Status::Ok, "{name} muscle {i}");
            for c in 0..t.channels.len() {
                for k in 0..t.times.len() {
                    let v = t.get(c, k, i);
                    assert!(
                        v.is_finite(),
                        "{name} muscle {i} {}[{k}] = {v}",
                        t.channels[c]
                    );
                }
            }
            let f = r.summary.peak_force[i];
            assert!(
                (0.0..=5.0 * 1000.0 + 1e-6).contains(&f) || f.abs() < 1e-9,
                "{name} muscle {i}: peak force {f}"
            );
        }
    });
}

/// Issue 10, item 4: a muscle whose velocity solve sits on its bound is
/// reported (`Summary::clamped_steps`), never silent. Started at full
/// activation with the tendon force 3 F_max, more than the fiber can hold
/// at any ṽ ≤ 1 (`f_V(1) ≈ 1.79`), the fiber lengthens at +v_max until the
/// tendon force falls to what it can hold, (3 − 1.8)/(kT (3 + c3) v_max
/// l_opt/l_slack) ≈ 2 ms: a few clamped steps, then none. The same muscle
/// from its equilibrium, and at rest with `a_min = 0` (from a = 0.01 near
/// its equilibrium, a falling to ≈ 1e-9 in 0.3 s: the low-activation regime
/// of the damping floor), has none.
#[test]
fn velocity_clamp_is_counted() {
    let run = |given: Option<(f64, f64)>, a_min: f64, u: f64, t_end: f64| {
        let mut b = Population::builder(M, 1).set("a_min", a_min);
        if let Some((a, ft)) = given {
            b = b.initial_state(vec![Values::Scalar(a), Values::Scalar(ft)]);
        }
        let pop = b.build().unwrap();
        let lref = pop.reference_lengths()[0];
        let proto = Protocol::new(
            t_end,
            1e-3,
            Path::Constant { value: lref },
            Path::Constant { value: u },
        );
        (pop, proto)
    };
    let cases = [
        (
            "overloaded start",
            run(Some((1.0, 3.0)), 0.01, 1.0, 0.1),
            1u32,
            10u32,
        ),
        ("equilibrium start", run(None, 0.01, 1.0, 0.1), 0, 0),
        (
            "rest, a_min 0",
            run(Some((0.01, 0.025)), 0.0, 0.0, 0.3),
            0,
            0,
        ),
    ];
    each_backend(|name, b| {
        for (what, (pop, proto), lo, hi) in &cases {
            let r = b.run(pop, proto).unwrap();
            let c = r.summary.clamped_steps[0];
            assert!(
                (*lo..=*hi).contains(&c),
                "{name} {what}: {c} clamped steps, expected {lo}..={hi}"
            );
            assert_eq!(
                r.summary.clamped_muscles(),
                (c > 0) as usize,
                "{name} {what}"
            );
        }
    });
}
