//! Mechanical loads: a point mass on the muscle's free end, with an external
//! force, gravity, a spring and a damper. Closed-form checks, the
//! semi-implicit Euler recurrence, parity and bad input.

use crate::common::*;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::protocol::{Load, LoadSet};
use hillbatch::{
    Integrator, LoadCurve, ModelId, Path, PathSet, Population, Protocol, Record, Status,
};

fn proto(
    duration: f64,
    integrator: Integrator,
    drive: Path,
    load: Load,
    channels: &[&str],
) -> Protocol {
    Protocol {
        duration,
        dt: 1e-3,
        substeps: Some(1),
        integrator,
        length: PathSet::Shared(Path::Constant { value: 0.1 }),
        drive: PathSet::Shared(drive),
        record: Record {
            channels: channels.iter().map(|s| s.to_string()).collect(),
            every: 10,
        },
        load: Some(LoadSet::Shared(load)),
    }
}

/// A muscle that pulls with no force at all (LS-DYNA, activation 0, no
/// passive element): the mass follows the damped spring's closed form.
fn forceless(n: usize) -> Population {
    Population::builder(ModelId::LsdynaMat15, n)
        .curve("fpe", LoadCurve::Named("zero".into()))
        .build()
        .unwrap()
}

#[test]
fn damped_spring_matches_the_closed_form_on_every_backend() {
    let (m, k, c, rest, x0) = (1.0, 1.0e4, 20.0, 0.4, 0.3);
    let load = Load {
        mass: m,
        x0,
        v0: 0.0,
        force: 0.0,
        force_after: None,
        t_step: 0.0,
        gravity: 0.0,
        stiffness: k,
        rest,
        damping: c,
    };
    let p = proto(
        0.5,
        Integrator::Rk4,
        Path::Constant { value: 0.0 },
        load,
        &["length", "velocity"],
    );
    let pop = forceless(3);
    // underdamped: x = rest + A e^{-ζ ω t} (cos ω_d t + ζ/sqrt(1-ζ²) sin ω_d t)
    let w = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    let wd = w * (1.0 - z * z).sqrt();
    let exact = |t: f64| {
        let e = (-z * w * t).exp();
        let x =
            rest + (x0 - rest) * e * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
        let v = -(x0 - rest) * e * (w / (1.0 - z * z).sqrt()) * (wd * t).sin();
        (x, v)
    };
    each_backend(|name, b| {
        let r = b.run(&pop, &p).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        // RK4 at ω h = 0.1: ~1e-6 relative over the run in f64; f32 adds ~1e-6
        let (rtol, atol) = if name == "cpu-f64" {
            (1e-5, 1e-7)
        } else {
            (1e-4, 1e-6)
        };
        for (k_rec, &tk) in t.times.iter().enumerate() {
            let (x, v) = exact(tk);
            let (gx, gv) = (t.get(0, k_rec, 1), t.get(1, k_rec, 1));
            assert!(
                (gx - x).abs() <= atol + rtol * x.abs(),
                "{name}: length at t={tk}: got {gx}, closed form {x}"
            );
            assert!(
                (gv - v).abs() <= 100.0 * atol + rtol * w * (x0 - rest).abs(),
                "{name}: velocity at t={tk}: got {gv}, closed form {v}"
            );
        }
        assert!(r.status.iter().all(|s| *s == Status::Ok));
    });
}

#[test]
fn semi_implicit_euler_is_the_mujoco_recurrence() {
    let (m, k, c, rest, x0, h) = (1.0, 1.0e4, 100.0, 0.4, 0.3, 1e-3);
    let load = Load {
        mass: m,
        x0,
        v0: 0.0,
        force: 5.0,
        force_after: Some(-20.0),
        t_step: 0.2,
        gravity: 9.81,
        stiffness: k,
        rest,
        damping: c,
    };
    let p = Protocol {
        record: Record {
            channels: vec!["length".into(), "velocity".into()],
            every: 1,
        },
        ..proto(
            0.4,
            Integrator::SemiImplicitEuler,
            Path::Constant { value: 0.0 },
            load,
            &[],
        )
    };
    // the recurrence, by hand: v += h a(x, v, t); x += h v
    let (mut x, mut v) = (x0, 0.0);
    let mut want = vec![(x, v)];
    for n in 0..400 {
        let t = n as f64 * h;
        let f = if t >= 0.2 { -20.0 } else { 5.0 };
        let a = (f + m * 9.81 - k * (x - rest) - c * v) / m;
        v += h * a;
        x += h * v;
        want.push((x, v));
    }
    each_backend(|name, b| {
        let r = b.run(&forceless(2), &p).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        let tol = if name == "cpu-f64" { 1e-12 } else { 2e-5 };
        for (n, (wx, wv)) in want.iter().enumerate() {
            let (gx, gv) = (t.get(0, n, 0), t.get(1, n, 0));
            assert!(
                (gx - wx).abs() <= tol * wx.abs() && (gv - wv).abs() <= tol * (1.0 + wv.abs()),
                "{name}: step {n}: got ({gx}, {gv}), recurrence ({wx}, {wv})"
            );
        }
    });
}

/// An activated muscle holding a hanging weight: at rest the muscle force
/// equals the weight; after a quick release (weight suddenly lighter) the
/// muscle shortens.
#[test]
fn isotonic_hold_and_quick_release() {
    let n = 4;
    let pop = Population::builder(ModelId::Martins1998, n)
        .build()
        .unwrap();
    let w = 300.0; // N, well below F0 = 1000 N
    let load = Load {
        mass: 0.5,
        x0: 0.1,
        v0: 0.0,
        force: w,
        force_after: Some(0.3 * w),
        t_step: 0.6,
        gravity: 0.0,
        stiffness: 0.0,
        rest: 0.0,
        damping: 20.0,
    };
    let p = Protocol {
        substeps: None,
        ..proto(
            0.8,
            Integrator::Rk4,
            Path::Constant { value: 1.0 },
            load,
            &["force", "length", "velocity"],
        )
    };
    let r = CpuBackend::<f64>::new().run(&pop, &p).unwrap();
    assert!(r.status.iter().all(|s| *s == Status::Ok), "{:?}", r.status);
    let t = r.trajectories.as_ref().unwrap();
    let at = |tt: f64| t.times.iter().position(|&x| (x - tt).abs() < 1e-9).unwrap();
    // held: force = weight, velocity ≈ 0 (a 20 N s/m damper leaves a small residual)
    let k = at(0.55);
    let (f, v) = (t.get(0, k, 0), t.get(2, k, 0));
    assert!((f - w).abs() < 1e-3 * w, "held force {f} vs weight {w}");
    assert!(v.abs() < 1e-4, "held velocity {v}");
    // released: shortening (velocity < 0) right after the step, force falls toward 0.3 w
    let k2 = at(0.62);
    assert!(
        t.get(2, k2, 0) < -1e-3,
        "velocity after release {}",
        t.get(2, k2, 0)
    );
    assert!(t.get(1, k2, 0) < t.get(1, k, 0), "the muscle got shorter");
    let kf = t.times.len() - 1;
    assert!(
        (t.get(0, kf, 0) - 0.3 * w).abs() < 0.05 * w,
        "final force {} vs new load {}",
        t.get(0, kf, 0),
        0.3 * w
    );
}

#[test]
fn loaded_muscles_agree_across_backends() {
    for model in ModelId::SEEDS {
        let n = 40;
        let pop = Population::builder(model, n)
            .spread(0.2, 21)
            .build()
            .unwrap();
        let lref = pop.reference_lengths();
        let fs = pop.param(model.info().force_param).unwrap().to_vec();
        let loads: Vec<Load> = (0..n)
            .map(|i| Load {
                mass: 0.5 + 0.01 * i as f64,
                x0: lref[i],
                v0: 0.0,
                force: 0.2 * fs[i].abs(),
                force_after: Some(0.05 * fs[i].abs()),
                t_step: 0.25,
                gravity: 0.0,
                stiffness: 0.0,
                rest: 0.0,
                damping: 50.0,
            })
            .collect();
        let p = Protocol {
            duration: 0.4,
            dt: 1e-3,
            substeps: None,
            integrator: Integrator::Rk4,
            length: PathSet::Shared(Path::Constant { value: 1.0 }),
            drive: PathSet::Shared(Path::Pulse {
                low: 0.0,
                high: 1.0,
                t_on: 0.05,
                t_off: 0.35,
            }),
            record: Record {
                channels: vec!["force".into(), "length".into()],
                every: 20,
            },
            load: Some(LoadSet::PerMuscle(loads)),
        };
        let reference = crate::common::parity_reference().run(&pop, &p).unwrap();
        each_backend(|name, b| {
            let r = b.run(&pop, &p).unwrap();
            // held at 3x the figures measured per backend against the scalar
            // cpu-f64 path (parity::PARITY_MEASURED; the cpu-f64 leg checks the
            // lanes path); the checks below keep this body's own bounds
            crate::parity::compare_measured(
                &format!("{} (loaded)", model.id()),
                name,
                &pop,
                &r,
                &reference,
            );
            let (t, t64) = (
                r.trajectories.as_ref().unwrap(),
                reference.trajectories.as_ref().unwrap(),
            );
            for i in 0..n {
                assert_eq!(
                    r.status[i], reference.status[i],
                    "{model} {name}: status of muscle {i}"
                );
                for k in 0..t.times.len() {
                    let (g, w) = (t.get(1, k, i), t64.get(1, k, i));
                    assert!(
                        (g - w).abs() <= 1e-4 * w.abs(),
                        "{model} {name}: length of muscle {i} at record {k}: got {g}, cpu-f64 {w}"
                    );
                    let (g, w) = (t.get(0, k, i), t64.get(0, k, i));
                    assert!(
                        (g - w).abs() <= 1e-3 * w.abs() + 1e-5 * fs[i].abs(),
                        "{model} {name}: force of muscle {i} at record {k}: got {g}, cpu-f64 {w}"
                    );
                }
            }
        });
    }
}

#[test]
fn bad_loads_are_errors_naming_the_field() {
    let pop = forceless(3);
    let ok = Load {
        mass: 1.0,
        x0: 0.1,
        v0: 0.0,
        force: 0.0,
        force_after: None,
        t_step: 0.0,
        gravity: 0.0,
        stiffness: 0.0,
        rest: 0.0,
        damping: 0.0,
    };
    let cases: Vec<(Load, &str)> = vec![
        (Load { mass: 0.0, ..ok }, "mass"),
        (Load { mass: -1.0, ..ok }, "mass"),
        (Load { x0: -0.1, ..ok }, "x0"),
        (Load { x0: f64::NAN, ..ok }, "x0"),
        (
            Load {
                stiffness: f64::INFINITY,
                ..ok
            },
            "stiffness",
        ),
        (
            Load {
                force_after: Some(f64::NAN),
                ..ok
            },
            "force_after",
        ),
    ];
    for (l, field) in cases {
        let p = proto(0.1, Integrator::Rk4, Path::Constant { value: 0.0 }, l, &[]);
        let e = CpuBackend::<f64>::new()
            .run(&pop, &p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("protocol.load.{field}")),
            "{field}: {e}"
        );
    }
    // per-muscle: the error names the muscle
    let mut v = vec![ok; 3];
    v[2].mass = -3.0;
    let p = Protocol {
        load: Some(LoadSet::PerMuscle(v)),
        ..proto(0.1, Integrator::Rk4, Path::Constant { value: 0.0 }, ok, &[])
    };
    let e = CpuBackend::<f64>::new()
        .run(&pop, &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("muscle 2") && e.contains("mass"), "{e}");
    let p = Protocol {
        load: Some(LoadSet::PerMuscle(vec![ok; 2])),
        ..proto(0.1, Integrator::Rk4, Path::Constant { value: 0.0 }, ok, &[])
    };
    assert!(CpuBackend::<f64>::new()
        .run(&pop, &p)
        .unwrap_err()
        .to_string()
        .contains("2 per-muscle loads"));
}

/// A load that drags the muscle through zero length is flagged, not run on.
#[test]
fn a_load_pulling_the_length_through_zero_is_flagged() {
    let pop = Population::builder(ModelId::Martins1998, 2)
        .build()
        .unwrap();
    // full activation, no opposing force: the CE shortens the muscle towards zero
    let load = Load {
        mass: 0.01,
        x0: 0.1,
        v0: -5.0,
        force: 0.0,
        force_after: None,
        t_step: 0.0,
        gravity: 0.0,
        stiffness: 0.0,
        rest: 0.0,
        damping: 0.0,
    };
    let p = proto(
        0.2,
        Integrator::Rk4,
        Path::Constant { value: 1.0 },
        load,
        &["length"],
    );
    each_backend(|name, b| {
        let r = b.run(&pop, &p).unwrap();
        assert!(
            matches!(r.status[0], Status::Diverged { .. }),
            "{name}: {:?}",
            r.status[0]
        );
        let t = r.trajectories.as_ref().unwrap();
        for k in 0..t.times.len() {
            assert!(
                t.get(0, k, 0) > 0.0,
                "{name}: recorded length {} at record {k}",
                t.get(0, k, 0)
            );
        }
    });
}
