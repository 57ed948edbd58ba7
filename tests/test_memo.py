"""Results kept per design (`jaxgear/_core/memo.py`): a look-up for the same numbers, never a stale value."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxgear as jg
from jaxgear._core.memo import memoised
from jaxgear._core.program import compile_ahead, program
from jaxgear._system.stiffness import _ring_stiffness_of


def test_same_numbers_are_a_look_up_and_new_numbers_run():
    calls = []

    @memoised(size=2)
    def f(x, y):
        calls.append(1)
        return x * y

    a = f(np.asarray(2.0), np.asarray(3.0))
    assert f(np.asarray(2.0), jnp.asarray(3.0)) is a  # the same numbers, a JAX array or not
    assert len(calls) == 1
    assert float(f(np.asarray(2.0), np.asarray(4.0))) == 8.0
    assert len(calls) == 2
    f(np.asarray(1.0), np.asarray(1.0))  # the store keeps two: (2, 3) is dropped
    f(np.asarray(2.0), np.asarray(3.0))
    assert len(calls) == 4


def test_traced_arguments_always_run():
    calls = []

    @memoised
    def f(x):
        calls.append(1)
        return 2.0 * x

    g = jax.grad(lambda x: f(x))
    assert float(g(1.0)) == 2.0 and float(g(1.0)) == 2.0
    assert len(calls) == 2


def test_the_stand_in_zeros_of_ahead_compilation_are_not_kept():
    # compile_ahead's first pass gives zeros in place of programs' values: a result kept then
    # would be wrong ever after.
    @program
    def double(x):
        return 2.0 * x

    @memoised
    def f(x):
        return double(x)

    x = np.asarray(21.0)
    out = compile_ahead(lambda: f(x), (x, "test_memo"))
    assert float(out) == 42.0
    assert float(f(x)) == 42.0


def test_a_repeated_solve_of_one_design_gives_the_same_coefficients(paper):
    kept = jg.load_sharing(paper)  # the ring's stiffness now kept for this design
    again = jg.load_sharing(paper)
    _ring_stiffness_of.cache_clear()
    fresh = jg.load_sharing(paper)  # the ring solved again
    for name in ("external", "internal"):
        assert float(getattr(again, name)) == float(getattr(kept, name)) == float(getattr(fresh, name))
