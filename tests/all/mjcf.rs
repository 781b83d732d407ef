//! MJCF import: MyoSuite's arm against MuJoCo itself, and the MJCF rules
//! (defaults, childclass, include, both actuator forms, compiled dump).
//!
//! References: tests/data/myoarm/, written by `tools/mujoco_myoarm_forces.py`
//! (MuJoCo 4.1.0 from PyPI, myosuite 3.0.0): `compiled.json`, MuJoCo's
//! compiled actuator parameters, and `forces.csv`, MuJoCo's actuator forces
//! (mj_forward at random poses, and mju_muscleGain/Bias at lengths across
//! each length range).

use hillbatch::mjcf::{self, MjcfImport};
use hillbatch::model::{CurveSlot, Curves, Inputs, Model, MAX_STATE};
use hillbatch::models::mujoco::Mujoco;
use std::path::{Path, PathBuf};
use std::process::Command;

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/myoarm")
        .join(p)
}

fn myoarm(compiled: bool) -> MjcfImport {
    let c = data("compiled.json");
    mjcf::import_mjcf(data("myoarm.xml"), compiled.then_some(c.as_path()))
        .expect("the MyoSuite arm imports")
}

/// One compiled actuator: (name, gainprm, dynprm, lengthrange, acc0).
type CompiledActuator = (String, Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// MuJoCo's compiled actuators.
fn compiled() -> Vec<CompiledActuator> {
    let text = std::fs::read_to_string(data("compiled.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let nums = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_f64().unwrap())
            .collect()
    };
    v["actuators"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["name"].as_str().unwrap().to_string(),
                nums(&a["gainprm"]),
                nums(&a["dynprm"]),
                nums(&a["lengthrange"]),
                a["acc0"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn myoarm_every_muscle_actuator_is_imported_by_name() {
    let imp = myoarm(false);
    let want: Vec<String> = compiled().into_iter().map(|a| a.0).collect();
    let got: Vec<String> = imp.muscles.iter().map(|m| m.name.clone()).collect();
    assert_eq!(got.len(), 63);
    assert_eq!(got, want, "names in MuJoCo's actuator order");
    let general = imp.muscles.iter().filter(|m| m.form == "general").count();
    assert_eq!(
        (general, 63 - general),
        (24, 39),
        "24 <general>, 39 <muscle>"
    );
    assert!(imp.skipped.is_empty(), "{:?}", imp.skipped);
    assert!(imp.muscles.iter().all(|m| m.needs.is_empty()));
    assert!(imp.muscles[0].file.ends_with("myoarm_assets.xml"));
}

/// Every mapped parameter equals MuJoCo's compiled value, exactly.
#[test]
fn myoarm_parameters_are_mujocos_compiled_ones() {
    let imp = myoarm(false);
    for (m, (name, g, d, lr, _)) in imp.muscles.iter().zip(compiled()) {
        assert_eq!(m.name, name);
        let want = [
            ("F0", g[2]),
            ("lengthrange_lo", lr[0]),
            ("lengthrange_span", lr[1] - lr[0]),
            ("range_lo", g[0]),
            ("range_span", g[1] - g[0]),
            ("lmin", g[4]),
            ("lmax", g[5]),
            ("vmax", g[6]),
            ("fpmax", g[7]),
            ("fvmax", g[8]),
            ("tau_act", d[0]),
            ("tau_deact", d[1]),
            ("tausmooth", d[2]),
        ];
        for (p, v) in want {
            assert_eq!(m.param(p), Some(v), "{name}: {p}");
        }
    }
}

/// hillbatch's mujoco force (cpu-f64, the model's `outputs`) against
/// MuJoCo's actuator force at the same length, velocity and activation:
/// within 1e-9 relative (absolute floor 1e-9 N for forces that are zero).
#[test]
fn myoarm_forces_match_mujoco() {
    let imp = myoarm(true);
    let pop = imp.population(None).unwrap();
    let text = std::fs::read_to_string(data("forces.csv")).unwrap();
    let cv = Curves::<f64> {
        slots: [CurveSlot {
            mode: 0,
            off: 0,
            len: 0,
            value: 0.0,
        }; hillbatch::model::MAX_CURVE_SLOTS],
        tables: &[],
    };
    let mut rows = 0;
    let mut worst = 0.0f64;
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let i = imp
            .muscles
            .iter()
            .position(|m| m.name == c[0])
            .unwrap_or_else(|| panic!("no muscle {}", c[0]));
        let num = |k: usize| c[k].parse::<f64>().unwrap();
        let (len, vel, act, mj) = (num(2), num(3), num(4), num(5));
        let p = pop.muscle_params(i);
        let inp = Inputs {
            t: 0.0,
            length: len,
            velocity: vel,
            drive: act,
        };
        let mut x = [0.0; MAX_STATE];
        x[0] = act;
        let f = <Mujoco as Model>::outputs(&p, &cv, &inp, &x).force;
        // MuJoCo's actuator force pulls (negative); hillbatch reports tension
        let want = -mj;
        let err = (f - want).abs();
        assert!(
            err <= 1e-9 * want.abs().max(1.0),
            "{} ({}) at length {len}, velocity {vel}, act {act}: hillbatch {f} N, MuJoCo {want} N",
            c[0],
            c[1]
        );
        worst = worst.max(err / want.abs().max(1.0));
        rows += 1;
    }
    assert_eq!(rows, 1512);
    eprintln!("myoarm: {rows} forces, largest relative difference {worst:.2e}");
}

#[test]
fn cli_import_myoarm_lists_every_muscle() {
    let o = Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(["import", data("myoarm.xml").to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("63 muscle actuator(s) imported"), "{out}");
    for (name, ..) in compiled() {
        assert!(
            out.lines()
                .any(|l| l.split_whitespace().next() == Some(&name)),
            "{name} not listed:\n{out}"
        );
    }
}

fn dir_with(files: &[(&str, &str)]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for (n, t) in files {
        std::fs::write(d.path().join(n), t).unwrap();
    }
    d
}

/// Defaults nest, childclass applies, includes are spliced, a shorter
/// gainprm overwrites only its first entries, and other actuators are
/// skipped. Expected values follow MuJoCo's rules (module docs), worked by
/// hand.
#[test]
fn defaults_childclass_include_and_forms() {
    let main = r#"<mujoco model="t">
  <include file="defaults.xml"/>
  <worldbody><body childclass="arm"><joint name="j"/></body></worldbody>
  <actuator>
    <include file="acts.xml"/>
    <general name="g" class="gen" gainprm="0.5 1.5 300" biasprm="0.5 1.5 300 200 0.4 1.7 2 1 1.3" lengthrange="0.1 0.2"/>
    <motor name="mot" joint="j"/>
    <general name="lin" joint="j" dyntype="none" gaintype="fixed" biastype="none" gainprm="10"/>
  </actuator>
</mujoco>"#;
    let defaults = r#"<mujocoinclude>
  <default>
    <muscle force="100"/>
    <default class="arm">
      <muscle timeconst="0.02 0.06" lmax="1.8"/>
      <default class="forearm"><muscle vmax="5"/></default>
    </default>
    <default class="gen">
      <general dyntype="muscle" gaintype="muscle" biastype="muscle" dynprm="0.03 0.07 0.1"
               gainprm="0.75 1.05 -1 200 0.4 1.7 2 1 1.3"/>
    </default>
  </default>
</mujocoinclude>"#;
    let acts = r#"<mujocoinclude>
    <muscle name="a" class="forearm" lengthrange="0.3 0.4"/>
    <muscle name="b" force="250" lengthrange="0.3 0.4"/>
</mujocoinclude>"#;
    let d = dir_with(&[
        ("m.xml", main),
        ("defaults.xml", defaults),
        ("acts.xml", acts),
    ]);
    let imp = mjcf::import_mjcf(d.path().join("m.xml"), None).unwrap();
    let names: Vec<&str> = imp.muscles.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["a", "b", "g"]);
    let a = &imp.muscles[0];
    // main (force 100) -> arm (timeconst, lmax) -> forearm (vmax)
    assert_eq!(a.param("F0"), Some(100.0));
    assert_eq!(a.param("tau_act"), Some(0.02));
    assert_eq!(a.param("tau_deact"), Some(0.06));
    assert_eq!(a.param("lmax"), Some(1.8));
    assert_eq!(a.param("vmax"), Some(5.0));
    assert_eq!(a.param("lmin"), Some(0.5)); // muscle default
    assert!(
        a.file.ends_with("acts.xml") && a.line == 2,
        "{}:{}",
        a.file,
        a.line
    );
    // b: class main (actuators take no childclass from <actuator>)
    let b = &imp.muscles[1];
    assert_eq!(b.param("F0"), Some(250.0));
    assert_eq!(b.param("tau_act"), Some(0.01));
    assert_eq!(b.param("vmax"), Some(1.5));
    // g: the general form; gainprm's first 3 entries overwritten, the rest from the class
    let g = &imp.muscles[2];
    assert_eq!(g.form, "general");
    assert_eq!(g.param("F0"), Some(300.0));
    assert_eq!(g.param("range_lo"), Some(0.5));
    assert_eq!(g.param("range_span"), Some(1.0));
    assert_eq!(g.param("lmin"), Some(0.4));
    assert_eq!(g.param("tausmooth"), Some(0.1));
    let skipped: Vec<&str> = imp.skipped.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(skipped, ["mot", "lin"]);
    assert!(
        imp.skipped[1].1.contains("gaintype=fixed"),
        "{:?}",
        imp.skipped
    );
}

/// force < 0 and a missing lengthrange need the compiled model: listed,
/// not runnable, and the error says how to get it; with a dump they run.
#[test]
fn force_minus_one_and_no_lengthrange_need_the_compiled_model() {
    let main = r#"<mujoco><actuator><muscle name="m" tendon="t" scale="300"/></actuator></mujoco>"#;
    let dump = r#"{"actuators": [{"name": "m", "gainprm": [0.75, 1.05, -1, 300, 0.5, 1.6, 1.5, 1.3, 1.2, 0],
        "biasprm": [0.75, 1.05, -1, 300, 0.5, 1.6, 1.5, 1.3, 1.2, 0], "dynprm": [0.01, 0.04, 0, 0, 0, 0, 0, 0, 0, 0],
        "lengthrange": [0.2, 0.25], "acc0": 12.5}]}"#;
    let d = dir_with(&[("m.xml", main), ("c.json", dump)]);
    let imp = mjcf::import_mjcf(d.path().join("m.xml"), None).unwrap();
    assert_eq!(imp.muscles[0].needs.len(), 2, "{:?}", imp.muscles[0].needs);
    let e = imp.population(None).unwrap_err().to_string();
    assert!(
        e.contains("`m`") && e.contains("line 1") && e.contains("tools/mjcf_compiled.py"),
        "{e}"
    );
    let imp = mjcf::import_mjcf(d.path().join("m.xml"), Some(&d.path().join("c.json"))).unwrap();
    let m = &imp.muscles[0];
    assert_eq!(m.param("F0"), Some(300.0 / 12.5)); // scale / acc0
    assert_eq!(m.param("lengthrange_lo"), Some(0.2));
    assert_eq!(m.param("lengthrange_span"), Some(0.25 - 0.2));
    imp.population(None).unwrap();
}

#[test]
fn a_dump_of_another_model_is_refused() {
    let main = r#"<mujoco><actuator><muscle name="m" force="10" lengthrange="0.2 0.3" lmax="1.7"/></actuator></mujoco>"#;
    let dump = r#"{"actuators": [{"name": "m", "gainprm": [0.75, 1.05, 10, 200, 0.5, 1.6, 1.5, 1.3, 1.2, 0],
        "biasprm": [0.75, 1.05, 10, 200, 0.5, 1.6, 1.5, 1.3, 1.2, 0], "dynprm": [0.01, 0.04, 0, 0, 0, 0, 0, 0, 0, 0],
        "lengthrange": [0.2, 0.3], "acc0": 1}]}"#;
    let d = dir_with(&[("m.xml", main), ("c.json", dump)]);
    let e = mjcf::import_mjcf(d.path().join("m.xml"), Some(&d.path().join("c.json")))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("gainprm[5]") && e.contains("another model"),
        "{e}"
    );
}

#[test]
fn spec_with_mjcf_runs_and_names_the_muscles() {
    let d = dir_with(&[(
        "s.toml",
        &format!(
            "[mjcf]\nfile = \"{}\"\ncompiled = \"{}\"\nmuscles = [\"BIClong\", \"ECRL\"]\n\
             [protocol]\nduration = 0.05\ndt = 0.001\n\
             [protocol.length]\nkind = \"constant\"\nvalue = 1.0\nrelative = true\n\
             [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
            data("myoarm.xml").display(),
            data("compiled.json").display()
        ),
    )]);
    let s = hillbatch::spec::from_file(d.path().join("s.toml")).unwrap();
    assert_eq!(s.population.model(), hillbatch::ModelId::Mujoco);
    assert_eq!(
        s.population.names().unwrap(),
        &["BIClong".to_string(), "ECRL".to_string()]
    );
    // ECRL's class gives MuJoCo's muscle defaults: noted at run
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("ECRL") && n.contains("line 792") && n.contains("lmin = 0.5")),
        "{:?}",
        s.notes
    );
    let mut be = hillbatch::backend::cpu::CpuBackend::<f64>::new();
    let r = hillbatch::Backend::run(&mut be, &s.population, &s.protocol).unwrap();
    assert_eq!(r.name(1), "ECRL");
}

#[test]
fn xml_that_is_not_mjcf_is_refused() {
    let e = mjcf::from_str("<robot name=\"x\"/>", "x.urdf", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.urdf") && e.contains("<robot>") && e.contains("not an MJCF"),
        "{e}"
    );
}

/// The general form names the `gainprm` entry (and its meaning) that is bad,
/// and a `gainprm`/`biasprm` mismatch is refused with both values.
#[test]
fn general_form_bad_values_name_the_gainprm_entry() {
    let xml = |g: &str, b: &str| {
        format!(
            "<mujoco>\n<actuator>\n<general name=\"g1\" dyntype=\"muscle\" gaintype=\"muscle\" biastype=\"muscle\"\n \
             gainprm=\"{g}\" biasprm=\"{b}\" dynprm=\"0.01 0.04\" lengthrange=\"0.1 0.2\"/>\n</actuator>\n</mujoco>\n"
        )
    };
    let ok = "0.75 1.05 100 200 0.5 1.6 1.5 1.3 1.2";
    let bad_lmin = "0.75 1.05 100 200 -0.5 1.6 1.5 1.3 1.2";
    let e = mjcf::from_str(&xml(bad_lmin, bad_lmin), "g.xml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("g.xml")
            && e.contains("line 3")
            && e.contains("`g1`")
            && e.contains("property `gainprm[4]` (lmin"),
        "{e}"
    );
    let e = mjcf::from_str(
        &xml(ok, "0.75 1.05 200 200 0.5 1.6 1.5 1.3 1.2"),
        "g.xml",
        Path::new("."),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("gainprm[2] = 100") && e.contains("biasprm[2] = 200") && e.contains("`g1`"),
        "{e}"
    );
    let imp = mjcf::from_str(&xml(ok, ok), "g.xml", Path::new(".")).unwrap();
    assert_eq!(imp.muscles[0].param("F0"), Some(100.0));
}
