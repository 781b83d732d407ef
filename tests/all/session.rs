//! Tests: optimisation sessions (persistent evaluation, objectives,
//! gradients, identification, bad input).

use crate::common::{shared_gpu_context, with_gpu};
use hillbatch::backend::cpu::CpuBackend;
use hillbatch::backend::Backend;
use hillbatch::session::identify::{identify, IdentifyConfig};
use hillbatch::session::{Objective, Session, SummaryKind};
use hillbatch::{BackendKind, Error, ModelId, Path, Population, Protocol, Record};

/// A 60 ms protocol: a slow stretch of the rest length under a 30 ms pulse.
pub(crate) fn proto(model: ModelId) -> Protocol {
    let info = model.info();
    let lref = model.reference_length(&info.defaults());
    let mut p = Protocol::new(
        0.06,
        1e-3,
        Path::Sine {
            offset: lref,
            amplitude: 0.05 * lref,
            frequency: 5.0,
            phase: 0.0,
        },
        Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.005,
            t_off: 0.035,
        },
    );
    if info.drive == hillbatch::model::DriveKind::Activation {
        p.drive = hillbatch::PathSet::Shared(Path::Pulse {
            low: 0.05,
            high: 0.9,
            t_on: 0.005,
            t_off: 0.035,
        });
    }
    if info.drive == hillbatch::model::DriveKind::TargetLength {
        // lifemod-pid: the drive is a target length, and the length follows a
        // 5 kg hanging mass (the PID model needs a load)
        p.drive = hillbatch::PathSet::Shared(Path::Step {
            before: lref,
            after: 0.97 * lref,
            t0: 0.01,
        });
        p.load = Some(hillbatch::protocol::LoadSet::Shared(
            hillbatch::protocol::Load {
                mass: 5.0,
                x0: lref,
                v0: 0.0,
                force: 0.0,
                force_after: None,
                t_step: 0.0,
                gravity: 9.81,
                stiffness: 0.0,
                rest: 0.0,
                damping: 0.0,
            },
        ));
    }
    p
}

pub(crate) const VARY: [&str; 4] = ["F0", "L0", "tau_rise", "tau_fall"];

/// Candidates around the defaults: F0, L0, tau_rise, tau_fall scaled per candidate.
pub(crate) fn candidates(b: usize) -> Vec<f64> {
    let mut c = Vec::new();
    for j in 0..b {
        let s = 1.0 + 0.05 * j as f64;
        // L0 such that lambda_f = L/L0 never hits f_PE's kink at 1 on a sample (t = 0, sine peak)
        c.extend([
            1000.0 * s,
            0.1 * (1.013 + 0.021 * j as f64),
            0.01 * s,
            0.04 / s,
        ]);
    }
    c
}

/// The force trajectories `[candidate][sample]` of a one-shot `run`.
fn run_forces(backend: &mut dyn Backend, cands: &[f64], proto: &Protocol) -> Vec<Vec<f64>> {
    let b = cands.len() / 4;
    let mut pb = Population::builder(ModelId::Martins1998, b);
    for (q, n) in VARY.iter().enumerate() {
        pb = pb.set_each(n, (0..b).map(|j| cands[4 * j + q]).collect());
    }
    let pop = pb.build().unwrap();
    let mut p = proto.clone();
    p.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let r = backend.run(&pop, &p).unwrap();
    let tr = r.trajectories.unwrap();
    let ns = tr.times.len();
    (0..b)
        .map(|j| (0..ns).map(|k| tr.data[0][k * b + j]).collect())
        .collect()
}

/// A target: the default muscle's force, plus a ramp so no candidate fits exactly.
pub(crate) fn target(proto: &Protocol) -> Vec<f64> {
    let f = run_forces(&mut CpuBackend::<f64>::new(), &candidates(1), proto);
    f[0].iter()
        .enumerate()
        .map(|(k, v)| v * 0.9 + 2.0 * k as f64)
        .collect()
}

fn open(name: &str, b: Session_Builder) -> Session {
    match name {
        "cpu-f64" => b.build(BackendKind::CpuF64).unwrap(),
        "cpu-f32" => b.build(BackendKind::CpuF32).unwrap(),
        _ => b.build_gpu(shared_gpu_context()).unwrap(),
    }
}

#[allow(non_camel_case_types)]
type Session_Builder = hillbatch::session::SessionBuilder;

/// Runs `f(name, backend)` on cpu-f64, cpu-f32 and gpu (gpu inside `with_gpu`).
fn each(mut f: impl FnMut(&str, &mut dyn Backend)) {
    f("cpu-f64", &mut CpuBackend::<f64>::new());
    f("cpu-f32", &mut CpuBackend::<f32>::new());
    with_gpu(|b| f("gpu", b));
}

fn close(what: &str, i: usize, a: f64, b: f64, rtol: f64, atol: f64) {
    assert!(
        (a - b).abs() <= atol + rtol * b.abs(),
        "{what}: index {i}: session {a} vs reference {b} (rtol {rtol}, atol {atol})"
    );
}

/// Session objectives equal the objective recomputed from one-shot `run`
/// trajectories of the same candidates on the same backend. Tolerances
/// (rtol, atol), measured on AMD EPYC at 907e87c as the worst share of the
/// former bounds (rtol 1e-12 / 1e-5 / 1e-4, atol 1e-9 each): cpu-f64
/// 1.1e-3 (the windowed SSE), cpu-f32 3.7e-2, gpu 1.7e-3. The f32 paths are
/// held at 5x (another CPU's lanes or GPU may round differently); cpu-f64
/// at 1e-13 relative (3x would be 3e-15, a few ulps of a sum, where another
/// libm or compiler could decide).
#[test]
fn session_matches_one_shot_run() {
    let pr = proto(ModelId::Martins1998);
    let y = target(&pr);
    let n = y.len();
    let w: Vec<f64> = (0..n).map(|k| 1.0 + (k % 3) as f64).collect();
    let (t0, t1) = (0.01, 0.05);
    let c = candidates(6);
    each(|name, backend| {
        let (rtol, atol) = match name {
            "cpu-f64" => (1e-13, 1e-10),
            "cpu-f32" => (1.8e-6, 1.8e-10),
            _ => (8.5e-7, 8.5e-12),
        };
        let forces = run_forces(backend, &c, &pr);
        let objectives = [
            Objective::sse(y.clone())
                .with_weights(w.clone())
                .with_window(t0, t1),
            Objective::sse(y.clone()),
            Objective::Summary(SummaryKind::PeakForce),
            Objective::Summary(SummaryKind::Impulse),
            Objective::Summary(SummaryKind::FinalForce),
        ];
        for (o, obj) in objectives.into_iter().enumerate() {
            let b = Session::builder(ModelId::Martins1998, pr.clone(), 6)
                .vary(&VARY)
                .objective(obj);
            let mut s = open(name, b);
            let v = s.evaluate(&c).unwrap();
            for (j, f) in forces.iter().enumerate() {
                // the objective from the trajectory, by its definition
                let want = match o {
                    0 => (0..n)
                        .filter(|&k| {
                            let t = k as f64 * 1e-3;
                            t >= t0 - 1e-9 && t <= t1 + 1e-9
                        })
                        .map(|k| w[k] * (f[k] - y[k]).powi(2))
                        .sum::<f64>(),
                    1 => (0..n).map(|k| (f[k] - y[k]).powi(2)).sum::<f64>(),
                    2 => f.iter().cloned().fold(f64::MIN, f64::max),
                    3 => (1..n).map(|k| 0.5e-3 * (f[k] + f[k - 1])).sum::<f64>(),
                    _ => f[n - 1],
                };
                close(&format!("{name} objective {o}"), j, v[j], want, rtol, atol);
            }
        }
    });
}

/// Repeated calls reuse the session: the same candidates give the same
/// answer bit for bit, other candidates give what a fresh session gives.
#[test]
fn repeated_evaluate_reuses_state() {
    let pr = proto(ModelId::Martins1998);
    let y = target(&pr);
    each(|name, _| {
        let mk = || {
            open(
                name,
                Session::builder(ModelId::Martins1998, pr.clone(), 4)
                    .vary(&VARY)
                    .objective(Objective::sse(y.clone())),
            )
        };
        let mut s = mk();
        let a = candidates(4);
        let mut b = candidates(4);
        b.reverse();
        let b: Vec<f64> = b.chunks(4).flat_map(|r| [r[3], r[2], r[1], r[0]]).collect();
        let va = s.evaluate(&a).unwrap();
        let vb = s.evaluate(&b).unwrap();
        let va2 = s.evaluate(&a).unwrap();
        assert_eq!(va, va2, "{name}: same candidates, different answers");
        let fresh = mk().evaluate(&b).unwrap();
        assert_eq!(vb, fresh, "{name}: reused session differs from a fresh one");
        assert_ne!(va, vb, "{name}: different candidates gave the same values");
        // a new target is uploaded and used
        s.set_target(vec![0.0; y.len()]).unwrap();
        let v0 = s.evaluate(&a).unwrap();
        let mut s2 = open(
            name,
            Session::builder(ModelId::Martins1998, pr.clone(), 4)
                .vary(&VARY)
                .objective(Objective::sse(vec![0.0; y.len()])),
        );
        assert_eq!(
            v0,
            s2.evaluate(&a).unwrap(),
            "{name}: set_target not applied"
        );
    });
}

/// The parameters each model's gradient test varies: its force and length
/// parameters and, where it has one, an activation time constant.
fn grad_params(model: ModelId) -> Vec<&'static str> {
    let info = model.info();
    let mut v = vec![info.force_param, info.length_param];
    for cand in [
        "tau_rise",
        "tau_act",
        "tau_a",
        "timeconst_act",
        "T_act",
        "tau_fall",
    ] {
        if info.param_index(cand).is_some() && !v.contains(&cand) {
            v.push(info.params[info.param_index(cand).unwrap()].name);
            break;
        }
    }
    v.dedup();
    v
}

/// Central differences of a cpu-f64 session objective at `x`, relative step `rel`.
fn central(s: &mut Session, x: &[f64], rel: f64) -> Vec<f64> {
    let nv = x.len();
    let mut g = vec![0.0; nv];
    for q in 0..nv {
        let h = rel * x[q].abs();
        let mut xp = x.to_vec();
        xp[q] += h;
        let mut xm = x.to_vec();
        xm[q] -= h;
        g[q] = (s.evaluate(&xp).unwrap()[0] - s.evaluate(&xm).unwrap()[0]) / (2.0 * h);
    }
    g
}

/// Measured on 8669ae1 + issue31, AMD EPYC: max |g − g_fd| / max |g_fd|
/// of the cpu-f64 dual-number gradients against central differences, per
/// model, for the SSE and the impulse. Limit: `crate::parity::PARITY_FACTOR`
/// (3) times each, at least 1e-12 (the central differences' own resolution
/// at a relative step of 1e-6). HILLBATCH_PARITY_MEASURE=1 prints the lines.
const CPU_GRAD_MEASURED: &[(&str, [f64; 2])] = &[
    ("martins1998", [1.28e-10, 1.52e-10]),
    ("lsdyna-mat15", [3.13e-11, 5.52e-11]),
    // issue 25: the initial state's tangents are no longer central
    // differences of `init` (which agreed with the central differences of
    // the objective in their own noise) but the dual numbers' own: exact
    // arithmetic for linear-hill's closed form, the implicit function
    // theorem for the bisected equilibria, whose roots the central
    // differences see only to the bisection's resolution; measured again
    ("linear-hill", [4.43e-11, 3.93e-11]),
    ("degroote2016", [2.77e-10, 5.63e-9]),
    ("thelen2003", [7.40e-12, 1.07e-10]),
    ("mujoco", [2.87e-11, 1.49e-10]),
    ("haeufle2014", [5.79e-11, 7.17e-11]),
    // millard2012: 1.06e-10, 2.63e-10 before issue 26; the warm Newton
    // solves (curve inversions, damped velocity) stop at a tolerance, and
    // the dual numbers follow those iterates, so the derivatives moved
    ("millard2012", [3.61e-10, 1.03e-9]),
    ("lifemod-simple", [8.78e-11, 8.06e-10]),
    ("lifemod-hill", [2.36e-12, 1.88e-10]),
    ("lifemod-pid", [1.32e-7, 3.84e-9]),
];

/// Measured on 8669ae1 + issue31, AMD EPYC, gpu = Mesa llvmpipe: max |g −
/// g_fd| / max |g_fd| of the GPU's martins1998 gradients (f32 tangents)
/// against central differences of the cpu-f64 objective, per objective
/// (sse, peak_force, impulse, final_force). Limit: 3 times each.
const GPU_GRAD_MEASURED: &[f64] = &[3.22e-6, 6.92e-7, 4.66e-7, 7.56e-7];

pub(crate) fn measuring() -> bool {
    std::env::var("HILLBATCH_PARITY_MEASURE").as_deref() == Ok("1")
}

/// cpu-f64 dual-number gradients of the SSE and the impulse match central
/// differences (relative step 1e-6) for every model: max |g − g_fd| /
/// max |g_fd| within 3x the figure measured ([`CPU_GRAD_MEASURED`]).
#[test]
fn cpu_f64_gradients_match_central_differences_every_model() {
    for model in ModelId::ALL {
        let info = model.info();
        let pr = proto(model);
        let names = grad_params(model);
        let x: Vec<f64> = names
            .iter()
            .map(|n| info.params[info.param_index(n).unwrap()].default * 1.03)
            .collect();
        // target: the default muscle's force scaled, so the residual is not zero
        let mut t = Session::builder(model, pr.clone(), 1)
            .objective(Objective::Summary(SummaryKind::PeakForce))
            .build(BackendKind::CpuF64)
            .unwrap();
        let _ = t.evaluate(&[]).unwrap();
        let n = t.samples();
        let pop = Population::builder(model, 1).build().unwrap();
        let mut p2 = pr.clone();
        p2.record = Record {
            channels: vec!["force".into()],
            every: 1,
        };
        let y: Vec<f64> = CpuBackend::<f64>::new()
            .run(&pop, &p2)
            .unwrap()
            .trajectories
            .unwrap()
            .data[0]
            .iter()
            .map(|v| 0.8 * v)
            .collect();
        assert_eq!(y.len(), n);
        let mut worst = [0.0f64; 2];
        for obj in [Objective::sse(y), Objective::Summary(SummaryKind::Impulse)] {
            let mut s = Session::builder(model, pr.clone(), 1)
                .vary(&names)
                .objective(obj.clone())
                .build(BackendKind::CpuF64)
                .unwrap();
            let (v, g) = s.evaluate_with_gradient(&x).unwrap();
            assert!(v[0].is_finite());
            let fd = central(&mut s, &x, 1e-6);
            let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let ko = if matches!(obj, Objective::Summary(_)) {
                1
            } else {
                0
            };
            let lim = match CPU_GRAD_MEASURED.iter().find(|(m, _)| *m == model.id()) {
                Some((_, v)) if !measuring() => (3.0 * v[ko]).max(1e-12),
                _ => f64::INFINITY,
            };
            for q in 0..names.len() {
                let e = (g[q] - fd[q]).abs() / scale;
                worst[ko] = worst[ko].max(e);
                assert!(
                    e <= lim,
                    "{model} {obj:?}: d/d{}: dual {} vs central {}: |diff| / max |g_fd| {e:e} > {lim:e} (3 x measured)",
                    names[q],
                    g[q],
                    fd[q]
                );
            }
        }
        println!(
            "    ({:?}, [{:.2e}, {:.2e}]),",
            model.id(),
            worst[0],
            worst[1]
        );
        assert!(
            measuring() || CPU_GRAD_MEASURED.iter().any(|(m, _)| *m == model.id()),
            "{model}: no CPU_GRAD_MEASURED entry (add the line printed above)"
        );
    }
}

/// The GPU's dual twin of martins1998 matches central differences of the
/// cpu-f64 objective (relative step 1e-6) for F0, L0, tau_rise, tau_fall
/// and each objective kind, for several candidates in one batch: max
/// |g − g_fd| / max |g_fd| within 3x the figure measured per objective
/// ([`GPU_GRAD_MEASURED`]; f32 tangents over 60 steps).
#[test]
fn gpu_gradients_match_central_differences_martins1998() {
    let pr = proto(ModelId::Martins1998);
    let y = target(&pr);
    let c = candidates(3);
    with_gpu(|_| {
        for (ko, obj) in [
            Objective::sse(y.clone()),
            Objective::Summary(SummaryKind::PeakForce),
            Objective::Summary(SummaryKind::Impulse),
            Objective::Summary(SummaryKind::FinalForce),
        ]
        .into_iter()
        .enumerate()
        {
            let lim = if measuring() || GPU_GRAD_MEASURED.len() != 4 {
                f64::INFINITY
            } else {
                3.0 * GPU_GRAD_MEASURED[ko]
            };
            let mut worst: f64 = 0.0;
            let mut g = Session::builder(ModelId::Martins1998, pr.clone(), 3)
                .vary(&VARY)
                .objective(obj.clone())
                .build_gpu(shared_gpu_context())
                .unwrap();
            let (vg, gg) = g.evaluate_with_gradient(&c).unwrap();
            let mut cpu = Session::builder(ModelId::Martins1998, pr.clone(), 1)
                .vary(&VARY)
                .objective(obj.clone())
                .build(BackendKind::CpuF64)
                .unwrap();
            for j in 0..3 {
                let x = &c[4 * j..4 * j + 4];
                let v = cpu.evaluate(x).unwrap()[0];
                // measured (AMD EPYC, 907e87c) 4.2e-2 of the former (1e-4,
                // 1e-6) (the SSE); held at 5x (f32 on the device)
                close(&format!("gpu {obj:?} value"), j, vg[j], v, 2.1e-5, 2.1e-7);
                let fd = central(&mut cpu, x, 1e-6);
                let scale = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for q in 0..4 {
                    let e = (gg[4 * j + q] - fd[q]).abs() / scale;
                    worst = worst.max(e);
                    assert!(
                        e <= lim,
                        "gpu objective {ko}: candidate {j} d/d{}: dual {} vs central {}: |diff| / max |g_fd| {e:e} > {lim:e} (3 x measured)",
                        VARY[q],
                        gg[4 * j + q],
                        fd[q]
                    );
                }
            }
            let kinds = ["sse", "peak_force", "impulse", "final_force"];
            println!("gpu gradient {}: measured {worst:.2e}", kinds[ko]);
        }
        assert!(
            measuring() || GPU_GRAD_MEASURED.len() == 4,
            "GPU_GRAD_MEASURED: add the four figures printed above"
        );
    });
}

/// Measured on the change that generated them (issue 25; AMD EPYC, gpu = Mesa llvmpipe): max |g_gpu −
/// g_cpu| / max |g_cpu| of each traced model's generated GPU gradient
/// (f32 tangents) against the cpu-f64 dual-number gradient, per objective
/// (the SSE against a target, the impulse), 3 candidates of the 60 ms
/// protocol. Limit: 3 times each, at least 1e-6.
const GPU_GRAD_VS_DUAL_MEASURED: &[(&str, [f64; 2])] = &[
    ("martins1998", [3.11e-7, 5.39e-7]),
    ("degroote2016", [1.19e-6, 1.21e-6]),
    ("linear-hill", [7.43e-7, 1.59e-6]),
    ("mujoco", [2.72e-7, 3.74e-7]),
    ("lifemod-simple", [1.80e-6, 1.47e-7]),
    ("lifemod-hill", [9.99e-6, 9.30e-6]),
    ("thelen2003", [1.01e-6, 6.61e-7]),
    ("haeufle2014", [9.49e-6, 2.76e-6]),
    ("lifemod-pid", [3.32e-4, 3.35e-6]),
    ("lsdyna-mat15", [1.84e-6, 9.47e-6]),
    ("millard2012", [5.54e-6, 4.77e-6]),
];

/// Every traced model's generated GPU gradient (forward mode on its trace,
/// [`hillbatch::trace::gradient`]) matches the cpu-f64 dual numbers for its
/// force and length parameters and an activation time constant, for the
/// SSE and the impulse, 3 candidates in one batch.
#[test]
fn gpu_generated_gradients_match_cpu_dual_every_traced_model() {
    with_gpu(|_| {
        for model in ModelId::ALL {
            let info = model.info();
            // lifemod-pid's protocol has a load (a hanging mass): its
            // length and velocity are state, with tangents
            let pr = proto(model);
            let names = grad_params(model);
            let nv = names.len();
            let mut c = vec![];
            for j in 0..3 {
                for n in &names {
                    c.push(
                        info.params[info.param_index(n).unwrap()].default
                            * (0.97 + 0.03 * j as f64),
                    );
                }
            }
            let y = crate::session_segments::fl_target(model, &pr);
            let mut worst = [0.0f64; 2];
            for (ko, obj) in [Objective::sse(y), Objective::Summary(SummaryKind::Impulse)]
                .into_iter()
                .enumerate()
            {
                let mut g = Session::builder(model, pr.clone(), 3)
                    .vary(&names)
                    .objective(obj.clone())
                    .build_gpu(shared_gpu_context())
                    .unwrap();
                let (vg, gg) = g.evaluate_with_gradient(&c).unwrap();
                let mut cpu = Session::builder(model, pr.clone(), 3)
                    .vary(&names)
                    .objective(obj.clone())
                    .build(BackendKind::CpuF64)
                    .unwrap();
                let (vc, gc) = cpu.evaluate_with_gradient(&c).unwrap();
                let lim = match GPU_GRAD_VS_DUAL_MEASURED
                    .iter()
                    .find(|(m, _)| *m == model.id())
                {
                    Some((_, v)) if !measuring() => (3.0 * v[ko]).max(1e-6),
                    _ => f64::INFINITY,
                };
                for j in 0..3 {
                    close(
                        &format!("{model} gpu {obj:?} value"),
                        j,
                        vg[j],
                        vc[j],
                        1e-3,
                        1e-9,
                    );
                    let row = &gc[j * nv..(j + 1) * nv];
                    let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for q in 0..nv {
                        let e = (gg[j * nv + q] - row[q]).abs() / scale;
                        worst[ko] = worst[ko].max(e);
                        assert!(
                            e <= lim,
                            "{model} objective {ko}: candidate {j} d/d{}: gpu {} vs cpu-f64 dual {}: \
                             |diff| / max |g| {e:e} > {lim:e} (3 x measured)",
                            names[q],
                            gg[j * nv + q],
                            row[q]
                        );
                    }
                }
            }
            println!(
                "    ({:?}, [{:.2e}, {:.2e}]),",
                model.id(),
                worst[0],
                worst[1]
            );
            assert!(
                measuring()
                    || GPU_GRAD_VS_DUAL_MEASURED
                        .iter()
                        .any(|(m, _)| *m == model.id()),
                "{model}: no GPU_GRAD_VS_DUAL_MEASURED entry (add the line printed above)"
            );
        }
    });
}

/// L-BFGS restarts in one batch recover F0, L0, tau_rise and tau_fall of a
/// noisy (1 % of peak, seed 7) martins1998 trace within 3 % (cpu-f64).
#[test]
fn identification_recovers_known_parameters() {
    let cfg = IdentifyConfig {
        restarts: 8,
        max_iters: 40,
        duration: 0.3,
        backend: BackendKind::CpuF64,
        ..IdentifyConfig::default()
    };
    let r = identify(&cfg).unwrap();
    for q in 0..4 {
        assert!(
            r.rel_err[q].abs() < 0.03,
            "parameter {q}: recovered {} vs truth {} (rel err {})",
            r.recovered[q],
            r.truth[q],
            r.rel_err[q]
        );
    }
}

/// Bad input is a clear error: wrong candidate count, NaN or out-of-range
/// candidate, target length mismatch, unknown or duplicate parameter,
/// gradients where there are none.
#[test]
fn session_bad_input_errors() {
    let pr = proto(ModelId::Martins1998);
    let mk = |obj: Objective, vary: &[&str], kind| {
        Session::builder(ModelId::Martins1998, pr.clone(), 2)
            .vary(vary)
            .objective(obj)
            .build(kind)
    };
    let peak = Objective::Summary(SummaryKind::PeakForce);
    let mut s = mk(peak.clone(), &["F0", "L0"], BackendKind::CpuF64).unwrap();
    let e = s.evaluate(&[1000.0, 0.1, 1000.0]).unwrap_err().to_string();
    assert!(e.contains("candidates") && e.contains("3"), "{e}");
    let e = s.evaluate(&[1000.0, 0.1, f64::NAN, 0.1]).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidField { muscle: 1, field, .. } if field == "F0"),
        "{e}"
    );
    let e = s.evaluate(&[1000.0, -0.1, 1000.0, 0.1]).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidField { muscle: 0, field, .. } if field == "L0"),
        "{e}"
    );
    let e = mk(Objective::sse(vec![0.0; 5]), &["F0"], BackendKind::CpuF64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("objective.target") && e.contains("61"), "{e}");
    let e = mk(peak.clone(), &["F0", "nope"], BackendKind::CpuF64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope") && e.contains("tau_rise"), "{e}");
    let e = mk(peak.clone(), &["F0", "F0"], BackendKind::CpuF64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("twice"), "{e}");
    let e = mk(
        Objective::sse(vec![0.0; 61]).with_weights(vec![-1.0; 61]),
        &["F0"],
        BackendKind::CpuF64,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("weights"), "{e}");
    let mut s32 = mk(peak.clone(), &["F0"], BackendKind::CpuF32).unwrap();
    let e = s32
        .evaluate_with_gradient(&[1000.0, 1000.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cpu-f32"), "{e}");
    with_gpu(|_| {
        let mut g = Session::builder(ModelId::Martins1998, pr.clone(), 2)
            .vary(&["F0", "k_D"])
            .objective(peak.clone())
            .build_gpu(shared_gpu_context())
            .unwrap();
        let e = g.evaluate(&[1000.0, 0.0, f64::INFINITY, 0.0]).unwrap_err();
        assert!(matches!(e, Error::InvalidField { muscle: 1, .. }), "{e}");
    });
}

fn naga_module(label: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{label}: WGSL parse error:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{label}: WGSL validation error: {e:?}"));
    module
}

fn struct_span(m: &naga::Module, name: &str) -> usize {
    m.types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => Some(*span as usize),
            _ => None,
        })
        .unwrap_or_else(|| panic!("struct {name}"))
}

/// The session's shaders parse and validate with naga: the gradient module
/// of every traced model, for its first parameter, for its force and length
/// parameters and for 16 (or all) of its parameters; its `Config` has
/// `GpuConfig`'s size; the objective pass's `ObjConfig` 16 bytes.
#[test]
fn session_shaders_validate() {
    for model in ModelId::ALL {
        let info = model.info();
        let np = info.params.len();
        let fl = vec![
            info.param_index(info.force_param).unwrap(),
            info.param_index(info.length_param).unwrap(),
        ];
        let many: Vec<usize> = (0..np.min(16)).collect();
        for (vary, load) in [
            (vec![0], false),
            (fl.clone(), false),
            (fl, true),
            (many, true),
        ] {
            let src = hillbatch::session::grad_source(model, &vary, load);
            let g = naga_module(&format!("gradient {model} {vary:?} load {load}"), &src);
            assert_eq!(
                struct_span(&g, "Config"),
                std::mem::size_of::<hillbatch::backend::gpu::GpuConfig>()
            );
        }
    }
    let o = naga_module("objective", &hillbatch::session::objective_source());
    assert_eq!(struct_span(&o, "ObjConfig"), 16);
}

/// The chain's linearised one-CE case (seed eqs. A.1–A.6, as in
/// `chain::closed_form_linearised_one_ce`): the fixed-end force is
/// `F(t) = F0 exp(−γ t)`, `γ = F0 (1 + A_rel) / (m B_rel l_M_opt)`,
/// `F0 = q F_max`, `m = M/2`, with the force–length relation made flat.
fn chain_closed_form_force(f_max: f64, a_rel: f64, t: f64) -> f64 {
    let (big_m, l, b_rel) = (0.0065, 0.015, 1.0);
    let gamma = f_max * (1.0 + a_rel) / (big_m / 2.0 * b_rel * l);
    f_max * (-gamma * t).exp()
}

fn chain_session(name: &str, objective: Objective) -> Session {
    use hillbatch::chain::ChainProtocol;
    // τ = 1/γ of F_max = 30 N, A_rel = 0.1; 20 τ in steps of τ/20
    let tau = 1.0 / (30.0 * 1.1 / (0.0065 / 2.0 * 0.015));
    let mut proto = ChainProtocol::new(20.0 * tau, tau / 20.0);
    proto.rtol = 1e-11;
    proto.atol = 1e-12;
    let b = Session::chain_builder(proto, 4)
        .vary(&["F_max", "A_rel"])
        .set("fv_linear", 1.0)
        .set("dW_asc", 1000.0)
        .objective(objective);
    open(name, b)
}

/// Sessions of the gunther2012-chain (issue 14): each candidate's objective
/// against the seed's closed form of the linearised one-CE chain, on
/// cpu-f64 (adaptive ROS2, rtol 1e-11) and on cpu-f32 and gpu (fixed-step
/// ROS2 in f32). Objectives: the peak force (= F0 at t = 0), the
/// trapezoidal impulse of the closed-form samples, and the SSE against the
/// closed form of candidate 0. Tolerances (peak, impulse, SSE), relative to
/// the closed form (the SSE as its root, to F_max √n), measured on AMD EPYC
/// at 907e87c: the peak 0 on every backend (it is the initial force), held
/// at 1e-13; cpu-f64 impulse 5.6e-10, SSE 2.5e-11, held at 3x; cpu-f32 and
/// gpu (fixed steps of τ/160 in f32) impulse 1.0e-4, SSE 6.6e-6, held at 5x
/// (another CPU's lanes or GPU may round differently).
#[test]
fn chain_session_matches_closed_form() {
    let cands = [30.0, 0.1, 27.0, 0.1, 30.0, 0.15, 33.0, 0.08];
    let check = |name: &str| {
        let (tol, tol_imp, tol_sse) = if name == "cpu-f64" {
            (1e-13, 1.7e-9, 7.4e-11)
        } else {
            (1e-13, 5.2e-4, 3.3e-5)
        };
        let mut peak = chain_session(name, Objective::Summary(SummaryKind::PeakForce));
        assert_eq!(peak.backend(), name);
        assert_eq!(peak.vary(), vec!["F_max", "A_rel"]);
        let n = peak.samples();
        assert_eq!(n, 401, "20 τ in steps of τ/20, t = 0 included");
        let tau = 1.0 / (30.0 * 1.1 / (0.0065 / 2.0 * 0.015));
        let dt = tau / 20.0;
        let exact = |j: usize| -> Vec<f64> {
            (0..n)
                .map(|k| chain_closed_form_force(cands[2 * j], cands[2 * j + 1], k as f64 * dt))
                .collect()
        };
        let v = peak.evaluate(&cands).unwrap();
        for j in 0..4 {
            close(
                &format!("{name} chain peak"),
                j,
                v[j],
                cands[2 * j],
                tol,
                0.0,
            );
        }
        let mut imp = chain_session(name, Objective::Summary(SummaryKind::Impulse));
        let v = imp.evaluate(&cands).unwrap();
        for j in 0..4 {
            let f = exact(j);
            let trap: f64 = f.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
            close(
                &format!("{name} chain impulse"),
                j,
                v[j],
                trap,
                tol_imp,
                0.0,
            );
        }
        let target = exact(0);
        let mut sse = chain_session(name, Objective::sse(target.clone()));
        let v = sse.evaluate(&cands).unwrap();
        for j in 0..4 {
            let f = exact(j);
            let j_exact: f64 = f.iter().zip(&target).map(|(a, b)| (a - b).powi(2)).sum();
            let scale = 30.0 * (n as f64).sqrt();
            close(
                &format!("{name} chain sse root"),
                j,
                v[j].sqrt(),
                j_exact.sqrt(),
                0.0,
                tol_sse * scale,
            );
        }
        // a candidate further from the target costs more
        assert!(
            v[0] < v[1] && v[0] < v[2] && v[0] < v[3],
            "{name}: sse {v:?}"
        );
        eprintln!(
            "chain session {name}: peak, impulse and sse match the closed form (tol {tol:e}, {tol_imp:e}, {tol_sse:e})"
        );
    };
    check("cpu-f64");
    check("cpu-f32");
    with_gpu(|_| check("gpu"));
}

/// A chain session's bad input: an unknown parameter, a candidate out of
/// range (the error names the candidate and the field), a gradient.
#[test]
fn chain_session_bad_input() {
    use hillbatch::chain::ChainProtocol;
    let proto = ChainProtocol::new(1e-4, 1e-6);
    let e = Session::chain_builder(proto.clone(), 1)
        .vary(&["F0"])
        .build(BackendKind::CpuF64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("F0") && e.contains("gunther2012-chain"), "{e}");
    let mut s = Session::chain_builder(proto, 2)
        .vary(&["F_max", "I_M"])
        .build(BackendKind::CpuF64)
        .unwrap();
    let e = s.evaluate(&[30.0, 1.0, 30.0, 2.5]).unwrap_err().to_string();
    assert!(e.contains("muscle 1") && e.contains("I_M"), "{e}");
    let e = s.evaluate(&[30.0, 1.0, -3.0, 2.0]).unwrap_err().to_string();
    assert!(e.contains("muscle 1") && e.contains("F_max"), "{e}");
    // gradients on cpu-f64 (the CE count's is 0: it is a count), not on cpu-f32
    let (_, g) = s.evaluate_with_gradient(&[30.0, 1.0, 30.0, 2.0]).unwrap();
    assert_eq!((g.len(), g[1], g[3]), (4, 0.0, 0.0), "{g:?}");
    assert!(s.gradient_support().is_ok());
    let mut f32s = Session::chain_builder(ChainProtocol::new(1e-4, 1e-6), 1)
        .vary(&["F_max"])
        .build(BackendKind::CpuF32)
        .unwrap();
    let e = f32s
        .evaluate_with_gradient(&[30.0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cpu-f64") && e.contains("gunther2012-chain"),
        "{e}"
    );
}

/// Measured at the change that gave chain sessions their gradients (issue
/// 25, item 5; AMD EPYC): max over candidates and parameters of |g − g_exact|
/// / max |g_exact| per objective (peak, impulse, SSE; the max over the
/// candidates), g_exact the derivative of the closed form's samples. Held at 3x (at least 1e-12).
const CHAIN_GRAD_MEASURED: [f64; 3] = [0.0, 4.28e-9, 2.09e-9];

/// Chain sessions' gradients on cpu-f64 (forward mode on the CPU through
/// the adaptive ROS2) against the derivatives of the seed's closed form of
/// the linearised one-CE chain (`F = F_max exp(−γ t)`, `γ = F_max (1 +
/// A_rel) / (m B_rel l)`: `∂F/∂F_max = exp(−γt)(1 − γt)`, `∂F/∂A_rel =
/// −F_max t γ exp(−γt) / (1 + A_rel)`), for the peak, the trapezoidal
/// impulse and the SSE against candidate 0's closed form.
#[test]
fn chain_session_gradient_matches_the_closed_form() {
    let cands = [30.0, 0.1, 27.0, 0.1, 30.0, 0.15, 33.0, 0.08];
    let tau = 1.0 / (30.0 * 1.1 / (0.0065 / 2.0 * 0.015));
    let dt = tau / 20.0;
    let n = 401;
    let (big_m, l, b_rel) = (0.0065, 0.015, 1.0);
    // samples and their derivatives (F_max, A_rel) of candidate j
    let exact = |j: usize| -> Vec<(f64, f64, f64)> {
        let (fm, ar) = (cands[2 * j], cands[2 * j + 1]);
        let gamma = fm * (1.0 + ar) / (big_m / 2.0 * b_rel * l);
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let e = (-gamma * t).exp();
                (
                    fm * e,
                    e * (1.0 - gamma * t),
                    -fm * t * gamma * e / (1.0 + ar),
                )
            })
            .collect()
    };
    let target: Vec<f64> = exact(0).iter().map(|s| s.0).collect();
    let objectives = [
        Objective::Summary(SummaryKind::PeakForce),
        Objective::Summary(SummaryKind::Impulse),
        Objective::sse(target.clone()),
    ];
    let mut worst = [0.0f64; 3];
    for (ko, obj) in objectives.into_iter().enumerate() {
        let mut s = chain_session("cpu-f64", obj);
        let (v, g) = s.evaluate_with_gradient(&cands).unwrap();
        let v0 = s.evaluate(&cands).unwrap();
        // the objective's derivative from the samples' (peak: t = 0)
        let d: Vec<[f64; 2]> = (0..4)
            .map(|j| {
                let f = exact(j);
                let c = |s: &(f64, f64, f64), q: usize| if q == 0 { s.1 } else { s.2 };
                std::array::from_fn(|q| match ko {
                    0 => c(&f[0], q),
                    1 => f
                        .windows(2)
                        .map(|w| 0.5 * (c(&w[0], q) + c(&w[1], q)) * dt)
                        .sum(),
                    _ => f
                        .iter()
                        .zip(&target)
                        .map(|(s, y)| 2.0 * (s.0 - y) * c(s, q))
                        .sum(),
                })
            })
            .collect();
        // relative to the objective's largest component over the candidates
        // (candidate 0 sits at the SSE's minimum, where both are 0)
        let scale = d.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        for j in 0..4 {
            // the value is evaluate's
            close("chain gradient value", j, v[j], v0[j], 1e-12, 1e-300);
            for q in 0..2 {
                let e = (g[2 * j + q] - d[j][q]).abs() / scale;
                worst[ko] = worst[ko].max(e);
                let lim = if measuring() {
                    f64::INFINITY
                } else {
                    (3.0 * CHAIN_GRAD_MEASURED[ko]).max(1e-12)
                };
                assert!(
                    e <= lim,
                    "objective {ko}, candidate {j}, d/d{}: session {} vs closed form {}: \
                     |diff| / max |g| {e:e} > {lim:e}",
                    ["F_max", "A_rel"][q],
                    g[2 * j + q],
                    d[j][q]
                );
            }
        }
    }
    println!(
        "chain gradient vs closed form (peak, impulse, sse): [{:.2e}, {:.2e}, {:.2e}]",
        worst[0], worst[1], worst[2]
    );
}
