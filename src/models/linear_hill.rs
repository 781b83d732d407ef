//! S4: linear Hill model of the gastrocnemius in COMSOL (seed
//! `002_23d445579cfea286.txt`, eq. 3.4, table 4.2; docs/models/linear_hill.md).
//!
//! `dF/dt = (K_se/p)(K_pe ΔL + p dL/dt − (1 + K_pe/K_se) F + A)`, with
//! `ΔL = L − L_rest` and the active force `A(t) = A_max · a(t)`, `a(t)` the
//! prescribed activation path in [0, 1] (**choice**: the seed gives A as a
//! force column of its table; we scale it by an activation path).
//! For constant ΔL and A the force relaxes with `τ = p/(K_se + K_pe)` to
//! `F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)`.
//! WGSL twin: `shaders/linear_hill.wgsl`.

use crate::model::*;
use crate::real::Real;


/// One gram-force per centimetre in N/m (COMSOL table units).
pub const G_PER_CM: f64 = 9.80665e-3 / 1.0e-2;
/// One gram-force in N.
pub const GRAM_FORCE: f64 = 9.80665e-3;

/// The model.
pub struct LinearHill;

crate::params! {
    K_SE k_se = ("K_se", "N/m", 136.0 * G_PER_CM, -1.0e9, 1.0e9, true, "series elastic stiffness");
    K_PE k_pe = ("K_pe", "N/m", 75.0 * G_PER_CM, -1.0e9, 1.0e9, false, "parallel elastic stiffness");
    P_DAMP p = ("p", "N s/m", 50.0 * G_PER_CM, -1.0e9, 1.0e9, true, "parallel damping coefficient");
    L_REST l_rest = ("L_rest", "m", 0.01, 1.0e-6, 10.0, true, "rest length (seed: 1 cm)");
    A_MAX a_max = ("A_max", "N", 200.0 * GRAM_FORCE, -1.0e9, 1.0e9, false, "active force at activation 1 (table 4.2 column A1)");
}

static STATES: &[NamedQuantity] = &[NamedQuantity {
    name: "force",
    unit: "N",
    doc: "muscle force F",
}];

static CHANNELS: &[NamedQuantity] = &[
    NamedQuantity {
        name: "force",
        unit: "N",
        doc: "muscle force F",
    },
    NamedQuantity {
        name: "active_force",
        unit: "N",
        doc: "active force A(t) = A_max a(t)",
    },
    NamedQuantity {
        name: "delta_l",
        unit: "m",
        doc: "stretch L - L_rest",
    },
    NamedQuantity {
        name: "force_rate",
        unit: "N/s",
        doc: "dF/dt",
    },
];

static CURVES: &[CurveInfo] = &[
    CurveInfo {
        name: "steady-force-length",
        x: "delta_L = L - L_rest [m]",
        y: "F_inf at A = 0 [N]",
    },
    CurveInfo {
        name: "steady-force-activation",
        x: "activation a [1]",
        y: "F_inf at delta_L = 0 [N]",
    },
];

macro_rules! row {
    ($name:expr, $doc:expr, $kse:expr, $kpe:expr, $p:expr, $a:expr) => {
        Preset {
            name: $name,
            doc: $doc,
            values: &[
                ("K_se", $kse * G_PER_CM),
                ("K_pe", $kpe * G_PER_CM),
                ("p", $p * G_PER_CM),
                ("A_max", $a * GRAM_FORCE),
            ],
        }
    };
}

static PRESETS: &[Preset] = &[
    row!(
        "comsol-row-1",
        "seed 002 table 4.2 row 1 (frog gastrocnemius, eqs. 3.5-3.7)",
        136.0,
        75.0,
        50.0,
        200.0
    ),
    row!(
        "comsol-row-2",
        "seed 002 table 4.2 row 2",
        90.9,
        -30.3,
        13.93,
        50.0
    ),
    row!(
        "comsol-row-3",
        "seed 002 table 4.2 row 3",
        45.45,
        45.4509,
        20.909,
        174.0
    ),
    row!(
        "comsol-row-4",
        "seed 002 table 4.2 row 4",
        45.45,
        -90.89,
        -10.45,
        100.0
    ),
    row!(
        "comsol-row-5",
        "seed 002 table 4.2 row 5",
        72.72,
        24.24,
        22.3,
        130.0
    ),
];

fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    vec![]
}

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
    shader: include_str!("../../shaders/linear_hill.wgsl"),
    wgsl_consts,
};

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
pub fn linear_force_rate<T: Real>(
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
        let zero = T::zero();
        [self.rate, zero, zero, zero]
    }

    #[inline(always)]
    fn force(&self) -> T {
        self.f
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let zero = T::zero();
        let f = self.f;
        Outputs {
            force: f,
            channels: [f, self.a_force, self.delta_l, self.rate, zero, zero, zero, zero],
            state: [f, zero, zero, zero],
        }
    }
}

impl Model for LinearHill {
    type Eval<'a, T: Real> = LinearHillEval<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        let zero = T::zero();
        if let Some(g) = given {
            return [g[0], zero, zero, zero];
        }
        // steady force for the inputs at t = 0
        let delta_l = inp.length - p.l_rest;
        [
            linear_steady_force(p.k_se, p.k_pe, delta_l, p.a_max * inp.drive),
            zero,
            zero,
            zero,
        ]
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
