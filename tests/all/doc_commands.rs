//! Runs every shell command of the documentation that is marked runnable:
//! the fenced blocks whose info string is `sh runnable` in README.md,
//! CONTRIBUTING.md and docs/*.md (CONTRIBUTING.md, "Runnable commands in the
//! documentation", describes the marker). A leading `hillbatch` is the test
//! build of the binary; each block runs in its own temporary directory that
//! links the repository's `examples/`, `tests/`, `docs/` and `tools/`, so
//! paths read as from the root while outputs stay out of the repository.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The folders a block sees through links (read-only by convention: the
/// test fails if their listing changes).
const LINKED: &[&str] = &["examples", "tests", "docs", "tools"];

/// Fewer marked blocks than this fails the test, so that a broken marker or
/// extractor cannot pass by running nothing.
const MIN_BLOCKS: usize = 10;

/// One marked block: its file (relative to the root), and its commands with
/// the line each starts on.
struct Block {
    file: String,
    commands: Vec<(usize, String)>,
}

/// The `sh runnable` blocks of one Markdown text. Fences follow CommonMark:
/// a block opened by N backticks (or tildes) closes at a line of at least N
/// of the same, so a runnable block quoted inside a longer fence (as in
/// CONTRIBUTING.md's example) is not run.
fn blocks_of(file: &str, text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    // (fence char, fence length, runnable block being collected)
    let mut open: Option<(char, usize, Option<Block>)> = None;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let t = raw.trim_start();
        let fence = t
            .chars()
            .next()
            .filter(|c| *c == '`' || *c == '~')
            .map(|c| {
                let n = t.chars().take_while(|x| *x == c).count();
                (c, n)
            });
        match &mut open {
            None => {
                if let Some((c, n)) = fence.filter(|(_, n)| *n >= 3) {
                    let info: Vec<&str> = t[n..].split_whitespace().collect();
                    let runnable = info.first() == Some(&"sh") && info.contains(&"runnable");
                    let block = runnable.then(|| Block {
                        file: file.to_string(),
                        commands: Vec::new(),
                    });
                    open = Some((c, n, block));
                }
            }
            Some((c, n, block)) => {
                let closes = fence
                    .is_some_and(|(fc, fnn)| fc == *c && fnn >= *n && t[fnn..].trim().is_empty());
                if closes {
                    if let Some(b) = block.take() {
                        assert!(
                            pending.is_none(),
                            "{file}:{line_no}: runnable block ends inside a continued line"
                        );
                        if !b.commands.is_empty() {
                            out.push(b);
                        }
                    }
                    open = None;
                    continue;
                }
                let Some(b) = block else { continue };
                let (start, mut cmd) = pending.take().unwrap_or((line_no, String::new()));
                if cmd.is_empty() && (raw.trim().is_empty() || raw.trim_start().starts_with('#')) {
                    continue;
                }
                if let Some(head) = raw.trim_end().strip_suffix('\\') {
                    cmd.push_str(head);
                    cmd.push(' ');
                    pending = Some((start, cmd));
                } else {
                    cmd.push_str(raw.trim());
                    b.commands.push((start, cmd));
                }
            }
        }
    }
    assert!(open.is_none(), "{file}: a code fence is never closed");
    out
}

/// README.md, CONTRIBUTING.md and docs/*.md (not docs/ subfolders: the
/// model notes hold no commands), in a fixed order.
fn doc_files() -> Vec<PathBuf> {
    let mut files = vec![
        Path::new(ROOT).join("README.md"),
        Path::new(ROOT).join("CONTRIBUTING.md"),
    ];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .expect("docs/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// Every file name under `dir` (links not followed), sorted: what the
/// commands must leave unchanged.
fn listing(dir: &Path) -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            out.push(p.clone());
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                walk(&p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out.sort();
    out
}

/// The command line as the shell runs it: a leading `hillbatch` becomes the
/// test binary.
fn resolve(cmd: &str) -> String {
    let bin = env!("CARGO_BIN_EXE_hillbatch");
    match cmd.strip_prefix("hillbatch") {
        Some(rest) if rest.is_empty() || rest.starts_with(' ') => format!("'{bin}'{rest}"),
        _ => cmd.to_string(),
    }
}

#[test]
fn extractor_finds_runnable_blocks_only() {
    let md = "x\n```sh runnable\nhillbatch info   # c\n# comment\n\nhillbatch run a \\\n  --out b\n```\n\
              ```sh\nnot run\n```\n````markdown\n```sh runnable\nquoted\n```\n````\n";
    let b = blocks_of("t.md", md);
    assert_eq!(b.len(), 1);
    assert_eq!(
        b[0].commands,
        vec![
            (3, "hillbatch info   # c".to_string()),
            (6, "hillbatch run a  --out b".to_string())
        ]
    );
}

#[test]
fn runnable_doc_commands_exit_zero() {
    let blocks: Vec<Block> = doc_files()
        .iter()
        .flat_map(|p| {
            let rel = p.strip_prefix(ROOT).unwrap().display().to_string();
            blocks_of(&rel, &std::fs::read_to_string(p).expect("doc file"))
        })
        .collect();
    let n_cmds: usize = blocks.iter().map(|b| b.commands.len()).sum();
    assert!(
        blocks.len() >= MIN_BLOCKS,
        "only {} runnable blocks found in README.md, CONTRIBUTING.md and docs/*.md (at least {MIN_BLOCKS} expected)",
        blocks.len()
    );
    let before: Vec<_> = LINKED
        .iter()
        .map(|d| listing(&Path::new(ROOT).join(d)))
        .collect();
    // outside the repository (target/ included), removed when all passed
    let scratch =
        std::env::temp_dir().join(format!("hillbatch_doc_commands_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let mut failures = Vec::new();
    let t0 = std::time::Instant::now();
    for (k, b) in blocks.iter().enumerate() {
        let dir = scratch.join(format!("block_{k}"));
        std::fs::create_dir_all(&dir).unwrap();
        for d in LINKED {
            std::os::unix::fs::symlink(Path::new(ROOT).join(d), dir.join(d)).unwrap();
        }
        for (line, cmd) in &b.commands {
            let t = std::time::Instant::now();
            let out = Command::new("sh")
                .arg("-c")
                .arg(resolve(cmd))
                .current_dir(&dir)
                .env("XDG_RUNTIME_DIR", &dir)
                .output()
                .expect("sh");
            eprintln!(
                "{}:{line}: {:.2} s: {cmd}",
                b.file,
                t.elapsed().as_secs_f64()
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            let gpu = cmd.contains("--backend gpu");
            if !out.status.success() && crate::common::may_skip_gpu(&stderr) {
                // HILLBATCH_SKIP_GPU=1 and no adapter: skipped loudly, as
                // every GPU test does
                crate::common::record_gpu_leg(false, &format!(" ({}:{line})", b.file));
                continue;
            }
            if gpu && out.status.success() {
                crate::common::record_gpu_leg(true, &format!(" ({}:{line})", b.file));
            }
            if !out.status.success() {
                failures.push(format!(
                    "{}:{line}: `{cmd}` exited {}\n--- stdout\n{}\n--- stderr\n{}",
                    b.file,
                    out.status,
                    String::from_utf8_lossy(&out.stdout),
                    stderr
                ));
            }
        }
    }
    eprintln!(
        "doc_commands: {} blocks, {n_cmds} commands in {:.1} s",
        blocks.len(),
        t0.elapsed().as_secs_f64()
    );
    let after: Vec<_> = LINKED
        .iter()
        .map(|d| listing(&Path::new(ROOT).join(d)))
        .collect();
    for (d, (a, b)) in LINKED.iter().zip(before.iter().zip(&after)) {
        let new: Vec<_> = b.iter().filter(|p| !a.contains(p)).collect();
        if !new.is_empty() {
            failures.push(format!(
                "runnable commands wrote into the repository's {d}/: {new:?}"
            ));
        }
    }
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    assert!(
        failures.is_empty(),
        "{} failures ({n_cmds} runnable commands run):\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}
