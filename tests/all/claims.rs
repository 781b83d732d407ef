//! The accuracy figures that README.md and docs/ quote, and the tests that
//! hold them (docs/accuracy.md). The table there is generated from this module's
//! registries and the measured tables of the tests themselves
//! (`opensim_reference::OPENSIM_MEASURED`, `millard2012::MILLARD_MEASURED`,
//! ...): `accuracy_table_in_docs_is_current` fails when docs/accuracy.md
//! differs from what the code would write (`HILLBATCH_BLESS=1` rewrites it),
//! and `opensim_table_matches_the_measured_figures` fails when a figure of
//! the OpenSim table (docs/validation.md, "Against OpenSim 4.6") or a
//! Millard figure (docs/import.md) is not the measured one (to its two
//! digits) or its test's tolerance is more than 3x the figure.

use crate::millard2012::MILLARD_MEASURED;
use crate::opensim_reference::{Measured, FACTOR, OPENSIM_MEASURED};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{ROOT}/{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// One documented figure that is held by a test whose tolerance comes from
/// elsewhere than the measured tables (a row of the docs table as is): the
/// document that states it, its words there (found verbatim in that file;
/// the field keeps its old name), the test (`file::fn`, the fn found in that
/// file), and how the test holds it.
struct Other {
    doc: &'static str,
    readme: &'static str,
    test: &'static str,
    held: &'static str,
}

/// Documented figures held by tests that keep their own tolerances (their
/// comments give the measured figures), or not by a test at all (said so).
const OTHERS: &[Other] = &[
    Other {
        doc: "docs/import.md",
        readme: "to 1e-9 relative on cpu-f64",
        test: "tests/all/mjcf.rs::myoarm_forces_match_mujoco",
        held: "MyoSuite myoarm forces against MuJoCo's at 1512 states; tolerance in the test",
    },
    Other {
        doc: "docs/import.md",
        readme: "millisecond: within 1.46e-4 F_max at the defaults (asserted 2e-4)",
        test: "tests/all/osim_trial.rs::arm26_trial_forces_match_opensim",
        held: "TOL_F64 / TOL_F32 there: 2e-4 F_max over 1.46e-4 measured (1.4x), activation 3e-5 over 1.23e-5 (2.4x)",
    },
    Other {
        doc: "docs/import.md",
        readme: "table drives keep the integrator's order",
        test: "tests/all/table_drive.rs::table_drives_converge_like_the_analytic_path",
        held: "the error vs 512 substeps falls 2 -> 8 substeps by at least half the analytic path's factor, and is <= 1e-6 F_max at the default substeps (measured <= 5.0e-8; BENCHMARKS.md, Table drives); a cubic table of a sine within 1e-6 F_max of the sine (measured 3.8e-10): cubic_table_of_a_sine_replays_the_sine",
    },
    Other {
        doc: "docs/import.md",
        readme: "and within 1.0e-5\nF_max away from it (asserted 3e-5",
        test: "tests/all/osim_trial.rs::arm26_trial_forces_match_opensim",
        held: "TOL_QUIET there: 3e-5 F_max over 1.0e-5 measured on cpu-f64 and 1.47e-5 on cpu-f32/gpu (BRA on [0.130, 0.160] s left out)",
    },
    Other {
        doc: "docs/models.md",
        readme: "it follows MuJoCo 4.0.1's own trajectory to round-off",
        test: "tests/all/w_mujoco.rs::w_mujoco_matches_mujoco_itself",
        held: "3x the measured per backend and quantity (MEASURED there); length, velocity, force over t <= 0.15 s and t >= 0.75 s, activation over the whole run (docs/models.md states the window)",
    },
    Other {
        doc: "docs/sessions.md",
        readme: "cpu-f64 every model, within 3× the figure measured",
        test: "tests/all/session.rs::cpu_f64_gradients_match_central_differences_every_model",
        held: "3x the measured per model and objective (CPU_GRAD_MEASURED there)",
    },
    Other {
        doc: "docs/sessions.md",
        readme: "GPU within 3× the figure\nmeasured per objective",
        test: "tests/all/session.rs::gpu_gradients_match_central_differences_martins1998",
        held: "3x the measured per objective (GPU_GRAD_MEASURED there); Python: python/tests/test_session.py::test_gradient_matches_central_differences",
    },
    Other {
        doc: "docs/validation.md",
        readme: "worst error 2.7e-11 of v_end over 20 τ (tolerance 1e-6)",
        test: "tests/all/chain.rs::closed_form_linearised_one_ce",
        held: "tolerance 1e-6 (a closed form; not 3x: docs/validation.md states the tolerance)",
    },
    Other {
        doc: "docs/validation.md",
        readme: "| gpu vs cpu-f32 (llvmpipe) | 4.0e-7 | 1.3e-7 | 2.0e-7 | 2e-6 |",
        test: "tests/all/chain.rs::parity_cpu_f64_f32_gpu",
        held: "the table's last column is the tolerance: 5x the measured 4.0e-7 (f32 functions differ between devices)",
    },
    Other {
        doc: "docs/validation.md",
        readme: "PID's tolerances on cpu-f32 and the GPU: rtol 4.2e-5 +",
        test: "tests/all/lifemod.rs::parity_lifemod_pid",
        held: "PID parity: lifemod.rs pid_tol, 5x the measured on the f32 paths, cpu-f64 (lanes vs scalar) floor 1e-13; simple and Hill run parity_body: 3x the measured (parity.rs PARITY_MEASURED)",
    },
    Other {
        doc: "docs/validation.md",
        readme: "(to 1e-14, slopes to 1e-5)",
        test: "tests/all/lifemod.rs::force_length_breakpoints",
        held: "values worked out from the equations; tolerances in the test (also force_velocity_breakpoints_figure_5, passive_law_breakpoints)",
    },
    Other {
        doc: "docs/validation.md",
        readme: "the seed's equations (1e-12 relative on f64, 2e-5 on f32)",
        test: "tests/all/lifemod.rs::hill_force_matches_the_equations_on_every_backend",
        held: "a hand-written copy of the equations; tolerances in the test",
    },
    Other {
        doc: "docs/validation.md",
        readme: "muscle matches `A F_max tone + preload` on a table activation (1e-5)",
        test: "tests/all/lifemod.rs::simple_force_matches_the_equation_on_every_backend",
        held: "the closed form; tolerance in the test",
    },
    Other {
        doc: "docs/validation.md",
        readme: "and the final force is m·g to 1e-3",
        test: "tests/all/lifemod.rs::pid_tracks_a_step_in_target_length",
        held: "the static balance; tolerance in the test",
    },
    Other {
        doc: "docs/validation.md",
        readme: "agree between gpu and cpu-f64 to 4.9e-6 relative",
        test: "tests/all/lifemod.rs::examples_final_forces_agree_between_gpu_and_cpu_f64",
        held: "both examples on cpu-f64 and gpu, every muscle's final force relative to cpu-f64's: EXAMPLES_GPU_TOL 1.5e-5, 3x the measured 4.9e-6",
    },
    Other {
        doc: "docs/validation.md",
        readme: "| `appendix_a_time_constants` | τ(v=0) = 3.0e-6 s, τ(−v_max) = 3.6e-4 s |",
        test: "tests/all/chain.rs::appendix_a_time_constants",
        held: "the seed's eqs. A.11, A.12; tolerance in the test",
    },
    Other {
        doc: "docs/validation.md",
        readme: "| μ_eff for I_M = 1 | exactly M/2 | M/2 to 1e-9 |",
        test: "tests/all/chain.rs::small_muscle_figure_2",
        held: "tolerance in the test; the chain table's other rows state their tolerances (small_muscle_figure_2, big_muscle_figure_3)",
    },
    Other {
        doc: "docs/validation.md",
        readme: "| fixed-step ROS2 f64 vs adaptive reference (discretisation) | 2.5e-3 | 4.6e-3 | 5.3e-7 | 5e-3 |",
        test: "tests/all/chain.rs::fixed_step_error_vs_reference",
        held: "the table's last column is the tolerance (5e-3: within 2x of the measured 4.6e-3 / 2.5e-3; round-off 8e-5, 5x the measured 1.6e-5; gpu vs cpu-f64's l_m 7.5e-5, 5x the measured 1.5e-5)",
    },
    Other {
        doc: "docs/architecture.md",
        readme: "| martins1998 | 2.62e6 | 2.88e6 | 1.16e7 | 1.7e-5 |",
        test: "(none: a benchmark figure)",
        held: "`hillbatch bench` output, BENCHMARKS.md; the parity tests hold GPU vs cpu-f64 (parity.rs)",
    },
];

fn fig(v: f64) -> String {
    format!("{v:.2e}")
}

/// The docs table, as the code has it.
fn table() -> String {
    let mut t = String::new();
    t.push_str("| claim (where it is stated) | measured (cpu-f64 / cpu-f32 / gpu) | tolerance | test |\n|---|---|---|---|\n");
    let mut case_rows = |m: &Measured, test: &str| {
        for (q, v) in [("force / F_max", m.force), ("activation", m.activation)] {
            t.push_str(&format!(
                "| {} vs OpenSim 4.6, {q} | {} / {} / {} | {FACTOR} x measured | {test} |\n",
                m.case,
                fig(v[0]),
                fig(v[1]),
                fig(v[2])
            ));
        }
    };
    for m in OPENSIM_MEASURED {
        case_rows(m, "tests/all/opensim_reference.rs::assert_case");
    }
    for m in MILLARD_MEASURED {
        case_rows(m, "tests/all/millard2012.rs::trajectories_match_opensim");
    }
    for o in OTHERS {
        t.push_str(&format!(
            "| \"{}\" ({}) | (in the test) | {} | {} |\n",
            o.readme.replace('|', "\\|").replace('\n', " "),
            o.doc,
            o.held,
            o.test
        ));
    }
    t
}

const BEGIN: &str = "<!-- claims table: generated by tests/all/claims.rs -->\n";
const END: &str = "<!-- end of claims table -->";

#[test]
fn accuracy_table_in_docs_is_current() {
    let path = format!("{ROOT}/docs/accuracy.md");
    let doc = std::fs::read_to_string(&path).expect("docs/accuracy.md");
    let (a, b) = (
        doc.find(BEGIN)
            .expect("docs/accuracy.md: table start marker")
            + BEGIN.len(),
        doc.find(END).expect("docs/accuracy.md: table end marker"),
    );
    let want = table();
    if &doc[a..b] != want {
        if std::env::var("HILLBATCH_BLESS").as_deref() == Ok("1") {
            std::fs::write(&path, format!("{}{want}{}", &doc[..a], &doc[b..])).unwrap();
            return;
        }
        panic!(
            "docs/accuracy.md is not the table the tests hold (HILLBATCH_BLESS=1 cargo test --test all claims:: rewrites it); it should be:\n{want}"
        );
    }
}

/// Every documented figure of the docs table is in the file it names, and
/// every test it names exists.
#[test]
fn every_listed_claim_is_in_its_document_and_its_test_exists() {
    for o in OTHERS {
        assert!(
            read(o.doc).contains(o.readme),
            "{} no longer says \"{}\" (docs/accuracy.md, tests/all/claims.rs OTHERS)",
            o.doc,
            o.readme
        );
        if let Some((file, f)) = o.test.split_once("::") {
            let src = read(file);
            assert!(
                src.contains(&format!("fn {f}(")),
                "{file} has no fn {f} (claims.rs OTHERS)"
            );
        }
    }
    // the Python gradient test's tolerance is the one docs/accuracy.md gives
    let py = read("python/tests/test_session.py");
    assert!(
        py.contains(PY_GPU_GRAD_TOL),
        "python/tests/test_session.py: GPU gradient tolerance is not `{PY_GPU_GRAD_TOL}`"
    );
}

/// The Python GPU gradient test's tolerance line (see its comment for the
/// measured figure).
const PY_GPU_GRAD_TOL: &str = "rtol = 1e-8 if backend == \"cpu-f64\" else 4e-6";

/// The OpenSim table of docs/validation.md ("Against OpenSim 4.6"): each
/// row's cases, in the table's order.
/// Where the OpenSim table is (`OPENSIM_ROWS`).
const OPENSIM_TABLE_DOC: &str = "docs/validation.md";
/// Where the Millard figures are stated in full.
const MILLARD_DOC: &str = "docs/import.md";

const OPENSIM_ROWS: &[(&str, &[&str])] = &[
    ("`Thelen2003Muscle` iso |", &["thelen2003_iso"]),
    ("`Thelen2003Muscle` sine¹ |", &["thelen2003_sine"]),
    (
        "`Thelen2003Muscle` α_opt = 0.2, iso / sine¹ |",
        &["thelen2003_pennated_iso", "thelen2003_pennated_sine"],
    ),
    (
        "`DeGrooteFregly2016Muscle` compliant² iso / sine |",
        &["degroote2016_iso", "degroote2016_sine"],
    ),
    (
        "`DeGrooteFregly2016Muscle` α_opt = 0.2² iso / sine |",
        &["degroote2016_pennated_iso", "degroote2016_pennated_sine"],
    ),
    (
        "`DeGrooteFregly2016Muscle` rigid² iso / sine |",
        &["degroote2016_rigid_iso", "degroote2016_rigid_sine"],
    ),
    (
        "`DeGrooteFregly2016Muscle` compliant, rest excitation 0, `a_min = 0` |",
        &["degroote2016_zero_rest_iso"],
    ),
];

/// A documented figure is the measured one to its two digits (within 10 %, so
/// that the test's tolerance, FACTOR = 2.5 x measured, is at most 3x the
/// documented figure), and it is not more than 10 % below.
fn assert_figure(what: &str, readme: f64, measured: f64) {
    let r = readme / measured;
    assert!(
        (0.9..=1.1).contains(&r),
        "{what}: documented {readme:e}, measured {measured:e} (ratio {r:.3}): update the document or the measured table"
    );
    assert!(
        FACTOR * measured <= 3.0 * readme,
        "{what}: tolerance above 3x the documented figure"
    );
}

fn figures(cell: &str) -> Vec<f64> {
    cell.split('/')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .unwrap_or_else(|_| panic!("{OPENSIM_TABLE_DOC} OpenSim table: not a figure: {x}"))
        })
        .collect()
}

#[test]
fn opensim_table_matches_the_measured_figures() {
    let doc = read(OPENSIM_TABLE_DOC);
    let m = |c: &str| crate::opensim_reference::measured(OPENSIM_MEASURED, c);
    for (label, cases) in OPENSIM_ROWS {
        let line = doc
            .lines()
            .find(|l| l.starts_with(&format!("| {label}")))
            .unwrap_or_else(|| panic!("{OPENSIM_TABLE_DOC} OpenSim table: no row {label}"));
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells.len(), 4, "{OPENSIM_TABLE_DOC} row {label}: {line}");
        let (f64s, f32s, acts) = (figures(cells[1]), figures(cells[2]), figures(cells[3]));
        assert_eq!(f64s.len(), cases.len(), "{line}");
        for (k, c) in cases.iter().enumerate() {
            assert_figure(&format!("{c} cpu-f64 force"), f64s[k], m(c).force[0]);
        }
        if cases.len() == 1 {
            // one case: "cpu-f32 / gpu"
            assert_eq!(f32s.len(), 2, "{line}");
            assert_figure(
                &format!("{} cpu-f32 force", cases[0]),
                f32s[0],
                m(cases[0]).force[1],
            );
            assert_figure(
                &format!("{} gpu force", cases[0]),
                f32s[1],
                m(cases[0]).force[2],
            );
        } else {
            // two cases: "iso / sine", each the larger of cpu-f32 and gpu
            assert_eq!(f32s.len(), cases.len(), "{line}");
            for (k, c) in cases.iter().enumerate() {
                let w = m(c).force[1].max(m(c).force[2]);
                assert_figure(&format!("{c} cpu-f32/gpu force"), f32s[k], w);
            }
        }
        let worst_a = cases
            .iter()
            .flat_map(|c| m(c).activation)
            .fold(0.0f64, f64::max);
        assert_eq!(acts.len(), 1, "{line}");
        assert_figure(&format!("{label} activation"), acts[0], worst_a);
    }
    // the Millard figures (docs/import.md's table of OpenSim classes; the
    // model tables of README.md and docs/models.md repeat them)
    let doc = read(MILLARD_DOC);
    let worst =
        |f: fn(&Measured) -> [f64; 3]| MILLARD_MEASURED.iter().flat_map(f).fold(0.0f64, f64::max);
    let (wf, wa) = (worst(|m| m.force), worst(|m| m.activation));
    for (text, value, measured) in [
        ("force within 5.8e-5 F_max", 5.8e-5, wf),
        ("activation within 4.3e-5", 4.3e-5, wa),
    ] {
        assert!(
            doc.contains(text),
            "{MILLARD_DOC} no longer says \"{text}\""
        );
        assert_figure(&format!("millard2012 {text}"), value, measured);
    }
}
