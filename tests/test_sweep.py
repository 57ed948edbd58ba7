"""Batch sweeps: chunks (mapped or vmapped) equal a loop; sharded over 4 host devices equals 1 device."""

import csv
import os
import pathlib
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._analysis.evaluate import varying_tables
from jaxgear._analysis.sensitivity import coefficient_function
from jaxgear._studies.chunks import default_chunk
from jaxgear._system.stiffness import TABLE_PARTS, stiffness_tables

from helpers import paper_ring_system

THICKNESSES = np.linspace(3e-3, 18e-3, 32)
SETTINGS = dict(
    method=jg.Periodic(steps_per_period=64, saves_per_period=8)
)  # lighter than the defaults; same for every path


@pytest.fixture(scope="module")
def table():
    return jg.sweep(paper_ring_system(), {"sleeve_thickness": THICKNESSES}, chunk_size=8, **SETTINGS)


def test_vmap_sweep_equals_loop(table):
    s = paper_ring_system()
    f = jax.jit(coefficient_function(s, ["sleeve_thickness"], ["external", "internal"], **SETTINGS))
    loop = np.array([np.asarray(f(jnp.array([t]))[0]) for t in THICKNESSES])
    assert table.coefficients.shape == (32, 2) and np.all(table.ok)
    np.testing.assert_allclose(table.coefficients, loop, rtol=1e-10, atol=0)
    np.testing.assert_array_equal(table.column("sleeve_thickness"), THICKNESSES)
    # Planet 1's 20 um pin error: unequal sharing everywhere. (The max-based
    # coefficients are not monotone in t: the dynamic part moves with the modes.)
    assert np.all(table.coefficients > 1.004)


def test_chunks_on_several_threads_equal_one_after_another_bit_for_bit(table):
    # The table's four chunks ran `workers` at once (default: this host's cores on its one CPU
    # device; chunks.py), each from its own thread; one after another in this thread, the same
    # compiled chunk gives every coefficient and status bit for bit.
    assert table.workers == jg.host_cores() and table.chunk_size == 8
    one = jg.sweep(
        paper_ring_system(), {"sleeve_thickness": THICKNESSES}, chunk_size=8, workers=1, **SETTINGS
    )
    assert one.workers == 1
    np.testing.assert_array_equal(one.coefficients.view(np.uint64), table.coefficients.view(np.uint64))
    np.testing.assert_array_equal(one.status_codes, table.status_codes)
    # With no chunk size the sweep takes `default_chunk`'s (16 designs on >= 2 cores: 8, the
    # table's compiled chunk), with the same numbers.
    auto = jg.sweep(paper_ring_system(), {"sleeve_thickness": THICKNESSES[:16]}, **SETTINGS)
    assert auto.chunk_size == default_chunk(16, jg.host_cores(), "map")
    np.testing.assert_allclose(auto.coefficients, table.coefficients[:16], rtol=1e-12, atol=0)


def test_default_chunk_is_the_size_whose_calls_end_soonest():
    # Rounds of `workers` calls times (designs per device + 1 design's shared work), least
    # of (8, 16, 32), the smaller on a tie; vmapped chunks stay at 8 (their memory grows).
    assert default_chunk(16, 2, "map") == 8  # 1 round of 8 (cost 9) against 1 of 16 (17)
    assert default_chunk(32, 2, "map") == 16  # 1 round of 16 (17) against 2 of 8 (18)
    assert default_chunk(64, 2, "map") == 32  # 1 round of 32 (33) against 2 of 16 (34), 4 of 8 (36)
    assert default_chunk(48, 2, "map") == 8  # 3 rounds of 8 (27): 32 would pad 16 designs (33)
    assert default_chunk(256, 1, "map") == 32  # 8 calls of 32 (264) against 32 of 8 (288)
    assert default_chunk(3, 2, "map") == 8
    assert default_chunk(256, 2, "vmap") == 8
    assert default_chunk(64, 1, "map", devices=4) == 32  # 2 calls of 8 a device (18) against 8 of 2 (24)


@pytest.mark.extended  # the vmapped chunks against the table in one process (the sharded test checks them too)
def test_vmapped_chunks_equal_the_mapped_ones(table):
    # The CPU's default batch (`batch="auto"`, the table's) maps the designs inside the
    # program; the side-by-side batch (the default on a GPU) gives the same coefficients.
    assert table.batch == "map"
    v = jg.sweep(
        paper_ring_system(), {"sleeve_thickness": THICKNESSES[:8]}, chunk_size=8, batch="vmap", **SETTINGS
    )
    assert np.all(v.ok) and v.batch == "vmap"
    np.testing.assert_allclose(v.coefficients, table.coefficients[:8], rtol=1e-12, atol=0)


_SHARDED = """
import sys, jax
jax.config.update("jax_enable_x64", True)
import numpy as np, jaxgear as jg
assert len(jax.local_devices()) == 4, jax.local_devices()
for batch in ("map", "vmap"):  # each device maps (the CPU default) or vmaps its share of a chunk
    t = jg.sweep(jg.paper_system(ring_model="paper"), {"sleeve_thickness": np.linspace(3e-3, 18e-3, 32)},
                 chunk_size=8, method=jg.Periodic(steps_per_period=64, saves_per_period=8), progress=False, batch=batch)
    assert t.devices == 4
    t.to_npz(sys.argv[1] + batch + ".npz")
"""


@pytest.mark.slow  # ~50 s: a 4-device subprocess
def test_sharded_sweep_equals_single_device(table, tmp_path):
    out = tmp_path / "sharded_"
    flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count=4".strip()
    env = dict(os.environ, XLA_FLAGS=flags, JAX_PLATFORMS="cpu")
    cache = pathlib.Path(__file__).resolve().parent.parent / ".jax_cache"
    env.setdefault("JAX_COMPILATION_CACHE_DIR", str(cache))
    r = subprocess.run(
        [sys.executable, "-c", _SHARDED, str(out)], env=env, capture_output=True, text=True, timeout=900
    )
    assert r.returncode == 0, r.stderr[-3000:]
    for batch in ("map", "vmap"):
        data = np.load(f"{out}{batch}.npz")
        np.testing.assert_allclose(data["coefficients"], table.coefficients, rtol=1e-10, atol=0)
        np.testing.assert_array_equal(data["status"], table.status_codes)


_STAGE_WIDE = (
    "sleeve_thickness",
    "sleeve_height",
    "face_width",
    "youngs_modulus",
    "density",
    "input_speed",
    "input_torque",
    "mesh_damping_ratio",
    "support_damping_ratio",
    "planet_bearing_stiffness",
    "sun_support_stiffness",
    "ring_support_stiffness",
    "carrier_support_stiffness",
    "sun_mesh_error",
    "ring_mesh_error",
    "pin_tangential",
    "pin_radial",
    "sun_eccentricity",
    "planet_eccentricity",
    "ring_eccentricity",
    "carrier_eccentricity",
    "tooth_thickness_error",
)


def test_tables_a_chunk_shares_are_those_its_values_leave_alone(paper):
    # A chunk computes the stiffness tables the swept values leave alone once
    # (`varying_tables`, read off what each table reads of the system) and shares them among
    # its designs. For every named parameter: the tables it claims to leave alone are equal
    # bit for bit at a value 1 % away, and the ones it claims to move do move.
    # For a gear's own field (`sun_face_width`, ...) the claim is the whole gear set's, so a
    # table may be claimed to move and stay: exactness is asserted on the stage-wide names.
    base = stiffness_tables(paper)
    moved_any = set()
    for name, p in jg.PARAMETERS.items():
        value = float(np.asarray(p.get(paper)))
        other = stiffness_tables(p.set(paper, jnp.asarray(1.01 * value + 1e-7, dtype=jnp.float64)))
        claim = varying_tables(paper, (name,))
        for part, moves in zip(TABLE_PARTS, claim, strict=True):
            a = jax.tree_util.tree_leaves(getattr(base, part))
            b = jax.tree_util.tree_leaves(getattr(other, part))
            same = all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b, strict=True))
            if not moves or name in _STAGE_WIDE:
                assert same != moves, (name, part, moves)
            if moves:
                moved_any.add(part)
    assert moved_any == set(TABLE_PARTS)  # each table moves with some parameter
    # Several names: a table moves if any of them moves it.
    assert varying_tables(paper, ("pin_tangential",)) == (False, False, False)
    assert varying_tables(paper, ("pin_tangential", "sleeve_thickness")) == (False, False, True)


@pytest.mark.extended  # ~30 s: its chunk's programs and a solve's compile (sweep = loop: the default suite)
def test_pin_error_sweep_equals_single_solves():
    # Over a parameter no table depends on, the chunk's designs share all three tables: the
    # same coefficients as one solve each (paper ring model, lighter settings).
    s = paper_ring_system()
    errors = np.array([0.0, 10e-6, 35e-6])
    table = jg.sweep(s, {"pin_tangential": errors}, **SETTINGS)
    assert np.all(table.ok)
    for e, row in zip(errors, table.coefficients, strict=True):
        ls = jg.load_sharing(jg.replace(s, pin_tangential=e), **SETTINGS)
        np.testing.assert_allclose(row, [float(ls.external), float(ls.internal)], rtol=1e-10, atol=0)


def test_failed_and_invalid_designs_are_marked(tmp_path):
    values = np.array([6e-3, -1e-3, np.nan, 9e-3, 6e-3, 7e-3, 8e-3, 9e-3])
    t = jg.sweep(paper_ring_system(), {"sleeve_thickness": values}, chunk_size=8, **SETTINGS)
    assert list(t.status_codes) == [0, 4, 4, 0, 0, 0, 0, 0]
    assert "sleeve_thickness=-0.001 is invalid: it must be > 0" in t.messages[1]
    assert "must be finite" in t.messages[2]
    assert np.all(np.isnan(t.coefficients[1:3])) and np.all(np.isfinite(t.coefficients[[0, 3]]))
    assert np.isnan(t.values[2, 0]) and t.values[1, 0] == -1e-3  # the user's values are kept
    t.to_csv(tmp_path / "sweep.csv")
    t.to_npz(tmp_path / "sweep.npz")
    rows = list(csv.reader(open(tmp_path / "sweep.csv")))
    assert rows[0] == ["sleeve_thickness", "external", "internal", "status", "message"]
    assert float(rows[1][1]) == t.coefficients[0, 0] and rows[2][3] == "4"
    np.testing.assert_array_equal(np.load(tmp_path / "sweep.npz")["status"], t.status_codes)


def test_failed_designs_do_not_change_the_rest_of_the_batch(table):
    # The 32-design sweep again with three designs made to fail (negative, zero and NaN
    # thickness, in three of the four chunks): the other 29 rows equal the clean sweep's bit for
    # bit, the three carry STATUS.invalid_input and their messages, and keep the user's values.
    bad = {5: -1e-3, 17: 0.0, 30: np.nan}
    values = THICKNESSES.copy()
    for i, v in bad.items():
        values[i] = v
    t = jg.sweep(paper_ring_system(), {"sleeve_thickness": values}, chunk_size=8, **SETTINGS)
    good = np.setdiff1d(np.arange(32), list(bad))
    np.testing.assert_array_equal(t.coefficients[good], table.coefficients[good])
    np.testing.assert_array_equal(t.status_codes[good], table.status_codes[good])
    assert [int(t.status_codes[i]) for i in bad] == [4, 4, 4]
    assert "must be > 0" in t.messages[5] and "must be > 0" in t.messages[17] and "finite" in t.messages[30]
    assert np.all(np.isnan(t.coefficients[list(bad)]))
    np.testing.assert_array_equal(t.values[list(bad), 0], [-1e-3, 0.0, np.nan])


def test_grid_of_two_parameters_and_errors():
    with pytest.raises(ValueError, match="name at least one parameter"):
        jg.sweep(paper_ring_system(), {})
    with pytest.raises(ValueError, match=r"chunk_size=0"):
        jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, chunk_size=0)
    with pytest.raises(ValueError, match=r"workers=0 is invalid"):
        jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, workers=0)
    with pytest.raises(ValueError, match=r"outputs: 'worst'"):
        jg.sweep(paper_ring_system(), {"sleeve_thickness": [6e-3]}, outputs=["worst"])


def _thin_rim_stage():
    # The paper's stage (its in-plane ring model) with a 12 mm rim: sleeves of 12 mm and less fit.
    s = paper_ring_system()
    root = float(s.gears.ring.root_radius)
    return jg.replace(s, ring_rim_outer_radius=root + 12e-3)


def test_designs_the_stage_refuses_are_marked_with_its_rule():
    # A sleeve thicker than this stage's 12 mm rim passes its own rule (> 0) but breaks the
    # stage's: the row is STATUS.invalid_input with the rim rule's message, not a NaN from the
    # solve; a sleeve as thick as the rim up to rounding is a valid design.
    s = _thin_rim_stage()
    h = float(s.gears.ring.rim_radius - s.gears.ring.root_radius)
    # (eight designs in one chunk of eight: the compiled chunk of the tests above)
    values = np.array([6e-3, 12e-3, 12.5e-3, 16e-3, 7e-3, 8e-3, 9e-3, 10e-3])
    assert abs(h - 12e-3) < 1e-15 and h != 12e-3  # the rim's thickness as computed, within rounding
    t = jg.sweep(s, {"sleeve_thickness": values}, chunk_size=8, **SETTINGS)
    assert list(t.status_codes) == [0, 0, 4, 4, 0, 0, 0, 0]
    assert "must not exceed the rim thickness" in t.messages[2] and "0.0125" in t.messages[2]
    assert np.all(np.isfinite(t.coefficients[:2])) and np.all(np.isnan(t.coefficients[2:4]))


def test_default_study_ranges_follow_the_stage():
    from jaxgear._system.ranges import PAPER_SLEEVE_RANGE, sleeve_range, sleeve_thicknesses

    assert sleeve_range(jg.paper_system()) == PAPER_SLEEVE_RANGE == (3e-3, 18e-3)
    s = _thin_rim_stage()
    lo, hi = sleeve_range(s)
    assert lo == 3e-3 and abs(hi - 12e-3) < 1e-15
    assert sleeve_thicknesses(s) == (3e-3, 6e-3, 9e-3, 12e-3)
    study = jg.sleeve_study(s, n=16)
    np.testing.assert_array_equal(np.asarray(study.thickness), [3e-3, 6e-3, 9e-3, 12e-3])
