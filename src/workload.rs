//! The fixed benchmark workloads of `WORKLOADS.md`.

use crate::error::Result;
use crate::model::ModelId;
use crate::paths::{Path, PathSet};
use crate::population::Population;
use crate::protocol::{Integrator, Protocol, Record};
use rand::{Rng, SeedableRng};

/// W1: `n` muscles of the model's defaults, each parameter uniform within
/// ±20 % (seeded), isometric at a length uniform in [0.9, 1.1] × the model's
/// reference length, drive 0 → 1 on [0.1 s, 0.3 s) → 0, `steps` steps of
/// 1 ms (1 s at 1000 steps), summaries only.
pub fn w1(model: ModelId, n: usize, steps: u32, seed: u64) -> Result<(Population, Protocol)> {
    let pop = Population::builder(model, n).spread(0.2, seed).build()?;
    let lref = pop.reference_lengths();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let lengths: Vec<Path> = (0..n)
        .map(|i| Path::Constant {
            value: lref[i] * (0.9 + 0.2 * rng.random::<f64>()),
        })
        .collect();
    let proto = Protocol {
        duration: steps as f64 * 1e-3,
        dt: 1e-3,
        substeps: None,
        integrator: Integrator::Rk4,
        length: PathSet::PerMuscle(lengths),
        drive: PathSet::Shared(Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.1,
            t_off: 0.3,
        }),
        record: Record {
            channels: vec![],
            every: 1,
        },
        load: None,
    };
    Ok((pop, proto))
}
