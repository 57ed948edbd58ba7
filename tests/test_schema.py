"""The one parameter schema: every declared parameter, by name, through every way in.

Each float field is declared once (`jaxgear/_core/schema.py`); `PARAMETERS`, `replace`,
the construction checks, the design-file keys and the command line's `--set` and
`--vary` all read that declaration. This walks it: every parameter round-trips
file -> system -> file, through `replace` and through `--set`, and its rule rejects a
bad value with the same words in each place.
"""

import argparse
import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._core.schema import NONNEGATIVE, POSITIVE, field_specs
from jaxgear._io import keys, overrides, read, tables, write
from jaxgear.cli._design import parse_variables
from jaxgear.cli._run import build_design

PAPER = jg.paper_system()


def _leaves_equal(a, b) -> bool:
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    return ta == tb and all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb, strict=True))


def _good(name: str) -> float:
    # A valid new value: 1 % away from the paper stage's (a small step up from zero).
    p = jg.PARAMETERS[name]
    v = float(np.asarray(p.get(PAPER)))
    if name == "pressure_angle":
        return math.radians(22.5)  # the ISO 53 rack is drawn at any angle; 20 -> 22.5 deg
    return 1.01 * v if v != 0 else (1e-6 if p.quantity == "small_length" else 1e-3)


def _bad(name: str) -> float:
    rule = jg.PARAMETERS[name].rule
    lower, upper = rule.bounds
    if lower is not None:
        return lower - 1.0 if upper is not None else -abs(_good(name)) - 1e-3
    if upper is not None:
        return upper + 1.0
    return math.nan


def _file_text(name: str, value: float) -> tuple[str, str]:
    # The --set key and value text for the parameter, in the file's written unit; a file holds
    # a per-planet field whole, so its text is the whole field with planet 1's entry set.
    p = jg.PARAMETERS[name]
    section = p.section or "planet"
    key = next(k for k in keys.PLANETARY_SECTIONS[section] if k.name == (p.key or name))
    field = np.asarray(getattr(p.set(PAPER, jnp.asarray(value)).errors, p.key)) if p.per_planet else value
    (file_key, number), *_ = write.write_number(key, np.asarray(field)).items()
    text = "[" + ", ".join(str(x) for x in number) + "]" if isinstance(number, list) else str(number)
    return (f"{section}.{file_key}" if p.section else file_key), text


def test_every_float_leaf_has_a_name():
    # Every float leaf of the paper's stage is reached by some name: setting each name to a
    # marked value and collecting the leaves that moved covers all of them.
    leaves = jax.tree_util.tree_leaves(PAPER)
    floats = [i for i, x in enumerate(leaves) if eqx.is_inexact_array(x)]
    assert len(floats) == 69
    reached = set()
    for p in jg.PARAMETERS.values():
        moved = jax.tree_util.tree_leaves(p.set(PAPER, jnp.asarray(123.25)))
        reached |= {i for i in floats if not np.array_equal(np.asarray(leaves[i]), np.asarray(moved[i]))}
    assert reached == set(floats)
    assert len(jg.PARAMETERS) == 64


def test_every_declared_field_is_in_a_design_file():
    # The design file's float keys are the declared fields, with the declaration's rule,
    # default and description.
    sections = (*keys.PLANETARY_SECTIONS.values(), *keys.LUMPED_SECTIONS.values())
    for target, cls in keys._CLASSES.items():
        for field, spec in field_specs(cls).items():
            hits = [k for ks in sections for k in ks if k.target == target and k.attr == field]
            assert hits, (target, field)
            for k in hits:
                assert k.rule is spec.rule
                default = next(f.default for f in dataclasses.fields(cls) if f.name == field)
                if default is not dataclasses.MISSING:
                    assert k.default == default, (target, field)


@pytest.mark.parametrize("name", list(jg.PARAMETERS))
def test_parameter_round_trips_and_rejects_bad_values_alike(name):
    p = jg.PARAMETERS[name]
    value = _good(name)
    system = jg.replace(PAPER, **{name: value})
    assert float(np.asarray(p.get(system))) == value
    # file -> system -> file: the design document of the new system builds it bit for bit.
    back = read.design_from_document(read.parse_design(jg.design_to_toml(system)))
    assert _leaves_equal(back, system)
    # The command line's --set (in file units; it goes through override_design, below) gives
    # the same system.
    key, text = _file_text(name, value)
    assert _leaves_equal(jg.override_design(PAPER, {key: text}), system)
    # --vary's NAME_UNIT=MIN:MAX reads the same value.
    unit_key = key.split(".")[-1].replace(p.key or name, name, 1)
    if not text.startswith("["):
        assert overrides.parameter_value(unit_key, text) == (name, value)
    # A bad value: the rule's words in replace's, the file's and the Module's own message.
    bad = _bad(name)
    words = "it must be finite" if math.isnan(bad) else p.rule.text
    with pytest.raises(ValueError, match=f"{name}=.* is invalid: {_re(words)}"):
        jg.replace(PAPER, **{name: bad})
    if not math.isnan(bad):
        key, text = _file_text(name, bad)
        # (a joint profile shift is reported at the sun, whose shift is its negative)
        with pytest.raises(jg.DesignFileError, match=f"= -?{_re(text.lstrip('-'))} is invalid: {_re(words)}"):
            jg.override_design(PAPER, {key: text})


def test_the_command_line_set_is_override_design():
    key, text = _file_text("planet_bearing_stiffness", 5e7)
    args = argparse.Namespace(set=[f"{key}={text}"], sleeve_thickness=None, ring_model=None)
    args.command, args.design = "stiffness", None
    assert _leaves_equal(build_design(args)[0], jg.replace(PAPER, planet_bearing_stiffness=5e7))
    assert parse_variables(["sleeve_thickness_mm=3:18", "pin_tangential_um=0:50"], PAPER) == {
        "sleeve_thickness": (3e-3, 18e-3),
        "pin_tangential": (0.0, 50e-6),
    }


def _re(text: str) -> str:
    import re

    return re.escape(text)


def test_the_module_gives_the_rule_s_words():
    # Constructing the Module directly: the same rule text as replace and the file.
    with pytest.raises(ValueError, match=r"sleeve_thickness=-0.001 is invalid: it must be > 0\."):
        jg.RingStructure(sleeve_thickness=-1e-3, sleeve_height=66e-3, n_bolts=24)
    with pytest.raises(ValueError, match=r"sleeve_thickness=-0.001 is invalid: it must be > 0\."):
        jg.replace(PAPER, sleeve_thickness=-1e-3)
    with pytest.raises(jg.DesignFileError, match=r"sleeve_thickness_mm = -1 is invalid: it must be > 0"):
        jg.override_design(PAPER, {"sleeve_thickness_mm": "-1"})
    assert POSITIVE.text == "it must be > 0" and NONNEGATIVE.text == "it must be >= 0"


def test_replace_checks_traced_values_at_run_time():
    # Under jit the rule is an eqx.error_if: a bad value raises its message when run (the
    # suite sets EQX_ON_ERROR=nan, so here the check gives NaN instead).
    @jax.jit
    def thickness(t):
        return jg.replace(PAPER, sleeve_thickness=t).ring_structure.sleeve_thickness

    assert float(thickness(7e-3)) == 7e-3
    assert math.isnan(float(thickness(-7e-3)))
    # The stage's own rule across fields too: a sleeve thicker than the paper stage's 21 mm rim.
    assert math.isnan(float(thickness(25e-3)))
    assert float(thickness(21e-3)) == 21e-3


def test_whole_per_planet_arrays_and_planet_one():
    # A per-planet name sets planet 1's entry from a scalar, the whole field from an array.
    s = jg.replace(PAPER, pin_tangential=5e-6)
    np.testing.assert_array_equal(np.asarray(s.errors.pin_tangential), [5e-6, 0.0, 0.0])
    s = jg.replace(PAPER, pin_tangential=np.array([1e-6, 2e-6, 3e-6]))
    np.testing.assert_array_equal(np.asarray(s.errors.pin_tangential), [1e-6, 2e-6, 3e-6])


def test_joint_profile_shift_keeps_the_set_zero_sum():
    s = jg.replace(PAPER, profile_shift=0.1)
    assert float(s.gears.sun.profile_shift) == -0.1
    assert float(s.gears.planet.profile_shift) == float(s.gears.ring.profile_shift) == 0.1


def test_docs_tables_are_generated_from_the_schema():
    import pathlib

    docs = pathlib.Path(__file__).resolve().parent.parent / "docs"
    assert tables.keys_markdown() in (docs / "design_files.md").read_text()
    assert tables.parameters_markdown() in (docs / "parameters.md").read_text()


def test_checks_pass_once_per_set_of_numbers_and_refuse_every_time():
    # A parameter set rebuilt from numbers that passed its checks is not checked again
    # (`check_once`); a bad value is refused each time it is given, after good ones too, and a
    # value one ulp away is checked afresh.
    from jaxgear._core import checks

    calls = []
    gear = PAPER.gears.sun
    checks.check_once(gear, lambda: calls.append(1), "probe")
    checks.check_once(
        eqx.tree_at(lambda g: g.face_width, gear, np.float64(gear.face_width)),
        lambda: calls.append(2),
        "probe",
    )
    assert calls == [1]
    nudged = eqx.tree_at(lambda g: g.face_width, gear, np.nextafter(np.float64(gear.face_width), 1.0))
    checks.check_once(nudged, lambda: calls.append(3), "probe")
    assert calls == [1, 3]
    for _ in range(2):
        with pytest.raises(ValueError, match=r"face_width=-0\.088 is invalid: it must be > 0"):
            jg.replace(PAPER, face_width=-0.088)
    jg.replace(PAPER, face_width=0.088)
    with pytest.raises(ValueError, match=r"face_width=-0\.088 is invalid: it must be > 0"):
        jg.replace(PAPER, face_width=-0.088)
