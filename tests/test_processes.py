"""Batches past one machine: `sweep` and `tolerance_study` under `jax.distributed` (two local CPU processes)."""

import os
import pathlib
import socket
import subprocess
import sys

import numpy as np
import pytest

WORKER = pathlib.Path(__file__).with_name("processes_worker.py")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


@pytest.mark.extended  # ~90 s; the chunks split across devices in one process: test_sweep.py
def test_two_process_batches_equal_the_one_process_batches_bit_for_bit(tmp_path):
    # The same script, run once alone and once as two processes of JAX's multi-controller
    # runtime (gloo collectives on the CPU): an 18-design sweep in chunks of 8 (one design
    # invalid) and a 10-sample tolerance study in chunks of 4. Every array equal bit for bit.
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    one = subprocess.run(
        [sys.executable, str(WORKER), str(tmp_path / "one.npz")], env=env, capture_output=True, text=True
    )
    assert one.returncode == 0, one.stderr[-3000:]
    address = f"localhost:{_free_port()}"
    procs = [
        subprocess.Popen(
            [sys.executable, str(WORKER), str(tmp_path / f"p{i}.npz"), address, str(i), "2"],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for i in range(2)
    ]
    logs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, logs):
        assert p.returncode == 0, err[-3000:]
    # The chunks were shared out: process 1 took chunks 0 and 2 of the sweep (8 + 2 designs),
    # process 2 chunk 1 (8 designs); of the study's 3 chunks (4, 4, 2 samples), 6 and 4 samples.
    assert "sweep (process 1 of 2): 10/10 designs" in logs[0][1]
    assert "sweep (process 2 of 2): 8/8 designs" in logs[1][1]
    assert "tolerance_study (process 1 of 2): 6/6 samples" in logs[0][1]
    assert "tolerance_study (process 2 of 2): 4/4 samples" in logs[1][1]
    ref = np.load(tmp_path / "one.npz")
    assert int(ref["processes"]) == 1
    assert list(ref["sweep_status"]) == [0, 0, 4] + [0] * 15
    for i in range(2):
        got = np.load(tmp_path / f"p{i}.npz")
        assert int(got["processes"]) == 2
        for name in ("sweep", "sweep_status", "sweep_messages", "samples", "study_status", "p95", "mean"):
            a, b = ref[name], got[name]
            assert a.dtype == b.dtype and a.shape == b.shape, name
            if a.dtype.kind == "f":  # bit for bit, NaN rows included
                np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64), err_msg=name)
            else:
                np.testing.assert_array_equal(a, b, err_msg=name)
