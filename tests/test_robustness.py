"""No silently wrong numbers over many random designs, and float32 against float64.

Both are long: they run in the extended tier (`.ci/extended`).
"""

import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._analysis.sensitivity import coefficient_function
from jaxgear._core.status import status_codes

from helpers import paper_ring_system

SETTINGS = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))
OUTPUTS = ("external", "internal", "mean_based_external", "mean_based_internal")
# Random designs: every named parameter that keeps the excitation's fundamental period (run-outs
# would change it), over wide ranges (SI units).
RANGES = {
    "sleeve_thickness": (3e-3, 18e-3),
    "sleeve_height": (40e-3, 100e-3),
    "face_width": (40e-3, 120e-3),
    "input_speed": (20.0, 400.0),
    "input_torque": (100.0, 5000.0),
    "mesh_damping_ratio": (0.0, 0.2),
    "support_damping_ratio": (0.0, 0.1),
    "planet_bearing_stiffness": (1e7, 1e9),
    "sun_mesh_error": (0.0, 10e-6),
    "ring_mesh_error": (0.0, 10e-6),
    "pin_tangential": (-50e-6, 50e-6),
    "pin_radial": (-50e-6, 50e-6),
    "tooth_thickness_error": (-20e-6, 20e-6),
}


@pytest.mark.extended  # ~4 min: 2,000 periodic solves in vmapped chunks of 100
def test_no_silent_nan_over_two_thousand_random_designs():
    system = paper_ring_system()
    names = list(RANGES)
    lo = np.array([RANGES[n][0] for n in names])
    hi = np.array([RANGES[n][1] for n in names])
    u = np.random.default_rng(17).random((2000, len(names)))
    values = lo + (hi - lo) * u
    f = coefficient_function(system, names, OUTPUTS, **SETTINGS)
    batch = jax.jit(jax.vmap(f))
    coefs, codes = [], []
    for chunk in np.split(values, 20):
        c, status = batch(jnp.asarray(chunk))
        coefs.append(np.asarray(c))
        codes.append(status_codes(status))
    coefs, codes = np.concatenate(coefs), np.concatenate(codes)
    finite = np.all(np.isfinite(coefs), axis=1)
    ok = codes == 0
    # Every design either solved with finite coefficients, or says it did not.
    assert np.all(finite[ok]), np.flatnonzero(ok & ~finite)
    # And the coefficients of the solved ones are coefficients: max- and mean-based all >= 1.
    assert np.all(coefs[ok] >= 1.0 - 1e-12)
    # Each planet's torque balance: its mean sun- and ring-mesh loads are equal, so the two
    # mean-based coefficients are one number (docs/validation.md E), in every solved design.
    np.testing.assert_allclose(coefs[ok, 2], coefs[ok, 3], rtol=1e-9, atol=0)
    assert ok.sum() >= 1900, np.unique(codes, return_counts=True)  # the ranges are solvable


_FLOAT32 = """
import json
import numpy as np
import jaxgear as jg
from jaxgear._core.status import status_codes
from jaxgear._analysis.sensitivity import coefficient_function
names = ("external", "internal", "mean_based_external", "mean_based_internal")
light = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))
out = {}
for key, system, settings in (
    ("paper_case", jg.paper_system(), {}),
    ("paper_ring", jg.paper_system(ring_model="paper"), light),
):
    ls = jg.load_sharing(system, **settings)
    out[key] = {"dtype": str(ls.internal.dtype), "status": int(status_codes(ls.status)),
                "values": [float(getattr(ls, n)) for n in names]}
t = jg.sweep(jg.paper_system(), {"sleeve_thickness": np.linspace(3e-3, 18e-3, 4)}, chunk_size=4)
out["sweep"] = {"dtype": str(t.coefficients.dtype), "values": t.coefficients.tolist(), "status": t.status_codes.tolist()}
print(json.dumps(out))
"""


@pytest.mark.extended  # ~4 min: float32 compiles of the periodic solve (both ring models) and a solid-ring sweep chunk
def test_float32_agrees_with_float64():
    # The paper case (defaults, solid ring), the paper-ring case and a 4-design sweep in float32
    # (x64 off, a fresh process) against float64. Measured: 1.2e-6 (internal) and 1.4e-6
    # (external) on the paper case, below 3e-6 on the paper ring; 2e-5 is the stated tolerance.
    # Results are float32 (the inputs' dtype: jaxgear never flips x64); a SweepTable widens its columns.
    env = dict(os.environ, JAX_ENABLE_X64="0")
    r = subprocess.run([sys.executable, "-c", _FLOAT32], env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    case = jg.load_sharing(jg.paper_system())
    ring = jg.load_sharing(paper_ring_system(), **SETTINGS)
    sweep = jg.sweep(jg.paper_system(), {"sleeve_thickness": np.linspace(3e-3, 18e-3, 4)}, chunk_size=4)
    for key, ref in (("paper_case", case), ("paper_ring", ring)):
        assert got[key]["dtype"] == "float32"
        np.testing.assert_allclose(
            got[key]["values"], [float(getattr(ref, n)) for n in OUTPUTS], rtol=0, atol=2e-5
        )
    # Both close their orbit in float32, and so does a sweep of the paper case over t = 3-18 mm:
    # the orbit is formed from the segment maps, and the gap checked is the closure of the
    # linear solve (measured 2.2e-7 and 3.6e-7 of the largest state, against the join
    # tolerance of 1e3 float32 eps, 1.2e-4). A second float32 solve marching the orbit would
    # miss the segments' joins on the paper's ring model by more than that (status 6,
    # not_closed).
    assert got["paper_case"]["status"] == 0
    assert got["paper_ring"]["status"] == 0
    # A SweepTable holds numpy float64 columns (the float32 results, widened) for its CSV / NPZ.
    assert got["sweep"]["dtype"] == "float64" and got["sweep"]["status"] == [0, 0, 0, 0]
    np.testing.assert_allclose(np.asarray(got["sweep"]["values"]), sweep.coefficients, rtol=0, atol=2e-5)
