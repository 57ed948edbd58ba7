"""The operating range: Campbell diagram and speed sweep, docs/validation.md J."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import jaxgear as jg  # noqa: E402
from jaxgear import plots  # noqa: E402
from jaxgear._dynamics.campbell import _quadratic_modes, phasing_excites  # noqa: E402

from helpers import assert_close, overlapping, paper_ring_system, rejects  # noqa: E402

RPM = math.pi / 30.0  # rad/s per rpm


@pytest.fixture(scope="module")
def stage():
    return paper_ring_system()


@pytest.fixture(scope="module")
def diagram(stage):
    return jg.campbell(stage, np.linspace(0.0, 2000.0, 81) * RPM)


def test_isotropic_mass_in_a_rotating_frame_whirls_at_omega_plus_minus_speed():
    # A mass m on an isotropic spring k seen from a frame turning at Omega:
    # m x'' - 2 m Omega y' + (k - m Omega^2) x = 0 (and y): frequencies |w_n -+ Omega| exactly.
    m, k, om = 2.0, 8.0e6, 300.0
    mass = np.array([m, m])
    gyro = om * np.array([[0.0, -2 * m], [2 * m, 0.0]])
    stiff = (k - m * om**2) * np.eye(2)
    f, _ = _quadratic_modes(mass, gyro, stiff)
    wn = math.sqrt(k / m)
    assert_close(f * 2 * math.pi, np.array([wn - om, wn + om]), rtol=1e-12, name="whirl frequencies")


def test_campbell_at_zero_speed_equals_modes(stage):
    c = jg.campbell(stage, [0.0])
    md = jg.modes(stage)
    assert_close(c.frequencies[0], np.asarray(md.frequencies), rtol=1e-10, atol=1e-6, name="frequencies")
    assert c.kinds == md.kinds


def test_every_frequency_solves_the_quadratic_eigenproblem(stage, diagram):
    # (-w^2 M + i w Omega G + K - Omega^2 K_Omega) phi = 0 at each tracked mode, to rounding.
    from jaxgear._dynamics.campbell import _rotating_matrices
    from jaxgear._dynamics.modes import mean_stage

    i = 60  # 1500 rpm
    m, g, k, *_ = (
        np.asarray(a) for a in _rotating_matrices(mean_stage(stage), np.asarray(diagram.carrier_speeds))
    )
    f, shapes = _quadratic_modes(m, g[i], k[i])
    w = 2 * math.pi * f
    for j in range(m.size):
        r = (-(w[j] ** 2) * np.diag(m) + 1j * w[j] * g[i] + k[i]) @ shapes[:, j]
        assert np.linalg.norm(r) <= 1e-9 * np.linalg.norm(k[i]) * np.linalg.norm(shapes[:, j])
    # Tracking: the tracked set at that speed is the sorted set.
    assert_close(np.sort(diagram.frequencies[i]), f, rtol=1e-12, name="tracked frequencies")


def test_modes_are_tracked_and_keep_their_kinds(diagram):
    # Planet symmetry holds at any carrier speed (Cooley & Parker 2012): no mode turns "mixed";
    # tracked curves are continuous (no jump over 2 % between 25 rpm steps).
    assert "mixed" not in diagram.kinds
    f = diagram.frequencies
    assert np.max(np.abs(np.diff(f, axis=0)) / f[1:]) < 0.02
    trans = [j for j, kind in enumerate(diagram.kinds) if kind == "translational"]
    assert_close(f[0, trans[0]], f[0, trans[1]], rtol=1e-9, name="a translational pair at rest")


def test_gyroscopic_split_of_a_degenerate_pair_matches_first_order_perturbation(stage):
    # A degenerate pair (phi_a, phi_b, mass-normalised, at rest) splits under Omega G by
    # Omega |phi_a^T G phi_b| to first order (the centripetal shift is second order and
    # common to both); at 100 rpm (Omega_c = 2.4 rad/s, w0 ~ 1700 rad/s) to 0.1 %.
    from jaxgear._dynamics.matrices import mass_vector, rotating_frame_matrices, stage_layout

    md = jg.modes(stage)
    c = jg.campbell(stage, [0.0, 100.0 * RPM])
    lay = stage_layout(jg.lumped_stage(stage))
    m = np.asarray(md.shapes)  # mass-normalised columns
    g = np.asarray(rotating_frame_matrices(lay, mass_vector(lay, stage.dynamics))[0])
    trans = [j for j, kind in enumerate(md.kinds) if kind == "translational"]
    for a, b in zip(trans[0::2], trans[1::2]):
        predicted = float(c.carrier_speeds[1]) * abs(m[:, a] @ g @ m[:, b]) / (2 * math.pi)
        split = abs(c.frequencies[1, a] - c.frequencies[1, b])
        assert split == pytest.approx(predicted, rel=1e-3), (a, b)
        assert 0.0 < split < 2 * float(c.carrier_speeds[1]) / (2 * math.pi)  # |g| <= 2


def test_crossings_lie_on_their_lines(stage, diagram):
    # Each crossing's speed, interpolated on the 25 rpm grid, puts the line on the mode to 0.1 %.
    crossings = [c for c in diagram.crossings() if c.harmonic <= 2]
    assert crossings
    speeds = np.array([c.speed for c in crossings])
    at = jg.campbell(stage, speeds)
    for n, c in enumerate(crossings):
        line = at.line(c.line, c.harmonic)[n]
        freq = np.sort(at.frequencies[n])
        nearest = freq[np.argmin(np.abs(freq - line))]
        assert abs(line - nearest) <= 1e-3 * nearest, c
    # The paper's stage (planets in phase, z_s/N = 16): every mesh harmonic excites rotational
    # modes only (Parker 2000).
    assert {c.kind for c in diagram.crossings() if c.excitable} == {"rotational"}


@pytest.mark.parametrize(
    "order, n, kind, expected",
    [
        (48, 3, "rotational", True),  # l = 0
        (48, 3, "translational", False),
        (25, 4, "translational", True),  # l = 1
        (27, 4, "translational", True),  # l = N - 1
        (26, 4, "planet", True),  # l = 2
        (26, 4, "rotational", False),
        (26, 4, "mixed", True),
    ],
)
def test_phasing_rule(order, n, kind, expected):
    assert phasing_excites(order, n, kind) is expected


@pytest.mark.parametrize(
    "kwargs, match, name, value",
    [
        ({"speeds": [10.0, 5.0]}, r"strictly ascending", "speeds", [10.0, 5.0]),
        ({"speeds": [-1.0]}, r"speeds=\[-1.0\].*>= 0", "speeds", [-1.0]),
        ({"speeds": [[1.0]]}, r"speeds: must be a non-empty 1-D", "speeds", [[1.0]]),
        ({"speeds": [1.0], "harmonics": 0}, r"harmonics=0.*>= 1", "harmonics", 0),
    ],
)
def test_campbell_rejects_bad_input(stage, kwargs, match, name, value):
    with rejects(match, name, value):
        jg.campbell(stage, **kwargs)


def test_speed_sweep_rejects_bad_input(stage):
    with pytest.raises(ValueError, match=r"speeds=\[0.0\].*> 0"):
        jg.speed_sweep(stage, [0.0])
    with pytest.raises(ValueError, match=r"margin=2.0"):
        jg.speed_sweep(stage, [100.0], margin=2.0)
    with pytest.raises(ValueError, match=r"lines: 'gear'"):
        jg.speed_sweep(stage, [100.0], lines=("gear",))


@pytest.fixture(scope="module")
def speed_range(stage):
    # 8 speeds (one vmapped chunk) across the third mesh harmonic's crossing with the
    # highest rotational mode (~5640 Hz, 99 % of its strain energy in the sun meshes),
    # about 3046 rpm with this stage's masses (2805 rpm with the involute-to-the-root tooth).
    return jg.speed_sweep(stage, np.linspace(2850.0, 3250.0, 8) * RPM)


@pytest.mark.slow  # a vmapped periodic compile
def test_a_speed_sweep_point_equals_load_sharing(stage, speed_range):
    assert np.all(speed_range.ok)
    i = 3
    ls = jg.load_sharing(jg.replace(stage, input_speed=speed_range.speeds[i]))
    for name in jg.SPEED_OUTPUTS:
        assert_close(speed_range.column(name)[i], float(getattr(ls, name)), rtol=1e-10, name=name)


@pytest.mark.slow  # the speed_range chunk again, twice
def test_failed_speeds_do_not_change_the_rest_of_the_sweep(stage, speed_range, tmp_path):
    # The two lowest speeds replaced by 4 and 5 rpm: there even the step rule's most, 4096
    # steps per mesh period (jaxgear/_dynamics/steps.py), is too coarse for the stiffest modes
    # (omega_max h about 3.5 and 2.8) and the orbit's state overflows. Those two rows carry STATUS.nonfinite and NaN; the other
    # six (solved in chunks of their own step count) equal the clean sweep bit for bit.
    speeds = speed_range.speeds.copy()
    speeds[:2] = [4.0 * RPM, 5.0 * RPM]
    got = jg.speed_sweep(stage, speeds)
    clean = speed_range.table
    np.testing.assert_array_equal(got.table.coefficients[2:], clean.coefficients[2:])
    np.testing.assert_array_equal(got.table.status_codes[2:], clean.status_codes[2:])
    assert list(got.table.status_codes[:2]) == [2, 2] and not got.ok[:2].any()
    assert got.table.messages[:2] == (jg.STATUS[jg.STATUS.nonfinite],) * 2
    assert np.all(np.isnan(got.table.coefficients[:2]))
    np.testing.assert_array_equal(got.speeds, speeds)  # the user's speeds kept
    # Its figure marks the failed speeds (not left out), labels each resonance in the range
    # once, and no text lies over another.
    fig = plots.plot_speed_sweep(got, title="Speed sweep")
    top = fig.axes[0]
    crosses = [line for line in top.get_lines() if line.get_label().startswith("solve failed")]
    assert len(crosses) == 1
    np.testing.assert_allclose(crosses[0].get_xdata(), [4.0, 5.0], rtol=1e-12)
    lo, hi = 4.0, float(speeds[-1] / RPM)
    assert len(top.texts) == len([r for r in got.resonances if lo <= r.speed_rpm <= hi])
    assert overlapping(fig) == []
    fig.savefig(tmp_path / "speed_sweep.png")
    plt.close("all")


@pytest.mark.slow
def test_a_flagged_resonance_is_a_peak(speed_range):
    # The one resonance flagged in the range (3046 rpm); the external (sun-mesh) coefficient
    # and the external dynamic factor take their maxima inside the range, at speeds the sweep
    # flags near that resonance (its 5 % margin), and the coefficient's peak stands above
    # both ends. (The response is past the linear contact model there: a dynamic factor of
    # 2.3-2.5 means tensile mesh forces, so the max-based coefficient spikes where the sun
    # meshes' total force nears zero, at 3136 rpm on this grid, 1.6 steps from the crossing;
    # docs/validation.md J. With the involute-to-the-root tooth the crossing was at 2805 rpm
    # and both maxima lay within two grid steps of it.)
    (res,) = speed_range.resonances
    assert (res.line, res.harmonic, res.kind) == ("mesh", 3, "rotational") and res.mesh_energy > 0.9
    speeds, near = speed_range.speeds, speed_range.near_resonance
    assert abs(speeds - res.speed).min() <= speeds[1] - speeds[0]  # the crossing is inside the grid
    ext = speed_range.column("external")
    assert near[int(np.argmax(ext))]
    assert np.max(ext) - 1 > 3 * max(ext[0] - 1, ext[-1] - 1)
    k_v = speed_range.column("dynamic_factor_external")
    j = int(np.argmax(k_v))
    assert 0 < j < speeds.size - 1 and near[j] and k_v[j] > max(k_v[0], k_v[-1])
    assert "resonance: mesh x3" in speed_range.format()
