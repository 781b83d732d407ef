//! Tests: interrupts, resume, atomic outputs, checks before work, the binary
//! state and per-muscle parameters in outputs (issue 12).

use hillbatch::montecarlo::{shard, state, Accum};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn xdg_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "hillbatch-robust-test-xdg-{}",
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

fn cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hillbatch"));
    c.args(args).env("XDG_RUNTIME_DIR", xdg_dir());
    c
}

fn out(args: &[&str]) -> Output {
    cmd(args).output().expect("the hillbatch binary starts")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
        .display()
        .to_string()
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(st.success(), "kill {sig} failed");
}

/// Waits for the child, at most `limit` (a hang guard, not a timing test).
fn wait_for(child: &mut Child, limit: Duration) -> (std::process::ExitStatus, Duration) {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return (s, t0.elapsed());
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("the process did not stop within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The resumed state equals the full run's: counts, ranges, histograms (so
/// every quantile) and the sample checksum exactly, moments to round-off
/// (f64 merges on the host; on the gpu, the device's shifted f32 partial
/// sums, whose grouping follows the chunks: see `gpu_reduce`).
fn assert_same_study(resumed: &Accum, full: &Accum) {
    assert_same_study_to(resumed, full, 1e-9, 1e-6)
}

fn assert_same_study_to(resumed: &Accum, full: &Accum, tol_mean: f64, tol_m2: f64) {
    assert_eq!(resumed.n_done(), full.n_done(), "muscles done");
    assert_eq!(
        (
            resumed.n_ok,
            resumed.n_invalid,
            resumed.n_diverged,
            resumed.redraws
        ),
        (full.n_ok, full.n_invalid, full.n_diverged, full.redraws),
        "counts"
    );
    assert_eq!(resumed.ranges, full.ranges, "ranges");
    assert_eq!(resumed.checksum, full.checksum, "sample checksum");
    assert_eq!(
        resumed.summary_hist, full.summary_hist,
        "summary histograms"
    );
    assert_eq!(resumed.traj_hist, full.traj_hist, "trajectory histograms");
    assert_eq!(resumed.sub, full.sub, "Spearman subsample");
    let mo = resumed
        .traj
        .iter()
        .flatten()
        .zip(full.traj.iter().flatten())
        .chain(resumed.summary.iter().zip(&full.summary));
    for (k, (a, b)) in mo.enumerate() {
        assert_eq!(a.n, b.n, "moments {k}: count");
        assert_eq!((a.min, a.max), (b.min, b.max), "moments {k}: extremes");
        assert!(
            rel(a.mean, b.mean) < tol_mean,
            "moments {k}: mean {} vs {}",
            a.mean,
            b.mean
        );
        assert!(
            rel(a.m2, b.m2) < tol_m2 || (a.m2 - b.m2).abs() < 1e-12,
            "moments {k}: M2 {} vs {}",
            a.m2,
            b.m2
        );
    }
}

/// Reads `child`'s stderr up to the test hook's line (`hillbatch test
/// hook: ...`), returning what it read; panics if the process ends first.
pub(crate) fn read_to_hook(
    child: &mut Child,
) -> (std::io::BufReader<std::process::ChildStderr>, String) {
    use std::io::BufRead;
    let mut r = std::io::BufReader::new(child.stderr.take().expect("stderr piped"));
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        let n = r.read_line(&mut line).unwrap();
        assert!(
            n > 0,
            "the process ended before its test hook held it; stderr:\n{seen}"
        );
        seen.push_str(&line);
        if line.starts_with("hillbatch test hook:") {
            return (r, seen);
        }
    }
}

/// Ctrl-C while the README's study (default settings) is held at a chunk
/// boundary by the test hook (`HILLBATCH_TEST_HOLD_AT`: after the first
/// chunk, with muscles left), then --resume, against one uninterrupted run
/// on the same backend. No timing: the interrupt lands at a known point.
fn interrupt_then_resume(backend: &str, samples: &str) {
    interrupt_then_resume_by(backend, samples, &[], "-INT", 130);
}

/// [`interrupt_then_resume`] with `extra` arguments and signal `sig`, which
/// must end the process with status `code`.
fn interrupt_then_resume_by(backend: &str, samples: &str, extra: &[&str], sig: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let spec = example("gastrocnemius_mc.toml");
    let part = dir.path().join("part").display().to_string();
    let full = dir.path().join("full").display().to_string();
    let base = [
        &[
            "montecarlo",
            spec.as_str(),
            "--samples",
            samples,
            "--backend",
            backend,
        ][..],
        extra,
    ]
    .concat();
    let mut child = cmd(&[&base[..], &["--out", &part]].concat())
        .env("HILLBATCH_TEST_HOLD_AT", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut rest, mut err) = read_to_hook(&mut child);
    signal(&child, sig);
    let (status, latency) = wait_for(&mut child, Duration::from_secs(300));
    std::io::Read::read_to_string(&mut rest, &mut err).unwrap();
    println!("{backend}: stopped {latency:.2?} after {sig} (exit {status})");
    assert_eq!(status.code(), Some(code), "{backend} {sig}: {err}");
    assert!(
        err.contains("stopped early") && err.contains("--resume"),
        "{err}"
    );
    let stopped = shard::load_state(Path::new(&part)).unwrap();
    let n: u64 = samples.parse().unwrap();
    assert!(
        stopped.n_done() > 0 && stopped.n_done() < n,
        "{backend}: {} of {n} done at the interrupt",
        stopped.n_done()
    );
    let o = out(&[&base[..], &["--resume", &part]].concat());
    assert!(o.status.success(), "{backend} resume: {}", text(&o.stderr));
    assert!(text(&o.stderr).contains("resuming"), "{}", text(&o.stderr));
    let o = out(&[&base[..], &["--out", &full]].concat());
    assert!(o.status.success(), "{backend} full: {}", text(&o.stderr));
    let resumed = shard::load_state(Path::new(&part)).unwrap();
    let full = shard::load_state(Path::new(&full)).unwrap();
    assert_eq!(resumed.n_done(), n);
    if backend == "gpu" {
        assert_same_study_to(&resumed, &full, 1e-6, 1e-4);
    } else {
        assert_same_study(&resumed, &full);
    }
}

#[test]
fn ctrl_c_stops_the_readme_study_and_resume_completes_it_cpu_f64() {
    // held after its first chunk: at most one chunk of the 400 000 is done
    interrupt_then_resume("cpu-f64", "400000");
}

#[test]
fn ctrl_c_stops_the_readme_study_and_resume_completes_it_gpu() {
    interrupt_then_resume("gpu", "400000");
}

#[test]
fn resume_refuses_another_study_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let spec = example("gastrocnemius_mc.toml");
    let d = dir.path().join("a").display().to_string();
    let o = out(&[
        "montecarlo",
        &spec,
        "--samples",
        "300",
        "--backend",
        "cpu-f64",
        "--shard",
        "0/2",
        "--out",
        &d,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = out(&[
        "montecarlo",
        &spec,
        "--samples",
        "300",
        "--seed",
        "5",
        "--backend",
        "cpu-f64",
        "--resume",
        &d,
    ]);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("montecarlo.seed"),
        "{err}"
    );
    // a shard's state resumes its own range only: nothing left to do
    let o = out(&[
        "montecarlo",
        &spec,
        "--samples",
        "300",
        "--backend",
        "cpu-f64",
        "--resume",
        &d,
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let a = shard::load_state(Path::new(&d)).unwrap();
    assert_eq!((a.span, a.n_done()), ((0, 150), 150));
}

/// A spec whose trajectory CSV is large (2.5 M rows) so the write lasts.
fn big_spec(dir: &Path) -> PathBuf {
    let p = dir.join("big.toml");
    std::fs::write(
        &p,
        r#"model = "martins1998"
muscles = 5000
seed = 3
[params]
F0 = 1500.0
L0 = 0.1
[spread]
fraction = 0.2
[protocol]
duration = 0.25
dt = 0.0005
integrator = "euler"
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.excitation]
kind = "pulse"
low = 0.0
high = 1.0
t_on = 0.05
t_off = 0.1
[protocol.record]
channels = ["force", "activation"]
every = 1
"#,
    )
    .unwrap();
    p
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn kill_while_writing(sig: &str) {
    let dir = tempfile::tempdir().unwrap();
    let spec = big_spec(dir.path()).display().to_string();
    let outdir = dir.path().join("out");
    std::fs::create_dir(&outdir).unwrap();
    // an old result must survive an interrupted overwrite
    std::fs::write(outdir.join("r.csv"), "old\n").unwrap();
    let target = outdir.join("r.csv").display().to_string();
    // the test hook holds the run before its first output file is renamed
    // into place (HILLBATCH_TEST_HOLD_COMMIT): a temporary file exists then,
    // and the signal lands there, with no polling or timing
    let mut child = cmd(&["run", &spec, "--backend", "cpu-f32", "--out", &target])
        .env("HILLBATCH_TEST_HOLD_COMMIT", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (_rest, seen) = read_to_hook(&mut child);
    assert!(
        names_in(&outdir)
            .iter()
            .any(|n| n.starts_with(".r.part-") || n.starts_with(".r_traj.part-")),
        "held before a commit, yet no temporary file: {:?}\n{seen}",
        names_in(&outdir)
    );
    signal(&child, sig);
    let (status, _) = wait_for(&mut child, Duration::from_secs(300));
    assert!(!status.success(), "{sig}: {status}");
    let names = names_in(&outdir);
    assert_eq!(
        std::fs::read_to_string(outdir.join("r.csv")).unwrap(),
        "old\n",
        "{sig}: the old result was replaced by a partial one ({names:?})"
    );
    assert!(
        !outdir.join("r_traj.csv").exists(),
        "{sig}: a partial trajectory file is left: {names:?}"
    );
    if sig == "-INT" || sig == "-TERM" || sig == "-HUP" {
        // the handler removes its temporaries, and exits 128 + the signal
        assert_eq!(names, vec!["r.csv".to_string()], "{sig}");
        let want = match sig {
            "-INT" => 130,
            "-TERM" => 143,
            _ => 129,
        };
        assert_eq!(status.code(), Some(want), "{sig}: {status}");
    }
    eprintln!("{sig}: left {names:?}");
}

#[test]
fn interrupted_run_leaves_no_partial_output() {
    kill_while_writing("-INT");
}

#[test]
fn killed_run_leaves_no_partial_output() {
    kill_while_writing("-KILL");
}

#[test]
fn population_too_large_for_memory_names_muscles_and_the_limit() {
    let spec = |n: &str| {
        format!(
            "model = \"martins1998\"\nmuscles = {n}\n[protocol]\nduration = 0.1\ndt = 0.001\n\
             [protocol.excitation]\nkind = \"constant\"\nvalue = 1.0\n"
        )
    };
    let e = hillbatch::spec::from_toml_str(&spec("10000000000"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`muscles`") && e.contains("the limit here is"),
        "{e}"
    );
    let e = hillbatch::spec::from_toml_str(&spec("-10"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`muscles`") && e.contains("-10"), "{e}");
    let chain = "model = \"gunther2012-chain\"\nmuscles = 10000000000\n[protocol]\nduration = 0.1\ndt = 0.001\n";
    let e = hillbatch::chain::spec::from_str(chain)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`muscles`") && e.contains("the limit here is"),
        "{e}"
    );
    // and on the command line, an error, not an abort
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.toml");
    std::fs::write(&p, spec("10000000000")).unwrap();
    let o = out(&["run", &p.display().to_string()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("the limit here is"));
}

#[test]
fn bad_out_fails_before_any_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let twitch = example("twitch.toml");
    let mc = example("gastrocnemius_mc.toml");
    let f = |p: &Path| p.display().to_string();
    let cases: Vec<Vec<String>> = vec![
        vec![
            "run".into(),
            twitch.clone(),
            "--out".into(),
            "/proc/hillbatch-test/r.csv".into(),
        ],
        vec![
            "run".into(),
            twitch.clone(),
            "--out".into(),
            f(&file.join("r.csv")),
        ],
        vec!["run".into(), twitch.clone(), "--out".into(), f(dir.path())],
        vec!["montecarlo".into(), mc.clone(), "--out".into(), f(&file)],
        vec![
            "montecarlo".into(),
            mc.clone(),
            "--out".into(),
            "/proc/hillbatch-test".into(),
        ],
        vec![
            "plot".into(),
            twitch.clone(),
            "--channel".into(),
            "force".into(),
            "--out".into(),
            "/proc/x/f.png".into(),
        ],
    ];
    for c in &cases {
        let args: Vec<&str> = c.iter().map(String::as_str).collect();
        let t0 = Instant::now();
        let o = out(&args);
        let err = text(&o.stderr);
        eprintln!("{args:?}: failed in {:.3?}", t0.elapsed());
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(err.contains("--out"), "{args:?}: {err}");
        // nothing was simulated: no backend was even opened
        assert!(!err.contains("backend:"), "{args:?} ran first: {err}");
    }
    // a missing directory is created, and the run writes into it
    let o = out(&[
        "run",
        &twitch,
        "--backend",
        "cpu-f32",
        "--out",
        &f(&dir.path().join("new/sub/t.npz")),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(dir.path().join("new/sub/t.npz").is_file());
}

fn small_study(dir: &Path, dists: &str) -> String {
    let p = dir.join(format!("study{}.toml", dists.len()));
    std::fs::write(
        &p,
        format!(
            r#"model = "linear-hill"
preset = "comsol-row-1"
[params]
L_rest = 0.01
[protocol]
duration = 0.2
dt = 0.01
[protocol.length]
kind = "constant"
value = 0.011
[protocol.activation]
kind = "constant"
value = 1.0
[protocol.record]
channels = ["force"]
every = 5
[montecarlo]
samples = 600
seed = 7
[distributions]
{dists}
"#
        ),
    )
    .unwrap();
    p.display().to_string()
}

#[test]
fn a_study_with_no_valid_sample_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    // every draw of L_rest is negative (valid: [1e-6, 10] m): all flagged invalid
    let s = small_study(
        dir.path(),
        "L_rest = { dist = \"uniform\", min = -2.0, max = -1.0 }",
    );
    let d = dir.path().join("o").display().to_string();
    let o = out(&["montecarlo", &s, "--backend", "cpu-f64", "--out", &d]);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("no valid sample"),
        "{err}"
    );
}

#[test]
fn state_is_checksummed_names_the_differing_field_and_merges_as_a_tree() {
    let dir = tempfile::tempdir().unwrap();
    let s = small_study(dir.path(), "A_max = { dist = \"normal\", rel_sd = 0.1 }");
    let d = |x: &str| dir.path().join(x).display().to_string();
    for k in 0..4 {
        let o = out(&[
            "montecarlo",
            &s,
            "--backend",
            "cpu-f64",
            "--shard",
            &format!("{k}/4"),
            "--out",
            &d(&format!("s{k}")),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let o = out(&["montecarlo", &s, "--backend", "cpu-f64", "--out", &d("one")]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // tree: (s0 + s1) + (s2 + s3) equals one merge of all four and one run
    for (m, parts) in [
        ("m01", ["s0", "s1"]),
        ("m23", ["s2", "s3"]),
        ("all", ["m01", "m23"]),
    ] {
        let o = out(&["merge", &d(parts[0]), &d(parts[1]), "--out", &d(m)]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let flat = shard::merge_files(&[d("s3"), d("s1"), d("s0"), d("s2")]).unwrap();
    let tree = shard::load_state(Path::new(&d("all"))).unwrap();
    let one = shard::load_state(Path::new(&d("one"))).unwrap();
    assert_same_study(&tree, &flat);
    assert_same_study(&tree, &one);
    // one flipped byte anywhere fails the checksum
    let f = Path::new(&d("s0")).join(shard::STATE_FILE);
    let good = std::fs::read(&f).unwrap();
    for at in [12usize, 30, good.len() / 2, good.len() - 9] {
        let mut bad = good.clone();
        bad[at] ^= 0x04;
        let e = state::decode(&bad).unwrap_err().to_string();
        assert!(
            e.contains("checksum") || e.contains("payload should be"),
            "byte {at}: {e}"
        );
    }
    // a state with n_ok edited and its checksum recomputed is still refused
    let mut a = shard::load_state(&f).unwrap();
    a.n_ok += 1;
    let e = state::decode(&state::encode(&a)).unwrap_err().to_string();
    assert!(e.contains("n_ok"), "{e}");
    // merge of another study names what differs
    let s2 = small_study(dir.path(), "A_max = { dist = \"normal\", rel_sd = 0.2 }");
    let o = out(&[
        "montecarlo",
        &s2,
        "--backend",
        "cpu-f64",
        "--shard",
        "1/4",
        "--out",
        &d("other"),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = out(&["merge", &d("s0"), &d("other"), "--out", &d("bad")]);
    let err = text(&o.stderr);
    assert!(
        !o.status.success() && err.contains("`distributions` differs"),
        "{err}"
    );
    let o = out(&[
        "montecarlo",
        &s,
        "--seed",
        "9",
        "--backend",
        "cpu-f64",
        "--shard",
        "1/4",
        "--out",
        &d("seed9"),
    ]);
    assert!(o.status.success());
    let o = out(&["merge", &d("s0"), &d("seed9"), "--out", &d("bad")]);
    let err = text(&o.stderr);
    assert!(err.contains("`montecarlo.seed` differs (7 vs 9)"), "{err}");
    // the same shard twice
    let o = out(&["merge", &d("s0"), &d("s0"), "--out", &d("bad")]);
    assert!(text(&o.stderr).contains("overlap"), "{}", text(&o.stderr));
}

#[test]
fn outputs_carry_each_muscles_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let twitch = example("twitch.toml");
    let spec = hillbatch::spec::from_file(&twitch).unwrap();
    let pop = &spec.population;
    let csv = dir.path().join("t.csv");
    let npz = dir.path().join("t.npz");
    for p in [&csv, &npz] {
        let o = out(&[
            "run",
            &twitch,
            "--backend",
            "cpu-f32",
            "--out",
            &p.display().to_string(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let body = std::fs::read_to_string(&csv).unwrap();
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let info = pop.model().info();
    let mut z = npyz::npz::NpzArchive::open(&npz).unwrap();
    for (k, p) in info.params.iter().enumerate() {
        // the documented rule: `_<unit>` with `/` as `_per_` and any other
        // character that is not a letter, digit or `_` as `_`; none for `1`
        let unit: String = if p.unit == "1" {
            String::new()
        } else {
            std::iter::once('_')
                .chain(p.unit.replace('/', "_per_").chars().map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' {
                        c
                    } else {
                        '_'
                    }
                }))
                .collect()
        };
        let col = format!("param_{}{}", p.name, unit);
        let j = header
            .iter()
            .position(|h| *h == col)
            .unwrap_or_else(|| panic!("no column {col} in {header:?}"));
        let arr: Vec<f64> = z
            .by_name(&format!("param_{}", p.name))
            .unwrap()
            .unwrap()
            .into_vec()
            .unwrap();
        for (i, line) in body.lines().skip(1).enumerate() {
            let v: f64 = line.split(',').nth(j).unwrap().parse().unwrap();
            assert_eq!(v, pop.params()[k][i], "muscle {i} {col} in the CSV");
            assert_eq!(
                arr[i],
                pop.params()[k][i],
                "muscle {i} param_{} in the npz",
                p.name
            );
        }
    }
    // the spread is visible: F0 differs between muscles
    let f0 = pop.param("F0").unwrap();
    assert!(f0.iter().any(|&x| x != f0[0]));
}

/// The merge benchmark of BENCHMARKS.md (ignored: run it with
/// `cargo test --test all merge_of_1000_shard_states -- --ignored --nocapture`):
/// 1000 simulated shard states of a 10^9-sample study of the README's
/// gastrocnemius model (real histogram edges and shapes from a run of 2000
/// muscles, counts scaled to each shard's 10^6 muscles, a Spearman
/// subsample of 100 per shard), merged by `hillbatch merge`; prints the
/// wall time, the merge's peak resident memory and the state sizes.
#[test]
#[ignore]
fn merge_of_1000_shard_states_of_a_1e9_study() {
    use hillbatch::montecarlo::{self, Engine, RunOptions, Study};
    let (shards, n) = (1000u64, 1_000_000_000u64);
    let study = Study::from_file(example("gastrocnemius_mc.toml"))
        .unwrap()
        .with_samples(n);
    let mut e = Engine::Host(Box::new(hillbatch::backend::cpu::CpuBackend::<f32>::new()));
    let m = 2000u64;
    let t = montecarlo::run(
        &study,
        &mut e,
        &RunOptions {
            range: Some((0, m)),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(t.n_ok, m, "the template must be all valid");
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = 0u64;
    let t0 = Instant::now();
    let mut args: Vec<String> = vec!["merge".into()];
    for k in 0..shards {
        let (lo, hi) = shard::shard_range(k, shards, n);
        let size = hi - lo;
        let f = size / m; // 500
        let mut a = t.clone();
        a.ranges = vec![(lo, hi)];
        a.span = (lo, hi);
        a.n_ok = size;
        let scale = |mo: &mut hillbatch::montecarlo::stats::Moments| {
            mo.m2 *= size as f64 / mo.n.max(1) as f64;
            mo.n = size;
        };
        a.traj.iter_mut().flatten().for_each(scale);
        a.summary.iter_mut().for_each(scale);
        a.param_moments.iter_mut().for_each(scale);
        a.co.n = size;
        for h in a
            .traj_hist
            .iter_mut()
            .flatten()
            .chain(a.summary_hist.iter_mut())
        {
            h.counts.iter_mut().for_each(|c| *c *= f);
        }
        // 100 rows per shard (10^5 of 10^9), pseudo-random values
        let d = t.params.len() + 4;
        a.sub = (0..100u64)
            .map(|j| {
                let i = lo + j * (size / 100);
                let row = (0..d as u64)
                    .map(|c| {
                        let h = hillbatch::montecarlo::sample::splitmix64(i ^ (c << 40));
                        (h >> 11) as f64 / (1u64 << 53) as f64
                    })
                    .collect();
                (i, row)
            })
            .collect();
        a.checksum = t.checksum.wrapping_mul(k + 1);
        let d = dir.path().join(format!("shard_{k:04}"));
        std::fs::create_dir(&d).unwrap();
        let p = d.join(shard::STATE_FILE);
        shard::save_state(&p, &a).unwrap();
        bytes += std::fs::metadata(&p).unwrap().len();
        args.push(p.display().to_string());
    }
    let write_s = t0.elapsed().as_secs_f64();
    let merged = dir.path().join("merged");
    args.extend(["--out".into(), merged.display().to_string()]);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let t0 = Instant::now();
    let o = out(&argv);
    let merge_s = t0.elapsed().as_secs_f64();
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    let a = shard::load_state(&merged).unwrap();
    assert_eq!((a.n_done(), a.n_ok, a.ranges.len()), (n, n, 1));
    assert_eq!(a.sub.len(), 100 * shards as usize);
    let merged_bytes = std::fs::metadata(merged.join(shard::STATE_FILE))
        .unwrap()
        .len();
    println!(
        "merge bench: {shards} shard states of a {n}-sample study ({} records x {} channels, {} bins): \
         {:.1} MB of states ({:.0} kB each, written in {write_s:.1} s), merged state {:.1} MB; \
         `hillbatch merge` wall {merge_s:.2} s",
        t.times.len(),
        t.channels.len(),
        t.settings.bins,
        bytes as f64 / 1e6,
        bytes as f64 / 1e3 / shards as f64,
        merged_bytes as f64 / 1e6
    );
    for l in err
        .lines()
        .filter(|l| l.contains("merged") || l.contains("peak"))
    {
        println!("merge bench: {l}");
    }
}

/// SIGTERM (what Slurm sends at wall-time and on preemption) and SIGHUP
/// during a study held at a chunk boundary act as Ctrl-C: the study stops
/// after the chunk, writes its state, exits 128 + the signal (143, 129), and
/// --resume gives the uninterrupted run's counts, quantiles and histograms
/// exactly.
#[test]
fn sigterm_stops_a_study_resumably_like_ctrl_c() {
    let chunk = ["--chunk", "1000"];
    interrupt_then_resume_by("cpu-f64", "3000", &chunk, "-TERM", 143);
    interrupt_then_resume_by("cpu-f64", "3000", &chunk, "-HUP", 129);
}

/// SIGTERM and SIGHUP while a run's output is being written remove the
/// temporaries, keep the old result, and exit 128 + the signal number.
#[test]
fn sigterm_and_sighup_during_a_write_leave_no_partial_output() {
    kill_while_writing("-TERM");
    kill_while_writing("-HUP");
}
