//! S2: LS-DYNA *MAT_SPRING_MUSCLE, material type 15 (seed
//! `001_e02ff407f7e633f5.txt`; docs/models/lsdyna_mat15.md).
//!
//! No state: the activation `a(t)` is prescribed (the LS-DYNA `A` curve is
//! this project's drive path). `L = L_M/L0`, `V = V_M/(VMAX · SV(a))`
//! (lengthening > 0), `F_CE = a FMAX f_TL(L) f_TV(V)`, `F_M = F_PE + F_CE`,
//! with the exponential passive law `f_PE = (exp(KSH (L − 1)/LMAX) − 1)/(exp(KSH) − 1)`
//! for `L > 1`, so `F_PE = FMAX` at `L = 1 + LMAX`.
//!
//! Load curves `sv`, `tl`, `tv`, `fpe` are constants or tables (held beyond
//! their ends); `fpe` may also be `"exponential"` or `"zero"`. The manual
//! requires user curves for TL and TV; the defaults here are **choices**: a
//! bell TL peaking at L = 1.05 and vanishing at 0.4 and 1.5 (Winters, as the
//! seed describes it), and a TV sampled from Hill's hyperbola
//! `(1 + V)/(1 − 4V)` (A_rel = 0.25) for V ≤ 0 and
//! `1 + 0.4 (1 − exp(−V/0.1))` (asymptote 1.4) for V > 0.
//! WGSL twin: `shaders/lsdyna_mat15.wgsl`.

use crate::model::*;
use crate::real::{Mask, Real};

crate::model_card!("lsdyna_mat15");

/// The model.
pub struct LsdynaMat15;

static SLOTS: &[CurveSlotSpec] = &[
    CurveSlotSpec {
        name: "sv",
        x: "activation a [1]",
        doc: "scale factor SV of VMAX vs activation",
        allows_named: &[],
        default_const: Some(1.0),
        default_table: (&[], &[]),
        default_named: None,
    },
    CurveSlotSpec {
        name: "tl",
        x: "L = L_M/L0 [1]",
        doc: "active tension vs length f_TL",
        allows_named: &[],
        default_const: None,
        default_table: (TL_X, TL_Y),
        default_named: None,
    },
    CurveSlotSpec {
        name: "tv",
        x: "V [1], lengthening > 0",
        doc: "active tension vs velocity f_TV",
        allows_named: &[],
        default_const: None,
        default_table: (TV_X, TV_Y),
        default_named: None,
    },
    CurveSlotSpec {
        name: "fpe",
        x: "L = L_M/L0 [1]",
        doc: "parallel elastic f_PE = F_PE/FMAX",
        allows_named: &["exponential", "zero"],
        default_const: None,
        default_table: (&[], &[]),
        default_named: Some("exponential"),
    },
];

/// Exponential passive law `f_PE(L)` (seed 001): 0 for L ≤ 1, else
/// `(exp(KSH (L − 1)/LMAX) − 1)/(exp(KSH) − 1)`.
#[inline(always)]
pub fn lsdyna_fpe_exp<T: Real>(l: T, lmax: T, ksh: T) -> T {
    lsdyna_fpe_strain(l - T::one(), lmax, ksh)
}

/// The exponential passive law of the strain `L − 1 = (L_M − L0)/L0`,
/// written with `expm1` so that f32 keeps its precision near the onset.
#[inline(always)]
pub fn lsdyna_fpe_strain<T: Real>(strain: T, lmax: T, ksh: T) -> T {
    let num = crate::real::expm1(ksh * strain / lmax);
    let den = crate::real::expm1(ksh);
    T::select(T::zero(), num / den, strain.cmp_gt(T::zero()))
}

/// `f_PE` of the `fpe` slot at normalised length `l` and strain
/// `strain = l − 1`: exponential form, zero, constant or table.
#[inline(always)]
pub fn lsdyna_fpe<T: Real>(cv: &Curves<T>, l: T, strain: T, lmax: T, ksh: T) -> T {
    // the run's mode (a select of both forms on a trace: the pipeline's mode)
    let exponential = cv.mode_is(SLOT_FPE, CURVE_EXPONENTIAL);
    if exponential.all() {
        return lsdyna_fpe_strain(strain, lmax, ksh);
    }
    if !exponential.any() {
        return cv.eval(SLOT_FPE, l);
    }
    T::select(cv.eval(SLOT_FPE, l), lsdyna_fpe_strain(strain, lmax, ksh), exponential)
}

/// LS-DYNA material 15 at one instant: no state; the force is an
/// algebraic function of L, V and a(t).
#[derive(Debug, Clone, Copy)]
pub struct LsdynaEval<T> {
    /// Activation \[1\].
    a: T,
    /// Normalised length \[1\].
    l: T,
    /// Normalised velocity \[1\].
    v: T,
    /// Contractile force \[N\].
    f_ce: T,
    /// Passive force \[N\].
    f_pe: T,
}

impl<T: Real> Evaluation<T> for LsdynaEval<T> {
    #[inline(always)]
    fn force(&self) -> T {
        self.f_pe + self.f_ce
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let zero = T::zero();
        let force = self.f_pe + self.f_ce;
        Outputs {
            force,
            channels: padded([force, self.a, self.f_ce, self.f_pe, self.l, self.v]),
            state: [zero; MAX_STATE],
        }
    }
}

impl Model for LsdynaMat15 {
    type Eval<'a, T: Real> = LsdynaEval<T>;
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LsdynaEval<T> {
        let At { p, cv, inp, .. } = at;
        let p = Params::from_slice(p);
        // prescribed activation
        let a = inp.drive;
        // normalised length (the strain from the exact difference L_M - L0) and velocity
        let strain = (inp.length - p.l0) / p.l0;
        let l = T::one() + strain;
        let v_scale = (p.vmax * cv.eval(SLOT_SV, a)).max(T::c(VSCALE_EPS));
        let v = inp.velocity / v_scale;
        // contractile and passive forces
        let f_ce = a * p.fmax * cv.eval(SLOT_TL, l) * cv.eval(SLOT_TV, v);
        let f_pe = p.fmax * lsdyna_fpe(cv, l, strain, p.lmax, p.ksh);
        LsdynaEval { a, l, v, f_ce, f_pe }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        Params::from_slice(p).fmax
    }

    fn curve(name: &str, x: f64, p: &[f64], cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "active-force-length" => cv.eval(SLOT_TL, x),
            "force-velocity" => cv.eval(SLOT_TV, x),
            "passive-force-length" => lsdyna_fpe(cv, x, x - 1.0, p.lmax, p.ksh),
            "velocity-scale" => cv.eval(SLOT_SV, x),
            _ => return None,
        })
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
