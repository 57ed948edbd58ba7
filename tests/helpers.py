"""Shared test helpers: one way to compare numbers (after diffrax's `tree_allclose`), one way to expect a rejection."""

import contextlib
import itertools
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


# Figures read back (tests/test_figures.py and the figure of a speed sweep with failed rows).


def _tick_labels(ax):
    # The tick labels drawn: those of ticks inside the axes' view limits.
    out = []
    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        lo, hi = min(lo, hi), max(lo, hi)
        for loc, label in zip(axis.get_ticklocs(), axis.get_ticklabels()):
            if lo - 1e-9 * (hi - lo) <= loc <= hi + 1e-9 * (hi - lo) and label.get_visible():
                out.append(label)
    return out


def texts(fig):
    """Every drawn, non-empty text of `fig` with its box in display units: titles, axis and
    tick labels, legends, annotations."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    artists = [fig._suptitle] if fig._suptitle is not None else []
    for legend in fig.legends:
        artists += legend.get_texts()
    for ax in fig.axes:
        artists += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        artists += _tick_labels(ax) + list(ax.texts)
        if ax.get_legend() is not None:
            artists += ax.get_legend().get_texts()
    return [
        (a.get_text(), a.get_window_extent(renderer))
        for a in artists
        if a.get_visible() and a.get_text().strip()
    ]


def overlapping(fig):
    """Pairs of texts whose boxes overlap (by more than a pixel each way)."""
    boxes = texts(fig)
    pairs = []
    for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2):
        dx = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
        dy = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
        if dx > 1 and dy > 1:
            pairs.append((a, b))
    return pairs
