"""The design optimiser on its one-variable case, and calibration (optimistix least squares)."""

import json

import numpy as np
import pytest

import jaxgear as jg
from jaxgear import cli

from helpers import paper_ring_system

SETTINGS = dict(
    method=jg.Periodic(steps_per_period=64, saves_per_period=8)
)  # the same objective for optimiser and sweep


@pytest.mark.slow  # ~30 s on 2 cores: four starts of forward-mode design solves + a 31-point sweep
def test_optimiser_matches_brute_force_sweep():
    # The most flexible sleeve whose ring-planet mesh stiffness stays above a limit (the
    # defaults: the sleeve thickness, the internal coefficient): the limit is the stiffness
    # at t = 10.3 mm, between sweep points. The coefficient is not convex in t (the grid has
    # local minima at 9 and 14 mm, ripples of 1e-3; from the preset's 6 mm alone the solve
    # stops at the one near 13.3 mm), so it is solved from four starts, as a user would.
    s = paper_ring_system()
    k_min = float(jg.ring_mesh_stiffness(jg.replace(s, sleeve_thickness=10.3e-3)))
    bounds = (3e-3, 18e-3)
    limit = jg.Limit(jg.RingMeshStiffness(), lower=k_min)
    res = jg.optimise(s, {"sleeve_thickness": bounds}, constraints=[limit], starts=4, **SETTINGS)
    grid = np.linspace(*bounds, 31)  # 0.5 mm resolution
    table = jg.sweep(
        s, {"sleeve_thickness": grid}, chunk_size=8, **SETTINGS
    )  # shares test_sweep.py's compile
    k = np.array([float(jg.ring_mesh_stiffness(jg.replace(s, sleeve_thickness=t))) for t in grid])
    feasible = k >= k_min
    best = grid[feasible][np.argmin(table.column("internal")[feasible])]
    assert abs(res.values[0] - best) <= grid[1] - grid[0]
    assert bounds[0] <= res.values[0] <= bounds[1] and np.all(
        (res.history[:, 0] >= bounds[0]) & (res.history[:, 0] <= bounds[1])
    )
    assert res.violation < 1e-3
    assert res.converged, res.message
    # The objective at the optimum is the swept coefficient there (same settings).
    ref = jg.load_sharing(jg.replace(s, sleeve_thickness=res.values[0]), **SETTINGS)
    assert res.objective == pytest.approx(float(ref.internal), rel=1e-10)


@pytest.mark.slow  # ~40 s: Levenberg-Marquardt with forward-mode Jacobians, one compiled fit
def test_calibration_recovers_a_known_error():
    # Synthetic targets from a known pin-hole error of 45 um; start at 20 um.
    s = paper_ring_system()
    truth = jg.replace(s, pin_tangential=45e-6)
    ls = jg.load_sharing(truth, **SETTINGS)
    targets = {"external": float(ls.external), "internal": float(ls.internal)}
    cal = jg.calibrate(s, targets, ["pin_tangential"], initial=[20e-6], **SETTINGS)
    assert bool(cal.status == jg.STATUS.successful) and cal.converged
    assert cal.values[0] == pytest.approx(45e-6, rel=1e-4)
    assert cal.residual < 1e-6
    # The coefficients reported are those of the fitted value.
    fitted = jg.load_sharing(jg.replace(s, pin_tangential=float(cal.values[0])), **SETTINGS)
    np.testing.assert_allclose(cal.coefficients, [fitted.external, fitted.internal], rtol=1e-10)


@pytest.mark.slow  # after the optimiser test: its compiled four-start program (same ring, settings, limit)
def test_optimise_command(tmp_path, capsys):
    common = ["--ring-model", "paper", "--steps-per-period", "64", "--saves-per-period", "8"]
    args = [
        "optimise",
        *common,
        "--min-stiffness-at",
        "10.3",
        "--max-evaluations",
        "3",
        "--json",
        "--out",
        str(tmp_path),
    ]
    assert cli.main(args) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)["optimise"]
    # Three evaluations cannot settle: the report says so and never calls the iterate an optimum.
    assert result["converged"] is False and result["status"] == "max_iterations"
    assert "NOT converged" in captured.err and "optimum t" not in captured.err
    assert len(result["history_sleeve_thickness_mm"]) == 3
    assert all(3.0 <= t <= 18.0 for t in result["history_sleeve_thickness_mm"])
    # The command is jg.optimise from four starts with the limit of a 10.3 mm sleeve.
    s = jg.paper_system(ring_model="paper")
    k_min = float(jg.ring_mesh_stiffness(jg.replace(s, sleeve_thickness=10.3e-3)))
    limit = jg.Limit(jg.RingMeshStiffness(), lower=k_min)
    variables = {"sleeve_thickness": (3e-3, 18e-3)}
    res = jg.optimise(s, variables, constraints=[limit], max_evaluations=3, starts=4, **SETTINGS)
    assert result["min_stiffness_N_per_m"] == pytest.approx(k_min, rel=1e-12)
    assert result["sleeve_thickness_mm"] == pytest.approx(res.values[0] * 1e3, rel=1e-12)
    assert result["internal"] == pytest.approx(res.objective, rel=1e-12)
    np.testing.assert_allclose(result["history_objective"], res.history[:, 1], rtol=1e-12)
    assert len((tmp_path / "optimise_history.csv").read_text().splitlines()) == 4


def test_design_inputs_are_checked():
    s = paper_ring_system()
    with pytest.raises(ValueError, match=r"variables\['sleeve_thickness'\]=.*upper bound must exceed"):
        jg.optimise(s, {"sleeve_thickness": (9e-3, 6e-3)})
    with pytest.raises(ValueError, match=r"sleeve_thickness=-0.001 is invalid"):
        jg.optimise(s, {"sleeve_thickness": (-1e-3, 6e-3)})
    with pytest.raises(ValueError, match=r"lower=-1.0 is invalid"):
        jg.optimise(s, constraints=[jg.Limit(jg.RingMeshStiffness(), lower=-1.0)])
    with pytest.raises(ValueError, match=r"initial\['sleeve_thickness'\]=0.02 is invalid"):
        jg.optimise(s, initial={"sleeve_thickness": 0.02})
    with pytest.raises(ValueError, match=r"initial has shape"):
        jg.calibrate(s, {"internal": 1.07}, ["pin_tangential"], initial=[1e-5, 2e-5])
    with pytest.raises(ValueError, match=r"max_iterations=0 is invalid"):
        jg.calibrate(s, {"internal": 1.07}, ["pin_tangential"], max_iterations=0)
