//! Variance-based (Sobol') sensitivity indices: Saltelli's design and
//! streamed, mergeable estimators (`[montecarlo.sobol]`).
//!
//! **Design.** With `d` uncertain parameters and `N` base samples the study
//! runs `N·(d + 2)` muscles (`N·(2d + 2)` with second-order indices), one
//! group of consecutive muscles per base sample in SALib's order (see
//! [`super::sample::Saltelli`]). Shards, chunks and resumed gaps split the
//! muscles only between groups.
//!
//! **Estimators**, for every quantity `y` (each summary, and each recorded
//! channel at each record time), over the `n` base samples whose whole
//! group ran (`f_A`, `f_B`, `f_ABi`, `f_BAi` the outputs of the group's
//! members; `m` the mean of all the group outputs, `V` the variance of the
//! `2n` values `f_A`, `f_B`, population form):
//!
//! - first order, Saltelli et al. 2010 (doi:10.1016/j.cpc.2009.09.018, table 2 (b)):
//!   `S_i = mean((f_B − m)(f_ABi − f_A)) / V`;
//! - total, Jansen 1999 (doi:10.1016/S0010-4655(98)00154-4), as in Saltelli 2010 table 2 (f):
//!   `S_Ti = mean((f_A − f_ABi)²) / (2V)`;
//! - second order, Saltelli 2002 (doi:10.1016/S0010-4655(02)00280-1):
//!   `S_ij = mean((f_BAi − m)(f_ABj − m) − (f_A − m)(f_B − m)) / V − S_i − S_j`.
//!
//! These are the estimators of `SALib.analyze.sobol` (1.6), which centres
//! the outputs by their mean before it applies them; they are computed here
//! from streamed sums, so the same outputs give the same indices up to
//! round-off.
//!
//! **Sums.** Each quantity keeps its sums in [`BATCHES`] batches (a base
//! sample's batch is a keyed hash of its index), from outputs shifted by
//! the pilot's mean of that quantity (the pilot is the same muscles in every
//! shard, so shards of one backend share the shifts). The sums are exact:
//! each term (an output, or a product of two) is rounded to a fixed-point
//! grid and added as an `i128`. The grid step is 2^-[`FRAC`] of the
//! quantity's scale `2^e`, or of `2^(2e)` for products, and `2^e` is at
//! least 4 × the pilot's largest deviation from its mean. That rounding is
//! far below the f64 round-off of the terms themselves. Integer sums do
//! not depend on the order of addition, so chunks, shards and merges give
//! bit-identical sums, and so bit-identical indices. The headroom is
//! [`HEADROOM`] bits per term: an output more than 32 × the grid's scale
//! from the shift does not fit. It is counted in [`Sums::overflow`] and
//! makes that quantity's indices NaN, and the report names it.
//!
//! **Confidence intervals.** A keyed bootstrap over the batches: `R`
//! resamples of the batches with replacement, the indices of each; the
//! half-width is `z · sd` of the `R` estimates, `z` the normal quantile of
//! the confidence level (SALib's `S1_conf`, `ST_conf`, which resample the
//! base samples themselves). The bootstrap is reproducible: resample `r`
//! draws its batches from `(seed, r)`.
//!
//! **Flagged muscles.** A base sample whose group holds an invalid or a
//! diverged muscle is left out of every estimator (its other members' outputs
//! are not used either): the indices are those of the valid groups, and
//! [`Sums::groups_used`] counts them.

use super::dist::norm_quantile;
use super::sample::splitmix64;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Batches per quantity (the bootstrap's resampling units).
pub const BATCHES: usize = 64;

/// Fraction bits of the fixed-point terms (relative to the quantity's scale).
pub const FRAC: i32 = 72;

/// Largest term, in grid steps: 2^HEADROOM. Products of deviations up to 32
/// × the scale fit, 2^(2·5 + 2 + 72) = 2^84. A sum of up to 2^40 groups of
/// such terms stays below 2^127.
pub const HEADROOM: i32 = 86;

/// `[montecarlo.sobol]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolSettings {
    /// Base samples N (`[montecarlo] samples` in a Sobol' study).
    pub base: u64,
    /// Second-order indices (groups of `2d + 2` muscles).
    pub second_order: bool,
    /// Bootstrap resamples.
    pub bootstrap: usize,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence: f64,
}

// the slots of one batch's sums
const N: usize = 0;
const SA: usize = 1;
const SB: usize = 2;
const SAA: usize = 3;
const SBB: usize = 4;
const SALL: usize = 5;
const PER_PARAM: usize = 6;

/// Slots per batch: `n, Σf_A, Σf_B, Σf_A², Σf_B², Σ(all)`, then per
/// parameter `Σf_B(f_ABi − f_A), Σ(f_ABi − f_A), Σ(f_A − f_ABi)²`, then
/// (second order) `Σf_A f_B`, per parameter `Σf_BAi`, per pair `i < j`
/// `Σf_BAi f_ABj`.
pub fn width(d: usize, second_order: bool) -> usize {
    let w = PER_PARAM + 3 * d;
    if second_order {
        w + 1 + d + d * (d.saturating_sub(1)) / 2
    } else {
        w
    }
}

/// Index of the pair `i < j` among the `d (d − 1) / 2` pairs.
pub fn pair_index(i: usize, j: usize, d: usize) -> usize {
    i * (2 * d - i - 1) / 2 + (j - i - 1)
}

/// The streamed sums of every quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sums {
    /// Uncertain parameters.
    pub d: usize,
    /// Second-order sums kept.
    pub second_order: bool,
    /// Slots per batch ([`width`]).
    pub width: usize,
    /// Key of the batch hash and of the bootstrap (the study's seed).
    pub seed: u64,
    /// Shift of each quantity (the pilot's mean): the summaries, then
    /// channel `c` record `r` at `4 + c·R + r`.
    pub shift: Vec<f64>,
    /// Scale exponent `e` of each quantity: deviations from the shift are
    /// kept on a grid of `2^(e − FRAC)`, products on `2^(2e − FRAC)`.
    pub exps: Vec<i32>,
    /// `sums[(q·BATCHES + b)·width + slot]`, in grid steps of the slot.
    pub sums: Vec<i128>,
    /// Terms of each quantity that did not fit the grid's headroom.
    pub overflow: Vec<u64>,
    /// Base samples seen (whole groups, valid or not).
    pub groups: u64,
}

/// The power of the scale a slot's terms carry: 0 for the count, 1 for
/// sums of outputs, 2 for sums of products.
fn slot_power(slot: usize, d: usize) -> i32 {
    match slot {
        N => 0,
        SA | SB | SALL => 1,
        SAA | SBB => 2,
        k if k < PER_PARAM + 3 * d => match (k - PER_PARAM) % 3 {
            1 => 1,
            _ => 2,
        },
        k if k == PER_PARAM + 3 * d => 2,
        k if k <= PER_PARAM + 4 * d => 1,
        _ => 2,
    }
}

/// The scale exponent for a quantity whose pilot deviates from its mean by
/// at most `dev` (`floor`: the smallest scale to use when the pilot barely
/// varies): `2^e ≥ 4 · max(dev, floor)`, clamped to ±400.
pub fn scale_exp(dev: f64, floor: f64) -> i32 {
    let x = 4.0 * dev.abs().max(floor.abs());
    if !(x > 0.0) || !x.is_finite() {
        return 0;
    }
    (x.log2().ceil() as i32).clamp(-400, 400)
}

impl Sums {
    /// Empty sums for the quantities whose shifts and scale exponents
    /// ([`scale_exp`]) are given.
    pub fn new(d: usize, second_order: bool, seed: u64, shift: Vec<f64>, exps: Vec<i32>) -> Sums {
        let width = width(d, second_order);
        assert_eq!(shift.len(), exps.len());
        Sums {
            d,
            second_order,
            width,
            seed,
            sums: vec![0; shift.len() * BATCHES * width],
            overflow: vec![0; shift.len()],
            shift,
            exps,
            groups: 0,
        }
    }

    /// The factor that turns slot `slot`'s f64 terms of quantity `q` into grid steps.
    fn factors(&self, q: usize) -> Vec<f64> {
        let e = self.exps[q];
        (0..self.width)
            .map(|k| {
                let p = slot_power(k, self.d);
                if p == 0 {
                    1.0
                } else {
                    2f64.powi(FRAC - p * e)
                }
            })
            .collect()
    }

    /// Quantities.
    pub fn n_quantities(&self) -> usize {
        self.shift.len()
    }

    /// Group size.
    pub fn group(&self) -> usize {
        if self.second_order {
            2 * self.d + 2
        } else {
            self.d + 2
        }
    }

    /// Batch of base sample `j`.
    pub fn batch(&self, j: u64) -> usize {
        (splitmix64(self.seed ^ splitmix64(j ^ 0xB47C_4000_0000_0000)) % BATCHES as u64) as usize
    }

    /// Base samples whose group was valid (left in the estimators).
    pub fn groups_used(&self) -> u64 {
        if self.shift.is_empty() {
            return 0;
        }
        let q = (0..self.n_quantities())
            .min_by_key(|&q| self.overflow[q])
            .unwrap_or(0);
        (0..BATCHES)
            .map(|b| self.sums[(q * BATCHES + b) * self.width + N] as u64)
            .sum()
    }

    /// Adds the groups of a block of muscles `lo .. lo + ok.len()` (`lo` and
    /// the length multiples of the group size): `ok[k]` whether muscle
    /// `lo + k` ran to the end, `value(q, k)` quantity `q` of muscle `lo + k`.
    pub fn add(&mut self, lo: u64, ok: &[bool], value: &(dyn Fn(usize, usize) -> f64 + Sync)) {
        use rayon::prelude::*;
        let g = self.group();
        debug_assert!(lo % g as u64 == 0 && ok.len() % g == 0);
        let groups = ok.len() / g;
        let j0 = lo / g as u64;
        // (group in block, batch) of the valid groups
        let valid: Vec<(usize, usize)> = (0..groups)
            .filter(|&gi| ok[gi * g..(gi + 1) * g].iter().all(|&k| k))
            .map(|gi| (gi, self.batch(j0 + gi as u64)))
            .collect();
        self.groups += groups as u64;
        let (d, second, w) = (self.d, self.second_order, self.width);
        let factors: Vec<Vec<f64>> = (0..self.n_quantities()).map(|q| self.factors(q)).collect();
        let shift = &self.shift;
        let lim = 2f64.powi(HEADROOM);
        self.sums
            .par_chunks_mut(BATCHES * w)
            .zip(self.overflow.par_iter_mut())
            .enumerate()
            .for_each(|(q, (qs, over))| {
                let c = shift[q];
                let f = &factors[q];
                let mut y = vec![0.0; g];
                let mut t = vec![0.0; w];
                for &(gi, b) in &valid {
                    for (k, yk) in y.iter_mut().enumerate() {
                        *yk = value(q, gi * g + k) - c;
                    }
                    group_terms(&mut t, &y, d, second);
                    let fits = t.iter().zip(f).all(|(x, k)| (x * k).abs() < lim);
                    if !fits {
                        *over += 1;
                        continue;
                    }
                    for ((s, x), k) in qs[b * w..(b + 1) * w].iter_mut().zip(&t).zip(f) {
                        *s = s.wrapping_add((x * k).round() as i128);
                    }
                }
            });
    }

    /// Quantity `q`'s sums in batches `picks` (with repetition), as f64.
    fn total(&self, q: usize, picks: impl Iterator<Item = usize>) -> Vec<f64> {
        let w = self.width;
        let qs = &self.sums[q * BATCHES * w..(q + 1) * BATCHES * w];
        let mut tot = vec![0i128; w];
        for b in picks {
            for (t, x) in tot.iter_mut().zip(&qs[b * w..(b + 1) * w]) {
                *t = t.wrapping_add(*x);
            }
        }
        tot.iter()
            .zip(self.factors(q))
            .map(|(t, k)| *t as f64 / k)
            .collect()
    }

    /// Adds another run's sums (a disjoint set of base samples).
    pub fn merge(&mut self, o: &Sums) -> Result<()> {
        if (self.d, self.second_order, self.width, self.seed)
            != (o.d, o.second_order, o.width, o.seed)
            || self.shift.len() != o.shift.len()
        {
            return Err(Error::setting(
                "merge",
                "the Sobol' sums have different shapes (another study)",
            ));
        }
        if self
            .shift
            .iter()
            .zip(&o.shift)
            .any(|(a, b)| a.to_bits() != b.to_bits())
            || self.exps != o.exps
        {
            return Err(Error::setting(
                "merge",
                "the Sobol' sums were shifted by other pilot means: the shards ran on different backends (run every shard of a Sobol' study on one backend)",
            ));
        }
        for (a, b) in self.sums.iter_mut().zip(&o.sums) {
            *a = a.wrapping_add(*b);
        }
        for (a, b) in self.overflow.iter_mut().zip(&o.overflow) {
            *a += b;
        }
        self.groups += o.groups;
        Ok(())
    }

    /// The sums of quantity `q` over all batches, and over the batches
    /// of each bootstrap resample, and the indices of both.
    pub fn indices(&self, q: usize, bootstrap: usize, confidence: f64) -> Indices {
        let tot = self.total(q, 0..BATCHES);
        let mut est = estimate(&tot, self.d, self.second_order, self.shift[q]);
        if self.overflow[q] > 0 {
            est.iter_mut().for_each(|x| *x = f64::NAN);
        }
        let z = norm_quantile(0.5 + confidence / 2.0);
        // Welford over the resamples, per index
        let k = est.len();
        let (mut mean, mut m2, mut cnt) = (vec![0.0; k], vec![0.0; k], vec![0u64; k]);
        for r in 0..bootstrap as u64 {
            let key = splitmix64(self.seed ^ splitmix64(r ^ 0xB007_5700_0000_0000));
            let picks =
                (0..BATCHES as u64).map(|pick| (splitmix64(key ^ pick) % BATCHES as u64) as usize);
            let s = self.total(q, picks);
            for (i, v) in estimate(&s, self.d, self.second_order, self.shift[q])
                .into_iter()
                .enumerate()
            {
                if v.is_finite() {
                    cnt[i] += 1;
                    let dlt = v - mean[i];
                    mean[i] += dlt / cnt[i] as f64;
                    m2[i] += dlt * (v - mean[i]);
                }
            }
        }
        let conf: Vec<f64> = (0..k)
            .map(|i| {
                if est[i].is_finite() && cnt[i] >= 2 {
                    z * (m2[i] / (cnt[i] - 1) as f64).sqrt()
                } else {
                    f64::NAN
                }
            })
            .collect();
        let d = self.d;
        let np = if self.second_order {
            d * d.saturating_sub(1) / 2
        } else {
            0
        };
        Indices {
            s1: est[..d].to_vec(),
            st: est[d..2 * d].to_vec(),
            s2: est[2 * d..2 * d + np].to_vec(),
            s1_conf: conf[..d].to_vec(),
            st_conf: conf[d..2 * d].to_vec(),
            s2_conf: conf[2 * d..2 * d + np].to_vec(),
            n: tot[N] as u64,
        }
    }
}

/// Every quantity's indices.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolReport {
    /// Base samples N of the study.
    pub base: u64,
    /// Base samples run (whole groups).
    pub groups: u64,
    /// Of them, those whose group was valid (in the estimators).
    pub groups_used: u64,
    /// Second-order indices computed.
    pub second_order: bool,
    /// Bootstrap resamples.
    pub bootstrap: usize,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Per summary ([`super::SUMMARIES`]).
    pub summaries: Vec<Indices>,
    /// `channels[c][r]`: channel `c` at record `r`.
    pub channels: Vec<Vec<Indices>>,
    /// Quantities (summary index, else `4 + c·R + r`) with outputs beyond
    /// the grid's headroom, whose indices are NaN.
    pub overflow: Vec<usize>,
}

impl Sums {
    /// The indices of every quantity (`nch` channels of `nrec` records).
    pub fn report(&self, so: &SobolSettings, nch: usize, nrec: usize) -> SobolReport {
        use rayon::prelude::*;
        let all: Vec<Indices> = (0..self.n_quantities())
            .into_par_iter()
            .map(|q| self.indices(q, so.bootstrap, so.confidence))
            .collect();
        let ns = self.n_quantities() - nch * nrec;
        let mut it = all.into_iter();
        let summaries: Vec<Indices> = it.by_ref().take(ns).collect();
        let channels = (0..nch).map(|_| it.by_ref().take(nrec).collect()).collect();
        SobolReport {
            base: so.base,
            groups: self.groups,
            groups_used: self.groups_used(),
            second_order: self.second_order,
            bootstrap: so.bootstrap,
            confidence: so.confidence,
            summaries,
            channels,
            overflow: (0..self.n_quantities())
                .filter(|&q| self.overflow[q] > 0)
                .collect(),
        }
    }
}

impl SobolReport {
    /// The second-order indices of the summaries (`conf`: their half-widths)
    /// as a dense `(S, P, P)` array, row-major: `[s, i, j]` for `i < j`, NaN
    /// elsewhere (the layout of `sobol_S2` in `montecarlo.npz` and Python).
    pub fn s2_dense(&self, p: usize, conf: bool) -> Vec<f64> {
        let mut v = vec![f64::NAN; self.summaries.len() * p * p];
        for (s, x) in self.summaries.iter().enumerate() {
            let from = if conf { &x.s2_conf } else { &x.s2 };
            for i in 0..p {
                for j in i + 1..p {
                    if let Some(y) = from.get(pair_index(i, j, p)) {
                        v[(s * p + i) * p + j] = *y;
                    }
                }
            }
        }
        v
    }
}

/// The names of the per-parameter index arrays, in the order of
/// [`Indices::named`] (and of `sobol.csv`'s columns).
pub const NAMES: [&str; 4] = ["S1", "S1_conf", "ST", "ST_conf"];

/// The indices of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Indices {
    /// First order, per parameter.
    pub s1: Vec<f64>,
    /// Total, per parameter.
    pub st: Vec<f64>,
    /// Second order, per pair `i < j` ([`pair_index`]); empty without.
    pub s2: Vec<f64>,
    /// Half-widths of the intervals.
    pub s1_conf: Vec<f64>,
    /// Half-widths.
    pub st_conf: Vec<f64>,
    /// Half-widths.
    pub s2_conf: Vec<f64>,
    /// Base samples used.
    pub n: u64,
}

impl Indices {
    /// The per-parameter arrays by name ([`NAMES`]).
    pub fn named(&self) -> [(&'static str, &[f64]); 4] {
        [
            (NAMES[0], &self.s1),
            (NAMES[1], &self.s1_conf),
            (NAMES[2], &self.st),
            (NAMES[3], &self.st_conf),
        ]
    }
}

/// One group's terms from its shifted outputs `y` (SALib's order), a slot each.
fn group_terms(s: &mut [f64], y: &[f64], d: usize, second: bool) {
    let (a, b) = (y[0], y[y.len() - 1]);
    s[N] = 1.0;
    s[SA] = a;
    s[SB] = b;
    s[SAA] = a * a;
    s[SBB] = b * b;
    s[SALL] = y.iter().sum::<f64>();
    for i in 0..d {
        let ab = y[1 + i];
        let diff = ab - a;
        let at = PER_PARAM + 3 * i;
        s[at] = b * diff;
        s[at + 1] = diff;
        s[at + 2] = diff * diff;
    }
    if second {
        let at = PER_PARAM + 3 * d;
        s[at] = a * b;
        for i in 0..d {
            s[at + 1 + i] = y[1 + d + i];
        }
        for i in 0..d {
            for j in i + 1..d {
                s[at + 1 + d + pair_index(i, j, d)] = y[1 + d + i] * y[1 + j];
            }
        }
    }
}

/// `[S_1 … S_d, S_T1 … S_Td, S_ij (pairs)]` from one set of sums; NaN when
/// no group is in them or the output does not vary (`V` below 1e-24 of the
/// output's mean square).
fn estimate(s: &[f64], d: usize, second: bool, shift: f64) -> Vec<f64> {
    let np = if second {
        d * d.saturating_sub(1) / 2
    } else {
        0
    };
    let mut out = vec![f64::NAN; 2 * d + np];
    let n = s[N];
    if n < 1.0 {
        return out;
    }
    let g = if second { 2 * d + 2 } else { d + 2 } as f64;
    let m = s[SALL] / (n * g);
    let mean_ab = (s[SA] + s[SB]) / (2.0 * n);
    let msq = (s[SAA] + s[SBB]) / (2.0 * n);
    let var = msq - mean_ab * mean_ab;
    let scale = msq + shift * shift;
    if !(var > 1e-24 * scale) {
        return out;
    }
    for i in 0..d {
        let at = PER_PARAM + 3 * i;
        out[i] = (s[at] - m * s[at + 1]) / n / var;
        out[d + i] = 0.5 * s[at + 2] / n / var;
    }
    if second {
        let at = PER_PARAM + 3 * d;
        for i in 0..d {
            for j in i + 1..d {
                // Σ f_ABj = Σ(f_ABj − f_A) + Σ f_A
                let sum_abj = s[PER_PARAM + 3 * j + 1] + s[SA];
                let v = s[at + 1 + d + pair_index(i, j, d)]
                    - s[at]
                    - m * (s[at + 1 + i] + sum_abj - s[SA] - s[SB]);
                out[2 * d + pair_index(i, j, d)] = v / n / var - out[i] - out[j];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    // the estimators on a handful of groups, against the formulas evaluated
    // directly (numpy-style, as SALib writes them) on the same outputs
    #[test]
    fn sums_give_the_direct_estimators() {
        let d = 3;
        let mut s = Sums::new(d, true, 7, vec![0.0], vec![scale_exp(6.0, 0.0)]);
        let g = s.group();
        // outputs of 5 groups, from a fixed non-additive function of the index
        let ys: Vec<f64> = (0..5 * g)
            .map(|k| ((k as f64) * 0.7).sin() * 3.0 + (k % 3) as f64 * (k as f64).sqrt())
            .collect();
        let ok = vec![true; ys.len()];
        s.add(0, &ok, &|_, k| ys[k]);
        let est = s.indices(0, 0, 0.95);
        let grp = |j: usize, k: usize| ys[j * g + k];
        let n = 5.0;
        let mall: f64 = ys.iter().sum::<f64>() / ys.len() as f64;
        let ab: Vec<f64> = (0..5).flat_map(|j| [grp(j, 0), grp(j, g - 1)]).collect();
        let mab = ab.iter().sum::<f64>() / 10.0;
        let var = ab.iter().map(|x| (x - mab) * (x - mab)).sum::<f64>() / 10.0;
        for i in 0..d {
            let s1: f64 = (0..5)
                .map(|j| (grp(j, g - 1) - mall) * (grp(j, 1 + i) - grp(j, 0)))
                .sum::<f64>()
                / n
                / var;
            let st: f64 = (0..5)
                .map(|j| (grp(j, 0) - grp(j, 1 + i)).powi(2))
                .sum::<f64>()
                / n
                / var
                / 2.0;
            assert!(
                (est.s1[i] - s1).abs() < 1e-12,
                "S1 {i}: {} vs {s1}",
                est.s1[i]
            );
            assert!(
                (est.st[i] - st).abs() < 1e-12,
                "ST {i}: {} vs {st}",
                est.st[i]
            );
        }
        let c = |x: f64| x - mall;
        let s1 = |i: usize| est.s1[i];
        for i in 0..d {
            for j in i + 1..d {
                let v: f64 = (0..5)
                    .map(|k| {
                        c(grp(k, 1 + d + i)) * c(grp(k, 1 + j)) - c(grp(k, 0)) * c(grp(k, g - 1))
                    })
                    .sum::<f64>()
                    / n
                    / var;
                let want = v - s1(i) - s1(j);
                let got = est.s2[pair_index(i, j, d)];
                assert!((got - want).abs() < 1e-12, "S2 {i}{j}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn slots_carry_the_powers_of_their_terms() {
        // count; Σa, Σb, Σa², Σb², Σall; per parameter Σb·Δ, ΣΔ, ΣΔ²;
        // Σab; per parameter Σ ba_i; per pair Σ ba_i ab_j
        let d = 3;
        let want = [
            0, 1, 1, 2, 2, 1, 2, 1, 2, 2, 1, 2, 2, 1, 2, 2, 1, 1, 1, 2, 2, 2,
        ];
        assert_eq!(want.len(), width(d, true));
        for (k, &p) in want.iter().enumerate() {
            assert_eq!(slot_power(k, d), p, "slot {k}");
        }
    }

    #[test]
    fn sums_do_not_depend_on_the_order_of_addition() {
        // the same 40 groups added whole, in two halves, and in reverse
        // halves merged the other way round: bit-identical sums
        let d = 2;
        let g = d + 2;
        let ys: Vec<f64> = (0..40 * g)
            .map(|k| (k as f64 * 1.3).cos() * 1e3 + 7.0)
            .collect();
        let ok = vec![true; ys.len()];
        let mk = || Sums::new(d, false, 3, vec![7.0], vec![scale_exp(1e3, 0.0)]);
        let mut whole = mk();
        whole.add(0, &ok, &|_, k| ys[k]);
        let (mut a, mut b) = (mk(), mk());
        a.add(0, &ok[..20 * g], &|_, k| ys[k]);
        b.add(20 * g as u64, &ok[20 * g..], &|_, k| ys[20 * g + k]);
        b.merge(&a).unwrap();
        assert_eq!(whole.sums, b.sums);
        assert_eq!(whole.indices(0, 50, 0.9), b.indices(0, 50, 0.9));
    }

    #[test]
    fn an_output_beyond_the_headroom_is_counted_and_gives_no_index() {
        let mut s = Sums::new(1, false, 1, vec![0.0], vec![scale_exp(1.0, 0.0)]);
        let ok = [true; 6];
        s.add(0, &ok, &|_, k| if k == 4 { 1e6 } else { k as f64 });
        assert_eq!(s.overflow[0], 1);
        assert!(s.indices(0, 0, 0.95).s1[0].is_nan());
    }

    #[test]
    fn pairs_are_numbered_in_order() {
        let d = 5;
        let mut k = 0;
        for i in 0..d {
            for j in i + 1..d {
                assert_eq!(pair_index(i, j, d), k);
                k += 1;
            }
        }
    }

    #[test]
    fn a_flagged_member_drops_its_group_and_a_constant_output_has_no_index() {
        let mut s = Sums::new(1, false, 1, vec![0.0, 5.0], vec![scale_exp(25.0, 0.0), 0]);
        let ok = [true, true, true, true, false, true];
        s.add(0, &ok, &|q, k| {
            if q == 0 {
                k as f64 * k as f64
            } else {
                5.0
            }
        });
        assert_eq!(s.groups, 2);
        assert_eq!(s.groups_used(), 1);
        assert!(s.indices(1, 10, 0.95).s1[0].is_nan());
    }
}
