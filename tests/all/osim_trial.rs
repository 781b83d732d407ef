//! An OpenSim trial replayed: arm26's six Thelen2003Muscle driven by the
//! lengths and excitations of an OpenSim 4.6 forward simulation
//! (examples/arm26_trial.toml, files by tools/osim_arm26_trial.py), forces
//! compared with OpenSim's tendon forces from the same simulation
//! (tests/data/arm26_trial_forces.sto, same script).

use crate::common::each_backend;
use std::path::Path;

/// One muscle's reference: (name, tendon force [N], activation) per sample.
type MuscleRef = (String, Vec<f64>, Vec<f64>);

/// OpenSim's reference: time and, per muscle, (tendon force, activation).
fn reference() -> (Vec<f64>, Vec<MuscleRef>) {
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
/// within TOL_A, on every backend, and the forces within TOL_QUIET · F_max
/// away from BRA's wrap-contact event. Tolerances: measured (see
/// BENCHMARKS.md, "Table drives" and "OpenSim trial"), at most three times
/// the largest difference seen.
///
/// The largest difference is at BRA, t = 0.133 s: its path starts (or
/// stops) wrapping the TRI cylinder between the samples at 0.132 and 0.133 s,
/// so its length's rate jumps inside one sample interval, which no
/// interpolation of the 1 ms samples can follow; OpenSim integrates through
/// it. Away from that event (BRA on [0.130, 0.160] s left out) the cubic
/// replay agrees with OpenSim to 1.0e-5 F_max.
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
        let mut quiet = 0.0f64;
        for (i, (n, f_ref, a_ref)) in want.iter().enumerate() {
            assert_eq!(&names[i], n);
            for k in 0..t.len() {
                assert!((tr.times[k] - t[k]).abs() < 1e-9);
                let f = tr.get(cf, k, i);
                let a = tr.get(ca, k, i);
                let df = (f - f_ref[k]).abs() / fmax[i];
                let da = (a - a_ref[k]).abs();
                worst = (worst.0.max(df), worst.1.max(da));
                if !(n == "BRA" && (0.130..=0.160).contains(&t[k])) {
                    quiet = quiet.max(df);
                    assert!(
                        df <= TOL_QUIET,
                        "{be}: muscle {i} ({n}) at t = {} s, away from BRA's wrap event: force {f} N vs OpenSim {} N \
                         (|diff|/F_max = {df:.2e} > {TOL_QUIET:.0e})",
                        t[k], f_ref[k]
                    );
                }
                assert!(
                    df <= tol_f && da <= tol_a,
                    "{be}: muscle {i} ({n}) at t = {} s: force {f} N vs OpenSim {} N \
                     (|diff|/F_max = {df:.2e} > {tol_f:.0e}?), activation {a} vs {} ({da:.2e} > {tol_a:.0e}?)",
                    t[k], f_ref[k], a_ref[k]
                );
            }
        }
        println!(
            "{be}: largest |F - F_opensim|/F_max = {:.3e} ({quiet:.3e} away from BRA's wrap event), |a - a_opensim| = {:.3e}",
            worst.0, worst.1
        );
    });
}

// measured on AMD EPYC (dev VM, 2 cores), cpu-f64 and cpu-f32/gpu alike: force
// 1.46e-4 F_max (at BRA's wrap event), activation 1.23e-5
const TOL_F64: (f64, f64) = (2e-4, 3e-5);
const TOL_F32: (f64, f64) = (2e-4, 3e-5);
// measured 1.0e-5 F_max away from BRA's wrap event on cpu-f64, 1.47e-5 on
// cpu-f32 and gpu (cubic lengths, linear excitations; with linear lengths
// 3.8e-4 overall and 1.1e-4 away from it)
const TOL_QUIET: f64 = 3e-5;

/// Every output carries the muscles' names: the CSV summary's and the
/// trajectory CSV's `name` column and the .npz `names` array (from the
/// OpenSim file), `muscle_<i>` for a population without names.
#[test]
fn outputs_carry_muscle_names() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/arm26.toml");
    let s = hillbatch::spec::from_file(p).unwrap();
    let mut be = hillbatch::backend::cpu::CpuBackend::<f64>::new();
    let r = hillbatch::Backend::run(&mut be, &s.population, &s.protocol).unwrap();
    let want = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"];
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    hillbatch::output::write_results(&csv, &r).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("muscle,name,status,"));
    let names: Vec<&str> = lines.map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(names, want);
    let traj = std::fs::read_to_string(dir.path().join("r_traj.csv")).unwrap();
    assert!(
        traj.starts_with("muscle,name,time_s,force\n0,TRIlong,0,"),
        "{}",
        &traj[..60]
    );
    assert!(traj.lines().last().unwrap().starts_with("5,BRA,"));
    let npz = dir.path().join("r.npz");
    hillbatch::output::write_results(&npz, &r).unwrap();
    let mut a = npyz::npz::NpzArchive::open(&npz).unwrap();
    let arr = a.by_name("names").unwrap().unwrap();
    assert_eq!(arr.shape(), &[6]);
    let got: Vec<String> = arr.into_vec().unwrap();
    assert_eq!(got, want);
    // no names: muscle_<i>
    let s = hillbatch::spec::from_toml_str(
        "model = \"thelen2003\"\nmuscles = 2\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
    )
    .unwrap();
    let r = hillbatch::Backend::run(&mut be, &s.population, &s.protocol).unwrap();
    assert_eq!(
        (r.name(0), r.name(1)),
        ("muscle_0".to_string(), "muscle_1".to_string())
    );
}

/// A storage path names the muscle without a column, and a time range that
/// does not cover the protocol, with the file and line; `sto` needs names.
#[test]
fn sto_paths_name_missing_columns_and_short_files() {
    let ex = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(ex.join("arm26.osim"), dir.path().join("arm26.osim")).unwrap();
    let lengths = std::fs::read_to_string(ex.join("arm26_trial_Length.sto")).unwrap();
    // drop the BRA column
    let cut: String = lengths
        .lines()
        .map(|l| {
            if l.contains('\t') && !l.contains('=') {
                let mut c: Vec<&str> = l.split('\t').collect();
                c.pop();
                c.join("\t") + "\n"
            } else {
                l.to_string() + "\n"
            }
        })
        .collect();
    std::fs::write(dir.path().join("cut.sto"), cut).unwrap();
    std::fs::copy(
        ex.join("arm26_trial_controls.sto"),
        dir.path().join("c.sto"),
    )
    .unwrap();
    let spec = |length: &str, duration: f64| {
        let p = dir.path().join("s.toml");
        std::fs::write(
            &p,
            format!(
                "[osim]\nfile = \"arm26.osim\"\n[protocol]\nduration = {duration}\ndt = 0.001\n\
                 [protocol.length]\nsto = \"{length}\"\n[protocol.excitation]\nsto = \"c.sto\"\n"
            ),
        )
        .unwrap();
        hillbatch::spec::from_file(&p)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let label_line = lengths.lines().position(|l| l.starts_with("time")).unwrap() + 1;
    let e = spec("cut.sto", 1.0);
    assert!(
        e.contains("cut.sto") && e.contains(&format!("line {label_line}")) && e.contains("`BRA`"),
        "{e}"
    );
    let e = spec("c.sto", 1.5);
    assert!(
        e.contains("c.sto") && e.contains("does not cover") && e.contains("1.5"),
        "{e}"
    );
    let e = hillbatch::spec::from_toml_str(
        "model = \"thelen2003\"\nmuscles = 1\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nsto = \"x.sto\"\n[protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("protocol.length.sto") && e.contains("by name"),
        "{e}"
    );
}
