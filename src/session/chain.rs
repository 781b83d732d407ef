//! The `gunther2012-chain` engine of a session: each call runs the batch of
//! candidate chains through [`crate::chain::run_on`] (the chain's own time
//! loops: adaptive ROS2 in f64 on `cpu-f64`, fixed-step ROS2 in f32 on
//! `cpu-f32` and the GPU), recording the force at the fixed end `f_fixed`
//! \[N\] at every output step, and reduces each candidate's samples and
//! summaries to its objective on the CPU.
//!
//! The objective's "force" is the chain's `f_fixed` (its summaries
//! `peak_force`, `impulse`, `final_force` are taken of it, as in a chain
//! run). Gradients on `cpu-f64`: forward mode on the CPU (issue 25, item
//! 5), each candidate's chain run on the dual numbers
//! ([`super::dual::Dual`], four varied parameters per pass) through the same
//! adaptive ROS2, the step sizes (chosen on the values) held as constants.
//! The chain's GPU engine is its own hand-written shader, not a traced
//! model, so its sessions take their gradients from the CPU.

use super::objective::Resolved;
use crate::backend::gpu::GpuContext;
use crate::chain::{self, ChainPopulation, ChainProtocol, N_PARAMS};
use crate::error::{Error, Result};
use crate::results::Status;
use crate::BackendKind;
use std::sync::Arc;

/// The recorded channel the objective reads.
pub(super) const FORCE_CHANNEL: &str = "f_fixed";

/// A chain session's engine: where it runs and the protocol it records.
pub(super) struct ChainEngine {
    pub(super) on: BackendKind,
    gpu: Option<Arc<GpuContext>>,
    proto: ChainProtocol,
}

impl ChainEngine {
    /// The engine on `on` (`gpu` needed for [`BackendKind::Gpu`]); the
    /// protocol's records are replaced by `f_fixed` at every output step.
    pub(super) fn new(
        on: BackendKind,
        gpu: Option<Arc<GpuContext>>,
        proto: &ChainProtocol,
    ) -> Result<Self> {
        if matches!(on, BackendKind::Gpu | BackendKind::Auto) && gpu.is_none() {
            return Err(Error::NoAdapter(
                "the chain session's gpu engine needs an open GPU context".into(),
            ));
        }
        let proto = proto.clone().record(&[FORCE_CHANNEL], 1);
        proto.validate()?;
        Ok(ChainEngine { on, gpu, proto })
    }

    /// The recording protocol (force samples: `n_records()`, t = 0 included).
    pub(super) fn protocol(&self) -> &ChainProtocol {
        &self.proto
    }

    /// Objective values of the candidate chains whose full parameter rows
    /// are `params` (row-major, [`N_PARAMS`] per row); `+inf` where a chain
    /// diverged.
    pub(super) fn evaluate(&self, r: &Resolved, params: &[f64]) -> Result<Vec<f64>> {
        let pop = ChainPopulation::from_rows(rows_of(params));
        let res = chain::run_on(&pop, &self.proto, self.on, self.gpu.as_deref())?;
        let n = res.n;
        let traj = res.trajectories.as_ref().ok_or_else(|| {
            Error::setting(
                "session.protocol",
                "the chain run recorded no force samples",
            )
        })?;
        let col = traj
            .channels
            .iter()
            .position(|c| c == FORCE_CHANNEL)
            .map(|q| &traj.data[q])
            .ok_or_else(|| {
                Error::setting(
                    "session.protocol",
                    format!("the chain run did not record `{FORCE_CHANNEL}`"),
                )
            })?;
        let n_rec = traj.times.len();
        let mut force = vec![0.0; n_rec];
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            if res.status[i] != Status::Ok {
                out.push(f64::INFINITY);
                continue;
            }
            for (k, f) in force.iter_mut().enumerate() {
                *f = col[k * n + i];
            }
            let s = &res.summary;
            out.push(r.reduce_values(&force, s.peak_force[i], s.impulse[i], s.final_force[i]));
        }
        Ok(out)
    }

    /// Objective values and gradients (row-major `batch × vary`) of the
    /// candidate chains whose full rows are `params`, by forward mode on
    /// the CPU (module docs); `+inf` and a zero gradient where a chain
    /// diverged.
    pub(super) fn evaluate_with_gradient(
        &self,
        r: &Resolved,
        params: &[f64],
        vary: &[usize],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        use super::dual::Dual;
        use rayon::prelude::*;
        const NT: usize = 4;
        type D = Dual<NT>;
        let pop = ChainPopulation::from_rows(rows_of(params));
        let (_, codes) = chain::prepare(&pop, &self.proto)?;
        let stepping = chain::Stepping::Adaptive {
            rtol: self.proto.rtol,
            atol: self.proto.atol,
        };
        let nv = vary.len();
        let out: Vec<(f64, Vec<f64>)> = (0..pop.len())
            .into_par_iter()
            .map(|i| {
                let row = pop.params(i);
                let mut value = 0.0;
                let mut g = vec![0.0; nv];
                let groups: Vec<&[usize]> = if nv == 0 {
                    vec![&[]]
                } else {
                    vary.chunks(NT).collect()
                };
                let mut trace = chain::ForceTrace {
                    force: vec![],
                    peak: D::cst(0.0),
                    impulse: D::cst(0.0),
                    final_force: D::cst(0.0),
                };
                for (c, group) in groups.into_iter().enumerate() {
                    let mut rd = row.map(D::cst);
                    for (q, &k) in group.iter().enumerate() {
                        rd[k] = D::var(row[k], q);
                    }
                    let consts = chain::ChainConsts::<D>::from_row_t(&rd);
                    let run = chain::run_muscle_from(
                        &consts,
                        row,
                        &self.proto,
                        &codes,
                        stepping,
                        Some(&mut trace),
                    );
                    if run.status != Status::Ok {
                        return (f64::INFINITY, vec![0.0; nv]);
                    }
                    let o =
                        r.reduce_values(&trace.force, trace.peak, trace.impulse, trace.final_force);
                    value = o.re;
                    for q in 0..group.len() {
                        g[c * NT + q] = o.eps[q];
                    }
                }
                (value, g)
            })
            .collect();
        let mut values = Vec::with_capacity(out.len());
        let mut grads = Vec::with_capacity(out.len() * nv);
        for (v, g) in out {
            values.push(v);
            grads.extend(g);
        }
        Ok((values, grads))
    }
}

/// The full parameter rows of `params` (row-major, [`N_PARAMS`] per row).
fn rows_of(params: &[f64]) -> Vec<[f64; N_PARAMS]> {
    params
        .chunks_exact(N_PARAMS)
        .map(|c| {
            let mut row = [0.0; N_PARAMS];
            row.copy_from_slice(c);
            row
        })
        .collect()
}
