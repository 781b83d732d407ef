#!/usr/bin/env python3
"""Per-core rates of OpenSim 4.6 and hillbatch on one protocol (issue 26).

Protocol (issue 26's table): musculotendon length held at 0.30 m,
max_isometric_force 1000 N, optimal_fiber_length 0.1 m, tendon_slack_length
0.2 m, every other property at its default; excitation 0.1 with a pulse to
1 on [0.02, 0.07) s; 100 steps of 1 ms (0.1 s).

OpenSim: the rig of tools/opensim_reference.py (a body on a prescribed
slider joint, the muscle from the ground to the body, a PrescribedController
with a constant excitation), RungeKuttaMerson at accuracy 1e-5, the run
split at the pulse's edges as that script does (a new Manager from the state
reached, so no step straddles a jump); `--reps` runs of one muscle, timed:
equilibrateMuscles, each segment's Manager set-up and its integrate calls
to every 1 ms output (not timed: the model builds and the force read at
each output). hillbatch: `hillbatch run` of `--muscles` identical muscles on
cpu-f64 (and cpu-f32) with RAYON_NUM_THREADS=1, at the model's default
substeps, its own reported rate (the run itself, not the process start).

Rates are muscle-steps per second of one core: OpenSim's from its process
CPU time (one thread), hillbatch's from the run time it prints (one
thread); on a machine shared with other work the CPU time of both is the
fairer clock, so the script prints hillbatch's CPU-time rate too (its
child process's user+system time, which includes the process start and the
equilibrium initialisation). The ratio printed is hillbatch's CPU-time rate
over OpenSim's. The final and peak forces of both are printed beside them as
a check that both ran the same protocol.

Usage: python3 -m venv .venv && .venv/bin/pip install opensim==4.6
       .venv/bin/python tools/opensim_per_core.py [--hillbatch target/debug/hillbatch]
           [--models millard2012,degroote2016,thelen2003] [--reps 50] [--muscles 20000]
"""
import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

MT_LENGTH = 0.30
PULSE_ON, PULSE_OFF = 0.02, 0.07
REST, HIGH = 0.1, 1.0
T_END = 0.1
DT = 1.0e-3
STEPS = 100
ACCURACY = 1.0e-5
BASE = {
    "max_isometric_force": 1000.0,
    "optimal_fiber_length": 0.1,
    "tendon_slack_length": 0.2,
}
# hillbatch model -> OpenSim class
CLASSES = {
    "millard2012": "Millard2012EquilibriumMuscle",
    "degroote2016": "DeGrooteFregly2016Muscle",
    "thelen2003": "Thelen2003Muscle",
}


def opensim_run(osim, cls):
    """One run of one muscle: (seconds of CPU, final force, peak force)."""

    def build(u):
        model = osim.Model()
        model.setGravity(osim.Vec3(0, 0, 0))
        body = osim.Body("body", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
        model.addBody(body)
        joint = osim.SliderJoint("slider", model.getGround(), body)
        model.addJoint(joint)
        coord = joint.updCoordinate()
        coord.setName("x")
        coord.setRangeMin(-10.0)
        coord.setRangeMax(10.0)
        coord.setDefaultValue(MT_LENGTH)
        coord.setPrescribedFunction(osim.Constant(MT_LENGTH))
        coord.setDefaultIsPrescribed(True)
        muscle = getattr(osim, cls)()
        muscle.setName("muscle")
        for name, value in BASE.items():
            osim.PropertyHelper.setValueDouble(value, muscle.updPropertyByName(name))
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

    edges = [0.0, PULSE_ON, PULSE_OFF, T_END]
    levels = [REST, HIGH, REST]
    models = [build(u) for u in levels]
    cpu = 0.0
    y = None
    final = peak = 0.0
    for seg in range(3):
        model, state = models[seg]
        muscle = osim.Muscle.safeDownCast(model.getForceSet().get("muscle"))
        c0 = time.process_time()
        if y is None:
            model.equilibrateMuscles(state)
        else:
            state.setTime(edges[seg])
            state.setY(y)
            model.assemble(state)
        manager = osim.Manager(model)
        manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
        manager.setIntegratorAccuracy(ACCURACY)
        manager.setIntegratorMaximumStepSize(DT)
        manager.initialize(state)
        cpu += time.process_time() - c0
        # the 1 ms outputs of the segment (the force read at each, not timed)
        k0 = int(round(edges[seg] / DT))
        k1 = int(round(edges[seg + 1] / DT))
        for k in range(k0 + 1, k1 + 1):
            c0 = time.process_time()
            state = manager.integrate(k * DT)
            cpu += time.process_time() - c0
            model.realizeDynamics(state)
            f = muscle.getActuation(state)
            peak = max(peak, f)
            final = f
        y = osim.Vector(state.getY())
    return cpu, final, peak


def spec(model, muscles):
    return f"""model = "{model}"
muscles = {muscles}
[params]
F_max = 1000.0
l_opt = 0.1
l_slack = 0.2
[protocol]
duration = {T_END}
dt = {DT}
integrator = "rk4"
[protocol.length]
kind = "constant"
value = {MT_LENGTH}
[protocol.excitation]
kind = "pulse"
low = {REST}
high = {HIGH}
t_on = {PULSE_ON}
t_off = {PULSE_OFF}
"""


def hillbatch_run(exe, model, backend, muscles):
    """(rate it prints, CPU-time rate, final force, peak force)."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "spec.toml")
        with open(path, "w") as f:
            f.write(spec(model, muscles))
        env = dict(os.environ, RAYON_NUM_THREADS="1")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run(
            [exe, "run", path, "--backend", backend],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    m = re.search(r"\(([0-9.e+-]+) muscle-steps/s\)", out)
    if not m or "(1 threads)" not in out:
        sys.exit(f"unexpected hillbatch output:\n{out}")

    def summary(name):
        s = re.search(name + r" \[N\]\s+([0-9.e+-]+)", out)
        return float(s.group(1))

    return float(m.group(1)), muscles * STEPS / cpu, summary("final force"), summary("peak force")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hillbatch", default="target/debug/hillbatch")
    ap.add_argument("--models", default="millard2012,degroote2016,thelen2003")
    ap.add_argument("--reps", type=int, default=50, help="OpenSim runs of one muscle")
    ap.add_argument("--muscles", type=int, default=20000, help="hillbatch muscles per run")
    args = ap.parse_args()
    import opensim as osim

    print(f"OpenSim {osim.GetVersion()}, hillbatch {args.hillbatch}; L = {MT_LENGTH} m, "
          f"excitation {REST} with {HIGH} on [{PULSE_ON}, {PULSE_OFF}) s, {STEPS} steps of 1 ms, "
          f"one thread each; rates in muscle-steps/s per core")
    for model in args.models.split(","):
        cls = CLASSES[model]
        cpu = 0.0
        for _ in range(args.reps):
            c, f_os, p_os = opensim_run(osim, cls)
            cpu += c
        r_os = args.reps * STEPS / cpu
        line = [f"{model} / {cls}: OpenSim (RKM {ACCURACY:g}) {r_os:.3g} "
                f"(final {f_os:.3f} N, peak {p_os:.3f} N)"]
        for backend in ("cpu-f64", "cpu-f32"):
            r_run, r_cpu, f_hb, p_hb = hillbatch_run(args.hillbatch, model, backend, args.muscles)
            line.append(f"{backend} {r_run:.3g} as run, {r_cpu:.3g} by CPU time "
                        f"(final {f_hb:.3f} N, peak {p_hb:.3f} N), ratio {r_cpu / r_os:.1f}x")
        print("\n  ".join(line), flush=True)


if __name__ == "__main__":
    main()
