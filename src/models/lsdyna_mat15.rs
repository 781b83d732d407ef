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
//! WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::{Mask, Real};

crate::params! {
    L0 l0 = ("L0", "m", 0.1, 1.0e-6, 10.0, true, "initial muscle length Lo");
    VMAX vmax = ("VMAX", "m/s", 1.0, 1.0e-6, 1.0e3, true, "maximum CE shortening velocity");
    FMAX fmax = ("FMAX", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force");
    LMAX lmax = ("LMAX", "1", 0.5, 1.0e-6, 10.0, true, "relative length (strain) at which F_PE reaches FMAX (choice: 0.5)");
    KSH ksh = ("KSH", "1", 4.0, 1.0e-6, 100.0, true, "shape constant of the exponential F_PE (choice: 4)");
}
/// Slot index of SV(a).
pub const SLOT_SV: usize = 0;
/// Slot index of TL(L).
pub const SLOT_TL: usize = 1;
/// Slot index of TV(V).
pub const SLOT_TV: usize = 2;
/// Slot index of FPE(L).
pub const SLOT_FPE: usize = 3;
/// Smallest velocity scale VMAX·SV [m/s] (guards the division).
pub const VSCALE_EPS: f64 = 1.0e-9;
/// Default TL table x (choice).
pub const TL_X: &[f64] = &[0.4, 0.55, 0.7, 0.85, 0.95, 1.05, 1.15, 1.3, 1.5];
/// Default TL table y (choice).
pub const TL_Y: &[f64] = &[0.0, 0.25, 0.55, 0.83, 0.96, 1.0, 0.93, 0.6, 0.0];
/// Default TV table x (choice).
pub const TV_X: &[f64] = &[ -1.0, -0.75, -0.5, -0.3, -0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2, 0.5, 1.0, ];
/// Default TV table y: `(1+V)/(1-4V)` for V ≤ 0, `1 + 0.4(1 - exp(-V/0.1))` above (choice).
pub const TV_Y: &[f64] = &[ 0.0, 0.0625, 0.166667, 0.318182, 0.444444, 0.642857, 0.791667, 1.0, 1.157388, 1.252848, 1.345866, 1.397305, 1.399982, ];
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    crate::wgsl_prelude![
        SLOT_SV = SLOT_SV as u32,
        SLOT_TL = SLOT_TL as u32,
        SLOT_TV = SLOT_TV as u32,
        SLOT_FPE = SLOT_FPE as u32,
        VSCALE_EPS,
    ]
}
/// The model's public state variables (none).
pub static STATES: &[NamedQuantity] = &[];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force F_M = F_PE + F_CE"),
    ("activation", "1", "prescribed activation a(t)"),
    ("force_ce", "N", "contractile force a FMAX f_TL f_TV"),
    ("force_pe", "N", "parallel elastic force"),
    ("l_norm", "1", "normalised length L = L_M/L0"),
    ("v_norm", "1", "normalised velocity V = V_M/(VMAX SV)"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("active-force-length", "L = L_M/L0 [1]", "f_TL [1]"),
    ("force-velocity", "V = V_M/(VMAX SV) [1], lengthening > 0", "f_TV [1]"),
    ("passive-force-length", "L = L_M/L0 [1]", "f_PE = F_PE/FMAX [1]"),
    ("velocity-scale", "activation a [1]", "SV [1]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "lsdyna-mat15",
    title: "LS-DYNA *MAT_SPRING_MUSCLE (material type 15)",
    source: "seed 001_e02ff407f7e633f5.txt (LS-DYNA manual 16.9); docs/models/lsdyna_mat15.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: SLOTS,
    drive: DriveKind::Activation,
    length_param: "L0",
    force_param: "FMAX",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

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
pub(crate) fn lsdyna_fpe_strain<T: Real>(strain: T, lmax: T, ksh: T) -> T {
    let num = crate::real::expm1(ksh * strain / lmax);
    let den = crate::real::expm1(ksh);
    T::select(T::zero(), num / den, strain.cmp_gt(T::zero()))
}

/// `f_PE` of the `fpe` slot at normalised length `l` and strain
/// `strain = l − 1`: exponential form, zero, constant or table.
#[inline(always)]
pub(crate) fn lsdyna_fpe<T: Real>(cv: &Curves<T>, l: T, strain: T, lmax: T, ksh: T) -> T {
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
