//! The `hillbatch` binary, subcommand by subcommand, on small inputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SKIP_GPU: &str = "HILLBATCH_SKIP_GPU";

fn xdg_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "hillbatch-cli-test-xdg-{}",
        std::env::var("USER").unwrap_or_else(|_| "user".into())
    ));
    std::fs::create_dir_all(&d).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    d
}

fn hillbatch(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(args)
        .env("XDG_RUNTIME_DIR", xdg_dir())
        .output()
        .expect("the hillbatch binary starts")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs and asserts success; returns (stdout, stderr).
fn ok(args: &[&str]) -> (String, String) {
    let o = hillbatch(args);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert!(
        o.status.success(),
        "hillbatch {args:?} failed ({})\nstdout:\n{out}\nstderr:\n{err}",
        o.status
    );
    (out, err)
}

/// Runs and asserts failure; returns stderr.
fn fails(args: &[&str]) -> String {
    let o = hillbatch(args);
    let err = text(&o.stderr);
    assert!(
        !o.status.success(),
        "hillbatch {args:?} should have failed\nstdout:\n{}\nstderr:\n{err}",
        text(&o.stdout)
    );
    assert!(err.contains("error"), "no error message on stderr: {err}");
    err
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

/// Muscles, records (0 if none), recorded channels and states of an example.
fn shape_of(path: &Path) -> (usize, usize, Vec<String>, Vec<String>) {
    let spec =
        hillbatch::spec::from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let n = spec.population.len();
    let steps = spec.protocol.steps().unwrap() as usize;
    let ch = spec.protocol.record.channels.clone();
    let rec = if ch.is_empty() {
        0
    } else {
        steps / spec.protocol.record.every as usize + 1
    };
    let states = spec
        .population
        .model()
        .info()
        .states
        .iter()
        .map(|s| s.name.to_string())
        .collect();
    (n, rec, ch, states)
}

fn npz_f64(path: &Path, name: &str) -> (Vec<u64>, Vec<f64>) {
    let mut z = npyz::npz::NpzArchive::open(path).unwrap();
    let a = z
        .by_name(name)
        .unwrap()
        .unwrap_or_else(|| panic!("{} has no array `{name}`", path.display()));
    let shape = a.shape().to_vec();
    (shape, a.into_vec::<f64>().unwrap())
}

fn check_outputs(name: &str, backend: &str) {
    let spec = example(name);
    let (n, rec, channels, states) = shape_of(&spec);
    let dir = tempfile::tempdir().unwrap();
    let stem = name.trim_end_matches(".toml");

    // CSV: one row per muscle, plus the long trajectory file
    let csv = dir.path().join(format!("{stem}.csv"));
    let (out, err) = ok(&[
        "run",
        spec.to_str().unwrap(),
        "--backend",
        backend,
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(out.contains("ok: "), "no summary: {out}");
    assert!(
        err.contains(&format!("backend: {backend}")),
        "backend not named: {err}"
    );
    let body = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = body.lines().collect();
    assert_eq!(lines.len(), n + 1, "{name}: CSV rows");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..8],
        &[
            "muscle",
            "name",
            "status",
            "diverged_step",
            "peak_force_N",
            "time_of_peak_s",
            "final_force_N",
            "impulse_Ns"
        ]
    );
    // then the final states, then one `param_` column per model parameter
    let n_params = header.iter().filter(|h| h.starts_with("param_")).count();
    assert_eq!(header.len(), 8 + states.len() + n_params);
    assert!(header[8 + states.len()..]
        .iter()
        .all(|h| h.starts_with("param_")));
    for (i, l) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{name}: row {i}");
        assert_eq!(cells[0], i.to_string());
        assert_eq!(
            cells[1],
            format!("muscle_{i}"),
            "{name}: unnamed muscle {i}"
        );
        assert_eq!(cells[2], "ok", "{name}: muscle {i} flagged");
        for c in &cells[4..] {
            let v: f64 = c
                .parse()
                .unwrap_or_else(|_| panic!("{name}: `{c}` is not a number"));
            assert!(v.is_finite());
        }
    }
    let traj = dir.path().join(format!("{stem}_traj.csv"));
    if rec > 0 {
        let body = std::fs::read_to_string(&traj).unwrap();
        let lines: Vec<&str> = body.lines().collect();
        assert_eq!(lines.len(), n * rec + 1, "{name}: trajectory CSV rows");
        assert_eq!(
            lines[0],
            format!("muscle,name,time_s,{}", channels.join(","))
        );
    } else {
        assert!(!traj.exists());
    }

    // NPZ: summaries, status, final states, trajectories
    let npz = dir.path().join(format!("{stem}.npz"));
    ok(&[
        "run",
        spec.to_str().unwrap(),
        "--backend",
        backend,
        "--out",
        npz.to_str().unwrap(),
    ]);
    for key in ["peak_force", "time_of_peak", "final_force", "impulse"] {
        let (shape, v) = npz_f64(&npz, key);
        assert_eq!(shape, vec![n as u64], "{name}: {key}");
        assert!(v.iter().all(|x| x.is_finite()));
    }
    let mut z = npyz::npz::NpzArchive::open(&npz).unwrap();
    let status = z
        .by_name("status")
        .unwrap()
        .unwrap()
        .into_vec::<i32>()
        .unwrap();
    assert_eq!(status, vec![0; n]);
    let step = z
        .by_name("diverged_step")
        .unwrap()
        .unwrap()
        .into_vec::<i64>()
        .unwrap();
    assert_eq!(step, vec![-1; n]);
    let names: Vec<String> = z.array_names().map(String::from).collect();
    for s in &states {
        assert!(
            names
                .iter()
                .any(|k| k == &format!("final_{s}") || k == &format!("final_state_{s}")),
            "{name}: no final {s} in {names:?}"
        );
    }
    if rec > 0 {
        let (shape, t) = npz_f64(&npz, "time");
        assert_eq!(shape, vec![rec as u64]);
        assert_eq!(t[0], 0.0);
        for c in &channels {
            let (shape, v) = npz_f64(&npz, c);
            assert_eq!(shape, vec![rec as u64, n as u64], "{name}: channel {c}");
            assert_eq!(v.len(), rec * n);
        }
    }

    // NPY: the summary table, n × columns
    let npy = dir.path().join(format!("{stem}.npy"));
    ok(&[
        "run",
        spec.to_str().unwrap(),
        "--backend",
        backend,
        "--out",
        npy.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&npy).unwrap();
    let f = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(f.shape(), &[n as u64, 7 + states.len() as u64]);
    let v = f.into_vec::<f64>().unwrap();
    let cols = 7 + states.len();
    assert_eq!(v[cols], 1.0, "muscle index column");
    // peak force matches the npz
    let (_, peak) = npz_f64(&npz, "peak_force");
    for i in 0..n {
        assert_eq!(v[i * cols + 3], peak[i]);
    }
}

#[test]
fn run_twitch_example() {
    check_outputs("twitch.toml", "cpu-f64");
}

#[test]
fn run_lsdyna_example() {
    check_outputs("lsdyna.toml", "cpu-f64");
}

#[test]
fn run_linear_hill_example() {
    check_outputs("linear_hill.toml", "cpu-f64");
}

#[test]
fn run_on_gpu_matches_cpu_f64() {
    let spec = example("lsdyna.toml");
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("gpu.npz");
    let o = hillbatch(&[
        "run",
        spec.to_str().unwrap(),
        "--backend",
        "gpu",
        "--out",
        g.to_str().unwrap(),
    ]);
    if !o.status.success() {
        let err = text(&o.stderr);
        // only a missing adapter may be skipped; any other failure fails
        if crate::common::may_skip_gpu(&err) {
            crate::common::record_gpu_leg(false, " (run --backend gpu)");
            return;
        }
        panic!("run --backend gpu failed (only a missing adapter is skipped, with {SKIP_GPU}=1):\n{err}");
    }
    crate::common::record_gpu_leg(true, " (run --backend gpu)");
    assert!(text(&o.stderr).contains("backend: gpu"));
    let c = dir.path().join("cpu.npz");
    ok(&[
        "run",
        spec.to_str().unwrap(),
        "--backend",
        "cpu-f64",
        "--out",
        c.to_str().unwrap(),
    ]);
    for key in ["peak_force", "impulse", "final_force"] {
        let (_, a) = npz_f64(&g, key);
        let (_, b) = npz_f64(&c, key);
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-4 * y.abs().max(1.0),
                "{key}: gpu {x} vs cpu-f64 {y}"
            );
        }
    }
}

#[test]
fn run_help_lists_every_model() {
    let (out, _) = ok(&["run", "--help"]);
    for id in hillbatch::model::MODEL_IDS {
        assert!(out.contains(id), "`run --help` does not name {id}:\n{out}");
    }
    for b in ["auto", "cpu-f64", "cpu-f32", "gpu"] {
        assert!(out.contains(b));
    }
}

#[test]
fn run_rejects_unknown_out_extension() {
    let err = fails(&[
        "run",
        example("linear_hill.toml").to_str().unwrap(),
        "--backend",
        "cpu-f64",
        "--out",
        "/tmp/x.parquet",
    ]);
    assert!(err.contains(".csv"), "{err}");
}

#[test]
fn curves_martins_force_length() {
    let (out, _) = ok(&[
        "curves",
        "--model",
        "martins1998",
        "--curve",
        "active-force-length",
        "--from",
        "0.5",
        "--to",
        "1.5",
        "--points",
        "5",
    ]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[0], "x,y");
    let rows: Vec<(f64, f64)> = lines[1..]
        .iter()
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    // f_L = 1 − 4 (λ − 1)²: 1 at λ = 1, 1 − 4·0.0625 = 0.75 at λ = 0.75
    assert_eq!(rows[1].0, 0.75);
    assert!((rows[1].1 - 0.75).abs() < 1e-12, "{:?}", rows[1]);
    assert_eq!(rows[2].0, 1.0);
    assert!((rows[2].1 - 1.0).abs() < 1e-12);
    assert!(rows[0].1.abs() < 1e-12 && rows[4].1.abs() < 1e-12);
}

#[test]
fn curves_with_set_and_load_curves() {
    // lsdyna-mat15's TL default table peaks at 1.0 at L = 1.05
    let (out, _) = ok(&[
        "curves",
        "--model",
        "lsdyna-mat15",
        "--curve",
        "active-force-length",
        "--from",
        "1.05",
        "--to",
        "1.05",
        "--points",
        "1",
        "--set",
        "FMAX=2000",
    ]);
    assert_eq!(out.lines().collect::<Vec<_>>(), vec!["x,y", "1.05,1"]);
    // linear-hill's steady force-length: K_se K_pe ΔL/(K_se + K_pe)
    let (out, _) = ok(&[
        "curves",
        "--model",
        "linear-hill",
        "--curve",
        "steady-force-length",
        "--from",
        "-0.01",
        "--to",
        "0.01",
        "--points",
        "3",
        "--set",
        "K_se=100",
        "--set",
        "K_pe=100",
    ]);
    let last = out.lines().last().unwrap();
    let y: f64 = last.split(',').nth(1).unwrap().parse().unwrap();
    assert!((y - 0.5).abs() < 1e-12, "{out}");
}

#[test]
fn curves_errors_name_the_problem() {
    let err = fails(&[
        "curves",
        "--model",
        "martins1998",
        "--curve",
        "nope",
        "--from",
        "0",
        "--to",
        "1",
        "--points",
        "3",
    ]);
    assert!(
        err.contains("nope") && err.contains("active-force-length"),
        "{err}"
    );
    let err = fails(&[
        "curves",
        "--model",
        "martins1998",
        "--curve",
        "force-velocity",
        "--from",
        "0",
        "--to",
        "1",
        "--points",
        "3",
        "--set",
        "F9=1",
    ]);
    assert!(err.contains("F9"), "{err}");
    let err = fails(&[
        "curves", "--model", "zzz", "--curve", "x", "--from", "0", "--to", "1",
    ]);
    assert!(err.contains("zzz") && err.contains("martins1998"), "{err}");
}

#[test]
fn bench_json_lines() {
    let mut backends = "cpu-f64,cpu-f32,gpu";
    let mut o = hillbatch(&[
        "bench",
        "--muscles",
        "200",
        "--steps",
        "100",
        "--json",
        "--backends",
        backends,
    ]);
    if !o.status.success() {
        let err = text(&o.stderr);
        if !crate::common::may_skip_gpu(&err) {
            panic!("bench failed (only a missing adapter is skipped, with {SKIP_GPU}=1):\n{err}");
        }
        crate::common::record_gpu_leg(false, " (bench --backends ...,gpu)");
        backends = "cpu-f64,cpu-f32";
        o = hillbatch(&[
            "bench",
            "--muscles",
            "200",
            "--steps",
            "100",
            "--json",
            "--backends",
            backends,
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    } else {
        crate::common::record_gpu_leg(true, " (bench --backends ...,gpu)");
    }
    let out = text(&o.stdout);
    let names: Vec<&str> = backends.split(',').collect();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines.len(),
        names.len(),
        "one JSON line per backend, nothing else:\n{out}"
    );
    for (line, name) in lines.iter().zip(&names) {
        let v: serde_json::Value =
            serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
        let obj = v.as_object().unwrap();
        let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
        keys.sort();
        assert_eq!(
            keys,
            [
                "backend",
                "device",
                "max_rel_err_vs_f64",
                "muscle_steps_per_s",
                "muscles",
                "seconds",
                "steps"
            ]
        );
        assert_eq!(obj["backend"], *name);
        assert_eq!(obj["muscles"], 200);
        assert_eq!(obj["steps"], 100);
        assert!(obj["seconds"].as_f64().unwrap() > 0.0);
        assert!(obj["muscle_steps_per_s"].as_f64().unwrap() > 0.0);
        let err = obj["max_rel_err_vs_f64"].as_f64().unwrap();
        match *name {
            "cpu-f64" => assert_eq!(err, 0.0),
            _ => assert!(err < 1e-4, "{name}: max rel err {err}"),
        }
    }
}

#[test]
fn bench_table_and_bad_backend() {
    let (out, _) = ok(&[
        "bench",
        "--model",
        "linear-hill",
        "--muscles",
        "50",
        "--steps",
        "20",
        "--backends",
        "cpu-f32",
    ]);
    assert!(
        out.contains("cpu-f32") && out.contains("muscle-steps/s"),
        "{out}"
    );
    assert!(!out.contains("cpu-f64 "), "cpu-f64 was not listed: {out}");
    let err = fails(&[
        "bench",
        "--muscles",
        "10",
        "--steps",
        "10",
        "--backends",
        "cpu-f16",
    ]);
    assert!(err.contains("cpu-f16"), "{err}");
}

#[test]
fn info_runs() {
    let (out, _) = ok(&["info"]);
    assert!(out.contains("GPU adapters"), "{out}");
    assert!(
        out.contains("CPU:") && out.contains("rayon threads"),
        "{out}"
    );
}

#[test]
fn models_list_and_describe() {
    let (out, _) = ok(&["models"]);
    for id in hillbatch::model::MODEL_IDS {
        assert!(out.contains(id), "{out}");
    }
    let (out, _) = ok(&["models", "martins1998"]);
    for p in hillbatch::ModelId::Martins1998.info().params {
        assert!(out.contains(p.name), "no parameter {}: {out}", p.name);
    }
    for word in ["l_ce", "excitation", "active-force-length", "force_se"] {
        assert!(out.contains(word), "no {word}: {out}");
    }
    let (out, _) = ok(&["models", "lsdyna-mat15"]);
    assert!(out.contains("tl") && out.contains("exponential"), "{out}");
    let (out, _) = ok(&["models", "linear-hill"]);
    assert!(
        out.contains("comsol-row-1") && out.contains("K_se"),
        "{out}"
    );
    let err = fails(&["models", "nope"]);
    assert!(err.contains("nope"));
}

#[test]
fn demo_runs_and_names_backend() {
    let (out, _) = ok(&["demo", "--muscles", "2000"]);
    assert!(out.contains("2000"), "{out}");
    assert!(
        out.contains("backend: gpu") || out.contains("backend: cpu-f32"),
        "{out}"
    );
    assert!(
        out.contains("1600 N") && out.contains("illustrative"),
        "{out}"
    );
    for w in [
        "peak force",
        "time of peak",
        "impulse",
        "flagged",
        "muscle-steps/s",
        "5 %",
        "95 %",
    ] {
        assert!(out.contains(w), "no `{w}`: {out}");
    }
}

fn bad_spec(body: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, body).unwrap();
    fails(&["run", p.to_str().unwrap(), "--backend", "cpu-f64"])
}

const GOOD: &str = r#"
model = "martins1998"
muscles = 4
[params]
F0 = 1500.0
[protocol]
duration = 0.01
dt = 0.001
[protocol.length]
kind = "constant"
value = 0.1
[protocol.excitation]
kind = "constant"
value = 1.0
"#;

#[test]
fn bad_specs_fail_naming_the_field() {
    // the base spec is fine
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("good.toml");
    std::fs::write(&p, GOOD).unwrap();
    ok(&["run", p.to_str().unwrap(), "--backend", "cpu-f64"]);

    let err = bad_spec(&GOOD.replace("martins1998", "martins2000"));
    assert!(
        err.contains("unknown model") && err.contains("martins2000"),
        "{err}"
    );
    let err = bad_spec(&GOOD.replace("F0 = 1500.0", "F0 = nan"));
    assert!(err.contains("F0") && err.contains("finite"), "{err}");
    let err = bad_spec(&GOOD.replace("value = 0.1", "value = -0.1"));
    assert!(
        err.contains("protocol.length") && err.contains("> 0"),
        "{err}"
    );
    let err = bad_spec(&GOOD.replace("F0 = 1500.0", "F0 = 1500.0\nFO = 3"));
    assert!(err.contains("params.FO"), "{err}");
    let err = bad_spec(&GOOD.replace("muscles = 4", "muscles = 4\nmuscels = 5"));
    assert!(err.contains("muscels"), "{err}");
    let err = bad_spec(&GOOD.replace("F0 = 1500.0", "F0 = [1.0, 2.0]"));
    assert!(
        err.contains("params.F0") && err.contains("4 muscles"),
        "{err}"
    );
    let err = bad_spec(&GOOD.replace(
        "kind = \"constant\"\nvalue = 1.0",
        "kind = \"pulse\"\nhigh = \"x\"\nt_on = 0\nt_off = 1",
    ));
    assert!(err.contains("protocol.excitation.high"), "{err}");
    let err = bad_spec(&GOOD.replace("value = 1.0", "value = 1.5"));
    assert!(
        err.contains("protocol.excitation") || err.contains("protocol.drive"),
        "{err}"
    );
    let err =
        bad_spec("model = \"martins1998\"\nmuscles = 2\n[protocol]\nduration = 0.01\ndt = 0.001\n");
    assert!(err.contains("protocol.drive"), "{err}");
}
