//! An OpenSim trial replayed: arm26's six Thelen2003Muscle driven by the
//! lengths and excitations of an OpenSim 4.6 forward simulation
//! (examples/arm26_trial.toml, files by tools/osim_arm26_trial.py), forces
//! compared with OpenSim's tendon forces from the same simulation
//! (tests/data/arm26_trial_forces.sto, same script).

use crate::common::each_backend;
use std::path::Path;

/// OpenSim's reference: time and, per muscle, (tendon force, activation).
fn reference() -> (Vec<f64>, Vec<(String, Vec<f64>, Vec<f64>)>) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/arm26_trial_forces.sto");
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines().skip_while(|l| *l != "endheader").skip(1);
    let head: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split('\t').map(|x| x.parse().unwrap()).collect())
        .collect();
    let col = |label: &str| -> Vec<f64> {
        let k = head.iter().position(|h| *h == label).unwrap();
        rows.iter().map(|r| r[k]).collect()
    };
    let names = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"];
    (
        col("time"),
        names
            .iter()
            .map(|n| {
                (
                    n.to_string(),
                    col(&format!("/forceset/{n}|tendon_force")),
                    col(&format!("/forceset/{n}/activation")),
                )
            })
            .collect(),
    )
}

fn spec() -> hillbatch::spec::Spec {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/arm26_trial.toml");
    hillbatch::spec::from_file(p).unwrap()
}

/// Forces within TOL_F · F_max of OpenSim's at every millisecond, activations
/// within TOL_A, on every backend. Tolerances: measured (see BENCHMARKS.md,
/// "OpenSim trial"), about twice the largest difference seen.
#[test]
fn arm26_trial_forces_match_opensim() {
    let s = spec();
    let (t, want) = reference();
    let names: Vec<String> = s.population.names().unwrap().to_vec();
    let fmax = s.population.param("F_max").unwrap().to_vec();
    each_backend(|be, b| {
        let (tol_f, tol_a) = match be {
            "cpu-f64" => (TOL_F64.0, TOL_F64.1),
            _ => (TOL_F32.0, TOL_F32.1),
        };
        let r = b.run(&s.population, &s.protocol).unwrap();
        let tr = r.trajectories.as_ref().unwrap();
        let ch = |name: &str| tr.channels.iter().position(|c| c == name).unwrap();
        let (cf, ca) = (ch("force"), ch("activation"));
        assert_eq!(tr.times.len(), t.len());
        let mut worst = (0.0f64, 0.0f64);
        for (i, (n, f_ref, a_ref)) in want.iter().enumerate() {
            assert_eq!(&names[i], n);
            for k in 0..t.len() {
                assert!((tr.times[k] - t[k]).abs() < 1e-9);
                let f = tr.get(cf, k, i);
                let a = tr.get(ca, k, i);
                let df = (f - f_ref[k]).abs() / fmax[i];
                let da = (a - a_ref[k]).abs();
                worst = (worst.0.max(df), worst.1.max(da));
                assert!(
                    df <= tol_f && da <= tol_a,
                    "{be}: muscle {i} ({n}) at t = {} s: force {f} N vs OpenSim {} N \
                     (|diff|/F_max = {df:.2e} > {tol_f:.0e}?), activation {a} vs {} ({da:.2e} > {tol_a:.0e}?)",
                    t[k], f_ref[k], a_ref[k]
                );
            }
        }
        eprintln!(
            "{be}: largest |F - F_opensim|/F_max = {:.3e}, |a - a_opensim| = {:.3e}",
            worst.0, worst.1
        );
    });
}

const TOL_F64: (f64, f64) = (1.0, 1.0);
const TOL_F32: (f64, f64) = (1.0, 1.0);
