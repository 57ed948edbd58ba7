"""A batch's chunks on the host's cores: several chunk calls in flight at once on one CPU device.

On the CPU a compiled call runs its operations one after another, each on
one core unless it is large (XLA's CPU backend splits only large operations
over its thread pool): the periodic solve's small GEMMs keep one core busy
and leave the others idle, and a batch of designs in one program (`map` or
`vmap`) is no faster per design than the designs' arithmetic. Calls made
from different host threads run at the same time, each on its own core. So
`sweep` and `tolerance_study` compile their chunk program once (the first
chunk's, ahead of time, in the calling thread) and then hand the chunks to
`workers` threads; every chunk is the same compiled program on the same
inputs as one after another, so the results are equal bit for bit. (From
one thread the calls would not overlap: `eqx.filter_jit` waits for each
call's result before it returns.)

On two cores two chunks in flight halve the time a design of a mapped
chunk takes (`benchmarks/sweep_throughput.py`; the table is in
docs/benchmarks.md).
"""

import functools
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from typing import Any

import jax
import numpy as np

from .processes import gather_rows, owned_chunks, process_layout


def host_cores() -> int:
    """The CPU cores this process may run on (its affinity where the OS tells it, else `os.cpu_count()`)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - platforms without affinity
        return max(1, os.cpu_count() or 1)


def default_workers(devices: Sequence[Any]) -> int:
    """Chunk calls in flight at once: the host's cores on one CPU device, else 1.

    With several devices each chunk is already split over them (`shard_map`),
    and on an accelerator the calls would queue on its one stream.
    """
    if len(devices) == 1 and devices[0].platform == "cpu":
        return host_cores()
    return 1


def check_workers(workers: int | None, devices: Sequence[Any]) -> int:
    """`workers` as an int >= 1 (None: `default_workers`); `ValueError` naming a bad value."""
    if workers is None:
        return default_workers(devices)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r} is invalid: it must be an integer >= 1 (chunk calls at once).")
    return workers


#: The chunk sizes `default_chunk` picks from: few, so that sweeps of any size share a few
#: compiled chunk programs (the persistent cache holds one per size).
CHUNK_SIZES = (8, 16, 32)


def default_chunk(n_items: int, workers: int, batch: str, devices: int = 1) -> int:
    """Items per chunk when the caller gives none: 8 for `vmap`; for `map` the size that ends soonest.

    A vmapped chunk's memory grows with its size, so it stays at 8. A mapped
    chunk's does not, and its designs share the work that does not depend on
    the swept values (XLA computes it once per call, outside the loop over the
    chunk's designs: about one design's worth over the sleeve thickness, 1.2
    measured on the paper's stage, more over a parameter the ring does not
    depend on). So of `CHUNK_SIZES` the mapped chunk is the one whose modelled
    wall time, rounds of `workers` calls at once times (designs per device + 1),
    is least, the smaller size on a tie (e.g. two workers: 16 items in chunks of
    8, 64 in chunks of 32, 48 in chunks of 8 for the padding a larger one wastes).
    The size is rounded up to a multiple of `devices` by the caller.
    """
    if batch != "map":
        return CHUNK_SIZES[0]

    def wall(size: int) -> float:
        size = math.ceil(size / devices) * devices
        rounds = math.ceil(math.ceil(n_items / size) / max(1, workers))
        return rounds * (size / devices + 1)

    return min(CHUNK_SIZES, key=lambda size: (wall(size), size))


def run_chunks(
    program, chunk_args: Sequence[tuple], workers: int, variant: Callable[[tuple], Any] | None = None
) -> Iterator[tuple[int, Any]]:
    """`program(*args)` for every chunk's `args`, up to `workers` at once.

    `program`: a `Program` or a `Chain` of two (a call, and `executable(*args)`).
    Yields `(i, outputs)` as the chunks finish, `i` the chunk's place in
    `chunk_args` and `outputs` the program's outputs as NumPy arrays. With
    one worker (or one chunk) the chunks run in order in the calling thread.
    Otherwise the program is compiled once in the calling thread, ahead of
    time, for the first chunk's arguments of each `variant(args)` (chunks whose
    static arguments differ, e.g. their steps per mesh period; default one
    variant), and those executables run the chunks in a pool of `workers`
    threads: the threads never trace or compile (so JAX settings local to the
    caller's thread, `jax.enable_x64` say, hold for every chunk), and a chunk
    whose arrays do not fit its executable is an error.
    The arguments are built by the caller, in its thread. An error in any
    chunk is raised here, and the chunks not yet started are dropped.
    """
    to_host = functools.partial(jax.tree_util.tree_map, np.asarray)
    if workers <= 1 or len(chunk_args) <= 1:
        for i, args in enumerate(chunk_args):
            yield i, to_host(program(*args))
        return
    kind: Callable[[tuple], Any] = variant or (lambda _: None)
    compiled = {}
    for args in chunk_args:
        if kind(args) not in compiled:
            compiled[kind(args)] = program.executable(*args)
    pool = ThreadPoolExecutor(max_workers=min(workers, len(chunk_args)), thread_name_prefix="jaxgear-chunk")
    try:
        pending = {
            pool.submit(lambda i, args: (i, to_host(compiled[kind(args)](*args))), i, args)
            for i, args in enumerate(chunk_args)
        }
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                yield f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def fill_rows(
    program,
    inputs,
    rows: tuple[np.ndarray, ...],
    chunk: int,
    workers: int,
    progress: tuple[str, str] | None = None,
    start: float | None = None,
    variant: Callable[[tuple], Any] | None = None,
    counted: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """Every chunk of `chunk` rows that this process owns, `workers` calls at once, written into `rows`.

    `inputs(k)` builds chunk `k`'s arguments of `program`, whose outputs (one
    per array of `rows`, each with the chunk's rows first, the last chunk
    padded) fill rows `k * chunk` on. Under `jax.distributed` each process
    runs every P-th chunk (`owned_chunks`) and the rows are gathered on every
    process (`gather_rows`). `progress`, the caller's name and what a row is
    (e.g. `("sweep", "designs")`): a line to stderr after each chunk, with the
    time since `start` and an estimate of what is left. `variant`: as `run_chunks`'.
    `counted` (bool per row): the rows the progress counts (default all; padding rows not).
    """
    n_rows = rows[0].shape[0]
    index, count = process_layout()
    owned = list(owned_chunks(-(-n_rows // chunk)))
    counted = np.ones(n_rows, dtype=bool) if counted is None else np.asarray(counted, dtype=bool)
    mine = int(np.sum(counted & ((np.arange(n_rows) // chunk) % count == index)))
    who = f" (process {index + 1} of {count})" if count > 1 else ""
    start = time.perf_counter() if start is None else start
    done = 0
    for i, outputs in run_chunks(program, [inputs(k) for k in owned], workers, variant):
        lo = owned[i] * chunk
        hi = min(lo + chunk, n_rows)
        for row, out in zip(rows, outputs, strict=True):
            row[lo:hi] = out[: hi - lo]
        done += int(np.sum(counted[lo:hi]))
        if progress is not None:
            name, unit = progress
            el = time.perf_counter() - start
            left = el / done * (mine - done)
            print(
                f"{name}{who}: {done}/{mine} {unit}, {el:.1f} s, ~{left:.0f} s left",
                file=sys.stderr,
                flush=True,
            )
    return gather_rows(rows, chunk)
