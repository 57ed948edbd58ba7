"""Dynamic parameter sets of a planetary stage: members, damping, operating point.

Lumped-parameter model of Lin & Parker (1999, J. Vib. Acoust. 121:316) in the
carrier frame. Rotations are carried as $u = r\\theta$ (m): base radius for the
gears, centre distance for the carrier. So inertias enter as the
"rotational masses" $I/r^2$ (kg) and torsional stiffnesses in N/m.
"""

import equinox as eqx

from .._core.checks import as_float
from .._core.custom_types import Array
from .._core.schema import NONNEGATIVE, POSITIVE, check_fields, declare


class CentralMember(eqx.Module):
    """Sun, ring or carrier: translations $x, y$ on supports, rotation $u$.

    **Arguments:**

    - `mass` (kg).
    - `rotational_mass` $I/r^2$ (kg).
    - `support_stiffness`, the same in $x$ and $y$ (N/m).
    - `torsional_stiffness` on $u$ (N/m).
    """

    mass: Array = eqx.field(converter=as_float, metadata=declare("mass", POSITIVE, "mass"))
    rotational_mass: Array = eqx.field(
        converter=as_float,
        metadata=declare(
            "mass", POSITIVE, "rotational mass I/r^2 (r: base radius; centre distance for the carrier)"
        ),
    )
    support_stiffness: Array = eqx.field(
        converter=as_float, metadata=declare("stiffness", NONNEGATIVE, "radial support stiffness")
    )
    torsional_stiffness: Array = eqx.field(
        converter=as_float, metadata=declare("stiffness", NONNEGATIVE, "torsional stiffness on u")
    )

    def __check_init__(self):
        check_fields(self)


class PlanetMember(eqx.Module):
    """A planet: radial $\\zeta$, tangential $\\eta$ and rotation $u$ on its carrier bearing.

    **Arguments:**

    - `mass` (kg).
    - `rotational_mass` $I/r_b^2$ (kg).
    - `bearing_stiffness` $k_p$, isotropic (N/m).
    """

    mass: Array = eqx.field(
        converter=as_float, metadata=declare("mass", POSITIVE, "mass", label="planet mass")
    )
    rotational_mass: Array = eqx.field(
        converter=as_float,
        metadata=declare("mass", POSITIVE, "rotational mass I/r_b^2", label="planet rotational_mass"),
    )
    bearing_stiffness: Array = eqx.field(
        converter=as_float, metadata=declare("stiffness", NONNEGATIVE, "bearing stiffness k_p, isotropic")
    )

    def __check_init__(self):
        check_fields(self)


class StageDynamics(eqx.Module):
    """Inertia, supports and damping of the stage.

    **Arguments:**

    - `sun`, `ring`, `carrier`: `CentralMember`s; `planet`: `PlanetMember`.
    - `mesh_damping_ratio` $\\zeta_m$: each mesh has $c = 2\\zeta_m\\sqrt{\\bar k m_{eq}}$
      with its cycle-mean stiffness $\\bar k$ and the rotational masses in series.
    - `support_damping_ratio` $\\zeta_b$: every support and bearing spring $k$ on
      mass $m$ gets $c = 2\\zeta_b\\sqrt{k m}$.
    - `ring_rotation_held` (static): the ring's $u$ is removed (bolted ring);
      otherwise it rotates on `ring.torsional_stiffness`.
    """

    sun: CentralMember
    ring: CentralMember
    carrier: CentralMember
    planet: PlanetMember
    mesh_damping_ratio: Array = eqx.field(
        converter=as_float, metadata=declare("one", NONNEGATIVE, "mesh damping ratio zeta_m")
    )
    support_damping_ratio: Array = eqx.field(
        converter=as_float, metadata=declare("one", NONNEGATIVE, "support and bearing damping ratio zeta_b")
    )
    ring_rotation_held: bool = eqx.field(static=True, default=True)

    def __check_init__(self):
        check_fields(self)


class OperatingPoint(eqx.Module):
    """Speed and torque.

    **Arguments:**

    - `input_speed`, the sun's speed, ring fixed (rad/s).
    - `input_torque` on the sun (N·m). The carrier carries the load torque $T_{in}(1 + z_r/z_s)$.
    """

    input_speed: Array = eqx.field(
        converter=as_float, metadata=declare("speed", POSITIVE, "sun speed, ring fixed")
    )
    input_torque: Array = eqx.field(
        converter=as_float, metadata=declare("torque", POSITIVE, "torque on the sun")
    )

    def __check_init__(self):
        check_fields(self)
