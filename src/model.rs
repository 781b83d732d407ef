//! What a model is: its parameter table, states, inputs, output channels and
//! curves ([`ModelInfo`]), and its math ([`Model`]), generic over the float
//! type so that `cpu-f64` and `cpu-f32` run the same code. Each model's WGSL
//! twin in `shaders/` has the same functions, names and comments.

use crate::error::{Error, Result};
use crate::real::Real;

/// Largest state vector of any model (the GPU carries it as a `vec4<f32>`).
pub const MAX_STATE: usize = 4;
/// Largest number of output channels of any model.
pub const MAX_CHANNELS: usize = 8;
/// Largest number of parameters of any model.
pub const MAX_PARAMS: usize = 40;
/// Largest number of load-curve slots of any model.
pub const MAX_CURVE_SLOTS: usize = 4;
/// A muscle is flagged as diverged when its force exceeds this many times its
/// force scale (or any state or the force is not finite).
pub const DIVERGENCE_FACTOR: f64 = 1.0e6;

/// Channels every model can record besides its own: the muscle length and
/// its rate (prescribed by the length path, or integrated with a load).
pub const ENGINE_CHANNELS: &[NamedQuantity] = &[
    NamedQuantity {
        name: "length",
        unit: "m",
        doc: "muscle (musculotendon) length L",
    },
    NamedQuantity {
        name: "velocity",
        unit: "m/s",
        doc: "length rate dL/dt, lengthening > 0",
    },
];

/// Integrator state of one muscle (unused entries are zero).
pub type State<T> = [T; MAX_STATE];

/// The inputs of one muscle at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs<T> {
    /// Time \[s\].
    pub t: T,
    /// Muscle (or musculotendon) length `L` \[m\].
    pub length: T,
    /// Length rate `dL/dt` [m/s], positive when lengthening.
    pub velocity: T,
    /// The drive path's value: excitation or activation in [0, 1], or a
    /// target length \[m\] (see [`ModelInfo::drive`]).
    pub drive: T,
}

/// What the drive path of a model means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveKind {
    /// Neural excitation `u(t)` in [0, 1], filtered by activation dynamics.
    Excitation,
    /// Prescribed activation `a(t)` in [0, 1].
    Activation,
    /// A target muscle length `l_target(t)` \[m\], > 0, that a closed-loop
    /// controller tracks (`lifemod-pid`); needs a mechanical load.
    TargetLength,
}

impl DriveKind {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            DriveKind::Excitation => "excitation",
            DriveKind::Activation => "activation",
            DriveKind::TargetLength => "target length",
        }
    }
}

/// One parameter of a model: name, unit, default, valid range.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Name as used in spec files and `--set` (e.g. `F0`).
    pub name: &'static str,
    /// SI unit (`N`, `m`, `s`, `1` for dimensionless).
    pub unit: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest valid value (inclusive).
    pub min: f64,
    /// Largest valid value (inclusive).
    pub max: f64,
    /// True if zero is not allowed even inside `[min, max]`.
    pub nonzero: bool,
    /// One-line meaning.
    pub doc: &'static str,
}

impl ParamSpec {
    /// Checks a value against this parameter's range: finite, in
    /// `[min, max]`, and not zero when `nonzero`.
    pub fn check(&self, v: f64) -> std::result::Result<(), String> {
        if !v.is_finite() {
            return Err(format!("must be finite, got {v}"));
        }
        if v < self.min || v > self.max {
            return Err(format!(
                "must lie in [{}, {}] {}, got {v}",
                self.min, self.max, self.unit
            ));
        }
        if self.nonzero && v == 0.0 {
            return Err("must not be zero".into());
        }
        Ok(())
    }
}

/// A named state or output channel.
#[derive(Debug, Clone, Copy)]
pub struct NamedQuantity {
    /// Name (lowercase, e.g. `l_ce`).
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// One-line meaning.
    pub doc: &'static str,
}

/// A normalised curve of a model that `hillbatch curves` can print.
#[derive(Debug, Clone, Copy)]
pub struct CurveInfo {
    /// Curve name, e.g. `active-force-length`.
    pub name: &'static str,
    /// What x is, with unit.
    pub x: &'static str,
    /// What y is, with unit.
    pub y: &'static str,
}

/// How one load-curve slot of a model is given.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", untagged)]
pub enum LoadCurve {
    /// A constant value (LS-DYNA: a non-negative field value).
    Constant(f64),
    /// A named built-in form: `"exponential"` or `"zero"` (LS-DYNA FPE).
    Named(String),
    /// A table of points, linear interpolation, held beyond the ends.
    Table {
        /// Abscissae, strictly increasing.
        x: Vec<f64>,
        /// Ordinates.
        y: Vec<f64>,
    },
}

/// Packed slot mode: constant value.
pub const CURVE_CONSTANT: u32 = 0;
/// Packed slot mode: table lookup.
pub const CURVE_TABLE: u32 = 1;
/// Packed slot mode: the model's exponential form.
pub const CURVE_EXPONENTIAL: u32 = 2;
/// Packed slot mode: identically zero.
pub const CURVE_ZERO: u32 = 3;

/// A load-curve slot of a model (LS-DYNA's SV, A, TL, TV, FPE).
#[derive(Debug, Clone)]
pub struct CurveSlotSpec {
    /// Name in the spec file (lowercase, e.g. `tl`).
    pub name: &'static str,
    /// What x is, with unit.
    pub x: &'static str,
    /// What the value means.
    pub doc: &'static str,
    /// Which forms are accepted: constant, table, `exponential`, `zero`.
    pub allows_named: &'static [&'static str],
    /// The default: a constant, or a table given by points.
    pub default_const: Option<f64>,
    /// Default table (x, y) when `default_const` is `None`.
    pub default_table: (&'static [f64], &'static [f64]),
    /// Default named form when neither of the above.
    pub default_named: Option<&'static str>,
}

impl CurveSlotSpec {
    /// The default curve of this slot.
    pub fn default_curve(&self) -> LoadCurve {
        if let Some(c) = self.default_const {
            LoadCurve::Constant(c)
        } else if let Some(n) = self.default_named {
            LoadCurve::Named(n.to_string())
        } else {
            LoadCurve::Table {
                x: self.default_table.0.to_vec(),
                y: self.default_table.1.to_vec(),
            }
        }
    }
}

/// A named parameter set taken from a source.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    /// Name, lowercase and hyphenated.
    pub name: &'static str,
    /// Where the values come from.
    pub doc: &'static str,
    /// Parameter values (SI), by name; others keep their defaults.
    pub values: &'static [(&'static str, f64)],
}

/// Everything about a model except its math.
#[derive(Debug)]
pub struct ModelInfo {
    /// Stable id, lowercase and hyphenated (e.g. `martins1998`).
    pub id: &'static str,
    /// Human title.
    pub title: &'static str,
    /// Source document (seed file) and equations.
    pub source: &'static str,
    /// Parameter table: names, units, defaults, ranges. Order = storage order.
    pub params: &'static [ParamSpec],
    /// Public state vector (what initial and final states are given in).
    pub states: &'static [NamedQuantity],
    /// Output channels that can be recorded.
    pub channels: &'static [NamedQuantity],
    /// Curves `hillbatch curves` can print.
    pub curves: &'static [CurveInfo],
    /// Load-curve slots (empty for most models).
    pub curve_slots: &'static [CurveSlotSpec],
    /// What the drive path is.
    pub drive: DriveKind,
    /// The parameter a "relative" length path is scaled by (rest/optimal length).
    pub length_param: &'static str,
    /// The parameter that scales forces (F_max-like), for divergence and error measures.
    pub force_param: &'static str,
    /// Substeps per time step used when a protocol does not say.
    pub default_substeps: u32,
    /// Named parameter presets.
    pub presets: &'static [Preset],
    /// WGSL source of the model's twin.
    pub shader: &'static str,
    /// The model's named constants, as they reach its WGSL twin (one home: Rust).
    pub wgsl_consts: fn() -> Vec<(&'static str, WgslConst)>,
}

/// A constant handed to WGSL through the generated prelude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WgslConst {
    /// An `f32` constant.
    F32(f64),
    /// A `u32` constant.
    U32(u32),
}

impl ModelInfo {
    /// Index of a parameter by name (case-sensitive, then case-insensitive).
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name).or_else(|| {
            self.params
                .iter()
                .position(|p| p.name.eq_ignore_ascii_case(name))
        })
    }
    /// Index of a parameter by name as [`ModelInfo::param_index`], or the error
    /// of the setting `field` naming the parameters the model has.
    pub fn param_index_for(&self, field: impl Into<String>, name: &str) -> Result<usize> {
        self.param_index(name)
            .ok_or_else(|| Error::unknown_param(field, self.id, name, self.params))
    }
    /// Index of a channel by name: the model's channels, then the engine's
    /// [`ENGINE_CHANNELS`] (`length`, `velocity`) at `MAX_CHANNELS + k`.
    pub fn channel_index(&self, name: &str) -> Result<usize> {
        if let Some(k) = self.channels.iter().position(|c| c.name == name) {
            return Ok(k);
        }
        if let Some(k) = ENGINE_CHANNELS.iter().position(|c| c.name == name) {
            return Ok(MAX_CHANNELS + k);
        }
        Err(Error::UnknownChannel {
            model: self.id.into(),
            channel: name.into(),
            known: self
                .channels
                .iter()
                .chain(ENGINE_CHANNELS)
                .map(|c| c.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
    /// The channel (model or engine) of an index from [`ModelInfo::channel_index`].
    pub fn channel(&self, k: usize) -> &NamedQuantity {
        if k >= MAX_CHANNELS {
            &ENGINE_CHANNELS[k - MAX_CHANNELS]
        } else {
            &self.channels[k]
        }
    }
    /// Default parameter values.
    pub fn defaults(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }
    /// Preset by name.
    pub fn preset(&self, name: &str) -> Result<&Preset> {
        self.presets.iter().find(|p| p.name == name).ok_or_else(|| {
            Error::setting(
                "preset",
                format!(
                    "model `{}` has no preset `{name}` (it has: {})",
                    self.id,
                    if self.presets.is_empty() {
                        "none".to_string()
                    } else {
                        self.presets
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
            )
        })
    }
    /// Checks one parameter value against its range.
    pub fn check_param(&self, k: usize, v: f64) -> std::result::Result<(), String> {
        self.params[k].check(v)
    }
}

/// One packed load-curve slot, as the model code reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSlot<T> {
    /// `CURVE_*` mode.
    pub mode: u32,
    /// Table offset in the run's [`crate::curves::Tables`].
    pub off: usize,
    /// Table length.
    pub len: usize,
    /// Constant value (mode `CURVE_CONSTANT`).
    pub value: T,
}

/// The load curves of a population, as the model code reads them. The
/// slots are shared by every muscle of a run (so by every lane); the tables
/// stay in the lane precision and are read lane by lane.
#[derive(Debug, Clone, Copy)]
pub struct Curves<'a, T: Real> {
    /// Slots in the model's slot order.
    pub slots: [CurveSlot<T>; MAX_CURVE_SLOTS],
    /// The run's flat tables.
    pub tables: &'a [T::Scalar],
}

impl<T: Real> Curves<'_, T> {
    /// Value of slot `k` at `x` (constant, table; zero for other modes).
    /// Twin of `slot_eval` in `shaders/paths.wgsl`.
    #[inline(always)]
    pub fn eval(&self, k: usize, x: T) -> T {
        let s = &self.slots[k];
        match s.mode {
            CURVE_CONSTANT => s.value,
            CURVE_TABLE => crate::curves::lookup_lanes(self.tables, s.off, s.len, x).0,
            _ => T::zero(),
        }
    }
}

/// What a model computes at one instant besides its derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs<T> {
    /// Force at the muscle's ends \[N\], positive in tension.
    pub force: T,
    /// Values of the model's channels, in [`ModelInfo::channels`] order.
    pub channels: [T; MAX_CHANNELS],
    /// The public state (see [`ModelInfo::states`]).
    pub state: State<T>,
}

/// The math of a model, generic over the float type.
pub trait Model: Send + Sync + 'static {
    /// The model's description.
    fn info() -> &'static ModelInfo;
    /// Integrator state at t = 0, from the public initial state if given,
    /// else the model's default (e.g. isometric equilibrium).
    fn init<T: Real>(
        p: &[T],
        cv: &Curves<T>,
        inp: &Inputs<T>,
        given: Option<&State<T>>,
    ) -> State<T>;
    /// Time derivative of the integrator state.
    fn deriv<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> State<T>;
    /// Force, channels and public state.
    fn outputs<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> Outputs<T>;
    /// The force alone \[N\] (what a stage with a load needs): the same value
    /// as `outputs(..).force`. Default: `outputs(..).force`; a model whose
    /// `outputs` computes much more than the force overrides it.
    #[inline(always)]
    fn force<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> T {
        Self::outputs(p, cv, inp, x).force
    }
    /// Force scale of one muscle \[N\] (its F_max or equivalent).
    fn force_scale<T: Real>(p: &[T]) -> T;
    /// A named normalised curve at `x`, from the f64 code (for `hillbatch curves`).
    fn curve(name: &str, x: f64, p: &[f64], cv: &Curves<f64>) -> Option<f64>;
    /// Reference length \[m\] of one muscle: what a "relative" length path and
    /// workload W1 scale by. Default: the [`ModelInfo::length_param`]
    /// parameter; tendon models return their musculotendon length at
    /// optimal fiber length, `l_slack + l_opt cos(alpha_opt)`.
    fn reference_length(p: &[f64]) -> f64 {
        let info = Self::info();
        info.param_index(info.length_param)
            .map(|k| p[k])
            .unwrap_or(1.0)
    }
    /// True when the model's algebraic solve at this state sits on a bound
    /// instead of a root (e.g. a fiber velocity clamped to ±v_max), counted
    /// per step in `Summary::clamped_steps`, lane by lane (a mask). WGSL twin
    /// `model_clamped` (optional; absent means never). Default: never.
    fn clamped<T: Real>(_p: &[T], _cv: &Curves<T>, _inp: &Inputs<T>, _x: &State<T>) -> T::Mask {
        <T::Mask as crate::real::Mask>::splat(false)
    }
    /// Iterations of the model's own WGSL loops per derivative (a Newton or
    /// bisection solve), which the GPU's time segments budget for
    /// ([`crate::backend::gpu::steps_per_segment`]). Default: none.
    const GPU_LOOPS_PER_DERIV: u64 = 0;
    /// Cross-field checks beyond the per-parameter ranges: `(field, reason)`.
    fn check(_p: &[f64]) -> std::result::Result<(), (String, String)> {
        Ok(())
    }
}

use crate::models::with_model;
pub use crate::models::{ModelId, MODEL_IDS};

impl ModelId {
    /// The seed models of the core engine.
    pub const SEEDS: [ModelId; 3] = [
        ModelId::Martins1998,
        ModelId::LsdynaMat15,
        ModelId::LinearHill,
    ];

    /// The model's description.
    pub fn info(self) -> &'static ModelInfo {
        with_model!(self, M => M::info())
    }
    /// Stable id string.
    pub fn id(self) -> &'static str {
        self.info().id
    }
    /// Reference length \[m\] of a muscle with parameters `p` (see
    /// [`Model::reference_length`]).
    pub fn reference_length(self, p: &[f64]) -> f64 {
        with_model!(self, M => M::reference_length(p))
    }
    /// A named curve of the model at `x` (f64 reference code).
    pub fn curve(self, name: &str, x: f64, p: &[f64], cv: &Curves<f64>) -> Result<f64> {
        with_model!(self, M => M::curve(name, x, p, cv)).ok_or_else(|| Error::UnknownCurve {
            model: self.id().into(),
            curve: name.into(),
            known: self
                .info()
                .curves
                .iter()
                .map(|c| c.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

impl std::str::FromStr for ModelId {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        ModelId::ALL
            .into_iter()
            .find(|m| m.id() == s)
            .ok_or_else(|| Error::UnknownModel(s.to_string()))
    }
}

impl std::fmt::Display for ModelId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// Reads parameter `k` (helper for the models' unpacking).
#[inline(always)]
pub fn prm<T: Real>(p: &[T], k: usize) -> T {
    p[k]
}
