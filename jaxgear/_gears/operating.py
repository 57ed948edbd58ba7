"""Where a planetary set's meshes work: the operating pressure angle and centre distance.

With profile shifts the meshes no longer work at the standard pressure angle $\\alpha$ and
centre distance $a = m(z_s + z_p)/2$. Backlash-free meshing at the operating pitch circles
gives (ISO 21771:2007, the centre distance of shifted gears; e.g. Niemann & Winter,
*Maschinenelemente* II, §21)

$$\\operatorname{inv}\\alpha_w = \\operatorname{inv}\\alpha + 2\\tan\\alpha\\,\\frac{x_s + x_p}{z_s + z_p}
  \\ \\text{(sun–planet)},\\qquad
  \\operatorname{inv}\\alpha_w = \\operatorname{inv}\\alpha + 2\\tan\\alpha\\,\\frac{x_r - x_p}{z_r - z_p}
  \\ \\text{(planet–ring)},$$

$a_w = a\\cos\\alpha/\\cos\\alpha_w$ and the operating pitch radii $r_w = r\\cos\\alpha/\\cos\\alpha_w$
(the base circles do not move). A planet's two meshes share its centre distance, and with
$z_r = z_s + 2z_p$ (coaxiality) they do exactly when $x_r - x_p = x_s + x_p$: both meshes
then work at the same $\\alpha_w$. Zero-sum shifts ($x_s + x_p = 0$, $x_r = x_p$) give
$\\alpha_w = \\alpha$ and $a_w = a$ exactly.
"""

import jax
import numpy as np

from .._core.checks import namespace
from .._core.custom_types import Scalar
from .gear import SpurGear

#: Newton steps for $\\alpha_w$ from $\\alpha$ (quadratic convergence; 1e-16 in 5 for |x_s + x_p| <= 1.5).
NEWTON_STEPS = 8


def operating_pressure_angle(sun: SpurGear, planet: SpurGear) -> Scalar:
    """The sun–planet mesh's operating pressure angle $\\alpha_w$ (rad): the planet–ring mesh's too
    under the shift rule of the planetary set (module docstring).

    Newton's method on $\\operatorname{inv}\\alpha_w$ from $\\alpha$, so that zero-sum shifts give
    $\\alpha$ itself, bit for bit; differentiable in every shift, the module and the pressure angle.
    """
    alpha = planet.pressure_angle
    xp = namespace(alpha, sun.profile_shift, planet.profile_shift)
    t = xp.tan(alpha)
    target = (t - alpha) + 2 * t * (sun.profile_shift + planet.profile_shift) / (sun.n_teeth + planet.n_teeth)

    def step(_, a):
        return a - ((xp.tan(a) - a) - target) / xp.tan(a) ** 2

    if xp is np:
        a = alpha
        for _ in range(NEWTON_STEPS):
            a = step(None, a)
        return a
    # One loop in the program, not its steps unrolled (a smaller program to trace and compile).
    return jax.lax.fori_loop(0, NEWTON_STEPS, step, xp.asarray(alpha, dtype=xp.result_type(alpha, target)))


def operating_ratio(sun: SpurGear, planet: SpurGear) -> Scalar:
    """$\\cos\\alpha / \\cos\\alpha_w$: operating over standard centre distance and pitch radii (1 for zero-sum shifts)."""
    alpha, alpha_w = planet.pressure_angle, operating_pressure_angle(sun, planet)
    xp = namespace(alpha, alpha_w)
    return xp.cos(alpha) / xp.cos(alpha_w)


def operating_center_distance(sun: SpurGear, planet: SpurGear) -> Scalar:
    """The operating centre distance $a_w = (r_s + r_p)\\cos\\alpha/\\cos\\alpha_w$ (m)."""
    return (sun.pitch_radius + planet.pitch_radius) * operating_ratio(sun, planet)
