//! Tests: GPU sessions run their protocol in time segments (issue 25), as
//! runs do: the driver carries its state and summary from one dispatch to
//! the next, the gradient twin its dual state and accumulators, so a
//! session of any length works on every adapter (llvmpipe ends every loop
//! of an invocation after 65 535 iterations in all).
//!
//! Measured figures: AMD EPYC, gpu = Mesa llvmpipe (Vulkan), f32 on the
//! device; `HILLBATCH_PARITY_MEASURE=1` prints them (and lifts the limits).

use crate::common::{shared_gpu_context, with_gpu};
use crate::session::{candidates, measuring, proto, target, VARY};
use hillbatch::backend::cpu::CpuBackend;
use hillbatch::backend::gpu::{steps_per_segment, GpuBackend};
use hillbatch::backend::Backend;
use hillbatch::session::{Objective, Session, SessionBuilder, SummaryKind};
use hillbatch::{BackendKind, ModelId, Path, PathSet, Population, Protocol, Record};

/// The session protocol of `crate::session::proto` stretched to `duration`
/// at step `dt`: the same sine length, the excitation pulse on from 10 % to
/// 60 % of the run.
fn long_proto(model: ModelId, duration: f64, dt: f64) -> Protocol {
    let mut p = proto(model);
    p.duration = duration;
    p.dt = dt;
    if let PathSet::Shared(Path::Pulse { t_on, t_off, .. }) = &mut p.drive {
        *t_on = 0.1 * duration;
        *t_off = 0.6 * duration;
    }
    p
}

/// The parameters the non-gradient tests vary: the model's force and length.
fn fl_params(model: ModelId) -> [&'static str; 2] {
    let info = model.info();
    [info.force_param, info.length_param]
}

/// `b` candidates around the defaults: force x (1 + 0.05 j), length x (1 + 0.01 j).
fn fl_candidates(model: ModelId, b: usize) -> Vec<f64> {
    let info = model.info();
    let d = |n: &str| info.params[info.param_index(n).unwrap()].default;
    let [f, l] = fl_params(model);
    (0..b)
        .flat_map(|j| {
            [
                d(f) * (1.0 + 0.05 * j as f64),
                d(l) * (1.0 + 0.01 * j as f64),
            ]
        })
        .collect()
}

/// 0.8 x the default muscle's cpu-f64 force at every step (an SSE target
/// no candidate meets).
pub(crate) fn fl_target(model: ModelId, pr: &Protocol) -> Vec<f64> {
    let pop = Population::builder(model, 1).build().unwrap();
    let mut p = pr.clone();
    p.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    CpuBackend::<f64>::new()
        .run(&pop, &p)
        .unwrap()
        .trajectories
        .unwrap()
        .data[0]
        .iter()
        .map(|v| 0.8 * v)
        .collect()
}

/// Time steps per dispatch a run (and a session) of `model` under `pr` gets.
fn per_dispatch(model: ModelId, pr: &Protocol) -> (u32, u32) {
    let pop = Population::builder(model, 1).build().unwrap();
    let mut p = pr.clone();
    p.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let plan = hillbatch::plan::Plan::new(&pop, &p).unwrap();
    (plan.steps, steps_per_segment(&plan))
}

fn gpu(b: SessionBuilder) -> Session {
    b.build_gpu(shared_gpu_context()).unwrap()
}

/// Relative difference |a - b| / |b| (0 when both are 0).
fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs()
    }
}

/// Measured max over 3 candidates of |gpu − cpu-f64| / |cpu-f64| of the
/// session objective, per model: [peak force, SSE] of the 200-step
/// protocol (0.2 s at 1 ms), then of the 2000-step one (2 s at 1 ms).
/// AMD EPYC, gpu = Mesa llvmpipe (on issue25-segments over 659f589; the
/// segments per dispatch the test prints: degroote2016 104 per dispatch,
/// millard2012 1, lsdyna-mat15 93, thelen2003 780, martins1998 1260, mujoco
/// 1820, the others the whole 2000). Limit: 3x each, at least 3.6e-7 (3 f32
/// ulps).
const LONG_MEASURED: &[(&str, [f64; 4])] = &[
    ("martins1998", [1.89e-7, 1.61e-7, 1.17e-7, 5.15e-6]),
    ("lsdyna-mat15", [6.62e-8, 8.81e-7, 7.85e-8, 1.39e-6]),
    ("linear-hill", [4.28e-8, 1.03e-6, 6.40e-8, 1.14e-6]),
    ("degroote2016", [2.37e-8, 3.05e-7, 1.02e-7, 1.94e-6]),
    ("thelen2003", [1.15e-7, 4.37e-7, 8.06e-8, 1.66e-6]),
    ("mujoco", [1.83e-7, 8.98e-7, 1.02e-7, 4.67e-6]),
    ("haeufle2014", [4.62e-7, 2.78e-6, 8.00e-7, 2.85e-6]),
    ("millard2012", [1.91e-6, 7.73e-6, 8.25e-7, 1.79e-6]),
    ("lifemod-simple", [6.78e-8, 3.99e-6, 6.78e-8, 1.71e-5]),
    ("lifemod-hill", [7.80e-8, 2.15e-7, 4.51e-8, 3.14e-6]),
    ("lifemod-pid", [9.69e-7, 1.05e-6, 9.69e-7, 9.54e-6]),
];

/// The limit for a measured figure (none while measuring or unmeasured).
fn limit(model: ModelId, k: usize) -> f64 {
    match LONG_MEASURED.iter().find(|(m, _)| *m == model.id()) {
        Some((_, v)) if !measuring() => (3.0 * v[k]).max(3.6e-7),
        _ => f64::INFINITY,
    }
}

/// One protocol length for every model: the GPU session's peak force and
/// SSE against the cpu-f64 session's, candidate by candidate; `k0` is the
/// column of [`LONG_MEASURED`] (0: 200 steps, 2: 2000 steps).
fn long_sessions(duration: f64, k0: usize) {
    with_gpu(|_| {
        let b = 3;
        let mut lines = Vec::new();
        for model in ModelId::ALL {
            let pr = long_proto(model, duration, 1e-3);
            let (steps, per) = per_dispatch(model, &pr);
            let segs = steps.div_ceil(per);
            // the models of the issue: more than one dispatch on any adapter
            if steps == 200 && matches!(model, ModelId::DeGroote2016 | ModelId::Millard2012) {
                assert!(segs > 1, "{model}: {per} steps per dispatch, {steps} steps");
            }
            let c = fl_candidates(model, b);
            let y = fl_target(model, &pr);
            let mut worst = [0.0f64; 2];
            for (o, obj) in [
                Objective::Summary(SummaryKind::PeakForce),
                Objective::sse(y),
            ]
            .into_iter()
            .enumerate()
            {
                let mk = || {
                    Session::builder(model, pr.clone(), b)
                        .vary(&fl_params(model))
                        .objective(obj.clone())
                };
                let vg = gpu(mk()).evaluate(&c).unwrap();
                let vc = mk()
                    .build(BackendKind::CpuF64)
                    .unwrap()
                    .evaluate(&c)
                    .unwrap();
                let lim = limit(model, k0 + o);
                for j in 0..b {
                    let e = rel(vg[j], vc[j]);
                    worst[o] = worst[o].max(e);
                    assert!(
                        e <= lim,
                        "{model} {steps} steps ({segs} segments of {per}) objective {o}: \
                         index {j}: gpu {} vs cpu-f64 {}: rel {e:e} > {lim:e} (3 x measured)",
                        vg[j],
                        vc[j]
                    );
                }
            }
            lines.push(format!(
                "    {model} {steps} steps, {segs} segments of {per}: [{:.2e}, {:.2e}]",
                worst[0], worst[1]
            ));
            assert!(
                measuring() || LONG_MEASURED.iter().any(|(m, _)| *m == model.id()),
                "{model}: no LONG_MEASURED entry (HILLBATCH_PARITY_MEASURE=1 prints it)"
            );
        }
        println!("{}", lines.join("\n"));
    });
}

/// A 200-step session on the GPU works for every model (degroote2016 and
/// millard2012 need several dispatches: 104 and 2 steps per dispatch) and
/// gives the cpu-f64 session's peak force and SSE within 3x the figure
/// measured ([`LONG_MEASURED`]).
#[test]
fn gpu_sessions_of_200_steps_every_model() {
    long_sessions(0.2, 0);
}

/// The same for 2000 steps.
#[test]
fn gpu_sessions_of_2000_steps_every_model() {
    long_sessions(2.0, 2);
}

/// Forcing segments of 1 and 7 steps on the 60-step protocol, which fits
/// one dispatch for all but millard2012, changes nothing: every model's
/// four session objectives and a run's force trajectory are the same bit
/// for bit. Bit for bit, not within round-off: the segments carry the f32
/// bits of everything the time loop reads (state, compensation,
/// accumulators, status; the clock is the step index), and each step runs
/// the same code of the same pipeline on the same words. millard2012's
/// loop budget gives it 2 steps per dispatch, so its segments of 1 differ
/// from its default ones: its warm Newton starts (`mil_warm`), which no
/// segment carries, are set anew before every step's outputs
/// (`model_reset`), so they do not depend on where a segment begins.
#[test]
fn gpu_forced_tiny_segments_change_nothing() {
    with_gpu(|_| {
        let b = 3;
        for model in ModelId::ALL {
            let pr = proto(model);
            let (steps, per) = per_dispatch(model, &pr);
            let c = fl_candidates(model, b);
            let y = fl_target(model, &pr);
            if model == ModelId::Millard2012 {
                assert_eq!(per, 2, "{model}: steps per dispatch");
            } else {
                assert_eq!(per, steps, "{model}: the 60 steps fit one dispatch");
            }
            for (o, obj) in [
                Objective::Summary(SummaryKind::PeakForce),
                Objective::Summary(SummaryKind::Impulse),
                Objective::Summary(SummaryKind::FinalForce),
                Objective::sse(y).with_window(0.01, 0.05),
            ]
            .into_iter()
            .enumerate()
            {
                let mk = |seg: Option<u32>| {
                    let mut s = Session::builder(model, pr.clone(), b)
                        .vary(&fl_params(model))
                        .objective(obj.clone());
                    if let Some(seg) = seg {
                        s = s.gpu_segment_steps(seg);
                    }
                    gpu(s).evaluate(&c).unwrap()
                };
                let whole = mk(None);
                for seg in [1, 7] {
                    let split = mk(Some(seg));
                    for j in 0..b {
                        let (a, w) = (split[j], whole[j]);
                        assert_eq!(
                            a.to_bits(),
                            w.to_bits(),
                            "{model} objective {o}, segments of {seg} (default {per} of {steps}): \
                             index {j}: split {a} vs whole {w}"
                        );
                    }
                }
            }
            // the run path's knob: the same trajectory bit for bit
            let pop = {
                let [f, l] = fl_params(model);
                Population::builder(model, b)
                    .set_each(f, (0..b).map(|j| c[2 * j]).collect())
                    .set_each(l, (0..b).map(|j| c[2 * j + 1]).collect())
                    .build()
                    .unwrap()
            };
            let mut p = pr.clone();
            p.record = Record {
                channels: vec!["force".into()],
                every: 1,
            };
            let run = |limit: u32| {
                let mut g = GpuBackend::with_context(shared_gpu_context());
                g.segment_limit = limit;
                g.run(&pop, &p).unwrap().trajectories.unwrap().data[0].clone()
            };
            let (whole, split) = (run(u32::MAX), run(7));
            for (k, (a, w)) in split.iter().zip(&whole).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    w.to_bits(),
                    "{model} run, segments of 7: index {k}: split {a} vs whole {w}"
                );
            }
        }
    });
}

/// Measured max over candidates of max_q |g_gpu − g_cpu| / max_q |g_cpu|
/// (and the same of the value) of martins1998's GPU gradients against the
/// cpu-f64 dual-number gradients, per objective (sse, peak_force, impulse,
/// final_force): [60 steps, 2000 steps in segments of 64, 20 000 steps in
/// the default segments, 1260 steps each]. AMD EPYC, gpu = Mesa llvmpipe
/// (on issue25-segments over 659f589). Limit: 3x each, at least 3.6e-7.
const GRAD_MEASURED: &[[f64; 3]] = &[
    [4.22e-6, 1.95e-5, 2.05e-5], // sse
    [6.92e-7, 2.16e-5, 2.12e-5], // peak_force
    [4.66e-7, 1.81e-5, 2.97e-5], // impulse
    [7.57e-7, 4.61e-5, 5.28e-5], // final_force
];

/// martins1998's gradient session across many segments: on the 60-step
/// protocol, forced segments of 1 and 7 steps give the single dispatch's
/// values and gradients bit for bit (the dual state and accumulators
/// carry as f32 bits); on it, on 2000 steps in segments of 64 and on
/// 20 000 steps in the segments the loop budget gives, the values and
/// gradients match cpu-f64's within 3x the figure measured
/// ([`GRAD_MEASURED`]).
#[test]
fn gpu_gradient_session_in_segments_martins1998() {
    let m = ModelId::Martins1998;
    let b = 3;
    let c = candidates(b);
    with_gpu(|_| {
        let mut lines = Vec::new();
        for (ko, kind) in ["sse", "peak_force", "impulse", "final_force"]
            .into_iter()
            .enumerate()
        {
            let mut worst = [0.0f64; 3];
            for (len, (duration, seg)) in [(0.06, None), (2.0, Some(64)), (20.0, None)]
                .into_iter()
                .enumerate()
            {
                let pr = if len == 0 {
                    proto(m)
                } else {
                    long_proto(m, duration, 1e-3)
                };
                let (steps, per) = per_dispatch(m, &pr);
                if len == 2 {
                    assert!(steps.div_ceil(per) > 4, "{steps} steps, {per} per dispatch");
                }
                let obj = match ko {
                    0 => Objective::sse(target(&pr)),
                    1 => Objective::Summary(SummaryKind::PeakForce),
                    2 => Objective::Summary(SummaryKind::Impulse),
                    _ => Objective::Summary(SummaryKind::FinalForce),
                };
                let mk = || {
                    Session::builder(m, pr.clone(), b)
                        .vary(&VARY)
                        .objective(obj.clone())
                };
                let with = |seg: Option<u32>| {
                    let s = match seg {
                        Some(n) => mk().gpu_segment_steps(n),
                        None => mk(),
                    };
                    gpu(s).evaluate_with_gradient(&c).unwrap()
                };
                let (vg, gg) = with(seg);
                if len == 0 {
                    for n in [1, 7] {
                        let (vs, gs) = with(Some(n));
                        for (j, (a, w)) in vs.iter().zip(&vg).chain(gs.iter().zip(&gg)).enumerate()
                        {
                            assert_eq!(
                                a.to_bits(),
                                w.to_bits(),
                                "{kind}, segments of {n}: index {j} (values, then gradients): \
                                 split {a} vs single dispatch {w}"
                            );
                        }
                    }
                }
                let (vc, gc) = mk()
                    .build(BackendKind::CpuF64)
                    .unwrap()
                    .evaluate_with_gradient(&c)
                    .unwrap();
                let lim = match GRAD_MEASURED.get(ko) {
                    Some(v) if !measuring() => (3.0 * v[len]).max(3.6e-7),
                    _ => f64::INFINITY,
                };
                for j in 0..b {
                    let e = rel(vg[j], vc[j]);
                    worst[len] = worst[len].max(e);
                    assert!(
                        e <= lim,
                        "{kind} {steps} steps: value: index {j}: gpu {} vs cpu-f64 {}: rel {e:e} > {lim:e}",
                        vg[j],
                        vc[j]
                    );
                    let g = &gc[4 * j..4 * j + 4];
                    let scale = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    for q in 0..4 {
                        let i = 4 * j + q;
                        let e = (gg[i] - gc[i]).abs() / scale;
                        worst[len] = worst[len].max(e);
                        assert!(
                            e <= lim,
                            "{kind} {steps} steps: d/d{}: index {i} (candidate {j}): gpu {} vs cpu-f64 {}: \
                             |diff| / max |g| {e:e} > {lim:e} (3 x measured)",
                            VARY[q],
                            gg[i],
                            gc[i]
                        );
                    }
                }
            }
            lines.push(format!(
                "    [{:.2e}, {:.2e}, {:.2e}], // {kind}",
                worst[0], worst[1], worst[2]
            ));
        }
        println!("{}", lines.join("\n"));
        assert!(
            measuring() || GRAD_MEASURED.len() == 4,
            "GRAD_MEASURED: add the four lines printed above"
        );
    });
}
