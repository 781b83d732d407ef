//! Parameter identification driven by a [`Session`]: recover `martins1998`'s
//! F0 (F_max), L0 (l_opt) and activation time constants from a noisy force
//! trace with argmin's L-BFGS (More–Thuente line search), many restarts in
//! one batch: restart `r` is candidate `r`, and each session call evaluates
//! the current point of every restart at once (restarts step in lockstep,
//! each optimiser in its own thread; a finished restart keeps its last point).
//!
//! The optimiser works on `θ_q = ln(p_q / p_ref_q)` (clamped to ±`BOUND`),
//! the cost is the SSE divided by `Σ y_k²` of the noisy target.

use super::{Objective, Session};
use crate::backend::{cpu::CpuBackend, Backend, BackendKind};
use crate::error::{Error, Result};
use crate::model::ModelId;
use crate::paths::Path;
use crate::population::Population;
use crate::protocol::{Protocol, Record};
use argmin::core::{CostFunction, Executor, Gradient};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::sync::mpsc;
use std::sync::Mutex;

/// The identified parameters, in candidate order.
pub const NAMES: [&str; 4] = ["F0", "L0", "tau_rise", "tau_fall"];
/// Reference values `p_ref` the start points scatter around (the model's defaults) [N, m, s, s].
pub const REFERENCE: [f64; 4] = [1000.0, 0.1, 0.01, 0.04];
/// `|θ_q|` bound: each parameter stays within a factor e^2.5 ≈ 12 of `p_ref`.
pub const BOUND: f64 = 2.5;

/// Settings of one identification run.
#[derive(Debug, Clone)]
pub struct IdentifyConfig {
    /// Known parameters F0 \[N\], L0 \[m\], tau_rise \[s\], tau_fall \[s\].
    pub truth: [f64; 4],
    /// Restarts, one candidate each.
    pub restarts: usize,
    /// L-BFGS iterations per restart.
    pub max_iters: u64,
    /// Noise standard deviation as a fraction of the peak force.
    pub noise: f64,
    /// Seed of the noise and the start points.
    pub seed: u64,
    /// Duration of the protocol \[s\] (1 ms steps).
    pub duration: f64,
    /// Backend of the session (`Auto`: GPU if an adapter opens, else cpu-f64).
    pub backend: BackendKind,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        IdentifyConfig {
            truth: [1500.0, 0.12, 0.015, 0.06],
            restarts: 64,
            max_iters: 60,
            noise: 0.01,
            seed: 7,
            duration: 0.5,
            backend: BackendKind::Auto,
        }
    }
}

/// What an identification found.
#[derive(Debug, Clone)]
pub struct Identified {
    /// Backend that ran the session.
    pub backend: String,
    /// The known parameters.
    pub truth: [f64; 4],
    /// The best restart's parameters.
    pub recovered: [f64; 4],
    /// `(recovered − truth)/truth` per parameter.
    pub rel_err: [f64; 4],
    /// The best restart's normalised cost.
    pub cost: f64,
    /// Restarts whose cost is within 1 % of the best.
    pub converged: usize,
    /// Batched session calls (each evaluates every restart once, with gradients).
    pub calls: usize,
    /// Wall time \[s\].
    pub seconds: f64,
}

/// The identification protocol: the length swings sinusoidally around
/// 0.1 m (±15 %, 2 Hz) so that L0 and F0 are separable, under a train of
/// 40 ms excitation pulses every 120 ms, RK4 at 1 ms steps.
pub fn protocol(duration: f64) -> Protocol {
    let mut p = Protocol::new(
        duration,
        1e-3,
        Path::Sine {
            offset: 0.1,
            amplitude: 0.015,
            frequency: 2.0,
            phase: 0.0,
        },
        Path::PulseTrain {
            low: 0.0,
            high: 1.0,
            start: 0.02,
            period: 0.12,
            width: 0.04,
            count: 0,
        },
    );
    p.substeps = Some(4);
    p
}

/// The noisy force trace \[N\] of a muscle with the known parameters (cpu-f64).
pub fn synthetic_trace(cfg: &IdentifyConfig) -> Result<Vec<f64>> {
    let mut b = Population::builder(ModelId::Martins1998, 1);
    for (q, n) in NAMES.iter().enumerate() {
        b = b.set(n, cfg.truth[q]);
    }
    let pop = b.build()?;
    let mut proto = protocol(cfg.duration);
    proto.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let res = CpuBackend::<f64>::new().run(&pop, &proto)?;
    let clean = &res.trajectories.as_ref().expect("force recorded").data[0];
    let peak = clean.iter().cloned().fold(0.0, f64::max);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed);
    let normal = Normal::new(0.0, cfg.noise * peak)
        .map_err(|e| Error::setting("identify.noise", e.to_string()))?;
    Ok(clean.iter().map(|&f| f + normal.sample(&mut rng)).collect())
}

fn to_params(theta: &[f64]) -> ([f64; 4], [f64; 4]) {
    let mut p = [0.0; 4];
    let mut dp = [0.0; 4];
    for q in 0..4 {
        let t = theta[q].clamp(-BOUND, BOUND);
        p[q] = REFERENCE[q] * t.exp();
        // zero slope outside the bound
        dp[q] = if theta[q].abs() < BOUND { p[q] } else { 0.0 };
    }
    (p, dp)
}

/// Where a restart's (cost, gradient) answer goes.
type Reply = mpsc::Sender<(f64, Vec<f64>)>;
/// A restart's last evaluation: point, cost, gradient.
type Cached = Option<(Vec<f64>, f64, Vec<f64>)>;

enum Msg {
    Eval(usize, Vec<f64>, Reply),
    Done(usize),
}

/// One restart's problem: each (cost, gradient) pair is one slot of the batch.
struct Restart {
    id: usize,
    tx: mpsc::Sender<Msg>,
    cache: Mutex<Cached>,
}

impl Restart {
    fn eval(&self, x: &[f64]) -> std::result::Result<(f64, Vec<f64>), argmin::core::Error> {
        if let Some((cx, c, g)) = self.cache.lock().unwrap().as_ref() {
            if cx.as_slice() == x {
                return Ok((*c, g.clone()));
            }
        }
        let (rtx, rrx) = mpsc::channel();
        self.tx
            .send(Msg::Eval(self.id, x.to_vec(), rtx))
            .map_err(|_| argmin::core::Error::msg("session stopped"))?;
        let (c, g) = rrx
            .recv()
            .map_err(|_| argmin::core::Error::msg("session stopped"))?;
        *self.cache.lock().unwrap() = Some((x.to_vec(), c, g.clone()));
        Ok((c, g))
    }
}

impl CostFunction for Restart {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.eval(x)?.0)
    }
}

impl Gradient for Restart {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> std::result::Result<Vec<f64>, argmin::core::Error> {
        Ok(self.eval(x)?.1)
    }
}

/// Runs the identification (see the module docs).
pub fn identify(cfg: &IdentifyConfig) -> Result<Identified> {
    let t0 = std::time::Instant::now();
    let k = cfg.restarts.max(1);
    let target = synthetic_trace(cfg)?;
    let norm = target.iter().map(|y| y * y).sum::<f64>().max(1e-30);
    let mut session = Session::builder(ModelId::Martins1998, protocol(cfg.duration), k)
        .vary(&NAMES)
        .objective(Objective::sse(target))
        .build(cfg.backend)?;
    // start points: each θ_q uniform in [ln 0.5, ln 2] around p_ref
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5eed);
    let starts: Vec<Vec<f64>> = (0..k)
        .map(|_| {
            (0..4)
                .map(|_| rng.random_range(0.5f64.ln()..2.0f64.ln()))
                .collect()
        })
        .collect();
    let (tx, rx) = mpsc::channel::<Msg>();
    let mut best: Vec<(f64, Vec<f64>)> =
        starts.iter().map(|s| (f64::INFINITY, s.clone())).collect();
    let mut calls = 0usize;
    let outcome: Result<()> = std::thread::scope(|scope| {
        for (id, x0) in starts.iter().enumerate() {
            let tx = tx.clone();
            let x0 = x0.clone();
            let iters = cfg.max_iters;
            scope.spawn(move || {
                let prob = Restart {
                    id,
                    tx: tx.clone(),
                    cache: Mutex::new(None),
                };
                let solver = LBFGS::new(MoreThuenteLineSearch::new(), 7);
                // a failed line search ends this restart; its best point is kept
                let _ = Executor::new(prob, solver)
                    .configure(|s| s.param(x0).max_iters(iters))
                    .run()
                    .map(|r| r.state().get_best_cost());
                let _ = tx.send(Msg::Done(id));
            });
        }
        drop(tx);
        // the coordinator: one batched call per round of requests
        let mut last = starts.clone();
        let mut pending: Vec<Option<Reply>> = (0..k).map(|_| None).collect();
        let mut active = vec![true; k];
        let mut n_active = k;
        let mut cands = vec![0.0; 4 * k];
        loop {
            while pending.iter().filter(|p| p.is_some()).count() < n_active {
                match rx.recv() {
                    Ok(Msg::Eval(id, x, s)) => {
                        last[id] = x;
                        pending[id] = Some(s);
                    }
                    Ok(Msg::Done(id)) => {
                        if active[id] {
                            active[id] = false;
                            n_active -= 1;
                        }
                    }
                    Err(_) => {
                        n_active = 0;
                        break;
                    }
                }
            }
            if n_active == 0 {
                return Ok(());
            }
            let mut slopes = vec![[0.0; 4]; k];
            for id in 0..k {
                let (p, dp) = to_params(&last[id]);
                cands[4 * id..4 * id + 4].copy_from_slice(&p);
                slopes[id] = dp;
            }
            let (vals, grads) = session.evaluate_with_gradient(&cands)?;
            calls += 1;
            for id in 0..k {
                if let Some(s) = pending[id].take() {
                    let finite = vals[id].is_finite();
                    let c = if finite { vals[id] / norm } else { 1e6 };
                    let g: Vec<f64> = (0..4)
                        .map(|q| {
                            if finite {
                                grads[4 * id + q] * slopes[id][q] / norm
                            } else {
                                0.0
                            }
                        })
                        .collect();
                    if c < best[id].0 {
                        best[id] = (c, last[id].clone());
                    }
                    let _ = s.send((c, g));
                }
            }
        }
    });
    outcome?;
    let (bi, _) = best
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
        .expect("at least one restart");
    let (p, _) = to_params(&best[bi].1);
    let cost = best[bi].0;
    let converged = best.iter().filter(|b| b.0 <= cost * 1.01).count();
    let mut rel_err = [0.0; 4];
    for q in 0..4 {
        rel_err[q] = (p[q] - cfg.truth[q]) / cfg.truth[q];
    }
    Ok(Identified {
        backend: session.backend().to_string(),
        truth: cfg.truth,
        recovered: p,
        rel_err,
        cost,
        converged,
        calls,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
