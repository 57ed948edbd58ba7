"""The periodic solve's time-only inputs: mesh stiffness and errors of every segment, tabulated.

See `SegmentInputs`. Segments are one mesh period long (`SEGMENT_PERIODS`), all
side by side.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .grid import bolt_passings, time_grid
from .model import PlanetaryModel
from .runge_kutta import StagedTsit5

SEGMENT_PERIODS = 1  # length of the segments integrated side by side (mesh periods)


def mesh_damping(model: PlanetaryModel):
    """The mesh damping coefficients, sun meshes then ring meshes: (2P,)."""
    return jnp.concatenate(
        [
            jnp.broadcast_to(model.c_sun, model.gamma_sun.shape),
            jnp.broadcast_to(model.c_ring, model.gamma_ring.shape),
        ]
    )


def mesh_inputs(model: PlanetaryModel, t, offsets):
    """Mesh stiffness k and the errors' share of the mesh force, k e + c e', of every segment.

    At local time `t` (scalar), each as (2P, segments, 1).
    """
    k_s, k_r = model.stiffness(t, offsets)
    e_s, de_s, e_r, de_r = model.excitation(t, offsets)

    def lead(*parts):
        return jnp.concatenate([jnp.broadcast_to(a, offsets.shape + a.shape[-1:]).T for a in parts])[
            ..., None
        ]

    k = lead(k_s, k_r)
    return k, k * lead(e_s, e_r) + mesh_damping(model)[:, None, None] * lead(de_s, de_r)


# Where Tsit5 evaluates the field in a step [t0, t0 + h], as fractions of h
# (its c, and 0 for the first step; c = 1 twice: FSAL).
TSIT5_STAGES = np.unique(np.concatenate([[0.0], np.asarray(diffrax.Tsit5.tableau.c, dtype=float)]))


class SegmentInputs(eqx.Module):
    """The time-dependent inputs of the segments' field, `t -> (k, k e + c e')`, each (2P, segments, 1).

    They depend on time only, not on the state. Evaluated inside the solve,
    XLA on the CPU fused them into their consumer, a product with the (2P,
    segments, columns) mesh deflections, and so re-evaluated the sines and
    interpolants once per column (a quarter of the maps solve's time on the
    paper's stage, see `benchmarks/README.md`). With a Tsit5 solver
    (`StagedTsit5`, `diffrax.Tsit5`) the field is only ever called at a
    step's stage times, which the grid fixes, so they are all evaluated up
    front in one vectorised call (`steps x 6` times) and the field looks its
    time up: step by the grid, stage by the nearest of Tsit5's fractions.
    The values are the same numbers as evaluating at those times, and so
    are their derivatives with respect to the model. Another solver
    evaluates them directly.

    """

    grid: Array  # (steps + 1,): the segment's step grid, local mesh periods
    model: PlanetaryModel | None
    offsets: jax.Array  # (segments,): each segment's start, mesh periods
    k: jax.Array | None  # (1, steps x stages, 2P, segments, 1), or None without the table
    forcing: jax.Array | None

    def __init__(self, model, window, steps_per_period, solver):
        dtype = model.mass.dtype
        # One step grid for all segments: the mesh jumps repeat every period,
        # and the bolt passings of every segment are folded onto it.
        kinks = jnp.mod(bolt_passings(model, window), SEGMENT_PERIODS)
        self.grid = grid = time_grid(model, SEGMENT_PERIODS, steps_per_period, kinks=kinks)
        self.offsets = offsets = jnp.arange(window, dtype=dtype) * SEGMENT_PERIODS
        if isinstance(solver, (StagedTsit5, diffrax.Tsit5)):
            # The table's rows are (step, stage).
            c = jnp.asarray(TSIT5_STAGES, dtype=dtype)
            times = grid[:-1, None] + c * (grid[1:] - grid[:-1])[:, None]  # (steps, stages)
            k, f = jax.vmap(lambda t: mesh_inputs(model, t, offsets))(jnp.ravel(times))
            # A leading axis of one, looked up as [0, row]: the same numbers, but XLA (CPU,
            # jaxlib 0.10) compiled the maps solve in 2.3 s so, against 8.0 s from the
            # table without it (measured on the paper's stage, two cores).
            self.k, self.forcing = (a[None] for a in jax.lax.optimization_barrier((k, f)))
            self.model = None
        else:
            self.k = self.forcing = None
            self.model = model

    def __call__(self, t):
        """The inputs of every segment at local time `t` (may be traced)."""
        if self.k is None or self.forcing is None:
            assert self.model is not None
            return mesh_inputs(self.model, t, self.offsets)
        g = self.grid
        j = jnp.clip(jnp.searchsorted(g, t, side="right", method="compare_all") - 1, 0, g.shape[0] - 2)
        frac = (t - g[j]) / (g[j + 1] - g[j])
        row = self._row(j, frac)
        return self.k[0, row], self.forcing[0, row]

    def _row(self, j, frac):
        c = jnp.asarray(TSIT5_STAGES, dtype=self.grid.dtype)
        return j * c.shape[0] + jnp.argmin(jnp.abs(frac - c))
