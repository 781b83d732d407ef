//! Fuzzing on stable Rust: random bytes and structured mutations of the
//! examples fed to every parser (spec, study, chain spec, .osim, MJCF,
//! binary state; the `.sto` reader is fuzzed in `src/import/sto.rs`). Each input must give an error or a valid result, never a panic
//! (caught and counted) or an abort; the number of cases run is printed.
//! `tests/data/bad_inputs/` is the regression corpus: every bad input of
//! issue 12 with the words its error must contain.

use hillbatch::montecarlo::{self, state, Engine, RunOptions, Study};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::io::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Cases per parser and strategy (bounded so `cargo test` stays quick).
const CASES: u32 = 200;

fn read(p: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(p)).unwrap()
}

/// Every parser, on text (bytes are read lossily as UTF-8 where a parser
/// takes text). Returns whether a panic was caught.
fn parse_all(bytes: &[u8]) -> usize {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let mut panics = 0;
    let mut guard = |what: &str, f: &dyn Fn()| {
        if catch_unwind(AssertUnwindSafe(f)).is_err() {
            eprintln!("PANIC in {what} on input {:?}", text);
            panics += 1;
        }
    };
    guard("spec", &|| {
        let _ = hillbatch::spec::from_toml_str(&text);
    });
    guard("study", &|| {
        let _ = Study::from_toml_str(&text).and_then(|s| s.validate());
    });
    guard("chain spec", &|| {
        let _ = hillbatch::chain::spec::from_str(&text);
    });
    guard("osim", &|| {
        let _ = hillbatch::osim::from_str(&text, "fuzz.osim");
    });
    guard("state", &|| {
        let _ = state::decode(bytes);
    });
    guard("mjcf", &|| {
        // includes resolve under a directory that has none
        let _ = hillbatch::mjcf::from_str(&text, "fuzz.xml", Path::new("/nonexistent-fuzz-dir"));
    });

    panics
}

/// A token a mutation may put in place of a number or a line.
const INTERESTING: [&str; 22] = [
    "0",
    "-1",
    "1",
    "3",
    "-10",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "1e-320",
    "0.5",
    "10000000000",
    "99999999999999999999",
    "\"x\"",
    "[]",
    "[1.0, 2.0]",
    "{}",
    "true",
    "\"\"",
    "[[1.0]]",
    "4294967296",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the k-th number in the text.
    Number(usize, usize),
    /// Delete line k.
    DeleteLine(usize),
    /// Duplicate line k.
    DuplicateLine(usize),
    /// Truncate at a fraction (per mille) of the length.
    Truncate(usize),
    /// Flip a bit of byte k.
    Flip(usize, u8),
    /// Insert a token at byte k.
    Insert(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..INTERESTING.len()).prop_map(|(k, v)| Mutation::Number(k, v)),
        2 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (0usize..1000).prop_map(Mutation::Truncate),
        2 => (any::<usize>(), 0u8..8).prop_map(|(k, b)| Mutation::Flip(k, b)),
        1 => (any::<usize>(), 0..INTERESTING.len()).prop_map(|(k, v)| Mutation::Insert(k, v)),
    ]
}

fn apply(text: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = text.to_vec();
    for m in muts {
        if b.is_empty() {
            break;
        }
        match *m {
            Mutation::Number(k, v) => {
                let s = String::from_utf8_lossy(&b).into_owned();
                let spans: Vec<(usize, usize)> = {
                    let mut v = Vec::new();
                    let by = s.as_bytes();
                    let mut i = 0;
                    while i < by.len() {
                        if by[i].is_ascii_digit() {
                            let j = (i..by.len())
                                .find(|&j| {
                                    !(by[j].is_ascii_digit() || by[j] == b'.' || by[j] == b'e')
                                })
                                .unwrap_or(by.len());
                            v.push((i, j));
                            i = j;
                        } else {
                            i += 1;
                        }
                    }
                    v
                };
                if let Some(&(i, j)) = spans.get(k % spans.len().max(1)) {
                    let mut o = s.as_bytes()[..i].to_vec();
                    o.extend_from_slice(INTERESTING[v].as_bytes());
                    o.extend_from_slice(&s.as_bytes()[j..]);
                    b = o;
                }
            }
            Mutation::DeleteLine(k) | Mutation::DuplicateLine(k) => {
                let mut lines: Vec<Vec<u8>> =
                    b.split(|&c| c == b'\n').map(|l| l.to_vec()).collect();
                let k = k % lines.len();
                if matches!(m, Mutation::DeleteLine(_)) {
                    lines.remove(k);
                } else {
                    let l = lines[k].clone();
                    lines.insert(k, l);
                }
                b = lines.join(&b'\n');
            }
            Mutation::Truncate(pm) => b.truncate(b.len() * pm / 1000),
            Mutation::Flip(k, bit) => {
                let k = k % b.len();
                b[k] ^= 1 << bit;
            }
            Mutation::Insert(k, v) => {
                let k = k % (b.len() + 1);
                b.splice(k..k, INTERESTING[v].bytes());
            }
        }
    }
    b
}

fn examples() -> Vec<Vec<u8>> {
    let mut v: Vec<Vec<u8>> = [
        "examples/twitch.toml",
        "examples/gastrocnemius_mc.toml",
        "examples/gunther_small.toml",
        "examples/lifemod_pid_tracking.toml",
        "examples/linear_hill.toml",
        "examples/lsdyna.toml",
        "examples/arm26.toml",
        "examples/arm26.osim",
        "tests/data/myoarm/myoarm.xml",
    ]
    .iter()
    .map(|p| read(p).into_bytes())
    .collect();
    // the head of an OpenSim storage file (its header and 40 rows)
    let sto = read("examples/arm26_trial_Length.sto");
    v.push(
        sto.lines()
            .take(60)
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes(),
    );
    v.push(state_bytes());
    v
}

/// The state of a small real study (60 muscles, cpu-f64).
fn state_bytes() -> Vec<u8> {
    let s = Study::from_toml_str(&read("examples/gastrocnemius_mc.toml"))
        .unwrap()
        .with_samples(60);
    let mut e = Engine::Host(Box::new(hillbatch::backend::cpu::CpuBackend::<f64>::new()));
    let a = montecarlo::run(&s, &mut e, &RunOptions::default()).unwrap();
    state::encode(&a)
}

/// Re-seals a state after a mutation of its payload (a fresh header and
/// checksum), so the decoder's checks after the checksum are exercised too.
fn reseal(b: &[u8]) -> Vec<u8> {
    if b.len() < 28 {
        return b.to_vec();
    }
    let payload = &b[20..b.len() - 8];
    let mut out = b[..12].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let h = state::fnv1a(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

fn run_fuzz<S: Strategy>(name: &str, strat: S, f: impl Fn(S::Value) -> usize) {
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let cases = std::cell::Cell::new(0u64);
    let panics = std::cell::Cell::new(0usize);
    let r = runner.run(&strat, |v| {
        cases.set(cases.get() + 1);
        let p = f(v);
        panics.set(panics.get() + p);
        prop_assert_eq!(p, 0, "a parser panicked");
        Ok(())
    });
    // straight to stderr, past the test harness' capture: the count shows
    // in every `cargo test` output
    let _ = writeln!(
        std::io::stderr(),
        "fuzz {name}: {} cases, {} panics",
        cases.get(),
        panics.get()
    );
    r.unwrap();
}

#[test]
fn fuzz_random_bytes() {
    run_fuzz(
        "random bytes x 6 parsers",
        proptest::collection::vec(any::<u8>(), 0..600),
        |b| parse_all(&b),
    );
}

#[test]
fn fuzz_mutated_examples() {
    let ex = examples();
    let n = ex.len();
    run_fuzz(
        "mutated examples x 6 parsers",
        (0..n, proptest::collection::vec(mutation(), 1..6)),
        move |(k, muts)| {
            let b = apply(&ex[k], &muts);
            parse_all(&b) + parse_all(&reseal(&b))
        },
    );
}

#[test]
fn fuzz_mutated_states() {
    let good = state_bytes();
    assert!(state::decode(&good).is_ok());
    run_fuzz(
        "mutated resealed states",
        proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        move |edits| {
            let mut b = good.clone();
            for (k, v) in edits {
                let k = 20 + k % (b.len() - 28);
                b[k] = v;
            }
            let b = reseal(&b);
            let mut panics = 0;
            if catch_unwind(|| {
                if let Ok(a) = state::decode(&b) {
                    // a state that decodes is usable: report and merge
                    let _ = montecarlo::report::report(&a);
                    let mut c = a.clone();
                    let _ = c.merge(&a);
                }
            })
            .is_err()
            {
                panics += 1;
            }
            panics
        },
    );
}

/// Every bad input of issue 12 (and the earlier ones), each with the words
/// its error must contain: `tests/data/bad_inputs/<name>.toml` starts with
/// `# expect: word | word`.
#[test]
fn regression_corpus_of_bad_inputs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad_inputs");
    let mut n = 0;
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap();
        let expect: Vec<&str> = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect:"))
            .unwrap_or_else(|| panic!("{}: first line must be `# expect: ...`", p.display()))
            .split('|')
            .map(str::trim)
            .collect();
        let e = if text.contains("[montecarlo]") {
            Study::from_toml_str(&text).and_then(|s| s.validate()).err()
        } else if hillbatch::chain::spec::is_chain_spec(&text) {
            hillbatch::chain::spec::from_str(&text).err()
        } else {
            hillbatch::spec::from_toml_str(&text).err()
        };
        let e = e
            .unwrap_or_else(|| panic!("{}: accepted, should fail", p.display()))
            .to_string();
        for w in &expect {
            assert!(e.contains(w), "{}: error `{e}` lacks `{w}`", p.display());
        }
        n += 1;
    }
    let _ = writeln!(
        std::io::stderr(),
        "regression corpus: {n} bad inputs, each refused with its message"
    );
    assert!(n >= 5);
}
