"""The identification objective of identify_scipy.py under jax.grad.

The cost in theta = ln(p / p_ref) is written in JAX around the hillbatch
session (hillbatch.jax.objective): jax.value_and_grad differentiates
through jnp.exp and the session's custom_vjp (the session's forward-mode
gradient), the result drives scipy's L-BFGS-B, and jax.vmap evaluates a
batch of start points in one session call.

    python python/examples/identify_jax.py
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

import hillbatch as hb  # noqa: E402
import hillbatch.jax as hbjax  # noqa: E402
from identify_scipy import BOUND, NAMES, PROTOCOL, REFERENCE, TRUTH, synthetic_trace  # noqa: E402


def main(starts: int = 6, backend: str = "cpu-f64") -> np.ndarray:
    y = synthetic_trace()
    norm = float(np.sum(y * y))
    spec = {"model": "martins1998", "protocol": PROTOCOL}
    # batch 1 for the optimiser's single points, batch `starts` for the vmapped start points
    f = hbjax.objective(hb.Session(spec, NAMES, target=y, backend=backend))
    fb = hbjax.objective(hb.Session(spec, NAMES, target=y, batch=starts, backend=backend))
    ref = jnp.asarray(REFERENCE)

    def cost(theta):
        return f(ref * jnp.exp(theta)) / norm

    value_and_grad = jax.jit(jax.value_and_grad(cost))
    rng = np.random.default_rng(7 ^ 0x5EED)
    thetas = rng.uniform(np.log(0.5), np.log(2.0), size=(starts, 4))
    # all start points in ONE batched session call
    start_costs = jax.vmap(lambda t: fb(ref * jnp.exp(t)) / norm)(jnp.asarray(thetas))
    print("start costs:", np.asarray(start_costs))
    best = None
    for theta0 in thetas:
        r = minimize(
            lambda t: tuple(np.asarray(v) for v in value_and_grad(jnp.asarray(t))),
            theta0,
            jac=True,
            method="L-BFGS-B",
            bounds=[(-BOUND, BOUND)] * 4,
        )
        if best is None or r.fun < best.fun:
            best = r
    p = REFERENCE * np.exp(best.x)
    print(f"best cost {best.fun:.3e}")
    for q, name in enumerate(NAMES):
        print(f"{name:<10} truth {TRUTH[q]:>10.6f} recovered {p[q]:>10.6f} ({100 * (p[q] - TRUTH[q]) / TRUTH[q]:+.3f} %)")
    return p


if __name__ == "__main__":
    main()
