<mujoco model="MyoArm_v0.01">
<!-- The defaults, tendons and muscle actuators of MyoSuite's arm
     (myosuite==3.0.0, envs/myo/assets/arm/myoarm.xml includes
     assets/myoarm_assets.xml, copied here unchanged by
     tools/mujoco_myoarm_forces.py; Apache-2.0, credits inside). The skeleton
     (assets/myoarm_body.xml) and scene are left out: hillbatch reads only
     defaults and actuators. -->
    <include file="myoarm_assets.xml"/>
</mujoco>
