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


# General profile shifts: the operating pressure angle and centre distance (jaxgear/_gears/operating.py).
SHIFTS = {"sun.profile_shift": "0.2", "planet.profile_shift": "0.1", "ring.profile_shift": "0.4"}


def _inv(a):
    return math.tan(a) - a


def test_shifted_meshes_work_backlash_free_at_the_operating_pitch_circles(paper):
    # ISO 21771: inv(alpha_w) = inv(alpha) + 2 tan(alpha) (x_s + x_p)/(z_s + z_p), a_w cos(alpha_w)
    # = a cos(alpha). Checked against the gears' own tooth thicknesses (SpurGear.half_tooth_angle,
    # written independently): at alpha_w the sun's and planet's teeth fill one operating circular
    # pitch, and the planet's tooth fills the ring's space, both to rounding.
    g = jg.override_design(paper, SHIFTS).gears
    aw, a = float(g.operating_pressure_angle), float(g.center_distance)
    assert math.degrees(aw) == pytest.approx(20.8587, abs=1e-4)  # > 20 deg: the shifts add up to +0.3
    assert _inv(aw) == pytest.approx(_inv(ALPHA) + 2 * math.tan(ALPHA) * 0.3 / 105, abs=1e-16)
    assert a * math.cos(aw) == pytest.approx(105 * M / 2 * math.cos(ALPHA), rel=1e-15)
    c = math.cos(ALPHA) / math.cos(aw)
    rws, rwp, rwr = (float(x.pitch_radius) * c for x in (g.sun, g.planet, g.ring))
    ps, pp, pr = (float(x.half_tooth_angle(aw)) for x in (g.sun, g.planet, g.ring))
    assert 2 * rws * ps + 2 * rwp * pp == pytest.approx(2 * math.pi * rws / 48, abs=1e-15)
    assert 2 * rwp * pp == pytest.approx(2 * rwr * (math.pi / 162 - pr), abs=1e-15)
    # The pitch point of each mesh lies on the operating pitch circles.
    for mesh, r_w in (("sun", rws), ("ring", rwp)):
        geo = jg.mesh_geometry(g, mesh)
        assert float(contact_radii(g, mesh, geo.pitch_position)[0]) == pytest.approx(r_w, rel=1e-12)
    # The planet's flank reaches the pitch point after its half-thickness at r_w over its pitch.
    from jaxgear._gears.phasing import flank_fraction

    assert float(flank_fraction(g)) == pytest.approx(57 * pp / (2 * math.pi), abs=1e-14)


def test_zero_sum_shifts_keep_the_standard_mesh_bit_for_bit(paper):
    for x in (0.0, 0.3):
        g = jg.replace(paper, profile_shift=x).gears
        assert float(g.operating_pressure_angle) == float(g.sun.pressure_angle)
        assert float(g.center_distance) == float(g.sun.pitch_radius + g.planet.pitch_radius)
    from jaxgear._gears.phasing import flank_fraction

    assert float(flank_fraction(paper.gears)) == 0.25  # an unshifted planet: tooth and space half a pitch


def test_operating_pressure_angle_derivative_is_the_implicit_one(paper):
    # d(alpha_w)/d(x_s) = 2 tan(alpha) / ((z_s + z_p) tan^2(alpha_w)), from the involute equation.
    import jax

    g0 = jg.override_design(paper, SHIFTS).gears

    def alpha_w(x_s):
        sun = jg.SpurGear(48, M, ALPHA, B, g0.sun.rim_radius, profile_shift=x_s)
        return jg.PlanetaryGears(sun, g0.planet, g0.ring, 3).operating_pressure_angle

    d = float(jax.grad(alpha_w)(0.2))
    aw = float(g0.operating_pressure_angle)
    assert d == pytest.approx(2 * math.tan(ALPHA) / (105 * math.tan(aw) ** 2), rel=1e-12)


def test_a_tip_that_reaches_the_mating_root_is_refused(paper):
    g = paper.gears
    a = float(g.center_distance)
    g._check_clearances(a)  # the preset: 0.25 m of clearance everywhere
    with pytest.raises(ValueError, match=r"the sun's tip reaches the planet's root circle"):
        g._check_clearances(a - 0.3 * M)


@pytest.mark.extended  # ~25 s: a periodic solve, its forward tangent and two more solves of a new stage
def test_a_shifted_stage_runs_and_its_gradient_matches_finite_differences(paper):
    # The shifted stage on the paper's in-plane rings: a periodic solve, and d(internal)/d(module)
    # through the operating geometry against central differences (float64).

    settings = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))
    s = jg.override_design(jg.paper_system(ring_model="paper"), SHIFTS)
    ls = jg.load_sharing(s, **settings)
    assert bool(ls.status == jg.STATUS.successful) and 1.0 < float(ls.internal) < 1.1
    sens = jg.sensitivity(s, ["module"], outputs=["internal"], **settings)
    fd = jg.finite_difference(s, "module", "internal", rel_step=1e-5, **settings)
    assert float(sens.derivative[0, 0]) == pytest.approx(fd, rel=1e-5)
