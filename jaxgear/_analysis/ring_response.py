"""Stress and deflection of the flexible ring under the operating mesh force.

Both come from the solid model of the ring structure (`jaxgear/_ring/solid.py`:
rim, sleeve and bolted flange as one elastic solid of revolution over
circumferential Fourier harmonics, discrete bolts), validated against the 3-D
finite-element reference `jaxgear.fe` (`docs/validation.md`, anchor G).
The operating load is one planet's nominal mesh force
$F = T_{in}/(N r_{b,s})$ (`jaxgear.nominal_mesh_force`) at the mesh point.
"""

import jax.numpy as jnp

from .._core.program import program
from .._ring.stress import RingStress, solid_stress, solid_stress_at
from .._system.kinematics import nominal_mesh_force
from .._system.stiffness import mean_mesh_stiffness, ring_structural_stiffness
from .._system.system import PlanetarySystem


def _defaults(system: PlanetarySystem, angle, force):
    dtype = jnp.result_type(float)
    angle = jnp.pi / system.ring_structure.n_bolts if angle is None else angle
    force = nominal_mesh_force(system) if force is None else force
    return jnp.asarray(angle, dtype=dtype), jnp.asarray(force, dtype=dtype)


def ring_stress(system: PlanetarySystem, angle=None, force=None) -> RingStress:
    """Peak von Mises stress in the sleeve and in the rim (Pa) under one mesh force, and where.

    **Arguments:**

    - `system`: a `PlanetarySystem` (the solid ring model is used whatever
      `system.ring_structure.model` says: the paper's rings give no stress field).
    - `angle`: the mesh point's angle from a bolt (rad); default mid-span, $\\pi/n_b$.
    - `force`: mesh force (N); default `jaxgear.nominal_mesh_force(system)`.

    **Returns:** a `RingStress`: `sleeve`, `rim` (Pa) and their locations
    `sleeve_at`, `rim_at` = $(r, \\theta, z)$ (m, rad from bolt 0, m from the
    rim's free face). Nominal ("hot-spot") stresses: points within one wall
    thickness of the section's sharp re-entrant corners are left out, as in
    `jaxgear.fe.ring_stress` (a fillet's concentration factor multiplies
    them). The peaks are read on a grid of points in every element and on
    the edges of those regions themselves (one wall thickness from the
    corners, exactly), so they are continuous in the dimensions that move
    the edges (the sleeve thickness). Linear in the force (so in the input
    torque); jittable and differentiable in every float of `system`.
    """
    angle, force = _defaults(system, angle, force)
    return _ring_stress(system, angle, force)


@program
def _ring_stress(system, angle, force):
    return solid_stress(system.gears.ring, system.material, system.ring_structure, angle, force)


def ring_stress_at(system: PlanetarySystem, points, angle=None, force=None):
    """Von Mises stress (Pa) of the ring's solid model at `points`, (k, 3): $(r, \\theta, z)$.

    **Arguments:** `points` in m, rad from bolt 0 and m from the rim's free face
    (as `RingStress.sleeve_at`); `angle`, `force` as `ring_stress`. A point just
    outside the section (on a faceted mesh's chord) is read at its nearest element.

    For reading the field where a reference or a strain gauge reads it
    (`benchmarks/ring_fe.py` compares it with `jaxgear.fe.ring_stress` at the
    FE's own peak points). Returns (k,).
    """
    angle, force = _defaults(system, angle, force)
    points = jnp.asarray(points, dtype=angle.dtype)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(
            f"points of shape {points.shape} is invalid: it must be (k, 3), rows (r, theta, z) in m, rad, m."
        )
    return _ring_stress_at(system, points, angle, force)


@program
def _ring_stress_at(system, points, angle, force):
    r = system.ring_structure
    return solid_stress_at(system.gears.ring, system.material, r, angle, force, points)


def ring_deflection(system: PlanetarySystem, angle=None, force=None):
    """Deflection of the ring structure along the line of action at the mesh (m).

    **Arguments:** as `ring_stress`. The work-conjugate deflection
    $F/K_{fr}$ of the loaded tooth root (teeth rigid; their compliance is the
    mesh stiffness's), with $K_{fr}$ of `system.ring_structure.model`
    (`jaxgear.ring_structural_stiffness`).
    """
    angle, force = _defaults(system, angle, force)
    return force / ring_structural_stiffness(system, angle)


def ring_mesh_stiffness(system: PlanetarySystem):
    """Cycle-mean ring–planet mesh stiffness mid-way between two bolts (N/m): the design quantity
    $\\bar k_{rp}$ of a sleeve (`mean_mesh_stiffness(system, "ring", pi / n_bolts)`, one compiled
    program for every design)."""
    return _ring_mesh_mean(system)


@program  # one compiled program for every value (eager: ~0.2 s a call op by op)
def _ring_mesh_mean(system):
    return mean_mesh_stiffness(system, "ring", jnp.pi / system.ring_structure.n_bolts)
