//! W-session (docs/workloads.md): wall time of one `Session::evaluate` call for
//! B = 1, 64, 1024, 16384 martins1998 candidates × 200 steps of W1's
//! protocol (isometric at L0 = 0.1 m, excitation pulse on [0.1 s, 0.3 s)),
//! objective = SSE against a fixed target trace; session creation excluded.
//!
//! W-session-chain: the same call for B = 1, 64, 1024 gunther2012-chain
//! candidates (the defaults, F_max and A_rel within ±20 %) × 20 output steps
//! of 1 ms (8 fixed ROS2 substeps each on cpu-f32 and the GPU), objective
//! the peak of the fixed-end force.
//!
//! `cargo bench --bench session` (`HILLBATCH_BENCH_MAX_B` caps B).

use criterion::{criterion_group, criterion_main, Criterion};
use hillbatch::backend::gpu::GpuContext;
use hillbatch::session::{Objective, Session};
use hillbatch::{BackendKind, ModelId, Path, Protocol};
use std::sync::Arc;

/// The batch sizes of `all` up to `HILLBATCH_BENCH_MAX_B` (default: all).
fn sizes(all: &[usize]) -> Vec<usize> {
    let max_b: usize = std::env::var("HILLBATCH_BENCH_MAX_B")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(usize::MAX);
    all.iter().copied().filter(|&b| b <= max_b).collect()
}

/// `b` candidates, row-major: `row(s)` for `s` spread evenly over [0.8, 1.2]
/// (the varied parameters within ±20 % of their defaults).
fn spread<const K: usize>(b: usize, row: impl Fn(f64) -> [f64; K]) -> Vec<f64> {
    (0..b)
        .flat_map(|j| row(0.8 + 0.4 * (j as f64 + 0.5) / b as f64))
        .collect()
}

/// Times one `evaluate` of each named session, each warmed up by one call
/// outside the timing.
fn time_evaluate(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    b: usize,
    sessions: &mut [(&str, Session)],
    cands: &[f64],
) {
    for (name, s) in sessions.iter_mut() {
        s.evaluate(cands).unwrap();
        g.bench_function(format!("B={b}/{name}"), |bch| {
            bch.iter(|| s.evaluate(cands).unwrap())
        });
    }
}

fn w_session(c: &mut Criterion) {
    let proto = Protocol::new(
        0.2,
        1e-3,
        Path::Constant { value: 0.1 },
        Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.1,
            t_off: 0.3,
        },
    );
    let target: Vec<f64> = (0..=200).map(|k| 5.0 * k as f64).collect();
    let ctx = GpuContext::new().ok().map(Arc::new);
    let mut g = c.benchmark_group("W-session");
    g.sample_size(10);
    for b in sizes(&[1, 64, 1024, 16384]) {
        // candidates: F0, L0, tau_rise, tau_fall
        let cands = spread(b, |s| [1000.0 * s, 0.1 * (2.0 - s), 0.01 * s, 0.04 / s]);
        let mk = || {
            Session::builder(ModelId::Martins1998, proto.clone(), b)
                .vary(&["F0", "L0", "tau_rise", "tau_fall"])
                .objective(Objective::sse(target.clone()))
        };
        let mut sessions = vec![
            ("cpu-f64", mk().build(BackendKind::CpuF64).unwrap()),
            ("cpu-f32", mk().build(BackendKind::CpuF32).unwrap()),
        ];
        if let Some(ctx) = &ctx {
            sessions.push(("gpu", mk().build_gpu(ctx.clone()).unwrap()));
        }
        time_evaluate(&mut g, b, &mut sessions, &cands);
        if b <= 1024 {
            let mut s = mk().build(BackendKind::CpuF64).unwrap();
            g.bench_function(format!("B={b}/cpu-f64 gradient"), |bch| {
                bch.iter(|| s.evaluate_with_gradient(&cands).unwrap())
            });
        }
        if let Some(ctx) = &ctx {
            let mut s = mk().build_gpu(ctx.clone()).unwrap();
            s.evaluate_with_gradient(&cands).unwrap();
            g.bench_function(format!("B={b}/gpu gradient"), |bch| {
                bch.iter(|| s.evaluate_with_gradient(&cands).unwrap())
            });
        }
    }
    g.finish();
}

fn w_session_chain(c: &mut Criterion) {
    use hillbatch::chain::ChainProtocol;
    use hillbatch::session::SummaryKind;
    let proto = ChainProtocol::new(0.02, 1e-3);
    let ctx = GpuContext::new().ok().map(Arc::new);
    let mut g = c.benchmark_group("W-session-chain");
    g.sample_size(10);
    for b in sizes(&[1, 64, 1024]) {
        // candidates: F_max, A_rel
        let cands = spread(b, |s| [30.0 * s, 0.1 * (2.0 - s)]);
        let mk = || {
            Session::chain_builder(proto.clone(), b)
                .vary(&["F_max", "A_rel"])
                .objective(Objective::Summary(SummaryKind::PeakForce))
        };
        let mut sessions = vec![("cpu-f32", mk().build(BackendKind::CpuF32).unwrap())];
        if let Some(ctx) = &ctx {
            sessions.push(("gpu", mk().build_gpu(ctx.clone()).unwrap()));
        }
        time_evaluate(&mut g, b, &mut sessions, &cands);
    }
    g.finish();
}

criterion_group!(benches, w_session, w_session_chain);
criterion_main!(benches);
