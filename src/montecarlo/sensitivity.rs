//! Sensitivity of each summary to each sampled parameter:
//!
//! - **Standardised regression coefficients** (SRC): the least-squares
//!   coefficients `β` of the summary on all sampled parameters, from the
//!   exact co-moment matrix of every valid muscle (streamed and merged, see
//!   [`crate::stats::CoMoments`]), scaled by `sd(x_j)/sd(y)`. For a model
//!   linear in independent inputs `SRC_j² ` is input `j`'s share of the
//!   output variance, and Σ SRC² = R² of the linear fit.
//! - **Spearman rank correlations** between each parameter and the summary,
//!   on a keyed subsample (every muscle when N ≤ the `subsample` setting,
//!   else each muscle kept with probability `subsample/N` by a hash of
//!   (seed, i), so shards keep exactly the subsample of one run); ties get
//!   average ranks.

use crate::stats::CoMoments;

/// Solves `a x = b` (`a` row-major `d × d`) by Gaussian elimination with
/// partial pivoting; `None` if `a` is singular.
pub fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let d = b.len();
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for col in 0..d {
        let piv =
            (col..d).max_by(|&i, &j| a[i * d + col].abs().total_cmp(&a[j * d + col].abs()))?;
        if a[piv * d + col].abs() <= 1e-13 * scale {
            return None;
        }
        if piv != col {
            for k in 0..d {
                a.swap(col * d + k, piv * d + k);
            }
            b.swap(col, piv);
        }
        for r in col + 1..d {
            let f = a[r * d + col] / a[col * d + col];
            for k in col..d {
                a[r * d + k] -= f * a[col * d + k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; d];
    for r in (0..d).rev() {
        let s: f64 = (r + 1..d).map(|k| a[r * d + k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r * d + r];
    }
    Some(x)
}

/// SRCs of output `y` (index into the co-moments) on inputs `0..p`; NaN
/// where the regression is singular (a parameter without spread among the
/// valid muscles) or the output has no spread.
pub fn src(co: &CoMoments, p: usize, y: usize) -> Vec<f64> {
    let d = co.dim();
    if p == 0 || co.n < (p as u64 + 2) {
        return vec![f64::NAN; p];
    }
    let cyy = co.c[y * d + y];
    let a: Vec<f64> = (0..p)
        .flat_map(|i| (0..p).map(move |j| (i, j)))
        .map(|(i, j)| co.c[i * d + j])
        .collect();
    let b: Vec<f64> = (0..p).map(|i| co.c[i * d + y]).collect();
    match solve(a, b) {
        Some(beta) if cyy > 0.0 => (0..p)
            .map(|j| beta[j] * (co.c[j * d + j] / cyy).sqrt())
            .collect(),
        _ => vec![f64::NAN; p],
    }
}

/// Ranks (1-based, ties averaged).
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = 0.5 * (i + j) as f64 + 1.0;
        for k in i..=j {
            r[idx[k]] = avg;
        }
        i = j + 1;
    }
    r
}

/// Pearson correlation; NaN when either side has no spread.
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    if x.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx > 0.0 && syy > 0.0 {
        sxy / (sxx * syy).sqrt()
    } else {
        f64::NAN
    }
}

/// Spearman rank correlation.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    pearson(&ranks(x), &ranks(y))
}
