//! Reproducible sampling: the parameters of muscle `i` are a pure function
//! of `(seed, i)` (and of `N` for Latin hypercube sampling), so they are
//! bit-identical whatever the backend, chunk size, thread count or shard.
//!
//! - **Generator**: ChaCha8 (`rand_chacha`), a counter-based stream cipher.
//!   The 256-bit key is the seed expanded by SplitMix64; muscle `i` reads
//!   stream `i` ([`rand_chacha::ChaCha8Rng::set_stream`]) from word 0, so no
//!   muscle's draws depend on another's.
//! - **Uniforms**: `u = (⌊x / 2¹¹⌋ + ½) · 2⁻⁵³` from a 64-bit word `x`, in the
//!   open interval (0, 1).
//! - **Latin hypercube** (`sampling = "latin-hypercube"`): dimension `d` of
//!   muscle `i` uses `u = (π_d(i) + v) / N`, with `v` the muscle's own
//!   uniform and `π_d` a keyed pseudo-random permutation of `0..N` (a 4-round
//!   Feistel network on the next even power of two, cycle-walked into
//!   `0..N`, keyed by `(seed, d)`). Each of the N strata of every dimension
//!   holds exactly one muscle of the full population (a shard holds a subset).
//! - **Sobol'** (`sampling = "sobol"`): dimension `d` of muscle `i` is the
//!   scrambled Sobol' point `i`'s coordinate `d` ([`super::sobol`]; Owen-type
//!   scrambling keyed by the seed), a pure function of `(seed, i)`. Best with
//!   N a power of two (see there).
//! - **Correlation**: a Gaussian copula: the scores `z = Φ⁻¹(u)` of the
//!   correlated parameters are multiplied by the Cholesky factor `L` of the
//!   correlation matrix and mapped through each marginal's inverse CDF.
//!   With Latin hypercube sampling the correlated dimensions keep the
//!   copula's correlation but lose exact stratification.
//! - **Invalid draws** ([`Policy`]): `truncate` restricts every distribution
//!   to the parameter's valid range up front (an exact truncated
//!   distribution, not a clamp); `resample` redraws a muscle whose
//!   parameters the model rejects (plain random draws from its own stream,
//!   up to [`MAX_RESAMPLE`] times, then it is flagged); `flag` keeps the
//!   draw, the muscle is not run (status invalid input), it is counted and
//!   kept out of every statistic.

use super::dist::{norm_quantile, Dist};
use crate::error::{Error, Result};
use crate::results::EngineId;
use rand::RngCore;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Most redraws of one muscle under the `resample` policy.
pub const MAX_RESAMPLE: usize = 1000;

/// What to do with a draw the model rejects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Truncate every distribution to the parameter's valid range.
    Truncate,
    /// Redraw until the model accepts the parameters.
    Resample,
    /// Keep the draw, flag the muscle invalid, leave it out of the statistics.
    #[default]
    Flag,
}

/// Sampling design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Independent draws.
    #[default]
    Random,
    /// Latin hypercube over the N muscles of the whole population.
    LatinHypercube,
    /// Scrambled Sobol' points ([`super::sobol`]): muscle `i` is point `i`,
    /// parameter `d` its dimension `d` (at most [`super::sobol::MAX_DIMS`]).
    Sobol,
}

/// SplitMix64 step (the seed expander and the Feistel round function).
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The ChaCha8 stream of muscle `i` under `seed`.
pub fn muscle_rng(seed: u64, i: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    let mut s = seed;
    for k in 0..4 {
        s = splitmix64(s ^ (0xC0FF_EE00 + k as u64));
        key[8 * k..8 * k + 8].copy_from_slice(&s.to_le_bytes());
    }
    let mut r = ChaCha8Rng::from_seed(key);
    r.set_stream(i);
    r
}

/// A uniform in (0, 1) from the next 64-bit word.
pub fn uniform(r: &mut ChaCha8Rng) -> f64 {
    ((r.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The keyed permutation `π(i)` of `0..n` (Feistel + cycle walking).
pub fn permute(i: u64, n: u64, key: u64) -> u64 {
    assert!(i < n);
    let bits = (64 - (n.max(2) - 1).leading_zeros()).div_ceil(2).max(1);
    let mask = (1u64 << bits) - 1;
    let mut x = i;
    loop {
        let (mut l, mut r) = (x >> bits, x & mask);
        for round in 0..4u64 {
            let f = splitmix64(key ^ splitmix64(r ^ (round << 56))) & mask;
            (l, r) = (r, l ^ f);
        }
        x = (l << bits) | r;
        if x < n {
            return x;
        }
    }
}

/// A Gaussian copula over some sampled dimensions.
#[derive(Debug, Clone)]
pub struct Copula {
    /// Indices into the sampled dimensions.
    pub dims: Vec<usize>,
    /// Lower Cholesky factor, row-major `d × d`.
    pub chol: Vec<f64>,
}

/// Lower Cholesky factor of a correlation matrix; errors if it is not
/// symmetric with unit diagonal and entries in [−1, 1], or not positive definite.
pub fn cholesky(m: &[Vec<f64>], field: &str) -> Result<Vec<f64>> {
    let d = m.len();
    let bad = |why: String| Error::setting(field, why);
    for (i, row) in m.iter().enumerate() {
        if row.len() != d {
            return Err(bad(format!(
                "row {i} has {} entries, expected {d}",
                row.len()
            )));
        }
        for (j, &v) in row.iter().enumerate() {
            if !v.is_finite() || v.abs() > 1.0 {
                return Err(bad(format!(
                    "entry [{i}][{j}] = {v} is not a correlation in [-1, 1]"
                )));
            }
            if (v - m[j][i]).abs() > 1e-12 {
                return Err(bad(format!(
                    "not symmetric: [{i}][{j}] = {v} but [{j}][{i}] = {}",
                    m[j][i]
                )));
            }
        }
        if row[i] != 1.0 {
            return Err(bad(format!(
                "diagonal entry [{i}][{i}] must be 1, got {}",
                row[i]
            )));
        }
    }
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i * d + k] * l[j * d + k];
            }
            if i == j {
                if s <= 1e-10 {
                    return Err(bad(format!(
                        "the correlation matrix is not positive definite (Cholesky pivot {i} is {s:.3e}); \
                         reduce the correlations"
                    )));
                }
                l[i * d + i] = s.sqrt();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
    }
    Ok(l)
}

/// Draws the parameters of any muscle of a study.
#[derive(Debug, Clone)]
pub struct Sampler {
    /// The model (a muscle model or the chain).
    pub model: EngineId,
    /// Nominal value of every parameter (the base spec).
    pub nominal: Vec<f64>,
    /// Sampled parameters: (parameter index, distribution), in spec order.
    pub dims: Vec<(usize, Dist)>,
    /// Optional copula.
    pub copula: Option<Copula>,
    /// Seed.
    pub seed: u64,
    /// Population size N (Latin hypercube strata).
    pub n_total: u64,
    /// Sampling design.
    pub design: Design,
    /// Invalid-draw policy.
    pub policy: Policy,
    /// Saltelli's layout (a `[montecarlo.sobol]` study), else `None`.
    pub saltelli: Option<Saltelli>,
}

/// Saltelli's design for `d` uncertain parameters: base sample `j` (of
/// `base`) is a pair of points `A_j`, `B_j` (the first and the last `d`
/// coordinates of a `2d`-dimensional draw under the study's design), and it
/// is run as one *group* of consecutive muscles `j·g … j·g + g − 1`, in
/// SALib's order: `A_j`, `A_B^(1)_j … A_B^(d)_j` (`A_j` with coordinate `i`
/// taken from `B_j`), with second-order indices `B_A^(1)_j … B_A^(d)_j`
/// (`B_j` with coordinate `i` taken from `A_j`), then `B_j`. So
/// `g = d + 2`, or `2d + 2` with second-order indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Saltelli {
    /// Uncertain parameters.
    pub d: usize,
    /// Whether the groups carry `B_A^(i)` (second-order indices).
    pub second_order: bool,
    /// Base samples N.
    pub base: u64,
}

/// Which matrix a muscle of a Saltelli group comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// `A`.
    A,
    /// `A_B^(i)`: `A` with coordinate `i` from `B`.
    AB(usize),
    /// `B_A^(i)`: `B` with coordinate `i` from `A`.
    BA(usize),
    /// `B`.
    B,
}

impl Saltelli {
    /// Muscles per base sample.
    pub fn group(&self) -> usize {
        if self.second_order {
            2 * self.d + 2
        } else {
            self.d + 2
        }
    }
    /// The role of position `k` (< [`Saltelli::group`]) in a group.
    pub fn role(&self, k: usize) -> Role {
        let d = self.d;
        match k {
            0 => Role::A,
            k if k <= d => Role::AB(k - 1),
            k if self.second_order && k <= 2 * d => Role::BA(k - d - 1),
            _ => Role::B,
        }
    }
    /// A group member's coordinates from the base draw `u` (`A = u[..d]`,
    /// `B = u[d..]`).
    pub fn compose(&self, u: &[f64], role: Role) -> Vec<f64> {
        let d = self.d;
        let (a, b) = (&u[..d], &u[d..2 * d]);
        match role {
            Role::A => a.to_vec(),
            Role::B => b.to_vec(),
            Role::AB(i) => (0..d).map(|k| if k == i { b[k] } else { a[k] }).collect(),
            Role::BA(i) => (0..d).map(|k| if k == i { a[k] } else { b[k] }).collect(),
        }
    }
}

/// One muscle's draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// Sampled values, one per [`Sampler::dims`] entry.
    pub values: Vec<f64>,
    /// Redraws it took (`resample` policy).
    pub redraws: u32,
}

impl Sampler {
    /// Coordinate `dim` of point `idx` of `n` under the design, from the
    /// point's own uniform `v`.
    fn design_u(&self, dim: usize, idx: u64, n: u64, v: f64) -> f64 {
        match self.design {
            Design::Random => v,
            Design::LatinHypercube => {
                let key = splitmix64(self.seed ^ splitmix64(dim as u64 + 1));
                (permute(idx, n, key) as f64 + v) / n as f64
            }
            Design::Sobol => {
                let h = splitmix64(self.seed ^ splitmix64(0x50b0_1000 + dim as u64));
                super::sobol::uniform((h >> 32) as u32, idx, dim)
            }
        }
    }
    /// Uniforms of muscle `i`'s first draw, and its stream. In a Saltelli
    /// study, muscle `i` is a member of base sample `i / g`'s group: the
    /// base draw has `2d` coordinates (stream `i / g`, point `i / g` of the
    /// `base` points), composed by the member's [`Role`].
    fn first_uniforms(&self, i: u64) -> (Vec<f64>, ChaCha8Rng) {
        if let Some(sl) = &self.saltelli {
            let g = sl.group() as u64;
            let (j, k) = (i / g, (i % g) as usize);
            let mut r = muscle_rng(self.seed, j);
            let u: Vec<f64> = (0..2 * sl.d)
                .map(|dim| {
                    let v = uniform(&mut r);
                    self.design_u(dim, j, sl.base, v)
                })
                .collect();
            return (sl.compose(&u, sl.role(k)), r);
        }
        let mut r = muscle_rng(self.seed, i);
        let us = (0..self.dims.len())
            .map(|d| {
                let v = uniform(&mut r);
                self.design_u(d, i, self.n_total, v)
            })
            .collect();
        (us, r)
    }
    /// Maps uniforms to values (copula included).
    fn values(&self, us: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .dims
            .iter()
            .zip(us)
            .map(|((_, d), &u)| d.from_u(u))
            .collect();
        if let Some(c) = &self.copula {
            let k = c.dims.len();
            let z: Vec<f64> = c.dims.iter().map(|&d| norm_quantile(us[d])).collect();
            for a in 0..k {
                let x: f64 = (0..=a).map(|b| c.chol[a * k + b] * z[b]).sum();
                v[c.dims[a]] = self.dims[c.dims[a]].1.from_z(x);
            }
        }
        v
    }
    /// The full parameter vector of a draw.
    pub fn full(&self, values: &[f64]) -> Vec<f64> {
        let mut p = self.nominal.clone();
        for ((k, _), &v) in self.dims.iter().zip(values) {
            p[*k] = v;
        }
        p
    }
    /// Whether the model accepts the draw; else the reason, naming the field.
    pub fn check(&self, values: &[f64]) -> std::result::Result<(), String> {
        let params = self.model.params();
        for ((k, _), &v) in self.dims.iter().zip(values) {
            self.model
                .check_param(*k, v)
                .map_err(|r| format!("{}: {r}", params[*k].name))?;
        }
        let p = self.full(values);
        self.model
            .check_params(&p)
            .map_err(|(f, r)| format!("{f}: {r}"))
    }
    /// The draw of muscle `i` (a pure function of seed, i and N).
    pub fn draw(&self, i: u64) -> Draw {
        let (us, mut r) = self.first_uniforms(i);
        let mut values = self.values(&us);
        let mut redraws = 0;
        if self.policy == Policy::Resample {
            while self.check(&values).is_err() && (redraws as usize) < MAX_RESAMPLE {
                let us: Vec<f64> = (0..self.dims.len()).map(|_| uniform(&mut r)).collect();
                values = self.values(&us);
                redraws += 1;
            }
        }
        Draw { values, redraws }
    }
    /// Draws muscles `lo..hi` in parallel: one column per sampled dimension,
    /// and the total number of redraws.
    pub fn block(&self, lo: u64, hi: u64) -> (Vec<Vec<f64>>, u64) {
        use rayon::prelude::*;
        let draws: Vec<Draw> = (lo..hi).into_par_iter().map(|i| self.draw(i)).collect();
        let mut cols = vec![Vec::with_capacity(draws.len()); self.dims.len()];
        let mut redraws = 0u64;
        for d in &draws {
            for (c, &v) in cols.iter_mut().zip(&d.values) {
                c.push(v);
            }
            redraws += d.redraws as u64;
        }
        (cols, redraws)
    }
}

/// Order-independent checksum of samples: the wrapping sum over muscles and
/// dimensions of a hash of (index, dimension, bits). Equal checksums over
/// the same index set mean bit-identical samples (up to hash collisions).
pub fn checksum(lo: u64, cols: &[Vec<f64>]) -> u64 {
    let mut s = 0u64;
    for (d, c) in cols.iter().enumerate() {
        for (j, v) in c.iter().enumerate() {
            let i = lo + j as u64;
            s = s.wrapping_add(splitmix64(v.to_bits() ^ splitmix64(i ^ ((d as u64) << 48))));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn permutation_is_a_bijection() {
        for n in [1u64, 2, 3, 7, 100, 1000, 4097] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let p = permute(i, n, 12345) as usize;
                assert!(!seen[p], "n {n}: {p} twice");
                seen[p] = true;
            }
        }
    }
}
