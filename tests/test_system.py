"""The paper preset and its documented assumptions."""

import jax
import jax.numpy as jnp
import pytest

import jaxgear as jg


def test_table_one_values(paper):
    g = paper.gears
    assert (g.sun.n_teeth, g.planet.n_teeth, g.ring.n_teeth) == (48, 57, 162)
    for gear in (g.sun, g.planet, g.ring):
        assert float(gear.module) == 3.5e-3
        assert float(gear.face_width) == 88e-3
        assert float(gear.pressure_angle) == pytest.approx(0.3490658503988659, rel=1e-15)
    assert float(paper.ring_structure.sleeve_height) == 66e-3


def test_every_assumption_is_documented():
    names = {a.name for a in jg.PAPER_ASSUMPTIONS}
    assert {"n_planets", "youngs_modulus", "n_bolts", "ring_rim_thickness", "sleeve_thickness"} <= names
    for a in jg.PAPER_ASSUMPTIONS:
        assert len(a.reason) > 20 and a.unit


def test_overrides_pass_traced_values():
    # jax.grad through paper_system(face_width=b): the face width is a float leaf.
    g = jax.grad(lambda b: jg.mean_mesh_stiffness(jg.paper_system(face_width=b), "sun"))(0.088)
    k = jg.mean_mesh_stiffness(jg.paper_system(), "sun")
    assert float(g) == pytest.approx(float(k) / 0.088, rel=1e-10)  # exactly linear in B


def test_overrides_apply(paper):
    s = jg.paper_system(n_planets=5, sleeve_thickness=9e-3, n_bolts=30)
    assert s.n_planets == 5 and s.ring_structure.n_bolts == 30
    assert float(s.ring_structure.sleeve_thickness) == 9e-3
    assert jnp.shape(s.gears.planet_angles) == (5,)
