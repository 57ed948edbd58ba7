"""Dynamics and load sharing (paper §III.C; docs/validation.md E, F)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxgear as jg

from helpers import assert_close, paper_ring_system


@pytest.fixture(scope="module")
def nominal():
    return jg.load_sharing(jg.paper_system(), method="transient")


def test_identical_in_phase_planets_share_equally():
    # docs/validation.md E: no errors, N = 3 divides z_s and z_r (in phase), 24 bolts.
    ls = jg.load_sharing(paper_ring_system(errors=False))
    for v in (
        ls.external,
        ls.internal,
        ls.mean_based_external,
        ls.mean_based_internal,
        ls.peak_based_external,
        ls.peak_based_internal,
    ):
        assert_close(v, 1.0, atol=1e-8)


def test_torque_balance(nominal):
    # docs/validation.md E: time-mean sum F_sn r_bs = T_in (exact means over whole periods).
    s = jg.paper_system()
    torque = float(jnp.sum(nominal.simulation.mean_force_sun)) * float(s.gears.sun.base_radius)
    assert torque == pytest.approx(3000.0, rel=1e-4)
    # Planet torque balance: each planet's sun and ring meshes carry the same mean load.
    np.testing.assert_allclose(
        np.asarray(nominal.simulation.mean_force_sun),
        np.asarray(nominal.simulation.mean_force_ring),
        rtol=1e-4,
    )


def test_transient_has_died(nominal):
    # The window starts 216 mesh periods in: the slowest mode is down by > 1e5
    # (modal estimate). tests/test_periodic.py checks the window against the
    # periodic orbit itself (every coefficient within 1e-7).
    assert nominal.simulation.transient_decay() < 1e-5
    assert nominal.simulation.transient_periods == 216
    # Contact is never lost at the nominal load: no unloaded instant, exactly.
    for u in (nominal.unloaded_external, nominal.unloaded_internal):
        assert u.dtype == jnp.float64 and float(u) == 0.0
    with pytest.raises(ValueError, match="transient march"):
        nominal.simulation.floquet_multipliers()


@pytest.mark.extended  # ~40 s: a 256-step compile
def test_grid_converged():
    # Doubling the steps per mesh period moves the coefficients by < 1e-8
    # (on the periodic orbit, so no transient enters the comparison).
    s = paper_ring_system()
    a = jg.load_sharing(s, method=jg.Periodic(steps_per_period=128))
    b = jg.load_sharing(s, method=jg.Periodic(steps_per_period=256))
    assert_close(a.external, b.external, atol=1e-8)
    assert_close(a.internal, b.internal, atol=1e-8)


@pytest.mark.extended  # ~80 s: scipy DOP853 restarted at ~100 jumps
def test_matches_scipy_dop853():
    # Same vector field, same y0, 27 mesh periods from rest; scipy restarts at
    # every stiffness jump (the RHS is discontinuous there).
    s = paper_ring_system()
    sim = jg.simulate(s, method=jg.Transient(periods=0, steps_per_period=256))
    model = sim.model
    f = jax.jit(lambda t, y: model.vector_field(t, y))
    rhs = lambda t, y: np.asarray(f(t, jnp.asarray(y)))  # noqa: E731
    t1 = float(sim.window[1])
    offsets = np.sort(np.asarray(jg.jump_phases(model)))
    cuts = np.unique(np.concatenate([k + offsets for k in range(int(t1))] + [[0.0, t1]]))
    cuts = cuts[(cuts >= 0) & (cuts <= t1)]
    ts = np.asarray(sim.ts)
    y = np.asarray(model.y0)
    out = np.empty((ts.size, y.size))
    for a, b in zip(cuts[:-1], cuts[1:]):
        inside = (ts >= a) & (ts < b)
        r = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True)
        if inside.any():
            out[inside] = r.sol(ts[inside]).T
        y = r.y[:, -1]
    ref = np.asarray(sim.ys)
    rel = np.linalg.norm(ref[-1] - out[-1]) / np.linalg.norm(out[-1])
    assert rel < 1e-6
    scipy_sim = eqx.tree_at(lambda x: x.ys, sim, jnp.asarray(out))
    fs, fr = model.mesh_forces(sim.ts, jnp.asarray(out))
    scipy_sim = eqx.tree_at(lambda x: (x.mesh_forces_sun, x.mesh_forces_ring), scipy_sim, (fs, fr))
    a, b = jg.coefficients(sim), jg.coefficients(scipy_sim)
    assert_close(a.external, b.external, atol=1e-6)
    assert_close(a.internal, b.internal, atol=1e-6)


def test_thinner_sleeve_shares_better(nominal):
    # Paper (abstract, conclusion, Table II): both coefficients rise with t.
    thick = jg.load_sharing(jg.paper_system(sleeve_thickness=9e-3), method="transient")
    assert float(thick.external) > float(nominal.external)
    assert float(thick.internal) > float(nominal.internal)
    assert float(thick.mean_based_external) > float(nominal.mean_based_external)
    # Which one moves more is the model's finding, not a law: mean loads of a planet's two
    # meshes are equal (planet torque balance), so only the meshes' dynamic fluctuation
    # separates them. With the default solid ring the internal one moves more (as in the
    # paper's Table II): 6 -> 9 mm, internal +2.0e-4, external +3.4e-5; the paper's in-plane
    # ring model finds the reverse (external +1.9e-4, internal +1.0e-4).
    d_ext = float(thick.external) - float(nominal.external)
    d_int = float(thick.internal) - float(nominal.internal)
    assert d_int > d_ext > 0


def test_pin_error_makes_planet_one_lag(nominal):
    # Planet 1's pin sits 20 um along +eta, the way its mesh forces push it:
    # it engages late and carries the least; the other two share the excess.
    ls = nominal
    assert int(jnp.argmin(ls.per_planet_external)) == 0
    assert int(jnp.argmin(ls.simulation.mean_force_sun)) == 0
    assert float(ls.mean_based_external) > 1.0 and float(ls.dynamic_factor_external) > 1.0


@pytest.mark.extended  # ~150 s: reverse- and forward-mode compiles of the transient march
def test_gradient_with_respect_to_sleeve_thickness():
    def f(t):
        return jg.load_sharing(
            paper_ring_system(sleeve_thickness=t), method=jg.Transient(periods=54)
        ).internal

    g = float(jax.grad(f)(6e-3))
    h = 6e-8
    fd = (float(f(6e-3 + h)) - float(f(6e-3 - h))) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-4)
    # Forward mode through the same transient march (diffrax.ForwardMode).
    _, tangent = jax.jvp(
        lambda t: (
            jg.load_sharing(
                paper_ring_system(sleeve_thickness=t), method=jg.Transient(periods=54, adjoint="forward")
            ).internal
        ),
        (6e-3,),
        (1.0,),
    )
    assert float(tangent) == pytest.approx(g, rel=1e-9)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: jg.CentralMember(-1.0, 1.0, 1e8, 0.0), r"mass=-1.*> 0"),
        (lambda: jg.CentralMember(1.0, 1.0, -1e8, 0.0), r"support_stiffness=-1e\+08.*>= 0"),
        (lambda: jg.PlanetMember(1.0, 1.0, float("nan")), r"bearing_stiffness=nan.*finite"),
        (lambda: paper_ring_system(mesh_damping_ratio=-0.1), r"mesh_damping_ratio=-0.1.*>= 0"),
        (lambda: paper_ring_system(input_torque=0.0), r"input_torque=0.*> 0"),
        (lambda: paper_ring_system(input_speed=float("inf")), r"input_speed=inf.*finite"),
        (lambda: paper_ring_system(n_planets=4), r"n_planets=4"),
        (lambda: paper_ring_system(errors="yes"), r"errors='yes'"),
    ],
)
def test_invalid_systems(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_failed_solve_is_reported_not_silent():
    # An unstable system (negative damping, set past the checks) blows up:
    # the result says so instead of handing back NaNs as numbers.
    s = paper_ring_system()
    # full_like keeps the leaf's dtype and (not weak) type: the same compiled program.
    s = eqx.tree_at(
        lambda x: x.dynamics.mesh_damping_ratio, s, jnp.full_like(s.dynamics.mesh_damping_ratio, -40.0)
    )
    # The default transient: the compiled march of tests/test_periodic.py (damping is a leaf).
    sim = jg.simulate(s, method="transient")
    assert bool(sim.status == jg.STATUS.nonfinite) and sim.message == jg.STATUS[jg.STATUS.nonfinite]
    assert bool(jg.coefficients(sim).status == jg.STATUS.nonfinite)


def test_model_takes_precomputed_stiffness_tables():
    # The solvers compute the stiffness tables in their own compiled programs and pass them to
    # the model; built from them, the model equals the one that computes them itself.
    from jaxgear._dynamics.model import PlanetaryModel
    from jaxgear._system.stiffness import stiffness_tables

    # Rigid ring and the paper's ring model: the cheapest programs to compile (the solves use
    # the flexible ring's tables in every load-sharing test).
    system = paper_ring_system()
    tables = stiffness_tables(system, rigid_ring=True)
    inline = eqx.filter_jit(lambda s: PlanetaryModel(s, rigid_ring=True))(system)
    given = eqx.filter_jit(lambda s, t: PlanetaryModel(s, rigid_ring=True, tables=t))(system, tables)
    # To rounding of each leaf's largest entry: the tables' program is compiled with jaxgear's
    # XLA options, this test's with XLA's defaults, and the Chebyshev coefficients past
    # convergence are rounding noise (~1e-16 of the leading ones).
    for a, b in zip(jax.tree_util.tree_leaves(inline), jax.tree_util.tree_leaves(given)):
        a, b = np.asarray(a), np.asarray(b)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13 * float(np.max(np.abs(b), initial=0.0)))
    with pytest.raises(ValueError, match="tables are invalid.*rigid_ring=False"):
        PlanetaryModel(system, tables=tables)


def test_methods_solve_with_the_tables_they_are_given(nominal):
    # `sensitivity` carries the tables' tangent into the solve from a program of its own
    # (`AbstractMethod.solve(..., tables)`); given the tables the solve computes itself, each
    # method gives its own result bit for bit (the same compiled solve, the same inputs).
    from jaxgear._analysis.coefficients import coefficients
    from jaxgear._dynamics.simulate import SolveOptions, solve_plan, to_method
    from jaxgear._system.stiffness import stiffness_tables

    s = jg.paper_system()
    tables = stiffness_tables(s)
    for method, reference in (("transient", nominal), ("periodic", jg.load_sharing(s))):
        solver, settings = solve_plan(s, SolveOptions(to_method(method)))
        given = coefficients(solver.solve(s, settings, tables))
        for name in ("external", "internal", "per_planet_internal"):
            np.testing.assert_array_equal(
                np.asarray(getattr(given, name)), np.asarray(getattr(reference, name))
            )
        assert given.simulation.method == method
