"""One process of the two-process batch test (tests/test_processes.py): not collected by pytest.

Usage: python processes_worker.py OUT.npz [COORDINATOR PROCESS_ID NUM_PROCESSES]. With the
last three it joins JAX's multi-controller runtime first; without them it is a one-process
run. Runs an 18-design sweep (one invalid design, chunks of 8: tests/test_sweep.py's compiled
chunk, from the persistent cache) and a 10-sample tolerance study
(chunks of 4, the last padded) on the paper's ring model, and writes every array it got.
"""

import sys

import jax

jax.config.update("jax_enable_x64", True)
if len(sys.argv) > 2:
    jax.distributed.initialize(
        coordinator_address=sys.argv[2], process_id=int(sys.argv[3]), num_processes=int(sys.argv[4])
    )

import numpy as np  # noqa: E402

import jaxgear as jg  # noqa: E402
from jaxgear._core.status import status_codes  # noqa: E402

SETTINGS = dict(method=jg.Periodic(steps_per_period=64, saves_per_period=8))
THICKNESSES = [3e-3, 6e-3, -1e-3, *(9e-3 + 0.5e-3 * i for i in range(15))]
TOLERANCES = (jg.Tolerance.uniform("pin_tangential", 20e-6),)

system = jg.paper_system(ring_model="paper")
table = jg.sweep(system, {"sleeve_thickness": THICKNESSES}, chunk_size=8, progress=True, **SETTINGS)
study = jg.tolerance_study(system, TOLERANCES, 10, jax.random.key(3), chunk_size=4, progress=True, **SETTINGS)
np.savez(
    sys.argv[1],
    sweep=table.coefficients,
    sweep_status=table.status_codes,
    sweep_messages=np.array(table.messages),
    processes=table.processes,
    samples=study.samples,
    study_status=status_codes(study.status),
    p95=study.p95,
    mean=study.mean,
)
