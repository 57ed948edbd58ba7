"""The periodic solve's one solve: every one-period segment's affine map, side by side.

See `segment_maps` (which also saves the maps' columns at the window's save
times and integrates their mesh forces, for `periodic_orbit.py`); `compose`
and `segment_starts` turn the maps into the window map and the orbit's state
at every segment start.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

from .periodic_inputs import SEGMENT_PERIODS, mesh_damping
from .runge_kutta import SecondOrderTsit5, StagedTsit5


class Block(eqx.Module):
    """One invariant subspace's share of the contact-kept field (see the comments below)."""

    # One invariant subspace's share of the contact-kept field, for segments at
    # whole-period offsets, in the block's coordinates (basis Q: x = Q x_b):
    #   dv = f g - K x - C v - B^T M^-1 F,  F = k (b x + e g) + c (b v + e' g)
    # (g = 1 on the forced column, 0 on the homogeneous ones). The mesh
    # damping c is constant, so it is folded into C; only k (b x) changes in
    # time. The matrices are divided by the masses up front. A call is two
    # GEMMs over all segments and columns: b x, then
    #   dv = [-K  -C  -B^T M^-1  f] [x; v; k b x + (k e + c e') g; g],
    # so dv is one GEMM's output and the Runge–Kutta stage sums read one
    # materialised array per stage (XLA on the CPU otherwise re-evaluates the
    # sums that make dv inside every stage sum, which is slower).
    #
    # The integrand of the mesh-force integrals: k b x of every column (and,
    # on a 2-D pair, k b J x too, for the half of the basis that is J of the
    # integrated half; J as in `full_maps`), plus the errors' share k e + c e'
    # on the first block's forced column only (it is the whole state's). The
    # damping share c b v integrates to c b (x(t1) - x(t0)) and is added from
    # the states (`periodic_orbit.py`).
    mesh: jax.Array  # (2P, d): b Q, the mesh rows
    turned: jax.Array | None  # (2P, d): b Q J on a 2-D pair, else None
    dv_rows: jax.Array  # (d, 2d + 2P + 1): the matrix above
    first: bool = eqx.field(static=True)

    def __init__(self, model, basis, paired=False, first=True):
        q = jnp.asarray(basis, dtype=model.mass.dtype)
        d = q.shape[1]
        qm = q.T / model.mass[None, :]  # Q^T M^-1
        b = jnp.concatenate([model.b_sun, model.b_ring])
        c = mesh_damping(model)
        self.mesh = b @ q
        if paired:  # J on the positions, [a; b] -> [-b; a]: b Q J = [b Q_hi, -b Q_lo]
            h = d // 2
            self.turned = jnp.concatenate([self.mesh[:, h:], -self.mesh[:, :h]], axis=1)
        else:
            self.turned = None
        self.dv_rows = jnp.concatenate(
            [
                -qm @ model.k_lin @ q,
                -qm @ (model.c_lin + (b.T * c) @ b) @ q,
                -qm @ b.T,
                (qm @ model.f_const)[:, None],
            ],
            axis=1,
        )
        self.first = first

    def __call__(self, k, forcing, x, v, forced, integrand=False):
        # x, v (d, segments, columns); k, forcing (2P, segments, 1), with
        # forcing = k e + c e' (the errors' share of F, forced column only);
        # forced (columns,). Returns (v, dv), and the integrand if `integrand`.
        ones = jnp.broadcast_to(forced, x.shape[1:])[None]
        kbx = k * jnp.tensordot(self.mesh, x, 1)
        force = kbx + forcing * forced  # k (b x + e g) + c e' g: F without its damping share
        operand = jnp.concatenate([x, v, force, ones])
        dv = jnp.tensordot(self.dv_rows, operand, 1)
        if not integrand:
            return v, dv
        g = force if self.first else kbx
        if self.turned is not None:
            g = jnp.concatenate([g, k * jnp.tensordot(self.turned, x, 1)])
        return v, dv, g


def segment_maps(model, blocks, inputs, solver, adjoint, save_ts=None):
    """Every segment's one-period affine map; with `save_ts`, its states there and its force integrals.

    Parallel in time: the `window` one-period segments are integrated side
    by side, as the middle axis of the state, from the identity, in one
    solve. With the planet symmetry (`symmetry.py`) each invariant block is
    integrated in its own coordinates, and a 2-D pair only on half its basis
    (the other half is $J$ of it); without it there is one block, the whole
    space. Returns `(maps, saved, result, num_steps)`: `maps` (rows 2·dof,
    segments, 2·dof + 1), homogeneous columns then the forced one; `result`,
    the solve's (diffrax); `saved` None without `save_ts`, else a
    `SavedColumns`: every block's columns at the local times `save_ts` (in
    one segment, inside it) and their mesh-force integrals over the segment
    (`periodic_orbit.py` turns them into the orbit's states and means).
    """
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    parts = [(Block(model, q, paired, i == 0), q.shape[1], paired) for i, (q, paired) in enumerate(blocks)]
    z0, forced = [], []
    for _, d, paired in parts:
        h = d // 2 if paired else d
        # Columns: x_b = e_i (i < h), then v_b = e_i (i < h), then the forced one.
        cols = jnp.zeros((2 * d, 2 * h + 1), dtype=dtype)
        cols = (
            cols.at[jnp.arange(h), jnp.arange(h)].set(1.0).at[d + jnp.arange(h), h + jnp.arange(h)].set(1.0)
        )
        full = jnp.broadcast_to(cols[:, None, :], (2 * d, window, 2 * h + 1))
        z0.append((full[:d], full[d:]))
        forced.append(jnp.zeros(2 * h + 1, dtype=dtype).at[-1].set(1.0))
    # The state as (positions, velocities) of all blocks, then the integrals
    # when saving: with StagedTsit5 (the default) the maps are integrated by
    # its second-order form, the same method (see `SecondOrderTsit5`).
    z = (tuple(x for x, _ in z0), tuple(v for _, v in z0))
    integrals = save_ts is not None
    if integrals:
        rows = [(1 if blk.turned is None else 2) * blk.mesh.shape[0] for blk, _, _ in parts]
        z = z + (tuple(jnp.zeros((r,) + x.shape[1:], dtype=dtype) for r, (x, _) in zip(rows, z0)),)
    if isinstance(solver, StagedTsit5):
        solver = SecondOrderTsit5()

    def field(t, z, args):
        k, forcing = inputs(t)
        out = [blk(k, forcing, x, v, g, integrals) for (blk, _, _), x, v, g in zip(parts, z[0], z[1], forced)]
        return tuple(tuple(o[i] for o in out) for i in range(len(z)))

    if integrals:
        saveat = diffrax.SaveAt(
            subs=[
                diffrax.SubSaveAt(ts=save_ts, fn=lambda t, z, args: z[:2]),
                diffrax.SubSaveAt(t1=True),
            ]
        )
    else:
        saveat = diffrax.SaveAt(t1=True)
    # t0 and t1 as Python numbers: diffrax rounds t1 down by 100 ULPs in a
    # Python loop, which on a traced t1 is 100 nextafters in the program.
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        solver,
        0.0,
        float(SEGMENT_PERIODS),
        None,
        z,
        saveat=saveat,
        stepsize_controller=diffrax.StepTo(inputs.grid),
        max_steps=inputs.grid.shape[0],
        adjoint=adjoint,
        throw=False,
    )
    assert sol.ys is not None
    if integrals:
        at_ts, end = sol.ys
        saved = SavedColumns(at_ts[0], at_ts[1], jax.tree_util.tree_map(lambda a: a[-1], end[2]))
    else:
        end, saved = sol.ys, None
    end = jax.tree_util.tree_map(lambda a: a[-1], end[:2])
    return full_maps(model, blocks, parts, end), saved, sol.result, sol.stats["num_steps"]


class SavedColumns(eqx.Module):
    """Every block's integrated columns at the save times, and their mesh-force integrals over a segment."""

    x: tuple  # per block (saves, d, segments, columns)
    v: tuple  # per block (saves, d, segments, columns)
    integrals: tuple  # per block (2P or 4P, segments, columns): see `Block`


def turn(a, d: int):
    """$J$ on a 2-D pair's (x, v) block coordinates (leading axis 2d): [a; b] -> [-b; a] in each of x, v."""
    h = d // 2
    x, v = a[:d], a[d:]
    return jnp.concatenate([-x[h:], x[:h], -v[h:], v[:h]])


def state_basis(q, n: int, dtype):
    """A block's basis of the whole state (x, v), (2·dof, 2d): Q on the positions and on the velocities."""
    d = q.shape[1]
    qq = jnp.asarray(q, dtype=dtype)
    return jnp.zeros((2 * n, 2 * d), dtype=dtype).at[:n, :d].set(qq).at[n:, d:].set(qq)


def full_maps(model, blocks, parts, z):
    # The blocks' columns (positions, velocities) -> affine maps of the whole
    # state, (rows 2·dof, segments, 2·dof + 1).
    n = model.layout.size
    dtype = model.mass.dtype
    maps = []
    for (q, paired), (_, d, _), x_end, v_end in zip(blocks, parts, *z):
        end = jnp.concatenate([x_end, v_end])  # (2d, segments, cols)
        homog = end[:, :, :-1]
        if paired:
            h = d // 2
            hx, hv = homog[:, :, :h], homog[:, :, h:]
            homog = jnp.concatenate([hx, turn(hx, d), hv, turn(hv, d)], axis=-1)
        t_b = state_basis(q, n, dtype)
        phi = jnp.einsum("ia,asb,jb->sij", t_b, homog, t_b)
        c = jnp.einsum("ia,as->si", t_b, end[:, :, -1])
        maps.append(jnp.moveaxis(jnp.concatenate([phi, c[:, :, None]], axis=-1), 0, 1))
    total = maps[0]
    for m in maps[1:]:  # the blocks' shares add up to the whole state's map
        total = total + m
    return total


def compose(maps):
    """Window map and segment start states from the segment maps.

    `maps` (rows, segments, 2·dof + 1): each segment's affine map, homogeneous
    columns then the forced one. Returns the window's `(Phi, c)`.
    """
    n2 = maps.shape[-1] - 1

    def step(carry, m):
        phi, c = carry
        a, b = m[:n2, :n2], m[:n2, -1]
        return (a @ phi, a @ c + b), None

    init = (jnp.eye(n2, dtype=maps.dtype), jnp.zeros(n2, dtype=maps.dtype))
    (phi, c), _ = jax.lax.scan(step, init, jnp.moveaxis(maps, 1, 0))
    return phi, c


def segment_starts(maps, y0):
    """States at the start of every segment, from the orbit's initial state `y0`: (segments, 2·dof)."""
    n2 = y0.shape[0]

    def step(y, m):
        return m[:n2, :n2] @ y + m[:n2, -1], y

    _, ys = jax.lax.scan(step, y0, jnp.moveaxis(maps, 1, 0))
    return ys
