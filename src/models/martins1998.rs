//! S1: three-element Hill model of Martins et al. (1998), as given in seed
//! `000_acdb0076dd24c5c4.txt` (eqs. 2–11) and docs/models/martins1998.md.
//!
//! Elements: contractile (CE) in series with an elastic element (SE), both in
//! parallel with an elastic element (PE), plus an optional damper. Strains
//! `λ_f = L/L0`, `λ_CE = l_CE/L0`, `λ_SE = L/l_CE`.
//!
//! The integrator carries `a` and the series stretch `e_SE = (L − l_CE)/L0`
//! (`= λ_CE (λ_SE − 1)`), which is `l_CE` written so that the very stiff SE
//! (`exp(100 e_SE)`) keeps f32 precision; the public state is `(a, l_CE)`.
//! WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::Real;

crate::params! {
    F0 f0 = ("F0", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force");
    L0 l0 = ("L0", "m", 0.1, 1.0e-4, 10.0, true, "rest length of the muscle");
    C_PE c = ("c", "1", 4.0, 0.0, 100.0, false, "passive shape constant (choice: 4)");
    A_PE a = ("A", "1", 0.091_969_860_292_860_58, 0.0, 100.0, false, "passive scale constant (choice: 1/(4e), so f_PE(1.5) = 1)");
    TAU_RISE tau_rise = ("tau_rise", "s", 0.01, 1.0e-5, 10.0, true, "activation rise time constant");
    TAU_FALL tau_fall = ("tau_fall", "s", 0.04, 1.0e-5, 10.0, true, "activation fall time constant");
    A_MIN a_min = ("a_min", "1", 0.01, 0.0, 0.99, false, "minimum activation");
    K_D k_d = ("k_D", "N (s/m)^alpha_D", 0.0, 0.0, 1.0e9, false, "damper coefficient (0 = no damper)");
    ALPHA_D alpha_d = ("alpha_D", "1", 1.0, 0.0, 10.0, false, "damper exponent");
}
/// Slowest CE strain rate [1/s] of f_V (seed 000, eq. 9).
pub const LAMBDA_DOT_MIN: f64 = -10.0;
/// Fastest CE strain rate [1/s] of f_V (seed 000, eq. 9).
pub const LAMBDA_DOT_MAX: f64 = 2.0;
/// Below this `a f_L` the CE is taken to hold no force (**choice**).
pub const ACTIVE_EPS: f64 = 1.0e-9;
/// Bisection iterations for the initial isometric equilibrium.
pub const INIT_ITERS: u32 = 48;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        LAMBDA_DOT_MIN,
        LAMBDA_DOT_MAX,
        ACTIVE_EPS,
        INIT_ITERS,
        ATAN5 = 5.0f64.atan(),
        FRAC_PI_4 = std::f64::consts::FRAC_PI_4,
    ]
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("a", "1", "activation", 0.0, 1.0),
    ("l_ce", "m", "contractile element length", 0.0, f64::INFINITY),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "total force F = F_PE + F_SE + F_D"),
    ("activation", "1", "activation a"),
    ("l_ce", "m", "contractile element length"),
    ("v_ce", "m/s", "contractile element velocity (lengthening > 0)"),
    ("force_pe", "N", "parallel element force"),
    ("force_se", "N", "series element force"),
    ("force_ce", "N", "contractile element force a F0 f_L f_V"),
    ("force_damper", "N", "damper force"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "lambda_CE = l_CE/L0 [1]", "f_L [1]"),
    ("force-velocity", "dlambda_CE/dt [1/s], lengthening > 0", "f_V [1]"),
    ("passive-force-length", "lambda_f = L/L0 [1]", "f_PE [1]"),
    ("tendon-force-length", "e_SE = (L - l_CE)/L0 [1]", "f_SE [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "martins1998",
    title: "Three-element Hill model (Martins et al. 1998)",
    source: "seed 000_acdb0076dd24c5c4.txt, eqs. 2-11; docs/models/martins1998.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "L0",
    force_param: "F0",
    default_substeps: 4,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct Martins1998;

/// Active force-length `f_L(λ_CE) = 1 − 4(λ_CE − 1)²` on [0.5, 1.5], else 0
/// (seed 000, eq. 8, with the lost minus sign restored).
#[inline(always)]
pub fn martins_fl<T: Real>(lam_ce: T) -> T {
    let d = lam_ce - T::one();
    // zero outside [0.5, 1.5]
    T::select(
        T::zero(),
        T::one() - T::c(4.0) * d * d,
        lam_ce.cmp_ge(T::c(0.5)) & lam_ce.cmp_le(T::c(1.5)),
    )
}

/// Force-velocity `f_V(λ̇_CE)` (seed 000, eq. 9), λ̇ in 1/s, lengthening > 0.
#[inline(always)]
pub fn martins_fv<T: Real>(lam_dot: T) -> T {
    let atan5 = T::c(5.0f64.atan());
    // plateau above the fastest lengthening rate
    let hi = T::one() + T::c(std::f64::consts::FRAC_PI_4) / atan5;
    let mid = T::one() + (T::c(0.5) * lam_dot).atan() / atan5;
    T::select(
        T::select(mid, hi, lam_dot.cmp_gt(T::c(LAMBDA_DOT_MAX))),
        T::zero(),
        lam_dot.cmp_lt(T::c(LAMBDA_DOT_MIN)),
    )
}

/// Passive `f_PE(λ_f) = 2cA(λ_f − 1) exp(c(λ_f − 1)²)` for λ_f > 1 (eq. 6).
#[inline(always)]
pub fn martins_fpe<T: Real>(lam_f: T, c: T, a: T) -> T {
    let d = lam_f - T::one();
    T::select(
        T::zero(),
        T::c(2.0) * c * a * d * (c * d * d).exp(),
        lam_f.cmp_gt(T::one()),
    )
}

/// Series `f_SE = 0.1 (exp(100 e_SE) − 1)` for e_SE ≥ 0 (eq. 7), with
/// `e_SE = λ_CE (λ_SE − 1) = (L − l_CE)/L0`.
#[inline(always)]
pub fn martins_fse<T: Real>(e_se: T) -> T {
    T::select(
        T::zero(),
        T::c(0.1) * crate::real::expm1(T::c(100.0) * e_se),
        e_se.cmp_ge(T::zero()),
    )
}

/// CE strain rate λ̇_CE [1/s] that balances the SE force `f_se` with the CE
/// capacity `af_l = a f_L`: f_V inverted in closed form,
/// `λ̇ = 2 tan(atan(5)(y − 1))`, `y = f_se/(a f_L)`, clamped to [−10, 2] /s.
/// Where `a f_L` vanishes (**choice**): the CE lengthens at the clamp if the
/// SE is taut, else follows L (`lam_f_dot`) so the SE stays slack.
#[inline(always)]
pub fn martins_ce_rate<T: Real>(f_se: T, af_l: T, e_se: T, lam_f_dot: T) -> T {
    let atan5 = T::c(5.0f64.atan());
    // y capped where f_V plateaus, so tan stays finite
    let y_max = T::one() + T::c(std::f64::consts::FRAC_PI_4) / atan5;
    let y = (f_se / af_l.max(T::c(ACTIVE_EPS))).clampr(T::zero(), y_max);
    let rate = (T::c(2.0) * (atan5 * (y - T::one())).tan())
        .clampr(T::c(LAMBDA_DOT_MIN), T::c(LAMBDA_DOT_MAX));
    // no active capacity: lengthen at the clamp if taut, else follow L
    let passive = T::select(lam_f_dot, T::c(LAMBDA_DOT_MAX), e_se.cmp_gt(T::zero()));
    T::select(passive, rate, af_l.cmp_gt(T::c(ACTIVE_EPS)))
}

/// Pandy–Zajac activation rate (seed 000, eq. 10).
#[inline(always)]
pub(crate) fn martins_activation_rate<T: Real>(u: T, a: T, tau_rise: T, tau_fall: T, a_min: T) -> T {
    (T::one() - a) * u / tau_rise + (a_min - a) * (T::one() - u) / tau_fall
}

/// Damper force `k_D sign(L̇)|L̇|^α_D` \[N\] (seed 000, eq. 11).
#[inline(always)]
pub(crate) fn martins_damper<T: Real>(l_dot: T, k_d: T, alpha_d: T) -> T {
    let mag = k_d * l_dot.abs().powf(alpha_d);
    T::select(
        T::select(T::zero(), -mag, l_dot.cmp_lt(T::zero())),
        mag,
        l_dot.cmp_gt(T::zero()),
    )
}

/// The CE–SE force balance at musculotendon length `len` \[m\] and
/// velocity `vel` [m/s], activation `a` and series stretch `e_se`:
/// `[λ_f, λ_CE, f_SE(e_SE), a f_L(λ_CE), λ̇_CE]` (what the derivative and
/// the outputs share).
#[inline(always)]
pub(crate) fn martins_balance<T: Real>(p: &Params<T>, len: T, vel: T, a: T, e_se: T) -> [T; 5] {
    // strains
    let lam_f = len / p.l0;
    let lam_ce = lam_f - e_se;
    // CE rate from the CE–SE force balance
    let f_se_n = martins_fse(e_se);
    let af_l = a * martins_fl(lam_ce);
    [lam_f, lam_ce, f_se_n, af_l, martins_ce_rate(f_se_n, af_l, e_se, vel / p.l0)]
}

/// Martins1998 at one instant: the strains, the series force and the CE
/// rate its force balance gives (what the derivative and the outputs share).
#[derive(Debug, Clone, Copy)]
pub struct MartinsEval<T> {
    p: Params<T>,
    inp: Inputs<T>,
    /// Activation a \[1\].
    a: T,
    /// λ_f = L/L0 \[1\].
    lam_f: T,
    /// λ_CE = λ_f − e_SE \[1\].
    lam_ce: T,
    /// f_SE(e_SE) \[1\].
    f_se_n: T,
    /// a f_L(λ_CE) \[1\].
    af_l: T,
    /// λ̇_CE [1/s].
    lam_ce_dot: T,
}

impl<T: Real> MartinsEval<T> {
    /// Passive and damper forces \[N\] (the force's parts besides the SE).
    #[inline(always)]
    fn pe_damper(&self) -> (T, T) {
        let p = &self.p;
        let f_pe = p.f0 * martins_fpe(self.lam_f, p.c, p.a);
        let f_d = martins_damper(self.inp.velocity, p.k_d, p.alpha_d);
        (f_pe, f_d)
    }
}

impl<T: Real> Evaluation<T> for MartinsEval<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        let p = &self.p;
        let zero = T::zero();
        // activation dynamics
        let u = self.inp.drive.clampr(zero, T::one());
        let a_dot = martins_activation_rate(u, self.a, p.tau_rise, p.tau_fall, p.a_min);
        // series stretch rate
        let lam_f_dot = self.inp.velocity / p.l0;
        padded([a_dot, lam_f_dot - self.lam_ce_dot])
    }

    /// The force alone: `f_PE + f_SE + f_D` (the CE's own force, which
    /// `outputs` also reports, is not needed).
    #[inline(always)]
    fn force(&self) -> T {
        let (f_pe, f_d) = self.pe_damper();
        f_pe + self.p.f0 * self.f_se_n + f_d
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let p = &self.p;
        let a = self.a;
        // element forces
        let (f_pe, f_d) = self.pe_damper();
        let f_se = p.f0 * self.f_se_n;
        let f_ce = p.f0 * self.af_l * martins_fv(self.lam_ce_dot);
        // total force at the ends
        let force = f_pe + f_se + f_d;
        let l_ce = self.lam_ce * p.l0;
        Outputs {
            force,
            channels: [force, a, l_ce, self.lam_ce_dot * p.l0, f_pe, f_se, f_ce, f_d],
            state: padded([a, l_ce]),
        }
    }
}

impl Model for Martins1998 {
    type Eval<'a, T: Real> = MartinsEval<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        if let Some(g) = given {
            // given (a, l_CE): convert l_CE to the series stretch
            return padded([g[0], (inp.length - g[1]) / p.l0]);
        }
        // steady activation for the excitation at t = 0
        let zero = T::zero();
        let u = inp.drive.clampr(zero, T::one());
        let num = u / p.tau_rise + p.a_min * (T::one() - u) / p.tau_fall;
        let den = u / p.tau_rise + (T::one() - u) / p.tau_fall;
        let a = num / den;
        // isometric equilibrium f_SE(e) = a f_L(λ_f − e) by bisection on [0, e_hi]
        let lam_f = inp.length / p.l0;
        let hi = (T::one() + T::c(10.0) * a).ln() / T::c(100.0);
        let residual = |e: T| martins_fse(e) - a * martins_fl(lam_f - e);
        let e_se = bisect(zero, hi, INIT_ITERS, |mid| residual(mid).cmp_gt(zero));
        // its tangents by the implicit function theorem on the residual
        let e_se = T::implicit(e_se, residual);
        padded([a, e_se])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> MartinsEval<T> {
        let At { p, inp, x, .. } = at;
        let p = Params::from_slice(p);
        let a = x[0];
        let [lam_f, lam_ce, f_se_n, af_l, lam_ce_dot] =
            martins_balance(&p, inp.length, inp.velocity, a, x[1]);
        MartinsEval {
            p,
            inp: *inp,
            a,
            lam_f,
            lam_ce,
            f_se_n,
            af_l,
            lam_ce_dot,
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        Params::from_slice(p).f0
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "active-force-length" => martins_fl(x),
            "force-velocity" => martins_fv(x),
            "passive-force-length" => martins_fpe(x, p.c, p.a),
            "tendon-force-length" => martins_fse(x),
            _ => return None,
        })
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
