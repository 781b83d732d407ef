//! OpenSim model import tests: the two real OpenSim models in
//! `../shared/data/osim/` (expected values read off the files' text), small
//! hand-written documents for defaults, errors and skipped classes, specs
//! with an `[osim]` section run on cpu-f64, and `hillbatch import`.
//!
//! Parameters are looked up by their final names, so these tests hold both
//! while `thelen2003`/`degroote2016` are stubs (only `F_max`, `l_opt`) and
//! once they have their full parameter tables.

// expected values are the files' text, digit for digit
#![allow(clippy::excessive_precision)]

use approx::assert_relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::osim::{self, ImportedMuscle, OsimImport};
use hillbatch::{ModelId, Status};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A real OpenSim model from `../shared/data/osim/`.
fn shared_osim(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/osim")
        .join(name);
    assert!(
        p.exists(),
        "{} is missing: the OpenSim import tests need ../shared/data/osim beside the project",
        p.display()
    );
    p
}

fn arm26() -> OsimImport {
    osim::import_osim(shared_osim("arm26.osim")).expect("arm26.osim imports")
}

fn squat() -> OsimImport {
    osim::import_osim(shared_osim("squatToStand_3dof9musc.osim"))
        .expect("squatToStand_3dof9musc.osim imports")
}

fn muscle<'a>(imp: &'a OsimImport, name: &str) -> &'a ImportedMuscle {
    imp.muscles
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no muscle `{name}` in {}", imp.source))
}

/// Asserts every `(parameter, value)` of `want` on muscle `m`.
fn check_params(m: &ImportedMuscle, want: &[(&str, f64)]) {
    for (name, v) in want {
        let got = m
            .param(name)
            .unwrap_or_else(|| panic!("{}: parameter `{name}` missing", m.name));
        assert_relative_eq!(got, *v, max_relative = 1e-15, epsilon = 0.0);
    }
}

/// A minimal document around `objects` (the ForceSet's content).
fn doc(objects: &str) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"t\">\n\
         <ForceSet name=\"forceset\">\n<objects>\n{objects}</objects>\n</ForceSet>\n</Model>\n</OpenSimDocument>\n"
    )
}

fn err_text(r: hillbatch::Result<OsimImport>) -> String {
    match r {
        Ok(imp) => panic!("expected an error, got {} muscles", imp.muscles.len()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn arm26_six_thelen_muscles_with_the_files_values() {
    let imp = arm26();
    assert_eq!(imp.model_name, "arm26");
    let names: Vec<&str> = imp.muscles.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]
    );
    assert!(imp.skipped.is_empty(), "skipped: {:?}", imp.skipped);
    for m in &imp.muscles {
        assert_eq!(m.class, "Thelen2003Muscle");
        assert_eq!(m.model, ModelId::Thelen2003);
    }
    // arm26.osim lines 1015-1113
    let tri = muscle(&imp, "TRIlong");
    assert_eq!(tri.line, 1015);
    check_params(
        tri,
        &[
            ("F_max", 798.52),
            ("l_opt", 0.134),
            ("l_slack", 0.143),
            ("alpha_opt", 0.20943951),
            ("v_max", 10.0),
            ("tau_act", 0.01),
            ("tau_deact", 0.04),
            ("e0_T", 0.033),
            ("e0_M", 0.6),
            ("k_active", 0.5),
            ("k_passive", 4.0),
            ("A_f", 0.3),
            ("F_len", 1.8),
            // not in the file: OpenSim 4 defaults
            ("a_min", 0.01),
            ("fv_linear", 0.95),
        ],
    );
    check_params(
        muscle(&imp, "TRImed"),
        &[("F_max", 624.3), ("l_opt", 0.1138), ("l_slack", 0.0908)],
    );
    check_params(
        muscle(&imp, "BICshort"),
        &[
            ("F_max", 435.56),
            ("l_opt", 0.1321),
            ("l_slack", 0.1923),
            ("alpha_opt", 0.0),
        ],
    );
    check_params(
        muscle(&imp, "BRA"),
        &[("F_max", 987.26), ("l_opt", 0.0858), ("l_slack", 0.0535)],
    );
    let defaulted = tri
        .notes
        .iter()
        .find(|n| n.contains("OpenSim defaults"))
        .expect("a note on defaulted fields");
    assert!(
        defaulted.contains("minimum_activation = 0.01"),
        "{defaulted}"
    );
    assert!(
        defaulted.contains("fv_linear_extrap_threshold = 0.95"),
        "{defaulted}"
    );
    assert!(
        !defaulted.contains("max_isometric_force"),
        "F_max is in the file: {defaulted}"
    );
}

#[test]
fn squat_to_stand_nine_millard_muscles_map_to_millard2012() {
    let imp = squat();
    let names: Vec<&str> = imp.muscles.iter().map(|m| m.name.as_str()).collect();
    // the <defaults> template `default` is not a muscle
    assert_eq!(
        names,
        [
            "bifemsh_r",
            "med_gas_r",
            "glut_max2_r",
            "psoas_r",
            "rect_fem_r",
            "semimem_r",
            "soleus_r",
            "tib_ant_r",
            "vas_int_r"
        ]
    );
    assert!(imp.skipped.is_empty(), "skipped: {:?}", imp.skipped);
    for m in &imp.muscles {
        assert_eq!(m.class, "Millard2012EquilibriumMuscle");
        assert_eq!(m.model, ModelId::Millard2012);
        let all = m.notes.join("\n");
        assert!(
            all.contains("curve parameters read")
                && all.contains("ActiveForceLengthCurve(min_norm_active_fiber_length = 0.25,"),
            "{}: {all}",
            m.name
        );
        assert!(m.unmapped(ModelId::Millard2012).is_empty(), "{}", m.name);
    }
    // squatToStand_3dof9musc.osim lines 2414-2501
    check_params(
        muscle(&imp, "soleus_r"),
        &[
            ("F_max", 7924.9967210000004),
            ("l_opt", 0.043999999999999997),
            ("l_slack", 0.27675587237597599),
            ("alpha_opt", 0.38142888000000003),
            ("fiber_damping", 0.01),
            ("a_min", 0.01),
            ("fpe_e_iso", 0.69999999999999996),
            ("rigid_tendon", 0.0),
            // from the <defaults> template (line 102), equal to OpenSim's default
            ("v_max", 10.0),
            // not in the file: OpenSim defaults for Millard2012EquilibriumMuscle
            ("tau_act", 0.010),
            ("tau_deact", 0.040),
            ("tfl_e_iso", 0.049),
            // the file's ActiveForceLengthCurve (line 2463)
            ("afl_l_min", 0.25),
            ("afl_l_trans", 0.77),
            ("afl_l_max", 1.9),
            ("afl_slope", 0.75),
            ("afl_min", 0.0),
            ("fv_ecc_gain", 0.4),
            ("fpe_k_iso", 0.0), // fitted
            ("alpha_max", 0.1f64.acos()),
        ],
    );
    // lines 1782-1878: ignore_tendon_compliance = true
    let bif = muscle(&imp, "bifemsh_r");
    check_params(
        bif,
        &[
            ("F_max", 557.11475409835998),
            ("l_opt", 0.1103),
            ("l_slack", 0.105817218589115),
            ("alpha_opt", 0.26422317000000001),
            ("rigid_tendon", 1.0),
        ],
    );
    check_params(
        muscle(&imp, "vas_int_r"),
        &[
            ("F_max", 9593.95082),
            ("l_opt", 0.129299999999999999),
            ("l_slack", 0.17221067034576301),
            ("rigid_tendon", 0.0),
        ],
    );
    let rigid: Vec<&str> = imp
        .muscles
        .iter()
        .filter(|m| m.param("rigid_tendon") == Some(1.0))
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(rigid, ["bifemsh_r", "glut_max2_r", "psoas_r"]);
}

#[test]
fn missing_fields_take_the_defaults_template_then_opensim_defaults() {
    let xml = format!(
        "<OpenSimDocument Version=\"40000\"><Model name=\"t\">\n<defaults>\n\
         <Thelen2003Muscle name=\"default\"><max_contraction_velocity>8</max_contraction_velocity>\
         <Af>0.3</Af></Thelen2003Muscle>\n</defaults>\n{}",
        &doc("<Thelen2003Muscle name=\"m\"><Af>0.2</Af></Thelen2003Muscle>\n")
            [doc("").find("<ForceSet").unwrap()..]
    );
    let imp = osim::from_str(&xml, "t.osim").unwrap();
    assert_eq!(imp.muscles.len(), 1, "the template is not a muscle");
    check_params(
        &imp.muscles[0],
        &[
            ("v_max", 8.0),    // template
            ("A_f", 0.2),      // the muscle's own beats the template
            ("F_max", 1000.0), // OpenSim Muscle defaults
            ("l_opt", 0.1),
            ("l_slack", 0.2),
            ("alpha_opt", 0.0),
            ("tau_act", 0.015), // Thelen2003Muscle defaults (OpenSim 4)
            ("tau_deact", 0.050),
            ("e0_T", 0.04),
            ("e0_M", 0.6),
            ("k_active", 0.45),
            ("k_passive", 5.0),
            ("F_len", 1.4),
            ("a_min", 0.01),
            ("fv_linear", 0.95),
        ],
    );
}

#[test]
fn degroote_fields_and_defaults() {
    let imp = osim::from_str(
        &doc("<DeGrooteFregly2016Muscle name=\"g\">\
             <max_isometric_force>1500</max_isometric_force>\
             <tendon_strain_at_one_norm_force>0.06</tendon_strain_at_one_norm_force>\
             <passive_fiber_strain_at_one_norm_force>0.5</passive_fiber_strain_at_one_norm_force>\
             <active_force_width_scale>1.5</active_force_width_scale>\
             <fiber_damping>0.02</fiber_damping>\
             <ignore_tendon_compliance>true</ignore_tendon_compliance>\
             </DeGrooteFregly2016Muscle>\n\
             <DeGrooteFregly2016Muscle name=\"d\"/>\n"),
        "g.osim",
    )
    .unwrap();
    check_params(
        muscle(&imp, "g"),
        &[
            ("F_max", 1500.0),
            ("e0_T", 0.06),
            ("e0_M", 0.5),
            ("fl_width", 1.5),
            ("fiber_damping", 0.02),
            ("rigid_tendon", 1.0),
        ],
    );
    // DeGrooteFregly2016Muscle::constructProperties (OpenSim 4)
    let d = muscle(&imp, "d");
    check_params(
        d,
        &[
            ("tau_act", 0.015),
            ("tau_deact", 0.060),
            ("e0_T", 0.049),
            ("e0_M", 0.6),
            ("fl_width", 1.0),
            ("fiber_damping", 0.0),
            ("b_act", 0.1),
            ("rigid_tendon", 0.0),
        ],
    );
    assert_eq!(
        d.param("a_min"),
        Some(0.0),
        "OpenSim's DeGroote has no minimum activation: imported at a_min = 0"
    );
    assert!(!d.notes.iter().any(|n| n.contains("Millard")));
}

#[test]
fn millard_opensim3_activation_child_is_read() {
    let imp = osim::from_str(
        &doc(
            "<Millard2012EquilibriumMuscle name=\"m3\">\
             <MuscleFirstOrderActivationDynamicModel name=\"m3_act\">\
             <activation_time_constant>0.02</activation_time_constant>\
             <deactivation_time_constant>0.07</deactivation_time_constant>\
             <minimum_activation>0.05</minimum_activation>\
             </MuscleFirstOrderActivationDynamicModel>\
             <TendonForceLengthCurve><strain_at_one_norm_force>0.05</strain_at_one_norm_force></TendonForceLengthCurve>\
             </Millard2012EquilibriumMuscle>\n",
        ),
        "m3.osim",
    )
    .unwrap();
    check_params(
        &imp.muscles[0],
        &[
            ("tau_act", 0.02),
            ("tau_deact", 0.07),
            ("a_min", 0.05),
            ("tfl_e_iso", 0.05),
            ("fpe_e_iso", 0.7),     // FiberForceLengthCurve default
            ("fiber_damping", 0.1), // Millard2012EquilibriumMuscle default
        ],
    );
}

#[test]
fn other_muscle_classes_are_skipped_with_their_class() {
    let imp = osim::from_str(
        &doc(
            "<RigidTendonMuscle name=\"r\"><max_isometric_force>5</max_isometric_force></RigidTendonMuscle>\n\
             <Schutte1993Muscle_Deprecated name=\"s\"/>\n\
             <Thelen2003Muscle name=\"t\"/>\n\
             <McKibbenActuator name=\"k\"/>\n\
             <FancyNewMuscle name=\"f\"/>\n\
             <CoordinateActuator name=\"not_a_muscle\"/>\n\
             <PathActuator name=\"nor_this\"/>\n",
        ),
        "mix.osim",
    )
    .unwrap();
    assert_eq!(imp.muscles.len(), 1);
    assert_eq!(imp.muscles[0].name, "t");
    let want: Vec<(String, String)> = [
        ("r", "RigidTendonMuscle"),
        ("s", "Schutte1993Muscle_Deprecated"),
        ("k", "McKibbenActuator"),
        ("f", "FancyNewMuscle"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(imp.skipped, want);
    // selecting a skipped muscle says why
    let e = imp.population(None, Some(&["r"])).unwrap_err().to_string();
    assert!(
        e.contains("RigidTendonMuscle") && e.contains("does not import"),
        "{e}"
    );
}

#[test]
fn malformed_xml_names_line_column_and_element() {
    // line 7: the closing tag does not match <max_isometric_force>
    let xml = doc("<Thelen2003Muscle name=\"TRIlong\">\n\
         <max_isometric_force>798.52</optimal_fiber_length>\n\
         </Thelen2003Muscle>\n");
    let e = err_text(osim::from_str(&xml, "bad.osim"));
    assert!(e.contains("bad.osim"), "{e}");
    assert!(e.contains("line 7"), "{e}");
    assert!(e.contains("column"), "{e}");
    assert!(e.contains("malformed XML"), "{e}");
    assert!(e.contains("max_isometric_force"), "{e}");
    assert!(e.contains("TRIlong"), "{e}");

    // a truncated file: the element still open at the end is named
    let cut = &xml[..xml.find("</Thelen2003Muscle>").unwrap()];
    let cut = cut.replace("</optimal_fiber_length>", "</max_isometric_force>");
    let e = err_text(osim::from_str(&cut, "cut.osim"));
    assert!(e.contains("line"), "{e}");
    assert!(e.contains("Thelen2003Muscle"), "{e}");

    // the real arm26 with one tag broken: the line of the break is given
    let text = std::fs::read_to_string(shared_osim("arm26.osim")).unwrap();
    let broken = text.replacen(
        "<max_isometric_force>798.52</max_isometric_force>",
        "<max_isometric_force>798.52</max_isometric_forc>",
        1,
    );
    assert_ne!(broken, text);
    let e = err_text(osim::from_str(&broken, "arm26-broken.osim"));
    assert!(e.contains("line 1088"), "{e}");
    assert!(e.contains("TRIlong"), "{e}");
}

#[test]
fn non_numeric_field_names_muscle_element_and_line() {
    let xml = doc("<Thelen2003Muscle name=\"BIClong\">\n\
         <max_isometric_force>624.3</max_isometric_force>\n\
         <optimal_fiber_length>0.11 m</optimal_fiber_length>\n\
         </Thelen2003Muscle>\n");
    let e = err_text(osim::from_str(&xml, "nn.osim"));
    assert!(e.contains("BIClong"), "{e}");
    assert!(e.contains("<optimal_fiber_length>"), "{e}");
    assert!(e.contains("line 8"), "{e}");
    assert!(e.contains("0.11 m"), "{e}");

    let xml = doc("<Millard2012EquilibriumMuscle name=\"sol\">\n\
         <ignore_tendon_compliance>maybe</ignore_tendon_compliance>\n\
         </Millard2012EquilibriumMuscle>\n");
    let e = err_text(osim::from_str(&xml, "flag.osim"));
    assert!(
        e.contains("sol") && e.contains("ignore_tendon_compliance") && e.contains("line 7"),
        "{e}"
    );
}

#[test]
fn population_by_name_on_the_current_models() {
    let imp = arm26();
    let pop = imp.population(None, None).unwrap();
    assert_eq!(pop.model(), ModelId::Thelen2003);
    assert_eq!(pop.len(), 6);
    let fmax = pop.param("F_max").unwrap();
    let want = [798.52, 624.3, 624.3, 624.3, 435.56, 987.26];
    for (i, (g, w)) in fmax.iter().zip(want).enumerate() {
        assert_eq!(*g, w, "muscle {i}: F_max {g} vs {w}");
    }
    // every parameter the model has (whatever its table is now) comes from the file
    let info = ModelId::Thelen2003.info();
    for (k, spec) in info.params.iter().enumerate() {
        for (i, m) in imp.muscles.iter().enumerate() {
            if let Some(v) = m.param(spec.name) {
                assert_eq!(pop.params()[k][i], v, "{} of {}", spec.name, m.name);
            }
        }
    }
    // a selection, in the order given
    let pop = imp.population(None, Some(&["BRA", "TRIlong"])).unwrap();
    assert_eq!(pop.param("F_max").unwrap(), &[987.26, 798.52]);
    let e = imp
        .population(None, Some(&["BRA", "deltoid"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("deltoid") && e.contains("BIClong"), "{e}");
    // Millard muscles become a millard2012 population
    let pop = squat().population(None, None).unwrap();
    assert_eq!(pop.model(), ModelId::Millard2012);
    assert_eq!(pop.len(), 9);
    assert_eq!(pop.param("F_max").unwrap()[6], 7924.9967210000004);
}

#[test]
fn classes_of_different_models_cannot_share_a_population() {
    let imp = osim::from_str(
        &doc("<Thelen2003Muscle name=\"bic\"/>\n\
             <Millard2012EquilibriumMuscle name=\"sol\"/>\n"),
        "mixed.osim",
    )
    .unwrap();
    let e = imp.population(None, None).unwrap_err().to_string();
    assert!(
        e.contains("bic")
            && e.contains("sol")
            && e.contains("thelen2003")
            && e.contains("millard2012"),
        "{e}"
    );
    // each alone, or a forced model, is fine
    assert_eq!(imp.population(None, Some(&["sol"])).unwrap().len(), 1);
    let pop = imp.population(Some(ModelId::DeGroote2016), None).unwrap();
    assert_eq!(pop.len(), 2);
    assert_eq!(pop.param("F_max").unwrap(), &[1000.0, 1000.0]);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const PROTOCOL: &str = "[protocol]\nduration = 0.2\ndt = 0.001\n\
    [protocol.length]\nkind = \"constant\"\nvalue = 1.0\nrelative = true\n\
    [protocol.excitation]\nkind = \"pulse\"\nhigh = 1.0\nt_on = 0.05\nt_off = 0.07\n";

#[test]
fn spec_with_osim_runs_on_cpu_f64() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("models");
    std::fs::create_dir(&sub).unwrap();
    std::fs::copy(shared_osim("arm26.osim"), sub.join("arm26.osim")).unwrap();
    // the osim path is relative to the spec's directory
    let spec = write(
        dir.path(),
        "arm.toml",
        &format!(
            "[osim]\nfile = \"models/arm26.osim\"\nmuscles = [\"BIClong\", \"BICshort\", \"BRA\"]\n\
             [params]\nF_max = [600.0, 400.0, 900.0]\n{PROTOCOL}"
        ),
    );
    let s = hillbatch::spec::from_file(&spec).unwrap();
    assert_eq!(s.population.model(), ModelId::Thelen2003);
    assert_eq!(s.population.len(), 3);
    // [params] overrides the imported values
    assert_eq!(s.population.param("F_max").unwrap(), &[600.0, 400.0, 900.0]);
    assert_eq!(
        s.population.param("l_opt").unwrap(),
        &[0.1157, 0.1321, 0.0858]
    );
    let res = CpuBackend::<f64>::new()
        .run(&s.population, &s.protocol)
        .unwrap();
    assert_eq!(res.n, 3);
    for i in 0..3 {
        assert_eq!(res.status[i], Status::Ok, "muscle {i}");
        let pk = res.summary.peak_force[i];
        assert!(pk.is_finite() && pk > 0.0, "muscle {i}: peak force {pk}");
    }

    // the nine Millard muscles of squatToStand, as one millard2012 population
    std::fs::copy(
        shared_osim("squatToStand_3dof9musc.osim"),
        dir.path().join("squat.osim"),
    )
    .unwrap();
    let spec = write(
        dir.path(),
        "squat.toml",
        &format!("[osim]\nfile = \"squat.osim\"\n{PROTOCOL}"),
    );
    let s = hillbatch::spec::from_file(&spec).unwrap();
    assert_eq!(s.population.model(), ModelId::Millard2012);
    assert_eq!(s.population.len(), 9);
    let res = CpuBackend::<f64>::new()
        .run(&s.population, &s.protocol)
        .unwrap();
    for i in 0..9 {
        assert_eq!(res.status[i], Status::Ok, "muscle {i}");
        let pk = res.summary.peak_force[i];
        assert!(pk.is_finite() && pk > 0.0, "muscle {i}: peak force {pk}");
    }

    // the shipped example runs too (all six arm26 muscles)
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/arm26.toml");
    let s = hillbatch::spec::from_file(&ex).unwrap();
    assert_eq!(s.population.len(), 6);
    let res = CpuBackend::<f64>::new()
        .run(&s.population, &s.protocol)
        .unwrap();
    assert!(
        res.status.iter().all(|s| *s == Status::Ok),
        "{:?}",
        res.status
    );
    assert!(res
        .summary
        .peak_force
        .iter()
        .all(|f| f.is_finite() && *f > 0.0));
    // the example's osim file is the real one, unchanged
    assert_eq!(
        std::fs::read(ex.with_file_name("arm26.osim")).unwrap(),
        std::fs::read(shared_osim("arm26.osim")).unwrap()
    );
}

#[test]
fn spec_osim_errors_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "mixed.osim",
        &doc("<Thelen2003Muscle name=\"bic\"/>\n<Millard2012EquilibriumMuscle name=\"sol\"/>\n"),
    );
    let bad = |body: &str| -> String {
        let p = write(dir.path(), "s.toml", &format!("{body}\n{PROTOCOL}"));
        hillbatch::spec::from_file(&p).unwrap_err().to_string()
    };
    let e = bad("[osim]\nfile = \"mixed.osim\"");
    assert!(
        e.contains("bic") && e.contains("sol") && e.contains("different models"),
        "{e}"
    );
    // choosing one, or forcing a model, works
    let p = write(
        dir.path(),
        "ok.toml",
        &format!("[osim]\nfile = \"mixed.osim\"\nmuscles = [\"sol\"]\n{PROTOCOL}"),
    );
    assert_eq!(
        hillbatch::spec::from_file(&p).unwrap().population.model(),
        ModelId::Millard2012
    );
    let p = write(
        dir.path(),
        "ok2.toml",
        &format!("[osim]\nfile = \"mixed.osim\"\nmodel = \"thelen2003\"\n{PROTOCOL}"),
    );
    assert_eq!(hillbatch::spec::from_file(&p).unwrap().population.len(), 2);

    let e = bad("model = \"thelen2003\"\n[osim]\nfile = \"mixed.osim\"");
    assert!(e.contains("`model`") && e.contains("[osim]"), "{e}");
    let e = bad("[osim]\nfile = \"nowhere.osim\"");
    assert!(e.contains("osim.file") && e.contains("nowhere.osim"), "{e}");
    let e = bad("[osim]\nfile = \"mixed.osim\"\nmuscles = [\"quad\"]");
    assert!(e.contains("quad") && e.contains("bic"), "{e}");
    let e = bad("[osim]\nfile = \"mixed.osim\"\nmuskles = [\"sol\"]");
    assert!(e.contains("muskles"), "{e}");
    let e = bad("muscles = 3");
    assert!(e.contains("model") && e.contains("missing"), "{e}");
}

fn hillbatch_cmd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(args)
        .output()
        .expect("the hillbatch binary starts")
}

#[test]
fn cli_import_arm26_table_and_json() {
    let file = shared_osim("arm26.osim");
    let o = hillbatch_cmd(&["import", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for name in ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"] {
        let row = out
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no row for {name}:\n{out}"));
        assert!(
            row.contains("Thelen2003Muscle") && row.contains("thelen2003"),
            "{row}"
        );
    }
    let tri = out.lines().find(|l| l.contains("TRIlong ")).unwrap();
    for v in ["798.52", "0.134", "0.143", "0.20943951", "0.01/0.04"] {
        assert!(tri.contains(v), "{v} not in: {tri}");
    }
    for head in [
        "F_max",
        "l_opt",
        "l_slack",
        "alpha_opt",
        "v_max",
        "tau_act/tau_deact",
        "notes",
    ] {
        assert!(out.contains(head), "header {head} missing:\n{out}");
    }
    assert!(out.contains("6 muscle(s) imported, 0 skipped"), "{out}");
    assert!(out.contains("path geometry"), "{out}");

    let o = hillbatch_cmd(&["import", file.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    let objs: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(objs.len(), 6);
    assert_eq!(objs[0]["name"], "TRIlong");
    assert_eq!(objs[0]["class"], "Thelen2003Muscle");
    assert_eq!(objs[0]["model"], "thelen2003");
    assert_eq!(objs[0]["params"]["F_max"], 798.52);
    assert_eq!(objs[0]["params"]["F_len"], 1.8);
    assert_eq!(objs[5]["name"], "BRA");
    assert!(objs[0]["notes"].as_array().is_some());

    // Millard: the table says what it was mapped to
    let o = hillbatch_cmd(&[
        "import",
        shared_osim("squatToStand_3dof9musc.osim").to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    let sol = out.lines().find(|l| l.contains("soleus_r ")).unwrap();
    assert!(sol.contains("millard2012"), "{sol}");
    for want in [
        "curve parameters read",
        "ActiveForceLengthCurve(min_norm_active_fiber_length = 0.25, transition_norm_fiber_length = 0.77,",
        "ForceVelocityCurve(",
        "max_eccentric_velocity_force_multiplier = 1.4, concentric_curviness = 0.6 (default)",
        "FiberForceLengthCurve(strain_at_zero_force = 0, strain_at_one_norm_force = 0.7,",
        "TendonForceLengthCurve(strain_at_one_norm_force = 0.049 (default), stiffness_at_one_norm_force = 0 (fitted)",
    ] {
        assert!(out.contains(want), "`{want}` not in:\n{out}");
    }

    // a malformed file fails with the line
    let dir = tempfile::tempdir().unwrap();
    let bad = write(
        dir.path(),
        "bad.osim",
        "<OpenSimDocument>\n<Model>\n</Modl>\n",
    );
    let o = hillbatch_cmd(&["import", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("line 3") && err.contains("Model"), "{err}");
}
