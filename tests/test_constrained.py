"""Constrained design over several variables (augmented Lagrangian): terms, KKT, grids, infeasibility.

Anchors: brute-force grids over the same terms (the optimum within the grid's resolution,
the same active constraint), the KKT conditions recomputed from central differences, and
closed forms for the terms that have one (the sleeve's mass).
"""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import plots
from jaxgear._design.constrained import _value_and_jacobian, problem_of
from jaxgear._design.terms import Context
from jaxgear._dynamics.simulate import solve_options

from helpers import paper_ring_system, rejects

T_BOUNDS, H_BOUNDS = (3e-3, 18e-3), (40e-3, 100e-3)
VARIABLES = {"sleeve_thickness": T_BOUNDS, "sleeve_height": H_BOUNDS}


def _values(system, terms, params, x):
    s = jg.replace(system, **dict(zip(params, x)))
    return np.array([float(t.value(s, Context(None, None))) for t in terms])


@pytest.fixture(scope="module")
def system():
    return paper_ring_system()


@pytest.fixture(scope="module")
def two_variable(system):
    # The lightest sleeve whose ring deflects at most 25 um under the nominal mesh force and
    # keeps the ring-mesh stiffness above 300 N/um (both with the paper's in-plane rings).
    constraints = [
        jg.Limit(jg.RingDeflection(), upper=25e-6),
        jg.Limit(jg.RingMeshStiffness(), lower=3e8),
    ]
    return jg.optimise(system, variables=VARIABLES, objective=jg.SleeveMass(), constraints=constraints)


def test_two_variable_design_matches_a_32_by_32_grid(two_variable, mass_deflection_grid):
    r = two_variable
    t, h = np.linspace(*T_BOUNDS, 32), np.linspace(*H_BOUNDS, 32)
    xs, out = mass_deflection_grid
    feasible = (out[:, 0] <= 25e-6) & (out[:, 1] >= 3e8)
    best = int(np.argmin(np.where(feasible, out[:, 2], np.inf)))
    assert r.converged, r.message
    # The optimum within one grid step of the grid's best feasible point (the grid's lies on
    # the feasible side, so at most one step above), the height on its lower bound in both.
    assert abs(r.values[0] - float(xs[best, 0])) <= t[1] - t[0]
    assert abs(r.values[1] - float(xs[best, 1])) <= h[1] - h[0]
    assert r.values[1] == pytest.approx(H_BOUNDS[0], abs=1e-9)
    assert r.objective <= out[best, 2] + 1e-9  # no heavier than the grid's best feasible sleeve
    # The same active constraint: the deflection. One grid step thinner at the same height
    # breaks the deflection limit and keeps the stiffness limit.
    assert list(r.active) == [True, False]
    thinner = best - 32
    assert out[thinner, 0] > 25e-6 and out[thinner, 1] >= 3e8
    # At least 10x fewer evaluations than the grid's 1024.
    assert 10 * r.evaluations <= 1024 and r.solves == 0


def test_kkt_holds_at_the_returned_design_by_central_differences(system, two_variable):
    r = two_variable
    assert r.kkt <= r.tol
    assert r.multipliers[1] == 0.0 and r.multipliers[0] > 0  # inactive: 0; active: > 0
    assert abs(r.residuals[0]) <= r.tol
    terms = (jg.SleeveMass(), jg.RingDeflection())
    grads = []
    for i, (lo, hi) in enumerate(r.bounds):
        step = 1e-6 * (hi - lo)
        up, down = r.values.copy(), r.values.copy()
        up[i] += step
        down[i] -= step
        d = (_values(system, terms, r.params, up) - _values(system, terms, r.params, down)) / (2 * step)
        grads.append(d * (hi - lo))  # per unit of the scaled variable
    grads = np.array(grads)  # (variables, terms)
    lagrangian = grads[:, 0] / r.objective_scale + r.multipliers[0] * grads[:, 1] / 25e-6
    # Thickness free: stationary. Height on its lower bound: the Lagrangian rises into the box.
    assert abs(lagrangian[0]) <= 1e-3
    assert lagrangian[1] > 0


def test_infeasible_problem_names_the_constraint_and_returns_the_least_violating_design(system):
    # A sleeve of at most 2 kg that deflects at most 25 um: no design in the box does both.
    # The lightest sleeve meeting the deflection limit weighs 7.0 kg (test above).
    constraints = [jg.Limit(jg.RingDeflection(), upper=25e-6), jg.Limit(jg.SleeveMass(), upper=2.0)]
    r = jg.optimise(
        system,
        variables=VARIABLES,
        objective=jg.RingMeshStiffness(),
        constraints=constraints,
        max_evaluations=300,
    )
    assert bool(r.status == jg.DESIGN_STATUS.infeasible)
    # Detected at a stationary point of the violation, before the budget is spent.
    assert r.evaluations < 300
    violated = int(np.argmax(r.residuals))
    assert r.constraints[violated] in r.message and r.residuals[violated] > 0.01
    assert "least-violating" in r.message
    # The least-violating design (least summed squared relative violation): no point of an
    # 8 x 8 grid does better.
    terms = [c.term for c in constraints]
    grid = [
        sum(
            max(0.0, c.residual(v)) ** 2
            for c, v in zip(constraints, _values(system, terms, r.params, (a, b)))
        )
        for a in np.linspace(*T_BOUNDS, 8)
        for b in np.linspace(*H_BOUNDS, 8)
    ]
    assert np.sum(np.maximum(r.residuals, 0.0) ** 2) <= min(grid) * (1 + 1e-3)


def test_sleeve_mass_is_the_wall_annulus():
    s = jg.paper_system()
    r_o = float(s.gears.ring.rim_radius)
    t, h = float(s.ring_structure.sleeve_thickness), float(s.ring_structure.sleeve_height)
    expected = 7850.0 * math.pi * (r_o**2 - (r_o - t) ** 2) * h
    assert float(jg.SleeveMass().value(s, Context(None, None))) == pytest.approx(expected, rel=1e-14)


def test_sleeve_and_rim_stress_limits_share_one_ring_solve(system, monkeypatch):
    # A sleeve- and a rim-stress limit in one problem: the solid ring's stresses are traced
    # once into the design's program (one solve per evaluation, not two), and each term
    # reads the shared solve's values, those of ring_stress itself.
    from jaxgear._design import constrained, terms

    calls = []
    real = terms.ring_stress
    monkeypatch.setattr(terms, "ring_stress", lambda s: calls.append(1) or real(s))
    params, x = ("sleeve_thickness",), jnp.asarray([6e-3])
    pair = (jg.SleeveStress(), jg.RimStress())
    jax.eval_shape(lambda x: constrained._evaluate(system, x, params, pair, None), x)
    assert len(calls) == 1
    calls.clear()
    jax.eval_shape(lambda x: constrained._evaluate(system, x, params, pair[:1], None), x)
    assert len(calls) == 1  # one stress term: its own solve, no shared one
    ctx = terms.shared_context(system, pair, None, None)
    alone = jg.ring_stress(system)
    assert [float(v) for v in pair[0].value_and_smooth(system, ctx)] == [alone.sleeve, alone.sleeve_smooth]
    assert [float(v) for v in pair[1].value_and_smooth(system, ctx)] == [alone.rim, alone.rim_smooth]


@pytest.mark.parametrize(
    "term, param",
    [
        (jg.SleeveMass(), "sleeve_thickness"),
        (jg.SleeveMass(), "sleeve_height"),
        (jg.RingDeflection(), "sleeve_thickness"),
        (jg.RingDeflection(), "sleeve_height"),
        (jg.RingMeshStiffness(), "sleeve_height"),
        # The frequency margin's two (~30 s: the stage's modes and their tangents) in the slow tier.
        pytest.param(jg.FrequencyMargin(), "planet_bearing_stiffness", marks=pytest.mark.slow),
        pytest.param(jg.FrequencyMargin(), "sleeve_thickness", marks=pytest.mark.slow),
    ],
)
def test_static_term_gradients_match_central_differences(system, term, param):
    x0 = float(np.asarray(jg.get_parameter(system, param)))

    @jax.jit  # one program for the value (three calls) and one for the tangent, not op by op
    def f(x):
        return term.value(jg.replace(system, **{param: x}), Context(None, None))

    grad = float(jax.jit(jax.jacfwd(f))(jnp.asarray(x0)))
    h = 1e-5 * x0
    fd = (float(f(x0 + h)) - float(f(x0 - h))) / (2 * h)
    assert grad == pytest.approx(fd, rel=1e-5), (term.name, param)


def test_frequency_margin_equals_modes_and_the_mesh_frequency(system):
    f_n = np.asarray(jg.modes(system).frequencies)
    f_m = system.gears.ring.n_teeth * float(jg.carrier_speed(system)) / (2 * np.pi)
    expected = min(abs(f - h * f_m) / (h * f_m) for f in f_n for h in (1, 2, 3))
    assert float(jg.FrequencyMargin().value(system, Context(None, None))) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    "call, match, name, value",
    [
        (lambda s: jg.optimise(s, variables={}, objective=jg.SleeveMass()), "variables", "variables", "{}"),
        (
            lambda s: jg.optimise(s, variables={"sleeve_thickness": (9e-3, 6e-3)}, objective=jg.SleeveMass()),
            "upper bound must exceed",
            "variables['sleeve_thickness']",
            "0.009",
        ),
        (
            lambda s: jg.optimise(
                s, variables={"sleeve_thickness": (-1e-3, 6e-3)}, objective=jg.SleeveMass()
            ),
            "must be > 0",
            "sleeve_thickness",
            "-0.001",
        ),
        (
            lambda s: jg.optimise(s, variables={"sleeve_thicknes": (3e-3, 6e-3)}, objective=jg.SleeveMass()),
            "must be one of",
            "params",
            "sleeve_thicknes",
        ),
        (
            lambda s: jg.optimise(s, variables=VARIABLES, objective="mass"),
            "design term",
            "objective",
            "mass",
        ),
        (
            lambda s: jg.optimise(
                s, variables=VARIABLES, objective=jg.SleeveMass(), constraints=[jg.SleeveMass()]
            ),
            "jaxgear.Limit",
            "constraints",
            [jg.SleeveMass()],
        ),
        (
            lambda s: jg.optimise(
                s, variables=VARIABLES, objective=jg.SleeveMass(), initial={"sleeve_thickness": 30e-3}
            ),
            "must lie within",
            "initial['sleeve_thickness']",
            "0.03",
        ),
        (
            lambda s: jg.optimise(s, variables=VARIABLES, objective=jg.SleeveMass(), tol=0.0),
            "> 0",
            "tol",
            "0.0",
        ),
        (lambda s: jg.Limit(jg.SleeveMass()), "exactly one", "Limit(upper", "None"),
        (lambda s: jg.Limit(jg.SleeveMass(), upper=0.0), "non-zero", "limit", "0.0"),
        (lambda s: jg.Limit("mass", upper=1.0), "design term", "term", "mass"),
        (lambda s: jg.Coefficient("worst"), "must be one of", "output", "worst"),
        (lambda s: jg.Coefficient(temperature=-1.0), ">= 0", "temperature", "-1.0"),
        (lambda s: jg.ContactMargin("planet"), "'sun' or 'ring'", "mesh", "planet"),
        (lambda s: jg.FrequencyMargin(0), ">= 1", "harmonics", "0"),
    ],
)
def test_bad_design_problems_are_rejected(system, call, match, name, value):
    with rejects(match, name, value):
        call(system)


SETTINGS = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))


# ~70 s on two cores. The one-variable dynamic design against a grid is also in the slow tier
# (tests/test_design.py, under a stiffness limit); this one, under stress limits, is extended.
@pytest.mark.extended
def test_one_variable_dynamic_design_matches_a_64_point_grid(system):
    # The best-sharing sleeve (internal coefficient, smooth stand-in for the gradient) whose peak
    # sleeve stress under the nominal mesh force stays below 40 MPa (a nominal-stress limit;
    # e.g. a 300 MPa endurance limit over a notch factor 2.5, an application factor 1.5 and a
    # safety factor 2), with two constraints that stay inactive: the rim stress below 200 MPa,
    # no ring-mesh force below 5 % of the nominal over the window.
    constraints = [
        jg.Limit(jg.SleeveStress(), upper=40e6),
        jg.Limit(jg.RimStress(), upper=200e6),
        jg.Limit(jg.ContactMargin("ring"), lower=0.05),
    ]
    variables = {"sleeve_thickness": T_BOUNDS}
    r = jg.optimise(
        system, variables=variables, objective=jg.Coefficient("internal"), constraints=constraints, **SETTINGS
    )
    assert r.converged, r.message
    assert r.kkt <= r.tol and r.solves == r.evaluations
    # 35 solves; 63-70 before the line search stopped at the evaluations' rounding (it halved its
    # step 27 times at the inner minimum, one solve each: LINE_SEARCH_RESOLUTION, docs/validation.md M).
    assert r.evaluations <= 45
    assert list(r.active) == [True, False, False]
    assert r.multipliers[0] > 0 and np.all(r.multipliers[1:] == 0.0)

    ts = np.linspace(*T_BOUNDS, 64)
    table = jg.sweep(
        system, {"sleeve_thickness": ts}, chunk_size=8, **SETTINGS
    )  # test_sweep.py's compiled chunk
    assert np.all(table.ok)
    stress = np.array([float(jg.ring_stress(jg.replace(system, sleeve_thickness=t)).sleeve) for t in ts])
    feasible = stress <= 40e6
    best = int(np.argmin(np.where(feasible, table.column("internal"), np.inf)))
    # Within one grid step, and the grid's best is the first feasible thickness (the same
    # active constraint: the next thinner grid point breaks the stress limit).
    assert abs(r.values[0] - ts[best]) <= ts[1] - ts[0]
    assert not feasible[best - 1]
    assert r.objective <= table.column("internal")[best] + 1e-4

    # Every term's gradient (the compiled program of the design) against central differences.
    options = solve_options(SETTINGS["method"], None, False, system)
    problem = problem_of(system, variables, jg.Coefficient("internal"), constraints, options)
    s0 = jnp.asarray([(r.values[0] - T_BOUNDS[0]) / (T_BOUNDS[1] - T_BOUNDS[0])])
    _, jac, _, ok = _value_and_jacobian(system, s0, problem)
    assert bool(ok)
    h = 1e-5
    up = np.asarray(_value_and_jacobian(system, s0 + h, problem)[0])
    down = np.asarray(_value_and_jacobian(system, s0 - h, problem)[0])
    fd = (up - down) / (2 * h)
    for name, a, b in zip(["coefficient", *r.constraints], np.asarray(jac)[:, 0], fd):
        assert a == pytest.approx(b, rel=1e-5, abs=1e-9 * max(abs(b), 1.0)), name


@pytest.fixture(scope="module")
def mass_deflection_grid(system):
    # The 32 x 32 grid of (deflection, ring-mesh stiffness, mass) over thickness x height.
    terms = (jg.RingDeflection(), jg.RingMeshStiffness(), jg.SleeveMass())
    t, h = np.linspace(*T_BOUNDS, 32), np.linspace(*H_BOUNDS, 32)
    xs = jnp.asarray([(a, b) for a in t for b in h])

    @jax.jit
    def grid(xs):
        def one(x):
            s = jg.replace(system, sleeve_thickness=x[0], sleeve_height=x[1])
            return jnp.stack([t.value(s, Context(None, None)) for t in terms])

        return jax.vmap(one)(xs)

    return np.asarray(xs), np.asarray(grid(xs))


PARETO_CONSTRAINTS = [jg.Limit(jg.RingMeshStiffness(), lower=3e8)]


@pytest.mark.slow  # ~35 s: 6 points in lockstep, ~190 evaluations in ~85 batched rounds
def test_pareto_front_of_mass_and_deflection_matches_the_grid(system, mass_deflection_grid):
    front = jg.pareto(system, (jg.SleeveMass(), jg.RingDeflection()), VARIABLES, PARETO_CONSTRAINTS, points=6)
    assert all(front.ok), front.messages
    xs, out = mass_deflection_grid
    mass, defl = front.first, front.second
    # Anchors: the lightest design and the stiffest ring bound the others.
    assert np.all(mass[2:] >= mass[0] - 1e-9) and np.all(defl[2:] >= defl[1] - 1e-12)
    # Along the front: lighter where more deflection is allowed, each point on its bound.
    assert np.all(np.diff(mass[2:]) < 0) and np.all(np.diff(defl[2:]) > 0)
    np.testing.assert_allclose(defl[2:], front.epsilon[2:], rtol=2e-4)
    # Each point no heavier than the grid's best design within the same deflection, and within
    # the grid's resolution of it (one thickness step's worth of mass).
    dt = (T_BOUNDS[1] - T_BOUNDS[0]) / 31
    for i in range(2, front.values.shape[0]):
        ok = (out[:, 0] <= front.epsilon[i]) & (out[:, 1] >= 3e8)
        best = float(np.min(out[ok, 2]))
        assert mass[i] <= best * (1 + 1e-9)
        assert best - mass[i] <= mass[i] * dt / front.values[i, 0]
    assert front.rounds < front.evaluations  # the points shared their batched calls


def test_dominated_points_are_marked_and_left_off_the_front():
    # An earlier run of the worked example's front (examples/sleeve_design.py, before anchors were
    # solved again and the stress read on its region's edges; p95 internal coefficient and
    # sleeve mass): its first anchor, a local minimum of the p95 at t = 5.1 mm, is beaten in both
    # terms by the mass anchor (t = 3 mm); point 2 lies 0.12 % heavier than point 1 at the same
    # p95 (dominated beyond the 1e-4 tolerance), point 3 equals point 1 to 1.5e-5 (not dominated).
    first = np.array([1.032139960802994, 1.0187490498527716, 1.0187613310419537, 1.0187491956013741])
    second = np.array([3.1091320500292605, 2.3571901896927443, 2.360081953415091, 2.3572246056068713])
    front = jg.ParetoFront(
        objectives=("p95 internal coefficient", "sleeve mass"),
        params=("sleeve_thickness",),
        values=np.zeros((4, 1)),
        first=first,
        second=second,
        epsilon=np.array([np.nan, np.nan, 2.6078, 2.8585]),
        status=(jg.DESIGN_STATUS.converged,) * 4,
        messages=("",) * 4,
        designs=(),
        evaluations=117,
        rounds=135,
    )
    assert front.dominated.tolist() == [True, False, True, False]
    assert "dominated" in front.format().splitlines()[1]
    converged, stalled = jg.DESIGN_STATUS.converged, jg.DESIGN_STATUS.stalled
    failed = dataclasses.replace(front, status=(converged, stalled, converged, converged))
    assert failed.dominated.tolist() == [True, False, True, False]  # a failed point dominates nothing
    ax = plots.plot_pareto(front)
    xs = ax.lines[0].get_xdata()
    assert sorted(xs.tolist()) == sorted(first[[1, 3]].tolist())  # the line joins the front only


class _DoubleWell(jg.Term):
    # A non-convex term of the sleeve thickness alone, u = (t - 3 mm) / 15 mm: its lower well at
    # the bound t = 3 mm (value 1), a local one at u = 0.5972 (t = 11.96 mm, value 1.0120)
    # behind a hump at u ~ 0.3.
    @property
    def name(self):
        return "double well"

    @property
    def unit(self):
        return "-"

    def value(self, system, ctx):
        u = (system.ring_structure.sleeve_thickness - 3e-3) / 15e-3
        return 1.0 + 10.0 * u**2 * (u - 0.6) ** 2 + 0.02 * u


def test_an_anchor_at_a_local_minimum_is_solved_again_from_the_other_anchor(system):
    # From t = 12 mm the double well's anchor stops in its local well; the mass anchor (t = 3 mm)
    # beats it in its own term (1 < 1.012), so it is solved again from there and lands in the
    # lower well: the front collapses to one design.
    start = jg.replace(system, sleeve_thickness=12e-3)
    well = _DoubleWell()
    front = jg.pareto(start, (jg.SleeveMass(), well), {"sleeve_thickness": T_BOUNDS}, points=3)
    assert front.ok.tolist() == [True] * 3, front.messages
    assert front.restarts == 1
    first_try = front.designs[1].candidates
    assert len(first_try) == 1 and first_try[0].values[0] == pytest.approx(11.958e-3, abs=0.02e-3)
    assert first_try[0].objective == pytest.approx(1.0120, abs=1e-4)
    # Every point at the bound to the solves' tolerance (the mass anchor stops 0.6 um above it,
    # 1.9e-4 heavier than the interior point, which `dominated` sees beyond its 1e-4).
    np.testing.assert_allclose(front.values[:, 0], 3e-3, atol=1e-6)
    assert front.second[1] == pytest.approx(1.0, abs=1e-6)
    assert not front.dominated[1]
    solves = [front.designs[0], front.designs[1], *first_try, *front.designs[2:]]
    assert front.evaluations == sum(d.evaluations for d in solves)


@pytest.mark.slow  # ~40 s: two fronts' interior points
def test_a_failing_pareto_point_does_not_change_the_others(system):
    # The same interior points twice, the middle one the second time below the least deflection
    # any design reaches (2 um; the stiffest ring deflects 4.5 um): that point reports it, the
    # other two are bit for bit the same.
    objectives = (jg.SleeveMass(), jg.RingDeflection())
    clean = jg.pareto(system, objectives, VARIABLES, PARETO_CONSTRAINTS, epsilons=[1e-5, 2e-5, 3e-5])
    bad = jg.pareto(system, objectives, VARIABLES, PARETO_CONSTRAINTS, epsilons=[1e-5, 2e-6, 3e-5])
    assert clean.ok[2:].tolist() == [True] * 3
    assert jg.status_name(bad.status[3]) in ("infeasible", "max_iterations") and bad.messages[3]
    assert bad.designs[3].residuals[-1] > 0.5  # 2 um missed by more than half
    for i in (0, 1, 2, 4):
        np.testing.assert_array_equal(bad.values[i], clean.values[i])
        assert bad.first[i] == clean.first[i] and bad.second[i] == clean.second[i]
        assert bool(bad.status[i] == clean.status[i])
