//! Population size against memory, checked when a spec is read (before any
//! allocation), so that `muscles = 10000000000` is an error naming
//! `muscles` and the limit instead of an abort in the allocator.

use crate::error::{Error, Result};

/// Bytes of host memory available to this process: `MemAvailable` of
/// `/proc/meminfo` (Linux), else 16 GiB; `HILLBATCH_MEMORY_BYTES` overrides.
pub fn available_bytes() -> u64 {
    if let Some(b) = std::env::var("HILLBATCH_MEMORY_BYTES")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
    {
        return b;
    }
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            let l = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kb: u64 = l.split_whitespace().nth(1)?.parse().ok()?;
            Some(kb * 1024)
        })
        .unwrap_or(16 << 30)
}

/// Host bytes one muscle takes through a run, roughly: its parameters and
/// states twice (population and packed plan), its summaries and status, and
/// its `values` recorded values twice (per-muscle buffers and the results).
pub fn bytes_per_muscle(params: usize, states: usize, values: u64) -> u64 {
    8 * (2 * params as u64 + 3 * states as u64 + 8) + 16u64.saturating_mul(values)
}

/// Checks a population of `n` muscles (`per` bytes each, see
/// [`bytes_per_muscle`]) against the available memory; the error names
/// `field` and the largest population that fits.
pub fn check_population(field: &str, n: u64, per: u64) -> Result<()> {
    let avail = available_bytes();
    let need = (n as u128) * (per.max(1) as u128);
    if need > avail as u128 {
        let max = avail / per.max(1);
        return Err(Error::setting(
            field,
            format!(
                "{n} muscles need about {:.3e} bytes of memory ({per} bytes each: parameters, states, results and recorded values) \
                 but {:.3e} bytes are available: the limit here is {max} muscles \
                 (run fewer, record fewer channels or less often, or split the work with a Monte Carlo study's --shard)",
                need as f64, avail as f64
            ),
        ));
    }
    Ok(())
}

/// Checks the recorded values of `n` muscles against the available memory
/// before [`check_population`], so that a tiny `dt` (or `record.every = 1`
/// over a long run) is an error naming `protocol.dt` and the step and record
/// counts, not `muscles`: `base` is one muscle's bytes without recordings,
/// `steps` the run's steps, `records` the records per channel, `channels`
/// the recorded channels.
pub fn check_recording(
    n: u64,
    base: u64,
    steps: f64,
    every: u64,
    records: u64,
    channels: usize,
) -> Result<()> {
    let avail = available_bytes() as u128;
    let values = records.saturating_mul(channels as u64);
    let rec = 16u128 * values as u128;
    let fits_bare = (n as u128) * (base.max(1) as u128) <= avail;
    if fits_bare && (n as u128) * (base as u128 + rec) > avail {
        return Err(Error::setting(
            "protocol.dt",
            format!(
                "{steps:.3e} steps, recording {channels} channel(s) every {every} step(s), keep {records:.3e} records \
                 ({values:.3e} values, {:.3e} bytes) per muscle: {n} muscles need about {:.3e} bytes but {:.3e} are available \
                 (raise protocol.dt or protocol.record.every, or record fewer channels)",
                rec as f64,
                (n as u128 * (base as u128 + rec)) as f64,
                avail as f64
            ),
        ));
    }
    Ok(())
}
