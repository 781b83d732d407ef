//! The hostile-input suite (issue 28, item 6): a table of bad inputs across
//! `run`, `montecarlo`, `merge`, `import`, `curves` and `plot`. Each case
//! states the exit status it must end with and the fragments its message
//! must (and must not) hold. Every case runs twice through the CLI binary:
//! under an address-space limit of 4 000 000 KiB (`ulimit -v 4000000`) and
//! without one; the peak resident memory of each process is the `VmHWM` it
//! reports at exit (`HILLBATCH_REPORT_PEAK=1`: `wait4`'s `ru_maxrss` would
//! also count the test process' image the child is forked from). A case passes when it ends with its status and message, within
//! 1 GiB, without a panic, an abort (a signal) or an exit 0. The count of
//! cases per verdict is printed for both runs.
//!
//! The classes follow the issue: unbounded reads and allocations, states
//! outside their range, study integrity (resume, one output, inputs as
//! outputs), and the ordinary bad input of every command. The failures the
//! issue names are tagged `issue:` in the table; [`tagged_failures`] checks
//! that each has a case. (Signals are tested in `robust.rs`, Python in
//! `python/tests/test_hostile.py`.)

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// `ulimit -v 4000000` (KiB).
const AS_LIMIT_KIB: u64 = 4_000_000;
/// The most resident memory a case may take.
const RSS_LIMIT_KIB: i64 = 1 << 20;
/// A case that runs longer is killed and counted as hung.
const HANG_LIMIT: Duration = Duration::from_secs(120);

/// One bad input.
struct Case {
    class: &'static str,
    name: String,
    args: Vec<String>,
    status: i32,
    /// Fragments the output must hold (stderr and stdout).
    want: Vec<String>,
    /// Fragments it must not hold.
    refuse: Vec<String>,
    /// One of the failures the issue describes.
    issue: Option<&'static str>,
}

fn case(class: &'static str, name: &str, args: &[&str], status: i32, want: &[&str]) -> Case {
    Case {
        class,
        name: name.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
        status,
        want: want.iter().map(|s| s.to_string()).collect(),
        refuse: vec![],
        issue: None,
    }
}

impl Case {
    fn issue(mut self, what: &'static str) -> Case {
        self.issue = Some(what);
        self
    }
    fn refusing(mut self, not: &[&str]) -> Case {
        self.refuse = not.iter().map(|s| s.to_string()).collect();
        self
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Verdict {
    AsStated,
    WrongMessage,
    WrongStatus,
    ExitZeroOnFailure,
    Panic,
    Signal,
    OverMemory,
    /// The process did not report its peak memory.
    Unmeasured,
    Hung,
}

struct Outcome {
    code: Option<i32>,
    signal: Option<i32>,
    /// The peak the CLI reported (`None`: it did not say).
    max_rss_kib: Option<i64>,
    text: String,
    hung: bool,
}

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_hillbatch")
}

/// Runs the CLI in `dir` with `args`, under the address-space limit if
/// `limit`, and returns how it ended and its peak resident memory.
fn run_cli(dir: &Path, args: &[String], limit: bool) -> Outcome {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(bin());
    c.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .env("XDG_RUNTIME_DIR", dir.join("xdg"))
        // the CLI reports its own peak (VmHWM) at exit: wait4's ru_maxrss
        // would count the test process' image, which the child is forked
        // from, as well
        .env("HILLBATCH_REPORT_PEAK", "1")
        .env_remove("RUST_BACKTRACE");
    if limit {
        // SAFETY: setrlimit is async-signal-safe; nothing else runs here
        unsafe {
            c.pre_exec(|| {
                let b = (AS_LIMIT_KIB * 1024) as libc::rlim_t;
                let lim = libc::rlimit {
                    rlim_cur: b,
                    rlim_max: b,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    let mut child = c.spawn().expect("the hillbatch binary starts");
    let pid = child.id() as libc::pid_t;
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ro = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let re = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let done = Arc::new(AtomicBool::new(false));
    let hung = Arc::new(AtomicBool::new(false));
    let watchdog = {
        let (done, hung) = (done.clone(), hung.clone());
        std::thread::spawn(move || {
            let t0 = Instant::now();
            while !done.load(Ordering::SeqCst) {
                if t0.elapsed() > HANG_LIMIT {
                    hung.store(true, Ordering::SeqCst);
                    // SAFETY: the child is not reaped yet (done is unset)
                    unsafe { libc::kill(pid, libc::SIGKILL) };
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    let mut status: libc::c_int = 0;
    // SAFETY: zeroed rusage is a valid out-parameter
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = loop {
        // SAFETY: waits for our own child, fills status and ru
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
        if r == -1 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
            continue;
        }
        break r;
    };
    done.store(true, Ordering::SeqCst);
    let _ = watchdog.join();
    assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
    // the child is reaped: std's handle must not wait for it again
    std::mem::forget(child);
    let out = ro.join().unwrap();
    let err = re.join().unwrap();
    let (code, signal) = if libc::WIFEXITED(status) {
        (Some(libc::WEXITSTATUS(status)), None)
    } else if libc::WIFSIGNALED(status) {
        (None, Some(libc::WTERMSIG(status)))
    } else {
        (None, None)
    };
    let text = String::from_utf8_lossy(&err).into_owned() + &String::from_utf8_lossy(&out);
    let max_rss_kib = text
        .lines()
        .find_map(|l| l.strip_prefix("hillbatch peak resident: "))
        .and_then(|v| v.strip_suffix(" KiB"))
        .and_then(|v| v.parse().ok());
    Outcome {
        code,
        signal,
        max_rss_kib,
        text,
        hung: hung.load(Ordering::SeqCst),
    }
}

fn verdict(c: &Case, o: &Outcome) -> Verdict {
    if o.hung {
        Verdict::Hung
    } else if o.signal.is_some() {
        Verdict::Signal
    } else if o.max_rss_kib.is_none() {
        Verdict::Unmeasured
    } else if o.max_rss_kib > Some(RSS_LIMIT_KIB) {
        Verdict::OverMemory
    } else if o.code == Some(101) || o.text.contains("panicked at") {
        Verdict::Panic
    } else if o.code == Some(0) && c.status != 0 {
        Verdict::ExitZeroOnFailure
    } else if o.code != Some(c.status) {
        Verdict::WrongStatus
    } else if !c.want.iter().all(|w| o.text.contains(w.as_str()))
        || c.refuse.iter().any(|w| o.text.contains(w.as_str()))
    {
        Verdict::WrongMessage
    } else {
        Verdict::AsStated
    }
}

// ---------------------------------------------------------------- fixtures

const RUN: &str = r#"model = "martins1998"
muscles = 2
[protocol]
duration = 0.01
dt = 0.001
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.excitation]
kind = "constant"
value = 0.5
[protocol.record]
channels = ["force"]
every = 1
"#;

const STUDY: &str = r#"model = "martins1998"
[params]
F0 = 1600.0
[protocol]
duration = 0.02
dt = 0.001
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.excitation]
kind = "pulse"
low = 0.0
high = 1.0
t_on = 0.002
t_off = 0.01
[protocol.record]
channels = ["force"]
every = 2
[montecarlo]
samples = 40
seed = 7
#MC#
[distributions]
F0 = { dist = "normal", rel_sd = 0.1 }
tau_rise = { dist = "lognormal", sigma = 0.2 }
#DIST#
"#;

/// A spec for `model` with `extra` appended (TOML tables or top-level keys
/// placed first).
fn model_spec(model: &str, top: &str, tables: &str) -> String {
    format!(
        "model = \"{model}\"\nmuscles = 2\n{top}\n{tables}\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nkind = \"constant\"\nvalue = 1.0\nrelative = true\n\
         [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n"
    )
}

/// `RUN` with `from` replaced by `to`.
fn run_with(from: &str, to: &str) -> String {
    assert!(RUN.contains(from), "RUN lacks {from:?}");
    RUN.replacen(from, to, 1)
}

/// `STUDY` with lines added to `[montecarlo]` and `[distributions]`.
fn study_with(mc: &str, dist: &str) -> String {
    STUDY.replace("#MC#", mc).replace("#DIST#", dist)
}

struct Fixtures {
    dir: tempfile::TempDir,
}

impl Fixtures {
    fn path(&self) -> &Path {
        self.dir.path()
    }
    fn write(&self, name: &str, text: &str) {
        std::fs::write(self.path().join(name), text).unwrap();
    }
    fn cli_ok(&self, args: &[&str]) {
        let o = Command::new(bin())
            .args(args)
            .current_dir(self.path())
            .env("XDG_RUNTIME_DIR", self.path().join("xdg"))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "fixture `hillbatch {}`: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn fixtures() -> Fixtures {
    let f = Fixtures {
        dir: tempfile::tempdir().unwrap(),
    };
    let d = f.path();
    std::fs::create_dir_all(d.join("xdg")).unwrap();
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(d.join("xdg"), std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    f.write("good.toml", RUN);
    // a valid spec whose name is an output's: `--out` may not be it
    f.write("spec.csv", RUN);
    f.write("spec.png", RUN);
    f.write("study.toml", &study_with("", ""));
    f.write(
        "study_lhs.toml",
        &study_with("sampling = \"latin-hypercube\"", ""),
    );
    f.write(
        "study_other.toml",
        &study_with("", "").replace("t_off = 0.01", "t_off = 0.012"),
    );
    // states: two shards, a whole study, another seed, another spec
    let base = ["montecarlo", "study.toml", "--backend", "cpu-f64"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> { [&base[..], extra].concat() };
    f.cli_ok(&with(&["--shard", "0/2", "--out", "s0"]));
    f.cli_ok(&with(&["--shard", "1/2", "--out", "s1"]));
    f.cli_ok(&with(&["--out", "full"]));
    f.cli_ok(&with(&["--seed", "9", "--shard", "1/2", "--out", "seed9"]));
    f.cli_ok(&[
        "montecarlo",
        "study_other.toml",
        "--backend",
        "cpu-f64",
        "--shard",
        "1/2",
        "--out",
        "other",
    ]);
    let state = std::fs::read(d.join("s0/state.bin")).unwrap();
    std::fs::write(d.join("truncated.bin"), &state[..state.len() / 2]).unwrap();
    let mut flipped = state.clone();
    let k = flipped.len() / 3;
    flipped[k] ^= 0x10;
    std::fs::write(d.join("flipped.bin"), &flipped).unwrap();
    std::fs::write(d.join("empty.bin"), b"").unwrap();
    std::fs::write(
        d.join("foreign.bin"),
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    std::fs::create_dir_all(d.join("nostate")).unwrap();
    // a sparse file over the 256 MiB text limit (no disk used)
    std::fs::File::create(d.join("huge.toml"))
        .unwrap()
        .set_len(hillbatch::error::MAX_TEXT_BYTES + 1)
        .unwrap();
    let fifo = Command::new("mkfifo")
        .arg(d.join("spec.fifo"))
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(fifo, "mkfifo is needed for the FIFO cases");
    // models to import, good and bad
    let osim = std::fs::read_to_string(repo("examples/arm26.osim")).unwrap();
    f.write("arm26.osim", &osim);
    f.write("truncated.osim", &osim[..osim.len() / 2]);
    f.write("empty.osim", "");
    f.write(
        "dtd.osim",
        &format!(
            "<?xml version=\"1.0\"?>\n<!DOCTYPE OpenSimDocument [<!ENTITY big \"xxxxxxxxxxxxxxxx\">]>\n{}",
            osim.split_once("?>").map(|x| x.1).unwrap_or(&osim)
        ),
    );
    f.write(
        "wrong_root.xml",
        "<?xml version=\"1.0\"?>\n<Nothing><a/></Nothing>\n",
    );
    let first = |tag: &str, to: &str| {
        let open = format!("<{tag}>");
        let close = format!("</{tag}>");
        let a = osim
            .find(&open)
            .unwrap_or_else(|| panic!("arm26.osim has no {tag}"))
            + open.len();
        let b = a + osim[a..].find(&close).unwrap();
        format!("{}{to}{}", &osim[..a], &osim[b..])
    };
    f.write("negative_force.osim", &first("max_isometric_force", "-1"));
    f.write("nan_fiber.osim", &first("optimal_fiber_length", "NaN"));
    f.write("zero_slack.osim", &first("tendon_slack_length", "0"));
    let mj = std::fs::read_to_string(repo("tests/data/myoarm/myoarm.xml")).unwrap();
    let assets = std::fs::read_to_string(repo("tests/data/myoarm/myoarm_assets.xml")).unwrap();
    f.write("myoarm.xml", &mj);
    f.write("myoarm_assets.xml", &assets);
    std::fs::create_dir_all(d.join("mj_missing")).unwrap();
    f.write("mj_missing/myoarm.xml", &mj);
    std::fs::create_dir_all(d.join("mj_dtd")).unwrap();
    f.write(
        "mj_dtd/model.xml",
        "<?xml version=\"1.0\"?>\n<!DOCTYPE mujoco [<!ENTITY x \"y\">]>\n<mujoco model=\"m\"><worldbody/></mujoco>\n",
    );
    f.write("compiled_bad.json", "{ this is not json");
    // storage files and osim-driven specs
    f.write(
        "trial_dev.toml",
        "[osim]\nfile = \"arm26.osim\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nsto = \"/dev/zero\"\n[protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
    );
    f.write(
        "osim_dev.toml",
        "[osim]\nfile = \"/dev/zero\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nkind = \"constant\"\nvalue = 0.3\n[protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
    );
    f.write(
        "trial_bad_sto.toml",
        "[osim]\nfile = \"arm26.osim\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nsto = \"bad.sto\"\n[protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n",
    );
    f.write(
        "bad.sto",
        "name=bad\nendheader\ntime\tTRIlong\n0\tnot-a-number\n",
    );
    f
}

// ---------------------------------------------------------------- the table

fn s(v: &str) -> String {
    v.to_string()
}

fn cases(f: &Fixtures) -> Vec<Case> {
    let mut v: Vec<Case> = Vec::new();
    let spec = |name: &str, text: String| {
        let file = format!("{name}.toml");
        f.write(&file, &text);
        file
    };

    // --- unbounded reads and allocations
    for (what, file) in [
        ("is a device", "/dev/zero"),
        ("is a directory", "."),
        ("is a FIFO", "spec.fifo"),
    ] {
        v.push(
            case(
                "bounded",
                &format!("run {file}"),
                &["run", file],
                1,
                &[what],
            )
            .issue("a device file read as a spec grew to 23 GB"),
        );
        v.push(case(
            "bounded",
            &format!("montecarlo {file}"),
            &["montecarlo", file, "--out", "mc_dev"],
            1,
            &[what],
        ));
        v.push(case(
            "bounded",
            &format!("plot {file}"),
            &["plot", file, "--channel", "force", "--out", "p.png"],
            1,
            &[what],
        ));
        v.push(case(
            "bounded",
            &format!("import {file}"),
            &["import", file],
            1,
            &[what],
        ));
    }
    v.push(case(
        "bounded",
        "merge /dev/zero",
        &["merge", "/dev/zero", "--out", "m_dev"],
        1,
        &["/dev/zero", "is a device"],
    ));
    v.push(case(
        "bounded",
        "merge a FIFO",
        &["merge", "spec.fifo", "--out", "m_dev"],
        1,
        &["is a FIFO"],
    ));
    v.push(case(
        "bounded",
        "run a 256 MiB + 1 spec",
        &["run", "huge.toml"],
        1,
        &["huge.toml", "256 MiB"],
    ));
    v.push(case(
        "bounded",
        "montecarlo a 256 MiB + 1 study",
        &["montecarlo", "huge.toml", "--out", "mc_huge"],
        1,
        &["huge.toml", "256 MiB"],
    ));
    v.push(case(
        "bounded",
        "an .osim include that is a device",
        &["run", "osim_dev.toml"],
        1,
        &["/dev/zero", "is a device"],
    ));
    v.push(case(
        "bounded",
        "a .sto path that is a device",
        &["run", "trial_dev.toml"],
        1,
        &["/dev/zero", "is a device"],
    ));
    v.push(case(
        "bounded",
        "--compiled that is a device",
        &["import", "myoarm.xml", "--compiled", "/dev/zero"],
        1,
        &["is a device"],
    ));
    for pts in ["100000000000", "10000001", "18446744073709551615"] {
        v.push(
            case(
                "bounded",
                &format!("curves --points {pts}"),
                &[
                    "curves",
                    "--model",
                    "martins1998",
                    "--curve",
                    "active-force-length",
                    "--from",
                    "0",
                    "--to",
                    "2",
                    "--points",
                    pts,
                ],
                1,
                &["--points", "10000000"],
            )
            .issue("curves with a huge --points aborted in the allocator"),
        );
    }
    let f1 = spec(
        "muscles_1e12",
        run_with("muscles = 2", "muscles = 1000000000000"),
    );
    v.push(case(
        "bounded",
        "1e12 muscles",
        &["run", &f1],
        1,
        &["`muscles`", "limit"],
    ));
    let f1 = spec(
        "tiny_dt_recorded",
        run_with("duration = 0.01\ndt = 0.001", "duration = 1.0\ndt = 1e-9"),
    );
    v.push(
        case(
            "bounded",
            "tiny dt, recorded",
            &["run", &f1],
            1,
            &["`protocol.dt`", "steps"],
        )
        .refusing(&["`muscles`"])
        .issue("a tiny dt blamed `muscles` for the memory"),
    );
    let f1 = spec(
        "tiny_dt",
        run_with("duration = 0.01\ndt = 0.001", "duration = 1.0\ndt = 1e-7"),
    );
    v.push(
        case(
            "bounded",
            "tiny dt",
            &["run", &f1],
            1,
            &["`protocol.dt`", "steps"],
        )
        .refusing(&["`muscles`"]),
    );
    let f1 = spec(
        "tiny_dt_1e-12",
        run_with("duration = 0.01\ndt = 0.001", "duration = 10.0\ndt = 1e-12"),
    );
    v.push(case(
        "bounded",
        "dt 1e-12",
        &["run", &f1],
        1,
        &["`protocol.dt`", "steps"],
    ));
    let f1 = spec(
        "mc_tiny_dt",
        study_with("", "").replace("duration = 0.02\ndt = 0.001", "duration = 1.0\ndt = 1e-9"),
    );
    v.push(case(
        "bounded",
        "montecarlo tiny dt",
        &[
            "montecarlo",
            &f1,
            "--out",
            "mc_tiny",
            "--backend",
            "cpu-f64",
        ],
        1,
        &["`protocol.dt`", "steps"],
    ));
    let f1 = spec(
        "mc_samples_huge",
        study_with("", "").replace("samples = 40", "samples = 18446744073709551615"),
    );
    v.push(case(
        "bounded",
        "montecarlo samples = 2^64 - 1",
        &[
            "montecarlo",
            &f1,
            "--out",
            "mc_huge_n",
            "--backend",
            "cpu-f64",
        ],
        1,
        &["samples"],
    ));
    v.push(case(
        "bounded",
        "montecarlo bins = 1e9",
        &[
            "montecarlo",
            &spec("mc_bins_huge", study_with("bins = 1000000000", "")),
            "--out",
            "mc_bins",
        ],
        1,
        &["montecarlo.bins"],
    ));
    v.push(case(
        "bounded",
        "montecarlo subsample = 1e12",
        &[
            "montecarlo",
            &spec("mc_sub_huge", study_with("subsample = 1000000000000", "")),
            "--out",
            "mc_sub",
        ],
        1,
        &["montecarlo.subsample"],
    ));
    v.push(case(
        "bounded",
        "montecarlo pilot = 1e12",
        &[
            "montecarlo",
            &spec("mc_pilot_huge", study_with("pilot = 1000000000000", "")),
            "--out",
            "mc_pilot",
        ],
        1,
        &["montecarlo.pilot"],
    ));

    // --- states outside their declared range, every model
    for id in hillbatch::model::MODEL_IDS {
        let model: hillbatch::ModelId = id.parse().unwrap();
        let info = model.info();
        for st in info.states {
            let mut bad: Vec<(String, &str)> = vec![(s("nan"), "must be finite")];
            if st.min.is_finite() {
                bad.push((format!("{}", st.min - 0.5 - st.min.abs()), "valid range"));
            }
            if st.max.is_finite() {
                bad.push((format!("{}", st.max + 0.5 + st.max.abs()), "valid range"));
            }
            for (k, (val, _)) in bad.iter().enumerate() {
                // every other state at a valid value
                let mut init = format!("[initial_state]\n{} = {val}\n", st.name);
                for o in info.states.iter().filter(|o| o.name != st.name) {
                    let ok = match (o.min.is_finite(), o.max.is_finite()) {
                        (true, true) => 0.5 * (o.min + o.max),
                        (true, false) => o.min + 0.1,
                        (false, true) => o.max - 0.1,
                        (false, false) => 0.1,
                    };
                    init.push_str(&format!("{} = {ok}\n", o.name));
                }
                let file = spec(
                    &format!("state_{id}_{}_{k}", st.name),
                    model_spec(id, "", &init),
                );
                let mut c = case(
                    "states",
                    &format!("{id}: initial_state.{} = {val}", st.name),
                    &["run", &file, "--backend", "cpu-f64"],
                    1,
                    &["muscle 0", &format!("initial_state.{}", st.name)],
                );
                if *id == "thelen2003" && st.name == "a" && k > 0 {
                    c = c.issue("an activation outside [0, 1] ran with exit 0");
                }
                v.push(c);
            }
        }
    }

    // --- parameters outside their range, every model
    for id in hillbatch::model::MODEL_IDS {
        let model: hillbatch::ModelId = id.parse().unwrap();
        let info = model.info();
        let mut n = 0;
        for p in info.params.iter().filter(|p| p.min.is_finite()) {
            if n == 2 {
                break;
            }
            n += 1;
            let below = p.min - 1.0 - p.min.abs();
            for (k, val) in [format!("{below}"), s("nan"), s("-inf")].iter().enumerate() {
                if k > 0 && n > 1 {
                    continue;
                }
                let file = spec(
                    &format!("param_{id}_{}_{k}", p.name),
                    model_spec(id, "", &format!("[params]\n{} = {val}", p.name)),
                );
                v.push(case(
                    "spec",
                    &format!("{id}: params.{} = {val}", p.name),
                    &["run", &file, "--backend", "cpu-f64"],
                    1,
                    &["muscle 0", &format!("`{}`", p.name)],
                ));
            }
        }
        let file = spec(
            &format!("param_{id}_unknown"),
            model_spec(id, "", "[params]\nnot_a_param = 1.0"),
        );
        v.push(case(
            "spec",
            &format!("{id}: unknown parameter"),
            &["run", &file],
            1,
            &["not_a_param"],
        ));
    }

    // --- the spec's other fields
    for (name, from, to, want) in [
        ("muscles = 0", "muscles = 2", "muscles = 0", "`muscles`"),
        ("muscles = -3", "muscles = 2", "muscles = -3", "`muscles`"),
        ("muscles = 1.5", "muscles = 2", "muscles = 1.5", "`muscles`"),
        (
            "muscles = \"two\"",
            "muscles = 2",
            "muscles = \"two\"",
            "`muscles`",
        ),
        ("no muscles", "muscles = 2\n", "", "`muscles`"),
        ("unknown model", "martins1998", "martins1999", "martins1999"),
        ("dt = 0", "dt = 0.001", "dt = 0.0", "protocol.dt"),
        ("dt = -1", "dt = 0.001", "dt = -1.0", "protocol.dt"),
        ("dt = nan", "dt = 0.001", "dt = nan", "protocol.dt"),
        ("dt = inf", "dt = 0.001", "dt = inf", "protocol.dt"),
        (
            "duration = 0",
            "duration = 0.01",
            "duration = 0.0",
            "protocol.duration",
        ),
        (
            "duration = -1",
            "duration = 0.01",
            "duration = -1.0",
            "protocol.duration",
        ),
        (
            "duration not whole steps",
            "duration = 0.01",
            "duration = 0.0105",
            "protocol.duration",
        ),
        (
            "excitation 1.5",
            "value = 0.5",
            "value = 1.5",
            "protocol.excitation",
        ),
        (
            "excitation nan",
            "value = 0.5",
            "value = nan",
            "protocol.excitation.value",
        ),
        (
            "excitation -0.1",
            "value = 0.5",
            "value = -0.1",
            "protocol.excitation",
        ),
        (
            "length kind",
            "kind = \"constant\"\nvalue = 1.0",
            "kind = \"wobble\"\nvalue = 1.0",
            "wobble",
        ),
        (
            "length nan",
            "value = 1.0",
            "value = nan",
            "protocol.length",
        ),
        (
            "length -1",
            "value = 1.0",
            "value = -1.0",
            "protocol.length",
        ),
        ("record every 0", "every = 1", "every = 0", "every"),
        (
            "record unknown channel",
            "channels = [\"force\"]",
            "channels = [\"torque\"]",
            "torque",
        ),
        (
            "record channels a number",
            "channels = [\"force\"]",
            "channels = 3",
            "channels",
        ),
        (
            "unknown top-level key",
            "muscles = 2",
            "muscles = 2\nmucles = 2",
            "mucles",
        ),
        (
            "unknown protocol key",
            "dt = 0.001",
            "dt = 0.001\nsteps = 10",
            "steps",
        ),
        (
            "substeps 0",
            "dt = 0.001",
            "dt = 0.001\nsubsteps = 0",
            "protocol.substeps",
        ),
        (
            "substeps 1e6",
            "dt = 0.001",
            "dt = 0.001\nsubsteps = 1000000",
            "protocol.substeps",
        ),
        (
            "unknown integrator",
            "dt = 0.001",
            "dt = 0.001\nintegrator = \"euler2\"",
            "euler2",
        ),
        (
            "params array too short",
            "muscles = 2",
            "muscles = 2\n[params]\nF0 = [1000.0]",
            "F0",
        ),
        (
            "params a string",
            "muscles = 2",
            "muscles = 2\n[params]\nF0 = \"big\"",
            "F0",
        ),
        (
            "params a NaN in an array",
            "muscles = 2",
            "muscles = 2\n[params]\nF0 = [1000.0, nan]",
            "muscle 1",
        ),
        (
            "unknown preset",
            "muscles = 2",
            "muscles = 2\npreset = \"frog\"",
            "frog",
        ),
        (
            "unknown initial state",
            "muscles = 2",
            "muscles = 2\n[initial_state]\nl_tendon = 0.1",
            "l_tendon",
        ),
        ("TOML syntax", "muscles = 2", "muscles = = 2", "TOML"),
        (
            "duplicate key",
            "muscles = 2",
            "muscles = 2\nmuscles = 3",
            "muscles",
        ),
    ] {
        let file = spec(&format!("field_{}", v.len()), run_with(from, to));
        v.push(case(
            "spec",
            name,
            &["run", &file, "--backend", "cpu-f64"],
            1,
            &[want],
        ));
    }
    v.push(case(
        "spec",
        "not UTF-8",
        &["run", "foreign.bin"],
        1,
        &["foreign.bin"],
    ));
    v.push(case(
        "spec",
        "a missing spec",
        &["run", "missing.toml"],
        1,
        &["missing.toml"],
    ));
    v.push(case(
        "spec",
        "a bad .sto",
        &["run", "trial_bad_sto.toml"],
        1,
        &["bad.sto"],
    ));

    // --- run's own arguments
    v.push(case("run", "no spec", &["run"], 2, &["SPEC"]));
    v.push(case(
        "run",
        "unknown backend",
        &["run", "good.toml", "--backend", "tpu"],
        2,
        &["tpu"],
    ));
    v.push(case(
        "run",
        "--out .txt",
        &["run", "good.toml", "--out", "r.txt"],
        1,
        &[".csv, .npy or .npz"],
    ));
    v.push(case(
        "run",
        "--out a directory",
        &["run", "good.toml", "--out", "s0"],
        1,
        &["--out"],
    ));
    v.push(
        case(
            "integrity",
            "run --out the spec",
            &["run", "spec.csv", "--out", "spec.csv"],
            1,
            &["--out", "is an input"],
        )
        .issue("--out could name the spec itself, overwritten with results"),
    );
    v.push(case(
        "run",
        "--out under a file",
        &["run", "good.toml", "--out", "good.toml/r.csv"],
        1,
        &["--out"],
    ));
    v.push(case(
        "run",
        "unknown flag",
        &["run", "good.toml", "--fast"],
        2,
        &["--fast"],
    ));

    // --- montecarlo settings, each out of range
    for (name, mc, dist, want) in [
        ("samples = 0", "", "", "montecarlo.samples"),
        ("seed = -1", "", "", "montecarlo.seed"),
        ("bins = 1", "bins = 1", "", "montecarlo.bins"),
        (
            "quantiles 1.5",
            "quantiles = [0.5, 1.5]",
            "",
            "montecarlo.quantiles",
        ),
        (
            "quantiles 0",
            "quantiles = [0.0]",
            "",
            "montecarlo.quantiles",
        ),
        (
            "quantiles nan",
            "quantiles = [nan]",
            "",
            "montecarlo.quantiles",
        ),
        ("chunk = 0", "chunk = 0", "", "montecarlo.chunk"),
        ("pilot = 0", "pilot = 0", "", "montecarlo.pilot"),
        ("subsample = 2", "subsample = 2", "", "montecarlo.subsample"),
        (
            "sampling halton",
            "sampling = \"halton\"",
            "",
            "montecarlo.sampling",
        ),
        (
            "invalid drop",
            "invalid = \"drop\"",
            "",
            "montecarlo.invalid",
        ),
        ("unknown key", "samplez = 3", "", "samplez"),
        (
            "correlation not PD",
            "correlation = { params = [\"F0\", \"tau_rise\"], matrix = [[1.0, 1.5], [1.5, 1.0]] }",
            "",
            "correlation",
        ),
        (
            "correlation unknown",
            "correlation = { params = [\"F0\", \"nope\"], matrix = [[1.0, 0.1], [0.1, 1.0]] }",
            "",
            "nope",
        ),
        (
            "correlation shape",
            "correlation = { params = [\"F0\", \"tau_rise\"], matrix = [[1.0]] }",
            "",
            "correlation",
        ),
        (
            "sobol bootstrap 1",
            "[montecarlo.sobol]\nbootstrap = 1",
            "",
            "montecarlo.sobol.bootstrap",
        ),
        (
            "sobol confidence 1.5",
            "[montecarlo.sobol]\nconfidence = 1.5",
            "",
            "confidence",
        ),
        (
            "sobol with resample",
            "invalid = \"resample\"\n[montecarlo.sobol]",
            "",
            "resample",
        ),
        (
            "dist unknown param",
            "",
            "nope = { dist = \"uniform\", rel = 0.1 }",
            "nope",
        ),
        (
            "dist unknown kind",
            "",
            "L0 = { dist = \"cauchy\", rel = 0.1 }",
            "cauchy",
        ),
        (
            "dist negative sd",
            "",
            "L0 = { dist = \"normal\", rel_sd = -0.1 }",
            "L0",
        ),
        (
            "dist nan sigma",
            "",
            "L0 = { dist = \"lognormal\", sigma = nan }",
            "L0",
        ),
        (
            "dist min > max",
            "",
            "L0 = { dist = \"uniform\", min = 0.2, max = 0.1 }",
            "L0",
        ),
        ("dist a string", "", "L0 = \"wide\"", "L0"),
    ] {
        let mut text = study_with(mc, dist);
        if name == "samples = 0" {
            text = text.replace("samples = 40", "samples = 0");
        }
        if name == "seed = -1" {
            text = text.replace("seed = 7", "seed = -1");
        }
        let file = spec(&format!("mc_{}", v.len()), text);
        let c = case(
            "montecarlo",
            name,
            &[
                "montecarlo",
                &file,
                "--backend",
                "cpu-f64",
                "--out",
                "mc_bad",
            ],
            1,
            &[want],
        );
        v.push(c);
    }
    v.push(case(
        "montecarlo",
        "no [montecarlo]",
        &["montecarlo", "good.toml", "--out", "mc_bad"],
        1,
        &["montecarlo"],
    ));
    v.push(
        case(
            "montecarlo",
            "subsample = 0",
            &[
                "montecarlo",
                &spec("mc_sub0", study_with("subsample = 0", "")),
                "--out",
                "mc_bad",
            ],
            1,
            &["montecarlo.subsample", ">= 3"],
        )
        .issue("subsample = 0 gave NaN Spearman values"),
    );
    for (name, extra, status, want) in [
        ("--samples 0", &["--samples", "0"][..], 1, "samples"),
        ("--chunk 0", &["--chunk", "0"][..], 1, "--chunk"),
        ("--shard 2/2", &["--shard", "2/2"][..], 1, "--shard"),
        ("--shard x", &["--shard", "x"][..], 1, "--shard"),
        ("--shard 0/0", &["--shard", "0/0"][..], 1, "--shard"),
        ("--seed -1", &["--seed", "-1"][..], 2, "--seed"),
        ("--chunk -5", &["--chunk", "-5"][..], 2, "--chunk"),
        ("--samples abc", &["--samples", "abc"][..], 2, "--samples"),
        (
            "--resume with --shard",
            &["--resume", "s0", "--shard", "0/2"][..],
            2,
            "--shard",
        ),
        (
            "--out a file",
            &["--out", "good.toml"][..],
            1,
            "not a directory",
        ),
    ] {
        v.push(case(
            "montecarlo",
            name,
            &[
                &["montecarlo", "study.toml", "--backend", "cpu-f64"][..],
                extra,
            ]
            .concat(),
            status,
            &[want],
        ));
    }
    v.push(
        case(
            "integrity",
            "montecarlo --out the study file",
            &["montecarlo", "study.toml", "--out", "study.toml"],
            1,
            &["--out", "is an input"],
        )
        .issue("--out could name the spec itself, overwritten with results"),
    );

    // --- resume: the state is checked before anything, naming the field
    let resume = |extra: &[&str], spec_file: &str| -> Vec<String> {
        [
            &[
                "montecarlo",
                spec_file,
                "--backend",
                "cpu-f64",
                "--resume",
                "s0",
                "--out",
                "resumed",
            ][..],
            extra,
        ]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let rc = |name: &str, args: Vec<String>, want: &[&str], issue: Option<&'static str>| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut c = case("integrity", name, &a, 1, want).refusing(&["resuming"]);
        c.issue = issue;
        c
    };
    v.push(rc(
        "resume with another seed",
        resume(&["--seed", "9"], "study.toml"),
        &["--resume", "montecarlo.seed"],
        None,
    ));
    let mut c = rc(
        "resume with another N",
        resume(&["--samples", "80"], "study.toml"),
        &["--resume", "montecarlo.samples"],
        Some("a resume with another N blamed `shard` after printing \"resuming\""),
    );
    c.refuse.push(s("`shard`"));
    v.push(c);
    v.push(rc(
        "resume with another sampling",
        resume(&[], "study_lhs.toml"),
        &["--resume", "montecarlo.sampling"],
        None,
    ));
    v.push(rc(
        "resume with another spec",
        resume(&[], "study_other.toml"),
        &["--resume", "protocol"],
        None,
    ));
    let mut args = resume(&[], "study.toml");
    let k = args.iter().position(|a| a == "cpu-f64").unwrap();
    args[k] = s("cpu-f32");
    v.push(rc(
        "resume on another backend",
        args,
        &["--resume", "cpu-f64", "cpu-f32"],
        Some("--resume on another backend exited 0 with other quantiles"),
    ));
    for (name, state) in [
        ("resume a truncated state", "truncated.bin"),
        ("resume a flipped state", "flipped.bin"),
        ("resume an empty state", "empty.bin"),
        ("resume a foreign file", "foreign.bin"),
        ("resume a directory with no state", "nostate"),
        ("resume a missing directory", "missing_dir"),
        ("resume /dev/zero", "/dev/zero"),
    ] {
        v.push(case(
            "integrity",
            name,
            &[
                "montecarlo",
                "study.toml",
                "--backend",
                "cpu-f64",
                "--resume",
                state,
                "--out",
                "resumed",
            ],
            1,
            &[state],
        ));
    }

    // --- merge
    for (name, args, status, want) in [
        ("merge nothing", &["merge"][..], 2, "SHARDS"),
        (
            "merge a truncated state",
            &["merge", "truncated.bin", "--out", "m"][..],
            1,
            "truncated.bin",
        ),
        (
            "merge a flipped state",
            &["merge", "flipped.bin", "--out", "m"][..],
            1,
            "flipped.bin",
        ),
        (
            "merge an empty state",
            &["merge", "empty.bin", "--out", "m"][..],
            1,
            "empty.bin",
        ),
        (
            "merge a foreign file",
            &["merge", "foreign.bin", "--out", "m"][..],
            1,
            "foreign.bin",
        ),
        (
            "merge a spec as a state",
            &["merge", "good.toml", "--out", "m"][..],
            1,
            "good.toml",
        ),
        (
            "merge a missing file",
            &["merge", "missing.bin", "--out", "m"][..],
            1,
            "missing.bin",
        ),
        (
            "merge a directory with no state",
            &["merge", "nostate", "--out", "m"][..],
            1,
            "nostate",
        ),
        (
            "merge two seeds",
            &["merge", "s0", "seed9", "--out", "m"][..],
            1,
            "montecarlo.seed",
        ),
        (
            "merge two specs",
            &["merge", "s0", "other", "--out", "m"][..],
            1,
            "protocol",
        ),
        (
            "merge a shard twice",
            &["merge", "s0", "s0", "--out", "m"][..],
            1,
            "overlap",
        ),
        (
            "merge into a file",
            &["merge", "s0", "s1", "--out", "good.toml"][..],
            1,
            "not a directory",
        ),
        (
            "merge into an input shard",
            &["merge", "s0", "s1", "--out", "s0"][..],
            1,
            "is an input",
        ),
        (
            "merge into an input state's dir",
            &["merge", "s0/state.bin", "s1", "--out", "s1"][..],
            1,
            "is an input",
        ),
    ] {
        v.push(case("merge", name, args, status, &[want]));
    }

    // --- import
    for (name, args, want) in [
        (
            "import a missing file",
            &["import", "missing.osim"][..],
            "missing.osim",
        ),
        (
            "import an empty file",
            &["import", "empty.osim"][..],
            "empty.osim",
        ),
        (
            "import a truncated .osim",
            &["import", "truncated.osim"][..],
            "truncated.osim",
        ),
        ("import a DTD", &["import", "dtd.osim"][..], "DTD"),
        (
            "import an MJCF with a DTD",
            &["import", "mj_dtd/model.xml"][..],
            "DTD",
        ),
        (
            "import another XML",
            &["import", "wrong_root.xml"][..],
            "wrong_root.xml",
        ),
        (
            "import a negative force",
            &["import", "negative_force.osim"][..],
            "max_isometric_force",
        ),
        (
            "import a NaN fiber length",
            &["import", "nan_fiber.osim"][..],
            "optimal_fiber_length",
        ),
        (
            "import a zero slack length",
            &["import", "zero_slack.osim"][..],
            "tendon_slack_length",
        ),
        (
            "import binary garbage",
            &["import", "foreign.bin"][..],
            "foreign.bin",
        ),
        (
            "import an MJCF missing its include",
            &["import", "mj_missing/myoarm.xml"][..],
            "myoarm_assets.xml",
        ),
        (
            "import --compiled on an .osim",
            &["import", "arm26.osim", "--compiled", "compiled_bad.json"][..],
            "--compiled",
        ),
        (
            "import bad --compiled JSON",
            &["import", "myoarm.xml", "--compiled", "compiled_bad.json"][..],
            "compiled_bad.json",
        ),
        (
            "import --compiled missing",
            &["import", "myoarm.xml", "--compiled", "missing.json"][..],
            "missing.json",
        ),
    ] {
        v.push(case("import", name, args, 1, &[want]));
    }
    v.push(case("import", "import nothing", &["import"], 2, &["FILE"]));

    // --- curves
    let curves = |extra: &[&str]| -> Vec<String> {
        [
            &[
                "curves",
                "--model",
                "martins1998",
                "--curve",
                "active-force-length",
            ][..],
            extra,
        ]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    for (name, args, status, want) in [
        (
            "--points 0",
            curves(&["--from", "0", "--to", "2", "--points", "0"]),
            1,
            "--points",
        ),
        (
            "--points -1",
            curves(&["--from", "0", "--to", "2", "--points", "-1"]),
            2,
            "--points",
        ),
        (
            "--from nan",
            curves(&["--from", "nan", "--to", "2"]),
            1,
            "--from",
        ),
        (
            "--to inf",
            curves(&["--from", "0", "--to", "inf"]),
            1,
            "--to",
        ),
        ("no --from", curves(&["--to", "2"]), 2, "--from"),
        (
            "--set without =",
            curves(&["--from", "0", "--to", "2", "--set", "F0"]),
            1,
            "KEY=VALUE",
        ),
        (
            "--set not a number",
            curves(&["--from", "0", "--to", "2", "--set", "F0=big"]),
            1,
            "big",
        ),
        (
            "--set out of range",
            curves(&["--from", "0", "--to", "2", "--set", "F0=-1"]),
            1,
            "F0",
        ),
        (
            "--set unknown",
            curves(&["--from", "0", "--to", "2", "--set", "nope=1"]),
            1,
            "nope",
        ),
        (
            "unknown curve",
            vec![
                s("curves"),
                s("--model"),
                s("martins1998"),
                s("--curve"),
                s("fl"),
                s("--from"),
                s("0"),
                s("--to"),
                s("1"),
            ],
            1,
            "active-force-length",
        ),
        (
            "unknown model",
            vec![
                s("curves"),
                s("--model"),
                s("frog"),
                s("--curve"),
                s("fl"),
                s("--from"),
                s("0"),
                s("--to"),
                s("1"),
            ],
            1,
            "frog",
        ),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        v.push(case("curves", name, &a, status, &[want]));
    }

    // --- plot
    for (name, args, status, want) in [
        (
            "plot --out .jpg",
            &["plot", "good.toml", "--channel", "force", "--out", "p.jpg"][..],
            1,
            ".png",
        ),
        (
            "plot an unknown channel",
            &["plot", "good.toml", "--channel", "torque", "--out", "p.png"][..],
            1,
            "torque",
        ),
        (
            "plot no --out",
            &["plot", "good.toml", "--channel", "force"][..],
            2,
            "--out",
        ),
        (
            "plot a missing spec",
            &[
                "plot",
                "missing.toml",
                "--channel",
                "force",
                "--out",
                "p.png",
            ][..],
            1,
            "missing.toml",
        ),
        (
            "plot a bad spec",
            &["plot", "huge.toml", "--channel", "force", "--out", "p.png"][..],
            1,
            "256 MiB",
        ),
        (
            "plot --out under a file",
            &[
                "plot",
                "good.toml",
                "--channel",
                "force",
                "--out",
                "good.toml/p.png",
            ][..],
            1,
            "--out",
        ),
    ] {
        v.push(case("plot", name, args, status, &[want]));
    }
    v.push(case(
        "integrity",
        "plot --out the spec",
        &[
            "plot",
            "spec.png",
            "--channel",
            "force",
            "--out",
            "spec.png",
        ],
        1,
        &["--out", "is an input"],
    ));
    v.push(case(
        "cli",
        "unknown command",
        &["frobnicate"],
        2,
        &["frobnicate"],
    ));
    // controls: good input runs, and reports its peak like every case
    v.push(case(
        "control",
        "a good run",
        &[
            "run",
            "good.toml",
            "--backend",
            "cpu-f64",
            "--out",
            "good_out.csv",
        ],
        0,
        &["2 muscles of martins1998", "wrote good_out.csv"],
    ));
    v.push(case(
        "control",
        "a good study",
        &[
            "montecarlo",
            "study.toml",
            "--backend",
            "cpu-f64",
            "--out",
            "good_mc",
        ],
        0,
        &["wrote good_mc/state.bin"],
    ));
    v
}

/// The failures the issue describes that a CLI case holds (the others are
/// held by robust.rs, the lock test below and python/tests/test_hostile.py).
const ISSUE_FAILURES: [&str; 8] = [
    "a device file read as a spec grew to 23 GB",
    "curves with a huge --points aborted in the allocator",
    "an activation outside [0, 1] ran with exit 0",
    "--resume on another backend exited 0 with other quantiles",
    "a resume with another N blamed `shard` after printing \"resuming\"",
    "--out could name the spec itself, overwritten with results",
    "subsample = 0 gave NaN Spearman values",
    "a tiny dt blamed `muscles` for the memory",
];

/// Every case of the table, with and without `ulimit -v 4000000`.
#[test]
fn hostile_inputs_end_as_stated_within_memory() {
    let f = fixtures();
    let table = cases(&f);
    assert!(table.len() >= 150, "the suite has {} cases", table.len());
    let mut failures = Vec::new();
    for limit in [true, false] {
        let mut counts: BTreeMap<Verdict, usize> = BTreeMap::new();
        let mut per_class: BTreeMap<&str, usize> = BTreeMap::new();
        let mut peak = 0i64;
        for c in &table {
            let o = run_cli(f.path(), &c.args, limit);
            let v = verdict(c, &o);
            *counts.entry(v).or_default() += 1;
            *per_class.entry(c.class).or_default() += 1;
            peak = peak.max(o.max_rss_kib.unwrap_or(0));
            if v != Verdict::AsStated {
                failures.push(format!(
                    "[{}] {} (`hillbatch {}`), {}: {v:?}: exit {:?}, signal {:?}, {:?} MiB; want status {} with {:?}, without {:?}; got:\n{}",
                    c.class,
                    c.name,
                    c.args.join(" "),
                    if limit { "under ulimit -v 4000000" } else { "no limit" },
                    o.code,
                    o.signal,
                    o.max_rss_kib.map(|k| k / 1024),
                    c.status,
                    c.want,
                    c.refuse,
                    o.text.trim_end()
                ));
            }
        }
        println!(
            "hostile suite, {}: {} cases {:?}; verdicts {:?}; peak resident {:.1} MiB",
            if limit {
                "ulimit -v 4000000"
            } else {
                "no limit"
            },
            table.len(),
            per_class,
            counts,
            peak as f64 / 1024.0
        );
    }
    assert!(
        failures.is_empty(),
        "{} case runs did not end as stated:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

/// Each failure of the issue that a CLI case can hold has one.
#[test]
fn tagged_failures() {
    let f = fixtures();
    let table = cases(&f);
    for what in ISSUE_FAILURES {
        assert!(
            table.iter().any(|c| c.issue == Some(what)),
            "no case holds the issue's failure: {what}"
        );
    }
    let classes: std::collections::BTreeSet<&str> = table.iter().map(|c| c.class).collect();
    for want in [
        "bounded",
        "states",
        "integrity",
        "spec",
        "run",
        "montecarlo",
        "merge",
        "import",
        "curves",
        "plot",
    ] {
        assert!(classes.contains(want), "no case of class {want}");
    }
}

/// Two studies on one `--out` at once: the second refuses, naming the lock,
/// while the first holds it; the directory then holds the first study
/// alone: the seed in its state is the first's, and its arrays are the
/// ones that state gives.
#[test]
fn two_studies_on_one_out_do_not_mix() {
    let f = fixtures();
    let d = f.path();
    let mut first = Command::new(bin())
        .args([
            "montecarlo",
            "study.toml",
            "--backend",
            "cpu-f64",
            "--samples",
            "400",
            "--chunk",
            "100",
            "--out",
            "shared",
        ])
        .current_dir(d)
        .env("XDG_RUNTIME_DIR", d.join("xdg"))
        .env("HILLBATCH_TEST_HOLD_AT", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut r, mut seen) = crate::robust::read_to_hook(&mut first);
    // the first holds --out: the second (another seed) refuses at once
    let second = Command::new(bin())
        .args([
            "montecarlo",
            "study.toml",
            "--backend",
            "cpu-f64",
            "--samples",
            "400",
            "--seed",
            "99",
            "--out",
            "shared",
        ])
        .current_dir(d)
        .env("XDG_RUNTIME_DIR", d.join("xdg"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(
        err.contains("in use by another study") && err.contains(".hillbatch.lock"),
        "{err}"
    );
    // the first, released, writes its (partial) study; then resumes it
    Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status()
        .unwrap();
    let st = first.wait().unwrap();
    r.read_to_string(&mut seen).unwrap();
    assert_eq!(st.code(), Some(130), "{seen}");
    f.cli_ok(&[
        "montecarlo",
        "study.toml",
        "--backend",
        "cpu-f64",
        "--samples",
        "400",
        "--chunk",
        "100",
        "--resume",
        "shared",
    ]);
    let acc = hillbatch::montecarlo::shard::load_state(&d.join("shared")).unwrap();
    assert_eq!(acc.settings.seed, 7, "the state is not the first study's");
    assert_eq!(acc.n_done(), 400);
    // the arrays in the directory are the ones the state gives
    let again = d.join("from_state");
    hillbatch::montecarlo::report::write_all(&again, &acc).unwrap();
    for name in ["stats.csv", "sensitivity.csv"] {
        assert_eq!(
            std::fs::read_to_string(d.join("shared").join(name)).unwrap(),
            std::fs::read_to_string(again.join(name)).unwrap(),
            "{name} is not the state's"
        );
    }
    let npz = |p: &Path| {
        let mut z = npyz::npz::NpzArchive::open(p).unwrap();
        let names: Vec<String> = z.array_names().map(String::from).collect();
        let mut out = BTreeMap::new();
        for n in names {
            if let Ok(Some(a)) = z.by_name(&n) {
                if let Ok(v) = a.into_vec::<f64>() {
                    out.insert(n, v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>());
                }
            }
        }
        out
    };
    let (a, b) = (
        npz(&d.join("shared/montecarlo.npz")),
        npz(&again.join("montecarlo.npz")),
    );
    assert!(a.len() > 5, "montecarlo.npz has {} f64 arrays", a.len());
    assert_eq!(a, b, "montecarlo.npz is not the state's");
    // a lock left by a finished study does not block the next one
    f.cli_ok(&[
        "montecarlo",
        "study.toml",
        "--backend",
        "cpu-f64",
        "--seed",
        "99",
        "--out",
        "shared",
    ]);
    let acc = hillbatch::montecarlo::shard::load_state(&d.join("shared")).unwrap();
    assert_eq!(acc.settings.seed, 99);
}

/// SIGINT, SIGTERM and SIGHUP while `merge` writes (held before its first
/// file is renamed into place): no temporary is left, the old outputs stay,
/// and the exit status is 128 + the signal number.
#[test]
fn signals_during_a_merge_leave_no_partial_output() {
    let f = fixtures();
    let d = f.path();
    for (sig, code) in [("-INT", 130), ("-TERM", 143), ("-HUP", 129)] {
        let out = d.join(format!("merged{code}"));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("stats.csv"), "old\n").unwrap();
        let mut child = Command::new(bin())
            .args(["merge", "s0", "s1", "--out", out.to_str().unwrap()])
            .current_dir(d)
            .env("XDG_RUNTIME_DIR", d.join("xdg"))
            .env("HILLBATCH_TEST_HOLD_COMMIT", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (mut r, mut seen) = crate::robust::read_to_hook(&mut child);
        let names = || {
            let mut v: Vec<String> = std::fs::read_dir(&out)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert!(
            names().iter().any(|n| n.contains(".part-")),
            "held before a commit, yet no temporary: {:?}",
            names()
        );
        Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        let st = child.wait().unwrap();
        r.read_to_string(&mut seen).unwrap();
        assert_eq!(st.code(), Some(code), "{sig}: {seen}");
        let left: Vec<String> = names()
            .into_iter()
            .filter(|n| n.contains(".part-"))
            .collect();
        assert!(left.is_empty(), "{sig}: temporaries left: {left:?}");
        assert_eq!(
            std::fs::read_to_string(out.join("stats.csv")).unwrap(),
            "old\n",
            "{sig}: the old output was replaced"
        );
    }
}

/// A SIGKILL while a run writes leaves its hidden temporaries (no handler
/// runs); the next write to the same output removes those of processes no
/// longer alive, so nothing is left for good.
#[test]
fn temporaries_of_a_killed_writer_are_removed_by_the_next_write() {
    let f = fixtures();
    let d = f.path();
    let out = d.join("killed");
    std::fs::create_dir_all(&out).unwrap();
    let target = out.join("r.csv");
    let temporaries = || -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".part-"))
            .collect();
        v.sort();
        v
    };
    let mut child = Command::new(bin())
        .args([
            "run",
            "good.toml",
            "--backend",
            "cpu-f64",
            "--out",
            target.to_str().unwrap(),
        ])
        .current_dir(d)
        .env("XDG_RUNTIME_DIR", d.join("xdg"))
        .env("HILLBATCH_TEST_HOLD_COMMIT", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _ = crate::robust::read_to_hook(&mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    let left = temporaries();
    assert!(
        !left.is_empty(),
        "SIGKILL before the commit left no temporary"
    );
    f.cli_ok(&[
        "run",
        "good.toml",
        "--backend",
        "cpu-f64",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert_eq!(
        temporaries(),
        Vec::<String>::new(),
        "left after the next write (was {left:?})"
    );
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("muscle"),
        "r.csv is not the run's"
    );
}
