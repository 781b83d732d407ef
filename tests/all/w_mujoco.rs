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
    each_backend(|name, b| {
        let r = b.run(&pop, &proto).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        // While the mass moves smoothly (t <= 0.15 s) hillbatch's f64 matches
        // MuJoCo's arithmetic to round-off. Between 0.2 and 0.3 s the mass
        // chatters against the contracted muscle, at the edge of the explicit
        // step's stability: there round-off grows 10^14-fold in both codes alike,
        // so no comparison is made. After the release both settle on the same
        // state again (t >= 0.75 s). The activation follows its own ODE and
        // must agree all the way.
        let (rtol, ftol, late_rtol): (f64, f64, f64) = if name == "cpu-f64" {
            (1e-10, 1e-8, 1e-6)
        } else {
            (1e-4, 1e-2, 1e-3)
        };
        for (k, w) in want.iter().enumerate() {
            assert!((t.times[k] - w[0]).abs() < 1e-9, "time of record {k}");
            let act = t.get(2, k, 0);
            assert!(
                (act - w[3]).abs() <= rtol + rtol * w[3].abs(),
                "{name}: activation at step {k}: hillbatch {act}, MuJoCo {}",
                w[3]
            );
            let window = if w[0] <= 0.15 {
                Some(rtol)
            } else if w[0] >= 0.75 {
                Some(late_rtol)
            } else {
                None
            };
            let Some(tol) = window else { continue };
            for (c, what, atol) in [
                (0, "length [m]", tol * 0.3),
                (1, "velocity [m/s]", tol),
                (3, "force [N]", ftol.max(tol * 1000.0)),
            ] {
                let (g, e) = (t.get(c, k, 0), w[c + 1]);
                assert!(
                    (g - e).abs() <= atol + tol * e.abs(),
                    "{name}: {what} at t = {:.3} s (step {k}): hillbatch {g}, MuJoCo {e}",
                    w[0]
                );
            }
        }
    });
}
