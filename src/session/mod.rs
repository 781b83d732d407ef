//! Optimisation sessions: a model, a protocol and a batch size fixed once,
//! then many cheap [`Session::evaluate`] calls, each uploading only the
//! candidates' parameters and reading back one objective value per
//! candidate (and, with [`Session::evaluate_with_gradient`], its gradient).
//!
//! ```
//! use hillbatch::session::{Objective, Session, SummaryKind};
//! use hillbatch::{BackendKind, ModelId, Path, Protocol};
//! let proto = Protocol::new(0.05, 1e-3, Path::Constant { value: 0.1 },
//!     Path::Pulse { low: 0.0, high: 1.0, t_on: 0.01, t_off: 0.04 });
//! // 2 candidates varying F0 [N] and tau_rise [s]; objective: peak force
//! let mut s = Session::builder(ModelId::Martins1998, proto, 2)
//!     .vary(&["F0", "tau_rise"])
//!     .objective(Objective::Summary(SummaryKind::PeakForce))
//!     .build(BackendKind::CpuF64)
//!     .unwrap();
//! let v = s.evaluate(&[1000.0, 0.01, 2000.0, 0.01]).unwrap();
//! assert!((v[1] / v[0] - 2.0).abs() < 1e-9); // force scales with F0
//! let (_, g) = s.evaluate_with_gradient(&[1000.0, 0.01, 2000.0, 0.01]).unwrap();
//! assert!((g[0] - v[0] / 1000.0).abs() < 1e-9 * v[0]); // d peak / d F0 = peak / F0
//! ```
//!
//! Gradients: forward mode. `cpu-f64` runs every model's generic code on the
//! dual number [`dual::Dual`] (every model, every parameter); the GPU runs
//! each model's tangents, generated from the same Rust
//! ([`crate::trace::gradient`]: every model, up to [`GPU_MAX_GRAD`]
//! parameters, any of them); `cpu-f32` has none. The
//! initial equilibrium's tangents come from the implicit function theorem
//! on both ([`crate::real::Real::implicit`]).
//! A diverged candidate's objective is `+inf` (its gradient 0).
//!
//! Chains: [`Session::chain_builder`] makes a session of `gunther2012-chain`
//! candidates on the chain's own engine (objective force: the fixed-end
//! force `f_fixed`; gradients on cpu-f64, by forward mode on the CPU).

pub mod dual;
pub mod identify;
pub(crate) mod objective;

mod chain;
mod cpu;
mod gpu;
pub use gpu::{grad_source, objective_source};
mod grad;

pub use objective::{Objective, SummaryKind};

use crate::backend::gpu::GpuContext;
use crate::backend::BackendKind;
use crate::chain::ChainProtocol;
use crate::error::{Error, Result};
use crate::model::ModelId;
use crate::population::Population;
use crate::protocol::{Protocol, Record};
use crate::results::EngineId;
use objective::Resolved;
use std::sync::Arc;

/// Most parameters the GPU gradient carries (one tangent each).
pub const GPU_MAX_GRAD: usize = 16;

/// Builds a [`Session`].
#[derive(Debug, Clone)]
pub struct SessionBuilder {
    subject: Subject,
    batch: usize,
    vary: Vec<String>,
    fixed: Vec<(String, f64)>,
    objective: Option<Objective>,
    segment_limit: u32,
}

impl SessionBuilder {
    /// The parameters each candidate gives, in candidate-vector order (names
    /// as in `hillbatch models ID`); gradients are taken with respect to them.
    pub fn vary(mut self, names: &[&str]) -> Self {
        self.vary = names.iter().map(|s| s.to_string()).collect();
        self
    }
    /// Fixes a parameter that is not varied (SI units); others keep defaults.
    pub fn set(mut self, name: &str, value: f64) -> Self {
        self.fixed.push((name.to_string(), value));
        self
    }
    /// The objective (default: peak force).
    pub fn objective(mut self, o: Objective) -> Self {
        self.objective = Some(o);
        self
    }
    /// At most `steps` time steps per GPU dispatch (default: as many as the
    /// loop budget allows, [`crate::backend::gpu::steps_per_segment`]). A
    /// GPU session runs its protocol in time segments as a run does,
    /// carrying the state, the clock and the objective's accumulators (with
    /// gradients, the tangents) from one to the next, so a small value
    /// changes no result; tests use it to cross segment boundaries. No
    /// effect on the CPU or on a chain.
    pub fn gpu_segment_steps(mut self, steps: u32) -> Self {
        self.segment_limit = steps.max(1);
        self
    }
    /// Opens the session on a backend (`Auto`: GPU if an adapter opens, else `cpu-f64`).
    pub fn build(self, kind: BackendKind) -> Result<Session> {
        match kind {
            BackendKind::CpuF64 => self.finish(Want::CpuF64),
            BackendKind::CpuF32 => self.finish(Want::CpuF32),
            BackendKind::Gpu => {
                let ctx = Arc::new(GpuContext::new()?);
                self.build_gpu(ctx)
            }
            BackendKind::Auto => match GpuContext::new() {
                Ok(ctx) => self.build_gpu(Arc::new(ctx)),
                Err(_) => self.finish(Want::CpuF64),
            },
        }
    }
    /// Opens the session on the GPU of an existing context.
    pub fn build_gpu(self, ctx: Arc<GpuContext>) -> Result<Session> {
        self.finish(Want::Gpu(ctx))
    }

    fn finish(self, want: Want) -> Result<Session> {
        let engine_id = match &self.subject {
            Subject::Muscle(m, _) => EngineId::Muscle(*m),
            Subject::Chain(_) => EngineId::Chain,
        };
        if self.batch == 0 {
            return Err(Error::setting("session.batch", "must be at least 1"));
        }
        if self.batch > 1 << 22 {
            return Err(Error::TooLarge(format!(
                "session batch of {} candidates (at most {})",
                self.batch,
                1 << 22
            )));
        }
        let mut vary = Vec::with_capacity(self.vary.len());
        for name in &self.vary {
            let k = engine_id.param_index(name).ok_or_else(|| {
                Error::unknown_param("session.vary", engine_id.id(), name, engine_id.params())
            })?;
            Error::push_once(&mut vary, k, "session.vary", "parameter ", name)?;
        }
        let objective = self
            .objective
            .unwrap_or(Objective::Summary(SummaryKind::PeakForce));
        let (base, engine, n_samples, dt, resolved) = match self.subject {
            Subject::Muscle(model, protocol) => {
                let (pop, proto) = muscle_run(model, &self.fixed, protocol)?;
                let plan = crate::plan::Plan::new(&pop, &proto)?;
                let n_samples = plan.n_records as usize;
                let resolved = Resolved::new(&objective, n_samples, plan.dt)?;
                let on = match want {
                    Want::CpuF64 => MuscleOn::CpuF64,
                    Want::CpuF32 => MuscleOn::CpuF32,
                    Want::Gpu(ctx) => MuscleOn::Gpu(Box::new(gpu::GpuEngine::new(
                        ctx,
                        &plan,
                        self.batch,
                        &resolved,
                        self.segment_limit,
                    )?)),
                };
                let base = pop.muscle_params(0);
                let dt = plan.dt;
                let engine = Engine::Muscle { pop, proto, on };
                (base, engine, n_samples, dt, resolved)
            }
            Subject::Chain(protocol) => {
                let mut base = crate::chain::defaults();
                for (name, v) in &self.fixed {
                    let k = crate::chain::param_index(name).ok_or_else(|| {
                        Error::unknown_param(
                            "session.set",
                            crate::chain::CHAIN_ID,
                            name,
                            &crate::chain::PARAMS,
                        )
                    })?;
                    crate::chain::check_param(k, *v)
                        .map_err(|r| Error::field(0, crate::chain::PARAMS[k].name, r))?;
                    base[k] = *v;
                }
                crate::chain::check_row(&base).map_err(|(f, r)| Error::field(0, f, r))?;
                let (on, ctx) = match want {
                    Want::CpuF64 => (BackendKind::CpuF64, None),
                    Want::CpuF32 => (BackendKind::CpuF32, None),
                    Want::Gpu(ctx) => (BackendKind::Gpu, Some(ctx)),
                };
                let eng = chain::ChainEngine::new(on, ctx, &protocol)?;
                let (n_samples, dt) = (eng.protocol().n_records(), eng.protocol().dt);
                let resolved = Resolved::new(&objective, n_samples, dt)?;
                let engine = Engine::Chain(Box::new(eng));
                (base.to_vec(), engine, n_samples, dt, resolved)
            }
        };
        Ok(Session {
            engine_id,
            batch: self.batch,
            vary,
            base,
            objective,
            resolved,
            engine,
            params: Vec::new(),
            n_samples,
            dt,
        })
    }
}

/// A muscle session's one-muscle population (the fixed parameters set, the
/// others at their defaults) and its protocol, recording the force at every
/// step; an error where the protocol gives more than one path or load.
fn muscle_run(
    model: ModelId,
    fixed: &[(String, f64)],
    protocol: Protocol,
) -> Result<(Population, Protocol)> {
    let mut b = Population::builder(model, 1);
    for (n, v) in fixed {
        b = b.set(n, *v);
    }
    let pop = b.build()?;
    let mut proto = protocol;
    proto.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    for (what, set) in [("length", &proto.length), ("drive", &proto.drive)] {
        if set.len() != 1 {
            return Err(Error::setting(
                format!("protocol.{what}"),
                "a session's candidates share one protocol: give one path, not one per muscle",
            ));
        }
    }
    if let Some(crate::protocol::LoadSet::PerMuscle(_)) = &proto.load {
        return Err(Error::setting(
            "protocol.load",
            "a session's candidates share one protocol: give one load, not one per muscle",
        ));
    }
    Ok((pop, proto))
}

/// What a session's candidates are: muscles of a model under one
/// protocol, or `gunther2012-chain` chains under one chain protocol.
#[derive(Debug, Clone)]
enum Subject {
    Muscle(ModelId, Protocol),
    Chain(ChainProtocol),
}

enum Want {
    CpuF64,
    CpuF32,
    Gpu(Arc<GpuContext>),
}

enum Engine {
    /// Muscles of a model: its one-muscle population and protocol.
    Muscle {
        pop: Population,
        proto: Protocol,
        on: MuscleOn,
    },
    /// `gunther2012-chain` chains.
    Chain(Box<chain::ChainEngine>),
}

enum MuscleOn {
    CpuF64,
    CpuF32,
    Gpu(Box<gpu::GpuEngine>),
}

/// A persistent evaluation session (see the module docs).
pub struct Session {
    engine_id: EngineId,
    batch: usize,
    vary: Vec<usize>,
    base: Vec<f64>,
    objective: Objective,
    resolved: Resolved,
    engine: Engine,
    /// Scratch: full parameter vectors, row-major `batch × n_params`.
    params: Vec<f64>,
    n_samples: usize,
    /// Output step \[s\] of the force samples.
    dt: f64,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("model", &self.engine_id)
            .field("batch", &self.batch)
            .field("backend", &self.backend())
            .finish()
    }
}

impl Session {
    /// Starts building a session for `model`, `protocol` and `batch` candidates.
    pub fn builder(model: ModelId, protocol: Protocol, batch: usize) -> SessionBuilder {
        SessionBuilder {
            subject: Subject::Muscle(model, protocol),
            batch,
            vary: Vec::new(),
            fixed: Vec::new(),
            objective: None,
            segment_limit: u32::MAX,
        }
    }
    /// Starts building a session of `batch` candidate `gunther2012-chain`
    /// chains under `protocol` (its records are replaced by the fixed-end
    /// force `f_fixed` at every output step, the objective's force;
    /// [`SessionBuilder::set`] and [`SessionBuilder::vary`] take the chain's
    /// parameter names, `hillbatch models gunther2012-chain`).
    pub fn chain_builder(protocol: ChainProtocol, batch: usize) -> SessionBuilder {
        SessionBuilder {
            subject: Subject::Chain(protocol),
            batch,
            vary: Vec::new(),
            fixed: Vec::new(),
            objective: None,
            segment_limit: u32::MAX,
        }
    }
    /// Shorthand: a session varying `vary`, other parameters at their defaults.
    pub fn new(
        kind: BackendKind,
        model: ModelId,
        protocol: Protocol,
        batch: usize,
        objective: Objective,
        vary: &[&str],
    ) -> Result<Self> {
        Self::builder(model, protocol, batch)
            .vary(vary)
            .objective(objective)
            .build(kind)
    }
    /// `cpu-f64`, `cpu-f32` or `gpu`.
    pub fn backend(&self) -> &'static str {
        match &self.engine {
            Engine::Muscle { on, .. } => match on {
                MuscleOn::CpuF64 => "cpu-f64",
                MuscleOn::CpuF32 => "cpu-f32",
                MuscleOn::Gpu(_) => "gpu",
            },
            Engine::Chain(c) => match c.on {
                BackendKind::CpuF64 => "cpu-f64",
                BackendKind::CpuF32 => "cpu-f32",
                BackendKind::Gpu | BackendKind::Auto => "gpu",
            },
        }
    }
    /// Candidates per call.
    pub fn batch(&self) -> usize {
        self.batch
    }
    /// Force samples per candidate (`steps + 1`), the target's length.
    pub fn samples(&self) -> usize {
        self.n_samples
    }
    /// The varied parameters' names, in candidate-vector order.
    pub fn vary(&self) -> Vec<&'static str> {
        let params = self.engine_id.params();
        self.vary.iter().map(|&k| params[k].name).collect()
    }
    /// The objective.
    pub fn objective(&self) -> &Objective {
        &self.objective
    }
    /// Replaces the SSE target (same length; uploaded once, on the GPU).
    pub fn set_target(&mut self, target: Vec<f64>) -> Result<()> {
        let obj = match &self.objective {
            Objective::Sse {
                weights, window, ..
            } => Objective::Sse {
                target,
                weights: weights.clone(),
                window: *window,
            },
            Objective::Summary(_) => {
                return Err(Error::setting(
                    "objective.target",
                    "this session's objective is a summary, it has no target",
                ))
            }
        };
        let r = Resolved::new(&obj, self.n_samples, self.dt)?;
        if let Engine::Muscle {
            on: MuscleOn::Gpu(g),
            ..
        } = &mut self.engine
        {
            g.set_target(&r);
        }
        self.objective = obj;
        self.resolved = r;
        Ok(())
    }
    /// Whether [`Session::evaluate_with_gradient`] works here, and why not.
    pub fn gradient_support(&self) -> std::result::Result<(), String> {
        match &self.engine {
            Engine::Muscle { on, .. } => match on {
                MuscleOn::CpuF64 => Ok(()),
                MuscleOn::CpuF32 => Err(
                    "cpu-f32 has no gradients; use cpu-f64 (dual numbers, every model) or gpu"
                        .into(),
                ),
                MuscleOn::Gpu(_) => gpu::grad_support(&self.vary),
            },
            Engine::Chain(c) => match c.on {
                BackendKind::CpuF64 => Ok(()),
                other => Err(format!(
                    "{} sessions have gradients on cpu-f64 (forward mode on the CPU), not on {}; \
                     build the session on cpu-f64",
                    crate::chain::CHAIN_ID,
                    crate::chain::describe(other)
                )),
            },
        }
    }

    /// Fills the full parameter vectors from `candidates` (row-major
    /// `batch × vary`), checking count, finiteness and ranges.
    fn fill(&mut self, candidates: &[f64]) -> Result<()> {
        let nv = self.vary.len();
        if candidates.len() != self.batch * nv {
            return Err(Error::setting(
                "session.candidates",
                format!(
                    "got {} numbers; this session takes {} candidates x {nv} parameters ({}) = {}, row-major",
                    candidates.len(),
                    self.batch,
                    self.vary().join(", "),
                    self.batch * nv
                ),
            ));
        }
        let id = self.engine_id;
        let params = id.params();
        let np = self.base.len();
        self.params.clear();
        for j in 0..self.batch {
            self.params.extend_from_slice(&self.base);
            for (q, &k) in self.vary.iter().enumerate() {
                let v = candidates[j * nv + q];
                id.check_param(k, v)
                    .map_err(|r| Error::field(j, params[k].name, r))?;
                self.params[j * np + k] = v;
            }
            let row = &self.params[j * np..(j + 1) * np];
            id.check_params(row)
                .map_err(|(f, r)| Error::field(j, f, r))?;
        }
        Ok(())
    }

    /// One objective value per candidate. `candidates` is row-major
    /// `batch × vary().len()` in SI units. Invalid candidates are an error
    /// naming the candidate (as `muscle`) and the parameter.
    pub fn evaluate(&mut self, candidates: &[f64]) -> Result<Vec<f64>> {
        self.fill(candidates)?;
        let (r, params) = (&self.resolved, &self.params);
        match &mut self.engine {
            Engine::Muscle { pop, proto, on, .. } => match on {
                MuscleOn::CpuF64 => cpu::evaluate::<f64>(pop, proto, r, params),
                MuscleOn::CpuF32 => cpu::evaluate::<f32>(pop, proto, r, params),
                MuscleOn::Gpu(g) => g.evaluate(params, self.base.len()),
            },
            Engine::Chain(c) => c.evaluate(r, params),
        }
    }

    /// Objective values and their gradients with respect to the varied
    /// parameters: `(values[batch], grads[batch × vary])`, row-major,
    /// in objective units per parameter unit.
    pub fn evaluate_with_gradient(&mut self, candidates: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.gradient_support()
            .map_err(|r| Error::setting("session.gradient", r))?;
        self.fill(candidates)?;
        let (r, params) = (&self.resolved, &self.params);
        match &mut self.engine {
            Engine::Muscle {
                pop,
                proto,
                on: MuscleOn::CpuF64,
                ..
            } => grad::evaluate(pop, proto, r, params, &self.vary),
            Engine::Muscle {
                on: MuscleOn::Gpu(g),
                ..
            } => g.evaluate_grad(params, self.base.len(), &self.vary),
            Engine::Chain(c) => c.evaluate_with_gradient(r, params, &self.vary),
            _ => unreachable!("checked by gradient_support"),
        }
    }
}
