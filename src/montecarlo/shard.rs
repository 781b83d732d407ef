//! Shards: `--shard k/n` runs the k-th (0-based) of n disjoint, contiguous
//! index ranges `[⌊kN/n⌋, ⌊(k+1)N/n⌋)`; each writes its full accumulator to
//! `state.bin` (binary, versioned and checksummed, see [`super::state`]; f64
//! stored as bits, so it reads back exactly). A merged state is a state too
//! (merges can be merged: tree merges).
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

/// File name of a study's state in its output directory.
pub const STATE_FILE: &str = "state.bin";

/// Writes an accumulator as a binary state ([`super::state`]), atomically.
pub fn save_state(path: &Path, acc: &Accum) -> Result<()> {
    crate::atomic::write_bytes(path, &super::state::encode(acc)).map(|_| ())
}

/// Reads a state written by [`save_state`] (a `state.bin`, or a directory
/// holding one), refusing a failed checksum or inconsistent contents.
pub fn load_state(path: &Path) -> Result<Accum> {
    let p = if path.is_dir() {
        path.join(STATE_FILE)
    } else {
        path.to_path_buf()
    };
    let b = crate::error::read_bounded(&p, crate::error::MAX_STATE_BYTES)?;
    let mut a = super::state::decode(&b).map_err(|e| match e {
        Error::Spec(m) => Error::Spec(format!("{}: {m}", p.display())),
        e => e,
    })?;
    a.sub.sort_by_key(|(i, _)| *i);
    Ok(a)
}

/// Merges the states at `paths` one at a time (memory: the running total
/// plus one state), naming the file that does not fit.
pub fn merge_files(paths: &[impl AsRef<Path>]) -> Result<Accum> {
    let mut acc: Option<Accum> = None;
    for p in paths {
        let p = p.as_ref();
        let b = load_state(p)?;
        match &mut acc {
            None => acc = Some(b),
            Some(a) => a.merge(&b).map_err(|e| match e {
                Error::InvalidSetting { field, reason } => Error::InvalidSetting {
                    field,
                    reason: format!("{}: {reason}", p.display()),
                },
                e => e,
            })?,
        }
    }
    acc.ok_or_else(|| Error::setting("merge", "give at least one shard result"))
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
