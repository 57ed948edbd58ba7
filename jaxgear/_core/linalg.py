"""Small dense linear solves in plain jnp (no LAPACK custom call).

XLA's CPU LAPACK custom calls, vmapped inside the same program as a long
diffrax loop, were seen to deadlock in jaxlib's thread pool on this project's
CI machine (a thread parked on a mutex in `jaxlib/cpu/_lapack.so`). The
systems jaxgear solves are small (at most ~100 unknowns; the solid ring model's
per-harmonic ones, a few hundred, use the blocked Cholesky below), so Gaussian
elimination with partial pivoting, written with `lax.fori_loop`, is cheap,
differentiable in both modes and vmappable.
"""

import jax
import jax.numpy as jnp
import numpy as np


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


_BLOCK = 48  # Cholesky block size: 97 solves of 285 unknowns (the solid ring model) compile in 2.0 s and run in 0.25 s at 48; 32: 3.4 s, 0.24 s; 144: 0.9 s, 0.38 s (LAPACK: 0.21 s)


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


def cholesky(a):
    """Blocked lower Cholesky factor of SPD `a` (n, n) in plain jnp: `(lower, inverse diagonal blocks)`.

    Right-looking, blocks of `_BLOCK`; the panel solves and trailing updates
    are matrix products, the diagonal blocks are factorised and inverted by
    short `fori_loop`s. No LAPACK custom call (see the module docstring).
    """
    n = a.shape[0]
    lower = jnp.zeros_like(a)
    inverses = []
    for k0 in range(0, n, _BLOCK):
        k1 = min(k0 + _BLOCK, n)
        l11 = _unblocked_cholesky(a[k0:k1, k0:k1])
        inv = _lower_inverse(l11)
        inverses.append(inv)
        lower = lower.at[k0:k1, k0:k1].set(l11)
        if k1 < n:
            l21 = a[k1:, k0:k1] @ inv.T
            lower = lower.at[k1:, k0:k1].set(l21)
            a = a.at[k1:, k1:].add(-(l21 @ l21.T))
    return lower, tuple(inverses)


def cholesky_solve(factor, b):
    """Solve $A x = b$ from `cholesky(a)`; `b` is (n,) or (n, k)."""
    lower, inverses = factor
    n = lower.shape[0]
    starts = list(range(0, n, _BLOCK))
    y = jnp.zeros_like(b)
    for i, k0 in enumerate(starts):
        k1 = min(k0 + _BLOCK, n)
        y = y.at[k0:k1].set(inverses[i] @ (b[k0:k1] - lower[k0:k1, :k0] @ y[:k0]))
    x = jnp.zeros_like(b)
    for i in reversed(range(len(starts))):
        k0 = starts[i]
        k1 = min(k0 + _BLOCK, n)
        x = x.at[k0:k1].set(inverses[i].T @ (y[k0:k1] - lower[k1:, k0:k1].T @ x[k1:]))
    return x


def spd_solve(a, b):
    """Solve $A x = b$ for symmetric positive definite `a` (n, n), `b` (n,) or (n, k).

    Blocked Cholesky in plain jnp (`cholesky`), differentiated implicitly
    (`jax.lax.custom_linear_solve`: the derivative of $x$ is another solve
    with the same matrix, so reverse mode stores no factorisation steps).
    """
    factor = cholesky(jax.lax.stop_gradient(a))
    return jax.lax.custom_linear_solve(
        lambda x: a @ x, b, lambda _, r: cholesky_solve(factor, r), symmetric=True
    )


def banded_cholesky(a, bandwidth: int):
    """Cholesky factor of SPD `a` (n, n) whose entries vanish beyond `bandwidth` = $p$ off the diagonal.

    Column by column (`lax.fori_loop`) with a sliding $(2p + 1) \\times p$
    window of the factor as the loop's state: $O(n p^2)$ work and $O(n p)$
    memory. Returns the factor's band by rows, `rows[j] = L[j, j-p:j]`, and by
    columns, `cols[j] = L[j:j+p+1, j]` (zero outside the matrix), for
    `banded_cholesky_solve`.
    """
    n, p = a.shape[0], bandwidth
    padded = jnp.pad(a, ((0, p), (0, 0)))
    a_cols = padded[np.arange(n)[:, None] + np.arange(p + 1)[None, :], np.arange(n)[:, None]]  # A[j+r, j]

    def column(j, state):
        window, rows, cols = state  # window[k, q] = L[j - p + k, j - p + q]
        row = window[p]
        v = a_cols[j] - window[p:] @ row
        d = jnp.sqrt(v[0])
        col = jnp.concatenate([d[None], v[1:] / d])
        new_col = jnp.concatenate([jnp.zeros(p - 1, a.dtype), col, jnp.zeros(1, a.dtype)])
        shifted = jnp.concatenate([window[1:, 1:], jnp.zeros((1, p - 1), a.dtype)], axis=0)
        window = jnp.concatenate([shifted, new_col[:, None]], axis=1)
        return window, rows.at[j].set(row), cols.at[j].set(col)

    state = (jnp.zeros((2 * p + 1, p), a.dtype), jnp.zeros((n, p), a.dtype), jnp.zeros((n, p + 1), a.dtype))
    _, rows, cols = jax.lax.fori_loop(0, n, column, state)
    return rows, cols


def banded_cholesky_solve(factor, b):
    """Solve $A x = b$ from `banded_cholesky(a, p)`; `b` is (n, k)."""
    rows, cols = factor
    n, p = rows.shape
    k = b.shape[1]

    def forward(j, y):  # y padded by p zeros in front
        yj = (b[j] - rows[j] @ jax.lax.dynamic_slice(y, (j, 0), (p, k))) / cols[j, 0]
        return y.at[j + p].set(yj)

    y = jax.lax.fori_loop(0, n, forward, jnp.zeros((n + p, k), b.dtype))[p:]

    def backward(i, x):  # x padded by p zeros behind
        j = n - 1 - i
        xj = (y[j] - cols[j, 1:] @ jax.lax.dynamic_slice(x, (j + 1, 0), (p, k))) / cols[j, 0]
        return x.at[j].set(xj)

    return jax.lax.fori_loop(0, n, backward, jnp.zeros((n + p, k), b.dtype))[:n]


def banded_spd_solve(a, b, bandwidth: int):
    """`spd_solve` for a banded `a` (entries zero beyond `bandwidth` off the diagonal); `b` is (n, k).

    Differentiated implicitly, like `spd_solve`; the matrix product of the
    implicit derivative is dense (cheap next to a dense factorisation).
    """
    factor = banded_cholesky(jax.lax.stop_gradient(a), bandwidth)
    return jax.lax.custom_linear_solve(
        lambda x: a @ x, b, lambda _, r: banded_cholesky_solve(factor, r), symmetric=True
    )
