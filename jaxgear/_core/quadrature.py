"""Fixed-order Gauss–Legendre quadrature (jittable, differentiable in the limits)."""

import functools

import jax.numpy as jnp
import numpy as np


@functools.cache
def gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the `order`-point Gauss–Legendre rule on $[-1, 1]$ (numpy, cached)."""
    x, w = np.polynomial.legendre.leggauss(order)
    return x, w


def integrate(f, a, b, order: int):
    """$\\int_a^b f$ by `order`-point Gauss–Legendre (`f` vectorised over the nodes).

    **Arguments:**

    - `f`: a function of a 1-D array of nodes, returning values with the
      nodes on the last axis (so several integrands can share one evaluation).
    - `a`, `b`: the limits (may be traced).
    - `order`: number of nodes (static).

    **Returns:** the integral, shape `f(t).shape[:-1]`.
    """
    x, w = gauss_legendre(order)
    half = 0.5 * (b - a)
    t = 0.5 * (a + b) + half * jnp.asarray(x)
    return half * jnp.sum(jnp.asarray(w) * f(t), axis=-1)
