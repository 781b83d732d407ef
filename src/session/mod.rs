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
//! dual number [`dual::Dual`] (every model, every parameter); the GPU has a
//! dual-number twin of `martins1998` (`shaders/grad_martins1998.wgsl`,
//! up to 4 of F0, L0, c, A, tau_rise, tau_fall, a_min); `cpu-f32` has none.
//! A diverged candidate's objective is `+inf` (its gradient 0).

pub mod dual;
pub mod identify;
pub(crate) mod objective;

mod cpu;
mod gpu;
pub use gpu::{grad_source, objective_source};
mod grad;

pub use objective::{Objective, SummaryKind};

use crate::backend::gpu::GpuContext;
use crate::backend::BackendKind;
use crate::error::{Error, Result};
use crate::model::ModelId;
use crate::population::Population;
use crate::protocol::{Protocol, Record};
use objective::Resolved;
use std::sync::Arc;

/// Parameters of `martins1998` the GPU gradient twin differentiates.
pub const GPU_GRAD_PARAMS_MARTINS1998: &[&str] =
    &["F0", "L0", "c", "A", "tau_rise", "tau_fall", "a_min"];
/// Most parameters the GPU gradient carries (tangents as a `vec4<f32>`).
pub const GPU_MAX_GRAD: usize = 4;

/// Builds a [`Session`].
#[derive(Debug, Clone)]
pub struct SessionBuilder {
    model: ModelId,
    protocol: Protocol,
    batch: usize,
    vary: Vec<String>,
    fixed: Vec<(String, f64)>,
    objective: Option<Objective>,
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
        let info = self.model.info();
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
            let k = info.param_index_for("session.vary", name)?;
            if vary.contains(&k) {
                return Err(Error::setting(
                    "session.vary",
                    format!("parameter `{name}` is listed twice"),
                ));
            }
            vary.push(k);
        }
        let mut b = Population::builder(self.model, 1);
        for (n, v) in &self.fixed {
            b = b.set(n, *v);
        }
        let pop = b.build()?;
        let mut proto = self.protocol.clone();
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
        let plan = crate::plan::Plan::new(&pop, &proto)?;
        let n_samples = plan.n_records as usize;
        let objective = self
            .objective
            .unwrap_or(Objective::Summary(SummaryKind::PeakForce));
        let resolved = Resolved::new(&objective, n_samples, plan.dt)?;
        let engine = match want {
            Want::CpuF64 => Engine::CpuF64,
            Want::CpuF32 => Engine::CpuF32,
            Want::Gpu(ctx) => Engine::Gpu(Box::new(gpu::GpuEngine::new(
                ctx, &plan, self.batch, &resolved,
            )?)),
        };
        let base = pop.muscle_params(0);
        Ok(Session {
            model: self.model,
            batch: self.batch,
            vary,
            base,
            pop,
            proto,
            objective,
            resolved,
            engine,
            params: Vec::new(),
            n_samples,
        })
    }
}

enum Want {
    CpuF64,
    CpuF32,
    Gpu(Arc<GpuContext>),
}

enum Engine {
    CpuF64,
    CpuF32,
    Gpu(Box<gpu::GpuEngine>),
}

/// A persistent evaluation session (see the module docs).
pub struct Session {
    model: ModelId,
    batch: usize,
    vary: Vec<usize>,
    base: Vec<f64>,
    pop: Population,
    proto: Protocol,
    objective: Objective,
    resolved: Resolved,
    engine: Engine,
    /// Scratch: full parameter vectors, row-major `batch × n_params`.
    params: Vec<f64>,
    n_samples: usize,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("model", &self.model)
            .field("batch", &self.batch)
            .field("backend", &self.backend())
            .finish()
    }
}

impl Session {
    /// Starts building a session for `model`, `protocol` and `batch` candidates.
    pub fn builder(model: ModelId, protocol: Protocol, batch: usize) -> SessionBuilder {
        SessionBuilder {
            model,
            protocol,
            batch,
            vary: Vec::new(),
            fixed: Vec::new(),
            objective: None,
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
        match self.engine {
            Engine::CpuF64 => "cpu-f64",
            Engine::CpuF32 => "cpu-f32",
            _ => "gpu",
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
        let info = self.model.info();
        self.vary.iter().map(|&k| info.params[k].name).collect()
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
        let r = Resolved::new(&obj, self.n_samples, self.proto.dt)?;
        if let Engine::Gpu(g) = &mut self.engine {
            g.set_target(&r);
        }
        self.objective = obj;
        self.resolved = r;
        Ok(())
    }
    /// Whether [`Session::evaluate_with_gradient`] works here, and why not.
    pub fn gradient_support(&self) -> std::result::Result<(), String> {
        match self.engine {
            Engine::CpuF64 => Ok(()),
            Engine::CpuF32 => Err(
                "cpu-f32 has no gradients; use cpu-f64 (dual numbers, every model) or gpu".into(),
            ),
            _ => gpu::grad_support(self.model, &self.vary, &self.proto),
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
        let info = self.model.info();
        let np = self.base.len();
        self.params.clear();
        for j in 0..self.batch {
            self.params.extend_from_slice(&self.base);
            for (q, &k) in self.vary.iter().enumerate() {
                let v = candidates[j * nv + q];
                info.check_param(k, v)
                    .map_err(|r| Error::field(j, info.params[k].name, r))?;
                self.params[j * np + k] = v;
            }
            let row = &self.params[j * np..(j + 1) * np];
            crate::with_model!(self.model, M => <M as crate::model::Model>::check(row))
                .map_err(|(f, r)| Error::field(j, f, r))?;
        }
        Ok(())
    }

    /// One objective value per candidate. `candidates` is row-major
    /// `batch × vary().len()` in SI units. Invalid candidates are an error
    /// naming the candidate (as `muscle`) and the parameter.
    pub fn evaluate(&mut self, candidates: &[f64]) -> Result<Vec<f64>> {
        self.fill(candidates)?;
        match &mut self.engine {
            Engine::CpuF64 => {
                cpu::evaluate::<f64>(&self.pop, &self.proto, &self.resolved, &self.params)
            }
            Engine::CpuF32 => {
                cpu::evaluate::<f32>(&self.pop, &self.proto, &self.resolved, &self.params)
            }
            Engine::Gpu(g) => g.evaluate(&self.params, self.base.len()),
        }
    }

    /// Objective values and their gradients with respect to the varied
    /// parameters: `(values[batch], grads[batch × vary])`, row-major,
    /// in objective units per parameter unit.
    pub fn evaluate_with_gradient(&mut self, candidates: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.gradient_support()
            .map_err(|r| Error::setting("session.gradient", r))?;
        self.fill(candidates)?;
        match &mut self.engine {
            Engine::CpuF64 => grad::evaluate(
                &self.pop,
                &self.proto,
                &self.resolved,
                &self.params,
                &self.vary,
            ),
            Engine::Gpu(g) => g.evaluate_grad(&self.params, self.base.len(), &self.vary),
            _ => unreachable!("checked by gradient_support"),
        }
    }
}
