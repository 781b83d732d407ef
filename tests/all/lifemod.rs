//! LifeMOD muscles (seed 004, docs/models/lifemod.md): curve values at their break
//! points from the equations, continuity (proptest), closed-form forces,
//! the Deng pole flagged, PID tracking and anti-windup, parity on the three
//! backends, and bad input for every new field.

use crate::common::*;
use crate::parity::parity_body;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::models::lifemod_common::*;
use hillbatch::protocol::{Load, LoadSet};
use hillbatch::{
    Error, Integrator, ModelId, Path, PathSet, Population, Protocol, Record, Results, Status,
};
use proptest::prelude::*;

const HILL: ModelId = ModelId::LifemodHill;
const PID: ModelId = ModelId::LifemodPid;
const SIMPLE: ModelId = ModelId::LifemodSimple;
/// The bound of [`examples_final_forces_agree_between_gpu_and_cpu_f64`].
/// Measured on AMD EPYC at 907e87c: 4.9e-6 (the PID example; the EMG one
/// 3.9e-7), held at 3x.
const EXAMPLES_GPU_TOL: f64 = 1.5e-5;

fn defaults(m: ModelId) -> Vec<f64> {
    m.info().defaults()
}

fn idx(m: ModelId, name: &str) -> usize {
    m.info().param_index(name).unwrap()
}

fn curve(m: ModelId, name: &str, x: f64, p: &[f64]) -> f64 {
    let cv = hillbatch::model::Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: 0,
            off: 0,
            len: 0,
            value: 0.0,
        }; hillbatch::model::MAX_CURVE_SLOTS],
        tables: &[],
    };
    m.curve(name, x, p, &cv).unwrap()
}

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * want.abs().max(1.0),
        "{what}: got {got}, want {want} (tol {tol:e})"
    );
}

// ------------------------------------------------------------------ curves

#[test]
fn force_length_breakpoints() {
    let p = defaults(HILL);
    let s_k = p[idx(HILL, "S_k")];
    close(
        "f_L(1)",
        curve(HILL, "active-force-length", 1.0, &p),
        1.0,
        1e-15,
    );
    // one width either side: exp(-1)
    for x in [1.0 - s_k, 1.0 + s_k] {
        close(
            &format!("f_L({x})"),
            curve(HILL, "active-force-length", x, &p),
            (-1.0f64).exp(),
            1e-14,
        );
    }
    // symmetric about 1
    close(
        "f_L symmetric",
        curve(HILL, "active-force-length", 0.7, &p),
        curve(HILL, "active-force-length", 1.3, &p),
        1e-14,
    );
}

#[test]
fn force_velocity_breakpoints_figure_5() {
    // seed 004 figure 5: CE_sh = 0.5, CE_shl = 0.075, CE_ml = 1.5
    let mut p = defaults(HILL);
    let (sh, shl, ml) = (0.5, 0.075, 1.5);
    p[idx(HILL, "CE_sh")] = sh;
    p[idx(HILL, "CE_shl")] = shl;
    p[idx(HILL, "CE_ml")] = ml;
    let f = |v: f64| curve(HILL, "force-velocity", v, &p);
    close("f_H(0)", f(0.0), 1.0, 1e-15);
    close("f_H(-1)", f(-1.0), 0.0, 1e-15);
    close("f_H(-2)", f(-2.0), 0.0, 1e-15);
    // (1 + v)/(1 - v/CE_sh) at v = -0.5: 0.5/2
    close("f_H(-0.5)", f(-0.5), 0.25, 1e-14);
    // (1 + v CE_ml/CE_shl)/(1 + v/CE_shl) at v = CE_shl: (1 + CE_ml)/2
    close("f_H(CE_shl)", f(shl), (1.0 + ml) / 2.0, 1e-14);
    // fast lengthening tends to CE_ml
    close("f_H(1e6)", f(1e6), ml, 1e-6);
    // continuous at 0; one-sided slopes 1 + 1/CE_sh and (CE_ml - 1)/CE_shl
    let h = 1e-7;
    close("f_H(0-)", f(-1e-12), 1.0, 1e-11);
    close("f_H(0+)", f(1e-12), 1.0, 1e-10);
    close("slope at 0-", (f(0.0) - f(-h)) / h, 1.0 + 1.0 / sh, 1e-5);
    close("slope at 0+", (f(h) - f(0.0)) / h, (ml - 1.0) / shl, 1e-5);
    // continuous at -1 (value 0 on both sides)
    assert!(f(-1.0 + 1e-9).abs() < 1e-8, "f_H(-1+) = {}", f(-1.0 + 1e-9));
}

#[test]
fn passive_law_breakpoints() {
    let p = defaults(HILL);
    let (k, asym) = (p[idx(HILL, "k")], p[idx(HILL, "asym")]);
    let s = |e: f64| curve(HILL, "passive-stress-strain", e, &p);
    close("sigma(0)", s(0.0), 0.0, 1e-15);
    close("sigma(-0.1)", s(-0.1), 0.0, 1e-15);
    // eps = asym/2: k (asym/2)/(1/2) = k asym
    close("sigma(asym/2)", s(asym / 2.0), k * asym, 1e-13);
    // approaching the pole: k asym (1 - d)/d grows without bound
    for d in [1e-2, 1e-4, 1e-6] {
        let e = asym * (1.0 - d);
        close(
            &format!("sigma(asym(1-{d}))"),
            s(e),
            k * asym * (1.0 - d) / d,
            1e-8,
        );
    }
    // at and beyond the pole the curve is undefined (NaN, and the CLI says so)
    assert!(s(asym).is_nan() && s(2.0 * asym).is_nan());
    // passive-force-length: F_PE/F_max at l_r, eps from l_free = l_rest S_free/S_rest
    let l_ref = p[idx(HILL, "l_rest")] * p[idx(HILL, "S_ref")] / p[idx(HILL, "S_rest")];
    let l_free = p[idx(HILL, "l_rest")] * p[idx(HILL, "S_free")] / p[idx(HILL, "S_rest")];
    let lr = 1.1;
    let eps = (lr * l_ref - l_free) / l_free;
    let want = k * eps / (1.0 - eps / asym) / p[idx(HILL, "sigma_max")];
    close(
        "F_PE/F_max(1.1)",
        curve(HILL, "passive-force-length", lr, &p),
        want,
        1e-12,
    );
}

#[test]
fn simple_force_activation_curve() {
    let mut p = defaults(SIMPLE);
    p[idx(SIMPLE, "tone")] = 1.5;
    p[idx(SIMPLE, "preload")] = 25.0;
    let f_max = p[idx(SIMPLE, "sigma_max")] * p[idx(SIMPLE, "pCSA")];
    for a in [0.0, 0.3, 1.0] {
        close(
            &format!("F/F_max({a})"),
            curve(SIMPLE, "force-activation", a, &p),
            (a * f_max * 1.5 + 25.0) / f_max,
            1e-14,
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// f_H is continuous (Lipschitz with its largest slope) and non-decreasing.
    #[test]
    fn f_h_continuous_and_monotone(v in -1.5f64..2.0, dv in 0.0f64..1e-3,
        sh in 0.05f64..2.0, shl in 0.01f64..1.0, ml in 1.0f64..3.0) {
        let a = lifemod_f_h(v, sh, shl, ml);
        let b = lifemod_f_h(v + dv, sh, shl, ml);
        let lip = (1.0 + 1.0 / sh).max((ml - 1.0) / shl).max(1.0);
        prop_assert!(b >= a - 1e-12, "f_H({v}) = {a} > f_H({}) = {b}", v + dv);
        prop_assert!((b - a) <= lip * dv + 1e-12, "jump {} over {dv}", b - a);
        prop_assert!((0.0..=ml + 1e-12).contains(&a));
    }

    /// f_L is continuous (slope bounded by sqrt(2/e)/S_k) and in (0, 1].
    #[test]
    fn f_l_continuous_and_bounded(x in 0.0f64..3.0, dx in 0.0f64..1e-3, s_k in 0.05f64..2.0) {
        let a = lifemod_f_l(x, s_k);
        let b = lifemod_f_l(x + dx, s_k);
        let lip = (2.0f64 / std::f64::consts::E).sqrt() / s_k;
        prop_assert!((b - a).abs() <= lip * dx + 1e-12);
        prop_assert!((0.0..=1.0).contains(&a));
    }

    /// The passive stress is continuous at 0 and non-decreasing below the pole.
    #[test]
    fn passive_continuous_and_monotone(f in 0.0f64..0.99, df in 0.0f64..1e-3,
        k in 1.0f64..1e6, asym in 0.05f64..3.0) {
        let e = f * asym;
        let a = lifemod_passive_stress(e, k, asym);
        let b = lifemod_passive_stress((e + df * asym).min(0.999 * asym), k, asym);
        prop_assert!(b >= a);
        prop_assert!(a.is_finite() && a >= 0.0);
        // continuity at 0 from both sides
        prop_assert!(lifemod_passive_stress(-df, k, asym) == 0.0);
        prop_assert!(lifemod_passive_stress(df * 1e-6, k, asym) <= 2.0 * k * df * 1e-6 + 1e-300);
    }
}

// ------------------------------------------------------------------ closed forms

fn run(b: &mut dyn Backend, pop: &Population, proto: &Protocol) -> Results {
    b.run(pop, proto).unwrap()
}

fn record(channels: &[&str], every: u32) -> Record {
    Record {
        channels: channels.iter().map(|s| s.to_string()).collect(),
        every,
    }
}

/// The open-loop Hill force from the seed's equations, written out here.
fn hill_reference(p: &[f64], l: f64, v: f64, a: f64) -> f64 {
    let g = |n: &str| p[idx(HILL, n)];
    let f_max = g("sigma_max") * g("pCSA");
    let l_ref = g("l_rest") * g("S_ref") / g("S_rest");
    let l_free = g("l_rest") * g("S_free") / g("S_rest");
    let f_l = (-((l / l_ref - 1.0) / g("S_k")).powi(2)).exp();
    let vr = v / g("V_max");
    let f_h = if vr < -1.0 {
        0.0
    } else if vr <= 0.0 {
        (1.0 + vr) / (1.0 - vr / g("CE_sh"))
    } else {
        (1.0 + vr * g("CE_ml") / g("CE_shl")) / (1.0 + vr / g("CE_shl"))
    };
    let eps = (l - l_free) / l_free;
    let sigma = if eps > 0.0 {
        g("k") * eps / (1.0 - eps / g("asym"))
    } else {
        0.0
    };
    g("tone") * (a * f_max * f_h * f_l + sigma * g("pCSA"))
}

#[test]
fn hill_force_matches_the_equations_on_every_backend() {
    // three muscles: isometric, shortening and lengthening ramps at 0.3 A
    let pop = Population::builder(HILL, 3)
        .set("tone", 1.2)
        .build()
        .unwrap();
    let p = pop.muscle_params(0);
    let l0 = 0.104;
    let rates = [0.0, -0.3, 0.05];
    let proto = Protocol {
        duration: 0.05,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::PerMuscle(
            rates
                .iter()
                .map(|&r| Path::Ramp {
                    start_value: l0,
                    rate: r,
                    t0: 0.0,
                    t1: 0.1,
                })
                .collect(),
        ),
        drive: PathSet::Shared(Path::Constant { value: 0.3 }),
        record: record(&["force", "force_ce", "force_pe", "f_h"], 10),
        load: None,
    };
    each_backend(|name, b| {
        let r = run(b, &pop, &proto);
        let t = r.trajectories.as_ref().unwrap();
        let tol = if name == "cpu-f64" { 1e-12 } else { 2e-5 };
        for (i, &rate) in rates.iter().enumerate() {
            for k in 1..t.times.len() {
                let l = l0 + rate * t.times[k];
                let want = hill_reference(&p, l, rate, 0.3);
                close(
                    &format!("{name} muscle {i} t={}", t.times[k]),
                    t.get(0, k, i),
                    want,
                    tol,
                );
                close(
                    &format!("{name} parts {i}"),
                    t.get(1, k, i) + t.get(2, k, i),
                    t.get(0, k, i),
                    tol,
                );
            }
        }
    });
}

#[test]
fn simple_force_matches_the_equation_on_every_backend() {
    let pop = Population::builder(SIMPLE, 2)
        .set_each("tone", vec![0.5, 2.0])
        .set_each("preload", vec![0.0, 12.5])
        .build()
        .unwrap();
    let drive = Path::Table {
        t: vec![0.0, 0.02, 0.04],
        values: vec![0.0, 1.0, 0.25],
        interpolation: Default::default(),
    };
    let mut proto = Protocol::new(0.04, 1e-3, Path::Constant { value: 0.1 }, drive.clone());
    proto.record = record(&["force", "activation"], 1);
    let f_max = 0.5e6 * 5.0e-4;
    each_backend(|name, b| {
        let r = run(b, &pop, &proto);
        let t = r.trajectories.as_ref().unwrap();
        for k in 0..t.times.len() {
            let tt = t.times[k];
            let a = if tt <= 0.02 {
                tt / 0.02
            } else {
                1.0 - 0.75 * (tt - 0.02) / 0.02
            };
            for (i, (tone, pre)) in [(0.5, 0.0), (2.0, 12.5)].into_iter().enumerate() {
                close(
                    &format!("{name} muscle {i} t={tt}"),
                    t.get(0, k, i),
                    a * f_max * tone + pre,
                    1e-5,
                );
            }
        }
    });
}

// ------------------------------------------------------------------ the Deng pole

#[test]
fn deng_pole_is_flagged_and_the_batch_runs_on() {
    // l_free = l_rest S_free/S_rest; the pole at l = l_free (1 + asym)
    let n = 5;
    let pop = Population::builder(HILL, n).build().unwrap();
    let p = pop.muscle_params(0);
    let g = |s: &str| p[idx(HILL, s)];
    let l_free = g("l_rest") * g("S_free") / g("S_rest");
    let l_pole = l_free * (1.0 + g("asym"));
    let l0 = 0.104;
    // muscle 1 is stretched through the pole at t = 0.02 s, muscle 3 starts beyond it
    let rate = (l_pole - l0) / 0.02;
    let mut lengths = vec![Path::Constant { value: l0 }; n];
    lengths[1] = Path::Ramp {
        start_value: l0,
        rate,
        t0: 0.0,
        t1: 1.0,
    };
    lengths[3] = Path::Constant {
        value: 1.1 * l_pole,
    };
    let proto = Protocol {
        duration: 0.05,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::PerMuscle(lengths),
        drive: PathSet::Shared(Path::Constant { value: 0.5 }),
        record: record(&["force", "force_pe", "strain"], 1),
        load: None,
    };
    each_backend(|name, b| {
        let r = run(b, &pop, &proto);
        for i in [0, 2, 4] {
            assert_eq!(r.status[i], Status::Ok, "{name}: muscle {i}");
            close(
                &format!("{name}: muscle {i} final force"),
                r.summary.final_force[i],
                hill_reference(&p, l0, 0.0, 0.5),
                2e-5,
            );
        }
        match r.status[1] {
            // the pole is crossed between steps 19 and 21 (f32 rounding of the ramp)
            Status::Diverged { step } => {
                assert!(
                    (19..=21).contains(&step),
                    "{name}: muscle 1 flagged at step {step}"
                )
            }
            s => panic!("{name}: muscle 1 crossed the pole but has status {s:?}"),
        }
        assert!(
            matches!(r.status[3], Status::Diverged { step: 0 }),
            "{name}: muscle 3 starts beyond the pole: {:?}",
            r.status[3]
        );
        let t = r.trajectories.as_ref().unwrap();
        for c in 0..t.channels.len() {
            for k in 0..t.times.len() {
                for i in 0..n {
                    assert!(
                        t.get(c, k, i).is_finite(),
                        "{name}: {}[{k}] of muscle {i} = {}",
                        t.channels[c],
                        t.get(c, k, i)
                    );
                }
            }
        }
        // the flagged muscle keeps its last good values, below the pole
        let last = t.times.len() - 1;
        assert!(
            t.get(2, last, 1) < g("asym"),
            "{name}: frozen strain {}",
            t.get(2, last, 1)
        );
        assert!(r.summary.peak_force[1].is_finite() && r.summary.impulse[1].is_finite());
    });
}

// ------------------------------------------------------------------ PID

/// A hanging mass (gravity stretches the muscle) under the PID muscle.
fn pid_protocol(mass: f64, before: f64, after: f64, duration: f64) -> Protocol {
    Protocol {
        duration,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Constant { value: before }),
        drive: PathSet::Shared(Path::Step {
            before,
            after,
            t0: 1.0,
        }),
        record: record(
            &[
                "error",
                "activation",
                "force",
                "force_cap",
                "command",
                "integral",
            ],
            1,
        ),
        load: Some(LoadSet::Shared(Load {
            mass,
            x0: before,
            v0: 0.0,
            force: 0.0,
            force_after: None,
            t_step: 0.0,
            gravity: 9.81,
            stiffness: 0.0,
            rest: 0.0,
            damping: 0.0,
        })),
    }
}

fn series(r: &Results, ch: &str, i: usize) -> Vec<f64> {
    let t = r.trajectories.as_ref().unwrap();
    let c = t.channels.iter().position(|x| x == ch).unwrap();
    (0..t.times.len()).map(|k| t.get(c, k, i)).collect()
}

#[test]
fn pid_tracks_a_step_in_target_length() {
    let pop = Population::builder(PID, 1).build().unwrap();
    let proto = pid_protocol(5.0, 0.105, 0.100, 3.0);
    each_backend(|name, b| {
        let r = run(b, &pop, &proto);
        assert_eq!(r.status[0], Status::Ok, "{name}");
        let e = series(&r, "error", 0);
        let (a, f, cap) = (
            series(&r, "activation", 0),
            series(&r, "force", 0),
            series(&r, "force_cap", 0),
        );
        // error just after the step: the full 5 mm; at the end: tracked
        let e_start = e[1001];
        let e_end = e[e.len() - 1];
        assert!(
            (e_start - 0.005).abs() < 5e-4,
            "{name}: e after the step {e_start}"
        );
        eprintln!("{name}: PID error {e_start:.3e} m after the step, {e_end:.3e} m at 3 s");
        assert!(
            e_end.abs() < 0.01 * e_start.abs(),
            "{name}: |e_end| = {e_end:e} not << e_start = {e_start:e}"
        );
        // held weight: the force equals m g at the end
        close(
            &format!("{name}: final force"),
            f[f.len() - 1],
            5.0 * 9.81,
            1e-3,
        );
        for k in 0..e.len() {
            assert!((0.0..=1.0).contains(&a[k]), "{name}: A[{k}] = {}", a[k]);
            assert!(
                f[k] <= cap[k] * (1.0 + 1e-6),
                "{name}: force {} > cap {}",
                f[k],
                cap[k]
            );
        }
    });
}

/// Overshoot below the target after a saturating step, and whether the
/// command saturated at all.
fn overshoot(windup: f64) -> (f64, bool, f64) {
    let pop = Population::builder(PID, 1)
        .set("windup", windup)
        .build()
        .unwrap();
    let proto = pid_protocol(15.0, 0.11, 0.09, 3.0);
    let r = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    assert_eq!(r.status[0], Status::Ok);
    let e = series(&r, "error", 0);
    let u = series(&r, "command", 0);
    let after = &e[1001..];
    let min_e = after.iter().cloned().fold(f64::INFINITY, f64::min);
    let saturated = u[1001..].iter().any(|&x| x > 1.0);
    (-min_e, saturated, e[e.len() - 1])
}

#[test]
fn anti_windup_reduces_overshoot_after_saturation() {
    let (with_aw, sat_a, end_a) = overshoot(0.0);
    let (without, sat_b, end_b) = overshoot(1.0);
    eprintln!(
        "anti-windup: overshoot {:.3} mm with, {:.3} mm without; final error {end_a:.1e} m, {end_b:.1e} m",
        with_aw * 1e3,
        without * 1e3
    );
    assert!(sat_a && sat_b, "the step must saturate the command");
    assert!(
        with_aw < 0.5 * without,
        "overshoot with anti-windup {with_aw:e} m is not well below without {without:e} m"
    );
    // both still track in the end
    assert!(
        end_a.abs() < 1e-4 && end_b.abs() < 1e-3,
        "{end_a:e} {end_b:e}"
    );
}

#[test]
fn pid_needs_a_load_and_a_positive_target() {
    let pop = Population::builder(PID, 4).build().unwrap();
    let mut proto = pid_protocol(5.0, 0.105, 0.1, 0.01);
    proto.load = None;
    let e = CpuBackend::<f64>::new().run(&pop, &proto).unwrap_err();
    assert!(
        e.to_string().contains("protocol.load") && e.to_string().contains("lifemod-pid"),
        "{e}"
    );
    let mut proto = pid_protocol(5.0, 0.105, 0.1, 0.01);
    proto.drive = PathSet::Shared(Path::Constant { value: -0.1 });
    let e = CpuBackend::<f64>::new().run(&pop, &proto).unwrap_err();
    assert!(e.to_string().contains("protocol.drive"), "{e}");
    let mut targets = vec![Path::Constant { value: 0.1 }; 4];
    targets[2] = Path::Constant { value: 0.0 };
    proto.drive = PathSet::PerMuscle(targets);
    let e = CpuBackend::<f64>::new().run(&pop, &proto).unwrap_err();
    match e {
        Error::InvalidField { muscle, field, .. } => {
            assert_eq!((muscle, field.as_str()), (2, "protocol.drive"))
        }
        other => panic!("expected InvalidField, got {other:?}"),
    }
    // target lengths above 1 m are fine (not an activation in [0, 1])
    let mut proto = pid_protocol(5.0, 1.5, 1.5, 0.01);
    proto.record.channels.clear();
    let pop = Population::builder(PID, 1)
        .set("l_rest", 1.5)
        .build()
        .unwrap();
    assert!(CpuBackend::<f64>::new().run(&pop, &proto).is_ok());
}

// ------------------------------------------------------------------ parity

#[test]
fn parity_lifemod_simple() {
    parity_body(SIMPLE, &["force", "activation", "f_max"]);
}

#[test]
fn parity_lifemod_hill() {
    parity_body(
        HILL,
        &["force", "force_ce", "force_pe", "f_l", "f_h", "strain"],
    );
}

/// Tolerances of [`parity_lifemod_pid`]: ((rel, share of F_max) of the
/// summaries, (rel, share of scale) of the trajectories) per backend.
/// Measured on AMD EPYC at 907e87c as the worst share of the former bounds
/// (1e-4, 1e-6) and (1e-3, 1e-5): 8.3e-2 and 1.3e-1 (the activation,
/// 3.2e-5) on the f32 paths, held at 5x (another CPU's lanes or GPU may
/// round differently); the cpu-f64 lanes path against the scalar one 0 and
/// 6.7e-13 (about 7e-16 relative), where 3x is no bound: cpu-f64 has a
/// floor of 1e-13 (another libm or compiler could decide).
fn pid_tol(backend: &str) -> ((f64, f64), (f64, f64)) {
    if backend == "cpu-f64" {
        ((1e-13, 1e-15), (1e-13, 1e-15))
    } else {
        ((4.2e-5, 4.2e-7), (6.4e-4, 6.4e-6))
    }
}

#[test]
fn parity_lifemod_pid() {
    // 48 muscles on different masses and steps, spread parameters; rtol 1e-3,
    // atol 1e-5 of the channel's scale (see below); summaries rtol 1e-4, atol 1e-6 F_max
    let n = 48;
    let pop = Population::builder(PID, n).spread(0.2, 7).build().unwrap();
    let f_max: Vec<f64> = (0..n)
        .map(|i| {
            let p = pop.muscle_params(i);
            p[idx(PID, "sigma_max")] * p[idx(PID, "pCSA")]
        })
        .collect();
    let lref = pop.reference_lengths();
    let loads: Vec<Load> = (0..n)
        .map(|i| Load {
            mass: 2.0 + 0.1 * i as f64,
            x0: lref[i],
            v0: 0.0,
            force: 0.0,
            force_after: None,
            t_step: 0.0,
            gravity: 9.81,
            stiffness: 0.0,
            rest: 0.0,
            damping: 5.0,
        })
        .collect();
    let drive = PathSet::PerMuscle(
        (0..n)
            .map(|i| Path::Step {
                before: lref[i],
                after: lref[i] * (0.97 + 0.001 * i as f64),
                t0: 0.3,
            })
            .collect(),
    );
    let proto = Protocol {
        duration: 0.8,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Constant { value: 0.1 }),
        drive,
        record: record(&["force", "activation", "error", "integral", "length"], 10),
        load: Some(LoadSet::PerMuscle(loads)),
    };
    // the scalar cpu-f64 path, so the cpu-f64 leg (lanes) compares two paths
    let reference = parity_reference().run(&pop, &proto).unwrap();
    assert!(reference.status.iter().all(|s| *s == Status::Ok));
    // (rel, share of F_max) of the summaries, (rel, share of scale) of the
    // trajectories: see PID_TOL
    each_backend(|name, b| {
        let ((s_rel, s_abs), (t_rel, t_abs)) = pid_tol(name);
        let mut worst = [0.0f64; 2];
        let r = run(b, &pop, &proto);
        let (t, t64) = (
            r.trajectories.as_ref().unwrap(),
            reference.trajectories.as_ref().unwrap(),
        );
        for i in 0..n {
            assert_eq!(r.status[i], Status::Ok, "{name}: muscle {i}");
            for (what, got, want) in [
                (
                    "peak_force",
                    r.summary.peak_force[i],
                    reference.summary.peak_force[i],
                ),
                (
                    "final_force",
                    r.summary.final_force[i],
                    reference.summary.final_force[i],
                ),
            ] {
                let bound = s_rel * want.abs() + s_abs * f_max[i];
                worst[0] = worst[0].max((got - want).abs() / bound);
                assert!(
                    (got - want).abs() <= bound,
                    "{name}: {what} of muscle {i}: got {got}, cpu-f64 {want}"
                );
            }
            for c in 0..t.channels.len() {
                let ch_max = (0..t.times.len())
                    .map(|k| t64.get(c, k, i).abs())
                    .fold(1e-12, f64::max);
                // absolute scale: F_max for the force; l_ref for the length and the
                // error (a difference of two ~l_ref lengths, which f32 resolves to
                // ~1e-7 l_ref); l_ref x 10 ms for the integral of the error
                let scale = match t.channels[c].as_str() {
                    "force" => ch_max.max(f_max[i]),
                    "error" | "length" => ch_max.max(lref[i]),
                    "integral" => ch_max.max(lref[i] * 0.01),
                    _ => ch_max,
                };
                for k in 0..t.times.len() {
                    let (got, want) = (t.get(c, k, i), t64.get(c, k, i));
                    let bound = t_rel * want.abs() + t_abs * scale;
                    worst[1] = worst[1].max((got - want).abs() / bound);
                    assert!(
                        (got - want).abs() <= bound,
                        "{name}: {}[t={}] of muscle {i}: got {got}, cpu-f64 {want}",
                        t.channels[c],
                        t.times[k]
                    );
                }
            }
        }
        println!("parity_lifemod_pid {name}: worst share of the bound: summaries {:.2e}, trajectories {:.2e}", worst[0], worst[1]);
    });
}

// ------------------------------------------------------------------ bad input

fn expect_field(what: &str, r: hillbatch::Result<Population>, m: usize, field: &str) {
    match r {
        Err(Error::InvalidField {
            muscle, field: f, ..
        }) => {
            assert_eq!((muscle, f.as_str()), (m, field), "{what}");
        }
        other => panic!("{what}: expected InvalidField for muscle {m}, {field}; got {other:?}"),
    }
}

#[test]
fn bad_values_of_every_new_field_name_muscle_and_field() {
    let n = 4;
    let bad = 2;
    for model in [SIMPLE, HILL, PID] {
        for spec in model.info().params {
            // not finite, negative, and beyond each bound
            let mut values = vec![f64::NAN, f64::INFINITY, -1.0, spec.max * 2.0 + 1.0];
            if spec.nonzero {
                values.push(0.0);
            }
            for v in values {
                if v >= spec.min && v <= spec.max && !(spec.nonzero && v == 0.0) {
                    continue;
                }
                let mut col = vec![spec.default; n];
                col[bad] = v;
                let r = Population::builder(model, n)
                    .set_each(spec.name, col)
                    .build();
                expect_field(&format!("{model} {} = {v}", spec.name), r, bad, spec.name);
            }
        }
    }
    // out-of-range values with a meaning in the seed
    for (model, name, v) in [
        (HILL, "tone", 2.5),
        (SIMPLE, "tone", 2.01),
        (HILL, "CE_ml", 0.5),
        (PID, "windup", 1.5),
        (SIMPLE, "preload", -10.0),
        (PID, "K_p", -1.0),
    ] {
        let mut col = vec![model.info().params[idx(model, name)].default; n];
        col[bad] = v;
        let r = Population::builder(model, n).set_each(name, col).build();
        expect_field(&format!("{model} {name} = {v}"), r, bad, name);
    }
}

#[test]
fn activation_paths_outside_the_unit_interval_are_rejected() {
    for model in [SIMPLE, HILL] {
        let pop = Population::builder(model, 2).build().unwrap();
        let proto = Protocol::new(
            0.01,
            1e-3,
            Path::Constant { value: 0.1 },
            Path::Constant { value: 1.5 },
        );
        let e = CpuBackend::<f64>::new().run(&pop, &proto).unwrap_err();
        assert!(e.to_string().contains("protocol.drive"), "{model}: {e}");
    }
}

// ------------------------------------------------------------------ spec files

fn example(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

#[test]
fn pid_tracking_example_tracks_its_target() {
    let spec = hillbatch::spec::Spec::from_file(example("lifemod_pid_tracking.toml")).unwrap();
    let r = CpuBackend::<f64>::new()
        .run(&spec.population, &spec.protocol)
        .unwrap();
    let t = r.trajectories.as_ref().unwrap();
    let k_end = t.times.len() - 1;
    // the target: 0.105 m, 0.098 m on [0.8, 2.0) s, 0.105 m again
    for i in 0..r.n {
        assert_eq!(r.status[i], Status::Ok);
        let e = series(&r, "error", i);
        let target = series(&r, "target", i);
        let k15 = t
            .times
            .iter()
            .position(|&x| (x - 1.5).abs() < 1e-9)
            .unwrap();
        close("target at 1.5 s", target[k15], 0.098, 1e-12);
        close("target at 3 s", target[k_end], 0.105, 1e-12);
        // within 5 % of the 7 mm step about 1 s after each step
        let k195 = t
            .times
            .iter()
            .position(|&x| (x - 1.95).abs() < 1e-9)
            .unwrap();
        assert!(
            e[k195].abs() < 3.5e-4,
            "muscle {i}: e(1.95 s) = {}",
            e[k195]
        );
        assert!(e[k_end].abs() < 3.5e-4, "muscle {i}: e(3 s) = {}", e[k_end]);
        // holding 5 kg at the end
        close("final force", r.summary.final_force[i], 5.0 * 9.81, 1e-2);
    }
}

#[test]
fn emg_example_follows_its_activation_table() {
    let spec = hillbatch::spec::Spec::from_file(example("lifemod_openloop_emg.toml")).unwrap();
    let r = CpuBackend::<f64>::new()
        .run(&spec.population, &spec.protocol)
        .unwrap();
    assert!(r.status.iter().all(|s| *s == Status::Ok));
    let t = r.trajectories.as_ref().unwrap();
    // the table's knots: A(0.42) = 0.567, A(1.34) = 0.840
    for (time, want) in [(0.42, 0.567), (1.34, 0.840)] {
        let k = t
            .times
            .iter()
            .position(|&x| (x - time).abs() < 1e-9)
            .unwrap();
        for i in 0..r.n {
            close(
                &format!("A({time})"),
                series(&r, "activation", i)[k],
                want,
                1e-12,
            );
        }
    }
    // the force scales with tone (0.5, 1, 1.5, 2): same length and activation
    let f: Vec<Vec<f64>> = (0..r.n).map(|i| series(&r, "force", i)).collect();
    for k in 0..t.times.len() {
        for (i, tone) in [0.5, 1.0, 1.5, 2.0].into_iter().enumerate() {
            close("force / tone", f[i][k] / tone, f[1][k], 1e-12);
        }
    }
}

/// docs/validation.md ("LifeMOD muscles", Examples): the two LifeMOD examples' final forces
/// agree between gpu and cpu-f64. Relative to each muscle's final cpu-f64
/// force; the bound is EXAMPLES_GPU_TOL (see there for the measured figure).
#[test]
fn examples_final_forces_agree_between_gpu_and_cpu_f64() {
    for name in ["lifemod_pid_tracking.toml", "lifemod_openloop_emg.toml"] {
        let spec = hillbatch::spec::Spec::from_file(example(name)).unwrap();
        let r64 = CpuBackend::<f64>::new()
            .run(&spec.population, &spec.protocol)
            .unwrap();
        assert!(
            r64.status.iter().all(|s| *s == Status::Ok),
            "{name}: cpu-f64"
        );
        with_gpu(|b| {
            let g = b.run(&spec.population, &spec.protocol).unwrap();
            assert!(g.status.iter().all(|s| *s == Status::Ok), "{name}: gpu");
            let mut worst = 0.0f64;
            for i in 0..r64.n {
                let (got, want) = (g.summary.final_force[i], r64.summary.final_force[i]);
                assert!(want.abs() > 1.0, "{name}: muscle {i}: final force {want} N");
                let e = (got - want).abs() / want.abs();
                worst = worst.max(e);
                assert!(
                    e <= EXAMPLES_GPU_TOL,
                    "{name}: muscle {i}: final force gpu {got} vs cpu-f64 {want}: rel {e:e} > {EXAMPLES_GPU_TOL:e}"
                );
            }
            println!("{name}: final force, gpu vs cpu-f64: worst rel {worst:.2e}");
        });
    }
}

#[test]
fn target_length_specs_name_the_missing_or_wrong_table() {
    let base = |drive_table: &str, load: bool| {
        format!(
            "model = \"lifemod-pid\"\nmuscles = 2\n[protocol]\nduration = 0.01\ndt = 0.001\n{}[{drive_table}]\nkind = \"constant\"\nvalue = 0.1\n",
            if load {
                "[protocol.load]\nmass = 1.0\nx0 = 0.1\n"
            } else {
                ""
            }
        )
    };
    assert!(hillbatch::spec::Spec::from_toml_str(&base("protocol.drive", true)).is_ok());
    let e = hillbatch::spec::Spec::from_toml_str(&base("protocol.activation", true)).unwrap_err();
    assert!(
        e.to_string().contains("protocol.activation") && e.to_string().contains("target length"),
        "{e}"
    );
    let e = hillbatch::spec::Spec::from_toml_str(&base("protocol.drive", false)).unwrap_err();
    assert!(e.to_string().contains("protocol.load"), "{e}");
}
