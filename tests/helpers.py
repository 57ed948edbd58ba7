"""Shared test helpers: one way to compare numbers (after diffrax's `tree_allclose`), one way to expect a rejection."""

import contextlib
import re

import numpy as np


def assert_close(actual, expected, *, atol: float = 0.0, rtol: float = 0.0, name: str = "") -> None:
    """Assert `|actual - expected| <= atol + rtol |expected|` elementwise (numbers, arrays or pytrees of them).

    The message names the quantity, both values and the tolerance, so a
    failure reads as a physics statement, not as a bare `False`.
    """
    import jax

    a_leaves, a_def = jax.tree_util.tree_flatten(actual)
    e_leaves, e_def = jax.tree_util.tree_flatten(expected)
    assert a_def == e_def, f"{name}: structures differ ({a_def} vs {e_def})"
    for a, e in zip(a_leaves, e_leaves):
        a, e = np.asarray(a, dtype=np.float64), np.asarray(e, dtype=np.float64)
        err = np.abs(a - e)
        bound = atol + rtol * np.abs(e)
        assert np.all(np.isfinite(a)), f"{name}: {a} is not finite"
        assert np.all(err <= bound), (
            f"{name}: {a} vs {e}: difference {np.max(err):.3g} exceeds atol={atol:g}, rtol={rtol:g}"
        )


@contextlib.contextmanager
def rejects(match: str, name: str, value):
    """Expect a bad input to be rejected: jaxgear's `ValueError` matching `match`, or, for a value of the
    wrong type, the runtime type checker's `TypeCheckError` (a `TypeError`) that this suite turns on and
    that fires first, naming the parameter `name` and the `value`.

    `test_bad_types_raise_value_errors_without_the_type_checker` checks the
    `ValueError`s of those cases in a process without the checker.
    """
    import pytest

    with pytest.raises((ValueError, TypeError)) as info:
        yield
    message = str(info.value)
    if isinstance(info.value, ValueError):
        assert re.search(match, message), f"{match!r} not in {message!r}"
    else:
        assert name in message and repr(value) in message, message[:500]


def paper_ring_system(**overrides):
    """The paper preset with the paper's in-plane ring model (`ring_model="paper"`).

    For tests of the dynamics machinery (periodic against transient, solvers,
    sweeps, sharding, design loops, symmetry), where the ring model is not what
    is tested: one curved-beam solve instead of the default solid model's 97
    harmonic solves, which keeps the suites inside CI's budget. The default
    solid model runs in tests/test_ring_solid.py, the CLI tests, the nominal
    load-sharing tests of tests/test_dynamics.py, the sleeve-thickness gradient
    of tests/test_sensitivity.py and the notebooks.
    """
    import jaxgear as jg

    return jg.paper_system(**{"ring_model": "paper", **overrides})
