//! Sampled curves: LS-DYNA style load curves and sampled input tables.
//!
//! A curve is a table of `(x, y)` points with `x` strictly increasing,
//! evaluated by linear interpolation and held constant beyond its ends
//! (**choice**, docs/models/shared.md §Load curves). All tables of a run live in one flat
//! array ([`Tables`]): a table of `len` points at offset `off` stores its x
//! values at `off..off+len` and its y values at `off+len..off+2len`. On the
//! GPU the same array is one storage buffer, read by `curve_lookup` in
//! `shaders/paths.wgsl`.

use crate::error::{Error, Result};
use crate::real::{Real, RealScalar, MAX_LANES};

/// All sampled tables of one run, flattened.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tables {
    /// `x` then `y` of every table, back to back.
    pub data: Vec<f64>,
}

impl Tables {
    /// Appends a table and returns its offset.
    pub fn push(&mut self, x: &[f64], y: &[f64]) -> usize {
        let off = self.data.len();
        self.data.extend_from_slice(x);
        self.data.extend_from_slice(y);
        off
    }
    /// The data narrowed to `T`.
    pub fn cast<T: Real>(&self) -> Vec<T> {
        self.data.iter().map(|&v| T::c(v)).collect()
    }
}

/// Checks that a curve has at least one point, equal-length finite x and y,
/// and strictly increasing x.
pub fn validate_points(name: &str, x: &[f64], y: &[f64]) -> Result<()> {
    let bad = |reason: String| {
        Err(Error::InvalidCurve {
            name: name.to_string(),
            reason,
        })
    };
    if x.is_empty() {
        return bad("the table is empty: give at least one (x, y) point".into());
    }
    if x.len() != y.len() {
        return bad(format!("{} x values but {} y values", x.len(), y.len()));
    }
    for (k, (&xv, &yv)) in x.iter().zip(y).enumerate() {
        if !xv.is_finite() || !yv.is_finite() {
            return bad(format!("point {k} is not finite: ({xv}, {yv})"));
        }
        if k > 0 && xv <= x[k - 1] {
            return bad(format!(
                "x must be strictly increasing, but point {k} has x = {xv} after x = {}",
                x[k - 1]
            ));
        }
    }
    Ok(())
}

/// Value and slope dy/dx of a table at `x`, directly from slices (f64).
pub fn lookup_slice(x: &[f64], y: &[f64], xq: f64) -> (f64, f64) {
    let mut flat = Vec::with_capacity(2 * x.len());
    flat.extend_from_slice(x);
    flat.extend_from_slice(y);
    curve_lookup(&flat, 0, x.len(), xq)
}

/// Value and slope dy/dx of the table at offset `off` with `len` points,
/// at `x`: linear interpolation, held constant (slope 0) beyond the ends.
/// Twin of `curve_lookup` in `shaders/paths.wgsl`.
#[inline(always)]
pub fn curve_lookup<T: RealScalar>(tables: &[T], off: usize, len: usize, x: T) -> (T, T) {
    let zero = T::zero();
    // empty tables are rejected before a run; be safe anyway
    if len == 0 {
        return (zero, zero);
    }
    let xs = &tables[off..off + len];
    let ys = &tables[off + len..off + 2 * len];
    // held beyond the ends
    if len == 1 || x <= xs[0] {
        return (ys[0], zero);
    }
    if x >= xs[len - 1] {
        return (ys[len - 1], zero);
    }
    // bisection: xs[lo] <= x < xs[hi]
    let mut lo = 0usize;
    let mut hi = len - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if xs[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // linear interpolation, the segment width is > 0 by validation
    let dx = xs[hi] - xs[lo];
    let slope = (ys[hi] - ys[lo]) / dx;
    (ys[lo] + slope * (x - xs[lo]), slope)
}

/// Longest table [`lookup_lanes`] scans with masks on the lane types; a
/// longer one is bisected lane by lane. A scan costs one comparison and four
/// selects per point for all lanes at once, a bisection about `log2(len)`
/// dependent, data-dependent branches per lane.
pub const LANE_SCAN_MAX: usize = 64;

/// [`curve_lookup`] for every lane of `x`. The table is shared by all lanes
/// (a run's curve slots are), so on the lane types a table of up to
/// [`LANE_SCAN_MAX`] points is scanned once with masks: the segment of each
/// lane is the last `k ≤ len − 2` with `xs[k] <= x`, the one the bisection
/// finds, and the value and slope are computed with the same operations as
/// [`curve_lookup`], so the result is the same bit for bit. A longer table
/// is bisected lane by lane. For the scalar types this is [`curve_lookup`]
/// itself.
#[inline(always)]
pub fn lookup_lanes<T: Real>(tables: &[T::Scalar], off: usize, len: usize, x: T) -> (T, T) {
    if T::LANES == 1 || len > LANE_SCAN_MAX {
        let mut slope = [T::Scalar::zero(); MAX_LANES];
        let y = T::from_fn(|i| {
            let (y, s) = curve_lookup(tables, off, len, x.extract(i));
            slope[i] = s;
            y
        });
        return (y, T::from_fn(|i| slope[i]));
    }
    let zero = T::zero();
    // empty tables are rejected before a run; be safe anyway
    if len == 0 {
        return (zero, zero);
    }
    let xs = &tables[off..off + len];
    let ys = &tables[off + len..off + 2 * len];
    if len == 1 {
        return (T::splat(ys[0]), zero);
    }
    // the segment xs[lo] <= x < xs[lo + 1] of each lane (lo = 0 below the table)
    let (mut x_lo, mut y_lo) = (T::splat(xs[0]), T::splat(ys[0]));
    let (mut x_hi, mut y_hi) = (T::splat(xs[1]), T::splat(ys[1]));
    for k in 1..len - 1 {
        let xk = T::splat(xs[k]);
        let m = xk.cmp_le(x);
        x_lo = T::select(x_lo, xk, m);
        y_lo = T::select(y_lo, T::splat(ys[k]), m);
        x_hi = T::select(x_hi, T::splat(xs[k + 1]), m);
        y_hi = T::select(y_hi, T::splat(ys[k + 1]), m);
    }
    // linear interpolation, the segment width is > 0 by validation
    let dx = x_hi - x_lo;
    let slope = (y_hi - y_lo) / dx;
    let y = y_lo + slope * (x - x_lo);
    // held beyond the ends (below first, as in the scalar lookup)
    let below = x.cmp_le(T::splat(xs[0]));
    let above = x.cmp_ge(T::splat(xs[len - 1]));
    let y = T::select(
        T::select(y, T::splat(ys[len - 1]), above),
        T::splat(ys[0]),
        below,
    );
    (y, T::select(slope, zero, below | above))
}
