"""Constrained design with integer choices and several starts (docs/validation.md M): each a few
continuous solves, so the slow tier, in a file of their own (the tiers share files by worker)."""

import numpy as np
import pytest

import jaxgear as jg

from helpers import paper_ring_system, rejects

T_BOUNDS, H_BOUNDS = (3e-3, 18e-3), (40e-3, 100e-3)
VARIABLES = {"sleeve_thickness": T_BOUNDS, "sleeve_height": H_BOUNDS}


@pytest.fixture(scope="module")
def system():
    return paper_ring_system()


@pytest.mark.slow  # ~23 s: two continuous solves (the default suite's 5-minute budget)
def test_bolt_count_by_enumeration_around_the_continuous_solve(system):
    # The lightest sleeve of test_constrained.py's two-variable problem with 16 or 24 bolts (24 is
    # the preset's): each choice is the continuous problem solved on its own; the lighter
    # converged one is returned.
    constraints = [jg.Limit(jg.RingDeflection(), upper=25e-6), jg.Limit(jg.RingMeshStiffness(), lower=3e8)]
    r = jg.optimise(
        system,
        variables=VARIABLES,
        objective=jg.SleeveMass(),
        constraints=constraints,
        choices={"n_bolts": (16, 24)},
    )
    (other,) = r.candidates
    assert {r.choice, other.choice} == {(("n_bolts", 16),), (("n_bolts", 24),)}
    assert r.converged and other.converged and r.objective <= other.objective
    by_bolts = {dict(d.choice)["n_bolts"]: d for d in (r, other)}
    # Fewer bolts leave longer spans between them: the ring deflects more mid-span, so the
    # 16-bolt sleeve must be thicker, and heavier.
    assert by_bolts[16].values[0] > by_bolts[24].values[0] and r.choice == (("n_bolts", 24),)
    with rejects(r"choices: 'n_planets' is invalid", "choices", "n_planets"):
        jg.optimise(system, variables=VARIABLES, objective=jg.SleeveMass(), choices={"n_planets": (3, 4)})


def test_halton_starts_vary_in_every_dimension():
    # A design of 12 variables gets 12 varying start columns (bases: the first 12 primes);
    # column 12 is the base-37 radical inverse 1/37, 2/37, ...
    from jaxgear._design.constrained import halton

    np.testing.assert_allclose(halton(3, 2), [[0.5, 1 / 3], [0.25, 2 / 3], [0.75, 1 / 9]], rtol=1e-15)
    points = halton(8, 12)
    assert points.shape == (8, 12) and np.all(np.ptp(points, axis=0) > 0)
    np.testing.assert_allclose(points[:, 11], np.arange(1, 9) / 37, rtol=1e-15)


@pytest.mark.slow  # ~29 s: three starts (the default suite's 5-minute budget)
def test_several_starts_return_the_best_and_keep_the_others(system):
    from jaxgear._design.constrained import halton

    np.testing.assert_allclose(halton(3, 2), [[0.5, 1 / 3], [0.25, 2 / 3], [0.75, 1 / 9]], rtol=1e-15)
    constraints = [jg.Limit(jg.RingDeflection(), upper=25e-6), jg.Limit(jg.RingMeshStiffness(), lower=3e8)]
    r = jg.optimise(system, variables=VARIABLES, objective=jg.SleeveMass(), constraints=constraints, starts=3)
    assert len(r.candidates) == 2 and r.converged
    assert all(r.objective <= c.objective for c in r.candidates if c.converged)
    # This problem is convex enough that every start finds the same sleeve (to 1e-4 relative).
    for c in r.candidates:
        assert c.converged and c.objective == pytest.approx(r.objective, rel=1e-4)
    with rejects("starts=0 is invalid", "starts", 0):
        jg.optimise(system, variables=VARIABLES, objective=jg.SleeveMass(), starts=0)
