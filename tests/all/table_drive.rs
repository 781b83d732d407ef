//! Table drives at the integrator's order (issue 30).
//!
//! A table path's stages read the piece of their substep
//! (`paths::eval_path_table`), so RK4 converges on a table-driven protocol
//! as it does on the same protocol given analytically; a cubic table of a
//! sampled sine agrees with the sine. Protocol (the issue's, shortened to
//! 0.4 s): one muscle at the model's defaults, the MTU length
//! `0.30 + 0.01 sin(2π·2t)` m, the excitation `0.5 + 0.45 sin(2π·3t)` as a
//! 1 ms table (linear) in every case. The figures of the full 1 s protocol
//! are in BENCHMARKS.md ("Table drives"), from `examples/table_drive.rs`.

use crate::common::*;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::curves::Interpolation;
use hillbatch::{ModelId, Path, Population, Protocol, Record};

const DURATION: f64 = 0.4;
const REF_SUBSTEPS: u32 = 512;

fn sampled(f: impl Fn(f64) -> f64, interpolation: Interpolation) -> Path {
    let t: Vec<f64> = (0..=(DURATION * 1e3).round() as usize)
        .map(|k| k as f64 * 1e-3)
        .collect();
    let values = t.iter().map(|&t| f(t)).collect();
    Path::Table {
        t,
        values,
        interpolation,
    }
}

fn length(t: f64) -> f64 {
    0.30 + 0.01 * (2.0 * std::f64::consts::PI * 2.0 * t).sin()
}

fn sine() -> Path {
    Path::Sine {
        offset: 0.30,
        amplitude: 0.01,
        frequency: 2.0,
        phase: 0.0,
    }
}

fn protocol(length: Path, substeps: u32) -> Protocol {
    let exc = sampled(
        |t| 0.5 + 0.45 * (2.0 * std::f64::consts::PI * 3.0 * t).sin(),
        Interpolation::Linear,
    );
    let mut p = Protocol::new(DURATION, 1e-3, length, exc);
    p.substeps = Some(substeps);
    p.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    p
}

fn forces(b: &mut dyn Backend, pop: &Population, proto: &Protocol) -> Vec<f64> {
    let r = b.run(pop, proto).unwrap();
    let t = r.trajectories.as_ref().unwrap();
    (0..t.times.len()).map(|k| t.get(0, k, 0)).collect()
}

/// Largest |a − b| over F_max, with the record index where it is.
fn max_diff(a: &[f64], b: &[f64], fmax: f64) -> (f64, usize) {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(k, (x, y))| ((x - y).abs() / fmax, k))
        .fold(
            (0.0, 0),
            |m, d| if d.0 > m.0 || d.0.is_nan() { d } else { m },
        )
}

const MODELS: [ModelId; 3] = [
    ModelId::Thelen2003,
    ModelId::DeGroote2016,
    ModelId::Millard2012,
];

/// Measured on `506e39c`, AMD EPYC (dev VM), 0.4 s protocol: per model, the
/// error of the linear and the cubic table at the default substeps against
/// their own 512-substep run, cpu-f64 [F_max]. The test allows 3× these, and
/// at most the 1e-6.
const CONVERGED_MEASURED: [(ModelId, f64, f64); 3] = [
    (ModelId::Thelen2003, 5.0e-8, 4.2e-8),
    (ModelId::DeGroote2016, 1.6e-10, 1.7e-10),
    (ModelId::Millard2012, 2.0e-8, 2.0e-8),
];

/// Measured on `506e39c`, AMD EPYC, at the default substeps: the cubic table
/// of the sine against the analytic sine on cpu-f64, and the largest of
/// cpu-f32 and gpu (llvmpipe) against the cpu-f64 sine at 512 substeps for
/// the sine, the cubic and the linear table [F_max]. The test allows 3×
/// these (the f32 figures are f32 rounding, which another CPU's lanes may
/// round differently within that margin; the linear one is the linear
/// interpolation's own error).
const REPLAY_MEASURED: [(ModelId, f64, [f64; 3]); 3] = [
    (ModelId::Thelen2003, 8.2e-11, [2.35e-7, 4.45e-6, 3.07e-5]),
    (ModelId::DeGroote2016, 3.8e-10, [1.62e-7, 3.39e-6, 3.00e-5]),
    (ModelId::Millard2012, 5.1e-11, [7.23e-6, 7.23e-6, 2.32e-5]),
];

fn measured<T: Copy>(table: &[(ModelId, T, T)], model: ModelId) -> (T, T) {
    let r = table.iter().find(|r| r.0 == model).unwrap();
    (r.1, r.2)
}

/// Self-convergence: the error against 512 substeps falls per 4× substeps
/// (2 → 8) by at least half the factor of the analytic `sine` path, for
/// linear and cubic tables, on thelen2003, degroote2016 and millard2012. At
/// the default substeps the table runs are within 1e-6 F_max of their own
/// 512-substep run (before the fix a linear table was first order: 5.5e-4
/// F_max at 8 substeps on thelen2003).
#[test]
fn table_drives_converge_like_the_analytic_path() {
    let mut cpu = CpuBackend::<f64>::new();
    for model in MODELS {
        let pop = Population::builder(model, 1).build().unwrap();
        let fmax = pop.param(model.info().force_param).unwrap()[0];
        let def = model.info().default_substeps;
        let errors = |path: Path, cpu: &mut CpuBackend<f64>| {
            let r = forces(cpu, &pop, &protocol(path.clone(), REF_SUBSTEPS));
            [2, 8, def]
                .map(|s| max_diff(&forces(cpu, &pop, &protocol(path.clone(), s)), &r, fmax).0)
        };
        let e_sine = errors(sine(), &mut cpu);
        let f_sine = e_sine[0] / e_sine[1];
        let (m_lin, m_cub) = measured(&CONVERGED_MEASURED, model);
        for (interp, m) in [
            (Interpolation::Linear, m_lin),
            (Interpolation::Cubic, m_cub),
        ] {
            let e = errors(sampled(length, interp), &mut cpu);
            let f = e[0] / e[1];
            println!(
                "{model:?} {}: error vs 512 substeps at 2 / 8 / {def} (default) = {:.1e} / {:.1e} / {:.1e} F_max, factor {f:.1} (sine: {:.1e} / {:.1e}, factor {f_sine:.1})",
                interp.name(), e[0], e[1], e[2], e_sine[0], e_sine[1]
            );
            assert!(
                f >= 0.5 * f_sine,
                "{model:?}, {} table: the error falls {f:.2}x from 2 to 8 substeps ({:.2e} -> {:.2e} F_max), \
                 less than half the analytic path's {f_sine:.2}x",
                interp.name(), e[0], e[1]
            );
            let tol = (3.0 * m).min(1e-6);
            assert!(
                e[2] <= tol,
                "{model:?}, {} table at the default {def} substeps: {:.2e} F_max from the 512-substep run (> {tol:.1e}: 3 x measured {m:.1e})",
                interp.name(),
                e[2]
            );
        }
    }
}

/// A sine sampled every 1 ms and replayed with `interpolation = "cubic"`
/// agrees with the analytic `sine` path within 1e-6 F_max on cpu-f64 at the
/// default substeps (and within 3x the measured figure); on cpu-f32 and the
/// GPU the sine, the cubic and the linear table are within 3x their measured
/// difference from the cpu-f64 sine run at 512 substeps, and within the f32
/// trajectory parity bound (1e-5 F_max + 1e-3 relative).
#[test]
fn cubic_table_of_a_sine_replays_the_sine() {
    for model in MODELS {
        let pop = Population::builder(model, 1).build().unwrap();
        let fmax = pop.param(model.info().force_param).unwrap()[0];
        let def = model.info().default_substeps;
        let mut cpu = CpuBackend::<f64>::new();
        let want = forces(&mut cpu, &pop, &protocol(sine(), def));
        let got = forces(
            &mut cpu,
            &pop,
            &protocol(sampled(length, Interpolation::Cubic), def),
        );
        let (e, k) = max_diff(&got, &want, fmax);
        let (m64, m32) = {
            let r = REPLAY_MEASURED.iter().find(|r| r.0 == model).unwrap();
            (r.1, r.2)
        };
        println!("{model:?}: cubic 1 ms table vs sine, cpu-f64, {def} substeps: {e:.2e} F_max");
        let tol = (3.0 * m64).min(1e-6);
        assert!(
            e <= tol,
            "{model:?}: cubic table vs sine at record {k}: {} vs {} N ({e:.2e} F_max > {tol:.1e}: 3 x measured)",
            got[k],
            want[k]
        );
        let reference = forces(&mut cpu, &pop, &protocol(sine(), REF_SUBSTEPS));
        each_backend(|be, b| {
            if be == "cpu-f64" {
                return;
            }
            for (j, (name, path)) in [
                ("sine", sine()),
                ("cubic table", sampled(length, Interpolation::Cubic)),
                ("linear table", sampled(length, Interpolation::Linear)),
            ]
            .into_iter()
            .enumerate()
            {
                let got = forces(b, &pop, &protocol(path, def));
                // 3x measured, within the f32 trajectory parity bound
                let tol = 3.0 * m32[j];
                let mut worst = 0.0f64;
                for (k, (g, w)) in got.iter().zip(&reference).enumerate() {
                    let bound = (tol * fmax).min(1e-5 * fmax + 1e-3 * w.abs());
                    worst = worst.max((g - w).abs() / fmax);
                    assert!(
                        (g - w).abs() <= bound,
                        "{be}, {model:?}, {name}: record {k}: {g} vs cpu-f64 (sine, 512 substeps) {w} N, |diff| {:e} > {bound:e} (3 x measured {:.2e} F_max)",
                        (g - w).abs(),
                        m32[j]
                    );
                }
                println!("{be}, {model:?}, {name} at {def} substeps: {worst:.2e} F_max from cpu-f64 sine at 512");
            }
        });
    }
}

/// The spec: `interpolation` on an inline table, and next to `sto` (which
/// defaults to cubic for lengths, linear for excitations); a bad value names
/// the field.
#[test]
fn interpolation_is_read_from_the_spec() {
    let spec = |interp: &str| {
        format!(
            "model = \"thelen2003\"\nmuscles = 1\n[protocol]\nduration = 0.01\ndt = 0.001\n\
             [protocol.length]\nkind = \"table\"\nt = [0.0, 0.005, 0.01]\nvalues = [0.3, 0.301, 0.3]\n{interp}\n\
             [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n"
        )
    };
    let interp_of = |s: &hillbatch::spec::Spec| match &s.protocol.length {
        hillbatch::PathSet::Shared(Path::Table { interpolation, .. }) => *interpolation,
        other => panic!("{other:?}"),
    };
    let s = hillbatch::spec::from_toml_str(&spec("")).unwrap();
    assert_eq!(interp_of(&s), Interpolation::Linear);
    let s = hillbatch::spec::from_toml_str(&spec("interpolation = \"cubic\"")).unwrap();
    assert_eq!(interp_of(&s), Interpolation::Cubic);
    let s = hillbatch::spec::from_toml_str(&spec("interpolation = \"pchip\"")).unwrap();
    assert_eq!(interp_of(&s), Interpolation::Pchip);
    let e = hillbatch::spec::from_toml_str(&spec("interpolation = \"spline\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("protocol.length.interpolation") && e.contains("\"cubic\""),
        "{e}"
    );

    // the arm26 trial: lengths cubic, excitations linear, unless overridden
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(dir.join("arm26_trial.toml")).unwrap();
    let kinds = |text: &str| {
        let s = match hillbatch::spec::load_str(text, &dir).unwrap() {
            hillbatch::spec::AnySpec::Muscle(s) => s,
            _ => unreachable!(),
        };
        let first = |set: &hillbatch::PathSet| match set.get(0) {
            Path::Table { interpolation, .. } => *interpolation,
            other => panic!("{other:?}"),
        };
        (first(&s.protocol.length), first(&s.protocol.drive))
    };
    assert_eq!(kinds(&text), (Interpolation::Cubic, Interpolation::Linear));
    let linear = text.replace(
        "sto = \"arm26_trial_Length.sto\"",
        "sto = \"arm26_trial_Length.sto\"\ninterpolation = \"linear\"",
    );
    assert_eq!(
        kinds(&linear),
        (Interpolation::Linear, Interpolation::Linear)
    );
}
