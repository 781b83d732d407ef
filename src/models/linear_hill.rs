//! S4: linear Hill model of the gastrocnemius in COMSOL (seed
//! `002_23d445579cfea286.txt`, eq. 3.4, table 4.2; docs/models/linear_hill.md).
//!
//! `dF/dt = (K_se/p)(K_pe ΔL + p dL/dt − (1 + K_pe/K_se) F + A)`, with
//! `ΔL = L − L_rest` and the active force `A(t) = A_max · a(t)`, `a(t)` the
//! prescribed activation path in [0, 1] (**choice**: the seed gives A as a
//! force column of its table; we scale it by an activation path).
//! For constant ΔL and A the force relaxes with `τ = p/(K_se + K_pe)` to
//! `F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)`.
//! WGSL: generated from this file (`crate::trace`).

use crate::model::*;
use crate::real::Real;

crate::params! {
    K_SE k_se = ("K_se", "N/m", 136.0 * G_PER_CM, -1.0e9, 1.0e9, true, "series elastic stiffness");
    K_PE k_pe = ("K_pe", "N/m", 75.0 * G_PER_CM, -1.0e9, 1.0e9, false, "parallel elastic stiffness");
    P_DAMP p = ("p", "N s/m", 50.0 * G_PER_CM, -1.0e9, 1.0e9, true, "parallel damping coefficient");
    L_REST l_rest = ("L_rest", "m", 0.01, 1.0e-6, 10.0, true, "rest length (seed: 1 cm)");
    A_MAX a_max = ("A_max", "N", 200.0 * GRAM_FORCE, -1.0e9, 1.0e9, false, "active force at activation 1 (table 4.2 column A1)");
}
/// One gram-force per centimetre in N/m (COMSOL table units).
pub const G_PER_CM: f64 = 9.80665e-3 / 1.0e-2;
/// One gram-force in N.
pub const GRAM_FORCE: f64 = 9.80665e-3;
/// The constants of the model's WGSL prelude.
pub(crate) fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    Vec::new()
}
/// The model's public state variables: (name, unit, doc), or (name, unit, doc, min, max) with the valid range of an initial state.
pub static STATES: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force F"),
];
/// The model's output channels: (name, unit, doc).
pub static CHANNELS: &[NamedQuantity] = &crate::quantities![
    ("force", "N", "muscle force F"),
    ("active_force", "N", "active force A(t) = A_max a(t)"),
    ("delta_l", "m", "stretch L - L_rest"),
    ("force_rate", "N/s", "dF/dt"),
];
/// The model's curves: (name, x axis, y axis).
pub static CURVES: &[CurveInfo] = &crate::curves![
    ("steady-force-length", "delta_L = L - L_rest [m]", "F_inf at A = 0 [N]"),
    ("steady-force-activation", "activation a [1]", "F_inf at delta_L = 0 [N]"),
];
/// The model's parameter presets.
pub static PRESETS: &[Preset] = &[
    Preset {
        name: "comsol-row-1",
        doc: "seed 002 table 4.2 row 1 (frog gastrocnemius, eqs. 3.5-3.7)",
        values: &[
            ("K_se", 136.0 * G_PER_CM),
            ("K_pe", 75.0 * G_PER_CM),
            ("p", 50.0 * G_PER_CM),
            ("A_max", 200.0 * GRAM_FORCE),
        ],
    },
    Preset {
        name: "comsol-row-2",
        doc: "seed 002 table 4.2 row 2",
        values: &[
            ("K_se", 90.9 * G_PER_CM),
            ("K_pe", -30.3 * G_PER_CM),
            ("p", 13.93 * G_PER_CM),
            ("A_max", 50.0 * GRAM_FORCE),
        ],
    },
    Preset {
        name: "comsol-row-3",
        doc: "seed 002 table 4.2 row 3",
        values: &[
            ("K_se", 45.45 * G_PER_CM),
            ("K_pe", 45.4509 * G_PER_CM),
            ("p", 20.909 * G_PER_CM),
            ("A_max", 174.0 * GRAM_FORCE),
        ],
    },
    Preset {
        name: "comsol-row-4",
        doc: "seed 002 table 4.2 row 4",
        values: &[
            ("K_se", 45.45 * G_PER_CM),
            ("K_pe", -90.89 * G_PER_CM),
            ("p", -10.45 * G_PER_CM),
            ("A_max", 100.0 * GRAM_FORCE),
        ],
    },
    Preset {
        name: "comsol-row-5",
        doc: "seed 002 table 4.2 row 5",
        values: &[
            ("K_se", 72.72 * G_PER_CM),
            ("K_pe", 24.24 * G_PER_CM),
            ("p", 22.3 * G_PER_CM),
            ("A_max", 130.0 * GRAM_FORCE),
        ],
    },
];
/// The model's description.
static INFO: ModelInfo = ModelInfo {
    id: "linear-hill",
    title: "Linear Hill model, COMSOL gastrocnemius (Vivekanandan et al.)",
    source: "seed 002_23d445579cfea286.txt, eq. 3.4 and table 4.2; docs/models/linear_hill.md",
    params: &PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: CURVES,
    curve_slots: &[],
    drive: DriveKind::Activation,
    length_param: "L_rest",
    force_param: "A_max",
    default_substeps: 1,
    presets: PRESETS,
    wgsl_consts: wgsl_consts,
};

/// The model.
pub struct LinearHill;

/// Steady force `F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)` \[N\]; 0 where
/// `K_se + K_pe = 0` (no steady state).
#[inline(always)]
pub fn linear_steady_force<T: Real>(k_se: T, k_pe: T, delta_l: T, a_force: T) -> T {
    let den = k_se + k_pe;
    T::select(
        T::zero(),
        k_se * (k_pe * delta_l + a_force) / den,
        den.cmp_ne(T::zero()),
    )
}

/// Force rate of seed 002 eq. 3.4 [N/s].
#[inline(always)]
pub(crate) fn linear_force_rate<T: Real>(
    k_se: T,
    k_pe: T,
    p: T,
    delta_l: T,
    l_dot: T,
    f: T,
    a_force: T,
) -> T {
    (k_se / p) * (k_pe * delta_l + p * l_dot - (T::one() + k_pe / k_se) * f + a_force)
}

/// The linear Hill model at one instant: the stretch, the active force and
/// the force rate.
#[derive(Debug, Clone, Copy)]
pub struct LinearHillEval<T> {
    /// The force state F \[N\].
    f: T,
    /// Stretch ΔL = L − L_rest \[m\].
    delta_l: T,
    /// Active force A = A_max a \[N\].
    a_force: T,
    /// dF/dt [N/s] (eq. 3.4).
    rate: T,
}

impl<T: Real> Evaluation<T> for LinearHillEval<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        padded([self.rate])
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let f = self.f;
        Outputs {
            force: f,
            channels: padded([f, self.a_force, self.delta_l, self.rate]),
            state: padded([f]),
        }
    }
}

impl Model for LinearHill {
    type Eval<'a, T: Real> = LinearHillEval<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        if let Some(g) = given {
            return padded([g[0]]);
        }
        // steady force for the inputs at t = 0
        let delta_l = inp.length - p.l_rest;
        padded([linear_steady_force(p.k_se, p.k_pe, delta_l, p.a_max * inp.drive)])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LinearHillEval<T> {
        let At { p, inp, x, .. } = at;
        let p = Params::from_slice(p);
        // stretch and active force
        let delta_l = inp.length - p.l_rest;
        let a_force = p.a_max * inp.drive;
        // force rate (eq. 3.4)
        let rate = linear_force_rate(p.k_se, p.k_pe, p.p, delta_l, inp.velocity, x[0], a_force);
        LinearHillEval {
            f: x[0],
            delta_l,
            a_force,
            rate,
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        // the largest of the active force and the two springs at one rest length
        let p = Params::from_slice(p);
        (p.a_max.abs())
            .max((p.k_se * p.l_rest).abs())
            .max((p.k_pe * p.l_rest).abs())
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "steady-force-length" => linear_steady_force(p.k_se, p.k_pe, x, 0.0),
            "steady-force-activation" => linear_steady_force(p.k_se, p.k_pe, 0.0, p.a_max * x),
            _ => return None,
        })
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
