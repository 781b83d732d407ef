//! `hillbatch montecarlo STUDY.toml`: a Monte Carlo parameter-uncertainty study.

use super::BackendArg;
use anyhow::{Context, Result};
use hillbatch::montecarlo::{self, report, shard, Engine, RunOptions, Study};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `hillbatch montecarlo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The study file (a spec with [montecarlo] and [distributions]; see examples/gastrocnemius_mc.toml).
    spec: PathBuf,
    /// Population size N (overrides [montecarlo] samples).
    #[arg(long, allow_negative_numbers = true)]
    samples: Option<u64>,
    /// Seed (overrides [montecarlo] seed).
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Backend to run on.
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendArg,
    /// Output directory (montecarlo.npz, stats.csv, sensitivity.csv, state.bin, PNGs); default montecarlo_out, or the --resume directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the stopped study whose outputs are in DIR (its state.bin records what is done); same spec, seed, N and backend.
    #[arg(long, value_name = "DIR", conflicts_with = "shard")]
    resume: Option<PathBuf>,
    /// Run only shard k of n (0-based, e.g. 0/4): the k-th of n disjoint index ranges.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Muscles per chunk (overrides [montecarlo] chunk; default: about a second of work per chunk).
    #[arg(long, allow_negative_numbers = true)]
    chunk: Option<usize>,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let mut study =
        Study::from_file(&a.spec).with_context(|| format!("reading study {}", a.spec.display()))?;
    if let Some(n) = a.samples {
        study = study.with_samples(n);
    }
    if let Some(s) = a.seed {
        study = study.with_seed(s);
    }
    if let Some(c) = a.chunk {
        anyhow::ensure!(c > 0, "--chunk must be >= 1");
        study.settings.chunk = Some(c);
    }
    study.validate()?;
    // every argument is checked before the file system is touched
    let n = study.settings.samples;
    let range = match &a.shard {
        Some(s) => {
            let (k, m) = shard::parse_shard(s)?;
            Some(study.shard_range(k, m))
        }
        None => None,
    };
    let out = a
        .out
        .clone()
        .or_else(|| a.resume.clone())
        .unwrap_or_else(|| PathBuf::from("montecarlo_out"));
    // results never overwrite the study file
    hillbatch::atomic::refuse_input("--out", &out, &[&a.spec])?;
    // one study per output directory: locked for the whole run (a bad
    // --out fails now, not after the run)
    let _lock = hillbatch::atomic::lock_dir("--out", &out)?;
    // a state to resume is checked against the study before any work
    let prev = match &a.resume {
        Some(d) => {
            let p = shard::load_state(d).with_context(|| format!("--resume {}", d.display()))?;
            study
                .check_resume(&p, None)
                .with_context(|| format!("--resume {}", d.display()))?;
            Some(p)
        }
        None => None,
    };
    let (mut engine, why) = Engine::open(a.backend.into())?;
    eprintln!("backend: {} ({why})", engine.name());
    if let (Some(p), Some(d)) = (&prev, &a.resume) {
        study
            .check_resume(p, Some(engine.name()))
            .with_context(|| format!("--resume {}", d.display()))?;
    }
    let (lo, hi) = match &prev {
        Some(p) => p.span,
        None => range.unwrap_or((0, n)),
    };
    eprintln!(
        "study: {} muscles{} of {} ({} uncertain parameters), seed {}; running [{lo}, {hi}){}",
        n,
        match &study.settings.sobol {
            Some(so) => format!(
                " (Sobol' indices: {} base samples x {} muscles per Saltelli group)",
                so.base,
                study.group()
            ),
            None => String::new(),
        },
        study.model(),
        study.param_names.len(),
        study.settings.seed,
        match &prev {
            Some(p) => format!(
                ", resuming: {} done, {} left",
                p.n_done(),
                (hi - lo).saturating_sub(p.n_done())
            ),
            None => String::new(),
        }
    );
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        super::on_interrupt(move || {
            let sig = super::interrupt_name();
            if stop.swap(true, Ordering::SeqCst) {
                hillbatch::atomic::remove_partial_files();
                eprintln!("\nsecond {sig}: exiting without writing");
                std::process::exit(super::interrupt_status());
            }
            eprintln!("\n{sig}: stopping after the current chunk and writing what finished (Ctrl-C again to abort)");
        });
    }
    let bar = ProgressBar::new(hi - lo);
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} muscles, {per_sec}, ETA {eta_precise}",
    ) {
        bar.set_style(style);
    }
    // test hook (tests/all/robust.rs): HILLBATCH_TEST_HOLD_AT=N holds the
    // study at the first chunk boundary with at least N muscles done (and
    // some left), says so on stderr and waits for Ctrl-C: the interrupt
    // lands at a known point, with no timing involved. Not for use outside tests.
    let hold_at: Option<u64> = std::env::var("HILLBATCH_TEST_HOLD_AT")
        .ok()
        .and_then(|v| v.parse().ok());
    let held = AtomicBool::new(false);
    let cb = |done: u64, total: u64| {
        bar.set_position(done);
        if let Some(n) = hold_at {
            if done >= n && done < total && !held.swap(true, Ordering::SeqCst) {
                eprintln!("hillbatch test hook: holding at {done} of {total} muscles");
                while !stop.load(Ordering::SeqCst) {
                    std::thread::park_timeout(std::time::Duration::from_millis(20));
                }
            }
        }
    };
    let t0 = std::time::Instant::now();
    let opts = RunOptions {
        range,
        stop: Some(&stop),
        progress: &cb,
    };
    let acc = match prev {
        Some(p) => montecarlo::resume(&study, &mut engine, &opts, p),
        None => montecarlo::run(&study, &mut engine, &opts),
    }
    .with_context(|| format!("running {}", a.spec.display()))?;
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let done = acc.n_done();
    let stopped = done < hi - lo;
    if stopped {
        eprintln!(
            "stopped early: {done} of {} muscles finished; writing their statistics (continue with: hillbatch montecarlo {} --resume {})",
            hi - lo,
            a.spec.display(),
            out.display()
        );
    }
    write_study(&out, &acc, || format!("{done} muscles in {secs:.2} s"))?;
    if acc.n_ok == 0 {
        anyhow::bail!(
            "no valid sample: of {done} muscles run, {} were invalid and {} diverged (the files hold no statistics)",
            acc.n_invalid,
            acc.n_diverged
        );
    }
    if stopped {
        eprintln!(
            "interrupted ({}): the study is incomplete",
            super::interrupt_name()
        );
        std::process::exit(super::interrupt_status());
    }
    Ok(())
}

/// Writes a study's files to `out` and prints its tables; on stderr then the
/// line `timing()` (taken once the files are written), the peak memory and the
/// files written. Shared by `montecarlo` and `merge`.
pub fn write_study(
    out: &std::path::Path,
    acc: &montecarlo::Accum,
    timing: impl FnOnce() -> String,
) -> Result<()> {
    let (rep, files) =
        report::write_all(out, acc).with_context(|| format!("writing {}", out.display()))?;
    out!("{}", report::summary_table(acc, &rep));
    if !rep.params.is_empty() {
        out!("{}", report::sensitivity_table(&rep));
    }
    if let Some(t) = report::sobol_table(&rep) {
        out!("{t}");
    }
    eprintln!("{}", timing());
    if let Some(kb) = peak_rss_kib() {
        eprintln!(
            "peak resident memory (VmHWM): {:.1} MiB",
            kb as f64 / 1024.0
        );
    }
    for f in &files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}

/// Peak resident set size \[KiB\] from /proc/self/status (Linux).
pub fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}
