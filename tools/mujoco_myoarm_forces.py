"""MuJoCo reference forces of MyoSuite's arm (myosuite==3.0.0, mujoco) for
tests/all/mjcf.rs.

    python3 tools/mujoco_myoarm_forces.py    # from the repository root

Writes into tests/data/myoarm/:
- myoarm_assets.xml: a copy of MyoSuite's `envs/myo/assets/arm/assets/myoarm_assets.xml`
  (Apache-2.0; defaults, tendons and the 63 muscle actuators), what hillbatch imports;
- compiled.json: MuJoCo's compiled actuator parameters (tools/mjcf_compiled.py);
- forces.csv: for each actuator at 24 states, the actuator length, velocity and
  activation MuJoCo computed and MuJoCo's `actuator_force` (mj_forward; negative
  = pulling). States: seeded random qpos within the joint ranges, qvel ~ N(0, 1)
  rad/s, act ~ U(0, 1), plus lengths forced across and beyond each lengthrange
  by evaluating MuJoCo's own mju_muscleGain/mju_muscleBias (the functions
  mj_forward calls) at those lengths.
"""
import csv
import os
import shutil
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import mjcf_compiled  # noqa: E402
import myoarm_model  # noqa: E402

OUT = os.path.join("tests", "data", "myoarm")


def main():
    os.makedirs(OUT, exist_ok=True)
    shutil.copyfile(myoarm_model.ASSETS, os.path.join(OUT, "myoarm_assets.xml"))
    m = myoarm_model.load()
    d = mujoco.MjData(m)
    import json

    with open(os.path.join(OUT, "compiled.json"), "w") as f:
        json.dump(mjcf_compiled.dump(m), f, indent=1)
        f.write("\n")
    assert not m.actuator_forcelimited.any()
    rng = np.random.default_rng(13)
    rows = []
    lo = np.where(m.jnt_limited, m.jnt_range[:, 0], -0.5)
    hi = np.where(m.jnt_limited, m.jnt_range[:, 1], 0.5)
    for k in range(16):
        d.qpos[:] = m.qpos0
        for j in range(m.njnt):
            if m.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                d.qpos[m.jnt_qposadr[j]] = rng.uniform(lo[j], hi[j])
        d.qvel[:] = rng.normal(0.0, 1.0, m.nv)
        d.act[:] = rng.uniform(0.0, 1.0, m.na)
        mujoco.mj_forward(m, d)
        for i in range(m.nu):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
            a = d.act[m.actuator_actadr[i]]
            rows.append((name, "mj_forward", d.actuator_length[i], d.actuator_velocity[i], a, d.actuator_force[i]))
    # lengths across and beyond the length range, through MuJoCo's functions
    for i in range(m.nu):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
        lr = m.actuator_lengthrange[i]
        for s in np.linspace(-0.6, 1.6, 8):
            length = lr[0] + s * (lr[1] - lr[0])
            vel = rng.normal(0.0, 0.5)
            a = rng.uniform(0.0, 1.0)
            gain = mujoco.mju_muscleGain(length, vel, lr.copy(), m.actuator_acc0[i], m.actuator_gainprm[i][:9].copy())
            bias = mujoco.mju_muscleBias(length, lr.copy(), m.actuator_acc0[i], m.actuator_biasprm[i][:9].copy())
            rows.append((name, "mju_muscleGain", length, vel, a, gain * a + bias))
    with open(os.path.join(OUT, "forces.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["name", "source", "length_m", "velocity_m_per_s", "act", "mujoco_force_N"])
        for r in rows:
            w.writerow([r[0], r[1]] + [repr(float(x)) for x in r[2:]])
    print(f"wrote {OUT}/forces.csv ({len(rows)} rows), compiled.json, myoarm_assets.xml (mujoco {mujoco.__version__})")


if __name__ == "__main__":
    main()
