"""The command line: the README's main job runs and prints real numbers."""

import json
import os
import pathlib
import re
import subprocess
import sys

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import cli


@pytest.mark.slow  # ~23-29 s: both commands' tooth tables, ring solves and figures, compiled cold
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
    # The teeth as cut: the sun's root circle from the rack, r - 1.25 m = 79.625 mm
    # (docs/validation.md N), with the profile drawn and written beside its figure.
    sun = re.search(r"^sun\s+([\d.]+)\s+([\d.]+)", out, flags=re.M)
    assert sun and float(sun.group(1)) == pytest.approx(79.625, abs=1e-3)
    assert (tmp_path / "tooth_profiles.png").stat().st_size > 10_000
    header = (tmp_path / "tooth_profiles.csv").read_text().splitlines()[0]
    assert header.startswith("sun_x_mm,sun_y_mm,sun_segment,planet_x_mm")


def test_bad_input_is_reported(capsys):
    assert cli.main(["stiffness", "--sleeve-thickness", "-3"]) == 2
    err = capsys.readouterr().err
    assert "[ring_structure] sleeve_thickness_mm = -3.0 is invalid: it must be > 0" in err
    assert len(err.strip().splitlines()) == 1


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


def test_campbell_command(tmp_path, capsys):
    # 0-3300 rpm on the paper's ring model: the tracked modes at rest are `modes`' frequencies,
    # the sun-mesh rotational mode's third-harmonic crossing (~3046 rpm) is listed, at that
    # mode's frequency (docs/validation.md J).
    import numpy as np

    import jaxgear as jg

    args = [
        "campbell",
        "--ring-model",
        "paper",
        "--out",
        str(tmp_path),
        "--points",
        "34",
        "--rpm",
        "0",
        "3300",
    ]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    rest = [float(m.group(1)) for m in re.finditer(r"^\s+\d+\s+\w+\s+([\d.]+)\s", out, flags=re.M)]
    expected = np.asarray(jg.modes(jg.paper_system(ring_model="paper")).frequencies)
    np.testing.assert_allclose(rest, expected, atol=0.06)  # printed to 0.1 Hz
    found = re.search(r"crossing: mesh x3 meets mode \d+ \(rotational, ([\d.]+) Hz, 99% mesh energy\)", out)
    assert found and float(found.group(1)) == pytest.approx(expected[-1], rel=1e-3)  # the top mode
    assert (tmp_path / "campbell.png").stat().st_size > 1000
    assert len((tmp_path / "campbell.csv").read_text().splitlines()) == 35
    assert cli.main(["campbell", "--rpm", "3000", "300"]) == 2
    assert "need 0 <= MIN < MAX" in capsys.readouterr().err
    assert cli.main(["speed", "--rpm", "0", "300"]) == 2
    assert "need 0 < MIN < MAX" in capsys.readouterr().err


@pytest.mark.slow  # the speed sweep's compiled chunk is tests/test_operating_range.py's
def test_speed_command(tmp_path, capsys):
    args = [
        "speed",
        "--ring-model",
        "paper",
        "--out",
        str(tmp_path),
        "--points",
        "8",
        "--rpm",
        "2850",
        "3250",
    ]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "resonance: mesh x3 meets mode" in out and "near resonance" in out
    rows = (tmp_path / "speed_sweep.csv").read_text().splitlines()
    assert len(rows) == 9 and rows[0].startswith("input_speed,external,internal")
    assert (tmp_path / "speed_sweep.png").stat().st_size > 1000


@pytest.mark.extended  # ~20 s: three command-line processes, one compiling into an empty user cache
def test_the_command_line_keeps_its_programs_in_the_user_cache(tmp_path):
    # The CLI turns JAX's persistent cache on in the user's cache folder (platformdirs, so
    # XDG_CACHE_HOME on Linux) and stores every program there; `--no-cache` makes no folder
    # (shown on a design the command refuses, which stops before anything compiles). That the
    # periodic solve is stored too, which needs the equinox error mode the command line sets:
    # the next test, and the extended one below on a command-line process.
    env = _fresh_cache_env(tmp_path / "xdg")
    r = subprocess.run(
        [*_CLI, "modes", "--ring-model", "paper", "--json", "--out", str(tmp_path / "a")], **_run(env)
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert any((tmp_path / "xdg" / "jaxgear" / "jax").iterdir())
    refused = ["modes", "--set", "sleeve_thickness_mm=-1", "--json", "--out", str(tmp_path / "b")]
    for xdg, flags, made in (("none", ["--no-cache"], False), ("some", [], True)):
        r = subprocess.run([*_CLI, *refused, *flags], **_run(_fresh_cache_env(tmp_path / xdg)))
        assert r.returncode == 2, r.stderr[-3000:]
        assert (tmp_path / xdg / "jaxgear").exists() == made


@pytest.mark.slow  # after the default suite, which compiles and stores this solve
def test_the_periodic_solve_is_storable(paper):
    # Under EQX_ON_ERROR=nan (the suite's, as the command line's) the periodic solve holds no
    # host callback, so JAX's persistent cache stores it (this suite's cache: tests/conftest.py).
    jg.load_sharing(paper)
    folder = pathlib.Path(jax.config.jax_compilation_cache_dir)
    assert any(p.name.startswith("jit__periodic") for p in folder.iterdir())


_CLI = [sys.executable, "-c", "import sys; from jaxgear.cli import main; sys.exit(main(sys.argv[1:]))"]


def _fresh_cache_env(xdg) -> dict:
    drop = ("JAXGEAR_NO_CACHE", "EQX_ON_ERROR", "JAX_COMPILATION_CACHE_DIR")
    env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith("JAX_PERSISTENT")}
    env["XDG_CACHE_HOME"] = str(xdg)
    return env


def _run(env) -> dict:
    return dict(env=env, capture_output=True, text=True, timeout=900)


@pytest.mark.extended  # ~60 s: a command-line process compiling a periodic solve into an empty cache
def test_the_command_line_keeps_its_solves_in_the_user_cache(tmp_path):
    # The periodic solve is stored (it held diffrax's step-grid checks as host callbacks, which
    # JAX does not store, until the command line set equinox's error mode itself).
    env = _fresh_cache_env(tmp_path / "xdg")
    r = subprocess.run(
        [*_CLI, "simulate", "--ring-model", "paper", "--json", "--out", str(tmp_path / "a")], **_run(env)
    )
    assert r.returncode == 0, r.stderr[-3000:]
    stored = {p.name.split("-")[0] for p in (tmp_path / "xdg" / "jaxgear" / "jax").iterdir()}
    assert "jit__periodic" in stored, sorted(stored)


@pytest.mark.slow  # ~20 s: the solid ring's stress and its tangent, compiled for the design loop
def test_design_command_is_the_constrained_optimiser(tmp_path, capsys):
    # The lightest sleeve (thickness free, 3-18 mm) whose peak stress under the nominal mesh
    # force stays below 30 MPa (37 MPa at 6 mm, 26 MPa at 9 mm): the stress limit is active at
    # the optimum, and the command's design is the Python API's for the same problem.
    argv = ["design", "--vary", "sleeve_thickness_mm=3:18", "--objective", "sleeve_mass"]
    argv += ["--sleeve-stress-max", "30", "--json", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    result = json.loads(capsys.readouterr().out)["design"]
    assert result["status"] == "converged"
    (limit,) = result["constraints"]
    assert limit["active"] and limit["multiplier"] > 0
    # The exact peak, at or just below the limit: the solver holds its smooth stand-in (at most
    # 2 % above the peak) at the limit to its tolerance (1e-4).
    assert 0.98 * 30e6 <= limit["value"] <= (1 + 1e-4) * 30e6
    api = jg.optimise(
        jg.paper_system(),
        variables={"sleeve_thickness": (3e-3, 18e-3)},
        objective=jg.SleeveMass(),
        constraints=[jg.Limit(jg.SleeveStress(), upper=30e6)],
    )
    assert result["values_SI"]["sleeve_thickness"] == pytest.approx(float(api.values[0]), rel=1e-9)
    assert (tmp_path / "design_history.csv").read_text().startswith("sleeve_thickness,objective,")
    # Bad input names the flag and writes nothing.
    bad_inputs = (
        ["--vary", "thickness=3:18"],
        ["--front", "2"],
        ["--objective", "best"],
        ["--objective", "sleeve_mass", "--front", "4"],
    )
    for bad in bad_inputs:
        out = tmp_path / "bad"
        assert cli.main(["design", *bad, "--out", str(out)]) == 2
        assert not out.exists()
    assert "--vary 'thickness=3:18' is invalid" in capsys.readouterr().err


def test_each_command_lists_only_the_options_it_takes(capsys):
    # `jaxgear modes --help` lists the general options alone; a design option is refused there
    # and listed by `design`.
    with pytest.raises(SystemExit) as exit_:
        cli.main(["modes", "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert "--design" in text and "--set" in text and "--json" in text
    for flag in ("--vary", "--robust", "--front", "--points", "--rpm", "--steps-per-period", "--n "):
        assert flag not in text, flag
    with pytest.raises(SystemExit) as exit_:
        cli.main(["modes", "--vary", "sleeve_thickness_mm=3:18"])
    assert exit_.value.code == 2
    assert "unrecognized arguments: --vary" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["design", "--help"])
    text = capsys.readouterr().out
    assert all(flag in text for flag in ("--vary", "--robust", "--front", "--steps-per-period"))


def test_init_writes_a_commented_design_file_that_reads_back_bit_for_bit(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    assert cli.main(["init", str(path), "--set", "sleeve_thickness_mm=9"]) == 0
    text = path.read_text()
    lines = text.splitlines()
    # Every key has its comment above it: what it is, its units or kind, its rule, its default.
    for i, line in enumerate(lines):
        if "=" in line and not line.startswith("#"):
            assert lines[i - 1].startswith("# "), line
            assert any(w in lines[i - 1] for w in ("default", "required", "derived")), lines[i - 1]
    expected = jg.paper_system(sleeve_thickness=9e-3)
    got = jg.load_design(path)
    for a, b in zip(jax.tree_util.tree_leaves(got), jax.tree_util.tree_leaves(expected), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert cli.main(["init", str(path)]) == 2  # never overwritten
    assert "is never overwritten" in capsys.readouterr().err
    assert cli.main(["init", str(tmp_path / "mine.yaml")]) == 2
    assert "named .toml" in capsys.readouterr().err
