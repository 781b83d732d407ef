//! The fixed benchmark workloads of `docs/workloads.md`.

use crate::error::Result;
use crate::model::ModelId;
use crate::paths::{Path, PathSet};
use crate::population::Population;
use crate::protocol::{Integrator, Protocol, Record};
use rand::{Rng, SeedableRng};

/// The frame every workload shares: `steps` steps of 1 ms, summaries only.
fn ms_protocol(
    steps: u32,
    (substeps, integrator): (Option<u32>, Integrator),
    length: PathSet,
    drive: PathSet,
    load: Option<crate::protocol::LoadSet>,
) -> Protocol {
    Protocol {
        duration: steps as f64 * 1e-3,
        dt: 1e-3,
        substeps,
        integrator,
        length,
        drive,
        record: Record {
            channels: vec![],
            every: 1,
        },
        load,
    }
}

/// A drive of 0, 1 on `[t_on, t_off)` \[s\], then 0 again.
fn unit_pulse(t_on: f64, t_off: f64) -> PathSet {
    PathSet::Shared(Path::Pulse {
        low: 0.0,
        high: 1.0,
        t_on,
        t_off,
    })
}

/// A load of `mass` \[kg\] from `x0` \[m\] at rest under `gravity` \[m/s²\],
/// with a spring of `stiffness` \[N/m\] towards `rest` \[m\] and `damping`
/// \[N s/m\]; no external force.
fn load(
    mass: f64,
    x0: f64,
    gravity: f64,
    (stiffness, rest, damping): (f64, f64, f64),
) -> crate::protocol::Load {
    crate::protocol::Load {
        mass,
        x0,
        v0: 0.0,
        force: 0.0,
        force_after: None,
        t_step: 0.0,
        gravity,
        stiffness,
        rest,
        damping,
    }
}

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
    let proto = ms_protocol(
        steps,
        (None, Integrator::Rk4),
        PathSet::PerMuscle(lengths),
        unit_pulse(0.1, 0.3),
        None,
    );
    Ok((pop, proto))
}

/// W-mujoco: MuJoCo's muscle on a sprung mass, the work MuJoCo does in the
/// comparison runs. Each of `n` identical muscles (force 1000 N, length range
/// 0.25–0.35 m, MJCF defaults otherwise) drives a 1 kg point mass on a line:
/// spring 1e4 N/m towards 0.4 m, damping 100 N s/m, from 0.3 m at rest, no
/// gravity. Control 1 for steps 100–599, else 0; semi-implicit Euler at
/// 1 ms, `steps` steps (1000 in docs/workloads.md §W-mujoco).
pub fn w_mujoco(n: usize, steps: u32) -> Result<(Population, Protocol)> {
    let pop = Population::builder(ModelId::Mujoco, n)
        .set("F0", 1000.0)
        .set("lengthrange_lo", 0.25)
        .set("lengthrange_span", 0.1)
        .build()?;
    let proto = ms_protocol(
        steps,
        (Some(1), Integrator::SemiImplicitEuler),
        PathSet::Shared(Path::Constant { value: 0.3 }),
        unit_pulse(0.1, 0.6),
        Some(crate::protocol::LoadSet::Shared(load(
            1.0,
            0.3,
            0.0,
            (1.0e4, 0.4, 100.0),
        ))),
    );
    Ok((pop, proto))
}

/// W-lifemod-pid: the LifeMOD closed-loop muscle needs a load, so W1's
/// isometric lengths do not apply. `n` muscles of the model's defaults, each
/// parameter uniform within ±20 % (seeded), each holding a 5 kg mass under
/// gravity (9.81 m/s², stretching) from its reference length `l_ref`; the
/// target length (the drive path) steps from `l_ref` to `0.97 l_ref` at
/// 0.1 s. RK4 at 1 ms, `steps` steps, summaries only.
pub fn w_lifemod_pid(n: usize, steps: u32, seed: u64) -> Result<(Population, Protocol)> {
    let pop = Population::builder(ModelId::LifemodPid, n)
        .spread(0.2, seed)
        .build()?;
    let lref = pop.reference_lengths();
    let loads = (0..n)
        .map(|i| load(5.0, lref[i], 9.81, (0.0, 0.0, 0.0)))
        .collect();
    let drive = (0..n)
        .map(|i| Path::Step {
            before: lref[i],
            after: 0.97 * lref[i],
            t0: 0.1,
        })
        .collect();
    let proto = ms_protocol(
        steps,
        (None, Integrator::Rk4),
        PathSet::Shared(Path::Constant { value: 0.1 }),
        PathSet::PerMuscle(drive),
        Some(crate::protocol::LoadSet::PerMuscle(loads)),
    );
    Ok((pop, proto))
}

/// The default workload of a model for `hillbatch bench`: W-mujoco for
/// `mujoco`, W-lifemod-pid for `lifemod-pid`, W1 for every other model.
/// Returns its name too.
pub fn default_for(
    model: ModelId,
    n: usize,
    steps: u32,
    seed: u64,
) -> Result<(&'static str, Population, Protocol)> {
    if model == ModelId::Mujoco {
        let (p, q) = w_mujoco(n, steps)?;
        Ok(("W-mujoco", p, q))
    } else if model == ModelId::LifemodPid {
        let (p, q) = w_lifemod_pid(n, steps, seed)?;
        Ok(("W-lifemod-pid", p, q))
    } else {
        let (p, q) = w1(model, n, steps, seed)?;
        Ok(("W1", p, q))
    }
}
