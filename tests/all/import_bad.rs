//! Bad-value corpus of the importers: each property of each importer made
//! negative, zero, NaN and missing, one test per case. An error must name
//! the file, the line, the muscle and the property; a missing property must
//! name the default used, at `import` (the muscle's notes) and at `run` (the
//! spec's notes, which `hillbatch run` prints).
//!
//! Which values are allowed follows the models' physics, stated per row:
//! every force, length, time constant, curve width and strain must be
//! positive; zero is allowed for a pennation angle (unpennated), a fiber
//! damping (none), MuJoCo's `lmin` (FL support from 0, as MyoSuite uses)
//! and `tausmooth` (MuJoCo's hard switch). OpenSim defaults are those of
//! OpenSim 4.x's `constructProperties` (Muscle, Thelen2003Muscle,
//! DeGrooteFregly2016Muscle); MuJoCo's are its muscle defaults
//! (`xml_native_reader.cc`).

use hillbatch::{mjcf, osim};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Case {
    Negative,
    Zero,
    NaN,
    Missing,
}

/// What a case must give.
#[derive(Clone, Copy, Debug)]
enum Want {
    /// An error at import naming line, muscle and property.
    Error,
    /// Imported with this value (zero is a valid value here).
    Value(f64),
    /// Imported with the default, named with the property in the notes.
    Default(f64),
    /// Imported, but running needs MuJoCo's compiled model (named in the error).
    Needs,
}

const THELEN: &[(&str, &str)] = &[
    ("max_isometric_force", "1000"),
    ("optimal_fiber_length", "0.1"),
    ("tendon_slack_length", "0.2"),
    ("pennation_angle_at_optimal", "0.1"),
    ("max_contraction_velocity", "10"),
    ("activation_time_constant", "0.01"),
    ("deactivation_time_constant", "0.04"),
    ("FmaxTendonStrain", "0.033"),
    ("FmaxMuscleStrain", "0.6"),
    ("KshapeActive", "0.5"),
    ("KshapePassive", "4"),
    ("Af", "0.3"),
    ("Flen", "1.8"),
    ("minimum_activation", "0.01"),
    ("fv_linear_extrap_threshold", "0.95"),
];

const DEGROOTE: &[(&str, &str)] = &[
    ("max_isometric_force", "1000"),
    ("optimal_fiber_length", "0.1"),
    ("tendon_slack_length", "0.2"),
    ("pennation_angle_at_optimal", "0.1"),
    ("max_contraction_velocity", "10"),
    ("activation_time_constant", "0.015"),
    ("deactivation_time_constant", "0.06"),
    ("tendon_strain_at_one_norm_force", "0.049"),
    ("passive_fiber_strain_at_one_norm_force", "0.6"),
    ("active_force_width_scale", "1"),
    ("fiber_damping", "0.01"),
    ("activation_dynamics_smoothing", "0.1"),
];

fn osim_doc(class: &str, props: &[(&str, &str)], prop: &str, case: Case) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"bad\">\n\
         <ForceSet name=\"forceset\">\n<objects>\n",
    );
    s.push_str(&format!("<{class} name=\"m1\">\n"));
    for (p, v) in props {
        let v = if *p == prop {
            match case {
                Case::Negative => "-0.5",
                Case::Zero => "0",
                Case::NaN => "NaN",
                Case::Missing => continue,
            }
        } else {
            v
        };
        s.push_str(&format!("  <{p}>{v}</{p}>\n"));
    }
    s.push_str(&format!(
        "</{class}>\n</objects>\n</ForceSet>\n</Model>\n</OpenSimDocument>\n"
    ));
    s
}

/// 1-based line of the first line of `text` containing `pat`.
fn line_of(text: &str, pat: &str) -> usize {
    text.lines()
        .position(|l| l.contains(pat))
        .expect("pattern in the input")
        + 1
}

fn osim_case(class: &str, prop: &str, param: &str, case: Case, want: Want) {
    let props = if class == "Thelen2003Muscle" {
        THELEN
    } else {
        DEGROOTE
    };
    let xml = osim_doc(class, props, prop, case);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.osim");
    std::fs::write(&file, &xml).unwrap();
    let r = osim::import_osim(&file);
    match want {
        Want::Error => {
            let e = match r {
                Ok(_) => panic!("{class} {prop} {case:?}: imported, expected an error"),
                Err(e) => e.to_string(),
            };
            let line = line_of(&xml, &format!("<{prop}>"));
            for part in [
                "bad.osim".to_string(),
                format!("line {line}"),
                "muscle `m1`".into(),
                format!("<{prop}>"),
            ] {
                assert!(
                    e.contains(&part),
                    "{class} {prop} {case:?}: `{part}` not in: {e}"
                );
            }
        }
        Want::Value(v) => {
            let imp = r.unwrap();
            assert_eq!(imp.muscles[0].param(param), Some(v), "{prop}");
        }
        Want::Default(d) => {
            let imp = r.unwrap();
            let m = &imp.muscles[0];
            assert_eq!(m.param(param), Some(d), "{prop}");
            let note = format!("{prop} = {d}");
            assert!(
                m.notes.iter().any(|n| n.contains(&note)),
                "import notes lack `{note}`: {:?}",
                m.notes
            );
            // at run: the spec's notes name file, line, muscle and the default
            let spec = dir.path().join("s.toml");
            std::fs::write(
                &spec,
                "[osim]\nfile = \"bad.osim\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
                 [protocol.excitation]\nkind = \"constant\"\nvalue = 0.1\n",
            )
            .unwrap();
            let s = hillbatch::spec::from_file(&spec).unwrap();
            let line = line_of(&xml, "name=\"m1\"");
            assert!(
                s.notes.iter().any(|n| n.contains("bad.osim")
                    && n.contains(&format!("line {line}"))
                    && n.contains("muscle `m1`")
                    && n.contains(&note)),
                "run notes lack file, line {line}, muscle and `{note}`: {:?}",
                s.notes
            );
        }
        Want::Needs => unreachable!(),
    }
}

const MUSCLE_ATTRS: &[(&str, &str)] = &[
    ("force", "300"),
    ("lengthrange", "0.2 0.3"),
    ("range", "0.75 1.05"),
    ("lmin", "0.5"),
    ("lmax", "1.6"),
    ("vmax", "1.5"),
    ("fpmax", "1.3"),
    ("fvmax", "1.2"),
    ("timeconst", "0.01 0.04"),
    ("tausmooth", "0.1"),
];

fn mjcf_doc(prop: &str, case: Case) -> String {
    let mut s = String::from(
        "<mujoco model=\"bad\">\n  <actuator>\n    <muscle name=\"m1\" tendon=\"t\"\n",
    );
    for (p, v) in MUSCLE_ATTRS {
        let v = if *p == prop {
            let two = v.contains(' ');
            match (case, two) {
                (Case::Negative, false) => "-0.5".to_string(),
                (Case::Negative, true) => format!("-0.5 {}", v.split(' ').nth(1).unwrap()),
                (Case::Zero, false) => "0".into(),
                (Case::Zero, true) => "0 0".into(),
                (Case::NaN, false) => "nan".into(),
                (Case::NaN, true) => format!("nan {}", v.split(' ').nth(1).unwrap()),
                (Case::Missing, _) => continue,
            }
        } else {
            v.to_string()
        };
        s.push_str(&format!("      {p}=\"{v}\"\n"));
    }
    s.push_str("    />\n  </actuator>\n</mujoco>\n");
    s
}

fn mjcf_case(prop: &str, param: &str, case: Case, want: Want) {
    let xml = mjcf_doc(prop, case);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.xml");
    std::fs::write(&file, &xml).unwrap();
    let r = mjcf::import_mjcf(&file, None);
    let line = line_of(&xml, "<muscle");
    let check = |e: &str, what: &str| {
        for part in [
            "bad.xml".to_string(),
            format!("line {line}"),
            "`m1`".into(),
            what.to_string(),
        ] {
            assert!(e.contains(&part), "{prop} {case:?}: `{part}` not in: {e}");
        }
    };
    match want {
        Want::Error => {
            let e = match r {
                Ok(_) => panic!("{prop} {case:?}: imported, expected an error"),
                Err(e) => e.to_string(),
            };
            check(&e, &format!("property `{prop}"));
        }
        Want::Value(v) => {
            assert_eq!(r.unwrap().muscles[0].param(param), Some(v), "{prop}");
        }
        Want::Default(d) => {
            let imp = r.unwrap();
            let m = &imp.muscles[0];
            assert_eq!(m.param(param), Some(d), "{prop}");
            assert!(
                m.notes
                    .iter()
                    .any(|n| n.contains(prop) && n.contains("MuJoCo defaults")),
                "{:?}",
                m.notes
            );
            let spec = dir.path().join("s.toml");
            std::fs::write(
                &spec,
                "[mjcf]\nfile = \"bad.xml\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
                 [protocol.excitation]\nkind = \"constant\"\nvalue = 0.1\n",
            )
            .unwrap();
            let s = hillbatch::spec::from_file(&spec).unwrap();
            assert!(
                s.notes.iter().any(|n| n.contains("bad.xml")
                    && n.contains(&format!("line {line}"))
                    && n.contains("muscle `m1`")
                    && n.contains(prop)),
                "run notes: {:?}",
                s.notes
            );
        }
        Want::Needs => {
            let imp = r.unwrap();
            assert!(!imp.muscles[0].needs.is_empty());
            let e = imp.population(None).unwrap_err().to_string();
            check(&e, prop);
            assert!(e.contains("compiled"), "{e}");
        }
    }
}

macro_rules! corpus {
    ($f:ident: $($name:ident => ($($arg:expr),*);)*) => {
        $( #[test] fn $name() { $f($($arg),*) } )*
    };
}

use Case::*;
use Want::*;

fn thelen(prop: &str, param: &str, case: Case, want: Want) {
    osim_case("Thelen2003Muscle", prop, param, case, want)
}
fn degroote(prop: &str, param: &str, case: Case, want: Want) {
    osim_case("DeGrooteFregly2016Muscle", prop, param, case, want)
}

corpus! { thelen:
    osim_thelen_f_max_negative => ("max_isometric_force", "F_max", Negative, Error);
    osim_thelen_f_max_zero => ("max_isometric_force", "F_max", Zero, Error);
    osim_thelen_f_max_nan => ("max_isometric_force", "F_max", NaN, Error);
    osim_thelen_f_max_missing => ("max_isometric_force", "F_max", Missing, Default(1000.0));
    osim_thelen_l_opt_negative => ("optimal_fiber_length", "l_opt", Negative, Error);
    osim_thelen_l_opt_zero => ("optimal_fiber_length", "l_opt", Zero, Error);
    osim_thelen_l_opt_nan => ("optimal_fiber_length", "l_opt", NaN, Error);
    osim_thelen_l_opt_missing => ("optimal_fiber_length", "l_opt", Missing, Default(0.1));
    osim_thelen_l_slack_negative => ("tendon_slack_length", "l_slack", Negative, Error);
    osim_thelen_l_slack_zero => ("tendon_slack_length", "l_slack", Zero, Error);
    osim_thelen_l_slack_nan => ("tendon_slack_length", "l_slack", NaN, Error);
    osim_thelen_l_slack_missing => ("tendon_slack_length", "l_slack", Missing, Default(0.2));
    osim_thelen_alpha_negative => ("pennation_angle_at_optimal", "alpha_opt", Negative, Error);
    osim_thelen_alpha_zero => ("pennation_angle_at_optimal", "alpha_opt", Zero, Value(0.0));
    osim_thelen_alpha_nan => ("pennation_angle_at_optimal", "alpha_opt", NaN, Error);
    osim_thelen_alpha_missing => ("pennation_angle_at_optimal", "alpha_opt", Missing, Default(0.0));
    osim_thelen_v_max_negative => ("max_contraction_velocity", "v_max", Negative, Error);
    osim_thelen_v_max_zero => ("max_contraction_velocity", "v_max", Zero, Error);
    osim_thelen_v_max_nan => ("max_contraction_velocity", "v_max", NaN, Error);
    osim_thelen_v_max_missing => ("max_contraction_velocity", "v_max", Missing, Default(10.0));
    osim_thelen_tau_act_negative => ("activation_time_constant", "tau_act", Negative, Error);
    osim_thelen_tau_act_zero => ("activation_time_constant", "tau_act", Zero, Error);
    osim_thelen_tau_act_nan => ("activation_time_constant", "tau_act", NaN, Error);
    osim_thelen_tau_act_missing => ("activation_time_constant", "tau_act", Missing, Default(0.015));
    osim_thelen_tau_deact_negative => ("deactivation_time_constant", "tau_deact", Negative, Error);
    osim_thelen_tau_deact_zero => ("deactivation_time_constant", "tau_deact", Zero, Error);
    osim_thelen_tau_deact_nan => ("deactivation_time_constant", "tau_deact", NaN, Error);
    osim_thelen_tau_deact_missing => ("deactivation_time_constant", "tau_deact", Missing, Default(0.05));
    osim_thelen_e0_t_negative => ("FmaxTendonStrain", "e0_T", Negative, Error);
    osim_thelen_e0_t_zero => ("FmaxTendonStrain", "e0_T", Zero, Error);
    osim_thelen_e0_t_nan => ("FmaxTendonStrain", "e0_T", NaN, Error);
    osim_thelen_e0_t_missing => ("FmaxTendonStrain", "e0_T", Missing, Default(0.04));
    osim_thelen_e0_m_negative => ("FmaxMuscleStrain", "e0_M", Negative, Error);
    osim_thelen_e0_m_zero => ("FmaxMuscleStrain", "e0_M", Zero, Error);
    osim_thelen_e0_m_nan => ("FmaxMuscleStrain", "e0_M", NaN, Error);
    osim_thelen_e0_m_missing => ("FmaxMuscleStrain", "e0_M", Missing, Default(0.6));
    osim_thelen_k_active_negative => ("KshapeActive", "k_active", Negative, Error);
    osim_thelen_k_active_zero => ("KshapeActive", "k_active", Zero, Error);
    osim_thelen_k_active_nan => ("KshapeActive", "k_active", NaN, Error);
    osim_thelen_k_active_missing => ("KshapeActive", "k_active", Missing, Default(0.45));
    osim_thelen_k_passive_negative => ("KshapePassive", "k_passive", Negative, Error);
    osim_thelen_k_passive_zero => ("KshapePassive", "k_passive", Zero, Error);
    osim_thelen_k_passive_nan => ("KshapePassive", "k_passive", NaN, Error);
    osim_thelen_k_passive_missing => ("KshapePassive", "k_passive", Missing, Default(5.0));
    osim_thelen_af_negative => ("Af", "A_f", Negative, Error);
    osim_thelen_af_zero => ("Af", "A_f", Zero, Error);
    osim_thelen_af_nan => ("Af", "A_f", NaN, Error);
    osim_thelen_af_missing => ("Af", "A_f", Missing, Default(0.25));
    osim_thelen_flen_negative => ("Flen", "F_len", Negative, Error);
    osim_thelen_flen_zero => ("Flen", "F_len", Zero, Error);
    osim_thelen_flen_nan => ("Flen", "F_len", NaN, Error);
    osim_thelen_flen_missing => ("Flen", "F_len", Missing, Default(1.4));
    osim_thelen_a_min_negative => ("minimum_activation", "a_min", Negative, Error);
    osim_thelen_a_min_zero => ("minimum_activation", "a_min", Zero, Error);
    osim_thelen_a_min_nan => ("minimum_activation", "a_min", NaN, Error);
    osim_thelen_a_min_missing => ("minimum_activation", "a_min", Missing, Default(0.01));
    osim_thelen_fv_linear_negative => ("fv_linear_extrap_threshold", "fv_linear", Negative, Error);
    osim_thelen_fv_linear_zero => ("fv_linear_extrap_threshold", "fv_linear", Zero, Error);
    osim_thelen_fv_linear_nan => ("fv_linear_extrap_threshold", "fv_linear", NaN, Error);
    osim_thelen_fv_linear_missing => ("fv_linear_extrap_threshold", "fv_linear", Missing, Default(0.95));
}

corpus! { degroote:
    osim_degroote_f_max_negative => ("max_isometric_force", "F_max", Negative, Error);
    osim_degroote_f_max_zero => ("max_isometric_force", "F_max", Zero, Error);
    osim_degroote_f_max_nan => ("max_isometric_force", "F_max", NaN, Error);
    osim_degroote_f_max_missing => ("max_isometric_force", "F_max", Missing, Default(1000.0));
    osim_degroote_l_opt_negative => ("optimal_fiber_length", "l_opt", Negative, Error);
    osim_degroote_l_opt_zero => ("optimal_fiber_length", "l_opt", Zero, Error);
    osim_degroote_l_opt_nan => ("optimal_fiber_length", "l_opt", NaN, Error);
    osim_degroote_l_opt_missing => ("optimal_fiber_length", "l_opt", Missing, Default(0.1));
    osim_degroote_l_slack_negative => ("tendon_slack_length", "l_slack", Negative, Error);
    osim_degroote_l_slack_zero => ("tendon_slack_length", "l_slack", Zero, Error);
    osim_degroote_l_slack_nan => ("tendon_slack_length", "l_slack", NaN, Error);
    osim_degroote_l_slack_missing => ("tendon_slack_length", "l_slack", Missing, Default(0.2));
    osim_degroote_alpha_negative => ("pennation_angle_at_optimal", "alpha_opt", Negative, Error);
    osim_degroote_alpha_zero => ("pennation_angle_at_optimal", "alpha_opt", Zero, Value(0.0));
    osim_degroote_alpha_nan => ("pennation_angle_at_optimal", "alpha_opt", NaN, Error);
    osim_degroote_alpha_missing => ("pennation_angle_at_optimal", "alpha_opt", Missing, Default(0.0));
    osim_degroote_v_max_negative => ("max_contraction_velocity", "v_max", Negative, Error);
    osim_degroote_v_max_zero => ("max_contraction_velocity", "v_max", Zero, Error);
    osim_degroote_v_max_nan => ("max_contraction_velocity", "v_max", NaN, Error);
    osim_degroote_v_max_missing => ("max_contraction_velocity", "v_max", Missing, Default(10.0));
    osim_degroote_tau_act_negative => ("activation_time_constant", "tau_act", Negative, Error);
    osim_degroote_tau_act_zero => ("activation_time_constant", "tau_act", Zero, Error);
    osim_degroote_tau_act_nan => ("activation_time_constant", "tau_act", NaN, Error);
    osim_degroote_tau_act_missing => ("activation_time_constant", "tau_act", Missing, Default(0.015));
    osim_degroote_tau_deact_negative => ("deactivation_time_constant", "tau_deact", Negative, Error);
    osim_degroote_tau_deact_zero => ("deactivation_time_constant", "tau_deact", Zero, Error);
    osim_degroote_tau_deact_nan => ("deactivation_time_constant", "tau_deact", NaN, Error);
    osim_degroote_tau_deact_missing => ("deactivation_time_constant", "tau_deact", Missing, Default(0.06));
    osim_degroote_e0_t_negative => ("tendon_strain_at_one_norm_force", "e0_T", Negative, Error);
    osim_degroote_e0_t_zero => ("tendon_strain_at_one_norm_force", "e0_T", Zero, Error);
    osim_degroote_e0_t_nan => ("tendon_strain_at_one_norm_force", "e0_T", NaN, Error);
    osim_degroote_e0_t_missing => ("tendon_strain_at_one_norm_force", "e0_T", Missing, Default(0.049));
    osim_degroote_e0_m_negative => ("passive_fiber_strain_at_one_norm_force", "e0_M", Negative, Error);
    osim_degroote_e0_m_zero => ("passive_fiber_strain_at_one_norm_force", "e0_M", Zero, Error);
    osim_degroote_e0_m_nan => ("passive_fiber_strain_at_one_norm_force", "e0_M", NaN, Error);
    osim_degroote_e0_m_missing => ("passive_fiber_strain_at_one_norm_force", "e0_M", Missing, Default(0.6));
    osim_degroote_fl_width_negative => ("active_force_width_scale", "fl_width", Negative, Error);
    osim_degroote_fl_width_zero => ("active_force_width_scale", "fl_width", Zero, Error);
    osim_degroote_fl_width_nan => ("active_force_width_scale", "fl_width", NaN, Error);
    osim_degroote_fl_width_missing => ("active_force_width_scale", "fl_width", Missing, Default(1.0));
    osim_degroote_damping_negative => ("fiber_damping", "fiber_damping", Negative, Error);
    osim_degroote_damping_zero => ("fiber_damping", "fiber_damping", Zero, Value(0.0));
    osim_degroote_damping_nan => ("fiber_damping", "fiber_damping", NaN, Error);
    osim_degroote_damping_missing => ("fiber_damping", "fiber_damping", Missing, Default(0.0));
    osim_degroote_b_act_negative => ("activation_dynamics_smoothing", "b_act", Negative, Error);
    osim_degroote_b_act_zero => ("activation_dynamics_smoothing", "b_act", Zero, Error);
    osim_degroote_b_act_nan => ("activation_dynamics_smoothing", "b_act", NaN, Error);
    osim_degroote_b_act_missing => ("activation_dynamics_smoothing", "b_act", Missing, Default(0.1));
}

corpus! { mjcf_case:
    mjcf_force_negative => ("force", "F0", Negative, Needs);
    mjcf_force_zero => ("force", "F0", Zero, Error);
    mjcf_force_nan => ("force", "F0", NaN, Error);
    mjcf_force_missing => ("force", "F0", Missing, Needs);
    mjcf_lengthrange_negative => ("lengthrange", "lengthrange_lo", Negative, Error);
    mjcf_lengthrange_zero => ("lengthrange", "lengthrange_lo", Zero, Error);
    mjcf_lengthrange_nan => ("lengthrange", "lengthrange_lo", NaN, Error);
    mjcf_lengthrange_missing => ("lengthrange", "lengthrange_lo", Missing, Needs);
    mjcf_range_negative => ("range", "range_lo", Negative, Error);
    mjcf_range_zero => ("range", "range_lo", Zero, Error);
    mjcf_range_nan => ("range", "range_lo", NaN, Error);
    mjcf_range_missing => ("range", "range_lo", Missing, Default(0.75));
    mjcf_lmin_negative => ("lmin", "lmin", Negative, Error);
    mjcf_lmin_zero => ("lmin", "lmin", Zero, Value(0.0));
    mjcf_lmin_nan => ("lmin", "lmin", NaN, Error);
    mjcf_lmin_missing => ("lmin", "lmin", Missing, Default(0.5));
    mjcf_lmax_negative => ("lmax", "lmax", Negative, Error);
    mjcf_lmax_zero => ("lmax", "lmax", Zero, Error);
    mjcf_lmax_nan => ("lmax", "lmax", NaN, Error);
    mjcf_lmax_missing => ("lmax", "lmax", Missing, Default(1.6));
    mjcf_vmax_negative => ("vmax", "vmax", Negative, Error);
    mjcf_vmax_zero => ("vmax", "vmax", Zero, Error);
    mjcf_vmax_nan => ("vmax", "vmax", NaN, Error);
    mjcf_vmax_missing => ("vmax", "vmax", Missing, Default(1.5));
    mjcf_fpmax_negative => ("fpmax", "fpmax", Negative, Error);
    mjcf_fpmax_zero => ("fpmax", "fpmax", Zero, Error);
    mjcf_fpmax_nan => ("fpmax", "fpmax", NaN, Error);
    mjcf_fpmax_missing => ("fpmax", "fpmax", Missing, Default(1.3));
    mjcf_fvmax_negative => ("fvmax", "fvmax", Negative, Error);
    mjcf_fvmax_zero => ("fvmax", "fvmax", Zero, Error);
    mjcf_fvmax_nan => ("fvmax", "fvmax", NaN, Error);
    mjcf_fvmax_missing => ("fvmax", "fvmax", Missing, Default(1.2));
    mjcf_timeconst_negative => ("timeconst", "tau_act", Negative, Error);
    mjcf_timeconst_zero => ("timeconst", "tau_act", Zero, Error);
    mjcf_timeconst_nan => ("timeconst", "tau_act", NaN, Error);
    mjcf_timeconst_missing => ("timeconst", "tau_act", Missing, Default(0.01));
    mjcf_tausmooth_negative => ("tausmooth", "tausmooth", Negative, Error);
    mjcf_tausmooth_zero => ("tausmooth", "tausmooth", Zero, Value(0.0));
    mjcf_tausmooth_nan => ("tausmooth", "tausmooth", NaN, Error);
    mjcf_tausmooth_missing => ("tausmooth", "tausmooth", Missing, Default(0.0));
}

/// Valid XML that is neither an OpenSim model nor MJCF is an error naming
/// the file and its root element, for both importers and `hillbatch import`.
#[test]
fn xml_of_another_kind_is_an_error() {
    let e = osim::from_str("<robot name=\"r\"><link/></robot>", "r.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("r.urdf") && e.contains("<robot>") && e.contains("not an OpenSim model"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("r.xml");
    std::fs::write(&f, "<robot name=\"r\"><link/></robot>").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(["import", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("<robot>") && err.contains("r.xml"), "{err}");
    let _ = Path::new(".");
}
