//! DeGroote-Fregly 2016: work in progress (stub; not yet a usable model).
//! WGSL twin: `shaders/degroote2016.wgsl`.

use crate::model::*;
use crate::real::Real;

/// Parameter index: peak isometric force [N].
pub const F_MAX: usize = 0;
/// Parameter index: optimal fiber length [m].
pub const L_OPT: usize = 1;

/// The model.
pub struct DeGroote2016;

static PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "F_max",
        unit: "N",
        default: 1000.0,
        min: 0.0,
        max: 1.0e7,
        nonzero: true,
        doc: "peak isometric force",
    },
    ParamSpec {
        name: "l_opt",
        unit: "m",
        default: 0.1,
        min: 1.0e-4,
        max: 10.0,
        nonzero: true,
        doc: "optimal fiber length",
    },
];

static STATES: &[NamedQuantity] = &[NamedQuantity {
    name: "a",
    unit: "1",
    doc: "activation",
}];

static CHANNELS: &[NamedQuantity] = &[NamedQuantity {
    name: "force",
    unit: "N",
    doc: "force",
}];

fn wgsl_consts() -> Vec<(&'static str, WgslConst)> {
    vec![]
}

static INFO: ModelInfo = ModelInfo {
    id: "degroote2016",
    title: "DeGroote-Fregly 2016 (stub)",
    source: "MODELS.md A1",
    params: PARAMS,
    states: STATES,
    channels: CHANNELS,
    curves: &[],
    curve_slots: &[],
    drive: DriveKind::Excitation,
    length_param: "l_opt",
    force_param: "F_max",
    default_substeps: 1,
    presets: &[],
    shader: include_str!("../../shaders/degroote2016.wgsl"),
    wgsl_consts,
};

impl Model for DeGroote2016 {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn init<T: Real>(
        _p: &[T],
        _cv: &Curves<T>,
        _inp: &Inputs<T>,
        _given: Option<&State<T>>,
    ) -> State<T> {
        [T::zero(); MAX_STATE]
    }
    fn deriv<T: Real>(_p: &[T], _cv: &Curves<T>, _inp: &Inputs<T>, _x: &State<T>) -> State<T> {
        [T::zero(); MAX_STATE]
    }
    fn outputs<T: Real>(p: &[T], _cv: &Curves<T>, inp: &Inputs<T>, _x: &State<T>) -> Outputs<T> {
        let zero = T::zero();
        let force = p[F_MAX] * inp.drive;
        let mut channels = [zero; MAX_CHANNELS];
        channels[0] = force;
        Outputs {
            force,
            channels,
            state: [zero; MAX_STATE],
        }
    }
    fn force_scale<T: Real>(p: &[T]) -> T {
        p[F_MAX]
    }
    fn curve(_name: &str, _x: f64, _p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        None
    }
}
