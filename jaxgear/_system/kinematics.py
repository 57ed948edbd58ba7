"""Kinematics of a planetary stage with the ring fixed: carrier speed, mesh period, nominal mesh force.

Lin & Parker (1999); every analysis layer reads them (the dynamics, the ring's
stresses, the design terms, the finite-element reference).
"""

import jax.numpy as jnp

from .._core.custom_types import Array
from .system import PlanetarySystem


def carrier_speed(system: PlanetarySystem) -> Array:
    """$\\Omega_c = \\omega_s z_s/(z_s + z_r)$ (rad/s), ring fixed."""
    g = system.gears
    return system.operating.input_speed * g.sun.n_teeth / (g.sun.n_teeth + g.ring.n_teeth)


def mesh_period(system: PlanetarySystem) -> Array:
    """Mesh period $T_m = 2\\pi/(z_r\\Omega_c)$ (s)."""
    return 2 * jnp.pi / (system.gears.ring.n_teeth * carrier_speed(system))


def nominal_mesh_force(system: PlanetarySystem) -> Array:
    """$F_{ref} = T_{in}/(N r_{b,s})$ (N): each sun mesh's share of the input torque."""
    return system.operating.input_torque / (system.n_planets * system.gears.sun.base_radius)
