"""Flexible ring (rim + sleeve on bolts) in series with the ring-planet mesh (paper §III.B)."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._ring.beam import bolted_ring_compliance
from jaxgear._ring.curved_rings import ring_sections

from helpers import rejects

THICKNESSES = (3e-3, 6e-3, 9e-3, 12e-3, 15e-3, 18e-3)  # paper Fig. 7


@pytest.fixture
def paper():
    # This file tests the paper's in-plane ring model (tests/test_ring_solid.py the default).
    return jg.paper_system(ring_model="paper")


def test_mean_ring_stiffness_increases_with_sleeve_thickness(paper):
    study = jg.sleeve_study(paper, THICKNESSES, n=64)
    mean = np.asarray(study.mean)
    assert np.all(np.diff(mean) > 0)
    assert np.all(mean < float(study.rim_only_mean))
    assert float(study.rim_only_mean) < float(study.rigid_mean)
    assert np.all(np.diff(np.asarray(study.k_fr)) > 0)


def test_limits_rigid_sleeve_and_rigid_ring():
    # A ring with a 200 mm rim lets the sleeve grow far past the paper's range.
    system = jg.paper_system(rim_thickness=0.2, ring_model="paper")
    mid = math.pi / system.ring_structure.n_bolts
    rim_only = float(jg.ring_structural_stiffness(system, mid, rigid_sleeve=True))
    ts = (0.005, 0.01, 0.02, 0.04, 0.08, 0.16)
    gaps = []  # sleeve share of the compliance, relative to the rim-only compliance
    for t in ts:
        s = jg.replace(system, sleeve_thickness=t)
        gaps.append((1 / float(jg.ring_structural_stiffness(s, mid)) - 1 / rim_only) * rim_only)
    assert all(a > b > 0 for a, b in zip(gaps, gaps[1:]))
    # Thin wall: in-plane bending, I = H t^3 / 12, so the share falls as t^-3.
    for a, b in zip(gaps[:3], gaps[1:3]):
        assert a / b == pytest.approx(8.0, rel=0.05)
    assert gaps[-1] < 1e-4 * gaps[0]
    # With the rim rigid too, only the sleeve is left: its share falls the same
    # way with t, and the mesh tends to the rigid-ring value once the sleeve is
    # stiff (here also through its height, EI = E H t^3 / 12, geometry unchanged).
    rigid = float(jg.mean_mesh_stiffness(system, "ring", rigid_ring=True))
    mesh_gaps = [
        1
        - float(jg.mean_mesh_stiffness(jg.replace(system, sleeve_thickness=t), "ring", mid, rigid_rim=True))
        / rigid
        for t in ts
    ]
    assert all(a > b > 0 for a, b in zip(mesh_gaps, mesh_gaps[1:]))
    for factor, tol in ((1e6, 1e-2), (1e9, 1e-5)):
        stiff = eqx.tree_at(
            lambda x: x.ring_structure.sleeve_height, system, system.ring_structure.sleeve_height * factor
        )
        k = float(jg.mean_mesh_stiffness(stiff, "ring", mid, rigid_rim=True))
        assert 0 < 1 - k / rigid < tol


def test_k_fr_periodic_in_bolt_angle(paper):
    nb = paper.ring_structure.n_bolts
    span = 2 * math.pi / nb
    theta = jnp.array([0.0, 0.02, 0.07, 0.11])
    k0 = np.asarray(jg.ring_structural_stiffness(paper, theta))
    k1 = np.asarray(jg.ring_structural_stiffness(paper, theta + span))
    k5 = np.asarray(jg.ring_structural_stiffness(paper, theta + 5 * span))
    np.testing.assert_allclose(k1, k0, rtol=1e-10)
    np.testing.assert_allclose(k5, k0, rtol=1e-10)
    # It does vary within a span: the bolt modulation the dynamics will see.
    k = np.asarray(jg.ring_structural_stiffness(paper, jnp.linspace(0, span, 9)))
    assert (k.max() - k.min()) / k.mean() > 0.05


@pytest.mark.extended  # ~30 s: the solid ring at mirrored angles
def test_ring_compliance_mirror_symmetry(paper):
    rim, sleeve = ring_sections(paper.gears.ring, paper.material, paper.ring_structure)
    nb = paper.ring_structure.n_bolts
    span = 2 * math.pi / nb
    flip = np.array([1.0, -1.0, -1.0])
    for sec in (rim, sleeve):
        for theta in (0.01, 0.05, 0.1):
            c = np.asarray(bolted_ring_compliance(sec, nb, theta))
            cm = np.asarray(bolted_ring_compliance(sec, nb, span - theta))
            np.testing.assert_allclose(cm, c * np.outer(flip, flip), atol=1e-10 * np.abs(c).max())
        mid = np.asarray(bolted_ring_compliance(sec, nb, span / 2))
        assert abs(mid[0, 1]) < 1e-12 * np.abs(mid).max()
        assert abs(mid[0, 2]) < 1e-12 * np.abs(mid).max()


def test_flexible_ring_is_in_series(paper):
    phase = jnp.linspace(0, 0.99, 11)
    angle = 0.05
    k_rigid = jg.mesh_stiffness_at(paper, "ring", phase, rigid_ring=True)
    k_fr = jg.ring_structural_stiffness(paper, angle)
    k = jg.mesh_stiffness_at(paper, "ring", phase, angle)
    np.testing.assert_allclose(np.asarray(1 / k), np.asarray(1 / k_rigid + 1 / k_fr), rtol=1e-13)


@pytest.mark.extended  # ~30-60 s on 2 cores; reverse mode through K_fr: tests/test_budget.py (slow)
def test_grad_of_mean_ring_stiffness_wrt_sleeve_thickness():
    # Through the default solid ring model (jg.paper_system, not this file's fixture).
    def f(t):
        return jg.mean_mesh_stiffness(jg.paper_system(sleeve_thickness=t), "ring", bolt_angle=0.05)

    for t0 in (6e-3,):
        g = float(jax.grad(f)(t0))
        h = 1e-5 * t0
        fd = (float(f(t0 + h)) - float(f(t0 - h))) / (2 * h)
        assert g == pytest.approx(fd, rel=1e-6)


def test_vmap_over_sixteen_thicknesses_equals_loop(paper):
    ts = jnp.linspace(3e-3, 18e-3, 16)
    f = jax.jit(lambda t: jg.ring_structural_stiffness(jg.replace(paper, sleeve_thickness=t), 0.05))
    batched = np.asarray(jax.vmap(f)(ts))
    looped = np.asarray([f(t) for t in ts])
    np.testing.assert_allclose(batched, looped, rtol=1e-12)


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"sleeve_thickness": 0.0}, r"sleeve_thickness=0.*> 0"),
        ({"sleeve_thickness": -1e-3}, r"sleeve_thickness=-0.001"),
        ({"sleeve_thickness": 0.03}, r"sleeve_thickness=0.03.*rim thickness"),
        ({"sleeve_thickness": float("inf")}, r"sleeve_thickness=inf.*finite"),
        ({"n_bolts": 1}, r"n_bolts=1.*>= 2"),
        ({"n_bolts": 12.0}, r"n_bolts=12.0.*int"),
        ({"sleeve_height": float("nan")}, r"sleeve_height=nan.*finite"),
    ],
)
def test_invalid_ring_inputs(overrides, match):
    ((name, value),) = overrides.items()
    with rejects(match, name, value):
        jg.paper_system(**overrides)
