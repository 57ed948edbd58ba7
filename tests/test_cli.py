"""The command line: the README's main job runs and prints real numbers."""

import re

import pytest

from jaxgear import cli


def test_stiffness_and_ring_commands(tmp_path, capsys):
    assert cli.main(["stiffness", "--out", str(tmp_path), "--n", "64"]) == 0
    assert cli.main(["ring", "--out", str(tmp_path), "--n", "32"]) == 0
    out = capsys.readouterr().out
    eps = re.search(r"sun–planet\s+([\d.]+)", out)
    assert eps and float(eps.group(1)) == pytest.approx(1.762, abs=1e-3)
    assert (tmp_path / "mesh_stiffness.png").stat().st_size > 1000
    assert (tmp_path / "sleeve_study.png").stat().st_size > 1000
    rows = re.findall(r"^\s+(\d+)\s+([\d.]+)\s+([\d.]+)$", out, flags=re.M)
    means = [float(r[2]) for r in rows]
    assert len(means) == 6 and means == sorted(means)


def test_bad_input_is_reported(capsys):
    assert cli.main(["stiffness", "--sleeve-thickness", "-3"]) == 2
    assert "sleeve_thickness=-0.003" in capsys.readouterr().err


@pytest.mark.slow  # ~40 s: compiles a sweep
def test_sweep_command_writes_tables(tmp_path, capsys):
    # Same settings and ring model as tests/test_sweep.py (shares its compiled chunk).
    args = [
        "sweep",
        "--ring-model",
        "paper",
        "--out",
        str(tmp_path),
        "--points",
        "8",
        "--steps-per-period",
        "64",
        "--saves-per-period",
        "8",
    ]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+0$", out, flags=re.M)
    assert len(rows) == 8
    internal = [float(r[2]) for r in rows]
    assert all(1.0 < v < 1.1 for v in internal)
    assert (tmp_path / "sweep.csv").read_text().count("\n") == 9 and (tmp_path / "sweep.npz").exists()
