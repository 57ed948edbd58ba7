"""The figures read back: their size, the artists they name, and no text over other text."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import jaxgear as jg  # noqa: E402
from jaxgear import plots  # noqa: E402

from helpers import overlapping  # noqa: E402


@pytest.fixture(scope="module")
def shared(paper):
    return jg.load_sharing(paper)


def test_the_load_sharing_figure_reads_at_a_glance(shared, tmp_path):
    fig = plots.plot_load_sharing(shared, title="Load sharing: the paper's stage")
    n = shared.per_planet_external.shape[0]
    assert fig._suptitle.get_text() == "Load sharing: the paper's stage"
    traces, bars = fig.axes[0], fig.axes[1]
    labels = [line.get_label() for line in traces.get_lines()][:n]
    assert [label.split(" (")[0] for label in labels] == [f"planet {k + 1}" for k in range(n)]
    assert labels[2] == "planet 3 (≈ planet 2)"  # the error is on planet 1 alone: 2 and 3 nearly coincide
    assert len({line.get_linestyle() for line in traces.get_lines()[:n]}) == n  # told apart by style
    assert len(bars.patches) == 2 * n  # mean and peak per planet
    assert "$b_n$" in traces.get_ylabel() and "mesh period" in fig.axes[2].get_xlabel()
    # Two mesh periods shown, not the whole window: a cycle can be read.
    t = traces.get_lines()[0].get_xdata()
    ts = np.asarray(shared.simulation.ts)
    period_ms = 1e3 * float(np.ptp(shared.simulation.time) / np.ptp(ts))
    assert t[-1] - t[0] == pytest.approx(2 * period_ms, rel=0.05)
    # The peak bars are the per-planet max-based coefficients.
    peaks = [p.get_y() + p.get_height() for p in bars.patches[n:]]
    np.testing.assert_allclose(peaks, np.asarray(shared.per_planet_external), rtol=1e-9)
    assert overlapping(fig) == []
    path = plots.save(fig, tmp_path / "load_sharing.png")
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (round(5.4 * 130), round(9 * 130))
    plt.close("all")


def test_the_campbell_figure_colours_each_harmonic_and_marks_the_printed_crossings(paper):
    diagram = jg.campbell(paper, np.linspace(0.0, 3300.0, 34) * np.pi / 30.0)
    ax = plots.plot_campbell(diagram, min_mesh_energy=0.1, title="Campbell diagram")
    labels = [line.get_label() for line in ax.get_lines()]
    harmonic_lines = [line for line in ax.get_lines() if "mesh frequency" in line.get_label()]
    assert len(harmonic_lines) == diagram.harmonics
    assert len({line.get_color() for line in harmonic_lines}) == diagram.harmonics  # one colour each
    printed = [c for c in diagram.crossings() if c.excitable and c.mesh_energy >= 0.1]
    annotations = [t.get_text() for t in ax.texts]
    assert sorted(annotations) == sorted(f"{c.speed_rpm:.0f} rpm" for c in printed)
    assert any(label.startswith("resonance") for label in labels)
    # The frequency axis ends above the highest drawn line and crossing, not at the top mode.
    top = max(float(np.max(diagram.line("mesh", h))) for h in range(1, diagram.harmonics + 1))
    assert ax.get_ylim()[1] == pytest.approx(1.15 * max(top, max(c.frequency for c in printed)))
    assert overlapping(ax.figure) == []
    plt.close("all")


def test_fig7_is_scaled_once(paper):
    # The axis is in 10^9 N/m: its tick labels are plain numbers, with no power of ten again.
    study = jg.sleeve_study(paper, n=64)
    ax = plots.plot_sleeve_study(study)
    ax.figure.canvas.draw()
    ticks = [label.get_text() for label in ax.get_yticklabels() if label.get_text()]
    assert ticks and all(float(t) > 0 for t in ticks), ticks  # "0.2", not "$2\\times10^{-1}$"
    assert "10⁹ N/m" in ax.get_ylabel()
    assert overlapping(ax.figure) == []
    plt.close("all")
