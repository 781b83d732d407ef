#!/usr/bin/env python3
"""OpenSim 4.6 reference trajectories of single muscles (issue 10).

Writes tests/data/opensim/ in the format the Rust tests read
(tests/all/opensim_reference.rs, tests/all/millard2012.rs):

  cases.json         the list of cases: class, every property set explicitly,
                     protocol, integrator, file name;
  <case>.csv         time,excitation,mt_length,mt_speed,activation,fiber_length,
                     pennation_angle,fiber_velocity,tendon_force every 1 ms;
  curves_<class>.csv curve,x,value,derivative,params from OpenSim's own curve
                     functions (DeGrooteFregly2016Muscle, Millard2012's curve
                     objects; Thelen2003Muscle sampled through its states);
                     params is "default" or "custom" (Millard only), the
                     custom values in curve_params.json; NaN where OpenSim
                     has no derivative.

Protocol (issue 10): max_isometric_force 1000 N, optimal_fiber_length 0.1 m,
tendon_slack_length 0.2 m; the musculotendon length is held at 0.3 m
("iso") or follows 0.3 + 0.02 sin(2 pi 2 t) m ("sine"); excitation 1 for
0.1 <= t < 0.6 s, else the pulse's "rest" value (0, except 0.01 for
DeGrooteFregly2016Muscle: see DEGROOTE_REST); t in [0, 1] s;
RungeKuttaMerson, accuracy 1e-9, maximum step 1 ms.
Every case starts at rest: default_activation 0.01 (OpenSim's
minimum_activation of Thelen and Millard; DeGroote has no floor, its
activation decays below it), fiber at OpenSim's equilibrium
(Model.equilibrateMuscles).

The rig: a body on a slider joint whose coordinate is prescribed
(Coordinate.setPrescribedFunction), the muscle's path from the ground origin
to the body origin, so the musculotendon length is the coordinate; gravity off.
The excitation comes from a PrescribedController with a Constant function.
The pulse's two discontinuities are not left to the error control: the run
is split at t = 0.1 and 0.6 s, and at each split the controller's value is
changed and the integration restarts from the state reached (a new Manager),
so every integrator step sees a smooth right-hand side.

Usage: pip install opensim==4.6; python3 tools/opensim_reference.py [outdir]
"""
import json
import math
import os
import sys

import opensim as osim

T_END = 1.0
DT_OUT = 1.0e-3
ON, OFF = 0.1, 0.6
ACCURACY = 1.0e-9
MT_LENGTH = 0.3
SINE_AMPLITUDE = 0.02
SINE_FREQUENCY = 2.0
REST_ACTIVATION = 0.01

BASE = {
    "max_isometric_force": 1000.0,
    "optimal_fiber_length": 0.1,
    "tendon_slack_length": 0.2,
    "default_activation": REST_ACTIVATION,
}

# DeGrooteFregly2016Muscle has no minimum activation: at excitation 0 its
# activation decays towards 0 (time constant about 14 ms at the default
# activation_dynamics_smoothing 0.1), and its explicit tendon dynamics is
# stiff like 1/a, so RungeKuttaMerson's step shrinks like a: from a = 1e-5
# on, each further decade costs ten times the run time (a(1 s) ~ 1e-12 would
# never finish). Its cases therefore rest at excitation 0.01 (hillbatch's
# default a_min floors the excitation at 0.01 too), written as the pulse's
# "rest" value; one more case, degroote2016_zero_rest_iso, rests at 0 and
# ends at 0.75 s, where a is about 4e-5 (the low-activation regime of issue
# 10, item 4).
DEGROOTE_REST = 0.01

# (case stem, OpenSim class, the case's own properties, resting excitation,
#  kinds, t_end)
CASES = [
    ("thelen2003", "Thelen2003Muscle", {}, 0.0, ("iso", "sine"), T_END),
    ("thelen2003_pennated", "Thelen2003Muscle", {"pennation_angle_at_optimal": 0.2}, 0.0,
     ("iso", "sine"), T_END),
    ("degroote2016", "DeGrooteFregly2016Muscle", {}, DEGROOTE_REST, ("iso", "sine"), T_END),
    ("degroote2016_rigid", "DeGrooteFregly2016Muscle", {"ignore_tendon_compliance": True},
     DEGROOTE_REST, ("iso", "sine"), T_END),
    ("degroote2016_pennated", "DeGrooteFregly2016Muscle",
     {"pennation_angle_at_optimal": 0.2}, DEGROOTE_REST, ("iso", "sine"), T_END),
    ("degroote2016_zero_rest", "DeGrooteFregly2016Muscle", {}, 0.0, ("iso",), 0.75),
    ("millard2012_damped", "Millard2012EquilibriumMuscle", {"fiber_damping": 0.1}, 0.0,
     ("iso", "sine"), T_END),
    ("millard2012_undamped", "Millard2012EquilibriumMuscle", {"fiber_damping": 0.0}, 0.0,
     ("iso", "sine"), T_END),
    ("millard2012_rigid", "Millard2012EquilibriumMuscle", {"ignore_tendon_compliance": True},
     0.0, ("iso", "sine"), T_END),
    ("millard2012_damped_pennated", "Millard2012EquilibriumMuscle",
     {"fiber_damping": 0.1, "pennation_angle_at_optimal": 0.2}, 0.0, ("iso", "sine"), T_END),
]

COLUMNS = [
    "time",
    "excitation",
    "mt_length",
    "mt_speed",
    "activation",
    "fiber_length",
    "pennation_angle",
    "fiber_velocity",
    "tendon_force",
]


def protocol(kind, rest=0.0, t_end=T_END):
    if kind == "iso":
        mt = {"kind": "constant", "value": MT_LENGTH}
    else:
        mt = {
            "kind": "sine",
            "mean": MT_LENGTH,
            "amplitude": SINE_AMPLITUDE,
            "frequency_hz": SINE_FREQUENCY,
        }
    return {
        "t_end": t_end,
        "mt_length": mt,
        "excitation": {"kind": "pulse", "on": ON, "off": OFF, "value": 1.0, "rest": rest},
    }


def make_muscle(cls, props):
    muscle = getattr(osim, cls)()
    muscle.setName("muscle")
    for name, value in props.items():
        prop = muscle.updPropertyByName(name)
        if isinstance(value, bool):
            osim.PropertyHelper.setValueBool(value, prop)
        else:
            osim.PropertyHelper.setValueDouble(float(value), prop)
    return muscle


def excitation_at(t, rest):
    return 1.0 if ON <= t < OFF else rest


def build(cls, props, mt, u):
    """The rig with the muscle at constant excitation u."""
    model = osim.Model()
    model.setName("opensim_reference")
    model.setGravity(osim.Vec3(0, 0, 0))
    body = osim.Body("body", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), body)
    model.addJoint(joint)
    coord = joint.updCoordinate()
    coord.setName("x")
    coord.setRangeMin(-10.0)
    coord.setRangeMax(10.0)
    if mt["kind"] == "constant":
        func = osim.Constant(mt["value"])
        coord.setDefaultValue(mt["value"])
    else:
        omega = 2.0 * math.pi * mt["frequency_hz"]
        func = osim.Sine(mt["amplitude"], omega, 0.0, mt["mean"])
        coord.setDefaultValue(mt["mean"])
        coord.setDefaultSpeedValue(mt["amplitude"] * omega)
    coord.setPrescribedFunction(func)
    coord.setDefaultIsPrescribed(True)
    muscle = make_muscle(cls, props)
    muscle.addNewPathPoint("origin", model.getGround(), osim.Vec3(0, 0, 0))
    muscle.addNewPathPoint("insertion", body, osim.Vec3(0, 0, 0))
    model.addForce(muscle)
    ctrl = osim.PrescribedController()
    ctrl.setName("excitation")
    ctrl.addActuator(muscle)
    ctrl.prescribeControlForActuator("muscle", osim.Constant(u))
    model.addController(ctrl)
    state = model.initSystem()
    return model, state


def row(model, state):
    muscle = osim.Muscle.safeDownCast(model.getForceSet().get("muscle"))
    model.realizeDynamics(state)
    vals = [
        state.getTime(),
        muscle.getExcitation(state),
        muscle.getLength(state),
        muscle.getLengtheningSpeed(state),
        muscle.getActivation(state),
        muscle.getFiberLength(state),
        muscle.getPennationAngle(state),
        muscle.getFiberVelocity(state),
        muscle.getActuation(state),
    ]
    return vals


def simulate(cls, props, mt, rest=0.0, t_end=T_END):
    """Rows every DT_OUT from 0 to t_end; the run split at the pulse edges."""
    n_out = int(round(t_end / DT_OUT))
    times = [i * DT_OUT for i in range(n_out + 1)]
    edges = [0.0, ON, OFF, t_end]
    rows = []
    y = None
    for seg in range(3):
        t0, t1 = edges[seg], edges[seg + 1]
        model, state = build(cls, props, mt, excitation_at(t0, rest))
        if y is None:
            model.equilibrateMuscles(state)
        else:
            state.setTime(t0)
            state.setY(y)
            model.assemble(state)
        manager = osim.Manager(model)
        manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
        manager.setIntegratorAccuracy(ACCURACY)
        manager.setIntegratorMaximumStepSize(DT_OUT)
        manager.initialize(state)
        seg_times = [t for t in times if t0 - 1e-12 <= t < t1 - 1e-12]
        if seg == 2:
            seg_times.append(t_end)
        for t in seg_times:
            if t > state.getTime() + 1e-12:
                state = manager.integrate(t)
            rows.append(row(model, state))
        if seg < 2:
            state = manager.integrate(t1)
            y = osim.Vector(state.getY())
    assert len(rows) == n_out + 1, len(rows)
    return rows


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "NaN"
    return "%.10g" % float(v)


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(x if isinstance(x, str) else fmt(x) for x in r) + "\n")


def main(outdir="tests/data/opensim"):
    os.makedirs(outdir, exist_ok=True)
    cases = []
    for stem, cls, own, rest, kinds, t_end in CASES:
        props = dict(BASE)
        props.update(own)
        for kind in kinds:
            name = f"{stem}_{kind}"
            proto = protocol(kind, rest, t_end)
            rows = simulate(cls, props, proto["mt_length"], rest, t_end)
            write_csv(os.path.join(outdir, name + ".csv"), COLUMNS, rows)
            peak = max(abs(r[8]) for r in rows)
            print(f"{name}: {len(rows)} rows, peak force {peak:.6f} N, "
                  f"final a {rows[-1][4]:.6g}, final force {rows[-1][8]:.6f} N", flush=True)
            cases.append(
                {
                    "case": name,
                    "class": cls,
                    "properties": props,
                    "protocol": proto,
                    "integrator": "RungeKuttaMerson",
                    "accuracy": ACCURACY,
                    "file": name + ".csv",
                }
            )
    with open(os.path.join(outdir, "cases.json"), "w") as f:
        json.dump(cases, f, indent=1)
        f.write("\n")
    write_curves(outdir)


def linspace(lo, hi, n):
    return [lo + (hi - lo) * i / (n - 1) for i in range(n)]


N_CURVE = 161
NAN = float("nan")

# One non-default parameter set for Millard's curve objects (the `params`
# column says "custom"; the values are written to curve_params.json).
MILLARD_CUSTOM = {
    "ActiveForceLengthCurve": {
        "min_norm_active_fiber_length": 0.5,
        "transition_norm_fiber_length": 0.8,
        "max_norm_active_fiber_length": 1.7,
        "shallow_ascending_slope": 0.7,
        "minimum_value": 0.05,
    },
    "ForceVelocityCurve": {
        "concentric_slope_at_vmax": 0.05,
        "concentric_slope_near_vmax": 0.2,
        "isometric_slope": 4.0,
        "eccentric_slope_at_vmax": 0.05,
        "eccentric_slope_near_vmax": 0.1,
        "max_eccentric_velocity_force_multiplier": 1.6,
        "concentric_curviness": 0.5,
        "eccentric_curviness": 0.8,
    },
    "FiberForceLengthCurve": {
        "strain_at_zero_force": 0.05,
        "strain_at_one_norm_force": 0.6,
        "stiffness_at_low_force": 0.3,
        "stiffness_at_one_norm_force": 4.0,
        "curviness": 0.6,
    },
    "TendonForceLengthCurve": {
        "strain_at_one_norm_force": 0.04,
        "stiffness_at_one_norm_force": 40.0,
        "norm_force_at_toe_end": 0.6,
        "curviness": 0.4,
    },
}


def set_props(obj, props):
    for name, value in props.items():
        prop = obj.updPropertyByName(name)
        if prop.size() == 0:  # an optional property left unset
            osim.PropertyHelper.appendValueDouble(float(value), prop)
        else:
            osim.PropertyHelper.setValueDouble(float(value), prop)


def millard_curves(params):
    """Millard2012EquilibriumMuscle's own curve objects (as the muscle holds
    them after finalizeFromProperties), with the parameter set `params`."""
    rows = []
    muscle = osim.Millard2012EquilibriumMuscle()
    if params == "custom":
        for cls, props in MILLARD_CUSTOM.items():
            set_props(muscle.updPropertyByName(cls).updValueAsObject(), props)
    muscle.finalizeFromProperties()
    afl = muscle.getActiveForceLengthCurve()
    fv = muscle.getForceVelocityCurve()
    ffl = muscle.getFiberForceLengthCurve()
    tfl = muscle.getTendonForceLengthCurve()
    # the inverse as Millard2012EquilibriumMuscle::extendFinalizeFromProperties
    # builds it: the FV's parameters, end slopes half the near-vmax slopes
    fvi = osim.ForceVelocityInverseCurve(
        0.5 * fv.getConcentricSlopeNearVmax(),
        fv.getConcentricSlopeNearVmax(),
        fv.getIsometricSlope(),
        0.5 * fv.getEccentricSlopeNearVmax(),
        fv.getEccentricSlopeNearVmax(),
        fv.getMaxEccentricVelocityForceMultiplier(),
        fv.getConcentricCurviness(),
        fv.getEccentricCurviness(),
    )
    for curve, obj, xs in (
        ("active-force-length", afl, linspace(0.3, 2.0, N_CURVE)),
        ("force-velocity", fv, linspace(-1.1, 1.1, N_CURVE)),
        ("force-velocity-inverse", fvi, linspace(0.0, 1.6, N_CURVE)),
        ("fiber-force-length", ffl, linspace(0.8, 2.0, N_CURVE)),
        ("tendon-force-length", tfl, linspace(0.99, 1.07, N_CURVE)),
    ):
        for x in xs:
            rows.append([curve, x, obj.calcValue(x), obj.calcDerivative(x, 1), params])
    return rows


def degroote_curves():
    """DeGrooteFregly2016Muscle's curve functions at OpenSim's defaults."""
    m = osim.DeGrooteFregly2016Muscle()
    m.finalizeFromProperties()
    rows = []
    for x in linspace(0.2, 1.8, N_CURVE):
        rows.append(["active-force-length", x, m.calcActiveForceLengthMultiplier(x),
                     m.calcActiveForceLengthMultiplierDerivative(x), "default"])
    for x in linspace(-1.0, 1.0, N_CURVE):
        rows.append(["force-velocity", x, m.calcForceVelocityMultiplier(x), NAN, "default"])
    for x in linspace(0.0, 1.75, N_CURVE):
        rows.append(["force-velocity-inverse", x, m.calcForceVelocityInverseCurve(x), NAN,
                     "default"])
    for x in linspace(0.2, 1.8, N_CURVE):
        rows.append(["passive-force-length", x, m.calcPassiveForceMultiplier(x),
                     m.calcPassiveForceMultiplierDerivative(x), "default"])
    for x in linspace(1.0, 1.1, N_CURVE):
        rows.append(["tendon-force-length", x, m.calcTendonForceMultiplier(x),
                     m.calcTendonForceMultiplierDerivative(x), "default"])
    return rows


def thelen_curves():
    """Thelen2003Muscle has no public curve functions: its force-length
    multipliers and tendon force are read from the muscle itself, in the rig
    at a musculotendon length of 0.35 m with the fiber length set
    (setFiberLength) and unpennated, so l_T = L - l_M. x of the tendon curve
    is l_T/l_slack, value F_T/F_max; no derivatives (NaN)."""
    props = dict(BASE)
    l_opt, l_slack, f_max = 0.1, 0.2, 1000.0
    fl, fp, ft = [], [], []
    # fiber curves: L = 0.35 m, l_M in [0.05, 0.15] m
    model, state = build("Thelen2003Muscle", props, {"kind": "constant", "value": 0.35}, 0.0)
    muscle = osim.Thelen2003Muscle.safeDownCast(model.getForceSet().get("muscle"))
    for lm in linspace(0.05, 0.15, N_CURVE):
        muscle.setFiberLength(state, lm)
        model.realizeDynamics(state)
        x = muscle.getFiberLength(state) / l_opt
        fl.append(["active-force-length", x, muscle.getActiveForceLengthMultiplier(state),
                   NAN, "default"])
        fp.append(["passive-force-length", x, muscle.getPassiveForceMultiplier(state),
                   NAN, "default"])
    # tendon curve: L = 0.31 m, l_T/l_slack in [0.995, 1.05]
    model, state = build("Thelen2003Muscle", props, {"kind": "constant", "value": 0.31}, 0.0)
    muscle = osim.Thelen2003Muscle.safeDownCast(model.getForceSet().get("muscle"))
    for x in linspace(0.995, 1.05, N_CURVE):
        muscle.setFiberLength(state, 0.31 - x * l_slack)
        model.realizeDynamics(state)
        ft.append(["tendon-force-length", muscle.getTendonLength(state) / l_slack,
                   muscle.getTendonForce(state) / f_max, NAN, "default"])
    return fl + fp + ft


def write_curves(outdir):
    header = ["curve", "x", "value", "derivative", "params"]
    write_csv(os.path.join(outdir, "curves_Millard2012EquilibriumMuscle.csv"), header,
              millard_curves("default") + millard_curves("custom"))
    write_csv(os.path.join(outdir, "curves_DeGrooteFregly2016Muscle.csv"), header,
              degroote_curves())
    write_csv(os.path.join(outdir, "curves_Thelen2003Muscle.csv"), header, thelen_curves())
    with open(os.path.join(outdir, "curve_params.json"), "w") as f:
        json.dump({"Millard2012EquilibriumMuscle": {"default": {}, "custom": MILLARD_CUSTOM}},
                  f, indent=1)
        f.write("\n")
    print("curves written")


if __name__ == "__main__":
    osim.Logger.setLevelString("warn")
    main(*sys.argv[1:])
