"""The contact path of a sun–planet or ring–planet mesh along its line of action.

Functions of the three gears (sun, planet, ring) only, so that the planetary
set (`planetary.py`) can check its contact ratios and interference with them.
"""

import equinox as eqx
import numpy as np

from .._core.checks import concrete_values, namespace
from .._core.custom_types import MeshName, Scalar
from .gear import SpurGear, safe_sqrt
from .operating import operating_pressure_angle, operating_ratio


class MeshGeometry(eqx.Module):
    """Contact path of one mesh along its line of action (all in metres).

    `start` is the distance of the start of contact from the base-circle
    tangent point of the driving member (sun for the sun mesh, planet for the
    ring mesh); contact travels towards larger distances for `length`. The
    driving member's contact radius is $\\sqrt{r_{b,d}^2 + d^2}$, the driven's
    $\\sqrt{r_{b,n}^2 + (L_T \\mp d)^2}$ with `tangent_length` $L_T = a_w\\sin\\alpha_w$.
    """

    start: Scalar
    length: Scalar
    base_pitch: Scalar
    tangent_length: Scalar
    pitch_position: Scalar
    internal: bool = eqx.field(static=True)

    @property
    def contact_ratio(self) -> Scalar:
        """Transverse contact ratio $\\varepsilon_\\alpha = L / p_b$."""
        return self.length / self.base_pitch

    @property
    def double_contact_fraction(self) -> Scalar:
        """Fraction of a mesh cycle in which one more pair is in contact: $\\varepsilon - \\lfloor\\varepsilon\\rfloor$."""
        eps = self.contact_ratio
        return eps - namespace(eps).floor(eps)


def check_mesh_name(mesh: str) -> None:
    """ValueError unless `mesh` is `"sun"` or `"ring"`."""
    if mesh not in ("sun", "ring"):
        raise ValueError(f"mesh={mesh!r} is invalid: it must be 'sun' or 'ring'.")


def contact_path(sun: SpurGear, planet: SpurGear, ring: SpurGear, mesh: MeshName) -> MeshGeometry:
    """Contact path of the sun–planet (`"sun"`) or ring–planet (`"ring"`) mesh.

    Sun mesh (external, sun driving):
    $d_0 = a_w\\sin\\alpha_w - \\sqrt{r_{a,p}^2 - r_{b,p}^2}$,
    $d_1 = \\sqrt{r_{a,s}^2 - r_{b,s}^2}$.
    Ring mesh (internal; in the carrier frame the planet drives the ring):
    $d_0 = \\sqrt{r_{a,r}^2 - r_{b,r}^2} - a_w\\sin\\alpha_w$,
    $d_1 = \\sqrt{r_{a,p}^2 - r_{b,p}^2}$, with the operating pressure angle $\\alpha_w$ and
    centre distance $a_w$ of the set's shifts (`operating.py`; $\\alpha$ and $r_s + r_p$ for
    zero-sum shifts). The pitch point lies on the operating pitch circles
    $r_w = r\\cos\\alpha/\\cos\\alpha_w$.

    **Arguments:**

    - `sun`, `planet`, `ring`: the three `SpurGear`s.
    - `mesh`: `"sun"` or `"ring"`.

    **Returns:** a `MeshGeometry`.
    """
    check_mesh_name(mesh)
    alpha = operating_pressure_angle(sun, planet)
    ratio = operating_ratio(sun, planet)
    a = (sun.pitch_radius + planet.pitch_radius) * ratio
    xp = namespace(alpha, a, sun.profile_shift, planet.profile_shift, ring.profile_shift, ring.module)
    lt = a * xp.sin(alpha)
    tip_p = safe_sqrt(planet.tip_radius**2 - planet.base_radius**2)
    if mesh == "sun":
        tip_s = safe_sqrt(sun.tip_radius**2 - sun.base_radius**2)
        d0, d1 = lt - tip_p, tip_s
        pitch = sun.pitch_radius * ratio * xp.sin(alpha)
    else:
        tip_r = safe_sqrt(ring.tip_radius**2 - ring.base_radius**2)
        d0, d1 = tip_r - lt, tip_p
        pitch = planet.pitch_radius * ratio * xp.sin(alpha)
    return MeshGeometry(
        start=d0,
        length=d1 - d0,
        base_pitch=planet.base_pitch,
        tangent_length=lt,
        pitch_position=pitch - d0,
        internal=(mesh == "ring"),
    )


def path_radii(sun: SpurGear, planet: SpurGear, ring: SpurGear, mesh: MeshName, s):
    """Contact radii `(r_driver, r_driven)` (m) at path position `s` (m from the start of contact).

    (sun, planet) for the sun mesh and (planet, ring) for the ring mesh.
    """
    geo = contact_path(sun, planet, ring, mesh)
    d = geo.start + s
    xp = namespace(d, geo.tangent_length, ring.base_radius)
    if mesh == "sun":
        r1 = xp.sqrt(sun.base_radius**2 + d**2)
        r2 = xp.sqrt(planet.base_radius**2 + (geo.tangent_length - d) ** 2)
    else:
        r1 = xp.sqrt(planet.base_radius**2 + d**2)
        r2 = xp.sqrt(ring.base_radius**2 + (geo.tangent_length + d) ** 2)
    return r1, r2


def check_interference(sun: SpurGear, planet: SpurGear, ring: SpurGear, mesh: MeshName) -> None:
    """ValueError on involute or fillet interference of `mesh` (concrete values only)."""
    geo = contact_path(sun, planet, ring, mesh)
    start = concrete_values(geo.start)
    if start is None:
        return
    if np.any(start <= 0):
        driver = "sun" if mesh == "sun" else "planet"
        raise ValueError(
            f"{mesh} mesh is invalid: contact starts {float(start) * 1e3:.6g} mm before the base-circle "
            f"tangent point of the driving {driver} (involute interference; remedy: shorten the mating "
            "gear's addendum, addendum_coefficient, or give the driving gear a positive profile shift)."
        )
    r1, r2 = path_radii(sun, planet, ring, mesh, namespace(geo.length).stack([0.0 * geo.length, geo.length]))
    # Each gear's contact must stay on its involute: the mating gear's tip must not reach its fillet.
    if mesh == "sun":
        checks = [
            ("sun", "planet", r1[0], sun.form_radius_numpy(), ">="),
            ("planet", "sun", r2[1], planet.form_radius_numpy(), ">="),
        ]
    else:
        checks = [
            ("planet", "ring", r1[0], planet.form_radius_numpy(), ">="),
            ("ring", "planet", r2[1], ring.form_radius_numpy(), "<="),
        ]
    for who, mate, r, rf, op in checks:
        r, rf = float(np.asarray(r)), float(np.asarray(rf))
        bad = r < rf - 1e-12 if op == ">=" else r > rf + 1e-12
        if bad:
            side = "inside" if op == ">=" else "outside"
            raise ValueError(
                f"{mesh} mesh is invalid: the {who} contact reaches radius {r * 1e3:.6g} mm, {side} its "
                f"form radius {rf * 1e3:.6g} mm (rule: contact radius {op} form radius; fillet "
                f"interference: the {mate}'s tip reaches the {who}'s root fillet; remedy: lower the "
                f"{mate}'s addendum_coefficient, or shift the profiles, profile_shift)."
            )
