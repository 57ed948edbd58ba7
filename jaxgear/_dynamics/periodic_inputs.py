"""The periodic solve's time-only inputs: mesh stiffness and errors of every segment, tabulated.

See `SegmentInputs`. Segments are one mesh period long (`SEGMENT_PERIODS`), all
side by side; the orbit's march cuts each into `MARCH_SPLITS` sub-segments.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .grid import bolt_passings, time_grid
from .model import PlanetaryModel
from .runge_kutta import StagedTsit5

SEGMENT_PERIODS = 1  # length of the segments integrated side by side (mesh periods)
MARCH_SPLITS = 4  # sub-segments per segment in the orbit's march (when the steps divide)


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

    The march of the orbit (pass 3 of the module docstring) cuts every
    segment into `splits` sub-segments of `steps / splits` steps, all side by
    side in step-index time (`sub`, `sub_steps`): a quarter of the sequential
    steps, each on a 4x wider state.
    """

    grid: jax.Array  # (steps + 1,): the segment's step grid, local mesh periods
    model: PlanetaryModel | None
    offsets: jax.Array  # (segments,): each segment's start, mesh periods
    k: jax.Array | None  # (splits, steps / splits x stages, 2P, segments, 1), or None without the table
    forcing: jax.Array | None
    sub_steps: jax.Array  # (steps / splits, splits x segments, 1): each sub-segment's step lengths
    splits: int = eqx.field(static=True)

    def __init__(self, model, window, steps_per_period, solver):
        dtype = model.mass.dtype
        # One step grid for all segments: the mesh jumps repeat every period,
        # and the bolt passings of every segment are folded onto it.
        kinks = jnp.mod(bolt_passings(model, window), SEGMENT_PERIODS)
        self.grid = grid = time_grid(model, SEGMENT_PERIODS, steps_per_period, kinks=kinks)
        self.offsets = offsets = jnp.arange(window, dtype=dtype) * SEGMENT_PERIODS
        steps = grid.shape[0] - 1
        tabulate = isinstance(solver, (StagedTsit5, diffrax.Tsit5))
        self.splits = q = MARCH_SPLITS if tabulate and steps % MARCH_SPLITS == 0 else 1
        m = steps // q
        # Sub-segment s = i * window + p is the i-th 1/splits of segment p;
        # the table's rows are (step in the sub-segment, stage).
        h = (grid[1:] - grid[:-1]).reshape(q, m)
        self.sub_steps = jnp.repeat(h.T, window, axis=1)[..., None]
        if tabulate:
            c = jnp.asarray(TSIT5_STAGES, dtype=dtype)
            times = grid[:-1].reshape(q, m)[:, :, None] + c * h[:, :, None]  # (splits, m, stages)
            k, f = jax.vmap(lambda t: mesh_inputs(model, t, offsets))(jnp.ravel(times))
            k, f = jax.lax.optimization_barrier((k, f))
            self.k, self.forcing = (a.reshape((q, m * c.shape[0]) + a.shape[1:]) for a in (k, f))
            self.model = None
        else:
            self.k = self.forcing = None
            self.model = model

    def __call__(self, t, split=0):
        """The inputs of every segment at local time `t`, inside the `split`-th sub-segment (may be traced)."""
        if self.k is None or self.forcing is None:
            assert self.model is not None
            return mesh_inputs(self.model, t, self.offsets)
        m = self.sub_steps.shape[0]
        g = jax.lax.dynamic_slice_in_dim(self.grid, split * m, m + 1)
        j = jnp.clip(jnp.searchsorted(g, t, side="right", method="compare_all") - 1, 0, m - 1)
        frac = (t - g[j]) / (g[j + 1] - g[j])
        row = self._row(j, frac)
        return self.k[split, row], self.forcing[split, row]

    def _row(self, j, frac):
        c = jnp.asarray(TSIT5_STAGES, dtype=self.grid.dtype)
        return j * c.shape[0] + jnp.argmin(jnp.abs(frac - c))

    def sub(self, tau):
        """The inputs of every sub-segment at step-index time `tau` (step j + fraction), (2P, splits x W, 1)."""
        m = self.sub_steps.shape[0]
        j = jnp.clip(jnp.floor(tau).astype(jnp.int32), 0, m - 1)
        frac = tau - j
        if self.k is None or self.forcing is None:  # one split: tau maps to one local time for all
            assert self.model is not None
            return mesh_inputs(
                self.model, self.grid[j] + frac * (self.grid[j + 1] - self.grid[j]), self.offsets
            )
        row = self._row(j, frac)
        k, forcing = self.k, self.forcing
        # (splits, 2P, W, 1) -> (2P, splits x W, 1)
        return tuple(jnp.moveaxis(a[:, row], 0, 1).reshape(a.shape[2], -1, 1) for a in (k, forcing))

    def save_positions(self, ts):
        """For local times `ts` (in one segment): the sub-segment holding each and its step-index time there."""
        m = self.sub_steps.shape[0]
        g = self.grid
        split = jnp.searchsorted(g[m:-1:m], ts, side="right")
        j = jnp.clip(jnp.searchsorted(g, ts, side="right") - 1, 0, g.shape[0] - 2)
        tau = (j - split * m) + (ts - g[j]) / (g[j + 1] - g[j])
        return split, jnp.clip(tau, 0.0, float(m))
