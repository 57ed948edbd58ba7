"""Small dense linear solves in plain jnp (no LAPACK custom call).

XLA's CPU LAPACK custom calls, vmapped inside the same program as a long
diffrax loop, were seen to deadlock in jaxlib's thread pool on this project's
CI machine (a thread parked on a mutex in `jaxlib/cpu/_lapack.so`). The
systems jaxgear solves are small (at most ~100 unknowns; the solid ring model's
per-harmonic and bolt systems, a few hundred, use the block-banded Cholesky below), so Gaussian
elimination with partial pivoting, written with `lax.fori_loop`, is cheap,
differentiable in both modes and vmappable.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .custom_types import Array


def solve(a, b):
    """Solve $A x = b$ for square `a` (n, n) and `b` (n,) or (n, k), with partial pivoting."""
    vector = b.ndim == 1
    b = b[:, None] if vector else b
    n = a.shape[0]
    m = jnp.concatenate([a, b], axis=1)
    rows = jnp.arange(n)

    def eliminate(k, m):
        col = jnp.where(rows >= k, jnp.abs(m[:, k]), -1.0)
        p = jnp.argmax(col)
        rk, rp = m[k], m[p]
        m = m.at[k].set(rp).at[p].set(rk)
        factors = jnp.where(rows > k, m[:, k] / m[k, k], 0.0)
        return m - factors[:, None] * m[k][None, :]

    m = jax.lax.fori_loop(0, n, eliminate, m)

    def back(i, x):
        k = n - 1 - i
        xk = (m[k, n:] - m[k, :n] @ x) / m[k, k]
        return x.at[k].set(xk)

    x = jax.lax.fori_loop(0, n, back, jnp.zeros_like(m[:, n:]))
    return x[:, 0] if vector else x


def _unblocked_cholesky(a):
    """Lower Cholesky factor of a small SPD `a` (column by column, `lax.fori_loop`)."""
    n = a.shape[0]
    rows = jnp.arange(n)

    def column(j, lower):
        v = a[:, j] - lower @ lower[j, :]
        d = jnp.sqrt(v[j])
        return lower.at[:, j].set(jnp.where(rows > j, v / d, jnp.where(rows == j, d, 0.0)))

    return jax.lax.fori_loop(0, n, column, jnp.zeros_like(a))


def _lower_inverse(lower):
    """Inverse of a small lower-triangular matrix (forward substitution on the identity)."""
    n = lower.shape[0]
    eye = jnp.eye(n, dtype=lower.dtype)

    def row(i, x):
        return x.at[i].set((eye[i] - lower[i] @ x) / lower[i, i])

    return jax.lax.fori_loop(0, n, row, jnp.zeros_like(lower))


_GROUP = 16  # systems per group of `grouped_vmap` (the solid ring's 97 harmonics: 7 groups of 14)


def grouped_vmap(fn, *args, group: int = _GROUP):
    """`jax.vmap(fn)(*args)` over the leading axis, computed at most `group` entries at a time.

    A `lax.map` over groups, each group vmapped; the last group is padded
    with copies of the final entry, whose results are dropped. Many small
    systems batched all at once stream every step's operands of all of them
    through memory before the next step; a group's working set stays in
    the core's cache: for the solid ring's 97 harmonic systems the groups
    halve the time (docs/benchmarks.md, "Measurements behind design
    choices"); the numbers are the same bit for bit.
    """
    leaves = jax.tree_util.tree_leaves(args)
    n = leaves[0].shape[0]
    groups = -(-n // group)
    if groups <= 1:
        return jax.vmap(fn)(*args)
    size = -(-n // groups)
    pad = groups * size - n

    def split(x):
        if pad:
            x = jnp.concatenate([x, jnp.repeat(x[-1:], pad, axis=0)])
        return x.reshape(groups, size, *x.shape[1:])

    out = jax.lax.map(lambda a: jax.vmap(fn)(*a), jax.tree_util.tree_map(split, args))
    return jax.tree_util.tree_map(lambda y: y.reshape(groups * size, *y.shape[2:])[:n], out)


# Columns per step of the banded Cholesky: 97 solves of 285 unknowns, half-bandwidth 50 (the
# solid ring model), measured fastest at 16 (8: +20 %, 32: +30 %); again on half-bandwidth 38
# in groups of 14 (12: +1 %, 20: +9 %, 24: +7 %; one core).
_BAND_BLOCK = 16


def _index(shape, axis):
    # Index grids as iota, not constants: the compiled programs stay small.
    return jax.lax.broadcasted_iota(jnp.int32, shape, axis)


def band_of(a, bandwidth: int):
    """Lower band of `a` (n, n) by columns: `band[j, r] = a[j + r, j]`, (n, p + 1), zero past the end."""
    n, q = a.shape[0], bandwidth + 1
    col = _index((n, q), 0)
    rows = col + _index((n, q), 1)
    return jnp.where(rows < n, a[jnp.minimum(rows, n - 1), col], 0.0)


def _band_entries(band, rows, cols):
    """$A$[`rows`, `cols`] (index arrays of one shape) of symmetric $A$ from its lower `band`, zero off the band."""
    p = band.shape[1] - 1
    lo, diff = jnp.minimum(rows, cols), jnp.abs(rows - cols)
    return jnp.where(diff <= p, band[lo, jnp.minimum(diff, p)], 0.0)


_SLICED_DIAGONALS = 64  # banded_matvec: up to this many diagonals a loop over them, past it a dense product


def banded_matvec(band, x):
    """$A x$ for symmetric $A$ given by its lower `band` (`band_of`); `x` is (n, k)."""
    # Row j: sum_r A[j, j + r] x[j + r] + sum_{r >= 1} A[j, j - r] x[j - r], with
    # A[j, j + r] = band[j, r] and A[j, j - r] = band[j - r, r]: one loop over the diagonals,
    # each a shifted slice of x and of its products, no gather or scatter. The solid ring's
    # 97 systems (285 unknowns, half-bandwidth 50, 11 right-hand sides; 2 cores): 9.6 ms, and
    # its reverse mode compiles in 0.46 s; a scatter-add of the lower part took 126 ms (the
    # tangent of every solve: `factored_solve`, `banded_spd_gram`), gathers of every
    # x[j +- r] 117 ms, the loop unrolled 11 ms but 7.5 s to compile in reverse mode.
    n, q = band.shape
    if q > _SLICED_DIAGONALS:  # a wide band (a dense matrix's): rebuild A, one product
        return _band_entries(band, _index((n, n), 0), _index((n, n), 1)) @ x
    k = x.shape[1]
    zeros = jnp.zeros((q, k), x.dtype)
    x_pad = jnp.concatenate([x, zeros])  # x[j + r] = x_pad[j + r], zero past the end
    diagonals = band.T[:, :, None]  # (q, n, 1)

    def add_diagonal(r, y):
        d = diagonals[r]
        y = y + d * jax.lax.dynamic_slice_in_dim(x_pad, r, n)  # A[j, j + r] x[j + r]
        below = jnp.concatenate([zeros, d * x])  # row c + q: A[c + r, c] x[c]
        return y + jax.lax.dynamic_slice_in_dim(below, q - r, n)  # A[j, j - r] x[j - r]

    return jax.lax.fori_loop(1, q, add_diagonal, diagonals[0] * x)


def _sweep(band, b, block: int, keep_factor: bool):
    """The blocked right-looking Cholesky sweep of `banded_cholesky`, with the forward
    substitution of `b` (n, k) fused in where `b` is given.

    Returns `(inverses, panels, gram)`: the factor's blocks if `keep_factor`
    (else None) and, with `b`, $b^\\top A^{-1} b = y^\\top y$ for $y = L^{-1} b$
    (else None). The rows each step adds to the window are gathered from the
    band before the loop, all steps at once.
    """
    n, q1 = band.shape
    p, m = q1 - 1, block
    nb = -(-n // m)
    q = p + m
    # Past the end: identity (so the last blocks factorise), no coupling.
    extra = nb * m + q - n
    pad = jnp.zeros((extra, q1), band.dtype).at[:, 0].set(1.0)
    padded = jnp.concatenate([band, pad])

    def entries(rows, cols):  # A[rows, cols], the padded rows included
        return _band_entries(padded, rows, cols)

    first = entries(_index((q, q), 0), _index((q, q), 1))  # A[0:q, 0:q]
    # Step i's new rows: A[j + p : j + q, j : j + q] for the next window's start j = (i + 1) m.
    start = (_index((nb, m, q), 0) + 1) * m
    new_rows = entries(start + p + _index((nb, m, q), 1), start + _index((nb, m, q), 2))

    def step(i, state):
        w, inverses, panels, r, gram = state
        inv = _lower_inverse(_unblocked_cholesky(w[:m, :m]))
        panel = w[m:, :m] @ inv.T
        reduced = w[m:, m:] - panel @ panel.T
        new = new_rows[i]
        w = jnp.concatenate([jnp.concatenate([reduced, new[:, :p].T], axis=1), new])
        if keep_factor:
            inverses, panels = inverses.at[i].set(inv), panels.at[i].set(panel)
        if b is not None:
            y = inv @ jax.lax.dynamic_slice_in_dim(r, i * m, m)
            below = jax.lax.dynamic_slice_in_dim(r, i * m + m, p) - panel @ y
            r = jax.lax.dynamic_update_slice_in_dim(r, below, i * m + m, 0)
            gram = gram + y.T @ y
        return w, inverses, panels, r, gram

    dtype = band.dtype
    factor = (jnp.zeros((nb, m, m), dtype), jnp.zeros((nb, p, m), dtype)) if keep_factor else (None, None)
    if b is None:
        r = gram = None
    else:
        r = jnp.zeros((nb * m + p, b.shape[1]), dtype).at[:n].set(b)
        gram = jnp.zeros((b.shape[1], b.shape[1]), dtype)
    _, inverses, panels, _, gram = jax.lax.fori_loop(0, nb, step, (first, *factor, r, gram))
    return inverses, panels, gram


def banded_cholesky(band, block: int = _BAND_BLOCK):
    """Cholesky factor of SPD $A$ from its lower `band` (n, p + 1) (`band_of`).

    Right-looking by blocks of `block` = $m$ columns (`lax.fori_loop`): the
    state is the $(p + m)$-square window of the partly reduced matrix; each
    step factorises and inverts its $m \\times m$ diagonal block (short
    loops), computes the $p \\times m$ panel below it and the rank-$m$ update
    as matrix products, then slides the window by $m$, adding the new rows
    from the band. $O(n p^2)$ work, $O(n p)$ memory, $n/m$ steps. Returns the
    inverse diagonal blocks (n_b, m, m) and the panels (n_b, p, m) for
    `banded_cholesky_solve`.
    """
    inverses, panels, _ = _sweep(band, None, block, keep_factor=True)
    return inverses, panels


def banded_cholesky_solve(factor, b):
    """Solve $A x = b$ from `banded_cholesky`; `b` is (n, k)."""
    inverses, panels = factor
    nb, m, _ = inverses.shape
    p = panels.shape[1]
    n, k = b.shape
    r = jnp.zeros((nb * m + p, k), b.dtype).at[:n].set(b)

    def forward(i, r):
        j = i * m
        y = inverses[i] @ jax.lax.dynamic_slice_in_dim(r, j, m)
        below = jax.lax.dynamic_slice_in_dim(r, j + m, p) - panels[i] @ y
        return jax.lax.dynamic_update_slice_in_dim(
            jax.lax.dynamic_update_slice_in_dim(r, y, j, 0), below, j + m, 0
        )

    y = jax.lax.fori_loop(0, nb, forward, r).at[nb * m :].set(0.0)

    def backward(t, x):
        j = (nb - 1 - t) * m
        below = jax.lax.dynamic_slice_in_dim(x, j + m, p)
        rhs = jax.lax.dynamic_slice_in_dim(x, j, m) - panels[nb - 1 - t].T @ below
        return jax.lax.dynamic_update_slice_in_dim(x, inverses[nb - 1 - t].T @ rhs, j, 0)

    return jax.lax.fori_loop(0, nb, backward, y)[:n]


class SPDFactor(NamedTuple):
    """A symmetric positive definite matrix's lower band and its Cholesky factor (`spd_factor`)."""

    band: Array
    inverses: Array
    panels: Array


def spd_factor(band) -> SPDFactor:
    """Factorise SPD $A$ given by its lower `band` (`band_of`; a dense matrix: `band_of(a, n - 1)`).

    The factor is computed from `stop_gradient(band)`: `factored_solve`
    differentiates implicitly, so one factor serves any number of solves
    (and of vmapped right-hand sides) and their derivatives.
    """
    inverses, panels = banded_cholesky(jax.lax.stop_gradient(band))
    return SPDFactor(band, inverses, panels)


def factored_solve(factor: SPDFactor, b):
    """Solve $A x = b$ (`b` (n, k)) with `spd_factor(band)`.

    `jax.lax.custom_linear_solve`: the derivative of $x$ is another solve with
    the same factor (reverse mode stores no factorisation steps); the
    tangent's matrix product is banded.
    """
    return jax.lax.custom_linear_solve(
        lambda x: banded_matvec(factor.band, x),
        b,
        lambda _, r: banded_cholesky_solve((factor.inverses, factor.panels), r),
        symmetric=True,
    )


def banded_spd_solve(band, b):
    """Solve $A x = b$ for SPD $A$ given by its lower `band` (n, p + 1); `b` is (n, k)."""
    return factored_solve(spd_factor(band), b)


@jax.custom_jvp
def banded_spd_gram(band, b):
    """$b^\\top A^{-1} b$ (k, k) for SPD $A$ given by its lower `band` (n, p + 1) and `b` (n, k).

    The work-conjugate quantities of a linear elastic solve (compliances,
    flexibility matrices) need only this, not $A^{-1} b$ itself: computed as
    $y^\\top y$, $y = L^{-1} b$, the forward substitution fused into the
    Cholesky sweep, no factor stored and no back substitution (the solid
    ring's harmonic systems it takes about two thirds of the time of factor,
    solve and product; docs/benchmarks.md). Its derivative,
    $\\dot b^\\top x + x^\\top \\dot b - x^\\top \\dot A x$ with $x = A^{-1} b$,
    takes the solve `banded_spd_solve` (differentiable again, in both modes).
    """
    return _sweep(band, b, _BAND_BLOCK, keep_factor=False)[2]


@banded_spd_gram.defjvp
def _banded_spd_gram_jvp(primals, tangents):
    band, b = primals
    d_band, d_b = tangents
    x = banded_spd_solve(band, b)
    d_x_b = d_b.T @ x
    return b.T @ x, d_x_b + d_x_b.T - x.T @ banded_matvec(d_band, x)
