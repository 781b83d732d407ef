//! A small forward-mode dual number, `Dual<N>`: an `f64` value and `N`
//! tangents, implementing [`num_traits::Float`] and, delegating to it,
//! [`crate::real::Real`] (one lane, `Mask = bool`), so that every model's
//! generic code runs on it.
//!
//! num-dual 0.15's `DualVec64` does not implement `num_traits::Float` (it
//! has its own `DualNum` trait) and the orphan rule forbids adding it, hence
//! this type. Comparisons (`<`, `max`, `select` conditions) look at the
//! value only, so branches follow the value and tangents follow the branch
//! taken (the derivative of the piecewise function on that piece).

use num_traits::{Float, FromPrimitive, Num, NumCast, One, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::num::FpCategory;
use std::ops::{Add, Div, Mul, Neg, Rem, Sub};

/// A dual number `re + Σ eps[j] ε_j` with `ε_j ε_k = 0`.
#[derive(Debug, Clone, Copy)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The tangents (derivatives with respect to the seeded directions).
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (all tangents zero).
    #[inline(always)]
    pub fn cst(re: f64) -> Self {
        Dual { re, eps: [0.0; N] }
    }
    /// A variable seeded in direction `j` (tangent 1 there).
    #[inline(always)]
    pub fn var(re: f64, j: usize) -> Self {
        let mut eps = [0.0; N];
        eps[j] = 1.0;
        Dual { re, eps }
    }
    /// Chain rule: `f(re)` with derivative `d = f'(re)`.
    #[inline(always)]
    fn chain(self, f: f64, d: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= d;
        }
        Dual { re: f, eps }
    }
    #[inline(always)]
    fn zip(self, o: Self, a: f64, b: f64, re: f64) -> Self {
        let mut eps = [0.0; N];
        for ((e, x), y) in eps.iter_mut().zip(&self.eps).zip(&o.eps) {
            *e = a * x + b * y;
        }
        Dual { re, eps }
    }
    #[inline(always)]
    fn has_tangent(&self) -> bool {
        self.eps.iter().any(|&e| e != 0.0)
    }
}

impl<const N: usize> PartialEq for Dual<N> {
    fn eq(&self, o: &Self) -> bool {
        self.re == o.re
    }
}
impl<const N: usize> PartialOrd for Dual<N> {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        self.re.partial_cmp(&o.re)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, 1.0, 1.0, self.re + o.re)
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, 1.0, -1.0, self.re - o.re)
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, o.re, self.re, self.re * o.re)
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.re / o.re;
        let inv = 1.0 / o.re;
        self.zip(o, inv, -q * inv, q)
    }
}
impl<const N: usize> Rem for Dual<N> {
    type Output = Self;
    fn rem(self, o: Self) -> Self {
        let k = (self.re / o.re).trunc();
        self.zip(o, 1.0, -k, self.re % o.re)
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.chain(-self.re, -1.0)
    }
}

/// `a op= b` as `a = a op b` (the operators above carry the tangents).
macro_rules! op_assign {
    ($($tr:ident $f:ident $op:tt),*) => {
        $(
            impl<const N: usize> std::ops::$tr for Dual<N> {
                #[inline(always)]
                fn $f(&mut self, o: Self) {
                    *self = *self $op o;
                }
            }
        )*
    };
}
op_assign!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

impl<const N: usize> Zero for Dual<N> {
    fn zero() -> Self {
        Self::cst(0.0)
    }
    fn is_zero(&self) -> bool {
        self.re == 0.0
    }
}
impl<const N: usize> One for Dual<N> {
    fn one() -> Self {
        Self::cst(1.0)
    }
}
impl<const N: usize> Num for Dual<N> {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Self::cst)
    }
}
impl<const N: usize> ToPrimitive for Dual<N> {
    fn to_i64(&self) -> Option<i64> {
        self.re.to_i64()
    }
    fn to_u64(&self) -> Option<u64> {
        self.re.to_u64()
    }
    fn to_f64(&self) -> Option<f64> {
        Some(self.re)
    }
}
impl<const N: usize> NumCast for Dual<N> {
    fn from<T: ToPrimitive>(n: T) -> Option<Self> {
        n.to_f64().map(Self::cst)
    }
}
impl<const N: usize> FromPrimitive for Dual<N> {
    fn from_i64(n: i64) -> Option<Self> {
        Some(Self::cst(n as f64))
    }
    fn from_u64(n: u64) -> Option<Self> {
        Some(Self::cst(n as f64))
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Self::cst(n))
    }
}

/// `Float`'s constructors of special values: `fn $f() -> Self` giving the
/// constant `f64::$c` with a zero tangent.
macro_rules! float_consts {
    ($($f:ident $c:ident),*) => {
        $(
            fn $f() -> Self {
                Self::cst(f64::$c)
            }
        )*
    };
}

impl<const N: usize> Float for Dual<N> {
    // the special values, as constants (no tangent)
    float_consts!(nan NAN, infinity INFINITY, neg_infinity NEG_INFINITY, min_value MIN, min_positive_value MIN_POSITIVE, max_value MAX, epsilon EPSILON);
    fn neg_zero() -> Self {
        Self::cst(-0.0)
    }
    fn is_nan(self) -> bool {
        self.re.is_nan() || self.eps.iter().any(|e| e.is_nan())
    }
    fn is_infinite(self) -> bool {
        self.re.is_infinite()
    }
    // a value with a non-finite tangent is not finite: divergence checks catch it
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.eps.iter().all(|e| e.is_finite())
    }
    fn is_normal(self) -> bool {
        self.re.is_normal()
    }
    fn classify(self) -> FpCategory {
        self.re.classify()
    }
    fn floor(self) -> Self {
        Self::cst(self.re.floor())
    }
    fn ceil(self) -> Self {
        Self::cst(self.re.ceil())
    }
    fn round(self) -> Self {
        Self::cst(self.re.round())
    }
    fn trunc(self) -> Self {
        Self::cst(self.re.trunc())
    }
    fn fract(self) -> Self {
        self.chain(self.re.fract(), 1.0)
    }
    fn abs(self) -> Self {
        if self.re < 0.0 {
            -self
        } else {
            self
        }
    }
    fn signum(self) -> Self {
        Self::cst(self.re.signum())
    }
    fn is_sign_positive(self) -> bool {
        self.re.is_sign_positive()
    }
    fn is_sign_negative(self) -> bool {
        self.re.is_sign_negative()
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        self * a + b
    }
    fn recip(self) -> Self {
        let r = 1.0 / self.re;
        self.chain(r, -r * r)
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Self::one();
        }
        self.chain(self.re.powi(n), n as f64 * self.re.powi(n - 1))
    }
    // x^y; the ln x term only where x > 0 and y carries a tangent, the
    // y x^(y-1) term only where x carries one (so 0^y stays finite)
    fn powf(self, y: Self) -> Self {
        let re = self.re.powf(y.re);
        let a = if self.has_tangent() {
            y.re * self.re.powf(y.re - 1.0)
        } else {
            0.0
        };
        let b = if y.has_tangent() && self.re > 0.0 {
            re * self.re.ln()
        } else {
            0.0
        };
        self.zip(y, a, b, re)
    }
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        self.chain(r, 0.5 / r)
    }
    fn exp(self) -> Self {
        let r = self.re.exp();
        self.chain(r, r)
    }
    fn exp2(self) -> Self {
        let r = self.re.exp2();
        self.chain(r, r * std::f64::consts::LN_2)
    }
    fn ln(self) -> Self {
        self.chain(self.re.ln(), 1.0 / self.re)
    }
    fn log(self, base: Self) -> Self {
        self.ln() / base.ln()
    }
    fn log2(self) -> Self {
        self.chain(self.re.log2(), 1.0 / (self.re * std::f64::consts::LN_2))
    }
    fn log10(self) -> Self {
        self.chain(self.re.log10(), 1.0 / (self.re * std::f64::consts::LN_10))
    }
    fn max(self, o: Self) -> Self {
        if o.re > self.re || self.re.is_nan() {
            o
        } else {
            self
        }
    }
    fn min(self, o: Self) -> Self {
        if o.re < self.re || self.re.is_nan() {
            o
        } else {
            self
        }
    }
    fn abs_sub(self, o: Self) -> Self {
        (self - o).max(Self::zero())
    }
    fn cbrt(self) -> Self {
        let r = self.re.cbrt();
        self.chain(r, 1.0 / (3.0 * r * r))
    }
    fn hypot(self, o: Self) -> Self {
        (self * self + o * o).sqrt()
    }
    fn sin(self) -> Self {
        self.chain(self.re.sin(), self.re.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.re.cos(), -self.re.sin())
    }
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn asin(self) -> Self {
        self.chain(self.re.asin(), 1.0 / (1.0 - self.re * self.re).sqrt())
    }
    fn acos(self) -> Self {
        self.chain(self.re.acos(), -1.0 / (1.0 - self.re * self.re).sqrt())
    }
    fn atan(self) -> Self {
        self.chain(self.re.atan(), 1.0 / (1.0 + self.re * self.re))
    }
    fn atan2(self, o: Self) -> Self {
        let d = self.re * self.re + o.re * o.re;
        self.zip(o, o.re / d, -self.re / d, self.re.atan2(o.re))
    }
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    fn exp_m1(self) -> Self {
        self.chain(self.re.exp_m1(), self.re.exp())
    }
    fn ln_1p(self) -> Self {
        self.chain(self.re.ln_1p(), 1.0 / (1.0 + self.re))
    }
    fn sinh(self) -> Self {
        self.chain(self.re.sinh(), self.re.cosh())
    }
    fn cosh(self) -> Self {
        self.chain(self.re.cosh(), self.re.sinh())
    }
    fn tanh(self) -> Self {
        let t = self.re.tanh();
        self.chain(t, 1.0 - t * t)
    }
    fn asinh(self) -> Self {
        self.chain(self.re.asinh(), 1.0 / (self.re * self.re + 1.0).sqrt())
    }
    fn acosh(self) -> Self {
        self.chain(self.re.acosh(), 1.0 / (self.re * self.re - 1.0).sqrt())
    }
    fn atanh(self) -> Self {
        self.chain(self.re.atanh(), 1.0 / (1.0 - self.re * self.re))
    }
    fn integer_decode(self) -> (u64, i16, i8) {
        self.re.integer_decode()
    }
}

// Comparisons and masks look at the value only (see the module doc); the
// math delegates to the `Float` implementation above.
impl<const N: usize> crate::real::Real for Dual<N> {
    crate::real::single_lane!();
    crate::real::forward_real!(Float; unary exp ln sqrt cbrt abs tanh sinh cosh asinh tan atan sin cos asin acos floor ceil round trunc fract exp_m1 ln_1p signum recip; binary powf max min atan2);
    #[inline(always)]
    fn c(x: f64) -> Self {
        Self::cst(x)
    }
    /// The implicit function theorem at the root `x` of `g`: `g` at `x`
    /// with no tangent on `x` gives `∂g/∂p` (the captured parameters carry
    /// theirs); `g` with every direction seeded on `x` as well gives
    /// `∂g/∂p + ∂g/∂x` per direction, and the direction with the smallest
    /// `|∂g/∂p|` (an unused one: exactly 0) gives `∂g/∂x` with the least
    /// cancellation. The value is `x`'s.
    fn implicit(x: Self, g: impl Fn(Self) -> Self) -> Self {
        if N == 0 {
            return Self::cst(x.re);
        }
        let gp = g(Self::cst(x.re));
        let gs = g(Dual {
            re: x.re,
            eps: [1.0; N],
        });
        let q = (0..N)
            .min_by(|&a, &b| gp.eps[a].abs().total_cmp(&gp.eps[b].abs()))
            .unwrap_or(0);
        let gx = gs.eps[q] - gp.eps[q];
        let mut r = Self::cst(x.re);
        if gx != 0.0 && gx.is_finite() {
            for (e, d) in r.eps.iter_mut().zip(&gp.eps) {
                *e = -d / gx;
            }
        }
        r
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        Float::powi(self, n)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Float::mul_add(self, a, b)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        Float::is_finite(self)
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        Float::is_nan(self)
    }
    #[inline(always)]
    fn cmp_lt(self, o: Self) -> bool {
        self.re < o.re
    }
    #[inline(always)]
    fn cmp_le(self, o: Self) -> bool {
        self.re <= o.re
    }
    #[inline(always)]
    fn cmp_gt(self, o: Self) -> bool {
        self.re > o.re
    }
    #[inline(always)]
    fn cmp_ge(self, o: Self) -> bool {
        self.re >= o.re
    }
    #[inline(always)]
    fn cmp_eq(self, o: Self) -> bool {
        self.re == o.re
    }
    #[inline(always)]
    fn cmp_ne(self, o: Self) -> bool {
        self.re != o.re
    }
}

impl<const N: usize> crate::real::RealScalar for Dual<N> {
    #[inline(always)]
    fn f(self) -> f64 {
        self.re
    }
}
