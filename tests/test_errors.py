"""The error model per planet and per mesh (harmonics, run-outs, tooth thickness, carrier run-out).

Anchors: the Lin & Parker (1999) mesh deflections (`jaxgear/_dynamics/model.py`,
`docs/validation.md` H for the pin errors); the equivalences below are exact
consequences of the model's kinematics, each computed along a different path.
"""

import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxgear as jg

from helpers import assert_close, paper_ring_system, rejects

E_MESH = 2e-6  # the preset's mesh-error amplitude (m)
P = 3


def errors(**kw):
    """An ErrorModel in the general shapes: (planets, 2 harmonics) mesh errors, per-planet arrays."""
    base = dict(
        sun_mesh_error=np.zeros((P, 2)),
        ring_mesh_error=np.zeros((P, 2)),
        sun_mesh_error_phase=np.zeros((P, 2)),
        ring_mesh_error_phase=np.zeros((P, 2)),
        pin_radial=np.zeros(P),
        pin_tangential=np.zeros(P),
        tooth_thickness_error=np.zeros(P),
        carrier_eccentricity=0.0,
        carrier_eccentricity_phase=0.0,
    )
    base.update({k: np.asarray(v, dtype=float) for k, v in kw.items()})
    return jg.ErrorModel(**base)


def sharing(err):
    r = jg.load_sharing(paper_ring_system(errors=err))
    assert r.status == jg.STATUS.successful, r.message
    assert not bool(r.contact_lost)
    return r


COEFFS = ("external", "internal", "mean_based_external", "mean_based_internal")


@pytest.mark.slow  # ~25 s: solves of every general error shape
def test_general_shapes_reproduce_the_scalar_error_model():
    # The preset's scalar mesh errors (first harmonic, all planets) and its pin error,
    # given as per-planet two-harmonic tables with the second harmonic zero.
    scalar = jg.load_sharing(paper_ring_system())
    pin = np.asarray(paper_ring_system().errors.pin_tangential)
    table = np.array([[E_MESH, 0.0]] * P)
    general = sharing(errors(sun_mesh_error=table, ring_mesh_error=table, pin_tangential=pin))
    for name in COEFFS + ("per_planet_internal",):
        assert_close(getattr(general, name), getattr(scalar, name), atol=1e-13, name=name)


def test_relabelling_the_planets_permutes_their_coefficients():
    # Planets in phase (z_s + z_r = 210 divides by 3) and 24 bolts: turning every
    # per-planet error over to the next planet is a rotation of the stage by 120 deg.
    rng = np.random.default_rng(7)
    kw = dict(
        ring_mesh_error=rng.uniform(0, 4e-6, (P, 2)),
        ring_mesh_error_phase=rng.uniform(0, 2 * np.pi, (P, 2)),
        sun_mesh_error=rng.uniform(0, 4e-6, (P, 2)),
        pin_tangential=rng.uniform(-30e-6, 30e-6, P),
        pin_radial=rng.uniform(-30e-6, 30e-6, P),
        tooth_thickness_error=rng.uniform(-10e-6, 10e-6, P),
    )
    a = sharing(errors(**kw))
    b = sharing(errors(**{k: np.roll(v, 1, axis=0) for k, v in kw.items()}))
    for name in ("per_planet_external", "per_planet_internal"):
        assert_close(getattr(b, name), np.roll(getattr(a, name), 1), atol=1e-10, name=name)
    for name in COEFFS:
        assert_close(getattr(b, name), getattr(a, name), atol=1e-10, name=name)
    assert float(a.internal) > 1.01  # the errors matter


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 4e-6),
    st.floats(0.0, 40e-6),
    st.floats(0.0, 15e-6),
    st.integers(1, 2),
)
def test_relabelling_property_and_each_planets_torque_balance(seed, mesh, pin, thick, shift):
    # The property form of the test above: random per-planet errors of random sizes, turned
    # over by one or two planets, permute the per-planet coefficients (1e-10) and leave the
    # coefficients as they are; in every draw each planet's mean sun- and ring-mesh loads are
    # equal (its torque balance, exact means over the window: 1e-9 of the nominal load).
    rng = np.random.default_rng(seed)
    kw = dict(
        ring_mesh_error=rng.uniform(0, mesh, (P, 2)),
        ring_mesh_error_phase=rng.uniform(0, 2 * np.pi, (P, 2)),
        sun_mesh_error=rng.uniform(0, mesh, (P, 2)),
        sun_mesh_error_phase=rng.uniform(0, 2 * np.pi, (P, 2)),
        pin_tangential=rng.uniform(-pin, pin, P),
        pin_radial=rng.uniform(-pin, pin, P),
        tooth_thickness_error=rng.uniform(-thick, thick, P),
    )
    a = sharing(errors(**kw))
    b = sharing(errors(**{k: np.roll(v, shift, axis=0) for k, v in kw.items()}))
    for name in ("per_planet_external", "per_planet_internal"):
        assert_close(getattr(b, name), np.roll(getattr(a, name), shift), atol=1e-10, name=name)
    for name in COEFFS:
        assert_close(getattr(b, name), getattr(a, name), atol=1e-10, name=name)
    f_ref = 3000.0 / (P * float(paper_ring_system().gears.sun.base_radius))
    for r in (a, b):
        f_s, f_r = np.asarray(r.simulation.mean_force_sun), np.asarray(r.simulation.mean_force_ring)
        assert np.max(np.abs(f_s - f_r)) < 1e-9 * f_ref


def test_static_errors_act_linearly_on_mean_based_sharing():
    # With contact kept the model is linear: halving every error halves (LSC - 1) of the
    # mean-based coefficients (mesh errors have zero mean and do not enter them).
    kw = dict(
        pin_tangential=[40e-6, -10e-6, 0.0],
        pin_radial=[0.0, 15e-6, 0.0],
        tooth_thickness_error=[0.0, 0.0, 20e-6],
        carrier_eccentricity=25e-6,
        carrier_eccentricity_phase=0.4,
        ring_mesh_error=np.full((P, 2), 1e-6),
    )
    full = sharing(errors(**kw))
    half = sharing(errors(**{k: v if k.endswith("phase") else 0.5 * np.asarray(v) for k, v in kw.items()}))
    for name in ("mean_based_external", "mean_based_internal"):
        ratio = (float(getattr(half, name)) - 1) / (float(getattr(full, name)) - 1)
        assert ratio == pytest.approx(0.5, rel=1e-6), name


def test_tooth_thickness_is_a_tangential_teeth_offset():
    # A tooth thicker by ds closes both meshes by (ds/2) cos(alpha): the same as the
    # planet's teeth moved back along the carrier's rotation by ds/2, which is a
    # tangential pin error of -ds/2 except for one term: the pin error moves the
    # planet's body, on which the carrier frame's centripetal term -omega_c^2 m_p acts,
    # and the tooth thickness does not. So (LSC - 1) agree to the order of
    # omega_c^2 m_p / k_p (2.5e-4 here), by the same factor for every coefficient.
    ds = 30e-6
    s = paper_ring_system()
    omega_c = float(s.operating.input_speed) * 48 / (48 + 162)
    order = omega_c**2 * float(s.dynamics.planet.mass) / float(s.dynamics.planet.bearing_stiffness)
    thick = sharing(errors(tooth_thickness_error=[ds, 0.0, 0.0]))
    pin = sharing(errors(pin_tangential=[-ds / 2, 0.0, 0.0]))
    ratios = [(float(getattr(thick, n)) - 1) / (float(getattr(pin, n)) - 1) for n in COEFFS]
    assert abs(ratios[0] - 1) < 2 * order, ratios
    assert_close(ratios, [ratios[0]] * len(ratios), atol=1e-9, name="(LSC - 1) ratios")
    assert float(thick.mean_based_external) > 1.001


def test_carrier_run_out_is_a_common_pin_error():
    e, beta = 40e-6, 0.7
    psi = np.asarray(paper_ring_system().gears.planet_angles)
    carrier = sharing(errors(carrier_eccentricity=e, carrier_eccentricity_phase=beta))
    pins = sharing(errors(pin_radial=e * np.cos(beta - psi), pin_tangential=e * np.sin(beta - psi)))
    for name in COEFFS + ("per_planet_internal",):
        assert_close(getattr(carrier, name), getattr(pins, name), atol=1e-10, name=name)


def test_run_outs_set_the_fundamental_period():
    # Once per member turn relative to the carrier: z_s = 48, z_p = 57, z_r = 162 mesh
    # periods, with the bolt passing every 162/24 = 6.75 (alone: 27).
    s = paper_ring_system(errors=False)
    assert jg.fundamental_period(s) == 27
    for field, period in (
        ("sun_eccentricity", 432),
        ("planet_eccentricity", 513),
        ("ring_eccentricity", 162),
        ("carrier_eccentricity", 27),
    ):
        err = jg.ErrorModel.none(P)
        err = jg.ErrorModel(**{**{f: getattr(err, f) for f in err.__dataclass_fields__}, field: 1e-6})
        assert jg.fundamental_period(paper_ring_system(errors=err)) == period, field


def test_traced_run_outs_warn_that_they_lengthen_the_fundamental_period():
    # Inside jit over the whole system the run-outs cannot be read: assumed present, the
    # period grows from 27 to lcm(6.75, 48, 57, 162) = 24624 mesh periods, and a warning says so.
    s = paper_ring_system(errors=False)
    with pytest.warns(
        UserWarning, match=r"sun_eccentricity, planet_eccentricity, ring_eccentricity traced.*24624"
    ):
        jax.eval_shape(lambda s: jnp.float64(jg.fundamental_period(s)), s)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # concrete: no warning
        assert jg.fundamental_period(s) == 27


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(sun_mesh_error=np.zeros((2, 3))), r"sun_mesh_error has shape \(2, 3\).*1 or n_planets = 3"),
        (dict(ring_mesh_error=np.zeros((3, 2, 1))), r"ring_mesh_error has shape \(3, 2, 1\).*harmonics"),
        (
            dict(ring_mesh_error=np.zeros((3, 2)), ring_mesh_error_phase=np.zeros((3, 3))),
            r"ring_mesh_error_phase \(shape \(3, 3\)\).*broadcast against ring_mesh_error",
        ),
        (dict(sun_mesh_error=-1e-6), r"sun_mesh_error=-1e-06 is invalid: it must be >= 0"),
        (dict(planet_eccentricity=[1e-6, -1e-6, 0.0]), r"planet_eccentricity=.*it must be >= 0"),
        (dict(tooth_thickness_error=np.zeros(4)), r"tooth_thickness_error has shape \(4,\).*\(3,\)"),
        (dict(ring_eccentricity=np.zeros(3)), r"ring_eccentricity has shape \(3,\).*must be a scalar"),
        (dict(carrier_eccentricity_phase=float("nan")), r"carrier_eccentricity_phase=nan.*finite"),
    ],
)
def test_bad_error_models_are_rejected(kw, match):
    base = {f: getattr(jg.ErrorModel.none(P), f) for f in jg.ErrorModel.__dataclass_fields__}
    with pytest.raises(ValueError, match=match):
        paper_ring_system(errors=jg.ErrorModel(**{**base, **kw}))


def test_per_planet_registry_entries_keep_the_other_planets():
    # A named parameter of a per-planet field sets planet 1's value; the rest stay.
    s = paper_ring_system(errors=errors(tooth_thickness_error=[1e-6, 2e-6, 3e-6]))
    t = jg.replace(s, tooth_thickness_error=5e-6)
    np.testing.assert_array_equal(np.asarray(t.errors.tooth_thickness_error), [5e-6, 2e-6, 3e-6])
    with rejects(r"ring_eccentricity=-1e-06", "ring_eccentricity", -1e-06):
        jg.replace(s, ring_eccentricity=-1e-6)
    assert float(jnp.asarray(jg.get_parameter(s, "sun_mesh_error"))) == 0.0


def test_run_outs_are_member_displacements_seen_through_the_mesh_rows():
    # Each run-out is its member's teeth displaced by E(cos phi, sin phi) with phi turning
    # at the member's rate relative to the carrier; a mesh sees b . d with its row b of the
    # Lin & Parker mesh vectors. Built here from the rows, against the model's excitation,
    # at several times and through the periodic solve's offsets path.
    from jaxgear._dynamics.model import PlanetaryModel

    err = jg.ErrorModel.none(P)
    fields = {f: getattr(err, f) for f in jg.ErrorModel.__dataclass_fields__}
    fields.update(
        sun_eccentricity=3e-6,
        sun_eccentricity_phase=0.3,
        planet_eccentricity=np.array([5e-6, 0.0, 2e-6]),
        planet_eccentricity_phase=np.array([1.1, 0.0, -0.4]),
        ring_eccentricity=7e-6,
        ring_eccentricity_phase=-0.8,
    )
    s = paper_ring_system(errors=jg.ErrorModel(**fields))
    m = eqx.filter_jit(PlanetaryModel)(s)
    excitation = eqx.filter_jit(lambda t, offsets=None: m.excitation(t, offsets))
    lay, d = m.layout, float(m.displacement_scale)
    z_s, z_p, z_r = 48, 57, 162
    b_s, b_r = np.asarray(m.b_sun), np.asarray(m.b_ring)

    def displacement(t):  # every member's teeth displacement (m), in layout order
        x = np.zeros(lay.size)
        for name, e, phase, rate in (
            ("s", 3e-6, 0.3, 2 * np.pi / z_s),
            ("r", 7e-6, -0.8, -2 * np.pi / z_r),
        ):
            x[lay.index(f"x_{name}")] = e * np.cos(phase + rate * t)
            x[lay.index(f"y_{name}")] = e * np.sin(phase + rate * t)
        for n, (e, phase) in enumerate(zip([5e-6, 0.0, 2e-6], [1.1, 0.0, -0.4])):
            i = lay.planet(n)[0]
            x[i], x[i + 1] = e * np.cos(phase - 2 * np.pi * t / z_p), e * np.sin(phase - 2 * np.pi * t / z_p)
        return x

    for t in (0.0, 0.37, 5.2, 40.9):
        e_s, de_s, e_r, de_r = (np.asarray(v) * d for v in excitation(jnp.asarray(t)))
        assert_close(e_s, b_s @ displacement(t), atol=1e-18, name="sun mesh")
        assert_close(e_r, b_r @ displacement(t), atol=1e-18, name="ring mesh")
        h = 1e-4  # time derivative (per mesh period) against a central difference
        for v, b in ((de_s, b_s), (de_r, b_r)):
            fd = b @ (displacement(t + h) - displacement(t - h)) / (2 * h)
            assert_close(v, fd, atol=1e-15, name="rate")
    offsets = jnp.arange(4.0) * 27
    with_offsets = excitation(jnp.asarray(0.37), offsets)
    for k in range(4):
        for u, w in zip(with_offsets, excitation(jnp.asarray(0.37 + 27 * k))):
            assert_close(np.asarray(u[k]), np.asarray(w), atol=1e-15, name="offsets path")


def test_table_ii_hypotheses_set_the_stated_errors():
    # jaxgear.paper_table's error hypotheses: each is the stated error
    # pattern times the one fitted amplitude, nothing else.
    from jaxgear._paper.paper_table import hypothesis_system

    base = jg.paper_system()
    pin = hypothesis_system(base, "pin", 50e-6).errors
    assert_close(np.asarray(pin.pin_tangential), np.array([50e-6, 0.0, 0.0]), atol=0.0, name="pin")
    assert_close(np.asarray(pin.ring_mesh_error), np.asarray(base.errors.ring_mesh_error), name="preset mesh")
    ring = hypothesis_system(base, "ring_mesh", 5e-6).errors
    assert_close(np.asarray(ring.ring_mesh_error), np.array([5e-6, 0.0, 0.0]), name="ring-mesh error")
    for field in ("sun_mesh_error", "pin_tangential", "pin_radial", "tooth_thickness_error"):
        assert not np.any(np.asarray(getattr(ring, field))), field
    a, b = (hypothesis_system(base, "tolerance", x).errors for x in (10e-6, 20e-6))
    for field in ("pin_tangential", "pin_radial", "sun_mesh_error", "ring_mesh_error"):
        assert_close(np.asarray(getattr(b, field)), 2 * np.asarray(getattr(a, field)), rtol=1e-15, name=field)
        assert np.all(np.abs(np.asarray(getattr(a, field))) <= 10e-6)
    assert np.max(np.asarray(a.ring_mesh_error)) <= 0.25 * 10e-6
    assert_close(np.asarray(b.ring_mesh_error_phase), np.asarray(a.ring_mesh_error_phase), name="phases")
    with pytest.raises(ValueError, match=r"hypothesis='gear' is invalid"):
        hypothesis_system(base, "gear", 1e-6)
    with pytest.raises(ValueError, match=r"hypothesis='gear' is invalid"):
        jg.paper_table(hypothesis="gear")


@pytest.mark.slow  # its own periodic compile (a 162-period window)
def test_ring_run_out_excites_once_per_carrier_turn_in_each_planet_in_turn():
    # The fixed ring's run-out turns at -Omega_c in the carrier frame: once per z_r = 162
    # mesh periods. With contact kept the model is linear, so the run-out's own response is
    # the difference from the same window without it (same compiled solve): below half the
    # mesh frequency its largest line is at once per carrier turn (the bolt passing's lines,
    # 24 and 48 per turn, are in both and cancel; what is left of them is the run-out's
    # sidebands at 24 +- 1 and 48 +- 1, ~1/117 of it), and the planets see it in turn
    # (phases 120 deg apart, the way the run-out passes them).
    s = paper_ring_system(errors=errors(ring_eccentricity=5e-6))
    s0 = paper_ring_system(errors=errors())
    assert jg.fundamental_period(s) == 162 and jg.fundamental_period(s0) == 27
    sims = [
        jg.simulate(x, method=jg.Periodic(saves_per_period=8), periods=162, fundamental=162) for x in (s, s0)
    ]
    assert all(bool(x.status == jg.STATUS.successful) for x in sims)
    f = np.asarray(sims[0].mesh_forces_ring) - np.asarray(sims[1].mesh_forces_ring)
    spectrum = np.fft.rfft(f - f.mean(axis=0), axis=0)[1:81]  # 1 to 80 cycles per carrier turn
    amp = np.abs(spectrum)
    assert np.all(np.argmax(amp, axis=0) == 0)
    assert np.all(amp[0] > 50 * amp[1:].max(axis=0))
    turn = np.angle(spectrum[0, 1:] / spectrum[0, :-1])  # from planet n to planet n + 1
    assert_close(np.abs(turn), np.full(P - 1, 2 * np.pi / 3), atol=1e-3, name="phase steps")
