//! Hostile input (issue 28, first part): bounded reads and initial states
//! checked against each model's declared state ranges.

use std::process::Command;

fn cli(args: &[&str]) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_hillbatch"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout),
    )
}

/// A device, a directory and a FIFO given as a spec, a storage file or a
/// state are refused before they are opened (reading `/dev/zero` grew the
/// process to 23 GB before; a FIFO would block), naming the file and what
/// it is; the CLI exits 1 with that message, not 0, not a panic (101).
#[test]
fn non_regular_files_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("spec.fifo");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    let mut cases = vec![
        ("/dev/zero".to_string(), "is a device"),
        (dir.path().display().to_string(), "is a directory"),
    ];
    if made {
        cases.push((fifo.display().to_string(), "is a FIFO"));
    } else {
        println!("mkfifo not available: the FIFO case is not run");
    }
    for (path, what) in &cases {
        let e = hillbatch::spec::load(path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains(path.as_str()) && e.contains(what),
            "spec::load({path}): {e}"
        );
        let e = hillbatch::montecarlo::shard::load_state(std::path::Path::new(path))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        // a directory is read as the directory's state.bin
        assert!(e.contains(path.as_str()), "load_state({path}): {e}");
        let (code, out) = cli(&[
            "run",
            path,
            "--out",
            dir.path().join("o.csv").to_str().unwrap(),
        ]);
        assert_eq!(code, Some(1), "hillbatch run {path}: {out}");
        assert!(out.contains(what), "hillbatch run {path}: {out}");
    }
}

/// A file larger than the limit is refused with an error naming it and the
/// limit, without reading it (a sparse file: no disk is used).
#[test]
fn oversized_files_are_refused_naming_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.toml");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(hillbatch::error::MAX_TEXT_BYTES + 1).unwrap();
    let e = hillbatch::spec::load(&p).unwrap_err().to_string();
    assert!(e.contains("huge.toml") && e.contains("256 MiB"), "{e}");
    // a small file passes the same reader
    std::fs::write(&p, "x = 1\n").unwrap();
    assert_eq!(hillbatch::error::read_text(&p).unwrap(), "x = 1\n");
    // and a state file over its own limit
    let e = hillbatch::error::read_bounded(&p, 3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("huge.toml") && e.contains("too large"), "{e}");
}

fn spec(model: &str, init: &str) -> String {
    format!(
        "model = \"{model}\"\nmuscles = 2\n[initial_state]\n{init}\n[protocol]\nduration = 0.01\ndt = 0.001\n\
         [protocol.length]\nkind = \"constant\"\nvalue = 1.0\nrelative = true\n\
         [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n"
    )
}

/// `[initial_state]` values outside the model's declared state range are
/// errors naming the muscle and the state, like parameters (an activation of
/// 1.5 or -0.5 ran before, giving forces above F_max).
#[test]
fn initial_states_outside_their_range_are_errors() {
    let cases = [
        (
            "thelen2003",
            "a = 1.5\nl_fiber = 0.1",
            "muscle 0",
            "initial_state.a",
            "[0, 1]",
        ),
        (
            "thelen2003",
            "a = -0.5\nl_fiber = 0.1",
            "muscle 0",
            "initial_state.a",
            "[0, 1]",
        ),
        (
            "thelen2003",
            "a = [0.5, 1.5]\nl_fiber = 0.1",
            "muscle 1",
            "initial_state.a",
            "1.5",
        ),
        (
            "thelen2003",
            "a = 0.5\nl_fiber = -0.1",
            "muscle 0",
            "initial_state.l_fiber",
            "[0, inf]",
        ),
        (
            "martins1998",
            "a = 2.0\nl_ce = 0.1",
            "muscle 0",
            "initial_state.a",
            "[0, 1]",
        ),
        (
            "millard2012",
            "a = 1.01\nl_fiber = 0.1",
            "muscle 0",
            "initial_state.a",
            "[0, 1]",
        ),
        (
            "haeufle2014",
            "l_ce = 0.1\ngamma = 1.2",
            "muscle 0",
            "initial_state.gamma",
            "[0, 1]",
        ),
        (
            "mujoco",
            "act = -0.01",
            "muscle 0",
            "initial_state.act",
            "[0, 1]",
        ),
        (
            "degroote2016",
            "a = 1.5\nnorm_tendon_force = 0.2",
            "muscle 0",
            "initial_state.a",
            "[0, 1]",
        ),
    ];
    for (model, init, muscle, field, fragment) in cases {
        let e = hillbatch::spec::from_toml_str(&spec(model, init))
            .map(|_| String::from("(accepted)"))
            .unwrap_or_else(|e| e.to_string());
        assert!(
            e.contains(muscle) && e.contains(field) && e.contains(fragment),
            "{model} with {init:?}: {e}"
        );
    }
    // the ends of the range are valid
    for (model, init) in [
        ("thelen2003", "a = 1.0\nl_fiber = 0.1"),
        ("mujoco", "act = 0.0"),
    ] {
        hillbatch::spec::from_toml_str(&spec(model, init))
            .unwrap_or_else(|e| panic!("{model} with {init:?}: {e}"));
    }
}

/// `[montecarlo]` settings out of range name the key (`subsample = 0` gave
/// NaN Spearman values before; `pilot = 0` was silently 1).
#[test]
fn montecarlo_settings_out_of_range_name_the_key() {
    let study = |extra: &str| {
        format!(
            "model = \"martins1998\"\n[protocol]\nduration = 0.01\ndt = 0.001\n\
             [protocol.length]\nkind = \"constant\"\nvalue = 1.0\nrelative = true\n\
             [protocol.excitation]\nkind = \"constant\"\nvalue = 0.5\n\
             [montecarlo]\nsamples = 16\nseed = 1\n{extra}\n\
             [distributions]\nF0 = {{ dist = \"uniform\", rel = 0.1 }}\n"
        )
    };
    for (extra, key, fragment) in [
        ("subsample = 0", "montecarlo.subsample", ">= 3"),
        ("subsample = 2", "montecarlo.subsample", "got 2"),
        ("pilot = 0", "montecarlo.pilot", ">= 1"),
        ("sampling = \"halton\"", "montecarlo.sampling", "\"sobol\""),
    ] {
        let e = hillbatch::montecarlo::Study::from_toml_str(&study(extra))
            .map(|_| String::from("(accepted)"))
            .unwrap_or_else(|e| e.to_string());
        assert!(e.contains(key) && e.contains(fragment), "{extra}: {e}");
    }
    hillbatch::montecarlo::Study::from_toml_str(&study(
        "subsample = 3\npilot = 1\nsampling = \"sobol\"",
    ))
    .unwrap();
}
