//! The binary, checksummed Monte Carlo state (`state.bin`): the exact
//! accumulator of a (partial, sharded or merged) study, for `hillbatch
//! merge` and `hillbatch montecarlo --resume`.
//!
//! Layout (little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `HILLMCST` |
//! | 4 | format version ([`VERSION`]) |
//! | 8 | payload length `L` |
//! | `L` | payload: study identity (fingerprint, settings, the hash of each part of the study), then the statistics |
//! | 8 | checksum: FNV-1a 64 of magic, version, length and payload |
//!
//! The checksum covers the content and the study identity, so a state that
//! was edited or truncated is refused. f64 values are stored as their bits
//! (they read back exactly); integers as LEB128 varints; histogram counts
//! run-length encode their zero bins, so a shard's state is a few hundred
//! kB whatever its size (the JSON state was about 20 MB). After decoding,
//! every shape and count is checked against the others ([`validate`]).

use super::sample::{Design, Policy};
use super::{Accum, Settings, SUMMARIES};
use crate::error::{Error, Result};
use crate::stats::{CoMoments, Hist, Moments};

/// File magic.
pub const MAGIC: &[u8; 8] = b"HILLMCST";
/// Format version written. Version 2 added the Sobol' settings and sums
/// at the end of the payload; version 1 states (no Sobol' part) still read.
pub const VERSION: u32 = 2;

/// FNV-1a 64-bit hash of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

struct W(Vec<u8>);

impl W {
    fn var(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.0.push(b);
                return;
            }
            self.0.push(b | 0x80);
        }
    }
    fn f(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    fn u(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn s(&mut self, s: &str) {
        self.var(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn fs(&mut self, v: &[f64]) {
        self.var(v.len() as u64);
        for &x in v {
            self.f(x);
        }
    }
    fn strs(&mut self, v: &[String]) {
        self.var(v.len() as u64);
        for x in v {
            self.s(x);
        }
    }
    fn mo(&mut self, m: &Moments) {
        self.var(m.n);
        self.f(m.mean);
        self.f(m.m2);
        self.f(m.min);
        self.f(m.max);
    }
    fn hist(&mut self, h: &Hist) {
        self.f(h.lo);
        self.f(h.hi);
        self.var(h.counts.len() as u64);
        let mut i = 0;
        while i < h.counts.len() {
            if h.counts[i] == 0 {
                let j = h.counts[i..]
                    .iter()
                    .position(|&c| c != 0)
                    .map_or(h.counts.len(), |k| i + k);
                self.var(0);
                self.var((j - i) as u64);
                i = j;
            } else {
                self.var(h.counts[i]);
                i += 1;
            }
        }
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}

fn bad(what: impl Into<String>) -> Error {
    Error::Spec(format!("Monte Carlo state: {}", what.into()))
}

impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.b.len() - self.at < n {
            return Err(bad("truncated"));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn var(&mut self) -> Result<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.take(1)?[0];
            v |= ((b & 0x7f) as u64) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(bad("bad integer"))
    }
    /// A length whose items take at least `min` bytes each.
    fn len(&mut self, min: usize) -> Result<usize> {
        let n = self.var()?;
        let left = (self.b.len() - self.at) as u64;
        if n.saturating_mul(min.max(1) as u64) > left {
            return Err(bad(format!(
                "a length of {n} does not fit the {left} bytes left"
            )));
        }
        Ok(n as usize)
    }
    fn f(&mut self) -> Result<f64> {
        let b = self.take(8)?;
        Ok(f64::from_bits(u64::from_le_bytes(
            b.try_into().unwrap_or([0; 8]),
        )))
    }
    fn u(&mut self) -> Result<u64> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }
    fn s(&mut self) -> Result<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| bad("a name is not UTF-8"))
    }
    fn fs(&mut self) -> Result<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f()).collect()
    }
    fn strs(&mut self) -> Result<Vec<String>> {
        let n = self.len(1)?;
        (0..n).map(|_| self.s()).collect()
    }
    fn mo(&mut self) -> Result<Moments> {
        Ok(Moments {
            n: self.var()?,
            mean: self.f()?,
            m2: self.f()?,
            min: self.f()?,
            max: self.f()?,
        })
    }
    fn hist(&mut self) -> Result<Hist> {
        let lo = self.f()?;
        let hi = self.f()?;
        let n = self.len(0)?;
        if n > super::super::backend::gpu_reduce::MAX_BINS + 2 {
            return Err(bad(format!("a histogram of {n} bins")));
        }
        let mut counts = Vec::with_capacity(n);
        while counts.len() < n {
            let v = self.var()?;
            if v == 0 {
                let run = self.var()?;
                if run == 0 || run > (n - counts.len()) as u64 {
                    return Err(bad("bad run of empty bins"));
                }
                counts.resize(counts.len() + run as usize, 0);
            } else {
                counts.push(v);
            }
        }
        Ok(Hist { lo, hi, counts })
    }
}

fn encode_payload(a: &Accum) -> Vec<u8> {
    let mut w = W(Vec::new());
    // identity
    w.u(a.fingerprint);
    let s = &a.settings;
    w.var(s.samples);
    w.u(s.seed);
    w.var(match s.design {
        Design::Random => 0,
        Design::LatinHypercube => 1,
        Design::Sobol => 2,
    });
    w.var(match s.policy {
        Policy::Flag => 0,
        Policy::Truncate => 1,
        Policy::Resample => 2,
    });
    w.fs(&s.quantiles);
    w.var(s.bins as u64);
    w.var(s.chunk.map_or(0, |c| c as u64 + 1));
    w.var(s.subsample as u64);
    w.var(s.pilot as u64);
    w.var(a.identity.len() as u64);
    for (k, h) in &a.identity {
        w.s(k);
        w.u(*h);
    }
    w.s(&a.model);
    w.s(&a.backend);
    w.strs(&a.params);
    w.fs(&a.nominal);
    w.strs(&a.channels);
    w.fs(&a.times);
    // statistics
    w.var(a.traj.len() as u64);
    for c in &a.traj {
        w.var(c.len() as u64);
        for m in c {
            w.mo(m);
        }
    }
    w.var(a.traj_hist.len() as u64);
    for c in &a.traj_hist {
        w.var(c.len() as u64);
        for h in c {
            w.hist(h);
        }
    }
    w.var(a.summary.len() as u64);
    for m in &a.summary {
        w.mo(m);
    }
    w.var(a.summary_hist.len() as u64);
    for h in &a.summary_hist {
        w.hist(h);
    }
    w.var(a.param_moments.len() as u64);
    for m in &a.param_moments {
        w.mo(m);
    }
    w.var(a.co.n);
    w.fs(&a.co.mean);
    w.fs(&a.co.c);
    w.var(a.sub.len() as u64);
    for (i, v) in &a.sub {
        w.var(*i);
        w.fs(v);
    }
    w.var(a.ranges.len() as u64);
    for &(lo, hi) in &a.ranges {
        w.var(lo);
        w.var(hi);
    }
    w.var(a.span.0);
    w.var(a.span.1);
    w.var(a.n_ok);
    w.var(a.n_invalid);
    w.var(a.n_diverged);
    w.var(a.redraws);
    w.u(a.checksum);
    // version 2: the Sobol' part
    match (&s.sobol, &a.sobol) {
        (Some(so), Some(sums)) => {
            w.var(1);
            w.var(so.base);
            w.var(so.second_order as u64);
            w.var(so.bootstrap as u64);
            w.f(so.confidence);
            w.var(sums.d as u64);
            w.u(sums.seed);
            w.fs(&sums.shift);
            for &e in &sums.exps {
                w.u(e as i64 as u64);
            }
            for &o in &sums.overflow {
                w.var(o);
            }
            w.var(sums.groups);
            w.var(sums.sums.len() as u64);
            for &x in &sums.sums {
                w.u(x as u64);
                w.u((x >> 64) as u64);
            }
        }
        _ => w.var(0),
    }
    w.0
}

fn decode_payload(b: &[u8], version: u32) -> Result<Accum> {
    let mut r = R { b, at: 0 };
    let fingerprint = r.u()?;
    let samples = r.var()?;
    let seed = r.u()?;
    let design = match r.var()? {
        0 => Design::Random,
        1 => Design::LatinHypercube,
        2 => Design::Sobol,
        d => return Err(bad(format!("unknown design code {d}"))),
    };
    let policy = match r.var()? {
        0 => Policy::Flag,
        1 => Policy::Truncate,
        2 => Policy::Resample,
        p => return Err(bad(format!("unknown policy code {p}"))),
    };
    let quantiles = r.fs()?;
    let bins = r.var()? as usize;
    let chunk = match r.var()? {
        0 => None,
        c => Some((c - 1) as usize),
    };
    let subsample = r.var()? as usize;
    let pilot = r.var()? as usize;
    let ni = r.len(9)?;
    let mut identity = Vec::with_capacity(ni);
    for _ in 0..ni {
        let k = r.s()?;
        identity.push((k, r.u()?));
    }
    let model = r.s()?;
    let backend = r.s()?;
    let params = r.strs()?;
    let nominal = r.fs()?;
    let channels = r.strs()?;
    let times = r.fs()?;
    let nc = r.len(1)?;
    let mut traj = Vec::with_capacity(nc);
    for _ in 0..nc {
        let n = r.len(33)?;
        traj.push((0..n).map(|_| r.mo()).collect::<Result<Vec<_>>>()?);
    }
    let nc = r.len(1)?;
    let mut traj_hist = Vec::with_capacity(nc);
    for _ in 0..nc {
        let n = r.len(18)?;
        traj_hist.push((0..n).map(|_| r.hist()).collect::<Result<Vec<_>>>()?);
    }
    let n = r.len(33)?;
    let summary = (0..n).map(|_| r.mo()).collect::<Result<Vec<_>>>()?;
    let n = r.len(18)?;
    let summary_hist = (0..n).map(|_| r.hist()).collect::<Result<Vec<_>>>()?;
    let n = r.len(33)?;
    let param_moments = (0..n).map(|_| r.mo()).collect::<Result<Vec<_>>>()?;
    let co = CoMoments {
        n: r.var()?,
        mean: r.fs()?,
        c: r.fs()?,
    };
    let n = r.len(2)?;
    let mut sub = Vec::with_capacity(n);
    for _ in 0..n {
        let i = r.var()?;
        sub.push((i, r.fs()?));
    }
    let n = r.len(2)?;
    let mut ranges = Vec::with_capacity(n);
    for _ in 0..n {
        let lo = r.var()?;
        ranges.push((lo, r.var()?));
    }
    let span = (r.var()?, r.var()?);
    let mut a = Accum {
        fingerprint,
        identity,
        settings: Settings {
            samples,
            seed,
            design,
            policy,
            quantiles,
            bins,
            chunk,
            subsample,
            pilot,
            sobol: None,
        },
        model,
        backend,
        params,
        nominal,
        channels,
        times,
        traj,
        traj_hist,
        summary,
        summary_hist,
        param_moments,
        co,
        sub,
        ranges,
        span,
        n_ok: r.var()?,
        n_invalid: r.var()?,
        n_diverged: r.var()?,
        redraws: r.var()?,
        checksum: r.u()?,
        sobol: None,
    };
    if version >= 2 && r.var()? == 1 {
        let base = r.var()?;
        let second_order = r.var()? == 1;
        let bootstrap = r.var()? as usize;
        let confidence = r.f()?;
        let d = r.var()? as usize;
        let seed = r.u()?;
        let shift = r.fs()?;
        let exps = (0..shift.len())
            .map(|_| r.u().map(|e| e as i64 as i32))
            .collect::<Result<Vec<i32>>>()?;
        let overflow = (0..shift.len())
            .map(|_| r.var())
            .collect::<Result<Vec<u64>>>()?;
        let groups = r.var()?;
        let n = r.len(16)?;
        let sums = (0..n)
            .map(|_| Ok(r.u()? as i128 | ((r.u()? as i128) << 64)))
            .collect::<Result<Vec<i128>>>()?;
        let width = super::saltelli::width(d.min(1 << 16), second_order);
        if d != a.params.len()
            || sums.len() != shift.len() * super::saltelli::BATCHES * width
            || shift.len() != SUMMARIES.len() + a.channels.len() * a.times.len()
        {
            return Err(bad(format!(
                "field `sobol`: {} sums of {} quantities for {d} parameters",
                sums.len(),
                shift.len()
            )));
        }
        a.settings.sobol = Some(super::saltelli::SobolSettings {
            base,
            second_order,
            bootstrap,
            confidence,
        });
        a.sobol = Some(super::saltelli::Sums {
            d,
            second_order,
            width,
            seed,
            shift,
            exps,
            sums,
            overflow,
            groups,
        });
    }
    if r.at != b.len() {
        return Err(bad(format!("{} bytes after the end", b.len() - r.at)));
    }
    validate(&a)?;
    Ok(a)
}

/// Checks that the shapes and counts of a decoded state agree with each
/// other (so no later step can index out of bounds or divide by zero).
pub fn validate(a: &Accum) -> Result<()> {
    let s = &a.settings;
    let (p, nc, nr) = (a.params.len(), a.channels.len(), a.times.len());
    let fail = |f: &str, why: String| Err(bad(format!("field `{f}`: {why}")));
    if s.samples == 0 {
        return fail("samples", "0".into());
    }
    if !(2..=crate::backend::gpu_reduce::MAX_BINS).contains(&s.bins) {
        return fail(
            "bins",
            format!(
                "{} outside [2, {}]",
                s.bins,
                crate::backend::gpu_reduce::MAX_BINS
            ),
        );
    }
    if s.quantiles.is_empty() || s.quantiles.iter().any(|q| !(*q > 0.0 && *q < 1.0)) {
        return fail("quantiles", format!("{:?}", s.quantiles));
    }
    // per parameter and per channel: as many rows of each kind as names
    let counts = [
        (
            "params",
            p,
            [
                (a.nominal.len(), "nominal values"),
                (a.param_moments.len(), "moments"),
            ],
        ),
        (
            "channels",
            nc,
            [
                (a.traj.len(), "moment rows"),
                (a.traj_hist.len(), "histogram rows"),
            ],
        ),
    ];
    for (field, names, [(n1, what1), (n2, what2)]) in counts {
        if n1 != names || n2 != names {
            return fail(field, format!("{names} names, {n1} {what1}, {n2} {what2}"));
        }
    }
    if a.traj.iter().any(|c| c.len() != nr) || a.traj_hist.iter().any(|c| c.len() != nr) {
        return fail(
            "times",
            format!("{nr} record times but rows of another length"),
        );
    }
    if a.summary.len() != SUMMARIES.len() || a.summary_hist.len() != SUMMARIES.len() {
        return fail("summary", format!("{} summaries", a.summary.len()));
    }
    let moments = a
        .traj
        .iter()
        .flatten()
        .chain(&a.summary)
        .chain(&a.param_moments);
    for m in moments {
        if m.n > 0
            && (m.min.is_nan() || m.max.is_nan() || m.min > m.max || m.m2.is_nan() || m.m2 < 0.0)
        {
            return fail(
                "moments",
                format!(
                    "min {} max {} M2 {} over {} values",
                    m.min, m.max, m.m2, m.n
                ),
            );
        }
    }
    let hists = a.traj_hist.iter().flatten().chain(&a.summary_hist);
    for h in hists {
        if h.counts.len() != s.bins + 2 || !h.lo.is_finite() || !h.hi.is_finite() || h.lo >= h.hi {
            return fail(
                "histogram",
                format!(
                    "[{}, {}) with {} slots for {} bins",
                    h.lo,
                    h.hi,
                    h.counts.len(),
                    s.bins
                ),
            );
        }
    }
    let d = p + SUMMARIES.len();
    if a.co.mean.len() != d || a.co.c.len() != d * d {
        return fail(
            "co-moments",
            format!("dimension {} for {d} quantities", a.co.mean.len()),
        );
    }
    if a.sub.iter().any(|(i, v)| v.len() != d || *i >= s.samples) {
        return fail("subsample", "a row of the wrong length or index".into());
    }
    let mut ranges = a.ranges.clone();
    ranges.sort();
    for (k, &(lo, hi)) in ranges.iter().enumerate() {
        if lo >= hi || hi > s.samples || (k > 0 && ranges[k - 1].1 > lo) {
            return fail(
                "ranges",
                format!(
                    "[{lo}, {hi}) is empty, outside [0, {}) or overlaps",
                    s.samples
                ),
            );
        }
    }
    if a.span.0 > a.span.1 || a.span.1 > s.samples {
        return fail("span", format!("[{}, {})", a.span.0, a.span.1));
    }
    let done = a.n_done();
    let counted = a
        .n_ok
        .checked_add(a.n_invalid)
        .and_then(|x| x.checked_add(a.n_diverged));
    if counted != Some(done) {
        return fail(
            "n_ok",
            format!(
                "ok {} + invalid {} + diverged {} is not the {done} muscles done",
                a.n_ok, a.n_invalid, a.n_diverged
            ),
        );
    }
    if a.co.n != a.n_ok || a.summary.iter().any(|m| m.n != a.n_ok) {
        return fail(
            "n_ok",
            format!("{} muscles ok but the statistics hold {}", a.n_ok, a.co.n),
        );
    }
    Ok(())
}

/// Encodes a state (magic, version, payload, checksum).
pub fn encode(a: &Accum) -> Vec<u8> {
    let payload = encode_payload(a);
    let mut out = Vec::with_capacity(payload.len() + 28);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let h = fnv1a(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

/// Decodes a state, refusing a wrong magic or version, a failed checksum,
/// or contents that do not agree with each other.
pub fn decode(b: &[u8]) -> Result<Accum> {
    if b.len() < 28 || &b[..8] != MAGIC {
        return Err(bad(
            "not a hillbatch Monte Carlo state (no HILLMCST header)",
        ));
    }
    let version = u32::from_le_bytes([b[8], b[9], b[10], b[11]]);
    if version != VERSION && version != 1 {
        return Err(bad(format!(
            "format version {version}; this hillbatch reads version {VERSION}"
        )));
    }
    let mut l = [0u8; 8];
    l.copy_from_slice(&b[12..20]);
    let len = u64::from_le_bytes(l);
    if len != (b.len() - 28) as u64 {
        return Err(bad(format!(
            "the payload should be {len} bytes, the file holds {} (truncated or extended)",
            b.len() - 28
        )));
    }
    let end = 20 + len as usize;
    let mut c = [0u8; 8];
    c.copy_from_slice(&b[end..end + 8]);
    let want = u64::from_le_bytes(c);
    let got = fnv1a(&b[..end]);
    if want != got {
        return Err(bad(format!(
            "checksum mismatch (stored {want:016x}, content {got:016x}): the file was changed or damaged after it was written"
        )));
    }
    decode_payload(&b[20..end], version)
}
