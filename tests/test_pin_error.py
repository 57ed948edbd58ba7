"""Load sharing against a single planet's pin-position error, quasi-static, floating sun (docs/validation.md H).

Bodas & Kahraman (2004) and Ligata, Kahraman & Singh (2008, measured): with a
floating sun, three planets share the load equally under any single-planet
tangential pin error within the float range, and more than three do not
(three mesh forces are fixed by the sun's two force balances and its torque;
a fourth makes the set statically indeterminate). The paper stage assembles
with 3, 5, 6 or 7 planets, not 4, so 5 stands for "more than three".
"""

import pytest

import jaxgear as jg

from helpers import paper_ring_system

# Quasi-static: an input speed 1/8 of the preset's (mesh frequency 118 Hz, far below
# the stage's first natural frequency), with solver steps scaled so that every step
# still resolves the stage's fastest mode.
SPEED = 20.0  # rad/s
STEPS = 128 * 8


def coefficients(n_planets, pin_error):
    system = paper_ring_system(
        n_planets=n_planets, input_speed=SPEED, pin_tangential=pin_error, mesh_error=0.0
    )
    system = jg.replace(system, sun_support_stiffness=0.0)  # a floating sun
    result = jg.load_sharing(system, method=jg.Periodic(steps_per_period=STEPS))
    assert result.status == jg.STATUS.successful, result.message
    assert not bool(result.contact_lost)
    return result


pytestmark = pytest.mark.slow


@pytest.mark.parametrize("pin_error", [20e-6, 100e-6])
def test_three_planets_share_equally_under_any_single_pin_error(pin_error):
    r = coefficients(3, pin_error)
    # Equal to the quasi-static residue (20 rad/s: 2.6e-7 at 20 um).
    assert abs(float(r.mean_based_external) - 1) < 1e-5
    assert abs(float(r.mean_based_internal) - 1) < 1e-5


def test_five_planets_do_not_and_respond_linearly():
    small, large = coefficients(5, 20e-6), coefficients(5, 40e-6)
    assert float(small.mean_based_external) > 1.01  # 1.0176 at 20 um
    # Linear regime (contact kept): doubling the error doubles (LSC - 1).
    ratio = (float(large.mean_based_external) - 1) / (float(small.mean_based_external) - 1)
    assert abs(ratio - 2) < 2e-3
    # Each planet's mean sun- and ring-mesh loads are equal (its torque balance).
    assert abs(float(small.mean_based_external) - float(small.mean_based_internal)) < 1e-9
