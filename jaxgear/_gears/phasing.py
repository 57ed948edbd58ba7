"""Mesh phasing between the planets and between each planet's sun and ring mesh."""

import jax.numpy as jnp
import numpy as np

from .._core.checks import namespace
from .._core.custom_types import Array
from .cutters import involute
from .planetary import PlanetaryGears, mesh_geometry


def flank_fraction(gears: PlanetaryGears):
    """$f$ (-): the mesh cycles a planet flank takes from a tooth centred on the line of centres
    to the operating pitch point (`mesh_phases`); exactly 1/4 for an unshifted planet."""
    p = gears.planet
    alpha, alpha_w = p.pressure_angle, gears.operating_pressure_angle
    xp = namespace(alpha, alpha_w, p.profile_shift)
    inv = involute(alpha, xp) - involute(alpha_w, xp)
    return 0.25 + (2 * p.profile_shift * xp.tan(alpha) + p.n_teeth * inv) / (2 * np.pi)


def mesh_phases(gears: PlanetaryGears) -> tuple[Array, Array]:
    """Mesh phases of every planet's sun and ring mesh at carrier-frame time 0.

    A mesh's phase $\\gamma \\in [0, 1)$ is the fraction of a mesh cycle since
    its newest tooth pair entered contact. Between planets (Parker & Lin 2004,
    J. Mech. Des. 126:365): $\\gamma_{sn} = \\gamma_{s1} - z_s\\psi_n/2\\pi$ and
    $\\gamma_{rn} = \\gamma_{r1} + z_r\\psi_n/2\\pi$ (mod 1); the signs follow from
    the sun turning one way and the ring the other in the carrier frame.
    Sun against ring of one planet: at time 0 a planet tooth is centred on the
    sun-side line of centres; its sun-mesh flank then reaches the sun-mesh pitch
    point after $f$ of a cycle, the planet's angular half-thickness at its operating
    pitch circle over its angular pitch,
    $f = z_p\\psi_w/2\\pi = 1/4 + (2x_p\\tan\\alpha + z_p(\\operatorname{inv}\\alpha - \\operatorname{inv}\\alpha_w))/2\\pi$
    ($1/4$ for an unshifted planet at the standard centre distance: tooth and space half a
    pitch each), and the ring-mesh flank, the other one of a tooth half a planet turn away,
    reaches the ring-mesh pitch point after $\\operatorname{frac}(z_p/2 - f)$. With
    $s_\\mathrm{pitch}$ the pitch point's distance from the start of contact,
    $\\gamma_{s1} = s_{\\mathrm{pitch},s}/p_b - f$ and
    $\\gamma_{r1} = s_{\\mathrm{pitch},r}/p_b - \\operatorname{frac}(z_p/2 - f)$.

    **Arguments:**

    - `gears`, the `PlanetaryGears`.

    **Returns:** `(gamma_sun, gamma_ring)`, each of shape `(n_planets,)`.
    """
    g = gears
    geo_s, geo_r = mesh_geometry(g, "sun"), mesh_geometry(g, "ring")
    zp = g.planet.n_teeth
    f = flank_fraction(g)
    g_s1 = geo_s.pitch_position / geo_s.base_pitch - f
    g_r1 = geo_r.pitch_position / geo_r.base_pitch - namespace(f).mod(zp / 2 - f, 1.0)
    # z psi_n / 2 pi = z (n-1) / N for equally spaced planets: reduce it modulo 1
    # exactly in integers before it meets floats.
    shift_s = np.asarray([(g.sun.n_teeth * n) % g.n_planets / g.n_planets for n in range(g.n_planets)])
    shift_r = np.asarray([(g.ring.n_teeth * n) % g.n_planets / g.n_planets for n in range(g.n_planets)])
    gamma_s = jnp.mod(g_s1 - shift_s, 1.0)
    gamma_r = jnp.mod(g_r1 + shift_r, 1.0)
    return gamma_s, gamma_r
