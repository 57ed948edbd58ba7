"""The banded SPD kernels (`jaxgear._core.linalg`) against dense NumPy: exact algebra, float64.

Sizes are not multiples of the Cholesky's block (16), so the padded last block is exercised.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxgear._core import linalg as L

from helpers import assert_close

N, P, K = 70, 13, 5  # unknowns, half-bandwidth, right-hand sides


def _banded(seed: int, dominance: float):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((N, N))
    a = np.triu(np.tril(a + a.T, P), -P)
    return a + dominance * np.eye(N)


def _system(seed: int = 0):
    a = _banded(seed, 4.0 * P)  # diagonally dominant: SPD
    b = np.random.default_rng(seed + 1).standard_normal((N, K))
    return a, b


@pytest.mark.parametrize(
    "n, p",
    [(N, P), (N, 0), (N, N - 1), (300, 50), (300, 100)],  # sliced diagonals, and a wide band rebuilt
    ids=["narrow", "diagonal", "dense", "ring-sized", "wide"],
)
def test_banded_matvec_equals_the_dense_product(n, p):
    rng = np.random.default_rng(n + p)
    a = rng.standard_normal((n, n))
    a = np.triu(np.tril(a + a.T, p), -p)
    x = rng.standard_normal((n, K))
    got = jax.jit(L.banded_matvec)(L.band_of(jnp.asarray(a), p), jnp.asarray(x))
    assert_close(got, a @ x, rtol=1e-13, atol=1e-13 * np.abs(a @ x).max(), name="A x")


def test_banded_solve_and_gram_equal_dense_algebra():
    a, b = _system()
    band = L.band_of(jnp.asarray(a), P)
    x = np.linalg.solve(a, b)
    assert_close(L.banded_spd_solve(band, jnp.asarray(b)), x, rtol=1e-12, atol=1e-14, name="A^-1 b")
    gram = np.asarray(L.banded_spd_gram(band, jnp.asarray(b)))
    assert_close(gram, b.T @ x, rtol=1e-12, name="b^T A^-1 b")
    assert_close(gram, gram.T, rtol=1e-14, name="the Gram matrix is symmetric")


def test_banded_gram_vmaps_like_a_loop():
    systems = [_system(seed) for seed in (0, 2, 4)]
    bands = jnp.stack([L.band_of(jnp.asarray(a), P) for a, _ in systems])
    rhs = jnp.stack([jnp.asarray(b) for _, b in systems])
    batched = jax.vmap(L.banded_spd_gram)(bands, rhs)
    for i in range(3):
        assert_close(batched[i], L.banded_spd_gram(bands[i], rhs[i]), rtol=1e-14, name=f"system {i}")


@pytest.mark.parametrize("mode", ["forward", "reverse"])
def test_banded_gram_derivative_matches_finite_differences(mode):
    # f(t) = sum(W * b(t)^T A(t)^-1 b(t)), A(t) = A0 + t A1 (both banded), b(t) = b0 + t b1.
    a0, b0 = _system()
    a1 = _banded(7, 0.0)
    b1 = np.random.default_rng(8).standard_normal((N, K))
    w = np.random.default_rng(9).standard_normal((K, K))

    def f(t):
        band = L.band_of(jnp.asarray(a0) + t * jnp.asarray(a1), P)
        return jnp.sum(jnp.asarray(w) * L.banded_spd_gram(band, jnp.asarray(b0) + t * jnp.asarray(b1)))

    t0, h = 0.3, 1e-5
    d = jax.jvp(f, (t0,), (1.0,))[1] if mode == "forward" else jax.grad(f)(t0)
    fd = (f(t0 + h) - f(t0 - h)) / (2 * h)
    assert_close(d, fd, rtol=1e-7, name=f"d f/dt ({mode} mode) vs central difference")


@pytest.mark.parametrize("count, group", [(3, 16), (9, 4)], ids=["one group", "padded"])
def test_grouped_vmap_equals_vmap(count, group):
    # Groups of at most `group`, the last padded with copies of the final system: the same
    # numbers as one vmap over all of them, bit for bit, and the same derivative.
    systems = [_system(seed) for seed in range(count)]
    bands = jnp.stack([L.band_of(jnp.asarray(a), P) for a, _ in systems])
    rhs = jnp.stack([jnp.asarray(b) for _, b in systems])

    def grouped(b, r):
        return L.grouped_vmap(L.banded_spd_gram, b, r, group=group)

    batched = jax.vmap(L.banded_spd_gram)
    got, want = jax.jit(grouped)(bands, rhs), jax.jit(batched)(bands, rhs)
    assert got.shape == (count, K, K)
    np.testing.assert_array_equal(np.asarray(got), np.asarray(want))

    def total(fn):
        return lambda t: jnp.sum(fn(bands * (1.0 + t), rhs))

    def tangent(fn):  # one compiled program (an eager jvp compiles its operations one by one)
        return jax.jit(lambda t: jax.jvp(total(fn), (t,), (1.0,))[1])(0.1)

    d_grouped, d_batched = tangent(grouped), tangent(batched)
    assert_close(d_grouped, d_batched, rtol=1e-13, name="forward derivative, grouped vs vmapped")


def test_grouped_vmap_takes_pytrees():
    xs = {"a": jnp.arange(10.0), "b": jnp.arange(20.0).reshape(10, 2)}
    got = L.grouped_vmap(lambda d: (d["a"] * 2.0, d["b"].sum()), xs, group=4)
    np.testing.assert_array_equal(np.asarray(got[0]), 2.0 * np.arange(10.0))
    np.testing.assert_array_equal(np.asarray(got[1]), np.arange(20.0).reshape(10, 2).sum(axis=1))
