"""Small dense linear solves in plain jnp (no LAPACK custom call).

XLA's CPU LAPACK custom calls, vmapped inside the same program as a long
diffrax loop, were seen to deadlock in jaxlib's thread pool on this project's
CI machine (a thread parked on a mutex in `jaxlib/cpu/_lapack.so`). The
systems jaxgear solves are small (at most ~100 unknowns), so Gaussian
elimination with partial pivoting, written with `lax.fori_loop`, is cheap,
differentiable in both modes and vmappable.
"""

import jax
import jax.numpy as jnp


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
