//! The float type the models are generic over (f64 reference, f32 fast path).

use num_traits::{Float, FromPrimitive};

/// A floating-point type the model code runs in: `f64` (reference) or `f32`
/// (the same precision as the GPU).
pub trait Real: Float + FromPrimitive + Send + Sync + std::fmt::Debug + 'static {
    /// Converts an `f64` constant to this type.
    #[inline(always)]
    fn c(x: f64) -> Self {
        <Self as FromPrimitive>::from_f64(x).unwrap()
    }
    /// Widens to `f64`.
    #[inline(always)]
    fn f(self) -> f64 {
        self.to_f64().unwrap()
    }
    /// Clamps to `[lo, hi]` (WGSL `clamp`).
    #[inline(always)]
    fn clampr(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// WGSL `select(f, t, cond)`.
    #[inline(always)]
    fn select(f: Self, t: Self, cond: bool) -> Self {
        if cond {
            t
        } else {
            f
        }
    }
}

impl Real for f32 {}
impl Real for f64 {}

/// `exp(x) − 1` without the cancellation of `exp(x) − 1` near 0: a
/// five-term Taylor series for |x| < 0.1 (relative error < 2e-9), else
/// `exp(x) − 1`. Twin of `expm1` in `shaders/paths.wgsl` (WGSL has none).
#[inline(always)]
pub fn expm1<T: Real>(x: T) -> T {
    let series = x
        * (T::one()
            + x * (T::c(0.5)
                + x * (T::c(1.0 / 6.0) + x * (T::c(1.0 / 24.0) + x * T::c(1.0 / 120.0)))));
    T::select(x.exp() - T::one(), series, x.abs() < T::c(0.1))
}
