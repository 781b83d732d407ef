//! Results of a run: per-muscle summaries and status, optional trajectories.

use crate::model::ModelId;

/// What a run or a study evaluates: a muscle model of the shared frame
/// (one [`crate::model::Model`] per muscle), or the `gunther2012-chain`
/// engine ([`crate::chain`]: its own states and integrator, the same
/// parameter table, summaries and channels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineId {
    /// A muscle model.
    Muscle(ModelId),
    /// The Günther et al. 2012 CE chain.
    Chain,
}

impl EngineId {
    /// The model id (`gunther2012-chain` for the chain).
    pub fn id(self) -> &'static str {
        match self {
            EngineId::Muscle(m) => m.id(),
            EngineId::Chain => crate::chain::card::CHAIN_ID,
        }
    }
    /// The engine's name: `muscle` or `gunther2012-chain`.
    pub fn engine(self) -> &'static str {
        match self {
            EngineId::Muscle(_) => "muscle",
            EngineId::Chain => crate::chain::card::CHAIN_ID,
        }
    }
    /// From a model id (either engine's).
    pub fn from_id(id: &str) -> Option<EngineId> {
        if id == crate::chain::card::CHAIN_ID {
            return Some(EngineId::Chain);
        }
        id.parse::<ModelId>().ok().map(EngineId::Muscle)
    }
    /// The parameter table.
    pub fn params(self) -> &'static [crate::model::ParamSpec] {
        match self {
            EngineId::Muscle(m) => m.info().params,
            EngineId::Chain => &crate::chain::card::PARAMS,
        }
    }
    /// Index of a parameter by name (exact, then case-insensitive).
    pub fn param_index(self, name: &str) -> Option<usize> {
        match self {
            EngineId::Muscle(m) => m.info().param_index(name),
            EngineId::Chain => crate::chain::card::param_index(name),
        }
    }
    /// Checks one value of parameter `k` against its table entry.
    pub fn check_param(self, k: usize, v: f64) -> std::result::Result<(), String> {
        match self {
            EngineId::Muscle(m) => m.info().check_param(k, v),
            EngineId::Chain => crate::chain::card::check_param(k, v),
        }
    }
    /// Checks a full parameter vector: `(field, reason)` of the first bad field.
    pub fn check_params(self, p: &[f64]) -> std::result::Result<(), (String, String)> {
        match self {
            EngineId::Muscle(m) => crate::with_model!(m, M => <M as crate::model::Model>::check(p)),
            EngineId::Chain => match <&[f64; crate::chain::card::N_PARAMS]>::try_from(p) {
                Ok(row) => crate::chain::card::check_row(row),
                Err(_) => Err((
                    "params".into(),
                    format!(
                        "{} values for {} parameters",
                        p.len(),
                        crate::chain::card::N_PARAMS
                    ),
                )),
            },
        }
    }
    /// The public states (final values in [`Summary::final_state`]).
    pub fn states(self) -> &'static [crate::model::NamedQuantity] {
        match self {
            EngineId::Muscle(m) => m.info().states,
            EngineId::Chain => &crate::chain::card::STATES,
        }
    }
    /// The SI unit of a channel (`None` for an unknown name).
    pub fn channel_unit(self, name: &str) -> Option<&'static str> {
        match self {
            EngineId::Muscle(m) => {
                let info = m.info();
                info.channel_index(name).ok().map(|k| info.channel(k).unit)
            }
            EngineId::Chain => crate::chain::card::channel_unit(name),
        }
    }
}

impl std::fmt::Display for EngineId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

/// Outcome of one muscle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran to the end.
    Ok,
    /// A state or the force became non-finite or exceeded
    /// [`crate::model::DIVERGENCE_FACTOR`] × its force scale at time step
    /// `step` (1-based); its state was frozen at the last good step.
    Diverged {
        /// The step at which divergence was detected.
        step: u32,
    },
    /// The muscle's input was invalid and it was not run.
    InvalidInput,
}

impl Status {
    /// Numeric code written to files: 0 ok, 1 diverged, 2 invalid input.
    pub fn code(self) -> i32 {
        match self {
            Status::Ok => 0,
            Status::Diverged { .. } => 1,
            Status::InvalidInput => 2,
        }
    }
    /// Step of divergence, or -1.
    pub fn step(self) -> i64 {
        match self {
            Status::Diverged { step } => step as i64,
            _ => -1,
        }
    }
    /// Builds from the packed (code, step) pair.
    pub fn from_code(code: u32, step: u32) -> Self {
        match code {
            0 => Status::Ok,
            1 => Status::Diverged { step },
            _ => Status::InvalidInput,
        }
    }
    /// Lowercase label.
    pub fn label(self) -> String {
        match self {
            Status::Ok => "ok".into(),
            Status::Diverged { step } => format!("diverged@{step}"),
            Status::InvalidInput => "invalid-input".into(),
        }
    }
}

crate::fields::named_fields! {
    /// Per-muscle summaries, structure of arrays (index = muscle).
    #[derive(Debug, Clone, Default, PartialEq)]
    pub struct Summary {
        /// Final public state, `[state][muscle]` (units: see `hillbatch models`).
        pub final_state: Vec<Vec<f64>>,
        /// Steps at which the model's algebraic solve sat on a bound instead of
        /// a root (degroote2016: the compliant fiber velocity at ±v_max); 0 for
        /// models without such a solve. Nonzero means the trajectory there is
        /// not the model's equilibrium: refine the step.
        pub clamped_steps: Vec<u32>,
    }
    /// The per-muscle summary numbers by name, in this order (the order of
    /// the summary table's columns after `diverged_step`).
    scalars, scalars_mut, SCALARS: Vec<f64> {
        /// Largest force over the run \[N\].
        peak_force,
        /// Time of the (first) largest force \[s\].
        time_of_peak,
        /// Force at the end of the run \[N\].
        final_force,
        /// Impulse ∫F dt over the run, trapezoidal at the step [N·s].
        impulse,
    }
}

impl Summary {
    /// `n` muscles of zeros, with `n_states` final states.
    pub fn zeros(n: usize, n_states: usize) -> Summary {
        let mut s = Summary {
            final_state: vec![vec![0.0; n]; n_states],
            clamped_steps: vec![0; n],
            ..Summary::default()
        };
        for (_, col) in s.scalars_mut() {
            *col = vec![0.0; n];
        }
        s
    }
    /// Number of muscles with at least one clamped step.
    pub fn clamped_muscles(&self) -> usize {
        self.clamped_steps.iter().filter(|&&c| c > 0).count()
    }
}

/// Recorded trajectories.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectories {
    /// Channel names.
    pub channels: Vec<String>,
    /// Record times \[s\].
    pub times: Vec<f64>,
    /// `data[c][r * n + i]`: channel `c`, record `r`, muscle `i`.
    pub data: Vec<Vec<f64>>,
}

impl Trajectories {
    /// Value of channel `c` at record `r` for muscle `i`.
    pub fn get(&self, c: usize, r: usize, i: usize) -> f64 {
        let n = self.data[c].len() / self.times.len().max(1);
        self.data[c][r * n + i]
    }
}

/// What only the chain engine's results have.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChainExtras {
    /// Accepted integrator steps per muscle (fixed paths: steps × substeps).
    pub integrator_steps: Vec<u64>,
    /// Number of CEs (I_M) of each chain.
    pub n_ce: Vec<usize>,
}

/// Everything a run returns, of either engine ([`Results::engine`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Results {
    /// The model: a muscle model, or the chain engine
    /// (`peak_force`, `final_force`, `impulse` then are of the fixed-end
    /// force, the final states `v_free` [m/s] and `l_m` \[m\]).
    pub model: EngineId,
    /// Number of muscles.
    pub n: usize,
    /// Time steps.
    pub steps: u32,
    /// Time step \[s\].
    pub dt: f64,
    /// Backend name (`cpu-f64`, `cpu-f32`, `gpu`).
    pub backend: String,
    /// Adapter or CPU name.
    pub device: String,
    /// Wall time of the run \[s\], upload and readback included.
    pub seconds: f64,
    /// Public state names.
    pub state_names: Vec<String>,
    /// Summaries.
    pub summary: Summary,
    /// Status per muscle.
    pub status: Vec<Status>,
    /// Trajectories, if recorded.
    pub trajectories: Option<Trajectories>,
    /// The muscles' names, if the population has them (see [`Results::name`]).
    pub names: Option<Vec<String>>,
    /// What only the chain engine has (`None` for the muscle models).
    pub chain: Option<ChainExtras>,
}

impl Results {
    /// The engine that produced them: `muscle` or `gunther2012-chain`.
    pub fn engine(&self) -> &'static str {
        self.model.engine()
    }
    /// Channel `name`'s trajectory for muscle `i`, if recorded.
    pub fn channel(&self, name: &str, i: usize) -> Option<Vec<f64>> {
        let tr = self.trajectories.as_ref()?;
        let c = tr.channels.iter().position(|x| x == name)?;
        Some((0..tr.times.len()).map(|r| tr.get(c, r, i)).collect())
    }
    /// Record times \[s\] (empty without trajectories).
    pub fn times(&self) -> &[f64] {
        self.trajectories
            .as_ref()
            .map(|t| t.times.as_slice())
            .unwrap_or(&[])
    }
    /// Muscle `i`'s name: the population's, else `muscle_<i>`.
    pub fn name(&self, i: usize) -> String {
        crate::population::muscle_name(self.names.as_deref(), i)
    }
    /// Number of muscles whose status is not ok.
    pub fn n_flagged(&self) -> usize {
        self.status.iter().filter(|s| **s != Status::Ok).count()
    }
    /// Muscle-steps per second of this run.
    pub fn muscle_steps_per_s(&self) -> f64 {
        self.n as f64 * self.steps as f64 / self.seconds.max(1e-12)
    }
}
