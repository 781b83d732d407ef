"""hillbatch.jax: jax.grad equals the session's gradient; jax.vmap maps
onto the session's population axis."""

from __future__ import annotations

import numpy as np
import pytest

jax = pytest.importorskip("jax")  # jax is in the test requirements; CI installs it
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402

import hillbatch as hb  # noqa: E402
import hillbatch.jax as hbjax  # noqa: E402
from test_session import NAMES, SPEC, candidates, target  # noqa: E402


def test_grad_equals_session_gradient():
    s = hb.Session(SPEC, NAMES, target=target(201), backend="cpu-f64")
    f = hbjax.objective(s)
    x = candidates(1)[0]
    v_ref, g_ref = s(x)
    v, g = jax.value_and_grad(f)(jnp.asarray(x))
    assert float(v) == v_ref
    np.testing.assert_array_equal(np.asarray(g), g_ref)
    # through a JAX transformation: theta -> p = p_ref exp(theta)
    ref = jnp.asarray([1000.0, 0.1, 0.01, 0.04])
    theta = jnp.log(jnp.asarray(x) / ref)
    gt = jax.grad(lambda t: f(ref * jnp.exp(t)))(theta)
    np.testing.assert_allclose(np.asarray(gt), g_ref * x, rtol=1e-12)
    # jit
    np.testing.assert_array_equal(np.asarray(jax.jit(jax.grad(f))(jnp.asarray(x))), g_ref)


def test_vmap_batches_onto_population():
    s = hb.Session(SPEC, NAMES, batch=4, target=target(201), backend="cpu-f64")
    f = hbjax.objective(s)
    x = candidates(6)
    v_ref, g_ref = s.evaluate_many(x, gradient=True)
    np.testing.assert_array_equal(np.asarray(jax.vmap(f)(jnp.asarray(x))), v_ref)
    np.testing.assert_array_equal(np.asarray(jax.vmap(jax.grad(f))(jnp.asarray(x))), g_ref)
    # (..., P) directly
    np.testing.assert_array_equal(np.asarray(f(jnp.asarray(x))), v_ref)


def test_float32_inputs_give_float32():
    s = hb.Session(SPEC, NAMES, target=target(201), backend="cpu-f64")
    f = hbjax.objective(s)
    x = jnp.asarray(candidates(1)[0], dtype=jnp.float32)
    assert f(x).dtype == jnp.float32
    assert jax.grad(f)(x).dtype == jnp.float32
