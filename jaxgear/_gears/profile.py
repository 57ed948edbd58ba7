"""Generated tooth profiles: the trochoidal fillet a cutter leaves below the involute.

A tooth is not an involute down to its root circle. Below the form circle the
flank is the envelope of the cutter's tip rounding (radius $\\rho$) as the
cutter rolls on the gear's generating pitch circle; that fillet is tangent
to the involute at the form circle and to the root circle at the root.

- **External gears: ISO 53 basic rack** (Litvin & Fuentes, *Gear Geometry
  and Applied Theory*, 2nd ed., 2004, ch. 10 and 22). The rack's reference
  line sits at $r + xm$ from the gear centre, its tip line at the root radius
  $r_f = r + xm - h_{a0}$ ($h_{a0} = h_f^* m$), its tip rounding
  $\\rho = \\rho^* m$ tangent to the tip line and the straight flank. Rolling
  the rack's line at distance $r$ on the pitch circle $r = mz/2$: the centre of
  the rounding sits at depth $b = h_{a0} - \\rho - xm$ below the rolling line
  and $u_c = \\pi m/4 - (h_{a0}-\\rho)\\tan\\alpha - \\rho/\\cos\\alpha$ from the
  rack tooth's centre line.
- **Internal gears: a pinion-type (shaper) cutter** with $z_0$ teeth, the
  same module and pressure angle, zero shift, tip rounding $\\rho^* m$. The
  ring's shift $x$ sets the cutting pressure angle
  $\\operatorname{inv}\\alpha_{w0} = \\operatorname{inv}\\alpha + 2x\\tan\\alpha/(z-z_0)$
  and centre distance $a_0 = (r-r_0)\\cos\\alpha/\\cos\\alpha_{w0}$; the cutter's
  tip radius $r_{a0} = r_f - a_0$ cuts the ring's root circle
  $r_f = r + (h_f^* + x)m$.

In both cases the generating motion is a rolling of pitch curves with the
pitch point $P$ as instantaneous centre, so the fillet point of roll angle
$\\varphi$ is the point of the tip rounding on the line from $P$ through the
rounding's centre $C$, on the far side from $P$:
$E(\\varphi) = C + \\rho\\,(C - P)/|C - P|$, expressed in the gear's frame.
The fillet runs from the root ($C$ on the line of centres) to the form point
(where the envelope direction is the cutter flank's normal at the rounding's
tangency point).

Profile points are returned in polar form about the gear centre: radius $R$
and the tooth's half-angle $\\beta$ (angle from the tooth's centre line to
the flank point), the convention of `SpurGear.half_tooth_angle`.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._core.custom_types import Array, Scalar
from .._core.program import program
from .cutters import ShaperCutter, rack_undercut
from .gear import SpurGear

NEWTON_STEPS = 12  # the shaper's form point; quadratic convergence from the rack estimate


class Fillet(eqx.Module):
    """The generated fillet of one tooth flank (see the module docstring).

    **Attributes:**

    - `phi_root`, `phi_form`: the roll angles (rad) of the generating motion
      at the root circle and at the form circle.
    - `root_radius`, `form_radius`: the radii there (m).
    - `root_half_angle`: the tooth's half-angle at the root circle, where the
      fillet leaves it ($\\theta_f$ of Sainsot et al. 2004) (rad).
    - `undercut`: the rack's straight flank ends below the interference
      point (external gears only; always False for internal gears).
    """

    gear: SpurGear
    phi_root: Array
    phi_form: Array
    root_radius: Array
    form_radius: Array
    root_half_angle: Array
    undercut: Array
    cutter: ShaperCutter | None = None  # internal gears: the set-up, computed once

    def point(self, phi) -> tuple[Array, Array]:
        """Radius (m) and half-angle (rad) of the fillet point of roll angle `phi`."""
        if self.gear.internal:
            return _shaper_point(self.gear, phi, self.cutter)
        return _rack_point(self.gear, phi)

    def at(self, t) -> tuple[Array, Array]:
        """Radius and half-angle at fraction `t` of the fillet (0 at the root, 1 at the form circle)."""
        return self.point(self.phi_root + t * (self.phi_form - self.phi_root))


def _rot(angle, x, y):
    c, s = jnp.cos(angle), jnp.sin(angle)
    return c * x - s * y, s * x + c * y


# --- external gear, ISO 53 basic rack --------------------------------------------------------------


def _rack(gear: SpurGear):
    m, a0 = gear.module, gear.pressure_angle
    rho = gear.fillet_radius_coefficient * m
    depth_centre = gear.dedendum_coefficient * m - rho  # below the rack's reference line
    b = depth_centre - gear.profile_shift * m  # below the rolling line
    u_c = jnp.pi * m / 4 - depth_centre * jnp.tan(a0) - rho / jnp.cos(a0)
    return rho, b, u_c


def _rack_point(gear: SpurGear, phi):
    r = gear.pitch_radius
    rho, b, u_c = _rack(gear)
    # Fixed frame: gear centre at the origin, pitch point P = (0, r); the rack has moved r phi.
    a = u_c + r * phi
    length = jnp.sqrt(a**2 + b**2)
    ex = a + rho * a / length
    ey = (r - b) - rho * b / length
    # The gear has turned by -phi: its frame sees the point turned by +phi (polar angle from the
    # space centre, clockwise, decreases by phi).
    radius = jnp.sqrt(ex**2 + ey**2)
    psi = jnp.arctan2(ex, ey) - phi
    return radius, jnp.pi / gear.n_teeth - psi


def _rack_fillet(gear: SpurGear) -> Fillet:
    r, a0 = gear.pitch_radius, gear.pressure_angle
    rho, b, u_c = _rack(gear)
    phi_root = -u_c / r
    phi_form = (b / jnp.tan(a0) - u_c) / r
    undercut = rack_undercut(
        gear.n_teeth, a0, gear.profile_shift, gear.dedendum_coefficient, gear.fillet_radius_coefficient
    )
    root_r, root_beta = _rack_point(gear, phi_root)
    form_r, _ = _rack_point(gear, phi_form)
    return Fillet(gear, phi_root, phi_form, root_r, form_r, root_beta, undercut)


# --- internal gear, pinion-type cutter ---------------------------------------------------------------


def _shaper_frame(gear: SpurGear, cutter: ShaperCutter, phi):
    # Fixed frame: ring centre at the origin, cutter centre (0, a0), pitch point (0, r_w). The ring
    # turns by phi, the cutter by phi z / z0 in the same sense.
    phi0 = phi * gear.n_teeth / gear.cutter_teeth
    cx, cy = _rot(phi0, cutter.centre[0], cutter.centre[1])
    return phi0, cx, cy + cutter.centre_distance


def _shaper_point(gear: SpurGear, phi, cutter: ShaperCutter | None = None):
    cutter = gear.shaper() if cutter is None else cutter
    rho = cutter.rounding
    _, cx, cy = _shaper_frame(gear, cutter, phi)
    dx, dy = cx, cy - cutter.pitch_radius
    length = jnp.sqrt(dx**2 + dy**2)
    ex, ey = cx + rho * dx / length, cy + rho * dy / length
    radius = jnp.sqrt(ex**2 + ey**2)
    psi = jnp.arctan2(ex, ey) + phi  # the ring's frame sees the point turned back by phi
    return radius, jnp.pi / gear.n_teeth - psi


def _shaper_mismatch(gear: SpurGear, cutter: ShaperCutter, phi):
    # Angle from the envelope direction (C - P) to the cutter flank's normal at the tangency point:
    # zero at the form point.
    phi0, cx, cy = _shaper_frame(gear, cutter, phi)
    nx, ny = _rot(phi0, cutter.tangency[0] - cutter.centre[0], cutter.tangency[1] - cutter.centre[1])
    dx, dy = cx, cy - cutter.pitch_radius
    return jnp.arctan2(dx * ny - dy * nx, dx * nx + dy * ny)


def _shaper_fillet(gear: SpurGear) -> Fillet:
    cutter = gear.shaper()
    z, z0 = gear.n_teeth, gear.cutter_teeth
    phi_root = jnp.arctan2(cutter.centre[0], cutter.centre[1]) * z0 / z
    # The rack's estimate (rounding centre b beyond the rolling circle), then Newton on the mismatch.
    b = cutter.centre_distance + jnp.sqrt(jnp.sum(cutter.centre**2)) - cutter.pitch_radius
    alpha_w = jnp.arccos(gear.base_radius / cutter.pitch_radius)
    phi = phi_root - b / jnp.tan(alpha_w) / cutter.pitch_radius
    mismatch = lambda p: _shaper_mismatch(gear, cutter, p)  # noqa: E731

    def newton(_, phi):
        value, slope = jax.jvp(mismatch, (phi,), (jnp.ones_like(phi),))
        return phi - value / slope

    # One loop, not unrolled: traced and compiled once (the program's size no longer grows with
    # the steps; a first mesh-stiffness call compiles faster).
    phi = jax.lax.fori_loop(0, NEWTON_STEPS, newton, phi)
    root_r, root_beta = _shaper_point(gear, phi_root, cutter)
    form_r, _ = _shaper_point(gear, phi, cutter)
    return Fillet(gear, phi_root, phi, root_r, form_r, root_beta, jnp.zeros((), bool), cutter)


def fillet(gear: SpurGear) -> Fillet:
    """The generated fillet of `gear`: ISO 53 rack for external gears, pinion-type cutter for internal ones."""
    return _shaper_fillet(gear) if gear.internal else _rack_fillet(gear)


class ToothProfile(eqx.Module):
    """One tooth's generated profile, sampled: root land, fillet, involute, tip land.

    **Attributes:**

    - `radius`, `half_angle`: the flank from the tooth-space centre on the root
      circle to the tooth's centre line on the tip circle (m, rad; the other
      flank is the mirror image $-\\beta$).
    - `segment`: 0 root land, 1 fillet, 2 involute, 3 tip land, per point.
    - `root_radius`, `form_radius`, `base_radius`, `tip_radius` (m),
      `root_half_angle` $\\theta_f$ (rad), `undercut` (bool): from the generation.
    """

    radius: Array
    half_angle: Array
    segment: Array
    root_radius: Array
    form_radius: Array
    base_radius: Scalar
    tip_radius: Scalar
    root_half_angle: Array
    undercut: Array

    def xy(self) -> tuple[Array, Array]:
        """Cartesian points (m) of the flank, tooth centre line along +y, flank at x > 0."""
        return self.radius * jnp.sin(self.half_angle), self.radius * jnp.cos(self.half_angle)


@program  # one compiled program per tooth count: op-by-op, the cutter's Newton steps cost seconds
def tooth_profile(gear: SpurGear, n: int = 64) -> ToothProfile:
    """Sample the generated profile of one flank of `gear` (`n` points per segment, static).

    **Returns:** a `ToothProfile`. For an internal gear the root circle is the
    outer one: the flank runs from the root (large radius) inwards to the tip.
    """
    f = fillet(gear)
    t = jnp.linspace(0.0, 1.0, n)
    space_half = jnp.pi / gear.n_teeth
    # Root land: from the space centre (half-angle pi/z) to the fillet's start.
    land_beta = space_half + t * (f.root_half_angle - space_half)
    land_r = jnp.full_like(t, f.root_radius)
    fil_r, fil_beta = f.at(t)
    inv_r = f.form_radius + t * (gear.tip_radius - f.form_radius)
    inv_beta = gear.half_tooth_angle(gear.pressure_angle_at(inv_r))
    tip_beta = inv_beta[-1] * (1.0 - t)
    tip_r = jnp.full_like(t, gear.tip_radius)
    return ToothProfile(
        radius=jnp.concatenate([land_r, fil_r[1:], inv_r[1:], tip_r[1:]]),
        half_angle=jnp.concatenate([land_beta, fil_beta[1:], inv_beta[1:], tip_beta[1:]]),
        segment=jnp.concatenate(
            [jnp.zeros(n, int), jnp.ones(n - 1, int), jnp.full(n - 1, 2), jnp.full(n - 1, 3)]
        ),
        root_radius=f.root_radius,
        form_radius=f.form_radius,
        base_radius=gear.base_radius,
        tip_radius=gear.tip_radius,
        root_half_angle=f.root_half_angle,
        undercut=f.undercut,
    )
