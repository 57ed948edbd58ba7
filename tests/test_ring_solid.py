"""The default ring model: rim, sleeve and bolted flange as a solid of revolution (anchor G).

Anchor G (docs/validation.md): the 3-D finite-element reference `jaxgear.fe`
(Richardson estimates from three meshes, benchmarks/ring_fe.json). The stated
acceptance is 15 %; the model (default mesh, 96 harmonics) is within 2.7 % of
every K_fr, so the tests hold it to 4 % (a change that loses accuracy shows).
"""

import dataclasses
import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg

from helpers import assert_close, rejects

# Anchor G: FE K_fr (GN/m) at a bolt and at mid-span, paper preset.
FE_K = {
    3: (0.2508, 0.2513),
    6: (0.3740, 0.3748),
    9: (0.4883, 0.4893),
    12: (0.5854, 0.5866),
    15: (0.6663, 0.6678),
    18: (0.7373, 0.7389),
}


# Anchor G: FE peak von Mises stresses (MPa) at mid-span under the nominal 12.67 kN, finest
# mesh, read on element faces one wall thickness from the re-entrant corners.
FE_STRESS = {3: (45.8, 31.9), 9: (23.4, 27.9), 18: (13.2, 24.8)}  # sleeve, rim
# Where the FE read them, (r, theta from bolt 0, z) in m, rad, m (benchmarks/ring_fe.json): on
# its grid of points, up to ~2 mm inside the edges that the solid model reads on exactly.
FE_STRESS_AT = {
    3: ((0.3058704, 0.0164062, 0.0927143), (0.287875, 0.0730934, 0.0125714)),
    9: ((0.3088704, 0.0054687, 0.1445714), (0.308875, 0.085898, 0.0)),
    18: ((0.290875, 0.1630968, 0.1068571), (0.308875, 0.0987026, 0.0)),
}


def _with_model(system, **changes):
    return eqx.tree_at(
        lambda s: s.ring_structure, system, dataclasses.replace(system.ring_structure, **changes)
    )


@pytest.mark.parametrize("t_mm", [3, 9, 18])
def test_solid_model_matches_fe_reference(t_mm):
    system = jg.paper_system(sleeve_thickness=t_mm * 1e-3)
    assert isinstance(system.ring_structure.model, jg.SolidRingModel)
    angles = np.array([0.0, math.pi / system.ring_structure.n_bolts])
    k = np.asarray(jg.ring_structural_stiffness(system, angles)) / 1e9
    assert_close(k, np.array(FE_K[t_mm]), rtol=0.04, name=f"K_fr at t = {t_mm} mm (GN/m) vs FE")


def test_paper_model_stays_selectable():
    # Anchor G's table: the paper's in-plane model at 6 mm, mid-span, 0.0982 GN/m.
    paper = jg.paper_system(ring_model="paper")
    assert isinstance(paper.ring_structure.model, jg.PaperRingModel)
    k = float(jg.ring_structural_stiffness(paper, math.pi / 24)) / 1e9
    assert_close(k, 0.0982, rtol=2e-3, name="paper model K_fr, 6 mm, mid-span (GN/m)")


def test_solid_model_is_periodic_in_the_bolt_angle(paper):
    # Periodic with the bolt pitch; not mirror-symmetric about a bolt, since the mesh force's
    # tangential part changes sign under the mirror.
    span = 2 * math.pi / paper.ring_structure.n_bolts
    theta = np.array([0.0, 0.2 * span, 0.35 * span])
    k = np.asarray(jg.ring_structural_stiffness(paper, theta))
    assert_close(
        np.asarray(jg.ring_structural_stiffness(paper, theta + 3 * span)), k, rtol=1e-10, name="period"
    )
    assert_close(np.asarray(jg.ring_structural_stiffness(paper, theta - span)), k, rtol=1e-10, name="period")
    # Anchor G: the bolts' angle matters little in 3-D (0.2-0.3 % in the FE reference).
    assert 0 < abs(k[2] / k[0] - 1) < 5e-3


def test_compliance_path_equals_the_full_solve(paper):
    # The compliance reads only B^T K_n^-1 B of each harmonic (`harmonic_gram`, no fields);
    # the stress path forms the same products from the displacement fields (`gram_of`).
    from jaxgear._ring import solid, solid_ring

    # 21 harmonics: two groups of the harmonic loop (`linalg.grouped_vmap`), the last padded.
    ring = _with_model(paper, model=jg.SolidRingModel(n_harmonics=20)).ring_structure

    @jax.jit  # op by op this test took 17.6 s in a fresh CI run; as one program, 2.2 s cold
    def both():
        problem = solid_ring.solid_problem(
            paper.gears.ring, paper.material, ring, 20, solid_ring.element_scale(False, False)
        )
        return solid.harmonic_gram(problem), solid.gram_of(solid.solve_harmonics(problem))

    fused, full = both()
    for name, a, b in zip(fused._fields, fused, full):
        # The fused path solves each harmonic without its weight w_n and scales after
        # (C_n^T G(n) C_n / w_n), which rounds differently through the stiffest-conditioned
        # harmonic (n = 2): 4e-11 of the largest entry.
        scale = float(np.max(np.abs(np.asarray(b))))
        assert_close(a, b, atol=2e-10 * scale, name=f"HarmonicGram.{name}")


@pytest.mark.slow  # ~12 s: the ring's program with every harmonic solved and with the tail interpolated
def test_interpolated_harmonic_tail_equals_every_harmonic_solved():
    # The harmonics above 12 interpolated through 24 Chebyshev points in log n (36 solves
    # instead of 97): K_fr within 1e-10 of every harmonic solved, elastic and with a rigid rim,
    # at the thick sleeve where the tail matters most (measured 3e-12 and 4e-12).
    from jaxgear._ring import solid, solid_ring

    system = jg.paper_system(sleeve_thickness=18e-3)
    angles = jnp.linspace(0.0, math.pi / 12, 3)

    @functools.partial(jax.jit, static_argnums=1)
    def compliance(scale, interpolate):
        ring, structure = system.gears.ring, system.ring_structure
        return solid_ring.solid_compliance(ring, system.material, structure, angles, 96, scale, interpolate)

    points, _ = solid.harmonic_points(96)
    assert len(points) == 36
    for rigid_rim in (False, True):
        scale = jnp.asarray(solid_ring.element_scale(rigid_rim, False))
        assert_close(
            compliance(scale, True),
            compliance(scale, False),
            rtol=1e-10,
            name=f"1/K_fr, rigid rim {rigid_rim}",
        )


@pytest.mark.parametrize("elements", [(1, 3, 6), (2, 4, 8), (4, 12, 24), (8, 2, 3)])
def test_section_mesh_numbering_keeps_every_element_in_the_band(elements):
    # The nodes are numbered along the section's path or by reverse Cuthill-McKee, the
    # narrower: every element's dofs lie within the stated half-bandwidth, and the path order
    # is no wider than reverse Cuthill-McKee (default mesh: 38 dofs against 50).
    from jaxgear._ring import solid

    mesh = solid.section_mesh(*elements)
    dofs = 3 * mesh.nodes[:, :, None] + np.arange(3)
    spread = dofs.reshape(len(mesh.cells), -1).max(axis=1) - dofs.reshape(len(mesh.cells), -1).min(axis=1)
    assert int(spread.max()) == mesh.bandwidth
    rcm = solid._band_order(mesh.nodes, len(mesh.node_grid))
    assert mesh.bandwidth <= solid._bandwidth(mesh.nodes, rcm)
    if elements == (1, 3, 6):
        assert (mesh.bandwidth, solid._bandwidth(mesh.nodes, rcm)) == (38, 50)


@pytest.mark.slow  # ~15 s: a 256-harmonic compile
def test_harmonic_truncation():
    # The default 96 harmonics against 256: the truncation error is under 2 % (stiffer, from above).
    system = jg.paper_system(sleeve_thickness=18e-3)
    k96 = float(jg.ring_structural_stiffness(system, 0.1))
    k256 = float(
        jg.ring_structural_stiffness(_with_model(system, model=jg.SolidRingModel(n_harmonics=256)), 0.1)
    )
    assert 0 < k96 / k256 - 1 < 0.02


@pytest.mark.slow  # ~15 s: two more compiles (rigid rim, rigid sleeve)
def test_rigid_parts_bound_the_stiffness(paper):
    mid = math.pi / paper.ring_structure.n_bolts
    k = float(jg.ring_structural_stiffness(paper, mid))
    rim_only = float(jg.ring_structural_stiffness(paper, mid, rigid_sleeve=True))
    sleeve_only = float(jg.ring_structural_stiffness(paper, mid, rigid_rim=True))
    # Not two springs in series: a rigid rim also stiffens the sleeve's edge, and a rigid
    # sleeve the rim's; most of the compliance is their interaction (at 6 mm, 1/k is 3.5x the
    # sum of the two one-part compliances).
    assert k < rim_only and k < sleeve_only
    assert 1 / k > 2 * (1 / rim_only + 1 / sleeve_only)


def test_ring_deflection_is_force_over_stiffness(paper):
    mid = math.pi / paper.ring_structure.n_bolts
    d = float(jg.ring_deflection(paper))
    expected = float(jg.nominal_mesh_force(paper)) / float(jg.ring_structural_stiffness(paper, mid))
    assert_close(d, expected, rtol=1e-12, name="deflection (m)")
    # 12.67 kN on 0.379 GN/m: about 33 micrometres at 6 mm (the paper model: ~130).
    assert 25e-6 < d < 40e-6


@pytest.mark.parametrize("t_mm", [3, 9, 18])
def test_ring_stress_matches_fe_reference(t_mm):
    # Like for like, the solid model's field at the FE's read-out points: within 8 % (measured
    # 0.970-1.089 of FE for t = 3...18 mm, sleeve and rim). The peaks, acceptance 15 %: the
    # solid model reads the sleeve on the edges of its nominal-stress region, where the FE reads
    # on its grid up to ~2 mm inside them, so its sleeve peak is the higher (1.00-1.15 of FE).
    s = jg.paper_system(sleeve_thickness=t_mm * 1e-3)
    st = jg.ring_stress(s)
    fe = np.array(FE_STRESS[t_mm])
    at_fe = np.asarray(jg.ring_stress_at(s, FE_STRESS_AT[t_mm])) / 1e6
    assert_close(at_fe, fe, rtol=0.08, name=f"field at the FE's points, {t_mm} mm")
    peaks = np.array([float(st.sleeve), float(st.rim)]) / 1e6
    assert_close(peaks, fe, rtol=0.15, name=f"peak stresses at {t_mm} mm")
    assert peaks[0] >= at_fe[0] - 1e-9  # the region's peak is at least the field at any point in it
    if t_mm == 3:
        with pytest.raises(ValueError, match=r"points of shape \(3,\) is invalid: it must be \(k, 3\)"):
            jg.ring_stress_at(s, FE_STRESS_AT[3][0])
    # Where: the sleeve's peak on its wall, within [B + t, B + H - t]; the rim's on its outer half.
    b, h, t = 0.088, 0.066, t_mm * 1e-3
    assert b + t - 1e-12 <= float(st.sleeve_at[2]) <= b + h - t + 1e-12
    assert float(st.rim_at[2]) <= b


def test_ring_stress_is_linear_in_the_force(paper):
    one = jg.ring_stress(paper, force=1e4)
    two = jg.ring_stress(paper, force=2e4)
    assert_close([two.sleeve, two.rim], [2 * one.sleeve, 2 * one.rim], rtol=1e-12, name="stress at 2F")
    torque = jg.ring_stress(jg.paper_system(input_torque=6000.0))
    nominal = jg.ring_stress(paper)
    assert_close(
        [torque.sleeve, torque.rim], [2 * nominal.sleeve, 2 * nominal.rim], rtol=1e-12, name="2x torque"
    )


def test_sleeve_stress_is_continuous_where_its_region_edge_passes_a_grid_point():
    # Reading on the sampling grid alone, the sleeve's nominal peak fell from 39.05 to 33.72 MPa
    # between t = 5.38 and 5.62 mm (a grid point next to the flange left the region B + t <= z
    # <= B + H - t). With the edges read exactly: no step over 1 % per 0.03 mm (measured 0.3 %).
    def sleeve(t):  # the compiled stress of the tests above, not a program of its own
        return jg.ring_stress(jg.paper_system(sleeve_thickness=t)).sleeve

    ts = np.linspace(5.38e-3, 5.62e-3, 9)
    vals = np.array([float(sleeve(t)) for t in ts])
    assert np.max(np.abs(np.diff(vals)) / vals[1:]) < 0.01
    assert np.all(np.diff(vals) < 0)  # thicker, less stressed, all the way


# d K_fr / dt through the solid model is checked against central differences in reverse mode
# by tests/test_budget.py (the ring's compliance share, slow), in forward mode end to end by
# tests/test_sensitivity.py, and on its own in tests/test_ring.py (extended).
@pytest.mark.slow  # ~25 s: the stress's tangent through the solid ring and its central differences
def test_ring_stress_gradient_matches_finite_differences():
    def sleeve(t):
        return jg.ring_stress(jg.paper_system(sleeve_thickness=t)).sleeve

    t0, h = 6e-3, 1e-7
    g = float(jax.jit(jax.grad(sleeve))(t0))
    fd = (float(sleeve(t0 + h)) - float(sleeve(t0 - h))) / (2 * h)
    assert_close(g, fd, rtol=1e-5, name="d sleeve stress / dt (Pa/m)")
    assert g < 0  # a thicker sleeve is less stressed


@pytest.mark.parametrize(
    "changes, name, value",
    [
        ({"model": "beam"}, "model", "beam"),
        ({"bolt_offset": 5e-3}, "bolt_offset", 5e-3),
        ({"bolt_offset": 30e-3}, "bolt_offset", 30e-3),
        ({"flange_thickness": 0.0}, "flange_thickness", 0.0),
        ({"bolt_patch": -1e-3}, "bolt_patch", -1e-3),
    ],
)
def test_ring_structure_rejects_bad_values(paper, changes, name, value):
    with rejects(name, name, value):
        dataclasses.replace(paper.ring_structure, **changes)


def test_solid_model_rejects_too_few_harmonics():
    with rejects("n_harmonics", "n_harmonics", 4):
        jg.SolidRingModel(n_harmonics=4)
