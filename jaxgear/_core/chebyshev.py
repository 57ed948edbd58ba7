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


def chebyshev_fit(f, lower, upper, degree: int) -> Chebyshev:
    """Interpolate `f` (vectorised over a 1-D array) at `degree` + 1 Chebyshev points of the first kind."""
    n = degree + 1
    k = np.arange(n)
    theta = np.pi * (k + 0.5) / n
    nodes = jnp.asarray(np.cos(theta))
    x = 0.5 * (lower + upper) + 0.5 * (upper - lower) * nodes
    values = f(x)
    # Discrete cosine transform as a fixed matrix: c_j = (2/n) sum_k f_k cos(j theta_k).
    basis = jnp.asarray(np.cos(np.outer(np.arange(n), theta)) * (2.0 / n))
    coefficients = basis @ values
    coefficients = coefficients.at[0].multiply(0.5)
    return Chebyshev(coefficients, jnp.asarray(lower), jnp.asarray(upper))
