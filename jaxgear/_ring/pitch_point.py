"""The unit mesh force on a ring tooth at its pitch point A (paper Fig. 6), which both ring models load.

Contact at the pitch point A, off the tooth centre line by the tooth's half-thickness angle
$\\beta_A$; the force along the line of action, at $\\alpha_A + \\beta_A$ to $e_t$.
"""

import jax.numpy as jnp

from .._core.custom_types import Array
from .._gears.gear import SpurGear


def pitch_point_force(ring_gear: SpurGear) -> tuple[Array, Array, Array, Array]:
    """`(a_x, a_y, f_r, f_t)`: A in the tooth's frame (m; $x$ along its centre line from the ring
    centre) and the unit mesh force's radial and tangential components (-)."""
    alpha_a = ring_gear.pressure_angle
    r_a = ring_gear.pitch_radius
    beta_a = ring_gear.half_tooth_angle(alpha_a)
    a_x, a_y = r_a * jnp.cos(beta_a), r_a * jnp.sin(beta_a)
    return a_x, a_y, jnp.sin(alpha_a + beta_a), -jnp.cos(alpha_a + beta_a)
