"""The periodic solve's orbit from its maps: the states at the save times and the mesh-force integrals.

The contact-kept field is linear, so the orbit inside segment $j$ is the
segment's maps applied to its start state: $y(t) = \\Phi_j(t)\\,y_j + c_j(t)$,
with $\\Phi_j(t), c_j(t)$ the integrated columns at $t$ (`segment_maps` saves
them at the window's save times), and the same holds for every linear
functional of it, the mesh forces' integral over the segment among them.
No second solve is needed: what a march of the orbit from each segment's
start would give, to rounding (Runge–Kutta on a linear field is linear in
the start state).
"""

import jax.numpy as jnp
import numpy as np

from .model import PlanetaryModel
from .periodic_inputs import mesh_damping
from .periodic_maps import SavedColumns, segment_starts, state_basis, turn


def orbit_from_maps(model: PlanetaryModel, blocks, maps, saved: SavedColumns, y_star):
    """The orbit from its start `y_star`: `(ys, integrals, defect)`.

    `maps` (rows, segments, cols) and `saved` from `periodic_maps.segment_maps`;
    `ys` (segments x saves, 2·dof), segment by segment; `integrals` (2P,), the
    mesh forces (sun meshes, then ring meshes) integrated over the window;
    `defect`, the largest gap between a segment's end and the next one's start
    (the last's and the first's: the closure of the linear solve for
    `y_star`), relative to the largest state.
    """
    n = model.layout.size
    n_m = 2 * model.layout.n_planets
    dtype = y_star.dtype
    starts = segment_starts(maps, y_star)  # (segments, 2·dof)
    ends = jnp.einsum("isj,sj->si", maps[:, :, :-1], starts) + maps[:, :, -1].T
    ys = jnp.zeros((starts.shape[0], saved.x[0].shape[0], 2 * n), dtype=dtype)
    integrals = jnp.zeros(n_m, dtype=dtype)
    for (q, paired), x, v, q_int in zip(blocks, saved.x, saved.v, saved.integrals):
        d = q.shape[1]
        t_b = state_basis(q, n, dtype)
        u = starts @ t_b  # the starts in the block's coordinates (x_b, v_b): (segments, 2d)
        cols = jnp.concatenate([x, v], axis=1)  # (saves, 2d, segments, cols)
        if paired:  # the integrated columns are the lower halves; the upper ones are J of them
            h = d // 2
            lo = jnp.concatenate([u[:, :h], u[:, d : d + h]], axis=1)
            hi = jnp.concatenate([u[:, h:d], u[:, d + h :]], axis=1)
            turned = turn(jnp.einsum("kasc,sc->aks", cols[..., :-1], hi), d)  # J of the hi responses
            part = jnp.einsum("kasc,sc->kas", cols[..., :-1], lo) + turned.swapaxes(0, 1)
            force = jnp.einsum("rsc,sc->r", q_int[:n_m, :, :-1], lo)
            force = force + jnp.einsum("rsc,sc->r", q_int[n_m:, :, :-1], hi)
        else:
            part = jnp.einsum("kasc,sc->kas", cols[..., :-1], u)
            force = jnp.einsum("rsc,sc->r", q_int[:, :, :-1], u)
        part = part + cols[..., -1]
        ys = ys + jnp.einsum("ia,kas->ski", t_b, part)
        integrals = integrals + force + jnp.sum(q_int[:n_m, :, -1], axis=1)
    # The damping share of the mesh forces, c b v, integrates to c b (x(t1) - x(t0)).
    b = jnp.concatenate([model.b_sun, model.b_ring])
    integrals = integrals + mesh_damping(model) * (b @ jnp.sum(ends[:, :n] - starts[:, :n], axis=0))
    # Each segment must end where the next starts (the last on the first).
    following = np.roll(np.arange(starts.shape[0]), -1)
    defect = jnp.max(jnp.abs(ends - starts[following])) / jnp.maximum(jnp.max(jnp.abs(starts)), 1e-300)
    return ys.reshape(-1, 2 * n), integrals, defect
