//! Forward-mode gradients on `cpu-f64`: every model's generic code run on
//! [`Dual<4>`](super::dual::Dual), four varied parameters per pass.
//!
//! Iterative initial solves (the bisections of the initial equilibria) do
//! not carry the derivative through their comparisons: each model hands
//! its root to [`Real::implicit`](crate::real::Real::implicit) with its
//! residual, and the dual numbers give the root the tangents of the
//! implicit function theorem, as the GPU's forward mode does
//! ([`crate::trace::forward`]); the rest is exact dual arithmetic.

use super::dual::Dual;
use super::objective::Resolved;
use crate::error::Result;
use crate::integrate::{run_muscle_with, PlanT, STATUS_OK};
use crate::model::{Model, MAX_PARAMS};
use crate::plan::Plan;
use crate::population::Population;
use crate::protocol::Protocol;

/// Tangent directions per pass.
const N: usize = 4;
type D = Dual<N>;

/// `(values, grads)`: objective values and gradients (row-major
/// `batch × vary`) of the candidates in `params` (row-major full vectors).
pub(super) fn evaluate(
    pop: &Population,
    proto: &Protocol,
    r: &Resolved,
    params: &[f64],
    vary: &[usize],
) -> Result<(Vec<f64>, Vec<f64>)> {
    let plan = Plan::new(pop, proto)?;
    Ok(crate::with_model!(plan.model, M => run::<M>(&plan, r, params, vary)))
}

fn run<M: Model>(
    plan: &Plan,
    r: &Resolved,
    params: &[f64],
    vary: &[usize],
) -> (Vec<f64>, Vec<f64>) {
    let pt = PlanT::<D>::new(plan);
    let np = plan.pop.params().len().max(1);
    let nv = vary.len();
    let nrec = plan.n_records as usize;
    let b = params.len() / np;
    let rows: Vec<(f64, Vec<f64>)> =
        crate::par::par_map_init(b, &|| vec![D::cst(0.0); nrec], &|traj: &mut Vec<D>, j| {
            let row = &params[j * np..(j + 1) * np];
            let mut value = 0.0;
            let mut g = vec![0.0; nv];
            // one pass per group of up to four varied parameters
            let groups: Vec<&[usize]> = if nv == 0 {
                vec![&[]]
            } else {
                vary.chunks(N).collect()
            };
            for (c, group) in groups.into_iter().enumerate() {
                let mut p = [D::cst(0.0); MAX_PARAMS];
                for k in 0..np {
                    p[k] = D::cst(row[k]);
                }
                for (q, &k) in group.iter().enumerate() {
                    p[k] = D::var(row[k], q);
                }
                let s = run_muscle_with::<D, M>(plan, &pt, 0, &p[..np], traj);
                if s.status != STATUS_OK {
                    return (f64::INFINITY, vec![0.0; nv]);
                }
                let o = r.reduce(traj, &s);
                value = o.re;
                for (q, _) in group.iter().enumerate() {
                    g[c * N + q] = o.eps[q];
                }
            }
            (value, g)
        });
    let mut values = Vec::with_capacity(b);
    let mut grads = Vec::with_capacity(b * nv);
    for (v, g) in rows {
        values.push(v);
        grads.extend(g);
    }
    (values, grads)
}
