//! millard2012: OpenSim 4.6's `Millard2012EquilibriumMuscle`.
//!
//! References come from OpenSim itself (`tools/opensim_reference.py` writes
//! `tests/data/opensim/`): the muscle's own curve objects'
//! `calcValue`/`calcDerivative` at OpenSim's defaults and at one custom
//! parameter set (`curve_params.json`), and whole trajectories of one muscle
//! (`cases.json`, RungeKuttaMerson at 1e-9). Parity on three backends uses
//! the shared W1 body and the nine muscles of `squatToStand_3dof9musc.osim`.

use crate::common::*;
use crate::opensim_reference::{backend_index, measured, Measured, FACTOR};
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::model::{CurveSlot, Curves, MAX_CURVE_SLOTS};
use hillbatch::{workload, Integrator, ModelId, Path, PathSet, Population, Protocol, Record};

const M: ModelId = ModelId::Millard2012;

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/opensim")
        .join(name)
}

fn no_curves() -> Curves<'static, f64> {
    Curves {
        slots: [CurveSlot {
            mode: 3,
            off: 0,
            len: 0,
            value: 0.0,
        }; MAX_CURVE_SLOTS],
        tables: &[],
    }
}

/// The parameter vector of the defaults with `set` applied by name.
fn params_with(set: &[(&str, f64)]) -> Vec<f64> {
    let info = M.info();
    let mut p = info.defaults();
    for (n, v) in set {
        p[info
            .param_index(n)
            .unwrap_or_else(|| panic!("no parameter {n}"))] = *v;
    }
    p
}

/// hillbatch parameters of OpenSim curve-object properties (curve_params.json).
fn curve_params(json: &serde_json::Value) -> Vec<(&'static str, f64)> {
    let mut out = Vec::new();
    for (pname, obj, prop, _) in hillbatch::osim::MILLARD_CURVE_FIELDS {
        if let Some(v) = json
            .get(*obj)
            .and_then(|o| o.get(*prop))
            .and_then(|v| v.as_f64())
        {
            let v = if *pname == "fv_ecc_gain" { v - 1.0 } else { v };
            out.push((*pname, v));
        }
    }
    out
}

/// Every curve, value and slope, against OpenSim's curve objects as the
/// (default, damped) muscle holds them, at the defaults and a custom set.
#[test]
fn curves_match_opensim() {
    let cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("curve_params.json")).unwrap()).unwrap();
    let custom = params_with(&curve_params(&cp["Millard2012EquilibriumMuscle"]["custom"]));
    let defaults = params_with(&[]);
    let text = std::fs::read_to_string(data("curves_Millard2012EquilibriumMuscle.csv")).unwrap();
    let cv = no_curves();
    let mut n = 0;
    let mut worst: f64 = 0.0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (curve, x, value, deriv, set) = (f[0], f[1], f[2], f[3], f[4]);
        let x: f64 = x.parse().unwrap();
        let p = if set == "custom" { &custom } else { &defaults };
        let name = if curve == "fiber-force-length" {
            "passive-force-length"
        } else {
            curve
        };
        let want: f64 = value.parse().unwrap();
        let got = M.curve(name, x, p, &cv).unwrap();
        let err = (got - want).abs();
        worst = worst.max(err);
        assert!(
            err <= 1e-9 * (1.0 + want.abs()),
            "{name} ({set}) at x = {x}: hillbatch {got}, OpenSim {want}, |diff| {err:e}"
        );
        let want_d: f64 = deriv.parse().unwrap();
        if want_d.is_finite() {
            let got_d = M.curve(&format!("{name}-derivative"), x, p, &cv).unwrap();
            let err = (got_d - want_d).abs();
            assert!(
                err <= 1e-7 * (1.0 + want_d.abs()),
                "{name}-derivative ({set}) at x = {x}: hillbatch {got_d}, OpenSim {want_d}, |diff| {err:e}"
            );
        }
        n += 1;
    }
    assert!(n >= 1000, "only {n} curve samples");
    eprintln!("millard2012 curves: {n} samples, worst |value diff| {worst:e}");
}

/// One OpenSim reference case (cases.json) as a hillbatch run.
struct Case {
    name: String,
    pop: Population,
    proto: Protocol,
    /// Rows: time, excitation, mt_length, mt_speed, activation, fiber_length,
    /// pennation_angle, fiber_velocity, tendon_force.
    rows: Vec<Vec<f64>>,
}

fn millard_cases() -> Vec<Case> {
    let cases: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(data("cases.json")).unwrap()).unwrap();
    let mut out = Vec::new();
    for c in cases
        .iter()
        .filter(|c| c["class"] == "Millard2012EquilibriumMuscle")
    {
        let props = &c["properties"];
        let num = |k: &str| props.get(k).and_then(|v| v.as_f64());
        let mut set: Vec<(&str, f64)> = vec![
            ("F_max", num("max_isometric_force").unwrap()),
            ("l_opt", num("optimal_fiber_length").unwrap()),
            ("l_slack", num("tendon_slack_length").unwrap()),
        ];
        for (k, p) in [
            ("fiber_damping", "fiber_damping"),
            ("pennation_angle_at_optimal", "alpha_opt"),
            ("minimum_activation", "a_min"),
        ] {
            if let Some(v) = num(k) {
                set.push((p, v));
            }
        }
        if props
            .get("ignore_tendon_compliance")
            .and_then(|v| v.as_bool())
            == Some(true)
        {
            set.push(("rigid_tendon", 1.0));
        }
        let mut b = Population::builder(M, 1);
        for (k, v) in &set {
            b = b.set(k, *v);
        }
        let pop = b.build().unwrap();
        let pr = &c["protocol"];
        let ml = &pr["mt_length"];
        let length = match ml["kind"].as_str().unwrap() {
            "constant" => Path::Constant {
                value: ml["value"].as_f64().unwrap(),
            },
            "sine" => Path::Sine {
                offset: ml["mean"].as_f64().unwrap(),
                amplitude: ml["amplitude"].as_f64().unwrap(),
                frequency: ml["frequency_hz"].as_f64().unwrap(),
                phase: 0.0,
            },
            k => panic!("unknown mt_length kind {k}"),
        };
        let ex = &pr["excitation"];
        assert_eq!(ex["kind"], "pulse");
        let drive = Path::Pulse {
            low: ex.get("rest").and_then(|v| v.as_f64()).unwrap_or(0.0),
            high: ex["value"].as_f64().unwrap(),
            t_on: ex["on"].as_f64().unwrap(),
            t_off: ex["off"].as_f64().unwrap(),
        };
        let proto = Protocol {
            duration: pr["t_end"].as_f64().unwrap(),
            dt: 1e-3,
            substeps: None,
            integrator: Integrator::Rk4,
            length: PathSet::Shared(length),
            drive: PathSet::Shared(drive),
            record: Record {
                channels: vec!["force".into(), "activation".into(), "l_fiber".into()],
                every: 1,
            },
            load: None,
        };
        let text = std::fs::read_to_string(data(c["file"].as_str().unwrap())).unwrap();
        let rows = text
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|v| v.trim().parse::<f64>().unwrap())
                    .collect()
            })
            .collect();
        out.push(Case {
            name: c["case"].as_str().unwrap().to_string(),
            pop,
            proto,
            rows,
        });
    }
    out
}

/// Measured on commit 8669ae1, AMD EPYC, gpu = Mesa llvmpipe: the largest
/// differences from OpenSim 4.6 over each Millard case's rows (force /
/// F_max and activation, per backend as in
/// `opensim_reference::BACKENDS`). Tolerance: `opensim_reference::FACTOR`
/// (2.5) times each figure. docs/import.md and the model tables quote the worst of them: force 5.8e-5
/// F_max (undamped sine), activation 4.3e-5.
pub const MILLARD_MEASURED: &[Measured] = &[
    Measured {
        case: "millard2012_damped_iso",
        force: [1.89e-5, 1.97e-5, 1.86e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_damped_sine",
        force: [3.89e-5, 3.85e-5, 3.85e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_undamped_iso",
        force: [2.96e-5, 3.08e-5, 2.96e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_undamped_sine",
        force: [5.76e-5, 5.75e-5, 5.75e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_rigid_iso",
        force: [4.22e-5, 4.22e-5, 4.22e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_rigid_sine",
        force: [4.25e-5, 4.24e-5, 4.24e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_damped_pennated_iso",
        force: [1.91e-5, 1.82e-5, 1.84e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
    Measured {
        case: "millard2012_damped_pennated_sine",
        force: [3.82e-5, 3.84e-5, 3.84e-5],
        activation: [4.22e-5, 4.22e-5, 4.22e-5],
    },
];

/// Whole trajectories against OpenSim 4.6, every Millard case, at the
/// model's defaults: force and activation each within `FACTOR` (2.5) times
/// the figure measured on that backend ([`MILLARD_MEASURED`]).
#[test]
fn trajectories_match_opensim() {
    let cases = millard_cases();
    assert_eq!(cases.len(), MILLARD_MEASURED.len(), "Millard cases");
    for c in &cases {
        let f_max = c.pop.param("F_max").unwrap()[0];
        let m = measured(MILLARD_MEASURED, &c.name);
        each_backend(|name, b| {
            let r = b.run(&c.pop, &c.proto).unwrap();
            let t = r.trajectories.as_ref().unwrap();
            assert_eq!(t.times.len(), c.rows.len(), "{}: record count", c.name);
            let kb = backend_index(name);
            let (tol_f, tol_a) = (FACTOR * m.force[kb], FACTOR * m.activation[kb]);
            let (mut wf, mut wa, mut wl) = (0.0f64, 0.0f64, 0.0f64);
            let mut at = 0.0;
            for (k, row) in c.rows.iter().enumerate() {
                assert!((t.times[k] - row[0]).abs() < 1e-9, "{}: time {k}", c.name);
                let (f, a, l) = (t.get(0, k, 0), t.get(1, k, 0), t.get(2, k, 0));
                let ef = (f - row[8]).abs() / f_max;
                if ef > wf {
                    wf = ef;
                    at = row[0];
                }
                wa = wa.max((a - row[4]).abs());
                wl = wl.max((l - row[5]).abs());
                assert!(
                    ef <= tol_f,
                    "{} on {name}: force at t = {}: hillbatch {f}, OpenSim {}, |diff| {:e} F_max > {tol_f:e} ({FACTOR} x measured)",
                    c.name,
                    row[0],
                    row[8],
                    ef
                );
                assert!(
                    (a - row[4]).abs() <= tol_a,
                    "{} on {name}: activation at t = {}: hillbatch {a}, OpenSim {}, |diff| {:e} > {tol_a:e} ({FACTOR} x measured)",
                    c.name,
                    row[0],
                    row[4],
                    (a - row[4]).abs()
                );
            }
            println!(
                "{} on {name}: max |dF| {wf:.2e} F_max (t = {at:.3} s), max |da| {wa:.2e}, max |dl_fiber| {wl:.2e} m",
                c.name
            );
        });
    }
}

/// W1 parity (300 muscles, 600 steps), cpu-f32 and the GPU against cpu-f64:
/// force at every record and the summaries within 1e-5 F_max, activation
/// within 1e-6 (the compensated state update keeps f32's activation from
/// stalling near 1, issue 10 item 3). (Not the shared body: its summary tolerance, 1e-4 of the
/// value plus 1e-6 F_max, is below what f32 resolves of this model's resting
/// force, 1 % of F_max held by the tendon's toe: measured 2.3e-6 F_max on
/// cpu-f32.)
#[test]
fn parity_millard2012() {
    let (pop, mut proto) = workload::w1(M, 300, 600, 11).unwrap();
    proto.record = Record {
        // force and activation compared; the fiber forces and pennation for
        // the sum of parts (parity::invariants)
        channels: vec![
            "force".into(),
            "activation".into(),
            "force_active".into(),
            "force_passive".into(),
            "pennation".into(),
        ],
        every: 5,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    let fmax = pop.param("F_max").unwrap().to_vec();
    each_backend(|name, b| {
        // force [F_max] and activation limits: cpu-f64 (lanes against the
        // scalar path) measured 0 in force on 8669ae1 (AMD EPYC), 2.4e-14
        // after issue 26's warm solves: WARM_LANES_F64; cpu-f32 and gpu (llvmpipe) measured
        // 8.2e-6 / 8.4e-6 F_max: 1e-5 is 1.2x (f32 resolves 1e-7 of the
        // tendon's 1 % toe force, see above). Activation: 1e-6 on f32 (the
        // stall check of issue 10; not a 3x figure), 1e-15 on cpu-f64.
        let (tol_f, tol_a) = if name == "cpu-f64" {
            (WARM_LANES_F64, crate::parity::F64_FLOOR)
        } else {
            (1e-5, 1e-6)
        };
        let r = b.run(&pop, &proto).unwrap();
        crate::parity::invariants(&format!("millard2012 on {name}"), M, &pop, &r);
        let (t, t64) = (
            r.trajectories.as_ref().unwrap(),
            reference.trajectories.as_ref().unwrap(),
        );
        let mut worst: f64 = 0.0;
        for i in 0..pop.len() {
            assert_eq!(
                r.status[i], reference.status[i],
                "{name}: status of muscle {i}"
            );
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
                assert!(
                    (got - want).abs() <= tol_f * fmax[i],
                    "{name}: {what} of muscle {i}: {got} vs cpu-f64 scalar {want}"
                );
            }
            for k in 0..t.times.len() {
                let (got, want) = (t.get(0, k, i), t64.get(0, k, i));
                worst = worst.max((got - want).abs() / fmax[i]);
                assert!(
                    (got - want).abs() <= tol_f * fmax[i],
                    "{name}: muscle {i} force at t = {}: {got} vs cpu-f64 scalar {want}",
                    t.times[k]
                );
                let (got, want) = (t.get(1, k, i), t64.get(1, k, i));
                // no f32 stall near a = 1 (compensated state update,
                // issue 10 item 3): 1e-6 as in tests/all/activation_f32.rs
                assert!(
                    (got - want).abs() <= tol_a,
                    "{name}: muscle {i} activation at t = {}: {got} vs cpu-f64 scalar {want}",
                    t.times[k]
                );
            }
        }
        println!("millard2012 W1 on {name}: worst |dF| {worst:e} F_max");
    });
}

/// cpu-f64 lanes against the scalar path in force [F_max] (W1, damped):
/// measured 2.4e-14 after issue 26 (the warm solves converge to rounding
/// from starts that differ between a lane vector and a lone muscle, so the
/// lanes agree to rounding, no longer bit for bit: 0 before), 3x.
const WARM_LANES_F64: f64 = 7.2e-14;

/// Measured on 8669ae1 + issue31 (AMD EPYC, gpu = llvmpipe): the largest
/// |F − F_scalar| / F_max of each mode on each backend against the scalar
/// cpu-f64 path. Limit: 3x each, at least 1e-15. The cpu-f64 rows re-measured
/// after issue 26 (the warm solves: lanes agree with the scalar path to
/// rounding, 0 before).
const MODES_MEASURED: &[(&str, &str, f64)] = &[
    ("fiber_damping", "cpu-f64", 2.62e-14),
    ("fiber_damping", "cpu-f32", 6.97e-6),
    ("fiber_damping", "gpu", 7.79e-6),
    ("rigid_tendon", "cpu-f64", 7.18e-16),
    ("rigid_tendon", "cpu-f32", 8.97e-7),
    ("rigid_tendon", "gpu", 8.97e-7),
];

/// The undamped ("classic") and rigid-tendon modes on W1, three backends.
#[test]
fn parity_millard2012_modes() {
    let (pop0, mut proto) = workload::w1(M, 100, 400, 21).unwrap();
    proto.record = Record {
        channels: vec!["force".into(), "activation".into()],
        every: 10,
    };
    for (flag, v) in [("fiber_damping", 0.0), ("rigid_tendon", 1.0)] {
        let mut b = Population::builder(M, pop0.len());
        for (k, spec) in M.info().params.iter().enumerate() {
            b = b.set_each(spec.name, pop0.params()[k].clone());
        }
        // the undamped model needs a_min >= 0.01 (W1 spreads it below)
        let pop = b.set(flag, v).set("a_min", 0.01).build().unwrap();
        let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
        each_backend(|name, b| {
            let r = b.run(&pop, &proto).unwrap();
            let (t, t64) = (
                r.trajectories.as_ref().unwrap(),
                reference.trajectories.as_ref().unwrap(),
            );
            let lim = MODES_MEASURED
                .iter()
                .find(|(f, be, _)| *f == flag && *be == name)
                .map_or(f64::INFINITY, |(_, _, m)| {
                    (crate::parity::PARITY_FACTOR * m).max(crate::parity::F64_FLOOR)
                });
            let mut worst: f64 = 0.0;
            for i in 0..pop.len() {
                let fmax = pop.param("F_max").unwrap()[i];
                for k in 0..t.times.len() {
                    let (got, want) = (t.get(0, k, i), t64.get(0, k, i));
                    worst = worst.max((got - want).abs() / fmax);
                    assert!(
                        (got - want).abs() <= lim * fmax,
                        "{flag} = {v} on {name}: muscle {i} force at t = {}: {got} vs cpu-f64 {want}",
                        t.times[k]
                    );
                }
            }
            println!("    ({flag:?}, {name:?}, {worst:.2e}),");
            assert!(
                lim.is_finite() || std::env::var("HILLBATCH_PARITY_MEASURE").as_deref() == Ok("1"),
                "{flag} on {name}: no MODES_MEASURED row (add the line printed above)"
            );
        });
    }
}

fn squat() -> Population {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/osim/squatToStand_3dof9musc.osim");
    let file = if file.exists() {
        file
    } else {
        std::path::PathBuf::from("/work/shared/data/osim/squatToStand_3dof9musc.osim")
    };
    hillbatch::osim::import_osim(&file)
        .unwrap()
        .population(None, None)
        .unwrap()
}

/// All nine muscles of squatToStand_3dof9musc.osim (damped, rigid
/// tendons, pennated, fiber_damping 0.01 on soleus_r) on three backends:
/// force within 1e-5 F_max of cpu-f64 at every record (measured 7.8e-6 on
/// cpu-f32 and on llvmpipe, once cos α is `sqrt(1 − sin²α)` instead of
/// llvmpipe's coarse f32 `cos(asin)`, which had reached 5e-5 on soleus_r).
#[test]
fn squat_to_stand_agrees_on_three_backends() {
    let pop = squat();
    assert_eq!(pop.model(), M);
    assert_eq!(pop.len(), 9);
    let lref = pop.reference_lengths();
    let n = pop.len();
    let length = PathSet::PerMuscle(
        (0..n)
            .map(|i| Path::Sine {
                offset: lref[i],
                amplitude: 0.04 * lref[i],
                frequency: 1.5,
                phase: 0.4 * i as f64,
            })
            .collect(),
    );
    let proto = Protocol {
        duration: 1.0,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length,
        drive: PathSet::Shared(Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.1,
            t_off: 0.6,
        }),
        record: Record {
            channels: vec!["force".into()],
            every: 1,
        },
        load: None,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    let fmax = pop.param("F_max").unwrap().to_vec();
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let (t, t64) = (
            r.trajectories.as_ref().unwrap(),
            reference.trajectories.as_ref().unwrap(),
        );
        let mut worst: f64 = 0.0;
        for i in 0..n {
            for k in 0..t.times.len() {
                let (got, want) = (t.get(0, k, i), t64.get(0, k, i));
                let e = (got - want).abs() / fmax[i];
                worst = worst.max(e);
                // measured on 8669ae1 (AMD EPYC, llvmpipe): cpu-f64 (lanes
                // vs scalar) 1.1e-14, cpu-f32 6.8e-6, gpu 7.0e-6 F_max
                let tol = if name == "cpu-f64" { 3e-14 } else { 1e-5 };
                assert!(
                    e <= tol,
                    "squatToStand on {name}: muscle {i} force at t = {}: {got} vs cpu-f64 {want} (|diff| {e:e} F_max)",
                    t.times[k]
                );
            }
        }
        println!("squatToStand millard2012 on {name}: worst |dF| {worst:e} F_max");
    });
}

/// Worst force difference over F_max between two runs' force trajectories.
fn worst_force(pop: &Population, a: &hillbatch::Results, b: &hillbatch::Results) -> f64 {
    let (ta, tb) = (
        a.trajectories.as_ref().unwrap(),
        b.trajectories.as_ref().unwrap(),
    );
    let fmax = pop.param("F_max").unwrap();
    let mut w: f64 = 0.0;
    for i in 0..pop.len() {
        for k in 0..ta.times.len() {
            w = w.max((ta.get(0, k, i) - tb.get(0, k, i)).abs() / fmax[i]);
        }
    }
    w
}

/// The default substep count is converged: on W1 and on the OpenSim
/// protocol cases, cpu-f64 force at the default is within 1e-4 F_max of 64
/// substeps at every record; prints the whole work-precision row.
#[test]
fn default_substeps_are_converged() {
    let default = M.info().default_substeps;
    let (pop, mut proto) = workload::w1(M, 100, 600, 11).unwrap();
    proto.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let mut runs: Vec<(String, Population, Protocol)> = vec![("W1".into(), pop, proto)];
    for c in millard_cases() {
        runs.push((c.name, c.pop, c.proto));
    }
    let mut failures = Vec::new();
    for (label, pop, mut proto) in runs {
        proto.substeps = Some(64);
        let fine = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
        let mut row = Vec::new();
        for s in [1, 2, 4, 8, 16] {
            proto.substeps = Some(s);
            let r = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
            let w = worst_force(&pop, &r, &fine);
            row.push(format!("{s}: {w:.1e}"));
            if s == default && !(w <= 1e-4) {
                failures.push(format!(
                    "{label}: default {default} substeps are {w:e} F_max from 64"
                ));
            }
        }
        eprintln!(
            "millard2012 {label}, RK4, worst |F - F(64 substeps)|/F_max by substeps: {}",
            row.join(", ")
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Invalid curve parameters are errors naming the parameter (OpenSim's checks).
#[test]
fn bad_curve_parameters_name_the_field() {
    for (field, v) in [
        ("afl_l_trans", 1.2),
        ("fv_iso_slope", 0.5),
        ("fv_ecc_slope_near", 0.5),
        ("fpe_k_iso", 0.5),
        ("tfl_f_toe", 1.0),
    ] {
        let e = Population::builder(M, 2)
            .set(field, v)
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{field} = {v}: {e}");
    }
    // the undamped elastic model needs a_min >= 0.01 (OpenSim's guard)
    let e = Population::builder(M, 1)
        .set("fiber_damping", 0.0)
        .set("a_min", 0.001)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("a_min"), "{e}");
}

/// Issue 26: a population whose 1000 muscles each have their own fitted
/// curves (W1's ±20 % spread of every parameter, then each curviness and
/// the passive and tendon strains drawn at random within their valid
/// ranges) gives on cpu-f64 the trajectories of each muscle run alone, to
/// 1e-12 F_max: each muscle's curves are built from its own row, and the
/// warm solves converge to the same values whatever start a neighbour lane
/// leaves (measured: 0, the lanes and the single runs share their code).
#[test]
fn distinct_curves_population_equals_one_at_a_time() {
    use rand::{Rng, SeedableRng};
    let n = 1000;
    let (w1, mut proto) = workload::w1(M, n, 300, 26).unwrap();
    proto.record = Record {
        channels: vec!["force".into(), "l_fiber".into()],
        every: 1,
    };
    let info = M.info();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let mut cols: Vec<Vec<f64>> = w1.params().to_vec();
    // [name, low, high]: within the factory functions' valid ranges (the
    // strains keep fpe_k_low below 1/(e_iso - e_zero), the curvinesses in [0, 1])
    let draws: [(&str, f64, f64); 7] = [
        ("fv_conc_curv", 0.0, 1.0),
        ("fv_ecc_curv", 0.0, 1.0),
        ("fpe_curv", 0.0, 1.0),
        ("tfl_curv", 0.0, 1.0),
        ("fpe_e_zero", 0.0, 0.2),
        ("fpe_e_iso", 0.5, 0.9),
        ("tfl_e_iso", 0.03, 0.07),
    ];
    for (name, lo, hi) in draws {
        let k = info.param_index(name).unwrap();
        for v in cols[k].iter_mut() {
            *v = lo + (hi - lo) * rng.random::<f64>();
        }
    }
    let mut b = Population::builder(M, n);
    for (k, p) in info.params.iter().enumerate() {
        b = b.set_each(p.name, cols[k].clone());
    }
    let pop = b.build().unwrap();
    let lengths = match &proto.length {
        PathSet::PerMuscle(v) => v.clone(),
        _ => panic!("W1 has a length per muscle"),
    };
    let all = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
    let ta = all.trajectories.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    let mut worst_l: f64 = 0.0;
    for i in 0..n {
        let mut b = Population::builder(M, 1);
        for (k, p) in info.params.iter().enumerate() {
            b = b.set(p.name, cols[k][i]);
        }
        let one = b.build().unwrap();
        let mut pr = proto.clone();
        pr.length = PathSet::PerMuscle(vec![lengths[i].clone()]);
        let r = CpuBackend::<f64>::new().run(&one, &pr).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        for k in 0..t.times.len() {
            worst = worst.max((ta.get(0, k, i) - t.get(0, k, 0)).abs() / cols[0][i]);
            worst_l = worst_l.max((ta.get(1, k, i) - t.get(1, k, 0)).abs() / cols[1][i]);
        }
    }
    println!(
        "distinct curves: worst |F - F(alone)| {worst:e} F_max, |l - l(alone)| {worst_l:e} l_opt"
    );
    assert!(
        worst <= 1e-12 && worst_l <= 1e-12,
        "population against one at a time: force {worst:e} F_max, fiber length {worst_l:e} l_opt (limit 1e-12)"
    );
}
