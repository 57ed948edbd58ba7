"""The steps per mesh period from the stage's fastest mode (`jaxgear/_dynamics/steps.py`)."""

import math

import numpy as np
import pytest

import jaxgear as jg
from jaxgear._dynamics.simulate import SolveOptions, solve_plan
from jaxgear._dynamics.steps import (
    MAX_STEPS_PER_PERIOD,
    STEP_LIMIT,
    fastest_mode_bound,
    step_count,
    steps_per_period,
)

RPM = math.pi / 30.0


def test_step_count_is_the_smallest_power_of_two_multiple_that_resolves_the_mode():
    assert step_count(1000.0, 0.1) == 128  # needs 100
    assert step_count(1000.0, 0.2) == 256  # needs 200
    assert step_count(1000.0, 0.2561) == 512  # needs 256.1
    assert step_count(1e9, 1.0) == MAX_STEPS_PER_PERIOD


def test_the_bound_lies_above_the_fastest_mode(paper):
    # The highest natural frequency of the stage (flexible ring, mean mesh stiffness) lies below
    # the bound, by at least the sqrt(2) of a mesh's peak stiffness over its mean.
    fastest = 2 * math.pi * float(np.max(np.asarray(jg.modes(paper).frequencies)))
    assert fastest_mode_bound(paper) >= math.sqrt(2) * fastest


@pytest.mark.parametrize("rpm, expected", [(1500, 128), (3000, 128), (300, 512), (161, 1024), (50, 2048)])
def test_the_paper_stage_keeps_128_steps_at_its_speed_and_takes_more_when_slow(paper, rpm, expected):
    system = jg.replace(paper, input_speed=rpm * RPM)
    n = steps_per_period(system)
    assert n == expected
    assert fastest_mode_bound(system) * float(jg.mesh_period(system)) / n <= STEP_LIMIT


def test_a_method_with_its_own_count_keeps_it(paper):
    slow = jg.replace(paper, input_speed=50 * RPM)
    _, settings = solve_plan(slow, SolveOptions(jg.Periodic(steps_per_period=64)))
    assert settings.steps_per_period == 64
    _, settings = solve_plan(slow, SolveOptions(jg.Periodic()))
    assert settings.steps_per_period == 2048


@pytest.mark.slow  # two new programs: the sweep's at 1024 steps, the single solve's at 2048
def test_a_speed_sweep_below_the_old_limit_solves_and_its_rows_are_converged(paper):
    # Anchor: the step rule's convergence study (docs/validation.md H): at 161 rpm the rule's
    # 1024 steps per mesh period are within 1.4e-10 of 2048 (a fixed 128 diverged there, and
    # at 90 rpm; 50 rpm takes 2048, checked by the rule's own test above).
    result = jg.speed_sweep(paper, np.array([90.0, 161.0]) * RPM)
    assert np.all(result.ok), result.table.messages
    finer = jg.load_sharing(
        jg.replace(paper, input_speed=161.0 * RPM), method=jg.Periodic(steps_per_period=2048)
    )
    assert abs(result.column("internal")[1] - float(finer.internal)) < 1e-9
