"""Chebyshev interpolation of smooth functions on an interval (jittable, differentiable).

Used to evaluate the energy-method pair stiffness and the ring's structural
stiffness cheaply inside the ODE right-hand side: the expensive functions
are sampled once per solve at Chebyshev points (so the coefficients carry
the parameters' gradients) and evaluated by Clenshaw's recurrence.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .custom_types import Array


class Chebyshev(eqx.Module):
    """$f(x) \\approx \\sum_k c_k T_k(\\xi)$, $\\xi = (2x - a - b)/(b - a)$, on $[a, b]$."""

    coefficients: Array
    lower: Array
    upper: Array

    def __call__(self, x):
        xi = (2.0 * x - self.lower - self.upper) / (self.upper - self.lower)
        c = self.coefficients
        # Clenshaw's recurrence: polynomial operations only (smooth at the ends).
        b1 = jnp.zeros_like(xi)
        b2 = jnp.zeros_like(xi)
        for k in range(c.shape[0] - 1, 0, -1):
            b1, b2 = 2.0 * xi * b1 - b2 + c[k], b1
        return xi * b1 - b2 + c[0]

    def scaled(self, factor) -> "Chebyshev":
        """$f$ times `factor` (the coefficients scaled)."""
        return Chebyshev(self.coefficients * factor, self.lower, self.upper)


def chebyshev_points(lower, upper, degree: int):
    """The `degree` + 1 Chebyshev points of the first kind on $[a, b]$ = [`lower`, `upper`]."""
    n = degree + 1
    nodes = np.cos(np.pi * (np.arange(n) + 0.5) / n)
    return 0.5 * (lower + upper) + 0.5 * (upper - lower) * nodes


def chebyshev_from_values(values, lower, upper) -> Chebyshev:
    """The interpolant through `values` (n,) at the `chebyshev_points` of degree n - 1 on [`lower`, `upper`]."""
    n = values.shape[0]
    theta = np.pi * (np.arange(n) + 0.5) / n
    # Discrete cosine transform as a fixed matrix: c_j = (2/n) sum_k f_k cos(j theta_k).
    basis = jnp.asarray(np.cos(np.outer(np.arange(n), theta)) * (2.0 / n), dtype=values.dtype)
    coefficients = basis @ values
    coefficients = coefficients.at[0].multiply(0.5)
    return Chebyshev(coefficients, jnp.asarray(lower), jnp.asarray(upper))


def chebyshev_fit(f, lower, upper, degree: int) -> Chebyshev:
    """Interpolate `f` (vectorised over a 1-D array) at `degree` + 1 Chebyshev points of the first kind."""
    return chebyshev_from_values(f(chebyshev_points(lower, upper, degree)), lower, upper)
