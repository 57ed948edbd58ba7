"""The 3-D finite-element reference of the ring structure (`jaxgear.fe`; docs/validation.md G)."""

import dataclasses

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg

from helpers import assert_close

skfem = pytest.importorskip("skfem")
from skfem.models.elasticity import lame_parameters, linear_elasticity  # noqa: E402

import jaxgear.fe as fe  # noqa: E402
from jaxgear.fe import elasticity_matrix, ring_geometry, tooth_load  # noqa: E402

COARSE = fe.Resolution(rim_axial=2, sleeve_axial=3, fine_size=20e-3, far_size=60e-3)


@pytest.fixture(scope="module")
def system():
    return jg.paper_system()


@pytest.fixture(scope="module")
def coarse(system):
    return fe.ring_solution(system, resolution=COARSE)


def test_elasticity_matrix_equals_skfem_assembly(system):
    """The einsum assembly is scikit-fem's `linear_elasticity` form, to rounding."""
    g = ring_geometry(system)
    rm = fe.ring_mesh(g, [0.0], fe.Resolution(rim_axial=1, sleeve_axial=2, fine_size=40e-3, far_size=80e-3))
    basis = skfem.Basis(rm.mesh, skfem.ElementVector(skfem.ElementHexS2()), intorder=4)
    lam, mu = lame_parameters(2.06e11, 0.3)
    mine = elasticity_matrix(rm.mesh, basis, lam, mu)
    ref = skfem.asm(linear_elasticity(lam, mu), basis)
    assert abs(mine - ref).max() <= 1e-12 * abs(ref).max()


def test_mesh_is_valid(system, coarse):
    mesh = coarse.ring.mesh
    # Every element has a positive Jacobian (the sweep keeps skfem's vertex order).
    detj = coarse.basis.dx
    assert np.all(detj > 0)
    # The mesh's volume is the solid's: rim annulus, sleeve tube, flange annulus
    # (faceted: within the chord error of the polygonal sweep).
    g = ring_geometry(system)
    f, t, ro, rf = g.flange, g.sleeve_thickness, g.outer_radius, g.root_radius
    volume = np.pi * (
        (ro**2 - rf**2) * g.face_width
        + (ro**2 - (ro - t) ** 2) * g.sleeve_height
        + (f.outer_radius**2 - (ro - t) ** 2) * f.thickness
    )
    assert_close(float(detj.sum()), volume, rtol=2e-3)
    assert mesh.nelements == coarse.ring.region.size


def test_load_has_the_mesh_force_resultant(system, coarse):
    """The patch traction's resultant is the unit mesh force and its moment about the root point."""
    g = ring_geometry(system)
    ring = system.gears.ring
    a = ring.pressure_angle
    f_r, f_t, m = tooth_load(g, float(ring.pitch_radius), float(a), float(ring.half_tooth_angle(a)))
    x = coarse.basis.doflocs
    ix, iy, _ = coarse.basis.split_indices()
    for j, angle in enumerate(coarse.ring.load_angles):
        load = coarse.load[:, j]
        fx, fy = load[ix].sum(), load[iy].sum()
        er = np.array([np.cos(angle), np.sin(angle)])
        et = np.array([-np.sin(angle), np.cos(angle)])
        assert_close(fx * er[0] + fy * er[1], f_r, atol=1e-12)
        assert_close(fx * et[0] + fy * et[1], f_t, atol=1e-12)
        # Moment about the root point (r_f at the patch centre), about the axis.
        p = g.root_radius * er
        mz = np.sum((x[0, iy] - p[0]) * load[iy]) - np.sum((x[1, ix] - p[1]) * load[ix])
        assert_close(mz, m, atol=1e-12)
        # It acts on the root surface only, within the patch.
        on = np.abs(load) > 1e-12 * np.abs(load).max()  # off-facet basis functions give rounding only
        r = np.hypot(x[0], x[1])
        assert np.all(np.abs(r[on] - g.root_radius) < 1e-4)  # edge midpoints of the facets sit a sag inside


def test_stiffness_is_positive_and_consistent(system, coarse):
    """Compliance is the work-conjugate quadratic form: u = K^-1 f gives f.u > 0, and K_fr is 1/(f.u)."""
    assert np.all(coarse.compliance > 0)
    assert_close(coarse.stiffness, 1 / np.einsum("ij,ij->j", coarse.load, coarse.displacement), rtol=1e-12)
    # The 3-D sleeve carries the rim far more stiffly than the paper's in-plane
    # sleeve ring at t = 6 mm (FE 0.37 GN/m, paper model 0.07-0.10 GN/m; benchmarks/ring_fe.json).
    paper_model = eqx.tree_at(
        lambda s: s.ring_structure, system, dataclasses.replace(system.ring_structure, model="paper")
    )
    paper = np.asarray(jg.ring_structural_stiffness(paper_model, fe.default_angles(system)))
    assert np.all(coarse.stiffness > 2 * paper)


def test_stress_is_linear_in_the_mesh_force(system):
    one = fe.ring_stress(system, force=1e4, resolution=COARSE)
    two = fe.ring_stress(system, force=2e4, resolution=COARSE)
    assert_close(two.sleeve, 2 * one.sleeve, rtol=1e-10)
    assert_close(two.rim, 2 * one.rim, rtol=1e-10)
    assert two.sleeve_at == one.sleeve_at


def test_invalid_input_names_the_parameter(system):
    with pytest.raises(ValueError, match="flange.bolt_radius"):
        fe.ring_stiffness(system, flange=fe.Flange(bolt_radius=0.30))
    with pytest.raises(ValueError, match="angles"):
        fe.ring_stiffness(system, angles=[0.0, 0.001])
    with pytest.raises(ValueError, match="refinements"):
        fe.convergence(system, refinements=(1.0, 1.5, 2.0))


@pytest.mark.extended  # ~80 s: meshes of 20k-140k unknowns
def test_mesh_convergence(system):
    """Three meshes refined by 1.5: K_fr changes under 3 % at the last step, at about second order.

    Circumferentially coarser than `benchmarks/ring_fe.py` (20k-140k unknowns, about 53 s,
    against its 30k-245k): 1.3-1.4 % last change, order 2.3-2.4, estimate within 0.8 % of
    the benchmark's 0.374 GN/m at t = 6 mm."""
    conv = fe.convergence(
        system, refinements=(1.0, 1.5, 2.25), resolution=fe.Resolution(fine_size=24e-3, far_size=96e-3)
    )
    assert np.all(conv.last_change < 0.03), conv.last_change
    assert np.all((conv.order > 1.0) & (conv.order < 4.0)), conv.order
    assert np.all(np.abs(conv.extrapolated / conv.stiffness[-1] - 1) < 0.03)


def test_public_names_are_documented():
    missing = [n for n in fe.__all__ if not (getattr(fe, n).__doc__ or "").strip()]
    assert not missing, missing
