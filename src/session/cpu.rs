//! The CPU engine of a session: each candidate's time loop in precision `T`
//! (the same generic model code as `cpu-f64`/`cpu-f32`), its force samples
//! in a per-thread scratch buffer, reduced to the objective in the thread.

use super::objective::Resolved;
use crate::error::Result;
use crate::integrate::{run_muscle_with, PlanT, STATUS_OK};
use crate::model::{Model, MAX_PARAMS};
use crate::plan::Plan;
use crate::population::Population;
use crate::protocol::Protocol;
use crate::real::RealScalar;

/// Objective values of the candidates whose full parameter vectors are the
/// rows of `params` (row-major, `n_params` per row); `+inf` where a
/// candidate diverged.
pub(super) fn evaluate<T: RealScalar>(
    pop: &Population,
    proto: &Protocol,
    r: &Resolved,
    params: &[f64],
) -> Result<Vec<f64>> {
    let plan = Plan::new(pop, proto)?;
    Ok(crate::with_model!(plan.model, M => run::<T, M>(&plan, r, params)))
}

fn run<T: RealScalar, M: Model>(plan: &Plan, r: &Resolved, params: &[f64]) -> Vec<f64> {
    let pt = PlanT::<T>::new(plan);
    let np = plan.pop.params().len().max(1);
    let nrec = plan.n_records as usize;
    let b = params.len() / np;
    crate::par::par_map_init(b, &|| vec![T::zero(); nrec], &|traj, j| {
        // this candidate's parameters
        let mut p = [T::zero(); MAX_PARAMS];
        for k in 0..np {
            p[k] = T::c(params[j * np + k]);
        }
        let s = run_muscle_with::<T, M>(plan, &pt, 0, &p[..np], traj);
        if s.status != STATUS_OK {
            f64::INFINITY
        } else {
            r.reduce(traj, &s).f()
        }
    })
}
