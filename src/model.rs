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
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    NamedQuantity {
        name: "velocity",
        unit: "m/s",
        doc: "length rate dL/dt, lengthening > 0",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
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

// here, beside the table it reads, so that `error.rs` stays below `model.rs`
impl Error {
    /// Helper: the setting `field` names a parameter `name` that model `model`
    /// does not have; the error lists the parameters of `known`.
    pub fn unknown_param(
        field: impl Into<String>,
        model: &str,
        name: &str,
        known: &[ParamSpec],
    ) -> Self {
        let known: Vec<&str> = known.iter().map(|p| p.name).collect();
        Error::unknown_name(field, model, ("parameter", name), &known)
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
    /// Smallest valid value of a state (an `initial_state` below it is an
    /// error naming the muscle and the state); −∞ for channels.
    pub min: f64,
    /// Largest valid value of a state; +∞ for channels.
    pub max: f64,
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
/// Slot mode of a trace (never packed): the slot is read through
/// [`Real::traced_slot`], and its mode through [`Real::traced_slot_is`], so
/// the generated WGSL reads the run's slots (`slot_eval`, `slot_mode`).
pub const CURVE_TRACED: u32 = 255;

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

impl From<f64> for WgslConst {
    fn from(v: f64) -> Self {
        WgslConst::F32(v)
    }
}

impl From<u32> for WgslConst {
    fn from(v: u32) -> Self {
        WgslConst::U32(v)
    }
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
            CURVE_TRACED => T::traced_slot(k, x),
            _ => T::zero(),
        }
    }
    /// Whether slot `k` has mode `mode` (`CURVE_*`), as a mask: the run's
    /// mode on numbers, the pipeline's `slot_mode(k)` on a trace.
    #[inline(always)]
    pub fn mode_is(&self, k: usize, mode: u32) -> T::Mask {
        let s = &self.slots[k];
        if s.mode == CURVE_TRACED {
            T::traced_slot_is(k, mode)
        } else {
            <T::Mask as crate::real::Mask>::splat(s.mode == mode)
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

/// One instant of one muscle (or lane group), what [`Model::eval`] reads
/// (OpenSim's `State`): its parameters (in [`ModelInfo::params`] order),
/// the run's load curves, the inputs and the integrator state.
#[derive(Debug, Clone, Copy)]
pub struct At<'a, T: Real> {
    /// Parameters, in storage order.
    pub p: &'a [T],
    /// Load curves.
    pub cv: &'a Curves<'a, T>,
    /// Inputs.
    pub inp: &'a Inputs<T>,
    /// Integrator state.
    pub x: &'a State<T>,
}

/// One evaluation of a model at one instant (OpenSim's realised stage): the
/// strains, forces and algebraic solves that the derivative, the outputs,
/// the force and the clamp flag all read, computed once by [`Model::eval`].
/// What only the outputs report (extra channels) is computed by
/// [`Evaluation::outputs`] from it, so that a stage needing the derivative
/// and the force does not compute every output channel.
pub trait Evaluation<T: Real>: Sized {
    /// Time derivative of the integrator state. Default (a stateless
    /// model): zero.
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        [T::zero(); MAX_STATE]
    }
    /// The force at the muscle's ends \[N\], positive in tension (what a
    /// stage with a load needs): the same value as `outputs().force`.
    /// Default: `outputs().force`, for models whose outputs are already
    /// computed by [`Model::eval`]; a model with costlier outputs computes
    /// the force alone.
    #[inline(always)]
    fn force(&self) -> T {
        self.outputs().force
    }
    /// Force, channels and public state.
    fn outputs(&self) -> Outputs<T>;
    /// True when the model's algebraic solve at this state sits on a bound
    /// instead of a root (e.g. a fiber velocity clamped to ±v_max), counted
    /// per step in `Summary::clamped_steps`, lane by lane (a mask). WGSL twin
    /// `model_clamped` (optional; absent means never). Default: never.
    #[inline(always)]
    fn clamped(&self) -> T::Mask {
        <T::Mask as crate::real::Mask>::splat(false)
    }
}

/// The math of a model, generic over the float type, in OpenSim's staged
/// shape: [`Model::eval`] realises one instant (parameters, inputs, state)
/// into the model's [`Evaluation`], from which the derivative, the force,
/// the outputs and the clamp flag are read; `deriv`, `outputs`, `force` and
/// `clamped` are that, one evaluation each.
pub trait Model: Send + Sync + 'static {
    /// The model's evaluation at one instant (it may borrow the parameter
    /// row and the curves for what only some readers need).
    type Eval<'a, T: Real>: Evaluation<T>;
    /// The model's description.
    fn info() -> &'static ModelInfo;
    /// Integrator state at t = 0 at `at` (its `x` unused), from the public
    /// initial state if given, else the model's default (e.g. isometric
    /// equilibrium). Default (a stateless model): zero.
    #[inline(always)]
    fn init_at<T: Real>(_at: At<'_, T>, _given: Option<&State<T>>) -> State<T> {
        [T::zero(); MAX_STATE]
    }
    /// [`Model::init_at`] at parameters `p`, curves `cv` and inputs `inp`.
    #[inline(always)]
    fn init<T: Real>(
        p: &[T],
        cv: &Curves<T>,
        inp: &Inputs<T>,
        given: Option<&State<T>>,
    ) -> State<T> {
        let x = [T::zero(); MAX_STATE];
        Self::init_at(At { p, cv, inp, x: &x }, given)
    }
    /// The model at one instant: what the derivative, the force, the
    /// outputs and the clamp flag read.
    fn eval<'a, T: Real>(at: At<'a, T>) -> Self::Eval<'a, T>;
    /// Time derivative of the integrator state ([`Evaluation::deriv`]).
    #[inline(always)]
    fn deriv<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> State<T> {
        Self::eval(At { p, cv, inp, x }).deriv()
    }
    /// Force, channels and public state ([`Evaluation::outputs`]).
    #[inline(always)]
    fn outputs<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> Outputs<T> {
        Self::eval(At { p, cv, inp, x }).outputs()
    }
    /// The force alone \[N\] ([`Evaluation::force`]): the same value as
    /// `outputs(..).force`.
    #[inline(always)]
    fn force<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> T {
        Self::eval(At { p, cv, inp, x }).force()
    }
    /// True when the algebraic solve sits on a bound ([`Evaluation::clamped`]).
    #[inline(always)]
    fn clamped<T: Real>(p: &[T], cv: &Curves<T>, inp: &Inputs<T>, x: &State<T>) -> T::Mask {
        Self::eval(At { p, cv, inp, x }).clamped()
    }
    /// Force scale of one muscle \[N\] (its F_max or equivalent).
    fn force_scale<T: Real>(p: &[T]) -> T;
    /// What the model keeps between its evaluations on the GPU, as they
    /// start (the generated WGSL's `model_held`, which `model_reset` sets
    /// from this before every step's outputs; [`Real::held`]): nothing for
    /// a model that keeps nothing. Only starting points (any start gives the
    /// same values), so a trace that holds nothing starts each evaluation
    /// from these.
    fn held_reset<T: Real>(p: &[T]) -> Vec<T> {
        let _ = p;
        Vec::new()
    }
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
    /// Iterations of the model's own WGSL loops per derivative (a Newton or
    /// bisection solve), which the GPU's time segments budget for
    /// ([`crate::backend::gpu::steps_per_segment`]). Default: none.
    const GPU_LOOPS_PER_DERIV: u64 = 0;
    /// Loop iterations an evaluation adds on the GPU when it starts from
    /// [`Model::held_reset`] rather than from held values (the gradient
    /// driver's evaluations): 0 for a model that holds nothing.
    const GPU_LOOPS_COLD: u64 = 0;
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
            .ok_or_else(|| Error::UnknownModel {
                id: s.to_string(),
                known: format!(
                    "{}, and {} with its own engine",
                    MODEL_IDS.join(", "),
                    crate::models::CHAIN_ID
                ),
            })
    }
}

impl std::fmt::Display for ModelId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// A state or channel array from its first values, the rest zero:
/// `padded([a, l])` is the [`State`] `[a, l, 0, 0]`.
#[inline(always)]
pub fn padded<T: Real, const N: usize, const M: usize>(head: [T; N]) -> [T; M] {
    const { assert!(N <= M, "more values than the array holds") };
    std::array::from_fn(|k| if k < N { head[k] } else { T::zero() })
}

/// The outputs of an OpenSim-style fiber muscle (DeGroote2016,
/// Millard2012): the force `F_max f_T` \[N\] and the channels `[force,
/// activation, l_M, v_M, F_max f_act, F_max f_pas, α, f_T]` of their cards,
/// from `fiber = [l_M, v_M, f_act, f_pas, α, f_T]` (fiber length \[m\] and
/// velocity [m/s], normalised active and passive fiber forces, pennation
/// \[rad\], normalised tendon force).
#[inline(always)]
pub fn fiber_outputs<T: Real>(f_max: T, a: T, fiber: [T; 6], state: State<T>) -> Outputs<T> {
    let [l_m, v_m, f_act, f_pas, alpha, f_t] = fiber;
    let force = f_max * f_t;
    Outputs {
        force,
        channels: [force, a, l_m, v_m, f_max * f_act, f_max * f_pas, alpha, f_t],
        state,
    }
}

/// A tendon state `x` (DeGroote2016's force, Millard2012's stretch) of a
/// muscle whose `rigid_tendon` flag is below 0.5, and zero where the flag
/// is set: the rigid tendon carries no state.
#[inline(always)]
pub fn unless_rigid<T: Real>(rigid_tendon: T, x: T) -> T {
    T::select(x, T::zero(), rigid_tendon.cmp_ge(T::c(0.5)))
}

/// Bisection of `[lo, hi]` for the initial equilibria: `iters` halvings,
/// each keeping the lower half where `above(mid)` (the midpoint lies above
/// the root) and the upper half elsewhere, then the midpoint. Every lane
/// takes the same number of halvings.
#[inline(always)]
pub fn bisect<T: Real>(lo: T, hi: T, iters: u32, above: impl Fn(T) -> T::Mask) -> T {
    // one loop of `iters` halvings (a WGSL `for` on a trace)
    let [lo, hi] = T::repeat(iters, [lo, hi], |[lo, hi]| {
        let mid = T::c(0.5) * (lo + hi);
        let up = above(mid);
        [T::select(mid, lo, up), T::select(hi, mid, up)]
    });
    T::c(0.5) * (lo + hi)
}

/// The muscle–tendon length at optimal fiber length \[m\] of OpenSim's
/// muscles, what a relative length path is scaled by: the tendon at slack
/// and the optimal fiber along it, `l_slack + l_opt cos(alpha_opt)`.
pub fn opensim_reference_length(l_slack: f64, l_opt: f64, alpha_opt: f64) -> f64 {
    l_slack + l_opt * alpha_opt.cos()
}

/// A model's states or channels, one `(name, unit, doc)` row each, or
/// `(name, unit, doc, min, max)` for a state with the valid range of an
/// initial value (a row without one is unbounded):
///
/// ```text
/// pub static STATES: &[NamedQuantity] = &crate::quantities![
///     ("a", "1", "activation", 0.0, 1.0),
///     ("integral", "m s", "integrated length error"),
/// ];
/// ```
#[macro_export]
#[doc(hidden)]
macro_rules! quantities {
    (@q $name:literal, $unit:literal, $doc:literal) => {
        $crate::quantities!(@q $name, $unit, $doc, f64::NEG_INFINITY, f64::INFINITY)
    };
    (@q $name:literal, $unit:literal, $doc:literal, $min:expr, $max:expr) => {
        $crate::model::NamedQuantity { name: $name, unit: $unit, doc: $doc, min: $min, max: $max }
    };
    ($( ( $($row:tt)* ) ),* $(,)?) => {
        [$( $crate::quantities!(@q $($row)*) ),*]
    };
}

/// A model's curves, one `(name, x axis, y axis)` row each.
#[macro_export]
#[doc(hidden)]
macro_rules! curves {
    ($( ($name:literal, $x:literal, $y:literal) ),* $(,)?) => {
        [$( $crate::model::CurveInfo { name: $name, x: $x, y: $y } ),*]
    };
}

/// The constants of a model's WGSL prelude, by the names they take there:
/// `NAME` for a Rust constant of that name, `NAME = expr` for any other
/// value; an `f64` becomes a WGSL `f32`, a `u32` a `u32`.
#[macro_export]
#[doc(hidden)]
macro_rules! wgsl_prelude {
    (@value $name:ident) => { $name };
    (@value $name:ident = $e:expr) => { $e };
    ($($name:ident $(= $e:expr)?),* $(,)?) => {
        vec![$( (
            stringify!($name),
            $crate::model::WgslConst::from($crate::wgsl_prelude!(@value $name $(= $e)?)),
        ) ),*]
    };
}

/// Declares a model's parameters once, one entry per parameter:
///
/// ```text
/// params! {
///     F0 f0 = ("F0", "N", 1000.0, 0.0, 1.0e7, true, "peak isometric force");
///     //  ^ index constant, ^ field of `Params` (the WGSL field name),
///     //  then name, unit, default, min, max, nonzero, doc (a ParamSpec)
/// }
/// ```
///
/// and generates, in the calling module: the index constants (`pub const
/// F0: usize = 0`, in entry order), `N_PARAMS`, the `PARAMS` table
/// ([`ParamSpec`]s in the same order), `PARAM_FIELDS` (the field names), and
/// the typed parameter struct `Params<T>` with one field per parameter,
/// named as the WGSL `Params` struct of [`crate::shader::prelude`] names it
/// (`p.f0` in Rust as in WGSL), read from a parameter row by
/// `Params::from_slice`. A unit test checks the field names against
/// [`crate::wgsl::param_field_name`].
#[macro_export]
macro_rules! params {
    ($(
        $konst:ident $field:ident = (
            $name:literal, $unit:literal, $def:expr, $min:expr, $max:expr, $nz:expr, $doc:literal $(,)?
        )
    );* $(;)?) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms, dead_code)]
        #[repr(usize)]
        enum ParamIndex {
            $( $konst, )*
            Count,
        }
        $(
            #[doc = concat!("Parameter index: ", $doc, " (`", $name, "`, unit `", $unit, "`).")]
            // the docs are the table's plain text: `range[0]` is not a link
            #[allow(rustdoc::broken_intra_doc_links)]
            pub const $konst: usize = ParamIndex::$konst as usize;
        )*
        /// Number of parameters.
        pub const N_PARAMS: usize = ParamIndex::Count as usize;
        /// The parameter table: names, units, defaults, ranges, in storage
        /// order (the index constants' order).
        pub static PARAMS: [$crate::model::ParamSpec; N_PARAMS] = [
            $( $crate::model::ParamSpec {
                name: $name,
                unit: $unit,
                default: $def,
                min: $min,
                max: $max,
                nonzero: $nz,
                doc: $doc,
            }, )*
        ];
        /// The fields of [`Params`], in [`PARAMS`] order.
        pub const PARAM_FIELDS: [&str; N_PARAMS] = [ $( stringify!($field), )* ];
        /// The parameters of one muscle (or lane group), by name: the
        /// fields of the WGSL `Params` struct.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[allow(rustdoc::broken_intra_doc_links)]
        pub struct Params<T> {
            $(
                #[doc = concat!($doc, " (`", $name, "`, unit `", $unit, "`).")]
                pub $field: T,
            )*
        }
        impl<T: Copy> Params<T> {
            /// Reads the parameters from a row in [`PARAMS`] order (at
            /// least [`N_PARAMS`] long: one bounds check).
            #[inline(always)]
            pub fn from_slice(p: &[T]) -> Self {
                let p: &[T; N_PARAMS] = p[..N_PARAMS]
                    .try_into()
                    .expect("a slice of N_PARAMS is an array of N_PARAMS");
                Self { $( $field: p[$konst], )* }
            }
        }
        #[cfg(test)]
        #[test]
        fn params_fields_are_the_wgsl_names() {
            assert_eq!(PARAMS.len(), N_PARAMS);
            for (k, spec) in PARAMS.iter().enumerate() {
                assert_eq!(
                    PARAM_FIELDS[k],
                    $crate::wgsl::param_field_name(spec.name),
                    "parameter {k} `{}`",
                    spec.name
                );
            }
        }
    };
}
