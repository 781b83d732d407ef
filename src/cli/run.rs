//! `hillbatch run SPEC.toml`: run a spec file (a muscle model's or the
//! gunther2012-chain's, one path for both), print a summary, write results.

use super::{run_with_bar, BackendArg};
use anyhow::{Context, Result};
use hillbatch::spec::AnySpec;
use std::path::PathBuf;

/// Arguments of `hillbatch run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (TOML; see examples/*.toml).
    spec: PathBuf,
    /// Backend to run on.
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendArg,
    /// Write the results here: .csv (plus <stem>_traj.csv with trajectories), .npy or .npz.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    super::interrupt_removes_partial_files();
    // one read, routed on `model`: the gunther2012-chain is its own engine
    let spec = hillbatch::spec::load(&a.spec)
        .with_context(|| format!("reading spec {}", a.spec.display()))?;
    if let Some(out) = &a.out {
        // fail on a bad extension before the run, not after it
        check_ext(out)?;
        // never over the spec it runs
        hillbatch::atomic::refuse_input("--out", out, &[&a.spec])?;
        // a missing directory is made, an unwritable one fails now, not after the run
        hillbatch::atomic::check_writable_file("--out", out)?;
    }
    let opened = hillbatch::backend::open(a.backend.into())?;
    let res = match &spec {
        AnySpec::Chain(s) => {
            let cb = opened.kind;
            eprintln!(
                "backend: {} ({})",
                hillbatch::chain::describe(cb),
                opened.why
            );
            hillbatch::chain::run_opened(&s.population, &s.protocol, &opened)
                .with_context(|| format!("running {}", a.spec.display()))?
        }
        AnySpec::Muscle(s) => {
            for n in &s.notes {
                eprintln!("note: {n}");
            }
            let mut backend = opened.backend;
            eprintln!(
                "backend: {} ({})\ndevice: {}",
                backend.name(),
                opened.why,
                backend.device()
            );
            run_with_bar(backend.as_mut(), &s.population, &s.protocol)
                .with_context(|| format!("running {} on {}", a.spec.display(), backend.name()))?
        }
    };
    match &spec {
        AnySpec::Chain(_) => out!("{}", hillbatch::chain::output::summary_table(&res)),
        AnySpec::Muscle(_) => out!("{}", hillbatch::output::summary_table(&res)),
    }
    warn_clamped(&res);
    if let Some(out) = &a.out {
        let files = match &spec {
            AnySpec::Muscle(s) => {
                hillbatch::output::write_results_with_params(out, &res, &s.population)
            }
            AnySpec::Chain(_) => hillbatch::output::write_results(out, &res),
        }
        .with_context(|| format!("writing {}", out.display()))?;
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
        let npy = out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
        if npy && res.trajectories.is_some() {
            eprintln!("note: .npy holds the summary table only; the recorded trajectories were not written (use .npz or .csv)");
        }
    }
    no_muscle_finished(&res)
}

/// A warning when some muscle's algebraic solve sat on a bound (degroote2016:
/// the compliant fiber velocity at ±v_max): those steps are not the model's
/// equilibrium.
fn warn_clamped(res: &hillbatch::Results) {
    let muscles = res.summary.clamped_muscles();
    if muscles > 0 {
        let steps: u64 = res.summary.clamped_steps.iter().map(|&c| c as u64).sum();
        eprintln!(
            "warning: {muscles} of {} muscles had their velocity solve on its bound (clamped_steps: {steps} steps in all); there the state is not the model's equilibrium: use a smaller dt or more substeps",
            res.n
        );
    }
}

/// An error (non-zero exit) when no muscle ran to the end, with the reason.
fn no_muscle_finished(res: &hillbatch::Results) -> Result<()> {
    if res.n > 0 && res.n_flagged() == res.n {
        let diverged = res
            .status
            .iter()
            .filter(|s| matches!(s, hillbatch::Status::Diverged { .. }))
            .count();
        anyhow::bail!(
            "no muscle ran to the end: {diverged} of {} diverged, {} had invalid input (the output records each muscle's status)",
            res.n,
            res.n - diverged
        );
    }
    Ok(())
}

fn check_ext(out: &std::path::Path) -> Result<()> {
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("csv" | "npy" | "npz") => Ok(()),
        _ => anyhow::bail!(
            "--out {}: the file name must end in .csv, .npy or .npz",
            out.display()
        ),
    }
}
