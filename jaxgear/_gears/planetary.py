"""The planetary gear set: sun, identical equally spaced planets, ring; its meshes' contact paths."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.checks import check_once, concrete_all, concrete_values, require_int
from .._core.custom_types import Array, MeshName, Scalar
from .contact import MeshGeometry, check_interference, contact_path, path_radii
from .gear import SpurGear
from .operating import operating_center_distance, operating_pressure_angle


class PlanetaryGears(eqx.Module):
    """The gears of a planetary stage: sun, identical planets, ring.

    **Arguments:**

    - `sun`, `planet`: external `SpurGear`s.
    - `ring`: internal `SpurGear`.
    - `n_planets`: number of equally spaced planets $N$ (static).

    Checks (ValueError at construction): same module and pressure angle;
    coaxiality $z_r = z_s + 2 z_p$, with shifts that give both meshes of a planet one
    centre distance, $x_r - x_p = x_s + x_p$ (`operating.py`; zero-sum shifts are the case
    $x_s + x_p = 0$); equal-spacing assembly $(z_s + z_r)/N \\in \\mathbb{Z}$; adjacent
    planets' tip circles clear each other; every tip clears the mating root circle; both
    contact ratios $\\ge 1$; no involute or fillet interference.
    """

    sun: SpurGear
    planet: SpurGear
    ring: SpurGear
    n_planets: int = eqx.field(static=True)

    def __check_init__(self):
        check_once(self, self._check)

    def _check(self):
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
                f"{zs} + 2*{zp} = {zs + 2 * zp}."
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
            if abs(float((xr - xp) - (xs + xp))) > 1e-12:
                raise ValueError(
                    f"profile_shift is invalid: both meshes of a planet share one centre distance only "
                    f"if x_r - x_p = x_s + x_p (got x_s={float(xs)}, x_p={float(xp)}, x_r={float(xr)}; "
                    f"remedy: the ring's profile_shift x_r = x_s + 2 x_p = {float(xs + 2 * xp):.6g})."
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
        if a is not None:
            self._check_clearances(float(np.asarray(a)))
        for mesh in ("sun", "ring"):
            geo = contact_path(self.sun, self.planet, self.ring, mesh)
            eps = concrete_values(geo.contact_ratio)
            if eps is not None and np.any(eps < 1.0):
                raise ValueError(
                    f"contact ratio of the {mesh} mesh = {float(eps):.6g} is invalid: it must be "
                    ">= 1 for continuous motion."
                )
            check_interference(self.sun, self.planet, self.ring, mesh)

    def _check_clearances(self, a: float) -> None:
        # Every tip clears the mating gear's root circle at the operating centre distance
        # (shifts that add up raise a, shifts that cancel below zero-sum lower it).
        radii = {
            (g, kind): concrete_values(getattr(getattr(self, g), f"{kind}_radius"))
            for g in ("sun", "planet", "ring")
            for kind in ("tip", "root")
        }
        if any(v is None for v in radii.values()):
            return
        r = {k: float(np.asarray(v)) for k, v in radii.items()}
        pairs = (
            ("sun", "planet", a - r[("sun", "tip")] - r[("planet", "root")]),
            ("planet", "sun", a - r[("planet", "tip")] - r[("sun", "root")]),
            ("planet", "ring", r[("ring", "root")] - a - r[("planet", "tip")]),
            ("ring", "planet", r[("ring", "tip")] - (a + r[("planet", "root")])),
        )
        for tip, root, clearance in pairs:
            if clearance <= 0:
                raise ValueError(
                    f"profile_shift is invalid: the {tip}'s tip reaches the {root}'s root circle "
                    f"(clearance {clearance * 1e3:.4g} mm at the operating centre distance {a * 1e3:.6g} mm; "
                    f"remedy: shorten the {tip}'s addendum_coefficient, or shift the profiles apart)."
                )

    @property
    def center_distance(self) -> Scalar:
        """Sun–planet (= planet–ring) operating centre distance
        $a_w = m(z_s + z_p)/2 \\cdot \\cos\\alpha/\\cos\\alpha_w$ (m; $m(z_s + z_p)/2$ for zero-sum shifts)."""
        return operating_center_distance(self.sun, self.planet)

    @property
    def operating_pressure_angle(self) -> Scalar:
        """The meshes' operating pressure angle $\\alpha_w$ (rad; the standard one for zero-sum shifts)."""
        return operating_pressure_angle(self.sun, self.planet)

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
