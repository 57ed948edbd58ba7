"""Geometry of the finite-element ring structure: rim, sleeve, flange, bolts.

The flexible ring of Zhao, Shen, Shang & Li (PNTIM 2019) as a 3-D solid of
revolution (cylindrical coordinates $r, \\theta, z$; $z$ along the gear axis)::

        z
        ^
        |            bolt patch (pinned: u = 0 on it)
  z_3 --+                 . .
        |        +--------=====----+  flange, axial thickness t_f,
  z_2 --+        |  +--------------+  radially R_o - t ... R_fo
        |        |  |
        |        |  |  sleeve: wall t (radii R_o - t ... R_o), length H
        |        |  |
  z_1 --+  +-----+  |
        |  |        |
        |  |  rim   |  toothed rim: annulus from the root circle r_f to R_o,
        |  |        |  axial width B (the face width); teeth not modelled:
        |  |F->     |  the mesh force acts on the root surface r = r_f under
  0   --+  +--------+  the loaded tooth (one tooth pitch wide, over B)
        |
        +--+-----+--+----+----+---> r
          r_f R_o-t R_o  r_b  R_fo

    z_1 = B,  z_2 = B + H,  z_3 = B + H + t_f

The bolts sit on the flange's far face at radius $r_b$ (the bolt circle), at
$\\theta_j = 2\\pi j / n_b$; a bolt patch is the square of side `bolt_patch`
centred on the bolt, held in all three directions ("pinned": the patch is
small, so it restrains little rotation), or the whole far face is held
("clamped"). The flange dimensions are not given by the paper; the defaults
are a usual bolted flange for M12-M16 bolts on the paper stage's ~0.64 m
bolt circle (see `Flange`).
"""

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Flange:
    """The sleeve's bolted flange (not given by the paper; defaults stated here).

    **Arguments:**

    - `thickness`: axial thickness $t_f$ (m); default 12 mm.
    - `bolt_radius`: bolt-circle radius $r_b$ (m); default 0.32 m (the paper
      stage's ~0.64 m bolt circle).
    - `outer_radius`: flange outer radius $R_{fo}$ (m); default 0.335 m.
    - `bolt_patch`: side of the square held at each bolt (m); default 14 mm
      (an M12 bolt head).
    - `clamped`: hold the whole far face instead of the bolt patches.
    """

    thickness: float = 12e-3
    bolt_radius: float = 0.32
    outer_radius: float = 0.335
    bolt_patch: float = 14e-3
    clamped: bool = False


@dataclasses.dataclass(frozen=True)
class RingGeometry:
    """Dimensions of the ring structure (m, rad), read from a `PlanetarySystem`.

    Built by `ring_geometry(system, flange)`; every field is a plain float.
    """

    root_radius: float  # r_f
    outer_radius: float  # R_o
    face_width: float  # B
    sleeve_thickness: float  # t
    sleeve_height: float  # H
    flange: Flange
    n_bolts: int
    n_teeth: int
    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self):
        f = self.flange
        rules = [
            (
                "sleeve_thickness",
                self.sleeve_thickness,
                0 < self.sleeve_thickness < self.outer_radius - self.root_radius,
                "0 < t < R_o - r_f (the sleeve is the outer part of the rim's outer cylinder)",
            ),
            (
                "flange.bolt_radius",
                f.bolt_radius,
                self.outer_radius + 0.5 * f.bolt_patch < f.bolt_radius < f.outer_radius - 0.5 * f.bolt_patch,
                "R_o + patch/2 < r_b < R_fo - patch/2 (the bolt patch lies on the flange)",
            ),
            ("flange.thickness", f.thickness, f.thickness > 0, "> 0"),
            (
                "flange.bolt_patch",
                f.bolt_patch,
                0 < f.bolt_patch < 2 * np.pi * f.bolt_radius / self.n_bolts,
                "0 < patch < the bolt pitch",
            ),
        ]
        for name, value, ok, rule in rules:
            if not ok:
                raise ValueError(f"{name}={value!r} is invalid: it must satisfy {rule}.")


def ring_geometry(system, flange: Flange | None = None) -> RingGeometry:
    """The ring structure's dimensions from a concrete `PlanetarySystem` (floats, SI)."""
    ring = system.gears.ring
    st = system.ring_structure
    return RingGeometry(
        root_radius=float(ring.root_radius),
        outer_radius=float(ring.rim_radius),
        face_width=float(ring.face_width),
        sleeve_thickness=float(st.sleeve_thickness),
        sleeve_height=float(st.sleeve_height),
        flange=flange if flange is not None else Flange(),
        n_bolts=int(st.n_bolts),
        n_teeth=int(ring.n_teeth),
        youngs_modulus=float(system.material.youngs_modulus),
        poisson_ratio=float(system.material.poisson_ratio),
    )


def graded(breaks, size: float) -> np.ndarray:
    """Nodes through the sorted `breaks`, uniformly spaced within each interval, no wider than `size`."""
    breaks = np.unique(np.asarray(breaks, dtype=float))
    pieces = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        n = max(1, int(np.ceil((b - a) / size - 1e-9)))
        pieces.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(pieces)


def angle_offset(theta, angle):
    """`theta - angle` wrapped into $[-\\pi, \\pi)$ (rad)."""
    return np.mod(theta - angle + np.pi, 2 * np.pi) - np.pi
