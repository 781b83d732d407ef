//! The number type the models are generic over: scalar `f64` (the
//! reference), scalar `f32` (the GPU's precision), dual numbers (sessions'
//! gradients, [`crate::session::dual::Dual`]) and SIMD *lanes* of muscles
//! (`wide`'s `f64x4` / `f32x8`, and `f64x8` / `f32x16` where the CPU has
//! AVX-512), so that every model is written once and the CPU backends run
//! [`Real::LANES`] muscles per instruction.
//!
//! # Writing model code against [`Real`]
//!
//! A value of type `T: Real` holds one number per lane: one for the scalar
//! types, 4, 8 or 16 for the lane types, each lane a different muscle.
//! Arithmetic (`+ - * /`, unary `-`) and the math functions (`exp`, `ln`,
//! `powf`, `sqrt`, `max`, …, the `std` names) act lane by lane.
//!
//! **Masks.** A comparison does not return a `bool` but a [`Real::Mask`]:
//! one truth value per lane (`bool` for the scalar types, an all-ones/all-zeros
//! bit pattern per lane for the lane types). Compare with
//! [`Real::cmp_lt`], [`Real::cmp_le`], [`Real::cmp_gt`], [`Real::cmp_ge`],
//! [`Real::cmp_eq`], [`Real::cmp_ne`], test with [`Real::is_finite`],
//! [`Real::is_nan`]; combine masks with `&` (and), `|` (or), `!` (not) —
//! never `&&`/`||`, which would need one `bool`. [`Mask::any`] and
//! [`Mask::all`] reduce a mask to a `bool` over the lanes.
//!
//! **Branches.** A branch on a value becomes a select, in WGSL's argument
//! order: `T::select(if_false, if_true, mask)`, e.g.
//! `T::select(passive, T::zero(), x.cmp_lt(T::c(1.0)))`. Both sides are
//! evaluated for every lane (as on the GPU), so each side must be harmless
//! (finite, or discarded) where it is not chosen: guard a `ln`/`sqrt`/`powf`
//! argument with `max`/`select` instead of relying on the branch.
//!
//! **Loops.** A loop runs the same number of times in every lane: either a
//! fixed count (as its WGSL twin has), or `while mask.any()` with the lanes
//! that are done frozen by `select` (`x = T::select(x, x_new, active)`), so a
//! finished lane's value does not move while the others iterate.
//!
//! **Per-lane data.** A lookup whose index depends on a lane's value (a
//! table bisection, a per-muscle path kind) is done lane by lane with
//! [`Real::from_fn`] over [`Real::extract`]: `T::from_fn(|i| f(x.extract(i)))`
//! evaluates the scalar code for each lane and packs the results (for the
//! scalar types it calls `f` once, so results are unchanged).
//!
//! **Scalars.** For `f32` and `f64` every operation delegates to `std`, so
//! results are bit-identical to code written with plain floats; `Mask =
//! bool`, `Scalar = Self`, `LANES = 1`. Code that needs a plain float (output
//! writers) bounds on [`RealScalar`] and widens with [`RealScalar::f`].

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};
use wide::{f32x16, f32x8, f64x4, f64x8};

/// What every lane type ([`Mask`], [`Real`]) is: plain data that may cross
/// threads.
pub trait Plain: Copy + Send + Sync + Debug + 'static {}
impl<T: Copy + Send + Sync + Debug + 'static> Plain for T {}

/// One truth value per lane: `bool` for the scalar types, a lane bit pattern
/// for the SIMD types. Combine with `&`, `|`, `!`.
pub trait Mask: Plain + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// True if any lane is true.
    fn any(self) -> bool;
    /// True if every lane is true.
    fn all(self) -> bool;
    /// The same truth value in every lane.
    fn splat(b: bool) -> Self;
    /// The truth value of lane `i`.
    fn lane(self, i: usize) -> bool;
    /// A mask built lane by lane.
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self;
}

/// The lane methods of a one-lane type (a `bool` mask, a scalar [`Real`]):
/// the value is its only lane. `$lane` names the accessor (`lane` of
/// [`Mask`], `extract` of [`Real`]).
macro_rules! one_lane {
    ($lane:ident) => {
        #[inline(always)]
        fn splat(x: Self) -> Self {
            x
        }
        #[inline(always)]
        fn $lane(self, _i: usize) -> Self {
            self
        }
        #[inline(always)]
        fn from_fn(mut f: impl FnMut(usize) -> Self) -> Self {
            f(0)
        }
    };
}

impl Mask for bool {
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    one_lane!(lane);
}

/// A number type the model code runs in: one value per lane (see the module
/// documentation for masks, branches, loops and per-lane lookups).
pub trait Real:
    Plain
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// One truth value per lane (`bool` for scalars).
    type Mask: Mask;
    /// The type of one lane (`Self` for the scalar types).
    type Scalar: RealScalar;
    /// Number of lanes (muscles per value): 1 for the scalar types.
    const LANES: usize;

    /// An `f64` constant, rounded to this precision, in every lane.
    fn c(x: f64) -> Self;
    /// Zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::c(0.0)
    }
    /// One.
    #[inline(always)]
    fn one() -> Self {
        Self::c(1.0)
    }
    /// A lane value in every lane.
    fn splat(x: Self::Scalar) -> Self;
    /// The value of lane `i` (`i < LANES`).
    fn extract(self, i: usize) -> Self::Scalar;
    /// A value built lane by lane from `f(lane)`.
    fn from_fn(f: impl FnMut(usize) -> Self::Scalar) -> Self;

    /// `e^x`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `self^y`.
    fn powf(self, y: Self) -> Self;
    /// `self^n` for an integer `n` (repeated squaring, as `std`'s `powi`).
    fn powi(self, n: i32) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Cube root.
    fn cbrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Larger of the two (the other one if one is NaN).
    fn max(self, o: Self) -> Self;
    /// Smaller of the two (the other one if one is NaN).
    fn min(self, o: Self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Hyperbolic sine.
    fn sinh(self) -> Self;
    /// Hyperbolic cosine.
    fn cosh(self) -> Self;
    /// Inverse hyperbolic sine.
    fn asinh(self) -> Self;
    /// Tangent.
    fn tan(self) -> Self;
    /// Arctangent.
    fn atan(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Arcsine.
    fn asin(self) -> Self;
    /// Arccosine.
    fn acos(self) -> Self;
    /// Largest integer ≤ self.
    fn floor(self) -> Self;
    /// Smallest integer ≥ self.
    fn ceil(self) -> Self;
    /// Nearest integer, half-way cases away from zero.
    fn round(self) -> Self;
    /// Integer part (towards zero).
    fn trunc(self) -> Self;
    /// `self − trunc(self)`.
    fn fract(self) -> Self;
    /// `e^x − 1`, accurate near 0.
    fn exp_m1(self) -> Self;
    /// `ln(1 + x)`, accurate near 0.
    fn ln_1p(self) -> Self;
    /// 1 with the sign of `self` (NaN for NaN).
    fn signum(self) -> Self;
    /// `1 / self` (exact division, not an estimate).
    fn recip(self) -> Self;
    /// `self * a + b` with one rounding.
    fn mul_add(self, a: Self, b: Self) -> Self;

    /// Lane-wise `self < o`.
    fn cmp_lt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self <= o`.
    fn cmp_le(self, o: Self) -> Self::Mask;
    /// Lane-wise `self > o`.
    fn cmp_gt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self >= o`.
    fn cmp_ge(self, o: Self) -> Self::Mask;
    /// Lane-wise `self == o`.
    fn cmp_eq(self, o: Self) -> Self::Mask;
    /// Lane-wise `self != o`.
    fn cmp_ne(self, o: Self) -> Self::Mask;
    /// Lanes that are neither infinite nor NaN.
    fn is_finite(self) -> Self::Mask;
    /// Lanes that are NaN.
    fn is_nan(self) -> Self::Mask;

    /// WGSL `select(f, t, cond)`: `t` in the lanes where `cond` holds, else `f`.
    fn select(f: Self, t: Self, cond: Self::Mask) -> Self;
    /// Clamps to `[lo, hi]` (WGSL `clamp`): `max(lo)` then `min(hi)`.
    #[inline(always)]
    fn clampr(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// The value of load-curve slot `k` at `x` on a trace (the generated
    /// WGSL's `slot_eval`; [`crate::model::CURVE_TRACED`]). Numbers never
    /// read a traced slot.
    fn traced_slot(k: usize, x: Self) -> Self {
        let _ = x;
        unreachable!("slot {k}: a traced load-curve slot read on numbers")
    }
    /// Whether slot `k` has mode `mode` on a trace (the generated WGSL's
    /// `slot_mode(k) == mode`).
    fn traced_slot_is(k: usize, mode: u32) -> Self::Mask {
        unreachable!("slot {k}, mode {mode}: a traced load-curve slot read on numbers")
    }
    /// The root `x` of the residual `g` that iterations on the values found
    /// (an initial equilibrium's bisection), with the derivative of the
    /// implicit function theorem: `dx = −(∂g/∂p)/(∂g/∂x)` at `x`, so the
    /// root's tangents do not follow the iterations' comparisons. On numbers
    /// (f64, f32, the lanes) it is `x` and `g` is not called; the dual
    /// numbers ([`crate::session::dual::Dual`]) and the tracer's forward
    /// mode ([`crate::trace::forward`]) compute the tangents. Where
    /// `∂g/∂x` is 0 or not finite the tangents are 0.
    #[inline(always)]
    fn implicit(x: Self, g: impl Fn(Self) -> Self) -> Self {
        let _ = g;
        x
    }
    /// True for the tracing type ([`crate::trace::Sym`]), whose values are
    /// nodes of a graph: code that keeps numbers between calls (a cache)
    /// takes [`Real::held`] instead.
    const TRACED: bool = false;
    /// The `n` values a model keeps between its evaluations on a trace
    /// that holds them (the generated WGSL's `model_held`, set by
    /// `model_reset` from [`crate::model::Model::held_reset`]); `None`
    /// where nothing is held (numbers, and traces of the gradient, which
    /// start every evaluation from `held_reset`).
    #[inline(always)]
    fn held(n: usize) -> Option<Vec<Self>> {
        let _ = n;
        None
    }
    /// Stores the values the next evaluation starts from (see
    /// [`Real::held`]; nothing on numbers).
    #[inline(always)]
    fn held_store(v: &[Self]) {
        let _ = v;
    }
    /// `then()` where every lane of `cond` holds, else `other` (a vector of
    /// lanes takes one side whole; a GPU invocation, one lane, takes its
    /// own). A tracing type records `if (cond) { … }`, so the branch costs
    /// nothing where it is not taken.
    #[inline(always)]
    fn when_all<const K: usize>(
        cond: Self::Mask,
        then: impl FnOnce() -> [Self; K],
        other: [Self; K],
    ) -> [Self; K] {
        if cond.all() {
            then()
        } else {
            other
        }
    }
    /// `then()` where any lane of `cond` holds (for every lane of the
    /// vector), else `other`; a tracing type records `if (cond) { … }`.
    #[inline(always)]
    fn when_any<const K: usize>(
        cond: Self::Mask,
        then: impl FnOnce() -> [Self; K],
        other: [Self; K],
    ) -> [Self; K] {
        if cond.any() {
            then()
        } else {
            other
        }
    }
    /// [`Real::repeat`] that stops once every lane is done: `body` returns
    /// the next carried values and a mask of the lanes that are done, and
    /// the loop ends after iteration `i` when `i + 1 >= min` and every lane
    /// is done (at most `n` iterations). A tracing type records a `for`
    /// with that `break` (a GPU invocation leaves when its own lane is).
    #[inline(always)]
    fn repeat_until<const K: usize>(
        n: u32,
        min: u32,
        init: [Self; K],
        mut body: impl FnMut([Self; K]) -> ([Self; K], Self::Mask),
    ) -> [Self; K] {
        let mut s = init;
        for i in 0..n {
            let (next, done) = body(s);
            s = next;
            if i + 1 >= min && done.all() {
                break;
            }
        }
        s
    }
    /// A loop of a fixed count: `body` applied `n` times to the carried
    /// values, starting from `init` (`while mask.any()` loops are this with
    /// a maximum count and the finished lanes frozen by `select`). On
    /// numbers it is that loop; a tracing type ([`crate::trace::Sym`])
    /// records `body` once and emits a WGSL `for` with loop-carried `var`s.
    #[inline(always)]
    fn repeat<const K: usize>(
        n: u32,
        init: [Self; K],
        mut body: impl FnMut([Self; K]) -> [Self; K],
    ) -> [Self; K] {
        let mut s = init;
        for _ in 0..n {
            s = body(s);
        }
        s
    }
}

/// A [`Real`] with one lane: `f64`, `f32`, dual numbers. Ordered by value,
/// and widened to `f64` with [`RealScalar::f`].
pub trait RealScalar: Real<Mask = bool, Scalar = Self> + PartialOrd + PartialEq {
    /// Widens to `f64` (a dual number's value).
    fn f(self) -> f64;
}

/// Methods of [`Real`] that call the function of the same name on `$via` (a
/// float or SIMD type, or `num_traits::Float`): those after `unary` take
/// `self`, those after `binary` `self` and a second value. Used inside the
/// `impl Real` blocks (here and for the dual numbers).
macro_rules! forward_real {
    ($via:ident; unary $($u:ident)*; binary $($b:ident)*) => {
        $(
            #[inline(always)]
            fn $u(self) -> Self {
                $via::$u(self)
            }
        )*
        $(
            #[inline(always)]
            fn $b(self, o: Self) -> Self {
                $via::$b(self, o)
            }
        )*
    };
}
pub(crate) use forward_real;

/// The items of [`Real`] that every one-lane type writes alike: the mask is
/// a `bool`, the lane type is the type itself, `select` is an `if`.
macro_rules! single_lane {
    () => {
        type Mask = bool;
        type Scalar = Self;
        const LANES: usize = 1;
        $crate::real::one_lane!(extract);
        #[inline(always)]
        fn select(f: Self, t: Self, cond: bool) -> Self {
            if cond {
                t
            } else {
                f
            }
        }
    };
}
pub(crate) use one_lane;
pub(crate) use single_lane;

macro_rules! impl_scalar {
    ($t:ident) => {
        impl Real for $t {
            single_lane!();
            #[inline(always)]
            fn c(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn zero() -> Self {
                0.0
            }
            #[inline(always)]
            fn one() -> Self {
                1.0
            }
            forward_real!($t; unary exp ln sqrt cbrt abs tanh sinh cosh asinh tan atan sin cos asin acos floor ceil round trunc fract exp_m1 ln_1p signum; binary powf max min atan2);
            #[inline(always)]
            fn powi(self, n: i32) -> Self {
                $t::powi(self, n)
            }
            #[inline(always)]
            fn recip(self) -> Self {
                1.0 / self
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $t::mul_add(self, a, b)
            }
            #[inline(always)]
            fn cmp_lt(self, o: Self) -> bool {
                self < o
            }
            #[inline(always)]
            fn cmp_le(self, o: Self) -> bool {
                self <= o
            }
            #[inline(always)]
            fn cmp_gt(self, o: Self) -> bool {
                self > o
            }
            #[inline(always)]
            fn cmp_ge(self, o: Self) -> bool {
                self >= o
            }
            #[inline(always)]
            fn cmp_eq(self, o: Self) -> bool {
                self == o
            }
            #[inline(always)]
            fn cmp_ne(self, o: Self) -> bool {
                self != o
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            #[inline(always)]
            fn is_nan(self) -> bool {
                $t::is_nan(self)
            }
        }
        impl RealScalar for $t {
            #[inline(always)]
            fn f(self) -> f64 {
                self as f64
            }
        }
    };
}

impl_scalar!(f32);
impl_scalar!(f64);

/// The mask of a lane type `V` (`wide`'s convention: all bits of a lane set
/// for true, clear for false).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneMask<V>(pub V);

impl<V: BitAnd<Output = V>> BitAnd for LaneMask<V> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        LaneMask(self.0 & o.0)
    }
}
impl<V: BitOr<Output = V>> BitOr for LaneMask<V> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        LaneMask(self.0 | o.0)
    }
}
impl<V: Not<Output = V>> Not for LaneMask<V> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        LaneMask(!self.0)
    }
}

/// `std`'s `powi` algorithm (compiler-rt `__powidf2`: square and multiply
/// from the low bit, a reciprocal at the end for negative `n`), lane-wise.
#[inline(always)]
pub(crate) fn powi_lanes<T: Real>(x: T, n: i32) -> T {
    let mut a = x;
    let mut b = n.unsigned_abs();
    let mut r = T::one();
    loop {
        if b & 1 == 1 {
            r *= a;
        }
        b >>= 1;
        if b == 0 {
            break;
        }
        a *= a;
    }
    if n < 0 {
        T::one() / r
    } else {
        r
    }
}

/// The lane-wise comparisons `cmp_*` of a SIMD type `$v`, each through its
/// `simd_*` twin.
macro_rules! lane_cmp {
    ($v:ident; $($f:ident $g:ident),*) => {
        $(
            #[inline(always)]
            fn $f(self, o: Self) -> Self::Mask {
                LaneMask($v::$g(self, o))
            }
        )*
    };
}

macro_rules! impl_lanes {
    ($v:ident, $t:ident, $u:ident, $n:expr) => {
        impl Mask for LaneMask<$v> {
            #[inline(always)]
            fn any(self) -> bool {
                self.0.any()
            }
            #[inline(always)]
            fn all(self) -> bool {
                self.0.all()
            }
            #[inline(always)]
            fn splat(b: bool) -> Self {
                LaneMask($v::from_bits(wide::$u::splat(if b { !0 } else { 0 })))
            }
            #[inline(always)]
            fn lane(self, i: usize) -> bool {
                (self.0.to_bitmask() >> i) & 1 == 1
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
                LaneMask($v::from_bits(wide::$u::from_array(std::array::from_fn(
                    |i| if f(i) { !0 } else { 0 },
                ))))
            }
        }

        impl Real for $v {
            type Mask = LaneMask<$v>;
            type Scalar = $t;
            const LANES: usize = $n;
            #[inline(always)]
            fn c(x: f64) -> Self {
                $v::splat(x as $t)
            }
            #[inline(always)]
            fn zero() -> Self {
                $v::ZERO
            }
            #[inline(always)]
            fn one() -> Self {
                $v::ONE
            }
            #[inline(always)]
            fn splat(x: $t) -> Self {
                $v::splat(x)
            }
            #[inline(always)]
            fn extract(self, i: usize) -> $t {
                self.as_array()[i]
            }
            #[inline(always)]
            fn from_fn(f: impl FnMut(usize) -> $t) -> Self {
                $v::from_array(std::array::from_fn(f))
            }
            forward_real!($v; unary exp ln sqrt cbrt abs tanh sinh cosh tan atan sin cos asin acos floor ceil round trunc fract exp_m1 ln_1p signum; binary max min atan2);
            #[inline(always)]
            fn powf(self, y: Self) -> Self {
                $v::powf_simd(self, y)
            }
            #[inline(always)]
            fn powi(self, n: i32) -> Self {
                powi_lanes(self, n)
            }
            // rare in the hot loop; std per lane keeps its accuracy near 0
            #[inline(always)]
            fn asinh(self) -> Self {
                <Self as Real>::from_fn(|i| self.as_array()[i].asinh())
            }
            #[inline(always)]
            fn recip(self) -> Self {
                $v::ONE / self
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $v::mul_add(self, a, b)
            }
            // each comparison is `wide`'s lane-wise one
            lane_cmp!($v; cmp_lt simd_lt, cmp_le simd_le, cmp_gt simd_gt, cmp_ge simd_ge, cmp_eq simd_eq, cmp_ne simd_ne);
            #[inline(always)]
            fn is_finite(self) -> Self::Mask {
                LaneMask($v::is_finite(self))
            }
            #[inline(always)]
            fn is_nan(self) -> Self::Mask {
                LaneMask($v::is_nan(self))
            }
            #[inline(always)]
            fn select(f: Self, t: Self, cond: Self::Mask) -> Self {
                cond.0.select(t, f)
            }
        }
    };
}

impl_lanes!(f32x8, f32, u32x8, 8);
impl_lanes!(f64x4, f64, u64x4, 4);
impl_lanes!(f32x16, f32, u32x16, 16);
impl_lanes!(f64x8, f64, u64x8, 8);

/// Largest [`Real::LANES`] of any type here (for fixed-size per-lane scratch).
pub const MAX_LANES: usize = 16;

/// `exp(x) − 1` without the cancellation of `exp(x) − 1` near 0: a
/// five-term Taylor series for |x| < 0.1 (relative error < 2e-9), else
/// `exp(x) − 1`. Twin of `expm1` in `shaders/paths.wgsl` (WGSL has none).
#[inline(always)]
pub fn expm1<T: Real>(x: T) -> T {
    let series = x
        * (T::one()
            + x * (T::c(0.5)
                + x * (T::c(1.0 / 6.0) + x * (T::c(1.0 / 24.0) + x * T::c(1.0 / 120.0)))));
    T::select(x.exp() - T::one(), series, x.abs().cmp_lt(T::c(0.1)))
}
