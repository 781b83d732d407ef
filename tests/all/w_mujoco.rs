//! The `mujoco` model on workload W-mujoco against MuJoCo 4.0.1 itself:
//! `tests/data/w_mujoco_reference.csv` was written by MuJoCo's own
//! `mj_step` (tools/mujoco_w_mujoco.py), so it is the source's answer, not
//! ours.

use crate::common::*;
use hillbatch::{workload, Record};

fn reference() -> Vec<[f64; 5]> {
    include_str!("../data/w_mujoco_reference.csv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("time"))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

/// Normalised error of one sample: |got − want| / (unit + |want|), the unit
/// per quantity (length 0.3 m, velocity 1 m/s, activation 1, force 1000 N:
/// the size of each in this workload).
fn nerr(got: f64, want: f64, unit: f64) -> f64 {
    (got - want).abs() / (unit + want.abs())
}

/// Measured on commit 8669ae1 + issue31, AMD EPYC, gpu = Mesa llvmpipe: the
/// largest [`nerr`] per backend (cpu-f64, cpu-f32, gpu) of activation (every
/// step), of length, velocity, force while the mass moves smoothly
/// (t ≤ 0.15 s) and of the same after it settles (t ≥ 0.75 s). Limit:
/// `crate::parity::PARITY_FACTOR` (3) times each, at least 1e-15.
/// HILLBATCH_PARITY_MEASURE=1 prints the rows.
const MEASURED: &[(&str, [f64; 7])] = &[
    (
        "cpu-f64",
        [
            1.67e-16, 1.74e-16, 8.43e-15, 2.12e-15, 3.85e-9, 5.60e-7, 2.58e-8,
        ],
    ),
    (
        "cpu-f32",
        [
            3.66e-8, 4.13e-8, 7.61e-7, 4.15e-7, 3.77e-8, 1.62e-6, 2.44e-7,
        ],
    ),
    (
        "gpu",
        [
            3.66e-8, 4.13e-8, 8.53e-7, 4.11e-7, 3.53e-8, 1.89e-6, 2.63e-7,
        ],
    ),
];

/// Compared over the whole trajectory in activation; in length, velocity
/// and force over t ≤ 0.15 s and t ≥ 0.75 s, the window docs/models.md states:
/// between 0.2 and 0.3 s the mass chatters against the contracted muscle,
/// at the edge of the explicit step's stability, and round-off grows
/// 10^14-fold in MuJoCo and hillbatch alike, so no comparison is made there.
#[test]
fn w_mujoco_matches_mujoco_itself() {
    let want = reference();
    assert_eq!(want.len(), 1001);
    let (pop, mut proto) = workload::w_mujoco(2, 1000).unwrap();
    proto.record = Record {
        channels: ["length", "velocity", "activation", "force"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        every: 1,
    };
    let measuring = std::env::var("HILLBATCH_PARITY_MEASURE").as_deref() == Ok("1");
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        let lim: [f64; 7] = match MEASURED.iter().find(|(n, _)| *n == name) {
            Some((_, m)) if !measuring => m.map(|v| (3.0 * v).max(1e-15)),
            _ => [f64::INFINITY; 7],
        };
        let names = [
            "activation",
            "length [m] (t <= 0.15 s)",
            "velocity [m/s] (t <= 0.15 s)",
            "force [N] (t <= 0.15 s)",
            "length [m] (t >= 0.75 s)",
            "velocity [m/s] (t >= 0.75 s)",
            "force [N] (t >= 0.75 s)",
        ];
        let mut worst = [0.0f64; 7];
        let mut check = |q: usize, k: usize, g: f64, e: f64, unit: f64| {
            let n = nerr(g, e, unit);
            worst[q] = worst[q].max(n);
            assert!(
                n <= lim[q],
                "{name}: {} at t = {:.3} s (step {k}): hillbatch {g}, MuJoCo {e}: |diff| / ({unit} + |MuJoCo|) {n:e} > {:e} (3 x measured)",
                names[q],
                want[k][0],
                lim[q]
            );
        };
        for (k, w) in want.iter().enumerate() {
            assert!((t.times[k] - w[0]).abs() < 1e-9, "time of record {k}");
            check(0, k, t.get(2, k, 0), w[3], 1.0);
            let base = if w[0] <= 0.15 {
                1
            } else if w[0] >= 0.75 {
                4
            } else {
                continue;
            };
            check(base, k, t.get(0, k, 0), w[1], 0.3);
            check(base + 1, k, t.get(1, k, 0), w[2], 1.0);
            check(base + 2, k, t.get(3, k, 0), w[4], 1000.0);
        }
        println!(
            "    ({name:?}, [{}]),",
            worst
                .iter()
                .map(|v| format!("{v:.2e}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        assert!(
            measuring || MEASURED.iter().any(|(n, _)| *n == name),
            "{name}: no MEASURED row (add the line printed above)"
        );
    });
}
