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
    let hi = curve_lookup_bisect(xs, x);
    let lo = hi - 1;
    // linear interpolation, the segment width is > 0 by validation
    let dx = xs[hi] - xs[lo];
    let slope = (ys[hi] - ys[lo]) / dx;
    (ys[lo] + slope * (x - xs[lo]), slope)
}

/// The segment of `x` in the strictly increasing `xs` (at least two points,
/// `xs[0] <= x < xs[len − 1]`) by bisection: the `hi` with
/// `xs[hi − 1] <= x < xs[hi]`. Shared by [`curve_lookup`] and the table paths
/// ([`crate::paths::table_segment`]). Twin of `curve_lookup_bisect` in
/// `shaders/paths.wgsl`.
#[inline(always)]
pub fn curve_lookup_bisect<S: RealScalar>(xs: &[S], x: S) -> usize {
    let mut lo = 0usize;
    let mut hi = xs.len() - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if xs[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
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

/// How a sampled table path is interpolated between its points
/// (`interpolation = "linear" | "cubic" | "pchip"` on a table path).
///
/// - `linear`: straight segments; the rate is piecewise constant (it jumps
///   at each sample). The default for inline tables, excitation and
///   activation: bounded inputs that may step.
/// - `cubic`: the not-a-knot cubic spline through the points (C², exact for
///   cubic polynomials; SciPy's `CubicSpline` default). The rate is the
///   spline's derivative, continuous. The default for `.sto`/`.mot` length
///   columns (sampled kinematics), as OpenSim turns storage data into splines.
/// - `pchip`: the monotone piecewise-cubic Hermite interpolant of Fritsch and
///   Carlson (1980, doi:10.1137/0717021; SciPy's `PchipInterpolator`): C¹,
///   never overshoots, keeps a monotone EMG envelope monotone.
///
/// Both cubic kinds are stored as Hermite segments: the values and one slope
/// per point ([`Tables::push_hermite`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Linear segments.
    #[default]
    Linear,
    /// Not-a-knot cubic spline.
    Cubic,
    /// Monotone piecewise-cubic Hermite (Fritsch–Carlson).
    Pchip,
}

impl Interpolation {
    /// Its spec name.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Cubic => "cubic",
            Interpolation::Pchip => "pchip",
        }
    }
    /// True when the table is stored with slopes (Hermite segments).
    pub fn is_hermite(self) -> bool {
        self != Interpolation::Linear
    }
    /// The slope dy/dx at each point of `(x, y)` for the Hermite kinds
    /// (empty for `linear`). `x` strictly increasing, as validated.
    pub fn slopes(self, x: &[f64], y: &[f64]) -> Vec<f64> {
        match self {
            Interpolation::Linear => vec![],
            Interpolation::Cubic => not_a_knot_slopes(x, y),
            Interpolation::Pchip => pchip_slopes(x, y),
        }
    }
}

/// The widths `x[i+1] − x[i]` and secant slopes of the segments of `(x, y)`.
fn secants(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let dx: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let del = (0..dx.len()).map(|i| (y[i + 1] - y[i]) / dx[i]).collect();
    (dx, del)
}

/// Slopes of the not-a-knot cubic spline through `(x, y)` (SciPy's
/// `CubicSpline(bc_type="not-a-knot")`): the tridiagonal system of C²
/// continuity at the interior points, with the third derivative continuous
/// across the second and the second-last point. Two points give the line,
/// three the parabola through them.
pub fn not_a_knot_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let (dx, del) = secants(x, y);
    if n == 2 {
        return vec![del[0]; 2];
    }
    if n == 3 {
        // the parabola through the three points
        let c = (del[1] - del[0]) / (dx[0] + dx[1]);
        return vec![del[0] - c * dx[0], del[0] + c * dx[0], del[1] + c * dx[1]];
    }
    // rows: sub a[i] s[i-1] + diag b[i] s[i] + sup c[i] s[i+1] = r[i]
    let (mut a, mut b, mut c, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // not-a-knot at the start
    let d0 = dx[0] + dx[1];
    b[0] = dx[1];
    c[0] = d0;
    r[0] = ((dx[0] + 2.0 * d0) * dx[1] * del[0] + dx[0] * dx[0] * del[1]) / d0;
    // C² at the interior points
    for i in 1..n - 1 {
        a[i] = dx[i];
        b[i] = 2.0 * (dx[i - 1] + dx[i]);
        c[i] = dx[i - 1];
        r[i] = 3.0 * (dx[i] * del[i - 1] + dx[i - 1] * del[i]);
    }
    // not-a-knot at the end
    let d1 = dx[n - 2] + dx[n - 3];
    a[n - 1] = d1;
    b[n - 1] = dx[n - 3];
    r[n - 1] =
        (dx[n - 2] * dx[n - 2] * del[n - 3] + (2.0 * d1 + dx[n - 2]) * dx[n - 3] * del[n - 2]) / d1;
    // thomas algorithm (the eliminated diagonal stays positive for
    // increasing x: the first and last rows reduce to d0 and d1)
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut s = vec![0.0; n];
    s[n - 1] = r[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        s[i] = (r[i] - c[i] * s[i + 1]) / b[i];
    }
    s
}

/// Slopes of the monotone piecewise-cubic Hermite interpolant (Fritsch and
/// Carlson 1980, doi:10.1137/0717021, with SciPy's `PchipInterpolator`
/// weights and end conditions): zero at a local extremum of the data, else
/// the weighted harmonic mean of the neighbouring secants.
pub fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let (h, del) = secants(x, y);
    if n == 2 {
        return vec![del[0]; 2];
    }
    let mut m = vec![0.0; n];
    for k in 1..n - 1 {
        let (d0, d1) = (del[k - 1], del[k]);
        if d0 * d1 > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    // the three-point end slope, kept shape-preserving
    let sign = |v: f64| (v > 0.0) as i8 - (v < 0.0) as i8;
    let edge = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let d = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if sign(d) != sign(d0) {
            0.0
        } else if sign(d0) != sign(d1) && d.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            d
        }
    };
    m[0] = edge(h[0], h[1], del[0], del[1]);
    m[n - 1] = edge(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    m
}

impl Tables {
    /// Appends a Hermite table (x, then y, then the slope dy/dx at each
    /// point) and returns its offset.
    pub fn push_hermite(&mut self, x: &[f64], y: &[f64], m: &[f64]) -> usize {
        let off = self.push(x, y);
        self.data.extend_from_slice(m);
        off
    }
}
