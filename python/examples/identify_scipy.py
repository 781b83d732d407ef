"""Parameter identification of martins1998 with scipy: L-BFGS-B on analytic
(forward-mode) gradients from a hillbatch Session.

The problem is the Rust example's (`cargo run --release --example identify`,
src/session/identify.rs): a muscle with known F0 = 1500 N, L0 = 0.12 m,
tau_rise = 15 ms, tau_fall = 60 ms is stretched sinusoidally around 0.1 m
(+-15 %, 2 Hz) under a train of 40 ms excitation pulses every 120 ms for
0.5 s (RK4, 1 ms steps, 4 substeps); its force trace plus Gaussian noise of
1 % of the peak (numpy, seed 7) is the target. The optimiser works on
theta_q = ln(p_q / p_ref_q) within +-2.5 (p_ref = the model's defaults
1000 N, 0.1 m, 10 ms, 40 ms); the cost is the SSE divided by sum(y^2).
A few start points (seeded) are tried and the best kept, as the Rust
example does with its batched restarts.

    python python/examples/identify_scipy.py [--backend cpu-f64|gpu|auto]
"""

from __future__ import annotations

import argparse
import time
from typing import Any, Dict, Tuple

import numpy as np
from scipy.optimize import minimize

import hillbatch as hb

NAMES = ["F0", "L0", "tau_rise", "tau_fall"]
TRUTH = np.array([1500.0, 0.12, 0.015, 0.06])  # N, m, s, s
REFERENCE = np.array([1000.0, 0.1, 0.01, 0.04])  # the model's defaults
BOUND = 2.5

PROTOCOL: Dict[str, Any] = {
    "duration": 0.5,  # s
    "dt": 1e-3,  # s
    "substeps": 4,
    "integrator": "rk4",
    "length": {"kind": "sine", "offset": 0.1, "amplitude": 0.015, "frequency": 2.0, "phase": 0.0},
    "excitation": {
        "kind": "pulse-train",
        "low": 0.0,
        "high": 1.0,
        "start": 0.02,
        "period": 0.12,
        "width": 0.04,
        "count": 0,
    },
}


def synthetic_trace(noise: float = 0.01, seed: int = 7) -> np.ndarray:
    """The noisy force trace [N] (steps + 1 samples) of the known muscle (cpu-f64)."""
    spec = {
        "model": "martins1998",
        "muscles": 1,
        "params": dict(zip(NAMES, TRUTH.tolist())),
        "protocol": {**PROTOCOL, "record": {"channels": ["force"], "every": 1}},
    }
    clean = hb.run(spec, backend="cpu-f64").trajectories["force"][:, 0]
    rng = np.random.default_rng(seed)
    return clean + rng.normal(0.0, noise * clean.max(), clean.shape)


def identify(backend: str = "cpu-f64", starts: int = 6, seed: int = 7) -> Dict[str, Any]:
    """Runs the identification; returns truth, recovered values, relative errors, cost."""
    t0 = time.perf_counter()
    y = synthetic_trace(seed=seed)
    norm = float(np.sum(y * y))
    session = hb.Session(
        {"model": "martins1998", "protocol": PROTOCOL}, NAMES, target=y, backend=backend
    )

    def cost(theta: np.ndarray) -> Tuple[float, np.ndarray]:
        p = REFERENCE * np.exp(theta)
        j, g = session(p)  # J [N^2] and dJ/dp
        if not np.isfinite(j):
            return 1e6, np.zeros_like(theta)
        return j / norm, g * p / norm  # chain rule: dp/dtheta = p

    rng = np.random.default_rng(seed ^ 0x5EED)
    best = None
    evals = 0
    for _ in range(starts):
        theta0 = rng.uniform(np.log(0.5), np.log(2.0), size=4)
        r = minimize(cost, theta0, jac=True, method="L-BFGS-B", bounds=[(-BOUND, BOUND)] * 4)
        evals += r.nfev
        if best is None or r.fun < best.fun:
            best = r
    assert best is not None
    p = REFERENCE * np.exp(best.x)
    return {
        "backend": session.backend,
        "truth": TRUTH,
        "recovered": p,
        "rel_err": (p - TRUTH) / TRUTH,
        "cost": float(best.fun),
        "evaluations": evals,
        "seconds": time.perf_counter() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backend", default="cpu-f64")
    a = ap.parse_args()
    r = identify(a.backend)
    print(
        f"backend {r['backend']}: {r['evaluations']} evaluations (value + gradient), "
        f"{r['seconds']:.2f} s, best cost {r['cost']:.3e}"
    )
    print(f"{'parameter':<10} {'truth':>12} {'recovered':>12} {'rel. error':>10}")
    for q, name in enumerate(NAMES):
        print(f"{name:<10} {r['truth'][q]:>12.6f} {r['recovered'][q]:>12.6f} {100 * r['rel_err'][q]:>+9.3f}%")


if __name__ == "__main__":
    main()
