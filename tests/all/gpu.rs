//! GPU-specific behaviour: shader errors come back as errors, large
//! populations are chunked, a context is reused across runs.

use crate::common::*;
use hillbatch::backend::{cpu::CpuBackend, gpu::GpuBackend, Backend};
use hillbatch::{
    workload, Error, Integrator, ModelId, Path, PathSet, Population, Protocol, Record, Status,
};

#[test]
fn invalid_shader_is_an_error_not_a_panic() {
    with_gpu(|_| {
        let ctx = shared_gpu_context();
        let bad = "fn main( { this is not wgsl";
        match ctx.compile_wgsl("broken", bad, &[]) {
            Err(Error::GpuValidation(m)) => {
                assert!(m.contains("broken"), "message names the module: {m}")
            }
            Err(e) => panic!("expected a validation error, got {e}"),
            Ok(_) => panic!("a broken shader compiled"),
        }
        // the context still works afterwards
        let (pop, proto) = workload::w1(ModelId::LinearHill, 10, 10, 1).unwrap();
        let mut b = GpuBackend::with_context(ctx);
        assert_eq!(b.run(&pop, &proto).unwrap().n, 10);
    });
}

#[test]
fn buffers_are_reused_across_runs_of_different_sizes() {
    with_gpu(|_| {
        let mut b = GpuBackend::with_context(shared_gpu_context());
        for (n, model) in [
            (500, ModelId::Martins1998),
            (50, ModelId::LinearHill),
            (700, ModelId::LsdynaMat15),
            (3, ModelId::Martins1998),
        ] {
            let (pop, proto) = workload::w1(model, n, 50, n as u64).unwrap();
            let g = b.run(&pop, &proto).unwrap();
            let c = CpuBackend::<f32>::new().run(&pop, &proto).unwrap();
            for i in 0..n {
                let (x, y) = (g.summary.peak_force[i], c.summary.peak_force[i]);
                assert!(
                    (x - y).abs() <= 1e-4 * y.abs().max(1e-3),
                    "{model} n={n} muscle {i}: gpu {x} vs cpu-f32 {y}"
                );
            }
        }
    });
}

/// Five million muscles (more than one 128 MiB binding of trajectories and
/// more than one dispatch of the default chunk) run on the GPU backend.
#[test]
fn five_million_muscles_run_chunked() {
    let n = 5_000_000;
    let pop = Population::builder(ModelId::LinearHill, n)
        .spread(0.2, 9)
        .build()
        .unwrap();
    let proto = Protocol {
        duration: 0.02,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Ramp {
            start_value: 0.01,
            rate: 0.1,
            t0: 0.0,
            t1: 0.01,
        }),
        drive: PathSet::Shared(Path::Step {
            before: 0.0,
            after: 1.0,
            t0: 0.005,
        }),
        record: Record {
            channels: vec![],
            every: 1,
        },
        load: None,
    };
    with_gpu(|b| {
        let g = b.run(&pop, &proto).unwrap();
        assert_eq!(g.n, n);
        assert!(g.status.iter().all(|s| *s == Status::Ok), "every muscle ok");
        // spot-check muscles spread over all chunks against the f64 reference
        let idx: Vec<usize> = (0..n).step_by(99_991).chain([n - 1]).collect();
        let sub = Population::builder(ModelId::LinearHill, idx.len());
        let info = ModelId::LinearHill.info();
        let mut sub = sub;
        for (k, p) in info.params.iter().enumerate() {
            sub = sub.set_each(p.name, idx.iter().map(|&i| pop.params()[k][i]).collect());
        }
        let sub = sub.build().unwrap();
        let r = CpuBackend::<f64>::new().run(&sub, &proto).unwrap();
        for (j, &i) in idx.iter().enumerate() {
            let (x, y) = (g.summary.final_force[i], r.summary.final_force[j]);
            assert!(
                (x - y).abs() <= 1e-4 * y.abs() + 1e-6,
                "muscle {i}: gpu {x} vs cpu-f64 {y}"
            );
        }
    });
}

/// A muscle with invalid parameters can be kept, flagged as invalid input,
/// while the rest of the batch runs: on every backend.
#[test]
fn invalid_muscles_can_be_flagged_instead_of_failing() {
    let n = 12;
    let mut f0 = vec![1000.0; n];
    f0[4] = f64::NAN;
    f0[7] = -5.0;
    let pop = Population::builder(ModelId::Martins1998, n)
        .set_each("F0", f0)
        .flag_invalid(true)
        .build()
        .unwrap();
    assert_eq!(pop.invalid().len(), 2);
    assert!(
        pop.invalid()[0].1.contains("muscle 4") && pop.invalid()[0].1.contains("F0"),
        "{:?}",
        pop.invalid()
    );
    let proto = Protocol::new(
        0.2,
        1e-3,
        Path::Constant { value: 0.1 },
        Path::Step {
            before: 0.0,
            after: 1.0,
            t0: 0.05,
        },
    );
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        for i in 0..n {
            if i == 4 || i == 7 {
                assert_eq!(r.status[i], Status::InvalidInput, "{name}: muscle {i}");
                assert_eq!(r.summary.peak_force[i], 0.0, "{name}: muscle {i}");
            } else {
                assert_eq!(r.status[i], Status::Ok, "{name}: muscle {i}");
                assert!(
                    r.summary.peak_force[i] > 500.0,
                    "{name}: muscle {i} peak {}",
                    r.summary.peak_force[i]
                );
            }
        }
    });
    // without the flag the same population is an error naming muscle 4 and F0
    let mut f0 = vec![1000.0; n];
    f0[4] = f64::NAN;
    let e = Population::builder(ModelId::Martins1998, n)
        .set_each("F0", f0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("muscle 4") && e.contains("F0"), "{e}");
}

/// Runs far longer than one dispatch may loop (llvmpipe stops every loop of
/// an invocation after 65 535 iterations in all) are split into time
/// segments that resume from the saved state: a 40 000-step run with a
/// 101-point drive table must match cpu-f32 at every record, to the end.
#[test]
fn long_runs_are_split_into_time_segments() {
    let n = 8;
    let pop = Population::builder(ModelId::LinearHill, n)
        .spread(0.2, 4)
        .build()
        .unwrap();
    // a rectified-sine-like activation envelope over 4 s, 101 points
    let t: Vec<f64> = (0..101).map(|k| k as f64 * 0.04).collect();
    let values: Vec<f64> = t
        .iter()
        .map(|&t| (std::f64::consts::PI * t).sin().abs())
        .collect();
    let proto = Protocol {
        duration: 4.0,
        dt: 1e-4,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::Shared(Path::Ramp {
            start_value: 0.01,
            rate: 0.0005,
            t0: 0.0,
            t1: 4.0,
        }),
        drive: PathSet::Shared(Path::Table {
            t,
            values,
            interpolation: Default::default(),
        }),
        record: Record {
            channels: vec!["force".into()],
            every: 1000,
        },
        load: None,
    };
    with_gpu(|b| {
        let g = b.run(&pop, &proto).unwrap();
        let c = CpuBackend::<f32>::new().run(&pop, &proto).unwrap();
        assert_eq!(g.steps, 40_000);
        let (gt, ct) = (g.trajectories.unwrap(), c.trajectories.unwrap());
        assert_eq!(gt.times.len(), 41);
        let scale = c
            .summary
            .peak_force
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert_eq!(g.status[i], Status::Ok, "muscle {i}");
            for r in 0..gt.times.len() {
                let (x, y) = (gt.get(0, r, i), ct.get(0, r, i));
                assert!(
                    (x - y).abs() <= 1e-3 * y.abs() + 1e-5 * scale,
                    "muscle {i} record {r} (t = {} s): gpu {x} vs cpu-f32 {y}",
                    gt.times[r]
                );
            }
            let (x, y) = (g.summary.impulse[i], c.summary.impulse[i]);
            assert!(
                (x - y).abs() <= 1e-3 * y.abs() + 1e-6 * scale,
                "muscle {i} impulse: gpu {x} vs cpu-f32 {y}"
            );
        }
    });
}
