//! Parity: one test body per model, run on cpu-f64 (the reference), cpu-f32
//! and the GPU over a seeded random population, comparing summaries and
//! trajectories with stated tolerances.

use crate::common::*;
use hillbatch::backend::{cpu::CpuBackend, gpu::GpuBackend, Backend};
use hillbatch::{workload, ModelId, PathSet, Population, Protocol, Record, Results, Status};

/// Tolerances on one comparison: |x − x64| <= atol + rtol·|x64|.
#[derive(Clone, Copy)]
struct Tol {
    rtol: f64,
    /// Absolute part, as a fraction of the muscle's force scale.
    atol_frac: f64,
}

/// Summaries (peak, impulse, final force): f32 paths agree to 1e-4 relative.
const SUMMARY: Tol = Tol {
    rtol: 1e-4,
    atol_frac: 1e-6,
};
/// Trajectory samples of every recorded channel.
const TRAJ: Tol = Tol {
    rtol: 1e-3,
    atol_frac: 1e-5,
};

fn check(label: &str, what: &str, i: usize, got: f64, want: f64, scale: f64, tol: Tol) {
    let err = (got - want).abs();
    let bound = tol.atol_frac * scale + tol.rtol * want.abs();
    assert!(
        err <= bound && got.is_finite(),
        "{label}: {what} of muscle {i}: got {got}, reference (cpu-f64) {want}, |diff| {err:e} > {bound:e} (rtol {}, atol {} x scale {scale})",
        tol.rtol,
        tol.atol_frac
    );
}

/// Compares `r` with the f64 reference.
fn compare(label: &str, pop: &Population, r: &Results, reference: &Results) {
    let info = pop.model().info();
    let scale = pop.param(info.force_param).unwrap();
    assert_eq!(r.n, reference.n);
    for i in 0..r.n {
        assert_eq!(
            r.status[i], reference.status[i],
            "{label}: status of muscle {i}"
        );
        let s = scale[i].abs();
        check(
            label,
            "peak_force",
            i,
            r.summary.peak_force[i],
            reference.summary.peak_force[i],
            s,
            SUMMARY,
        );
        check(
            label,
            "impulse",
            i,
            r.summary.impulse[i],
            reference.summary.impulse[i],
            s * r.steps as f64 * r.dt,
            SUMMARY,
        );
        check(
            label,
            "final_force",
            i,
            r.summary.final_force[i],
            reference.summary.final_force[i],
            s,
            SUMMARY,
        );
    }
    let (t, t64) = (
        r.trajectories.as_ref().unwrap(),
        reference.trajectories.as_ref().unwrap(),
    );
    assert_eq!(t.times, t64.times);
    for (c, name) in t.channels.iter().enumerate() {
        // absolute tolerance scale: the channel's largest |value| for that muscle, and at
        // least the muscle's force scale for channels in newtons (a 1 mN passive force of a
        // 1 kN muscle is compared to 1e-5 kN, not to itself)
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
                    TRAJ,
                );
            }
        }
    }
}

/// Internal consistency that must hold on every backend: the force channel is
/// the sum of its parts.
fn invariants(label: &str, model: ModelId, r: &Results) {
    let t = r.trajectories.as_ref().unwrap();
    let ch = |name: &str| t.channels.iter().position(|c| c == name).unwrap();
    for i in 0..r.n {
        for k in 0..t.times.len() {
            let f = t.get(ch("force"), k, i);
            let parts = match model {
                ModelId::Martins1998 => {
                    t.get(ch("force_pe"), k, i)
                        + t.get(ch("force_se"), k, i)
                        + t.get(ch("force_damper"), k, i)
                }
                ModelId::LsdynaMat15 => t.get(ch("force_ce"), k, i) + t.get(ch("force_pe"), k, i),
                _ => f,
            };
            assert!(
                (f - parts).abs() <= 1e-5 * f.abs().max(1.0),
                "{label}: muscle {i} record {k}: force {f} != sum of parts {parts}"
            );
        }
    }
}

/// The parity body every model runs: W1 (300 muscles, 600 steps, seeded)
/// with `channels` recorded, on the three backends against cpu-f64.
pub(crate) fn parity_body(model: ModelId, channels: &[&str]) {
    let (pop, mut proto) = workload::w1(model, 300, 600, 11).unwrap();
    proto.record = Record {
        channels: channels.iter().map(|s| s.to_string()).collect(),
        every: 5,
    };
    let reference = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    assert!(reference.status.iter().all(|s| *s == Status::Ok));
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        assert_eq!(r.backend, name);
        let label = format!("{model} on {name}");
        invariants(&label, model, &r);
        compare(&label, &pop, &r, &reference);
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
        let reference = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            compare(&format!("{model} (moving) on {name}"), &pop, &r, &reference);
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
