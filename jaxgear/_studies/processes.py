"""Batches past one machine: chunks shared out over the processes of JAX's multi-controller runtime.

After `jax.distributed.initialize()` (one call per process, before any other
JAX call; under SLURM or another cluster manager it reads the job, else give
`coordinator_address`, `num_processes` and `process_id`), `jax.process_count()`
processes run the same script. `sweep` and `tolerance_study` then give chunk
`k` of their batch to process `k % P`: each process evaluates its chunks on
its own local devices (the chunk boundaries and padding are those of a
one-process run, so every chunk is the same compiled program on the same
inputs), and the rows are gathered on every process with
`jax.experimental.multihost_utils.process_allgather`, so every process returns
the full result, equal bit for bit to the one-process result.

The gather sends the raw bytes of each array (as `uint32` words), so float64
results cross unchanged whether or not the process enabled x64.
"""

import jax
import numpy as np
from jax.experimental import multihost_utils


def process_layout() -> tuple[int, int]:
    """`(process_index, process_count)` of this process (`(0, 1)` without `jax.distributed`)."""
    return jax.process_index(), jax.process_count()


def owned_chunks(n_chunks: int) -> range:
    """The chunk indices this process evaluates: `k` with `k % process_count == process_index`."""
    index, count = process_layout()
    return range(index, n_chunks, count)


def _allgather_exact(x: np.ndarray) -> np.ndarray:
    # (processes, *x.shape): every process's copy, bit for bit (sent as uint32 words).
    x = np.ascontiguousarray(x)
    raw = x.reshape(-1).view(np.uint8)
    pad = (-raw.size) % 4
    words = np.concatenate([raw, np.zeros(pad, np.uint8)]).view(np.uint32)
    got = np.asarray(multihost_utils.process_allgather(words, tiled=False))
    got = got.reshape(got.shape[0], -1).view(np.uint8)[:, : raw.size]
    return np.ascontiguousarray(got).view(x.dtype).reshape((got.shape[0], *x.shape))


def gather_rows(arrays: tuple[np.ndarray, ...], chunk: int) -> tuple[np.ndarray, ...]:
    """Every process's own rows of `arrays` (each (rows, ...)), merged: row `i` from process `(i // chunk) % P`.

    Without `jax.distributed` (one process) the arrays are returned as they are.
    """
    _, count = process_layout()
    if count == 1:
        return arrays
    out = []
    for a in arrays:
        every = _allgather_exact(a)
        owner = (np.arange(a.shape[0]) // chunk) % count
        out.append(every[owner, np.arange(a.shape[0])])
    return tuple(out)
