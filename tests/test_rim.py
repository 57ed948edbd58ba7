"""The ring tooth's root on its rim (`ToothModel(ring_root="rim")`, `jaxgear/_gears/rim.py`;
docs/validation.md N): the annulus under Sainsot's root stresses, against its thin-layer limit,
and the 2-D finite-element gear with the loaded tooth rigid (its gradients: tests/test_profile.py)."""

import json
import math
import pathlib
import sys

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._gears.rim import rim_root_compliance, rim_root_compliances
from jaxgear._gears.tooth import _involute_point

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from tooth_fe import gears  # noqa: E402

RIM = jg.ToothModel("generated", "strain", ring_root="rim")
FE = {row["gear"]: row for row in json.loads((ROOT / "benchmarks" / "tooth_fe.json").read_text())["results"]}
_compliances = jax.jit(rim_root_compliances, static_argnums=3)


@jax.jit
def _ring_parts(radii):
    # The ring tooth's compliances along the force at its axis point (as the FE measures), per load
    # radius, with its root on its rim (without it: the same beam terms, no foundation).
    ring, mat = gears()["ring z=162"], jg.steel()
    return jax.vmap(lambda r: jg.tooth_compliances(ring, mat, r, 16, RIM, at="axis"))(radii)


def test_thin_rim_is_a_confined_layer():
    # Exact limit: a rim of thickness t << s_f held on its far face compresses and shears as a layer,
    # u_r = p t / (lambda + 2 mu), u_theta = q t / mu; the moment's linear pressure likewise, so in
    # rim.py's units (mu = 1, r_f = 1, s_f = 2 theta_p): c_rr = t / ((lambda + 2) s_f),
    # c_tt = t / s_f, c_mm = 12 t / ((lambda + 2) s_f^3), c_tm = 0. Edge effects are O(t / s_f) = 1e-3,
    # the harmonic tail O(1 / (theta_p N)): 0.5 %.
    theta_p, t, nu = 0.05, 1e-4, 0.3
    kappa = 3.0 - 4.0 * nu
    lam = (3.0 - kappa) / (kappa - 1.0)
    s_f = 2.0 * theta_p
    for rho in (1.0 + t, 1.0 - t):  # held outside (a ring gear) and inside (an external gear)
        c_rr, c_tt, c_tm, c_mm = (float(c) for c in _compliances(rho, theta_p, kappa, 16384))
        assert c_rr == pytest.approx(t / ((lam + 2.0) * s_f), rel=5e-3)
        assert c_tt == pytest.approx(t / s_f, rel=5e-3)
        assert c_mm == pytest.approx(12.0 * t / ((lam + 2.0) * s_f**3), rel=5e-3)
        assert abs(c_tm) < 5e-3 * math.sqrt(c_tt * c_mm)


@pytest.mark.slow  # ~4 s: 16384 harmonics
def test_rim_compliance_converges_in_its_harmonics():
    # The linear stress's series converges as 1/N^2 (rim.py): on the paper's ring 4096 harmonics
    # are within 2e-4 of 16384.
    ring = jg.paper_system().gears.ring
    args = (ring.rim_radius / ring.root_radius, jg.fillet(ring).root_half_angle, 3.0 - 4.0 * 0.3)
    a = np.array(_compliances(*args, 4096))
    b = np.array(_compliances(*args, 16384))
    assert np.max(np.abs(a / b - 1)) < 2e-4


def _foundation_of_annulus(gear, radii):
    # An external gear's rim held at its bore, by the same annulus (rho < 1), for the derivation's check:
    # the lever's sign is the external tooth's (its tip points outwards).
    mat = jg.steel()
    rf = float(gear.root_radius)
    c = [
        float(x)
        for x in _compliances(float(gear.rim_radius) / rf, jg.fillet(gear).root_half_angle, 1.8, 4096)
    ]
    out = []
    for r in radii:
        alpha_c = gear.pressure_angle_at(r)
        _, beta, x, h, _ = _involute_point(gear, alpha_c)
        a1 = float(alpha_c - beta)
        lever = -(float(x) - float(h) * math.tan(a1) - rf) / rf
        out.append(float(rim_root_compliance(c, a1, lever, mat.shear_modulus, gear.face_width)))
    return np.array(out)


def test_rim_root_matches_the_fe_rigid_tooth_share():
    # Anchor: docs/validation.md N, benchmarks/tooth_fe.json (2-D FE, plane strain, m/20 mesh, the
    # loaded tooth 1e4 times stiffer: the body's share). The ring (rim held at its outer radius):
    # 1.06-1.11 of the FE at five load positions; the same annulus held at an external gear's bore
    # r_f/2: 0.88-1.05 (z = 20, 48, 100). Asserted: within 12 %.
    g = gears()
    found = _ring_parts(np.array(FE["ring z=162"]["contact_radius_mm"]) * 1e-3)["foundation"]
    ratio = np.asarray(found) / np.array(FE["ring z=162"]["fe_rigid_tooth_m_per_N"])
    assert np.all(np.abs(ratio - 1) < 0.12), ratio
    assert np.all(np.diff(np.asarray(found)) > 0)  # the lever, and the moment, grow towards the tip
    for name in ("external z=20", "external z=48", "external z=100"):
        radii = np.array(FE[name]["contact_radius_mm"]) * 1e-3
        ratio = _foundation_of_annulus(g[name], radii) / np.array(FE[name]["fe_rigid_tooth_m_per_N"])
        assert np.all(np.abs(ratio - 1) < 0.12), (name, ratio)


def test_ring_tooth_on_its_rim_within_ten_percent_of_fe():
    # The ring tooth: the PE compliance (beam + root on its rim) within 10 %
    # of the 2-D FE gear (rim held at its outer radius; benchmarks/tooth_fe.json, m/20) at every
    # load position: 0.950-1.060. Without the root term the PE is 0.044-0.643 of it.
    fe_total = np.array(FE["ring z=162"]["fe_m_per_N"][-1])
    parts = _ring_parts(np.array(FE["ring z=162"]["contact_radius_mm"]) * 1e-3)
    total = np.asarray(sum(parts.values()))
    for pe, band in ((total, (0.9, 1.1)), (total - np.asarray(parts["foundation"]), (0.0, 0.7))):
        assert np.all((band[0] < pe / fe_total) & (pe / fe_total < band[1])), pe / fe_total


def test_ring_root_on_its_rim_needs_a_rigid_ring():
    # The rim once: ring_root="rim" beside a flexible ring structure would count it twice.
    s = jg.paper_system(tooth_model=RIM)
    with pytest.raises(ValueError, match=r"ring_root='rim' is invalid with a flexible ring.*rigid_ring=True"):
        jg.mesh_stiffness(s, "ring")
    with pytest.raises(ValueError, match=r"ring_root='rim'"):
        jg.load_sharing(s)
    with pytest.raises(ValueError, match=r"ring_root='x' is invalid: it must be one of"):
        jg.ToothModel(ring_root="x")


@pytest.mark.slow  # ~7 s: the ring's pair table with the root term
def test_ring_mesh_with_its_root_on_its_rim_against_iso():
    s = jg.paper_system(tooth_model=RIM)
    rigid = float(jg.mesh_stiffness(s, "ring", rigid_ring=True).mean)
    structure = float(jg.mesh_stiffness(jg.paper_system(), "ring", rigid_ring=True).mean)
    # The paper's ring mesh with its rim held outside: 3.402 -> 2.764 GN/m (docs/validation.md N).
    assert 0.75 < rigid / structure < 0.88
    # Against ISO 6336-1's theoretical stiffness (docs/validation.md B and N: method B, x = 0,
    # C_B = 0.975, C_M = 1, the internal gear as z_n2 -> infinity): within 0.85-1.15 with the root
    # on its rim (0.948), 1.167 without it. Against c_gamma_alpha (C_M = 0.8): 1.185 and 1.458.
    eps = float(jg.contact_ratio(s.gears, "ring"))
    iso = (1 / (0.04723 + 0.15551 / 57)) * 0.975 * (0.75 * eps + 0.25) * 88.0 * 1e6  # N/m
    assert 0.85 < rigid / iso < 1.0 < 1.15 < structure / iso
