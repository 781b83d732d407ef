//! No f32 stall (issue 10, item 3): in every model with activation
//! dynamics, the activation that cpu-f32 and the GPU compute stays within
//! 1e-6 of cpu-f64's at 1, 4, 16, 64 and 256 substeps, over a whole
//! tetanus (excitation 1 for 0.1 <= t < 0.6 s, then rest, t <= 1 s).
//!
//! Without the compensated state update (`compensated_add` in
//! src/integrate.rs and shaders/integrate.wgsl) an activation approaching 1
//! stops once `(1 − a) h/τ` falls below half the f32 spacing near 1, and
//! more substeps stop it earlier: degroote2016 rigid reached 0.99977 at 256
//! substeps instead of 0.99999996.

use crate::common::*;
use hillbatch::backend::cpu::CpuBackend;
use hillbatch::{ModelId, Path, Population, Protocol, Record, Results, Status};

/// Models whose drive is an excitation filtered by activation dynamics.
const MODELS: [ModelId; 6] = [
    ModelId::Martins1998,
    ModelId::DeGroote2016,
    ModelId::Thelen2003,
    ModelId::Mujoco,
    ModelId::Haeufle2014,
    ModelId::Millard2012,
];
const SUBSTEPS: [u32; 5] = [1, 4, 16, 64, 256];
/// The bound docs/architecture.md states (issue 10). Measured on AMD EPYC at 907e87c: worst
/// 3.9e-7 (haeufle2014, cpu-f32, 1 substep; the others 6e-8 to 8e-8), so
/// 1e-6 is 2.6x it.
const TOL: f64 = 1e-6;

fn population(model: ModelId, rigid: bool) -> Population {
    let mut b = Population::builder(model, 1);
    if rigid {
        b = b.set("rigid_tendon", 1.0);
    }
    b.build().unwrap()
}

fn protocol(pop: &Population, substeps: u32) -> Protocol {
    let mut p = Protocol::new(
        1.0,
        1e-3,
        Path::Constant {
            value: pop.reference_lengths()[0],
        },
        Path::Pulse {
            low: 0.0,
            high: 1.0,
            t_on: 0.1,
            t_off: 0.6,
        },
    );
    p.substeps = Some(substeps);
    p.record = Record {
        channels: vec!["activation".into()],
        every: 1,
    };
    p
}

fn activation(r: &Results) -> Vec<f64> {
    let t = r.trajectories.as_ref().unwrap();
    (0..t.times.len()).map(|k| t.get(0, k, 0)).collect()
}

fn check(label: &str, pop: &Population) {
    for sub in SUBSTEPS {
        let proto = protocol(pop, sub);
        let r64 = CpuBackend::<f64>::new().run(pop, &proto).unwrap();
        assert_eq!(
            r64.status[0],
            Status::Ok,
            "{label} cpu-f64 at {sub} substeps"
        );
        let want = activation(&r64);
        each_backend(|name, b| {
            if name == "cpu-f64" {
                return;
            }
            let r = b.run(pop, &proto).unwrap();
            assert_eq!(r.status[0], Status::Ok, "{label} {name} at {sub} substeps");
            let got = activation(&r);
            let (k, d) = got
                .iter()
                .zip(&want)
                .map(|(g, w)| (g - w).abs())
                .enumerate()
                .fold((0, 0.0), |m, (k, d)| if d > m.1 { (k, d) } else { m });
            assert!(
                d <= TOL,
                "{label} {name} at {sub} substeps: activation at record {k} (t = {} s) is {}, cpu-f64 {}: |da| = {d:.3e} > {TOL:e}",
                k as f64 * 1e-3,
                got[k],
                want[k]
            );
            // a(0.6 s), the end of the rise, where the stall showed
            println!(
                "{label} {name} {sub} substeps: max |da| {d:.2e}; a(0.6) = {} (f64 {})",
                got[600], want[600]
            );
        });
    }
}

use hillbatch::backend::Backend;

#[test]
fn activation_does_not_stall_in_f32() {
    for m in MODELS {
        check(m.id(), &population(m, false));
    }
}

#[test]
fn degroote2016_rigid_activation_does_not_stall_in_f32() {
    check(
        "degroote2016 rigid",
        &population(ModelId::DeGroote2016, true),
    );
}

#[test]
fn millard2012_rigid_activation_does_not_stall_in_f32() {
    check("millard2012 rigid", &population(ModelId::Millard2012, true));
}
