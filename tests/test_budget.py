"""The compliance budget of a planet's load path."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg

from helpers import assert_close


@pytest.fixture(scope="module")
def system():
    return jg.paper_system()


@pytest.mark.parametrize("t", [3e-3, 6e-3, 18e-3])
def test_shares_sum_to_one(system, t):
    budget = jg.compliance_budget(jg.replace(system, sleeve_thickness=t))
    assert abs(float(jnp.sum(budget.share)) - 1.0) < 1e-12
    assert np.all(np.asarray(budget.share) > 0)
    assert budget.parts == jg.BUDGET_PARTS


def test_parts_are_their_sources(system):
    """Each part is the quantity it names (closed forms for the supports)."""
    b = jg.compliance_budget(system)
    c = dict(zip(b.parts, np.asarray(b.compliance)))
    cos2 = np.cos(np.radians(20.0)) ** 2
    assert_close(c["planet_bearing"], 4 * cos2 / 4.5e7, rtol=1e-12)  # preset k_p = 4.5e7 N/m
    assert_close(c["sun_support"], 1 / 1e8, rtol=1e-12)  # paper Table I, sun bearing 1e8 N/m
    assert_close(c["carrier_support"], 4 * cos2 / 1e8, rtol=1e-12)
    mid = np.pi / 24
    assert_close(c["ring_structure"], 1 / float(jg.ring_structural_stiffness(system, mid)), rtol=1e-12)
    assert_close(c["sun_mesh_teeth"], 1 / float(jg.mean_mesh_stiffness(system, "sun")), rtol=1e-12)
    # The bearing dominates the paper stage's path at t = 6 mm.
    assert 0.5 < b.as_dict()["planet_bearing"] < 0.7


@pytest.mark.slow  # ~24 s: reverse mode through the solid ring model
def test_ring_share_gradient_matches_finite_differences(system):
    def share(t):
        return jg.compliance_budget(
            eqx.tree_at(lambda s: s.ring_structure.sleeve_thickness, system, t)
        ).share[2]

    t0 = 6e-3
    g = float(eqx.filter_jit(jax.grad(share))(jnp.asarray(t0)))
    h = 1e-7
    jitted = eqx.filter_jit(share)
    fd = (float(jitted(jnp.asarray(t0 + h))) - float(jitted(jnp.asarray(t0 - h)))) / (2 * h)
    assert g < 0  # a thicker sleeve is stiffer: a smaller share
    assert_close(g, fd, rtol=1e-6)
