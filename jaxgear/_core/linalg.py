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


_BAND_BLOCK = 16  # columns per step of the banded Cholesky: 97 solves of 285 unknowns, half-bandwidth 50 (the solid ring model), measured fastest at 16 (8: +20 %, 32: +30 %)


def _index(shape, axis):
    # Index grids as iota, not constants: the compiled programs stay small.
    return jax.lax.broadcasted_iota(jnp.int32, shape, axis)


def band_of(a, bandwidth: int):
    """Lower band of `a` (n, n) by columns: `band[j, r] = a[j + r, j]`, (n, p + 1), zero past the end."""
    n, q = a.shape[0], bandwidth + 1
    col = _index((n, q), 0)
    rows = col + _index((n, q), 1)
    return jnp.where(rows < n, a[jnp.minimum(rows, n - 1), col], 0.0)


def banded_matvec(band, x):
    """$A x$ for symmetric $A$ given by its lower `band` (`band_of`); `x` is (n, k)."""
    n, q = band.shape
    rows = _index((n, q), 0) + _index((n, q), 1)  # row j + r of column j
    inside = (rows < n)[..., None]
    xr = jnp.where(inside, x[jnp.minimum(rows, n - 1)], 0.0)  # x[j + r]
    upper = jnp.einsum("jr,jrk->jk", band[:, 1:], xr[:, 1:])  # row j: sum_r A[j, j + r] x[j + r]
    spread = jnp.where(inside, band[..., None] * x[:, None, :], 0.0)  # A[j + r, j] x[j]
    lower = jnp.zeros_like(x).at[rows.ravel()].add(spread.reshape(-1, x.shape[1]), mode="drop")
    return lower + upper


def banded_cholesky(band, block: int = _BAND_BLOCK):
    """Cholesky factor of SPD $A$ from its lower `band` (n, p + 1) (`band_of`).

    Right-looking by blocks of `block` = $m$ columns (`lax.fori_loop`): the
    state is the $(p + m)$-square window of the partly reduced matrix; each
    step factorises and inverts its $m \\times m$ diagonal block (short
    loops), computes the $p \\times m$ panel below it and the rank-$m$ update
    as matrix products, then slides the window by $m$, reading the new rows
    from the band. $O(n p^2)$ work, $O(n p)$ memory, $n/m$ steps. Returns the
    inverse diagonal blocks (n_b, m, m) and the panels (n_b, p, m) for
    `banded_cholesky_solve`.
    """
    n, q1 = band.shape
    p, m = q1 - 1, block
    nb = -(-n // m)
    q = p + m
    # Past the end: identity (so the last blocks factorise), no coupling.
    extra = nb * m + q - n
    pad = jnp.zeros((extra, q1), band.dtype).at[:, 0].set(1.0)
    padded = jnp.concatenate([band, pad])
    a_, b_ = _index((q, q), 0), _index((q, q), 1)
    lo, diff = jnp.minimum(a_, b_), jnp.abs(a_ - b_)

    def window(j):  # A[j:j+q, j:j+q] from the band
        rows = jax.lax.dynamic_slice_in_dim(padded, j, q)
        return jnp.where(diff <= p, rows[lo, jnp.minimum(diff, p)], 0.0)

    def step(i, state):
        w, inverses, panels = state
        inv = _lower_inverse(_unblocked_cholesky(w[:m, :m]))
        panel = w[m:, :m] @ inv.T
        reduced = w[m:, m:] - panel @ panel.T
        w = window((i + 1) * m).at[:p, :p].set(reduced)
        return w, inverses.at[i].set(inv), panels.at[i].set(panel)

    state = (window(0), jnp.zeros((nb, m, m), band.dtype), jnp.zeros((nb, p, m), band.dtype))
    _, inverses, panels = jax.lax.fori_loop(0, nb, step, state)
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
