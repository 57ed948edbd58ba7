"""Periodic steady state by monodromy shooting (docs/validation.md E)."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._dynamics.periodic import spectral_radius

from helpers import assert_close, paper_ring_system, rejects

COEFFICIENTS = jg.OUTPUTS  # every coefficient a LoadSharing reports


@pytest.fixture(scope="module")
def periodic():
    return jg.load_sharing(paper_ring_system(), method="periodic")


def test_periodic_equals_long_transient(periodic):
    # The default transient (216 mesh periods, slowest mode down to 1.6e-6)
    # against the orbit itself: every coefficient within 1e-7, and
    # the transient has died, so the window is the same periodic orbit.
    transient = jg.load_sharing(paper_ring_system(), method="transient")
    for name in COEFFICIENTS:
        assert_close(getattr(periodic, name), getattr(transient, name), atol=1e-7, name=name)
    np.testing.assert_allclose(
        np.asarray(periodic.simulation.mean_force_sun),
        np.asarray(transient.simulation.mean_force_sun),
        rtol=1e-7,
    )
    assert periodic.simulation.transient_decay() == 0.0 and transient.simulation.transient_decay() < 2e-6


@pytest.mark.extended  # ~40 s: a 54-period compile (the default suite checks the orbit against a long transient)
def test_orbit_is_periodic():
    # Shooting over two fundamental periods (54 mesh periods) finds the same
    # orbit: its second period repeats its first.
    sim = jg.simulate(paper_ring_system(), method=jg.Periodic(saves_per_period=8), periods=54)
    half = sim.ys.shape[0] // 2
    assert float(sim.window[1]) == 54.0
    ys = np.asarray(sim.ys)
    assert np.max(np.abs(ys[half:] - ys[:half])) < 1e-10 * np.max(np.abs(ys))


def test_floquet_multipliers(periodic):
    # Damped and contact kept: stable orbit. The largest multiplier equals
    # exp(-sigma T) to the modal estimate's accuracy (sigma: slowest modal
    # decay rate from the mean-stiffness modes, 0.0617 per mesh period).
    from jaxgear._dynamics.simulation import slowest_decay_rate

    sim = periodic.simulation
    mu = sim.floquet_multipliers()
    assert mu.shape == (34,)
    assert np.all(np.abs(mu) < 1.0) and bool(sim.status == jg.STATUS.successful)
    expected = np.exp(-slowest_decay_rate(sim.model) * float(sim.window[1]))
    assert abs(mu[0]) == pytest.approx(expected, rel=0.05)
    # In-jit estimate by repeated squaring agrees with the eigenvalues.
    assert float(sim.floquet_radius) == pytest.approx(abs(mu[0]), rel=1e-3)


def test_spectral_radius_estimate():
    a = jnp.array([[0.5, 10.0], [0.0, -0.9]])
    assert float(spectral_radius(a)) == pytest.approx(0.9, rel=1e-3)
    rot = 1.2 * jnp.array([[0.0, -1.0], [1.0, 0.0]])
    assert float(spectral_radius(rot)) == pytest.approx(1.2, rel=1e-3)  # error log(sqrt 2)/2^20


@pytest.mark.slow  # the default suite's compiled periodic solve (damping is a leaf, not a shape)
def test_unstable_orbit_is_flagged():
    # Negative mesh damping (set past the construction checks): a multiplier
    # leaves the unit circle; the periodic "orbit" exists algebraically but is
    # unstable, so the solve reports status 3 instead of numbers that look fine.
    import equinox as eqx

    s = paper_ring_system()
    # full_like keeps the leaf's dtype and (not weak) type: the same compiled program.
    s = eqx.tree_at(
        lambda x: x.dynamics.mesh_damping_ratio, s, jnp.full_like(s.dynamics.mesh_damping_ratio, -0.05)
    )
    sim = jg.simulate(s, method="periodic")
    assert float(sim.floquet_radius) > 1.0
    assert bool(sim.status == jg.STATUS.unstable) and "Floquet" in sim.message
    assert abs(sim.floquet_multipliers()[0]) == pytest.approx(float(sim.floquet_radius), rel=1e-3)


def test_method_is_checked():
    with rejects(r"method='shoot'.*'transient' or 'periodic'", "method", "shoot"):
        jg.simulate(paper_ring_system(), method="shoot")
    with rejects(r"adjoint='sideways'", "adjoint", "sideways"):
        jg.simulate(paper_ring_system(), method=jg.Periodic(adjoint="sideways"))


@pytest.mark.extended  # ~170 s on 2 cores: Newton shooting compile + a 500-period transient
def test_newton_shooting_with_tooth_separation():
    # Light load (100 N m) with the 2 um mesh errors: the ring meshes open
    # periodically. Newton shooting on the nonlinear map equals a 500-period
    # transient with the same contact-loss law.
    s = paper_ring_system(input_torque=100.0)
    p = jg.load_sharing(s, method=jg.Periodic(tooth_separation=True, saves_per_period=16))
    t = jg.load_sharing(s, method=jg.Transient(periods=500, tooth_separation=True, saves_per_period=16))
    assert bool(p.contact_lost) and bool(p.status == jg.STATUS.successful)
    # At some instants every ring mesh is open: no sharing ratio exists there,
    # those instants are counted and left out (not a silent NaN).
    assert 0 < float(p.unloaded_internal) < 0.5 and float(p.unloaded_external) == 0.0
    for name in (
        "external",
        "internal",
        "dynamic_factor_external",
        "mean_based_internal",
        "unloaded_internal",
    ):
        assert_close(getattr(p, name), getattr(t, name), atol=1e-7, name=name)


@pytest.mark.extended  # ~80 s: an 81-period window, compiled for both methods
def test_periodic_without_planet_symmetry_equals_transient():
    # 8 bolts behind 3 planets: each planet meets the bolts at its own angle,
    # so the planet symmetry is broken and the periodic solve integrates the
    # whole space (35 columns) on every one of the 81 one-period segments.
    s = paper_ring_system(n_bolts=8)
    from jaxgear._dynamics.symmetry import cyclic_symmetric

    assert not cyclic_symmetric(s.gears, s.ring_structure.n_bolts) and jg.fundamental_period(s) == 81
    periodic = jg.load_sharing(s, method=jg.Periodic(saves_per_period=16))
    transient = jg.load_sharing(s, method=jg.Transient(periods=324, saves_per_period=16))
    assert bool(periodic.status == jg.STATUS.successful)
    for name in COEFFICIENTS:
        assert_close(getattr(periodic, name), getattr(transient, name), atol=1e-7, name=name)


@pytest.mark.extended  # ~100 s: four periodic compiles
def test_periodic_with_other_solvers():
    # The mesh inputs are tabulated for a Tsit5 solver and evaluated for any
    # other. Every path gives the same orbit to rounding:
    # - diffrax's own Tsit5 (tabulated, first-order state for the maps and
    #   their force integrals, diffrax's own dense output at the saves);
    # - on 130 steps a period, StagedTsit5 (tabulated) and an explicit RK
    #   with Tsit5's tableau that is not a Tsit5 (evaluated).
    import diffrax

    class TableauTsit5(diffrax.AbstractERK):
        tableau = diffrax.Tsit5.tableau
        interpolation_cls = diffrax.Tsit5.interpolation_cls

        def order(self, terms):
            return 5

    s = paper_ring_system()
    # base: the default suite's compiled solve (test_periodic_equals_long_transient).
    base = jg.load_sharing(s, method=jg.Periodic())
    tsit5 = jg.load_sharing(s, method=jg.Periodic(solver=diffrax.Tsit5()))
    whole = jg.load_sharing(s, method=jg.Periodic(steps_per_period=130))
    evaluated = jg.load_sharing(s, method=jg.Periodic(steps_per_period=130, solver=TableauTsit5()))
    assert all(bool(r.status == jg.STATUS.successful) for r in (tsit5, whole, evaluated))
    for name in COEFFICIENTS:
        assert_close(getattr(tsit5, name), getattr(base, name), atol=1e-12, name=name)
        assert_close(getattr(evaluated, name), getattr(whole, name), atol=1e-12, name=name)
    # 130 steps is another discretisation of the same orbit (Tsit5, 5th order): 1.8e-6 apart.
    assert 1e-12 < abs(float(whole.dynamic_factor_external) - float(base.dynamic_factor_external)) < 1e-5
