//! Tests: one GPU context per command (the binary counts its adapter
//! requests: `HILLBATCH_ADAPTER_REQUESTS=1` prints them on exit), and the
//! chain through the shared frame (Monte Carlo, plot, the single loader).

use hillbatch::backend::cpu::CpuBackend;
use hillbatch::chain;
use hillbatch::montecarlo::{self, Engine, Nominal, RunOptions, Study};
use hillbatch::Status;
use std::path::PathBuf;
use std::process::Command;

fn xdg() -> PathBuf {
    let d = std::env::temp_dir().join("hillbatch-one-context-xdg");
    std::fs::create_dir_all(&d).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    d
}

/// Runs the binary; `(success, stdout, stderr)`.
fn bin(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("XDG_RUNTIME_DIR", xdg())
        .env("HILLBATCH_ADAPTER_REQUESTS", "1")
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The adapter count the binary printed on exit.
fn adapter_requests(err: &str) -> usize {
    err.lines()
        .find_map(|l| l.strip_prefix("adapter requests: "))
        .unwrap_or_else(|| panic!("no adapter count printed:\n{err}"))
        .trim()
        .parse()
        .unwrap()
}

/// A short chain spec (4 chains, 100 output steps).
const CHAIN_SPEC: &str = r#"
model = "gunther2012-chain"
muscles = 4
preset = "small"
[params]
I_M = [1, 2, 4, 8]
[protocol]
duration = 1e-4
dt = 1e-6
substeps = 8
[protocol.record]
channels = ["v_free", "f_fixed"]
every = 10
"#;

/// `run`, `montecarlo` and `plot`, each on a chain spec and a muscle spec,
/// on `auto` (which decides on the context it then runs on) and `gpu`:
/// every command asks for exactly one adapter; the cpu backends for none.
#[test]
fn one_adapter_request_per_command() {
    let dir = tempfile::tempdir().unwrap();
    let chain_spec = dir.path().join("chain.toml");
    std::fs::write(&chain_spec, CHAIN_SPEC).unwrap();
    let chain_spec = chain_spec.to_str().unwrap().to_string();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let commands: Vec<Vec<String>> = vec![
        vec!["run".into(), chain_spec.clone()],
        vec!["run".into(), "examples/twitch.toml".into()],
        vec![
            "montecarlo".into(),
            "examples/gunther_mc.toml".into(),
            "--samples".into(),
            "64".into(),
            "--out".into(),
            out("mc_chain"),
        ],
        vec![
            "montecarlo".into(),
            "examples/gastrocnemius_mc.toml".into(),
            "--samples".into(),
            "256".into(),
            "--out".into(),
            out("mc_muscle"),
        ],
        vec![
            "plot".into(),
            chain_spec.clone(),
            "--channel".into(),
            "v_free".into(),
            "--out".into(),
            out("chain.png"),
        ],
        vec![
            "plot".into(),
            "examples/twitch.toml".into(),
            "--channel".into(),
            "force".into(),
            "--out".into(),
            out("twitch.png"),
        ],
    ];
    for cmd in &commands {
        for (backend, want) in [("auto", 1), ("gpu", 1), ("cpu-f32", 0)] {
            let mut args: Vec<&str> = cmd.iter().map(String::as_str).collect();
            args.extend(["--backend", backend]);
            let (ok, stdout, err) = bin(&args);
            assert!(ok, "{args:?} failed:\n{stdout}\n{err}");
            let n = adapter_requests(&err);
            assert_eq!(
                n, want,
                "{args:?}: {n} adapter requests, want {want}:\n{err}"
            );
            if backend != "cpu-f32" {
                // auto runs on the context it opened (llvmpipe here)
                assert!(
                    err.contains("backend: gpu"),
                    "{args:?}: not on the gpu:\n{err}"
                );
            }
        }
    }
}

/// The chain study on cpu-f64 gives the statistics of the same sampled
/// chains run directly (`chain::run_reference`), with invalid draws flagged.
#[test]
fn chain_study_matches_direct_runs() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/gunther_mc.toml"
    ))
    .unwrap()
    // `flag`: draws outside a range are flagged, not cut
    .replace("invalid = \"truncate\"", "invalid = \"flag\"")
    // A_rel = 0.1 × (1 ± 120 %): a fifth of the draws are negative
    .replace("rel = 0.2", "rel = 1.2");
    let n = 40u64;
    let study = Study::from_toml_str(&text).unwrap().with_samples(n);
    assert_eq!(study.model().id(), chain::CHAIN_ID);
    let mut e = Engine::Host(Box::new(CpuBackend::<f64>::new()));
    let acc = montecarlo::run(&study, &mut e, &RunOptions::default()).unwrap();
    // the same draws, run directly
    let (cols, _) = study.sampler.block(0, n);
    let names: Vec<&str> = study.param_names.iter().map(String::as_str).collect();
    let Nominal::Chain { base, protocol } = &study.nominal else {
        panic!("not routed to the chain")
    };
    let mut ok_rows = vec![];
    let mut invalid = 0;
    let rows = (0..n as usize).map(|i| {
        let mut row = *base.params(0);
        for (name, col) in names.iter().zip(&cols) {
            row[chain::param_index(name).unwrap()] = col[i];
        }
        row
    });
    for row in rows {
        if chain::check_row(&row).is_ok() {
            ok_rows.push(row);
        } else {
            invalid += 1;
        }
    }
    assert!(
        invalid > 0 && !ok_rows.is_empty(),
        "{invalid} invalid draws"
    );
    assert_eq!(acc.n_invalid, invalid as u64);
    let pop = chain::ChainPopulation::from_rows(ok_rows);
    let r = chain::run_on(&pop, protocol, hillbatch::BackendKind::CpuF64, None).unwrap();
    assert!(r.status.iter().all(|s| *s == Status::Ok));
    assert_eq!(acc.n_ok, r.n as u64);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    // montecarlo::SUMMARIES: peak_force, time_of_peak, impulse, final_force
    for (k, (name, v)) in [
        ("peak_force", &r.summary.peak_force),
        ("impulse", &r.summary.impulse),
        ("final_force", &r.summary.final_force),
    ]
    .into_iter()
    .enumerate()
    {
        let s = [0, 2, 3][k];
        let (a, b) = (acc.summary[s].mean, mean(v));
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1e-30),
            "{name}: study mean {a}, direct mean {b}"
        );
    }
    // trajectories: the mean free-end velocity at the last record
    let c = acc.channels.iter().position(|c| c == "v_free").unwrap();
    let last = acc.times.len() - 1;
    let direct: Vec<f64> = (0..r.n)
        .map(|i| *r.channel("v_free", i).unwrap().last().unwrap())
        .collect();
    let (a, b) = (acc.traj[c][last].mean, mean(&direct));
    assert!(
        (a - b).abs() <= 1e-12 * b.abs(),
        "v_free: study {a}, direct {b}"
    );
}

/// A chain study on the GPU engine agrees with the cpu-f32 engine (the
/// same fixed-step ROS2 in f32, its Rust twin) within the chain parity
/// tolerance of tests/all/chain.rs.
#[test]
fn chain_study_on_the_gpu_engine() {
    let study = Study::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/gunther_mc.toml"
    ))
    .unwrap()
    .with_samples(64);
    crate::common::with_gpu(|_| {
        let ctx = crate::common::shared_gpu_context();
        let mut g = Engine::Gpu(Box::new(hillbatch::backend::gpu_reduce::GpuReducer::new(
            hillbatch::backend::gpu::GpuBackend::with_context(ctx),
        )));
        let mut c = Engine::Host(Box::new(CpuBackend::<f32>::new()));
        let a = montecarlo::run(&study, &mut g, &RunOptions::default()).unwrap();
        let b = montecarlo::run(&study, &mut c, &RunOptions::default()).unwrap();
        assert_eq!((a.n_ok, a.n_invalid), (b.n_ok, b.n_invalid));
        assert_eq!(a.backend, "gpu");
        for s in 0..a.summary.len() {
            let (x, y) = (a.summary[s].mean, b.summary[s].mean);
            assert!(
                (x - y).abs() <= 1e-3 * y.abs().max(1e-9),
                "summary {s}: gpu {x}, cpu-f32 {y}"
            );
        }
    });
}

/// `hillbatch montecarlo` on the chain example writes its statistics, with
/// the chain's channels and units.
#[test]
fn cli_montecarlo_on_a_chain_spec() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mc");
    let (ok, stdout, err) = bin(&[
        "montecarlo",
        "examples/gunther_mc.toml",
        "--samples",
        "100",
        "--backend",
        "cpu-f32",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}\n{err}");
    assert!(
        stdout.contains("gunther2012-chain") || err.contains("gunther2012-chain"),
        "{stdout}\n{err}"
    );
    let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    assert!(
        stats.contains("v_free") && stats.contains("f_fixed"),
        "{stats}"
    );
}
