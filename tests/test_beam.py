"""Curved Timoshenko beam against closed forms (docs/validation.md D)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad

import jaxgear as jg
from jaxgear._ring.beam import RingSection, arc_compliance, bolted_ring_compliance, free_ring_response

MAT = jg.steel()


def _diametral(section):
    angles = jnp.array([0.0, math.pi / 2, math.pi, 3 * math.pi / 2])
    loads = jnp.array([[-1.0, 0, 0], [0, 0, 0], [-1.0, 0, 0], [0, 0, 0]])  # W = 1 N inward
    d = free_ring_response(section, angles, loads)
    return -(float(d[0, 0]) + float(d[2, 0])), float(d[1, 0]) + float(d[3, 0])


def test_thin_ring_diametral_closed_form():
    # docs/validation.md D: (pi/4 - 2/pi) W R^3/EI shortening, (2/pi - 1/2) W R^3/EI growth.
    sec = RingSection(radius=0.3, thickness=0.3e-3, width=0.02, material=MAT)
    scale = 0.3**3 / float(sec.bending_stiffness)
    shorten, grow = _diametral(sec)
    assert shorten / scale == pytest.approx(math.pi / 4 - 2 / math.pi, rel=1e-3)
    assert grow / scale == pytest.approx(2 / math.pi - 0.5, rel=1e-3)


def test_thick_ring_softer_by_shear_and_extension():
    # Castigliano with extension and shear (our derivation, exact for this beam model):
    # delta = (pi/4 - 2/pi) W R^3/EI + (pi/4) W R (1/EA + 1/(kappa G A)).
    r, h, b = 0.3, 0.06, 0.02
    sec = RingSection(radius=r, thickness=h, width=b, material=MAT)
    e, g, a = 206e9, float(MAT.shear_modulus), b * h
    thin = (math.pi / 4 - 2 / math.pi) * r**3 / float(sec.bending_stiffness)
    extra = math.pi / 4 * r * (1 / (e * a) + 1 / (5 / 6 * g * a))
    shorten, _ = _diametral(sec)
    assert shorten == pytest.approx(thin + extra, rel=1e-10)
    assert shorten > thin * 1.01  # the thick ring is measurably softer


def _castigliano_arc(r, h, b, beta):
    # Flexibility of an arc clamped at 0, loaded at beta, by Castigliano's integral.
    e, g = 206e9, float(MAT.shear_modulus)
    ei, ea, kga = e * b * h**3 / 12, e * b * h, 5 / 6 * g * b * h
    tip = r * np.array([math.cos(beta), math.sin(beta)])

    def resultants(theta, i):
        # Unit load i at the tip: 0 radial, 1 tangential (e_r, e_t at beta), 2 moment.
        er = np.array([math.cos(beta), math.sin(beta)])
        et = np.array([-math.sin(beta), math.cos(beta)])
        p = [er, et, np.zeros(2)][i]
        m = 1.0 if i == 2 else 0.0
        pos = r * np.array([math.cos(theta), math.sin(theta)])
        arm = tip - pos
        moment = m + arm[0] * p[1] - arm[1] * p[0]
        n = p @ np.array([-math.sin(theta), math.cos(theta)])
        v = p @ np.array([math.cos(theta), math.sin(theta)])
        return moment, n, v

    f = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):

            def integrand(th):
                mi, ni, vi = resultants(th, i)
                mj, nj, vj = resultants(th, j)
                return (mi * mj / ei + ni * nj / ea + vi * vj / kga) * r

            f[i, j] = quad(integrand, 0.0, beta, epsabs=0, epsrel=1e-13, limit=200)[0]
    return f


@pytest.mark.parametrize("h", [0.002, 0.03])
@pytest.mark.parametrize("beta", [0.3, 1.5])
def test_cantilevered_arc_matches_castigliano(h, beta):
    r, b = 0.25, 0.05
    c = np.asarray(arc_compliance(RingSection(r, h, b, MAT), beta))
    f = _castigliano_arc(r, h, b, beta)
    # Rows/cols (w, u, phi) x (F_r, F_t, M) in both.
    np.testing.assert_allclose(c, f, rtol=1e-8, atol=1e-8 * np.max(np.abs(f)))


def test_arc_tends_to_euler_bernoulli():
    # Thin limit: the shear and extension parts vanish as (h/R)^2.
    r, b, beta = 0.25, 0.05, 1.0
    e = 206e9
    errs = []
    for h in (0.02, 0.01, 0.005):
        c = np.asarray(arc_compliance(RingSection(r, h, b, MAT), beta))
        ei = e * b * h**3 / 12
        # Euler-Bernoulli (bending only) tip rotation under a tip moment and tip
        # radial deflection under a radial force (quarter-ring style integrals).
        eb_mm = r * beta / ei
        eb_rr = r**3 / ei * (beta / 2 - math.sin(2 * beta) / 4)
        errs.append(max(abs(c[2, 2] / eb_mm - 1), abs(c[0, 0] / eb_rr - 1)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)


@pytest.mark.extended  # ~20 s: a second check of the invariants of docs/validation.md E
def test_bolted_ring_symmetries():
    sec = RingSection(0.3, 0.02, 0.088, MAT)
    nb = 12
    span = 2 * math.pi / nb
    for theta in (0.03, 0.17, 0.4):
        c = np.asarray(bolted_ring_compliance(sec, nb, theta))
        cm = np.asarray(bolted_ring_compliance(sec, nb, span - theta))
        scale = np.max(np.abs(c))
        np.testing.assert_allclose(c, c.T, atol=1e-12 * scale)  # Maxwell-Betti
        flip = np.array([1.0, -1.0, -1.0])  # mirror: radial stays, tangential and moment flip
        np.testing.assert_allclose(cm, c * np.outer(flip, flip), atol=1e-10 * scale)
        cp = np.asarray(bolted_ring_compliance(sec, nb, theta + 3 * span))
        np.testing.assert_allclose(cp, c, atol=1e-10 * scale)  # periodic
    mid = np.asarray(bolted_ring_compliance(sec, nb, span / 2))
    scale = np.max(np.abs(mid))
    assert abs(mid[0, 1]) < 1e-12 * scale and abs(mid[0, 2]) < 1e-12 * scale
    # At a bolt the load point cannot translate; it still rotates.
    at_bolt = np.asarray(bolted_ring_compliance(sec, nb, 0.0))
    assert np.max(np.abs(at_bolt[:2, :2])) < 1e-12 * scale and at_bolt[2, 2] > 0


def test_beam_is_differentiable_in_thickness():
    def f(h):
        return bolted_ring_compliance(RingSection(0.3, h, 0.088, MAT), 12, 0.2)[0, 0]

    h0 = 0.02
    # Compiled, as a design loop would call it (op by op the gradient took 17 s on CI's cores).
    g = float(jax.jit(jax.grad(f))(h0))
    f = jax.jit(f)
    fd = (float(f(h0 * (1 + 1e-5))) - float(f(h0 * (1 - 1e-5)))) / (2e-5 * h0)
    assert g == pytest.approx(fd, rel=1e-6)


def test_section_rejects_bad_input():
    with pytest.raises(ValueError, match="thickness=-0.01"):
        RingSection(0.3, -0.01, 0.05, MAT)
