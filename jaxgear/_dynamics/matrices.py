"""Degrees of freedom and constant matrices of the Lin & Parker (1999) planetary model.

Coordinates, carrier frame: carrier $(x_c, y_c, u_c)$, ring $(x_r, y_r[, u_r])$,
sun $(x_s, y_s, u_s)$, planets $(\\zeta_n, \\eta_n, u_n)$, $u = r\\theta$.
Every spring is a deflection $\\delta = b^\\top q + e$ with stiffness $k$, so
$K = \\sum k\\,b b^\\top$. Mesh deflections (Lin & Parker 1999),
$\\psi_{sn} = \\psi_n - \\alpha_s$, $\\psi_{rn} = \\psi_n + \\alpha_r$:

$\\delta_{sn} = -x_s\\sin\\psi_{sn} + y_s\\cos\\psi_{sn} - \\zeta_n\\sin\\alpha_s - \\eta_n\\cos\\alpha_s + u_s + u_n$

$\\delta_{rn} = -x_r\\sin\\psi_{rn} + y_r\\cos\\psi_{rn} + \\zeta_n\\sin\\alpha_r - \\eta_n\\cos\\alpha_r + u_r - u_n$

Planet bearing (planet centre relative to its carrier pin):
$\\delta_{\\zeta n} = \\zeta_n - x_c\\cos\\psi_n - y_c\\sin\\psi_n$,
$\\delta_{\\eta n} = \\eta_n + x_c\\sin\\psi_n - y_c\\cos\\psi_n - u_c$.
Rotating frame: gyroscopic $\\Omega_c G$ and centripetal $-\\Omega_c^2 K_\\Omega$
terms on every translational pair ($G_j = [[0,-2m],[2m,0]]$, $K_{\\Omega j} = m I$).
"""

import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .._system.lumped_stage import LumpedStage
from .._system.members import StageDynamics
from .layout import Layout


def mesh_vectors(layout: Layout, psi, alpha_s, alpha_r) -> tuple[Array, Array]:
    """Rows $b_{sn}$ and $b_{rn}$, shape `(n_planets, ndof)` each."""
    nd, n_p = layout.size, layout.n_planets
    psi_s, psi_r = psi - alpha_s, psi + alpha_r
    bs = jnp.zeros((n_p, nd), dtype=jnp.result_type(psi, alpha_s))
    br = jnp.zeros_like(bs)
    rows = jnp.arange(n_p)
    ix, iy, iu = (layout.index(k) for k in ("x_s", "y_s", "u_s"))
    bs = bs.at[:, ix].set(-jnp.sin(psi_s)).at[:, iy].set(jnp.cos(psi_s)).at[:, iu].set(1.0)
    jx, jy = layout.index("x_r"), layout.index("y_r")
    br = br.at[:, jx].set(-jnp.sin(psi_r)).at[:, jy].set(jnp.cos(psi_r))
    if not layout.ring_rotation_held:
        br = br.at[:, layout.index("u_r")].set(1.0)
    zeta = np.array([layout.planet(n)[0] for n in range(n_p)])
    bs = bs.at[rows, zeta].set(-jnp.sin(alpha_s)).at[rows, zeta + 1].set(-jnp.cos(alpha_s))
    bs = bs.at[rows, zeta + 2].set(1.0)
    br = br.at[rows, zeta].set(jnp.sin(alpha_r)).at[rows, zeta + 1].set(-jnp.cos(alpha_r))
    br = br.at[rows, zeta + 2].set(-1.0)
    return bs, br


def bearing_vectors(layout: Layout, psi) -> tuple[Array, Array]:
    """Rows $b_{\\zeta n}$, $b_{\\eta n}$ of the planet bearings, shape `(n_planets, ndof)` each."""
    nd, n_p = layout.size, layout.n_planets
    bz = jnp.zeros((n_p, nd), dtype=jnp.result_type(psi))
    be = jnp.zeros_like(bz)
    rows = jnp.arange(n_p)
    zeta = np.array([layout.planet(n)[0] for n in range(n_p)])
    ix, iy, iu = (layout.index(k) for k in ("x_c", "y_c", "u_c"))
    bz = bz.at[rows, zeta].set(1.0).at[:, ix].set(-jnp.cos(psi)).at[:, iy].set(-jnp.sin(psi))
    be = be.at[rows, zeta + 1].set(1.0).at[:, ix].set(jnp.sin(psi)).at[:, iy].set(-jnp.cos(psi))
    be = be.at[:, iu].set(-1.0)
    return bz, be


def mass_vector(layout: Layout, dyn: StageDynamics) -> Array:
    """Diagonal of $M$ (kg), in layout order."""
    vals = {
        "x_c": dyn.carrier.mass,
        "y_c": dyn.carrier.mass,
        "u_c": dyn.carrier.rotational_mass,
        "x_r": dyn.ring.mass,
        "y_r": dyn.ring.mass,
        "u_r": dyn.ring.rotational_mass,
        "x_s": dyn.sun.mass,
        "y_s": dyn.sun.mass,
        "u_s": dyn.sun.rotational_mass,
    }
    out = []
    for name in layout.names:
        if name in vals:
            out.append(vals[name])
        elif name.startswith("u_"):
            out.append(dyn.planet.rotational_mass)
        else:
            out.append(dyn.planet.mass)
    return jnp.stack([jnp.asarray(v) for v in out])


def support_stiffness_vector(layout: Layout, dyn: StageDynamics) -> Array:
    """Diagonal support and torsional stiffnesses of the central members (N/m); planets 0."""
    vals = {
        "x_c": dyn.carrier.support_stiffness,
        "y_c": dyn.carrier.support_stiffness,
        "u_c": dyn.carrier.torsional_stiffness,
        "x_r": dyn.ring.support_stiffness,
        "y_r": dyn.ring.support_stiffness,
        "u_r": dyn.ring.torsional_stiffness,
        "x_s": dyn.sun.support_stiffness,
        "y_s": dyn.sun.support_stiffness,
        "u_s": dyn.sun.torsional_stiffness,
    }
    zero = jnp.zeros_like(dyn.sun.mass)
    return jnp.stack([jnp.asarray(vals.get(name, zero)) for name in layout.names])


def rotating_frame_matrices(layout: Layout, masses) -> tuple[Array, Array]:
    """Gyroscopic $G$ and centripetal $K_\\Omega$ (per unit carrier speed)."""
    nd = layout.size
    g = jnp.zeros((nd, nd), dtype=masses.dtype)
    k = jnp.zeros((nd, nd), dtype=masses.dtype)
    pairs = [("x_c", "y_c"), ("x_r", "y_r"), ("x_s", "y_s")]
    pairs += [(f"zeta_{n}", f"eta_{n}") for n in range(1, layout.n_planets + 1)]
    for a, b in pairs:
        i, j = layout.index(a), layout.index(b)
        m = masses[i]
        g = g.at[i, j].set(-2 * m).at[j, i].set(2 * m)
        k = k.at[i, i].set(m).at[j, j].set(m)
    return g, k


def stage_layout(stage: LumpedStage) -> Layout:
    """The degrees of freedom of a `LumpedStage`."""
    return Layout(stage.n_planets, stage.dynamics.ring_rotation_held)


def stage_mesh_rows(stage: LumpedStage) -> tuple[Array, Array, Array, Array]:
    """Mesh rows $b_{sn}$, $b_{rn}$ (planets, ndof) and stiffnesses $k_s$, $k_r$ (planets,) of a `LumpedStage`."""
    lay = stage_layout(stage)
    psi = 2 * jnp.pi * jnp.arange(stage.n_planets) / stage.n_planets
    bs, br = mesh_vectors(lay, psi, stage.sun_pressure_angle, stage.ring_pressure_angle)
    ks = jnp.broadcast_to(stage.sun_mesh_stiffness, (stage.n_planets,))
    kr = jnp.broadcast_to(stage.ring_mesh_stiffness, (stage.n_planets,))
    return bs, br, ks, kr


def stage_matrices(stage: LumpedStage) -> tuple[Array, Array]:
    """Mass diagonal (ndof,) and stiffness $K_b + K_m - \\Omega_c^2 K_\\Omega$ (ndof, ndof) of a `LumpedStage`."""
    lay = stage_layout(stage)
    psi = 2 * jnp.pi * jnp.arange(stage.n_planets) / stage.n_planets
    bs, br, ks, kr = stage_mesh_rows(stage)
    bz, be = bearing_vectors(lay, psi)
    kp = stage.dynamics.planet.bearing_stiffness
    k = jnp.diag(support_stiffness_vector(lay, stage.dynamics))
    k = k + (bs.T * ks) @ bs + (br.T * kr) @ br + kp * (bz.T @ bz + be.T @ be)
    m = mass_vector(lay, stage.dynamics)
    _, k_omega = rotating_frame_matrices(lay, m)
    return m, k - stage.carrier_speed**2 * k_omega
