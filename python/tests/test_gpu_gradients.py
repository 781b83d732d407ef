"""GPU session gradients of every traced model (forward mode generated from
the model's Rust, issue 25) against the cpu-f64 dual numbers on a
1000-step protocol, at B = 1 and at B = 1024; and a scipy identification
on the GPU."""

from __future__ import annotations

import numpy as np
import pytest

import hillbatch as hb

# every model (each generated from its Rust, hillbatch::trace)
TRACED = ["martins1998", "degroote2016", "linear-hill", "mujoco", "lifemod-simple",
          "lifemod-hill", "thelen2003", "haeufle2014", "lifemod-pid", "lsdyna-mat15",
          "millard2012"]


def spec(model: str) -> dict:
    info = hb.model_info(model)
    if model == "lifemod-pid":
        # it tracks a target length (the drive, m) through a 5 kg hanging mass
        l_rest = {p["name"]: p["default"] for p in info["params"]}["l_rest"]
        return {
            "model": model,
            "protocol": {
                "duration": 1.0,
                "dt": 1e-3,
                "integrator": "rk4",
                "load": {"mass": 5.0, "x0": l_rest, "gravity": 9.81},
                "drive": {"kind": "step", "before": l_rest, "after": 0.97 * l_rest, "t0": 0.1},
            },
        }
    act = info["drive"] == "activation"
    return {
        "model": model,
        "protocol": {
            # 1000 steps of 1 ms
            "duration": 1.0,
            "dt": 1e-3,
            "length": {"kind": "sine", "offset": 1.0, "amplitude": 0.03, "frequency": 2.0,
                       "relative": True},
            "drive": {"kind": "pulse", "low": 0.05 if act else 0.0, "high": 0.9 if act else 1.0,
                      "t_on": 0.1, "t_off": 0.6},
        },
    }


def names(model: str) -> list:
    info = hb.model_info(model)
    return [info["force_param"], info["length_param"]]


def defaults(model: str) -> np.ndarray:
    info = hb.model_info(model)
    d = {p["name"]: p["default"] for p in info["params"]}
    return np.array([d[n] for n in names(model)])


def target(model: str) -> np.ndarray:
    s = spec(model)
    s["protocol"]["record"] = {"channels": ["force"], "every": 1}
    f = hb.run({**s, "muscles": 1}, backend="cpu-f64").trajectories["force"][:, 0]
    return 0.8 * f + 0.01 * np.abs(f).max()


def check(model: str, g: np.ndarray, ref: np.ndarray, j: int) -> None:
    # within 1e-3 of the largest component (issue 25's bound; measured
    # 1.5e-7 to 1e-5, lifemod-pid's SSE 3.3e-4, on the 60 ms protocols of
    # tests/all/session.rs)
    scale = np.abs(ref).max()
    err = np.abs(g - ref) / scale
    q = int(np.argmax(err))
    assert err.max() <= 1e-3, (
        f"{model} candidate {j} d/d{names(model)[q]}: gpu {g[q]!r} vs cpu-f64 dual {ref[q]!r} "
        f"(|diff| / max |g| = {err.max():.2e})"
    )


@pytest.mark.parametrize("model", TRACED)
def test_gpu_gradient_matches_cpu_dual_b1(model):
    y = target(model)
    x = defaults(model)[None, :] * 1.05
    gpu = hb.Session(spec(model), names(model), target=y, backend="gpu")
    assert gpu.backend == "gpu" and gpu.has_gradient
    cpu = hb.Session(spec(model), names(model), target=y, backend="cpu-f64")
    v, g = gpu.evaluate(x, gradient=True)
    vr, gr = cpu.evaluate(x, gradient=True)
    np.testing.assert_allclose(v, vr, rtol=1e-3)
    check(model, g[0], gr[0], 0)


@pytest.mark.parametrize("model", TRACED)
def test_gpu_gradient_matches_cpu_dual_b1024(model):
    y = target(model)
    rng = np.random.default_rng(3)
    x = defaults(model)[None, :] * rng.uniform(0.92, 1.08, size=(1024, 2))
    gpu = hb.Session(spec(model), names(model), batch=1024, target=y, backend="gpu")
    v, g = gpu.evaluate(x, gradient=True)
    assert v.shape == (1024,) and g.shape == (1024, 2)
    cpu = hb.Session(spec(model), names(model), target=y, backend="cpu-f64")
    # eight candidates across the batch, each against its own cpu-f64 run
    for j in np.linspace(0, 1023, 8).astype(int):
        vr, gr = cpu.evaluate(x[j:j + 1], gradient=True)
        np.testing.assert_allclose(v[j], vr[0], rtol=1e-3, err_msg=f"{model} candidate {j}")
        check(model, g[j], gr[0], int(j))


def recover_on_the_gpu(model: str, l_ref: float) -> None:
    # F_max and l_opt from a synthetic force trace (truth 1.1 x and 0.95 x the
    # defaults, the trace from cpu-f64), L-BFGS-B with the GPU's gradient,
    # within 1 %
    from scipy.optimize import minimize

    d = defaults(model)
    truth = d * np.array([1.1, 0.95])
    s = spec(model)
    # the length in metres (a relative path would move with l_opt): 3 % about
    # l_ref, the defaults' l_slack + l_opt cos(alpha_opt)
    s["protocol"]["length"] = {"kind": "sine", "offset": l_ref, "amplitude": 0.03 * l_ref,
                               "frequency": 2.0}
    s["protocol"]["record"] = {"channels": ["force"], "every": 1}
    y = hb.run({**s, "muscles": 1, "params": dict(zip(names(model), truth))},
               backend="cpu-f64").trajectories["force"][:, 0]
    proto = {k: v for k, v in s["protocol"].items() if k != "record"}
    sess = hb.Session({"model": model, "protocol": proto}, names(model), target=y, backend="gpu")
    # scaled to 1 at the defaults so L-BFGS-B sees a round problem
    r = minimize(lambda z: (lambda v, g: (v, g * d))(*sess(z * d)), np.ones(2), jac=True,
                 method="L-BFGS-B", bounds=[(0.7, 1.3), (0.8, 1.2)])
    rel = r.x * d / truth - 1.0
    assert np.all(np.abs(rel) < 0.01), (r, rel)


def l_ref(model: str) -> float:
    info = hb.model_info(model)
    p = {q["name"]: q["default"] for q in info["params"]}
    return p["l_slack"] + p["l_opt"] * np.cos(p["alpha_opt"])


def test_scipy_recovers_degroote2016_on_the_gpu():
    # OpenSim's DeGroote-Fregly muscle
    recover_on_the_gpu("degroote2016", l_ref("degroote2016"))


def test_scipy_recovers_millard2012_on_the_gpu():
    # OpenSim's default muscle (Millard2012EquilibriumMuscle), 1000 steps
    recover_on_the_gpu("millard2012", l_ref("millard2012"))
