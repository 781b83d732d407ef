//! `hillbatch merge DIR...`: combine shard results of one study.

use anyhow::{Context, Result};
use hillbatch::montecarlo::{report, shard};
use std::path::PathBuf;

/// Arguments of `hillbatch merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Shard output directories (or their state.json files).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output directory of the merged study.
    #[arg(long, value_name = "DIR", default_value = "montecarlo_merged")]
    out: PathBuf,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let mut accs = Vec::new();
    for p in &a.shards {
        accs.push(shard::load_state(p).with_context(|| format!("reading shard {}", p.display()))?);
    }
    let acc = shard::merge_all(accs)?;
    let n = acc.settings.samples;
    let done = acc.n_done();
    if done < n {
        eprintln!(
            "note: the shards cover {done} of {n} muscles (missing shards, or a run stopped early)"
        );
    }
    let (rep, files) =
        report::write_all(&a.out, &acc).with_context(|| format!("writing {}", a.out.display()))?;
    out!("{}", report::summary_table(&acc, &rep));
    if !rep.params.is_empty() {
        out!("{}", report::sensitivity_table(&rep));
    }
    for f in &files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
