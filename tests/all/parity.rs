//! Parity: one test body per model, run on cpu-f64 (lanes), cpu-f32
//! and the GPU over a seeded random population against the scalar cpu-f64
//! path (`common::parity_reference`), comparing summaries and
//! trajectories with stated tolerances.

use crate::common::*;
use hillbatch::backend::{gpu::GpuBackend, Backend};
use hillbatch::{workload, ModelId, PathSet, Population, Protocol, Record, Results, Status};

/// The largest differences of one run from the reference, each over its
/// scale: summaries (peak and final force over the muscle's force scale,
/// impulse over force scale x duration) and trajectory samples (over the
/// channel's largest |value| for that muscle, at least the force scale for
/// channels in newtons: a 1 mN passive force of a 1 kN muscle is compared
/// to the kN, not to itself).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Worst {
    /// Summaries.
    pub summary: f64,
    /// Trajectory samples, every recorded channel.
    pub traj: f64,
}

/// One parity body's measured figures on one backend.
pub(crate) struct ParityMeasured {
    /// `model` or `model (moving)`.
    pub body: &'static str,
    /// `cpu-f64` (lanes against the scalar path), `cpu-f32` or `gpu`.
    pub backend: &'static str,
    /// What it measured (see [`Worst`]).
    pub worst: Worst,
}

/// The tolerance of each parity figure: this factor times the figure
/// measured, at least [`F64_FLOOR`].
pub(crate) const PARITY_FACTOR: f64 = 3.0;

const fn pm(body: &'static str, backend: &'static str, summary: f64, traj: f64) -> ParityMeasured {
    ParityMeasured {
        body,
        backend,
        worst: Worst { summary, traj },
    }
}

/// Measured on commit 8669ae1 + this file's scalar reference (branch
/// issue31), AMD EPYC (lscpu "AMD EPYC"), gpu = Mesa llvmpipe: the figures
/// [`Worst`] of each parity body against the scalar cpu-f64 path. A body or
/// backend missing here fails, printing the line to add.
pub(crate) const PARITY_MEASURED: &[ParityMeasured] = &[
    pm("degroote2016 (moving)", "cpu-f32", 3.41e-7, 7.87e-7),
    pm("degroote2016 (moving)", "cpu-f64", 1.02e-16, 2.22e-16),
    pm("degroote2016 (moving)", "gpu", 5.53e-7, 7.34e-7),
    pm("degroote2016", "cpu-f32", 1.69e-6, 1.89e-6),
    pm("degroote2016", "cpu-f64", 2.05e-16, 5.13e-16),
    pm("degroote2016", "gpu", 1.66e-6, 2.55e-6),
    pm("haeufle2014 (moving)", "cpu-f32", 1.80e-6, 3.67e-6),
    pm("haeufle2014 (moving)", "cpu-f64", 1.36e-15, 7.18e-15),
    pm("haeufle2014 (moving)", "gpu", 1.83e-6, 3.67e-6),
    pm("haeufle2014", "cpu-f32", 2.20e-6, 3.25e-6),
    pm("haeufle2014", "cpu-f64", 4.00e-15, 6.90e-15),
    pm("haeufle2014", "gpu", 2.20e-6, 3.60e-6),
    pm("lifemod-hill (moving)", "cpu-f32", 2.57e-10, 1.83e-9),
    pm("lifemod-hill (moving)", "cpu-f64", 2.32e-19, 2.96e-19),
    pm("lifemod-hill (moving)", "gpu", 2.94e-10, 1.83e-9),
    pm("lifemod-hill", "cpu-f32", 4.22e-9, 3.09e-5),
    pm("lifemod-hill", "cpu-f64", 1.14e-19, 1.14e-16),
    pm("lifemod-hill", "gpu", 4.22e-9, 3.09e-5),
    pm("lifemod-simple (moving)", "cpu-f32", 3.80e-10, 7.83e-11),
    pm("lifemod-simple (moving)", "cpu-f64", 0.00e0, 0.00e0),
    pm("lifemod-simple (moving)", "gpu", 3.80e-10, 7.83e-11),
    pm("lifemod-simple", "cpu-f32", 6.28e-10, 1.10e-10),
    pm("lifemod-simple", "cpu-f64", 0.00e0, 0.00e0),
    pm("lifemod-simple", "gpu", 6.28e-10, 1.10e-10),
    pm("linear-hill (moving)", "cpu-f32", 1.15e-7, 7.16e-8),
    pm("linear-hill (moving)", "cpu-f64", 3.36e-17, 4.84e-17),
    pm("linear-hill (moving)", "gpu", 1.15e-7, 6.91e-8),
    pm("linear-hill", "cpu-f32", 1.92e-7, 1.81e-7),
    pm("linear-hill", "cpu-f64", 0.00e0, 0.00e0),
    pm("linear-hill", "gpu", 1.92e-7, 1.81e-7),
    pm("lsdyna-mat15 (moving)", "cpu-f32", 3.25e-7, 1.80e-6),
    pm("lsdyna-mat15 (moving)", "cpu-f64", 2.73e-16, 1.93e-16),
    pm("lsdyna-mat15 (moving)", "gpu", 3.25e-7, 1.80e-6),
    pm("lsdyna-mat15", "cpu-f32", 4.46e-6, 2.01e-7),
    pm("lsdyna-mat15", "cpu-f64", 1.96e-16, 1.96e-16),
    pm("lsdyna-mat15", "gpu", 4.46e-6, 2.01e-7),
    pm("martins1998 (moving)", "cpu-f32", 2.13e-6, 1.87e-6),
    pm("martins1998 (moving)", "cpu-f64", 2.20e-15, 8.47e-16),
    pm("martins1998 (moving)", "gpu", 1.63e-6, 1.57e-6),
    pm("martins1998", "cpu-f32", 1.02e-6, 3.68e-7),
    pm("martins1998", "cpu-f64", 6.78e-16, 6.64e-16),
    pm("martins1998", "gpu", 9.71e-7, 4.29e-7),
    pm("mujoco (moving)", "cpu-f32", 2.98e-7, 4.38e-6),
    pm("mujoco (moving)", "cpu-f64", 1.91e-16, 8.52e-16),
    pm("mujoco (moving)", "gpu", 2.98e-7, 4.44e-6),
    pm("mujoco", "cpu-f32", 1.21e-6, 9.49e-7),
    pm("mujoco", "cpu-f64", 0.00e0, 0.00e0),
    pm("mujoco", "gpu", 1.21e-6, 9.49e-7),
    pm("thelen2003 (moving)", "cpu-f32", 1.27e-6, 1.51e-6),
    pm("thelen2003 (moving)", "cpu-f64", 5.36e-16, 4.80e-16),
    pm("thelen2003 (moving)", "gpu", 1.17e-6, 1.51e-6),
    pm("thelen2003", "cpu-f32", 4.36e-7, 4.22e-6),
    pm("thelen2003", "cpu-f64", 2.05e-16, 4.38e-15),
    pm("thelen2003", "gpu", 4.61e-7, 3.24e-6),
    // other parity bodies (degroote2016.rs, haeufle2014.rs, mujoco.rs,
    // loads.rs) call compare_measured too
    pm("degroote2016 rigid", "cpu-f32", 1.56e-6, 1.98e-6),
    pm("degroote2016 rigid", "cpu-f64", 4.25e-16, 4.25e-16),
    pm("degroote2016 rigid", "gpu", 1.64e-6, 2.19e-6),
    pm("degroote2016 v_fiber", "cpu-f32", 1.69e-6, 4.54e-5),
    pm("degroote2016 v_fiber", "cpu-f64", 2.05e-16, 1.14e-13),
    pm("degroote2016 v_fiber", "gpu", 1.66e-6, 4.81e-5),
    pm("haeufle2014 v_ce", "cpu-f32", 2.20e-6, 7.18e-5),
    pm("haeufle2014 v_ce", "cpu-f64", 4.00e-15, 1.28e-13),
    pm("haeufle2014 v_ce", "gpu", 2.20e-6, 7.22e-5),
    pm("linear-hill (loaded)", "cpu-f32", 3.09e-7, 9.91e-8),
    pm("linear-hill (loaded)", "cpu-f64", 0.00e0, 0.00e0),
    pm("linear-hill (loaded)", "gpu", 3.09e-7, 9.91e-8),
    pm("lsdyna-mat15 (loaded)", "cpu-f32", 1.14e-6, 3.13e-7),
    pm("lsdyna-mat15 (loaded)", "cpu-f64", 9.26e-16, 3.10e-16),
    pm("lsdyna-mat15 (loaded)", "gpu", 9.94e-7, 3.08e-7),
    pm("martins1998 (loaded)", "cpu-f32", 3.04e-7, 1.97e-7),
    pm("martins1998 (loaded)", "cpu-f64", 2.22e-16, 1.36e-16),
    pm("martins1998 (loaded)", "gpu", 3.04e-7, 2.21e-7),
    pm("mujoco smooth switch", "cpu-f32", 1.65e-6, 7.81e-6),
    pm("mujoco smooth switch", "cpu-f64", 1.24e-16, 4.94e-16),
    pm("mujoco smooth switch", "gpu", 1.61e-6, 8.05e-6),
];

/// The smallest limit: a few f64 round-offs of the scale. The lanes path
/// and the scalar path measured 0 (equal bit for bit) for some models on
/// this machine; another CPU's lanes (AVX-512 vs AVX2) may round an
/// intrinsic differently, so a measured 0 or 1e-19 gets this floor, not 0.
/// It is far below any f32 figure, so it loosens no cpu-f32 or gpu limit.
pub(crate) const F64_FLOOR: f64 = 1e-15;

fn limit(body: &str, backend: &str) -> Option<Worst> {
    PARITY_MEASURED
        .iter()
        .find(|m| m.body == body && m.backend == backend)
        .map(|m| Worst {
            summary: (PARITY_FACTOR * m.worst.summary).max(F64_FLOOR),
            traj: (PARITY_FACTOR * m.worst.traj).max(F64_FLOOR),
        })
}

fn check(
    label: &str,
    what: &str,
    i: usize,
    got: f64,
    want: f64,
    scale: f64,
    lim: f64,
    worst: &mut f64,
) {
    let err = (got - want).abs() / scale;
    if err > *worst || err.is_nan() {
        *worst = err;
    }
    assert!(
        err <= lim && got.is_finite(),
        "{label}: {what} of muscle {i}: got {got}, reference (cpu-f64 scalar) {want}, |diff| / scale {err:e} > {lim:e} ({PARITY_FACTOR} x measured; scale {scale})",
    );
}

/// Compares `r` with the reference (the scalar cpu-f64 path) within the
/// limits measured for `body` on `backend`; returns the figures.
pub(crate) fn compare_measured(
    body: &str,
    backend: &str,
    pop: &Population,
    r: &Results,
    reference: &Results,
) -> Worst {
    let label = format!("{body} on {backend}");
    // HILLBATCH_PARITY_MEASURE=1: measure without limits, print the table line
    let measuring = std::env::var("HILLBATCH_PARITY_MEASURE").as_deref() == Ok("1");
    let lim = match (limit(body, backend), measuring) {
        (_, true) => Worst {
            summary: f64::INFINITY,
            traj: f64::INFINITY,
        },
        (Some(l), false) => l,
        (None, false) => Worst {
            summary: f64::INFINITY,
            traj: f64::INFINITY,
        },
    };
    let w = compare(&label, pop, r, reference, lim);
    println!(
        "    pm({body:?}, {backend:?}, {:.2e}, {:.2e}),",
        w.summary, w.traj
    );
    assert!(
        measuring || limit(body, backend).is_some(),
        "{label}: no measured figures in PARITY_MEASURED; add the line printed above"
    );
    w
}

/// Compares `r` with the reference, within `lim`.
fn compare(label: &str, pop: &Population, r: &Results, reference: &Results, lim: Worst) -> Worst {
    let info = pop.model().info();
    let scale = pop.param(info.force_param).unwrap();
    let mut w = Worst::default();
    assert_eq!(r.n, reference.n);
    for i in 0..r.n {
        assert_eq!(
            r.status[i], reference.status[i],
            "{label}: status of muscle {i}"
        );
        let s = scale[i].abs();
        let ls = lim.summary;
        let ws = &mut w.summary;
        check(
            label,
            "peak_force",
            i,
            r.summary.peak_force[i],
            reference.summary.peak_force[i],
            s,
            ls,
            ws,
        );
        check(
            label,
            "impulse",
            i,
            r.summary.impulse[i],
            reference.summary.impulse[i],
            s * r.steps as f64 * r.dt,
            ls,
            ws,
        );
        check(
            label,
            "final_force",
            i,
            r.summary.final_force[i],
            reference.summary.final_force[i],
            s,
            ls,
            ws,
        );
    }
    let (t, t64) = (
        r.trajectories.as_ref().unwrap(),
        reference.trajectories.as_ref().unwrap(),
    );
    assert_eq!(t.times, t64.times);
    for (c, name) in t.channels.iter().enumerate() {
        let is_force = info
            .channels
            .iter()
            .any(|q| q.name == name && q.unit == "N");
        for i in 0..r.n {
            let ch_max = (0..t.times.len())
                .map(|k| t64.get(c, k, i).abs())
                .fold(0.0, f64::max)
                .max(1e-12);
            let ch_scale = if is_force {
                ch_max.max(scale[i].abs())
            } else {
                ch_max
            };
            for k in 0..t.times.len() {
                check(
                    label,
                    &format!("{name}[t={:.4}]", t.times[k]),
                    i,
                    t.get(c, k, i),
                    t64.get(c, k, i),
                    ch_scale,
                    lim.traj,
                    &mut w.traj,
                );
            }
        }
    }
    w
}

/// The parts the force channel is the sum of, per model, as
/// `(channel, factor channel)` terms: force = Σ channel (· cos(factor) when
/// a factor is named). `None`: the model's force has no recorded parts
/// (linear-hill: the force is its own state, `active_force` is the drive
/// term of its ODE, not a part; lifemod-simple: `A F_max tone + preload`,
/// parameters, not channels; lifemod-pid: the Hill force at the computed
/// activation, `force_cap` is a limit, not a part). millard2012 runs its
/// own parity body (tests/all/millard2012.rs), which calls [`invariants`].
pub(crate) fn parts(model: ModelId) -> Option<&'static [(&'static str, Option<&'static str>)]> {
    Some(match model {
        ModelId::Martins1998 => &[
            ("force_pe", None),
            ("force_se", None),
            ("force_damper", None),
        ],
        ModelId::LsdynaMat15 => &[("force_ce", None), ("force_pe", None)],
        ModelId::Haeufle2014 => &[("force_see", None), ("force_sde", None)],
        ModelId::LifemodHill => &[("force_ce", None), ("force_pe", None)],
        // tendon force = fiber force along the tendon (the equilibrium)
        ModelId::Thelen2003 | ModelId::DeGroote2016 | ModelId::Millard2012 => &[
            ("force_active", Some("pennation")),
            ("force_passive", Some("pennation")),
        ],
        // tension = gain act + bias: a "part" weighted by a channel
        ModelId::Mujoco => &[("gain", Some("*activation")), ("bias", None)],
        _ => return None,
    })
}

/// Measured on 8669ae1 + issue31, AMD EPYC, llvmpipe: the largest
/// |force − Σ parts| / force scale per model on cpu-f64 (both paths),
/// cpu-f32 and gpu. Limit: [`PARITY_FACTOR`] times it, at least
/// [`F64_FLOOR`] (round-off of a sum).
pub(crate) const PARTS_MEASURED: &[(ModelId, [f64; 3])] = &[
    (ModelId::DeGroote2016, [4.73e-16, 1.91e-07, 2.03e-07]),
    (ModelId::Haeufle2014, [0.00e+00, 8.28e-08, 8.28e-08]),
    (ModelId::LifemodHill, [1.26e-19, 7.66e-11, 7.66e-11]),
    (ModelId::Mujoco, [0.00e+00, 1.09e-07, 1.09e-07]),
    (ModelId::LsdynaMat15, [0.00e+00, 5.82e-08, 5.87e-08]),
    (ModelId::Martins1998, [0.00e+00, 5.78e-08, 1.68e-07]),
    (ModelId::Thelen2003, [5.85e-16, 2.39e-07, 2.38e-07]),
    (ModelId::Millard2012, [7.92e-16, 4.95e-7, 2.77e-7]),
];

/// Internal consistency that must hold on every backend: the force channel
/// is the sum of its parts ([`parts`]), for every model that has parts.
pub(crate) fn invariants(label: &str, model: ModelId, pop: &Population, r: &Results) {
    let Some(terms) = parts(model) else { return };
    let t = r.trajectories.as_ref().unwrap();
    let ch = |name: &str| {
        t.channels
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("{label}: sum of parts needs channel {name} recorded"))
    };
    let scale = pop.param(model.info().force_param).unwrap();
    let k = match label.rsplit(" on ").next() {
        Some("cpu-f32") => 1,
        Some("gpu") => 2,
        _ => 0,
    };
    let measured = PARTS_MEASURED
        .iter()
        .find(|(m, _)| *m == model)
        .map(|(_, v)| v[k]);
    let measuring = std::env::var("HILLBATCH_PARITY_MEASURE").as_deref() == Ok("1");
    let lim = match (measured, measuring) {
        (Some(v), false) => (PARITY_FACTOR * v).max(F64_FLOOR),
        _ => f64::INFINITY,
    };
    let mut worst: f64 = 0.0;
    for i in 0..r.n {
        for k in 0..t.times.len() {
            let f = t.get(ch("force"), k, i);
            let mut sum = 0.0;
            for (part, factor) in terms {
                let v = t.get(ch(part), k, i);
                sum += match factor {
                    None => v,
                    Some(w) if w.starts_with('*') => v * t.get(ch(&w[1..]), k, i),
                    Some(angle) => v * t.get(ch(angle), k, i).cos(),
                };
            }
            let e = (f - sum).abs() / scale[i].abs();
            worst = worst.max(e);
            assert!(
                e <= lim,
                "{label}: muscle {i} record {k}: force {f} != sum of parts {sum}: |diff| / scale {e:e} > {lim:e}"
            );
        }
    }
    println!("    ({model:?} parts on {label}: {worst:.2e}),");
    assert!(
        measuring || measured.is_some(),
        "{label}: no PARTS_MEASURED entry for {model:?}"
    );
}

/// The parity body every model runs: W1 (300 muscles, 600 steps, seeded)
/// with `channels` recorded, on the three backends against cpu-f64.
pub(crate) fn parity_body(model: ModelId, channels: &[&str]) {
    let (pop, mut proto) = workload::w1(model, 300, 600, 11).unwrap();
    proto.record = Record {
        channels: channels.iter().map(|s| s.to_string()).collect(),
        every: 5,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    assert!(reference.status.iter().all(|s| *s == Status::Ok));
    invariants(
        &format!("{model} on cpu-f64-scalar"),
        model,
        &pop,
        &reference,
    );
    let body = model.id();
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        assert_eq!(r.backend, name);
        invariants(&format!("{model} on {name}"), model, &pop, &r);
        compare_measured(body, name, &pop, &r, &reference);
    });
}

#[test]
fn parity_martins1998() {
    parity_body(
        ModelId::Martins1998,
        &[
            "force",
            "activation",
            "l_ce",
            "force_pe",
            "force_se",
            "force_damper",
        ],
    );
}

#[test]
fn parity_lsdyna_mat15() {
    parity_body(
        ModelId::LsdynaMat15,
        &["force", "force_ce", "force_pe", "l_norm"],
    );
}

#[test]
fn parity_linear_hill() {
    parity_body(
        ModelId::LinearHill,
        &["force", "active_force", "force_rate"],
    );
}

/// Moving muscles exercise the velocity inputs: a sine length path per muscle
/// and a pulse train of excitation, with a damper on the Martins muscle.
#[test]
fn parity_moving_inputs() {
    use hillbatch::Path;
    for model in ModelId::ALL {
        if model.info().drive == hillbatch::model::DriveKind::TargetLength {
            // needs a load: its parity body is in tests/all/lifemod.rs
            continue;
        }
        if model == ModelId::Millard2012 {
            // moving inputs with its own tolerance (1e-5 F_max):
            // tests/all/millard2012.rs squat_to_stand_agrees_on_three_backends
            continue;
        }
        let n = 64;
        let mut b = Population::builder(model, n).spread(0.2, 5);
        if model == ModelId::Martins1998 {
            b = b.set("k_D", 50.0);
        }
        let pop = b.build().unwrap();
        let lref = pop.reference_lengths();
        let length = PathSet::PerMuscle(
            (0..n)
                .map(|i| Path::Sine {
                    offset: lref[i],
                    amplitude: 0.05 * lref[i],
                    frequency: 2.0 + i as f64 * 0.1,
                    phase: 0.3 * i as f64,
                })
                .collect(),
        );
        let drive = PathSet::Shared(Path::PulseTrain {
            low: 0.0,
            high: 1.0,
            start: 0.05,
            period: 0.1,
            width: 0.04,
            count: 4,
        });
        let proto = Protocol {
            duration: 0.6,
            dt: 1e-3,
            substeps: None,
            integrator: hillbatch::Integrator::Rk4,
            length,
            drive,
            record: Record {
                channels: vec!["force".into()],
                every: 10,
            },
            load: None,
        };
        let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
        let body = format!("{} (moving)", model.id());
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            compare_measured(&body, name, &pop, &r, &reference);
        });
    }
}

/// Chunked GPU runs (tiny chunks, per-muscle paths crossing chunk borders)
/// give the same numbers as one dispatch.
#[test]
fn gpu_chunking_is_transparent() {
    let (pop, mut proto) = workload::w1(ModelId::Martins1998, 1000, 200, 3).unwrap();
    proto.record = Record {
        channels: vec!["force".into(), "l_ce".into()],
        every: 20,
    };
    with_gpu(|b| {
        let whole = b.run(&pop, &proto).unwrap();
        let ctx = b_context(b);
        let mut small = GpuBackend::with_context(ctx);
        small.chunk_limit = 97;
        let chunked = small.run(&pop, &proto).unwrap();
        assert_eq!(
            whole.summary, chunked.summary,
            "summaries differ between one dispatch and chunks of 97"
        );
        assert_eq!(
            whole.trajectories, chunked.trajectories,
            "trajectories differ between one dispatch and chunks of 97"
        );
    });
}

fn b_context(_b: &mut dyn Backend) -> std::sync::Arc<hillbatch::backend::gpu::GpuContext> {
    shared_gpu_context()
}
