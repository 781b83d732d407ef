"""hillbatch sessions as JAX functions.

:func:`objective` wraps a :class:`hillbatch.Session` as a JAX function
``f(x)`` of one candidate ``x`` ``(P,)`` (columns = ``session.vary``) that
returns the scalar objective, so that ``jax.grad(f)``, ``jax.value_and_grad``,
``jax.vmap(f)`` and their compositions work:

- the forward value runs through :func:`jax.pure_callback` with
  ``vmap_method="expand_dims"``: under ``jax.vmap`` the callback receives
  the whole batch ``(M, P)`` at once, which lands on the session's
  population axis (M candidates in calls of the session's batch B);
- the gradient is a :func:`jax.custom_vjp` whose forward pass asks the
  session for value and gradient together (forward-mode dual numbers on
  cpu-f64, the dual-number shader on the GPU) and whose backward pass
  multiplies the cotangent into it.

``f`` also takes ``(..., P)`` directly and returns ``(...)``. The result's
dtype is ``x``'s (float32 unless ``jax_enable_x64`` is on); the session
always computes in its backend's precision (f64 on cpu-f64).

jax is an optional dependency (``pip install hillbatch[jax]``).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

import jax
import jax.numpy as jnp

from . import Session

__all__ = ["objective"]


def objective(session: Session) -> Callable[[Any], Any]:
    """The session's objective as a differentiable, vmappable JAX function
    ``f(x (..., P)) -> (...)`` (see the module docs)."""
    p = len(session.vary)

    def host_value(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x)
        lead = x.shape[:-1]
        v = session.evaluate_many(x.reshape(-1, p).astype(np.float64))
        return v.reshape(lead).astype(x.dtype)

    def host_value_grad(x: np.ndarray) -> Any:
        x = np.asarray(x)
        lead = x.shape[:-1]
        v, g = session.evaluate_many(x.reshape(-1, p).astype(np.float64), gradient=True)
        return v.reshape(lead).astype(x.dtype), g.reshape(x.shape).astype(x.dtype)

    def check(x: Any) -> None:
        if x.ndim < 1 or x.shape[-1] != p:
            raise ValueError(
                f"`session.candidates`: got shape {tuple(x.shape)}; the last axis must hold the "
                f"{p} parameters ({', '.join(session.vary)})"
            )

    @jax.custom_vjp
    def f(x: Any) -> Any:
        x = jnp.asarray(x)
        check(x)
        out = jax.ShapeDtypeStruct(x.shape[:-1], x.dtype)
        return jax.pure_callback(host_value, out, x, vmap_method="expand_dims")

    def f_fwd(x: Any) -> Any:
        x = jnp.asarray(x)
        check(x)
        out = (jax.ShapeDtypeStruct(x.shape[:-1], x.dtype), jax.ShapeDtypeStruct(x.shape, x.dtype))
        v, g = jax.pure_callback(host_value_grad, out, x, vmap_method="expand_dims")
        return v, g

    def f_bwd(g: Any, ct: Any) -> Any:
        return (jnp.expand_dims(ct, -1) * g,)

    f.defvjp(f_fwd, f_bwd)
    return f
