"""Design files: exact round trips, the example files, overrides, and a corpus of malformed files."""

import json
import math
import pathlib

import jax
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxgear as jg
from jaxgear import cli
from jaxgear._io import read, tables, units
from jaxgear.cli import _run as cli_run
from jaxgear.cli._common import SolveFailed

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


def assert_same_leaves(a, b):
    """Same tree structure (static fields included) and bit-identical leaves."""
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    assert ta == tb
    for x, y in zip(la, lb):
        x, y = np.asarray(x), np.asarray(y)
        assert x.shape == y.shape and x.dtype == y.dtype
        assert x.tobytes() == y.tobytes(), (x, y)


@pytest.mark.parametrize(
    "name, preset", [("paper.toml", jg.paper_system), ("lin_parker_1999.toml", jg.lin_parker_1999)]
)
def test_example_files_are_the_presets_bit_for_bit(name, preset):
    # Anchor: the presets (docs/validation.md A for Lin & Parker; Table I + PAPER_ASSUMPTIONS).
    path = EXAMPLES / name
    system = jg.load_design(path)
    assert_same_leaves(system, preset())
    # save_design(load_design(f)) is byte-identical to the (normalised) file.
    meta = read.parse_design(path.read_text())["design"]
    text = jg.design_to_toml(system, name=meta["name"], source=meta["source"])
    assert text == path.read_text()


def _unusual_system():
    # Values that need care: an angle with no exact decimal in degrees, a speed with none in rpm,
    # per-planet and per-harmonic error tables, a negative zero, tiny and huge numbers.
    base = jg.paper_system(
        pressure_angle=0.36003001500750376,  # no decimal in degrees reads back to it
        input_speed=107.3536768384192,  # none in rpm either
        sleeve_thickness=7.123456789e-3,
        ring_model="paper",
    )
    errors = jg.ErrorModel(
        np.array([[2e-6, 0.5e-6], [1e-6, 0.0], [3.3e-6, 1e-7]]),
        1.5e-6,
        np.array([[0.1, -0.2]]),
        0.3,
        np.array([-0.0, 1e-300, 5e-6]),
        np.array([20e-6, 0.0, -7.77e-6]),
        sun_eccentricity=1e-6,
        planet_eccentricity=np.array([1e-6, 2e-6, 0.0]),
        tooth_thickness_error=-3e-6,
    )
    s = jg.replace(base, planet_bearing_stiffness=1.2345678901234567e8, youngs_modulus=2.1e11)
    return jg.PlanetarySystem(s.gears, s.material, s.ring_structure, s.dynamics, s.operating, errors)


def test_round_trip_is_exact_for_awkward_values(tmp_path):
    system = _unusual_system()
    path = jg.save_design(system, tmp_path / "d.toml", name="awkward")
    text = path.read_text()
    assert "pressure_angle_rad" in text and "input_speed_rad_per_s" in text  # no exact degree/rpm form
    assert "pin_radial_um = [" in text and "sun_mesh_error_um = [" in text
    loaded = jg.load_design(path)
    assert_same_leaves(loaded, system)
    assert np.signbit(np.asarray(loaded.errors.pin_radial)[0])  # -0.0 kept
    assert jg.design_to_toml(loaded, name="awkward") == text


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(allow_nan=False, allow_infinity=False, width=64),
    unit=st.sampled_from(
        [(q, u) for q, units in units.UNITS.items() for u in units]  # every unit of every quantity
    ),
)
def test_every_float_reads_back_exactly_in_a_power_of_ten_unit(x, unit):
    quantity, name = unit
    conv = units.UNITS[quantity][name]
    d = units.exact_decimal(x, conv)
    if conv[0] == "shift":
        assert d is not None
    if d is not None:  # degrees and rpm: only when one exists, and then exactly
        back = units.to_si(d, conv)
        assert back == x and math.copysign(1.0, back) == math.copysign(1.0, x)


@settings(max_examples=10, deadline=None)
@given(
    t=st.floats(3e-3, 18e-3),
    speed=st.floats(50.0, 400.0),
    pin=st.floats(-50e-6, 50e-6),
    damping=st.floats(0.0, 0.2),
)
def test_random_designs_round_trip(t, speed, pin, damping):
    system = jg.replace(
        jg.paper_system(),
        sleeve_thickness=t,
        input_speed=speed,
        pin_tangential=pin,
        mesh_damping_ratio=damping,
    )
    assert_same_leaves(read.design_from_document(read.parse_design(jg.design_to_toml(system))), system)


def test_inertias_of_table_one_give_the_presets_rotational_masses(tmp_path):
    # Anchor: the paper's Table I gives polar inertias (kg m^2): sun 0.056, planet 0.063, carrier
    # 0.392; a design file may give them instead of I/r^2, converted with the gear's own base
    # radius (the carrier's: the centre distance), as the preset does.
    text = (EXAMPLES / "paper.toml").read_text()
    for old, new in (
        ("rotational_mass_kg = 8.987891519299952", "inertia_kg_m2 = 0.056"),
        ("rotational_mass_kg = 7.170395450300239", "inertia_kg_m2 = 0.063"),
        ("rotational_mass_kg = 11.609977324263035", "inertia_kg_m2 = 0.392"),
    ):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "inertias.toml"
    path.write_text(text)
    assert_same_leaves(jg.load_design(path), jg.paper_system())


def test_overrides_change_exactly_their_input():
    base = jg.paper_system()
    assert_same_leaves(
        jg.override_design(base, {"sleeve_thickness_mm": "9"}), jg.replace(base, sleeve_thickness=9e-3)
    )
    # Another unit of the same key replaces the file's key.
    assert_same_leaves(
        jg.override_design(base, {"sleeve_thickness_m": "0.009"}), jg.replace(base, sleeve_thickness=9e-3)
    )
    # A gear key found in [sun], [planet] and [ring] sets all three (they must share it).
    wide = jg.override_design(base, {"face_width_mm": "60"})
    assert_same_leaves(wide, jg.replace(base, face_width=60e-3))
    one = jg.override_design(base, {"sun.mass_kg": "10", "ring_structure.model": '"paper"'})
    assert float(one.dynamics.sun.mass) == 10.0 and one.ring_structure.model == jg.PaperRingModel()
    assert float(one.dynamics.planet.mass) == float(base.dynamics.planet.mass)
    errs = jg.override_design(base, {"pin_tangential_um": "[10, -5, 0]"})
    np.testing.assert_array_equal(np.asarray(errs.errors.pin_tangential), [10e-6, -5e-6, 0.0])
    with pytest.raises(jg.DesignFileError, match=r"mass_kg: ambiguous key, found in .*sun\.mass_kg or"):
        jg.override_design(base, {"mass_kg": "1"})
    with pytest.raises(
        jg.DesignFileError, match=r"sleeve_thickness_in has an invalid unit: .*sleeve_thickness_mm"
    ):
        jg.override_design(base, {"sleeve_thickness_in": "1"})
    with pytest.raises(
        jg.DesignFileError, match=r"\[ring_structure\] sleeve_thickness_mm = -9 is invalid: it must be > 0"
    ):
        jg.override_design(base, {"sleeve_thickness_mm": "-9"})


def _corpus():
    good = (EXAMPLES / "paper.toml").read_text()
    corpus = {
        "unknown_key": (
            good.replace("mass_kg = 9.503", "mass_kg = 9.503\nmas_kg = 1.0"),
            "[sun] mas_kg is an unknown key",
        ),
        "missing_key": (good.replace("module_mm = 3.5\n", "", 1), "[sun] module_mm is missing"),
        "bad_unit": (
            good.replace("face_width_mm = 88.0", "face_width_in = 3.46", 1),
            "[sun] face_width_in has an invalid unit",
        ),
        "negative_mass": (
            good.replace("mass_kg = 8.835", "mass_kg = -8.835"),
            "[planet] mass_kg = -8.835 is invalid: it must be > 0",
        ),
        "non_numeric": (
            good.replace("sleeve_thickness_mm = 6.0", 'sleeve_thickness_mm = "six"'),
            "[ring_structure] sleeve_thickness_mm = 'six' is invalid: it must be a number",
        ),
        "truncated": (good[: good.index("[ring_structure]") + 9], "not valid TOML"),
        "not_integer": (
            good.replace("n_teeth = 48", "n_teeth = 48.5"),
            "[sun] n_teeth = 48.5 is invalid: it must be an integer",
        ),
        "not_finite": (
            good.replace("input_torque_Nm = 3000.0", "input_torque_Nm = nan"),
            "[operating] input_torque_Nm = nan is invalid: it must be finite",
        ),
        "twice": (
            good.replace("sleeve_height_mm = 66.0", "sleeve_height_mm = 66.0\nsleeve_height_m = 0.066"),
            "sleeve_height_m is invalid: sleeve_height is already given as sleeve_height_mm",
        ),
        "unknown_section": (good + "\n[gearbox]\nx = 1\n", "[gearbox] is an unknown section"),
        "bad_kind": (
            good.replace('kind = "planetary"', 'kind = "helical"'),
            "[design] kind = 'helical' is invalid",
        ),
        "future_format": (good.replace("format = 1", "format = 2"), "[design] format = 2 is invalid"),
        "coaxiality": (
            good.replace("n_teeth = 162", "n_teeth = 161"),
            "ring n_teeth=161 is invalid: coaxiality",
        ),
        "sleeve_thicker_than_rim": (
            good.replace("sleeve_thickness_mm = 6.0", "sleeve_thickness_mm = 30.0"),
            "sleeve_thickness",
        ),
        "pins_per_planet": (
            good.replace("pin_radial_um = [\n    0.0,\n    0.0,\n    0.0,\n]", "pin_radial_um = [0, 0]"),
            "[errors]: pin_radial (shape (2,))",
        ),
        "inertia_and_rotational_mass": (
            good.replace("mass_kg = 9.503", "mass_kg = 9.503\ninertia_kg_m2 = 0.056"),
            "[sun] inertia_kg_m2 is invalid: rotational_mass_kg is given too",
        ),
        "array_for_scalar": (
            good.replace("module_mm = 3.5", "module_mm = [3.5]", 1),
            "[sun] module_mm = [3.5] is invalid: it must be a number, not an array",
        ),
    }
    for case, (text, _) in corpus.items():  # every case really breaks the file
        assert text != good, case
    return corpus


@pytest.mark.parametrize("case", list(_corpus()))
def test_malformed_files_exit_2_naming_the_key_and_write_nothing(case, tmp_path, capsys):
    text, expected = _corpus()[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--json"]) == 2
    captured = capsys.readouterr()
    # --json: nothing but JSON on stdout; on failure a JSON error object with the same message.
    error = json.loads(captured.out)["error"]
    assert error["kind"] == "invalid_input" and error["exit_code"] == 2
    lines = [line for line in captured.err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and str(path) in lines[0], captured.err
    assert expected in lines[0], lines[0]
    assert error["message"] == lines[0].removeprefix("error: ")
    assert not out.exists()
    with pytest.raises(jg.DesignFileError):
        jg.load_design(path)


def test_missing_file_and_bad_set_syntax_exit_2(tmp_path, capsys):
    assert cli.main(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "none.toml: cannot be read" in capsys.readouterr().err
    assert cli.main(["modes", "--set", "sleeve_thickness_mm", "--out", str(tmp_path / "o")]) == 2
    assert "must be KEY=VALUE" in capsys.readouterr().err
    assert cli.main(["sweep", "--design", str(EXAMPLES / "lin_parker_1999.toml")]) == 2
    assert "has modes only" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_lumped_design_runs_its_modes_as_json(tmp_path, capsys):
    # Anchor: Lin & Parker (1999) example (docs/validation.md A) through a design file.
    args = ["run", str(EXAMPLES / "lin_parker_1999.toml"), "--json", "--out", str(tmp_path)]
    cache = jax.config.jax_compilation_cache_dir
    assert cli.main(args) == 0
    assert jax.config.jax_compilation_cache_dir == cache  # the caller's cache folder is kept
    result = json.loads(capsys.readouterr().out)
    expected = np.asarray(jg.modes(jg.lin_parker_1999()).frequencies)
    np.testing.assert_allclose(result["modes"]["frequencies_Hz"], expected, rtol=1e-12)
    rotational = [0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3]  # Lin & Parker (1999), N = 3
    translational = [743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9]  # pairs
    published = np.sort(rotational + 2 * translational)
    np.testing.assert_allclose(np.sort(result["modes"]["frequencies_Hz"]), published, atol=0.06)
    assert result["inputs"]["meshes"]["sun_mesh_stiffness_N_per_m"] == 5e8
    assert "load_sharing" not in result and result["files"] == []


def test_failed_solve_exits_1_and_writes_nothing(tmp_path, capsys, monkeypatch):
    # The CLI's failure path: a solve reports failure after the command staged a result file.
    def failing(system, out):
        out.path("modes.csv").write_text("staged\n")
        raise SolveFailed("the solve failed: the ODE solver failed before the end of its step grid")

    monkeypatch.setattr(cli_run, "modes_report", failing)
    out = tmp_path / "out"
    assert cli.main(["run", str(EXAMPLES / "lin_parker_1999.toml"), "--out", str(out)]) == 1
    assert "error: the solve failed" in capsys.readouterr().err
    assert not out.exists()


def test_docs_list_every_key():
    text = (pathlib.Path(__file__).resolve().parent.parent / "docs" / "design_files.md").read_text()
    for kind, section, key, _units, _default, _rule, _description in tables.keys_table():
        assert f"| {kind} | [{section}] | `{key}` |" in text, (kind, section, key)


@pytest.mark.slow  # ~60 s cold: mesh stiffness, the solid ring, modes and the periodic orbit, twice
def test_run_json_holds_the_results_and_set_changes_one_input(tmp_path, capsys):
    # Anchor: the paper's stage through its design file gives load_sharing(paper_system()).
    path = str(EXAMPLES / "paper.toml")
    assert cli.main(["run", path, "--json", "--out", str(tmp_path / "a")]) == 0
    a = json.loads(capsys.readouterr().out)
    assert (
        cli.main(["run", path, "--json", "--set", "sleeve_thickness_mm=9", "--out", str(tmp_path / "b")]) == 0
    )
    b = json.loads(capsys.readouterr().out)
    ls = jg.load_sharing(jg.paper_system())
    assert a["load_sharing"]["internal"] == pytest.approx(float(ls.internal), rel=1e-12)
    assert a["load_sharing"]["external"] == pytest.approx(float(ls.external), rel=1e-12)
    assert len(a["modes"]["frequencies_Hz"]) == 17 and sum(a["budget"]["share"]) == pytest.approx(
        1.0, abs=1e-12
    )
    assert a["stiffness"]["sun"]["contact_ratio"] == pytest.approx(1.762, abs=1e-3)
    changed = [
        (s, k) for s in a["inputs"] for k in a["inputs"][s] if a["inputs"][s][k] != b["inputs"][s].get(k)
    ]
    assert (
        changed == [("ring_structure", "sleeve_thickness_mm")]
        and b["inputs"]["ring_structure"]["sleeve_thickness_mm"] == 9.0
    )
    assert b["load_sharing"]["internal"] != a["load_sharing"]["internal"]
    for name in ("mesh_stiffness", "load_sharing", "compliance_budget"):
        assert (tmp_path / "a" / f"{name}.png").stat().st_size > 1000
        assert len((tmp_path / "a" / f"{name}.csv").read_text().splitlines()) > 3


@pytest.mark.parametrize("name", ["stage.yaml", "stage.json", "stage"])
def test_a_file_not_named_toml_is_refused_with_the_reason(tmp_path, name):
    path = tmp_path / name
    path.write_text(jg.design_to_toml(jg.paper_system()))  # TOML inside: the name decides
    with pytest.raises(jg.DesignFileError, match=r"is invalid for a design file: jaxgear reads TOML"):
        jg.load_design(path)


MINIMAL = """
[stage]
n_planets = 4

[sun]
n_teeth = 21
module_mm = 4
pressure_angle_deg = 20
face_width_mm = 60

[planet]
n_teeth = 31
module_mm = 4
pressure_angle_deg = 20
face_width_mm = 60

[ring]
n_teeth = 83
module_mm = 4
pressure_angle_deg = 20
face_width_mm = 60
rim_outer_radius_mm = 190
addendum_coefficient = 0.8

[ring_structure]
sleeve_thickness_mm = 8
sleeve_height_mm = 60
n_bolts = 24

[operating]
input_speed_rpm = 1500
input_torque_Nm = 1000
"""


def test_a_minimal_file_derives_masses_and_inertias_from_the_geometry(tmp_path):
    # A four-planet stage from its gear data alone: the masses and inertias are the blanks'
    # closed forms (jaxgear/_io/derived.py), the bores half the root radii, the supports,
    # bearings, damping and material the stated defaults; every filled-in key is reported.
    from jaxgear._io.derived import DEFAULTS

    path = tmp_path / "four.toml"
    path.write_text(MINIMAL)
    system, filled = read.read_design(path)
    g, d, rho = system.gears, system.dynamics, 7850.0
    b, m = 60e-3, 4e-3
    r_s, r_p, r_r, r_o = 21 * m / 2, 31 * m / 2, 83 * m / 2, 190e-3
    bore_s, bore_p = 0.5 * (r_s - 1.25 * m), 0.5 * (r_p - 1.25 * m)
    assert float(g.sun.rim_radius) == pytest.approx(bore_s, rel=1e-15)
    assert float(g.planet.rim_radius) == pytest.approx(bore_p, rel=1e-15)
    expected = {}
    for name, r_in, r_out, r_b in (
        ("sun", bore_s, r_s, g.sun.base_radius),
        ("planet", bore_p, r_p, g.planet.base_radius),
        ("ring", r_r, r_o, g.ring.base_radius),
    ):
        mass = rho * math.pi * (r_out**2 - r_in**2) * b
        expected[name] = (mass, mass * (r_out**2 + r_in**2) / 2 / float(r_b) ** 2)
    for name, member in (("sun", d.sun), ("planet", d.planet), ("ring", d.ring)):
        assert float(member.mass) == pytest.approx(expected[name][0], rel=1e-12), name
        assert float(member.rotational_mass) == pytest.approx(expected[name][1], rel=1e-12), name
    # The carrier, with no geometry in the file: the planets' mass at the centre distance.
    assert float(d.carrier.mass) == pytest.approx(4 * expected["planet"][0], rel=1e-12)
    assert float(d.carrier.rotational_mass) == float(d.carrier.mass)
    assert float(d.planet.bearing_stiffness) == DEFAULTS[("planet", "bearing_stiffness")]
    assert float(d.mesh_damping_ratio) == DEFAULTS[("stage", "mesh_damping_ratio")]
    assert float(system.material.youngs_modulus) == 206e9
    assert float(np.max(np.abs(system.errors.pin_tangential))) == 0.0
    # Reported: every derived key (in its unit) and every stated default taken, nothing else.
    assert filled["[sun] bore_radius_mm"] == pytest.approx(bore_s * 1e3, rel=1e-15)
    assert filled["[ring] mass_kg"] == pytest.approx(expected["ring"][0], rel=1e-12)
    assert filled["[material] youngs_modulus_GPa"] == 206.0
    assert len(filled) == 10 + len(DEFAULTS)
    # A value given is used and not reported; a full file fills in nothing.
    path.write_text(MINIMAL.replace("face_width_mm = 60\n", "face_width_mm = 60\nmass_kg = 3.0\n", 1))
    given, filled = read.read_design(path)
    assert float(given.dynamics.sun.mass) == 3.0 and "[sun] mass_kg" not in filled
    assert read.read_design(EXAMPLES / "paper.toml")[1] == {}
    # The filled-in stage written and read back is the same stage, bit for bit.
    jg.save_design(system, tmp_path / "full.toml")
    assert_same_leaves(jg.load_design(tmp_path / "full.toml"), system)


def test_the_command_line_reports_what_a_minimal_file_left_out(tmp_path, capsys):
    # The paper's file without its masses, inertias and bearing stiffness (the paper's gears, so
    # the modes' programs are the preset's): the command reports each value it filled in.
    kept = [
        line
        for line in (EXAMPLES / "paper.toml").read_text().splitlines()
        if not line.startswith(("mass_kg", "rotational_mass_kg", "bearing_stiffness"))
    ]
    path = tmp_path / "bare.toml"
    path.write_text("\n".join(kept) + "\n")
    assert cli.main(["modes", "--design", str(path), "--json", "--out", str(tmp_path / "out")]) == 0
    result = json.loads(capsys.readouterr().out)
    filled = result["filled_in"]
    assert filled["[planet] bearing_stiffness_N_per_m"] == 4.5e7
    assert {f"[{m}] mass_kg" for m in ("sun", "planet", "ring", "carrier")} <= set(filled)
    assert "[sun] bore_radius_mm" not in filled  # given in the file
    assert len(result["modes"]["frequencies_Hz"]) == 3 * (3 + 3) - 1  # the ring's rotation held
