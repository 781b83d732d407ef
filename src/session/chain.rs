//! The `gunther2012-chain` engine of a session: each call runs the batch of
//! candidate chains through [`crate::chain::run_on`] (the chain's own time
//! loops: adaptive ROS2 in f64 on `cpu-f64`, fixed-step ROS2 in f32 on
//! `cpu-f32` and the GPU), recording the force at the fixed end `f_fixed`
//! \[N\] at every output step, and reduces each candidate's samples and
//! summaries to its objective on the CPU.
//!
//! The objective's "force" is the chain's `f_fixed` (its summaries
//! `peak_force`, `impulse`, `final_force` are taken of it, as in a chain
//! run). No gradients: the adaptive reference is not differentiated.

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
        let rows: Vec<[f64; N_PARAMS]> = params
            .chunks_exact(N_PARAMS)
            .map(|c| {
                let mut row = [0.0; N_PARAMS];
                row.copy_from_slice(c);
                row
            })
            .collect();
        let pop = ChainPopulation::from_rows(rows);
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
}
