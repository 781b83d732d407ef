"""Dumps MuJoCo's compiled actuator parameters for `hillbatch import --compiled`.

    python3 tools/mjcf_compiled.py MODEL.xml OUT.json
    python3 tools/mjcf_compiled.py --myoarm OUT.json    # MyoSuite's arm (tools/myoarm_model.py)

MJCF leaves two muscle quantities to MuJoCo's compiler: `lengthrange`
(computed by simulation when the XML does not give it) and `acc0` (the
actuator's acceleration at qpos0, which sets the force when `force < 0`:
F0 = scale / acc0). hillbatch has no skeleton, so it reads them from this
dump. The snippet is just:

    import json, mujoco
    m = mujoco.MjModel.from_xml_path("model.xml")
    json.dump({"actuators": [{
        "name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i),
        "dyntype": int(m.actuator_dyntype[i]), "gaintype": int(m.actuator_gaintype[i]),
        "biastype": int(m.actuator_biastype[i]),
        "gainprm": m.actuator_gainprm[i].tolist(), "biasprm": m.actuator_biasprm[i].tolist(),
        "dynprm": m.actuator_dynprm[i].tolist(), "lengthrange": m.actuator_lengthrange[i].tolist(),
        "acc0": float(m.actuator_acc0[i])} for i in range(m.nu)]}, open("out.json", "w"), indent=1)

Values are written with Python's repr (shortest round-trip), so they read
back bit for bit.
"""
import json
import sys

import mujoco


def dump(m):
    acts = []
    for i in range(m.nu):
        acts.append(
            {
                "name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i),
                "dyntype": int(m.actuator_dyntype[i]),
                "gaintype": int(m.actuator_gaintype[i]),
                "biastype": int(m.actuator_biastype[i]),
                "gainprm": m.actuator_gainprm[i].tolist(),
                "biasprm": m.actuator_biasprm[i].tolist(),
                "dynprm": m.actuator_dynprm[i].tolist(),
                "lengthrange": m.actuator_lengthrange[i].tolist(),
                "acc0": float(m.actuator_acc0[i]),
            }
        )
    return {"mujoco": mujoco.__version__, "actuators": acts}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    if sys.argv[1] == "--myoarm":
        import myoarm_model

        m = myoarm_model.load()
    else:
        m = mujoco.MjModel.from_xml_path(sys.argv[1])
    with open(sys.argv[2], "w") as f:
        json.dump(dump(m), f, indent=1)
        f.write("\n")
    print(f"wrote {sys.argv[2]}: {m.nu} actuators")


if __name__ == "__main__":
    main()
