"""The planetary gear set: sun, identical equally spaced planets, ring; its meshes' contact paths."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.checks import concrete_all, concrete_values, require_int
from .._core.custom_types import Array, MeshName, Scalar
from .contact import MeshGeometry, check_interference, contact_path, path_radii
from .gear import SpurGear


class PlanetaryGears(eqx.Module):
    """The gears of a planetary stage: sun, identical planets, ring.

    **Arguments:**

    - `sun`, `planet`: external `SpurGear`s.
    - `ring`: internal `SpurGear`.
    - `n_planets`: number of equally spaced planets $N$ (static).

    Checks (ValueError at construction): same module and pressure angle;
    coaxiality $z_r = z_s + 2 z_p$ with zero-sum shifts; equal-spacing
    assembly $(z_s + z_r)/N \\in \\mathbb{Z}$; adjacent planets' tip circles
    clear each other; both contact ratios $\\ge 1$; no involute interference.
    """

    sun: SpurGear
    planet: SpurGear
    ring: SpurGear
    n_planets: int = eqx.field(static=True)

    def __check_init__(self):
        require_int("n_planets", self.n_planets, 1)
        if self.sun.internal or self.planet.internal or not self.ring.internal:
            raise ValueError(
                "gear kinds are invalid: sun and planet must be external and ring internal "
                f"(got sun.internal={self.sun.internal}, planet.internal={self.planet.internal}, "
                f"ring.internal={self.ring.internal})."
            )
        zs, zp, zr = self.sun.n_teeth, self.planet.n_teeth, self.ring.n_teeth
        if zr != zs + 2 * zp:
            raise ValueError(
                f"ring n_teeth={zr} is invalid: coaxiality requires z_r = z_s + 2 z_p = "
                f"{zs} + 2*{zp} = {zs + 2 * zp} (zero-sum profile shifts)."
            )
        if (zs + zr) % self.n_planets != 0:
            raise ValueError(
                f"n_planets={self.n_planets} is invalid: equally spaced planets assemble only if "
                f"(z_s + z_r)/N is an integer; (z_s + z_r) = {zs + zr}."
            )
        for name in ("module", "pressure_angle"):
            vals = concrete_all(*(getattr(g, name) for g in (self.sun, self.planet, self.ring)))
            if vals is None:
                continue
            if not (
                np.allclose(vals[0], vals[1], rtol=1e-12, atol=0)
                and np.allclose(vals[0], vals[2], rtol=1e-12, atol=0)
            ):
                raise ValueError(
                    f"{name} is invalid: sun, planet and ring must share it (got {[float(v) for v in vals]})."
                )
        xs, xp, xr = (concrete_values(g.profile_shift) for g in (self.sun, self.planet, self.ring))
        if xs is not None and xp is not None and xr is not None:
            if abs(float(xs + xp)) > 1e-12 or abs(float(xr - xp)) > 1e-12:
                raise ValueError(
                    f"profile_shift is invalid: a planetary set needs zero-sum shifts "
                    f"x_s + x_p = 0 and x_r = x_p (got x_s={float(xs)}, x_p={float(xp)}, "
                    f"x_r={float(xr)})."
                )
        a = concrete_values(self.center_distance)
        rap = concrete_values(self.planet.tip_radius)
        if a is not None and rap is not None and self.n_planets > 1:
            gap = 2 * a * math.sin(math.pi / self.n_planets) - 2 * rap
            if np.any(gap <= 0):
                raise ValueError(
                    f"n_planets={self.n_planets} is invalid: adjacent planets overlap; the rule "
                    f"2 a sin(pi/N) > 2 r_a,p fails ({float(2 * a * math.sin(math.pi / self.n_planets)):.6g}"
                    f" m <= {float(2 * rap):.6g} m)."
                )
        for mesh in ("sun", "ring"):
            geo = contact_path(self.sun, self.planet, self.ring, mesh)
            eps = concrete_values(geo.contact_ratio)
            if eps is not None and np.any(eps < 1.0):
                raise ValueError(
                    f"contact ratio of the {mesh} mesh = {float(eps):.6g} is invalid: it must be "
                    ">= 1 for continuous motion."
                )
            check_interference(self.sun, self.planet, self.ring, mesh)

    @property
    def center_distance(self) -> Scalar:
        """Sun–planet (= planet–ring) centre distance $a = m(z_s + z_p)/2$ (m)."""
        return self.sun.pitch_radius + self.planet.pitch_radius

    @property
    def planet_angles(self) -> Array:
        """Planet position angles $\\psi_n = 2\\pi(n-1)/N$ (rad)."""
        return 2 * jnp.pi * jnp.arange(self.n_planets) / self.n_planets


def mesh_geometry(gears: PlanetaryGears, mesh: MeshName) -> MeshGeometry:
    """Contact path of the sun–planet (`"sun"`) or ring–planet (`"ring"`) mesh of `gears`.

    **Arguments:**

    - `gears`: the `PlanetaryGears`.
    - `mesh`: `"sun"` or `"ring"`.

    **Returns:** a `MeshGeometry` (see `contact_path` for the formulas).
    """
    return contact_path(gears.sun, gears.planet, gears.ring, mesh)


def contact_radii(gears: PlanetaryGears, mesh: MeshName, s):
    """Contact radii `(r_driver, r_driven)` (m) at path position `s` (m from the start of contact).

    (sun, planet) for the sun mesh and (planet, ring) for the ring mesh.
    """
    return path_radii(gears.sun, gears.planet, gears.ring, mesh, s)


def contact_ratio(gears: PlanetaryGears, mesh: MeshName) -> Scalar:
    """Transverse contact ratio of the `"sun"` or `"ring"` mesh.

    External: $\\varepsilon = [\\sqrt{r_{a1}^2-r_{b1}^2} + \\sqrt{r_{a2}^2-r_{b2}^2} - a\\sin\\alpha]/p_b$;
    internal: $\\varepsilon = [\\sqrt{r_{a,p}^2-r_{b,p}^2} - \\sqrt{r_{a,r}^2-r_{b,r}^2} + a\\sin\\alpha]/p_b$.
    """
    return mesh_geometry(gears, mesh).contact_ratio
