"""Cyclic planet symmetry and the periodic solve's block reduction (jaxgear._dynamics.symmetry)."""

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._dynamics.layout import Layout
from jaxgear._dynamics.model import PlanetaryModel
from jaxgear._dynamics.periodic_inputs import TSIT5_STAGES, SegmentInputs
from jaxgear._dynamics.periodic_maps import segment_maps
from jaxgear._dynamics.runge_kutta import SecondOrderTsit5
from jaxgear._dynamics.symmetry import cyclic_symmetric, planet_rotation, symmetry_blocks

from helpers import paper_ring_system


def _symmetric(system):
    return cyclic_symmetric(system.gears, system.ring_structure.n_bolts)


@pytest.fixture(scope="module")
def model():
    return eqx.filter_jit(PlanetaryModel)(paper_ring_system())  # jitted: eager construction takes ~25 s


def _field_matrices(model, t):
    k_s, k_r = model.stiffness(t)
    k = model.k_lin + (model.b_sun.T * k_s) @ model.b_sun + (model.b_ring.T * k_r) @ model.b_ring
    c = model.c_lin + model.c_sun * model.b_sun.T @ model.b_sun + model.c_ring * model.b_ring.T @ model.b_ring
    m_inv = np.diag(1.0 / np.asarray(model.mass))
    return m_inv @ np.asarray(k), m_inv @ np.asarray(c)


def test_planet_rotation_is_a_symmetry_of_the_paper_stage(model):
    # z_s = 48, z_r = 162 (multiples of N = 3: planets in phase) and 24 bolts:
    # every planet sees the same stiffness, so S commutes with M^-1 K(t) and
    # M^-1 C (gyroscopic part included) at every instant, to rounding.
    assert _symmetric(paper_ring_system())
    s = planet_rotation(model.layout)
    assert np.allclose(s @ s.T, np.eye(17), atol=1e-14)
    assert np.allclose(np.linalg.matrix_power(s, 3), np.eye(17), atol=1e-14)
    for t in (0.0, 0.13, 0.37, 5.3, 20.9):
        for a in _field_matrices(model, t):
            assert np.max(np.abs(s @ a - a @ s)) < 1e-13 * np.max(np.abs(a))


def test_blocks_are_an_orthogonal_split_into_invariant_subspaces(model):
    blocks = symmetry_blocks(model.layout)
    # N = 3: the rotational class (k = 0; sun, carrier, 3 planet dof: 5) and one 2-D pair (12).
    assert [(q.shape[1], paired) for q, paired in blocks] == [(5, False), (12, True)]
    q = np.concatenate([b for b, _ in blocks], axis=1)
    assert np.max(np.abs(q.T @ q - np.eye(17))) < 1e-13
    d0 = blocks[0][0].shape[1]
    for t in (0.0, 0.37, 5.3):
        for a in _field_matrices(model, t):
            r = q.T @ a @ q
            assert np.max(np.abs(r[:d0, d0:])) < 1e-13 * np.max(np.abs(a))
            assert np.max(np.abs(r[d0:, :d0])) < 1e-13 * np.max(np.abs(a))
    # On the pair, the basis is [U, JU] with J^2 = -1 and J = (S - cos)/sin.
    s = planet_rotation(model.layout)
    w = blocks[1][0]
    j = (s - np.cos(2 * np.pi / 3) * np.eye(17)) / np.sin(2 * np.pi / 3)
    assert np.max(np.abs(j @ w[:, :6] - w[:, 6:])) < 1e-12
    assert np.max(np.abs(j @ j @ w + w)) < 1e-12


def test_other_planet_counts_and_broken_symmetry():
    # N = 4 has a 1-D class k = 2 besides k = 0 and the pair k = 1.
    layout = Layout(4, True)
    blocks = symmetry_blocks(layout)
    assert [paired for _, paired in blocks] == [False, True, False]
    assert sum(q.shape[1] for q, _ in blocks) == layout.size
    # 8 bolts behind 3 planets: each planet sees its own bolt angle, no symmetry.
    assert not _symmetric(paper_ring_system(n_bolts=8))


@pytest.mark.extended  # ~30 s: compiles the segment maps twice (end to end: periodic = transient)
def test_block_reduced_maps_equal_the_full_ones(model):
    # The segment maps from the reduced blocks (23 columns, half of the pair
    # rebuilt by J) equal those of the whole space (35 columns).
    adj = diffrax.RecursiveCheckpointAdjoint()
    solver = jg.StagedTsit5()
    inputs = SegmentInputs(model, 27, 64, solver)
    reduced = segment_maps(model, symmetry_blocks(model.layout), inputs, solver, adj)[0]
    full = segment_maps(model, [(np.eye(17), False)], inputs, solver, adj)[0]
    # Relative to each segment's largest entry. The homogeneous columns agree
    # to 1e-12; the forced column (static deflection under the full load,
    # entries up to ~30, built from cancelling terms) to 1e-9.
    # (rows, segments, columns): every segment.
    scale = jnp.max(jnp.abs(full), axis=(0, 2), keepdims=True)
    err = jnp.abs(reduced - full) / scale
    assert float(jnp.max(err[..., :-1])) < 1e-12
    assert float(jnp.max(err[..., -1])) < 1e-9


# Both Nystrom-form checks: 40 steps over [0, 5], 17 saves between the steps.
_SECOND_ORDER_GRID = dict(
    t0=0.0,
    t1=5.0,
    dt0=None,
    stepsize_controller=diffrax.StepTo(jnp.linspace(0.0, 5.0, 41)),
    saveat=diffrax.SaveAt(ts=jnp.linspace(0.05, 4.95, 17)),
)


def test_second_order_tsit5_is_tsit5():
    # The Nystrom form of Tsit5 on (x, v) with x' = v: Tsit5's numbers to
    # rounding, at the steps and through the dense output.
    def field(t, y, args):
        x, v = y
        return v, {"a": -x["a"] - 0.1 * v["a"] + jnp.sin(3 * t)}

    kw = _SECOND_ORDER_GRID
    flat = diffrax.ODETerm(lambda t, y, args: jnp.stack([y[1], -y[0] - 0.1 * y[1] + jnp.sin(3 * t)]))
    a = diffrax.diffeqsolve(flat, diffrax.Tsit5(), y0=jnp.array([1.0, 0.0]), **kw).ys
    x, v = diffrax.diffeqsolve(
        diffrax.ODETerm(field), SecondOrderTsit5(), y0=({"a": jnp.array(1.0)}, {"a": jnp.array(0.0)}), **kw
    ).ys
    assert float(jnp.max(jnp.abs(a[:, 0] - x["a"]))) < 1e-14
    assert float(jnp.max(jnp.abs(a[:, 1] - v["a"]))) < 1e-14


def test_second_order_tsit5_running_integral_is_tsit5():
    # A third part q' = g(t, x, v) that the field does not read (the periodic
    # maps' mesh-force integrals): summed with Tsit5's weights only, it is
    # Tsit5's q on the whole first-order state, to rounding, and so are x, v
    # and the dense output at the saves.
    def g(t, x, v):
        return jnp.cos(2 * t) * x + 0.3 * v

    def field(t, y, args):
        x, v, _ = y
        return v, -x - 0.1 * v + jnp.sin(3 * t), g(t, x, v)

    kw = _SECOND_ORDER_GRID
    flat = diffrax.ODETerm(
        lambda t, y, args: jnp.stack([y[1], -y[0] - 0.1 * y[1] + jnp.sin(3 * t), g(t, y[0], y[1])])
    )
    a = diffrax.diffeqsolve(flat, diffrax.Tsit5(), y0=jnp.array([1.0, 0.0, 0.0]), **kw).ys
    y0 = (jnp.array(1.0), jnp.array(0.0), jnp.array(0.0))
    b = diffrax.diffeqsolve(diffrax.ODETerm(field), SecondOrderTsit5(), y0=y0, **kw).ys
    for i in range(3):
        assert float(jnp.max(jnp.abs(a[:, i] - b[i]))) < 1e-14
    assert float(jnp.max(jnp.abs(b[2]))) > 0.1  # the integral is not trivially zero


@pytest.mark.extended  # ~20 s: the segment inputs evaluated both ways
def test_tabulated_segment_inputs_equal_direct_evaluation(model):
    # With a Tsit5 solver the periodic solve looks the mesh inputs up in a
    # table made at every stage time of its grid; another solver evaluates
    # them. At every stage time (jump-straddling steps 1e-9 long included),
    # the two are the same numbers.
    table = SegmentInputs(model, 27, 64, jg.StagedTsit5())
    direct = SegmentInputs(model, 27, 64, diffrax.Heun())
    assert table.k is not None and direct.k is None
    grid = np.asarray(table.grid)
    h = np.diff(grid)
    assert np.min(h) < 1e-8  # the straddles are there
    for j in sorted(set(range(0, 64, 5)) | {int(np.argmin(h)), 15, 16, 63}):
        for c in TSIT5_STAGES:
            t = grid[j] + c * h[j]
            for u, w in zip(table(t), direct(t)):
                np.testing.assert_allclose(np.asarray(u), np.asarray(w), rtol=1e-13, atol=1e-13)


@pytest.mark.extended  # ~20 s: two compiles of the segment maps
def test_maps_with_second_order_tsit5_equal_diffrax_tsit5(model):
    # The default (StagedTsit5, integrated as SecondOrderTsit5) against
    # diffrax's own Tsit5 on the same (positions, velocities) state.
    adj = diffrax.RecursiveCheckpointAdjoint()
    blocks = symmetry_blocks(model.layout)
    inputs = SegmentInputs(model, 27, 64, jg.StagedTsit5())
    ours = segment_maps(model, blocks, inputs, jg.StagedTsit5(), adj)[0]
    theirs = segment_maps(model, blocks, inputs, diffrax.Tsit5(), adj)[0]
    scale = jnp.max(jnp.abs(theirs), axis=(0, 2), keepdims=True)
    assert float(jnp.max(jnp.abs(ours - theirs) / scale)) < 1e-12


def test_staged_tsit5_is_tsit5():
    # Same tableau, unrolled stages: the same numbers to rounding, dense output included.
    term = diffrax.ODETerm(lambda t, y, args: jnp.stack([y[1], -y[0] - 0.1 * y[1] + jnp.sin(3 * t)]))
    kw = dict(
        t0=0.0,
        t1=5.0,
        dt0=None,
        y0=jnp.array([1.0, 0.0]),
        stepsize_controller=diffrax.StepTo(jnp.linspace(0.0, 5.0, 41)),
        saveat=diffrax.SaveAt(ts=jnp.linspace(0.05, 4.95, 17)),
    )
    a = diffrax.diffeqsolve(term, diffrax.Tsit5(), **kw).ys
    b = diffrax.diffeqsolve(term, jg.StagedTsit5(), **kw).ys
    assert float(jnp.max(jnp.abs(a - b))) < 1e-14
