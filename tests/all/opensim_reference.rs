//! hillbatch against OpenSim 4.6 itself: the trajectories that
//! `tools/opensim_reference.py` wrote to `tests/data/opensim/` (OpenSim's
//! RungeKuttaMerson at accuracy 1e-9; format in that script's docstring).
//!
//! Each case is imported as a user would: its class and properties become a
//! one-muscle `.osim` document read by [`hillbatch::osim::from_str`], so the
//! importer's mapping and OpenSim's defaults for everything the case leaves
//! out are part of what is compared. The protocol (musculotendon length,
//! excitation pulse) is the case's; dt = 1 ms, every model at its default
//! substeps and integrator.
//!
//! The helpers are public so that other test modules (millard2012) compare
//! their cases the same way: [`OsimCase::load`], [`compare_case`],
//! [`assert_case`].

use crate::common::*;
use hillbatch::backend::Backend;
use hillbatch::{ModelId, Path, Population, Protocol, Record, Values};
use serde_json::Value;

/// Folder of the reference data.
pub const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/opensim");

/// Columns of a case file, in order.
pub const COLUMNS: [&str; 9] = [
    "time",
    "excitation",
    "mt_length",
    "mt_speed",
    "activation",
    "fiber_length",
    "pennation_angle",
    "fiber_velocity",
    "tendon_force",
];

/// One OpenSim reference case: its entry in `cases.json` and its rows.
#[derive(Debug, Clone)]
pub struct OsimCase {
    /// Case name, e.g. `thelen2003_iso`.
    pub name: String,
    /// OpenSim class.
    pub class: String,
    /// Every property the case sets (OpenSim names; numbers or flags).
    pub properties: serde_json::Map<String, Value>,
    /// The case's protocol object.
    pub protocol: Value,
    /// Rows of [`COLUMNS`], every 1 ms.
    pub rows: Vec<[f64; 9]>,
}

fn num(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("cases.json: {what} is not a number: {v}"))
}

impl OsimCase {
    /// Reads case `name` from `tests/data/opensim/`.
    pub fn load(name: &str) -> OsimCase {
        let text = std::fs::read_to_string(format!("{DATA}/cases.json"))
            .expect("tests/data/opensim/cases.json (run tools/opensim_reference.py)");
        let cases: Vec<Value> = serde_json::from_str(&text).expect("cases.json parses");
        let c = cases
            .iter()
            .find(|c| c["case"] == name)
            .unwrap_or_else(|| panic!("no case {name} in cases.json"));
        let file = c["file"].as_str().expect("file");
        let csv = std::fs::read_to_string(format!("{DATA}/{file}")).expect("case file");
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        assert_eq!(header, COLUMNS, "{file}: columns");
        let rows = lines
            .map(|l| {
                let mut r = [0.0; 9];
                for (k, v) in l.split(',').enumerate() {
                    r[k] = v
                        .parse()
                        .unwrap_or_else(|_| panic!("{file}: bad value {v}"));
                }
                r
            })
            .collect();
        OsimCase {
            name: name.into(),
            class: c["class"].as_str().expect("class").into(),
            properties: c["properties"].as_object().expect("properties").clone(),
            protocol: c["protocol"].clone(),
            rows,
        }
    }

    /// A one-muscle `.osim` document of this case (the muscle is `muscle`).
    pub fn osim_xml(&self) -> String {
        let mut props = String::new();
        for (k, v) in &self.properties {
            let text = match v {
                Value::Bool(b) => b.to_string(),
                Value::Number(n) => n.to_string(),
                other => panic!(
                    "{}: property {k} = {other} is neither a number nor a flag",
                    self.name
                ),
            };
            props.push_str(&format!("<{k}>{text}</{k}>"));
        }
        format!(
            r#"<OpenSimDocument Version="40600"><Model name="{n}"><ForceSet><objects><{c} name="muscle">{props}</{c}></objects></ForceSet></Model></OpenSimDocument>"#,
            n = self.name,
            c = self.class,
        )
    }

    /// The imported population (`model`: `None` for the model the importer
    /// maps the class to) with `set` applied on top (`(parameter, value)`),
    /// and the initial public state `init` if given.
    pub fn population(
        &self,
        model: Option<ModelId>,
        set: &[(&str, f64)],
        init: Option<&[f64]>,
    ) -> Population {
        let imp = hillbatch::osim::from_str(&self.osim_xml(), &self.name).expect("imports");
        let mut b = imp.builder(model, None).expect("maps").builder;
        for (k, v) in set {
            b = b.set(k, *v);
        }
        if let Some(x) = init {
            b = b.initial_state(x.iter().map(|v| Values::Scalar(*v)).collect());
        }
        b.build().expect("valid parameters")
    }

    /// The value of column `col` at row `r`.
    pub fn at(&self, r: usize, col: &str) -> f64 {
        let c = COLUMNS.iter().position(|c| *c == col).expect("column");
        self.rows[r][c]
    }

    /// Duration [s].
    pub fn t_end(&self) -> f64 {
        num(&self.protocol["t_end"], "t_end")
    }

    /// The case's protocol at dt = 1 ms, recording force and activation
    /// every step, at the model's default substeps and integrator.
    pub fn protocol(&self) -> Protocol {
        let mt = &self.protocol["mt_length"];
        let length = match mt["kind"].as_str() {
            Some("constant") => Path::Constant {
                value: num(&mt["value"], "mt_length.value"),
            },
            Some("sine") => Path::Sine {
                offset: num(&mt["mean"], "mean"),
                amplitude: num(&mt["amplitude"], "amplitude"),
                frequency: num(&mt["frequency_hz"], "frequency_hz"),
                phase: 0.0,
            },
            other => panic!("{}: unknown mt_length kind {other:?}", self.name),
        };
        let ex = &self.protocol["excitation"];
        assert_eq!(ex["kind"], "pulse", "{}: excitation kind", self.name);
        let drive = Path::Pulse {
            low: ex.get("rest").map_or(0.0, |v| num(v, "rest")),
            high: num(&ex["value"], "value"),
            t_on: num(&ex["on"], "on"),
            t_off: num(&ex["off"], "off"),
        };
        let mut p = Protocol::new(self.t_end(), 1e-3, length, drive);
        p.record = Record {
            channels: vec!["force".into(), "activation".into()],
            every: 1,
        };
        p
    }
}

/// The largest differences of one run from OpenSim.
#[derive(Debug, Clone, Copy)]
pub struct Comparison {
    /// max |F − F_OpenSim| / F_max.
    pub force: f64,
    /// Row of that maximum.
    pub force_row: usize,
    /// hillbatch's and OpenSim's force there [N].
    pub force_values: (f64, f64),
    /// max |a − a_OpenSim|.
    pub activation: f64,
    /// Row of that maximum.
    pub activation_row: usize,
    /// hillbatch's and OpenSim's activation there.
    pub activation_values: (f64, f64),
}

/// Runs `case` on `backend` (model, parameters and initial state as
/// [`OsimCase::population`]) and measures it against OpenSim's rows.
pub fn compare_case(
    case: &OsimCase,
    model: Option<ModelId>,
    set: &[(&str, f64)],
    init: Option<&[f64]>,
    backend: &mut dyn Backend,
) -> Comparison {
    let pop = case.population(model, set, init);
    let f_max = pop.param("F_max").expect("F_max")[0];
    let res = backend.run(&pop, &case.protocol()).expect("runs");
    assert_eq!(
        res.status[0],
        hillbatch::Status::Ok,
        "{}: status",
        case.name
    );
    let t = res.trajectories.as_ref().expect("trajectories");
    assert_eq!(t.times.len(), case.rows.len(), "{}: rows", case.name);
    let mut c = Comparison {
        force: 0.0,
        force_row: 0,
        force_values: (0.0, 0.0),
        activation: 0.0,
        activation_row: 0,
        activation_values: (0.0, 0.0),
    };
    for (r, row) in case.rows.iter().enumerate() {
        let (f, a) = (t.get(0, r, 0), t.get(1, r, 0));
        let df = (f - row[8]).abs() / f_max;
        // a NaN counts as the largest difference
        if df > c.force || df.is_nan() {
            c.force = df;
            c.force_row = r;
            c.force_values = (f, row[8]);
        }
        let da = (a - row[4]).abs();
        if da > c.activation || da.is_nan() {
            c.activation = da;
            c.activation_row = r;
            c.activation_values = (a, row[4]);
        }
    }
    c
}

/// What one case measured against OpenSim, per backend: max |dF| / F_max
/// and max |da| (the figures `assert_case` prints).
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    /// Case name.
    pub case: &'static str,
    /// Force on cpu-f64, cpu-f32, gpu [F_max].
    pub force: [f64; 3],
    /// Activation on cpu-f64, cpu-f32, gpu.
    pub activation: [f64; 3],
}

/// The tolerance of every reference figure: this factor times the figure
/// measured (issue 31: a 10x loss of accuracy must fail a test, and f32
/// figures may move a little between machines).
pub const FACTOR: f64 = 2.5;

/// The backends in the order of [`Measured`]'s arrays.
pub const BACKENDS: [&str; 3] = ["cpu-f64", "cpu-f32", "gpu"];

/// Measured on commit 8669ae1 (branch issue31's base), AMD EPYC (lscpu
/// "AMD EPYC"), gpu = Mesa llvmpipe (Vulkan): the largest differences from
/// OpenSim 4.6 over each case's rows. The tolerance of each figure is
/// [`FACTOR`] times it; docs/validation.md's table quotes these figures (two digits),
/// and `claims::opensim_table_matches_the_measured_figures` keeps the
/// two in step.
pub const OPENSIM_MEASURED: &[Measured] = &[
    Measured {
        case: "thelen2003_iso",
        force: [7.623e-7, 7.622e-7, 7.650e-7],
        activation: [2.927e-6, 2.937e-6, 2.937e-6],
    },
    Measured {
        case: "thelen2003_sine",
        force: [3.712e-5, 3.709e-5, 3.711e-5],
        activation: [2.927e-6, 2.936e-6, 2.936e-6],
    },
    Measured {
        case: "thelen2003_pennated_iso",
        force: [7.818e-7, 7.775e-7, 7.756e-7],
        activation: [2.927e-6, 2.937e-6, 2.937e-6],
    },
    Measured {
        case: "thelen2003_pennated_sine",
        force: [3.832e-5, 3.830e-5, 3.829e-5],
        activation: [2.927e-6, 2.936e-6, 2.936e-6],
    },
    Measured {
        case: "degroote2016_iso",
        force: [4.720e-6, 4.717e-6, 4.705e-6],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_sine",
        force: [1.320e-5, 1.319e-5, 1.318e-5],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_rigid_iso",
        force: [9.885e-9, 1.122e-7, 1.122e-7],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_rigid_sine",
        force: [9.198e-9, 7.083e-7, 7.368e-7],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_pennated_iso",
        force: [4.333e-6, 4.324e-6, 4.316e-6],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_pennated_sine",
        force: [1.129e-5, 1.128e-5, 1.127e-5],
        activation: [9.865e-9, 6.517e-8, 6.517e-8],
    },
    Measured {
        case: "degroote2016_zero_rest_iso",
        force: [1.719e-4, 1.719e-4, 1.719e-4],
        activation: [1.236e-8, 6.270e-8, 5.897e-8],
    },
];

/// The measured figures of `case` (panics if it has none).
pub fn measured(table: &[Measured], case: &str) -> Measured {
    *table
        .iter()
        .find(|m| m.case == case)
        .unwrap_or_else(|| panic!("no measured figures for case {case}"))
}

/// Index of backend `name` in [`BACKENDS`].
pub fn backend_index(name: &str) -> usize {
    BACKENDS
        .iter()
        .position(|b| *b == name)
        .unwrap_or_else(|| panic!("unknown backend {name}"))
}

/// Compares `case_name` on every backend against OpenSim: force and
/// activation each within [`FACTOR`] times the figure measured on that
/// backend ([`OPENSIM_MEASURED`]). `init` makes the initial public state
/// from the case (`None`: the model's own initial equilibrium). Prints the
/// figures of every backend; a failure names the row, time and both values.
pub fn assert_case(
    case_name: &str,
    model: Option<ModelId>,
    set: &[(&str, f64)],
    init: Option<fn(&OsimCase) -> Vec<f64>>,
) {
    let case = OsimCase::load(case_name);
    let m = measured(OPENSIM_MEASURED, case_name);
    let x0 = init.map(|f| f(&case));
    each_backend(|name, b| {
        let c = compare_case(&case, model, set, x0.as_deref(), b);
        let (fr, ar) = (c.force_row, c.activation_row);
        println!(
            "{case_name} {name}: max |dF| {:.3e} F_max at t = {:.3} s ({} vs OpenSim {}), max |da| {:.3e} at t = {:.3} s",
            c.force, case.rows[fr][0], c.force_values.0, c.force_values.1,
            c.activation, case.rows[ar][0],
        );
        let k = backend_index(name);
        let (ftol, act) = (FACTOR * m.force[k], FACTOR * m.activation[k]);
        assert!(
            c.force <= ftol,
            "{case_name} {name}: force at row {fr} (t = {} s): hillbatch {} N, OpenSim {} N: |dF| = {:.3e} F_max > {ftol:.3e} ({FACTOR} x measured {:.3e})",
            case.rows[fr][0], c.force_values.0, c.force_values.1, c.force, m.force[k]
        );
        assert!(
            c.activation <= act,
            "{case_name} {name}: activation at row {ar} (t = {} s): hillbatch {}, OpenSim {}: |da| = {:.3e} > {act:.3e} ({FACTOR} x measured {:.3e})",
            case.rows[ar][0], c.activation_values.0, c.activation_values.1, c.activation, m.activation[k]
        );
    });
}

/// OpenSim's initial state `(a, l_fiber)` of a Thelen case. For a moving
/// musculotendon OpenSim's `Thelen2003Muscle::initMuscleState` starts from a
/// heuristic fiber velocity (the path speed shared between fiber and tendon
/// by their stiffnesses), which thelen2003's static initial equilibrium does
/// not reproduce (15.7 N vs 10.0 N at t = 0 in thelen2003_sine, gone within
/// a few ms); the sine cases therefore start from OpenSim's state, as a
/// user's `[initial_state]` would.
fn thelen_start(c: &OsimCase) -> Vec<f64> {
    vec![c.at(0, "activation"), c.at(0, "fiber_length")]
}

#[test]
fn thelen2003_iso_matches_opensim() {
    assert_case("thelen2003_iso", None, &[], None);
}

#[test]
fn thelen2003_sine_matches_opensim() {
    assert_case("thelen2003_sine", None, &[], Some(thelen_start));
}

#[test]
fn thelen2003_pennated_iso_matches_opensim() {
    assert_case("thelen2003_pennated_iso", None, &[], None);
}

#[test]
fn thelen2003_pennated_sine_matches_opensim() {
    assert_case("thelen2003_pennated_sine", None, &[], Some(thelen_start));
}

#[test]
fn degroote2016_iso_matches_opensim() {
    assert_case("degroote2016_iso", None, &[], None);
}

#[test]
fn degroote2016_sine_matches_opensim() {
    assert_case("degroote2016_sine", None, &[], None);
}

#[test]
fn degroote2016_rigid_iso_matches_opensim() {
    assert_case("degroote2016_rigid_iso", None, &[], None);
}

#[test]
fn degroote2016_rigid_sine_matches_opensim() {
    assert_case("degroote2016_rigid_sine", None, &[], None);
}

#[test]
fn degroote2016_pennated_iso_matches_opensim() {
    assert_case("degroote2016_pennated_iso", None, &[], None);
}

#[test]
fn degroote2016_pennated_sine_matches_opensim() {
    assert_case("degroote2016_pennated_sine", None, &[], None);
}

/// OpenSim's initial state `(a, f_T/F_max)` of a DeGroote case.
fn degroote_start(c: &OsimCase) -> Vec<f64> {
    let f_max = c.properties["max_isometric_force"].as_f64().unwrap();
    vec![c.at(0, "activation"), c.at(0, "tendon_force") / f_max]
}

/// DeGroote at rest excitation 0 (OpenSim has no activation floor): with
/// `a_min = 0`, from OpenSim's initial state (a = 0.01, which is not a
/// steady state at excitation 0), hillbatch's activation follows OpenSim's
/// down to a ≈ 1e-5 before the pulse and 2e-4 after it (the case ends at
/// 0.75 s: OpenSim's run time grows like 1/a).
///
/// Issue 10, item 4: below a ≈ 1e-3 the compliant tendon's relaxation is
/// faster than an explicit substep can follow (the velocity used to flip
/// between ±v_max, 4.9e-3 F_max at t = 0.063 s); the velocity solve's
/// damping floor (`degroote_damping`, relaxation time ≥ 0.25 ms) keeps it
/// within 1.7e-4 F_max (docs/validation.md) at the default 4 substeps.
#[test]
fn degroote2016_zero_rest_matches_opensim_with_a_min_0() {
    assert_case(
        "degroote2016_zero_rest_iso",
        None,
        &[("a_min", 0.0)],
        Some(degroote_start),
    );
}

/// Compares model `model` (parameters `p`, storage order) with OpenSim's own
/// curve samples in `curves_<class>.csv`, rows whose `params` column is
/// `params`: every curve of those rows (each must be a curve of `model`
/// under the same name; `expect` lists them all), value within `tol`
/// (absolute, normalised units). Prints the largest difference per curve. The x of every curve is OpenSim's (l_T/l_slack for the tendon).
pub fn assert_curves(
    class: &str,
    params: &str,
    model: ModelId,
    p: &[f64],
    tol: f64,
    expect: &[&str],
) {
    let text = std::fs::read_to_string(format!("{DATA}/curves_{class}.csv")).expect("curves file");
    let cv = hillbatch::model::Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: hillbatch::model::CURVE_ZERO,
            off: 0,
            len: 0,
            value: 0.0,
        }; hillbatch::model::MAX_CURVE_SLOTS],
        tables: &[],
    };
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[4] != params {
            continue;
        }
        let (name, x, want): (&str, f64, f64) =
            (f[0], f[1].parse().unwrap(), f[2].parse().unwrap());
        // every curve OpenSim sampled must be one hillbatch has: none is
        // skipped silently
        let got = model.curve(name, x, p, &cv).unwrap_or_else(|e| {
            panic!(
                "{class}: OpenSim's curve {name} is not a curve of {}: {e}",
                model.id()
            )
        });
        let d = (got - want).abs();
        assert!(
            d <= tol,
            "{class} {name}({x}): hillbatch {} {got}, OpenSim {want}: |d| = {d:.3e} > {tol:e}",
            model.id()
        );
        let w = worst.entry(name.to_string()).or_insert(0.0);
        *w = w.max(d);
    }
    let compared: Vec<&str> = worst.keys().map(|k| k.as_str()).collect();
    let mut want: Vec<&str> = expect.to_vec();
    want.sort();
    assert_eq!(
        compared,
        want,
        "{class}: curves compared with {} (params {params})",
        model.id()
    );
    println!("{class} vs {}: largest |d| per curve {worst:?}", model.id());
}

/// thelen2003's curves at OpenSim's defaults against Thelen2003Muscle's own
/// multipliers (active and passive force-length of l_M/l_opt, tendon force
/// of l_T/l_slack: the tendon curve's x is l_T/l_slack, as in every model).
#[test]
fn thelen2003_curves_match_opensim() {
    let case = OsimCase::load("thelen2003_iso");
    let pop = case.population(None, &[], None);
    let p: Vec<f64> = pop.params().iter().map(|c| c[0]).collect();
    // 1e-9: OpenSim's samples carry about ten digits (measured 5.0e-10 on
    // 8669ae1; a tolerance of 2x the file's resolution)
    assert_curves(
        "Thelen2003Muscle",
        "default",
        ModelId::Thelen2003,
        &p,
        1e-9,
        &[
            "active-force-length",
            "passive-force-length",
            "tendon-force-length",
        ],
    );
}

/// degroote2016's curves against DeGrooteFregly2016Muscle's own functions.
#[test]
fn degroote2016_curves_match_opensim() {
    let case = OsimCase::load("degroote2016_iso");
    let pop = case.population(None, &[], None);
    let p: Vec<f64> = pop.params().iter().map(|c| c[0]).collect();
    assert_curves(
        "DeGrooteFregly2016Muscle",
        "default",
        ModelId::DeGroote2016,
        &p,
        1e-9, // measured 5.0e-10 on 8669ae1: the samples' resolution, see above
        &[
            "active-force-length",
            "force-velocity",
            "force-velocity-inverse",
            "passive-force-length",
            "tendon-force-length",
        ],
    );
}
