"""Natural modes against Lin & Parker (1999), docs/validation.md A."""

import math

import numpy as np

import jaxgear as jg

ROTATIONAL = [0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3]
TRANSLATIONAL = [743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9]


def test_lin_parker_three_planets():
    md = jg.modes(jg.lin_parker_1999(3))
    f = np.asarray(md.frequencies)
    kinds = np.array(md.kinds)
    rot = f[kinds == "rotational"]
    trans = f[kinds == "translational"]
    assert len(rot) == 6 and len(trans) == 12 and "mixed" not in md.kinds
    assert rot[0] < 1e-3
    np.testing.assert_allclose(rot[1:], ROTATIONAL[1:], rtol=5e-4)
    # Translational modes come in degenerate pairs.
    np.testing.assert_allclose(trans[0::2], TRANSLATIONAL, rtol=5e-4)
    np.testing.assert_allclose(trans[1::2], trans[0::2], rtol=1e-9)


def test_planet_modes_match_three_by_three_closed_form():
    # N = 4: planet modes (multiplicity N - 3 = 1) are those of one planet on its
    # bearing and both meshes with the central members held (Lin & Parker 1999).
    md = jg.modes(jg.lin_parker_1999(4))
    f = np.asarray(md.frequencies)
    planet = np.sort(f[np.array(md.kinds) == "planet"])
    a = math.radians(24.6)
    k, kp = 5e8, 1e8
    bs = np.array([-math.sin(a), -math.cos(a), 1.0])
    br = np.array([math.sin(a), -math.cos(a), -1.0])
    kk = kp * np.diag([1.0, 1.0, 0.0]) + k * np.outer(bs, bs) + k * np.outer(br, br)
    m = np.array([0.66, 0.66, 0.61])
    lam = np.linalg.eigvalsh(kk / np.sqrt(np.outer(m, m)))
    np.testing.assert_allclose(planet, np.sqrt(lam) / (2 * math.pi), rtol=1e-9)
    assert len(planet) == 3


def test_paper_system_modes_are_classified(paper):
    md = jg.modes(paper)
    assert np.all(np.diff(np.asarray(md.frequencies)) >= 0)
    assert float(md.frequencies[0]) > 100.0  # the bolted ring leaves no rigid-body mode
    assert set(md.kinds) <= {"rotational", "translational", "planet"}
