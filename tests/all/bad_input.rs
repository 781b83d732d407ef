//! bad_input tests: every invalid input is an `Err` that names the muscle
//! (where there is one) and the field, never a panic; a diverging muscle is
//! flagged while the others run on.

use crate::common::*;
use approx::relative_eq;
use hillbatch::model::Model;
use hillbatch::models::linear_hill::LinearHill;
use hillbatch::population::PopulationBuilder;
use hillbatch::{
    Error, LoadCurve, ModelId, Path, PathSet, Population, Protocol, Record, Status, Values,
};

const N: usize = 10;
const BAD: usize = 3;

/// Asserts `r` is an error whose message contains every one of `parts`.
fn expect_err<T: std::fmt::Debug>(what: &str, r: hillbatch::Result<T>, parts: &[&str]) -> Error {
    let e = match r {
        Ok(v) => panic!("{what}: expected an error, got Ok({v:?})"),
        Err(e) => e,
    };
    let msg = e.to_string();
    for p in parts {
        assert!(
            msg.contains(p),
            "{what}: error message {msg:?} does not contain {p:?}"
        );
    }
    e
}

/// Asserts an `InvalidField` error for muscle `m` and field `field`.
fn expect_field<T: std::fmt::Debug>(what: &str, r: hillbatch::Result<T>, m: usize, field: &str) {
    let muscle = format!("muscle {m}");
    let e = expect_err(what, r, &[&muscle, field]);
    match &e {
        Error::InvalidField {
            muscle, field: f, ..
        } => {
            let (muscle, f) = (*muscle, f.as_str());
            assert_eq!(muscle, m, "{what}: {e}");
            assert_eq!(f, field, "{what}: {e}");
        }
        other => panic!("{what}: expected InvalidField, got {other:?}"),
    }
}

fn with_bad(value: f64, default: f64) -> Vec<f64> {
    let mut v = vec![default; N];
    v[BAD] = value;
    v
}

fn default_of(model: ModelId, name: &str) -> f64 {
    let info = model.info();
    info.params[info.param_index(name).unwrap()].default
}

fn builder(model: ModelId) -> PopulationBuilder {
    Population::builder(model, N)
}

// ------------------------------------------------------------------ populations

#[test]
fn non_finite_parameter_names_muscle_and_field() {
    for model in ModelId::ALL {
        for spec in model.info().params {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let r = builder(model)
                    .set_each(spec.name, with_bad(bad, spec.default))
                    .build();
                expect_field(&format!("{model} {} = {bad}", spec.name), r, BAD, spec.name);
            }
        }
    }
}

#[test]
fn out_of_range_parameters_name_muscle_and_field() {
    let cases: &[(ModelId, &str, f64)] = &[
        (ModelId::Martins1998, "F0", -1000.0),
        (ModelId::Martins1998, "F0", 0.0),
        (ModelId::Martins1998, "L0", -0.1),
        (ModelId::Martins1998, "L0", 0.0),
        (ModelId::Martins1998, "a_min", 1.0),
        (ModelId::Martins1998, "a_min", 1.5),
        (ModelId::Martins1998, "a_min", -0.1),
        (ModelId::Martins1998, "tau_rise", 0.0),
        (ModelId::Martins1998, "tau_fall", -0.04),
        (ModelId::LsdynaMat15, "FMAX", -1.0),
        (ModelId::LsdynaMat15, "FMAX", 0.0),
        (ModelId::LsdynaMat15, "L0", -0.1),
        (ModelId::LsdynaMat15, "L0", 0.0),
        (ModelId::LsdynaMat15, "VMAX", 0.0),
        (ModelId::LsdynaMat15, "LMAX", 0.0),
        (ModelId::LsdynaMat15, "KSH", -4.0),
        (ModelId::LinearHill, "L_rest", -0.01),
        (ModelId::LinearHill, "L_rest", 0.0),
        (ModelId::LinearHill, "p", 0.0),
        (ModelId::LinearHill, "K_se", 0.0),
    ];
    for &(model, name, value) in cases {
        let r = builder(model)
            .set_each(name, with_bad(value, default_of(model, name)))
            .build();
        expect_field(&format!("{model} {name} = {value}"), r, BAD, name);
    }
    // every declared range bound is enforced, on both sides
    for model in ModelId::ALL {
        for spec in model.info().params {
            for value in [
                spec.min - 1.0 - spec.min.abs(),
                spec.max + 1.0 + spec.max.abs(),
            ] {
                let r = builder(model)
                    .set_each(spec.name, with_bad(value, spec.default))
                    .build();
                expect_field(
                    &format!("{model} {} = {value}", spec.name),
                    r,
                    BAD,
                    spec.name,
                );
            }
        }
    }
}

#[test]
fn negative_values_are_fine_where_the_seed_has_them() {
    // seed 002 table 4.2 rows 2 and 4 have negative K_pe and p
    for row in ["comsol-row-2", "comsol-row-4"] {
        let pop = builder(ModelId::LinearHill).preset(row).build();
        assert!(pop.is_ok(), "{row}: {:?}", pop.err());
    }
}

#[test]
fn wrong_length_per_muscle_arrays_name_the_field() {
    for model in ModelId::ALL {
        for spec in model.info().params {
            for len in [0, N - 1, N + 1] {
                let r = builder(model)
                    .set_each(spec.name, vec![spec.default; len])
                    .build();
                let field = format!("params.{}", spec.name);
                let e = expect_err(
                    &format!("{model} {} with {len} values", spec.name),
                    r,
                    &[&field, &len.to_string(), &N.to_string()],
                );
                assert!(matches!(e, Error::InvalidSetting { .. }), "{e:?}");
            }
        }
    }
    // initial states: wrong length, wrong count, not finite
    let r = builder(ModelId::LinearHill)
        .initial_state(vec![Values::PerMuscle(vec![0.0; N - 2])])
        .build();
    expect_err(
        "initial_state with 8 values",
        r,
        &["initial_state.force", "8", "10"],
    );
    let r = builder(ModelId::Martins1998)
        .initial_state(vec![Values::Scalar(0.1)])
        .build();
    expect_err("martins initial_state with 1 state", r, &["initial_state"]);
    let r = builder(ModelId::LinearHill)
        .initial_state(vec![Values::PerMuscle(with_bad(f64::NAN, 0.0))])
        .build();
    expect_field("initial_state NaN", r, BAD, "initial_state.force");
    let r = builder(ModelId::Martins1998)
        .initial_state(vec![
            Values::Scalar(0.01),
            Values::PerMuscle(with_bad(f64::INFINITY, 0.1)),
        ])
        .build();
    expect_field("initial_state inf", r, BAD, "initial_state.l_ce");
}

#[test]
fn empty_population() {
    for model in ModelId::ALL {
        let r = Population::builder(model, 0).build();
        match r {
            Err(Error::EmptyPopulation) => {}
            other => panic!("{model}: expected EmptyPopulation, got {other:?}"),
        }
    }
}

#[test]
fn bad_load_curves_name_the_slot() {
    let m = ModelId::LsdynaMat15;
    let table = |x: Vec<f64>, y: Vec<f64>| LoadCurve::Table { x, y };
    let cases: Vec<(&str, LoadCurve, &str)> = vec![
        ("tl", table(vec![], vec![]), "empty"),
        ("tv", table(vec![], vec![]), "empty"),
        (
            "tl",
            table(vec![0.5, 1.0, 1.0], vec![0.0, 1.0, 0.5]),
            "increasing",
        ),
        ("tv", table(vec![0.0, -1.0], vec![1.0, 0.0]), "increasing"),
        (
            "sv",
            table(vec![0.0, 0.5, 1.0], vec![1.0, 1.0]),
            "3 x values but 2 y values",
        ),
        (
            "fpe",
            table(vec![1.0, 1.5], vec![0.0, 1.0, 2.0]),
            "2 x values but 3 y values",
        ),
        (
            "tl",
            table(vec![0.5, f64::NAN, 1.5], vec![0.0, 1.0, 0.0]),
            "not finite",
        ),
        (
            "fpe",
            table(vec![1.0, 1.5], vec![0.0, f64::NAN]),
            "not finite",
        ),
        ("sv", LoadCurve::Constant(f64::NAN), "finite"),
        ("fpe", LoadCurve::Named("linear".into()), "linear"),
        ("tl", LoadCurve::Named("exponential".into()), "exponential"),
    ];
    for (slot, curve, why) in cases {
        let what = format!("{slot} = {curve:?}");
        let r = Population::builder(m, N).curve(slot, curve).build();
        let e = expect_err(&what, r, &[slot, why]);
        assert!(matches!(e, Error::InvalidCurve { .. }), "{what}: {e:?}");
    }
    // unknown slot, on a model with slots and on one without
    let r = Population::builder(m, N)
        .curve("tx", LoadCurve::Constant(1.0))
        .build();
    expect_err("unknown slot", r, &["curves.tx", "tx"]);
    let r = Population::builder(ModelId::Martins1998, N)
        .curve("tl", LoadCurve::Constant(1.0))
        .build();
    expect_err("slot on martins", r, &["curves.tl"]);
}

#[test]
fn unknown_names() {
    for model in ModelId::ALL {
        let r = builder(model).set("F_nope", 1.0).build();
        expect_err(
            &format!("{model} unknown parameter"),
            r,
            &["params.F_nope", "F_nope"],
        );
        let r = builder(model).set_each("F_nope", vec![1.0; N]).build();
        expect_err(&format!("{model} unknown parameter (each)"), r, &["F_nope"]);
        let r = builder(model).preset("no-such-preset").build();
        expect_err(&format!("{model} unknown preset"), r, &["no-such-preset"]);
    }
    let pop = builder(ModelId::LinearHill).build().unwrap();
    let mut proto = Protocol::new(
        0.01,
        1e-3,
        Path::Constant { value: 0.01 },
        Path::Constant { value: 0.5 },
    );
    proto.record = Record {
        channels: vec!["force".into(), "l_ce".into()],
        every: 1,
    };
    each_backend(|b, be| {
        let e = expect_err(
            &format!("{b}: unknown channel"),
            be.run(&pop, &proto),
            &["l_ce", "linear-hill"],
        );
        assert!(matches!(e, Error::UnknownChannel { .. }), "{b}: {e:?}");
    });
}

// -------------------------------------------------------------------- protocols

fn lh_pop() -> Population {
    builder(ModelId::LinearHill).build().unwrap()
}

fn lh_proto() -> Protocol {
    Protocol::new(
        0.01,
        1e-3,
        Path::Constant { value: 0.012 },
        Path::Constant { value: 0.5 },
    )
}

/// Runs `proto` on every backend and expects an error containing `parts`.
fn expect_run_err(what: &str, pop: &Population, proto: &Protocol, parts: &[&str]) {
    each_backend(|b, be| {
        expect_err(&format!("{what} ({b})"), be.run(pop, proto), parts);
    });
}

/// As [`expect_run_err`], for an error about muscle `m`'s field `field`.
fn expect_run_field(what: &str, pop: &Population, proto: &Protocol, m: usize, field: &str) {
    each_backend(|b, be| {
        expect_field(&format!("{what} ({b})"), be.run(pop, proto), m, field);
    });
}

#[test]
fn the_good_protocol_runs() {
    // the base of every bad case below is itself valid
    let pop = lh_pop();
    each_backend(|b, be| {
        let r = be.run(&pop, &lh_proto());
        assert!(r.is_ok(), "{b}: {:?}", r.err());
    });
}

#[test]
fn bad_time_steps() {
    let pop = lh_pop();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let mut p = lh_proto();
        p.dt = dt;
        expect_run_err(&format!("dt = {dt}"), &pop, &p, &["protocol.dt"]);
    }
    for duration in [0.0, -1.0, f64::NAN] {
        let mut p = lh_proto();
        p.duration = duration;
        expect_run_err(
            &format!("duration = {duration}"),
            &pop,
            &p,
            &["protocol.duration"],
        );
    }
    let mut p = lh_proto();
    p.duration = 0.0105; // 10.5 steps of 1 ms
    expect_run_err(
        "duration not a multiple of dt",
        &pop,
        &p,
        &["protocol.duration", "whole number"],
    );
    let mut p = lh_proto();
    p.record = Record {
        channels: vec!["force".into()],
        every: 0,
    };
    expect_run_err("record every 0", &pop, &p, &["protocol.record.every"]);
}

#[test]
fn substeps_out_of_range() {
    // the protocol says substeps must lie in [1, 100000]
    let pop = lh_pop();
    for sub in [0u32, 100_001] {
        let mut p = lh_proto();
        p.substeps = Some(sub);
        expect_run_err(
            &format!("substeps = {sub}"),
            &pop,
            &p,
            &["protocol.substeps"],
        );
    }
}

#[test]
fn malformed_path_shapes() {
    let pop = lh_pop();
    let cases: Vec<(Path, &str)> = vec![
        (
            Path::Pulse {
                low: 0.0,
                high: 1.0,
                t_on: 0.005,
                t_off: 0.002,
            },
            "protocol.drive.t_off",
        ),
        (
            Path::Ramp {
                start_value: 0.0,
                rate: 1.0,
                t0: 0.005,
                t1: 0.002,
            },
            "protocol.drive.t1",
        ),
        (
            Path::PulseTrain {
                low: 0.0,
                high: 1.0,
                start: 0.0,
                period: 0.0,
                width: 0.0,
                count: 0,
            },
            "protocol.drive.period",
        ),
        (
            Path::PulseTrain {
                low: 0.0,
                high: 1.0,
                start: 0.0,
                period: 0.002,
                width: 0.003,
                count: 0,
            },
            "protocol.drive.width",
        ),
        (
            Path::Step {
                before: 0.0,
                after: 1.0,
                t0: f64::NAN,
            },
            "protocol.drive.t0",
        ),
    ];
    for (path, field) in cases {
        let mut p = lh_proto();
        p.drive = PathSet::Shared(path.clone());
        expect_run_err(&format!("drive {path:?}"), &pop, &p, &[field]);
    }
}

#[test]
fn negative_lengths() {
    let pop = lh_pop();
    let mut p = lh_proto();
    p.length = PathSet::Shared(Path::Constant { value: -0.1 });
    expect_run_err("constant -0.1 m", &pop, &p, &["protocol.length", "-0.1"]);
    let mut p = lh_proto();
    p.length = PathSet::Shared(Path::Constant { value: 0.0 });
    expect_run_err("constant 0 m", &pop, &p, &["protocol.length"]);
    // 0.012 m shortening at 2 m/s from t = 0: negative after 6 ms of a 10 ms run
    let mut p = lh_proto();
    p.length = PathSet::Shared(Path::Ramp {
        start_value: 0.012,
        rate: -2.0,
        t0: 0.0,
        t1: 0.01,
    });
    expect_run_err("ramp to -0.008 m", &pop, &p, &["protocol.length", "-0.008"]);
    let mut p = lh_proto();
    p.length = PathSet::Shared(Path::Sine {
        offset: 0.01,
        amplitude: 0.02,
        frequency: 10.0,
        phase: 0.0,
    });
    expect_run_err("sine through 0", &pop, &p, &["protocol.length"]);
    // one muscle of ten has a bad path: the error names it
    let mut paths = vec![Path::Constant { value: 0.012 }; N];
    paths[BAD] = Path::Ramp {
        start_value: 0.012,
        rate: -2.0,
        t0: 0.0,
        t1: 0.01,
    };
    let mut p = lh_proto();
    p.length = PathSet::PerMuscle(paths);
    expect_run_field("per-muscle ramp negative", &pop, &p, BAD, "protocol.length");
}

#[test]
fn drive_outside_unit_interval() {
    for model in ModelId::ALL {
        if model.info().drive == hillbatch::model::DriveKind::TargetLength {
            // a target length in m, not in [0, 1]: see tests/all/lifemod.rs
            continue;
        }
        let pop = builder(model).build().unwrap();
        for drive in [
            Path::Constant { value: 1.5 },
            Path::Constant { value: -0.1 },
            Path::Step {
                before: 0.0,
                after: 1.01,
                t0: 0.005,
            },
            Path::Table {
                t: vec![0.0, 0.01],
                values: vec![0.5, 1.2],
                interpolation: Default::default(),
            },
        ] {
            let mut p = lh_proto();
            p.length = PathSet::Shared(Path::Constant { value: 0.1 });
            p.drive = PathSet::Shared(drive.clone());
            expect_run_err(
                &format!("{model} drive {drive:?}"),
                &pop,
                &p,
                &["protocol.drive"],
            );
        }
        let mut drives = vec![Path::Constant { value: 0.5 }; N];
        drives[BAD] = Path::Constant { value: 2.0 };
        let mut p = lh_proto();
        p.length = PathSet::Shared(Path::Constant { value: 0.1 });
        p.drive = PathSet::PerMuscle(drives);
        expect_run_field(
            &format!("{model} per-muscle drive 2.0"),
            &pop,
            &p,
            BAD,
            "protocol.drive",
        );
    }
}

#[test]
fn non_finite_path_numbers() {
    let pop = lh_pop();
    let mut p = lh_proto();
    p.drive = PathSet::Shared(Path::Pulse {
        low: 0.0,
        high: f64::NAN,
        t_on: 0.0,
        t_off: 0.005,
    });
    expect_run_err("NaN pulse high", &pop, &p, &["protocol.drive.high"]);
    let mut p = lh_proto();
    p.length = PathSet::Shared(Path::Sine {
        offset: 0.012,
        amplitude: 0.001,
        frequency: f64::INFINITY,
        phase: 0.0,
    });
    expect_run_err(
        "infinite sine frequency",
        &pop,
        &p,
        &["protocol.length.frequency"],
    );
    let mut lengths = vec![Path::Constant { value: 0.012 }; N];
    lengths[BAD] = Path::Constant { value: f64::NAN };
    let mut p = lh_proto();
    p.length = PathSet::PerMuscle(lengths);
    expect_run_field(
        "per-muscle NaN length",
        &pop,
        &p,
        BAD,
        "protocol.length.value",
    );
}

#[test]
fn per_muscle_path_lists_of_the_wrong_length() {
    let pop = lh_pop();
    for len in [0, N - 1, N + 1] {
        let mut p = lh_proto();
        p.length = PathSet::PerMuscle(vec![Path::Constant { value: 0.012 }; len]);
        expect_run_err(
            &format!("{len} length paths"),
            &pop,
            &p,
            &["protocol.length", &len.to_string(), &N.to_string()],
        );
        let mut p = lh_proto();
        p.drive = PathSet::PerMuscle(vec![Path::Constant { value: 0.5 }; len]);
        expect_run_err(
            &format!("{len} drive paths"),
            &pop,
            &p,
            &["protocol.drive", &len.to_string(), &N.to_string()],
        );
    }
}

#[test]
fn bad_sampled_tables() {
    let pop = lh_pop();
    let tables: Vec<(Path, &str)> = vec![
        (
            Path::Table {
                t: vec![],
                values: vec![],
                interpolation: Default::default(),
            },
            "empty",
        ),
        (
            Path::Table {
                t: vec![0.0, 0.005, 0.005],
                values: vec![0.012, 0.013, 0.014],
                interpolation: Default::default(),
            },
            "increasing",
        ),
        (
            Path::Table {
                t: vec![0.0, 0.005, 0.002],
                values: vec![0.012, 0.013, 0.014],
                interpolation: Default::default(),
            },
            "increasing",
        ),
        (
            Path::Table {
                t: vec![0.0, 0.005],
                values: vec![0.012],
                interpolation: Default::default(),
            },
            "2 x values but 1 y values",
        ),
        (
            Path::Table {
                t: vec![0.0, f64::NAN],
                values: vec![0.012, 0.013],
                interpolation: Default::default(),
            },
            "not finite",
        ),
    ];
    for (path, why) in &tables {
        let mut p = lh_proto();
        p.length = PathSet::Shared(path.clone());
        expect_run_err(
            &format!("length table {path:?}"),
            &pop,
            &p,
            &["protocol.length", why],
        );
        // the same table as one muscle's drive
        let mut drives = vec![Path::Constant { value: 0.5 }; N];
        drives[BAD] = match path {
            Path::Table { t, values, .. } => Path::Table {
                t: t.clone(),
                values: values.iter().map(|_| 0.5).collect(),
                interpolation: Default::default(),
            },
            _ => unreachable!(),
        };
        let mut p = lh_proto();
        p.drive = PathSet::PerMuscle(drives);
        expect_run_field(
            &format!("drive table {path:?} of muscle {BAD}"),
            &pop,
            &p,
            BAD,
            "protocol.drive.table",
        );
    }
}

#[test]
fn more_recorded_channels_than_the_gpu_carries() {
    // nine channels (one twice): every backend must return, Ok or Err, and not panic
    let pop = builder(ModelId::Martins1998).build().unwrap();
    let mut p = Protocol::new(
        0.01,
        1e-3,
        Path::Constant { value: 0.1 },
        Path::Constant { value: 1.0 },
    );
    let mut chans: Vec<String> = ModelId::Martins1998
        .info()
        .channels
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    chans.push("force".into());
    p.record = Record {
        channels: chans,
        every: 1,
    };
    let mut reference: Option<Vec<f64>> = None;
    each_backend(|b, be| {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| be.run(&pop, &p)));
        match r {
            Err(_) => panic!("{b}: recording 9 channels panicked instead of returning a result"),
            Ok(Err(e)) => {
                // an error is fine if it names the setting
                assert!(e.to_string().contains("channels"), "{b}: {e}");
            }
            Ok(Ok(res)) => {
                let t = res.trajectories.expect("trajectories");
                assert_eq!(t.channels.len(), 9, "{b}");
                // the duplicate equals the first recording of that channel
                let last = t.data[8].clone();
                for (k, (&a, &c)) in last.iter().zip(&t.data[0]).enumerate() {
                    assert_eq!(a, c, "{b}: value {k}: duplicate force {a} vs force {c}");
                }
                match &reference {
                    None => reference = Some(last),
                    Some(r0) => {
                        for (k, (&a, &c)) in last.iter().zip(r0).enumerate() {
                            assert!(
                                relative_eq!(a, c, max_relative = 1e-3, epsilon = 1e-3),
                                "{b}: value {k}: {a} vs cpu-f64 {c}"
                            );
                        }
                    }
                }
            }
        }
    });
}

#[test]
fn trajectory_larger_than_the_gpu_binding_is_too_large() {
    // one muscle, 4 channels x 10_000_001 records x 4 bytes = 160 MB: above
    // any storage binding limit up to 128 MiB (llvmpipe and the wgpu default)
    let pop = Population::builder(ModelId::LinearHill, 1).build().unwrap();
    let mut p = Protocol::new(
        1000.0,
        1e-4,
        Path::Constant { value: 0.012 },
        Path::Constant { value: 0.5 },
    );
    p.substeps = Some(1);
    p.record = Record {
        channels: vec![
            "force".into(),
            "active_force".into(),
            "delta_l".into(),
            "force_rate".into(),
        ],
        every: 1,
    };
    with_gpu(|be| {
        let binding = shared_gpu_context()
            .device()
            .limits()
            .max_storage_buffer_binding_size as u64;
        let need = 4u64 * 10_000_001 * 4;
        if need <= binding {
            eprintln!("!!!!! this adapter binds {binding} bytes, more than the {need} of this test: TooLarge not reachable !!!!!");
            return;
        }
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| be.run(&pop, &p)));
        match r {
            Err(_) => panic!("gpu: an oversized trajectory panicked"),
            Ok(Ok(_)) => {
                panic!("gpu: an oversized trajectory ({need} bytes, binding limit {binding}) ran")
            }
            Ok(Err(Error::TooLarge(msg))) => {
                assert!(msg.contains("binding") || msg.contains("bytes"), "{msg}");
            }
            Ok(Err(e)) => panic!("gpu: expected TooLarge, got {e:?}"),
        }
    });
}

// -------------------------------------------------------------------- divergence

#[test]
fn a_diverging_muscle_is_flagged_and_the_rest_kept() {
    const UNSTABLE: usize = 6;
    let kse = default_of(ModelId::LinearHill, "K_se");
    let pd = default_of(ModelId::LinearHill, "p");
    let kpe0 = default_of(ModelId::LinearHill, "K_pe");
    // (K_se + K_pe)/p = −100 /s: F − F∞ grows as exp(100 t)
    let kpe_bad = -kse - 100.0 * pd;
    let mut kpe = vec![kpe0; N];
    kpe[UNSTABLE] = kpe_bad;
    let pop = builder(ModelId::LinearHill)
        .set_each("K_pe", kpe.clone())
        .initial_state(vec![Values::Scalar(0.0)])
        .build()
        .unwrap();
    let (dl, act, dt, duration) = (0.002, 0.5, 1e-3, 0.5);
    let l_rest = default_of(ModelId::LinearHill, "L_rest");
    let a_max = default_of(ModelId::LinearHill, "A_max");
    let mut proto = Protocol::new(
        duration,
        dt,
        Path::Constant { value: l_rest + dl },
        Path::Constant { value: act },
    );
    proto.substeps = Some(1);
    // RK4 on dF/dt = −λ (F − F∞) multiplies F − F∞ by R(−λ dt) each step
    let lam = (kse + kpe_bad) / pd;
    let z = -lam * dt;
    let r_step = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
    let f_inf_bad = kse * (kpe_bad * dl + a_max * act) / (kse + kpe_bad);
    let f_at = |n: i32| f_inf_bad + r_step.powi(n) * (0.0 - f_inf_bad);
    let p_bad = pop.muscle_params(UNSTABLE);
    let limit =
        hillbatch::model::DIVERGENCE_FACTOR * <LinearHill as Model>::force_scale::<f64>(&p_bad);
    let step_ref = (1..).find(|&n| f_at(n).abs() > limit).unwrap();
    assert!(
        step_ref > 10 && (step_ref as f64) < duration / dt,
        "reference divergence step {step_ref}"
    );
    each_backend(|b, be| {
        let res = be.run(&pop, &proto).unwrap();
        // the unstable muscle: flagged at the step its force passes the limit
        match res.status[UNSTABLE] {
            Status::Diverged { step } => {
                let slack = if b == "cpu-f64" { 0 } else { 1 };
                assert!(
                    (step as i64 - step_ref as i64).abs() <= slack,
                    "{b}: diverged at step {step}, closed form says {step_ref}"
                );
            }
            s => panic!("{b}: unstable muscle has status {s:?}"),
        }
        let s = &res.summary;
        let fields = [
            s.peak_force[UNSTABLE],
            s.time_of_peak[UNSTABLE],
            s.final_force[UNSTABLE],
            s.impulse[UNSTABLE],
            s.final_state[0][UNSTABLE],
        ];
        assert!(
            fields.iter().all(|v| v.is_finite()),
            "{b}: summary of the diverged muscle is not finite: {fields:?}"
        );
        // frozen at the last good step
        let last_good = match res.status[UNSTABLE] {
            Status::Diverged { step } => step as i32 - 1,
            _ => unreachable!(),
        };
        let want = f_at(last_good);
        let got = s.final_force[UNSTABLE];
        assert!(
            got.abs() <= limit,
            "{b}: final force {got} above the limit {limit}"
        );
        let rtol = if b == "cpu-f64" { 1e-6 } else { 2e-3 };
        assert!(
            relative_eq!(got, want, max_relative = rtol),
            "{b}: final force {got}, closed form at step {last_good}: {want}"
        );
        assert!(
            relative_eq!(s.final_state[0][UNSTABLE], got, max_relative = 1e-6),
            "{b}: final state vs final force"
        );
        // the others: ok, and relaxed as the closed form says
        let tau = pd / (kse + kpe0);
        let f_inf = kse * (kpe0 * dl + a_max * act) / (kse + kpe0);
        let want = f_inf * (1.0 - (-duration / tau).exp());
        let rtol = if b == "cpu-f64" { 1e-6 } else { 1e-4 };
        for i in (0..N).filter(|&i| i != UNSTABLE) {
            assert_eq!(res.status[i], Status::Ok, "{b}: muscle {i}");
            let got = s.final_force[i];
            assert!(
                relative_eq!(got, want, max_relative = rtol),
                "{b}: muscle {i}: final force {got}, want {want}"
            );
        }
        assert_eq!(res.n_flagged(), 1, "{b}");
    });
}
