"""Gradients of the load-sharing coefficients: AD against finite differences, float64."""

import numpy as np
import pytest

import jaxgear as jg

from helpers import paper_ring_system, rejects


@pytest.mark.parametrize(
    "thickness",
    [6e-3, pytest.param(9e-3, marks=pytest.mark.extended)],
)
def test_sleeve_thickness_gradient(thickness):
    # d(external)/dt and d(internal)/dt through the periodic solve, forward
    # mode (jacfwd, diffrax.ForwardMode), equal a central difference (step
    # 1e-4 t, truncation ~1e-8 relative) to 1e-5; reverse mode (jacrev,
    # checkpointed adjoint) agrees with forward to 1e-9 (the extended tier:
    # one reverse-mode compile of the periodic solve is ~80-200 s on CI's two
    # cores; `tests/test_budget.py` checks reverse mode through the solid ring
    # in the slow suite).
    s = jg.paper_system(sleeve_thickness=thickness)
    fwd = jg.sensitivity(s, ["sleeve_thickness"], mode="forward")
    # The differences through the eager load_sharing: the compiled solve of the nominal
    # solid-ring tests (tests/test_dynamics.py), no program of their own.
    fd = np.array(
        [jg.finite_difference(s, "sleeve_thickness", out, rel_step=1e-4) for out in ("external", "internal")]
    )
    ad = np.asarray(fwd.derivative[:, 0])
    np.testing.assert_allclose(ad, fd, rtol=1e-5)
    if thickness == 6e-3:
        assert np.all(ad > 0)  # Table II's trend at t = 6 mm: thicker sleeve, worse sharing
    assert bool(fwd.status == jg.STATUS.successful)


@pytest.mark.extended  # ~200 s on 2 cores: the reverse-mode compile of the periodic solve
@pytest.mark.parametrize("thickness", [6e-3, 9e-3, 12e-3])
def test_forward_and_reverse_agree(thickness):
    s = paper_ring_system(sleeve_thickness=thickness)
    fwd = jg.sensitivity(s, ["sleeve_thickness"], mode="forward")
    rev = jg.sensitivity(s, ["sleeve_thickness"], mode="reverse")
    np.testing.assert_allclose(np.asarray(rev.derivative), np.asarray(fwd.derivative), rtol=1e-9)


@pytest.mark.slow  # ~80 s: three-tangent compile + finite differences
def test_several_parameters_and_elasticities():
    s = paper_ring_system()
    names = ["pin_tangential", "mesh_damping_ratio", "input_speed"]
    sens = jg.sensitivity(s, names, outputs=["internal", "mean_based_external"])
    assert sens.derivative.shape == (2, 3)
    for j, name in enumerate(names):
        p0 = float(jg.get_parameter(s, name))
        fd = jg.finite_difference(s, name, "internal", rel_step=1e-5)  # truncation ~h^2, rounding ~1e-9
        assert sens.d("internal", name) == pytest.approx(fd, rel=1e-5), name
        assert float(sens.elasticity[0, j]) == pytest.approx(fd * p0 / float(sens.coefficients[0]), rel=1e-5)
    # Mean-based sharing is set by the pin error alone (statics): it grows with it.
    assert sens.d("mean_based_external", "pin_tangential") > 0
    assert "pin_tangential" in sens.format()


def test_unknown_names_are_rejected():
    s = jg.paper_system()
    with pytest.raises(ValueError, match=r"params: 'thickness' is invalid"):
        jg.sensitivity(s, ["thickness"])
    with pytest.raises(ValueError, match=r"outputs: 'best' is invalid"):
        jg.sensitivity(s, ["sleeve_thickness"], outputs=["best"])
    with rejects(r"mode='sideways'", "mode", "sideways"):
        jg.sensitivity(s, ["sleeve_thickness"], mode="sideways")
