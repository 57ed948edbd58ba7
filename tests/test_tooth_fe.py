"""The energy-method tooth against the 2-D finite-element tooth (`jaxgear.fe.tooth_compliance`;
docs/validation.md N; the full table: benchmarks/tooth_fe.py)."""

import math
import pathlib
import sys

import numpy as np
import pytest

skfem = pytest.importorskip("skfem")

import jaxgear as jg  # noqa: E402
import jaxgear.fe as fe  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "benchmarks"))
from tooth_fe import gears, load_radii, model_for  # noqa: E402

M = 3.5e-3


def _pe(gear, radii):
    mat = jg.steel()
    return np.array(
        [
            sum(float(v) for v in jg.tooth_compliances(gear, mat, r, 16, model_for(gear), at="axis").values())
            for r in radii
        ]
    )


@pytest.mark.parametrize(
    "name",
    # ~6 s each; the ring ~15 s (254k unknowns) and z = 100 ~22 s (400k): extended; docs/validation.md N.
    [
        pytest.param("external z=20", marks=pytest.mark.slow),
        pytest.param("external z=48", marks=pytest.mark.slow),
        pytest.param("ring z=162", marks=pytest.mark.extended),
        pytest.param("external z=100", marks=pytest.mark.extended),
    ],
)
def test_energy_method_tooth_within_ten_percent_of_fe(name):
    # the PE single-tooth compliance (generated profile, plane strain) within
    # 10 % of the 2-D FE tooth at five load positions; the FE's own mesh change below 1 %. The
    # ring's rim is held at its outer radius in the FE, so its PE tooth has its root on that rim
    # (ToothModel(ring_root="rim"); 0.950-1.060 of the FE at m/20, benchmarks/tooth_fe.json).
    gear = gears()[name]
    radii = load_radii(gear)
    fine = fe.tooth_compliance(gear, jg.steel(), radii, M / 13.5)
    if name == "external z=20":  # the mesh change (all four gears: benchmarks/tooth_fe.json)
        coarse = fe.tooth_compliance(gear, jg.steel(), radii, M / 9)
        assert np.max(np.abs(fine.compliance / coarse.compliance - 1)) < 0.01
    ratio = _pe(gear, radii) / fine.compliance
    assert np.all(np.abs(ratio - 1) < 0.10), ratio
    # The force's line crosses the centre line inside the tooth, between the contact point and the
    # root (an internal tooth's root is outside it).
    assert np.allclose(fine.axis_point[:, 0], 0.0, atol=1e-12)
    if gear.internal:
        assert np.all((radii < fine.axis_point[:, 1]) & (fine.axis_point[:, 1] < float(gear.root_radius)))
    else:
        assert np.all(fine.axis_point[:, 1] < radii)
    assert fine.min_angle_deg > 15


@pytest.mark.slow  # ~5 s
def test_fe_tooth_patch_and_plane():
    # The load's Hertzian half-width (0.05 or 0.1 m) moves the axis point's displacement by < 1 %;
    # the force is the flank's inward normal, at the involute's pressure angle to the radius' normal.
    gear = gears()["external z=20"]
    radii = load_radii(gear)[[0, 4]]
    a = fe.tooth_compliance(gear, jg.steel(), radii, M / 9, patch=0.1 * M)
    b = fe.tooth_compliance(gear, jg.steel(), radii, M / 9, patch=0.05 * M)
    assert np.max(np.abs(a.compliance / b.compliance - 1)) < 0.01
    for r, d in zip(radii, a.direction):
        alpha = float(gear.pressure_angle_at(r))
        beta = float(gear.half_tooth_angle(alpha))
        # alpha_1 = alpha - beta below the normal of the tooth axis (external tooth, Tian 2004).
        assert math.atan2(-d[1], -d[0]) == pytest.approx(alpha - beta, abs=1e-6)
