"""Loads MyoSuite's arm (myosuite==3.0.0, `envs/myo/assets/arm/`) into MuJoCo.

MyoSuite's own `myoarm.xml` includes `../myo_sim/scene/...`, which MyoSuite
resolves at run time; this helper compiles the same two model files
(`assets/myoarm_assets.xml`: defaults, tendons, the 63 muscle actuators;
`assets/myoarm_body.xml`: the skeleton) through a small wrapper in a temporary
directory laid out so that their relative mesh paths resolve to the `myo_sim`
package's meshes. Used by tools/mjcf_compiled.py and tools/mujoco_myoarm_forces.py.
"""
import os
import tempfile

import mujoco
import myo_sim
import myosuite

ARM = os.path.join(os.path.dirname(myosuite.__file__), "envs", "myo", "assets", "arm")
ASSETS = os.path.join(ARM, "assets", "myoarm_assets.xml")

WRAPPER = """<mujoco model="MyoArm_v0.01">
    <include file="assets/myoarm_assets.xml"/>
    <worldbody>
        <body name="full_body" pos="-.025 0.1 1.40">
            <include file="assets/myoarm_body.xml"/>
        </body>
    </worldbody>
</mujoco>
"""


def load():
    """The compiled MyoSuite arm model (mujoco.MjModel)."""
    t = tempfile.mkdtemp(prefix="myoarm_")
    root = os.path.join(t, "root")
    os.makedirs(os.path.join(root, "arm"))
    os.symlink(os.path.join(ARM, "assets"), os.path.join(root, "arm", "assets"))
    os.symlink(os.path.join(os.path.dirname(myo_sim.__file__), "models"), os.path.join(t, "myo_sim"))
    p = os.path.join(root, "arm", "wrapper.xml")
    with open(p, "w") as f:
        f.write(WRAPPER)
    return mujoco.MjModel.from_xml_path(p)


if __name__ == "__main__":
    m = load()
    print("nu", m.nu)
