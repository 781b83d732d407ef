//! Parameter distributions: fixed, uniform, normal, log-normal and truncated
//! normal, each mapped from a uniform `u ∈ (0, 1)` by its inverse CDF (so
//! Latin hypercube strata and the Gaussian copula apply to every kind).

use crate::error::{Error, Result};

/// √2.
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Standard normal CDF Φ(x), through `libm::erfc` (pure Rust, so the same
/// bits on every platform).
pub fn norm_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / SQRT2)
}

/// Standard normal quantile Φ⁻¹(p) for p in (0, 1): Acklam's rational
/// approximation (relative error < 1.2e-9) refined by one Halley step on
/// [`norm_cdf`] (then accurate to a few ulp). Returns ∓∞ at p = 0, 1.
pub fn norm_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383577518672690e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        let q = libm::sqrt(-2.0 * libm::log(q));
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let mut x = if p < P_LOW {
        tail(p)
    } else if p > 1.0 - P_LOW {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // one halley step on the exact cdf
    let e = if x < 0.0 {
        norm_cdf(x) - p
    } else {
        (1.0 - p) - 0.5 * libm::erfc(x / SQRT2)
    };
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * libm::exp(0.5 * x * x);
    x -= u / (1.0 + 0.5 * x * u);
    x
}

/// One parameter's distribution, in the parameter's SI unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Dist {
    /// Always `value`.
    Fixed {
        /// The value.
        value: f64,
    },
    /// Uniform on `[min, max]`.
    Uniform {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// Normal `N(mean, sd²)`, truncated to `[min, max]` (either may be
    /// infinite; both infinite = the plain normal).
    Normal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal (> 0).
        sd: f64,
        /// Lower truncation bound (−∞ = none).
        min: f64,
        /// Upper truncation bound (+∞ = none).
        max: f64,
    },
    /// Log-normal: `ln x ~ N(ln median, sigma²)`, truncated to `[min, max]`
    /// (`min` ≥ 0; 0 and +∞ = untruncated).
    LogNormal {
        /// Median (e^μ, > 0).
        median: f64,
        /// Standard deviation of ln x (> 0).
        sigma: f64,
        /// Lower truncation bound (0 = none).
        min: f64,
        /// Upper truncation bound (+∞ = none).
        max: f64,
    },
}

/// Standard normal truncated to `[a, b]` (in z units) at probability `u`,
/// computed in the tail nearer zero so that far tails keep their precision.
fn trunc_std_normal(a: f64, b: f64, u: f64) -> f64 {
    if a == f64::NEG_INFINITY && b == f64::INFINITY {
        return norm_quantile(u);
    }
    if a > 0.0 {
        // upper tail: mirror to the lower tail
        return -trunc_std_normal(-b, -a, 1.0 - u);
    }
    let (fa, fb) = (norm_cdf(a), norm_cdf(b));
    norm_quantile(fa + u * (fb - fa)).clamp(a, b)
}

impl Dist {
    /// The truncation bounds `[a, b]` of a normal or log-normal in standard
    /// scores (of ln x for the log-normal; a log-normal's `min` ≤ 0 is no
    /// bound); ±∞ for the other kinds.
    fn z_bounds(&self) -> (f64, f64) {
        let z = |mean: f64, sd: f64, lo: f64, hi: f64| ((lo - mean) / sd, (hi - mean) / sd);
        match *self {
            Dist::Normal { mean, sd, min, max } => z(mean, sd, min, max),
            // a log-normal is a normal in ln x
            Dist::LogNormal {
                median,
                sigma,
                min,
                max,
            } => z(
                median.ln(),
                sigma,
                if min > 0.0 {
                    min.ln()
                } else {
                    f64::NEG_INFINITY
                },
                max.ln(),
            ),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }
    /// The value at cumulative probability `u` ∈ (0, 1) (inverse CDF).
    pub fn from_u(&self, u: f64) -> f64 {
        let (a, b) = self.z_bounds();
        match *self {
            Dist::Fixed { value } => value,
            Dist::Uniform { min, max } => min + (max - min) * u,
            Dist::Normal { mean, sd, min, max } => {
                (mean + sd * trunc_std_normal(a, b, u)).clamp(min, max)
            }
            Dist::LogNormal {
                median,
                sigma,
                min,
                max,
            } => libm::exp(median.ln() + sigma * trunc_std_normal(a, b, u)).clamp(min, max),
        }
    }
    /// The value at a standard-normal score `z` (the Gaussian copula):
    /// `from_u(Φ(z))`, computed directly for untruncated (log-)normals.
    pub fn from_z(&self, z: f64) -> f64 {
        match *self {
            Dist::Normal { mean, sd, min, max }
                if min == f64::NEG_INFINITY && max == f64::INFINITY =>
            {
                mean + sd * z
            }
            Dist::LogNormal {
                median,
                sigma,
                min,
                max,
            } if min <= 0.0 && max == f64::INFINITY => libm::exp(median.ln() + sigma * z),
            _ => {
                let u = norm_cdf(z).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
                self.from_u(u)
            }
        }
    }
    /// True for a fixed value (no variance).
    pub fn is_fixed(&self) -> bool {
        matches!(self, Dist::Fixed { .. })
    }
    /// Analytic mean and variance (for the checks; truncated normals use the
    /// closed form with φ and Φ).
    pub fn mean_var(&self) -> (f64, f64) {
        let phi = |z: f64| {
            if z.is_finite() {
                (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
            } else {
                0.0
            }
        };
        let zphi = |z: f64| if z.is_finite() { z * phi(z) } else { 0.0 };
        match *self {
            Dist::Fixed { value } => (value, 0.0),
            Dist::Uniform { min, max } => (0.5 * (min + max), (max - min).powi(2) / 12.0),
            Dist::Normal { mean, sd, .. } => {
                let (a, b) = self.z_bounds();
                let zz = norm_cdf(b) - norm_cdf(a);
                let m = (phi(a) - phi(b)) / zz;
                let v = 1.0 + (zphi(a) - zphi(b)) / zz - m * m;
                (mean + sd * m, sd * sd * v)
            }
            Dist::LogNormal {
                median,
                sigma,
                min,
                max,
            } => {
                let mu = median.ln();
                let s2 = sigma * sigma;
                if min <= 0.0 && max == f64::INFINITY {
                    let m = (mu + 0.5 * s2).exp();
                    (m, (s2.exp() - 1.0) * (2.0 * mu + s2).exp())
                } else {
                    // moments of a truncated log-normal: E[x^k] = e^{kμ + k²σ²/2}
                    // [Φ(b − kσ) − Φ(a − kσ)] / [Φ(b) − Φ(a)]
                    let (a, b) = self.z_bounds();
                    let zz = norm_cdf(b) - norm_cdf(a);
                    let mk = |k: f64| {
                        (k * mu + 0.5 * k * k * s2).exp()
                            * (norm_cdf(b - k * sigma) - norm_cdf(a - k * sigma))
                            / zz
                    };
                    let m1 = mk(1.0);
                    (m1, mk(2.0) - m1 * m1)
                }
            }
        }
    }
    /// Lower and upper bounds of the support.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Dist::Fixed { value } => (value, value),
            Dist::Uniform { min, max } => (min, max),
            Dist::Normal { min, max, .. } => (min, max),
            Dist::LogNormal { min, max, .. } => (min.max(0.0), max),
        }
    }
    /// Restricts the support to `[lo, hi]` (the model's valid range, for the
    /// `truncate` policy); an error naming `field` if nothing is left.
    pub fn truncated(&self, field: &str, lo: f64, hi: f64) -> Result<Dist> {
        let (a, b) = self.support();
        let (a, b) = (a.max(lo), b.min(hi));
        if a > b || (a == b && !self.is_fixed()) {
            return Err(Error::setting(
                field,
                format!(
                    "the distribution has no mass inside the parameter's valid range [{lo}, {hi}]"
                ),
            ));
        }
        Ok(match *self {
            Dist::Fixed { value } => Dist::Fixed { value },
            Dist::Uniform { .. } => Dist::Uniform { min: a, max: b },
            Dist::Normal { mean, sd, .. } => Dist::Normal {
                mean,
                sd,
                min: a,
                max: b,
            },
            Dist::LogNormal { median, sigma, .. } => Dist::LogNormal {
                median,
                sigma,
                min: a,
                max: b,
            },
        })
    }
    /// Short description, e.g. `normal(mean 1, sd 0.1)`.
    pub fn describe(&self) -> String {
        let b = |min: f64, max: f64, none_lo: f64| {
            if min == none_lo && max == f64::INFINITY {
                String::new()
            } else {
                format!(" in [{min}, {max}]")
            }
        };
        match *self {
            Dist::Fixed { value } => format!("fixed {value}"),
            Dist::Uniform { min, max } => format!("uniform [{min}, {max}]"),
            Dist::Normal { mean, sd, min, max } => {
                format!(
                    "normal(mean {mean}, sd {sd}){}",
                    b(min, max, f64::NEG_INFINITY)
                )
            }
            Dist::LogNormal {
                median,
                sigma,
                min,
                max,
            } => format!(
                "log-normal(median {median}, sigma {sigma}){}",
                b(min, max, 0.0)
            ),
        }
    }
}

crate::fields::named_fields! {
    /// A distribution as written in a spec's `[distributions]` table.
    #[derive(Debug, Clone, Default, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct RawDist {
        /// `fixed`, `uniform`, `normal`, `lognormal` or `truncnormal`.
        pub dist: String,
    }
    /// The numbers of the table by key, in this order.
    numbers, numbers_mut, NUMBERS: Option<f64> {
        /// Fixed value (default: the nominal).
        value,
        /// Mean (normal; default: the nominal).
        mean,
        /// Standard deviation.
        sd,
        /// Standard deviation as a fraction of |mean| (0.05 = 5 %).
        rel_sd,
        /// Lower bound (uniform; truncation bound of normal kinds).
        min,
        /// Upper bound.
        max,
        /// Uniform on nominal × (1 ± rel) (0.1 = ±10 %).
        rel,
        /// Log-normal median (default: the nominal).
        median,
        /// Log-normal sd of ln x.
        sigma,
    }
}

impl RawDist {
    /// Resolves against the parameter's nominal value; errors name `field`.
    pub fn resolve(&self, field: &str, nominal: f64) -> Result<Dist> {
        let bad = |why: String| Error::setting(field, why);
        let allowed: &[&str] = match self.dist.as_str() {
            "fixed" => &["value"],
            "uniform" => &["min", "max", "rel"],
            "normal" => &["mean", "sd", "rel_sd", "min", "max"],
            "truncnormal" | "truncated-normal" => &["mean", "sd", "rel_sd", "min", "max"],
            "lognormal" | "log-normal" => &["median", "sigma", "min", "max"],
            other => {
                return Err(bad(format!(
                    "unknown distribution `{other}` (use fixed, uniform, normal, lognormal or truncnormal)"
                )))
            }
        };
        for (k, v) in self.numbers() {
            if v.is_some() && !allowed.contains(&k) {
                return Err(bad(format!(
                    "`{k}` does not apply to a {} distribution (it takes: {})",
                    self.dist,
                    allowed.join(", ")
                )));
            }
        }
        // the bounds may be infinite (checked for NaN below)
        for (k, v) in self.numbers() {
            if k == "min" || k == "max" {
                continue;
            }
            if let Some(v) = *v {
                if !v.is_finite() {
                    return Err(bad(format!("`{k}` must be finite, got {v}")));
                }
            }
        }
        let finite_or_nan = |k: &str, v: Option<f64>| -> Result<()> {
            match v {
                Some(x) if x.is_nan() => Err(bad(format!("`{k}` must be a number, got NaN"))),
                _ => Ok(()),
            }
        };
        finite_or_nan("min", self.min)?;
        finite_or_nan("max", self.max)?;
        let sd_of = |mean: f64| -> Result<f64> {
            let sd = match (self.sd, self.rel_sd) {
                (Some(_), Some(_)) => return Err(bad("give `sd` or `rel_sd`, not both".into())),
                (Some(sd), None) => sd,
                (None, Some(r)) => {
                    if r <= 0.0 {
                        return Err(bad(format!("`rel_sd` must be > 0, got {r}")));
                    }
                    r * mean.abs()
                }
                (None, None) => return Err(bad("missing `sd` (or `rel_sd`)".into())),
            };
            if sd <= 0.0 {
                return Err(bad(format!(
                    "the standard deviation must be > 0, got {sd} (use dist = \"fixed\" for no spread)"
                )));
            }
            Ok(sd)
        };
        let bounds = |lo_none: f64| -> Result<(f64, f64)> {
            let lo = self.min.unwrap_or(lo_none);
            let hi = self.max.unwrap_or(f64::INFINITY);
            if lo >= hi {
                return Err(bad(format!(
                    "bounds must satisfy min < max, got [{lo}, {hi}]"
                )));
            }
            Ok((lo, hi))
        };
        let d = match self.dist.as_str() {
            "fixed" => Dist::Fixed {
                value: self.value.unwrap_or(nominal),
            },
            "uniform" => match (self.min, self.max, self.rel) {
                (Some(a), Some(b), None) => {
                    if !(a.is_finite() && b.is_finite() && a < b) {
                        return Err(bad(format!(
                            "uniform bounds must be finite with min < max, got [{a}, {b}]"
                        )));
                    }
                    Dist::Uniform { min: a, max: b }
                }
                (None, None, Some(r)) => {
                    if r <= 0.0 {
                        return Err(bad(format!("`rel` must be > 0, got {r}")));
                    }
                    let (a, b) = (nominal * (1.0 - r), nominal * (1.0 + r));
                    if nominal == 0.0 {
                        return Err(bad(
                            "`rel` needs a nonzero nominal value; give min and max".into()
                        ));
                    }
                    Dist::Uniform {
                        min: a.min(b),
                        max: a.max(b),
                    }
                }
                _ => return Err(bad(
                    "a uniform distribution takes `min` and `max`, or `rel` (nominal × (1 ± rel))"
                        .into(),
                )),
            },
            "normal" | "truncnormal" | "truncated-normal" => {
                let mean = self.mean.unwrap_or(nominal);
                let sd = sd_of(mean)?;
                let (min, max) = bounds(f64::NEG_INFINITY)?;
                if self.dist != "normal" && self.min.is_none() && self.max.is_none() {
                    return Err(bad("a truncated normal needs `min` and/or `max`".into()));
                }
                let d = Dist::Normal { mean, sd, min, max };
                // guard against bounds with (numerically) no mass
                let (a, b) = ((min - mean) / sd, (max - mean) / sd);
                if a > 30.0 || b < -30.0 {
                    return Err(bad(format!(
                        "bounds [{min}, {max}] lie more than 30 sd from the mean {mean}"
                    )));
                }
                d
            }
            _ => {
                let median = self.median.unwrap_or(nominal);
                if median <= 0.0 {
                    return Err(bad(format!(
                        "a log-normal needs a median > 0, got {median}"
                    )));
                }
                let sigma = self
                    .sigma
                    .ok_or_else(|| bad("missing `sigma` (sd of ln x)".into()))?;
                if sigma <= 0.0 {
                    return Err(bad(format!("`sigma` must be > 0, got {sigma}")));
                }
                let (min, max) = bounds(0.0)?;
                if min < 0.0 {
                    return Err(bad(format!("a log-normal's `min` must be >= 0, got {min}")));
                }
                Dist::LogNormal {
                    median,
                    sigma,
                    min,
                    max,
                }
            }
        };
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn quantile_known_values() {
        // reference values of the standard normal quantile (tables)
        assert!((norm_quantile(0.975) - 1.959963984540054).abs() < 1e-14);
        assert!((norm_quantile(0.5)).abs() < 1e-15);
        assert!((norm_quantile(1e-10) + 6.361340902404056).abs() < 1e-11);
        assert!((norm_cdf(1.0) - 0.8413447460685429).abs() < 1e-15);
    }
}
