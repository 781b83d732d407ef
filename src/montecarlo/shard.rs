//! Shards: `--shard k/n` runs the k-th (0-based) of n disjoint, contiguous
//! index ranges `[⌊kN/n⌋, ⌊(k+1)N/n⌋)`; each writes its full accumulator to
//! `state.json` (f64 written shortest-round-trip, so it reads back exactly).
//! `hillbatch merge` adds the accumulators: counts and histograms add
//! exactly, moments and co-moments merge pairwise (equal to one run's up to
//! f64 round-off), the Spearman subsample is the union (the same muscles
//! one run keeps), so the merged quantiles equal one run's exactly when
//! every shard ran on the same backend (the pilot that sets the histogram
//! edges is the same muscles `0..pilot` in every shard).

use super::Accum;
use crate::error::{Error, Result};
use std::path::Path;

/// Parses `k/n` (0 ≤ k < n).
pub fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || {
        Error::setting(
            "--shard",
            format!("expected k/n with 0 <= k < n (e.g. 0/4), got `{s}`"),
        )
    };
    let (a, b) = s.split_once('/').ok_or_else(bad)?;
    let k: u64 = a.trim().parse().map_err(|_| bad())?;
    let n: u64 = b.trim().parse().map_err(|_| bad())?;
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Index range `[lo, hi)` of shard `k` of `n` over `total` muscles.
pub fn shard_range(k: u64, n: u64, total: u64) -> (u64, u64) {
    let f = |k: u64| ((k as u128 * total as u128) / n as u128) as u64;
    (f(k), f(k + 1))
}

/// Writes an accumulator as JSON.
pub fn save_state(path: &Path, acc: &Accum) -> Result<()> {
    let f = std::fs::File::create(path).map_err(|source| Error::Io {
        path: path.display().to_string(),
        source,
    })?;
    serde_json::to_writer(std::io::BufWriter::new(f), acc)
        .map_err(|e| Error::Spec(format!("{}: {e}", path.display())))
}

/// Reads an accumulator written by [`save_state`] (a `state.json`, or a
/// directory holding one).
pub fn load_state(path: &Path) -> Result<Accum> {
    let p = if path.is_dir() {
        path.join("state.json")
    } else {
        path.to_path_buf()
    };
    let f = std::fs::File::open(&p).map_err(|source| Error::Io {
        path: p.display().to_string(),
        source,
    })?;
    serde_json::from_reader(std::io::BufReader::new(f)).map_err(|e| {
        Error::Spec(format!(
            "{}: not a Monte Carlo state file: {e}",
            p.display()
        ))
    })
}

/// Merges accumulators (in the given order).
pub fn merge_all(accs: Vec<Accum>) -> Result<Accum> {
    let mut it = accs.into_iter();
    let mut a = it
        .next()
        .ok_or_else(|| Error::setting("merge", "give at least one shard result"))?;
    for b in it {
        a.merge(&b)?;
    }
    Ok(a)
}
