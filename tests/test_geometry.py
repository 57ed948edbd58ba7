"""Involute geometry, contact ratio, phasing and the planetary-set checks."""

import math

import numpy as np
import pytest

import jaxgear as jg
from jaxgear._gears.planetary import contact_radii

from helpers import assert_close

M, ALPHA, B = 3.5e-3, math.radians(20.0), 88e-3


def _closed_form_contact_ratio(z1, z2, internal):
    # Textbook involute formula, written out independently of the library.
    r1, r2 = M * z1 / 2, M * z2 / 2
    rb1, rb2 = r1 * math.cos(ALPHA), r2 * math.cos(ALPHA)
    pb = math.pi * M * math.cos(ALPHA)
    if internal:  # z1 planet, z2 ring; ring tip is inside
        ra1, ra2 = r1 + M, r2 - M
        a = r2 - r1
        return (math.sqrt(ra1**2 - rb1**2) - math.sqrt(ra2**2 - rb2**2) + a * math.sin(ALPHA)) / pb
    ra1, ra2 = r1 + M, r2 + M
    a = r1 + r2
    return (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(ALPHA)) / pb


def test_contact_ratios_match_closed_form(paper):
    assert_close(jg.contact_ratio(paper.gears, "sun"), _closed_form_contact_ratio(48, 57, False), atol=1e-10)
    assert_close(jg.contact_ratio(paper.gears, "ring"), _closed_form_contact_ratio(57, 162, True), atol=1e-10)


def test_radii_of_paper_gears(paper):
    g = paper.gears
    assert float(g.sun.pitch_radius) == pytest.approx(0.084, rel=1e-14)
    assert float(g.ring.tip_radius) == pytest.approx(0.2835 - 0.0035, rel=1e-14)
    assert float(g.ring.root_radius) == pytest.approx(0.2835 + 1.25 * 0.0035, rel=1e-14)
    # z > 41: root above base circle for all three (root above base circle: the energy method starts at the root).
    for gear in (g.sun, g.planet):
        assert float(gear.root_radius) > float(gear.base_radius)


def test_contact_path_ends_on_tip_circles(paper):
    r1, r2 = contact_radii(
        paper.gears, "sun", np.array([0.0, float(jg.mesh_geometry(paper.gears, "sun").length)])
    )
    assert float(r2[0]) == pytest.approx(float(paper.gears.planet.tip_radius), rel=1e-12)
    assert float(r1[1]) == pytest.approx(float(paper.gears.sun.tip_radius), rel=1e-12)
    geo = jg.mesh_geometry(paper.gears, "ring")
    r1, r2 = contact_radii(paper.gears, "ring", np.array([0.0, float(geo.length)]))
    assert float(r2[0]) == pytest.approx(float(paper.gears.ring.tip_radius), rel=1e-12)
    assert float(r1[1]) == pytest.approx(float(paper.gears.planet.tip_radius), rel=1e-12)


def test_pitch_point_lies_on_pitch_circles(paper):
    for mesh, (i, name) in (("sun", (0, "sun")), ("ring", (0, "planet"))):
        geo = jg.mesh_geometry(paper.gears, mesh)
        r1, _ = contact_radii(paper.gears, mesh, geo.pitch_position)
        assert float(r1) == pytest.approx(float(getattr(paper.gears, name).pitch_radius), rel=1e-12)
        del i


def test_mesh_phases_parker_lin():
    # N = 3, z_s = 48, z_r = 162: z/N integer, all planets in phase (Parker & Lin 2004).
    gs, gr = jg.mesh_phases(jg.paper_system().gears)
    np.testing.assert_allclose(np.asarray(gs), float(gs[0]), atol=1e-14)
    np.testing.assert_allclose(np.asarray(gr), float(gr[0]), atol=1e-14)
    # N = 5: z_s/N = 9.6 -> sun phases step by -0.6 (mod 1), ring 32.4 -> +0.4.
    gs, gr = jg.mesh_phases(jg.paper_system(n_planets=5).gears)
    np.testing.assert_allclose(np.mod(np.diff(np.asarray(gs)), 1.0), 0.4, atol=1e-12)
    np.testing.assert_allclose(np.mod(np.diff(np.asarray(gr)), 1.0), 0.4, atol=1e-12)


# The invalid-geometry cases are in the bad-input catalogue, tests/test_bad_input.py.
