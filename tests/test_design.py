"""optax design optimisation and calibration."""

import json

import numpy as np
import pytest

import jaxgear as jg
from jaxgear import cli

from helpers import paper_ring_system

SETTINGS = dict(
    method=jg.Periodic(steps_per_period=64, saves_per_period=8)
)  # the same objective for optimiser and sweep


@pytest.mark.slow  # ~100 s on 2 cores: 25 forward-mode steps + a 31-point sweep
def test_optimiser_matches_brute_force_sweep():
    # The most flexible sleeve whose ring-planet mesh stiffness stays above a
    # limit: the limit is the stiffness at t = 10.3 mm, between sweep points.
    s = paper_ring_system()
    k_min = float(jg.ring_mesh_stiffness(s, "sleeve_thickness", 10.3e-3))
    bounds = (3e-3, 18e-3)
    res = jg.optimise(s, bounds=bounds, min_stiffness=k_min, steps=25, **SETTINGS)
    grid = np.linspace(*bounds, 31)  # 0.5 mm resolution
    table = jg.sweep(
        s, {"sleeve_thickness": grid}, chunk_size=8, **SETTINGS
    )  # shares test_sweep.py's compile
    k = np.array([float(jg.ring_mesh_stiffness(s, "sleeve_thickness", t)) for t in grid])
    feasible = k >= k_min
    best = grid[feasible][np.argmin(table.column("internal")[feasible])]
    assert abs(res.value - best) <= grid[1] - grid[0]
    assert bounds[0] <= res.value <= bounds[1] and np.all(
        (res.history_value >= bounds[0]) & (res.history_value <= bounds[1])
    )
    assert res.violation < 1e-3  # penalty 100 on the squared relative violation
    assert bool(res.status == jg.STATUS.successful)
    # The objective at the optimum is the swept coefficient there (same settings).
    ref = jg.load_sharing(jg.replace(s, sleeve_thickness=res.value), **SETTINGS)
    assert res.objective == pytest.approx(float(ref.internal), rel=1e-10)


@pytest.mark.slow  # ~25 s: L-BFGS iterations with forward-mode gradients (one compiled solve)
def test_calibration_recovers_a_known_error(monkeypatch):
    # Synthetic targets from a known pin-hole error of 45 um; start at 20 um.
    from jaxgear._design import design

    s = paper_ring_system()
    truth = jg.replace(s, pin_tangential=45e-6)
    ls = jg.load_sharing(truth, **SETTINGS)
    targets = {"external": float(ls.external), "internal": float(ls.internal)}
    traced = []
    real = design._misfit
    monkeypatch.setattr(design, "_misfit", lambda *a: traced.append(1) or real(*a))
    cal = jg.calibrate(s, targets, ["pin_tangential"], initial=[20e-6], **SETTINGS)
    assert bool(cal.status == jg.STATUS.successful)
    assert cal.values[0] == pytest.approx(45e-6, rel=1e-4)
    assert cal.residual < 1e-6
    # One compiled solve for the whole fit: the line search's trials call the program of the
    # value and gradient (optax's own search traced a second, value-only solve).
    assert len(traced) == 1


@pytest.mark.slow  # after the optimiser test: its compiled step (same ring, settings and limit), in this process
def test_optimise_command(tmp_path, capsys):
    common = ["--ring-model", "paper", "--steps-per-period", "64", "--saves-per-period", "8"]
    args = [
        "optimise",
        *common,
        "--min-stiffness-at",
        "10.3",
        "--steps",
        "3",
        "--json",
        "--out",
        str(tmp_path),
    ]
    assert cli.main(args) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)["optimise"]
    # Three steps cannot settle: the report says so and never calls the iterate an optimum.
    assert result["converged"] is False and "NOT converged" in captured.err
    assert "optimum t" not in captured.err
    assert len(result["history_sleeve_thickness_mm"]) == 3
    assert all(3.0 <= t <= 18.0 for t in result["history_sleeve_thickness_mm"])
    # The command is jg.optimise with the limit of a 10.3 mm sleeve (the same compiled step).
    s = jg.paper_system(ring_model="paper")
    k_min = float(jg.ring_mesh_stiffness(s, "sleeve_thickness", 10.3e-3))
    res = jg.optimise(s, bounds=(3e-3, 18e-3), min_stiffness=k_min, steps=3, **SETTINGS)
    assert result["min_stiffness_N_per_m"] == pytest.approx(k_min, rel=1e-12)
    assert result["sleeve_thickness_mm"] == pytest.approx(res.value * 1e3, rel=1e-12)
    assert result["internal"] == pytest.approx(res.objective, rel=1e-12)
    np.testing.assert_allclose(result["history_objective"], res.history_objective, rtol=1e-12)
    assert len((tmp_path / "optimise_history.csv").read_text().splitlines()) == 4


def test_design_inputs_are_checked():
    s = paper_ring_system()
    with pytest.raises(ValueError, match=r"bounds=.*upper bound must exceed"):
        jg.optimise(s, bounds=(9e-3, 6e-3))
    with pytest.raises(ValueError, match=r"sleeve_thickness=-0.001 is invalid"):
        jg.optimise(s, bounds=(-1e-3, 6e-3))
    with pytest.raises(ValueError, match=r"min_stiffness=-1"):
        jg.optimise(s, min_stiffness=-1.0)
    with pytest.raises(ValueError, match=r"initial=0.02 is invalid"):
        jg.optimise(s, initial=0.02)
    with pytest.raises(ValueError, match=r"initial has shape"):
        jg.calibrate(s, {"internal": 1.07}, ["pin_tangential"], initial=[1e-5, 2e-5])
