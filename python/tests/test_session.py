"""Sessions: gradients against central differences, the scipy
identification of the Rust example, shapes, errors."""

from __future__ import annotations

import numpy as np
import pytest

import hillbatch as hb

NAMES = ["F0", "L0", "tau_rise", "tau_fall"]
# W-session's protocol (docs/workloads.md), 0.2 s
PROTO = {
    "duration": 0.2,
    "dt": 1e-3,
    "substeps": 4,
    "length": {"kind": "constant", "value": 0.1},
    "excitation": {"kind": "pulse", "low": 0.0, "high": 1.0, "t_on": 0.05, "t_off": 0.15},
}
SPEC = {"model": "martins1998", "protocol": PROTO}


def target(n: int) -> np.ndarray:
    return 5.0 * np.arange(n)


def candidates(b: int) -> np.ndarray:
    s = 0.8 + 0.4 * (np.arange(b) + 0.5) / b
    return np.stack([1000.0 * s, 0.1 * (2.0 - s), 0.01 * s, 0.04 / s], axis=1)


def test_shapes_and_summary_objective():
    s = hb.Session(SPEC, ["F0"], batch=3, objective="peak_force", backend="cpu-f64")
    assert s.batch == 3 and s.vary == ["F0"] and s.backend == "cpu-f64" and s.samples == 201
    x = np.array([[1000.0], [2000.0], [3000.0]])
    v = s.evaluate(x)
    assert v.shape == (3,) and v.dtype == np.float64
    # the peak force scales with F0 (all forces are F0 times a normalised force)
    np.testing.assert_allclose(v / v[0], [1.0, 2.0, 3.0], rtol=1e-12)
    v2, g = s.evaluate(x, gradient=True)
    assert g.shape == (3, 1) and g.dtype == np.float64
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_allclose(g[:, 0], v / x[:, 0], rtol=1e-9)


def test_bad_candidates_raise_valueerror():
    s = hb.Session(SPEC, NAMES, batch=2, target=target(201), backend="cpu-f64")
    with pytest.raises(ValueError, match="shape"):
        s.evaluate(np.ones((3, 4)))
    x = candidates(2)
    x[1, 0] = -5.0
    with pytest.raises(ValueError) as e:
        s.evaluate(x)
    assert "muscle 1" in str(e.value) and "`F0`" in str(e.value)
    with pytest.raises(ValueError, match="no parameter `nope`"):
        hb.Session(SPEC, ["nope"], backend="cpu-f64")
    with pytest.raises(ValueError, match="target"):
        hb.Session(SPEC, NAMES, objective="sse", backend="cpu-f64")
    with pytest.raises(ValueError, match="cpu-f32 has no gradients"):
        hb.Session(SPEC, NAMES, target=target(201), backend="cpu-f32").evaluate(x[:1], gradient=True)


@pytest.mark.parametrize("backend", ["cpu-f64", "gpu"])
def test_gradient_matches_central_differences(backend):
    b = 4
    s = hb.Session(SPEC, NAMES, batch=b, target=target(201), backend=backend)
    assert s.backend == backend
    x = candidates(b)
    v, g = s.evaluate(x, gradient=True)
    # central differences of the cpu-f64 objective (the GPU is f32: its
    # own differences would be noise), step 1e-5 relative
    ref = hb.Session(SPEC, NAMES, batch=b, target=target(201), backend="cpu-f64")
    fd = np.empty_like(x)
    for q in range(len(NAMES)):
        h = 1e-5 * x[:, q]
        xp, xm = x.copy(), x.copy()
        xp[:, q] += h
        xm[:, q] -= h
        fd[:, q] = (ref.evaluate(xp) - ref.evaluate(xm)) / (2 * h)
    # tolerance: about 3x the figure measured (max |g - fd| / column max) on
    # commit 8669ae1 + issue31, AMD EPYC, gpu = Mesa llvmpipe: cpu-f64 3.7e-9
    # (the central differences' own error), gpu 1.5e-6 (f32 tangents);
    # docs/accuracy.md
    rtol = 1e-8 if backend == "cpu-f64" else 4e-6
    scale = np.abs(fd).max(axis=0)
    err = np.abs(g - fd) / scale
    j, q = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= rtol, f"candidate {j} {NAMES[q]}: session {g[j, q]!r} central differences {fd[j, q]!r}"


def test_scipy_minimize_direct():
    # a session with batch 1 is a scipy objective with jac=True
    from scipy.optimize import minimize

    # the target: F0 = 1300 N, the other parameters at their defaults
    y = hb.run({**SPEC, "muscles": 1, "params": {"F0": 1300.0},
                "protocol": {**PROTO, "record": {"channels": ["force"], "every": 1}}},
               backend="cpu-f64").trajectories["force"][:, 0]
    s = hb.Session(SPEC, ["F0"], target=y, backend="cpu-f64")
    r = minimize(s, [1000.0], jac=True, method="L-BFGS-B", bounds=[(100.0, 5000.0)])
    assert abs(r.x[0] / 1300.0 - 1.0) < 1e-4, r


def test_scipy_identification_recovers_truth():
    import identify_scipy

    r = identify_scipy.identify(backend="cpu-f64")
    for q, name in enumerate(identify_scipy.NAMES):
        assert abs(r["rel_err"][q]) < 0.03, (
            f"{name}: truth {r['truth'][q]!r} recovered {r['recovered'][q]!r} "
            f"({100 * r['rel_err'][q]:+.2f} %)"
        )


def test_evaluate_many_pads_and_matches():
    s = hb.Session(SPEC, NAMES, batch=3, target=target(201), backend="cpu-f64")
    one = hb.Session(SPEC, NAMES, batch=1, target=target(201), backend="cpu-f64")
    x = candidates(7)
    v, g = s.evaluate_many(x, gradient=True)
    for j in range(7):
        vj, gj = one.evaluate(x[j], gradient=True)
        assert v[j] == vj[0], j
        np.testing.assert_array_equal(g[j], gj[0])


CHAIN_SPEC = {
    "model": "gunther2012-chain",
    "preset": "small",
    "params": {"I_M": 4},
    "protocol": {"duration": 1e-4, "dt": 1e-6},
}


def test_chain_session_peak_force_and_errors():
    # the chain starts from its isometric equilibrium: the fixed-end force at
    # t = 0 is q F_max, the peak of the decaying step response (seed fig. 2)
    s = hb.Session(CHAIN_SPEC, ["F_max"], batch=3, objective="peak_force", backend="cpu-f64")
    assert s.backend == "cpu-f64" and s.samples == 101 and s.vary == ["F_max"]
    v = s.evaluate(np.array([[10.0], [30.0], [60.0]]))
    np.testing.assert_allclose(v, [10.0, 30.0, 60.0], rtol=1e-12)
    # gradients on cpu-f64 (forward mode on the CPU): d peak / d F_max = q = 1
    # at the preset (the peak is the initial force q F_max)
    assert s.has_gradient
    v2, g = s.evaluate(np.array([[10.0], [30.0], [60.0]]), gradient=True)
    np.testing.assert_allclose(v2, v, rtol=1e-12)
    np.testing.assert_allclose(g[:, 0], v / np.array([10.0, 30.0, 60.0]), rtol=1e-9)
    f32 = hb.Session(CHAIN_SPEC, ["F_max"], objective="peak_force", backend="cpu-f32")
    assert not f32.has_gradient
    with pytest.raises(ValueError, match="cpu-f64"):
        f32.evaluate(np.array([[10.0]]), gradient=True)
    with pytest.raises(ValueError) as e:
        s.evaluate(np.array([[10.0], [-1.0], [60.0]]))
    assert "muscle 1" in str(e.value) and "F_max" in str(e.value)
    with pytest.raises(ValueError, match="no parameter `F0`"):
        hb.Session(CHAIN_SPEC, ["F0"], backend="cpu-f64")


def test_run_on_a_chain_spec_names_what_runs_it():
    # hb.run has no chain path: its error names hb.Session and the CLI
    with pytest.raises(ValueError) as e:
        hb.run(CHAIN_SPEC, backend="cpu-f64")
    msg = str(e.value)
    assert "gunther2012-chain" in msg and "hb.Session" in msg and "hillbatch run" in msg, msg


# millard2012 (OpenSim's default muscle) over 200 steps: its loop budget
# gives one step per GPU dispatch, so the session runs in 200 time segments
MILLARD_SPEC = {
    "model": "millard2012",
    "protocol": {
        "duration": 0.2,
        "dt": 1e-3,
        "length": {"kind": "constant", "value": 1.0, "relative": True},
        "excitation": {"kind": "pulse", "low": 0.0, "high": 1.0, "t_on": 0.02, "t_off": 0.12},
    },
}


@pytest.mark.parametrize("objective", ["peak_force", "sse"])
def test_gpu_session_millard2012_200_steps(objective):
    names = ["F_max", "l_opt"]
    info = hb.model_info("millard2012")
    d = {p["name"]: p["default"] for p in info["params"]}
    x = np.array([[d["F_max"] * (1 + 0.05 * j), d["l_opt"] * (1 + 0.01 * j)] for j in range(3)])
    y = hb.run({**MILLARD_SPEC, "muscles": 1,
                "protocol": {**MILLARD_SPEC["protocol"], "record": {"channels": ["force"], "every": 1}}},
               backend="cpu-f64").trajectories["force"][:, 0]
    target = 0.8 * y if objective == "sse" else None
    g = hb.Session(MILLARD_SPEC, names, batch=3, objective=objective, target=target, backend="gpu")
    c = hb.Session(MILLARD_SPEC, names, batch=3, objective=objective, target=target, backend="cpu-f64")
    assert g.backend == "gpu" and g.samples == 201
    vg, vc = g.evaluate(x), c.evaluate(x)
    # tolerance: 3x the figure measured (max |gpu - cpu-f64| / |cpu-f64|) on
    # issue25-segments over 659f589, AMD EPYC, gpu = Mesa llvmpipe (f32):
    # peak_force 1.72e-6, sse 4.01e-6
    rtol = {"peak_force": 5.2e-6, "sse": 1.2e-5}[objective]
    err = np.abs(vg - vc) / np.abs(vc)
    j = int(np.argmax(err))
    print(f"millard2012 {objective}: measured {err.max():.2e}")
    assert err.max() <= rtol, f"candidate {j}: gpu {vg[j]!r} cpu-f64 {vc[j]!r}"
