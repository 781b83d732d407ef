//! Objectives of a session: a weighted sum of squared force errors against
//! a target trajectory, or a scalar summary of the force. Reduced where the
//! trajectory is (CPU: per candidate, in the worker thread; GPU: on the
//! device, see `shaders/objective.wgsl` and `shaders/grad_driver.wgsl`).

use crate::error::{Error, Result};
use crate::integrate::MuscleSummary;
use crate::real::Real;

/// A scalar summary of one candidate's force trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SummaryKind {
    /// Peak force \[N\] over the run (t = 0 included).
    PeakForce,
    /// Impulse ∫F dt [N s] (trapezoidal rule over the steps).
    Impulse,
    /// Force at the end of the run \[N\].
    FinalForce,
}

impl SummaryKind {
    /// Code as the WGSL `OBJ_KIND` override reads it (0 is the SSE).
    pub fn code(self) -> u32 {
        match self {
            SummaryKind::PeakForce => 1,
            SummaryKind::Impulse => 2,
            SummaryKind::FinalForce => 3,
        }
    }
}

/// What a session computes for each candidate.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// `J = Σ_k w_k (F_k − y_k)²` \[N²\] over the force samples `F_k` at
    /// `t_k = k dt`, `k = 0..=steps` (so `target` has `steps + 1` values),
    /// with `w_k` = `weights[k]` (default 1) where `t_k` lies in `window`
    /// (`[t0, t1]` in s, default the whole run), else 0.
    Sse {
        /// Target force trajectory `y_k` \[N\], `steps + 1` values.
        target: Vec<f64>,
        /// Per-sample weights (≥ 0, `steps + 1` values); `None` = all 1.
        weights: Option<Vec<f64>>,
        /// Time window `[t0, t1]` \[s\]; `None` = the whole run.
        window: Option<(f64, f64)>,
    },
    /// A scalar summary of the force.
    Summary(SummaryKind),
}

impl Objective {
    /// The unweighted sum of squared errors against `target` \[N\].
    pub fn sse(target: Vec<f64>) -> Self {
        Objective::Sse {
            target,
            weights: None,
            window: None,
        }
    }
    /// This SSE objective with per-sample weights (no effect on a summary).
    pub fn with_weights(mut self, w: Vec<f64>) -> Self {
        if let Objective::Sse { weights, .. } = &mut self {
            *weights = Some(w);
        }
        self
    }
    /// This SSE objective restricted to `[t0, t1]` \[s\] (no effect on a summary).
    pub fn with_window(mut self, t0: f64, t1: f64) -> Self {
        if let Objective::Sse { window, .. } = &mut self {
            *window = Some((t0, t1));
        }
        self
    }
    /// Code as the WGSL `OBJ_KIND` override reads it.
    pub fn code(&self) -> u32 {
        match self {
            Objective::Sse { .. } => 0,
            Objective::Summary(k) => k.code(),
        }
    }
}

/// The objective resolved against the protocol: effective weights (window
/// applied) and the target, both `n_records` long (empty for a summary).
#[derive(Debug, Clone)]
pub(crate) struct Resolved {
    pub kind: u32,
    pub weights: Vec<f64>,
    pub target: Vec<f64>,
}

impl Resolved {
    /// Checks the objective against `n = steps + 1` samples at step `dt` \[s\].
    pub fn new(obj: &Objective, n: usize, dt: f64) -> Result<Self> {
        match obj {
            Objective::Summary(k) => Ok(Resolved {
                kind: k.code(),
                weights: Vec::new(),
                target: Vec::new(),
            }),
            Objective::Sse {
                target,
                weights,
                window,
            } => {
                if target.len() != n {
                    return Err(Error::setting(
                        "objective.target",
                        format!(
                            "has {} samples; the protocol has {n} force samples (steps + 1, t = 0 included)",
                            target.len()
                        ),
                    ));
                }
                if let Some(k) = target.iter().position(|v| !v.is_finite()) {
                    return Err(Error::setting(
                        "objective.target",
                        format!("sample {k} is not finite ({})", target[k]),
                    ));
                }
                let mut w = vec![1.0; n];
                if let Some(ws) = weights {
                    if ws.len() != n {
                        return Err(Error::setting(
                            "objective.weights",
                            format!("has {} values; the target has {n}", ws.len()),
                        ));
                    }
                    if let Some(k) = ws.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                        return Err(Error::setting(
                            "objective.weights",
                            format!("weight {k} must be finite and >= 0, got {}", ws[k]),
                        ));
                    }
                    w.copy_from_slice(ws);
                }
                if let Some((t0, t1)) = *window {
                    if !(t0.is_finite() && t1.is_finite() && t0 <= t1) {
                        return Err(Error::setting(
                            "objective.window",
                            format!("must be finite with t0 <= t1, got [{t0}, {t1}] s"),
                        ));
                    }
                    for (k, wk) in w.iter_mut().enumerate() {
                        let t = k as f64 * dt;
                        // a sample counts when t_k lies in [t0, t1] (to a millionth of a step)
                        if t < t0 - 1e-6 * dt || t > t1 + 1e-6 * dt {
                            *wk = 0.0;
                        }
                    }
                }
                Ok(Resolved {
                    kind: 0,
                    weights: w,
                    target: target.clone(),
                })
            }
        }
    }

    /// The objective of one candidate from its force samples and summary.
    pub fn reduce<T: Real>(&self, force: &[T], s: &MuscleSummary<T>) -> T {
        self.reduce_values(force, s.peak_force, s.impulse, s.final_force)
    }

    /// The objective from force samples and the three summaries it may be
    /// (the chain's session hands in its fixed-end force and summaries).
    pub fn reduce_values<T: Real>(
        &self,
        force: &[T],
        peak_force: T,
        impulse: T,
        final_force: T,
    ) -> T {
        match self.kind {
            0 => {
                let mut acc = T::zero();
                for (k, &f) in force.iter().enumerate() {
                    let e = f - T::c(self.target[k]);
                    acc = acc + T::c(self.weights[k]) * e * e;
                }
                acc
            }
            1 => peak_force,
            2 => impulse,
            _ => final_force,
        }
    }
}
