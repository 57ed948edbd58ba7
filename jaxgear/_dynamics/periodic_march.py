"""The periodic solve's second pass: the orbit marched over every sub-segment, side by side."""

from collections.abc import Callable

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .model import PlanetaryModel
from .periodic_inputs import SEGMENT_PERIODS, SegmentInputs
from .periodic_maps import Block, segment_starts


class SubSegmentTerm(diffrax.AbstractTerm):
    """The march's field in step-index time (see the comments)."""

    # The march's field in step-index time tau: d/dtau = h_s(step) d/dt, with
    # h_s the step length of sub-segment s. The factor is the control (the
    # field itself is d/dt, continuous in tau, so Tsit5's FSAL stays valid).
    vector_field: Callable
    sub_steps: jax.Array  # (steps, sub-segments, 1)

    def vf(self, t, y, args):
        return self.vector_field(t, y, args)

    def contr(self, t0, t1, **kwargs):
        j = jnp.clip(jnp.round(t0).astype(jnp.int32), 0, self.sub_steps.shape[0] - 1)
        return (t1 - t0) * self.sub_steps[j]

    def prod(self, vf, control):
        return jax.tree_util.tree_map(lambda v: v * control, vf)


def segment_march(model, starts, inputs, ts, solver, adjoint):
    """March the orbit over every sub-segment from its start, side by side, with the force integrals.

    `starts` (splits x segments, 2·dof), sub-segment `i * segments + p` the
    i-th part of segment p; `ts` local save times in a segment. All
    sub-segments are integrated in step-index time (`SubSegmentTerm`), each
    on its own steps of the grid. Returns `(ys (segments x saves, 2·dof),
    force integrals (2P,), ends (splits x segments, 2·dof), result, steps)`.
    """
    n = model.layout.size
    n_p = model.layout.n_planets
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    m = inputs.sub_steps.shape[0]
    blk = Block(model, jnp.eye(n, dtype=dtype))
    one = jnp.ones(1, dtype=dtype)

    def field(tau, z, args):
        k, forcing = inputs.sub(tau)
        return blk(k, forcing, z[0], z[1], one, integrals=True)

    subs = starts.shape[0]
    z0 = (
        starts[:, :n].T[:, :, None],
        starts[:, n:].T[:, :, None],
        jnp.zeros((2 * n_p, subs, 1), dtype=dtype),
    )
    # Each save from its own sub-segment: every sub-segment is saved at the
    # step-index times of all the saves (sorted), and the right ones picked.
    split, tau = inputs.save_positions(ts)
    order = jnp.argsort(tau)
    taus = jnp.arange(m + 1, dtype=dtype)
    sol = diffrax.diffeqsolve(
        SubSegmentTerm(field, inputs.sub_steps),
        solver,
        0.0,
        float(m),
        None,
        z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([tau[order], jnp.array([float(m)], dtype=dtype)])),
        stepsize_controller=diffrax.StepTo(taus),
        max_steps=m + 1,
        adjoint=adjoint,
        throw=False,
    )
    assert sol.ys is not None
    rank = jnp.argsort(order)  # save i is the rank[i]-th saved
    cols = (split[:, None] * window + jnp.arange(window)[None, :])[:, None, :]  # (saves, 1, segments)
    y = jnp.concatenate([jnp.take_along_axis(a[rank, ..., 0], cols, axis=2) for a in sol.ys[:2]], axis=1)
    ys = jnp.moveaxis(y, 2, 0).reshape(-1, 2 * n)  # (segments x saves, 2 dof)
    xe, ve, ie = (a[-1, ..., 0] for a in sol.ys)
    return ys, jnp.sum(ie, axis=1), jnp.concatenate([xe, ve]).T, sol.result, sol.stats["num_steps"]


def march_orbit(
    model: PlanetaryModel, cuts, y_star, inputs: SegmentInputs, saves_per_period: int, solver, adjoint
):
    """March the contact-kept orbit from `y_star` over the window, on the quarter segments side by side.

    `cuts` (splits, rows, segments, cols): every segment's maps to its cut
    points (`periodic_maps.segment_maps`). Returns `(ys, integrals, defect,
    result, num_steps)`, with `defect` the largest relative gap between a
    marched sub-segment's end and the next one's start.
    """
    n2 = y_star.shape[0]
    dtype = y_star.dtype
    window = inputs.offsets.shape[0]
    maps = cuts[-1]
    # The orbit at every segment's start, then at every cut inside it.
    starts = segment_starts(maps, y_star)  # (segments, 2 dof)
    inner = jnp.einsum("kisj,sj->ksi", cuts[:-1, :, :, :-1], starts) + jnp.moveaxis(cuts[:-1, :, :, -1], 1, 2)
    subs = jnp.concatenate([starts[None], inner]).reshape(-1, n2)  # sub-segment i * window + p
    local = (jnp.arange(SEGMENT_PERIODS * saves_per_period, dtype=dtype) + 0.5) / saves_per_period
    ys, integrals, ends, result, steps = segment_march(model, subs, inputs, local, solver, adjoint)
    # Each sub-segment must end where the next starts (the last on the first).
    following = np.arange(subs.shape[0]) + window
    following[-window:] = np.roll(np.arange(window), -1)
    defect = jnp.max(jnp.abs(ends - subs[following])) / jnp.maximum(jnp.max(jnp.abs(subs)), 1e-300)
    return ys, integrals, defect, result, steps
