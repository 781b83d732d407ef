//! Streaming statistics that merge exactly: moments (Chan et al.'s pairwise
//! update, f64), fixed-bin histograms for quantiles, co-moment matrices for
//! regression, and a keyed subsample for rank correlations.
//!
//! Monte Carlo's statistics (`montecarlo::stats`, re-exported there), kept
//! in the bottom layer (it needs only [`crate::error`]) so that the GPU
//! reduction ([`crate::backend::gpu_reduce`]) merges into them from below.
//!
//! **Quantiles** come from a histogram of `bins` equal bins on `[lo, hi)`
//! plus an underflow and an overflow bin, one histogram per quantity and
//! record time. The edges are set from a pilot run (muscles `0..pilot` of
//! the population, the same in every shard): the pilot's range at that
//! record, widened by 25 % on each side and rounded outwards to a round
//! number. Inside `[lo, hi)` a reported quantile lies in the same bin
//! as the empirical one, so its error is at most one bin width
//! `w = (hi − lo)/bins` (reported in `stats.csv` as `bin_width`); a quantile
//! that falls in the under- or overflow bin is interpolated between the
//! exact minimum (maximum) and the edge. Histograms with identical edges
//! merge exactly by adding counts, so merged shards give exactly the
//! quantiles of one run.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Count, mean, sum of squared deviations, min and max of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    /// Number of values.
    pub n: u64,
    /// Mean.
    pub mean: f64,
    /// Σ (x − mean)².
    pub m2: f64,
    /// Smallest value (`f64::MAX` when empty).
    pub min: f64,
    /// Largest value (`-f64::MAX` when empty).
    pub max: f64,
}

impl Default for Moments {
    fn default() -> Self {
        Moments {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::MAX,
            max: -f64::MAX,
        }
    }
}

impl Moments {
    /// Moments of `xs` (two passes, f64).
    pub fn of(xs: impl Iterator<Item = f64> + Clone) -> Self {
        let (mut n, mut s, mut mn, mut mx) = (0u64, 0.0, f64::MAX, -f64::MAX);
        for x in xs.clone() {
            n += 1;
            s += x;
            mn = mn.min(x);
            mx = mx.max(x);
        }
        if n == 0 {
            return Moments::default();
        }
        let mean = s / n as f64;
        let m2 = xs.map(|x| (x - mean) * (x - mean)).sum();
        Moments {
            n,
            mean,
            m2,
            min: mn,
            max: mx,
        }
    }
    /// From shifted partial sums `s1 = Σ(x − shift)`, `s2 = Σ(x − shift)²`.
    pub fn from_shifted(n: u64, shift: f64, s1: f64, s2: f64, min: f64, max: f64) -> Self {
        if n == 0 {
            return Moments::default();
        }
        let nf = n as f64;
        Moments {
            n,
            mean: shift + s1 / nf,
            m2: (s2 - s1 * s1 / nf).max(0.0),
            min,
            max,
        }
    }
    /// Merges `o` into `self` (Chan, Golub & LeVeque's pairwise update).
    pub fn merge(&mut self, o: &Moments) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *o;
            return;
        }
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let d = o.mean - self.mean;
        self.mean += d * nb / n;
        self.m2 += o.m2 + d * d * na * nb / n;
        self.n = self.n.saturating_add(o.n);
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
    /// Sample variance (n − 1 denominator; 0 for n < 2).
    pub fn var(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }
    /// Sample standard deviation.
    pub fn sd(&self) -> f64 {
        self.var().sqrt()
    }
}

/// Fixed-bin histogram: `counts[0]` below `lo`, `counts[1..=bins]` the bins,
/// `counts[bins + 1]` at or above `hi`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hist {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Counts (length bins + 2).
    pub counts: Vec<u64>,
}

impl Hist {
    /// An empty histogram.
    pub fn new(lo: f64, hi: f64, bins: usize) -> Self {
        Hist {
            lo,
            hi,
            counts: vec![0; bins + 2],
        }
    }
    /// Number of inner bins.
    pub fn bins(&self) -> usize {
        self.counts.len() - 2
    }
    /// Bin width.
    pub fn width(&self) -> f64 {
        (self.hi - self.lo) / self.bins() as f64
    }
    /// Index in `counts` of value `x`.
    pub fn slot(&self, x: f64) -> usize {
        let nb = self.bins();
        if x < self.lo {
            0
        } else if x >= self.hi {
            nb + 1
        } else {
            1 + (((x - self.lo) / self.width()) as usize).min(nb - 1)
        }
    }
    /// Adds a value.
    pub fn add(&mut self, x: f64) {
        let s = self.slot(x);
        self.counts[s] += 1;
    }
    /// Adds another histogram with the same edges.
    pub fn merge(&mut self, o: &Hist) -> Result<()> {
        if self.lo != o.lo || self.hi != o.hi || self.counts.len() != o.counts.len() {
            return Err(Error::setting(
                "merge",
                format!(
                    "histogram edges differ ([{}, {}) x {} vs [{}, {}) x {}): \
                     the shards did not run the same study on the same backend",
                    self.lo,
                    self.hi,
                    self.bins(),
                    o.lo,
                    o.hi,
                    o.bins()
                ),
            ));
        }
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a = a.saturating_add(*b);
        }
        Ok(())
    }
    /// Quantile `q` ∈ [0, 1] at rank `q·n`, linear within the bin; `min`
    /// and `max` (exact) bound the under- and overflow bins. NaN if empty.
    pub fn quantile(&self, q: f64, min: f64, max: f64) -> f64 {
        let n: u64 = self.counts.iter().fold(0u64, |a, &c| a.saturating_add(c));
        if n == 0 || min.is_nan() || max.is_nan() || min > max {
            return f64::NAN;
        }
        let target = (q * n as f64).clamp(0.0, n as f64);
        let nb = self.bins();
        let w = self.width();
        let mut cum = 0.0;
        for (s, &c) in self.counts.iter().enumerate() {
            let c = c as f64;
            if c > 0.0 && cum + c >= target {
                let (a, b) = if s == 0 {
                    (min, self.lo.max(min))
                } else if s == nb + 1 {
                    (self.hi.min(max), max)
                } else {
                    let a = self.lo + (s - 1) as f64 * w;
                    (a.max(min), (a + w).min(max))
                };
                return (a + (b - a) * ((target - cum) / c)).clamp(min, max);
            }
            cum += c;
        }
        max
    }
}

/// Histogram edges around a pilot range: widened by 25 % each side and
/// rounded outwards to a multiple of a power of ten below the span.
pub fn nice_edges(min: f64, max: f64) -> (f64, f64) {
    if !(min.is_finite() && max.is_finite()) || min > max {
        return (0.0, 1.0);
    }
    let span = max - min;
    let span = if span > 0.0 {
        span
    } else {
        (min.abs() * 0.1).max(1e-12)
    };
    let (a, b) = (min - 0.25 * span, max + 0.25 * span);
    let unit = 10f64.powf((1.5 * span).log10().floor() - 1.0);
    let (lo, hi) = ((a / unit).floor() * unit, (b / unit).ceil() * unit);
    if lo < hi {
        (lo, hi)
    } else {
        (a, b)
    }
}

/// Means and co-moment matrix `C = Σ (z − mean)(z − mean)ᵀ` of vectors `z`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoMoments {
    /// Number of vectors.
    pub n: u64,
    /// Mean vector.
    pub mean: Vec<f64>,
    /// Row-major `d × d` co-moments.
    pub c: Vec<f64>,
}

impl CoMoments {
    /// Empty, dimension `d`.
    pub fn new(d: usize) -> Self {
        CoMoments {
            n: 0,
            mean: vec![0.0; d],
            c: vec![0.0; d * d],
        }
    }
    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }
    /// Co-moments of the rows `j` of columns `cols` where `keep[j]` (two passes).
    pub fn of(cols: &[&[f64]], keep: &[bool]) -> Self {
        let d = cols.len();
        let mut m = CoMoments::new(d);
        let n = keep.iter().filter(|&&k| k).count();
        if n == 0 {
            return m;
        }
        m.n = n as u64;
        for (k, c) in cols.iter().enumerate() {
            m.mean[k] = c
                .iter()
                .zip(keep)
                .filter(|(_, &k)| k)
                .map(|(x, _)| x)
                .sum::<f64>()
                / n as f64;
        }
        for a in 0..d {
            for b in a..d {
                let (ma, mb) = (m.mean[a], m.mean[b]);
                let s: f64 = cols[a]
                    .iter()
                    .zip(cols[b].iter())
                    .zip(keep)
                    .filter(|(_, &k)| k)
                    .map(|((x, y), _)| (x - ma) * (y - mb))
                    .sum();
                m.c[a * d + b] = s;
                m.c[b * d + a] = s;
            }
        }
        m
    }
    /// Merges `o` (pairwise update of the mean and co-moments).
    pub fn merge(&mut self, o: &CoMoments) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = o.clone();
            return;
        }
        let d = self.dim();
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let delta: Vec<f64> = (0..d).map(|k| o.mean[k] - self.mean[k]).collect();
        for a in 0..d {
            for b in 0..d {
                self.c[a * d + b] += o.c[a * d + b] + delta[a] * delta[b] * na * nb / n;
            }
        }
        for k in 0..d {
            self.mean[k] += delta[k] * nb / n;
        }
        self.n = self.n.saturating_add(o.n);
    }
}
