"""Tolerance studies: Monte Carlo load sharing and the robust (quantile) objective."""

import json

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import cli
from jaxgear._dynamics.simulate import solve_options
from jaxgear._studies.tolerance import _settings, draw_tolerances, evaluate_draws, harrell_davis

from helpers import assert_close, paper_ring_system, rejects

# Lighter than the defaults (same for every path here): the study's statistics, not the orbit's
# last digits, are under test.
SETTINGS = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))
TOLERANCES = (
    jg.Tolerance.uniform("pin_tangential", 20e-6),
    jg.Tolerance.uniform("ring_mesh_error", 2e-6),
    jg.Tolerance.normal("tooth_thickness_error", 5e-6),
)


@pytest.fixture(scope="module")
def system():
    return paper_ring_system()


@pytest.mark.slow  # shares its compiled chunk (64 samples) with the tests below
def test_zero_tolerances_give_the_deterministic_coefficients(system):
    key = jax.random.key(0)
    zero = [jg.Tolerance.uniform(t.field, 0.0) for t in TOLERANCES]
    study = jg.tolerance_study(system, zero, 64, key, chunk_size=64, **SETTINGS)
    ref = jg.load_sharing(system, **SETTINGS)
    assert study.n_ok == 64
    for i, name in enumerate(study.outputs):
        assert_close(study.samples[:, i], np.full(64, float(getattr(ref, name))), atol=1e-12, name=name)
        assert study.std[i] < 1e-12


@pytest.fixture(scope="module")
def study(system):
    return jg.tolerance_study(system, TOLERANCES, 256, jax.random.key(10), chunk_size=64, **SETTINGS)


@pytest.mark.slow
def test_same_key_same_numbers(system):
    # The same key twice: the same numbers; another key: others.
    a = jg.tolerance_study(system, TOLERANCES, 64, jax.random.key(10), chunk_size=64, **SETTINGS)
    b = jg.tolerance_study(system, TOLERANCES, 64, jax.random.key(10), chunk_size=64, **SETTINGS)
    np.testing.assert_array_equal(a.samples, b.samples)
    c = jg.tolerance_study(system, TOLERANCES, 64, jax.random.key(11), chunk_size=64, **SETTINGS)
    assert not np.allclose(a.samples, c.samples)  # another key, other numbers
    # Every draw within its distribution's support (uniform) and every amplitude >= 0.
    assert np.all(np.abs(a.drawn["pin_tangential"] - np.asarray(system.errors.pin_tangential)) <= 20e-6)
    assert np.all(a.drawn["ring_mesh_error"] >= 0) and a.drawn["ring_mesh_error"].shape == (64, 3, 1)
    assert np.all(a.samples >= 1.0) and a.n_ok == 64
    assert "p95" in a.summary().splitlines()[0]


def test_draws_follow_their_distributions(system):
    # No solve: the sampled fields themselves (10 000 draws).
    tol = (jg.Tolerance.uniform("pin_radial", 10e-6), jg.Tolerance.normal("tooth_thickness_error", 4e-6))
    drawn = draw_tolerances(system, tol, 10_000, jax.random.key(1))
    pin, thick = np.asarray(drawn["pin_radial"]), np.asarray(drawn["tooth_thickness_error"])
    assert pin.shape == thick.shape == (10_000, 3)
    assert np.all(np.abs(pin) <= 10e-6) and abs(pin.std() / (10e-6 / np.sqrt(3)) - 1) < 0.02
    assert abs(thick.std() / 4e-6 - 1) < 0.02 and abs(thick.mean()) < 4e-6 * 0.02


@pytest.mark.parametrize(
    "make, match, name, value",
    [
        (
            lambda: jg.Tolerance.uniform("pin_error", 1e-6),
            r"field='pin_error' is invalid: it must be an ErrorModel field",
            "field",
            "pin_error",
        ),
        (
            lambda: jg.Tolerance.normal("pin_radial", -1e-6),
            r"width=-1e-06 is invalid: it must be finite and >= 0",
            "width",
            -1e-6,
        ),
        (
            lambda: jg.Tolerance("pin_radial", "triangular", 1e-6),
            r"distribution='triangular' is invalid",
            "distribution",
            "triangular",
        ),
    ],
)
def test_bad_tolerances_are_rejected(make, match, name, value):
    with rejects(match, name, value):
        make()


def test_bad_study_input_is_rejected(system):
    key = jax.random.key(0)
    with rejects(r"n_samples=0 is invalid: it must be >= 1", "n_samples", 0):
        jg.tolerance_study(system, TOLERANCES, 0, key)
    with pytest.raises(ValueError, match=r"each field at most once"):
        jg.tolerance_study(system, TOLERANCES + TOLERANCES[:1], 4, key)
    with pytest.raises(ValueError, match=r"q=1.5 is invalid: it must be in \(0, 1\)"):
        jg.robust_coefficient(system, TOLERANCES, 4, key, q=1.5)


@pytest.mark.slow  # this file's 64-sample chunk, twice
def test_failed_samples_do_not_change_the_rest_of_the_study(system):
    # 64 draws, then the same draws with three made non-finite (a NaN pin error, an infinite
    # ring-mesh error, a NaN tooth thickness) at three places in the chunk: those three
    # samples carry STATUS.nonfinite and NaN, the other 61 equal the clean ones bit for bit.
    draws = draw_tolerances(system, TOLERANCES, 64, jax.random.key(10))
    options = _settings(system, TOLERANCES, solve_options(SETTINGS["method"], None, False, system))
    outputs = ("external", "internal")
    clean, clean_codes = evaluate_draws(system, draws, outputs, options, 64)
    bad = {k: np.array(v) for k, v in draws.items()}
    bad["pin_tangential"][3, 1] = np.nan
    bad["ring_mesh_error"][30, 2, 0] = np.inf
    bad["tooth_thickness_error"][63, 0] = np.nan
    got, codes = evaluate_draws(system, bad, outputs, options, 64)
    hit = [3, 30, 63]
    rest = np.setdiff1d(np.arange(64), hit)
    assert np.all(clean_codes == 0)
    np.testing.assert_array_equal(got[rest], clean[rest])
    np.testing.assert_array_equal(codes[rest], clean_codes[rest])
    assert list(codes[hit]) == [2, 2, 2] and np.all(np.isnan(got[hit]))


@pytest.mark.slow  # ~10 s: 256 periodic solves in chunks of 64
def test_standard_error_falls_as_one_over_root_n(study):
    # The first 64 and all 256 draws of one study (nested samples): a quarter of the standard
    # error from four times the draws (each sample deviation within ~9 % at 64 draws: the
    # ratio within 30 % is over three of its standard deviations).
    assert study.n_ok == 256
    assert_close(study.standard_error, study.samples.std(axis=0, ddof=1) / 16.0, rtol=1e-12, name="s.e.")
    se = np.array([study.samples[:n].std(axis=0, ddof=1) / np.sqrt(n) for n in (64, 256)])
    ratio = se[0] / se[1]
    assert np.all(np.abs(ratio / 2.0 - 1) < 0.3), ratio


@pytest.mark.slow  # ~40 s: forward mode through 64 vmapped periodic solves
def test_robust_quantile_gradient_matches_finite_differences(system):
    # d p95(internal)/dt with common random numbers (the same key at every t); the
    # differences from tolerance_study's samples (its compiled chunk is the test above's).
    key, n = jax.random.key(5), 64

    def p95(t):
        s = jg.replace(system, sleeve_thickness=t)
        return jg.robust_coefficient(
            s,
            TOLERANCES,
            n,
            key,
            chunk_size=64,
            method=jg.Periodic(steps_per_period=64, saves_per_period=8, adjoint="forward"),
        )

    def p95_from_study(t):
        study = jg.tolerance_study(
            jg.replace(system, sleeve_thickness=t),
            TOLERANCES,
            n,
            key,
            chunk_size=64,
            **SETTINGS,
        )  # the default outputs: the same compiled chunk as the tests above
        internal = study.samples[:, study.outputs.index("internal")]
        return float(harrell_davis(jax.numpy.asarray(internal), 0.95))

    t0, h = 6e-3, 6e-7
    grad = float(jax.jacfwd(p95)(t0))
    fd = (p95_from_study(t0 + h) - p95_from_study(t0 - h)) / (2 * h)
    assert grad == pytest.approx(fd, rel=1e-4)


@pytest.mark.slow  # one 64-sample chunk: this file's compiled study, in this process
def test_tolerance_command_equals_the_study(tmp_path, capsys):
    args = [
        "tolerance",
        "--ring-model",
        "paper",
        "--steps-per-period",
        "64",
        "--saves-per-period",
        "8",
        "--tolerance",
        "pin_tangential_um=uniform:20",
        "--tolerance",
        "ring_mesh_error_um=uniform:2",
        "--tolerance",
        "tooth_thickness_error_um=normal:5",
        "--samples",
        "64",
        "--seed",
        "3",
        "--json",
        "--out",
        str(tmp_path),
    ]
    assert cli.main(args) == 0
    result = json.loads(capsys.readouterr().out)["tolerance"]
    tolerances = [
        jg.Tolerance.uniform("pin_tangential", 20e-6),
        jg.Tolerance.uniform("ring_mesh_error", 2e-6),
        jg.Tolerance.normal("tooth_thickness_error", 5e-6),
    ]
    study = jg.tolerance_study(
        jg.paper_system(ring_model="paper"),
        tolerances,
        64,
        jax.random.key(3),
        method=jg.Periodic(steps_per_period=64, saves_per_period=8),
    )
    np.testing.assert_allclose(result["p95"], study.p95, rtol=1e-12)
    np.testing.assert_allclose(result["mean"], study.mean, rtol=1e-12)
    assert result["n_ok"] == 64
    assert cli.main(["tolerance", "--tolerance", "pin_tangential_mm=uniform:0.02"]) == 2
    assert "must be FIELD_UNIT=DIST:WIDTH" in capsys.readouterr().err
