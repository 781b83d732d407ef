//! `hillbatch merge DIR...`: combine shard results of one study.

use anyhow::Result;
use hillbatch::montecarlo::shard;
use std::path::PathBuf;

/// Arguments of `hillbatch merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Shard (or merged) output directories, or their state.bin files.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output directory of the merged study.
    #[arg(long, value_name = "DIR", default_value = "montecarlo_merged")]
    out: PathBuf,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    super::interrupt_removes_partial_files();
    // results never overwrite an input state: `--out` is not one of the shards
    let states: Vec<PathBuf> = a
        .shards
        .iter()
        .map(|p| {
            if p.is_dir() {
                p.join(shard::STATE_FILE)
            } else {
                p.clone()
            }
        })
        .collect();
    let inputs: Vec<&std::path::Path> = states.iter().map(|p| p.as_path()).collect();
    hillbatch::atomic::refuse_input("--out", &a.out.join(shard::STATE_FILE), &inputs)?;
    // one writer per output directory, for the whole merge
    let _lock = hillbatch::atomic::lock_dir("--out", &a.out)?;
    // one state at a time: memory stays at two states whatever the count
    let t0 = std::time::Instant::now();
    let acc = shard::merge_files(&a.shards)?;
    let merge_s = t0.elapsed().as_secs_f64();
    let n = acc.settings.samples;
    let done = acc.n_done();
    if done < n {
        eprintln!(
            "note: the shards cover {done} of {n} muscles (missing shards, or a run stopped early)"
        );
    }
    super::montecarlo::write_study(&a.out, &acc, || {
        format!(
            "merged {} states in {merge_s:.2} s ({:.2} s with the outputs)",
            a.shards.len(),
            t0.elapsed().as_secs_f64()
        )
    })?;
    if acc.n_ok == 0 {
        anyhow::bail!(
            "no valid sample in the merged study: of {done} muscles, {} invalid and {} diverged",
            acc.n_invalid,
            acc.n_diverged
        );
    }
    Ok(())
}
