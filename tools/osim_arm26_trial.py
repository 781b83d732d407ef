"""An OpenSim 4.6 forward simulation of arm26 for examples/ and tests/.

    python3 tools/osim_arm26_trial.py     # from the repository root (pip install opensim==4.6)

The model is examples/arm26.osim (OpenSim's example arm, unchanged). Each of
its six Thelen2003Muscle is driven by a smooth excitation
u(t) = offset + amplitude sin(2 pi f t + phase) (a PrescribedController with
OpenSim Sine functions); the forearm moves under gravity and the muscle
forces. Each muscle's default activation is set to u(0), so that OpenSim's
initial equilibrium and hillbatch's (static equilibrium at the initial
length, activation = drive at t = 0) start from the same state; the arm
starts at rest. The shoulder is locked (see below), the elbow swings. Integrated with OpenSim's default integrator
(Runge-Kutta-Merson) at accuracy 1e-9, reported every 1 ms for 1 s.

Writes (OpenSim's STOFileAdapter, OpenSim's own storage format):
- examples/arm26_trial_Length.sto: each musculotendon length [m], columns
  named like MuscleAnalysis's (`BIClong`);
- examples/arm26_trial_controls.sto: each excitation, columns named by
  component path (`/forceset/BIClong`), as OpenSim 4 writes controls;
- tests/data/arm26_trial_forces.sto: OpenSim's tendon force [N] (the
  muscle's force at its ends), activation and fiber length for each muscle
  (`/forceset/X|tendon_force`, `.../activation`, `.../fiber_length`), the
  reference of tests/all/osim_trial.rs.
"""
import math

import opensim as osim

MODEL = "examples/arm26.osim"
DURATION = 1.0
DT = 0.001
# (offset, amplitude, frequency Hz, phase rad) per muscle
EXC = {
    "TRIlong": (0.30, 0.20, 2.0, 1.0),
    "TRIlat": (0.25, 0.20, 3.0, 1.0),
    "TRImed": (0.20, 0.15, 1.5, 2.0),
    "BIClong": (0.45, 0.30, 2.5, -0.5),
    "BICshort": (0.40, 0.25, 1.0, 0.7),
    "BRA": (0.35, 0.25, 4.0, 1.5),
}


def main():
    model = osim.Model(MODEL)
    ctrl = osim.PrescribedController()
    ctrl.setName("excitations")
    muscles = []
    for name, (off, amp, f, ph) in EXC.items():
        m = model.getMuscles().get(name)
        muscles.append(name)
        ctrl.addActuator(m)
        ctrl.prescribeControlForActuator(name, osim.Sine(amp, 2 * math.pi * f, ph, off))
    model.addController(ctrl)
    # the shoulder is locked: with it free, TRIlong's wrap cylinder at the
    # glenoid (TRIlongglen) switches sides in some poses and its length jumps
    # by 8.5 mm for one sample, which no length path can replay
    model.getCoordinateSet().get("r_shoulder_elev").setDefaultLocked(True)
    state = model.initSystem()
    ms = model.getMuscles()
    for name, (off, amp, f, ph) in EXC.items():
        osim.Thelen2003Muscle.safeDownCast(ms.get(name)).setActivation(state, off + amp * math.sin(ph))
    model.equilibrateMuscles(state)

    lengths = osim.TimeSeriesTable()
    controls = osim.TimeSeriesTable()
    forces = osim.TimeSeriesTable()
    lengths.setColumnLabels(muscles)
    controls.setColumnLabels([f"/forceset/{n}" for n in muscles])
    labels = []
    for n in muscles:
        labels += [f"/forceset/{n}|tendon_force", f"/forceset/{n}/activation", f"/forceset/{n}/fiber_length"]
    forces.setColumnLabels(labels)

    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-9)
    state.setTime(0.0)
    manager.initialize(state)
    steps = int(round(DURATION / DT))
    for k in range(steps + 1):
        t = k / round(1 / DT)
        if k > 0:
            state = manager.integrate(t)
        model.realizeDynamics(state)
        row_l, row_c, row_f = [], [], []
        for n in muscles:
            m = ms.get(n)
            row_l.append(m.getLength(state))
            row_c.append(m.getExcitation(state))
            row_f += [m.getTendonForce(state), m.getActivation(state), m.getFiberLength(state)]
        lengths.appendRow(t, osim.RowVector(row_l))
        controls.appendRow(t, osim.RowVector(row_c))
        forces.appendRow(t, osim.RowVector(row_f))
    # the replay interpolates lengths linearly between samples: a path whose
    # length jumps (a wrap-object switch; TRIlong's wrap cylinder at the
    # shoulder does so in some poses) would not be a clean comparison
    for j, n in enumerate(muscles):
        col = [lengths.getRowAtIndex(k)[j] for k in range(lengths.getNumRows())]
        worst, k = max((abs(col[k + 1] - 2 * col[k] + col[k - 1]), k) for k in range(1, len(col) - 1))
        assert worst < 1e-4, f"{n}: the length jumps at t = {k * DT} s (second difference {worst} m)"
    for table, path, what in [
        (lengths, "examples/arm26_trial_Length.sto", "Length"),
        (controls, "examples/arm26_trial_controls.sto", "controls"),
        (forces, "tests/data/arm26_trial_forces.sto", "forces"),
    ]:
        table.addTableMetaDataString("inDegrees", "no")
        table.addTableMetaDataString("name", f"arm26_trial_{what}")
        osim.STOFileAdapter.write(table, path)
        print(f"wrote {path}: {table.getNumRows()} rows x {table.getNumColumns()} columns")
    print("opensim", osim.__version__)


if __name__ == "__main__":
    main()
